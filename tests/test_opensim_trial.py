"""A user's own OpenSim trial through the pipeline: the loader against OpenSim 4.6 run in
the same session (its InverseDynamicsTool on the same setup), events against the plates'
20 N crossings, the CLI's outputs, and bad input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from opensim_peer import require_opensim

from humanbody.cli.main import main
from humanbody.exceptions import DataError, HumanbodyError, InputError
from humanbody.io.opensim_trial import load_opensim_trial, moments_from_storage
from humanbody.io.storage import read_storage
from humanbody.pipeline.trial import (
    compute_trial_moment_metrics,
    run_trial_inverse,
    write_moments_sto,
)

DATA = Path(__file__).resolve().parents[1] / "humanbody" / "data" / "opensim_subject01_walk1"
SETUP = DATA / "subject01_Setup_InverseDynamics.xml"


@pytest.fixture(scope="module")
def opensim_moments():
    require_opensim()
    from humanbody.io.opensim_tool import run_opensim_inverse_dynamics

    return run_opensim_inverse_dynamics(SETUP)


@pytest.fixture(scope="module")
def trials():
    require_opensim()
    return {bsip: load_opensim_trial(SETUP, bsip=bsip) for bsip in ("dumas2007", "model")}


def _against_opensim(trial, run):
    reference = moments_from_storage(
        np.asarray(run.time_s), tuple(run.labels), np.asarray(run.values), trial.time_s, "4.6"
    )
    from dataclasses import replace

    trial = replace(trial, reference_moments_Nm=reference)
    result = run_trial_inverse(trial).result
    return (
        compute_trial_moment_metrics(result, trial),
        compute_trial_moment_metrics(result, trial, phase="whole_trial"),
    )


JOINT_KEYS = [f"{p}{j}" for p in ("", "left_") for j in ("hip", "knee", "ankle")]


def test_dumas_moments_against_opensim(trials, opensim_moments):
    """Dumas' inertials, planar model, against OpenSim 4.6's 3-D inverse dynamics of the
    same setup. Issue targets: stance r >= 0.99 everywhere, RMSE <= 0.04 N·m/kg at knee and
    ankle, <= 0.08 at the hip; whole trial r >= 0.97. Measured (docs/validation.md): stance
    r >= 0.9925, RMSE ankle 0.018/0.030, knee 0.028/0.011, hip 0.061/0.060; whole trial
    r >= 0.977: every target met, the bounds are the targets."""
    stance, whole = _against_opensim(trials["dumas2007"], opensim_moments)
    for key in JOINT_KEYS:
        assert stance[f"{key}_moment_r"] >= 0.99, key
        assert whole[f"{key}_moment_r"] >= 0.97, key
    for key in ("ankle", "left_ankle", "knee", "left_knee"):
        assert stance[f"{key}_moment_rmse_Nm_per_kg"] <= 0.04, key
    for key in ("hip", "left_hip"):
        assert stance[f"{key}_moment_rmse_Nm_per_kg"] <= 0.08, key


def test_model_inertials_against_opensim(trials, opensim_moments):
    """The .osim model's own leg inertials: like with like. Issue targets: whole-trial r >=
    0.99 and RMSE <= 0.035 N·m/kg at every joint. Measured: ankles 0.015/0.023, knees
    0.029/0.015, hips 0.031/0.034 (r >= 0.996): the bounds are the targets."""
    _, whole = _against_opensim(trials["model"], opensim_moments)
    for key in JOINT_KEYS:
        assert whole[f"{key}_moment_rmse_Nm_per_kg"] <= 0.035, key
        assert whole[f"{key}_moment_r"] >= 0.99, key


def test_model_inertials_are_closer_to_opensim_in_swing(trials, opensim_moments):
    """In swing the hip moment is the leg's own dynamics: with the model's inertials it must
    be closer to OpenSim than with Dumas' (else the option does nothing)."""
    dumas = _against_opensim(trials["dumas2007"], opensim_moments)[1]
    model = _against_opensim(trials["model"], opensim_moments)[1]
    assert model["hip_moment_rmse_Nm_per_kg"] < dumas["hip_moment_rmse_Nm_per_kg"]
    assert model["left_hip_moment_rmse_Nm_per_kg"] < dumas["left_hip_moment_rmse_Nm_per_kg"]


def _plate_crossings(column):
    """Independent of the loader: the grf file read with numpy, 20 N crossings by linear
    interpolation."""
    storage = read_storage(DATA / "subject01_walk1_grf.mot")
    t, f = np.asarray(storage.time_s), storage.column(column)
    inside = (t >= 0.4) & (t <= 1.6)
    t, f = t[inside], f[inside]
    above = f > 20.0
    edges = np.flatnonzero(np.diff(above.astype(int)))
    times = [t[i] + (20.0 - f[i]) / (f[i + 1] - f[i]) * (t[i + 1] - t[i]) for i in edges]
    rising = [bool(above[i + 1]) for i in edges]
    return [x for x, r in zip(times, rising, strict=True) if r], [
        x for x, r in zip(times, rising, strict=True) if not r
    ]


def test_events_within_one_frame_of_the_crossings(trials):
    """Heel strikes and toe-offs within one IK frame (1/60 s) of each plate's 20 N
    crossings (they are the same crossings at 600 Hz: in fact within 1e-9 s)."""
    trial = trials["dumas2007"]
    for side, column in (("right", "ground_force_vy"), ("left", "1_ground_force_vy")):
        strikes, offs = _plate_crossings(column)
        events = trial.events[side]
        np.testing.assert_allclose(events.heel_strike_s, strikes, atol=1 / 60)
        np.testing.assert_allclose(events.toe_off_s, offs, atol=1 / 60)
    assert trial.single_support_window("right") == pytest.approx(
        (trial.events["left"].toe_off_s[0], trial.events["left"].heel_strike_s[0])
    )


def test_treadmill_frame_changes_no_moment(trials):
    """subject01 walks on a treadmill: its flat feet move back at the belts' 1.13 m/s. The
    trial is expressed in the belts' frame, a Galilean change of frame: every joint moment
    must be the same as in the lab frame (1e-6 N·m: the splines reproduce the added linear
    motion to rounding), and the loaded feet must now stand still."""
    trial = trials["dumas2007"]
    assert trial.notes["belt_velocity_m_s"] == pytest.approx(-1.13, abs=0.05)
    lab = load_opensim_trial(SETUP, treadmill="no")
    assert lab.notes["belt_velocity_m_s"] == 0.0
    moving, still = run_trial_inverse(lab).result, run_trial_inverse(trial).result
    for name, torque in still.joint_torque_Nm.items():
        np.testing.assert_allclose(moving.joint_torque_Nm[name], torque, atol=1e-6)
    # One foot placement each: the right's single support, the left's first one.
    first = trial.time_s < trial.events["right"].heel_strike_s[0]
    for side, rows in (("right", True), ("left", first)):
        flat = trial.phase_mask(side, "single_support") & rows
        ankle_x = trial.reactions[side].measured_foot.origin_in_world_m[flat, 0]
        lab_x = lab.reactions[side].measured_foot.origin_in_world_m[flat, 0]
        assert np.ptp(ankle_x) < 0.25 * np.ptp(lab_x)


def test_the_lumped_upper_body_turns_with_the_torso(trials):
    """The planar pelvis carries the upper body, so it is turned like OpenSim's torso:
    about pelvis_tilt + lumbar_extension (both about the same Z axis; the pelvis's list and
    rotation of a few degrees couple in at second order: 1° bound)."""
    trial = trials["dumas2007"]
    ik = read_storage(DATA / "subject01_walk1_ik.mot")
    rows = (ik.time_s >= 0.4 - 1e-9) & (ik.time_s <= 1.6 + 1e-9)
    expected = np.radians(ik.column("pelvis_tilt") + ik.column("lumbar_extension"))[rows]
    pitch = trial.trajectory.pitch_rad["pelvis"]
    # The coordinates are low-passed at 6 Hz first; the raw file is within 0.3° of that.
    np.testing.assert_allclose(pitch, expected, atol=np.radians(1.0))


def test_trial_subject_and_notes(trials):
    """Mass from the model (72.6 kg), lengths from the posed joints, the hips' separation
    reported (~2 cm here)."""
    trial = trials["dumas2007"]
    assert trial.body_mass_kg == pytest.approx(72.6, rel=1e-9)
    assert 0.40 < trial.subject.segment_length_m("thigh") < 0.50
    assert 0.38 < trial.subject.segment_length_m("shank") < 0.46
    assert 0.0 < trial.notes["hip_separation_max_m"] < 0.05
    assert trial.trajectory.n_samples == 73


def test_cli_inverse_sto_opens_in_opensim(tmp_path, trials):
    """--sto writes OpenSim's column names; OpenSim's own Storage reads it back, equal."""
    opensim = require_opensim()
    sto, csv = tmp_path / "m.sto", tmp_path / "m.csv"
    code = main(["inverse", "--opensim-setup", str(SETUP), "--sto", str(sto), "--csv", str(csv)])
    assert code == 0
    ours = read_storage(sto)
    theirs = opensim.Storage(str(sto))
    assert theirs.getSize() == 73
    labels = theirs.getColumnLabels()
    assert [labels.get(i) for i in range(labels.size())][1:] == list(ours.labels)
    assert "knee_angle_r_moment" in ours.labels and "ankle_angle_l_moment" in ours.labels
    result = run_trial_inverse(trials["dumas2007"]).result
    np.testing.assert_allclose(
        ours.column("knee_angle_r_moment"), result.joint_torque_Nm["right_knee"], rtol=1e-8
    )
    header = csv.read_text().splitlines()[0]
    assert header.startswith("time_s,cycle_pct,right_grf_x_N")
    # A second run refuses to overwrite without --force.
    assert main(["inverse", "--opensim-setup", str(SETUP), "--sto", str(sto)]) != 0


def test_cli_inverse_json_keys(capsys):
    require_opensim()
    assert main(["inverse", "--opensim-setup", str(SETUP), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    for key in JOINT_KEYS:
        assert f"{key}_moment_r" in document["metrics_measured_grf"]
        assert f"{key}_moment_rmse_Nm_per_kg" in document["metrics_measured_grf_whole_trial"]
    assert document["trial"]["events"]["right"]["heel_strike_s"][0] == pytest.approx(
        0.618, abs=0.001
    )


def test_write_moments_sto_is_atomic_and_refuses(tmp_path, trials):
    result = run_trial_inverse(trials["dumas2007"]).result
    path = write_moments_sto(tmp_path / "a.sto", result)
    with pytest.raises(InputError, match="exists"):
        write_moments_sto(path, result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.sto"]


# --- bad input ------------------------------------------------------------------------


def _copy(tmp_path):
    folder = tmp_path / "trial"
    shutil.copytree(DATA, folder)
    return folder


def _edit(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


@pytest.mark.parametrize(
    ("edit", "error", "match"),
    [
        # A column the ExternalLoads names but the data file lacks.
        (
            ("subject01_walk1_grf.xml", "1_ground_force_v", "2_ground_force_v"),
            DataError,
            "2_ground_force_v",
        ),
        # A body the ExternalLoads names but the model lacks.
        (("subject01_walk1_grf.xml", "calcn_l", "calcn_x"), DataError, "calcn_x"),
        # A setup whose files do not exist.
        (
            ("subject01_Setup_InverseDynamics.xml", "subject01_walk1_ik.mot", "nope.mot"),
            InputError,
            "nope.mot",
        ),
        # Degrees declared as radians.
        (("subject01_walk1_ik.mot", "inDegrees=yes", "inDegrees=no"), DataError, "degrees"),
    ],
)
def test_bad_trials_are_named(tmp_path, edit, error, match):
    require_opensim()
    folder = _copy(tmp_path)
    name, old, new = edit
    _edit(folder / name, old, new)
    with pytest.raises(error, match=match):
        load_opensim_trial(folder / SETUP.name)


def test_force_data_must_cover_the_kinematics(tmp_path):
    """Plates that stop at 1.2 s cannot give the reactions of a trial up to 1.6 s."""
    require_opensim()
    folder = _copy(tmp_path)
    path = folder / "subject01_walk1_grf.mot"
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("time")) + 1
    kept = [line for line in lines[start:] if float(line.split()[0]) <= 1.2]
    header = [line.replace("nRows=1501", f"nRows={len(kept)}") for line in lines[:start]]
    path.write_text("\n".join(header + kept) + "\n")
    with pytest.raises(DataError, match="must cover"):
        load_opensim_trial(folder / SETUP.name)


def test_a_foot_never_loaded_is_refused(tmp_path):
    """The left plate's force zeroed: that foot has no stance, its reaction is unknown."""
    require_opensim()
    folder = _copy(tmp_path)
    path = folder / "subject01_walk1_grf.mot"
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("time"))
    labels = lines[start].split()
    column = labels.index("1_ground_force_vy")
    rows = []
    for line in lines[start + 1 :]:
        values = line.split()
        values[column] = "0"
        rows.append("\t".join(values))
    path.write_text("\n".join([*lines[: start + 1], *rows]) + "\n")
    with pytest.raises(DataError, match="left foot's vertical force never exceeds 20 N"):
        load_opensim_trial(folder / SETUP.name)


def test_an_osim_opensim_cannot_load(tmp_path):
    require_opensim()
    folder = _copy(tmp_path)
    (folder / "subject01_simbody.osim").write_text("<OpenSimDocument><Model>broken")
    with pytest.raises(HumanbodyError, match=r"subject01_simbody\.osim"):
        load_opensim_trial(folder / SETUP.name)


def test_bad_trial_through_the_cli_is_one_line(tmp_path, capsys):
    require_opensim()
    folder = _copy(tmp_path)
    _edit(folder / "subject01_walk1_grf.xml", "calcn_l", "calcn_x")
    code = main(["inverse", "--opensim-setup", str(folder / SETUP.name)])
    captured = capsys.readouterr()
    assert code != 0
    assert "calcn_x" in captured.err and "Traceback" not in captured.err
    assert len(captured.err.strip().splitlines()) == 1


def test_bsip_model_needs_a_setup(capsys):
    assert main(["inverse", "--bsip", "model"]) != 0
    assert "--opensim-setup" in capsys.readouterr().err
