"""The exact derivative of the path-corrected tuning's residual with respect to the path's
correction and the sole points' depths, for fixed contact sets.

The residual r = A(g(z))·kd(z) − b of
[`fit_path_correction`][humanbody.tuning.path_correction.fit_path_correction] is a chain:
the search variables z move each foot's contact motion (linearly, through the B-spline
basis) and the sole points' depths; the motion moves the points' geometry g (their
regressors ax, bx, ay, by and where they act, px, py,
[`ContactFitProblem.geometry`][humanbody.tuning.problem.ContactFitProblem.geometry]); the
geometry moves the rows A, bilinear in the regressors and the points
([`point_rows`][humanbody.tuning.problem.ContactFitProblem.point_rows]); and A moves the
non-negative least squares' kd. Held fixed, as in any derivative of a piecewise-smooth
function on one of its pieces: which points touch the floor and their touchdown samples (the
spring's anchor x₀ is the point's x at its touchdown sample, which moves with z: the anchor
term), which points carry force (the clamp's loaded set) and kd's support (its clamped
components stay at 0).

[`geometry_tangent`][humanbody.tuning.path_jacobian.geometry_tangent] is g's derivative
along given directions of the motion and the points;
[`projection_tangent`][humanbody.tuning.path_jacobian.projection_tangent] the variable
projection's: on kd's support F, kd_F = A_F⁺·b and (Golub and Pereyra, 1973)

    dr = P⊥·dA_F·kd_F − (A_F⁺)ᵀ·dA_Fᵀ·r,    P⊥ = I − A_F·A_F⁺,

the full derivative (not Kaufman's approximation, which drops the second term: that term
is as large as the first where the residual is not small, as here).

Examples:
    >>> a = np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    >>> b = np.array([1.0, 1.0, 3.0])
    >>> kd = np.linalg.lstsq(a, b, rcond=None)[0]
    >>> da = np.zeros((1, 3, 2))
    >>> da[0, 2, 0] = 1.0  # one entry of A moves
    >>> exact = projection_tangent(a, kd, a @ kd - b, da)[0]
    >>> h = 1e-6
    >>> def r(t):
    ...     m = a + t * da[0]
    ...     return m @ np.linalg.lstsq(m, b, rcond=None)[0] - b
    >>> bool(np.allclose(exact, (r(h) - r(-h)) / (2 * h), atol=1e-8))
    True
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..dynamics.stride_kinematics import FOOT_SIDES
from .problem import ContactFitProblem, _foot_points

__all__ = ["geometry_tangent", "projection_tangent", "rows_tangent"]


def geometry_tangent(
    problem: ContactFitProblem,
    local: np.ndarray,
    contact: Mapping[str, tuple],
    left_applied: tuple,
    d_contact: Mapping[str, tuple],
    d_left_applied: tuple,
    d_local_y: np.ndarray | None = None,
) -> dict:
    """The derivative of ``problem.geometry(local, contact, left_applied)`` along V
    directions, touching sets and touchdown samples held fixed.

    Args:
        problem: The tuning problem.
        local: The sole points in the foot SCS [m], (P, 2) or (1, P, 2).
        contact: The feet's contact motion (``problem.contact``'s layout, (1, n, 1) or (n, 1)
            arrays).
        left_applied: The left foot's applied motion (``problem.left_applied``'s layout).
        d_contact: Per foot, the directions' changes of its contact motion: the origin's x,
            y [m], the pitch [rad], the origin's velocity x, y [m/s] and the angular velocity
            [rad/s], each (V, n, 1).
        d_left_applied: The changes of the left foot's applied origin x, y [m] and pitch
            [rad] on the fit samples, each (V, n_rows, 1).
        d_local_y: The changes of the points' y in the foot SCS [m], (V, P); default none.

    Returns:
        Per foot the changes of ``ax``, ``bx``, ``ay``, ``by``, ``px``, ``py``, each
        (V, n_rows, P) (zero outside the touching sets where ``point_rows`` masks them).

    Examples:
        >>> from humanbody import load_model, load_winter, winter_reference, winter_subject
        >>> from humanbody import winter_stride_trajectory
        >>> from humanbody.dynamics.stride_kinematics import compute_stride_kinematics
        >>> from humanbody.tuning.problem import JOINTS
        >>> gait, body = load_winter(), load_model(winter_subject())
        >>> stride = winter_stride_trajectory(body, gait)
        >>> kin = compute_stride_kinematics(body, stride, left_foot="shifted_right")
        >>> tau = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
        >>> problem = ContactFitProblem(kin, winter_reference(gait, stride), tau, 0.5, 0.5)
        >>> local = problem.nominal + [0.0, -0.035]
        >>> n, n_rows = problem.contact["right"][0].shape[0], int(problem.rows.sum())
        >>> shift_y = np.ones((1, n, 1))  # both feet 1 m up: every depth falls by 1
        >>> zero, zero_rows = np.zeros_like(shift_y), np.zeros((1, n_rows, 1))
        >>> moved = {s: (zero, shift_y, zero, zero, zero, zero) for s in ("right", "left")}
        >>> d = geometry_tangent(
        ...     problem, local, problem.contact, problem.left_applied, moved,
        ...     (zero_rows, np.ones((1, n_rows, 1)), zero_rows),
        ... )
        >>> float(d["right"]["ay"].min()), float(d["right"]["ay"].max())
        (-1.0, -1.0)

        The rows' derivative along the geometry itself: A at the geometry scaled by t is
        quadratic in t, so its difference between t = 1.5 and 0.5 is exact.

        >>> geo = problem.geometry(local[None])
        >>> touching = {s: geo[s]["touching"] for s in ("right", "left")}
        >>> def rows(t):
        ...     keys = ("ax", "bx", "ay", "by", "px", "py")
        ...     g = {s: {k: t * geo[s][k] for k in keys} for s in geo}
        ...     return problem.point_rows(g, touching, summed=True)
        >>> d_a = rows_tangent(problem, geo, geo, touching)
        >>> bool(np.allclose(d_a, rows(1.5) - rows(0.5), rtol=1e-12, atol=0.0))
        True
    """
    local = np.asarray(local, dtype=float)
    lx, ly = local[..., None, :, 0], local[..., None, :, 1]
    d_ly = 0.0 if d_local_y is None else d_local_y[:, None, :]
    fit = problem.n_warmup + np.flatnonzero(problem.rows)
    n, depth_0 = problem.vertical_exponent, problem.reference_depth_m
    out = {}
    for side in FOOT_SIDES:
        cos, sin, omega = contact[side][2], contact[side][3], contact[side][6]
        dx, dy, _, y, _, start = _foot_points(contact[side], lx, ly)
        d_ox, d_oy, d_pitch, d_vox, d_voy, d_omega = d_contact[side]
        # The lever (dx, dy) turns with the pitch and follows the points' depth.
        d_dx = -dy * d_pitch - sin * d_ly
        d_dy = dx * d_pitch + cos * d_ly
        d_x, d_y = d_ox + d_dx, d_oy + d_dy
        shape = np.broadcast_shapes(d_x.shape, start.shape)
        # The anchor is x at the touchdown sample: it moves with that sample's x.
        d_anchor = np.take_along_axis(
            np.broadcast_to(d_x, shape), np.broadcast_to(start, shape), axis=-2
        )
        if n == 1.0:
            d_ay = -d_y[..., fit, :]
        else:  # δ₀·(δ/δ₀)ⁿ with δ = −y: n·(δ/δ₀)ⁿ⁻¹·dδ where touching (δ > 0)
            depth = np.maximum(-y[..., fit, :], 0.0)
            inside = np.where(depth > 0.0, depth, depth_0)  # no 0 to a negative power
            slope = np.where(depth > 0.0, n * (inside / depth_0) ** (n - 1.0), 0.0)
            d_ay = -slope * d_y[..., fit, :]
        out[side] = {
            "ax": -(d_x - d_anchor)[..., fit, :],
            "bx": -(d_vox - d_omega * dy - omega * d_dy)[..., fit, :],
            "ay": d_ay,
            "by": -(d_voy + d_omega * dx + omega * d_dx)[..., fit, :],
            "px": d_x[..., fit, :],
            "py": d_y[..., fit, :],
        }
    cos, sin = left_applied[2:]
    d_ox, d_oy, d_pitch = d_left_applied
    dx, dy = cos * lx - sin * ly, sin * lx + cos * ly
    out["left"]["px"] = d_ox - dy * d_pitch - sin * d_ly
    out["left"]["py"] = d_oy + dx * d_pitch + cos * d_ly
    return out


def rows_tangent(
    problem: ContactFitProblem, geo: dict, d_geo: dict, active: Mapping[str, np.ndarray]
) -> np.ndarray:
    """The derivative of the summed rows A = ``problem.point_rows(geo, active, summed=True)``
    along V directions of the geometry (``geometry_tangent``'s output), the points that
    carry force held fixed: the rows of the regressors' change at the points, plus those
    of the points' change with the regressors (``point_rows`` is bilinear).

    Args:
        problem: The tuning problem.
        geo: The geometry of one candidate (arrays (1, n_rows, P)).
        d_geo: Its changes along V directions (arrays (V, n_rows, P)).
        active: The points that carry force, per foot (1, n_rows, P) or (n_rows, P) bool.

    Returns:
        dA, (V, n_rows, 4).

    Examples:
        The rule on a toy row a·(p − w·o), bilinear in a and (w, p) (the chain on Winter's
        stride runs in `geometry_tangent`'s example):

        >>> row = lambda a, w, p: a * (p - w * 0.3)
        >>> a, p, da, dp = 2.0, 1.0, 0.5, -0.25
        >>> h = 1e-6
        >>> central = (row(a + h * da, 1, p + h * dp) - row(a - h * da, 1, p - h * dp)) / (2 * h)
        >>> round(row(da, 1, p) + row(a, 0, dp), 9), round(central, 9)
        (-0.15, -0.15)
    """
    count = next(iter(d_geo.values()))["ax"].shape[0]
    spread = {}
    for side in FOOT_SIDES:
        g, d = geo[side], d_geo[side]
        shape = (count, *g["ax"].shape[-2:])
        at = {k: np.broadcast_to(g[k], shape) for k in ("ax", "bx", "ay", "by", "px", "py")}
        change = {k: np.broadcast_to(d[k], shape) for k in at}
        regressors, points = ("ax", "bx", "ay", "by"), ("px", "py")
        spread[side] = (
            {**{k: change[k] for k in regressors}, **{k: at[k] for k in points}},
            {**{k: at[k] for k in regressors}, **{k: change[k] for k in points}},
        )
    first = {s: spread[s][0] for s in FOOT_SIDES}
    second = {s: spread[s][1] for s in FOOT_SIDES}
    return problem.point_rows(first, active, summed=True) + problem.point_rows(
        second, active, summed=True, offset_weight=0.0
    )


def projection_tangent(
    matrix: np.ndarray, kd: np.ndarray, residual: np.ndarray, d_matrix: np.ndarray
) -> np.ndarray:
    """The derivative of the variable projection's residual r = A·kd − b along V changes
    of A, kd's support held fixed (its zero components stay 0; module docstring).

    Args:
        matrix: A, (m, k).
        kd: The non-negative least squares' solution on A, (k,).
        residual: r = A·kd − b, (m,).
        d_matrix: dA along V directions, (V, m, k).

    Returns:
        dr, (V, m).
    """
    free = kd != 0.0
    if not free.any():  # kd = 0: r = −b whatever A
        return np.zeros(d_matrix.shape[:2])
    q, r = np.linalg.qr(matrix[:, free])
    d_a = d_matrix[..., free]
    moved = d_a @ kd[free]  # (V, m): dA·kd
    projected = moved - (moved @ q) @ q.T  # P⊥·dA·kd
    # (A⁺)ᵀ·dAᵀ·r = Q·R⁻ᵀ·(dAᵀ·r)
    pulled = np.linalg.solve(r.T, np.einsum("vmf,m->fv", d_a, residual))
    return projected - (q @ pulled).T
