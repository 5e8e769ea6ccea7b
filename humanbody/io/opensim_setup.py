"""OpenSim's XML set-up files: ExternalLoads and the InverseDynamicsTool setup.

Read with the standard library's ``xml.etree.ElementTree``. Both a document wrapped in
``<OpenSimDocument Version=...>`` and a bare root element are accepted. Tag texts carry
surrounding whitespace in OpenSim's files (``<model_file> a.osim </model_file>``); it is
stripped. OpenSim writes ``Unassigned`` for an unset file name; it reads as absent.

How OpenSim finds an external force's columns (``ExternalForce::extendConnectToModel`` and
``Storage::getColumnIndicesForIdentifier`` in opensim-core): every column whose label
*starts with* the identifier belongs to it, there must be exactly three, and they are taken
in the file's column order as x, y, z. With the usual identifiers (``ground_force_v``,
``ground_force_p``, ``ground_torque_``) those are the labels identifier + ``x|y|z``, which
is what
[`ExternalForceSpec.force_labels`][humanbody.io.opensim_setup.ExternalForceSpec.force_labels] and
its siblings return and what
[`check_external_loads_columns`][humanbody.io.opensim_setup.check_external_loads_columns] verifies,
together with OpenSim's exactly-three rule.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import DataError, InputError
from .storage import Storage

__all__ = [
    "ExternalForceSpec",
    "ExternalLoads",
    "InverseDynamicsSetup",
    "check_external_loads_columns",
    "read_external_loads",
    "read_inverse_dynamics_setup",
]

_AXES = ("x", "y", "z")
_UNASSIGNED = "Unassigned"


# ---------------------------------------------------------------------------------------
# XML helpers
# ---------------------------------------------------------------------------------------


def _parse(path: str | os.PathLike[str], what: str) -> tuple[Path, ET.Element]:
    file = Path(path)
    if not file.exists():
        raise InputError(f"{what} file {file} does not exist")
    if not file.is_file():
        raise InputError(f"{what} file {file} is not a file")
    try:
        tree = ET.parse(file)
    except ET.ParseError as error:
        raise DataError(
            f"{what} file {file} is not well-formed XML (the parser stops at line"
            f" {error.position[0]}: {error})"
        ) from None
    except OSError as error:
        raise InputError(f"cannot read {what} file {file}: {error.strerror}") from None
    return file, tree.getroot()


def _document_object(root: ET.Element, tag: str, file: Path, what: str) -> ET.Element:
    """The ``tag`` element: the root itself, or the child of ``<OpenSimDocument>``."""
    if root.tag == tag:
        return root
    if root.tag == "OpenSimDocument":
        found = root.find(tag)
        if found is not None:
            return found
        children = ", ".join(f"<{child.tag}>" for child in root) or "nothing"
        raise DataError(f"{what} file {file}: <OpenSimDocument> holds {children}, not <{tag}>")
    raise DataError(
        f"{what} file {file}: the root element is <{root.tag}>; expected <{tag}> or"
        f" <OpenSimDocument> around it"
    )


def _text(element: ET.Element, tag: str) -> str | None:
    """Stripped text of the direct child ``tag``; None when the tag is absent."""
    child = element.find(tag)
    if child is None:
        return None
    return (child.text or "").strip()


def _file_name(element: ET.Element, tag: str) -> str:
    """A file-name property: "" when absent, empty or ``Unassigned``."""
    value = _text(element, tag)
    return "" if value is None or value == _UNASSIGNED else value


def _bool(element: ET.Element, tag: str, default: bool, file: Path, owner: str) -> bool:
    value = _text(element, tag)
    if value is None or value == "":
        return default
    lower = value.lower()
    if lower in ("true", "1"):
        return True
    if lower in ("false", "0"):
        return False
    raise DataError(f"{file}: <{tag}> of {owner} must be true or false, got {value!r}")


def _resolve(base: Path, name: str) -> Path:
    path = Path(name)
    return path if path.is_absolute() else base / path


# ---------------------------------------------------------------------------------------
# ExternalLoads
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ExternalForceSpec:
    """One ``<ExternalForce>`` of an ExternalLoads file.

    Attributes:
        name: The force's ``name`` attribute.
        applied_to_body: Body the force and torque act on.
        force_expressed_in_body: Frame of the force and torque columns (OpenSim's default
            ``ground``).
        point_expressed_in_body: Frame of the point columns (default ``ground``).
        force_identifier: Column prefix of the force (e.g. ``ground_force_v``); "" for none.
        point_identifier: Column prefix of the point of application; "" for none (the force
            then acts at the body origin).
        torque_identifier: Column prefix of the free torque; "" for none.
    """

    name: str
    applied_to_body: str
    force_expressed_in_body: str
    point_expressed_in_body: str
    force_identifier: str
    point_identifier: str
    torque_identifier: str

    def __post_init__(self) -> None:
        for field in (
            "name",
            "applied_to_body",
            "force_expressed_in_body",
            "point_expressed_in_body",
            "force_identifier",
            "point_identifier",
            "torque_identifier",
        ):
            if not isinstance(getattr(self, field), str):
                raise InputError(f"{field} must be a string, got {getattr(self, field)!r}")
        if not self.applied_to_body:
            raise InputError(f"external force {self.name!r}: applied_to_body must not be empty")
        if not self.force_identifier and not self.torque_identifier:
            raise InputError(
                f"external force {self.name!r} has neither a force nor a torque identifier"
            )
        if self.point_identifier and not self.force_identifier:
            raise InputError(
                f"external force {self.name!r} has a point identifier but no force identifier"
            )

    @staticmethod
    def _labels(identifier: str) -> tuple[str, ...]:
        return tuple(identifier + axis for axis in _AXES) if identifier else ()

    def force_labels(self) -> tuple[str, ...]:
        """Force columns, e.g. ``ground_force_vx``, ``..vy``, ``..vz`` [N]; () if none."""
        return self._labels(self.force_identifier)

    def point_labels(self) -> tuple[str, ...]:
        """Point-of-application columns, e.g. ``ground_force_px`` .. [m]; () if none."""
        return self._labels(self.point_identifier)

    def torque_labels(self) -> tuple[str, ...]:
        """Free-torque columns, e.g. ``ground_torque_x`` .. [N·m]; () if none."""
        return self._labels(self.torque_identifier)

    def identifiers(self) -> tuple[str, ...]:
        """The non-empty identifiers: force, point, torque, in that order."""
        return tuple(
            i for i in (self.force_identifier, self.point_identifier, self.torque_identifier) if i
        )


@dataclass(frozen=True)
class ExternalLoads:
    """An ExternalLoads file.

    Attributes:
        name: The ``name`` attribute of ``<ExternalLoads>``.
        forces: The enabled external forces, in file order.
        data_file: The ``<datafile>`` resolved against the XML file's folder; None when absent.
        source: The XML file's path ("" when built in memory).
    """

    name: str
    forces: tuple[ExternalForceSpec, ...]
    data_file: Path | None
    source: str = ""

    def __post_init__(self) -> None:
        forces = tuple(self.forces)
        for force in forces:
            if not isinstance(force, ExternalForceSpec):
                raise InputError(f"forces must hold ExternalForceSpec, got {force!r}")
        names = [force.name for force in forces]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InputError(f"external force names must be unique; repeated: {duplicates}")
        object.__setattr__(self, "forces", forces)
        if self.data_file is not None:
            object.__setattr__(self, "data_file", Path(self.data_file))

    def force(self, name: str) -> ExternalForceSpec:
        """The external force called ``name``.

        Raises:
            InputError: No force has that name (the message lists the names).
        """
        for force in self.forces:
            if force.name == name:
                return force
        raise InputError(
            f"{self.source or 'ExternalLoads'} has no external force {name!r}; its forces are"
            f" {[f.name for f in self.forces]}"
        )


def read_external_loads(path: str | os.PathLike[str]) -> ExternalLoads:
    """Read an OpenSim ExternalLoads XML file.

    Forces with ``<isDisabled> true </isDisabled>`` (OpenSim 3) or
    ``<appliesForce> false </appliesForce>`` (OpenSim 4) are left out.

    Args:
        path: The XML file.

    Returns:
        The enabled forces and the data file, resolved against the XML file's folder.

    Raises:
        InputError: The path does not exist.
        DataError: Malformed XML (with the parser's line), a root that is not
            ``<ExternalLoads>``, an ``<ExternalForce>`` without a name or ``applied_to_body``,
            with neither a force nor a torque identifier, or with a point but no force.
    """
    file, root = _parse(path, "ExternalLoads")
    loads = _document_object(root, "ExternalLoads", file, "ExternalLoads")
    objects = loads.find("objects")
    elements = [] if objects is None else objects.findall("ExternalForce")
    forces = []
    for position, element in enumerate(elements, start=1):
        name = (element.get("name") or "").strip()
        owner = f"<ExternalForce> number {position}" + (f" ({name!r})" if name else "")
        if not name:
            raise DataError(f"ExternalLoads file {file}: {owner} has no name attribute")
        if _bool(element, "isDisabled", False, file, owner):
            continue
        if not _bool(element, "appliesForce", True, file, owner):
            continue
        body = _text(element, "applied_to_body")
        if not body:
            raise DataError(
                f"ExternalLoads file {file}: {owner} lacks the tag <applied_to_body>"
                " (the body the force acts on)"
            )
        spec = {
            "force_identifier": _text(element, "force_identifier") or "",
            "point_identifier": _text(element, "point_identifier") or "",
            "torque_identifier": _text(element, "torque_identifier") or "",
        }
        if not spec["force_identifier"] and not spec["torque_identifier"]:
            raise DataError(
                f"ExternalLoads file {file}: {owner} has neither <force_identifier> nor"
                " <torque_identifier>; OpenSim needs at least one"
            )
        if spec["point_identifier"] and not spec["force_identifier"]:
            raise DataError(
                f"ExternalLoads file {file}: {owner} has a <point_identifier> but no"
                " <force_identifier>"
            )
        forces.append(
            ExternalForceSpec(
                name=name,
                applied_to_body=body,
                force_expressed_in_body=_text(element, "force_expressed_in_body") or "ground",
                point_expressed_in_body=_text(element, "point_expressed_in_body") or "ground",
                **spec,
            )
        )
    names = [force.name for force in forces]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise DataError(f"ExternalLoads file {file}: repeated <ExternalForce> names {repeated}")
    data_name = _file_name(loads, "datafile")
    return ExternalLoads(
        name=(loads.get("name") or "").strip(),
        forces=tuple(forces),
        data_file=_resolve(file.parent, data_name) if data_name else None,
        source=str(file),
    )


def check_external_loads_columns(loads: ExternalLoads, storage: Storage) -> None:
    """Check that ``storage`` holds every column that ``loads`` names, as OpenSim needs.

    For each identifier the labels identifier + x, y, z must be present, and exactly those
    three columns may start with it (OpenSim takes all the columns with the prefix, in file
    order, and requires three).

    Raises:
        DataError: Naming the XML file, the force, the missing (or extra) label and the data
            file.
    """
    if not isinstance(loads, ExternalLoads):
        raise InputError(f"loads must be ExternalLoads, got {type(loads).__name__}")
    if not isinstance(storage, Storage):
        raise InputError(f"storage must be a Storage, got {type(storage).__name__}")
    xml = loads.source or "ExternalLoads (built in memory)"
    data = storage.source or "the data storage (built in memory)"
    for force in loads.forces:
        for identifier in force.identifiers():
            expected = tuple(identifier + axis for axis in _AXES)
            for label in expected:
                if not storage.has(label):
                    raise DataError(
                        f"{xml}: external force {force.name!r} needs the column {label!r}"
                        f" (identifier {identifier!r}), which data file {data} lacks"
                    )
            matching = tuple(label for label in storage.labels if label.startswith(identifier))
            if matching != expected:
                raise DataError(
                    f"{xml}: external force {force.name!r}: OpenSim takes every column of"
                    f" data file {data} that starts with {identifier!r}, in file order, as"
                    f" x, y, z, and needs exactly {list(expected)}; the file has"
                    f" {list(matching)}"
                )


# ---------------------------------------------------------------------------------------
# InverseDynamicsTool setup
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class InverseDynamicsSetup:
    """An InverseDynamicsTool setup file, its paths resolved.

    Attributes:
        name: The tool's ``name`` attribute (OpenSim's trial name).
        model_file: The .osim model.
        coordinates_file: The coordinates (.mot / .sto).
        external_loads_file: The ExternalLoads XML; None when the setup has none.
        time_range_s: (start, end) [s], start < end.
        lowpass_cutoff_hz: Cutoff of the coordinates' low-pass filter [Hz]; None when the
            setup's value is negative or absent (no filtering).
        output_gen_force_file: File name of the generalized forces OpenSim writes.
        results_directory: Where OpenSim writes them, resolved against the setup's folder.
        forces_to_exclude: Force names or groups excluded from the model (e.g. ``Muscles``).
        source: The setup file's path ("" when built in memory).
    """

    name: str
    model_file: Path
    coordinates_file: Path
    external_loads_file: Path | None
    time_range_s: tuple[float, float]
    lowpass_cutoff_hz: float | None
    output_gen_force_file: str
    results_directory: Path
    forces_to_exclude: tuple[str, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "model_file", Path(self.model_file))
        object.__setattr__(self, "coordinates_file", Path(self.coordinates_file))
        object.__setattr__(self, "results_directory", Path(self.results_directory))
        if self.external_loads_file is not None:
            object.__setattr__(self, "external_loads_file", Path(self.external_loads_file))
        try:
            start, end = (float(v) for v in self.time_range_s)
        except (TypeError, ValueError):
            raise InputError(
                f"time_range_s must be two numbers, got {self.time_range_s!r}"
            ) from None
        if math.isnan(start) or math.isnan(end) or not start < end:
            raise InputError(f"time_range_s must be increasing, got {self.time_range_s!r}")
        object.__setattr__(self, "time_range_s", (start, end))
        if self.lowpass_cutoff_hz is not None:
            cutoff = float(self.lowpass_cutoff_hz)
            if not (math.isfinite(cutoff) and cutoff > 0.0):
                raise InputError(
                    f"lowpass_cutoff_hz must be > 0 Hz or None, got {self.lowpass_cutoff_hz!r}"
                )
            object.__setattr__(self, "lowpass_cutoff_hz", cutoff)
        object.__setattr__(self, "forces_to_exclude", tuple(self.forces_to_exclude))


def read_inverse_dynamics_setup(
    path: str | os.PathLike[str], *, check_files: bool = True
) -> InverseDynamicsSetup:
    """Read an OpenSim InverseDynamicsTool setup file.

    Relative paths of input files (model, coordinates, external loads) are resolved against
    ``<input_directory>`` when it is not empty (itself relative to the setup's folder), else
    against the setup's folder, where OpenSim changes directory before it runs;
    ``<results_directory>`` against the setup's folder.

    Args:
        path: The setup XML file.
        check_files: Require the model, coordinates and external-loads files to exist.

    Returns:
        The setup.

    Raises:
        InputError: The setup does not exist; with ``check_files``, a file it names does not
            exist (the message names the setup, the tag and the resolved path).
        DataError: Malformed XML (with the parser's line), no ``<InverseDynamicsTool>``, a
            missing ``<model_file>``, ``<coordinates_file>`` or ``<time_range>``, a time range
            that is not two increasing numbers, a cutoff that is not a number or is zero.
    """
    file, root = _parse(path, "InverseDynamicsTool setup")
    what = f"InverseDynamicsTool setup {file}"
    tool = _document_object(root, "InverseDynamicsTool", file, "InverseDynamicsTool setup")
    folder = file.parent
    input_directory = _file_name(tool, "input_directory")
    base = _resolve(folder, input_directory) if input_directory else folder

    def required_file(tag: str) -> Path:
        value = _file_name(tool, tag)
        if not value:
            raise DataError(f"{what} lacks the tag <{tag}> (or it is empty / Unassigned)")
        return _resolve(base, value)

    model_file = required_file("model_file")
    coordinates_file = required_file("coordinates_file")
    loads_name = _file_name(tool, "external_loads_file")
    external_loads_file = _resolve(base, loads_name) if loads_name else None

    range_text = _text(tool, "time_range")
    if range_text is None or not range_text:
        raise DataError(f"{what} lacks the tag <time_range> (start and end times [s])")
    parts = range_text.split()
    try:
        numbers = [float(part) for part in parts]
    except ValueError:
        numbers = []
    if len(parts) != 2 or len(numbers) != 2 or any(math.isnan(n) for n in numbers):
        raise DataError(f"{what}: <time_range> must be two numbers, got {range_text!r}")
    if not numbers[0] < numbers[1]:
        raise DataError(f"{what}: <time_range> must increase (start < end), got {range_text!r}")

    cutoff_text = _text(tool, "lowpass_cutoff_frequency_for_coordinates")
    cutoff: float | None = None
    if cutoff_text:
        try:
            value = float(cutoff_text)
        except ValueError:
            raise DataError(
                f"{what}: <lowpass_cutoff_frequency_for_coordinates> must be a number,"
                f" got {cutoff_text!r}"
            ) from None
        if math.isnan(value) or math.isinf(value) or value == 0.0:
            raise DataError(
                f"{what}: <lowpass_cutoff_frequency_for_coordinates> must be > 0 Hz to"
                f" filter or negative for no filtering, got {cutoff_text!r}"
            )
        cutoff = value if value > 0.0 else None

    results = _text(tool, "results_directory") or ""
    setup = InverseDynamicsSetup(
        name=(tool.get("name") or "").strip(),
        model_file=model_file,
        coordinates_file=coordinates_file,
        external_loads_file=external_loads_file,
        time_range_s=(numbers[0], numbers[1]),
        lowpass_cutoff_hz=cutoff,
        output_gen_force_file=_text(tool, "output_gen_force_file") or "inverse_dynamics.sto",
        results_directory=_resolve(folder, results) if results else folder,
        forces_to_exclude=tuple((_text(tool, "forces_to_exclude") or "").split()),
        source=str(file),
    )
    if check_files:
        for tag, target in (
            ("model_file", setup.model_file),
            ("coordinates_file", setup.coordinates_file),
            ("external_loads_file", setup.external_loads_file),
        ):
            if target is not None and not target.is_file():
                raise InputError(f"{what}: <{tag}> names {target}, which does not exist")
    return setup
