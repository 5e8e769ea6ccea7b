"""Replay of an OpenSim trial (``humanbody replay --opensim-setup``): OpenSim's subject01
walk, its measured reactions as one arrow per loaded foot.

The browser test checks the picture against where a pinhole camera on the subject's right
(world +Z, level with the look-at point, +X to the right of the screen, +Y up) *should*
show the arrow and the segments, written out here independently of the replay's own
rotations (as in ``tests/test_replay.py``). It renders the trial in the middle of each
single support, where exactly one foot is loaded: the magenta pixels must then be one
arrow, from the loaded foot's centre of pressure along its measured force.
"""

from __future__ import annotations

from pathlib import Path

import browser  # tests/browser.py, on sys.path under pytest
import numpy as np
import pinocchio as pin
import pytest
from browser import colour_mask, hue_mask, project
from opensim_peer import require_opensim

import humanbody
from humanbody.cli.replay import main as cli_main
from humanbody.exceptions import InputError
from humanbody.model.urdf import SEGMENT_COLOURS
from humanbody.replay.html import build_static_visualizer, write_replay_html
from humanbody.replay.scene import FORCE_COLOUR, FORCE_SCALE_M_PER_N, build_scene, link_ellipsoid
from humanbody.replay.sources import replay_from_inverse
from humanbody.replay.trajectory import ReplayTrajectory

DATA = Path(humanbody.__file__).resolve().parent / "data" / "opensim_subject01_walk1"
SETUP = DATA / "subject01_Setup_InverseDynamics.xml"
SIZE = (800, 600)
SIDES = ("right", "left")


@pytest.fixture(scope="module")
def trial():
    require_opensim()
    from humanbody.io.opensim_trial import load_opensim_trial

    return load_opensim_trial(SETUP)


@pytest.fixture(scope="module")
def replay(trial):
    """(body, measured inverse dynamics, replay trajectory) as the CLI builds them."""
    from humanbody.dynamics.inverse import inverse_dynamics
    from humanbody.model.load import load_model
    from humanbody.replay.sources import replay_from_trial

    body = load_model(trial.subject)
    motion = replay_from_trial(body, trial)
    result = inverse_dynamics(
        body,
        trial.trajectory,
        measured_grf=trial,
        left_foot="model",
        periodic=False,
    )
    return body, result, motion


@pytest.fixture(scope="module")
def scene(replay):
    return build_scene(build_static_visualizer(), replay[0], forces=True)


def single_support_times(trial) -> dict[str, float]:
    """Middle of each foot's single support inside the trial: foot → time [s]."""
    right, left = trial.events["right"], trial.events["left"]
    # subject01: the left foot carries the start alone until the right heel strikes; the
    # right foot alone from the left toe-off to the left heel strike.
    assert left.initially_loaded and not right.initially_loaded
    right_strike = right.heel_strike_s[0]
    left_off = left.toe_off_s[0]
    left_strike = left.heel_strike_s[left.heel_strike_s > left_off][0]
    return {
        "left": 0.5 * (trial.trajectory.time_s[0] + right_strike),
        "right": 0.5 * (left_off + left_strike),
    }


# --------------------------------------------------------------------------- image helpers


def ellipsoid_centres(body, q: np.ndarray) -> dict[str, np.ndarray]:
    data = body.create_data()
    pin.framesForwardKinematics(body.model, data, q)
    return {
        link: data.oMf[body.frame_id(link)].act(link_ellipsoid(body, link).centre_m)
        for link in SEGMENT_COLOURS
    }


def pelvis_x(body, q: np.ndarray) -> float:
    data = body.create_data()
    pin.framesForwardKinematics(body.model, data, q)
    return float(data.oMf[body.frame_id("pelvis")].translation[0])


# --------------------------------------------------------------------------- pure tests


def test_arrows_only_where_a_foot_is_loaded(trial, replay):
    _, result, motion = replay
    n = trial.trajectory.n_samples
    assert motion.time_s.shape == (n,)
    np.testing.assert_array_equal(motion.time_s, trial.trajectory.time_s)
    loaded = {}
    for foot, side in enumerate(SIDES):
        measured = trial.reactions[side]
        # The inverse dynamics applies a foot's reaction where its CoP is known.
        on_plate = np.all(np.isfinite(measured.cop_in_world_m), axis=1)
        loaded[side] = result.grf_in_world_N[side][:, 1] > 0.0
        np.testing.assert_array_equal(
            loaded[side], on_plate & (measured.force_in_world_N[:, 1] > 0)
        )
        force, cop = motion.contact_force_N[:, foot], motion.cop_m[:, foot]
        # Loaded: the measured force itself, from the CoP on the ground under the foot.
        np.testing.assert_allclose(
            force[loaded[side], :2], measured.force_in_world_N[loaded[side], :2], rtol=1e-12
        )
        assert np.all(force[:, 2] == 0.0)
        np.testing.assert_array_equal(cop[loaded[side], 0], result.cop_x_m[side][loaded[side]])
        assert np.all(cop[loaded[side], 1] == 0.0)
        # Unloaded: no arrow.
        assert np.all(force[~loaded[side]] == 0.0)
    both = loaded["right"] & loaded["left"]
    one = loaded["right"] ^ loaded["left"]
    # The trial has double support, single support of each foot, and no flight.
    assert both.sum() >= 5 and one.sum() >= 20 and np.all(both | one)
    assert (loaded["right"] & ~loaded["left"]).any() and (loaded["left"] & ~loaded["right"]).any()


def test_replay_from_inverse_rejects_another_motion(replay, trial):
    body, result, _ = replay
    shorter = ReplayTrajectory(trial.trajectory.time_s[:-1], trial.trajectory.q[:-1])
    with pytest.raises(InputError, match="72 samples"):
        replay_from_inverse(body, shorter, result)


def test_bsip_choices_agree_with_the_loader():
    from humanbody.cli.replay import _BSIP_CHOICES
    from humanbody.io.opensim_trial import BSIP_CHOICES

    assert _BSIP_CHOICES == BSIP_CHOICES


def test_cli_replays_a_trial_and_reports_bad_input(tmp_path, capsys):
    require_opensim()
    out = tmp_path / "trial.html"
    assert cli_main(["--opensim-setup", str(SETUP), "--html", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.stat().st_size > 100_000
    cases = [
        (["--opensim-setup", str(SETUP), "--html", str(out)], "exists"),
        (["--opensim-setup", str(SETUP), "--html", str(out), "--motion", "demo"], "--motion"),
        (["--opensim-setup", str(SETUP), "--html", str(out), "--subject", "winter"], "--subject"),
        (["--html", str(out), "--force", "--bsip", "model"], "--opensim-setup only"),
        (["--opensim-setup", str(tmp_path / "none.xml"), "--html", str(out), "--force"], "none"),
    ]
    for argv, message in cases:
        assert cli_main(argv) == 1, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "Traceback" not in err, err
    assert cli_main(["--opensim-setup", str(SETUP), "--html", str(out), "--force"]) == 0


# --------------------------------------------------------------------------- browser


@pytest.mark.browser
def test_trial_html_draws_the_loaded_foot_and_the_legs(tmp_path, trial, replay, scene):
    browser.require_chromium()
    body, _, motion = replay
    images, samples = {}, {}
    for side, t_s in single_support_times(trial).items():
        k = int(np.argmin(np.abs(motion.time_s - t_s)))
        path = write_replay_html(
            tmp_path / f"{side}.html", body, motion, autoplay=False, start_s=motion.time_s[k]
        )
        images[side] = browser.screenshot(
            path.resolve().as_uri(), tmp_path / f"{side}.png", SIZE, virtual_time_budget_ms=1500
        )
        samples[side] = k
    for side, image in images.items():
        k, foot = samples[side], SIDES.index(side)
        q = motion.q[k]
        other = motion.contact_force_N[k, 1 - foot]
        assert motion.contact_force_N[k, foot, 1] > 300.0 and np.all(other == 0.0)
        # Every segment's colour is on the page.
        for link, rgba in SEGMENT_COLOURS.items():
            if link != "pelvis":
                assert hue_mask(image, rgba).sum() > 100, f"{link} missing at {side} stance"
        # One arrow: from the loaded foot's CoP along its force, 1 m per 1000 N.
        rows, columns = np.nonzero(hue_mask(image, FORCE_COLOUR))
        assert rows.size > 200, f"no force arrow in {side} single support"
        cop = motion.cop_m[k, foot]
        tip_point = cop + FORCE_SCALE_M_PER_N * motion.contact_force_N[k, foot]
        base, tip = project(scene, pelvis_x(body, q), np.array([cop, tip_point]))
        assert abs(rows.max() - base[1]) < 5 and abs(rows.min() - tip[1]) < 5
        along = (rows - base[1]) / (tip[1] - base[1])  # 0 at the base, 1 at the tip
        expected = base[0] + along * (tip[0] - base[0])
        assert np.median(np.abs(columns - expected)) < 4, f"{side} arrow off its line"
    # The legs moved between the two times: the right foot's pixels are where its
    # ellipsoid's centre projects at each time, far apart.
    centroids, predicted = [], []
    for side, image in images.items():
        q = motion.q[samples[side]]
        foot = colour_mask(image, SEGMENT_COLOURS["right_foot"])
        where = project(scene, pelvis_x(body, q), ellipsoid_centres(body, q)["right_foot"])[0]
        near = np.argwhere(foot)[:, ::-1]  # (column, row)
        near = near[np.linalg.norm(near - where, axis=1) < 40]
        assert near.shape[0] > 50, f"right foot not at its projected centre {where} ({side})"
        centroids.append(near.mean(axis=0))
        predicted.append(where)
    assert np.linalg.norm(predicted[0] - predicted[1]) > 40  # meaningful: it moved
    for seen, where in zip(centroids, predicted, strict=True):
        assert np.linalg.norm(seen - where) < 12
