"""Standalone meshcat HTML snapshots of a grasp: :func:`snapshot` and :func:`grasp_scene`.

Modules: ``scene`` (the entry points, the framing), ``views`` (inputs checked), ``drawing``
(the glyphs), ``load_glyphs`` (a load and the grip under it), ``legend`` and ``recorder``
(the meshcat scene without a server; the only module importing meshcat).
"""

from .drawing import COLOURS, FORCE_LENGTH
from .recorder import SceneRecorder
from .scene import CAMERA_FOV, FRAME_MARGIN, GraspScene, grasp_scene, snapshot
from .views import ContactView, LimitViolation

__all__ = [
    "CAMERA_FOV",
    "COLOURS",
    "FORCE_LENGTH",
    "FRAME_MARGIN",
    "ContactView",
    "GraspScene",
    "LimitViolation",
    "SceneRecorder",
    "grasp_scene",
    "snapshot",
]
