"""humanbody: human gait dynamics on Pinocchio.

The data flow one way: subject → segment inertials → URDF → Pinocchio model → inverse
dynamics / contact tuning / simulation → comparison and replay. The names below are the
public API; each lives in a module named after its concept.

They are imported on first use (PEP 562's module ``__getattr__``), so that
``import humanbody`` and the command line's ``--help`` do not load Pinocchio, SciPy,
yourdfpy, Numba, matplotlib or meshcat until something needs them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what static tools see; at run time the names load on first use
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

#: Public name → the module (relative to the package) that defines it.
_EXPORTS = {
    "BodySegments": "anthropometry",
    "FootGeometry": "anthropometry",
    "SegmentInertia": "anthropometry",
    "Subject": "anthropometry",
    "compute_body_segments": "anthropometry",
    "compute_segment_inertia": "anthropometry",
    "equivalent_ellipsoid": "anthropometry",
    "simulate_batch": "batch",
    "winter_reference": "compare",
    "ContactParams": "contact",
    "compute_contact_forces": "contact",
    "DataError": "exceptions",
    "FitError": "exceptions",
    "HumanbodyError": "exceptions",
    "InputError": "exceptions",
    "ModelError": "exceptions",
    "ReplayError": "exceptions",
    "SimulationError": "exceptions",
    "ContactFit": "fit",
    "fit_contact": "fit",
    "ConstantTorque": "forward",
    "PDTorque": "forward",
    "PassiveJoint": "forward",
    "SimulationResult": "forward",
    "StepTorque": "forward",
    "forward_dynamics": "forward",
    "simulate": "forward",
    "build_segment_frame": "frames",
    "relative_rotation_from_landmarks": "frames",
    "solve_wahba": "frames",
    "WinterGait": "gait",
    "load_winter": "gait",
    "InverseDynamicsResult": "inverse",
    "inverse_dynamics": "inverse",
    "load_opensim_trial": "io.opensim_trial",
    "load_winter_trial": "io.winter",
    "BodyModel": "model",
    "load_model": "model",
    "dumas_mean_subject": "subjects",
    "winter_subject": "subjects",
    "Trajectory": "trajectory",
    "winter_stride_trajectory": "trajectory",
    "FootEvents": "trial",
    "FootPose": "trial",
    "FootReaction": "trial",
    "Trial": "trial",
    "detect_foot_events": "trial",
    "run_trial_inverse": "trial_analysis",
    "tune_trial_contact": "trial_analysis",
    "UnderactuatedConfig": "underactuated",
    "UnderactuatedResult": "underactuated",
    "fit_underactuated": "underactuated",
    "build_urdf": "urdf",
    "write_urdf": "urdf",
}


def __getattr__(name: str) -> object:
    """Import a public name's module on first use and cache the name here."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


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
