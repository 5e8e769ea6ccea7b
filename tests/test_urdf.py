"""The URDF builder: deterministic, up to date with urdf/, safe on bad input."""

from pathlib import Path

import pytest

from humanbody.cli.main import main
from humanbody.exceptions import InputError
from humanbody.model.anthropometry import Subject
from humanbody.model.load import load_model
from humanbody.model.subjects import shipped_subjects
from humanbody.model.urdf import build_urdf, unit_sphere_obj, write_urdf

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"


def test_same_input_same_bytes():
    subject = Subject("male", 80, 1.8)
    assert build_urdf(subject) == build_urdf(Subject("male", 80, 1.8))


def _numbers_and_structure(text: str):
    """(structure, numbers) of a URDF: every tag and attribute in order, numbers apart."""
    from lxml import etree

    from humanbody.model.urdf import _NUMERIC_ATTRIBUTES

    structure, numbers = [], []
    for element in etree.fromstring(text.encode("utf-8")).iter():
        for name, value in element.attrib.items():
            if name in _NUMERIC_ATTRIBUTES:
                tokens = [float(t) for t in value.split()]
                structure.append((element.tag, name, len(tokens)))
                numbers.extend(tokens)
            else:
                structure.append((element.tag, name, value))
    return structure, numbers


@pytest.mark.parametrize(("stem", "subject"), list(shipped_subjects().items()))
def test_checked_in_urdfs_are_up_to_date(stem, subject):
    import numpy as np

    fix = "python -c 'import humanbody.model.subjects as s; s.write_shipped_urdfs(\"urdf\")'"
    path = URDF_DIR / f"{stem}.urdf"
    stored, built = path.read_text(encoding="utf-8"), build_urdf(subject)
    stored_structure, stored_numbers = _numbers_and_structure(stored)
    built_structure, built_numbers = _numbers_and_structure(built)
    assert stored_structure == built_structure, f"stale {path}: run {fix}"
    # Numbers are written with 10 significant digits, so two builds of numpy/scipy whose
    # last bits differ may round a value to neighbouring 10-digit numbers: 1e-9 relative
    # (and 1e-12 absolute for angles that are zero up to rounding) is that and no more.
    np.testing.assert_allclose(
        built_numbers, stored_numbers, rtol=1e-9, atol=1e-12, err_msg=f"stale {path}: run {fix}"
    )
    assert (URDF_DIR / "meshes" / "unit_sphere.obj").read_text() == unit_sphere_obj()
    # Each shipped model loads with the subject's whole mass (10 significant digits stored).
    assert load_model(path).body_mass_kg == pytest.approx(subject.body_mass_kg, rel=1e-9)


def test_urdf_numbers_have_ten_significant_digits():
    import re

    text = build_urdf(shipped_subjects()["winter"])
    for number in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text):
        mantissa = number.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
        assert len(mantissa) <= 10, number


def test_unit_sphere_is_a_unit_sphere():
    import numpy as np

    vertices = np.array(
        [
            list(map(float, line.split()[1:]))
            for line in unit_sphere_obj().splitlines()
            if line.startswith("v ")
        ]
    )
    # Vertices are written with 9 decimals.
    np.testing.assert_allclose(np.linalg.norm(vertices, axis=1), 1.0, atol=1e-8)
    assert len(vertices) == 162  # icosahedron subdivided twice: 10·4² + 2


def test_write_refuses_and_leaves_nothing(tmp_path):
    out = tmp_path / "a.urdf"
    write_urdf(out, Subject("female", 60, 1.6))
    before = out.read_text()
    with pytest.raises(InputError, match="exists"):
        write_urdf(out, Subject("female", 70, 1.6), overwrite=False)
    assert out.read_text() == before
    with pytest.raises(InputError, match="does not exist"):
        write_urdf(tmp_path / "no" / "b.urdf", Subject("female", 60, 1.6))
    with pytest.raises(InputError, match="directory"):
        write_urdf(tmp_path, Subject("female", 60, 1.6))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.urdf", "meshes"]


def test_cli_urdf(tmp_path, capsys):
    out = tmp_path / "m.urdf"
    assert (
        main(["urdf", "--sex", "male", "--mass-kg", "80", "--height-m", "1.8", "--out", str(out)])
        == 0
    )
    assert load_model(out).body_mass_kg == pytest.approx(80.0, rel=1e-9)
    assert "right_thigh" in capsys.readouterr().out
    assert main(["urdf", "--no-upper-body", "--out", str(out), "--force"]) == 0
    assert load_model(out).body_mass_kg < 40.0
    # A user's mistake: exit 1, one line naming the field, no file written.
    bad = tmp_path / "bad.urdf"
    assert main(["urdf", "--mass-kg", "0", "--out", str(bad)]) == 1
    assert "body_mass_kg" in capsys.readouterr().err
    assert not bad.exists()
    assert main(["urdf", "--height-m", "nan", "--out", str(bad)]) == 1
    assert "height_m" in capsys.readouterr().err
    assert main(["urdf", "--out", str(out)]) == 1  # exists, no --force
    with pytest.raises(SystemExit) as usage:
        main(["urdf", "--sex", "robot"])
    assert usage.value.code == 2


def test_wahba_rotation_from_landmarks_reaches_the_model(tmp_path):
    """Landmarks of the thigh known in the pelvis's and the thigh's anatomical frames, related
    by a known rotation: the rotation solved from them and composed SCS → ACS → ACS → SCS is
    the neutral orientation that the loaded Pinocchio model carries at the hip."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    from humanbody.model.frames import compose_scs_rotation, relative_rotation_from_landmarks

    rng = np.random.default_rng(11)
    known = Rotation.from_euler("zxy", [0.12, -0.05, 0.08]).as_matrix()
    in_child = rng.normal(size=(5, 3)) * 0.1
    in_parent = in_child @ known.T + np.array([0.01, -0.09, 0.08])
    acs_to_acs = relative_rotation_from_landmarks(in_parent, in_child)
    identity = np.eye(3)
    hip = compose_scs_rotation(identity, acs_to_acs, identity)
    subject = Subject("female", 60, 1.6)
    path = tmp_path / "rotated.urdf"
    path.write_text(build_urdf(subject, joint_rotations={"right_hip": hip}))
    body = load_model(path, base="fixed", sagittal=False)
    placement = body.model.jointPlacements[body.joint_id("right_hip")]
    # Noise-free landmarks: Kabsch in double precision, then 10 significant digits in the URDF.
    np.testing.assert_allclose(placement.rotation, known, atol=1e-9)
