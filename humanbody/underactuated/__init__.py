"""The underactuated model of single support (Ramírez 2012, as the paper uses it), and of the
whole stride beyond the paper.

Over single support (12–50 % of the cycle) the stance knee and ankle are passive
spring-dampers, the stance hip and the swing leg's joints step torques, and a PD on the trunk
pitch through the stance hip (an addition to the paper, on by default) keeps the trunk upright.
The step levels and the passive constants are fitted by least-squares shooting so that the
joint angles follow the reference (Winter's stride, or a trial's own single support).

The modules, in the order a fit uses them: ``config`` (joints, trunk PD, interval,
parameters), ``reference`` (the trial's state, reactions and moments), ``window`` (a trial's
single support), ``contact`` (feet, sole offsets, nominal ground), ``drives`` (the torque law),
``shooting`` (parameters → rollout → residuals), ``evaluator`` (batched or pooled Jacobians),
``metrics``, ``result`` and ``fit``. Figures are in [`humanbody.plots`][humanbody.plots];
measured results in ``docs/forward.md``.

Examples:
    >>> from humanbody.underactuated import UnderactuatedConfig
    >>> sorted(UnderactuatedConfig().joints)[:3]
    ['stance_ankle', 'stance_hip', 'stance_knee']
"""

from .config import (
    ROLES,
    SIDES,
    STRIDE_ROLES,
    PassiveElastic,
    StepActuated,
    TrunkPD,
    UnderactuatedConfig,
    UnderactuatedParams,
)
from .contact import build_contact_body, nominal_contact
from .evaluator import JacobianEvaluator
from .fit import FitOptions, default_weights, evaluate_underactuated, fit_underactuated
from .metrics import UPRIGHT_PELVIS_HEIGHT_M, compute_tracking_metrics
from .reference import state_at_cycle
from .result import UnderactuatedResult
from .shooting import ResidualWeights, ShootingProblem
from .window import TrialWindow, trial_single_support

__all__ = [
    "ROLES",
    "SIDES",
    "STRIDE_ROLES",
    "UPRIGHT_PELVIS_HEIGHT_M",
    "FitOptions",
    "JacobianEvaluator",
    "PassiveElastic",
    "ResidualWeights",
    "ShootingProblem",
    "StepActuated",
    "TrialWindow",
    "TrunkPD",
    "UnderactuatedConfig",
    "UnderactuatedParams",
    "UnderactuatedResult",
    "build_contact_body",
    "compute_tracking_metrics",
    "default_weights",
    "evaluate_underactuated",
    "fit_underactuated",
    "nominal_contact",
    "state_at_cycle",
    "trial_single_support",
]
