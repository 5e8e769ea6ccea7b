"""The replay's scene in meshcat: the body, the ground, the sole points and the force arrows.

[`build_scene`][humanbody.replay.scene.build_scene] draws into any ``meshcat.Visualizer``;
[`draw_frame`][humanbody.replay.scene.draw_frame] places one configuration and
[`build_animation`][humanbody.replay.scene.build_animation] makes a meshcat ``Animation`` of
a whole trajectory; [`compute_node_poses`][humanbody.replay.scene.compute_node_poses] gives
the same transforms as data. What is drawn, the frames and the camera are described in
docs/replay.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation, AnimationFrameVisualizer
from meshcat.path import Path as MeshcatPath

from .._validate import finite_array, float_in_range, one_of
from ..exceptions import InputError, ModelError
from ..model.anthropometry import Ellipsoid, SegmentInertia, equivalent_ellipsoid
from ..model.load import BodyModel
from ..model.urdf import SEGMENT_COLOURS, SIDES
from .skin import human_skin
from .trajectory import ReplayTrajectory

__all__ = [
    "CONTACT_COLOUR",
    "FORCE_COLOUR",
    "FORCE_SCALE_M_PER_N",
    "GROUND_COLOUR",
    "LOOKS",
    "ROTATION_WORLD_TO_MESHCAT",
    "STRIPE_COLOUR",
    "ReplayScene",
    "build_animation",
    "build_scene",
    "compute_ground_range_m",
    "compute_node_poses",
    "draw_frame",
    "link_ellipsoid",
]

FORCE_SCALE_M_PER_N = 1.0e-3
"""Length of a ground-reaction arrow per newton [m/N]: 1 m per 1000 N."""
ROTATION_WORLD_TO_MESHCAT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""World (x, y, z) → meshcat (x, −z, y), p_meshcat = R · p_world: +90° about X, since the
world is Y up (Winter's) and meshcat Z up."""
ROTATION_WORLD_TO_MESHCAT.flags.writeable = False
CONTACT_COLOUR = (0.95, 0.80, 0.10, 1.0)
"""RGBA of the sole contact points (a hue far from the segments')."""
FORCE_COLOUR = (0.80, 0.10, 0.80, 1.0)
"""RGBA of the force arrows (a hue far from the segments')."""
GROUND_COLOUR = (0.82, 0.82, 0.82, 1.0)
"""RGBA of the ground slab."""
STRIPE_COLOUR = (0.45, 0.45, 0.45, 1.0)
"""RGBA of the ground's stripes, one every 0.5 m."""
LOOKS = ("ellipsoids", "human")
"""How the segments can be drawn: the paper's equivalent ellipsoids (the default) or
example-robot-data's human meshes ([`skin`][humanbody.replay.skin])."""

_ROOT = "humanbody"
_FOLLOW = f"{_ROOT}/world"
_CAMERA = "/Cameras/default/rotated"
_LINKS = ("pelvis", *(f"{s}_{seg}" for s in SIDES for seg in ("thigh", "shank", "foot")))
_CONTACT_RADIUS_M = 0.012
_STRIPE_SPACING_M = 0.5
_MAX_STRIPES = 400
# A force below this is drawn as no arrow (shrunk to nothing) [N].
_MIN_DRAWN_FORCE_N = 1.0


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

    The link's inertia is the one its parent joint carries in the model (a humanbody model
    has one massive link per joint), moved into the link frame; the ellipsoid is
    [`equivalent_ellipsoid`][humanbody.model.anthropometry.equivalent_ellipsoid] of it.

    Raises:
        ModelError: The link is not in the model or has no mass.

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> thigh = link_ellipsoid(load_model(winter_subject()), "right_thigh")
        >>> tuple(round(float(a), 3) for a in sorted(thigh.semi_axes_m))
        (0.084, 0.102, 0.201)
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
    return float(min(soles)), float(top)


def _check_look(body_model: BodyModel, look: str, stature_m: float | None) -> tuple:
    """Validate a ``look`` and ``stature_m`` pair; the fitted human skin for
    ``look="human"`` (its meshes found before anything is drawn or started), else ``()``.

    Raises:
        InputError: An unknown look, or a stature without the human look.
        MissingDependencyError: ``look="human"`` without example-robot-data's meshes.
    """
    look = one_of("look", look, LOOKS)
    if look == "human":
        return human_skin(body_model, stature_m)
    if stature_m is not None:
        raise InputError("stature_m sizes the human look only; pass look='human' with it")
    return ()


def _set_view(vis: meshcat.Visualizer, camera_fov_deg: float, distance_m: float) -> None:
    """meshcat's grid, axes and background hidden; the camera on the subject's right."""
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("visible", False)
    camera = vis[_CAMERA]
    camera.set_object(mg.PerspectiveCamera(fov=camera_fov_deg, near=0.05, far=10.0 * distance_m))
    # Camera coordinates under "rotated" are three.js' y-up ones: +z there is meshcat −y,
    # world +Z, the subject's right.
    camera["<object>"].set_property("position", [0.0, 0.0, distance_m])


def _draw_body(vis: meshcat.Visualizer, body_model: BodyModel, look: str, skin: tuple) -> None:
    """Each link's ellipsoid (or its skin parts) and the sole points, in the link frames."""
    model = body_model.model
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


def _draw_ground(vis: meshcat.Visualizer, x_min: float, x_max: float) -> None:
    """The plane y = 0 as a slab from ``x_min`` to ``x_max``, a stripe every 0.5 m."""
    ground = vis[f"{_FOLLOW}/ground"]
    ground["slab"].set_object(mg.Box([x_max - x_min, 0.02, 2.0]), _material(GROUND_COLOUR))
    ground["slab"].set_transform(_transform(translation=[0.5 * (x_min + x_max), -0.01, 0.0]))
    first = math.ceil(x_min / _STRIPE_SPACING_M)
    last = min(math.floor(x_max / _STRIPE_SPACING_M), first + _MAX_STRIPES - 1)
    stripe = mg.Box([0.03, 0.002, 2.0])
    for k in range(first, last + 1):
        node = ground[f"stripe_{k - first:03d}"]
        node.set_object(stripe, _material(STRIPE_COLOUR))
        node.set_transform(_transform(translation=[k * _STRIPE_SPACING_M, 0.001, 0.0]))


def _draw_arrows(vis: meshcat.Visualizer) -> None:
    """One unit-length arrow along +y per foot, shrunk to nothing until a frame scales y by
    the force's length. Drawn over everything (no depth test, in the transparent pass after
    the opaque bodies): a reaction through the stance leg would otherwise hide inside it."""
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
    subject's right, which frames 1.4 standing heights. Nothing moves until
    [`draw_frame`][humanbody.replay.scene.draw_frame] or an animation places it.

    Args:
        visualizer: A ``meshcat.Visualizer`` (``MeshcatServer.visualizer``, or
            [`build_static_visualizer`][humanbody.replay.html.build_static_visualizer]).
        body_model: The model whose links are drawn.
        forces: Draw a ground-reaction arrow per foot.
        ground_x_m: World x range of the ground slab [m].
        camera_fov_deg: Vertical field of view [deg].
        look: ``"ellipsoids"``, each segment's equivalent ellipsoid, or ``"human"``,
            example-robot-data's human meshes fitted to the links
            ([`human_skin`][humanbody.replay.skin.human_skin]). The camera is the same for
            both.
        stature_m: With ``look="human"``: the subject's height [m], which sizes the upper
            body (default: scaled like the model's legs).

    Returns:
        The scene description for [`draw_frame`][humanbody.replay.scene.draw_frame] and
        [`build_animation`][humanbody.replay.scene.build_animation].

    Raises:
        InputError: A bad argument.
        MissingDependencyError: ``look="human"`` without example-robot-data's meshes.

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> from humanbody.replay.html import build_static_visualizer
        >>> scene = build_scene(build_static_visualizer(), load_model(winter_subject()))
        >>> scene.links[:2], round(scene.look_height_m, 2)
        (('pelvis', 'right_thigh'), 0.76)
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(
            f"body_model must be a humanbody.model.load.BodyModel, got {type(body_model).__name__}"
        )
    camera_fov_deg = float_in_range("camera_fov_deg", camera_fov_deg, 5.0, 120.0, "deg")
    # Fitted before anything is drawn: a missing mesh or a bad stature leaves the scene alone.
    skin = _check_look(body_model, look, stature_m)
    x_min, x_max = (float(x) for x in finite_array("ground_x_m", ground_x_m, (2,)))
    if not x_min < x_max:
        raise InputError(f"ground_x_m must be (min, max) with min < max, got {ground_x_m!r}")
    sole_y, top_y = _neutral_extent(body_model)
    height = top_y - sole_y
    # Fit 1.4 body heights in the view, the body centred.
    distance = 0.7 * height / math.tan(math.radians(camera_fov_deg) / 2.0)
    # View settings first: a browser that connects gets the scene in this order, and the
    # body should not flash up under meshcat's default camera first.
    _set_view(visualizer, camera_fov_deg, distance)
    visualizer[_ROOT].delete()
    visualizer[_ROOT].set_transform(_transform(ROTATION_WORLD_TO_MESHCAT))
    _draw_body(visualizer, body_model, look, skin)
    _draw_ground(visualizer, x_min, x_max)
    if forces:
        _draw_arrows(visualizer)
    return ReplayScene(
        links=_LINKS,
        link_frame_ids=tuple(body_model.frame_id(link) for link in _LINKS),
        forces=bool(forces),
        look_height_m=0.5 * height,
        camera_distance_m=distance,
        camera_fov_deg=camera_fov_deg,
        ground_x_m=(x_min, x_max),
        look=look,
    )


def compute_ground_range_m(body_model: BodyModel, trajectory: object) -> tuple[float, float]:
    """World x range of ground to draw for a trajectory [m]: the pelvis's range and 4 m more
    each way, which keeps the slab's ends out of view (the view spans ±0.7 body heights
    times the window's aspect ratio around the pelvis: 4 m is enough up to about 3:1).

    Examples:
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> compute_ground_range_m(body, ReplayTrajectory(np.zeros(1), body.neutral()[None]))
        (-4.0, 4.0)
    """
    traj = ReplayTrajectory.for_model(body_model, trajectory)
    data = body_model.create_data()
    pelvis = body_model.frame_id("pelvis")
    x = []
    for q in traj.q:
        pin.framesForwardKinematics(body_model.model, data, q)
        x.append(float(data.oMf[pelvis].translation[0]))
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

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> from humanbody.replay.html import build_static_visualizer
        >>> body = load_model(winter_subject())
        >>> scene = build_scene(build_static_visualizer(), body)
        >>> poses = compute_node_poses(body, body.create_data(), scene, body.neutral())
        >>> follow, pelvis = poses[:2]
        >>> follow[0], pelvis[0]
        ('humanbody/world', 'humanbody/world/body/pelvis')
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

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> from humanbody.replay.html import build_static_visualizer
        >>> body, vis = load_model(winter_subject()), build_static_visualizer()
        >>> draw_frame(vis, build_scene(vis, body), body, body.neutral())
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

    Keyframes are samples of the trajectory (at most ``max_fps`` per second of motion, no
    interpolation of the data); meshcat interpolates between them linearly (positions) and
    spherically (rotations). Clip time 0 is the first sample.

    Args:
        scene: The scene.
        body_model: The model of the scene.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        speed: Playback speed, 1 = real time.
        max_fps: Most keyframes per second of motion [Hz].

    Returns:
        The animation, to pass to ``visualizer.set_animation``.

    Examples:
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> from humanbody.replay.html import build_static_visualizer
        >>> body, vis = load_model(winter_subject()), build_static_visualizer()
        >>> still = ReplayTrajectory(np.array([0.0, 1.0]), np.tile(body.neutral(), (2, 1)))
        >>> vis.set_animation(build_animation(build_scene(vis, body), body, still))
    """
    traj = ReplayTrajectory.for_model(body_model, trajectory)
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
