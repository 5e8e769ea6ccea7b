"""Soft ground contact: spring-dampers (linear, as in the paper, by default) at the soles.

Source: "An underactuated model of bipedal gait based on a biomechanical analysis",
equations 1 (vertical) and 2 (horizontal). Each contact point, at world position (x, y)
with velocity (ẋ, ẏ) and the ground at height y_g, feels

    F_y = −K_y·(y − y_g) − D_y·ẏ        while y < y_g, else 0            (eq. 1)
    F_x = −K_x·(x − x₀) − D_x·ẋ         while y < y_g, else 0            (eq. 2)

where x₀ (the anchor) is the point's x at touchdown, the first sample or step with
y < y_g; the anchor is forgotten at lift-off. K and D are the same for every point (as in
the paper): they are **per point**, so a foot flat on the ground with its 4 points has
4·K_y of vertical stiffness.

Decisions beyond the paper (tested in ``tests/test_contact.py``):

- Adhesion (``clamp_adhesion=True`` by default). When a point rises fast, −K_y·depth − D_y·ẏ
  turns negative and the raw law would pull the foot into the ground. By default F_y is
  clamped at 0 (the ground can only push) and such an *unloaded* point carries no
  horizontal force either, because a contact without normal load transmits no friction.
  Its anchor is kept while it stays below the ground, so the paper's spring resumes if
  the point is loaded again. ``clamp_adhesion=False`` gives the raw, bilateral law.
- Friction (``friction_coefficient=μ``, default ``None`` = the paper's pure anchored
  spring). A spring anchored at touchdown brakes when the foot rolls over its toes and
  cannot make push-off force; with μ the point slips when |F_x| > μ·max(F_y, 0): then
  F_x = sign(F_x)·μ·max(F_y, 0) and the anchor moves so that the *spring* part alone
  equals that limit, x₀ = x + F_x/K_x, which bounds the stored elastic stretch by
  μ·F_y/K_x. The slip makes the law sequential in time. An unloaded point under friction
  thus has F_x = 0 and its anchor follows it.
- Contact is strict, y < y_g: a point exactly at the ground feels nothing (the forces are
  continuous there anyway, apart from the damper).
- Optional power-law vertical spring (``vertical_exponent=n``, default 1 = the paper's
  eq. 1, whose results are then bit for bit those of the linear law). With the depth
  δ = y_g − y and a reference depth δ₀ (``reference_depth_m``, default 1 cm),

      F_y = K_y·δ₀·(δ/δ₀)ⁿ − D_y·ẏ        while y < y_g, else 0

  δ₀ only sets the scale of K_y, which keeps its unit N/m (the force at depth δ₀ is
  K_y·δ₀, as in the linear law). For a fixed n the law stays linear in (K_y, D_y), so the
  variable-projection fit ([`tuning`][humanbody.tuning.fit]) is unchanged, with
  δ₀·(δ/δ₀)ⁿ as K_y's regressor ([`basis`][humanbody.contact.basis]). Caveats: this is
  **not the paper's law**. n < 1 softens the spring with depth, and its stiffness
  dF/dδ = n·K_y·(δ/δ₀)ⁿ⁻¹ is unbounded at touchdown (a stiff start for explicit
  integrators, which the forward simulation's step-size estimate, made for the linear K_y,
  does not see). On Winter's recorded stride n ≈ 0.6 fits the vertical reaction better
  (docs/inverse.md) because it compensates the kinematic errors of the model's rigid foot
  (millimetre errors in the heights of its sole points), not because it describes the heel
  pad's tissue, which stiffens with depth (its force-deformation curve is convex: Aerts et
  al. 1995, J. Biomech. 28, 1299-1308).

[`compute_point_force`][humanbody.contact.law.compute_point_force] is these rules, written
once: one point, one step, plain floats, in the subset of Python that Numba compiles. Every
use of the law calls it, compiled ([`kernels`][humanbody.contact.kernels]): a sampled
trajectory ([`compute_contact_forces`][humanbody.contact.forces.compute_contact_forces]), one
step of a simulation ([`step_contact_forces`][humanbody.contact.forces.step_contact_forces]),
the forward simulation's feet and the batched rollouts; so they cannot disagree.
``tests/contact_reference.py`` restates the law independently (vectorised NumPy and a plain
Python step) for the cross-tests.
"""

from __future__ import annotations

import math

__all__ = ["compute_point_force"]


def compute_point_force(
    x_m: float,
    y_m: float,
    vx_m_s: float,
    vy_m_s: float,
    anchor_x_m: float,
    in_contact: bool,
    K_x_N_per_m: float,
    K_y_N_per_m: float,
    D_x_Ns_per_m: float,
    D_y_Ns_per_m: float,
    ground_height_m: float,
    clamp_adhesion: bool,
    friction: bool,
    friction_coefficient: float,
    vertical_exponent: float,
    reference_depth_m: float,
) -> tuple[float, float, float, bool, bool, bool]:
    """The contact law at one point for one step (module docstring): the statement.

    The constants are the [`ContactParams`][humanbody.contact.params.ContactParams] fields of
    the same names, except ``friction``.

    Args:
        x_m: World x of the point in [m].
        y_m: World y (height) of the point in [m].
        vx_m_s: World ẋ of the point in [m/s].
        vy_m_s: World ẏ of the point in [m/s].
        anchor_x_m: Anchor x₀ of the previous step in [m] (read only while in contact).
        in_contact: Whether the point was below the ground at the previous step.
        K_x_N_per_m: Horizontal stiffness K_x in [N/m].
        K_y_N_per_m: Vertical stiffness K_y in [N/m].
        D_x_Ns_per_m: Horizontal damping D_x in [N·s/m].
        D_y_Ns_per_m: Vertical damping D_y in [N·s/m].
        ground_height_m: Ground height y_g in [m].
        clamp_adhesion: Clamp F_y at >= 0 and zero F_x of unloaded points.
        friction: Whether the anchor slips (``ContactParams.friction_coefficient`` is not
            ``None``).
        friction_coefficient: μ, read only when ``friction`` is set.
        vertical_exponent: Exponent n of the vertical spring (1: eq. 1).
        reference_depth_m: Reference depth δ₀ of the power law in [m].

    Returns:
        (F_x [N], F_y [N], anchor x₀ [m] (0 out of contact), in contact, unloaded (the raw
        F_y < 0), slipping (friction limited F_x)) for this step.

    Examples:
        A point 1 cm deep, at rest, 2 mm ahead of its anchor:

        >>> law = (3e4, 5e4, 300.0, 700.0, 0.0, True, False, 0.0, 1.0, 0.01)
        >>> f_x, f_y, anchor, *flags = compute_point_force(0.002, -0.01, 0.0, 0.0, 0.0, True, *law)
        >>> round(f_x, 6), round(f_y, 6), anchor, flags
        (-60.0, 500.0, 0.0, [True, False, False])
    """
    if not y_m < ground_height_m:  # above the ground (or NaN): no force, no anchor
        return 0.0, 0.0, 0.0, False, False, False
    if not in_contact:  # touchdown
        anchor_x_m = x_m
    if vertical_exponent == 1.0:
        f_y = -K_y_N_per_m * (y_m - ground_height_m) - D_y_Ns_per_m * vy_m_s
    else:
        depth_ratio = (ground_height_m - y_m) / reference_depth_m
        f_y = (
            K_y_N_per_m * reference_depth_m * depth_ratio**vertical_exponent
            - D_y_Ns_per_m * vy_m_s
        )
    unloaded = f_y < 0.0
    if clamp_adhesion and unloaded:
        f_y = 0.0
    f_x = -K_x_N_per_m * (x_m - anchor_x_m) - D_x_Ns_per_m * vx_m_s
    slipping = False
    if friction:
        limit = friction_coefficient * max(f_y, 0.0)
        if abs(f_x) > limit:
            f_x = math.copysign(limit, f_x)
            anchor_x_m = x_m + f_x / K_x_N_per_m
            slipping = True
    elif clamp_adhesion and unloaded:
        f_x = 0.0
    return f_x, f_y, anchor_x_m, True, unloaded, slipping
