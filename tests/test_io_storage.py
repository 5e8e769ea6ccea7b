"""Tests of humanbody.io.storage: OpenSim .mot / .sto files, read and written.

References: the shipped subject01 files (their own first-row text), hand-written legacy and
space-separated files, and OpenSim itself (``opensim.Storage``, ``opensim.TimeSeriesTable``)
reading the same files, including one written by :func:`write_storage`.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from opensim_peer import require_opensim

from humanbody.exceptions import DataError, InputError
from humanbody.io import storage as storage_module
from humanbody.io.storage import Storage, read_storage, write_storage

DATA = Path(str(resources.files("humanbody").joinpath("data", "opensim_subject01_walk1")))
IK = DATA / "subject01_walk1_ik.mot"
GRF = DATA / "subject01_walk1_grf.mot"
ID_STO = DATA / "inverse_dynamics.sto"


def opensim_storage_columns(opensim, path: Path):
    """Labels (without time), time and values as OpenSim's Storage reads them."""
    sto = opensim.Storage(str(path))
    labels = [sto.getColumnLabels().get(i) for i in range(sto.getColumnLabels().getSize())]
    times = opensim.ArrayDouble()
    sto.getTimeColumn(times)
    time = np.array([times.get(i) for i in range(times.getSize())])
    columns = []
    for j in range(len(labels) - 1):
        # By index: getDataColumn(label, ...) has a startTime=0 default that drops t < 0.
        column = opensim.ArrayDouble()
        sto.getDataColumn(j, column)
        columns.append([column.get(i) for i in range(column.getSize())])
    return labels[1:], time, np.array(columns).T, sto.isInDegrees()


def first_data_row(path: Path) -> list[float]:
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 2
    return [float(x) for x in lines[start].split()]


def ik_lines() -> list[str]:
    return IK.read_text().splitlines()


# --- the shipped files ------------------------------------------------------------------


def test_ik_file_shape_units_and_first_row():
    s = read_storage(IK)
    assert s.name == "Coordinates"
    assert s.values.shape == (73, 23) and len(s.labels) == 23
    assert s.in_degrees is True
    assert s.source == str(IK)
    assert s.labels[0] == "pelvis_tilt" and s.labels[-1] == "lumbar_rotation"
    assert s.time_s[0] == 0.4
    # Times are printed with 8 decimals: 60 Hz steps to 1e-8 s.
    np.testing.assert_allclose(np.diff(s.time_s), 1 / 60, rtol=0, atol=1e-8)
    row = first_data_row(IK)
    assert s.time_s[0] == row[0]
    np.testing.assert_array_equal(s.values[0], row[1:])  # parsed, not converted
    assert s.column("knee_angle_r")[0] == row[1 + s.labels.index("knee_angle_r")]


def test_grf_file_with_trailing_tabs():
    s = read_storage(GRF)
    assert s.name == "subject01_walk1_grf.mot"
    assert s.values.shape == (1501, 18)
    assert s.time_s[0] == 0.0 and s.time_s[-1] == 2.5
    row = first_data_row(GRF)
    np.testing.assert_array_equal(s.values[0], row[1:])
    assert s.has("1_ground_force_vy") and not s.has("2_ground_force_vy")


def test_inverse_dynamics_sto():
    s = read_storage(ID_STO)
    assert s.name == "Inverse Dynamics Generalized Forces"
    assert s.values.shape == (73, 23)
    assert s.in_degrees is False
    np.testing.assert_array_equal(s.values[0], first_data_row(ID_STO)[1:])


def test_arrays_are_read_only():
    s = read_storage(IK)
    with pytest.raises(ValueError):
        s.values[0, 0] = 1.0
    with pytest.raises(ValueError):
        s.time_s[0] = 1.0


@pytest.mark.parametrize("path", [IK, GRF, ID_STO], ids=lambda p: p.name)
def test_opensim_reads_the_same_labels_and_values(path):
    opensim = require_opensim()
    labels, time, values, in_degrees = opensim_storage_columns(opensim, path)
    ours = read_storage(path)
    assert tuple(labels) == ours.labels
    assert in_degrees == ours.in_degrees
    # Both parse decimal text with correctly rounded conversion: bit-identical doubles.
    np.testing.assert_array_equal(time, ours.time_s)
    np.testing.assert_array_equal(values, ours.values)
    table = opensim.TimeSeriesTable(str(path))
    assert tuple(table.getColumnLabels()) == ours.labels
    np.testing.assert_array_equal(np.array(table.getIndependentColumn()), ours.time_s)
    np.testing.assert_array_equal(table.getMatrix().to_numpy(), ours.values)


# --- column, has, between -----------------------------------------------------------------


def test_column_error_names_file_label_and_close_matches():
    s = read_storage(IK)
    with pytest.raises(DataError) as error:
        s.column("knee_angle_R")
    message = str(error.value)
    assert IK.name in message and "'knee_angle_R'" in message and "knee_angle_r" in message


def test_between_keeps_rows_within_tolerance():
    s = read_storage(IK)
    # 0.41666667 is printed 1/2.4 rounded; the window [0.4, 0.45] holds rows 0..3.
    part = s.between(0.4, 0.45)
    assert part.n_rows == 4
    np.testing.assert_array_equal(part.values, s.values[:4])
    assert s.between(0.41666667 + 5e-10, 0.41666667 + 5e-10).n_rows == 1
    with pytest.raises(InputError, match="no row"):
        s.between(5.0, 6.0)
    with pytest.raises(InputError, match="end_s"):
        s.between(1.0, 0.5)


def test_in_memory_storage_validation():
    with pytest.raises(InputError, match="increase strictly"):
        Storage("x", np.array([0.0, 0.0]), ("a",), np.zeros((2, 1)))
    with pytest.raises(InputError, match="shape"):
        Storage("x", np.array([0.0, 1.0]), ("a", "b"), np.zeros((2, 1)))
    with pytest.raises(InputError, match="whitespace"):
        Storage("x", np.array([0.0]), ("a b",), np.zeros((1, 1)))
    with pytest.raises(InputError, match="duplicate"):
        Storage("x", np.array([0.0]), ("a", "a"), np.zeros((1, 2)))
    with pytest.raises(InputError, match="finite"):
        Storage("x", np.array([0.0]), ("a",), np.array([[np.nan]]))


# --- round trip and the other header styles ------------------------------------------------


def test_round_trip(tmp_path):
    original = read_storage(IK)
    path = write_storage(tmp_path / "ik_copy.mot", original)
    again = read_storage(path)
    assert again.name == original.name and again.labels == original.labels
    assert again.in_degrees is True
    # 10 significant digits: 5e-10 relative rounding, within the promised 1e-9.
    np.testing.assert_allclose(again.values, original.values, rtol=1e-9, atol=0)
    np.testing.assert_allclose(again.time_s, original.time_s, rtol=1e-9, atol=0)
    text = path.read_text().splitlines()
    assert text[:6] == [
        "Coordinates",
        "version=1",
        "nRows=73",
        "nColumns=24",
        "inDegrees=yes",
        "endheader",
    ]


def test_round_trip_of_random_values(tmp_path):
    rng = np.random.default_rng(7)
    values = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-6, 6, size=(50, 3))
    s = Storage("random", np.arange(50) / 600.0, ("a", "b", "c"), values)
    again = read_storage(write_storage(tmp_path / "r.sto", s))
    # 10 significant digits: 5e-10 relative, whatever the magnitude.
    np.testing.assert_allclose(again.values, values, rtol=1e-9, atol=0)
    assert again.in_degrees is False


def test_times_that_10_digits_would_merge_keep_17(tmp_path):
    time_s = 1000.0 + np.array([0.0, 1e-8, 2e-8])
    s = Storage("dense", time_s, ("a",), np.zeros((3, 1)))
    again = read_storage(write_storage(tmp_path / "dense.sto", s))
    np.testing.assert_array_equal(again.time_s, time_s)


def test_legacy_header_by_hand(tmp_path):
    path = tmp_path / "legacy.mot"
    path.write_text(
        "name walk_legacy\n"
        "datacolumns 3\n"
        "datarows 2\n"
        "otherdata 1\n"
        "range 0.0 0.1\n"
        "endheader\n"
        "time   knee   hip\n"
        "0.0    10.5   -3.25\n"
        "0.1    11.0   -3.5\n"
    )
    s = read_storage(path)
    assert s.name == "walk_legacy" and s.labels == ("knee", "hip")
    np.testing.assert_array_equal(s.time_s, [0.0, 0.1])
    np.testing.assert_array_equal(s.values, [[10.5, -3.25], [11.0, -3.5]])
    assert s.in_degrees is False  # the header does not say; OpenSim would assume degrees


def test_ik_rows_in_legacy_style_read_the_same(tmp_path):
    lines = ik_lines()
    labels_at = lines.index("endheader") + 1
    rows = lines[labels_at + 1 : labels_at + 6]
    path = tmp_path / "ik_legacy.mot"
    path.write_text(
        "\n".join(
            [
                "name Coordinates",
                "datacolumns 24",
                "datarows 5",
                "range 0.4 0.466666667",
                "endheader",
                lines[labels_at],
                *rows,
            ]
        )
        + "\n"
    )
    legacy = read_storage(path)
    current = read_storage(IK)
    assert legacy.labels == current.labels and legacy.name == "Coordinates"
    np.testing.assert_array_equal(legacy.values, current.values[:5])
    np.testing.assert_array_equal(legacy.time_s, current.time_s[:5])


def test_legacy_file_opensim_reads_the_same(tmp_path):
    opensim = require_opensim()
    path = tmp_path / "legacy.mot"
    path.write_text(
        "name walk_legacy\ndatacolumns 3\ndatarows 2\nrange 0.0 0.1\nendheader\n"
        "time\tknee\thip\n0.0\t10.5\t-3.25\n0.1\t11.0\t-3.5\n"
    )
    labels, time, values, in_degrees = opensim_storage_columns(opensim, path)
    ours = read_storage(path)
    assert tuple(labels) == ours.labels
    np.testing.assert_array_equal(values, ours.values)
    np.testing.assert_array_equal(time, ours.time_s)
    assert in_degrees is True and ours.in_degrees is False  # documented difference


def test_space_separated_variant(tmp_path):
    text = IK.read_text().replace("\t", "   ")
    path = tmp_path / "ik_spaces.mot"
    path.write_text(text)
    spaced = read_storage(path)
    original = read_storage(IK)
    assert spaced.labels == original.labels
    np.testing.assert_array_equal(spaced.values, original.values)


def test_file_written_by_us_opens_in_opensim(tmp_path):
    opensim = require_opensim()
    rng = np.random.default_rng(3)
    s = Storage("ours", 0.5 + np.arange(40) / 120.0, ("q1", "q2"), rng.normal(size=(40, 2)), True)
    for name in ("ours.sto", "ours.mot"):
        path = write_storage(tmp_path / name, s)
        labels, time, values, in_degrees = opensim_storage_columns(opensim, path)
        ours = read_storage(path)
        assert tuple(labels) == s.labels and in_degrees is True
        np.testing.assert_array_equal(values, ours.values)  # same text, same doubles
        np.testing.assert_array_equal(time, ours.time_s)
        table = opensim.TimeSeriesTable(str(path))
        assert tuple(table.getColumnLabels()) == s.labels
        np.testing.assert_array_equal(table.getMatrix().to_numpy(), ours.values)


# --- malformed files ---------------------------------------------------------------------

HEADER = "bad\nversion=1\nnRows={rows}\nnColumns=3\ninDegrees=no\nendheader\n"
GOOD_ROWS = "time\ta\tb\n0.0\t1.0\t2.0\n0.1\t1.5\t2.5\n0.2\t1.75\t2.75\n"


def write(tmp_path: Path, text: str, name: str = "bad_file.sto") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


BAD_CASES = {
    # case: (file text, strings the message must contain besides the file name)
    "no_endheader": ("bad\nversion=1\ntime\ta\tb\n0.0\t1\t2\n", ["endheader"]),
    "truncated_row": (
        HEADER.format(rows=3) + "time\ta\tb\n0.0\t1.0\t2.0\n0.1\t1.5\t2.5\n0.2\t1.7",
        ["line 10", "truncated", "2 values but 3 labels"],
    ),
    "extra_value": (
        HEADER.format(rows=2) + "time\ta\tb\n0.0\t1.0\t2.0\t9.0\n0.1\t1.5\t2.5\n",
        ["line 8", "4 values but 3 labels"],
    ),
    "n_rows_disagrees": (HEADER.format(rows=5) + GOOD_ROWS, ["line 3", "5 rows", "3 data rows"]),
    "n_columns_disagrees": (
        HEADER.format(rows=3).replace("nColumns=3", "nColumns=4") + GOOD_ROWS,
        ["line 4", "4 columns", "3 labels"],
    ),
    "nan": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("1.5", "NaN"),
        ["line 9", "column 'a'", "'NaN'"],
    ),
    "inf": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("2.75", "-inf"),
        ["line 10", "column 'b'", "'-inf'", "infinite"],
    ),
    "text": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("2.5", "abc"),
        ["line 9", "column 'b'", "'abc'", "not a number"],
    ),
    "decimal_comma": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("1.75", "1,75"),
        ["line 10", "column 'a'", "'1,75'", "decimal comma"],
    ),
    "time_not_increasing": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("0.2\t", "0.1\t"),
        ["line 10", "line 9", "increase strictly"],
    ),
    "no_data_rows": (HEADER.format(rows=0) + "time\ta\tb\n", ["no data rows", "line 7"]),
    "duplicate_labels": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("time\ta\tb", "time\ta\ta"),
        ["line 7", "duplicate label 'a'", "columns 2 and 3"],
    ),
    "no_labels": (HEADER.format(rows=0), ["no column labels"]),
    "first_label_not_time": (
        HEADER.format(rows=3) + GOOD_ROWS.replace("time\t", "frame\t"),
        ["line 7", "'time'", "'frame'"],
    ),
    "bad_n_rows": (HEADER.format(rows="many") + GOOD_ROWS, ["line 3", "whole number"]),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_malformed_file_names_file_and_place(tmp_path, case):
    text, expected = BAD_CASES[case]
    path = write(tmp_path, text, name=f"{case}.sto")
    with pytest.raises(DataError) as error:
        read_storage(path)
    message = str(error.value)
    assert path.name in message
    for part in expected:
        assert part in message, (part, message)


def test_empty_and_missing_files(tmp_path):
    empty = write(tmp_path, "", "empty.sto")
    with pytest.raises(DataError, match=r"empty\.sto is empty"):
        read_storage(empty)
    blank = write(tmp_path, "\n\n  \n", "blank.sto")
    with pytest.raises(DataError, match=r"blank\.sto is empty"):
        read_storage(blank)
    with pytest.raises(InputError, match=r"nowhere\.sto does not exist"):
        read_storage(tmp_path / "nowhere.sto")
    with pytest.raises(InputError, match="is not a file"):
        read_storage(tmp_path)


# --- atomic writing ----------------------------------------------------------------------


def small() -> Storage:
    return Storage("small", np.array([0.0, 0.1]), ("a",), np.array([[1.0], [2.0]]))


def test_refuses_existing_path_unless_overwrite(tmp_path):
    path = write_storage(tmp_path / "s.sto", small())
    with pytest.raises(InputError, match="exists"):
        write_storage(path, small())
    bigger = Storage("small", np.array([0.0, 0.1, 0.2]), ("a",), np.ones((3, 1)))
    write_storage(path, bigger, overwrite=True)
    assert read_storage(path).n_rows == 3
    assert sorted(os.listdir(tmp_path)) == ["s.sto"]


def test_failed_replace_leaves_no_temporary_and_keeps_old_file(tmp_path):
    path = write_storage(tmp_path / "s.sto", small())
    before = path.read_text()
    failure = OSError(28, "No space left on device")
    with mock.patch.object(storage_module.os, "replace", side_effect=failure):
        with pytest.raises(InputError) as error:
            write_storage(path, read_storage(IK), overwrite=True)
    assert "s.sto" in str(error.value) and "No space left on device" in str(error.value)
    assert os.listdir(tmp_path) == ["s.sto"]
    assert path.read_text() == before


def test_interrupted_write_leaves_no_temporary(tmp_path):
    real_fdopen = os.fdopen

    class Interrupting:
        def __init__(self, stream):
            self.stream = stream
            self.calls = 0

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.stream.close()
            return False

        def write(self, text):
            self.calls += 1
            if self.calls == 3:
                raise KeyboardInterrupt
            return self.stream.write(text)

        def __getattr__(self, name):
            return getattr(self.stream, name)

    def fdopen(*args, **kwargs):
        return Interrupting(real_fdopen(*args, **kwargs))

    with mock.patch.object(storage_module.os, "fdopen", side_effect=fdopen):
        with pytest.raises(KeyboardInterrupt):
            write_storage(tmp_path / "s.sto", read_storage(IK))
    assert os.listdir(tmp_path) == []


def test_unwritable_destination(tmp_path):
    with pytest.raises(InputError) as error:
        write_storage(tmp_path / "no_such_folder" / "s.sto", small())
    assert "no_such_folder" in str(error.value) and "No such file" in str(error.value)
    with pytest.raises(InputError, match="folder"):
        write_storage(tmp_path, small())
    with pytest.raises(InputError, match="name"):
        write_storage(tmp_path / "x.sto", Storage("", np.array([0.0]), ("a",), [[1.0]]))
