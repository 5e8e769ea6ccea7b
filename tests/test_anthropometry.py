"""Body segment inertial parameters: the tables read right, tensors physical, lumping exact."""

import numpy as np
import pytest

from humanbody.exceptions import InputError
from humanbody.model.anthropometry import (
    REFERENCE_HEIGHT_M,
    FootGeometry,
    SegmentInertia,
    Subject,
    compute_body_segments,
    compute_segment_inertia,
    equivalent_ellipsoid,
    load_dumas_table,
    mirror_to_left,
)

SUBJECTS = [Subject("female", 56.7, 1.56), Subject("male", 80.0, 1.80), Subject("female", 70, 1.7)]


@pytest.mark.parametrize("sex", ["female", "male"])
def test_table_fractions_sum_to_one(sex):
    table = load_dumas_table(sex)
    single = ("pelvis", "head_neck", "thorax")
    paired = ("thigh", "shank", "foot", "arm", "forearm", "hand")
    total = sum(table[s].mass_frac for s in single) + 2 * sum(table[s].mass_frac for s in paired)
    # The printed fractions have 3 decimals over 15 segments: they sum to 1 within 0.01.
    assert total == pytest.approx(1.0, abs=0.01)


def test_male_leg_mass_is_corrected():
    assert load_dumas_table("male")["shank"].mass_frac == 0.048


def test_imaginary_radius_enters_negative():
    # Female pelvis r_xy = 0.34j in the table: its signed square is −0.34².
    radii = load_dumas_table("female")["pelvis"].radii_signed_sq
    assert radii[0][1] == pytest.approx(-(0.34**2), rel=1e-12)
    assert radii[1][0] == radii[0][1]


def test_segment_values_equal_table_times_subject():
    subject = Subject("male", 80.0, 1.80)
    row = load_dumas_table("male")["thigh"]
    seg = compute_segment_inertia(subject, "thigh")
    length = row.mean_length_m * 1.80 / REFERENCE_HEIGHT_M["male"]
    assert seg.length_m == pytest.approx(length, rel=1e-15)
    assert seg.mass_kg == pytest.approx(0.123 * 80.0, rel=1e-15)
    np.testing.assert_allclose(seg.com_m, np.array(row.com_frac) * length, rtol=1e-15)
    np.testing.assert_allclose(
        seg.inertia_kg_m2, seg.mass_kg * length**2 * np.array(row.radii_signed_sq), rtol=1e-15
    )


def test_measured_length_overrides_scaling():
    subject = Subject("female", 60, 1.6, segment_lengths_m={"thigh": 0.4})
    assert compute_segment_inertia(subject, "thigh").length_m == 0.4


@pytest.mark.parametrize("subject", SUBJECTS)
@pytest.mark.parametrize("upper_body", [True, False])
def test_every_tensor_is_physical(subject, upper_body):
    body = compute_body_segments(subject, upper_body=upper_body)
    for seg in [body.pelvis, *body.segments.values()]:
        inertia = seg.inertia_kg_m2
        assert np.array_equal(inertia, inertia.T)
        moments = np.linalg.eigvalsh(inertia)
        assert moments.min() > 0, seg.name
        # Triangle inequality of principal moments (a rigid body's must hold); 1e-12 relative
        # leaves room for rounding only.
        a, b, c = np.sort(moments)
        assert a + b >= c * (1 - 1e-12), seg.name


@pytest.mark.parametrize("subject", SUBJECTS)
def test_lumped_body_carries_the_whole_mass(subject):
    body = compute_body_segments(subject, upper_body=True)
    # Exact by construction, to floating-point rounding.
    assert body.total_mass_kg == pytest.approx(subject.body_mass_kg, rel=1e-12)
    without = compute_body_segments(subject, upper_body=False)
    assert without.total_mass_kg == pytest.approx(
        subject.body_mass_kg - body.upper_body_mass_kg, rel=1e-12
    )
    # The upper body is about half the body mass (head, trunk and arms minus the pelvis).
    assert 0.4 < body.upper_body_mass_kg / subject.body_mass_kg < 0.65


def test_lumping_is_the_parallel_axis_theorem():
    """Two point-like bodies on the Y axis: the lumped inertia about Z is known in closed form."""
    from humanbody.model.anthropometry import _lump

    tiny = np.eye(3) * 1e-9
    a = SegmentInertia("a", 2.0, np.zeros(3), tiny)
    b = SegmentInertia("b", 3.0, np.zeros(3), tiny)
    lumped = _lump("ab", [(a, np.array([0.0, 0.0, 0.0])), (b, np.array([0.0, 1.0, 0.0]))])
    assert lumped.com_m == pytest.approx([0.0, 0.6, 0.0])
    # I_zz = m_a·0.6² + m_b·0.4² for points at distance 0.6 and 0.4 from the joint CoM.
    assert lumped.inertia_kg_m2[2, 2] == pytest.approx(2 * 0.36 + 3 * 0.16 + 2e-9, rel=1e-12)
    assert lumped.inertia_kg_m2[1, 1] == pytest.approx(2e-9, rel=1e-9)


def test_left_is_the_mirror_of_right():
    body = compute_body_segments(Subject("male", 75, 1.75))
    right, left = body.segments["right_thigh"], body.segments["left_thigh"]
    assert left.com_m == pytest.approx(right.com_m * [1, 1, -1])
    sign = np.array([[1, 1, -1], [1, 1, -1], [-1, -1, 1]])
    np.testing.assert_array_equal(left.inertia_kg_m2, right.inertia_kg_m2 * sign)
    twice = mirror_to_left(mirror_to_left(right, "x"), "y")
    np.testing.assert_array_equal(twice.inertia_kg_m2, right.inertia_kg_m2)


def test_equivalent_ellipsoid_of_a_known_ellipsoid():
    """A uniform ellipsoid with semi-axes (a, b, c), turned by a known rotation, comes back."""
    from scipy.spatial.transform import Rotation

    m, (a, b, c) = 4.0, (0.3, 0.1, 0.05)
    principal = m / 5 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    turn = Rotation.from_euler("zxy", [0.2, -0.1, 0.15]).as_matrix()
    seg = SegmentInertia("e", m, np.array([0.1, -0.2, 0.0]), turn @ principal @ turn.T)
    ell = equivalent_ellipsoid(seg)
    # Eigen-decomposition in double precision: 1e-12 relative.
    np.testing.assert_allclose(ell.semi_axes_m, [a, b, c], rtol=1e-12)
    np.testing.assert_allclose(np.abs(ell.rotation_axes_to_scs.T @ turn), np.eye(3), atol=1e-12)
    assert np.linalg.det(ell.rotation_axes_to_scs) == pytest.approx(1.0)
    rebuilt = (
        ell.rotation_axes_to_scs
        @ (m / 5 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]))
        @ ell.rotation_axes_to_scs.T
    )
    np.testing.assert_allclose(rebuilt, seg.inertia_kg_m2, atol=1e-14)


def test_sole_points_run_heel_to_toe():
    foot = FootGeometry.from_height(1.7)
    points = foot.sole_points_m()
    assert points.shape == (4, 3)
    assert np.all(np.diff(points[:, 0]) > 0)
    assert np.all(points[:, 1] == -foot.ankle_height_m)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"sex": "other"}, "sex"),
        ({"body_mass_kg": 0.0}, "body_mass_kg"),
        ({"body_mass_kg": -5.0}, "body_mass_kg"),
        ({"body_mass_kg": float("nan")}, "body_mass_kg"),
        ({"height_m": 3.5}, "height_m"),
        ({"height_m": float("nan")}, "height_m"),
        ({"segment_lengths_m": {"thigh": -0.4}}, "segment_lengths_m['thigh']"),
        ({"segment_lengths_m": {"thigh": None}}, "segment_lengths_m['thigh']"),
        ({"segment_lengths_m": {"thigh": float("nan")}}, "segment_lengths_m['thigh']"),
        ({"segment_lengths_m": {"tail": 0.4}}, "segment_lengths_m"),
    ],
)
def test_bad_subject_names_the_field(kwargs, field):
    args = {"sex": "female", "body_mass_kg": 60.0, "height_m": 1.6, **kwargs}
    with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
        Subject(**args)


def test_winter_bsip_option():
    subject = Subject("female", 56.7, 1.56, bsip="winter1990")
    thigh = compute_segment_inertia(subject, "thigh")
    length = subject.segment_length_m("thigh")
    # Winter (1990) table 3.1: thigh 0.100 M, CoM 0.433 L from the hip, ρ = 0.323 L.
    assert thigh.mass_kg == pytest.approx(5.67, rel=1e-12)
    assert thigh.com_m == pytest.approx([0.0, -0.433 * length, 0.0])
    assert thigh.inertia_kg_m2[2, 2] == pytest.approx(5.67 * (0.323 * length) ** 2, rel=1e-12)
    body = compute_body_segments(subject)
    assert body.total_mass_kg == pytest.approx(56.7, rel=1e-12)
    with pytest.raises(InputError, match="bsip"):
        Subject("female", 56.7, 1.56, bsip="dempster")


@pytest.mark.parametrize(("mass_kg", "height_m"), [(1.0, 2.5), (500.0, 0.5), (30.0, 2.0)])
def test_implausible_subject_is_refused_naming_bmi(mass_kg, height_m):
    """BMI 0.16, 2000 and 7.5 kg/m²: outside 12-60, whatever the hard limits allow."""
    with pytest.raises(InputError, match="BMI") as raised:
        Subject("female", mass_kg, height_m)
    assert "check_plausible=False" in str(raised.value)
    subject = Subject("female", mass_kg, height_m, check_plausible=False)
    assert subject.body_mass_kg == mass_kg and subject.height_m == height_m


@pytest.mark.parametrize(("mass_kg", "height_m"), [(5.0, 0.6), (320.0, 2.4)])
def test_implausible_body_mass_is_refused_at_a_plausible_bmi(mass_kg, height_m):
    """BMI 13.9 and 55.6 kg/m² (plausible), but a body mass outside 10-300 kg."""
    with pytest.raises(InputError, match=r"body_mass_kg .* is outside 10 to 300 kg") as raised:
        Subject("male", mass_kg, height_m)
    assert "BMI" not in str(raised.value)
    assert Subject("male", mass_kg, height_m, check_plausible=False).body_mass_kg == mass_kg


def test_plausible_edges_are_accepted():
    assert Subject("female", 12.0 * 1.6**2, 1.6).body_mass_kg == pytest.approx(30.72)
    assert Subject("male", 60.0 * 2.0**2 * 0.999, 2.0).height_m == 2.0
    assert Subject("male", 10.0, 0.8).body_mass_kg == 10.0


def test_override_keeps_the_hard_limits():
    for kwargs in ({"body_mass_kg": 600.0}, {"height_m": 3.0}, {"body_mass_kg": True}):
        args = {"sex": "male", "body_mass_kg": 70.0, "height_m": 1.7, **kwargs}
        with pytest.raises(InputError):
            Subject(**args, check_plausible=False)
    with pytest.raises(InputError, match="check_plausible"):
        Subject("male", 70.0, 1.7, check_plausible="no")


def test_positional_callers_still_work():
    """check_plausible is the last field: the positional order of the others is kept."""
    subject = Subject("female", 56.7, 1.56, None, None, "positional", "winter1990")
    assert subject.bsip == "winter1990" and subject.check_plausible is True
