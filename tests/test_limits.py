"""Limits: runs that would take hours or more memory than the machine has are refused
before they start, with the reason; a diverging fit says why and what step would do."""

from __future__ import annotations

import numpy as np
import pytest

from humanbody.cli.main import main
from humanbody.dynamics.forward import MAX_STEPS, simulate
from humanbody.exceptions import InputError
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject


@pytest.fixture(scope="module")
def body():
    return load_model(winter_subject())


def test_too_many_steps_are_refused_before_the_first(body):
    with pytest.raises(InputError, match=r"100,000,000 steps, more than max_steps"):
        simulate(body, body.neutral(), np.zeros(body.model.nv), 1e4, 1e-4)
    assert MAX_STEPS < 100_000_000


def test_a_record_larger_than_memory_is_refused(body):
    """5000 s at 0.5 ms: 10⁷ records of ~600 bytes, about 6 GiB; thinned 10×, accepted
    (the refusal is about the record, not the steps)."""
    with pytest.raises(InputError, match=r"5\.\d GiB.*record_every"):
        simulate(body, body.neutral(), np.zeros(body.model.nv), 5000.0, 5e-4)
    with pytest.raises(InputError, match="max_memory_bytes"):
        simulate(body, body.neutral(), np.zeros(body.model.nv), 1.0, 5e-4, max_memory_bytes=1e3)


def test_a_short_run_is_not_refused(body):
    result = simulate(body, body.neutral(), np.zeros(body.model.nv), 0.01, 5e-4)
    assert result.steps == 20


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["tune", "--seed", "-1"], "non-negative"),
        (["tune", "--starts", "1000000000000"], "from 1 to 50"),
        (["simulate", "--dt-s", "1e-7"], "take hours"),
        (["simulate", "--dt-s", "0.1"], "diverges above 2 ms"),
        (["simulate", "--starts", "0"], "from 1 to 20"),
        (["simulate", "--max-iterations", "100000"], "converges within 50"),
    ],
)
def test_cli_refuses_out_of_range_numbers_at_once(argv, words, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    assert words in capsys.readouterr().err


def test_a_diverging_fit_carries_the_step_advice(capsys):
    """Nominal contact (K = 5e4 N/m) at dt = 5 ms diverges in the first steps: the fit's
    error names the joint and the step size that would be stable."""
    code = main(
        ["simulate", "--dt-s", "5e-3", "--contact", "nominal", "--starts", "1",
         "--max-iterations", "2"]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 1
    assert "diverged" in err and "try dt_s ≤" in err


def _params_file(tmp_path, **changes):
    import json

    params = {
        "K_x_N_per_m": 23.4,
        "K_y_N_per_m": 18312.0,
        "D_x_Ns_per_m": 171.4,
        "D_y_Ns_per_m": 0.0,
        "friction_coefficient": 0.25,
    }
    params.update(changes)
    path = tmp_path / "params.json"
    path.write_text(json.dumps({"params": params}), encoding="utf-8")
    return str(path)


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"K_y_N_per_M": 1.0}, "unknown key 'K_y_N_per_M'; did you mean 'K_y_N_per_m'?"),
        ({"sole_0_heel_offset_y_m": 5.0}, "at most 0.15 m"),
        ({"sole_1_offset_x_m": "0.01"}, "must be a number"),
        ({"sole_2_offset_x_m": True}, "must be a number"),
        ({"K_y_N_per_m": True}, "K_y_N_per_m"),
        ({"K_y_N_per_m": 1e12}, "K_y_N_per_m"),
    ],
)
def test_params_files_are_checked_against_their_schema(tmp_path, capsys, changes, words):
    assert main(["inverse", "--params", _params_file(tmp_path, **changes)]) == 1
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "flag", [["--moment-weight", "0.2"], ["--no-friction"], ["--vertical-exponent", "0.6"]]
)
def test_tuning_flags_are_refused_with_params(tmp_path, capsys, flag):
    assert main(["inverse", "--params", _params_file(tmp_path), *flag]) == 1
    assert flag[0] in capsys.readouterr().err


def test_simulate_refuses_an_unwritable_plots_folder_before_the_fit(tmp_path, capsys, monkeypatch):
    """A read-only --plots folder (the probe file refused, as on a read-only mount) is one
    error line at once, not after tens of seconds of fitting."""
    import errno
    import tempfile

    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    assert main(["simulate", "--plots", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "cannot take files: Read-only file system" in err and err.count("\n") == 1
