"""Standalone meshcat HTML snapshots of a grasp: :func:`snapshot`.

A snapshot is ONE HTML file: meshcat's viewer (three.js) inlined, the scene as meshcat
drawing commands embedded in it, a legend on top. It opens offline from disk; nothing is
fetched from the network and no server or port is involved, neither when writing nor when
viewing.

meshcat's own ``Visualizer.static_html()`` asks a running ZMQ server for the scene.
:class:`SceneRecorder` stands in for that server: it is the ``window`` of a
``meshcat.Visualizer``, keeps the commands it receives in the server's scene tree (same
update rules, same walk order) and writes the server's HTML template around them, byte for
byte what ``static_html()`` would return for the same commands.

What a snapshot shows (paths under ``/meshcat`` in the viewer's scene tree):

* ``hand``: the hand at q with its URDF visual geometry (meshes embedded from their files:
  STL, DAE with its own materials, OBJ; primitives as meshcat primitives);
* ``object``: the grasped object, semi-transparent;
* ``contacts/<i>``: each contact's point, inward normal and friction cone with the true
  half-angle atan μ (a wedge for planar contacts; a soft finger's torsional limit drawn as a
  ring of radius μ_t in the tangent plane), coloured by its friction margin σ_f of Eq. (11)
  when a force-closure result is given: inside, marginal or violated;
* ``patches/<k>``: each contact patch (contacts sharing a ``patch`` name), its polygon's
  outline and a translucent fill through its vertex contacts, which are drawn as contacts;
* ``forces``: the certificate contact forces of the force-closure result (the forces the
  hand applies to the object), arrows from the contact points, the largest
  :data:`FORCE_LENGTH` grasp radii long;
* ``free_motions``: the rays (and lineality directions) of the free-motion cone: arrows for
  the velocity of the grasp centre, axes for rotations (right-hand rule);
* ``load``: for a report analysed under a load, the load's arrow at the centre of mass and
  the contact forces of the least-torque grip under it
  (:mod:`~prehensile.outputs.snapshot.load_glyphs`); the legend gives each joint's torque
  as a fraction of its effort limit;
* ``world``: the world axes (x red, y green, z blue).

A grasp analysed with ``check_limits=False`` is drawn at its q all the same; the legend names
the joints outside their limits, with their values and limits.

The camera looks at the grasp: the scene is shifted so that the centre of the contacts, the
object and the fingertips sits at the viewer's orbit target, and the camera is placed far
enough to see a sphere of :data:`FRAME_MARGIN` times the grasp's radius.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InvalidInputError, OutputError
from ...model.contact import Contact
from ..files import output_file, write_text
from .drawing import (
    draw_contacts,
    draw_forces,
    draw_free_motions,
    draw_hand,
    draw_object,
    draw_patches,
    draw_world_axes,
    hand_geometry,
    set_stage,
)
from .legend import legend_html
from .load_glyphs import draw_load
from .recorder import FloatArray, MeshcatScene, SceneRecorder
from .views import (
    ContactView,
    LimitViolation,
    ObjectView,
    contact_views,
    limit_violations,
    object_view,
    point3,
    unpack,
)

#: Grasps smaller than this (m) are framed as if they had this radius (a single contact).
MIN_RADIUS = 1e-3
#: The camera sees a sphere of this many grasp radii about the grasp centre.
FRAME_MARGIN = 1.8
#: Vertical field of view of meshcat's default camera (degrees).
CAMERA_FOV = 75.0
#: Contacts spread less than this fraction along their second principal direction count
#: as collinear when the camera direction is chosen.
PLANE_RTOL = 1e-6
#: The automatic camera is raised by this much (tangent of the elevation added).
VIEW_TILT = 0.4


@dataclass(frozen=True)
class GraspScene:
    """A grasp drawn with meshcat, ready to be written as one HTML file.

    Attributes:
        recorder: The recorded meshcat scene (delete ``/meshcat`` for an empty scene seen by
            the same camera).
        title: The page title.
        legend: The HTML of the legend laid over the viewer.
        centre: World point the camera looks at (the grasp centre).
        radius: Radius of the grasp about ``centre`` (m); glyphs are sized by it.
        camera: World position of the camera.
        contacts: How each contact is drawn.
        skipped: Hand geometries that could not be drawn (named in the legend too).
        out_of_limits: The joints the grasp's q puts outside their limits (a grasp analysed
            with ``check_limits=False``), named in the legend too.
    """

    recorder: SceneRecorder
    title: str
    legend: str
    centre: FloatArray
    radius: float
    camera: FloatArray
    contacts: tuple[ContactView, ...] = ()
    skipped: tuple[str, ...] = ()
    out_of_limits: tuple[LimitViolation, ...] = ()

    def html(self) -> str:
        """The standalone HTML page: meshcat's static page, titled, with the legend."""
        page = self.recorder.static_html()
        page = page.replace(
            "<title>MeshCat</title>", f"<title>{html.escape(self.title)}</title>", 1
        )
        head, sep, tail = page.rpartition("</body>")
        return head + self.legend + sep + tail

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`html` to ``path`` (UTF-8), atomically, and return the path.

        The path is checked as the command line checks its outputs
        (:func:`prehensile.outputs.files.output_file`): a new file in an existing folder, or
        a regular file (a symbolic link to one is written through); the write goes to a
        temporary file beside it, renamed onto it with the target's permission bits.

        Raises:
            OutputError: if ``path`` is a folder, a device node, a FIFO, in a folder
                that does not exist, or cannot be written.
        """
        if Path(path).is_dir():
            raise OutputError(f"snapshot path {str(path)!r} is a folder; give a file name")
        out = output_file(path, "snapshot path")
        write_text(out, self.html())
        return Path(path)


def snapshot(
    grasp_or_report: Any,
    path: str | os.PathLike[str],
    *,
    force_closure: Any = None,
    free_motion: Any = None,
    title: str | None = None,
    view: ArrayLike | None = None,
    geometry: str = "visual",
) -> Path:
    """Write a standalone HTML snapshot of a grasp (meshcat viewer, no network, no server).

    Args:
        grasp_or_report: A :class:`~prehensile.Grasp`, or a :class:`~prehensile.GraspReport`
            (anything with ``grasp`` and optionally ``force_closure``, ``free_motion``,
            ``form_closure`` and ``quality``), whose results are drawn.
        path: The HTML file to write.
        force_closure: A force-closure result (``contact_forces``, ``friction_margins``,
            ``is_force_closure``, ``status``) to draw; overrides the report's.
        free_motion: A free-motion cone (``rays``, ``lineality``) computed about the grasp's
            ``object_origin``, as :func:`~prehensile.free_motion_cone` does for a grasp;
            overrides the report's.
        title: The page title and the legend's heading; the hand's name by default.
        view: Direction from the grasp centre towards the camera (world frame). If None:
            along the direction the contacts spread least in (the normal of a planar
            grasp), from the side away from the palm, raised by :data:`VIEW_TILT`.
        geometry: ``"visual"`` or ``"collision"``: which of the hand's geometries to draw.

    Returns:
        The path written.

    Raises:
        InvalidInputError: for something that is not a grasp or a report, results that do
            not belong to the grasp (other contacts or dimension), an object that cannot be
            drawn, a zero ``view``, or a folder that does not exist.
    """
    scene = grasp_scene(
        grasp_or_report,
        force_closure=force_closure,
        free_motion=free_motion,
        title=title,
        view=view,
        geometry=geometry,
    )
    return scene.write(path)


def grasp_scene(
    grasp_or_report: Any,
    *,
    force_closure: Any = None,
    free_motion: Any = None,
    title: str | None = None,
    view: ArrayLike | None = None,
    geometry: str = "visual",
) -> GraspScene:
    """The meshcat scene :func:`snapshot` writes, for inspection before writing.

    Takes the arguments of :func:`snapshot` but ``path``.

    Raises:
        InvalidInputError: as :func:`snapshot`.
    """
    grasp, report = unpack(grasp_or_report)
    if force_closure is None and report is not None:
        force_closure = getattr(report, "force_closure", None)
    if free_motion is None and report is not None:
        free_motion = getattr(report, "free_motion", None)
    if geometry not in ("visual", "collision"):
        raise InvalidInputError(f'geometry must be "visual" or "collision", got {geometry!r}')
    contacts: tuple[Contact, ...] = tuple(grasp.contacts)
    views = contact_views(grasp, force_closure)
    hand = getattr(grasp, "hand", None)
    obj = object_view(getattr(grasp, "obj", None))
    parts = [] if hand is None else hand_geometry(hand, grasp.q, geometry)
    centre, radius = _framing(contacts, obj, hand, grasp.q)
    # Where the hand's geometry is, to look at the grasp from the other side.
    hand_centre = np.mean([T[:3, 3] for _, T in parts], axis=0) if parts else None
    direction = _view_direction(view, contacts, centre, radius, hand_centre)
    distance = FRAME_MARGIN * radius / math.sin(math.radians(0.5 * CAMERA_FOV))
    camera = centre + distance * direction

    recorder = SceneRecorder()
    s = MeshcatScene(recorder)
    set_stage(s, centre, distance, direction)
    draw_hand(s, parts)
    if obj is not None:
        draw_object(s, obj)
    draw_contacts(s, contacts, views, radius)
    draw_patches(s, contacts, radius)
    if force_closure is not None:
        draw_forces(s, contacts, views, radius)
    if free_motion is not None:
        draw_free_motions(s, grasp, free_motion, centre, radius)
    load = getattr(report, "load", None) if report is not None else None
    if load is not None:
        draw_load(s, contacts, grasp.object_origin, load, radius)
    draw_world_axes(s, radius)

    name = title or (getattr(hand, "name", None) if hand is not None else None) or "grasp"
    outside = limit_violations(hand, grasp.q) if hand is not None else ()
    legend = legend_html(
        name, grasp, report, force_closure, free_motion, views, s.skipped, outside, load
    )
    return GraspScene(
        recorder, name, legend, centre, radius, camera, tuple(views), tuple(s.skipped), outside
    )


# ----------------------------------------------------------------------- framing


def _framing(
    contacts: Sequence[Contact], obj: ObjectView | None, hand: Any, q: Any
) -> tuple[FloatArray, float]:
    """Centre and radius of the bounding box of the contacts, the object and the fingertips."""
    points = [point3(c.position) for c in contacts]
    if obj is not None:
        points.extend(obj.world_points())
    if hand is not None and q is not None and len(hand.fingertips):
        # The grasp's q as analysed: outside the limits if it was grasped without checking.
        tips = hand.link_placements(q, hand.fingertips, check_limits=False)
        points.extend(T[:3, 3] for T in tips.values())
    P = np.array(points)
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, MIN_RADIUS)
    return centre, radius


def _view_direction(
    view: ArrayLike | None,
    contacts: Sequence[Contact],
    centre: FloatArray,
    radius: float,
    hand_centre: FloatArray | None,
) -> FloatArray:
    """Unit direction from the grasp centre to the camera."""
    if view is not None:
        v = np.asarray(view, dtype=float).reshape(-1)
        norm = float(np.linalg.norm(v)) if v.size == 3 else 0.0
        if not norm > 0 or not np.isfinite(norm):
            raise InvalidInputError(f"view must be a non-zero 3-vector, got {v.tolist()}")
        return v / norm
    up = np.array([0.0, 0.0, 1.0])
    approach = None  # from the hand to the grasp
    if hand_centre is not None:
        a = centre - hand_centre
        if np.linalg.norm(a) > 1e-9 * radius:
            approach = a / np.linalg.norm(a)
    P = np.array([point3(c.position) for c in contacts])
    N = np.array([point3(c.normal) for c in contacts])
    # Principal directions of the contact points (in grasp radii) and normals: look along
    # the one they spread least in, so that the contacts are seen side by side.
    _, sv, vt = np.linalg.svd(np.vstack([(P - centre) / radius, N]))
    sv = np.append(sv, np.zeros(3 - sv.size))
    if sv[1] > PLANE_RTOL * sv[0]:
        k = vt[2] if vt.shape[0] > 2 else np.cross(vt[0], vt[1])
    else:  # collinear (two opposing contacts): look across the line and the approach
        k = np.cross(vt[0], approach if approach is not None else up)
        if np.linalg.norm(k) < 1e-6:
            k = np.cross(vt[0], np.array([1.0, 0.0, 0.0]))
    k = k / np.linalg.norm(k)
    if approach is not None:
        if float(k @ approach) < 0:
            k = -k  # look from beyond the grasp: the hand stays behind it
    elif k[2] < 0:
        k = -k
    # Raise the camera a little so that depth shows (for a view from above: move it south).
    lift = up - (up @ k) * k
    if np.linalg.norm(lift) < 0.3:
        south = np.array([0.0, -1.0, 0.0])
        lift = south - (south @ k) * k
    d = k + VIEW_TILT * lift / np.linalg.norm(lift)
    return np.asarray(d / np.linalg.norm(d))
