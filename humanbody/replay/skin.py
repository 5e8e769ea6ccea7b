"""A human look for the replay: example-robot-data's human meshes fitted to the model's links.

``build_scene(..., look="human")`` (and ``humanbody replay --look human``) draws the pieces
of [`human_skin`][humanbody.replay.skin.human_skin] instead of the equivalent ellipsoids.
The meshes are those of ``human_description`` in example-robot-data ("original work by
Gepetto Team members", BSD-2-Clause), read at run time from the installed package
([`human_description_dir`][humanbody.replay.skin.human_description_dir]); none is copied
into humanbody. Each mesh is only scaled per axis and shifted into its link frame (the
URDF's link frames have the axes of this package's), by maps baked into the vertices;
[`body_scale`][humanbody.replay.skin.body_scale] sizes the upper body to the stature.
docs/replay.md ("A human look") gives every map and constant.
"""

from __future__ import annotations

import functools
import importlib.metadata
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from .._validate import float_in_range
from ..exceptions import InputError, MissingDependencyError, ModelError
from ..model.load import BodyModel
from ..model.urdf import SIDES

__all__ = [
    "HUMAN_DESCRIPTION_LICENCE",
    "SkinPart",
    "body_scale",
    "human_description_dir",
    "human_skin",
]

#: Licence of the meshes drawn (example-robot-data's ``human_description/README.md``).
HUMAN_DESCRIPTION_LICENCE = "BSD-2-Clause (example-robot-data human_description, Gepetto team)"

# Where the cmeel wheel of example-robot-data installs its data, inside site-packages.
_CMEEL_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"
_HUMAN = "human_description"
_MESHES = (
    "upperleg",
    "lowerleg",
    "knee",
    "foot",
    "pelvis",
    "abdomen",
    "torso",
    "neck",
    "head",
    "shoulder",
    "upperarm",
    "elbow",
    "lowerarm",
    "hand",
)

# --- Facts of human.urdf (example-robot-data 6.0.0), checked against the installed file by
# tests/test_replay_skin.py. Lengths in metres; (scale, visual origin) per mesh.
_URDF_THIGH_M = 0.439  # left/right_knee_Z origin: hip → knee
_URDF_SHANK_M = 0.44  # left/right_ankle_Z origin: knee → ankle
_URDF_HIP_M = (0.023, -0.1, 0.082)  # right_hip_Z origin in middle_pelvis
_URDF_THORAX_M = (0.0, 0.223, 0.0)  # middle_thoracic_Z origin in middle_abdomen
_URDF_HEAD_M = (0.0, 0.25, 0.0)  # middle_cervical_Z origin in middle_thorax
_URDF_CLAVICLE_M = (0.0, 0.176, 0.0)  # right_clavicle_joint_X origin in middle_thorax
_URDF_SHOULDER_M = (0.008, -0.075, 0.21)  # right_shoulder_Z origin in right_clavicle
_URDF_ELBOW_M = (0.0, -0.276, 0.0)  # right_elbow_Z origin in right_upperarm
_URDF_WRIST_M = (0.0, -0.287, 0.0)  # right_wrist_Z origin in right_lowerarm
_URDF_VISUALS: Mapping[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "upperleg": ((0.0062, 0.0064, 0.0069), (0.0, -0.05, 0.0)),
    "lowerleg": ((0.0063, 0.0066, 0.007), (0.0, 0.0, 0.0)),
    "knee": ((0.0056, 0.0056, 0.0056), (0.0, 0.0, 0.0)),
    "foot": ((0.0067, 0.0067, 0.0067), (0.0, 0.0, 0.0)),
    "pelvis": ((0.00643, 0.005897, 0.005897), (0.0, -0.05, 0.0)),
    "abdomen": ((0.0074, 0.0074, 0.0074), (0.0, 0.0, 0.0)),
    "torso": ((0.005783, 0.009093, 0.005783), (0.0, -0.3596, 0.0)),
    "head": ((0.0056, 0.0056, 0.0056), (0.0, 0.0, 0.0)),
    "neck": ((0.005, 0.005, 0.005), (0.0, 0.0, 0.0)),
    "shoulder": ((0.0039, 0.0039, 0.0039), (0.0, 0.0, 0.0)),
    "upperarm": ((0.0063, 0.006, 0.0069), (0.0, 0.05, 0.0)),
    "elbow": ((0.0055, 0.0055, 0.0055), (0.0, 0.0, 0.0)),
    "lowerarm": ((0.0064, 0.0064, 0.0064), (0.0, 0.0, 0.0)),
    "hand": ((0.0061, 0.0061, 0.0061), (0.0, 0.0, 0.0)),
}
# Meshes that are UV spheres (every vertex at one distance from the box centre; the knee and
# elbow balls have a few inner vertices): drawn as meshcat spheres, a few bytes each.
_SPHERES = ("knee", "abdomen", "neck", "shoulder", "elbow")
_SPHERE_SEGMENTS = 24


# --------------------------------------------------------------------------- the meshes


def human_description_dir() -> Path:
    """The installed ``human_description`` folder of example-robot-data.

    Looked up in the files of the ``example-robot-data`` distribution (its cmeel wheel puts
    them under ``site-packages/cmeel.prefix/share/example-robot-data/robots``), then through
    the ``example_robot_data`` Python module of other installs (robotpkg, conda), if any.

    Raises:
        MissingDependencyError: Neither has the meshes.
    """
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pass
    else:
        candidates.append(Path(str(dist.locate_file(f"{_CMEEL_ROBOTS}/{_HUMAN}"))))
    try:
        from example_robot_data.robots_loader import (  # type: ignore[import-not-found]
            EXAMPLE_ROBOT_DATA_MODEL_DIR,
        )
    except ImportError:
        pass
    else:
        candidates.append(Path(EXAMPLE_ROBOT_DATA_MODEL_DIR) / _HUMAN)
    for folder in candidates:
        if all((folder / "meshes" / f"{name}_mesh.STL").is_file() for name in _MESHES):
            return folder
    raise MissingDependencyError(
        "the human look needs the meshes of example-robot-data's human_description"
        f" (looked in {', '.join(map(str, candidates)) or 'no install'}):"
        " pip install example-robot-data"
    )


@functools.cache
def _mesh(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, vertex normals, faces) of one STL, in its own units, read-only."""
    import trimesh  # installed with yourdfpy; imported only for this look

    path = human_description_dir() / "meshes" / f"{name}_mesh.STL"
    mesh = trimesh.load(path, force="mesh")  # merges the STL's repeated vertices
    arrays = (
        np.asarray(mesh.vertices, dtype=float),
        np.asarray(mesh.vertex_normals, dtype=float),
        np.asarray(mesh.faces, dtype=np.uint32),
    )
    for array in arrays:
        array.flags.writeable = False
    return arrays


def _bounds(name: str) -> np.ndarray:
    """(min, max) corners of a mesh's box, in metres of its URDF link frame."""
    vertices = _mesh(name)[0]
    scale, origin = (np.array(v) for v in _URDF_VISUALS[name])
    return np.array([vertices.min(axis=0), vertices.max(axis=0)]) * scale + origin


class _BakedMesh(mg.Geometry):
    """A triangle mesh with per-vertex normals, lowered as a three.js BufferGeometry
    (meshcat's ``TriangularMeshGeometry`` sends no normals, so Phong shading would be
    black). float32 positions and normals, uint32 indices: 24 bytes a vertex and 12 a
    face, half an STL's 50 bytes a face."""

    def __init__(self, vertices: np.ndarray, normals: np.ndarray, faces: np.ndarray) -> None:
        super().__init__()
        self.vertices = np.asarray(vertices, dtype=np.float32)
        self.normals = np.asarray(normals, dtype=np.float32)
        self.faces = np.asarray(faces, dtype=np.uint32)

    def lower(self, object_data):
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {
                "attributes": {
                    "position": mg.pack_numpy_array(self.vertices.T),
                    "normal": mg.pack_numpy_array(self.normals.T),
                },
                "index": mg.pack_numpy_array(self.faces.T),
            },
        }


class _Sphere(mg.Sphere):
    """meshcat's sphere with a few more facets (20 by default)."""

    def lower(self, object_data):
        lowered = super().lower(object_data)
        lowered.update(widthSegments=_SPHERE_SEGMENTS, heightSegments=_SPHERE_SEGMENTS)
        return lowered


@dataclass(frozen=True)
class SkinPart:
    """One piece of the human look, drawn fixed to a link.

    Attributes:
        name: Unique name of the piece (``right_thigh``, ``head``, ``right_hand``, ...).
        link: The link it is drawn on (its colour is the link's).
        mesh: The example-robot-data mesh it comes from (``upperleg``, ...).
        geometry: The meshcat geometry, vertices already in the link frame.
        transform: Its pose in the link frame (identity for a mesh, the centre of a
            sphere).
        affine: The map from the mesh's own coordinates to the link frame [m], 4x4.
    """

    name: str
    link: str
    mesh: str
    geometry: mg.Geometry
    transform: np.ndarray
    affine: np.ndarray


def _affine(linear_diagonal, translation) -> np.ndarray:
    matrix = np.diag([*np.asarray(linear_diagonal, dtype=float), 1.0])
    matrix[:3, 3] = translation
    return matrix


def _urdf_affine(name: str, joint_m=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Mesh coordinates → the URDF link frame (``origin + scale·p``), shifted by the link's
    offset ``joint_m`` from the frame it is drawn in."""
    scale, origin = (np.array(v) for v in _URDF_VISUALS[name])
    return _affine(scale, origin + np.asarray(joint_m, dtype=float))


def _part(name: str, link: str, mesh: str, affine: np.ndarray) -> SkinPart:
    if mesh in _SPHERES:
        # A UV sphere: its box centre and half its extent, mapped (the maps scale the
        # spheres' axes alike but for the legs', where the mean is drawn).
        lo, hi = _bounds(mesh)
        scale, origin = (np.array(v) for v in _URDF_VISUALS[mesh])
        centre_mesh = 0.5 * (lo + hi - 2.0 * origin) / scale
        centre = affine[:3, :3] @ centre_mesh + affine[:3, 3]
        radius = float(np.mean(np.diag(affine[:3, :3]) * 0.5 * (hi - lo) / scale))
        geometry = _Sphere(radius)
        transform = np.eye(4)
        transform[:3, 3] = centre
        return SkinPart(name, link, mesh, geometry, transform, affine)
    vertices, normals, faces = _mesh(mesh)
    linear = affine[:3, :3]
    baked_vertices = vertices @ linear.T + affine[:3, 3]
    # Normals map by the inverse transpose of the linear part (diagonal here).
    baked_normals = normals @ np.linalg.inv(linear)
    baked_normals /= np.linalg.norm(baked_normals, axis=1, keepdims=True)
    if np.linalg.det(linear) < 0.0:  # a mirror would turn the faces inside out
        faces = faces[:, ::-1]
    geometry = _BakedMesh(baked_vertices, baked_normals, faces)
    return SkinPart(name, link, mesh, geometry, np.eye(4), affine)


# --------------------------------------------------------------------------- fitting


def _human_heights_m() -> tuple[float, float]:
    """(soles below the lumbar joint, head top above it) of human.urdf's neutral posture."""
    sole = -_URDF_HIP_M[1] + _URDF_THIGH_M + _URDF_SHANK_M - _bounds("foot")[0, 1]
    head = _URDF_THORAX_M[1] + _URDF_HEAD_M[1] + _bounds("head")[1, 1]
    return float(sole), float(head)


def _child_offset(body_model: BodyModel, link: str, joint: str) -> np.ndarray:
    """Position of a joint's centre in a link's frame (the link's parent joint carries it)."""
    model = body_model.model
    frame = model.frames[body_model.frame_id(link)]
    joint_id = body_model.joint_id(joint)
    if model.parents[joint_id] != frame.parentJoint:
        raise ModelError(f"joint {joint!r} does not hang from link {link!r}")
    return np.asarray(frame.placement.actInv(model.jointPlacements[joint_id].translation))


def _lumbar_height_m(body_model: BodyModel) -> float:
    """Height of the pelvis frame origin (the lumbar joint) above the lowest sole point, in
    the neutral posture [m]."""
    model = body_model.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, body_model.neutral())
    pelvis = data.oMf[body_model.frame_id("pelvis")]
    soles = [
        pelvis.actInv(data.oMf[f].translation)[1]
        for side in SIDES
        for f in body_model.contact_frame_ids[side]
    ]
    return float(-min(soles))


def body_scale(body_model: BodyModel, stature_m: float | None = None) -> float:
    """The scale ``g`` of the upper body and of the limbs' girth.

    With a stature, ``g = (stature − h) / 0.7315``, ``h`` the lumbar joint's height above
    the soles in the model's neutral posture and 0.7315 m the URDF's head top above its
    lumbar joint, so that the top of the head is at the stature; without, ``g = h / 1.0555``
    (the URDF's soles below its lumbar joint), the ratio of the legs.

    Args:
        body_model: The model.
        stature_m: The subject's height [m]; default: estimated from the model's legs.

    Raises:
        InputError: ``stature_m`` is out of 0.5–2.5 m or leaves no room for the trunk
            above the model's lumbar joint.

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> round(body_scale(body, stature_m=1.56), 2), round(body_scale(body), 2)
        (0.9, 0.85)
    """
    lumbar_m = _lumbar_height_m(body_model)
    human_sole_m, human_head_m = _human_heights_m()
    if stature_m is None:
        return lumbar_m / human_sole_m
    stature_m = float_in_range("stature_m", stature_m, 0.5, 2.5, "m")
    scale = (stature_m - lumbar_m) / human_head_m
    if scale < 0.3:
        raise InputError(
            f"stature_m = {stature_m:g} m leaves {stature_m - lumbar_m:.3f} m above the"
            f" model's lumbar joint ({lumbar_m:.3f} m above its soles): too little for a trunk"
            " and head; give the subject's height"
        )
    return float(scale)


def _align_minus_y(direction: np.ndarray) -> np.ndarray:
    """The smallest rotation taking −Y onto ``direction`` (identity when they agree)."""
    a = np.array([0.0, -1.0, 0.0])
    b = direction / np.linalg.norm(direction)
    axis = np.cross(a, b)
    sin, cos = float(np.linalg.norm(axis)), float(a @ b)
    if sin < 1e-12:
        if cos > 0.0:
            return np.eye(3)
        raise ModelError("a distal joint lies above its proximal one; cannot fit the mesh")
    return pin.exp3(axis / sin * np.arctan2(sin, cos))


def _leg_affine(
    body_model: BodyModel, link: str, joint: str, human_length_m: float, girth: float, mesh: str
) -> np.ndarray:
    offset = _child_offset(body_model, link, joint)
    length = float(np.linalg.norm(offset))
    if length < 1e-3:
        raise ModelError(f"link {link!r} has no length (joint {joint!r} at its origin)")
    fit = _affine((girth, length / human_length_m, girth), (0.0, 0.0, 0.0))
    fit[:3, :3] = _align_minus_y(offset) @ fit[:3, :3]
    return fit @ _urdf_affine(mesh)


def _foot_affine(body_model: BodyModel, side: str, girth: float) -> np.ndarray:
    model = body_model.model
    foot = model.frames[body_model.frame_id(f"{side}_foot")]
    points = []
    for fid in body_model.contact_frame_ids[side]:
        contact = model.frames[fid]
        if contact.parentJoint != foot.parentJoint:
            raise ModelError(f"contact frame {contact.name!r} is not fixed to the foot")
        points.append((foot.placement.inverse() * contact.placement).translation)
    points = np.array(points)
    heel, toe = float(points[:, 0].min()), float(points[:, 0].max())
    sole = float(points[:, 1].mean())
    lo, hi = _bounds("foot")  # URDF foot frame [m]: heel lo.x, toe hi.x, sole lo.y
    if not (toe - heel > 1e-3 and sole < -1e-3):
        raise ModelError(f"the {side} sole points give no foot to fit (heel {heel}, toe {toe})")
    sx, sy = (toe - heel) / (hi[0] - lo[0]), sole / lo[1]
    fit = _affine((sx, sy, girth), (heel - sx * lo[0], 0.0, float(points[:, 2].mean())))
    return fit @ _urdf_affine("foot")


def human_skin(body_model: BodyModel, stature_m: float | None = None) -> tuple[SkinPart, ...]:
    """The pieces of the human look of a body, each in its link's frame.

    Args:
        body_model: The model (its links ``pelvis``, ``*_thigh``, ``*_shank``, ``*_foot``,
            joints ``*_knee``, ``*_ankle`` and sole points size the meshes).
        stature_m: The subject's height [m], which sizes the upper body; default: scaled
            like the legs (`body_scale`).

    Returns:
        Pelvis first (pelvis, abdomen, torso, neck, head, then each arm), then per side
        thigh, shank, knee, foot.

    Raises:
        MissingDependencyError: example-robot-data's meshes are not installed.
        InputError: A bad ``stature_m``.
        ModelError: The model lacks a link or joint, or a segment has no length.

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> parts = human_skin(load_model(winter_subject()), stature_m=1.56)
        >>> len(parts), [(p.name, p.link) for p in parts[-2:]]
        (23, [('left_knee', 'left_shank'), ('left_foot', 'left_foot')])
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(
            f"body_model must be a humanbody.model.load.BodyModel, got {type(body_model).__name__}"
        )
    g = body_scale(body_model, stature_m)
    upper = _affine((g, g, g), (0.0, 0.0, 0.0))
    thorax = np.array(_URDF_THORAX_M)
    head = thorax + _URDF_HEAD_M
    parts = [
        _part("pelvis", "pelvis", "pelvis", upper @ _urdf_affine("pelvis")),
        _part("abdomen", "pelvis", "abdomen", upper @ _urdf_affine("abdomen")),
        _part("torso", "pelvis", "torso", upper @ _urdf_affine("torso", thorax)),
        _part("neck", "pelvis", "neck", upper @ _urdf_affine("neck", head)),
        _part("head", "pelvis", "head", upper @ _urdf_affine("head", head)),
    ]
    for side in SIDES:
        mirror = np.array([1.0, 1.0, 1.0 if side == "right" else -1.0])
        shoulder = thorax + _URDF_CLAVICLE_M + mirror * _URDF_SHOULDER_M
        elbow = shoulder + _URDF_ELBOW_M
        wrist = elbow + _URDF_WRIST_M
        for mesh, joint in (
            ("shoulder", shoulder),
            ("upperarm", shoulder),
            ("elbow", elbow),
            ("lowerarm", elbow),
            ("hand", wrist),
        ):
            parts.append(
                _part(f"{side}_{mesh}", "pelvis", mesh, upper @ _urdf_affine(mesh, joint))
            )
    for side in SIDES:
        thigh = _leg_affine(
            body_model, f"{side}_thigh", f"{side}_knee", _URDF_THIGH_M, g, "upperleg"
        )
        shank = _leg_affine(
            body_model, f"{side}_shank", f"{side}_ankle", _URDF_SHANK_M, g, "lowerleg"
        )
        parts += [
            _part(f"{side}_thigh", f"{side}_thigh", "upperleg", thigh),
            _part(f"{side}_shank", f"{side}_shank", "lowerleg", shank),
            _part(f"{side}_knee", f"{side}_shank", "knee", _knee(g)),
            _part(f"{side}_foot", f"{side}_foot", "foot", _foot_affine(body_model, side, g)),
        ]
    return tuple(parts)


def _knee(girth: float) -> np.ndarray:
    """The knee ball at the shank's origin (the knee), its radius scaled by the girth."""
    return _affine((girth, girth, girth), (0.0, 0.0, 0.0)) @ _urdf_affine("knee")
