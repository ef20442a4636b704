"""prehensile: exact closure analysis of robotic grasps (Bicchi, IJRR 1995) on URDF hands."""

from .contact import CONTACT_MODELS, Contact, ContactModel
from .errors import (
    ConfigurationError,
    ContactError,
    HandNotFoundError,
    InvalidInputError,
    NameNotFoundError,
    PrehensileError,
    SolverError,
    SpecError,
    URDFError,
)
from .form_closure import (
    FormClosureResult,
    FreeMotionCone,
    form_closure,
    free_motion_cone,
    partial_form_closure,
)
from .grasp import Grasp
from .grasp_matrix import constraint_matrix, grasp_matrix
from .hand import Hand, load_hand
from .internal_forces import InternalForces, Stiffness, controllable_internal_forces
from .robots import available_hands

__version__ = "0.1.0"

__all__ = [
    "CONTACT_MODELS",
    "ConfigurationError",
    "Contact",
    "ContactError",
    "ContactModel",
    "FormClosureResult",
    "FreeMotionCone",
    "Grasp",
    "Hand",
    "HandNotFoundError",
    "InternalForces",
    "InvalidInputError",
    "NameNotFoundError",
    "PrehensileError",
    "SolverError",
    "SpecError",
    "Stiffness",
    "URDFError",
    "__version__",
    "available_hands",
    "constraint_matrix",
    "controllable_internal_forces",
    "form_closure",
    "free_motion_cone",
    "grasp_matrix",
    "load_hand",
    "partial_form_closure",
]
