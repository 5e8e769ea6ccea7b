"""``humanbody simulate --opensim-setup``: the underactuated model of single support on a
trial of one's own (OpenSim's subject01_walk1), and the Winter path kept as it was."""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from humanbody import cli
from humanbody.exceptions import DataError, InputError
from humanbody.underactuated import ROLES, UnderactuatedConfig, trial_single_support

pytest.importorskip("opensim")

DATA = Path(str(resources.files("humanbody").joinpath("data", "opensim_subject01_walk1")))
SETUP = DATA / "subject01_Setup_InverseDynamics.xml"


@pytest.fixture(scope="module")
def subject01():
    from humanbody.io.opensim_trial import load_opensim_trial

    return load_opensim_trial(SETUP)


def _run(argv, capsys):
    code = cli.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# --- the window ------------------------------------------------------------------------------


def test_the_window_is_the_trials_right_single_support(subject01):
    window = trial_single_support(subject01)
    left = subject01.events["left"]
    # Left toe-off → left heel strike, exactly the trial's events.
    assert window.window_s == (float(left.toe_off_s[0]), float(left.heel_strike_s[0]))
    assert window.window_s == pytest.approx((0.788, 1.245), abs=1e-3)
    # One right heel strike (0.618 s): the cycle is twice the heel strike → opposite heel
    # strike interval, so the window ends at 50 % and starts at 13.6 % (Winter: 12 %).
    strike = float(subject01.events["right"].heel_strike_s[0])
    assert window.cycle_source == "opposite heel strike at 50 %"
    assert window.cycle_start_s == strike
    assert window.cycle_duration_s == pytest.approx(2.0 * (window.window_s[1] - strike))
    assert window.config.end_pct == pytest.approx(50.0, abs=1e-9)
    assert window.config.start_pct == pytest.approx(13.56, abs=0.01)
    assert window.config.stance_side == "right" and window.config.contact_sides == ("right",)
    # The placed trial: the same samples, its cycle % linear in time.
    pct = np.asarray(window.trial.trajectory.cycle_pct)
    time = np.asarray(window.trial.time_s)
    np.testing.assert_allclose(pct, 100.0 * (time - strike) / window.cycle_duration_s)
    np.testing.assert_array_equal(window.trial.trajectory.q, subject01.trajectory.q)
    # The left leg's own single support: right toe-off 1.409 s, no right heel strike after.
    with pytest.raises(DataError, match="no single support of the left leg"):
        trial_single_support(subject01, side="left")
    with pytest.raises(InputError, match="single-support"):
        trial_single_support(subject01, UnderactuatedConfig.stride())


# --- the fit on subject01 ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def trial_run(tmp_path_factory):
    """The command on subject01 with a short budget (one start, 4 evaluations), Winter's
    data made unloadable: the trial path must not read it."""
    import contextlib
    import io

    import humanbody.gait
    import humanbody.io.winter
    import humanbody.trajectory

    def refuse(*args, **kwargs):
        raise AssertionError("the trial path loaded Winter's data")

    plots = tmp_path_factory.mktemp("plots")
    saved = (humanbody.gait.load_winter, humanbody.io.winter.load_winter_trial)
    out, err = io.StringIO(), io.StringIO()
    try:
        humanbody.gait.load_winter = refuse
        humanbody.trajectory.load_winter = refuse
        humanbody.io.winter.load_winter_trial = refuse
        argv = ["simulate", "--opensim-setup", str(SETUP), "--json", "--plots", str(plots)]
        argv += ["--starts", "1", "--max-iterations", "4"]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(argv)
    finally:
        humanbody.gait.load_winter, humanbody.io.winter.load_winter_trial = saved
        humanbody.trajectory.load_winter = saved[0]
    assert code == 0, err.getvalue()
    return json.loads(out.getvalue()), plots


@pytest.mark.slow
def test_the_trial_fit_follows_the_trials_angles(trial_run, subject01):
    report, plots = trial_run
    params, metrics = report["params"], report["metrics"]
    trial = params["trial"]
    assert trial["name"] == "subject01_walk1"
    assert trial["window_s"] == list(trial_single_support(subject01).window_s)
    assert params["contact"]["source"] == "nominal"  # no tuning asked for
    assert params["stance_side"] == "right" and params["end_pct"] == pytest.approx(50.0)
    # The same metric keys as Winter's single support, the torques against OpenSim's
    # stored moments.
    for role in ROLES:
        for stat in (
            "angle_rmse_deg",
            "angle_r",
            "velocity_rmse_rad_s",
            "velocity_r",
            "torque_rmse_Nm_per_kg",
            "torque_r",
        ):
            assert isinstance(metrics[f"{role}_{stat}"], float), (role, stat)
    # Measured with this budget (1 start, 4 evaluations, nominal contact): angle RMSE
    # 0.13-0.57° per joint, trunk 0.24° (docs/forward.md: 0.11-0.53° converged). The
    # bounds are about three times that, far inside Winter's issue-4 targets (2.5-6°);
    # a wrong window or initial state gives errors of degrees to tens of degrees.
    bounds = {
        "stance_hip": 1.5,
        "stance_knee": 1.5,
        "stance_ankle": 1.5,
        "swing_hip": 0.6,
        "swing_knee": 0.6,
        "swing_ankle": 1.2,
    }
    for role, bound in bounds.items():
        assert metrics[f"{role}_angle_rmse_deg"] <= bound, (role, metrics)
    assert metrics["trunk_angle_rmse_deg"] <= 0.75
    assert metrics["upright"] is True
    assert len(report["plots"]) == 2
    for path in report["plots"]:
        assert Path(path).parent == plots and Path(path).read_bytes()[:4] == b"\x89PNG"


# --- a trial without a right single support ----------------------------------------------------


def test_a_trial_without_a_right_single_support_is_a_one_line_error(tmp_path, capsys):
    # The same files over 0.40–0.75 s: the left foot is on the ground throughout (its
    # toe-off is at 0.788 s), so there is no single support of the right leg.
    for name in ("subject01_simbody.osim", "subject01_walk1_grf.mot", "subject01_walk1_grf.xml"):
        (tmp_path / name).symlink_to(DATA / name)
    (tmp_path / "subject01_walk1_ik.mot").symlink_to(DATA / "subject01_walk1_ik.mot")
    text = SETUP.read_text(encoding="utf-8")
    start = text.index("<time_range>")
    end = text.index("</time_range>")
    text = text[:start] + "<time_range> 0.40 0.75 " + text[end:]
    setup = tmp_path / "short_setup.xml"
    setup.write_text(text, encoding="utf-8")
    code, out, err = _run(["simulate", "--opensim-setup", str(setup), "--json"], capsys)
    assert code == 1 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("humanbody simulate: error:")
    # The trial and the events found.
    assert "subject01_walk1" in line and "no single support of the right leg" in line
    assert "toe-offs []" in line and "heel strikes []" in line


def test_trial_only_options_are_refused_on_winters_stride(capsys):
    code, _, err = _run(["simulate", "--bsip", "model"], capsys)
    assert code == 1 and "--opensim-setup" in err and err.count("\n") == 1
    code, _, err = _run(["simulate", "--opensim-setup", str(SETUP), "--stride"], capsys)
    assert code == 1 and "--stride" in err and err.count("\n") == 1


# --- the Winter path, unchanged ----------------------------------------------------------------

# `humanbody simulate --json --starts 1 --max-iterations 3` before the trial layer reached
# the underactuated model (commit 9153cfa): every number but the wall times.
WINTER_QUICK = {
    ".params.model": "single_support",
    ".params.start_pct": 12.0,
    ".params.end_pct": 50.0,
    ".params.stance_side": "right",
    ".params.passive_joints[0]": "stance_knee",
    ".params.passive_joints[1]": "stance_ankle",
    ".params.actuated_joints[0]": "stance_hip",
    ".params.actuated_joints[1]": "swing_hip",
    ".params.actuated_joints[2]": "swing_knee",
    ".params.actuated_joints[3]": "swing_ankle",
    ".params.trunk_pd.role": "stance_hip",
    ".params.trunk_pd.stiffness_Nm_per_rad": 800.0,
    ".params.trunk_pd.damping_Nms_per_rad": 80.0,
    ".params.contact.source": "fitted",
    ".params.contact.K_x_N_per_m": 2241.9651377093487,
    ".params.contact.K_y_N_per_m": 19880.179724975536,
    ".params.contact.D_x_Ns_per_m": 0.0,
    ".params.contact.D_y_Ns_per_m": 0.0,
    ".params.contact.ground_height_m": 0.0,
    ".params.contact.friction_coefficient": None,
    ".params.contact.contact_sides[0]": "right",
    ".params.contact.sole_offsets_m[0][0]": 0.03825421706640339,
    ".params.contact.sole_offsets_m[0][1]": -0.044939504431170514,
    ".params.contact.sole_offsets_m[1][0]": 0.0769692887111183,
    ".params.contact.sole_offsets_m[1][1]": -0.054468134287210236,
    ".params.contact.sole_offsets_m[2][0]": 0.052573640867751986,
    ".params.contact.sole_offsets_m[2][1]": -0.029411816249146773,
    ".params.contact.sole_offsets_m[3][0]": 0.005974010322605805,
    ".params.contact.sole_offsets_m[3][1]": -0.027041135605716297,
    ".params.dt_s": 0.0005,
    ".params.integrator": "semi-implicit-euler",
    ".params.n_starts": 1,
    ".params.iterations": 3,
    ".params.rollouts": 117,
    ".params.cost": 1.1310282001560126,
    ".params.stance_hip_levels_Nm[0]": -10.5768,
    ".params.stance_hip_levels_Nm[1]": 7.4429,
    ".params.stance_hip_levels_Nm[2]": 41.0729,
    ".params.stance_hip_levels_Nm[3]": 8.1152,
    ".params.stance_hip_levels_Nm[4]": 14.5225,
    ".params.stance_hip_levels_Nm[5]": 22.3449,
    ".params.stance_hip_levels_Nm[6]": -5.9326,
    ".params.stance_hip_levels_Nm[7]": 25.8329,
    ".params.swing_hip_levels_Nm[0]": 15.4298,
    ".params.swing_hip_levels_Nm[1]": -20.5909,
    ".params.swing_hip_levels_Nm[2]": -14.7847,
    ".params.swing_hip_levels_Nm[3]": 45.1479,
    ".params.swing_hip_levels_Nm[4]": -23.4557,
    ".params.swing_hip_levels_Nm[5]": 9.8221,
    ".params.swing_hip_levels_Nm[6]": -21.3721,
    ".params.swing_hip_levels_Nm[7]": -38.3858,
    ".params.swing_knee_levels_Nm[0]": 7.2357,
    ".params.swing_knee_levels_Nm[1]": -5.8477,
    ".params.swing_knee_levels_Nm[2]": 2.3333,
    ".params.swing_knee_levels_Nm[3]": 12.3202,
    ".params.swing_knee_levels_Nm[4]": -10.0865,
    ".params.swing_knee_levels_Nm[5]": -0.7048,
    ".params.swing_knee_levels_Nm[6]": -17.1686,
    ".params.swing_knee_levels_Nm[7]": -21.5117,
    ".params.swing_ankle_levels_Nm[0]": 1.0379,
    ".params.swing_ankle_levels_Nm[1]": -0.1623,
    ".params.swing_ankle_levels_Nm[2]": 0.2156,
    ".params.swing_ankle_levels_Nm[3]": 1.3622,
    ".params.swing_ankle_levels_Nm[4]": 0.1209,
    ".params.swing_ankle_levels_Nm[5]": 0.689,
    ".params.swing_ankle_levels_Nm[6]": -0.6473,
    ".params.swing_ankle_levels_Nm[7]": -0.9831,
    ".params.stance_knee_stiffness_Nm_per_rad": 396.2223,
    ".params.stance_knee_damping_Nms_per_rad": 5.14784,
    ".params.stance_knee_rest_angle_deg": -9.5909,
    ".params.stance_ankle_stiffness_Nm_per_rad": 279.5253,
    ".params.stance_ankle_damping_Nms_per_rad": 0.02124,
    ".params.stance_ankle_rest_angle_deg": -2.0408,
    ".metrics.stance_hip_angle_rmse_deg": 2.2124327391504806,
    ".metrics.stance_hip_angle_r": 0.9787555609358697,
    ".metrics.stance_hip_velocity_rmse_rad_s": 1.2227349363328017,
    ".metrics.stance_hip_velocity_r": -0.015849355170536834,
    ".metrics.stance_hip_torque_rmse_Nm_per_kg": 0.4136061791454984,
    ".metrics.stance_hip_torque_r": 0.4586170562867506,
    ".metrics.stance_knee_angle_rmse_deg": 2.221058630675967,
    ".metrics.stance_knee_angle_r": 0.754400312225999,
    ".metrics.stance_knee_velocity_rmse_rad_s": 1.5706430311563355,
    ".metrics.stance_knee_velocity_r": 0.2880457241627955,
    ".metrics.stance_knee_torque_rmse_Nm_per_kg": 0.27525519390757774,
    ".metrics.stance_knee_torque_r": 0.46827775817373996,
    ".metrics.stance_ankle_angle_rmse_deg": 2.8986003079652587,
    ".metrics.stance_ankle_angle_r": 0.8047692328108764,
    ".metrics.stance_ankle_velocity_rmse_rad_s": 5.120698898876456,
    ".metrics.stance_ankle_velocity_r": 0.1130264274685029,
    ".metrics.stance_ankle_torque_rmse_Nm_per_kg": 0.21966901334255648,
    ".metrics.stance_ankle_torque_r": 0.9685307697203606,
    ".metrics.swing_hip_angle_rmse_deg": 2.2412913220355355,
    ".metrics.swing_hip_angle_r": 0.9901551681349259,
    ".metrics.swing_hip_velocity_rmse_rad_s": 0.6698358955715231,
    ".metrics.swing_hip_velocity_r": 0.9260289056479251,
    ".metrics.swing_hip_torque_rmse_Nm_per_kg": 0.4235926730390874,
    ".metrics.swing_hip_torque_r": 0.31628015290695893,
    ".metrics.swing_knee_angle_rmse_deg": 1.1695768546271659,
    ".metrics.swing_knee_angle_r": 0.9993259800786551,
    ".metrics.swing_knee_velocity_rmse_rad_s": 0.4781072070185695,
    ".metrics.swing_knee_velocity_r": 0.9935978424446802,
    ".metrics.swing_knee_torque_rmse_Nm_per_kg": 0.1394205919331799,
    ".metrics.swing_knee_torque_r": 0.6907929524132235,
    ".metrics.swing_ankle_angle_rmse_deg": 0.38904265543598016,
    ".metrics.swing_ankle_angle_r": 0.9992391177295646,
    ".metrics.swing_ankle_velocity_rmse_rad_s": 0.28640591407819144,
    ".metrics.swing_ankle_velocity_r": 0.9693427184059081,
    ".metrics.swing_ankle_torque_rmse_Nm_per_kg": 0.009996618748552594,
    ".metrics.swing_ankle_torque_r": 0.7281332845818884,
    ".metrics.trunk_angle_rmse_deg": 1.1145117510716869,
    ".metrics.trunk_angle_r": 0.9440197500176811,
    ".metrics.trunk_velocity_rmse_rad_s": 0.24195021947038492,
    ".metrics.trunk_end_error_deg": -0.14908508544623025,
    ".metrics.pelvis_min_height_m": 0.883763171927012,
    ".metrics.upright": True,
    ".metrics.steps": 751,
    ".metrics.upright_min_height_m": 0.7,
}


def _numbers(document, prefix=""):
    if isinstance(document, dict):
        for key, value in document.items():
            yield from _numbers(value, f"{prefix}.{key}")
    elif isinstance(document, list):
        for index, value in enumerate(document):
            yield from _numbers(value, f"{prefix}[{index}]")
    else:
        yield prefix, document


@pytest.mark.slow
def test_the_winter_path_gives_the_numbers_it_gave(capsys):
    code, out, _ = _run(["simulate", "--json", "--starts", "1", "--max-iterations", "3"], capsys)
    assert code == 0
    now = {
        k: v
        for k, v in _numbers(json.loads(out))
        if not k.endswith(("wall_s", "fit_wall_s", "command_wall_s"))
    }
    assert set(now) == set(WINTER_QUICK)
    for key, before in WINTER_QUICK.items():
        value = now[key]
        if isinstance(before, float) and isinstance(value, float):
            # Bit-identical on the machine that recorded them; 1e-9 relative leaves room
            # for another BLAS's rounding over three least-squares steps.
            assert math.isclose(value, before, rel_tol=1e-9, abs_tol=1e-12), key
        else:
            assert value == before, key
