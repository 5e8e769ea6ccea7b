"""Tests of humanbody.io.winter_tables: Winter's (1990) Appendix A loader, the facts its
tables must satisfy, and what a malformed copy raises.

References are analytic (rounding bounds) or identities that the published tables must
satisfy; the documented facts come from humanbody/data/README.md.
"""

from __future__ import annotations

import csv
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from humanbody.exceptions import DataError
from humanbody.io.winter_tables import load_csv_columns, load_winter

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
