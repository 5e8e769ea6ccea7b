"""The contact law restated independently of humanbody.contact.law, for the cross-tests.

Two forms, written from the law's module docstring and not from its code: a trajectory
vectorised over points with NumPy (the touchdown anchors and the friction law's slipping
anchor frame by frame), and one step of a simulation
in plain Python floats. The package's compiled statement must agree with both to the last
bit: the products are the same IEEE operations in the same order, and the power law's
δ₀·(δ/δ₀)ⁿ is libm's ``pow`` here (Python's ``**`` on floats) as it is in compiled code.
"""

from __future__ import annotations

import math

import numpy as np

from humanbody.contact.forces import ContactForces
from humanbody.contact.params import ContactParams


def touchdown_anchors(x: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """x at the first frame of the current contact interval (0 outside contact)."""
    anchor = np.zeros_like(x)
    for k in range(x.shape[0]):
        touchdown = in_contact[k] & (~in_contact[k - 1] if k else True)
        anchor[k] = np.where(touchdown, x[k], np.where(in_contact[k], anchor[k - 1], 0.0))
    return anchor


def reference_contact_forces(
    position_m: np.ndarray, velocity_m_s: np.ndarray, params: ContactParams
) -> ContactForces:
    """The law along a trajectory (n_frames, n_points, 2), every point out of contact first."""
    x, y = position_m[..., 0], position_m[..., 1]
    vx, vy = velocity_m_s[..., 0], velocity_m_s[..., 1]
    y_g, clamp, mu = params.ground_height_m, params.clamp_adhesion, params.friction_coefficient
    in_contact = y < y_g
    n, depth_0 = params.vertical_exponent, params.reference_depth_m
    if n == 1.0:
        spring = -params.K_y_N_per_m * (y - y_g)
    else:
        # libm's pow, element by element (numpy's vectorised power may differ by an ulp).
        ratio = (y_g - y[in_contact]) / depth_0
        powered = np.zeros_like(y)
        powered[in_contact] = [r**n for r in ratio.tolist()]
        spring = (params.K_y_N_per_m * depth_0) * powered
    f_y = np.where(in_contact, spring - params.D_y_Ns_per_m * vy, 0.0)
    unloaded = f_y < 0.0
    if clamp:
        f_y = np.where(unloaded, 0.0, f_y)
    slipping = np.zeros_like(in_contact)
    if mu is None:
        anchor = touchdown_anchors(x, in_contact)
        f_x = -params.K_x_N_per_m * (x - anchor) - params.D_x_Ns_per_m * vx
        f_x = np.where(in_contact & ~(clamp & unloaded), f_x, 0.0)
    else:
        anchor, f_x, slipping = _slipping_anchor(
            x, params.D_x_Ns_per_m * vx, mu * np.maximum(f_y, 0.0), in_contact, params
        )
    return ContactForces(np.stack([f_x, f_y], axis=-1), in_contact, anchor, unloaded, slipping)


def _slipping_anchor(x, damping_N, limit_N, in_contact, params):
    """The friction-limited anchor, point by point in time order (plain Python)."""
    anchor, f_x = np.zeros_like(x), np.zeros_like(x)
    slipping = np.zeros(x.shape, dtype=bool)
    k_x = params.K_x_N_per_m
    n_frames, n_points = x.shape
    for i in range(n_points):
        held = 0.0
        for k in range(n_frames):
            if not in_contact[k, i]:
                continue
            if k == 0 or not in_contact[k - 1, i]:  # touchdown
                held = float(x[k, i])
            trial = -k_x * (float(x[k, i]) - held) - float(damping_N[k, i])
            limit = float(limit_N[k, i])
            if abs(trial) > limit:
                trial = math.copysign(limit, trial)
                held = float(x[k, i]) + trial / k_x
                slipping[k, i] = True
            anchor[k, i], f_x[k, i] = held, trial
    return anchor, f_x, slipping


def reference_step(points, anchors, in_contact, params: ContactParams) -> list[tuple]:
    """One step at ``points`` [(x, y, ẋ, ẏ), ...]; updates ``anchors`` and ``in_contact``."""
    k_x, k_y = params.K_x_N_per_m, params.K_y_N_per_m
    d_x, d_y = params.D_x_Ns_per_m, params.D_y_Ns_per_m
    y_g, clamp, mu = params.ground_height_m, params.clamp_adhesion, params.friction_coefficient
    n, depth_0 = params.vertical_exponent, params.reference_depth_m
    forces = []
    for i, (x, y, vx, vy) in enumerate(points):
        if not y < y_g:
            anchors[i], in_contact[i] = 0.0, False
            forces.append((0.0, 0.0))
            continue
        if not in_contact[i]:
            anchors[i], in_contact[i] = x, True
        if n != 1.0:
            f_y = k_y * depth_0 * ((y_g - y) / depth_0) ** n - d_y * vy
        else:
            f_y = -k_y * (y - y_g) - d_y * vy
        unloaded = f_y < 0.0
        if clamp and unloaded:
            f_y = 0.0
        f_x = -k_x * (x - anchors[i]) - d_x * vx
        if mu is not None:
            limit = mu * max(f_y, 0.0)
            if abs(f_x) > limit:
                f_x = math.copysign(limit, f_x)
                anchors[i] = x + f_x / k_x
        elif clamp and unloaded:
            f_x = 0.0
        forces.append((f_x, f_y))
    return forces
