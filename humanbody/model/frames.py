"""Segment coordinate systems, Wahba's problem and the rotations between segment frames.

Conventions (fixed for the whole project):

- ``rotation_<from>_to_<to>`` maps coordinates: ``p_to = R @ p_from``. Its columns are the
  axes of ``<from>`` expressed in ``<to>``.
- Segment coordinate systems (SCS) follow Dumas, Chèze & Verriest (2007), "Adjustments to
  McConville et al. and Young et al. body segment inertial parameters", J. Biomech.
  40(3):543-553, after the ISB recommendation (Wu et al. 2002, J. Biomech. 35(4):543-548):
  origin at the proximal joint centre, Y superior (distal → proximal joint centre), Z to
  the right, X = Y × Z anterior.
- The anthropometric tables (McConville et al. 1980 for men, Young et al. 1983 for women)
  give landmarks in each segment's *anatomical* coordinate system (ACS). Dumas et al. chain
  the orientation of a child segment in its parent as SCS → ACS → ACS → SCS::

      rotation_child_scs_to_parent_scs = rotation_parent_acs_to_parent_scs
                                         @ rotation_child_acs_to_parent_acs
                                         @ rotation_child_scs_to_child_acs

  where ``rotation_child_acs_to_parent_acs`` comes from landmarks known in both ACS
  ([`relative_rotation_from_landmarks`][humanbody.model.frames.relative_rotation_from_landmarks])
  and each SCS ↔ ACS rotation from
  [`build_segment_frame`][humanbody.model.frames.build_segment_frame] applied to landmarks given in
  that ACS.

Default neutral orientation of the shipped model: no landmark table of Young et al. (1983)
is available to this package, so in the anatomical standing posture all SCS are parallel
(every relative rotation is the identity) and each joint angle is zero there. A user who
has the landmarks can compute the relative rotations with the functions here and build a
model with a different neutral orientation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import finite_array
from ..exceptions import InputError

__all__ = [
    "RANK_TOLERANCE",
    "ROTATION_TOLERANCE",
    "SegmentFrame",
    "WahbaSolution",
    "build_segment_frame",
    "compose_scs_rotation",
    "euler_zxy_to_rotation",
    "relative_rotation_from_landmarks",
    "rotation_about_z",
    "rotation_to_euler_zxy",
    "solve_wahba",
    "solve_wahba_with_diagnostics",
]

RANK_TOLERANCE = 1e-9
"""Second singular value of the attitude profile matrix, relative to the first, below which
the observations count as collinear. Noise-free collinear data give ~1e-16 (rounding);
1e-9 leaves room for rounding in long sums and rejects only practically degenerate sets."""

ROTATION_TOLERANCE = 1e-9
"""Largest |RᵀR − I| entry and |det R − 1| accepted for a rotation matrix given as input;
products of a few float64 rotations stay near 1e-15, so this only rejects real errors."""


def _check_rotation(field: str, value: object) -> np.ndarray:
    matrix = finite_array(field, value, (3, 3))
    orthonormality_error = np.max(np.abs(matrix.T @ matrix - np.eye(3)))
    determinant = np.linalg.det(matrix)
    if orthonormality_error > ROTATION_TOLERANCE or abs(determinant - 1.0) > ROTATION_TOLERANCE:
        raise InputError(
            f"{field} must be a proper rotation matrix (RᵀR = I, det R = +1 within"
            f" {ROTATION_TOLERANCE:g}), got max|RᵀR − I| = {orthonormality_error:.3g},"
            f" det = {determinant:.6g}"
        )
    return matrix


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class WahbaSolution:
    """Optimal rotation of Wahba's problem with its diagnostics.

    Attributes:
        rotation: Proper rotation R (3x3) with b ≈ R·a: it maps frame-A coordinates to
            frame-B coordinates.
        residual: Weighted loss Σ w_i |b_i − R a_i|² at the optimum, in the squared unit
            of the vectors.
        singular_values: Singular values of B = Σ w_i b_i a_iᵀ, descending (3,).
    """

    rotation: np.ndarray
    residual: float
    singular_values: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation", _frozen(_check_rotation("rotation", self.rotation)))
        values = finite_array("singular_values", self.singular_values, (3,))
        if np.any(values < 0.0) or np.any(np.diff(values) > 0.0):
            raise InputError(f"singular_values must be >= 0 and descending, got {values}")
        object.__setattr__(self, "singular_values", _frozen(values))
        residual = float(self.residual)
        if not np.isfinite(residual) or residual < 0.0:
            raise InputError(f"residual must be finite and >= 0, got {self.residual!r}")
        object.__setattr__(self, "residual", residual)


def _wahba(
    vectors_a: object,
    vectors_b: object,
    weights: object,
    names: tuple[str, str],
    need: str = "at least two non-collinear vectors are needed",
) -> WahbaSolution:
    name_a, name_b = names
    a = finite_array(name_a, vectors_a, (None, 3))
    b = finite_array(name_b, vectors_b, (None, 3))
    if a.shape != b.shape:
        raise InputError(f"{name_a} and {name_b} must have equal shapes, got {a.shape}, {b.shape}")
    n = a.shape[0]
    if n < 2:
        raise InputError(f"{name_a}/{name_b}: {need}, got {n}")
    w = np.ones(n) if weights is None else finite_array("weights", weights, (n,))
    if np.any(w < 0.0) or not w.sum() > 0.0:
        raise InputError(f"weights must be >= 0 with a positive sum, got {w}")
    # Attitude profile matrix of Markley (1988): B = Σ w_i b_i a_iᵀ.
    profile = (w[:, None] * b).T @ a
    u, s, vt = np.linalg.svd(profile)
    if not s[0] > 0.0 or s[1] <= RANK_TOLERANCE * s[0]:
        raise InputError(
            f"{name_a}/{name_b}: {need} among those with positive weight; singular values of"
            f" Σ w b aᵀ are {s} (rank < 2 at relative tolerance {RANK_TOLERANCE:g})"
        )
    # The determinant correction keeps R proper when the best orthogonal matrix is a
    # reflection (Markley 1988); it then flips the weakest singular direction.
    sign = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    rotation = u @ np.diag([1.0, 1.0, sign]) @ vt
    residual = float(np.sum(w * np.sum((b - a @ rotation.T) ** 2, axis=1)))
    return WahbaSolution(rotation=rotation, residual=max(residual, 0.0), singular_values=s)


def solve_wahba_with_diagnostics(
    vectors_a: object, vectors_b: object, weights: object = None
) -> WahbaSolution:
    """Solve Wahba's problem and return the rotation with its residual and singular values.

    See [`solve_wahba`][humanbody.model.frames.solve_wahba] for the method, arguments and errors.
    """
    return _wahba(vectors_a, vectors_b, weights, ("vectors_a", "vectors_b"))


def solve_wahba(vectors_a: object, vectors_b: object, weights: object = None) -> np.ndarray:
    """Proper rotation R minimising Σ w_i |b_i − R a_i|² (Wahba's problem).

    R maps frame-A coordinates to frame-B coordinates: b ≈ R·a, i.e. it is
    ``rotation_a_to_b``. Solved by the SVD method of Markley (1988), "Attitude determination
    using vector observations and the singular value decomposition", J. Astronaut. Sci.
    36(3):245-258: with B = Σ w_i b_i a_iᵀ = U S Vᵀ, R = U diag(1, 1, det U · det V) Vᵀ,
    which is never a reflection.

    Args:
        vectors_a: Vectors in frame A, shape (n, 3), n >= 2.
        vectors_b: The same vectors observed in frame B, shape (n, 3).
        weights: Non-negative weights (n,) with a positive sum; all ones by default.

    Returns:
        The rotation matrix (3, 3), det = +1.

    Raises:
        InputError: On wrong shapes, non-finite values, invalid weights, or fewer than two
            non-collinear vectors (second singular value of B at most
            [`RANK_TOLERANCE`][humanbody.model.frames.RANK_TOLERANCE] times the first).

    Examples:
        A known rotation is recovered from the vectors it rotates:

        >>> import numpy as np
        >>> rotation_a_to_b = rotation_about_z(0.3)
        >>> a = np.random.default_rng(0).normal(size=(5, 3))
        >>> b = a @ rotation_a_to_b.T
        >>> bool(np.allclose(solve_wahba(a, b), rotation_a_to_b))
        True
    """
    return np.array(solve_wahba_with_diagnostics(vectors_a, vectors_b, weights).rotation)


@dataclass(frozen=True)
class SegmentFrame:
    """A segment coordinate system located in a reference frame.

    The reference frame is whichever frame the landmarks were expressed in: the lab (world)
    frame, or a segment's anatomical coordinate system (then ``rotation_scs_to_reference``
    is the SCS → ACS rotation of Dumas et al. 2007).

    Attributes:
        origin_in_reference_m: SCS origin (the proximal joint centre) in [m], shape (3,).
        rotation_scs_to_reference: Proper rotation (3, 3) whose columns are the SCS axes
            X (anterior), Y (superior), Z (right) in the reference frame.
    """

    origin_in_reference_m: np.ndarray
    rotation_scs_to_reference: np.ndarray

    def __post_init__(self) -> None:
        origin = finite_array("origin_in_reference_m", self.origin_in_reference_m, (3,))
        rotation = _check_rotation("rotation_scs_to_reference", self.rotation_scs_to_reference)
        object.__setattr__(self, "origin_in_reference_m", _frozen(origin))
        object.__setattr__(self, "rotation_scs_to_reference", _frozen(rotation))

    def to_reference(self, points_in_scs_m: object) -> np.ndarray:
        """Points (..., 3) in the SCS [m] → the same points in the reference frame [m]."""
        points = finite_array("points_in_scs_m", points_in_scs_m)
        return points @ self.rotation_scs_to_reference.T + self.origin_in_reference_m

    def to_scs(self, points_in_reference_m: object) -> np.ndarray:
        """Points (..., 3) in the reference frame [m] → the same points in the SCS [m]."""
        points = finite_array("points_in_reference_m", points_in_reference_m)
        return (points - self.origin_in_reference_m) @ self.rotation_scs_to_reference


def _unit(field: str, vector: np.ndarray, what: str, tolerance: float) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    if not norm > tolerance:
        raise InputError(f"{field}: {what}, got a vector of length {norm:.3g}")
    return vector / norm


def build_segment_frame(
    proximal_joint_centre_m: object,
    distal_joint_centre_m: object,
    right_hint: object = None,
    *,
    anterior_hint: object = None,
) -> SegmentFrame:
    """Build a Dumas et al. (2007) / ISB segment coordinate system from landmarks.

    Construction (Dumas et al. 2007; Wu et al. 2002): origin at the proximal
    joint centre; Y = unit(proximal − distal joint centre); then either
    Z = unit(h − (h·Y) Y) from a rightward hint h and X = Y × Z, or
    X = unit(h − (h·Y) Y) from an anterior hint h and Z = X × Y. Either way (X, Y, Z) is
    right-handed with X anterior, Y superior, Z right. The hint is a direction, not a point:
    e.g. lateral − medial epicondyle for a right thigh, medial − lateral for a left one.
    This is the long-segment construction; the pelvis and foot, whose Dumas axes start from
    other landmarks, need their own Y and hint computed by the caller.

    Args:
        proximal_joint_centre_m: Proximal joint centre (3,) in [m], reference frame.
        distal_joint_centre_m: Distal joint centre (3,) in [m], reference frame.
        right_hint: Direction (3,) pointing roughly to the subject's right.
        anterior_hint: Direction (3,) pointing roughly forward; give exactly one hint.

    Returns:
        The segment frame in the reference frame of the landmarks.

    Raises:
        InputError: On non-finite input, not exactly one hint, coincident joint centres, or a
            hint (nearly) parallel to Y.

    Examples:
        A thigh from the hip centre down to the knee centre, Z to the right:

        >>> hip_m, knee_m = [0.0, 0.9, 0.0], [0.0, 0.5, 0.0]
        >>> frame = build_segment_frame(hip_m, knee_m, right_hint=[0.0, 0.0, 1.0])
        >>> frame.origin_in_reference_m.tolist()
        [0.0, 0.9, 0.0]
        >>> frame.rotation_scs_to_reference.round(3).tolist()
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    proximal = finite_array("proximal_joint_centre_m", proximal_joint_centre_m, (3,))
    distal = finite_array("distal_joint_centre_m", distal_joint_centre_m, (3,))
    if (right_hint is None) == (anterior_hint is None):
        raise InputError("give exactly one of right_hint and anterior_hint")
    y_axis = _unit(
        "proximal_joint_centre_m/distal_joint_centre_m",
        proximal - distal,
        "the joint centres must be distinct",
        1e-9,  # 1 nm: any real segment is many orders of magnitude longer
    )
    field = "right_hint" if right_hint is not None else "anterior_hint"
    hint = finite_array(field, right_hint if right_hint is not None else anterior_hint, (3,))
    hint = _unit(field, hint, "the hint must be a non-zero direction", 0.0)
    # Gram-Schmidt against Y. The hint is unit length, so the remainder's length is
    # sin(angle between hint and Y); below 1e-6 the in-plane direction is mostly rounding.
    in_plane = _unit(
        field, hint - (hint @ y_axis) * y_axis, "the hint must not be parallel to Y", 1e-6
    )
    if right_hint is not None:
        z_axis, x_axis = in_plane, np.cross(y_axis, in_plane)
    else:
        x_axis, z_axis = in_plane, np.cross(in_plane, y_axis)
    return SegmentFrame(proximal, np.column_stack([x_axis, y_axis, z_axis]))


def relative_rotation_from_landmarks(
    landmarks_in_parent_m: object, landmarks_in_child_m: object, weights: object = None
) -> np.ndarray:
    """``rotation_child_to_parent`` from the same landmarks located in both frames.

    Landmarks are points, and the two frames have different origins, so the rotation cannot
    come from the positions directly: both sets are first centred on their weighted
    centroids (the optimal translation for any rotation), then Wahba's problem is solved on
    the centred points. This is the Kabsch (1976, Acta Cryst. A32:922-923) form of
    [`solve_wahba`][humanbody.model.frames.solve_wahba]. It needs at least three non-collinear
    landmarks.

    Args:
        landmarks_in_parent_m: Landmarks (n, 3) in the parent frame (e.g. its ACS) [m].
        landmarks_in_child_m: The same landmarks (n, 3) in the child frame [m].
        weights: Non-negative weights (n,) with a positive sum; all ones by default.

    Returns:
        Rotation (3, 3) with p_parent − c_parent ≈ R (p_child − c_child), c the centroids.

    Raises:
        InputError: As [`solve_wahba`][humanbody.model.frames.solve_wahba], naming the landmark
            arguments.
    """
    names = ("landmarks_in_child_m", "landmarks_in_parent_m")
    child = finite_array(names[0], landmarks_in_child_m, (None, 3))
    parent = finite_array(names[1], landmarks_in_parent_m, (None, 3))
    if child.shape != parent.shape:
        raise InputError(
            f"{names[0]} and {names[1]} must have equal shapes, got {child.shape}, {parent.shape}"
        )
    n = child.shape[0]
    w = np.ones(n) if weights is None else finite_array("weights", weights, (n,))
    if np.any(w < 0.0) or not w.sum() > 0.0:
        raise InputError(f"weights must be >= 0 with a positive sum, got {w}")
    centred_child = child - w @ child / w.sum()
    centred_parent = parent - w @ parent / w.sum()
    need = "at least three non-collinear landmarks are needed"
    return np.array(_wahba(centred_child, centred_parent, w, names, need).rotation)


def compose_scs_rotation(
    rotation_parent_acs_to_parent_scs: object,
    rotation_child_acs_to_parent_acs: object,
    rotation_child_scs_to_child_acs: object,
) -> np.ndarray:
    """Child SCS → parent SCS rotation through the anatomical frames (Dumas et al. 2007).

    Returns ``rotation_child_scs_to_parent_scs`` = R_pACS→pSCS · R_cACS→pACS · R_cSCS→cACS,
    so that p_parent_scs = R · p_child_scs. The SCS → ACS rotation of a segment is
    ``build_segment_frame(...).rotation_scs_to_reference`` with landmarks given in its ACS;
    its transpose is the ACS → SCS one.

    Raises:
        InputError: If an argument is not a proper rotation matrix.
    """
    return (
        _check_rotation("rotation_parent_acs_to_parent_scs", rotation_parent_acs_to_parent_scs)
        @ _check_rotation("rotation_child_acs_to_parent_acs", rotation_child_acs_to_parent_acs)
        @ _check_rotation("rotation_child_scs_to_child_acs", rotation_child_scs_to_child_acs)
    )


def _about(axis: int, angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    # The two other axes in cyclic order, (y, z), (z, x), (x, y), give every elementary
    # rotation the same sign pattern.
    i, j = (axis + 1) % 3, (axis + 2) % 3
    matrix = np.eye(3)
    matrix[i, i], matrix[i, j], matrix[j, i], matrix[j, j] = c, -s, s, c
    return matrix


def rotation_about_z(angle_rad: float) -> np.ndarray:
    """Rotation (3, 3) by ``angle_rad`` [rad] about +Z: the sagittal joint rotation of the
    project, counter-clockwise seen from the right for a positive angle."""
    return _about(2, float(angle_rad))


def euler_zxy_to_rotation(angles_rad: object) -> np.ndarray:
    """``rotation_child_to_parent`` = Rz(α) Rx(β) Ry(γ) from angles (α, β, γ) [rad].

    The intrinsic Z-X'-Y'' sequence of the ISB joint coordinate system for the hip
    (Wu et al. 2002, after Grood & Suntay 1983): α flexion about the parent Z, β adduction
    about the floating X, γ internal rotation about the child Y (right side).
    """
    alpha, beta, gamma = finite_array("angles_rad", angles_rad, (3,))
    return _about(2, alpha) @ _about(0, beta) @ _about(1, gamma)


def rotation_to_euler_zxy(rotation_child_to_parent: object) -> np.ndarray:
    """Angles (α, β, γ) [rad] of
    [`euler_zxy_to_rotation`][humanbody.model.frames.euler_zxy_to_rotation], the inverse map.

    α, γ ∈ (−π, π], β ∈ [−π/2, π/2]. From R = Rz Rx Ry: R[2,1] = sin β,
    (R[0,1], R[1,1]) = cos β (−sin α, cos α), (R[2,0], R[2,2]) = cos β (−sin γ, cos γ).
    At gimbal lock (|cos β| < 1e-9) only α + γ (or α − γ) is defined; γ = 0 is returned.
    """
    r = _check_rotation("rotation_child_to_parent", rotation_child_to_parent)
    beta = np.arcsin(np.clip(r[2, 1], -1.0, 1.0))
    if np.hypot(r[0, 1], r[1, 1]) < 1e-9:
        return np.array([np.arctan2(r[1, 0], r[0, 0]), beta, 0.0])
    alpha = np.arctan2(-r[0, 1], r[1, 1])
    gamma = np.arctan2(-r[2, 0], r[2, 2])
    return np.array([alpha, beta, gamma])
