"""Winter's tables checked for meaning, not only form: copies with the mistakes a user
makes (forces in kgf, swapped axes or segment columns, a spreadsheet's decimal commas or
semicolons, a byte-order mark) are refused with a message that names the mistake, or, for
the harmless byte-order mark, read as the original."""

from __future__ import annotations

import csv
import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from humanbody.exceptions import DataError
from humanbody.io.winter_tables import load_winter

DATA = Path(__file__).resolve().parents[1] / "humanbody" / "data" / "winter1990"


def _copy(tmp_path: Path) -> Path:
    folder = tmp_path / "winter"
    shutil.copytree(DATA, folder, ignore=shutil.ignore_patterns("*.md"))
    return folder


def _edit_columns(path: Path, change) -> None:
    """Rewrite a CSV through ``change(header, rows)`` (rows as lists of strings)."""
    rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    header, body = change(rows[0], rows[1:])
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows([header, *body])
    path.write_text(buffer.getvalue(), encoding="utf-8")


def _swap(a: str, b: str):
    def change(header, rows):
        i, j = header.index(a), header.index(b)
        for row in rows:
            row[i], row[j] = row[j], row[i]
        return header, rows

    return change


def _scale(column: str, factor: float):
    def change(header, rows):
        i = header.index(column)
        for row in rows:
            row[i] = repr(float(row[i]) * factor)
        return header, rows

    return change


A5 = "winter_A5_reaction_forces_moments.csv"
A3 = "winter_A3_segment_kinematics.csv"


def test_forces_in_kgf_are_named(tmp_path):
    folder = _copy(tmp_path)
    for column in ("foot_ground_RX_N", "foot_ground_RY_N"):
        _edit_columns(folder / A5, _scale(column, 1 / 9.81))
    with pytest.raises(DataError, match=r"0\.112 body weights.*kgf"):
        load_winter(folder)


def test_swapped_reaction_axes_are_named(tmp_path):
    folder = _copy(tmp_path)
    _edit_columns(folder / A5, _swap("foot_ground_RX_N", "foot_ground_RY_N"))
    with pytest.raises(DataError, match="swapped"):
        load_winter(folder)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_swapped_segment_columns_are_named(tmp_path, axis):
    """The thigh's and the leg's centre of mass exchanged along one axis, with their
    velocities and accelerations (each chain stays self-consistent)."""
    folder = _copy(tmp_path)
    for stem in (f"com_{axis}_m", f"com_v{axis}_m_s", f"com_a{axis}_m_s2"):
        _edit_columns(folder / A3, _swap(f"thigh_{stem}", f"leg_{stem}"))
    with pytest.raises(DataError, match="another segment"):
        load_winter(folder)


def test_swapped_segment_angles_are_named(tmp_path):
    folder = _copy(tmp_path)
    for stem in ("theta_deg", "omega_rad_s", "alpha_rad_s2"):
        _edit_columns(folder / A3, _swap(f"thigh_{stem}", f"leg_{stem}"))
    with pytest.raises(DataError, match=r"thigh's angle.*'thigh_theta_deg'"):
        load_winter(folder)


def test_decimal_commas_are_named(tmp_path):
    folder = _copy(tmp_path)
    path = folder / A5
    lines = path.read_text(encoding="utf-8").splitlines()
    lines[5] = lines[5].replace(".", ",", 1)  # one number with a decimal comma, unquoted
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(DataError, match=r"line 6 has .* decimal comma"):
        load_winter(folder)


def test_semicolons_are_named(tmp_path):
    folder = _copy(tmp_path)
    path = folder / A5
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace(",", ";").replace(".", ","), encoding="utf-8")
    with pytest.raises(DataError, match="semicolons"):
        load_winter(folder)


def test_a_byte_order_mark_is_harmless(tmp_path):
    """A spreadsheet's UTF-8 byte-order mark: the same tables, bit for bit."""
    folder = _copy(tmp_path)
    for path in folder.glob("*.csv"):
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    marked, original = load_winter(folder), load_winter()
    np.testing.assert_array_equal(
        marked.reactions.grf_in_world_N, original.reactions.grf_in_world_N
    )
    np.testing.assert_array_equal(marked.markers_m["knee"], original.markers_m["knee"])
