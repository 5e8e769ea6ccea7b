"""OpenSim .osim models posed with the ``opensim`` package: model facts, landmarks and
segment inertials.

Everything here asks OpenSim itself: a model is loaded by ``opensim.Model``, posed by setting
its coordinates on a ``State`` and realizing it to the position stage, and points are read
in OpenSim's ground frame, which is humanbody's world frame (X forward, Y up, Z to the
subject's right). Nothing returned holds an OpenSim object.

Landmarks ([`LANDMARK_NAMES`][humanbody.io.opensim_model.LANDMARK_NAMES]), per side:

* ``hip``, ``knee``, ``ankle``, ``mtp``: the joint centres, i.e. the origin of the *child*
  frame of the joint whose child is the femur, tibia, talus or toes body, posed by OpenSim.
  The child frame is the point that the joint's spatial transform moves, so a knee whose
  translation depends on its angle (gait2354, gait2392, Rajagopal) gets the centre OpenSim
  computes for that angle. In gait2354 the child offset frames have zero translation, so
  these are the body origins.
* ``heel``: the model's heel marker (``R.Heel`` / ``L.Heel``) when the MarkerSet has it,
  otherwise the calcaneus body origin. The marker is the point a gait lab measures on the
  skin at the back of the heel; the calcn origin of gait2354 sits at the back of the heel
  bone (about 2 cm in front of and below the marker in subject01), so it is the nearest
  point every such model defines.
* ``toe``: the toe-tip marker (``R.Toe.Tip`` / ``L.Toe.Tip``) when present, otherwise the
  toes body's centre of mass, the only point of the toes body every model defines; it lies
  roughly halfway between the MTP and the tip, so that fallback is a few centimetres short.
  In subject01 (gait2354) both the heel and the toe-tip markers are fixed to ``calcn``, so
  the ``toe`` landmark does not follow ``mtp_angle`` (which that IK result keeps at 0).

Measured on subject01's 73 IK frames: the knee translation moves the knee centre by
-5.3..+5.0 mm (femur x) and 454.0..468.2 mm below the hip (femur y) over knee angles of
-70°..+1°, so |hip→knee| spans 14 mm; |knee→ankle| is the rigid 425.065 mm tibia offset.

Which point was used for each landmark is recorded in ``landmark_sources``.

The ``opensim`` package is imported inside the functions, so importing humanbody does not
need it. OpenSim's console logging (including its warnings about missing geometry files)
is turned down to errors by these functions; see `_quiet_opensim`.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .._validate import finite_array, positive_float, readonly_array
from ..exceptions import InputError, MissingDependencyError, ModelError

__all__ = [
    "BODY_ROLES",
    "LANDMARK_NAMES",
    "SEGMENT_NAMES",
    "OsimInertials",
    "OsimModelInfo",
    "OsimPoses",
    "OsimSegmentInertial",
    "compute_osim_inertials",
    "compute_osim_poses",
    "read_osim_info",
]

_SIDES = (("right", "r"), ("left", "l"))
_LANDMARKS_PER_SIDE = ("hip", "knee", "ankle", "heel", "toe", "mtp")

LANDMARK_NAMES: tuple[str, ...] = (
    "pelvis_origin",
    *(f"right_{name}" for name in _LANDMARKS_PER_SIDE),
    *(f"left_{name}" for name in _LANDMARKS_PER_SIDE),
)
"""Landmark names, in this order: the pelvis origin, then hip, knee, ankle, heel, toe and
mtp of the right side, then the same of the left side."""

BODY_ROLES: tuple[str, ...] = (
    "pelvis",
    *(f"{bone}_{s}" for _, s in _SIDES for bone in ("femur", "tibia", "talus", "calcn", "toes")),
)
"""The bodies the landmarks and segments need, named as in gait2354, gait2392 and
Rajagopal 2015. ``body_names`` maps some of these roles to another model's body names."""

SEGMENT_NAMES: tuple[str, ...] = (
    "pelvis_and_upper_body",
    *(f"{side}_{seg}" for side, _ in _SIDES for seg in ("thigh", "shank", "foot")),
)
"""Segments of [`compute_osim_inertials`][humanbody.io.opensim_model.compute_osim_inertials]."""

# Which segment each body role belongs to.
_ROLE_SEGMENT = {"pelvis": "pelvis_and_upper_body"}
for _side, _s in _SIDES:
    _ROLE_SEGMENT.update(
        {
            f"femur_{_s}": f"{_side}_thigh",
            f"tibia_{_s}": f"{_side}_shank",
            f"talus_{_s}": f"{_side}_foot",
            f"calcn_{_s}": f"{_side}_foot",
            f"toes_{_s}": f"{_side}_foot",
        }
    )

# Default markers of the heel and toe landmarks (gait2354 / gait2392 MarkerSets).
_DEFAULT_MARKERS = {
    "right_heel": "R.Heel",
    "right_toe": "R.Toe.Tip",
    "left_heel": "L.Heel",
    "left_toe": "L.Toe.Tip",
}

_OPENSIM_HINT = (
    "needs the `opensim` package: pip install 'humanbody[opensim]' "
    "(PyPI opensim 4.6, Python 3.11/3.12)"
)


# ---------------------------------------------------------------------------------------
# Helpers shared with opensim_tool
# ---------------------------------------------------------------------------------------


def _import_opensim(feature: str) -> Any:
    """Import ``opensim`` or raise
    [`MissingDependencyError`][humanbody.exceptions.MissingDependencyError] naming
    ``feature``."""
    try:
        import opensim
    except ImportError as exc:
        raise MissingDependencyError(f"{feature} {_OPENSIM_HINT}") from exc
    return opensim


@contextlib.contextmanager
def _quiet_opensim(opensim: Any) -> Iterator[None]:
    """Show only OpenSim's errors from here on (no info lines, no missing-geometry warnings).

    The level is lowered, never raised, and not restored afterwards: setting it back to
    ``info`` would itself print a line (and create ``opensim.log`` in the current
    directory). ``opensim.Logger.setLevelString("info")`` turns the messages back on.
    """
    if opensim.Logger.getLevel() < opensim.Logger.Level_Error:
        opensim.Logger.setLevel(opensim.Logger.Level_Error)
    yield


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:300]


def _vec3(vec: Any) -> np.ndarray:
    return np.array([vec.get(0), vec.get(1), vec.get(2)], dtype=float)


def _mat33(mat: Any) -> np.ndarray:
    return np.array([[mat.get(i, j) for j in range(3)] for i in range(3)], dtype=float)


# ---------------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------------


@dataclass
class _Loaded:
    model: Any
    state: Any
    source: str


def _load(opensim: Any, path_or_model: object, prepare=None) -> _Loaded:
    """Load (or clone) a model, let ``prepare(model)`` edit it, build its system."""
    if isinstance(path_or_model, opensim.Model):
        source = path_or_model.getDocumentFileName() or f"model {path_or_model.getName()!r}"
        try:
            model = path_or_model.clone()  # the caller's model and its system stay untouched
        except RuntimeError as exc:
            raise ModelError(f"OpenSim cannot copy {source}: {_first_line(exc)}") from None
    elif isinstance(path_or_model, (str, os.PathLike)):
        path = Path(path_or_model)
        source = str(path)
        if not path.is_file():
            raise ModelError(f"OpenSim model file {source} does not exist")
        try:
            model = opensim.Model(str(path))
        except RuntimeError as exc:
            raise ModelError(
                f"OpenSim cannot load {source} as a model (.osim): {_first_line(exc)}"
            ) from None
    else:
        raise InputError(
            "path_or_model must be a path to an .osim file or an opensim.Model, "
            f"got {type(path_or_model).__name__}"
        )
    if prepare is not None:
        prepare(model)
    try:
        state = model.initSystem()
    except RuntimeError as exc:
        raise ModelError(
            f"OpenSim cannot build the system of {source}: {_first_line(exc)}"
        ) from None
    return _Loaded(model, state, source)


def _names(opensim_set: Any) -> tuple[str, ...]:
    return tuple(opensim_set.get(i).getName() for i in range(opensim_set.getSize()))


def _resolve_bodies(loaded: _Loaded, body_names: Mapping[str, str] | None) -> dict[str, Any]:
    """Map every role of [`BODY_ROLES`][humanbody.io.opensim_model.BODY_ROLES] to the model's Body,
    or raise ModelError."""
    mapping = {role: role for role in BODY_ROLES}
    if body_names is not None:
        if not isinstance(body_names, Mapping):
            raise InputError(f"body_names must be a mapping, got {type(body_names).__name__}")
        unknown = [key for key in body_names if key not in mapping]
        if unknown:
            raise InputError(
                f"body_names has unknown roles {unknown}; the roles are {list(BODY_ROLES)}"
            )
        for role, name in body_names.items():
            if not isinstance(name, str) or not name:
                raise InputError(f"body_names[{role!r}] must be a body name, got {name!r}")
            mapping[role] = name
    body_set = loaded.model.getBodySet()
    available = _names(body_set)
    missing = {role: name for role, name in mapping.items() if name not in available}
    if missing:
        raise ModelError(
            f"{loaded.source} has no body "
            + ", ".join(f"{name!r} (for {role})" for role, name in missing.items())
            + f"; its bodies are {list(available)} (map them with body_names=)"
        )
    return {role: body_set.get(name) for role, name in mapping.items()}


def _parent_joints(model: Any) -> dict[str, Any]:
    """Body name -> the joint whose child frame is fixed to that body."""
    joints = {}
    joint_set = model.getJointSet()
    for i in range(joint_set.getSize()):
        joint = joint_set.get(i)
        joints[joint.getChildFrame().findBaseFrame().getName()] = joint
    return joints


# ---------------------------------------------------------------------------------------
# Model facts
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class OsimModelInfo:
    """Plain facts about an .osim model (no OpenSim object inside).

    Attributes:
        path: The model file (as given).
        body_mass_kg: Total mass of the model's bodies [kg].
        bodies: Body names (ground excluded), in the model's order.
        coordinates: Coordinate names, in the model's order.
        rotational: The coordinates whose motion type is rotational: their values are in
            [rad] inside OpenSim and in [deg] in .mot files with ``inDegrees=yes``.
    """

    path: str
    body_mass_kg: float
    bodies: tuple[str, ...]
    coordinates: tuple[str, ...]
    rotational: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", str(self.path))
        object.__setattr__(
            self, "body_mass_kg", positive_float("body_mass_kg", self.body_mass_kg, "kg")
        )
        for name in ("bodies", "coordinates", "rotational"):
            value = tuple(getattr(self, name))
            if not all(isinstance(item, str) for item in value):
                raise InputError(f"{name} must be names (str), got {value!r}")
            object.__setattr__(self, name, value)
        extra = [name for name in self.rotational if name not in self.coordinates]
        if extra:
            raise InputError(f"rotational names {extra} that are not coordinates")


def read_osim_info(path: str | os.PathLike[str]) -> OsimModelInfo:
    """Read the bodies, coordinates and total mass of an .osim model with OpenSim.

    Args:
        path: The .osim file.

    Returns:
        The model's facts.

    Raises:
        MissingDependencyError: ``opensim`` is not installed.
        ModelError: OpenSim cannot load the file.
    """
    opensim = _import_opensim("read_osim_info")
    with _quiet_opensim(opensim):
        loaded = _load(opensim, path)
        model, state = loaded.model, loaded.state
        coordinate_set = model.getCoordinateSet()
        rotational = tuple(
            coordinate_set.get(i).getName()
            for i in range(coordinate_set.getSize())
            if coordinate_set.get(i).getMotionType() == opensim.Coordinate.Rotational
        )
        return OsimModelInfo(
            path=str(path),
            body_mass_kg=float(model.getTotalMass(state)),
            bodies=_names(model.getBodySet()),
            coordinates=_names(coordinate_set),
            rotational=rotational,
        )


# ---------------------------------------------------------------------------------------
# Landmarks
# ---------------------------------------------------------------------------------------


def _check_landmark_map(
    field_name: str, items: Mapping[str, object], shape: tuple[int | None, ...]
) -> Mapping[str, np.ndarray]:
    if not isinstance(items, Mapping):
        raise InputError(f"{field_name} must be a mapping, got {type(items).__name__}")
    missing = [name for name in LANDMARK_NAMES if name not in items]
    if missing:
        raise InputError(f"{field_name} lacks {missing}; it needs {list(LANDMARK_NAMES)}")
    out = {}
    for name in LANDMARK_NAMES:
        out[name] = readonly_array(finite_array(f"{field_name}[{name!r}]", items[name], shape))
    return MappingProxyType(out)


@dataclass(frozen=True, eq=False)
class OsimPoses:
    """Landmarks and pelvis orientation of an OpenSim model over a motion.

    Attributes:
        landmarks_in_ground_m: Landmark name
            ([`LANDMARK_NAMES`][humanbody.io.opensim_model.LANDMARK_NAMES]) -> position in ground
            [m], each shape (n, 3); read-only.
        pelvis_rotation_in_ground: Rotation matrices of the pelvis body, shape (n, 3, 3):
            column k is the pelvis body's k-th axis expressed in ground; read-only.
        landmark_sources: Landmark name -> the OpenSim point used for it (e.g.
            ``"marker R.Heel on calcn_r"``, ``"origin of knee_r's child frame"``).
        torso_rotation_in_ground: The same for the model's ``torso`` body, (n, 3, 3), or
            ``None`` when it has none.
    """

    landmarks_in_ground_m: Mapping[str, np.ndarray]
    pelvis_rotation_in_ground: np.ndarray
    landmark_sources: Mapping[str, str] = field(default_factory=dict)
    torso_rotation_in_ground: np.ndarray | None = None

    def __post_init__(self) -> None:
        rotation = finite_array(
            "pelvis_rotation_in_ground", self.pelvis_rotation_in_ground, (None, 3, 3)
        )
        n = rotation.shape[0]
        if n == 0:
            raise InputError("pelvis_rotation_in_ground must have at least one frame")
        orthonormality = np.abs(np.einsum("nji,njk->nik", rotation, rotation) - np.eye(3)).max()
        # OpenSim's rotations are orthonormal to rounding; 1e-9 also admits a round trip
        # through a text file with 10 significant digits.
        if orthonormality > 1e-9:
            raise InputError(
                "pelvis_rotation_in_ground must hold rotation matrices (RᵀR = I), "
                f"got an error of {orthonormality:.3g}"
            )
        object.__setattr__(self, "pelvis_rotation_in_ground", readonly_array(rotation))
        if self.torso_rotation_in_ground is not None:
            torso = finite_array(
                "torso_rotation_in_ground", self.torso_rotation_in_ground, (n, 3, 3)
            )
            object.__setattr__(self, "torso_rotation_in_ground", readonly_array(torso))
        object.__setattr__(
            self,
            "landmarks_in_ground_m",
            _check_landmark_map("landmarks_in_ground_m", self.landmarks_in_ground_m, (n, 3)),
        )
        sources = dict(self.landmark_sources)
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in sources.items()):
            raise InputError("landmark_sources must map landmark names to descriptions (str)")
        object.__setattr__(self, "landmark_sources", MappingProxyType(sources))

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.pelvis_rotation_in_ground.shape[0])


TORSO_BODY = "torso"
"""The trunk's body in gait2354, gait2392 and Rajagopal 2015."""


def _resolve_markers(
    marker_names: Mapping[str, str | None] | None,
) -> tuple[dict[str, str | None], set[str]]:
    """Marker name per heel/toe landmark, and the landmarks whose marker the caller chose
    (those must exist; a default marker that is absent falls back silently)."""
    names: dict[str, str | None] = dict(_DEFAULT_MARKERS)
    explicit: set[str] = set()
    if marker_names is not None:
        if not isinstance(marker_names, Mapping):
            raise InputError(f"marker_names must be a mapping, got {type(marker_names).__name__}")
        unknown = [key for key in marker_names if key not in _DEFAULT_MARKERS]
        if unknown:
            raise InputError(
                f"marker_names has unknown landmarks {unknown}; valid: {list(_DEFAULT_MARKERS)}"
            )
        for key, value in marker_names.items():
            if value is not None and (not isinstance(value, str) or not value):
                raise InputError(f"marker_names[{key!r}] must be a marker name or None")
            names[key] = value
            if value is not None:
                explicit.add(key)
    return names, explicit


def _landmark_readers(
    loaded: _Loaded,
    bodies: Mapping[str, Any],
    marker_names: Mapping[str, str | None] | None,
) -> tuple[dict[str, Any], dict[str, str]]:
    """Landmark name -> function(state) returning an OpenSim Vec3 in ground, and the
    description of each point."""
    opensim_model = loaded.model
    markers, explicit = _resolve_markers(marker_names)
    joints = _parent_joints(opensim_model)
    marker_set = opensim_model.getMarkerSet()
    readers: dict[str, Any] = {}
    sources: dict[str, str] = {}

    pelvis = bodies["pelvis"]
    readers["pelvis_origin"] = pelvis.getPositionInGround
    sources["pelvis_origin"] = f"origin of body {pelvis.getName()}"

    def joint_centre(landmark: str, body: Any) -> None:
        joint = joints.get(body.getName())
        if joint is None:
            raise ModelError(
                f"{loaded.source}: no joint has body {body.getName()!r} as its child, so "
                f"the {landmark} joint centre is undefined"
            )
        child = joint.getChildFrame()
        readers[landmark] = child.getPositionInGround
        sources[landmark] = (
            f"origin of {joint.getName()}'s child frame {child.getName()} on {body.getName()}"
        )

    for side, s in _SIDES:
        joint_centre(f"{side}_hip", bodies[f"femur_{s}"])
        joint_centre(f"{side}_knee", bodies[f"tibia_{s}"])
        joint_centre(f"{side}_ankle", bodies[f"talus_{s}"])
        joint_centre(f"{side}_mtp", bodies[f"toes_{s}"])
        foot = {bodies[f"{bone}_{s}"].getName() for bone in ("talus", "calcn", "toes")}
        for landmark, fallback in ((f"{side}_heel", "calcn"), (f"{side}_toe", "toes")):
            marker_name = markers[landmark]
            if marker_name is not None and marker_set.contains(marker_name):
                marker = marker_set.get(marker_name)
                on = marker.getParentFrame().findBaseFrame().getName()
                if on not in foot:
                    raise ModelError(
                        f"{loaded.source}: marker {marker_name!r} for {landmark} is fixed to "
                        f"{on!r}, not to a body of the {side} foot {sorted(foot)}"
                    )
                readers[landmark] = marker.getLocationInGround
                sources[landmark] = f"marker {marker_name} on {on}"
                continue
            if landmark in explicit:
                raise ModelError(
                    f"{loaded.source} has no marker {marker_name!r} (for {landmark}); its "
                    f"markers are {list(_names(marker_set))}"
                )
            body = bodies[f"{fallback}_{s}"]
            if fallback == "calcn":
                readers[landmark] = body.getPositionInGround
                sources[landmark] = f"origin of body {body.getName()} (no marker {marker_name})"
            else:
                com = body.getMassCenter()
                readers[landmark] = lambda state, body=body, com=com: (
                    body.findStationLocationInGround(state, com)
                )
                sources[landmark] = (
                    f"centre of mass of body {body.getName()} (no marker {marker_name})"
                )
    return readers, sources


def _has_enforced_constraints(model: Any, state: Any) -> bool:
    constraint_set = model.getConstraintSet()
    return any(constraint_set.get(i).isEnforced(state) for i in range(constraint_set.getSize()))


def compute_osim_poses(
    path_or_model: str | os.PathLike[str] | Any,
    coordinate_names: Sequence[str],
    values: np.ndarray,
    *,
    body_names: Mapping[str, str] | None = None,
    marker_names: Mapping[str, str | None] | None = None,
) -> OsimPoses:
    """Pose an OpenSim model frame by frame and read its landmarks in ground.

    Each frame sets the listed coordinates on one ``State`` (without enforcing constraints)
    and realizes it to the position stage; coordinates not listed keep their default values.
    The listed coordinates are unlocked and unclamped on a private copy of the model so that
    the values given are the values posed. A model with enforced kinematic constraints
    (e.g. coupled coordinates) is assembled after the values are set, so its dependent
    coordinates follow; the model's coordinates are then as OpenSim's assembly leaves them.

    Args:
        path_or_model: An .osim file or an ``opensim.Model`` (which is copied, not changed).
        coordinate_names: The coordinates whose values are given (the columns of
            ``values``).
        values: Coordinate values, shape (n, len(coordinate_names)), in OpenSim's internal
            units: [rad] for rotational coordinates, [m] for translational ones.
        body_names: Optional role -> body name (roles in
            [`BODY_ROLES`][humanbody.io.opensim_model.BODY_ROLES]) for models
            that do not use gait2354's body names.
        marker_names: Optional heel/toe landmark (``"right_heel"``, ``"right_toe"``,
            ``"left_heel"``, ``"left_toe"``) -> marker name; ``None`` forces the body-point
            fallback. A marker named here must exist; the default markers (``R.Heel``,
            ``R.Toe.Tip``, ``L.Heel``, ``L.Toe.Tip``) are used only when present.

    Returns:
        The landmarks ([`LANDMARK_NAMES`][humanbody.io.opensim_model.LANDMARK_NAMES]) and the
        pelvis orientation, per frame.

    Raises:
        MissingDependencyError: ``opensim`` is not installed.
        ModelError: OpenSim cannot load the model, or it lacks a coordinate, body or
            marker named.
        InputError: ``coordinate_names`` or ``values`` is malformed.
    """
    if isinstance(coordinate_names, str) or not isinstance(coordinate_names, Sequence):
        raise InputError(f"coordinate_names must be a sequence of names, got {coordinate_names!r}")
    names = tuple(coordinate_names)
    if not names or not all(isinstance(name, str) for name in names):
        raise InputError(f"coordinate_names must be one or more names (str), got {names!r}")
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise InputError(f"coordinate_names lists {duplicates} more than once")
    table = finite_array("values", values, (None, len(names)))
    if table.shape[0] == 0:
        raise InputError("values must have at least one frame (row)")

    opensim = _import_opensim("compute_osim_poses")
    with _quiet_opensim(opensim):

        def prepare(model: Any) -> None:
            coordinate_set = model.getCoordinateSet()
            available = _names(coordinate_set)
            unknown = [name for name in names if name not in available]
            if unknown:
                raise ModelError(
                    f"{source_of(model)} has no coordinate {unknown}; its coordinates are "
                    f"{list(available)}"
                )
            for name in names:
                coordinate = coordinate_set.get(name)
                coordinate.set_locked(False)
                coordinate.set_clamped(False)

        def source_of(model: Any) -> str:
            if isinstance(path_or_model, (str, os.PathLike)):
                return str(path_or_model)
            return model.getDocumentFileName() or f"model {model.getName()!r}"

        loaded = _load(opensim, path_or_model, prepare)
        model, state = loaded.model, loaded.state
        bodies = _resolve_bodies(loaded, body_names)
        readers, sources = _landmark_readers(loaded, bodies, marker_names)
        coordinate_set = model.getCoordinateSet()
        coordinates = [coordinate_set.get(name) for name in names]
        assemble = _has_enforced_constraints(model, state)
        pelvis = bodies["pelvis"]
        body_set = model.getBodySet()
        torso = body_set.get(TORSO_BODY) if body_set.contains(TORSO_BODY) else None

        n = table.shape[0]
        points = {name: np.empty((n, 3)) for name in LANDMARK_NAMES}
        rotations = np.empty((n, 3, 3))
        torso_rotations = np.empty((n, 3, 3)) if torso is not None else None
        for frame in range(n):
            row = table[frame]
            for coordinate, value in zip(coordinates, row, strict=True):
                coordinate.setValue(state, float(value), False)
            if assemble:
                model.assemble(state)
            model.realizePosition(state)
            for name in LANDMARK_NAMES:
                points[name][frame] = _vec3(readers[name](state))
            rotations[frame] = _mat33(pelvis.getTransformInGround(state).R().asMat33())
            if torso is not None:
                torso_rotations[frame] = _mat33(torso.getTransformInGround(state).R().asMat33())
    return OsimPoses(
        landmarks_in_ground_m=points,
        pelvis_rotation_in_ground=rotations,
        landmark_sources=sources,
        torso_rotation_in_ground=torso_rotations,
    )


# ---------------------------------------------------------------------------------------
# Segment inertials
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class OsimSegmentInertial:
    """Mass, centre of mass and inertia of one segment made of OpenSim bodies.

    Attributes:
        name: One of [`SEGMENT_NAMES`][humanbody.io.opensim_model.SEGMENT_NAMES].
        mass_kg: Mass [kg].
        com_in_ground_m: Centre of mass in ground at the default pose [m], shape (3,).
        inertia_about_com_in_ground_kg_m2: Inertia tensor about the centre of mass,
            expressed in ground axes, at the default pose [kg·m²], shape (3, 3).
        bodies: The OpenSim bodies combined.
    """

    name: str
    mass_kg: float
    com_in_ground_m: np.ndarray
    inertia_about_com_in_ground_kg_m2: np.ndarray
    bodies: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.name not in SEGMENT_NAMES:
            raise InputError(f"name must be one of {list(SEGMENT_NAMES)}, got {self.name!r}")
        object.__setattr__(self, "mass_kg", positive_float("mass_kg", self.mass_kg, "kg"))
        com = finite_array("com_in_ground_m", self.com_in_ground_m, (3,))
        inertia = finite_array(
            "inertia_about_com_in_ground_kg_m2", self.inertia_about_com_in_ground_kg_m2, (3, 3)
        )
        asymmetry = np.abs(inertia - inertia.T).max()
        # Rotated and summed tensors stay symmetric to a few ulps of their largest entry.
        if asymmetry > 1e-12 * max(1.0, np.abs(inertia).max()):
            raise InputError(
                f"inertia_about_com_in_ground_kg_m2 of {self.name} must be symmetric, "
                f"got an asymmetry of {asymmetry:.3g} kg·m²"
            )
        object.__setattr__(self, "com_in_ground_m", readonly_array(com))
        object.__setattr__(
            self, "inertia_about_com_in_ground_kg_m2", readonly_array(0.5 * (inertia + inertia.T))
        )
        bodies = tuple(self.bodies)
        if not bodies or not all(isinstance(b, str) for b in bodies):
            raise InputError(f"bodies must be one or more body names, got {bodies!r}")
        object.__setattr__(self, "bodies", bodies)


@dataclass(frozen=True, eq=False)
class OsimInertials:
    """Segment inertials and landmarks of an OpenSim model at its default pose.

    Attributes:
        segments: Segment name ([`SEGMENT_NAMES`][humanbody.io.opensim_model.SEGMENT_NAMES]) -> its
            inertial; read-only mapping.
        landmarks_in_ground_m: Landmark name -> position in ground at the same default pose
            [m], each shape (3,); read-only.
        body_mass_kg: Total mass of the model [kg].
        landmark_sources: Landmark name -> the OpenSim point used for it.
    """

    segments: Mapping[str, OsimSegmentInertial]
    landmarks_in_ground_m: Mapping[str, np.ndarray]
    body_mass_kg: float
    landmark_sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.segments, Mapping):
            raise InputError(f"segments must be a mapping, got {type(self.segments).__name__}")
        missing = [name for name in SEGMENT_NAMES if name not in self.segments]
        if missing:
            raise InputError(f"segments lacks {missing}; it needs {list(SEGMENT_NAMES)}")
        for name, segment in self.segments.items():
            if not isinstance(segment, OsimSegmentInertial) or segment.name != name:
                raise InputError(f"segments[{name!r}] must be the OsimSegmentInertial {name}")
        object.__setattr__(self, "segments", MappingProxyType(dict(self.segments)))
        object.__setattr__(
            self,
            "landmarks_in_ground_m",
            _check_landmark_map("landmarks_in_ground_m", self.landmarks_in_ground_m, (3,)),
        )
        object.__setattr__(
            self, "body_mass_kg", positive_float("body_mass_kg", self.body_mass_kg, "kg")
        )
        object.__setattr__(self, "landmark_sources", MappingProxyType(dict(self.landmark_sources)))


def _segment_of_bodies(model: Any, bodies: Mapping[str, Any]) -> dict[str, str]:
    """Body name -> segment: a body belongs to the segment of its nearest ancestor (itself
    included) among the role bodies; bodies above the pelvis chain (torso, head, arms) and
    any body whose chain reaches ground without a role body go to pelvis_and_upper_body."""
    role_of = {body.getName(): role for role, body in bodies.items()}
    joints = _parent_joints(model)
    out = {}
    for name in _names(model.getBodySet()):
        current, seen = name, set()
        segment = "pelvis_and_upper_body"
        while current not in seen:
            seen.add(current)
            if current in role_of:
                segment = _ROLE_SEGMENT[role_of[current]]
                break
            joint = joints.get(current)
            if joint is None:
                break
            current = joint.getParentFrame().findBaseFrame().getName()
        out[name] = segment
    return out


def compute_osim_inertials(
    path_or_model: str | os.PathLike[str] | Any,
    *,
    body_names: Mapping[str, str] | None = None,
    marker_names: Mapping[str, str | None] | None = None,
) -> OsimInertials:
    """Combine an OpenSim model's bodies into humanbody's seven segments at the default pose.

    thigh = femur, shank = tibia, foot = talus + calcn + toes, pelvis_and_upper_body = pelvis
    and every other body (torso, head, arms, ...). A body that is not one of these roles
    joins the segment of its nearest ancestor among them (a patella hung on the femur joins
    the thigh). The default pose has every coordinate at its default value. Each body's
    inertia about its own centre of mass (OpenSim's ``inertia`` property) is rotated to
    ground and moved to the segment's centre of mass by the parallel-axis theorem.

    Args:
        path_or_model: An .osim file or an ``opensim.Model`` (which is copied, not changed).
        body_names: Optional role -> body name, as for
            [`compute_osim_poses`][humanbody.io.opensim_model.compute_osim_poses].
        marker_names: Optional heel/toe markers, as for
            [`compute_osim_poses`][humanbody.io.opensim_model.compute_osim_poses].

    Returns:
        The segments, the landmarks at the same pose, and the total mass.

    Raises:
        MissingDependencyError: ``opensim`` is not installed.
        ModelError: OpenSim cannot load the model, it lacks a body or marker named, or a
            segment has no mass.
        InputError: A mapping is malformed.
    """
    opensim = _import_opensim("compute_osim_inertials")
    with _quiet_opensim(opensim):
        loaded = _load(opensim, path_or_model)
        model, state = loaded.model, loaded.state
        bodies = _resolve_bodies(loaded, body_names)
        readers, sources = _landmark_readers(loaded, bodies, marker_names)
        if _has_enforced_constraints(model, state):
            model.assemble(state)
        model.realizePosition(state)
        landmarks = {name: _vec3(readers[name](state)) for name in LANDMARK_NAMES}
        segment_of = _segment_of_bodies(model, bodies)
        parts: dict[str, list[tuple[str, float, np.ndarray, np.ndarray]]] = {
            name: [] for name in SEGMENT_NAMES
        }
        body_set = model.getBodySet()
        for i in range(body_set.getSize()):
            body = body_set.get(i)
            rotation = _mat33(body.getTransformInGround(state).R().asMat33())
            com = _vec3(body.findStationLocationInGround(state, body.getMassCenter()))
            inertia = body.getInertia()
            (ixx, iyy, izz), (ixy, ixz, iyz) = (
                _vec3(inertia.getMoments()),
                _vec3(inertia.getProducts()),
            )
            in_body = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            parts[segment_of[body.getName()]].append(
                (body.getName(), float(body.getMass()), com, rotation @ in_body @ rotation.T)
            )
        total_mass_kg = float(model.getTotalMass(state))

    segments = {}
    for name, members in parts.items():
        mass = sum(m for _, m, _, _ in members)
        if not members or mass <= 0.0:
            raise ModelError(
                f"segment {name} of {loaded.source} has no mass (bodies "
                f"{[b for b, *_ in members]})"
            )
        com = sum(m * c for _, m, c, _ in members) / mass
        inertia = np.zeros((3, 3))
        for _, m, c, inertia_own in members:
            d = c - com
            inertia += inertia_own + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
        segments[name] = OsimSegmentInertial(
            name=name,
            mass_kg=mass,
            com_in_ground_m=com,
            inertia_about_com_in_ground_kg_m2=inertia,
            bodies=tuple(b for b, *_ in members),
        )
    return OsimInertials(
        segments=segments,
        landmarks_in_ground_m=landmarks,
        body_mass_kg=total_mass_kg,
        landmark_sources=sources,
    )
