"""The Pinocchio model: mass, kinematics against yourdfpy, dynamics identities, signs."""

import math
import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from humanbody.exceptions import InputError, ModelError
from humanbody.model.anthropometry import Subject, compute_body_segments
from humanbody.model.load import load_model
from humanbody.model.urdf import build_urdf, contact_frame_names, write_urdf

SUBJECT = Subject("female", 56.7, 1.56, name="test")
#: 20 seeded random states per identity, as Pinocchio's own unit tests loop over many.
N_STATES = 20


def _seeded(seed: int) -> np.random.Generator:
    """Seed numpy's and Pinocchio's generators (pin.randomConfiguration, pin.*.Random)."""
    np.random.seed(seed)  # noqa: NPY002 - the legacy global generator, for any code using it
    pin.seed(seed)
    return np.random.default_rng(seed)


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
    rng = _seeded(3)
    for _ in range(N_STATES):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        tau = pin.rnea(model, data, q, v, a)
        # Both O(n) recursions in double precision on a well-conditioned mass matrix.
        np.testing.assert_allclose(pin.aba(model, data, q, v, tau), a, atol=1e-9)


@pytest.mark.parametrize("seed", range(N_STATES))
def test_rnea_at_rest_is_gravity(planar, seed):
    model, data = planar.model, planar.create_data()
    _seeded(seed)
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


def test_random_configurations_are_seeded(planar):
    """The identities above are reproducible: the same seed gives the same states."""
    model = planar.model
    _seeded(5)
    first = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    _seeded(5)
    again = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    np.testing.assert_array_equal(first, again)


# --- physically impossible inertials are refused ------------------------------------------


def _edited_urdf(tmp_path, link: str, tag: str, key: str, value: str):
    """The subject's URDF with one attribute of one link's inertial replaced."""
    root = ElementTree.fromstring(build_urdf(SUBJECT))
    element = root.find(f"./link[@name='{link}']/inertial/{tag}")
    assert element is not None
    element.set(key, value)
    path = tmp_path / "edited.urdf"
    path.write_text(ElementTree.tostring(root, encoding="unicode"), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("link", "tag", "key", "value", "message"),
    [
        ("right_thigh", "mass", "value", "-8.2", "mass must be > 0"),
        ("right_thigh", "mass", "value", "0", "mass must be > 0"),
        # yourdfpy (and so a parser that does not look) reads "abc" as 0 kg.
        ("pelvis", "mass", "value", "abc", "'abc' is not a number"),
        ("left_foot", "mass", "value", "nan", "must be finite"),
        ("left_foot", "mass", "value", "inf", "must be finite"),
        ("right_shank", "inertia", "ixx", "NaN", "must be finite"),
        ("right_shank", "inertia", "iyy", "-0.0036", "positive definite"),
        ("right_shank", "inertia", "ixy", "1.0", "positive definite"),
        # Positive definite, but C > A + B: no mass distribution has these moments.
        ("right_shank", "inertia", "izz", "0.05", "triangle inequality"),
    ],
)
def test_impossible_inertials_are_refused_naming_the_link(
    tmp_path, link, tag, key, value, message
):
    path = _edited_urdf(tmp_path, link, tag, key, value)
    with pytest.raises(ModelError, match=message) as raised:
        load_model(path)
    assert repr(link) in str(raised.value)


def test_missing_mass_attribute_is_refused(tmp_path):
    root = ElementTree.fromstring(build_urdf(SUBJECT))
    del root.find("./link[@name='right_foot']/inertial/mass").attrib["value"]
    path = tmp_path / "no_mass.urdf"
    path.write_text(ElementTree.tostring(root, encoding="unicode"), encoding="utf-8")
    with pytest.raises(ModelError, match=r"'right_foot'.*missing"):
        load_model(path)


def test_shipped_inertials_are_far_from_the_limits():
    """Every segment of the shipped subjects is well inside the checks: the smallest
    triangle margin (A + B − C)/C is 11 % (the shank), far above the 1e-7 tolerance."""
    from humanbody.model.load import INERTIA_RTOL
    from humanbody.model.subjects import winter_subject

    for subject in (SUBJECT, winter_subject(), Subject("male", 80.0, 1.8)):
        for upper_body in (True, False):
            root = ElementTree.fromstring(build_urdf(subject, upper_body=upper_body))
            for inertia in root.iter("inertia"):
                i = {k: float(inertia.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
                tensor = np.array(
                    [
                        [i["ixx"], i["ixy"], i["ixz"]],
                        [i["ixy"], i["iyy"], i["iyz"]],
                        [i["ixz"], i["iyz"], i["izz"]],
                    ]
                )
                a, b, c = np.linalg.eigvalsh(tensor)
                assert (a + b - c) / c > 0.1 > 1e3 * INERTIA_RTOL
                assert math.isfinite(a) and a > 0.0
