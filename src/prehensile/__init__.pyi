"""The public names of prehensile and the modules that define them.

Type checkers read this stub; at run time ``__init__.py`` reads it too, and imports a module
when one of its names is first used. Add a public name here, in an import and in ``__all__``.
"""

from .closure.force import (
    BatchForceClosureResult,
    ForceClosureProblem,
    ForceClosureResult,
    NewtonSettings,
    PartialForceClosureResult,
    force_closure,
    force_closure_batch,
    partial_force_closure,
    planar_force_closure,
)
from .closure.form_closure import FormClosureResult, form_closure, partial_form_closure
from .closure.free_motion_cone import FreeMotionCone, free_motion_cone
from .errors import (
    ConfigurationError,
    ContactError,
    HandNotFoundError,
    InvalidInputError,
    MeshError,
    MJCFError,
    NameNotFoundError,
    OutputError,
    PenetrationError,
    PrehensileError,
    PrehensileWarning,
    SolverError,
    SpecError,
    URDFError,
)
from .hands.carried import CarriedContacts, carry_contacts
from .hands.catalogue import available_hands
from .hands.closing import close_hand
from .hands.contact_detection import find_contacts
from .hands.contact_options import ContactOptions
from .hands.contact_report import CloseResult, ContactReport, DetectedContact, FingerOutcome
from .hands.detector import ContactDetector
from .hands.grasp_derivatives import grasp_motion
from .hands.hand import Hand
from .hands.loading import load_hand
from .hands.objects import Box, Capsule, ConvexHull, Cylinder, GraspObject, Mesh, Sphere
from .hands.refine import refine_grasp
from .hands.refine_pose import PoseDof
from .hands.refine_result import RefineIterate, RefineResult
from .model.contact import CONTACT_MODELS, Contact, ContactModel, ContactPatch
from .model.grasp import Grasp
from .model.grasp_batch import GraspBatch
from .model.grasp_matrix import constraint_matrix, grasp_matrix
from .model.grasp_motion import GraspMotion
from .model.internal_forces import InternalForces, controllable_internal_forces
from .model.stiffness import Stiffness
from .outputs.analysis import GraspReport, analyse
from .outputs.load_analysis import LoadReport
from .outputs.snapshot import snapshot
from .quality.capacity import load_capacity
from .quality.capacity_gradient import CapacityGradient, capacity_gradient
from .quality.capacity_result import CapacityResult
from .quality.grasp_stiffness import GraspStiffness, grasp_stiffness
from .quality.grip import GripResult, optimal_grip
from .quality.grip_settings import GripSettings
from .quality.index import (
    DominantConstraint,
    QualityResult,
    QualitySettings,
    quality_index,
    sweep,
)
from .quality.index_gradient import (
    QualityGradient,
    QualityGradientBatch,
    quality_gradient,
    quality_gradient_batch,
)
from .quality.loads import Load, gravity_directions
from .quality.metrics import (
    ClassicMetrics,
    WrenchSpace,
    classic_metrics,
    isotropy_index,
    min_singular_value,
    wrench_space,
)
from .results import CertificateCheck, Result

__version__: str

__all__ = [
    "CONTACT_MODELS",
    "BatchForceClosureResult",
    "Box",
    "CapacityGradient",
    "CapacityResult",
    "Capsule",
    "CarriedContacts",
    "CertificateCheck",
    "ClassicMetrics",
    "CloseResult",
    "ConfigurationError",
    "Contact",
    "ContactDetector",
    "ContactError",
    "ContactModel",
    "ContactOptions",
    "ContactPatch",
    "ContactReport",
    "ConvexHull",
    "Cylinder",
    "DetectedContact",
    "DominantConstraint",
    "FingerOutcome",
    "ForceClosureProblem",
    "ForceClosureResult",
    "FormClosureResult",
    "FreeMotionCone",
    "Grasp",
    "GraspBatch",
    "GraspMotion",
    "GraspObject",
    "GraspReport",
    "GraspStiffness",
    "GripResult",
    "GripSettings",
    "Hand",
    "HandNotFoundError",
    "InternalForces",
    "InvalidInputError",
    "Load",
    "LoadReport",
    "MJCFError",
    "Mesh",
    "MeshError",
    "NameNotFoundError",
    "NewtonSettings",
    "OutputError",
    "PartialForceClosureResult",
    "PenetrationError",
    "PoseDof",
    "PrehensileError",
    "PrehensileWarning",
    "QualityGradient",
    "QualityGradientBatch",
    "QualityResult",
    "QualitySettings",
    "RefineIterate",
    "RefineResult",
    "Result",
    "SolverError",
    "SpecError",
    "Sphere",
    "Stiffness",
    "URDFError",
    "WrenchSpace",
    "__version__",
    "analyse",
    "available_hands",
    "capacity_gradient",
    "carry_contacts",
    "classic_metrics",
    "close_hand",
    "constraint_matrix",
    "controllable_internal_forces",
    "find_contacts",
    "force_closure",
    "force_closure_batch",
    "form_closure",
    "free_motion_cone",
    "grasp_matrix",
    "grasp_motion",
    "grasp_stiffness",
    "gravity_directions",
    "isotropy_index",
    "load_capacity",
    "load_hand",
    "min_singular_value",
    "optimal_grip",
    "partial_force_closure",
    "partial_form_closure",
    "planar_force_closure",
    "quality_gradient",
    "quality_gradient_batch",
    "quality_index",
    "refine_grasp",
    "snapshot",
    "sweep",
    "wrench_space",
]
