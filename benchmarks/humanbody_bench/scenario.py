"""The scenario every step is timed on: Winter's body dropped 2 cm onto the ground with a
0.1 m/s push, landing on both feet and rocking onto its toes (flight, heel-and-toe and
toe-only contact; both feet)."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Scenario", "batch_states", "build_scenario"]


@dataclass(frozen=True)
class Scenario:
    """The body, its initial state, contact, joint springs and step.

    Attributes:
        body: Winter's planar ``BodyModel``.
        q0: Initial configuration.
        v0: Initial velocity.
        contact: The ``ContactParams`` of every sole point.
        drives: Joint name → ``PassiveJoint`` (a spring at the starting pose).
        dt_s: Time step [s].
    """

    body: object
    q0: object
    v0: object
    contact: object
    drives: dict
    dt_s: float


def build_scenario() -> Scenario:
    """Winter's body, legs straight, feet flat, leaning at the ankles so that its centre
    of mass is over the middle of the sole points; 2 cm above the ground, pushed forward
    at 0.1 m/s, joints held by springs at that pose."""
    import numpy as np
    import pinocchio as pin
    import scipy.optimize

    from humanbody.contact.params import ContactParams
    from humanbody.dynamics.forward import PassiveJoint
    from humanbody.model.load import load_model
    from humanbody.model.subjects import winter_subject

    body = load_model(winter_subject())
    model, data = body.model, body.create_data()
    frames = [f for side in ("right", "left") for f in body.contact_frame_ids[side]]

    def pose(lean_rad: float):
        q = body.neutral()
        q[2], q[3] = math.cos(lean_rad), math.sin(lean_rad)
        for side in ("right", "left"):
            q[body.q_index(f"{side}_ankle")] = -lean_rad
        return q

    def com_ahead_m(lean_rad: float) -> float:
        q = pose(lean_rad)
        pin.centerOfMass(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        return data.com[0][0] - np.mean([data.oMf[f].translation[0] for f in frames])

    q0 = pose(scipy.optimize.brentq(com_ahead_m, -0.3, 0.3, xtol=1e-12))
    pin.framesForwardKinematics(model, data, q0)
    q0[1] += 0.02 - max(data.oMf[f].translation[1] for f in frames)
    v0 = np.zeros(model.nv)
    v0[0] = 0.1
    drives = {
        name: PassiveJoint(1500.0, 10.0, rest_angle_rad=float(q0[body.q_index(name)]))
        for name in body.sagittal_joint_names
    }
    return Scenario(body, q0, v0, ContactParams(5e4, 5e4, 300.0, 300.0), drives, 2e-4)


def batch_states(scenario: Scenario, steps: int, n: int):
    """n states (step, q, v) of the scenario's run after landing, evenly spaced in time."""
    import numpy as np

    from humanbody.dynamics.forward import simulate

    s = scenario
    result = simulate(
        s.body, s.q0, s.v0, steps * s.dt_s, s.dt_s, contact=s.contact, drives=s.drives
    )
    touching = np.flatnonzero(result.total_contact_force_N[:, 1] > 0.0)
    landed = int(touching[0]) if touching.size else 0
    # From a little after touchdown (10 % of what follows), when both feet are down.
    rows = np.linspace(landed + (steps - landed) // 10, steps, n).round().astype(int)
    return rows, result.q[rows], result.v[rows]
