"""The stages as an API (``humanbody.pipeline.inverse``, ``tune``): their documents are what
the commands print, and their options are checked as the commands check their flags."""

from __future__ import annotations

import json

import numpy as np
import pytest

from humanbody.cli.main import main
from humanbody.contact.params import ContactParams
from humanbody.exceptions import InputError
from humanbody.pipeline.documents import contact_params_document, read_contact_params
from humanbody.pipeline.inverse import InverseOptions, run_inverse, write_inverse_plots
from humanbody.pipeline.tune import TuneOptions


@pytest.fixture()
def params_file(tmp_path):
    contact = ContactParams(5.0e4, 5.0e4, 300.0, 300.0)
    path = tmp_path / "tune.json"
    path.write_text(json.dumps({"params": contact_params_document(contact, np.zeros((4, 2)))}))
    return path


def test_inverse_document_is_what_the_command_prints(params_file, tmp_path, capsys):
    run = run_inverse(InverseOptions(params_path=params_file))
    assert main(["inverse", "--params", str(params_file), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == run.document
    assert run.fit is None and run.trial is None and run.measured is not None
    assert read_contact_params(params_file)[0] == ContactParams(5.0e4, 5.0e4, 300.0, 300.0)
    written = write_inverse_plots(run, tmp_path)
    assert [p.name for p in written] == ["inverse_grf.png", "inverse_torques.png"]


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: InverseOptions(bsip="model"), "--bsip model needs --opensim-setup"),
        (lambda: InverseOptions(params_path="p.json", opensim_setup="s.xml"), "--params applies"),
        (lambda: InverseOptions(params_path="p.json", friction=False), "--no-friction apply"),
        (lambda: TuneOptions(moment_weight=1.5), "moment_weight"),
        (lambda: TuneOptions(vertical_exponent=0), "vertical_exponent"),
        (lambda: TuneOptions(tradeoff=[0.1]), "at least two"),
        (lambda: TuneOptions(n_starts=0), "n_starts"),
        (lambda: TuneOptions(left_foot="both"), "left_foot"),
    ],
)
def test_options_are_checked_at_construction(make, message):
    with pytest.raises(InputError, match=message):
        make()


def test_tune_options_are_the_fit_keywords():
    options = TuneOptions(friction=False, fit_x_offsets=False, n_starts=2, seed=7, tradeoff=(0, 1))
    assert options.tradeoff == (0.0, 1.0)
    assert options.fit_options() == {
        "moment_weight": 0.0,
        "friction": False,
        "left_foot": "shifted_right",
        "vertical_exponent": 1.0,
        "fit_x_offsets": False,
        "n_starts": 2,
        "seed": 7,
    }
