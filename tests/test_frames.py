"""Tests of humanbody.model.frames: Wahba's problem, segment frames and their composition."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from humanbody.exceptions import InputError
from humanbody.model.frames import (
    SegmentFrame,
    build_segment_frame,
    compose_scs_rotation,
    euler_zxy_to_rotation,
    relative_rotation_from_landmarks,
    rotation_about_z,
    rotation_to_euler_zxy,
    solve_wahba,
    solve_wahba_with_diagnostics,
)

# Float64 rounding through an SVD of a well-conditioned 3x3 matrix and a few products of
# unit-scale rotations stays near 1e-15; 1e-12 leaves three orders of margin.
EXACT = 1e-12


def _random_rotation(seed: int) -> np.ndarray:
    return Rotation.random(random_state=seed).as_matrix()


@pytest.mark.parametrize("seed", range(5))
def test_noise_free_rotation_is_recovered(seed):
    rng = np.random.default_rng(seed)
    rotation_a_to_b = _random_rotation(seed)
    a = rng.normal(size=(4, 3))
    b = a @ rotation_a_to_b.T
    np.testing.assert_allclose(solve_wahba(a, b), rotation_a_to_b, atol=EXACT)
    solution = solve_wahba_with_diagnostics(a, b)
    assert solution.residual < EXACT  # noise-free data fit exactly, up to rounding


@pytest.mark.parametrize("seed", range(5))
def test_noisy_solution_matches_scipy_align_vectors(seed):
    rng = np.random.default_rng(100 + seed)
    a = rng.normal(size=(6, 3))
    b = a @ _random_rotation(seed).T + 0.05 * rng.normal(size=(6, 3))
    weights = rng.uniform(0.2, 3.0, size=6)
    for w in (None, weights):
        # scipy minimises Σ w |a_i − C b_i|², so C maps its *second* argument onto its first:
        # our b ≈ R a is align_vectors(b, a).
        reference, _ = Rotation.align_vectors(b, a, weights=w)
        # Both are the unique optimum of the same well-separated SVD problem; they differ
        # only by rounding amplified by the O(1) singular-value gaps (observed < 1e-15 over
        # 50 seeds); 1e-10 leaves room for other LAPACK builds.
        np.testing.assert_allclose(solve_wahba(a, b, w), reference.as_matrix(), atol=1e-10)


def test_residual_is_the_weighted_loss_and_no_worse_than_the_truth():
    rng = np.random.default_rng(7)
    truth = _random_rotation(7)
    a = rng.normal(size=(8, 3))
    b = a @ truth.T + 0.1 * rng.normal(size=(8, 3))
    w = rng.uniform(0.5, 2.0, size=8)
    solution = solve_wahba_with_diagnostics(a, b, w)

    def loss(r):
        return float(np.sum(w * np.sum((b - a @ r.T) ** 2, axis=1)))

    assert solution.residual == pytest.approx(loss(solution.rotation), rel=1e-12)  # rounding
    assert solution.residual <= loss(truth)  # the optimum beats the generating rotation
    assert np.all(np.diff(solution.singular_values) <= 0.0)


def test_zero_weight_removes_an_observation():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 3))
    b = a @ _random_rotation(3).T + 0.1 * rng.normal(size=(4, 3))
    with_zero = solve_wahba(a, b, [1.0, 2.0, 0.5, 0.0])
    without = solve_wahba(a[:3], b[:3], [1.0, 2.0, 0.5])
    # The profile matrices are identical term by term; only summation order may differ.
    np.testing.assert_allclose(with_zero, without, atol=EXACT)


@pytest.mark.parametrize("seed", range(5))
def test_reflection_data_never_give_a_reflection(seed):
    rng = np.random.default_rng(200 + seed)
    reflection = _random_rotation(seed) @ np.diag([1.0, 1.0, -1.0])  # det −1
    a = rng.normal(size=(5, 3))
    b = a @ reflection.T
    rotation = solve_wahba(a, b)
    # Orthonormality and det +1 hold to rounding of the SVD factors.
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=EXACT)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=EXACT)
    # It is still the best proper rotation: scipy's Kabsch with its own sign correction
    # agrees (same unique optimum, rounding amplified by O(1) singular-value gaps).
    reference, _ = Rotation.align_vectors(b, a)
    np.testing.assert_allclose(rotation, reference.as_matrix(), atol=1e-10)


@pytest.mark.parametrize(
    ("vectors", "weights"),
    [
        ([[1.0, 2.0, 3.0]], None),  # one vector
        ([[1.0, 2.0, 3.0], [-2.0, -4.0, -6.0]], None),  # two (anti)parallel vectors
        ([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], None),  # zeros
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [1.0, 0.0, 0.0]),  # one weighted
    ],
)
def test_fewer_than_two_non_collinear_vectors_are_rejected(vectors, weights):
    a = np.asarray(vectors)
    b = a @ _random_rotation(0).T
    with pytest.raises(InputError, match=r"vectors_a/vectors_b.*two non-collinear"):
        solve_wahba(a, b, weights)


@pytest.mark.parametrize(
    ("a", "b", "weights", "field"),
    [
        (np.ones((3, 3)), np.ones((4, 3)), None, "vectors_a and vectors_b"),
        (np.ones((3, 2)), np.ones((3, 2)), None, "vectors_a"),
        (np.eye(3), np.array([[np.nan, 0, 0], [0, 1, 0], [0, 0, 1]]), None, "vectors_b"),
        (np.eye(3), np.eye(3), [1.0, -1.0, 1.0], "weights"),
        (np.eye(3), np.eye(3), [0.0, 0.0, 0.0], "weights"),
        (np.eye(3), np.eye(3), [1.0, 1.0], "weights"),
    ],
)
def test_invalid_wahba_input_names_the_field(a, b, weights, field):
    with pytest.raises(InputError, match=field):
        solve_wahba(a, b, weights)


# A right thigh in its own SCS: hip centre at the origin, knee centre 0.4 m below, femoral
# epicondyles 5 cm to either side of the knee centre.
HIP = np.zeros(3)
KNEE = np.array([0.0, -0.4, 0.0])
LATERAL = KNEE + np.array([0.0, 0.0, 0.05])
MEDIAL = KNEE - np.array([0.0, 0.0, 0.05])


@pytest.mark.parametrize("seed", range(5))
def test_segment_frame_recovers_a_known_pose(seed):
    rng = np.random.default_rng(300 + seed)
    rotation_scs_to_world = _random_rotation(seed)
    origin_in_world_m = rng.normal(size=3)

    def to_world(p):
        return rotation_scs_to_world @ p + origin_in_world_m

    hip, knee, lateral, medial = map(to_world, (HIP, KNEE, LATERAL, MEDIAL))
    # A hint tilted along Y must give the same frame: only its component normal to Y counts.
    tilt = rotation_scs_to_world @ np.array([0.0, 0.7, 0.0])
    frames = [
        build_segment_frame(hip, knee, lateral - medial),
        build_segment_frame(hip, knee, lateral - medial + tilt),
        build_segment_frame(hip, knee, anterior_hint=rotation_scs_to_world[:, 0] - tilt),
    ]
    for frame in frames:
        r = frame.rotation_scs_to_reference
        np.testing.assert_allclose(r, rotation_scs_to_world, atol=EXACT)
        np.testing.assert_allclose(frame.origin_in_reference_m, hip, atol=EXACT)
        assert np.dot(r[:, 1], hip - knee) > 0.0  # Y points distal → proximal
        np.testing.assert_allclose(np.cross(r[:, 0], r[:, 1]), r[:, 2], atol=EXACT)  # X×Y=Z
        np.testing.assert_allclose(frame.to_scs(np.stack([hip, knee])), [HIP, KNEE], atol=EXACT)
        np.testing.assert_allclose(frame.to_reference(KNEE), knee, atol=EXACT)


@pytest.mark.parametrize(
    ("proximal", "distal", "right", "anterior", "match"),
    [
        (HIP, HIP, [0.0, 0.0, 1.0], None, "distinct"),
        (HIP, KNEE, [0.0, 2.0, 0.0], None, "right_hint.*parallel"),
        (HIP, KNEE, None, [0.0, -1.0, 0.0], "anterior_hint.*parallel"),
        (HIP, KNEE, [0.0, 0.0, 0.0], None, "right_hint.*non-zero"),
        (HIP, KNEE, None, None, "exactly one"),
        (HIP, KNEE, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], "exactly one"),
        ([np.inf, 0.0, 0.0], KNEE, [0.0, 0.0, 1.0], None, "proximal_joint_centre_m"),
    ],
)
def test_degenerate_segment_frames_are_rejected(proximal, distal, right, anterior, match):
    with pytest.raises(InputError, match=match):
        build_segment_frame(proximal, distal, right, anterior_hint=anterior)


def test_segment_frame_rejects_a_reflection_and_is_read_only():
    with pytest.raises(InputError, match="rotation_scs_to_reference"):
        SegmentFrame(np.zeros(3), np.diag([1.0, 1.0, -1.0]))
    frame = SegmentFrame(np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="read-only"):
        frame.rotation_scs_to_reference[0, 0] = 2.0


@pytest.mark.parametrize("seed", range(5))
def test_relative_rotation_from_translated_landmarks(seed):
    rng = np.random.default_rng(400 + seed)
    rotation_child_to_parent = _random_rotation(seed)
    landmarks_in_child_m = rng.normal(scale=0.1, size=(5, 3))
    # A large translation checks the centring: uncentred points would bias the rotation.
    landmarks_in_parent_m = landmarks_in_child_m @ rotation_child_to_parent.T + [2.0, -1.0, 3.0]
    recovered = relative_rotation_from_landmarks(landmarks_in_parent_m, landmarks_in_child_m)
    # The 2 m offset cancels in centring to about 1e-16 * 2 m; 1e-12 keeps a wide margin.
    np.testing.assert_allclose(recovered, rotation_child_to_parent, atol=EXACT)


def test_two_landmarks_are_not_enough():
    points = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    with pytest.raises(
        InputError, match=r"landmarks_in_child_m/landmarks_in_parent_m.*three non-collinear"
    ):
        relative_rotation_from_landmarks(points + 1.0, points)


def _pose(rng, seed):
    return _random_rotation(seed), rng.normal(size=3)


def test_composition_through_anatomical_frames_gives_the_child_to_parent_rotation():
    rng = np.random.default_rng(500)
    # Ground truth: both SCS in the world, and each ACS placed arbitrarily on its segment.
    rotation_parent_scs_to_world, parent_origin_in_world = _pose(rng, 1)
    rotation_child_scs_to_world, child_origin_in_world = _pose(rng, 2)
    rotation_parent_scs_to_parent_acs, parent_scs_origin_in_acs = _pose(rng, 3)
    rotation_child_scs_to_child_acs, child_scs_origin_in_acs = _pose(rng, 4)

    def world_to_scs(points, rotation, origin):
        return (points - origin) @ rotation

    def scs_to_acs(points, rotation, origin):
        return points @ rotation.T + origin

    # What a table gives: each segment's joint centres and epicondyle direction in its ACS.
    def frame_from_table(rotation_scs_to_acs, origin_in_acs):
        hip, knee, lateral, medial = scs_to_acs(
            np.stack([HIP, KNEE, LATERAL, MEDIAL]), rotation_scs_to_acs, origin_in_acs
        )
        return build_segment_frame(hip, knee, lateral - medial)

    parent_frame = frame_from_table(rotation_parent_scs_to_parent_acs, parent_scs_origin_in_acs)
    child_frame = frame_from_table(rotation_child_scs_to_child_acs, child_scs_origin_in_acs)
    np.testing.assert_allclose(
        child_frame.rotation_scs_to_reference, rotation_child_scs_to_child_acs, atol=EXACT
    )

    # Landmarks near the joint, seen in both anatomical frames.
    shared_in_world = child_origin_in_world + rng.normal(scale=0.05, size=(4, 3))
    in_parent_acs = scs_to_acs(
        world_to_scs(shared_in_world, rotation_parent_scs_to_world, parent_origin_in_world),
        rotation_parent_scs_to_parent_acs,
        parent_scs_origin_in_acs,
    )
    in_child_acs = scs_to_acs(
        world_to_scs(shared_in_world, rotation_child_scs_to_world, child_origin_in_world),
        rotation_child_scs_to_child_acs,
        child_scs_origin_in_acs,
    )
    rotation_child_acs_to_parent_acs = relative_rotation_from_landmarks(
        in_parent_acs, in_child_acs
    )
    composed = compose_scs_rotation(
        parent_frame.rotation_scs_to_reference.T,
        rotation_child_acs_to_parent_acs,
        child_frame.rotation_scs_to_reference,
    )
    expected = rotation_parent_scs_to_world.T @ rotation_child_scs_to_world
    # Landmarks spread over 5 cm about 1 m from the origins: centring costs about one digit
    # (log10 of 1 m / 5 cm), which 1e-12 still covers (observed ~2e-15).
    np.testing.assert_allclose(composed, expected, atol=EXACT)


def test_compose_rejects_a_non_rotation_naming_it():
    with pytest.raises(InputError, match="rotation_child_acs_to_parent_acs"):
        compose_scs_rotation(np.eye(3), 2.0 * np.eye(3), np.eye(3))


def test_rotation_about_z_is_counter_clockwise_seen_from_the_right():
    # +90° about +Z (pointing right, towards a viewer on the right) turns X (forward) into
    # Y (up): counter-clockwise in Winter's sagittal view. Exact up to cos(π/2) ≈ 6e-17.
    np.testing.assert_allclose(
        rotation_about_z(np.pi / 2) @ [1.0, 0.0, 0.0], [0, 1, 0], atol=EXACT
    )
    reference = Rotation.from_rotvec([0.0, 0.0, 0.7]).as_matrix()
    np.testing.assert_allclose(rotation_about_z(0.7), reference, atol=EXACT)


@pytest.mark.parametrize("seed", range(5))
def test_euler_zxy_matches_scipy_intrinsic_sequence_and_round_trips(seed):
    rng = np.random.default_rng(600 + seed)
    angles = rng.uniform([-np.pi, -np.pi / 2 + 0.1, -np.pi], [np.pi, np.pi / 2 - 0.1, np.pi])
    rotation = euler_zxy_to_rotation(angles)
    # scipy's upper-case "ZXY" is the intrinsic Z, then X', then Y'' sequence.
    reference = Rotation.from_euler("ZXY", angles).as_matrix()
    np.testing.assert_allclose(rotation, reference, atol=EXACT)
    # Away from gimbal lock (cos β > 0.09) arcsin/atan2 lose at most ~1e-14.
    np.testing.assert_allclose(rotation_to_euler_zxy(rotation), angles, atol=EXACT)


@pytest.mark.parametrize("beta", [np.pi / 2, -np.pi / 2])
def test_euler_zxy_at_gimbal_lock_reproduces_the_rotation(beta):
    rotation = euler_zxy_to_rotation([0.4, beta, 0.3])
    angles = rotation_to_euler_zxy(rotation)
    assert angles[2] == 0.0  # the documented choice for the undefined angle
    np.testing.assert_allclose(euler_zxy_to_rotation(angles), rotation, atol=EXACT)
