"""humanbody: human gait dynamics on Pinocchio.

The data flow one way: subject → segment inertials → URDF → Pinocchio model → inverse
dynamics / contact tuning / simulation → comparison and replay. The names below are the
public API; each lives in a module named after its concept.
"""

from .anthropometry import (
    BodySegments,
    FootGeometry,
    SegmentInertia,
    Subject,
    compute_body_segments,
    compute_segment_inertia,
    equivalent_ellipsoid,
)
from .batch import simulate_batch
from .compare import winter_reference
from .contact import ContactParams, compute_contact_forces
from .exceptions import (
    DataError,
    FitError,
    HumanbodyError,
    InputError,
    ModelError,
    ReplayError,
    SimulationError,
)
from .fit import ContactFit, fit_contact
from .forward import (
    ConstantTorque,
    PassiveJoint,
    PDTorque,
    SimulationResult,
    StepTorque,
    forward_dynamics,
    simulate,
)
from .frames import build_segment_frame, relative_rotation_from_landmarks, solve_wahba
from .gait import WinterGait, load_winter
from .inverse import InverseDynamicsResult, inverse_dynamics
from .io.opensim_trial import load_opensim_trial
from .io.winter import load_winter_trial
from .model import BodyModel, load_model
from .subjects import dumas_mean_subject, winter_subject
from .trajectory import Trajectory, winter_stride_trajectory
from .trial import FootEvents, FootPose, FootReaction, Trial, detect_foot_events
from .trial_analysis import run_trial_inverse, tune_trial_contact
from .underactuated import UnderactuatedConfig, UnderactuatedResult, fit_underactuated
from .urdf import build_urdf, write_urdf

__version__ = "0.1.0"

__all__ = [
    "BodyModel",
    "BodySegments",
    "ConstantTorque",
    "ContactFit",
    "ContactParams",
    "DataError",
    "FitError",
    "FootEvents",
    "FootGeometry",
    "FootPose",
    "FootReaction",
    "HumanbodyError",
    "InputError",
    "InverseDynamicsResult",
    "ModelError",
    "PDTorque",
    "PassiveJoint",
    "ReplayError",
    "SegmentInertia",
    "SimulationError",
    "SimulationResult",
    "StepTorque",
    "Subject",
    "Trajectory",
    "Trial",
    "UnderactuatedConfig",
    "UnderactuatedResult",
    "WinterGait",
    "__version__",
    "build_segment_frame",
    "build_urdf",
    "compute_body_segments",
    "compute_contact_forces",
    "compute_segment_inertia",
    "detect_foot_events",
    "dumas_mean_subject",
    "equivalent_ellipsoid",
    "fit_contact",
    "fit_underactuated",
    "forward_dynamics",
    "inverse_dynamics",
    "load_model",
    "load_opensim_trial",
    "load_winter",
    "load_winter_trial",
    "relative_rotation_from_landmarks",
    "run_trial_inverse",
    "simulate",
    "simulate_batch",
    "solve_wahba",
    "tune_trial_contact",
    "winter_reference",
    "winter_stride_trajectory",
    "winter_subject",
    "write_urdf",
]
