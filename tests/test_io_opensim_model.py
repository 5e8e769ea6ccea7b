"""OpenSim models posed with the ``opensim`` package (landmarks, segment inertials) and
OpenSim's own inverse dynamics run from Python.

The expected numbers come from independent paths, not from stored results: the .osim XML
read with ``xml.etree``, OpenSim's joint functions evaluated on their own, rotation
matrices written out by hand, the parallel-axis theorem in numpy.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from opensim_peer import require_opensim

import humanbody
from humanbody.exceptions import DataError, InputError, MissingDependencyError, ModelError
from humanbody.io.opensim_model import (
    LANDMARK_NAMES,
    SEGMENT_NAMES,
    compute_osim_inertials,
    compute_osim_poses,
    read_osim_info,
)
from humanbody.io.opensim_tool import run_opensim_inverse_dynamics

DATA = Path(humanbody.__file__).resolve().parent / "data" / "opensim_subject01_walk1"
MODEL = DATA / "subject01_simbody.osim"
IK = DATA / "subject01_walk1_ik.mot"
SETUP = DATA / "subject01_Setup_InverseDynamics.xml"
STORED_ID = DATA / "inverse_dynamics.sto"


# ---------------------------------------------------------------------------------------
# Independent readers (numpy and xml.etree only)
# ---------------------------------------------------------------------------------------


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Labels (time included) and rows of an OpenSim .mot/.sto text file."""
    lines = path.read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    return lines[end + 1].split(), np.loadtxt(lines[end + 2 :], ndmin=2)


def xml_root() -> ET.Element:
    return ET.parse(MODEL).getroot()


def numbers(text: str | None) -> np.ndarray:
    return np.array([float(x) for x in (text or "").split()])


def xml_joint(name: str) -> ET.Element:
    return next(j for j in xml_root().iter("CustomJoint") if j.get("name") == name)


def xml_offset(joint: ET.Element, frame: str) -> tuple[str, np.ndarray, np.ndarray]:
    """(parent body path, translation, orientation) of one of a joint's offset frames."""
    element = next(f for f in joint.find("frames") if f.get("name") == frame)
    return (
        element.findtext("socket_parent"),
        numbers(element.findtext("translation")),
        numbers(element.findtext("orientation")),
    )


def xml_parent_offset(joint_name: str) -> np.ndarray:
    """Translation of the joint's parent frame in its parent body [m]."""
    joint = xml_joint(joint_name)
    return xml_offset(joint, joint.findtext("socket_parent_frame").strip())[1]


def xml_bodies() -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """Body -> (mass, mass centre in body, inertia about the mass centre in body axes)."""
    out = {}
    for body in xml_root().iter("Body"):
        inertia = body.find("inertia")
        if inertia is not None:
            xx, yy, zz, xy, xz, yz = numbers(inertia.text)
        else:  # the older format: six separate elements
            xx, yy, zz, xy, xz, yz = (
                float(body.findtext(f"inertia_{k}")) for k in ("xx", "yy", "zz", "xy", "xz", "yz")
            )
        tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out[body.get("name")] = (
            float(body.findtext("mass")),
            numbers(body.findtext("mass_center")),
            tensor,
        )
    return out


def translational_coordinates() -> set[str]:
    """Coordinates that drive only translation axes (a knee angle that also moves the knee
    centre along a spline still drives a rotation, so it is rotational)."""
    driving: dict[str, set[str]] = {"rotation": set(), "translation": set()}
    for axis in xml_root().iter("TransformAxis"):
        kind = "rotation" if axis.get("name", "").startswith("rotation") else "translation"
        driving[kind].update((axis.findtext("coordinates") or "").split())
    return driving["translation"] - driving["rotation"]


@pytest.fixture(scope="module")
def trial():
    """(coordinate names, values in OpenSim's internal units) of the 73 IK frames."""
    require_opensim()
    labels, rows = read_table(IK)
    names = labels[1:]
    values = rows[:, 1:].copy()
    translational = translational_coordinates()
    rotational = [name not in translational for name in names]
    values[:, rotational] = np.radians(values[:, rotational])  # the file says inDegrees=yes
    return names, values


@pytest.fixture(scope="module")
def trial_poses(trial):
    names, values = trial
    start = time.perf_counter()
    poses = compute_osim_poses(MODEL, names, values)
    return poses, time.perf_counter() - start


def distance(poses, a: str, b: str) -> np.ndarray:
    landmarks = poses.landmarks_in_ground_m
    return np.linalg.norm(landmarks[a] - landmarks[b], axis=1)


# ---------------------------------------------------------------------------------------
# Model facts
# ---------------------------------------------------------------------------------------


def test_info_matches_the_xml():
    require_opensim()
    info = read_osim_info(MODEL)
    bodies = xml_bodies()
    assert info.bodies == tuple(bodies)
    # A sum of 12 masses: a few ulps of 72.6 kg.
    assert info.body_mass_kg == pytest.approx(sum(m for m, _, _ in bodies.values()), rel=1e-12)
    assert info.body_mass_kg == pytest.approx(72.6, rel=1e-9)  # the README's total mass
    coordinates = tuple(c.get("name") for c in xml_root().iter("Coordinate"))
    assert info.coordinates == coordinates
    translational = translational_coordinates()
    assert translational == {"pelvis_tx", "pelvis_ty", "pelvis_tz"}
    assert info.rotational == tuple(c for c in coordinates if c not in translational)


# ---------------------------------------------------------------------------------------
# Landmarks
# ---------------------------------------------------------------------------------------


def test_hip_centres_at_zero_pose_equal_pelvis_position_plus_xml_offset():
    opensim = require_opensim()
    assert opensim is not None
    info = read_osim_info(MODEL)
    rng = np.random.default_rng(20240611)
    translations = rng.uniform([-1.0, 0.5, -0.5], [1.0, 1.5, 0.5], size=(5, 3))
    values = np.zeros((5, len(info.coordinates)))
    columns = [info.coordinates.index(c) for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    values[:, columns] = translations
    poses = compute_osim_poses(MODEL, info.coordinates, values)

    # The ground-pelvis joint has zero offsets, so the pelvis origin is (tx, ty, tz).
    ground_pelvis = xml_joint("ground_pelvis")
    for frame in ("ground_offset", "pelvis_offset"):
        _, translation, orientation = xml_offset(ground_pelvis, frame)
        assert not translation.any() and not orientation.any()
    # Sums of a few metres-sized numbers: rounding stays below 1e-15 m; 1e-12 m is margin.
    np.testing.assert_allclose(
        poses.landmarks_in_ground_m["pelvis_origin"], translations, rtol=0, atol=1e-12
    )
    for side, s in (("right", "r"), ("left", "l")):
        joint = xml_joint(f"hip_{s}")
        parent, offset, orientation = xml_offset(joint, joint.findtext("socket_parent_frame"))
        assert parent == "/bodyset/pelvis" and not orientation.any()
        # The hip's translation axes are constant zeros (no coordinate drives them).
        for axis in joint.iter("TransformAxis"):
            if axis.get("name").startswith("translation"):
                assert not (axis.findtext("coordinates") or "").strip()
                assert float(axis.find(".//Constant").findtext("value")) == 0.0
        np.testing.assert_allclose(
            poses.landmarks_in_ground_m[f"{side}_hip"],
            translations + offset,
            rtol=0,
            atol=1e-12,  # same sum as above
        )
    # With no rotation the pelvis axes are ground's.
    np.testing.assert_allclose(
        poses.pelvis_rotation_in_ground, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-15
    )


def test_knee_centre_follows_the_knees_angle_dependent_translation(trial, trial_poses):
    opensim = require_opensim()
    names, values = trial
    poses, _ = trial_poses
    model = opensim.Model(str(MODEL))
    for side, s in (("right", "r"), ("left", "l")):
        hip_to_knee = distance(poses, f"{side}_hip", f"{side}_knee")
        # The knee joint's own translation functions, evaluated on their own: the knee
        # centre sits at (f_x(θ), f_y(θ), 0) in the femur frame, so |hip→knee| must equal
        # their norm frame by frame (the femur_*_offset has zero translation: checked).
        joint = opensim.CustomJoint.safeDownCast(model.getJointSet().get(f"knee_{s}"))
        transform = joint.getSpatialTransform()
        f_x, f_y, f_z = (transform.getTransformAxis(k).getFunction() for k in (3, 4, 5))
        angles = values[:, names.index(f"knee_angle_{s}")]
        expected = np.array(
            [
                math.hypot(
                    f_x.calcValue(opensim.Vector(1, a)), f_y.calcValue(opensim.Vector(1, a))
                )
                for a in angles
            ]
        )
        assert all(f_z.calcValue(opensim.Vector(1, a)) == 0.0 for a in angles)
        assert not xml_parent_offset(f"knee_{s}").any()
        # Rounding of a 0.46 m distance through a few transforms: below 1e-15 m.
        np.testing.assert_allclose(hip_to_knee, expected, rtol=0, atol=1e-12)
        # Measured: 454.0-468.2 mm (right), 454.2-468.1 mm (left) for knee angles of
        # -70°..+1°. A knee centre taken as a fixed femur point would give a spread of 0;
        # the spline's y knots span 31 mm (scaled) over its whole ±120° range.
        spread = hip_to_knee.max() - hip_to_knee.min()
        assert 0.010 < spread < 0.031


def test_rigid_distances_over_the_trial(trial, trial_poses):
    names, values = trial
    poses, _ = trial_poses
    for side, s in (("right", "r"), ("left", "l")):
        # Knee centre (tibia origin) and ankle centre (talus origin's parent offset) are
        # both fixed in the tibia: |knee→ankle| is the ankle's parent offset. Rounding of
        # 0.4 m numbers: 1e-12 m is margin.
        knee_to_ankle = distance(poses, f"{side}_knee", f"{side}_ankle")
        offset = np.linalg.norm(xml_parent_offset(f"ankle_{s}"))
        np.testing.assert_allclose(knee_to_ankle, offset, rtol=0, atol=1e-12)
        # Heel and toe-tip markers are both on the calcaneus: rigid to rounding.
        heel_to_toe = distance(poses, f"{side}_heel", f"{side}_toe")
        assert np.ptp(heel_to_toe) < 1e-12

        # Ankle→heel and ankle→toe cross the subtalar joint. In this IK result the subtalar
        # angle moves by only ~2.6e-7 rad, so the distances can change by at most
        # lever × Δθ (lever < 0.3 m, the foot's length) ...
        subtalar = values[:, names.index(f"subtalar_angle_{s}")]
        bound = 0.3 * np.ptp(subtalar)
        for landmark in ("heel", "toe"):
            assert np.ptp(distance(poses, f"{side}_ankle", f"{side}_{landmark}")) <= bound

    # ... and with the subtalar and mtp angles held at their means the foot is one rigid
    # body below the ankle: constant to rounding (1e-9 m, as a rigid body should be).
    frozen = values.copy()
    for name in ("subtalar_angle_r", "subtalar_angle_l", "mtp_angle_r", "mtp_angle_l"):
        frozen[:, names.index(name)] = values[:, names.index(name)].mean()
    rigid = compute_osim_poses(MODEL, names, frozen)
    for side in ("right", "left"):
        for landmark in ("heel", "toe", "mtp"):
            assert np.ptp(distance(rigid, f"{side}_ankle", f"{side}_{landmark}")) < 1e-9


def test_poses_cover_every_frame_and_are_read_only(trial_poses):
    # The posing time is measured by `humanbody bench --trial-only`, not asserted here.
    poses, _ = trial_poses
    assert poses.n_frames == 73
    assert set(poses.landmarks_in_ground_m) == set(LANDMARK_NAMES)
    with pytest.raises(ValueError):
        poses.landmarks_in_ground_m["right_knee"][0, 0] = 1.0
    with pytest.raises(ValueError):
        poses.pelvis_rotation_in_ground[0, 0, 0] = 1.0
    assert poses.landmark_sources["right_heel"] == "marker R.Heel on calcn_r"
    assert poses.landmark_sources["left_toe"] == "marker L.Toe.Tip on calcn_l"
    assert "knee_r" in poses.landmark_sources["right_knee"]


def test_pelvis_tilt_rotates_the_pelvis_about_plus_z():
    require_opensim()
    rng = np.random.default_rng(7)
    angles = rng.uniform(-math.pi, math.pi, size=20)
    poses = compute_osim_poses(MODEL, ["pelvis_tilt"], angles[:, None])
    c, s = np.cos(angles), np.sin(angles)
    expected = np.zeros((20, 3, 3))
    expected[:, 0, 0], expected[:, 0, 1] = c, -s
    expected[:, 1, 0], expected[:, 1, 1] = s, c
    expected[:, 2, 2] = 1.0
    # sin/cos and one 3×3 product: rounding at 1e-16; 1e-12 is margin.
    np.testing.assert_allclose(poses.pelvis_rotation_in_ground, expected, rtol=0, atol=1e-12)
    # Coordinates not listed keep their defaults: pelvis_ty = 1.015 m.
    origin = poses.landmarks_in_ground_m["pelvis_origin"]
    np.testing.assert_allclose(origin, np.broadcast_to([0.0, 1.015, 0.0], (20, 3)), atol=1e-12)


def test_landmarks_move_with_the_expected_signs():
    require_opensim()

    def pose(name: str, value: float):
        return compute_osim_poses(MODEL, [name], np.array([[0.0], [value]]))

    landmarks = pose("hip_flexion_r", 0.3).landmarks_in_ground_m
    assert landmarks["right_knee"][1, 0] > landmarks["right_knee"][0, 0] + 0.1  # forward
    np.testing.assert_allclose(landmarks["left_knee"][1], landmarks["left_knee"][0], atol=1e-15)

    landmarks = pose("knee_angle_r", -0.5).landmarks_in_ground_m  # flexion
    shank = landmarks["right_ankle"] - landmarks["right_knee"]
    assert shank[1, 0] < shank[0, 0] - 0.1  # the ankle goes behind the knee

    landmarks = pose("ankle_angle_r", 0.3).landmarks_in_ground_m  # dorsiflexion
    assert landmarks["right_toe"][1, 1] > landmarks["right_toe"][0, 1] + 0.03  # toe up
    assert landmarks["right_heel"][1, 1] < landmarks["right_heel"][0, 1]  # heel down


def test_fallbacks_without_markers_are_body_points():
    opensim = require_opensim()
    poses = compute_osim_poses(
        MODEL,
        ["pelvis_tx"],
        np.zeros((1, 1)),
        marker_names={"right_heel": None, "right_toe": None},
    )
    landmarks = poses.landmarks_in_ground_m
    assert "origin of body calcn_r" in poses.landmark_sources["right_heel"]
    assert "centre of mass of body toes_r" in poses.landmark_sources["right_toe"]
    # At the zero pose every body frame is parallel to ground (all offset orientations and
    # default angles are zero), so the calcn origin is the ankle centre plus the subtalar
    # joint's parent offset in the talus, and the toes' mass centre is the MTP centre plus
    # the toes' <mass_center>. Sums of decimetre numbers: 1e-12 m is margin.
    assert all(not numbers(o.text).any() for o in xml_root().iter("orientation"))
    np.testing.assert_allclose(
        landmarks["right_heel"][0],
        landmarks["right_ankle"][0] + xml_parent_offset("subtalar_r"),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        landmarks["right_toe"][0],
        landmarks["right_mtp"][0] + xml_bodies()["toes_r"][1],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        landmarks["right_mtp"][0],
        landmarks["right_heel"][0] + xml_parent_offset("mtp_r"),
        atol=1e-12,
    )
    # The left side kept its markers.
    assert poses.landmark_sources["left_heel"] == "marker L.Heel on calcn_l"
    # An opensim.Model is accepted too, and copied rather than changed.
    model = opensim.Model(str(MODEL))
    same = compute_osim_poses(model, ["pelvis_tx"], np.zeros((1, 1)))
    np.testing.assert_array_equal(same.landmarks_in_ground_m["left_toe"], landmarks["left_toe"])


def test_body_names_map_another_models_bodies(tmp_path):
    require_opensim()
    renamed = tmp_path / "renamed.osim"
    # Rename the right tibia everywhere (body, its offset frames and every path to it).
    renamed.write_text(MODEL.read_text().replace("tibia_r", "shank_bone_r"))
    values = np.array([[0.2, -0.6], [0.0, -0.1]])
    names = ["hip_flexion_r", "knee_angle_r"]
    original = compute_osim_poses(MODEL, names, values)
    mapped = compute_osim_poses(renamed, names, values, body_names={"tibia_r": "shank_bone_r"})
    for name in LANDMARK_NAMES:
        np.testing.assert_array_equal(
            mapped.landmarks_in_ground_m[name], original.landmarks_in_ground_m[name]
        )
    assert "shank_bone_r" in mapped.landmark_sources["right_knee"]
    inertials = compute_osim_inertials(renamed, body_names={"tibia_r": "shank_bone_r"})
    assert inertials.segments["right_shank"].bodies == ("shank_bone_r",)


def test_pose_errors(tmp_path):
    require_opensim()
    garbage = tmp_path / "not_a_model.osim"
    garbage.write_bytes(b"\x00\x01 this is not an OpenSim model \xff")
    with pytest.raises(ModelError, match=r"not_a_model\.osim"):
        compute_osim_poses(garbage, ["pelvis_tx"], np.zeros((1, 1)))
    with pytest.raises(ModelError, match=r"not_a_model\.osim"):
        read_osim_info(garbage)
    with pytest.raises(ModelError, match="does not exist"):
        read_osim_info(tmp_path / "missing.osim")
    with pytest.raises(ModelError, match=r"knee_flexion_r.*pelvis_tilt"):
        compute_osim_poses(MODEL, ["knee_flexion_r"], np.zeros((1, 1)))
    with pytest.raises(InputError, match="shape"):
        compute_osim_poses(MODEL, ["pelvis_tx", "pelvis_ty"], np.zeros((4, 3)))
    with pytest.raises(InputError, match="shape"):
        compute_osim_poses(MODEL, ["pelvis_tx"], np.zeros(4))
    with pytest.raises(InputError, match="finite"):
        compute_osim_poses(MODEL, ["pelvis_tx"], np.full((1, 1), np.nan))
    with pytest.raises(InputError, match="more than once"):
        compute_osim_poses(MODEL, ["pelvis_tx", "pelvis_tx"], np.zeros((1, 2)))
    with pytest.raises(InputError, match="sequence"):
        compute_osim_poses(MODEL, "pelvis_tx", np.zeros((1, 1)))
    with pytest.raises(InputError, match="path"):
        compute_osim_poses(42, ["pelvis_tx"], np.zeros((1, 1)))
    with pytest.raises(ModelError, match=r"subject01_simbody.osim.*'shin_r'.*tibia_r"):
        compute_osim_poses(
            MODEL, ["pelvis_tx"], np.zeros((1, 1)), body_names={"tibia_r": "shin_r"}
        )
    with pytest.raises(InputError, match="roles"):
        compute_osim_poses(MODEL, ["pelvis_tx"], np.zeros((1, 1)), body_names={"shin": "tibia_r"})
    with pytest.raises(ModelError, match=r"RHEE.*R.Heel"):
        compute_osim_poses(
            MODEL, ["pelvis_tx"], np.zeros((1, 1)), marker_names={"right_heel": "RHEE"}
        )
    with pytest.raises(ModelError, match="not to a body of the right foot"):
        compute_osim_poses(
            MODEL, ["pelvis_tx"], np.zeros((1, 1)), marker_names={"right_heel": "R.Knee.Lat"}
        )


# ---------------------------------------------------------------------------------------
# Segment inertials
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def inertials():
    require_opensim()
    return compute_osim_inertials(MODEL)


def test_segment_masses_sum_to_the_model_mass(inertials):
    assert set(inertials.segments) == set(SEGMENT_NAMES)
    total = sum(segment.mass_kg for segment in inertials.segments.values())
    # Sums of 12 masses in two orders: a few ulps; 1e-9 relative is generous.
    assert total == pytest.approx(72.6, rel=1e-9)
    assert inertials.body_mass_kg == pytest.approx(72.6, rel=1e-9)
    assert inertials.segments["pelvis_and_upper_body"].bodies == ("pelvis", "torso")
    assert inertials.segments["right_foot"].bodies == ("talus_r", "calcn_r", "toes_r")
    assert inertials.segments["left_thigh"].bodies == ("femur_l",)


def test_foot_inertia_equals_a_numpy_parallel_axis_sum_from_the_xml(inertials):
    bodies = xml_bodies()
    # At the default pose every body frame is parallel to ground: all offset-frame
    # orientations are zero and every rotational coordinate defaults to 0.
    assert all(not numbers(o.text).any() for o in xml_root().iter("orientation"))
    translational = translational_coordinates()
    for coordinate in xml_root().iter("Coordinate"):
        if coordinate.get("name") not in translational:
            assert float(coordinate.findtext("default_value")) == 0.0
    for side, s in (("right", "r"), ("left", "l")):
        # Body origins relative to the talus origin (the ankle centre), from the XML offsets.
        origins = {
            f"talus_{s}": np.zeros(3),
            f"calcn_{s}": xml_parent_offset(f"subtalar_{s}"),
        }
        origins[f"toes_{s}"] = origins[f"calcn_{s}"] + xml_parent_offset(f"mtp_{s}")
        masses = np.array([bodies[b][0] for b in origins])
        coms = np.array([origins[b] + bodies[b][1] for b in origins])
        com = masses @ coms / masses.sum()
        inertia = np.zeros((3, 3))
        for body, m, c in zip(origins, masses, coms, strict=True):
            d = c - com
            inertia += bodies[body][2] + m * (d @ d * np.eye(3) - np.outer(d, d))
        segment = inertials.segments[f"{side}_foot"]
        ankle = inertials.landmarks_in_ground_m[f"{side}_ankle"]
        # Sums and products of numbers below 1 kg·m²: rounding near 1e-17; 1e-10 is margin.
        np.testing.assert_allclose(
            segment.inertia_about_com_in_ground_kg_m2, inertia, rtol=0, atol=1e-10
        )
        assert segment.mass_kg == pytest.approx(masses.sum(), rel=1e-12)
        np.testing.assert_allclose(segment.com_in_ground_m - ankle, com, rtol=0, atol=1e-12)
        # Single bodies keep their own tensor at the default pose.
        np.testing.assert_allclose(
            inertials.segments[f"{side}_thigh"].inertia_about_com_in_ground_kg_m2,
            bodies[f"femur_{s}"][2],
            rtol=0,
            atol=1e-15,
        )


def test_every_inertia_is_physical(inertials):
    for segment in inertials.segments.values():
        tensor = segment.inertia_about_com_in_ground_kg_m2
        np.testing.assert_array_equal(tensor, tensor.T)
        moments = np.linalg.eigvalsh(tensor)
        assert moments.min() > 0.0, segment.name
        # Triangle inequality of principal moments (strict for real bodies).
        assert moments[0] + moments[1] > moments[2], segment.name
        with pytest.raises(ValueError):
            segment.com_in_ground_m[0] = 0.0


def test_inertials_landmarks_are_the_default_pose(inertials):
    default = compute_osim_poses(MODEL, ["pelvis_ty"], np.array([[1.015]]))
    for name in LANDMARK_NAMES:
        np.testing.assert_allclose(
            inertials.landmarks_in_ground_m[name],
            default.landmarks_in_ground_m[name][0],
            rtol=0,
            atol=1e-15,  # the same computation at the same pose (1.015 parsed the same)
        )


# ---------------------------------------------------------------------------------------
# OpenSim's inverse dynamics
# ---------------------------------------------------------------------------------------


def snapshot(folder: Path) -> dict[str, str]:
    """File name -> sha256 of every file in ``folder``. ``opensim.log`` is only noted as
    present: other processes run OpenSim with this folder as their working directory."""
    out = {}
    for path in sorted(folder.iterdir()):
        if path.name == "opensim.log":
            out[path.name] = "present"
        elif path.is_file():
            out[path.name] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.fixture(scope="module")
def opensim_id(tmp_path_factory):
    require_opensim()
    before = snapshot(DATA)
    cwd = tmp_path_factory.mktemp("cwd")
    temp_root = tmp_path_factory.mktemp("tempdir")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(cwd)  # relative paths must not depend on the working directory
        patch.setattr(tempfile, "tempdir", str(temp_root))
        result = run_opensim_inverse_dynamics(SETUP)
    return result, before, snapshot(DATA), cwd, temp_root


def test_opensim_inverse_dynamics_output(opensim_id):
    result, before, after, cwd, temp_root = opensim_id
    assert result.n_frames == 73
    assert result.values.shape == (73, len(result.labels))
    for joint in ("hip_flexion", "knee_angle", "ankle_angle"):
        for s in ("r", "l"):
            assert result.column(f"{joint}_{s}_moment").shape == (73,)
    # The setup's time range 0.4-1.6 s at 60 Hz (OpenSim writes times 2.4e-7 s early).
    assert result.time_s[0] == pytest.approx(0.4, abs=1e-6)
    assert result.time_s[-1] == pytest.approx(1.6, abs=1e-6)
    assert result.wall_s > 0.0
    assert result.sto_path is None
    with pytest.raises(InputError, match="hip_flexion_r_moment"):
        result.column("hip_flexion_r")
    # Nothing written next to the setup, into the working directory or left in temp.
    assert after == before
    assert list(cwd.iterdir()) == []
    assert list(temp_root.iterdir()) == []


def test_opensim_inverse_dynamics_agrees_with_the_stored_older_run(opensim_id):
    """A sanity check against the repository's stored output (an older OpenSim)."""
    result = opensim_id[0]
    labels, rows = read_table(STORED_ID)
    np.testing.assert_allclose(result.time_s, rows[:, 0], atol=1e-7)  # both printed to 1e-8
    # Measured r: hip_flexion 0.9997 / 0.9983, knee_angle_r 0.9988, ankle_angle 0.99999 /
    # 0.9999. knee_angle_l is the exception at r = 0.971: the stored file's left knee
    # moment is 11-16 N·m higher through left swing; OpenSim 4.6 run the usual way, in the
    # setup's own folder, gives exactly our numbers (next test), so the offset is in the
    # stored file. 0.998 is the agreement the brief asked for; 0.96 keeps the left knee
    # honest without pretending it reaches that.
    thresholds = {
        "hip_flexion_r_moment": 0.998,
        "hip_flexion_l_moment": 0.998,
        "knee_angle_r_moment": 0.998,
        "knee_angle_l_moment": 0.96,
        "ankle_angle_r_moment": 0.998,
        "ankle_angle_l_moment": 0.998,
    }
    for label, threshold in thresholds.items():
        stored = rows[:, labels.index(label)]
        r = np.corrcoef(result.column(label), stored)[0, 1]
        assert r >= threshold, (label, r)


def test_same_numbers_as_opensim_run_in_the_setup_folder(opensim_id, tmp_path, monkeypatch):
    """OpenSim resolves the setup's relative paths against the working directory; run it
    the usual way (in a copy of the folder, as cwd) and compare."""
    opensim = require_opensim()
    result = opensim_id[0]
    for path in DATA.iterdir():
        if path.name.startswith("subject01_"):
            shutil.copy(path, tmp_path / path.name)
    monkeypatch.chdir(tmp_path)
    opensim.Logger.removeFileSink()
    tool = opensim.InverseDynamicsTool(SETUP.name)
    tool.setResultsDir("out")
    assert tool.run()
    labels, rows = read_table(tmp_path / "out" / "inverse_dynamics.sto")
    assert tuple(labels[1:]) == result.labels
    # Same program, same inputs, same 8-decimal text output: identical.
    np.testing.assert_array_equal(result.values, rows[:, 1:])


def test_work_dir_keeps_the_output_and_bad_setups_fail(tmp_path):
    require_opensim()
    kept = run_opensim_inverse_dynamics(SETUP, work_dir=tmp_path)
    assert kept.sto_path is not None and Path(kept.sto_path).parent == tmp_path.resolve()
    assert Path(kept.sto_path).is_file()
    with pytest.raises(InputError, match="own folder"):
        run_opensim_inverse_dynamics(SETUP, work_dir=DATA)
    with pytest.raises(InputError, match="does not exist"):
        run_opensim_inverse_dynamics(tmp_path / "missing.xml")
    garbage = tmp_path / "garbage.xml"
    garbage.write_text("not xml at all")
    with pytest.raises(DataError, match=r"garbage\.xml"):
        run_opensim_inverse_dynamics(garbage)
    broken = tmp_path / "setup_without_model.xml"
    broken.write_text(SETUP.read_text().replace("subject01_simbody.osim", "nowhere.osim"))
    with pytest.raises(ModelError, match=r"nowhere\.osim"):
        run_opensim_inverse_dynamics(broken)


# ---------------------------------------------------------------------------------------
# Without opensim
# ---------------------------------------------------------------------------------------


def test_missing_opensim_raises_missing_dependency_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "opensim", None)  # makes `import opensim` fail
    hint = r"needs the `opensim` package: pip install 'humanbody\[opensim\]'"
    with pytest.raises(MissingDependencyError, match=hint):
        read_osim_info(MODEL)
    with pytest.raises(MissingDependencyError, match="compute_osim_poses " + hint):
        compute_osim_poses(MODEL, ["pelvis_tx"], np.zeros((1, 1)))
    with pytest.raises(MissingDependencyError, match=hint):
        compute_osim_inertials(MODEL)
    with pytest.raises(MissingDependencyError, match=hint):
        run_opensim_inverse_dynamics(SETUP)


def test_importing_humanbody_does_not_import_opensim():
    code = (
        "import sys, humanbody, humanbody.io.opensim_model, humanbody.io.opensim_tool; "
        "print('opensim' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "False"
