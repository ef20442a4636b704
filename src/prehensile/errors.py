"""Exceptions raised by prehensile.

Every error the library raises on bad input subclasses :class:`PrehensileError`, so a caller
can catch one type. Each message names the culprit (the contact, the joint, the file and the
element) and, where it can, says how to fix it.
"""

from __future__ import annotations


class PrehensileError(Exception):
    """Base class of every exception raised by prehensile."""


class InvalidInputError(PrehensileError, ValueError):
    """An argument has the wrong shape, a non-finite value or an impossible value."""


class ContactError(InvalidInputError):
    """A contact is malformed: zero or non-finite normal, negative friction, unknown model."""


class ConfigurationError(InvalidInputError):
    """A joint configuration ``q`` has the wrong length, a NaN, or leaves the joint limits."""


class HandNotFoundError(PrehensileError, LookupError):
    """A hand name is neither bundled, nor in example-robot-data, nor an existing URDF path."""

    def __init__(self, name: str, known: list[str]) -> None:
        self.name = name
        self.known = known
        super().__init__(
            f'"{name}" is not a bundled hand, an example-robot-data hand or a URDF file; '
            f"known hands: {', '.join(known)}"
        )


class URDFError(PrehensileError):
    """A URDF file is missing, malformed, or refers to something that does not exist."""

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class MJCFError(URDFError):
    """An MJCF file is malformed or uses a construct prehensile does not translate.

    The message names the file and the element (its name and line): a ball or free joint
    inside the hand, a closed kinematic loop (``<equality><connect>``), a nonlinear coupling, an
    ellipsoid, an ``<include>`` whose file is missing, ... A URDFError, as both are robot
    descriptions that cannot be loaded.
    """


class NameNotFoundError(InvalidInputError, LookupError):
    """A link, frame or joint name is not part of the hand."""

    def __init__(self, kind: str, name: str, known: list[str], where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.known = known
        place = f" of {where}" if where else ""
        shown = ", ".join(known[:40]) + (", ..." if len(known) > 40 else "")
        super().__init__(f'"{name}" is not a {kind} name{place}; known {kind}s: {shown}')


class SolverError(PrehensileError, RuntimeError):
    """A numerical solver failed in a way that leaves the answer undecided."""


class SpecError(InvalidInputError):
    """A grasp file (YAML or JSON) is malformed; the message names the file and field path."""


class MeshError(InvalidInputError):
    """A mesh file is missing, unreadable or holds no triangles; the message names the file."""

    def __init__(self, path: object, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class OutputError(InvalidInputError):
    """An output path is refused or cannot be written; the message names the option and path.

    Refused: one of the command's inputs, a directory, a device node, a FIFO, a socket, a
    link loop, a missing or unwritable folder (see :mod:`prehensile.outputs.files`).
    """


class PrehensileWarning(UserWarning):
    """Input prehensile accepts but reads in a documented way the user may not expect.

    For example a ``<mimic>`` on a fixed joint (ignored, as Pinocchio and ROS do), or mimic
    limits that contradict the leader's range (see :func:`prehensile.load_hand`).
    Filter them with ``warnings.simplefilter("ignore", prehensile.PrehensileWarning)``.
    """


class PenetrationError(InvalidInputError):
    """The hand penetrates the object where it must not, e.g. at the pose a close starts from."""

    def __init__(self, link: str, depth: float, where: str = "") -> None:
        self.link = link
        self.depth = depth
        place = f" {where}" if where else ""
        super().__init__(
            f'link "{link}" penetrates the object by {depth:.3g} m{place}; move the object or '
            "open the hand so that they are apart"
        )
