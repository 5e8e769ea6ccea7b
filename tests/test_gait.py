"""Tests of humanbody.trial.gait: Winter's (1990) Appendix A loader, events, phases, stride
helpers.

References are analytic (sines, linear functions, rounding bounds) or identities that the
published tables must satisfy; the documented facts come from humanbody/data/README.md.
"""

from __future__ import annotations

import csv
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from humanbody.exceptions import DataError, InputError
from humanbody.trial.gait import (
    PHASE_NAMES,
    ROSE_GAMBLE_PHASES,
    GaitEvents,
    GaitPhases,
    compute_cycle_pct,
    load_csv_columns,
    load_winter,
    phase_mask,
    resample_cycle,
    shift_half_stride,
)

G = 9.81  # [m/s²], the project's gravity
DT_S = 1.0 / 69.9
DATA = resources.files("humanbody").joinpath("data", "winter1990")
A3 = "winter_A3_segment_kinematics.csv"
A4 = "winter_A4_joint_angles.csv"
A5 = "winter_A5_reaction_forces_moments.csv"
# Half of the last printed digit: Winter prints angles to 0.1° and ω to 0.01 rad/s.
HALF_DIGIT_ANGLE_RAD = math.radians(0.05)
HALF_DIGIT_OMEGA_RAD_S = 0.005


@pytest.fixture(scope="module")
def gait():
    return load_winter()


# --- frames, time, events ---------------------------------------------------------------


def test_frames_and_time(gait):
    assert gait.n_frames == 106
    np.testing.assert_array_equal(gait.frame, np.arange(1, 107))
    assert gait.sample_rate_hz == 69.9
    assert gait.body_mass_kg == 56.7
    assert gait.time_s[0] == 0.0
    # time_s is computed, not read from the rounded column: steps equal 1/69.9 to rounding.
    np.testing.assert_allclose(np.diff(gait.time_s), DT_S, rtol=0, atol=1e-15)


def test_events_match_the_documented_frames(gait):
    assert gait.events.right_heel_contact_frames == (28, 97)
    assert gait.events.right_toe_off_frames == (1, 70)
    # (70 - 28) of 69 frames, exactly.
    assert gait.events.stance_pct == pytest.approx(100.0 * 42 / 69, abs=1e-12)


def test_events_agree_with_the_derived_events_file(gait):
    with (DATA / "winter_gait_events_derived.csv").open(encoding="utf-8") as stream:
        rows = {row["event"]: row for row in csv.DictReader(stream)}
    assert int(rows["HCR (right heel contact)"]["frame"]) == gait.events.stride_start_frame
    assert int(rows["HCR (next)"]["frame"]) == gait.events.stride_end_frame
    assert int(rows["TOR (right toe-off)"]["frame"]) == gait.events.stride_toe_off_frame
    # The file prints percentages to 0.01 %, hence half of that.
    stance = float(rows["stance fraction"]["stride_pct"])
    assert gait.events.stance_pct == pytest.approx(stance, abs=0.005)
    assert stance == pytest.approx(60.87, abs=1e-9)


def test_cycle_pct_and_stride_slice(gait):
    pct = gait.cycle_pct
    assert pct[27] == 0.0  # frame 28
    assert pct[96] == pytest.approx(100.0, abs=1e-12)  # frame 97
    np.testing.assert_allclose(np.diff(pct), 100.0 / 69.0, rtol=1e-12)
    assert np.all(pct[:27] < 0.0) and np.all(pct[97:] > 100.0)
    frames = gait.frame[gait.stride_slice]
    assert (frames[0], frames[-1], frames.size) == (28, 97, 70)
    assert np.diff(gait.time_s[gait.stride_slice]).size == 69
    np.testing.assert_allclose(compute_cycle_pct([28.0, 62.5, 97.0], gait.events), [0, 50, 100])


def test_gait_events_validation():
    with pytest.raises(InputError, match="two heel contacts"):
        GaitEvents((28,), (70,))
    with pytest.raises(InputError, match="no toe-off between"):
        GaitEvents((28, 97), (1, 100))
    with pytest.raises(InputError, match="strictly increasing"):
        GaitEvents((97, 28), (70,))


# --- phases -----------------------------------------------------------------------------


def test_rose_gamble_phase_fractions():
    # Half-open intervals on a 0.001 % grid: each duration is hit to one grid step.
    grid = np.linspace(0.0, 100.0, 100_001)[:-1]
    expected = {
        "stance": 62.0,
        "swing": 38.0,
        "double_support": 24.0,
        "first_double_support": 12.0,
        "single_support": 38.0,
        "second_double_support": 12.0,
    }
    for phase in PHASE_NAMES:
        share = 100.0 * ROSE_GAMBLE_PHASES.mask(grid, phase).mean()
        assert share == pytest.approx(expected[phase], abs=2e-3), phase
    assert ROSE_GAMBLE_PHASES.double_support_pct == pytest.approx(24.0)


@pytest.mark.parametrize("phases", [ROSE_GAMBLE_PHASES, GaitPhases("x", 10.0, 50.0, 60.0)])
def test_phases_partition_the_cycle(phases):
    pct = np.linspace(-150.0, 250.0, 4001)
    parts = [phase_mask(phases, pct, p) for p in PHASE_NAMES[3:]] + [phases.mask(pct, "swing")]
    np.testing.assert_array_equal(np.sum(parts, axis=0), 1)
    np.testing.assert_array_equal(phases.mask(pct, "stance"), np.any(parts[:3], axis=0))
    np.testing.assert_array_equal(phases.mask(pct, "double_support"), parts[0] | parts[2])


def test_measured_phases_by_half_stride_symmetry(gait):
    phases = gait.measured_phases
    assert phases.toe_off_pct == pytest.approx(100.0 * 42 / 69, abs=1e-12)
    assert phases.opposite_heel_contact_pct == 50.0
    assert phases.opposite_toe_off_pct == pytest.approx(100.0 * 42 / 69 - 50.0, abs=1e-12)
    assert phases.opposite_toe_off_pct == pytest.approx(10.87, abs=0.005)  # README rounding


def test_stance_mask_is_where_the_force_plate_is_loaded(gait):
    # Frames 1..96: the stance mask over the measured timing must coincide with a nonzero
    # vertical GRF (first at frame 28, last at 69). Frame 97 starts the next stance, which
    # missed the force plate, so it is left out. Frame 1 (−39.1 %) wraps to toe-off.
    stance = gait.measured_phases.mask(gait.cycle_pct, "stance")
    np.testing.assert_array_equal(stance[:96], gait.reactions.force_plate_loaded[:96])


def test_gait_phases_validation():
    with pytest.raises(InputError, match="opposite_toe_off_pct <"):
        GaitPhases("bad", 50.0, 12.0, 62.0)
    with pytest.raises(InputError, match="toe_off_pct"):
        GaitPhases("bad", 12.0, 50.0, 120.0)
    with pytest.raises(InputError, match="phase"):
        ROSE_GAMBLE_PHASES.mask([0.0], "flight")


# --- identities of the published tables -------------------------------------------------


def test_hip_angle_is_thigh_minus_hat(gait):
    # README: hip = θ_thigh − θ_HAT. All three are printed to 0.1°, so each carries up to
    # 0.05° rounding: the identity holds to 3 × 0.05° = 0.15° (plus float noise).
    hip = gait.joints["hip"].theta_rad
    thigh = gait.segments["thigh"].theta_rad
    hat = gait.segments["half_hat"].theta_rad
    assert np.max(np.abs(hip - (thigh - hat))) <= 3 * HALF_DIGIT_ANGLE_RAD + 1e-12


def test_angles_are_radians_in_range(gait):
    for name, segment in gait.segments.items():
        # Absolute segment angles from +x, counter-clockwise: the trial's segments all point
        # upward-ish, into (0, π).
        assert np.all((segment.theta_rad > 0.0) & (segment.theta_rad < math.pi)), name


@pytest.mark.parametrize(
    ("table", "name"),
    [("segments", s) for s in ("foot", "leg", "thigh", "half_hat")]
    + [("joints", j) for j in ("ankle", "knee", "hip")],
)
def test_central_difference_of_theta_gives_omega(gait, table, name):
    # If Winter's ω is the central difference of the unrounded angle, the only discrepancy
    # from the printed numbers is rounding: |e_{i+1} − e_{i−1}|/(2Δt) ≤ 0.05°/Δt for the
    # angle plus 0.005 rad/s for ω itself, i.e. 0.066 rad/s at 69.9 Hz.
    kin = getattr(gait, table)[name]
    slope = (kin.theta_rad[2:] - kin.theta_rad[:-2]) / (2.0 * DT_S)
    error = slope - kin.omega_rad_s[1:-1]
    bound = HALF_DIGIT_ANGLE_RAD / DT_S + HALF_DIGIT_OMEGA_RAD_S
    assert np.max(np.abs(error)) <= bound
    # Uniform rounding noise: RMS = sqrt(2)·(0.1°/√12)/(2Δt) ⊕ 0.01/√12 ≈ 0.025 rad/s. The
    # RMS of 104 samples scatters by ~7 %, so 0.03 still rejects a systematic difference.
    expected_rms = math.hypot(
        math.sqrt(2.0) * math.radians(0.1) / math.sqrt(12.0) / (2.0 * DT_S),
        0.01 / math.sqrt(12.0),
    )
    assert expected_rms == pytest.approx(0.025, abs=1e-3)
    assert np.sqrt(np.mean(error**2)) <= 0.03


def test_vertical_grf_double_hump_in_body_weights(gait):
    # README: peaks 1.087 and 1.100 body weight, trough 0.651 (3 decimals, so ±0.0005; the
    # forces' 0.1 N rounding adds 1e-4 BW).
    ry_bw = gait.reactions.grf_in_world_N[:, 1] / (gait.body_mass_kg * G)
    stance = ry_bw[27:69]  # frames 28..69
    middle = len(stance) // 2
    first = int(np.argmax(stance[:middle]))
    second = middle + int(np.argmax(stance[middle:]))
    assert stance[first] == pytest.approx(1.087, abs=6e-4)
    assert stance[second] == pytest.approx(1.100, abs=6e-4)
    assert stance[first : second + 1].min() == pytest.approx(0.651, abs=6e-4)


def test_action_equals_reaction(gait):
    # The book prints the reaction as the negated action, so the identity is exact.
    force, moment = gait.reactions.joint_force_N, gait.reactions.joint_moment_Nm
    for distal, proximal in (("foot_ankle", "leg_ankle"), ("leg_knee", "thigh_knee")):
        np.testing.assert_array_equal(force[distal], -force[proximal])
        np.testing.assert_array_equal(moment[distal], -moment[proximal])


def test_cop_is_nan_off_the_force_plate(gait):
    cop, loaded = gait.reactions.cop_x_m, gait.reactions.force_plate_loaded
    assert np.all(np.isnan(cop[~loaded])) and np.all(np.isfinite(cop[loaded]))
    assert np.flatnonzero(loaded)[[0, -1]].tolist() == [27, 68]  # frames 28 and 69
    # The CoP lies under the foot: between the heel marker at heel contact and the toe.
    heel_x = gait.markers_m["heel"][27, 0]
    toe_x = gait.markers_m["toe"][loaded, 0].max()
    assert np.all((cop[loaded] >= heel_x - 0.01) & (cop[loaded] <= toe_x))


def test_potential_energy_is_mgy_with_the_body_mass(gait):
    # A.6 PE = m·g·y_com. Least-squares m over the trial for the two heavy segments, against
    # Winter's Table 4.1 fractions (thigh 0.100, HAT 0.678, of which ½ per side) × 56.7 kg.
    # y is printed to 1 mm (≤ 0.08 % of y) and PE to 0.1 J (≤ 0.15 %); a fit over 106 frames
    # averages these, so 0.2 % is generous yet rejects another body mass by 0.1 kg.
    # Foot and leg PE are left out: they fit 0.0140 and 0.0470 rather than 0.0145 and 0.0465,
    # so A.6 used slightly different masses for them.
    for name, fraction in (("thigh", 0.100), ("half_hat", 0.678 / 2)):
        y = gait.segments[name].com_m[:, 1]
        pe = gait.energies[name].potential_J
        mass_kg = float(pe @ y) / float(y @ y) / G
        assert mass_kg == pytest.approx(fraction * gait.body_mass_kg, rel=2e-3), name


def test_energy_total_is_the_sum_of_its_terms(gait):
    # Four numbers, each printed to 0.1 J: 4 × 0.05 J.
    for name, energy in gait.energies.items():
        total = energy.potential_J + energy.translational_J + energy.rotational_J
        assert np.max(np.abs(total - energy.total_J)) <= 0.2 + 1e-9, name


def test_markers_in_metres_and_aligned_by_frame(gait):
    # A.1 raw (cm → m) against the filtered/smoothed markers: digitising noise and
    # filtering give up to 1.5 cm here (the toe is the fastest marker); 2 cm is far below a
    # cm/m slip (×100) and below the ≥ 6.9 cm that one frame of misalignment of the smoothed
    # file (0.0143 s steps, aligned by row) would cause for mt5 and toe.
    assert set(gait.markers_m) == set(gait.raw_markers_m)
    for name, xy in gait.markers_m.items():
        assert xy.shape == (106, 2)
        assert np.max(np.abs(xy - gait.raw_markers_m[name])) < 0.02, name
    assert set(gait.marker_velocity_m_s) == {"ribcage", "hip", "knee", "fibula", "ankle", "heel"}


def test_arrays_and_mappings_are_read_only(gait):
    with pytest.raises(ValueError, match="read-only"):
        gait.segments["foot"].theta_rad[0] = 0.0
    with pytest.raises(TypeError):
        gait.markers_m["hip"] = np.zeros((106, 2))
    with pytest.raises(AttributeError):
        gait.body_mass_kg = 60.0


# --- shift_half_stride ------------------------------------------------------------------

N_STRIDE = 70  # Winter's stride: frames 28..97, 69 intervals
PHASE = np.linspace(0.0, 1.0, N_STRIDE)
SINE = np.sin(2.0 * np.pi * PHASE)
# Periodic cubic spline interpolation error of a unit sine: (5/384)·h⁴·max|f⁗| with
# h = 1/69 of a period and f⁗ = (2π)⁴ → 8.9e-7 per interpolation.
SPLINE_ERROR = 5.0 / 384.0 * (2.0 * np.pi / 69.0) ** 4


def test_spline_shift_half_stride_of_a_sine_is_its_negative():
    assert SPLINE_ERROR == pytest.approx(8.9e-7, rel=0.01)
    np.testing.assert_allclose(shift_half_stride(SINE), -SINE, rtol=0, atol=SPLINE_ERROR)


def test_spline_shift_twice_is_the_identity():
    # Two interpolations: the second interpolates the first result (off by ≤ SPLINE_ERROR,
    # amplified by at most the cubic-spline Lebesgue constant ~1.55) plus its own error.
    twice = shift_half_stride(shift_half_stride(SINE))
    np.testing.assert_allclose(twice, SINE, rtol=0, atol=2.6 * SPLINE_ERROR)
    # One full-stride shift lands back on the samples: identity to float rounding.
    np.testing.assert_allclose(shift_half_stride(SINE, fraction=1.0), SINE, atol=1e-12)


def test_linear_shift_twice_is_a_known_attenuation():
    # At half-sample offsets linear interpolation averages two neighbours: one shift gives
    # −sin(·)·cos(π/69), two give sin(·)·cos²(π/69), exactly (to float rounding).
    damping = math.cos(math.pi / 69.0)
    once = shift_half_stride(SINE, method="linear")
    np.testing.assert_allclose(once, -damping * SINE, atol=1e-12)
    twice = shift_half_stride(once, method="linear")
    np.testing.assert_allclose(twice, damping**2 * SINE, atol=1e-12)


def test_shift_direction_is_forward_in_the_cycle():
    # The result at phase s is the input at s + fraction: sin(2π(s + ¼)) = cos(2πs).
    quarter = shift_half_stride(SINE, fraction=0.25)
    np.testing.assert_allclose(quarter, np.cos(2.0 * np.pi * PHASE), atol=SPLINE_ERROR)


def test_detrend_keeps_the_progression_in_place():
    # A marker x = stride progression + periodic sway: only the sway is shifted.
    ramp = 0.3 + 1.414 * PHASE
    signal = np.column_stack([ramp + 0.05 * SINE, SINE])
    shifted = shift_half_stride(signal)
    assert shifted.shape == signal.shape
    np.testing.assert_allclose(shifted[:, 0], ramp - 0.05 * SINE, atol=0.05 * SPLINE_ERROR)
    np.testing.assert_allclose(shifted[:, 1], -SINE, atol=SPLINE_ERROR)


def test_without_detrend_the_first_sample_closes_the_period():
    broken = SINE.copy()
    broken[-1] = 7.0  # e.g. a GRF sample missing from the force plate
    np.testing.assert_allclose(
        shift_half_stride(broken, detrend=False), shift_half_stride(SINE), atol=1e-12
    )


def test_shift_rejects_bad_input():
    with pytest.raises(InputError, match="method"):
        shift_half_stride(SINE, method="cubic")
    with pytest.raises(InputError, match="at least 4"):
        shift_half_stride([1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="finite"):
        shift_half_stride(np.r_[SINE[:-1], np.nan])


def test_left_hip_from_the_data(gait):
    # At right heel contact the left leg is at mid-stride: its hip is extended while the
    # right hip is flexed.
    hip = gait.joints["hip"].theta_rad[gait.stride_slice]
    left = shift_half_stride(hip)
    assert left[0] < 0.0 < hip[0]
    # With detrending, left[0] = hip(T/2) − (hip[-1] − hip[0])/2. hip(T/2) lies between
    # samples 34 and 35; their mean differs from it by ≤ h²/8·max|α| (0.056° here).
    closure = hip[-1] - hip[0]
    curvature = DT_S**2 / 8.0 * np.max(np.abs(gait.joints["hip"].alpha_rad_s2))
    assert left[0] == pytest.approx(hip[34:36].mean() - closure / 2.0, abs=curvature)


# --- resample_cycle ---------------------------------------------------------------------


def test_resample_cycle_is_exact_on_linear_functions():
    rng = np.random.default_rng(1990)
    pct = np.sort(np.r_[-10.0, 110.0, rng.uniform(-10.0, 110.0, 40)])
    values = np.column_stack([2.5 - 0.03 * pct, 1.0 + 4.0 * pct])
    out = resample_cycle(pct, values, n_points=51)
    grid = np.linspace(0.0, 100.0, 51)
    # Linear interpolation reproduces lines up to float rounding of values ~400.
    np.testing.assert_allclose(
        out, np.column_stack([2.5 - 0.03 * grid, 1.0 + 4.0 * grid]), rtol=0, atol=1e-12 * 400
    )


def test_resample_cycle_on_the_stride(gait):
    s = gait.stride_slice
    out = resample_cycle(gait.cycle_pct[s], gait.time_s[s])
    # Time is linear in cycle percent: t = t_HC + T·pct/100.
    expected = gait.time_s[27] + 69 * DT_S * np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(out, expected, atol=1e-12)
    cop = resample_cycle(gait.cycle_pct[s], gait.reactions.cop_x_m[s])
    # The NaN (off-plate) samples reach only grid points between or on them.
    assert np.isfinite(cop[0]) and np.isnan(cop[-1])
    assert np.all(np.isfinite(cop[: int(100 * 41 / 69) + 1]))


def test_resample_cycle_rejects_bad_input():
    with pytest.raises(InputError, match="cover 0 to 100"):
        resample_cycle([10.0, 100.0], [1.0, 2.0])
    with pytest.raises(InputError, match="increasing"):
        resample_cycle([0.0, 50.0, 50.0, 100.0], [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(InputError, match="samples along axis 0"):
        resample_cycle([0.0, 100.0], [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="n_points"):
        resample_cycle([0.0, 100.0], [1.0, 2.0], n_points=1)


# --- malformed copies -------------------------------------------------------------------


@pytest.fixture
def copy_dir(tmp_path):
    for item in DATA.iterdir():
        if item.name.endswith(".csv"):
            (tmp_path / item.name).write_text(item.read_text(encoding="utf-8"), encoding="utf-8")
    return tmp_path


def _rewrite(path: Path, edit) -> None:
    with path.open(newline="", encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    rows = edit(rows)
    with path.open("w", newline="", encoding="utf-8") as stream:
        csv.writer(stream).writerows(rows)


def _scale_column(path: Path, column: str, factor: float) -> None:
    def edit(rows):
        index = rows[0].index(column)
        for row in rows[1:]:
            row[index] = repr(float(row[index]) * factor)
        return rows

    _rewrite(path, edit)


def test_a_copy_loads_like_the_package_data(copy_dir, gait):
    copy = load_winter(copy_dir)
    assert copy.source == str(copy_dir)
    np.testing.assert_array_equal(copy.markers_m["toe"], gait.markers_m["toe"])
    np.testing.assert_array_equal(copy.reactions.cop_x_m, gait.reactions.cop_x_m)


def test_missing_column(copy_dir):
    _rewrite(copy_dir / A4, lambda rows: [r[:4] + r[5:] for r in rows])  # ankle_omega_rad_s
    with pytest.raises(DataError, match=rf"{A4}.*ankle_omega_rad_s"):
        load_winter(copy_dir)


@pytest.mark.parametrize("cell", ["nan", "", "abc"])
def test_nan_or_empty_cell(copy_dir, cell):
    def edit(rows):
        rows[40][rows[0].index("thigh_com_y_m")] = cell
        return rows

    _rewrite(copy_dir / A3, edit)
    with pytest.raises(DataError, match=rf"{A3}: column 'thigh_com_y_m', line 41"):
        load_winter(copy_dir)


def test_missing_rows(copy_dir):
    _rewrite(copy_dir / A5, lambda rows: rows[:-10])
    with pytest.raises(DataError, match=rf"{A5}: 96 data rows, expected 106"):
        load_winter(copy_dir)


def test_truncated_row(copy_dir):
    _rewrite(copy_dir / A5, lambda rows: [*rows[:-1], rows[-1][:10]])
    with pytest.raises(DataError, match=rf"{A5}: line 107 is truncated, column 'leg_ankle_RY_N'"):
        load_winter(copy_dir)


@pytest.mark.parametrize(
    ("filename", "column", "factor", "message"),
    [
        # ω in deg/s: 7.7 rad/s becomes 441, beyond the 50 rad/s plausibility limit.
        (A3, "foot_omega_rad_s", 180.0 / math.pi, "foot_omega_rad_s' reaches"),
        # HAT α in deg/s² stays below the 2000 rad/s² limit (16 → 916): caught by the
        # derivative check against ω instead.
        (A3, "halfHAT_alpha_rad_s2", 180.0 / math.pi, "halfHAT_alpha_rad_s2' is 57.3 times"),
        # A θ column holding radians under a _deg name: ω is 57.3× its derivative.
        (A4, "hip_theta_deg", math.pi / 180.0, "hip_omega_rad_s' is 57.3 times .*hip_theta_deg"),
        # Angles beyond a full turn after conversion.
        (A3, "leg_theta_deg", 10.0, "leg_theta_deg' reaches .* rad"),
        # Marker positions in cm in a metre column.
        ("winter_A2_filtered_markers.csv", "heel_x_m", 100.0, "heel_x_m' reaches"),
    ],
)
def test_wrong_units(copy_dir, filename, column, factor, message):
    _scale_column(copy_dir / filename, column, factor)
    with pytest.raises(DataError, match=rf"{filename}: column '{message}"):
        load_winter(copy_dir)


def test_events_must_agree_between_tables(copy_dir):
    def edit(rows):
        rows[28][0], rows[29][0] = "", "HCR"  # HCR moved from frame 28 to 29 in A.5 only
        return rows

    _rewrite(copy_dir / A5, edit)
    with pytest.raises(DataError, match="column 'event' disagrees"):
        load_winter(copy_dir)


def test_unknown_event_label(copy_dir):
    def edit(rows):
        rows[5][0] = "XYZ"
        return rows

    _rewrite(copy_dir / A4, edit)
    with pytest.raises(DataError, match=rf"{A4}: column 'event', line 6: unknown event 'XYZ'"):
        load_winter(copy_dir)


def test_frames_out_of_order(copy_dir):
    _rewrite(copy_dir / A3, lambda rows: [rows[0], rows[2], rows[1], *rows[3:]])
    with pytest.raises(DataError, match=rf"{A3}: column 'frame' must count frames"):
        load_winter(copy_dir)


def test_missing_file(copy_dir):
    (copy_dir / A4).unlink()
    with pytest.raises(DataError, match=rf"{A4}: cannot read the file"):
        load_winter(copy_dir)


def test_load_csv_columns_is_generic(tmp_path):
    path = tmp_path / "mine.csv"
    path.write_text("label,a_m,b_deg\nx,1,2\n,3,4\n", encoding="utf-8")
    table = load_csv_columns(path, ["a_m", "b_deg"], text=["label"], n_rows=2)
    np.testing.assert_array_equal(table["a_m"], [1.0, 3.0])
    assert table["label"].tolist() == ["x", ""]
    with pytest.raises(DataError, match=r"mine\.csv: missing column"):
        load_csv_columns(path, ["c_m"])


@pytest.mark.parametrize("n_samples", [4, 70, 101])
@pytest.mark.parametrize("fraction", [0.5, 0.25, 1.0])
def test_spline_shift_is_the_periodic_cubic_spline(n_samples, fraction):
    # The shift is applied as a cached linear map of the samples; it must be the periodic
    # cubic spline itself, to rounding: 1e-12 on O(1) random data allows ~1e3 ulp for the
    # different order of the same sums.
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(7)
    values = rng.normal(size=(n_samples, 3)) + np.linspace(0.0, 2.0, n_samples)[:, None]
    phase = np.linspace(0.0, 1.0, n_samples)
    for detrend in (True, False):
        trend = values[0] + np.outer(phase, values[-1] - values[0]) if detrend else values[0]
        periodic = values - trend
        periodic[-1] = periodic[0]
        spline = CubicSpline(phase, periodic, bc_type="periodic", axis=0)
        expected = spline(np.mod(phase + fraction, 1.0)) + trend
        shifted = shift_half_stride(values, fraction=fraction, detrend=detrend)
        np.testing.assert_allclose(shifted, expected, rtol=0, atol=1e-12)
