"""Load the body into Pinocchio.

World frame (the same as Winter's lab frame): X forward, Y up, Z to the subject's right,
gravity (0, −9.81, 0) m/s². Pinocchio's default gravity is along −Z;
[`load_model`][humanbody.model.load.load_model]
sets it along −Y.

Bases:

* ``"planar"`` (default): a Pinocchio planar joint (translation along X and Y, rotation about
  Z) under the pelvis, the sagittal plane of the world; the out-of-plane joints (hip
  adduction and rotation, ankle inversion) are locked at 0 with ``buildReducedModel``.
  ``q = [x, y, cos θ, sin θ, right_hip, right_knee, right_ankle, left_hip, …]`` and
  ``v = [vx, vy, ω, …]`` with (vx, vy) the pelvis velocity expressed in the *pelvis* frame
  (Pinocchio's local convention for the planar joint).
* ``"free-flyer"``: a 6-DoF base, every joint free (a 3-D body).
* ``"fixed"``: the pelvis fixed to the world, every joint free (for tests and hanging legs).

``sagittal=True`` also locks the out-of-plane joints of a free-flyer or fixed base.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import InputError, ModelError
from .anthropometry import Subject
from .urdf import SAGITTAL_JOINTS, SIDES, build_urdf, contact_frame_names

__all__ = [
    "BASES",
    "GRAVITY_M_S2",
    "OUT_OF_PLANE_JOINTS",
    "BodyModel",
    "PlanarChain",
    "load_model",
]

BASES = ("planar", "free-flyer", "fixed")
GRAVITY_M_S2 = 9.81
"""Standard gravity [m/s²], along −Y of the world."""
OUT_OF_PLANE_JOINTS = tuple(
    f"{side}_{name}"
    for side in SIDES
    for name in ("hip_adduction", "hip_rotation", "ankle_inversion")
)
_REQUIRED_LINKS = ("pelvis", *(f"{s}_{seg}" for s in SIDES for seg in ("thigh", "shank", "foot")))
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
INERTIA_RTOL = 1e-7
"""Relative tolerance of the inertia checks, on the largest principal moment. The URDF stores 10
significant digits ([`urdf`][humanbody.model.urdf]): rounding moves a principal moment by ~1e-10
of the largest, so 1e-7 passes any rounded file yet refuses a tensor whose moments violate the
triangle inequality by more than a rounding (a flat plate is the limit, A + B = C exactly; no
body segment comes near it)."""


@dataclass(frozen=True, eq=False)
class PlanarChain:
    """The structure of a sagittal model as arrays, read from Pinocchio once.

    What batched planar kinematics over a trajectory needs (``humanbody.dynamics.inverse``): asking
    ``pin.Model`` for a joint's placement, index or parent costs ≈ 1 µs a time from Python,
    more than the kinematics of a whole stride's worth of samples of that joint. The chain
    is a planar root (joint 1) followed by revolute joints about Z whose placements rotate
    about Z only, parents before children (Pinocchio's order).

    Attributes:
        parents: (njoints,) ``model.parents``.
        idx_q: (njoints,) each joint's first index in q (0 for the universe).
        idx_v: (njoints,) each joint's first index in v (0 for the universe).
        offset_m: (njoints, 2) each joint placement's translation (x, y) in its parent's
            frame [m].
        turn: (njoints, 2) each joint placement's rotation about Z as (cos, sin).
        joint_ids: Joint name → id.
        contact_joint_ids: ``"right"``/``"left"`` → the joint carrying each contact frame.
        contact_points_m: ``"right"``/``"left"`` → (x, y) of each contact frame (heel →
            toe) in its joint's frame [m], (4, 2).
    """

    parents: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    offset_m: np.ndarray
    turn: np.ndarray
    joint_ids: dict
    contact_joint_ids: dict
    contact_points_m: dict

    @classmethod
    def of(cls, model: pin.Model, contact_frame_ids: dict) -> PlanarChain:
        """Read the chain of ``model``.

        Raises:
            ModelError: The model is not a planar root with revolute-Z joints.
        """
        kinds = [model.joints[j].shortname() for j in range(1, model.njoints)]
        if not kinds or kinds[0] != "JointModelPlanar" or set(kinds[1:]) - {"JointModelRZ"}:
            raise ModelError(
                f"a planar chain needs a planar root then revolute-Z joints, got {kinds}"
            )
        for j in range(1, model.njoints):
            rotation = model.jointPlacements[j].rotation
            if rotation[2, 2] != 1.0 or rotation[:2, 2].any() or rotation[2, :2].any():
                raise ModelError(
                    f"joint {model.names[j]!r} has a placement that does not rotate about Z only"
                )
        joints = range(model.njoints)
        frames = {side: [model.frames[f] for f in ids] for side, ids in contact_frame_ids.items()}
        return cls(
            parents=np.array(model.parents, dtype=np.int64),
            idx_q=np.array([model.joints[j].idx_q if j else 0 for j in joints], dtype=np.int64),
            idx_v=np.array([model.joints[j].idx_v if j else 0 for j in joints], dtype=np.int64),
            offset_m=np.array([model.jointPlacements[j].translation[:2] for j in joints]),
            turn=np.array([model.jointPlacements[j].rotation[:2, 0] for j in joints]),
            joint_ids={model.names[j]: j for j in joints},
            contact_joint_ids={
                s: tuple(int(f.parentJoint) for f in fs) for s, fs in frames.items()
            },
            contact_points_m={
                s: np.array([f.placement.translation[:2] for f in fs]) for s, fs in frames.items()
            },
        )


@dataclass(frozen=True)
class BodyModel:
    """A Pinocchio model of the body with the names a user needs.

    The model is read-only by convention; make scratch memory with ``model.createData()``
    (or `create_data`).

    Attributes:
        model: The ``pinocchio.Model``.
        base: ``"planar"``, ``"free-flyer"`` or ``"fixed"``.
        urdf_text: The URDF the model was built from.
        contact_frame_ids: Read-only mapping ``"right"``/``"left"`` → the 4 contact frame
            ids, heel to toe.
        body_mass_kg: Total mass of the model [kg].
    """

    model: pin.Model
    base: str
    urdf_text: str
    contact_frame_ids: dict
    body_mass_kg: float

    def create_data(self) -> pin.Data:
        """Fresh Pinocchio scratch memory for this model."""
        return self.model.createData()

    def joint_id(self, name: str) -> int:
        """The Pinocchio joint id of a named joint (``right_knee``, ...)."""
        if not self.model.existJointName(name):
            names = [n for n in self.model.names][1:]
            raise ModelError(f"joint {name!r} is not in the model; joints: {names}")
        return int(self.model.getJointId(name))

    def q_index(self, name: str) -> int:
        """Index in ``q`` of a one-DoF joint."""
        return int(self.model.joints[self.joint_id(name)].idx_q)

    def v_index(self, name: str) -> int:
        """Index in ``v`` (and ``tau``) of a one-DoF joint."""
        return int(self.model.joints[self.joint_id(name)].idx_v)

    def frame_id(self, name: str) -> int:
        """The id of a named frame (links and contact points)."""
        if not self.model.existFrame(name):
            raise ModelError(f"frame {name!r} is not in the model")
        return int(self.model.getFrameId(name))

    @property
    def sagittal_joint_names(self) -> tuple[str, ...]:
        """``right_hip``, ``right_knee``, ``right_ankle``, ``left_hip``, ... (those present)."""
        return tuple(
            f"{s}_{j}"
            for s in SIDES
            for j in SAGITTAL_JOINTS
            if self.model.existJointName(f"{s}_{j}")
        )

    def neutral(self) -> np.ndarray:
        """The neutral configuration: pelvis at the origin, upright, all joints 0."""
        return pin.neutral(self.model)

    @functools.cached_property
    def planar_chain(self) -> PlanarChain:
        """The model's structure as arrays ([`PlanarChain`][humanbody.model.load.PlanarChain]),
        read on first use.

        Raises:
            ModelError: The model is not a planar chain (a free-flyer or fixed base).
        """
        return PlanarChain.of(self.model, self.contact_frame_ids)


def _read_urdf(path_or_subject: str | Path | Subject, upper_body: bool) -> str:
    if isinstance(path_or_subject, Subject):
        return build_urdf(path_or_subject, upper_body=upper_body)
    if not isinstance(path_or_subject, str | Path):
        raise InputError(
            "path_or_subject must be a URDF path or a humanbody.Subject,"
            f" got {type(path_or_subject).__name__}"
        )
    path = Path(path_or_subject)
    if not path.is_file():
        raise ModelError(f"URDF file {str(path)!r} does not exist")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ModelError(f"URDF file {str(path)!r} cannot be read: {error}") from error


def _number(link: str, element: ElementTree.Element, key: str) -> float:
    """The attribute ``key`` of a link's ``<mass>`` or ``<inertia>`` as a finite float."""
    text = element.get(key)
    where = f"link {link!r}: <{element.tag} {key}>"
    if text is None:
        raise ModelError(f"{where} is missing; a link's inertial needs it")
    try:
        value = float(text)
    except ValueError:
        raise ModelError(f"{where} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ModelError(f"{where} = {text!r} must be finite")
    return value


def check_urdf_inertials(text: str) -> None:
    """Refuse a URDF whose link inertials are not a physical rigid body.

    Every ``<inertial>`` must have a finite mass > 0 (read from the XML attribute itself:
    URDF parsers turn a non-numeric mass such as ``"abc"`` into 0 without a word) and a
    finite, symmetric inertia tensor that is positive definite and whose principal moments
    satisfy the triangle inequality A + B >= C (a mass distribution's moments do: C = ∫
    (x² + y²) dm <= A + B = ∫ (x² + y² + 2z²) dm), both within
    [`INERTIA_RTOL`][humanbody.model.load.INERTIA_RTOL] of the
    largest moment. Links without an inertial (frames) are massless and fine.

    Raises:
        ModelError: Naming the link, the value and what is valid.
    """
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise ModelError(f"malformed URDF: {error}") from error
    for link in root.iter("link"):
        name = link.get("name", "?")
        for inertial in link.findall("inertial"):
            mass_element, inertia_element = inertial.find("mass"), inertial.find("inertia")
            if mass_element is None or inertia_element is None:
                raise ModelError(f"link {name!r}: <inertial> needs both <mass> and <inertia>")
            mass = _number(name, mass_element, "value")
            if mass <= 0.0:
                raise ModelError(f"link {name!r}: mass must be > 0 kg, got {mass!r}")
            ixx, ixy, ixz, iyy, iyz, izz = (
                _number(name, inertia_element, key) for key in _INERTIA_KEYS
            )
            tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            moments = np.linalg.eigvalsh(tensor)  # ascending
            scale = max(float(np.abs(moments).max()), np.finfo(float).tiny)
            shown = ", ".join(f"{m:.6g}" for m in moments)
            if moments[0] <= INERTIA_RTOL * scale:
                raise ModelError(
                    f"link {name!r}: inertia must be positive definite, its principal"
                    f" moments are {shown} kg·m²"
                )
            if moments[0] + moments[1] < moments[2] * (1.0 - INERTIA_RTOL):
                raise ModelError(
                    f"link {name!r}: inertia's principal moments {shown} kg·m² violate the"
                    " triangle inequality (the two smaller must sum to at least the largest)"
                )


def load_model(
    path_or_subject: str | Path | Subject,
    base: str = "planar",
    sagittal: bool | None = None,
    upper_body: bool = True,
) -> BodyModel:
    """Build the Pinocchio model of a body.

    Args:
        path_or_subject: A URDF file written by `humanbody.write_urdf`, or a
            [`Subject`][humanbody.model.anthropometry.Subject] (its URDF is built in memory).
        base: ``"planar"`` (sagittal plane), ``"free-flyer"`` or ``"fixed"``.
        sagittal: Lock the out-of-plane joints at 0; default true for the planar base
            (which cannot move out of the plane anyway) and false otherwise.
        upper_body: For a subject: lump the upper body onto the pelvis (default).

    Returns:
        The model, with gravity along −Y and the contact frames found by name.

    Raises:
        ModelError: The file is missing or malformed, lacks a link or joint the body
            needs, or has a link inertial that is no rigid body
            ([`check_urdf_inertials`][humanbody.model.load.check_urdf_inertials]).

    Examples:
        Winter's subject on a planar root (x, y, pitch) with hips, knees and ankles:

        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> body.base, body.model.nq, body.model.nv, round(body.body_mass_kg, 2)
        ('planar', 10, 9, 56.7)
    """
    if base not in BASES:
        raise InputError(f"base must be one of {', '.join(BASES)}, got {base!r}")
    sagittal = base == "planar" if sagittal is None else bool(sagittal)
    text = _read_urdf(path_or_subject, upper_body)
    check_urdf_inertials(text)
    root = {"planar": pin.JointModelPlanar(), "free-flyer": pin.JointModelFreeFlyer()}.get(base)
    try:
        model = (
            pin.buildModelFromXML(text, root) if root is not None else pin.buildModelFromXML(text)
        )
    except (RuntimeError, ValueError) as error:
        raise ModelError(f"malformed URDF: {error}") from error
    for link in _REQUIRED_LINKS:
        if not model.existFrame(link):
            raise ModelError(
                f"URDF has no link {link!r}; a humanbody URDF needs {_REQUIRED_LINKS}"
            )
    for side in SIDES:
        for joint in SAGITTAL_JOINTS:
            if not model.existJointName(f"{side}_{joint}"):
                raise ModelError(f"URDF has no joint '{side}_{joint}'")
        for frame in contact_frame_names(side):
            if not model.existFrame(frame):
                raise ModelError(f"URDF has no contact frame {frame!r}")
    if sagittal:
        locked = [model.getJointId(n) for n in OUT_OF_PLANE_JOINTS if model.existJointName(n)]
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    model.gravity.linear = np.array([0.0, -GRAVITY_M_S2, 0.0])
    contact_ids = {
        side: tuple(int(model.getFrameId(f)) for f in contact_frame_names(side)) for side in SIDES
    }
    mass = float(pin.computeTotalMass(model))
    if base == "fixed":
        mass += float(model.inertias[0].mass)
    return BodyModel(model, base, text, contact_ids, mass)
