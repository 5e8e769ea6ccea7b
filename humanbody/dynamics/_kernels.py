"""Compiled kernels of the hot loops (Numba).

From Python the cost of a simulation step or of a stride's inverse dynamics is the number
of interpreted operations and of calls into C++ and numpy, not the arithmetic
(``docs/performance.md``): the 8 sole points' contact law is a few hundred float
operations, ≈ 3 µs as Python scalars against ≈ 1 µs for one call of a compiled kernel
with its 16 arguments. The kernels here are plain loops over arrays compiled by Numba
(``nopython`` mode, no fast-math, so no reassociation and no fused multiply-adds):

* `planar_feet_contact`: the contact law at the points of rigid planar feet, one
  simulation step ([`forward`][humanbody.dynamics.forward]); the forces, anchors and wrenches of
  [`step_contact_forces`][humanbody.contact.law.step_contact_forces] at the points
  (``tests/test_kernels.py``).
* `slipping_anchor`: the friction-limited anchor over a sampled trajectory, which
  is sequential in time
  ([`compute_contact_forces`][humanbody.contact.law.compute_contact_forces]); bit for
  bit
  the per-step law's (``tests/test_contact.py``).
* `planar_chain_motion`: the world motion of every joint of a planar chain over a
  trajectory ([`inverse`][humanbody.dynamics.inverse]), checked against Pinocchio's forward
  kinematics.
* `planar_tree_contact` and `semi_implicit_euler`: kinematics, contact law
  and Jᵀf of N rollouts at once, and their integration step ([`batch`][humanbody.dynamics.batch]),
  checked against N runs of ``simulate``.

Compiled code is cached next to this module (or in Numba's user cache where that is
read-only): only the first run on a machine compiles (≈ 1 s a kernel); later processes
load a kernel (≈ 0.1–0.3 s) when it is first asked for, so that ``import humanbody`` and
the command line's ``--help`` stay quick.
"""

from __future__ import annotations

import functools
import math

import numpy as np

# Pinocchio's SE(2) exponential takes V(ω)·u = u below this |ω| [rad] (its hard-coded
# threshold), where the closed form would divide by ~0.
_SE2_SMALL_ANGLE = 1e-14

__all__ = [
    "planar_chain_motion",
    "planar_feet_contact",
    "planar_tree_contact",
    "semi_implicit_euler",
    "slipping_anchor",
]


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
    """The law of [`step_contact_forces`][humanbody.contact.law.step_contact_forces]
    at the points of rigid feet.

    For a body moving in the world XY plane, each foot has a pose (origin o and rotation
    rows (r₀₀, r₀₁), (r₁₀, r₁₁)), an origin velocity c = R·l and an angular rate ω about
    Z. A point at offset p of the foot is at o + d with d = R·p and moves at
    c + ω·ez × d = (cₓ − ω·d_y, c_y + ω·dₓ); a point above the ground costs one height.
    The foot's wrench is Rᵀ·ΣF in its own axes and the moment Σ(dₓ·F_y − d_y·Fₓ) about Z
    at its origin.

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
        clamp_adhesion: The [`ContactParams`][humanbody.contact.law.ContactParams] of the same
        names.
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
    """The slipping anchor of ``humanbody.contact.law._friction_law`` over a trajectory.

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

    The complex arithmetic of ``humanbody.dynamics.inverse._compute_joint_motion`` (which
    documents it) in real pairs: a point or rotation is (re, im), the product of a and b
    (a.re·b.re − a.im·b.im, a.re·b.im + a.im·b.re), rounded after each operation (numpy's
    own complex product may fuse a multiply and an add, which differs in the last bit).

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
            # velocity_parent + i·ω·d
            velocity_m_s[s, j, 0] = velocity_m_s[s, p, 0] - w * dy
            velocity_m_s[s, j, 1] = velocity_m_s[s, p, 1] + w * dx
            omega_rad_s[s, j] = w + v[s, idx_v[j]]


def _planar_tree_contact(
    q, v, tau, parents, idx_q, idx_v, offset_m, point_joint, point_offset_m,
    K_x_N_per_m, K_y_N_per_m, D_x_Ns_per_m, D_y_Ns_per_m, ground_height_m, clamp_adhesion,
    friction, friction_coefficient, anchors_x_m, in_contact, f_x_N, f_y_N,
):  # fmt: skip
    """Contact forces of N rollouts of a planar tree and their generalized forces Jᵀf.

    Per rollout (column n of every (k, N) array): forward kinematics of the planar root
    (joint 1) and the revolute-Z joints 2… (parents before children, placements without
    rotation), the sole points' world positions and velocities, the law of
    ``humanbody.contact.law.step_contact_forces`` (the rules of ``_make_step_law``), and
    τ += Jᵀf without a Jacobian: a revolute joint k gets Σᵢ ((pᵢ − o_k) × fᵢ)_z over the
    points i it carries, the root Rᵀ·Σfᵢ (its linear velocity is in its own frame) and
    the moment about its origin (Featherstone, *Rigid Body Dynamics Algorithms*, 2008,
    §2.9: a joint's generalized force is the wrench transmitted across it projected on
    its motion).

    Args:
        q: (nq, N) configurations; v: (nv, N) velocities.
        tau: (nv, N) joint torques, to which the contact's generalized forces are added.
        parents, idx_q, idx_v: (njoints,) Pinocchio's ``model.parents`` and indices.
        offset_m: (njoints, 2) each joint placement's translation (x, y) [m].
        point_joint: (n_points,) the joint carrying each point.
        point_offset_m: (n_points, 2) each point's (x, y) in its joint's frame [m].
        K_x_N_per_m … friction_coefficient: (N,) each rollout's contact constants
            (``friction`` False where μ is None; ``friction_coefficient`` then unread).
        anchors_x_m, in_contact: (n_points, N) contact memory, updated in place.
        f_x_N, f_y_N: (n_points, N) outputs: world force on each point [N].
    """
    n_joints, n_points = parents.shape[0], point_joint.shape[0]
    ox, oy = np.empty(n_joints), np.empty(n_joints)  # joint origins
    vx, vy = np.empty(n_joints), np.empty(n_joints)  # their velocities
    rc, rs = np.empty(n_joints), np.empty(n_joints)  # rotations (cos, sin)
    w = np.empty(n_joints)  # angular velocities
    iq, iv = idx_q[1], idx_v[1]
    for n in range(q.shape[1]):
        k_x, k_y, d_x, d_y = K_x_N_per_m[n], K_y_N_per_m[n], D_x_Ns_per_m[n], D_y_Ns_per_m[n]
        y_g, clamp, mu = ground_height_m[n], clamp_adhesion[n], friction_coefficient[n]
        c, s = q[iq + 2, n], q[iq + 3, n]
        rc[1], rs[1] = c, s
        ox[1], oy[1] = offset_m[1, 0] + q[iq, n], offset_m[1, 1] + q[iq + 1, n]
        vx[1] = c * v[iv, n] - s * v[iv + 1, n]
        vy[1] = s * v[iv, n] + c * v[iv + 1, n]
        w[1] = v[iv + 2, n]
        for j in range(2, n_joints):
            p = parents[j]
            dx = rc[p] * offset_m[j, 0] - rs[p] * offset_m[j, 1]
            dy = rs[p] * offset_m[j, 0] + rc[p] * offset_m[j, 1]
            ox[j], oy[j] = ox[p] + dx, oy[p] + dy
            vx[j], vy[j] = vx[p] - w[p] * dy, vy[p] + w[p] * dx
            cq, sq = math.cos(q[idx_q[j], n]), math.sin(q[idx_q[j], n])
            rc[j], rs[j] = rc[p] * cq - rs[p] * sq, rs[p] * cq + rc[p] * sq
            w[j] = w[p] + v[idx_v[j], n]
        fx_sum = fy_sum = root_moment = 0.0
        for i in range(n_points):
            f_x_N[i, n] = f_y_N[i, n] = 0.0
            j = point_joint[i]
            dx = rc[j] * point_offset_m[i, 0] - rs[j] * point_offset_m[i, 1]
            dy = rs[j] * point_offset_m[i, 0] + rc[j] * point_offset_m[i, 1]
            x, y = ox[j] + dx, oy[j] + dy
            if not y < y_g:  # above the ground (or NaN)
                anchors_x_m[i, n] = 0.0
                in_contact[i, n] = False
                continue
            if not in_contact[i, n]:  # touchdown
                anchors_x_m[i, n] = x
                in_contact[i, n] = True
            f_y = -k_y * (y - y_g) - d_y * (vy[j] + w[j] * dx)
            unloaded = f_y < 0.0
            if clamp and unloaded:
                f_y = 0.0
            f_x = -k_x * (x - anchors_x_m[i, n]) - d_x * (vx[j] - w[j] * dy)
            if friction[n]:
                limit = mu * max(f_y, 0.0)
                if abs(f_x) > limit:
                    f_x = math.copysign(limit, f_x)
                    anchors_x_m[i, n] = x + f_x / k_x
            elif clamp and unloaded:
                f_x = 0.0
            f_x_N[i, n], f_y_N[i, n] = f_x, f_y
            # Jᵀf: every joint up the chain, then the root.
            while j > 1:
                tau[idx_v[j], n] += (x - ox[j]) * f_y - (y - oy[j]) * f_x
                j = parents[j]
            fx_sum += f_x
            fy_sum += f_y
            root_moment += (x - ox[1]) * f_y - (y - oy[1]) * f_x
        tau[iv, n] += c * fx_sum + s * fy_sum
        tau[iv + 1, n] += -s * fx_sum + c * fy_sum
        tau[iv + 2, n] += root_moment


def _semi_implicit_euler(q, v, a, dt_s, rev_q, rev_v, speed_limit_2, q_next, v_next):
    """One semi-implicit Euler step of N rollouts: v ← v + a·h, q ← q ⊕ v·h; returns the
    first rollout whose ‖v‖² is not below ``speed_limit_2`` (NaN included), or −1.

    q ⊕ v·h with ``pin.integrate``'s arithmetic, operation for operation: q + v·h on a
    revolute joint; on the planar root (q rows 0–3, v rows 0–2; Pinocchio's SE(2)
    ``integrate_impl`` and ``exp``), with u = (vₓ, v_y)·h, ω the turn and R = R(ω),
    vcross = (−u₁, u₀) − (−u₁·R.col(0) + u₀·R.col(1)), t = vcross/ω (t = u for
    |ω| ≤ `_SE2_SMALL_ANGLE`), then the translation R₀·t + p₀ and the rotation
    R₀·R.col(0).

    Args:
        q, v, a: (nq, N), (nv, N), (nv, N) states and accelerations.
        dt_s: The step h [s].
        rev_q, rev_v: The q and v rows of the revolute joints, in the same order.
        speed_limit_2: Bound on ‖v‖² (m/s and rad/s together).
        q_next, v_next: (nq, N), (nv, N) outputs.
    """
    diverged = -1
    for n in range(q.shape[1]):
        speed_2 = 0.0
        for i in range(v.shape[0]):
            v_next[i, n] = a[i, n] * dt_s + v[i, n]
            speed_2 += v_next[i, n] * v_next[i, n]
        if diverged < 0 and not speed_2 <= speed_limit_2:
            diverged = n
        for k in range(rev_q.shape[0]):
            q_next[rev_q[k], n] = q[rev_q[k], n] + v_next[rev_v[k], n] * dt_s
        u0, u1, omega = v_next[0, n] * dt_s, v_next[1, n] * dt_s, v_next[2, n] * dt_s
        cos_w, sin_w = math.cos(omega), math.sin(omega)
        minus_u1 = -u1
        t0 = minus_u1 - (minus_u1 * cos_w + u0 * -sin_w)
        t1 = u0 - (minus_u1 * sin_w + u0 * cos_w)
        if abs(omega) > _SE2_SMALL_ANGLE:
            t0, t1 = t0 / omega, t1 / omega
        else:
            t0, t1 = u0, u1
        c0, s0 = q[2, n], q[3, n]
        minus_s0 = -s0
        q_next[0, n] = (c0 * t0 + minus_s0 * t1) + q[0, n]
        q_next[1, n] = (s0 * t0 + c0 * t1) + q[1, n]
        q_next[2, n] = c0 * cos_w + minus_s0 * sin_w
        q_next[3, n] = s0 * cos_w + c0 * sin_w
    return diverged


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
    _planar_tree_contact: _signature(
        *(_ARRAY_2D, _ARRAY_2D, _ARRAY_2D, _INDICES, _INDICES, _INDICES, _ARRAY_2D),
        *(_INDICES, _ARRAY_2D),  # point_joint, point_offset_m
        *([_ARRAY_1D] * 5 + ["boolean[:]", "boolean[:]", _ARRAY_1D]),  # the constants
        *(_ARRAY_2D, _FLAGS_2D, _ARRAY_2D, _ARRAY_2D),  # anchors … f_y_N
    ),
    _semi_implicit_euler: "int64(float64[:, :], float64[:, :], float64[:, :], float64,"
    " int64[:], int64[:], float64, float64[:, :], float64[:, :])",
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
    """The compiled `_planar_feet_contact` (compiled, or loaded, on first call)."""
    return _compiled(_planar_feet_contact)


def slipping_anchor():
    """The compiled `_slipping_anchor` (compiled, or loaded, on first call)."""
    return _compiled(_slipping_anchor)


def planar_tree_contact():
    """The compiled `_planar_tree_contact` (compiled, or loaded, on first call)."""
    return _compiled(_planar_tree_contact)


def semi_implicit_euler():
    """The compiled `_semi_implicit_euler` (compiled, or loaded, on first call)."""
    return _compiled(_semi_implicit_euler)


def planar_chain_motion():
    """The compiled `_planar_chain_motion` (compiled, or loaded, on first call)."""
    return _compiled(_planar_chain_motion)
