"""Reading and checking Winter's (1990) Appendix A tables (CSV files) into a WinterGait.

[`load_winter`][humanbody.io.winter_tables.load_winter] reads the package copy in
``humanbody/data/winter1990/`` (or a folder of files named alike), converts to SI and checks
every table before anything uses it: columns, rows and frames, finite numbers, magnitudes
plausible for walking in the unit the column names, derivative columns consistent with their
parents, the events of the tables in agreement, the ground reaction in body weights and each
segment's centre of mass and angle on its marker line. A failed check raises
[`DataError`][humanbody.exceptions.DataError] naming the file, the column and the likely
mistake (degrees for radians, kgf for newtons, decimal commas, swapped columns).
[`load_csv_columns`][humanbody.io.winter_tables.load_csv_columns] is the generic CSV reader
underneath.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from ..exceptions import DataError, InputError
from ..trial.phases import GaitEvents
from ..trial.winter_gait import (
    FILTERED_MARKER_NAMES,
    JOINT_FORCE_NAMES,
    JOINT_NAMES,
    MARKER_NAMES,
    WINTER_BODY_MASS_KG,
    WINTER_N_FRAMES,
    WINTER_SAMPLE_RATE_HZ,
    JointKinematics,
    Reactions,
    SegmentEnergy,
    SegmentKinematics,
    WinterGait,
)

try:  # Python >= 3.11
    from importlib.resources.abc import Traversable
except ImportError:  # pragma: no cover - Python 3.10
    from importlib.abc import Traversable

__all__ = ["load_csv_columns", "load_winter"]

_FILES = {
    "raw": "winter_A1_raw_markers.csv",
    "filtered": "winter_A2_filtered_markers.csv",
    "segments": "winter_A3_segment_kinematics.csv",
    "joints": "winter_A4_joint_angles.csv",
    "reactions": "winter_A5_reaction_forces_moments.csv",
    "energies": "winter_A6_segment_energies.csv",
    "smoothed": "winter_smoothed_markers_with_mt5_toe.csv",
}
# Column prefixes of the files for the names used here.
_SEGMENT_PREFIX = {"foot": "foot", "leg": "leg", "thigh": "thigh", "half_hat": "halfHAT"}
_ENERGY_PREFIX = {"foot": "foot", "leg": "leg", "thigh": "thigh", "half_hat": "HAT"}
_SMOOTHED_PREFIX = {"mt5": "ball_mt5", "toe": "toes"}
_EVENT_LABELS = ("TOR", "HCR")

# Unit suffix of a column name -> (factor to SI, SI unit, plausibility limit in SI, what a
# value beyond the limit suggests). Longest suffixes first: "_rad_s2" must win over "_rad_s".
# The limits sit far above walking (foot ω ≤ 8 rad/s, heel a ≤ 40 m/s² in this trial) and far
# below the same data in the wrong unit (×57.3 for degrees, ×100 for centimetres).
_UNITS: tuple[tuple[str, float, str, float | None, str], ...] = (
    ("_rad_s2", 1.0, "rad/s²", 2000.0, "deg/s² in a rad/s² column"),
    ("_rad_s", 1.0, "rad/s", 50.0, "deg/s in a rad/s column"),
    ("_m_s2", 1.0, "m/s²", 500.0, "cm/s² in a m/s² column"),
    ("_m_s", 1.0, "m/s", 20.0, "cm/s in a m/s column"),
    ("_deg", math.pi / 180.0, "rad", 2.0 * math.pi, "more than a full turn"),
    ("_rad", 1.0, "rad", 2.0 * math.pi, "degrees in a radian column"),
    ("_cm", 0.01, "m", 20.0, "mm in a cm column"),
    ("_Nm", 1.0, "N·m", None, ""),
    ("_N", 1.0, "N", None, ""),
    ("_J", 1.0, "J", None, ""),
    ("_s", 1.0, "s", None, ""),
    ("_m", 1.0, "m", 20.0, "cm or mm in a m column"),
)
# A derivative column must equal the central difference of its parent column to within a
# gain in this band. Winter's tables give gains of 1.000 ± 0.04; a unit slip gives 57.3,
# 1/57.3 or 100.
_DERIVATIVE_GAIN_BAND = (0.5, 2.0)
# Time columns are printed to 1 ms and drift up to 1.15 ms from (frame - 1)/69.9 in the
# book transcription; a 1 % wrong rate would be off by 15 ms at frame 106.
_TIME_TOLERANCE_S = 2e-3


def load_csv_columns(
    path: str | os.PathLike[str] | Traversable,
    numeric: Sequence[str],
    *,
    text: Sequence[str] = (),
    n_rows: int | None = None,
) -> dict[str, np.ndarray]:
    """Read named columns of a CSV file with a header row, checking them.

    Generic: works on any CSV with a header (the package data or a user's copy). No unit
    conversion is done here.

    Examples:
        >>> import tempfile
        >>> from pathlib import Path
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = Path(folder) / "t.csv"
        ...     _ = path.write_text("time_s,y_m,label\\n0.0,1.5,a\\n0.1,2.0,\\n")
        ...     columns = load_csv_columns(path, ["y_m"], text=["label"])
        >>> columns["y_m"].tolist(), columns["label"].tolist()
        ([1.5, 2.0], ['a', ''])

    Args:
        path: The file (a path or an ``importlib.resources`` traversable).
        numeric: Columns that must parse as finite floats.
        text: Columns returned as strings (empty cells allowed).
        n_rows: Required number of data rows, or ``None`` for any.

    Returns:
        Column name → float array (numeric) or string array (text), each shape (n_rows,).

    Raises:
        DataError: Missing file or column, wrong number of rows, a short row, an empty,
            non-numeric, NaN or infinite cell; the message names the file and the column.
    """
    name = str(path)
    source = Path(path) if isinstance(path, str | os.PathLike) else path
    try:
        # utf-8-sig: a byte-order mark (as spreadsheet programs write) is dropped, not read
        # into the first column's name.
        content = source.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise DataError(f"{name}: cannot read the file ({error})") from error
    except UnicodeDecodeError as error:
        raise DataError(f"{name}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    rows = list(csv.reader(io.StringIO(content)))
    if not rows:
        raise DataError(f"{name}: the file is empty; expected a header row")
    header = [cell.strip() for cell in rows[0]]
    if len(header) == 1 and ";" in header[0]:
        raise DataError(
            f"{name}: the header is one cell with ';' in it: the file is separated by"
            " semicolons (a spreadsheet's export with decimal commas?); save it with commas"
            " between columns and points for decimals"
        )
    data = [row for row in rows[1:] if any(cell.strip() for cell in row)]
    for line, row in enumerate(data, start=2):
        if len(row) > len(header):
            raise DataError(
                f"{name}: line {line} has {len(row)} cells, the header {len(header)}: a decimal"
                " comma (1,5 for 1.5) splits a number in two; use points for decimals"
            )
    wanted = [*numeric, *text]
    missing = [col for col in wanted if col not in header]
    if missing:
        raise DataError(f"{name}: missing column(s) {missing}; the header has {header}")
    if n_rows is not None and len(data) != n_rows:
        raise DataError(f"{name}: {len(data)} data rows, expected {n_rows} (one per frame)")
    out: dict[str, np.ndarray] = {}
    for col in wanted:
        index = header.index(col)
        cells = []
        for line, row in enumerate(data, start=2):
            if index >= len(row):
                raise DataError(f"{name}: line {line} is truncated, column {col!r} is missing")
            cells.append(row[index].strip())
        if col in text:
            out[col] = np.array(cells, dtype=str)
            continue
        values = np.empty(len(cells))
        for i, cell in enumerate(cells):
            try:
                values[i] = float(cell)
            except ValueError:
                raise DataError(
                    f"{name}: column {col!r}, line {i + 2}: {cell!r} is not a number"
                ) from None
            if not math.isfinite(values[i]):
                raise DataError(f"{name}: column {col!r}, line {i + 2}: {cell!r} is not finite")
        out[col] = values
    return out


def _unit(column: str) -> tuple[float, str, float | None, str]:
    for suffix, factor, unit, limit, hint in _UNITS:
        if column.endswith(suffix):
            return factor, unit, limit, hint
    return 1.0, "", None, ""


class _Table:
    """One validated table: SI columns keyed by the file's column names."""

    def __init__(
        self,
        root: Path | Traversable,
        filename: str,
        numeric: Sequence[str],
        *,
        text: Sequence[str] = (),
        frame_column: str | None = "frame",
    ) -> None:
        self.name = str(root / filename)
        columns = [*numeric] if frame_column is None else [frame_column, *numeric]
        raw = load_csv_columns(root / filename, columns, text=text, n_rows=WINTER_N_FRAMES)
        self.text = {col: raw[col] for col in text}
        if frame_column is not None:
            frames = raw[frame_column]
            expected = np.arange(1, WINTER_N_FRAMES + 1)
            if not np.array_equal(frames, expected):
                bad = int(np.flatnonzero(frames != expected)[0])
                raise DataError(
                    f"{self.name}: column {frame_column!r} must count frames 1..{WINTER_N_FRAMES}"
                    f" in order; line {bad + 2} has {frames[bad]:g}"
                )
        self.si: dict[str, np.ndarray] = {}
        for col in numeric:
            factor, unit, limit, hint = _unit(col)
            values = raw[col] * factor
            if limit is not None and np.max(np.abs(values)) > limit:
                peak = float(np.max(np.abs(values)))
                raise DataError(
                    f"{self.name}: column {col!r} reaches {peak:.4g} {unit}, beyond the plausible"
                    f" {limit:.4g} {unit} for walking ({hint}?)"
                )
            self.si[col] = values

    def check_time(self, column: str, dt_s: float) -> None:
        time = self.si[column]
        expected = np.arange(time.shape[0]) * dt_s
        error = float(np.max(np.abs(time - expected)))
        if error > _TIME_TOLERANCE_S:
            raise DataError(
                f"{self.name}: column {column!r} departs from row/{1 / dt_s:g} Hz by up to"
                f" {error * 1e3:.3g} ms (tolerance {_TIME_TOLERANCE_S * 1e3:g} ms): another"
                " sample rate or misaligned rows"
            )

    def check_derivative(self, parent: str, child: str, dt_s: float) -> None:
        x, v = self.si[parent], self.si[child]
        slope = (x[2:] - x[:-2]) / (2.0 * dt_s)
        power = float(slope @ slope)
        if power == 0.0:
            return
        gain = float(v[1:-1] @ slope) / power
        low, high = _DERIVATIVE_GAIN_BAND
        if not low <= gain <= high:
            raise DataError(
                f"{self.name}: column {child!r} is {gain:.3g} times the central-difference time"
                f" derivative of column {parent!r} at {1 / dt_s:g} Hz (expected about 1): one"
                " of them is in the wrong unit (degrees vs radians, cm vs m) or time base"
            )

    def xy(self, x: str, y: str) -> np.ndarray:
        return np.column_stack([self.si[x], self.si[y]])


def _kinematic_columns(prefix: str, x: str, y: str) -> list[str]:
    return [
        f"{prefix}_{x}_m",
        f"{prefix}_v{x}_m_s",
        f"{prefix}_a{x}_m_s2",
        f"{prefix}_{y}_m",
        f"{prefix}_v{y}_m_s",
        f"{prefix}_a{y}_m_s2",
    ]


def _check_chains(table: _Table, columns: Sequence[str], dt_s: float) -> None:
    """Check consecutive (value, first derivative, second derivative) column triples."""
    for start in range(0, len(columns), 3):
        value, velocity, acceleration = columns[start : start + 3]
        table.check_derivative(value, velocity, dt_s)
        table.check_derivative(velocity, acceleration, dt_s)


def _read_events(tables: Sequence[_Table]) -> GaitEvents:
    found: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {}
    for table in tables:
        labels = table.text["event"]
        for line, label in enumerate(labels.tolist(), start=2):
            if label and label not in _EVENT_LABELS:
                raise DataError(
                    f"{table.name}: column 'event', line {line}: unknown event {label!r}; valid"
                    f" are {list(_EVENT_LABELS)} or empty"
                )
        frames = np.arange(1, labels.shape[0] + 1)
        found[table.name] = (
            tuple(int(f) for f in frames[labels == "HCR"]),
            tuple(int(f) for f in frames[labels == "TOR"]),
        )
    reference_name, reference = next(iter(found.items()))
    for name, events in found.items():
        if events != reference:
            raise DataError(
                f"column 'event' disagrees: {name} has HCR {events[0]}, TOR {events[1]} but"
                f" {reference_name} has HCR {reference[0]}, TOR {reference[1]}"
            )
    try:
        return GaitEvents(*reference)
    except InputError as error:
        raise DataError(f"{reference_name}: column 'event': {error}") from error


#: Peak vertical ground reaction of walking, in body weights: 1.0–1.5 (Winter's 1.10).
#: Outside 0.8–2.0 the forces are in another unit (kgf gives 0.11) or the axes swapped
#: (the horizontal reaction peaks near 0.2).
_VERTICAL_PEAK_BW = (0.8, 2.0)
#: A segment's centre of mass lies on the line of its two markers, between them: within
#: 4 cm of the line (the markers sit on the skin, a few cm lateral of the bone) and 10–70 %
#: of the way. A column of another segment is tens of centimetres off.
_COM_OFF_LINE_M = 0.04
_COM_ALONG = (0.1, 0.7)
#: A segment's angle (A.3 θ) and the direction of its marker line agree to within 10°:
#: Winter's A.3 angles are those lines' own (the foot's runs MT5 → ankle).
_ANGLE_TOLERANCE_RAD = np.radians(10.0)
_SEGMENT_MARKERS = {"thigh": ("hip", "knee"), "leg": ("knee", "ankle"), "foot": ("ankle", "mt5")}


def _check_ground_reaction(name: str, grf: np.ndarray) -> None:
    weight = WINTER_BODY_MASS_KG * 9.81
    peak = float(np.max(grf[:, 1])) / weight
    low, high = _VERTICAL_PEAK_BW
    if not low <= peak <= high:
        raise DataError(
            f"{name}: the vertical ground reaction (column 'foot_ground_RY_N') peaks at"
            f" {peak:.3g} body weights ({WINTER_BODY_MASS_KG} kg); walking gives 1.0–1.5."
            " Forces in kgf, or the horizontal and vertical columns swapped?"
        )


def _check_segments(table: _Table, columns: Mapping[str, Sequence[str]], markers) -> None:
    """Each segment's centre of mass on its marker line and its angle along it."""
    for segment, (proximal, distal) in _SEGMENT_MARKERS.items():
        cols = columns[segment]
        com = table.xy(cols[3], cols[6])
        a, b = markers[proximal], markers[distal]
        line = b - a
        length = np.linalg.norm(line, axis=1)
        along = np.sum((com - a) * line, axis=1) / length**2
        off = np.abs(line[:, 0] * (com - a)[:, 1] - line[:, 1] * (com - a)[:, 0]) / length
        fraction, distance = float(np.median(along)), float(np.median(off))
        if distance > _COM_OFF_LINE_M or not _COM_ALONG[0] <= fraction <= _COM_ALONG[1]:
            raise DataError(
                f"{table.name}: the {segment}'s centre of mass (columns {cols[3]!r},"
                f" {cols[6]!r}) is not on the {proximal} → {distal} marker line (median"
                f" {distance * 100:.1f} cm off it, {fraction * 100:.0f} % along it; expected"
                f" ≤ {_COM_OFF_LINE_M * 100:g} cm, 10–70 %): columns of another segment?"
            )
        # θ is counter-clockwise from +x of the distal → proximal line (a vertical segment
        # is 90°), except the foot's, which runs MT5 → ankle.
        direction = a - b
        angle = np.arctan2(direction[:, 1], direction[:, 0])
        error = np.angle(np.exp(1j * (table.si[cols[0]] - angle)))
        worst = float(np.median(np.abs(error)))
        if worst > _ANGLE_TOLERANCE_RAD:
            raise DataError(
                f"{table.name}: the {segment}'s angle (column {cols[0]!r}) differs by"
                f" {np.degrees(worst):.0f}° (median) from its {distal} → {proximal} marker line;"
                " expected ≤ 10°: columns of another segment, or another angle convention?"
            )


# Column names of each table, by the names used here (table A.3's angle, ω, α, then its
# centre of mass's x, vx, ax, y, vy, ay).
_RAW_COLUMNS = tuple(f"{m}_{c}_cm" for m in MARKER_NAMES for c in "xy")
_FILTERED_COLUMNS = {m: _kinematic_columns(m, "x", "y") for m in FILTERED_MARKER_NAMES}
_SMOOTHED_COLUMNS = tuple(f"{_SMOOTHED_PREFIX[m]}_{c}_m" for m in ("mt5", "toe") for c in "xy")
_SEGMENT_COLUMNS = {
    s: [
        f"{p}_theta_deg",
        f"{p}_omega_rad_s",
        f"{p}_alpha_rad_s2",
        *_kinematic_columns(f"{p}_com", "x", "y"),
    ]
    for s, p in _SEGMENT_PREFIX.items()
}
_JOINT_COLUMNS = {
    j: [f"{j}_theta_deg", f"{j}_omega_rad_s", f"{j}_alpha_rad_s2"] for j in JOINT_NAMES
}
_FORCE_COLUMNS = {j: (f"{j}_RX_N", f"{j}_RY_N") for j in JOINT_FORCE_NAMES}
_MOMENT_COLUMNS = {j: f"{j}_moment_Nm" for j in JOINT_FORCE_NAMES}
_ENERGY_COLUMNS = {
    s: [f"{p}_PE_J", f"{p}_TKE_J", f"{p}_RKE_J", f"{p}_total_J"] for s, p in _ENERGY_PREFIX.items()
}


def _flat(columns: Mapping[str, Sequence[str]]) -> list[str]:
    return [c for cols in columns.values() for c in cols]


def _read_tables(root: Path | Traversable, dt_s: float) -> dict[str, _Table]:
    """Every table, each checked on its own (units, derivatives, time column)."""
    tables = {"raw": _Table(root, _FILES["raw"], ["time_s", *_RAW_COLUMNS])}
    tables["filtered"] = _Table(
        root, _FILES["filtered"], ["time_s", *_flat(_FILTERED_COLUMNS)], text=("event",)
    )
    for cols in _FILTERED_COLUMNS.values():
        _check_chains(tables["filtered"], cols, dt_s)
    tables["smoothed"] = _Table(
        root, _FILES["smoothed"], ["time_s", *_SMOOTHED_COLUMNS], frame_column=None
    )
    for name, columns in (("segments", _SEGMENT_COLUMNS), ("joints", _JOINT_COLUMNS)):
        tables[name] = _Table(root, _FILES[name], ["time_s", *_flat(columns)], text=("event",))
        for cols in columns.values():
            _check_chains(tables[name], cols, dt_s)
    tables["reactions"] = _Table(
        root,
        _FILES["reactions"],
        [
            "time_s",
            "foot_ground_RX_N",
            "foot_ground_RY_N",
            "ground_CofP_X_m",
            *_flat(_FORCE_COLUMNS),
            *_MOMENT_COLUMNS.values(),
        ],
        text=("event",),
    )
    tables["energies"] = _Table(root, _FILES["energies"], ["time_s", *_flat(_ENERGY_COLUMNS)])
    for table in tables.values():
        table.check_time("time_s", dt_s)
    return tables


def load_winter(directory: str | os.PathLike[str] | Traversable | None = None) -> WinterGait:
    """Load Winter's (1990) Appendix A tables A.1-A.6 and the MT5/toe markers.

    Converts to SI (degrees → radians, centimetres → metres), reads the gait events from
    the ``event`` columns of A.2-A.5 (they must agree) and validates every table: each
    needed column present, 106 rows, frames 1..106, finite numbers, magnitudes plausible
    for walking in the expected unit, and every velocity/acceleration column consistent
    with the central-difference derivative of its parent column at 69.9 Hz (this catches a
    column in degrees where radians are expected, or centimetres for metres).

    Examples:
        >>> gait = load_winter()
        >>> gait.n_frames, gait.events.right_heel_contact_frames
        (106, (28, 97))
        >>> round(float(gait.reactions.grf_in_world_N[:, 1].max()), 1)
        612.1

    Args:
        directory: Folder with the files named as in ``humanbody/data/winter1990/``
            (``winter_A1_raw_markers.csv``, ...); ``None`` for the package copy.

    Returns:
        The trial; see [`WinterGait`][humanbody.trial.winter_gait.WinterGait].

    Raises:
        DataError: A file or column missing or malformed; the message names both.
    """
    if directory is None:
        root: Path | Traversable = resources.files("humanbody").joinpath("data", "winter1990")
    else:
        root = Path(directory) if isinstance(directory, str | os.PathLike) else directory
    dt_s = 1.0 / WINTER_SAMPLE_RATE_HZ
    tables = _read_tables(root, dt_s)
    filtered, segments, joints = tables["filtered"], tables["segments"], tables["joints"]
    reactions, energies = tables["reactions"], tables["energies"]
    events = _read_events((filtered, segments, joints, reactions))

    markers = {m: filtered.xy(f"{m}_x_m", f"{m}_y_m") for m in FILTERED_MARKER_NAMES}
    for m, prefix in _SMOOTHED_PREFIX.items():
        markers[m] = tables["smoothed"].xy(f"{prefix}_x_m", f"{prefix}_y_m")

    grf = reactions.xy("foot_ground_RX_N", "foot_ground_RY_N")
    _check_ground_reaction(reactions.name, grf)
    cop = np.where(grf[:, 1] != 0.0, reactions.si["ground_CofP_X_m"], np.nan)
    _check_segments(segments, _SEGMENT_COLUMNS, markers)

    frame = np.arange(1, WINTER_N_FRAMES + 1)
    return WinterGait(
        frame=frame,
        time_s=(frame - 1) * dt_s,
        sample_rate_hz=WINTER_SAMPLE_RATE_HZ,
        body_mass_kg=WINTER_BODY_MASS_KG,
        events=events,
        markers_m=markers,
        marker_velocity_m_s={
            m: filtered.xy(f"{m}_vx_m_s", f"{m}_vy_m_s") for m in FILTERED_MARKER_NAMES
        },
        marker_acceleration_m_s2={
            m: filtered.xy(f"{m}_ax_m_s2", f"{m}_ay_m_s2") for m in FILTERED_MARKER_NAMES
        },
        raw_markers_m={m: tables["raw"].xy(f"{m}_x_cm", f"{m}_y_cm") for m in MARKER_NAMES},
        segments={
            s: SegmentKinematics(
                theta_rad=segments.si[cols[0]],
                omega_rad_s=segments.si[cols[1]],
                alpha_rad_s2=segments.si[cols[2]],
                com_m=segments.xy(cols[3], cols[6]),
                com_velocity_m_s=segments.xy(cols[4], cols[7]),
                com_acceleration_m_s2=segments.xy(cols[5], cols[8]),
            )
            for s, cols in _SEGMENT_COLUMNS.items()
        },
        joints={
            j: JointKinematics(*(joints.si[c] for c in cols)) for j, cols in _JOINT_COLUMNS.items()
        },
        reactions=Reactions(
            grf_in_world_N=grf,
            cop_x_m=cop,
            joint_force_N={j: reactions.xy(*pair) for j, pair in _FORCE_COLUMNS.items()},
            joint_moment_Nm={j: reactions.si[c] for j, c in _MOMENT_COLUMNS.items()},
        ),
        energies={
            s: SegmentEnergy(*(energies.si[c] for c in cols))
            for s, cols in _ENERGY_COLUMNS.items()
        },
        source=str(root),
    )
