"""Tests of the replay's human look (humanbody.replay.skin, ``--look human``).

Without a browser: the constants taken from example-robot-data's ``human.urdf`` are those of
the installed file, and each fitted mesh lands where the model's joints and sole points
are (computed here from the model, not from the fitting code). In headless Chromium: the
segments' colours where the intended side camera (``tests/test_replay.py``'s ``project``)
shows the model's own segment mid-points, a human silhouette (a neck narrower than the
head and the chest above the pelvis), and two times that differ where the legs moved.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import browser  # tests/browser.py, on sys.path under pytest
import numpy as np
import pinocchio as pin
import pytest
from lxml import etree
from test_replay import (
    CLI,
    SIZE,
    T_EXTENDED_S,
    T_FLEXED_S,
    colour_mask,
    embedded_commands,
    grey_body_mask,
    project,
    sample_at,
    synthetic_walk,
    window_fraction,
)

import humanbody.replay.skin as skin
from humanbody.cli.replay import _LOOKS
from humanbody.exceptions import InputError, MissingDependencyError
from humanbody.model.anthropometry import Subject
from humanbody.model.load import load_model
from humanbody.model.subjects import dumas_mean_subject, winter_subject
from humanbody.model.urdf import SEGMENT_COLOURS
from humanbody.replay.html import build_static_visualizer, write_replay_html
from humanbody.replay.scene import LOOKS, build_scene
from humanbody.replay.trajectory import ReplayTrajectory

STATURE_M = 1.56
HTML_LIMIT_BYTES = 10e6


@pytest.fixture(scope="module")
def subject() -> Subject:
    return Subject("female", 56.7, STATURE_M)


@pytest.fixture(scope="module")
def body_model(subject):
    return load_model(subject)


@pytest.fixture(scope="module")
def walk(body_model) -> ReplayTrajectory:
    return synthetic_walk(body_model)


@pytest.fixture(scope="module")
def scene(body_model):
    return build_scene(
        build_static_visualizer(),
        body_model,
        forces=True,
        look="human",
        stature_m=STATURE_M,
    )


def parts_by_name(body_model, stature_m=STATURE_M) -> dict[str, skin.SkinPart]:
    return {part.name: part for part in skin.human_skin(body_model, stature_m)}


def joint_centres(body_model, q) -> dict[str, np.ndarray]:
    """World positions of the hips, knees, ankles (joint origins), the pelvis frame and
    the sole points, from Pinocchio's kinematics."""
    model = body_model.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    points = {
        name: data.oMi[body_model.joint_id(name)].translation.copy()
        for name in body_model.sagittal_joint_names
    }
    points["pelvis"] = data.oMf[body_model.frame_id("pelvis")]
    for side in ("right", "left"):
        soles = [data.oMf[f].translation for f in body_model.contact_frame_ids[side]]
        points[f"{side}_heel"], points[f"{side}_toe"] = soles[0].copy(), soles[-1].copy()
    return points


# --------------------------------------------------------------------------- no browser


def test_meshes_come_from_the_installed_package():
    folder = skin.human_description_dir()
    assert "example-robot-data" in str(folder) and folder.name == "human_description"
    assert "BSD-2-Clause" in (folder / "README.md").read_text(encoding="utf-8")
    assert "BSD-2-Clause" in skin.HUMAN_DESCRIPTION_LICENCE


def test_constants_are_those_of_the_installed_human_urdf():
    urdf = etree.parse(str(skin.human_description_dir() / "robots" / "human.urdf"))

    def numbers(text: str) -> np.ndarray:
        return np.array([float(x) for x in text.split()])

    # Every visual and joint is unrotated: the mesh axes are their link's.
    for origin in urdf.iter("origin"):
        np.testing.assert_array_equal(numbers(origin.get("rpy", "0 0 0")), 0.0)
    for visual in urdf.iter("visual"):
        mesh = visual.find("geometry/mesh")
        name = re.search(r"/(\w+)_mesh\.STL$", mesh.get("filename")).group(1)
        scale, origin = skin._URDF_VISUALS[name]
        np.testing.assert_array_equal(numbers(mesh.get("scale")), scale, err_msg=name)
        np.testing.assert_array_equal(
            np.abs(numbers(visual.find("origin").get("xyz"))), np.abs(origin), err_msg=name
        )
    joints = {j.get("name"): numbers(j.find("origin").get("xyz")) for j in urdf.iter("joint")}
    expected = {
        "right_hip_Z": skin._URDF_HIP_M,
        "right_knee_Z": (0.0, -skin._URDF_THIGH_M, 0.0),
        "left_knee_Z": (0.0, -skin._URDF_THIGH_M, 0.0),
        "right_ankle_Z": (0.0, -skin._URDF_SHANK_M, 0.0),
        "middle_lumbar_Z": (0.0, 0.0, 0.0),  # the pelvis frame is at the lumbar joint
        "middle_thoracic_Z": skin._URDF_THORAX_M,
        "middle_cervical_Z": skin._URDF_HEAD_M,
        "right_clavicle_joint_X": skin._URDF_CLAVICLE_M,
        "right_shoulder_Z": skin._URDF_SHOULDER_M,
        "left_shoulder_Z": np.multiply(skin._URDF_SHOULDER_M, (1.0, 1.0, -1.0)),
        "right_elbow_Z": skin._URDF_ELBOW_M,
        "right_wrist_Z": skin._URDF_WRIST_M,
    }
    for name, xyz in expected.items():
        np.testing.assert_allclose(joints[name], xyz, atol=1e-12, err_msg=name)
    # Z to the right, X forward: the left hip at −Z, the toes at +X of the ankle.
    assert joints["left_hip_Z"][2] < 0.0 < joints["right_hip_Z"][2]
    lo, hi = skin._bounds("foot")
    assert hi[0] > 3.0 * -lo[0]


@pytest.mark.parametrize(
    "who", [winter_subject(), dumas_mean_subject("male")], ids=["winter", "dumas-male"]
)
def test_meshes_fit_the_model_segments(who):
    body_model = load_model(who)
    parts = parts_by_name(body_model, who.height_m)
    q = body_model.neutral()
    points = joint_centres(body_model, q)
    data = body_model.create_data()
    pin.framesForwardKinematics(body_model.model, data, q)

    def world(part, local):
        return data.oMf[body_model.frame_id(part.link)].act(np.asarray(local, dtype=float))

    for side in ("right", "left"):
        # The URDF's knee and ankle, as mesh points, land on the model's knee and ankle.
        for mesh_part, urdf_link_length, top, bottom in (
            (parts[f"{side}_thigh"], skin._URDF_THIGH_M, f"{side}_hip", f"{side}_knee"),
            (parts[f"{side}_shank"], skin._URDF_SHANK_M, f"{side}_knee", f"{side}_ankle"),
        ):
            scale, origin = (np.array(v) for v in skin._URDF_VISUALS[mesh_part.mesh])
            for urdf_point, joint in ((np.zeros(3), top), ([0, -urdf_link_length, 0], bottom)):
                in_mesh = (np.asarray(urdf_point) - origin) / scale
                mapped = mesh_part.affine[:3, :3] @ in_mesh + mesh_part.affine[:3, 3]
                np.testing.assert_allclose(world(mesh_part, mapped), points[joint], atol=1e-9)
        # The foot spans the sole points, heel to toe, down to the sole.
        foot = parts[f"{side}_foot"]
        vertices = np.array([world(foot, v) for v in foot.geometry.vertices])
        assert vertices[:, 0].min() == pytest.approx(points[f"{side}_heel"][0], abs=1e-6)
        assert vertices[:, 0].max() == pytest.approx(points[f"{side}_toe"][0], abs=1e-6)
        assert vertices[:, 1].min() == pytest.approx(points[f"{side}_heel"][1], abs=1e-6)
        # Thigh and shank: the bone from joint to joint, each mesh's own vertices.
        thigh = np.array(
            [world(parts[f"{side}_thigh"], v) for v in parts[f"{side}_thigh"].geometry.vertices]
        )
        assert thigh[:, 1].max() < points[f"{side}_hip"][1]  # the mesh starts just below it
        assert thigh[:, 1].min() < points[f"{side}_knee"][1] + 0.01
    # The head's top is at the subject's height above the soles.
    head = np.array([world(parts["head"], v) for v in parts["head"].geometry.vertices])
    sole = min(points[f"{s}_heel"][1] for s in ("right", "left"))
    assert head[:, 1].max() - sole == pytest.approx(who.height_m, abs=1e-6)
    # Baked normals are unit vectors pointing out of each closed mesh.
    for part in parts.values():
        if isinstance(part.geometry, skin._BakedMesh):
            normals, vertices = part.geometry.normals, part.geometry.vertices
            np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
            outward = np.einsum("ij,ij->i", vertices - vertices.mean(axis=0), normals)
            assert (outward > 0.0).mean() > 0.8, part.name


def test_without_a_stature_the_upper_body_scales_like_the_legs(body_model):
    lumbar_m = skin._lumbar_height_m(body_model)
    human_sole_m, human_head_m = skin._human_heights_m()
    assert skin.body_scale(body_model) == pytest.approx(lumbar_m / human_sole_m)
    assert skin.body_scale(body_model, STATURE_M) == pytest.approx(
        (STATURE_M - lumbar_m) / human_head_m
    )


def test_bad_looks_are_refused(tmp_path, body_model, walk):
    with pytest.raises(InputError, match="look must be one of"):
        write_replay_html(tmp_path / "x.html", body_model, walk, look="skin")
    with pytest.raises(InputError, match="human look only"):
        write_replay_html(tmp_path / "x.html", body_model, walk, stature_m=1.6)
    with pytest.raises(InputError, match="too little for a trunk"):
        write_replay_html(tmp_path / "x.html", body_model, walk, look="human", stature_m=1.0)
    with pytest.raises(InputError, match="stature_m must be between"):
        write_replay_html(tmp_path / "x.html", body_model, walk, look="human", stature_m=9.0)
    assert not list(tmp_path.iterdir())  # refused before anything is written
    assert _LOOKS == LOOKS  # the CLI's copy, kept so that --help imports no meshcat


def test_missing_meshes_say_what_to_install(monkeypatch, tmp_path):
    import importlib.metadata

    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", not_installed)
    with pytest.raises(MissingDependencyError, match="pip install example-robot-data"):
        skin.human_description_dir()


def test_html_with_the_human_look(tmp_path, body_model, walk):
    plain = write_replay_html(tmp_path / "plain.html", body_model, walk)
    human = write_replay_html(
        tmp_path / "human.html", body_model, walk, look="human", stature_m=STATURE_M
    )
    size = human.stat().st_size
    # ~1 MB of viewer and keyframes, plus ~2 MB of meshes; well under the limit.
    assert plain.stat().st_size + 1.5e6 < size < HTML_LIMIT_BYTES
    drawn = {
        c["path"]: c
        for c in embedded_commands(human.read_text("utf-8"))
        if c["type"] == "set_object"
    }
    skin_paths = {p for p in drawn if "/skin/" in p}
    assert len(skin_paths) == len(skin.human_skin(body_model, STATURE_M)) == 23
    assert not any(p.endswith("/ellipsoid") for p in drawn)
    plain_paths = {
        c["path"] for c in embedded_commands(plain.read_text("utf-8")) if c["type"] == "set_object"
    }
    assert not any("/skin/" in p for p in plain_paths)
    assert sum(p.endswith("/ellipsoid") for p in plain_paths) == 7


def test_cli_look_human(tmp_path):
    out = tmp_path / "human.html"
    done = subprocess.run(
        [*CLI, "--html", str(out), "--look", "human"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size < HTML_LIMIT_BYTES
    paths = {c["path"] for c in embedded_commands(out.read_text("utf-8"))}
    assert "/meshcat/humanbody/world/body/right_thigh/skin/right_thigh" in paths
    assert "/meshcat/humanbody/world/body/pelvis/skin/head" in paths


# --------------------------------------------------------------------------- browser


def screenshot(path: Path, out: Path):
    return browser.screenshot(path.resolve().as_uri(), out, SIZE, virtual_time_budget_ms=1500)


def still(tmp_path, body_model, walk, t_s: float, name: str, look: str = "human"):
    k = sample_at(walk, t_s)
    extra = {"look": "human", "stature_m": STATURE_M} if look == "human" else {}
    path = write_replay_html(
        tmp_path / f"{name}.html",
        body_model,
        walk,
        autoplay=False,
        start_s=walk.time_s[k],
        **extra,
    )
    return screenshot(path, tmp_path / f"{name}.png"), walk.q[k]


def mid_points(body_model, q) -> dict[str, np.ndarray]:
    """World mid-points of the segments, from the model's joints and sole points."""
    p = joint_centres(body_model, q)
    found = {}
    for side in ("right", "left"):
        found[f"{side}_thigh"] = 0.5 * (p[f"{side}_hip"] + p[f"{side}_knee"])
        found[f"{side}_shank"] = 0.5 * (p[f"{side}_knee"] + p[f"{side}_ankle"])
        # Half-way from heel to toe, half-way up from the sole to the ankle's height.
        sole = 0.5 * (p[f"{side}_heel"] + p[f"{side}_toe"])
        found[f"{side}_foot"] = sole + np.array(
            [0.0, 0.5 * (p[f"{side}_ankle"][1] - sole[1]), 0.0]
        )
    return found


@pytest.mark.browser
def test_human_look_shows_each_leg_segment_where_the_model_has_it(
    tmp_path, body_model, walk, scene
):
    image, q = still(tmp_path, body_model, walk, T_FLEXED_S, "flexed")
    mids = mid_points(body_model, q)
    for link in ("right_thigh", "right_shank", "right_foot", "left_shank", "left_foot"):
        pixel = project(scene, q[0], mids[link])[0]
        fraction = window_fraction(colour_mask(image, SEGMENT_COLOURS[link]), pixel, half=2)
        assert fraction > 0.6, f"{link} colour missing at its projected mid-point {pixel}"


@pytest.mark.browser
def test_human_look_is_as_tall_as_the_subject_with_head_and_hands(
    tmp_path, body_model, walk, scene
):
    image, q = still(tmp_path, body_model, walk, T_FLEXED_S, "flexed")
    grey = grey_body_mask(image)
    pelvis = joint_centres(body_model, q)["pelvis"]
    assert np.allclose(pelvis.rotation, np.eye(3))  # the synthetic walk keeps it upright
    # The lumbar joint's height above the soles, standing (from the model's kinematics).
    standing = joint_centres(body_model, body_model.neutral())
    lumbar_m = standing["pelvis"].translation[1] - standing["right_heel"][1]
    # The silhouette's top is the head's, at the subject's stature above the soles.
    top = pelvis.act(np.array([0.0, STATURE_M - lumbar_m, 0.0]))
    top_row = project(scene, q[0], top)[0][1]
    assert abs(np.argwhere(grey.any(axis=1))[0, 0] - top_row) < 3
    # The head, seen from the side, is about a head deep (0.16 m here) at its centre:
    # 0.1175 m below the top in human.urdf (its mesh spans 0.023-0.2585 m above the neck
    # joint), scaled.
    g = skin.body_scale(body_model, STATURE_M)
    head = pelvis.act(np.array([0.0, STATURE_M - lumbar_m - 0.1175 * g, 0.0]))
    row = int(np.rint(project(scene, q[0], head)[0][1]))
    metres_per_px = (
        scene.camera_distance_m * 2.0 * np.tan(np.radians(scene.camera_fov_deg) / 2.0) / SIZE[1]
    )
    assert 0.12 < grey[row].sum() * metres_per_px < 0.22
    # The right hand hangs at the thigh: human.urdf's hand centre, 0.309 m below the lumbar
    # joint and 0.21 m to the right (nearer the camera), scaled.
    hand = pelvis.act(g * np.array([0.0174, -0.309, 0.21]))
    assert window_fraction(grey, project(scene, q[0], hand)[0], half=2) > 0.6


@pytest.mark.browser
def test_human_look_frames_differ_where_the_legs_moved(tmp_path, body_model, walk, scene):
    walk = ReplayTrajectory(walk.time_s, walk.q)  # no arrow over the feet
    (image0, q0), (image1, q1) = (
        still(tmp_path, body_model, walk, t, name)
        for name, t in (("flexed", T_FLEXED_S), ("extended", T_EXTENDED_S))
    )
    for link in ("right_shank", "right_foot"):
        masks = [colour_mask(image, SEGMENT_COLOURS[link]) for image in (image0, image1)]
        here = project(scene, q0[0], mid_points(body_model, q0)[link])[0]
        there = project(scene, q1[0], mid_points(body_model, q1)[link])[0]
        assert np.linalg.norm(here - there) > 25  # the test is meaningful: it moved
        assert (
            window_fraction(masks[0], here, 2) > 0.6 and window_fraction(masks[1], here, 2) < 0.2
        )
        assert (
            window_fraction(masks[1], there, 2) > 0.6 and window_fraction(masks[0], there, 2) < 0.2
        )


@pytest.mark.browser
def test_human_look_renders_the_same_without_network(tmp_path, body_model, walk):
    k = sample_at(walk, T_FLEXED_S)
    path = write_replay_html(
        tmp_path / "offline.html",
        body_model,
        walk,
        autoplay=False,
        start_s=walk.time_s[k],
        look="human",
        stature_m=STATURE_M,
    )
    online = screenshot(path, tmp_path / "online.png")
    offline = browser.screenshot(
        path.resolve().as_uri(), tmp_path / "offline.png", SIZE, 1500, offline=True
    )
    assert (np.abs(online.astype(int) - offline.astype(int)).sum(axis=2) > 30).mean() < 1e-3
    assert grey_body_mask(offline).sum() > 2000  # the meshes are there, not just the ground
