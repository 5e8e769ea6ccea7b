"""Tests of humanbody.io.opensim_setup: ExternalLoads and InverseDynamicsTool setup files.

References: the shipped subject01 setup and ExternalLoads (values read off the files),
edited copies for each malformed case, and OpenSim's own parsing of the same files
(``opensim.InverseDynamicsTool``, ``opensim.ExternalLoads``).
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import pytest
from opensim_peer import require_opensim

from humanbody.exceptions import DataError, InputError
from humanbody.io.opensim_setup import (
    ExternalForceSpec,
    ExternalLoads,
    check_external_loads_columns,
    read_external_loads,
    read_inverse_dynamics_setup,
)
from humanbody.io.storage import Storage, read_storage

DATA = Path(str(resources.files("humanbody").joinpath("data", "opensim_subject01_walk1")))
SETUP = DATA / "subject01_Setup_InverseDynamics.xml"
LOADS = DATA / "subject01_walk1_grf.xml"
GRF = DATA / "subject01_walk1_grf.mot"


@pytest.fixture
def trial(tmp_path):
    """A copy of the trial's files in tmp_path, to edit."""
    for name in (
        SETUP.name,
        LOADS.name,
        GRF.name,
        "subject01_walk1_ik.mot",
        "subject01_simbody.osim",
    ):
        shutil.copy(DATA / name, tmp_path / name)
    return tmp_path


def edit(path: Path, old: str, new: str) -> Path:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
    return path


# --- the shipped files --------------------------------------------------------------------


def test_shipped_setup():
    setup = read_inverse_dynamics_setup(SETUP)
    assert setup.name == "subject01_walk1"
    assert setup.model_file == DATA / "subject01_simbody.osim" and setup.model_file.is_file()
    assert setup.coordinates_file == DATA / "subject01_walk1_ik.mot"
    assert setup.external_loads_file == LOADS
    assert setup.time_range_s == (0.4, 1.6)
    assert setup.lowpass_cutoff_hz == 6.0
    assert setup.output_gen_force_file == "inverse_dynamics.sto"
    assert setup.results_directory == DATA / "ResultsInverseDynamics"
    assert setup.forces_to_exclude == ("Muscles",)
    assert setup.source == str(SETUP)


def test_shipped_external_loads_and_their_columns():
    loads = read_external_loads(LOADS)
    assert loads.name == "Ex2" and loads.data_file == GRF
    right, left = loads.forces
    assert (right.name, right.applied_to_body) == ("right", "calcn_r")
    assert (left.name, left.applied_to_body) == ("left", "calcn_l")
    assert right.force_labels() == ("ground_force_vx", "ground_force_vy", "ground_force_vz")
    assert right.point_labels() == ("ground_force_px", "ground_force_py", "ground_force_pz")
    assert right.torque_labels() == ("ground_torque_x", "ground_torque_y", "ground_torque_z")
    assert left.force_labels()[0] == "1_ground_force_vx"
    assert left.torque_labels()[2] == "1_ground_torque_z"
    assert right.force_expressed_in_body == right.point_expressed_in_body == "ground"
    grf = read_storage(loads.data_file)
    check_external_loads_columns(loads, grf)
    for force in loads.forces:
        for label in force.force_labels() + force.point_labels() + force.torque_labels():
            assert grf.has(label)


def test_opensim_parses_the_setup_the_same():
    opensim = require_opensim()
    tool = opensim.InverseDynamicsTool(str(SETUP))
    setup = read_inverse_dynamics_setup(SETUP)
    assert tool.getLowpassCutoffFrequency() == setup.lowpass_cutoff_hz
    assert (tool.getStartTime(), tool.getEndTime()) == setup.time_range_s
    assert Path(tool.getModelFileName()).name == setup.model_file.name
    assert Path(tool.getCoordinatesFileName()).name == setup.coordinates_file.name
    assert Path(tool.getExternalLoadsFileName()).name == setup.external_loads_file.name
    assert tool.getOutputGenForceFileName() == setup.output_gen_force_file
    assert tool.getName() == setup.name


def test_opensim_parses_the_external_loads_the_same():
    opensim = require_opensim()
    theirs = opensim.ExternalLoads(str(LOADS), True)
    ours = read_external_loads(LOADS)
    assert theirs.getName() == ours.name
    assert Path(theirs.getDataFileName()).name == ours.data_file.name
    assert theirs.getSize() == len(ours.forces)
    for i, spec in enumerate(ours.forces):
        force = opensim.ExternalForce.safeDownCast(theirs.get(i))
        assert force.getName() == spec.name
        assert force.get_applied_to_body() == spec.applied_to_body
        assert force.get_force_expressed_in_body() == spec.force_expressed_in_body
        assert force.get_point_expressed_in_body() == spec.point_expressed_in_body
        assert force.get_force_identifier() == spec.force_identifier
        assert force.get_point_identifier() == spec.point_identifier
        assert force.get_torque_identifier() == spec.torque_identifier


# --- variants -------------------------------------------------------------------------------


def test_bare_root_and_disabled_force(trial):
    path = trial / LOADS.name
    text = path.read_text()
    start = text.index("<ExternalLoads")
    end = text.index("</ExternalLoads>") + len("</ExternalLoads>")
    bare = trial / "bare.xml"
    bare.write_text('<?xml version="1.0"?>\n' + text[start:end])
    assert [f.name for f in read_external_loads(bare).forces] == ["right", "left"]
    edit(bare, "<isDisabled> false </isDisabled>", "<isDisabled> true </isDisabled>")
    loads = read_external_loads(bare)
    assert [f.name for f in loads.forces] == ["left"]
    assert loads.data_file == trial / GRF.name


def test_bare_setup_root_input_directory_and_no_filtering(trial):
    inputs = trial / "inputs"
    inputs.mkdir()
    for name in ("subject01_walk1_ik.mot", "subject01_simbody.osim", LOADS.name):
        shutil.move(trial / name, inputs / name)
    path = trial / SETUP.name
    edit(
        path,
        "<input_directory>  </input_directory>",
        "<input_directory> inputs </input_directory>",
    )
    edit(path, "      6.00000000 </lowpass", "      -1 </lowpass")
    text = path.read_text()
    start = text.index("<InverseDynamicsTool")
    end = text.index("</InverseDynamicsTool>") + len("</InverseDynamicsTool>")
    path.write_text(text[start:end])
    setup = read_inverse_dynamics_setup(path)
    assert setup.model_file == inputs / "subject01_simbody.osim"
    assert setup.coordinates_file == inputs / "subject01_walk1_ik.mot"
    assert setup.external_loads_file == inputs / LOADS.name
    assert setup.lowpass_cutoff_hz is None
    assert setup.results_directory == trial / "ResultsInverseDynamics"


def test_absent_cutoff_and_external_loads(trial):
    path = trial / SETUP.name
    text = path.read_text()
    for tag in ("lowpass_cutoff_frequency_for_coordinates", "external_loads_file"):
        start = text.index(f"<{tag}>")
        end = text.index(f"</{tag}>") + len(f"</{tag}>")
        text = text[:start] + text[end:]
    path.write_text(text)
    setup = read_inverse_dynamics_setup(path)
    assert setup.lowpass_cutoff_hz is None and setup.external_loads_file is None


# --- malformed setups --------------------------------------------------------------------

SETUP_CASES = {
    # case: (old text, new text, error type, strings the message must contain)
    "malformed_xml": (
        "<results_directory>",
        "<results_directory",
        DataError,
        ["not well-formed", "line 5"],
    ),
    "missing_model": (
        "<model_file> subject01_simbody.osim </model_file>",
        "",
        DataError,
        ["<model_file>"],
    ),
    "missing_coordinates": (
        "<coordinates_file> subject01_walk1_ik.mot </coordinates_file>",
        "<coordinates_file> Unassigned </coordinates_file>",
        DataError,
        ["<coordinates_file>"],
    ),
    "missing_time_range": (
        "<time_range>       0.40000000       1.60000000 </time_range>",
        "",
        DataError,
        ["<time_range>"],
    ),
    "one_time": (
        "0.40000000       1.60000000 </time_range>",
        "0.4 </time_range>",
        DataError,
        ["<time_range>", "two numbers", "'0.4'"],
    ),
    "decreasing_time": (
        "0.40000000       1.60000000 </time_range>",
        "1.6 0.4 </time_range>",
        DataError,
        ["<time_range>", "increase"],
    ),
    "text_time": (
        "0.40000000       1.60000000 </time_range>",
        "0.4 end </time_range>",
        DataError,
        ["<time_range>", "two numbers"],
    ),
    "bad_cutoff": (
        "      6.00000000 </lowpass",
        " six </lowpass",
        DataError,
        ["lowpass_cutoff_frequency_for_coordinates", "'six'"],
    ),
    "zero_cutoff": (
        "      6.00000000 </lowpass",
        " 0 </lowpass",
        DataError,
        ["lowpass_cutoff_frequency_for_coordinates", "> 0"],
    ),
    "model_absent": (
        "<model_file> subject01_simbody.osim </model_file>",
        "<model_file> gone.osim </model_file>",
        InputError,
        ["<model_file>", "gone.osim", "does not exist"],
    ),
    "coordinates_absent": (
        "<coordinates_file> subject01_walk1_ik.mot </coordinates_file>",
        "<coordinates_file> gone.mot </coordinates_file>",
        InputError,
        ["<coordinates_file>", "gone.mot"],
    ),
    "loads_absent": (
        "<external_loads_file> subject01_walk1_grf.xml </external_loads_file>",
        "<external_loads_file> gone.xml </external_loads_file>",
        InputError,
        ["<external_loads_file>", "gone.xml"],
    ),
    "wrong_root": (
        "<InverseDynamicsTool name",
        "<AnalyzeTool name",
        DataError,
        ["<InverseDynamicsTool>"],
    ),
}


@pytest.mark.parametrize("case", sorted(SETUP_CASES))
def test_malformed_setup(trial, case):
    old, new, error_type, expected = SETUP_CASES[case]
    path = trial / SETUP.name
    if case == "wrong_root":
        edit(path, "</InverseDynamicsTool>", "</AnalyzeTool>")
    edit(path, old, new)
    with pytest.raises(error_type) as error:
        read_inverse_dynamics_setup(path)
    message = str(error.value)
    assert SETUP.name in message
    for part in expected:
        assert part in message, (part, message)


def test_missing_files_pass_without_check(trial):
    path = edit(
        trial / SETUP.name,
        "<model_file> subject01_simbody.osim </model_file>",
        "<model_file> gone.osim </model_file>",
    )
    setup = read_inverse_dynamics_setup(path, check_files=False)
    assert setup.model_file == trial / "gone.osim"


def test_missing_setup_path(tmp_path):
    with pytest.raises(InputError, match=r"nothing\.xml does not exist"):
        read_inverse_dynamics_setup(tmp_path / "nothing.xml")
    with pytest.raises(InputError, match=r"nothing\.xml does not exist"):
        read_external_loads(tmp_path / "nothing.xml")


# --- malformed ExternalLoads ---------------------------------------------------------------

LOADS_CASES = {
    "malformed_xml": ("<objects>", "<objects", ["not well-formed", "line 5"]),
    "no_body": (
        "<applied_to_body> calcn_l </applied_to_body>",
        "",
        ["<applied_to_body>", "'left'"],
    ),
    "no_identifiers": (
        "<force_identifier> ground_force_v </force_identifier>",
        "",
        ["point_identifier", "'right'"],
    ),
    "bad_disabled": (
        "<isDisabled> false </isDisabled>",
        "<isDisabled> maybe </isDisabled>",
        ["<isDisabled>", "'maybe'"],
    ),
    "wrong_root": ('<ExternalLoads name="Ex2">', '<Loads name="Ex2">', ["<ExternalLoads>"]),
}


@pytest.mark.parametrize("case", sorted(LOADS_CASES))
def test_malformed_external_loads(trial, case):
    old, new, expected = LOADS_CASES[case]
    path = trial / LOADS.name
    if case == "wrong_root":
        edit(path, "</ExternalLoads>", "</Loads>")
    edit(path, old, new)
    with pytest.raises(DataError) as error:
        read_external_loads(path)
    message = str(error.value)
    assert LOADS.name in message
    for part in expected:
        assert part in message, (part, message)


def test_neither_force_nor_torque(trial):
    path = trial / LOADS.name
    edit(path, "<force_identifier> ground_force_v </force_identifier>", "")
    edit(path, "<point_identifier> ground_force_p </point_identifier>", "")
    edit(path, "<torque_identifier> ground_torque_ </torque_identifier>", "")
    with pytest.raises(DataError, match="neither <force_identifier> nor <torque_identifier>"):
        read_external_loads(path)


def test_column_absent_from_the_data_file(trial):
    loads = read_external_loads(trial / LOADS.name)
    grf = read_storage(trial / GRF.name)
    keep = [i for i, label in enumerate(grf.labels) if label != "1_ground_torque_y"]
    fewer = Storage(
        grf.name,
        grf.time_s,
        tuple(grf.labels[i] for i in keep),
        grf.values[:, keep],
        grf.in_degrees,
        grf.source,
    )
    with pytest.raises(DataError) as error:
        check_external_loads_columns(loads, fewer)
    message = str(error.value)
    for part in (LOADS.name, "'left'", "'1_ground_torque_y'", GRF.name):
        assert part in message, (part, message)


def test_prefix_matching_more_than_three_columns_is_refused():
    # OpenSim takes every column starting with the identifier and needs exactly three.
    spec = ExternalForceSpec("plate", "calcn_r", "ground", "ground", "F", "", "")
    loads = ExternalLoads("loads", (spec,), None, "loads.xml")
    data = Storage("d", [0.0, 1.0], ("Fx", "Fy", "Fz", "Fextra"), [[0.0] * 4] * 2, source="d.mot")
    with pytest.raises(DataError, match="exactly"):
        check_external_loads_columns(loads, data)
    ok = Storage("d", [0.0, 1.0], ("Fx", "Fy", "Fz"), [[0.0] * 3] * 2)
    check_external_loads_columns(loads, ok)
    assert spec.torque_labels() == () and spec.point_labels() == ()
