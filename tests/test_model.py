"""The Pinocchio model: mass, kinematics against yourdfpy, dynamics identities, signs."""

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from humanbody.anthropometry import Subject, compute_body_segments
from humanbody.exceptions import InputError, ModelError
from humanbody.model import load_model
from humanbody.urdf import build_urdf, contact_frame_names, write_urdf

SUBJECT = Subject("female", 56.7, 1.56, name="test")


@pytest.fixture(scope="module")
def planar():
    return load_model(SUBJECT)


@pytest.mark.parametrize("base", ["planar", "free-flyer", "fixed"])
@pytest.mark.parametrize("upper_body", [True, False])
def test_total_mass(base, upper_body):
    body = load_model(SUBJECT, base=base, upper_body=upper_body)
    expected = compute_body_segments(SUBJECT, upper_body=upper_body).total_mass_kg
    if upper_body:
        assert expected == pytest.approx(SUBJECT.body_mass_kg, rel=1e-12)
    # The URDF stores 10 significant digits: 1e-9 relative is above that rounding.
    assert body.body_mass_kg == pytest.approx(expected, rel=1e-9)


def test_link_inertias_equal_the_tables():
    body = load_model(SUBJECT, base="fixed", sagittal=False)
    segments = compute_body_segments(SUBJECT)
    for name, seg in segments.segments.items():
        # The link's own inertia is on the joint just above it (the last axis of its joint).
        frame = body.model.frames[body.frame_id(name)]
        inertia = body.model.inertias[frame.parentJoint]
        # The URDF stores 10 significant digits: half a unit of the 10th is 5e-10 relative.
        assert inertia.mass == pytest.approx(seg.mass_kg, rel=5e-10)
        np.testing.assert_allclose(inertia.lever, seg.com_m, rtol=5e-10, atol=1e-13)
        np.testing.assert_allclose(inertia.inertia, seg.inertia_kg_m2, rtol=5e-10, atol=1e-14)


def _urdf_fk(urdf, names_to_values, link):
    urdf.update_cfg(names_to_values)
    return urdf.get_transform(link, "pelvis")


def test_kinematics_agree_with_yourdfpy(tmp_path):
    """Every link and contact frame, 50 seeded random configurations, pelvis fixed."""
    path = write_urdf(tmp_path / "body.urdf", SUBJECT)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=True, build_collision_scene_graph=False)
    # The ellipsoid mesh was found and scaled: the thigh's visual is a real mesh.
    assert len(urdf.scene.geometry) == 7
    body = load_model(path, base="fixed", sagittal=False)
    model, data = body.model, body.create_data()
    rng = np.random.default_rng(7)
    frames = [f.name for f in model.frames if f.name in urdf.link_map and f.name != "pelvis"]
    assert set(contact_frame_names("right")) <= set(frames)
    for _ in range(50):
        q = rng.uniform(-1.0, 1.0, model.nq)
        pin.framesForwardKinematics(model, data, q)
        cfg = {model.names[j]: q[model.joints[j].idx_q] for j in range(1, model.njoints)}
        urdf.update_cfg(cfg)
        for name in frames:
            expected = urdf.get_transform(name, "pelvis")
            placement = data.oMf[model.getFrameId(name)]
            # Two implementations in double precision of a chain of < 10 transforms.
            np.testing.assert_allclose(placement.translation, expected[:3, 3], atol=1e-9)
            np.testing.assert_allclose(placement.rotation, expected[:3, :3], atol=1e-9)


@pytest.mark.parametrize("base", ["planar", "free-flyer"])
def test_aba_inverts_rnea(base):
    body = load_model(SUBJECT, base=base)
    model, data = body.model, body.create_data()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        tau = pin.rnea(model, data, q, v, a)
        # Both O(n) recursions in double precision on a well-conditioned mass matrix.
        np.testing.assert_allclose(pin.aba(model, data, q, v, tau), a, atol=1e-9)


def test_rnea_at_rest_is_gravity(planar):
    model, data = planar.model, planar.create_data()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    zero = np.zeros(model.nv)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    np.testing.assert_allclose(pin.rnea(model, data, q, zero, zero), gravity, atol=1e-10)
    # The planar base carries the whole weight along world −Y: expressed in the pelvis frame.
    theta = np.arctan2(q[3], q[2])
    weight = planar.body_mass_kg * 9.81
    expected_world = np.array([0.0, weight])
    rotation = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    np.testing.assert_allclose(gravity[:2], rotation.T @ expected_world, rtol=1e-10)


def test_hanging_leg_gravity_torque():
    """A leg hanging from a fixed hip: τ_hip = m g d sin θ about the hip (d to the leg CoM)."""
    body = load_model(SUBJECT, base="fixed", sagittal=True)
    model, data = body.model, body.create_data()
    segments = compute_body_segments(SUBJECT)
    hip = body.q_index("right_hip")
    q = pin.neutral(model)
    pin.centerOfMass(model, data, q)
    # CoM of the right leg (thigh, shank, foot) in the thigh frame at the neutral pose.
    legs = [segments.segments[f"right_{s}"] for s in ("thigh", "shank", "foot")]
    offsets = [np.zeros(3), np.array([0, -SUBJECT.segment_length_m("thigh"), 0])]
    offsets.append(offsets[1] + np.array([0, -SUBJECT.segment_length_m("shank"), 0]))
    mass = sum(s.mass_kg for s in legs)
    com = sum(s.mass_kg * (o + s.com_m) for s, o in zip(legs, offsets, strict=True)) / mass
    phase = np.arctan2(com[0], -com[1])  # the leg CoM sits slightly off the thigh axis
    distance = np.hypot(com[0], com[1])
    for theta in np.radians([-20.0, 10.0, 35.0, 80.0]):
        q[hip] = theta
        tau = pin.computeGeneralizedGravity(model, data, q)
        # Gravity pulls the leg back down: restoring torque −m g d sin(θ + phase), as the
        # joint torque that holds it is +m g d sin(θ + phase).
        expected = mass * 9.81 * distance * np.sin(theta + phase)
        assert tau[body.v_index("right_hip")] == pytest.approx(expected, rel=1e-9)


def _position(body, data, q, frame):
    pin.framesForwardKinematics(body.model, data, q)
    return data.oMf[body.frame_id(frame)].translation.copy()


@pytest.mark.parametrize("side", ["right", "left"])
def test_sign_conventions(planar, side):
    data = planar.create_data()
    q0 = planar.neutral()
    small = np.radians(10.0)

    def moved(joint, angle, frame):
        q = q0.copy()
        q[planar.q_index(f"{side}_{joint}")] = angle
        return _position(planar, data, q, frame) - _position(planar, data, q0, frame)

    # Positive hip flexion (+q) moves the knee forward.
    assert moved("hip", small, f"{side}_shank")[0] > 0.01
    # Positive knee flexion (−q) moves the ankle backward.
    assert moved("knee", -small, f"{side}_foot")[0] < -0.01
    # Positive dorsiflexion (+q) lifts the toe.
    assert moved("ankle", small, f"{side}_sole_3_toe")[1] > 0.01


def test_world_frame_and_gravity(planar):
    assert planar.model.gravity.linear == pytest.approx([0.0, -9.81, 0.0])
    data = planar.create_data()
    q = planar.neutral()
    heel = _position(planar, data, q, "right_sole_0_heel")
    toe = _position(planar, data, q, "right_sole_3_toe")
    # Standing neutral: the feet are below the pelvis, the toe ahead of the heel, right is +Z.
    assert heel[1] < -0.5 and toe[0] > heel[0] and heel[2] > 0


def test_missing_and_malformed_urdf(tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        load_model(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="malformed"):
        load_model(bad)
    partial = tmp_path / "partial.urdf"
    text = build_urdf(SUBJECT).replace('link name="right_sole_3_toe"', 'link name="r3"')
    partial.write_text(text.replace('child link="right_sole_3_toe"', 'child link="r3"'))
    with pytest.raises(ModelError, match="right_sole_3_toe"):
        load_model(partial)
    with pytest.raises(InputError, match="base"):
        load_model(SUBJECT, base="floating")
