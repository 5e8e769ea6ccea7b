"""``humanbody simulate --opensim-setup``: the underactuated model of single support on a
trial of one's own (OpenSim's subject01_walk1), and the Winter path kept as it was."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from humanbody.cli import main as cli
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

    import humanbody.io.winter
    import humanbody.io.winter_tables

    def refuse(*args, **kwargs):
        raise AssertionError("the trial path loaded Winter's data")

    plots = tmp_path_factory.mktemp("plots")
    saved = (humanbody.io.winter_tables.load_winter, humanbody.io.winter.load_winter_trial)
    out, err = io.StringIO(), io.StringIO()
    try:
        humanbody.io.winter_tables.load_winter = refuse
        humanbody.io.winter.load_winter = refuse
        humanbody.io.winter.load_winter_trial = refuse
        argv = ["simulate", "--opensim-setup", str(SETUP), "--json", "--plots", str(plots)]
        argv += ["--starts", "1", "--max-iterations", "4"]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(argv)
    finally:
        humanbody.io.winter_tables.load_winter, humanbody.io.winter.load_winter_trial = saved
        humanbody.io.winter.load_winter = saved[0]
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
    # Measured with this budget (1 start, 4 evaluations, nominal contact), the ground
    # reaction in the objective: angle RMSE 0.13-2.25° per joint (stance knee the largest),
    # trunk 0.20°, vertical reaction r 0.97 (docs/forward.md: 0.13-2.20° and r 0.96
    # converged). The bounds are about 1.5 times that, inside the single-support targets
    # (2.5-6°); a wrong window or initial state gives errors of degrees to tens of degrees.
    bounds = {
        "stance_hip": 2.5,
        "stance_knee": 3.5,
        "stance_ankle": 2.5,
        "swing_hip": 1.5,
        "swing_knee": 1.5,
        "swing_ankle": 1.2,
    }
    for role, bound in bounds.items():
        assert metrics[f"{role}_angle_rmse_deg"] <= bound, (role, metrics)
    assert metrics["trunk_angle_rmse_deg"] <= 0.75
    # The angle fit alone gave r 0.64: the objective's reaction term is what lifts it.
    assert metrics["grf_vertical_r"] >= 0.9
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
