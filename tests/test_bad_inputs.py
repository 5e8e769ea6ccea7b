"""Bad input across the API: each case gives a HumanbodyError naming the field, the value or
what is valid. The CLI cases are in the second half: exit 1, one line, no traceback, no
file left behind. The docs table (docs/validation.md) lists them."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from humanbody.contact.params import ContactParams
from humanbody.dynamics.drives import PassiveJoint, StepTorque
from humanbody.dynamics.forward import simulate
from humanbody.exceptions import DataError, HumanbodyError, InputError, ModelError
from humanbody.io.winter_tables import load_winter
from humanbody.model.anthropometry import FootGeometry, Subject
from humanbody.model.frames import solve_wahba
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.model.urdf import build_urdf, write_urdf

DATA = Path(__file__).resolve().parents[1] / "humanbody" / "data" / "winter1990"
GOOD_CONTACT = {"K_x_N_per_m": 5e4, "K_y_N_per_m": 5e4, "D_x_Ns_per_m": 1e3, "D_y_Ns_per_m": 1e3}


@pytest.fixture(scope="module")
def body():
    return load_model(winter_subject())


def _broken_gait(tmp_path, edit):
    folder = tmp_path / "winter"
    shutil.copytree(DATA, folder)
    path = folder / "winter_A3_segment_kinematics.csv"
    path.write_text(edit(path.read_text()))
    return folder


def _simulate(body, **kwargs):
    args = {
        "q0": body.neutral(),
        "v0": np.zeros(body.model.nv),
        "duration_s": 0.01,
        "dt_s": 1e-3,
        **kwargs,
    }
    return simulate(body, **args)


def _urdf_with(folder, old: str, new: str) -> Path:
    """A 56.7 kg, 1.56 m subject's URDF with the first ``old`` replaced by ``new``."""
    text = build_urdf(Subject("female", 56.7, 1.56))
    assert old in text
    path = Path(folder) / "inputs" / "edited.urdf"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


CASES = {
    "sex unknown": (lambda b, t: Subject("robot", 60, 1.6), InputError, "sex"),
    "mass zero": (lambda b, t: Subject("female", 0, 1.6), InputError, "body_mass_kg"),
    "mass negative": (lambda b, t: Subject("female", -60, 1.6), InputError, "body_mass_kg"),
    "mass NaN": (lambda b, t: Subject("female", float("nan"), 1.6), InputError, "body_mass_kg"),
    "height implausible": (lambda b, t: Subject("male", 70, 4.0), InputError, "height_m"),
    "length negative": (
        lambda b, t: Subject("male", 70, 1.8, segment_lengths_m={"shank": -0.4}),
        InputError,
        "shank",
    ),
    "length missing": (
        lambda b, t: Subject("male", 70, 1.8, segment_lengths_m={"thigh": None}),
        InputError,
        "thigh",
    ),
    "unknown segment": (
        lambda b, t: Subject("male", 70, 1.8, segment_lengths_m={"wing": 0.4}),
        InputError,
        "wing",
    ),
    "foot inverted": (lambda b, t: FootGeometry(0.06, 0.05, 0.2, 0.1), InputError, "ball"),
    "bsip unknown": (lambda b, t: Subject("male", 70, 1.8, bsip="x"), InputError, "bsip"),
    "urdf missing": (lambda b, t: load_model(t / "none.urdf"), ModelError, "does not exist"),
    "urdf malformed": (
        lambda b, t: load_model(_write(t / "bad.urdf", "<robot><link")),
        ModelError,
        "malformed",
    ),
    "urdf without a link": (
        lambda b, t: load_model(_write(t / "nolink.urdf", _without_link())),
        ModelError,
        "right_foot|right_ankle",
    ),
    "base unknown": (lambda b, t: load_model(winter_subject(), base="wheels"), InputError, "base"),
    "joint rotation not a rotation": (
        lambda b, t: build_urdf(winter_subject(), joint_rotations={"right_hip": np.ones((3, 3))}),
        InputError,
        "right_hip",
    ),
    "urdf into a missing folder": (
        lambda b, t: write_urdf(t / "no" / "x.urdf", winter_subject()),
        InputError,
        "does not exist",
    ),
    "gait column missing": (
        lambda b, t: load_winter(
            _broken_gait(t, lambda s: s.replace("foot_theta_deg", "foot_angle"))
        ),
        DataError,
        "foot_theta_deg",
    ),
    "gait NaN": (
        lambda b, t: load_winter(_broken_gait(t, lambda s: s.replace(",85.6,", ",nan,", 1))),
        DataError,
        "foot_theta_deg",
    ),
    "gait wrong length": (
        lambda b, t: load_winter(_broken_gait(t, lambda s: "\n".join(s.splitlines()[:50]))),
        DataError,
        "rows|frames",
    ),
    "gait radians where degrees": (
        lambda b, t: load_winter(_broken_gait(t, _degrees_to_radians)),
        DataError,
        "thigh",
    ),
    "stiffness negative": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "K_y_N_per_m": -1}),
        InputError,
        "K_y_N_per_m",
    ),
    "damping NaN": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "D_x_Ns_per_m": np.nan}),
        InputError,
        "D_x_Ns_per_m",
    ),
    "stiffness a bool": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "K_y_N_per_m": True}),
        InputError,
        "K_y_N_per_m",
    ),
    "stiffness 1e12": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "K_y_N_per_m": 1e12}),
        InputError,
        "within 0.1 mm",
    ),
    "stiffness zero": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "K_y_N_per_m": 0}),
        InputError,
        "K_y_N_per_m",
    ),
    "damping negative": (
        lambda b, t: ContactParams(**{**GOOD_CONTACT, "D_y_Ns_per_m": -1.0}),
        InputError,
        "D_y_Ns_per_m",
    ),
    "subject implausible BMI": (lambda b, t: Subject("male", 500, 0.5), InputError, "BMI"),
    "subject mass a bool": (lambda b, t: Subject("male", True, 1.7), InputError, "body_mass_kg"),
    "URDF mass not a number": (
        lambda b, t: load_model(_urdf_with(t, '<mass value="8.2782"/>', '<mass value="abc"/>')),
        ModelError,
        "right_thigh",
    ),
    "URDF mass negative": (
        lambda b, t: load_model(_urdf_with(t, '<mass value="8.2782"/>', '<mass value="-8"/>')),
        ModelError,
        "mass must be > 0",
    ),
    "friction negative": (
        lambda b, t: ContactParams(**GOOD_CONTACT, friction_coefficient=-1),
        InputError,
        "friction_coefficient",
    ),
    "passive stiffness negative": (
        lambda b, t: PassiveJoint(-1.0, 0.0, 0.0),
        InputError,
        "stiffness",
    ),
    "step times not increasing": (
        lambda b, t: StepTorque([0.1, 0.0], [1.0, 2.0]),
        InputError,
        "times_s",
    ),
    "dt zero": (lambda b, t: _simulate(b, dt_s=0.0), InputError, "dt_s"),
    "dt negative": (lambda b, t: _simulate(b, dt_s=-1e-3), InputError, "dt_s"),
    "duration zero": (lambda b, t: _simulate(b, duration_s=0.0), InputError, "duration_s"),
    "integrator unknown": (
        lambda b, t: _simulate(b, integrator="euler"),
        InputError,
        "integrator",
    ),
    "initial state NaN": (lambda b, t: _simulate(b, q0=b.neutral() * np.nan), InputError, "q0"),
    "initial state wrong size": (lambda b, t: _simulate(b, v0=np.zeros(3)), InputError, "v0"),
    "drive on unknown joint": (
        lambda b, t: _simulate(b, drives={"tail": PassiveJoint(1.0, 0.0, 0.0)}),
        InputError,
        "tail",
    ),
    "dt diverges": (
        lambda b, t: _simulate(
            b,
            q0=_standing(b),
            duration_s=0.2,
            dt_s=5e-3,
            contact=ContactParams(**{**GOOD_CONTACT, "K_y_N_per_m": 5e6}),
        ),
        HumanbodyError,
        r"t = .* s",
    ),
    "wahba one vector": (
        lambda b, t: solve_wahba([[1, 0, 0]], [[0, 1, 0]]),
        InputError,
        "vectors",
    ),
}


def _write(path, text):
    path = path.parent / "inputs" / path.name
    path.parent.mkdir(exist_ok=True)
    path.write_text(text)
    return path


def _without_link():
    return build_urdf(winter_subject()).replace('"right_foot"', '"right_hoof"')


def _degrees_to_radians(text):
    lines = text.splitlines()
    header = lines[0].split(",")
    column = header.index("thigh_theta_deg")
    out = [lines[0]]
    for line in lines[1:]:
        cells = line.split(",")
        cells[column] = f"{np.radians(float(cells[column])):.4f}"
        out.append(",".join(cells))
    return "\n".join(out) + "\n"


def _standing(body):
    q = body.neutral()
    q[1] = 0.85
    return q


def test_at_least_thirty_cases():
    assert len(CASES) >= 30


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input(name, body, tmp_path):
    call, error, pattern = CASES[name]
    before = set(tmp_path.rglob("*"))
    with pytest.raises(error, match=pattern):
        call(body, tmp_path)
    created = {p for p in set(tmp_path.rglob("*")) - before if p.is_file()}
    # Nothing half-written: the only new files are the broken inputs the case made itself.
    inputs = (tmp_path / "winter", tmp_path / "inputs")
    assert all(p.parent in inputs for p in created), created


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "humanbody", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


CLI_CASES = {
    "negative mass": (["urdf", "--mass-kg", "-1", "--out", "x.urdf"], "body_mass_kg"),
    "height out of range": (["urdf", "--height-m", "9", "--out", "x.urdf"], "height_m"),
    "implausible subject": (
        ["urdf", "--mass-kg", "500", "--height-m", "0.5", "--out", "x.urdf"],
        "BMI",
    ),
    "output folder missing": (["urdf", "--out", "nowhere/x.urdf"], "does not exist"),
    "replay port out of range": (["replay", "--serve", "--port", "70000"], "port"),
    "replay into a missing folder": (["replay", "--html", "nowhere/r.html"], "does not exist"),
    "inverse csv into a missing folder": (["inverse", "--csv", "nowhere/x.csv"], "--csv"),
}


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("K_y_N_per_m", True, "K_y_N_per_m must be a number, got True"),
        ("K_y_N_per_m", 1e12, "within 0.1 mm"),
        ("D_y_Ns_per_m", -5.0, "D_y_Ns_per_m"),
        ("K_x_N_per_m", "5e4", "K_x_N_per_m must be a number"),
    ],
)
def test_cli_params_file_bad_value(tmp_path, key, value, message):
    """``inverse --params``: a JSON true, an absurd stiffness, a negative damping and a
    number written as a string are refused in one line naming the key."""
    import json

    params = {"K_x_N_per_m": 5e3, "K_y_N_per_m": 2e4, "D_x_Ns_per_m": 150.0, "D_y_Ns_per_m": 0.0}
    params[key] = value
    (tmp_path / "params.json").write_text(json.dumps({"params": params}), encoding="utf-8")
    result = _cli("inverse", "--params", "params.json", cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in result.stderr, lines


def test_cli_refuses_to_overwrite(tmp_path):
    existing = tmp_path / "walk.html"
    existing.write_text("mine")
    result = _cli("replay", "--html", str(existing), cwd=tmp_path)
    assert result.returncode == 1 and "--force" in result.stderr
    assert "Traceback" not in result.stderr and existing.read_text() == "mine"


@pytest.mark.parametrize("name", list(CLI_CASES))
def test_cli_bad_input(name, tmp_path):
    args, pattern = CLI_CASES[name]
    result = _cli(*args, cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and pattern in lines[0], result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("urdf", "--sex", "robot"), "--sex"),
        # A step out of range is refused by the argument parser, before any work.
        (("simulate", "--dt-s", "-1"), "--dt-s: must be from 1e-05 to 0.005 s"),
    ],
)
def test_cli_bad_usage_exits_2(tmp_path, args, words):
    result = _cli(*args, cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert words in result.stderr
    assert list(tmp_path.iterdir()) == []
