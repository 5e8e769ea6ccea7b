"""Compiled kernels of the simulation's hot loop (Numba).

From Python a simulation step costs the number of interpreted operations and calls into
C++, not the arithmetic (``docs/performance.md``): the 8 sole points' contact law is a few
hundred float operations, ≈ 3 µs as Python scalars, against ≈ 1 µs for one call of a
compiled kernel with its 16 arguments. The kernel here is the planar-feet law of
:mod:`humanbody.contact` written as a plain loop over arrays and compiled by Numba
(``nopython`` mode, no fast-math): its operations, their order and their rounding are the
Python reference's, so both give the same forces to the last bit
(``tests/test_kernels.py``). Compiled code is cached next to this module (or in Numba's
user cache where that is read-only): only the first run on a machine compiles (≈ 1 s);
later processes load it (≈ 0.3 s) when the kernel is first asked for, so that
``import humanbody`` and the command line's ``--help`` stay quick.
"""

from __future__ import annotations

import functools
import math

__all__ = ["planar_chain_motion", "planar_feet_contact", "slipping_anchor"]


def _planar_feet_contact(
    placements,
    twists,
    offsets_m,
    first_point,
    anchors_x_m,
    in_contact,
    wrenches,
    forces_N,
    K_x_N_per_m,
    K_y_N_per_m,
    D_x_Ns_per_m,
    D_y_Ns_per_m,
    ground_height_m,
    clamp_adhesion,
    friction,
    friction_coefficient,
):
    """The law of ``humanbody.contact._make_planar_feet_law`` at the points of rigid feet.

    Args:
        placements: (n_feet, 12) each foot joint's ``oMi``: R column-major, then the origin.
        twists: (n_feet, 6) each foot joint's local spatial velocity (linear, angular).
        offsets_m: (n_points, 2) each point's (x, y) in its foot joint's frame.
        first_point: (n_feet + 1,) foot k owns points first_point[k] to first_point[k+1].
        anchors_x_m: (n_points,) touchdown x₀ per point, updated in place.
        in_contact: (n_points,) bool, updated in place.
        wrenches: (n_feet, 6) written: entries 0, 1 (Rᵀ·ΣF) and 5 (moment about Z at
            the foot origin); entries 2–4 are left as they are (zero).
        forces_N: (n_points, 2) written: world (F_x, F_y) per point, 0 when not loaded.
        K_x_N_per_m, K_y_N_per_m, D_x_Ns_per_m, D_y_Ns_per_m, ground_height_m,
        clamp_adhesion: The :class:`~humanbody.contact.ContactParams` of the same names.
        friction: Whether the anchor slips (``friction_coefficient`` is not ``None``).
        friction_coefficient: μ, read when ``friction`` is set.
    """
    neg_k_x, neg_k_y = -K_x_N_per_m, -K_y_N_per_m
    # Without friction an unloaded point under the clamp carries nothing at all.
    drop_unloaded = clamp_adhesion and not friction
    for foot in range(placements.shape[0]):
        r00, r10 = placements[foot, 0], placements[foot, 1]
        r01, r11 = placements[foot, 3], placements[foot, 4]
        ox, oy = placements[foot, 9], placements[foot, 10]
        l0, l1, w = twists[foot, 0], twists[foot, 1], twists[foot, 5]
        cx, cy = r00 * l0 + r01 * l1, r10 * l0 + r11 * l1  # world origin velocity R·l
        fx_sum = fy_sum = moment = 0.0
        for i in range(first_point[foot], first_point[foot + 1]):
            forces_N[i, 0] = forces_N[i, 1] = 0.0
            px, py = offsets_m[i, 0], offsets_m[i, 1]
            dy = r10 * px + r11 * py
            y = oy + dy
            if not y < ground_height_m:  # above the ground (or NaN)
                if in_contact[i]:
                    anchors_x_m[i] = 0.0
                    in_contact[i] = False
                continue
            dx = r00 * px + r01 * py
            x = ox + dx
            if not in_contact[i]:
                anchors_x_m[i] = x
                in_contact[i] = True
            f_y = neg_k_y * (y - ground_height_m) - D_y_Ns_per_m * (cy + w * dx)
            if f_y < 0.0 and clamp_adhesion:  # unloaded
                f_y = 0.0
                if drop_unloaded:
                    continue
            f_x = neg_k_x * (x - anchors_x_m[i]) - D_x_Ns_per_m * (cx - w * dy)
            if friction:
                limit = friction_coefficient * f_y if f_y > 0.0 else 0.0
                if abs(f_x) > limit:
                    f_x = math.copysign(limit, f_x)
                    anchors_x_m[i] = x + f_x / K_x_N_per_m
            forces_N[i, 0], forces_N[i, 1] = f_x, f_y
            fx_sum += f_x
            fy_sum += f_y
            moment += dx * f_y - dy * f_x
        # Rᵀ·ΣF in the foot's axes and the moment about Z.
        wrenches[foot, 0] = fx_sum * r00 + fy_sum * r10
        wrenches[foot, 1] = fx_sum * r01 + fy_sum * r11
        wrenches[foot, 5] = moment


def _slipping_anchor(x_m, damping_N, limit_N, in_contact, K_x_N_per_m, anchor_m, f_x_N, slipping):
    """The slipping anchor of ``humanbody.contact._friction_law`` over a trajectory.

    Each point in time order: the anchor is set at touchdown, the spring force
    −K_x·(x − x₀) − D_x·ẋ is limited to ±μ·F_y, and a limited force moves the anchor to
    where the spring gives the limit (x₀ = x + F_x/K_x).

    Args:
        x_m: (n_frames, n_points) world x of the points.
        damping_N: (n_frames, n_points) D_x·ẋ.
        limit_N: (n_frames, n_points) μ·max(F_y, 0).
        in_contact: (n_frames, n_points) bool, y < y_g.
        K_x_N_per_m: Horizontal stiffness.
        anchor_m, f_x_N, slipping: (n_frames, n_points) outputs, written where in contact
            and left as they are (zero) elsewhere.
    """
    neg_k_x = -K_x_N_per_m
    n_frames, n_points = x_m.shape
    for i in range(n_points):
        held = 0.0
        for k in range(n_frames):
            if not in_contact[k, i]:
                continue
            x = x_m[k, i]
            if k == 0 or not in_contact[k - 1, i]:  # touchdown
                held = x
            trial = neg_k_x * (x - held) - damping_N[k, i]
            limit = limit_N[k, i]
            if abs(trial) > limit:
                trial = math.copysign(limit, trial)
                held = x + trial / K_x_N_per_m
                slipping[k, i] = True
            anchor_m[k, i] = held
            f_x_N[k, i] = trial


def _planar_chain_motion(
    q, v, parents, idx_q, idx_v, offset_m, turn, unit, origin_m, rotation, velocity_m_s,
    omega_rad_s,
):  # fmt: skip
    """World motion of every joint of a planar chain, sample by sample.

    The arithmetic of ``humanbody.inverse._compute_joint_motion`` (which documents it) in
    real pairs: a point or rotation is (re, im), the product of a and b is
    (a.re·b.re − a.im·b.im, a.re·b.im + a.im·b.re) as numpy's complex product.

    Args:
        q: (n, nq) configurations; joint 1 the planar root (x, y, cos θ, sin θ).
        v: (n, nv) velocities; the root's (vₓ, v_y) in its own frame, then ω.
        parents, idx_q, idx_v: (njoints,) Pinocchio's ``model.parents`` and indices.
        offset_m: (njoints, 2) each joint placement's translation (x, y).
        turn: (njoints, 2) each joint placement's rotation as (cos, sin).
        unit: (n, njoints, 2) (cos q, sin q) of every revolute joint (from numpy, so that
            the sines and cosines are numpy's); row 0 and 1 unused.
        origin_m, rotation, velocity_m_s: (n, njoints, 2) outputs (rotation as
            (cos, sin)); omega_rad_s: (n, njoints) output.
    """
    for s in range(q.shape[0]):
        iq, iv = idx_q[1], idx_v[1]
        # Root: offset + turn·(x + i·y), turn·(cos θ + i·sin θ), rotation·(vₓ + i·v_y).
        tr, ti = turn[1, 0], turn[1, 1]
        px, py = q[s, iq], q[s, iq + 1]
        origin_m[s, 1, 0] = offset_m[1, 0] + (tr * px - ti * py)
        origin_m[s, 1, 1] = offset_m[1, 1] + (tr * py + ti * px)
        c, sn = q[s, iq + 2], q[s, iq + 3]
        rr, ri = tr * c - ti * sn, tr * sn + ti * c
        rotation[s, 1, 0], rotation[s, 1, 1] = rr, ri
        lx, ly = v[s, iv], v[s, iv + 1]
        velocity_m_s[s, 1, 0] = rr * lx - ri * ly
        velocity_m_s[s, 1, 1] = rr * ly + ri * lx
        omega_rad_s[s, 1] = v[s, iv + 2]
        for j in range(2, parents.shape[0]):
            p = parents[j]
            rr, ri = rotation[s, p, 0], rotation[s, p, 1]
            w = omega_rad_s[s, p]
            # d = rotation_parent·offset
            dx = rr * offset_m[j, 0] - ri * offset_m[j, 1]
            dy = rr * offset_m[j, 1] + ri * offset_m[j, 0]
            origin_m[s, j, 0] = origin_m[s, p, 0] + dx
            origin_m[s, j, 1] = origin_m[s, p, 1] + dy
            # (rotation_parent·turn)·unit
            ar, ai = rr * turn[j, 0] - ri * turn[j, 1], rr * turn[j, 1] + ri * turn[j, 0]
            ur, ui = unit[s, j, 0], unit[s, j, 1]
            rotation[s, j, 0] = ar * ur - ai * ui
            rotation[s, j, 1] = ar * ui + ai * ur
            # velocity_parent + (i·ω)·d, with i·ω = (0·ω − 1·0, 0·0 + 1·ω) as numpy forms it
            wr, wi = 0.0 * w - 0.0, 0.0 + w
            velocity_m_s[s, j, 0] = velocity_m_s[s, p, 0] + (wr * dx - wi * dy)
            velocity_m_s[s, j, 1] = velocity_m_s[s, p, 1] + (wr * dy + wi * dx)
            omega_rad_s[s, j] = w + v[s, idx_v[j]]


def _signature(*arguments: str) -> str:
    """A Numba signature of arrays of any layout (so that Pinocchio's strided views and
    fresh arrays share one compiled version, loaded from the cache when first asked for)."""
    return "void(" + ", ".join(arguments) + ")"


_ARRAY_1D, _ARRAY_2D, _ARRAY_3D = "float64[:]", "float64[:, :]", "float64[:, :, :]"
_INDICES, _FLAGS_2D = "int64[:]", "boolean[:, :]"
_SIGNATURES = {
    _planar_feet_contact: _signature(
        *(_ARRAY_2D, _ARRAY_2D, _ARRAY_2D, "int64[:]"),  # placements … first_point
        *(_ARRAY_1D, "boolean[:]", _ARRAY_2D, _ARRAY_2D),  # anchors … forces_N
        *(["float64"] * 5 + ["boolean", "boolean", "float64"]),  # the law's constants
    ),
    _slipping_anchor: _signature(
        *[_ARRAY_2D] * 3, _FLAGS_2D, "float64", _ARRAY_2D, _ARRAY_2D, _FLAGS_2D
    ),
    _planar_chain_motion: _signature(
        *(_ARRAY_2D, _ARRAY_2D, _INDICES, _INDICES, _INDICES, _ARRAY_2D, _ARRAY_2D),
        *(_ARRAY_3D, _ARRAY_3D, _ARRAY_3D, _ARRAY_3D, _ARRAY_2D),
    ),
}


@functools.cache
def _compiled(function):
    import numba

    return numba.njit(_SIGNATURES[function], cache=True, nogil=True, error_model="numpy")(function)


def planar_feet_contact():
    """The compiled :func:`_planar_feet_contact` (compiled, or loaded, on first call)."""
    return _compiled(_planar_feet_contact)


def slipping_anchor():
    """The compiled :func:`_slipping_anchor` (compiled, or loaded, on first call)."""
    return _compiled(_slipping_anchor)


def planar_chain_motion():
    """The compiled :func:`_planar_chain_motion` (compiled, or loaded, on first call)."""
    return _compiled(_planar_chain_motion)
