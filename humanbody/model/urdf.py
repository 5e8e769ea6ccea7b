"""The body model as a URDF: build it as text, write it to disk.

Every link frame is its segment's Dumas SCS (X anterior, Y superior, Z right, origin at the
proximal joint centre), so every joint sits at a frame origin and no extra transformation is
needed between a joint and the segment it moves, which is the point of the paper's design.
The relative orientation of consecutive SCS in the neutral posture is the identity (all
segments parallel, standing upright with the foot flat), see
[`humanbody.model.frames`][humanbody.model.frames];
``joint_rotations`` lets a caller put other neutral orientations, for example ones solved
from landmarks with Wahba's problem.

Tree (the ``left_`` side mirrors the ``right_`` one)::

    pelvis ─ right_hip (Z) ─ right_hip_adduction (X) ─ right_hip_rotation (Y) ─ right_thigh
           ─ right_knee (Z) ─ right_shank ─ right_ankle (Z) ─ right_ankle_inversion (X)
           ─ right_foot ─ fixed ─ right_sole_0_heel, right_sole_1, right_sole_2, right_sole_3_toe

The sagittal joints (``*_hip``, ``*_knee``, ``*_ankle``) turn about +Z of the parent SCS:
the angle is the child's counter-clockwise rotation seen from the right. So hip flexion is
+q, knee flexion is −q and ankle dorsiflexion is +q. The out-of-plane axes are chosen so
that a positive angle means the same anatomical motion on both sides: adduction, internal
rotation and inversion.

The URDF is built with yourdfpy's classes and writer (no hand-written XML); visual geometry
is each segment's equivalent ellipsoid, a unit-sphere mesh scaled per axis.

Joint limits are the normal ranges of motion of the American Academy of Orthopaedic
Surgeons (AAOS 1965, "Joint Motion: Method of Measuring and Recording"): hip flexion 120°,
extension 30°, abduction 45°, adduction 30°, internal and external rotation 45°; knee
flexion 135° (10° of hyperextension allowed, for marker noise); ankle dorsiflexion 20°,
plantarflexion 50°; inversion 35°, eversion 15°. Effort and velocity limits are only there
because URDF needs them (500 N·m and 30 rad/s, no physiological claim).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree
from yourdfpy import urdf as yu

from ..exceptions import InputError
from .anthropometry import (
    BodySegments,
    SegmentInertia,
    Subject,
    compute_body_segments,
    equivalent_ellipsoid,
)

__all__ = [
    "CONTACT_POINT_NAMES",
    "SAGITTAL_JOINTS",
    "SEGMENT_COLOURS",
    "SIDES",
    "JointSpec",
    "build_urdf",
    "contact_frame_names",
    "joint_specs",
    "unit_sphere_obj",
    "write_urdf",
]

SIDES = ("right", "left")
SAGITTAL_JOINTS = ("hip", "knee", "ankle")
"""The joints of the sagittal model, per side."""
CONTACT_POINT_NAMES = ("sole_0_heel", "sole_1", "sole_2", "sole_3_toe")
"""Suffixes of the 4 contact frames of a foot, heel to toe."""
MESH_FILENAME = "meshes/unit_sphere.obj"

SEGMENT_COLOURS: Mapping[str, tuple[float, float, float, float]] = {
    "pelvis": (0.55, 0.55, 0.60, 1.0),
    "right_thigh": (0.85, 0.20, 0.20, 1.0),
    "right_shank": (0.20, 0.70, 0.25, 1.0),
    "right_foot": (0.20, 0.35, 0.90, 1.0),
    "left_thigh": (0.55, 0.10, 0.10, 1.0),
    "left_shank": (0.10, 0.40, 0.15, 1.0),
    "left_foot": (0.10, 0.18, 0.50, 1.0),
}
"""RGBA colour of each segment's ellipsoid (the left side a darker shade)."""

_EFFORT_NM = 500.0
_VELOCITY_RAD_S = 30.0


@dataclass(frozen=True)
class JointSpec:
    """One joint of the body: its name, parent and child links and limits in degrees."""

    name: str
    parent: str
    child: str
    axis: tuple[float, float, float]
    lower_deg: float
    upper_deg: float


def joint_specs(side: str) -> list[JointSpec]:
    """The revolute joints of one leg, proximal to distal (see the module docstring)."""
    if side not in SIDES:
        raise InputError(f"side must be 'right' or 'left', got {side!r}")
    m = 1.0 if side == "right" else -1.0  # out-of-plane axes mirror
    s = side
    return [
        JointSpec(f"{s}_hip", "pelvis", f"{s}_hip_link1", (0, 0, 1), -30.0, 120.0),
        JointSpec(
            f"{s}_hip_adduction", f"{s}_hip_link1", f"{s}_hip_link2", (m, 0, 0), -45.0, 30.0
        ),
        JointSpec(f"{s}_hip_rotation", f"{s}_hip_link2", f"{s}_thigh", (0, m, 0), -45.0, 45.0),
        JointSpec(f"{s}_knee", f"{s}_thigh", f"{s}_shank", (0, 0, 1), -135.0, 10.0),
        JointSpec(f"{s}_ankle", f"{s}_shank", f"{s}_ankle_link", (0, 0, 1), -50.0, 20.0),
        JointSpec(f"{s}_ankle_inversion", f"{s}_ankle_link", f"{s}_foot", (m, 0, 0), -15.0, 35.0),
    ]


def contact_frame_names(side: str) -> tuple[str, ...]:
    """The 4 contact-frame names of one foot, heel to toe."""
    return tuple(f"{side}_{name}" for name in CONTACT_POINT_NAMES)


def _origin(xyz: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    transform = np.eye(4)
    if rotation is not None:
        transform[:3, :3] = rotation
    transform[:3, 3] = xyz
    return transform


def _inertial(segment: SegmentInertia) -> yu.Inertial:
    return yu.Inertial(
        origin=_origin(segment.com_m), mass=segment.mass_kg, inertia=segment.inertia_kg_m2.copy()
    )


def _visual(segment: SegmentInertia, mesh_filename: str) -> yu.Visual:
    ellipsoid = equivalent_ellipsoid(segment)
    # A vanishing axis would make a degenerate mesh: keep 2 mm at least, for drawing only.
    scale = np.maximum(ellipsoid.semi_axes_m, 2e-3)
    name = segment.name
    return yu.Visual(
        name=f"{name}_ellipsoid",
        origin=_origin(ellipsoid.centre_m, ellipsoid.rotation_axes_to_scs),
        geometry=yu.Geometry(mesh=yu.Mesh(filename=mesh_filename, scale=scale)),
        material=yu.Material(name=f"{name}_colour"),
    )


def _rounded(array: np.ndarray) -> np.ndarray:
    # 12 digits for the inertials the ellipsoids are computed from; the text gets 10.
    return np.array([float(f"{x:.12g}") for x in np.ravel(array)]).reshape(np.shape(array))


def _rounded_segment(segment: SegmentInertia) -> SegmentInertia:
    return SegmentInertia(
        segment.name,
        float(f"{segment.mass_kg:.12g}"),
        _rounded(segment.com_m),
        _rounded(segment.inertia_kg_m2),
        segment.length_m,
    )


def build_urdf(
    subject: Subject,
    upper_body: bool = True,
    joint_rotations: Mapping[str, np.ndarray] | None = None,
    mesh_filename: str = MESH_FILENAME,
) -> str:
    """The URDF text of a subject's body.

    Args:
        subject: The person (sex, mass, height, optional measured lengths and foot).
        upper_body: Lump the upper body onto the pelvis (default) or leave it out, as the
            paper's seven-link model does.
        joint_rotations: Optional neutral orientation of a child SCS in its parent SCS, by
            sagittal joint name (``right_hip``, ``right_knee``, ...): the 3x3
            ``rotation_child_to_parent``; default identity for every joint.
        mesh_filename: Path of the unit-sphere mesh as written into the URDF, relative to
            the URDF file (``write_urdf`` writes the mesh there).

    Returns:
        The URDF XML; the same inputs give the same bytes.

    Examples:
        The text names the subject's links; Pinocchio and yourdfpy read it:

        >>> from humanbody.model.subjects import winter_subject
        >>> text = build_urdf(winter_subject())
        >>> text.startswith("<?xml"), "right_thigh" in text
        (True, True)
    """
    if not isinstance(subject, Subject):
        raise InputError(f"subject must be a humanbody.Subject, got {type(subject).__name__}")
    body = compute_body_segments(subject, upper_body=upper_body)
    rotations = dict(joint_rotations or {})
    valid = [f"{s}_{j}" for s in SIDES for j in SAGITTAL_JOINTS]
    for key, value in rotations.items():
        if key not in valid:
            raise InputError(f"joint_rotations has an unknown joint {key!r}; valid: {valid}")
        r = np.asarray(value, dtype=float)
        if (
            r.shape != (3, 3)
            or not np.allclose(r @ r.T, np.eye(3), atol=1e-9)
            or np.linalg.det(r) < 0
        ):
            raise InputError(f"joint_rotations[{key!r}] must be a proper 3x3 rotation matrix")
    robot = _build_robot(body, rotations, mesh_filename)
    urdf = yourdfpy.URDF(
        robot=robot,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yu.filename_handler_null,
    )
    # yourdfpy's write_xml_string drops its keyword arguments: serialise its tree here.
    tree = urdf.write_xml()
    _round_numeric_attributes(tree)
    text = etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8")
    return text.decode("utf-8")


URDF_SIGNIFICANT_DIGITS = 10
"""Significant digits of every number written into a URDF. Ten digits are 0.1 nm on a metre and
1e-10 of a mass: far below any physical meaning, yet coarse enough that the last-bit differences
between builds of numpy/scipy (eigen-decompositions, rpy angles) do not change the text."""
_NUMERIC_ATTRIBUTES = frozenset(
    {"xyz", "rpy", "scale", "value", "rgba", "effort", "velocity", "lower", "upper"}
    | {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}
)


def _format_number(token: str) -> str:
    value = float(f"{float(token):.{URDF_SIGNIFICANT_DIGITS}g}")
    return repr(value + 0.0)  # + 0.0 turns -0.0 into 0.0


def _round_numeric_attributes(tree) -> None:
    for element in tree.iter():
        for name, text in element.attrib.items():
            if name in _NUMERIC_ATTRIBUTES:
                element.set(name, " ".join(_format_number(t) for t in text.split()))


def _build_robot(body: BodySegments, rotations: dict, mesh_filename: str) -> yu.Robot:
    subject = body.subject
    pelvis = _rounded_segment(body.pelvis)
    links = [
        yu.Link(
            name="pelvis", inertial=_inertial(pelvis), visuals=[_visual(pelvis, mesh_filename)]
        )
    ]
    joints: list[yu.Joint] = []
    materials = [
        yu.Material(name=f"{name}_colour", color=yu.Color(rgba=np.array(rgba)))
        for name, rgba in SEGMENT_COLOURS.items()
    ]
    sole = subject.foot.sole_points_m()  # type: ignore[union-attr]
    for side in SIDES:
        mirror = np.array([1.0, 1.0, 1.0 if side == "right" else -1.0])
        offsets = {
            f"{side}_hip": body.hip_centre_in_pelvis_m * mirror,
            f"{side}_knee": np.array([0.0, -subject.segment_length_m("thigh"), 0.0]),
            f"{side}_ankle": np.array([0.0, -subject.segment_length_m("shank"), 0.0]),
        }
        for spec in joint_specs(side):
            origin = _origin(
                _rounded(offsets.get(spec.name, np.zeros(3))), rotations.get(spec.name)
            )
            joints.append(
                yu.Joint(
                    name=spec.name,
                    type="revolute",
                    parent=spec.parent,
                    child=spec.child,
                    origin=origin,
                    axis=np.array(spec.axis, dtype=float),
                    limit=yu.Limit(
                        effort=_EFFORT_NM,
                        velocity=_VELOCITY_RAD_S,
                        lower=round(math.radians(spec.lower_deg), 12),
                        upper=round(math.radians(spec.upper_deg), 12),
                    ),
                )
            )
            segment = body.segments.get(spec.child)
            if segment is None:  # massless link between the axes of a multi-axis joint
                links.append(yu.Link(name=spec.child))
                continue
            rounded = _rounded_segment(segment)
            links.append(
                yu.Link(
                    name=spec.child,
                    inertial=_inertial(rounded),
                    visuals=[_visual(rounded, mesh_filename)],
                )
            )
        for name, point in zip(contact_frame_names(side), sole, strict=True):
            links.append(yu.Link(name=name))
            joints.append(
                yu.Joint(
                    name=f"{name}_joint",
                    type="fixed",
                    parent=f"{side}_foot",
                    child=name,
                    origin=_origin(_rounded(point * mirror)),
                )
            )
    return yu.Robot(
        name=f"humanbody_{subject.name}", links=links, joints=joints, materials=materials
    )


def _midpoint(vertices: list, cache: dict, a: int, b: int) -> int:
    key = (min(a, b), max(a, b))
    if key not in cache:
        m = vertices[a] + vertices[b]
        vertices.append(m / np.linalg.norm(m))
        cache[key] = len(vertices) - 1
    return cache[key]


def unit_sphere_obj(subdivisions: int = 2) -> str:
    """A unit sphere as Wavefront OBJ text (an icosahedron subdivided ``subdivisions``
    times, vertices pushed onto the sphere), deterministic."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [
        (-1, t, 0),
        (1, t, 0),
        (-1, -t, 0),
        (1, -t, 0),
        (0, -1, t),
        (0, 1, t),
        (0, -1, -t),
        (0, 1, -t),
        (t, 0, -1),
        (t, 0, 1),
        (-t, 0, -1),
        (-t, 0, 1),
    ]
    vertices = [np.array(v, dtype=float) / np.linalg.norm(v) for v in verts]
    faces = [
        (0, 11, 5),
        (0, 5, 1),
        (0, 1, 7),
        (0, 7, 10),
        (0, 10, 11),
        (1, 5, 9),
        (5, 11, 4),
        (11, 10, 2),
        (10, 7, 6),
        (7, 1, 8),
        (3, 9, 4),
        (3, 4, 2),
        (3, 2, 6),
        (3, 6, 8),
        (3, 8, 9),
        (4, 9, 5),
        (2, 4, 11),
        (6, 2, 10),
        (8, 6, 7),
        (9, 8, 1),
    ]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}
        new_faces = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(vertices, cache, i, j) for i, j in ((a, b), (b, c), (c, a)))
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    lines = ["# unit sphere, generated by humanbody.model.urdf.unit_sphere_obj"]
    lines += [f"v {v[0]:.9f} {v[1]:.9f} {v[2]:.9f}" for v in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def write_urdf(
    path: str | Path,
    subject: Subject,
    upper_body: bool = True,
    overwrite: bool = True,
    **kwargs: object,
) -> Path:
    """Build a subject's URDF and write it, with its unit-sphere mesh beside it.

    Both files are written under temporary names and renamed into place only when both
    are complete, so a failure (a full disk, Ctrl-C) leaves both or neither: never the URDF
    without its mesh, nor a half-written file.

    Args:
        path: Where to write the ``.urdf`` file.
        subject: The person.
        upper_body: As for [`build_urdf`][humanbody.model.urdf.build_urdf].
        overwrite: Replace an existing file (default) or refuse.
        **kwargs: Passed on to [`build_urdf`][humanbody.model.urdf.build_urdf].

    Returns:
        The path written.

    Raises:
        InputError: The path is a folder, exists (without ``overwrite``), its folder does
            not exist, the mesh's folder is a file, or a write fails (one line naming the
            path and the system's reason).
    """
    path = Path(path)
    if path.exists() and path.is_dir():
        raise InputError(
            f"out path {str(path)!r} is a directory; give a file name ending in .urdf"
        )
    if path.exists() and not overwrite:
        raise InputError(f"out path {str(path)!r} exists; pass overwrite=True to replace it")
    if not path.parent.is_dir():
        raise InputError(f"out path {str(path)!r}: folder {str(path.parent)!r} does not exist")
    mesh = path.parent / kwargs.get("mesh_filename", MESH_FILENAME)
    for folder in reversed(mesh.parents):
        if folder.exists() and not folder.is_dir():
            raise InputError(
                f"{str(folder)!r} is a file: the URDF's mesh ({str(mesh)!r}) goes in a folder"
                " of that name; move the file or write the URDF elsewhere"
            )
    if mesh.is_dir():
        raise InputError(f"the URDF's mesh {str(mesh)!r} is a folder; move it away")
    text = build_urdf(subject, upper_body=upper_body, **kwargs)
    _write_both(path, text, mesh)
    return path


def _write_both(path: Path, text: str, mesh: Path) -> None:
    """The URDF and (if it is missing or differs) its mesh: both or neither.

    Each is written under a temporary name; the mesh is renamed into place just before
    the URDF, and a failure after that removes the new mesh (and any folder made for it).
    """
    from ..staging import staged_file

    mesh_text = unit_sphere_obj()
    mesh_existed = mesh.is_file()
    try:
        write_mesh = not (mesh_existed and mesh.read_text(encoding="utf-8") == mesh_text)
    except (OSError, UnicodeDecodeError):
        write_mesh = True
    made = [folder for folder in reversed(mesh.parents) if not folder.exists()]
    try:
        for folder in made:
            folder.mkdir()
        with staged_file(path) as urdf_temporary:
            _write_text(urdf_temporary, text)
            if write_mesh:
                with staged_file(mesh) as mesh_temporary:
                    _write_text(mesh_temporary, mesh_text)
    except BaseException as error:
        if write_mesh and not mesh_existed:
            mesh.unlink(missing_ok=True)
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()
        if isinstance(error, OSError):
            where = Path(error.filename or path)
            of = "" if where == path else f" (for {str(path)!r})"
            raise InputError(f"cannot write {str(where)!r}{of}: {error.strerror}") from None
        raise


def _write_text(path: Path, text: str) -> None:
    from ..staging import write_new

    write_new(path, text.encode("utf-8"))
