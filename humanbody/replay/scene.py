"""Replay a motion of the body in meshcat: live in a browser, or as one self-contained HTML.

The scene (built by [`build_scene`][humanbody.replay.scene.build_scene]) draws

* every segment as its equivalent uniform ellipsoid (:func:`humanbody.model.anthropometry.
  equivalent_ellipsoid` of the link's inertia in the model), coloured with
  [`SEGMENT_COLOURS`][humanbody.model.urdf.SEGMENT_COLOURS]; or, with ``look="human"``, as
  the human meshes
  of example-robot-data fitted to the links (`humanbody.replay.skin`), in the same
  colours;
* the ground, the plane y = 0 of the world, as a light grey slab with a dark stripe every
  0.5 m, so that walking forward is visible;
* the 8 sole contact points as small yellow spheres;
* when the trajectory carries them, the ground reaction force of each foot as a magenta
  arrow from its centre of pressure, **1 m of arrow per 1000 N**
  ([`FORCE_SCALE_M_PER_N`][humanbody.replay.scene.FORCE_SCALE_M_PER_N]).

Frames: the world is Winter's (X forward, Y up, Z to the subject's right) while meshcat's
is Z up, so the whole scene hangs under one node rotated by
[`ROTATION_WORLD_TO_MESHCAT`][humanbody.replay.scene.ROTATION_WORLD_TO_MESHCAT]
(world (x, y, z) → meshcat (x, −z, y), +90° about X, a proper rotation). Under it a
"follow" node translates the world by minus the pelvis x (and a fixed height), so that the
walker stays at meshcat's origin, where the camera looks: the ground slides under the
walker instead of the camera running after it. The camera sits on the subject's right
(world +Z), level with the look-at point, so the view is the sagittal plane as Winter
draws it: walking to the right of the screen, counter-clockwise positive.

Two ways to show a trajectory (anything with ``time_s`` (n,) and ``q`` (n, nq), and
optionally ``contact_force_N`` and ``cop_m`` (n, 2, 3), feet in the order right, left):

* [`write_replay_html`][humanbody.replay.scene.write_replay_html] writes meshcat's
  ``static_html()`` of the scene with a meshcat ``Animation``; the file holds the viewer's
  JavaScript and every keyframe, and opens with no network. No server or port is needed: meshcat's
  own server logic runs in process.
* [`serve_replay`][humanbody.replay.scene.serve_replay] starts meshcat's server as a subprocess
  listening on one host (127.0.0.1 by default, whereas meshcat alone listens on every interface),
  plays the motion in a loop at real speed and serves until Ctrl-C, SIGTERM or ``duration_s``. The
  subprocess is stopped on every way out (try/finally, atexit, and a watchdog in the subprocess
  that exits when its parent is gone).
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import errno
import math
import os
import queue
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import tornado.ioloop
import umsgpack
import zmq
from meshcat.animation import Animation, AnimationFrameVisualizer
from meshcat.path import Path as MeshcatPath
from meshcat.servers.tree import SceneTree
from meshcat.servers.zmqserver import ZMQWebSocketBridge
from meshcat.visualizer import ViewerWindow

from .._validate import finite_array, float_in_range, one_of, positive_float
from ..exceptions import InputError, ModelError, ReplayError
from ..model.anthropometry import Ellipsoid, SegmentInertia, equivalent_ellipsoid
from ..model.load import GRAVITY_M_S2, BodyModel
from ..model.urdf import SEGMENT_COLOURS, SIDES

__all__ = [
    "CONTACT_COLOUR",
    "FORCE_COLOUR",
    "FORCE_SCALE_M_PER_N",
    "GROUND_COLOUR",
    "LOOKS",
    "ROTATION_WORLD_TO_MESHCAT",
    "STRIPE_COLOUR",
    "MeshcatServer",
    "ReplayScene",
    "ReplayTrajectory",
    "ServeResult",
    "build_animation",
    "build_scene",
    "compute_node_poses",
    "demo_trajectory",
    "draw_frame",
    "link_ellipsoid",
    "replay_from_inverse",
    "replay_from_simulation",
    "serve_replay",
    "start_meshcat_server",
    "write_replay_html",
]

#: Length of a ground-reaction arrow per newton [m/N]: 1 m per 1000 N.
FORCE_SCALE_M_PER_N = 1.0e-3
#: world (x, y, z) → meshcat (x, −z, y): p_meshcat = R · p_world.
ROTATION_WORLD_TO_MESHCAT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
ROTATION_WORLD_TO_MESHCAT.flags.writeable = False
#: RGBA of the contact-point spheres, the force arrows (hues far from the segments'), the
#: ground and its stripes.
CONTACT_COLOUR = (0.95, 0.80, 0.10, 1.0)
FORCE_COLOUR = (0.80, 0.10, 0.80, 1.0)
GROUND_COLOUR = (0.82, 0.82, 0.82, 1.0)
STRIPE_COLOUR = (0.45, 0.45, 0.45, 1.0)
#: How the segments can be drawn: the paper's equivalent ellipsoids (the default) or
#: example-robot-data's human meshes (`humanbody.replay.skin`).
LOOKS = ("ellipsoids", "human")

_ROOT = "humanbody"
_FOLLOW = f"{_ROOT}/world"
_CAMERA = "/Cameras/default/rotated"
_LINKS = ("pelvis", *(f"{s}_{seg}" for s in SIDES for seg in ("thigh", "shank", "foot")))
_CONTACT_RADIUS_M = 0.012
_STRIPE_SPACING_M = 0.5
_MAX_STRIPES = 400
# A force below this is drawn as no arrow (shrunk to nothing) [N].
_MIN_DRAWN_FORCE_N = 1.0
# Live replay redraws at most this often [Hz]: a browser shows 60 frames/s at best.
_LIVE_RATE_HZ = 50.0
# A demo sole point closer than this to the ground carries load [m].
_DEMO_TOUCH_M = 0.01
_LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
_FIRST_AUTO_PORT = 7000
_AUTO_PORT_ATTEMPTS = 100
_SERVER_BOOT = (
    "import sys; from humanbody.replay.scene import _run_meshcat_server;"
    " sys.exit(_run_meshcat_server(sys.argv[1:]))"
)


# --------------------------------------------------------------------------- trajectory


@dataclass(frozen=True)
class ReplayTrajectory:
    """A motion to replay, validated.

    Attributes:
        time_s: Sample times [s], shape (n,), strictly increasing.
        q: Configurations, shape (n, nq), time-major.
        contact_force_N: Optional ground reaction force on each foot in the world frame
            [N], shape (n, 2, 3), feet ordered right, left.
        cop_m: Optional point of application of each foot's force (centre of pressure) in
            the world frame [m], shape (n, 2, 3); required with ``contact_force_N``.
    """

    time_s: np.ndarray
    q: np.ndarray
    contact_force_N: np.ndarray | None = None
    cop_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        time_s = finite_array("time_s", self.time_s, (None,))
        if time_s.size < 1:
            raise InputError("time_s must hold at least one sample")
        if np.any(np.diff(time_s) <= 0.0):
            raise InputError("time_s must be strictly increasing")
        q = finite_array("q", self.q, (time_s.size, None))
        force, cop = self.contact_force_N, self.cop_m
        if (force is None) != (cop is None):
            raise InputError("contact_force_N and cop_m must be given together (or neither)")
        if force is not None:
            force = finite_array("contact_force_N", force, (time_s.size, 2, 3))
            cop = finite_array("cop_m", cop, (time_s.size, 2, 3))
        for name, value in (
            ("time_s", time_s),
            ("q", q),
            ("contact_force_N", force),
            ("cop_m", cop),
        ):
            if value is not None:
                value.flags.writeable = False
            object.__setattr__(self, name, value)

    @classmethod
    def from_trajectory(cls, trajectory: object) -> ReplayTrajectory:
        """Read ``time_s``, ``q`` and the optional ``contact_force_N``, ``cop_m`` of any
        object that has them (a [`ReplayTrajectory`][humanbody.replay.scene.ReplayTrajectory] is
        returned
        as it is)."""
        if isinstance(trajectory, ReplayTrajectory):
            return trajectory
        missing = [n for n in ("time_s", "q") if not hasattr(trajectory, n)]
        if missing:
            raise InputError(
                f"trajectory must have time_s (n,) and q (n, nq) arrays; "
                f"{type(trajectory).__name__} lacks {', '.join(missing)}"
            )
        return cls(
            np.asarray(trajectory.time_s),  # type: ignore[attr-defined]
            np.asarray(trajectory.q),  # type: ignore[attr-defined]
            getattr(trajectory, "contact_force_N", None),
            getattr(trajectory, "cop_m", None),
        )

    @property
    def has_forces(self) -> bool:
        """Whether ground reaction forces are given."""
        return self.contact_force_N is not None

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.time_s[-1] - self.time_s[0])


def _checked(body_model: BodyModel, trajectory: object) -> ReplayTrajectory:
    if not isinstance(body_model, BodyModel):
        raise InputError(
            f"body_model must be a humanbody.model.load.BodyModel, got {type(body_model).__name__}"
        )
    traj = ReplayTrajectory.from_trajectory(trajectory)
    nq = body_model.model.nq
    if traj.q.shape[1] != nq:
        raise InputError(f"q must have nq = {nq} columns for this model, got {traj.q.shape[1]}")
    # cos/sin of a planar root or a quaternion off the unit circle would shear the drawing.
    for i in range(traj.q.shape[0]):
        if not pin.isNormalized(body_model.model, traj.q[i], 1e-6):
            raise InputError(
                f"q[{i}] is not a valid configuration: its root rotation (cos, sin or"
                " quaternion) must have unit norm"
            )
    return traj


def demo_trajectory(
    body_model: BodyModel,
    speed_m_s: float = 1.4,
    stride_time_s: float = 1.1,
    sample_rate_hz: float = 100.0,
    n_strides: int = 1,
) -> ReplayTrajectory:
    """A synthetic walk with ground reactions, for bodies no recorded motion fits.

    ``humanbody replay`` plays it for the Dumas subjects (Winter's recorded stride fits
    Winter's body only), and it shows the force arrows, which the recorded kinematics lack.

    The pelvis moves forward at ``speed_m_s`` and stays upright; each joint follows a
    sinusoid with roughly the amplitudes of normal walking (hip 30° flexion to 10°
    extension, knee 5° to 60° flexion, ankle ±10°), the left leg half a stride behind the
    right. The pelvis height puts the lowest sole point on the ground at every sample. The
    body weight is shared between the feet in proportion to their sole points within 1 cm
    of the ground; each foot's force acts at the mean of those points and points at the
    pelvis (the reaction of an inverted pendulum: braking ahead of it, propelling behind).
    None of this is a measurement: the numbers only make the replay look like walking.

    Args:
        body_model: The model to move (its joint names and sole frames are used).
        speed_m_s: Forward speed of the pelvis [m/s].
        stride_time_s: Duration of one stride [s].
        sample_rate_hz: Samples per second [Hz].
        n_strides: Number of strides.

    Returns:
        The motion with contact forces and centres of pressure.
    """
    if body_model.base != "planar":
        raise InputError(f"body_model.base must be 'planar' for the demo, got {body_model.base!r}")
    speed_m_s = float_in_range("speed_m_s", speed_m_s, 0.0, 10.0, "m/s")
    stride_time_s = float_in_range("stride_time_s", stride_time_s, 0.2, 10.0, "s")
    sample_rate_hz = float_in_range("sample_rate_hz", sample_rate_hz, 5.0, 10000.0, "Hz")
    if not isinstance(n_strides, int) or not 1 <= n_strides <= 1000:
        raise InputError(f"n_strides must be an integer from 1 to 1000, got {n_strides!r}")
    model = body_model.model
    data = model.createData()
    n = round(n_strides * stride_time_s * sample_rate_hz) + 1
    time_s = np.arange(n) / sample_rate_hz
    q = np.tile(body_model.neutral(), (n, 1))
    q[:, 0] = speed_m_s * time_s
    phases = {"right": time_s / stride_time_s % 1.0, "left": (time_s / stride_time_s + 0.5) % 1.0}
    for side, phase in phases.items():
        hip_flexion = np.radians(10.0 + 20.0 * np.cos(2.0 * np.pi * phase))
        knee_flexion = np.radians(32.5 - 27.5 * np.cos(2.0 * np.pi * (phase - 0.22)))
        dorsiflexion = np.radians(10.0 * np.sin(2.0 * np.pi * (phase - 0.2)))
        q[:, body_model.q_index(f"{side}_hip")] = hip_flexion
        q[:, body_model.q_index(f"{side}_knee")] = -knee_flexion
        q[:, body_model.q_index(f"{side}_ankle")] = dorsiflexion
    soles = np.empty((n, 2, 4, 3))
    for k in range(n):
        pin.framesForwardKinematics(model, data, q[k])
        for s, side in enumerate(SIDES):
            for p, frame in enumerate(body_model.contact_frame_ids[side]):
                soles[k, s, p] = data.oMf[frame].translation
    lift_m = -soles[..., 1].min(axis=(1, 2))
    q[:, 1] += lift_m
    soles[..., 1] += lift_m[:, None, None]
    touching = soles[..., 1] < _DEMO_TOUCH_M
    count = touching.sum(axis=2)
    cop = (soles * touching[..., None]).sum(axis=2) / np.maximum(count, 1)[..., None]
    cop[..., 1] = 0.0
    force = np.zeros((n, 2, 3))
    # The lowest sole point is on the ground at every sample, so the total count is >= 1.
    force[..., 1] = (
        body_model.body_mass_kg * GRAVITY_M_S2 * count / count.sum(axis=1, keepdims=True)
    )
    force[..., 0] = force[..., 1] * (q[:, [0]] - cop[..., 0]) / q[:, [1]]
    return ReplayTrajectory(time_s, q, force, cop)


# --------------------------------------------------------------------------- scene


@dataclass(frozen=True)
class ReplayScene:
    """What [`build_scene`][humanbody.replay.scene.build_scene] drew, for drawing frames into it.

    Attributes:
        links: Link names drawn, each a node moved to its frame placement.
        link_frame_ids: Their frame ids in the model.
        forces: Whether force arrows were drawn.
        look_height_m: World height the camera looks at [m].
        camera_distance_m: Distance of the camera from the look-at point, along world +Z
            (the subject's right) [m].
        camera_fov_deg: Vertical field of view of the camera [deg].
        ground_x_m: (min, max) world x of the drawn ground [m].
        look: How the segments are drawn, one of [`LOOKS`][humanbody.replay.scene.LOOKS].
    """

    links: tuple[str, ...]
    link_frame_ids: tuple[int, ...]
    forces: bool
    look_height_m: float
    camera_distance_m: float
    camera_fov_deg: float
    ground_x_m: tuple[float, float]
    look: str = "ellipsoids"


def _hex(rgba: Sequence[float]) -> int:
    r, g, b = (round(255 * min(max(c, 0.0), 1.0)) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _material(rgba: Sequence[float]) -> mg.MeshPhongMaterial:
    return mg.MeshPhongMaterial(color=_hex(rgba), opacity=float(rgba[3]))


def _transform(rotation: np.ndarray | None = None, translation=None, scale=None) -> np.ndarray:
    matrix = np.eye(4)
    if rotation is not None:
        matrix[:3, :3] = rotation
    if scale is not None:
        matrix[:3, :3] = matrix[:3, :3] @ np.diag(scale)
    if translation is not None:
        matrix[:3, 3] = translation
    return matrix


def link_ellipsoid(body_model: BodyModel, link: str) -> Ellipsoid:
    """The equivalent ellipsoid of a link, in the link frame (its segment SCS).

    The link's inertia is the one its parent joint carries in the model (a humanbody
    model has one massive link per joint), moved into the link frame; the ellipsoid is
    [`equivalent_ellipsoid`][humanbody.model.anthropometry.equivalent_ellipsoid]
    of it.

    Raises:
        ModelError: The link is not in the model or has no mass.
    """
    model = body_model.model
    frame = model.frames[body_model.frame_id(link)]
    inertia = frame.placement.actInv(model.inertias[frame.parentJoint])
    if inertia.mass <= 0.0:
        raise ModelError(f"link {link!r} has no mass in the model; cannot size its ellipsoid")
    segment = SegmentInertia(
        link, float(inertia.mass), inertia.lever.copy(), inertia.inertia.copy()
    )
    return equivalent_ellipsoid(segment)


def _neutral_extent(body_model: BodyModel) -> tuple[float, float]:
    """(lowest sole y, highest ellipsoid top y) of the neutral posture, pelvis at 0 [m]."""
    model = body_model.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, body_model.neutral())
    soles = [
        data.oMf[f].translation[1] for side in SIDES for f in body_model.contact_frame_ids[side]
    ]
    top = -math.inf
    for link in _LINKS:
        ellipsoid = link_ellipsoid(body_model, link)
        pose = data.oMf[body_model.frame_id(link)]
        axes = pose.rotation @ ellipsoid.rotation_axes_to_scs
        centre = pose.act(ellipsoid.centre_m)
        # Highest point of an ellipsoid: centre + sqrt(Σ (a_i · axis_i,y)²).
        top = max(top, centre[1] + float(np.linalg.norm(axes[1] * ellipsoid.semi_axes_m)))
    return float(min(soles)), top


def build_scene(
    visualizer: meshcat.Visualizer,
    body_model: BodyModel,
    forces: bool = False,
    ground_x_m: tuple[float, float] = (-3.0, 5.0),
    camera_fov_deg: float = 30.0,
    look: str = "ellipsoids",
    stature_m: float | None = None,
) -> ReplayScene:
    """Draw the body, ground, contact points (and force arrows) into a meshcat visualizer.

    Everything goes under the node ``humanbody`` (replaced if it exists); meshcat's grid,
    axes and background are hidden and the default camera is replaced by one on the
    subject's right. Nothing moves until [`draw_frame`][humanbody.replay.scene.draw_frame] or an
    animation places it.

    Args:
        visualizer: A ``meshcat.Visualizer`` (for example ``MeshcatServer.visualizer``).
        body_model: The model whose links are drawn.
        forces: Draw a ground-reaction arrow per foot.
        ground_x_m: World x range of the ground slab [m].
        camera_fov_deg: Vertical field of view [deg].
        look: ``"ellipsoids"``, each segment's equivalent ellipsoid, or ``"human"``,
            example-robot-data's human meshes fitted to the links
            (`humanbody.replay.skin.human_skin`). The camera is the same for both.
        stature_m: With ``look="human"``: the subject's height [m], which sizes the upper
            body (default: scaled like the model's legs).

    Returns:
        The scene description for [`draw_frame`][humanbody.replay.scene.draw_frame] and
        [`build_animation`][humanbody.replay.scene.build_animation].

    Raises:
        InputError: A bad argument.
        MissingDependencyError: ``look="human"`` without example-robot-data's meshes.
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(
            f"body_model must be a humanbody.model.load.BodyModel, got {type(body_model).__name__}"
        )
    camera_fov_deg = float_in_range("camera_fov_deg", camera_fov_deg, 5.0, 120.0, "deg")
    look = one_of("look", look, LOOKS)
    if stature_m is not None and look != "human":
        raise InputError("stature_m sizes the human look only; pass look='human' with it")
    # Fitted before anything is drawn: a missing mesh or a bad stature leaves the scene alone.
    skin = _human_skin(body_model, stature_m) if look == "human" else ()
    x_min, x_max = (float(x) for x in finite_array("ground_x_m", ground_x_m, (2,)))
    if not x_min < x_max:
        raise InputError(f"ground_x_m must be (min, max) with min < max, got {ground_x_m!r}")
    model = body_model.model
    vis = visualizer
    sole_y, top_y = _neutral_extent(body_model)
    height = top_y - sole_y
    # Fit 1.4 body heights in the view, the body centred.
    distance = 0.7 * height / math.tan(math.radians(camera_fov_deg) / 2.0)
    # View settings first: a browser that connects gets the scene in this order, and the
    # body should not flash up under meshcat's default camera first.
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("visible", False)
    camera = vis[_CAMERA]
    camera.set_object(mg.PerspectiveCamera(fov=camera_fov_deg, near=0.05, far=10.0 * distance))
    # Camera coordinates under "rotated" are three.js' y-up ones: +z there is meshcat −y,
    # world +Z, the subject's right.
    camera["<object>"].set_property("position", [0.0, 0.0, distance])
    vis[_ROOT].delete()
    vis[_ROOT].set_transform(_transform(ROTATION_WORLD_TO_MESHCAT))

    frame_ids = tuple(body_model.frame_id(link) for link in _LINKS)
    for link in _LINKS if look == "ellipsoids" else ():
        ellipsoid = link_ellipsoid(body_model, link)
        node = vis[f"{_FOLLOW}/body/{link}/ellipsoid"]
        # A vanishing axis would make a degenerate mesh: keep 2 mm, for drawing only.
        node.set_object(
            mg.Ellipsoid(np.maximum(ellipsoid.semi_axes_m, 2e-3).tolist()),
            _material(SEGMENT_COLOURS[link]),
        )
        node.set_transform(_transform(ellipsoid.rotation_axes_to_scs, ellipsoid.centre_m))
    for part in skin:
        node = vis[f"{_FOLLOW}/body/{part.link}/skin/{part.name}"]
        node.set_object(part.geometry, _material(SEGMENT_COLOURS[part.link]))
        node.set_transform(part.transform)
    for side in SIDES:
        foot = model.frames[body_model.frame_id(f"{side}_foot")]
        for fid in body_model.contact_frame_ids[side]:
            contact = model.frames[fid]
            if contact.parentJoint != foot.parentJoint:
                raise ModelError(f"contact frame {contact.name!r} is not fixed to the foot")
            node = vis[f"{_FOLLOW}/body/{side}_foot/{contact.name}"]
            node.set_object(mg.Sphere(_CONTACT_RADIUS_M), _material(CONTACT_COLOUR))
            node.set_transform((foot.placement.inverse() * contact.placement).homogeneous)

    length = x_max - x_min
    ground = vis[f"{_FOLLOW}/ground"]
    ground["slab"].set_object(mg.Box([length, 0.02, 2.0]), _material(GROUND_COLOUR))
    ground["slab"].set_transform(_transform(translation=[0.5 * (x_min + x_max), -0.01, 0.0]))
    first = math.ceil(x_min / _STRIPE_SPACING_M)
    last = min(math.floor(x_max / _STRIPE_SPACING_M), first + _MAX_STRIPES - 1)
    stripe = mg.Box([0.03, 0.002, 2.0])
    for k in range(first, last + 1):
        node = ground[f"stripe_{k - first:03d}"]
        node.set_object(stripe, _material(STRIPE_COLOUR))
        node.set_transform(_transform(translation=[k * _STRIPE_SPACING_M, 0.001, 0.0]))

    if forces:
        # Unit-length arrow along +y from its foot; frames scale y by the force's length.
        # Drawn over everything (no depth test, in the transparent pass after the opaque
        # bodies): a reaction through the stance leg would otherwise hide inside it.
        overlay = mg.MeshPhongMaterial(
            color=_hex(FORCE_COLOUR), opacity=1.0, transparent=True, depthTest=False
        )
        for side in SIDES:
            arrow = vis[f"{_FOLLOW}/grf/{side}"]
            arrow["shaft"].set_object(mg.Cylinder(0.85, 0.012), overlay)
            arrow["shaft"].set_transform(_transform(translation=[0.0, 0.425, 0.0]))
            arrow["head"].set_object(mg.Cylinder(0.15, radiusTop=0.0, radiusBottom=0.035), overlay)
            arrow["head"].set_transform(_transform(translation=[0.0, 0.925, 0.0]))
            arrow.set_transform(_transform(scale=[1e-6] * 3))

    return ReplayScene(
        links=_LINKS,
        link_frame_ids=frame_ids,
        forces=bool(forces),
        look_height_m=0.5 * height,
        camera_distance_m=distance,
        camera_fov_deg=camera_fov_deg,
        ground_x_m=(x_min, x_max),
        look=look,
    )


def _human_skin(body_model: BodyModel, stature_m: float | None):
    # Imported here: trimesh (for the STL files) is loaded only for this look.
    from .skin import human_skin

    return human_skin(body_model, stature_m)


def _ground_range_m(body_model: BodyModel, traj: ReplayTrajectory) -> tuple[float, float]:
    """World x range of ground to draw: the pelvis's range and 4 m more each way, which
    keeps the slab's ends out of view (the view spans ±0.7 body heights times the window's
    aspect ratio around the pelvis: 4 m is enough up to about 3:1)."""
    data = body_model.create_data()
    pelvis = body_model.frame_id("pelvis")
    x = []
    for q in traj.q:
        pin.framesForwardKinematics(body_model.model, data, q)
        x.append(data.oMf[pelvis].translation[0])
    return min(x) - 4.0, max(x) + 4.0


def _arrow_pose(force_N: np.ndarray, cop_m: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """Rigid pose and scale of a unit +y arrow drawn from ``cop_m`` along ``force_N``."""
    magnitude = float(np.linalg.norm(force_N))
    if magnitude < _MIN_DRAWN_FORCE_N:
        return _transform(translation=cop_m), [1e-6, 1e-6, 1e-6]
    y = force_N / magnitude
    helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    rotation = np.column_stack([x, y, np.cross(x, y)])
    return _transform(rotation, cop_m), [1.0, magnitude * FORCE_SCALE_M_PER_N, 1.0]


def compute_node_poses(
    body_model: BodyModel,
    data: pin.Data,
    scene: ReplayScene,
    q: np.ndarray,
    force_N: np.ndarray | None = None,
    cop_m: np.ndarray | None = None,
) -> list[tuple[str, np.ndarray, list[float] | None]]:
    """Where every moving node of a scene goes for one configuration.

    Args:
        body_model: The model of the scene.
        data: Its scratch memory (forward kinematics is computed into it).
        scene: From [`build_scene`][humanbody.replay.scene.build_scene].
        q: Configuration, shape (nq,).
        force_N: Force on each foot in the world [N], shape (2, 3), right, left.
        cop_m: Centre of pressure of each foot in the world [m], shape (2, 3).

    Returns:
        ``(path, pose, scale)`` per node, ``path`` relative to the visualizer's root, pose
        a rigid 4x4 transform in its parent node and ``scale`` the per-axis scale of a
        force arrow (``None`` for the other nodes): the follow node (world shifted by
        minus the pelvis x and the look height), each link at its world placement and each
        arrow at its centre of pressure with its y axis along the force, as long as
        ``|F|·FORCE_SCALE_M_PER_N``.
    """
    pin.framesForwardKinematics(body_model.model, data, q)
    pelvis_x = float(data.oMf[scene.link_frame_ids[0]].translation[0])
    follow = _transform(translation=[-pelvis_x, -scene.look_height_m, 0.0])
    poses: list[tuple[str, np.ndarray, list[float] | None]] = [(_FOLLOW, follow, None)]
    for link, fid in zip(scene.links, scene.link_frame_ids, strict=True):
        poses.append((f"{_FOLLOW}/body/{link}", data.oMf[fid].homogeneous.copy(), None))
    if scene.forces:
        for s, side in enumerate(SIDES):
            if force_N is None or cop_m is None:
                pose, scale = _arrow_pose(np.zeros(3), np.zeros(3))
            else:
                pose, scale = _arrow_pose(force_N[s], cop_m[s])
            poses.append((f"{_FOLLOW}/grf/{side}", pose, scale))
    return poses


def draw_frame(
    visualizer: meshcat.Visualizer,
    scene: ReplayScene,
    body_model: BodyModel,
    q: np.ndarray,
    contact_force_N: np.ndarray | None = None,
    cop_m: np.ndarray | None = None,
    data: pin.Data | None = None,
) -> None:
    """Place the body of a scene at one configuration (and its force arrows).

    Args:
        visualizer: The visualizer the scene was built in.
        scene: From [`build_scene`][humanbody.replay.scene.build_scene].
        body_model: The same model.
        q: Configuration, shape (nq,).
        contact_force_N: Force on each foot in the world [N], shape (2, 3), right, left.
        cop_m: Centre of pressure of each foot in the world [m], shape (2, 3).
        data: Scratch memory of the model (made if not given).
    """
    q = finite_array("q", q, (body_model.model.nq,))
    if contact_force_N is not None:
        contact_force_N = finite_array("contact_force_N", contact_force_N, (2, 3))
        cop_m = finite_array("cop_m", cop_m, (2, 3))
    data = body_model.create_data() if data is None else data
    for path, pose, scale in compute_node_poses(
        body_model, data, scene, q, contact_force_N, cop_m
    ):
        visualizer[path].set_transform(pose if scale is None else pose @ np.diag([*scale, 1.0]))


def _frame_indices(time_s: np.ndarray, max_fps: float) -> np.ndarray:
    """Samples at least 1/max_fps apart, from the first; the last sample replaces the last
    one kept when they are closer than that."""
    step = 1.0 / max_fps
    kept = [0]
    for i in range(1, time_s.size):
        # 1e-9 s: sample times computed as k/rate must not miss their slot by rounding.
        if time_s[i] - time_s[kept[-1]] >= step - 1e-9:
            kept.append(i)
    if kept[-1] != time_s.size - 1:
        if len(kept) > 1 and time_s[-1] - time_s[kept[-1]] < step - 1e-9:
            kept[-1] = time_s.size - 1
        else:
            kept.append(time_s.size - 1)
    return np.array(kept)


def build_animation(
    scene: ReplayScene,
    body_model: BodyModel,
    trajectory: object,
    speed: float = 1.0,
    max_fps: float = 60.0,
) -> Animation:
    """A meshcat ``Animation`` of a trajectory in a scene from
    [`build_scene`][humanbody.replay.scene.build_scene].

    Keyframes are samples of the trajectory (at most ``max_fps`` per second of motion,
    no interpolation of the data); meshcat interpolates between them linearly (positions)
    and spherically (rotations). Clip time 0 is the first sample.

    Args:
        scene: The scene.
        body_model: The model of the scene.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        speed: Playback speed, 1 = real time.
        max_fps: Most keyframes per second of motion [Hz].

    Returns:
        The animation, to pass to ``visualizer.set_animation``.
    """
    traj = _checked(body_model, trajectory)
    speed = float_in_range("speed", speed, 0.01, 100.0)
    max_fps = float_in_range("max_fps", max_fps, 1.0, 1000.0, "Hz")
    data = body_model.create_data()
    # One clip "frame" per second of playback: keyframe times are then plain seconds.
    animation = Animation(default_framerate=1)
    for k in _frame_indices(traj.time_s, max_fps):
        clip_time = float(traj.time_s[k] - traj.time_s[0]) / speed
        force = traj.contact_force_N[k] if traj.has_forces else None
        cop = traj.cop_m[k] if traj.has_forces else None
        # The same root path as a Visualizer's, so keyframes address the drawn nodes.
        with AnimationFrameVisualizer(animation, MeshcatPath(("meshcat",)), clip_time) as frame:
            for path, pose, scale in compute_node_poses(
                body_model, data, scene, traj.q[k], force, cop
            ):
                frame[path].set_transform(pose)
                if scale is not None:
                    frame[path].set_property("scale", "vector3", scale)
    return animation


# --------------------------------------------------------------------------- static HTML


class _Mailbox:
    """Stands in for the zmq socket of meshcat's bridge: keeps its last reply."""

    reply: bytes = b""

    def send(self, message: bytes) -> None:
        self.reply = message


class _InProcessWindow:
    """meshcat's server logic (scene tree and ``static_html``) run in this process: the
    bridge's own command handler, fed directly instead of through zmq, so no process and no
    port are needed to write a file."""

    web_url = None

    def __init__(self) -> None:
        bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)
        bridge.tree = SceneTree()
        bridge.websocket_pool = set()
        bridge.zmq_socket = _Mailbox()
        self._bridge = bridge

    def send(self, command) -> None:
        lowered = command.lower()
        frames = [
            lowered["type"].encode("utf-8"),
            lowered["path"].encode("utf-8"),
            umsgpack.packb(lowered),
        ]
        self._bridge.handle_zmq(frames)
        if self._bridge.zmq_socket.reply != b"ok":
            raise ReplayError(
                f"meshcat refused a {lowered['type']} command: {self._bridge.zmq_socket.reply!r}"
            )

    def get_scene(self) -> str:
        self._bridge.handle_zmq([b"get_scene"])
        return self._bridge.zmq_socket.reply.decode("utf-8")


_FETCHED_URL = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?|url\(\s*["']?|"""
    r"""\b(?:fetch|import)\s*\(\s*["']|@import\s+["']?)(?:https?:)?//""",
    re.IGNORECASE,
)


def _check_self_contained(html: str) -> None:
    match = _FETCHED_URL.search(html)
    if match:
        excerpt = html[max(0, match.start() - 40) : match.end() + 40].replace("\n", " ")
        raise ReplayError(f"the replay HTML would fetch from the network: …{excerpt}…")


def write_replay_html(
    path: str | Path,
    body_model: BodyModel,
    trajectory: object,
    overwrite: bool = False,
    autoplay: bool = True,
    loop: bool = True,
    speed: float = 1.0,
    start_s: float | None = None,
    max_fps: float = 60.0,
    look: str = "ellipsoids",
    stature_m: float | None = None,
) -> Path:
    """Write a replay as one self-contained HTML file (meshcat ``static_html()``).

    The file carries meshcat's viewer and the animation (about 1 MB plus ~1 kB per
    keyframe) and fetches nothing: it works offline and can be mailed or archived. The
    scene starts at the first keyframe; open the viewer's "Animations" controls to
    pause, scrub or change speed.

    Args:
        path: The ``.html`` file to write.
        body_model: The model.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        overwrite: Replace an existing file.
        autoplay: Start playing on load; if false the page shows the first frame still.
        loop: Repeat forever (else play once and stop on the last frame).
        speed: Playback speed, 1 = real time.
        start_s: Begin the replay at this trajectory time [s] (default: its first sample).
        max_fps: Most keyframes per second of motion [Hz].
        look: ``"ellipsoids"`` or ``"human"`` (see
            [`build_scene`][humanbody.replay.scene.build_scene]); the human meshes add about 2 MB
            to the file.
        stature_m: With ``look="human"``: the subject's height [m] (see
            [`build_scene`][humanbody.replay.scene.build_scene]).

    Returns:
        The path written.

    Raises:
        InputError: The path is a folder, its folder does not exist, or the file exists
            and ``overwrite`` is false; or the trajectory is invalid.
        ReplayError: The file cannot be written.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"html path {str(path)!r} is a folder; give a file name ending in .html")
    if path.exists() and not overwrite:
        raise InputError(
            f"html path {str(path)!r} exists; pass overwrite=True (--force) to replace it"
        )
    if not path.parent.is_dir():
        raise InputError(f"html path {str(path)!r}: folder {str(path.parent)!r} does not exist")
    traj = _checked(body_model, trajectory)
    if start_s is not None:
        start_s = float_in_range(
            "start_s", start_s, float(traj.time_s[0]), float(traj.time_s[-1]), "s"
        )
        first = int(np.searchsorted(traj.time_s, start_s - 1e-9))
        traj = ReplayTrajectory(
            traj.time_s[first:],
            traj.q[first:],
            None if not traj.has_forces else traj.contact_force_N[first:],
            None if not traj.has_forces else traj.cop_m[first:],
        )
    vis = meshcat.Visualizer(window=_InProcessWindow())
    scene = build_scene(
        vis,
        body_model,
        forces=traj.has_forces,
        ground_x_m=_ground_range_m(body_model, traj),
        look=look,
        stature_m=stature_m,
    )
    first_force = traj.contact_force_N[0] if traj.has_forces else None
    first_cop = traj.cop_m[0] if traj.has_forces else None
    draw_frame(vis, scene, body_model, traj.q[0], first_force, first_cop)
    if traj.time_s.size > 1:
        animation = build_animation(scene, body_model, traj, speed=speed, max_fps=max_fps)
        # three.js counts repetitions; Infinity (msgpack float) is its "loop forever".
        vis.set_animation(animation, play=bool(autoplay), repetitions=math.inf if loop else 1)
    html = vis.static_html()
    _check_self_contained(html)
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        temporary.write_text(html, encoding="utf-8")
        temporary.replace(path)
    except OSError as error:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise ReplayError(f"cannot write {str(path)!r}: {error.strerror or error}") from error
    return path


# --------------------------------------------------------------------------- live server


def _run_meshcat_server(argv: Sequence[str]) -> int:
    """Entry point of the server subprocess: meshcat's bridge, its web server bound to
    ``--host`` only and its zmq socket to 127.0.0.1 on a port the system picks.

    Prints ``zmq_url=…`` and ``web_url=…`` (or ``error=…``) on stdout, then serves until
    killed or until the process ``--parent-pid`` is gone.
    """
    parser = argparse.ArgumentParser(prog="humanbody-meshcat-server")
    parser.add_argument("--host", required=True)
    parser.add_argument("--port", type=int, default=0, help="0: the first free from 7000")
    parser.add_argument("--parent-pid", type=int, required=True)
    args = parser.parse_args(argv)
    chosen: list[int] = []

    class LoopbackBridge(ZMQWebSocketBridge):
        # meshcat's bridge calls app.listen(port) with no address, i.e. every interface.
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs):
                candidates = (
                    [args.port]
                    if args.port
                    else range(_FIRST_AUTO_PORT, _FIRST_AUTO_PORT + _AUTO_PORT_ATTEMPTS)
                )
                for candidate in candidates:
                    try:
                        server = listen(candidate, address=args.host, **kwargs)
                    except OSError as error:
                        if error.errno == errno.EADDRINUSE and not args.port:
                            continue
                        raise
                    chosen.append(candidate)
                    return server
                raise OSError(
                    errno.EADDRINUSE,
                    f"no free port from {_FIRST_AUTO_PORT} to"
                    f" {_FIRST_AUTO_PORT + _AUTO_PORT_ATTEMPTS - 1}",
                )

            app.listen = listen_on_host
            return app

    try:
        bridge = LoopbackBridge(
            zmq_url="tcp://127.0.0.1:*", host=args.host, port=args.port or _FIRST_AUTO_PORT
        )
    except (OSError, zmq.ZMQError) as error:
        where = f"port {args.port}" if args.port else "a port"
        reason = getattr(error, "strerror", None) or str(error)
        print(f"error=cannot listen on {where} of {args.host}: {reason}", flush=True)
        return 2
    host = f"[{args.host}]" if ":" in args.host else args.host
    bridge.web_url = f"http://{host}:{chosen[0]}/static/"
    zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
    print(f"zmq_url={zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def exit_if_orphaned() -> None:
        if os.getppid() != args.parent_pid:
            tornado.ioloop.IOLoop.current().stop()

    tornado.ioloop.PeriodicCallback(exit_if_orphaned, 250).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


class _LoopbackWindow(ViewerWindow):
    """meshcat's client window, connected to a server we started, with timeouts so that a
    dead server gives an error instead of a hang."""

    def __init__(self, zmq_url: str, web_url: str, timeout_ms: int) -> None:
        self.server_proc = None
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._timeout_ms = timeout_ms
        self.connect_zmq()

    def connect_zmq(self) -> None:
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.connect(self.zmq_url)

    def send(self, command) -> None:
        try:
            super().send(command)
        except zmq.ZMQError as error:
            raise ReplayError(f"the meshcat server does not answer ({error})") from error

    def close(self) -> None:
        self.zmq_socket.close(linger=0)


class MeshcatServer:
    """A meshcat server subprocess and a visualizer connected to it.

    Make one with [`start_meshcat_server`][humanbody.replay.scene.start_meshcat_server]; stop it
    with `close` or a ``with`` block. It is also stopped at interpreter exit, and it stops by
    itself when the process that started it dies.

    Attributes:
        visualizer: A ``meshcat.Visualizer`` drawing into this server.
        web_url: The page to open in a browser.
        zmq_url: The server's command socket (on 127.0.0.1).
        process: The ``subprocess.Popen`` of the server.
    """

    def __init__(
        self, process: subprocess.Popen, zmq_url: str, web_url: str, log_path: str, timeout_ms: int
    ) -> None:
        self.process = process
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._log_path = log_path
        self.visualizer = meshcat.Visualizer(window=_LoopbackWindow(zmq_url, web_url, timeout_ms))
        atexit.register(self.close)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return int(self.process.pid)

    @property
    def web_port(self) -> int:
        """TCP port of the web server."""
        return int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])

    def running(self) -> bool:
        """Whether the server process is alive."""
        return self.process.poll() is None

    def close(self) -> None:
        """Stop the server (SIGTERM, then SIGKILL after 3 s) and release its ports."""
        with contextlib.suppress(Exception):
            self.visualizer.window.close()
        _stop_process(self.process)
        with contextlib.suppress(OSError):
            os.unlink(self._log_path)
        atexit.unregister(self.close)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def _stop_process(process: subprocess.Popen, grace_s: float = 3.0) -> None:
    if process.poll() is None:
        with contextlib.suppress(OSError):
            process.terminate()
        try:
            process.wait(grace_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(OSError):
                process.kill()
            process.wait()
    for stream in (process.stdout, process.stderr, process.stdin):
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()


def _validated_endpoint(host: object, port: object) -> tuple[str, int]:
    if not isinstance(host, str) or not host:
        raise InputError(f"host must be a host name or IP address, got {host!r}")
    if port is not None:
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise InputError(
                f"port must be an integer from 1 to 65535, got {port!r} (leave it unset to"
                f" take the first free port from {_FIRST_AUTO_PORT})"
            )
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as error:
        raise ReplayError(f"host {host!r} cannot be resolved: {error}") from error
    return host, 0 if port is None else int(port)


def start_meshcat_server(
    host: str = "127.0.0.1", port: int | None = None, timeout_s: float = 30.0
) -> MeshcatServer:
    """Start meshcat's server as a subprocess, its web page served on ``host`` only.

    Args:
        host: Address the web server listens on. The default, 127.0.0.1, keeps the page on
            this machine; ``0.0.0.0`` would serve every interface, with no authentication.
            The command socket always listens on 127.0.0.1.
        port: Web port; ``None`` takes the first free one from 7000.
        timeout_s: Longest wait for the server to start, and for any command's answer [s].

    Returns:
        The running server, with a visualizer connected to it.

    Raises:
        InputError: ``port`` is not in 1–65535 or ``host`` is not a string.
        ReplayError: The port is taken, the host cannot be resolved or listened on, or the
            server did not start in time.
    """
    host, port_arg = _validated_endpoint(host, port)
    timeout_s = positive_float("timeout_s", timeout_s, "s")
    log = tempfile.NamedTemporaryFile(prefix="humanbody-meshcat-", suffix=".log", delete=False)
    env = dict(os.environ)
    # The subprocess imports humanbody: make that work from a source tree too.
    package_root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    command = [
        sys.executable,
        "-u",
        "-c",
        _SERVER_BOOT,
        "--host",
        host,
        "--port",
        str(port_arg),
        "--parent-pid",
        str(os.getpid()),
    ]
    try:
        # A session of its own: Ctrl-C in a terminal reaches only us, and we stop it in order.
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=log,
            env=env,
            start_new_session=True,
        )
    except OSError as error:
        log.close()
        os.unlink(log.name)
        raise ReplayError(f"cannot start the meshcat server: {error}") from error
    finally:
        log.close()
    lines: queue.Queue = queue.Queue()

    def read_lines() -> None:
        # Keeps draining the pipe after the handshake, so the server never blocks on it.
        for raw in process.stdout:  # type: ignore[union-attr]
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(None)

    threading.Thread(target=read_lines, daemon=True).start()
    found: dict[str, str] = {}
    deadline = time.monotonic() + timeout_s
    try:
        while "web_url" not in found:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise ReplayError(
                    f"the meshcat server did not start within {timeout_s:g} s"
                ) from None
            if line is None:
                process.wait(5.0)
                raise ReplayError(
                    f"the meshcat server exited with code {process.returncode} before starting:"
                    f" {_log_tail(log.name)}"
                )
            key, _, value = line.partition("=")
            if key == "error":
                raise ReplayError(f"meshcat server: {value}")
            if key in ("zmq_url", "web_url"):
                found[key] = value
        return MeshcatServer(
            process, found["zmq_url"], found["web_url"], log.name, int(timeout_s * 1000)
        )
    except BaseException:
        _stop_process(process)
        with contextlib.suppress(OSError):
            os.unlink(log.name)
        raise


def _log_tail(path: str, n_chars: int = 300) -> str:
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return "(no log)"
    return " ".join(text[-n_chars:].split()) or "(empty log)"


@dataclass(frozen=True)
class ServeResult:
    """How a live replay ended.

    Attributes:
        web_url: The page that was served.
        frames_drawn: Number of frames sent to the viewer.
        served_s: Wall-clock time served [s].
        stopped_by: ``"duration"``, ``"interrupt"`` (Ctrl-C) or ``"terminate"`` (SIGTERM).
    """

    web_url: str
    frames_drawn: int
    served_s: float
    stopped_by: str


class _Terminated(Exception):
    """SIGTERM arrived while serving."""


def serve_replay(
    body_model: BodyModel,
    trajectory: object,
    host: str = "127.0.0.1",
    port: int | None = None,
    speed: float = 1.0,
    loop: bool = True,
    duration_s: float | None = None,
    stream=None,
    look: str = "ellipsoids",
    stature_m: float | None = None,
) -> ServeResult:
    """Serve a live replay: start meshcat's server, draw the body, play the trajectory.

    The motion plays at ``speed`` × real time (looping, or holding its last frame), for
    every browser that opens the printed URL, until Ctrl-C, SIGTERM or ``duration_s``.
    The server subprocess is stopped on every way out, errors included.

    Args:
        body_model: The model.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        host: Address the web page is served on (see
            [`start_meshcat_server`][humanbody.replay.scene.start_meshcat_server]).
        port: Web port, or ``None`` for the first free one from 7000.
        speed: Playback speed, 1 = real time.
        loop: Repeat the motion.
        duration_s: Stop serving after this long [s] (default: until interrupted).
        stream: Where the URL is printed (default ``sys.stdout``).
        look: ``"ellipsoids"`` or ``"human"`` (see
        [`build_scene`][humanbody.replay.scene.build_scene]).
        stature_m: With ``look="human"``: the subject's height [m] (see
            [`build_scene`][humanbody.replay.scene.build_scene]).

    Returns:
        How it ended.

    Raises:
        InputError: A bad argument.
        ReplayError: The server cannot start (for example the port is taken) or stops
            answering.
    """
    traj = _checked(body_model, trajectory)
    speed = float_in_range("speed", speed, 0.01, 100.0)
    if duration_s is not None:
        duration_s = positive_float("duration_s", duration_s, "s")
    look = one_of("look", look, LOOKS)
    if look == "human":  # fitted (and its meshes found) before any server starts
        _human_skin(body_model, stature_m)
    elif stature_m is not None:
        raise InputError("stature_m sizes the human look only; pass look='human' with it")
    stream = sys.stdout if stream is None else stream
    previous_handler = None
    if threading.current_thread() is threading.main_thread():

        def on_sigterm(signum, frame):
            signal.signal(signal.SIGTERM, signal.SIG_IGN)  # one is enough; finish cleanly
            raise _Terminated

        previous_handler = signal.signal(signal.SIGTERM, on_sigterm)
    frames = 0
    start = time.monotonic()
    stopped_by = "duration"
    server = None
    try:
        server = start_meshcat_server(host, port)
        vis = server.visualizer
        scene = build_scene(
            vis,
            body_model,
            forces=traj.has_forces,
            ground_x_m=_ground_range_m(body_model, traj),
            look=look,
            stature_m=stature_m,
        )
        data = body_model.create_data()
        print(
            f"humanbody replay: open {server.web_url}  (Ctrl-C to stop)", file=stream, flush=True
        )
        if host not in _LOOPBACK_HOSTS:
            print(
                f"humanbody replay: warning: serving on {host}, not only this machine: anyone"
                " who can reach it may watch (there is no authentication)",
                file=sys.stderr,
                flush=True,
            )
        start = time.monotonic()
        span = traj.duration_s
        period = 1.0 / _LIVE_RATE_HZ
        while True:
            now = time.monotonic() - start
            if duration_s is not None and now >= duration_s:
                break
            if not server.running():
                raise ReplayError(
                    f"the meshcat server exited (code {server.process.returncode}):"
                    f" {_log_tail(server._log_path)}"
                )
            played = now * speed
            if span > 0.0:
                played = played % (span + period * speed) if loop else min(played, span)
            k = int(np.searchsorted(traj.time_s, traj.time_s[0] + played, side="right")) - 1
            k = min(max(k, 0), traj.time_s.size - 1)
            force = traj.contact_force_N[k] if traj.has_forces else None
            cop = traj.cop_m[k] if traj.has_forces else None
            draw_frame(vis, scene, body_model, traj.q[k], force, cop, data)
            frames += 1
            time.sleep(max(0.0, period - (time.monotonic() - start - now)))
    except KeyboardInterrupt:
        stopped_by = "interrupt"
    except _Terminated:
        stopped_by = "terminate"
    finally:
        if server is not None:
            server.close()
        if previous_handler is not None:
            signal.signal(signal.SIGTERM, previous_handler)
    return ServeResult(
        web_url=server.web_url if server is not None else "",
        frames_drawn=frames,
        served_s=time.monotonic() - start,
        stopped_by=stopped_by,
    )


def replay_from_simulation(body_model: BodyModel, simulation: object) -> ReplayTrajectory:
    """A [`ReplayTrajectory`][humanbody.replay.scene.ReplayTrajectory] of a
    [`SimulationResult`][humanbody.dynamics.results.SimulationResult], with
    each foot's ground reaction drawn at its centre of pressure.

    Args:
        body_model: The body the simulation ran on (its contact frames are the points the
            forces act on, e.g. the sole points moved by the tuned offsets).
        simulation: ``time_s``, ``q``, ``contact_force_N`` (n, 4·k, 2) and
            ``contact_sides`` (k side names) as
            [`simulate`][humanbody.dynamics.forward.simulate] returns.

    Returns:
        The motion with ``contact_force_N`` and ``cop_m`` per foot (right, left); a foot
        without contact points or without load carries zero force at its heel.
    """
    import pinocchio as pin

    time_s = np.asarray(simulation.time_s)  # type: ignore[attr-defined]
    q = np.asarray(simulation.q)  # type: ignore[attr-defined]
    point_force = np.asarray(simulation.contact_force_N)  # type: ignore[attr-defined]
    sides = tuple(simulation.contact_sides)  # type: ignore[attr-defined]
    model, data = body_model.model, body_model.create_data()
    n = time_s.shape[0]
    force = np.zeros((n, 2, 3))
    cop = np.zeros((n, 2, 3))
    for k in range(n):
        pin.forwardKinematics(model, data, q[k])
        pin.updateFramePlacements(model, data)
        for group, side in enumerate(sides):
            foot = ("right", "left").index(side)
            ids = body_model.contact_frame_ids[side]
            points = np.array([data.oMf[i].translation for i in ids])
            f = point_force[k, 4 * group : 4 * group + 4]
            total_y = f[:, 1].sum()
            force[k, foot, :2] = f.sum(axis=0)
            # The centre of pressure on the sole line: the points weighted by their normal
            # load; an unloaded foot keeps its arrow (of zero length) at the heel.
            weights = f[:, 1] / total_y if total_y > 1e-9 else np.eye(4)[0]
            cop[k, foot] = weights @ points
    return ReplayTrajectory(time_s, q, force, cop)


def replay_from_inverse(
    body_model: BodyModel, trajectory: object, result: object
) -> ReplayTrajectory:
    """A recorded motion with the ground reactions of an inverse-dynamics result
    ([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics]: measured or from
    the contact model), each
    drawn at its centre of pressure on the ground (y = 0, or the contact's ground height).

    Works for a cycle (Winter's stride) and for any trial (no cycle assumed): each foot and
    sample on its own, an arrow where that foot's vertical reaction is positive (both in
    double support), a zero one at the foot's heel where it is not.

    Args:
        body_model: The body.
        trajectory: The motion the result was computed on (``time_s``, ``q``).
        result: ``grf_in_world_N`` and ``cop_x_m`` per side (``"right"``, ``"left"``).

    Raises:
        InputError: The result's samples are not the trajectory's.
    """
    import pinocchio as pin

    time_s = np.asarray(trajectory.time_s)  # type: ignore[attr-defined]
    q = np.asarray(trajectory.q)  # type: ignore[attr-defined]
    contact = getattr(result, "contact", None)
    ground_y = contact.ground_height_m if contact is not None else 0.0
    n = time_s.shape[0]
    for side in SIDES:
        rows = (
            np.shape(result.grf_in_world_N[side])[0],  # type: ignore[attr-defined]
            np.shape(result.cop_x_m[side])[0],  # type: ignore[attr-defined]
        )
        if rows != (n, n):
            raise InputError(
                f"result has {rows[0]} {side} reactions and {rows[1]} centres of pressure,"
                f" the trajectory {n} samples: pass the motion the result was computed on"
            )
    force, cop = np.zeros((n, 2, 3)), np.zeros((n, 2, 3))
    model, data = body_model.model, body_model.create_data()
    for k in range(n):
        pin.framesForwardKinematics(model, data, q[k])
        for foot, side in enumerate(("right", "left")):
            grf = np.asarray(result.grf_in_world_N[side][k])  # type: ignore[attr-defined]
            x = float(result.cop_x_m[side][k])  # type: ignore[attr-defined]
            heel = data.oMf[body_model.contact_frame_ids[side][0]].translation
            if grf[1] > 0.0 and np.isfinite(x):
                force[k, foot, :2] = grf
                cop[k, foot] = (x, ground_y, heel[2])
            else:  # no load: a zero arrow at the heel
                cop[k, foot] = heel
    return ReplayTrajectory(time_s, q, force, cop)
