"""Replays of the package's results and data: motions with each foot's ground reaction.

Each function returns a [`ReplayTrajectory`][humanbody.replay.trajectory.ReplayTrajectory]
with ``contact_force_N`` and ``cop_m``, ready for
[`write_replay_html`][humanbody.replay.html.write_replay_html] or
[`serve_replay`][humanbody.replay.server.serve_replay]:

* [`replay_from_simulation`][humanbody.replay.sources.replay_from_simulation]: a forward
  simulation, its sole points' forces summed per foot;
* [`replay_from_inverse`][humanbody.replay.sources.replay_from_inverse]: a motion with the
  reactions an inverse-dynamics result applied (measured or from the contact model);
* [`replay_from_trial`][humanbody.replay.sources.replay_from_trial]: a recorded trial (an
  OpenSim one, Winter's stride) with its measured reactions, on its own body;
* [`replay_from_scaled_winter_stride`][humanbody.replay.sources.replay_from_scaled_winter_stride]:
  Winter's stride carried over to any planar body, its feet kept on the ground.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import InputError
from ..model.load import BodyModel
from ..model.urdf import SIDES
from .trajectory import ReplayTrajectory

if TYPE_CHECKING:
    from ..trial.record import Trial

__all__ = [
    "replay_from_inverse",
    "replay_from_scaled_winter_stride",
    "replay_from_simulation",
    "replay_from_trial",
]

# Feet in the order of a replay's (n, 2, 3) force and centre-of-pressure arrays.
_FEET = ("right", "left")


def replay_from_simulation(body_model: BodyModel, simulation: object) -> ReplayTrajectory:
    """A replay of a [`SimulationResult`][humanbody.dynamics.results.SimulationResult], with
    each foot's ground reaction drawn at its centre of pressure.

    Args:
        body_model: The body the simulation ran on (its contact frames are the points the
            forces act on, e.g. the sole points moved by the tuned offsets).
        simulation: ``time_s``, ``q``, ``contact_force_N`` (n, 4·k, 2) and
            ``contact_sides`` (k side names) as
            [`simulate`][humanbody.dynamics.forward.simulate] returns.

    Returns:
        The motion with ``contact_force_N`` and ``cop_m`` per foot (right, left); a foot
        without contact points or without load carries zero force at its heel.

    Examples:
        >>> from types import SimpleNamespace
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> forces = np.zeros((1, 4, 2))
        >>> forces[0, :, 1] = 100.0  # 100 N up on each right sole point
        >>> sim = SimpleNamespace(time_s=np.zeros(1), q=body.neutral()[None],
        ...                       contact_force_N=forces, contact_sides=("right",))
        >>> replay_from_simulation(body, sim).contact_force_N[0].tolist()
        [[0.0, 400.0, 0.0], [0.0, 0.0, 0.0]]
    """
    time_s = np.asarray(simulation.time_s)  # type: ignore[attr-defined]
    q = np.asarray(simulation.q)  # type: ignore[attr-defined]
    point_force = np.asarray(simulation.contact_force_N)  # type: ignore[attr-defined]
    sides = tuple(simulation.contact_sides)  # type: ignore[attr-defined]
    model, data = body_model.model, body_model.create_data()
    n = time_s.shape[0]
    force = np.zeros((n, 2, 3))
    cop = np.zeros((n, 2, 3))
    for k in range(n):
        pin.forwardKinematics(model, data, q[k])
        pin.updateFramePlacements(model, data)
        for group, side in enumerate(sides):
            foot = _FEET.index(side)
            ids = body_model.contact_frame_ids[side]
            points = np.array([data.oMf[i].translation for i in ids])
            f = point_force[k, 4 * group : 4 * group + 4]
            total_y = f[:, 1].sum()
            force[k, foot, :2] = f.sum(axis=0)
            # The centre of pressure on the sole line: the points weighted by their normal
            # load; an unloaded foot keeps its arrow (of zero length) at the heel.
            weights = f[:, 1] / total_y if total_y > 1e-9 else np.eye(4)[0]
            cop[k, foot] = weights @ points
    return ReplayTrajectory(time_s, q, force, cop)


def replay_from_inverse(
    body_model: BodyModel, trajectory: object, result: object
) -> ReplayTrajectory:
    """A motion with the ground reactions of an inverse-dynamics result
    ([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics]: measured or from the
    contact model), each drawn at its centre of pressure on the ground (y = 0, or the
    contact's ground height).

    Works for a cycle (Winter's stride) and for any trial (no cycle assumed): each foot and
    sample on its own, an arrow where that foot's vertical reaction is positive (both in
    double support), a zero one at the foot's heel where it is not.

    Args:
        body_model: The body.
        trajectory: The motion the result was computed on (``time_s``, ``q``).
        result: ``grf_in_world_N`` and ``cop_x_m`` per side (``"right"``, ``"left"``).

    Raises:
        InputError: The result's samples are not the trajectory's.
    """
    time_s = np.asarray(trajectory.time_s)  # type: ignore[attr-defined]
    q = np.asarray(trajectory.q)  # type: ignore[attr-defined]
    contact = getattr(result, "contact", None)
    ground_y = contact.ground_height_m if contact is not None else 0.0
    n = time_s.shape[0]
    for side in SIDES:
        rows = (
            np.shape(result.grf_in_world_N[side])[0],  # type: ignore[attr-defined]
            np.shape(result.cop_x_m[side])[0],  # type: ignore[attr-defined]
        )
        if rows != (n, n):
            raise InputError(
                f"result has {rows[0]} {side} reactions and {rows[1]} centres of pressure,"
                f" the trajectory {n} samples: pass the motion the result was computed on"
            )
    force, cop = np.zeros((n, 2, 3)), np.zeros((n, 2, 3))
    model, data = body_model.model, body_model.create_data()
    for k in range(n):
        pin.framesForwardKinematics(model, data, q[k])
        for foot, side in enumerate(_FEET):
            grf = np.asarray(result.grf_in_world_N[side][k])  # type: ignore[attr-defined]
            x = float(result.cop_x_m[side][k])  # type: ignore[attr-defined]
            heel = data.oMf[body_model.contact_frame_ids[side][0]].translation
            if grf[1] > 0.0 and np.isfinite(x):
                force[k, foot, :2] = grf
                cop[k, foot] = (x, ground_y, heel[2])
            else:  # no load: a zero arrow at the heel
                cop[k, foot] = heel
    return ReplayTrajectory(time_s, q, force, cop)


def replay_from_trial(body_model: BodyModel, trial: Trial) -> ReplayTrajectory:
    """A recorded trial with its measured ground reactions, on its own body.

    Each foot's measured reaction where
    [`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics] applies it (relative to
    the model's foot as it was to the measured one, the left foot on its own motion, no
    cycle assumed), drawn at its centre of pressure by
    [`replay_from_inverse`][humanbody.replay.sources.replay_from_inverse]: an arrow per loaded
    foot, none on an unloaded one.

    Args:
        body_model: The trial's planar model, ``load_model(trial.subject)``.
        trial: An OpenSim trial
            ([`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]), Winter's
            stride ([`load_winter_trial`][humanbody.io.winter.load_winter_trial]: it fits
            Winter's body only, whose pelvis follows his hip marker) or any other
            [`Trial`][humanbody.trial.record.Trial].

    Returns:
        The trial's samples, with each foot's reaction where it is loaded.

    Raises:
        InputError: The model is not planar or does not fit the trial.
    """
    from ..dynamics.inverse import inverse_dynamics

    result = inverse_dynamics(
        body_model, trial.trajectory, measured_grf=trial, left_foot="model", periodic=False
    )
    return replay_from_inverse(body_model, trial.trajectory, result)


def _sole_points_m(body_model: BodyModel, q: np.ndarray) -> np.ndarray:
    """World positions of every sole point, shape (n, 2, 4, 3): sample, foot (right, left),
    point (heel → toe)."""
    model, data = body_model.model, body_model.create_data()
    points = np.empty((q.shape[0], 2, 4, 3))
    for k in range(q.shape[0]):
        pin.framesForwardKinematics(model, data, q[k])
        for foot, side in enumerate(_FEET):
            for p, frame in enumerate(body_model.contact_frame_ids[side]):
                points[k, foot, p] = data.oMf[frame].translation
    return points


def _hip_height_m(body_model: BodyModel) -> float:
    """Height of the hip joint above the lowest sole point, standing (neutral posture) [m]."""
    model, data = body_model.model, body_model.create_data()
    pin.framesForwardKinematics(model, data, body_model.neutral())
    hip = data.oMi[body_model.joint_id("right_hip")].translation[1]
    return float(hip - _sole_points_m(body_model, body_model.neutral()[None])[..., 1].min())


def replay_from_scaled_winter_stride(body_model: BodyModel) -> ReplayTrajectory:
    """Winter's stride carried over to any planar body, its feet on the ground.

    Winter measured one subject; this puts his stride on another body (a Dumas subject, a
    trial's), for a replay that walks:

    * **joint angles and pelvis pitch**: Winter's, as
      [`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory] computes
      them on this body;
    * **pelvis forward**: Winter's hip path scaled by the ratio ``k`` of this body's standing
      hip height to his, so that with the same angles a stance foot moves over the ground no
      more than his does (the body walks ``k`` times his speed, at his cadence);
    * **pelvis height**: at every sample, the lowest sole point on the ground (y = 0);
      walking has no flight phase, and a chain of fixed lengths does not keep even Winter's
      own feet on his floor (his lowest sole point rises up to 4 cm);
    * **ground reactions**: Winter's measured ones, as
      [`replay_from_trial`][humanbody.replay.sources.replay_from_trial] draws them on his
      body, scaled by the ratio of the body masses, each at the same fraction of the way
      from its foot's heel point to its toe point as on his body.

    The result is no measurement of this body: it is Winter's walk in proportion. On Winter's
    body (``k`` = 1) it is his recorded stride's replay with the pelvis height adjusted.

    Args:
        body_model: A planar model (`humanbody.load_model` with ``base="planar"``).

    Returns:
        70 samples at 69.9 Hz, with each foot's reaction where it is loaded (a zero arrow at
        its heel elsewhere).

    Raises:
        InputError: The model is not planar.
    """
    from ..io.winter import load_winter_trial, winter_stride_trajectory
    from ..model.load import load_model
    from ..model.subjects import winter_subject

    if not isinstance(body_model, BodyModel) or body_model.base != "planar":
        raise InputError("body_model must be a planar humanbody BodyModel (load_model(subject))")
    winter_body = load_model(winter_subject())
    recorded = replay_from_trial(winter_body, load_winter_trial(winter_body))
    stride = winter_stride_trajectory(body_model)
    scale = _hip_height_m(body_model) / _hip_height_m(winter_body)
    q = np.array(stride.q)
    # winter_stride_trajectory hangs this body's pelvis from Winter's hip: scale that path.
    data = body_model.create_data()
    hip_id = body_model.joint_id("right_hip")
    for k in range(q.shape[0]):
        pin.forwardKinematics(body_model.model, data, q[k])
        q[k, 0] += (scale - 1.0) * data.oMi[hip_id].translation[0]
    soles = _sole_points_m(body_model, q)
    lowest_m = soles[..., 1].min(axis=(1, 2))
    q[:, 1] -= lowest_m
    soles[..., 1] -= lowest_m[:, None, None]
    winter_soles = _sole_points_m(winter_body, recorded.q)
    mass_ratio = body_model.body_mass_kg / winter_body.body_mass_kg
    force = mass_ratio * recorded.contact_force_N
    cop = soles[:, :, 0].copy()  # every foot's heel; the loaded ones' centres below
    for foot in range(len(_FEET)):
        on = recorded.contact_force_N[:, foot, 1] > 0.0
        heel_x, toe_x = winter_soles[on, foot, 0, 0], winter_soles[on, foot, -1, 0]
        along = (recorded.cop_m[on, foot, 0] - heel_x) / (toe_x - heel_x)
        heel, toe = soles[on, foot, 0], soles[on, foot, -1]
        cop[on, foot, 0] = heel[:, 0] + along * (toe[:, 0] - heel[:, 0])
        cop[on, foot, 1] = 0.0
    return ReplayTrajectory(stride.time_s, q, force, cop)
