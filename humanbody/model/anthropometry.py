"""Body segment inertial parameters from Dumas, Chèze & Verriest (2007).

Source: R. Dumas, L. Chèze, J.-P. Verriest (2007), "Adjustments to McConville et al. and
Young et al. body segment inertial parameters", *J. Biomech.* 40:543–553, tables 2 and 3,
as shipped in ``humanbody/data/dumas2007/`` (provenance in ``humanbody/data/README.md``).

Conventions, fixed once for the package:

* Every value is given in the segment coordinate system (SCS) of Dumas: X anterior,
  Y superior (from the distal towards the proximal joint centre), Z to the right, origin at
  the proximal joint centre (pelvis: the lumbar joint centre L5/S1). The tables are for the
  right side; a left segment is the mirror image through the sagittal (XY) plane: its
  ``com_z`` and its xz and yz tensor entries change sign.
* The inertia tensor about the centre of mass is
  ``I = m L² [[rxx², rxy², rxz²], [rxy², ryy², ryz²], [rxz², ryz², rzz²]]`` where a radius
  printed as imaginary (``0.34j``) contributes a *negative* square. We read these signed
  squares as the **entries of the inertia matrix** (so the off-diagonal entry is
  −∫xy dm, the negative of the product of inertia), which is also the meaning of URDF's
  ``ixy``, ``ixz``, ``iyz`` and of Pinocchio's ``Inertia``. Every tensor built this way is
  checked to be symmetric positive definite and to satisfy the triangle inequality of
  principal moments (``tests/test_anthropometry.py``).
* Male leg (shank) mass: 0.048 of body mass. The shipped table says 0.045; every other
  source says 0.048 and only 0.048 makes the male fractions sum to about 1.
* Foot: the *corrected* foot of Dumas (as in Dumas & Wojtusch 2018, "Estimation of the body
  segment inertial parameters for the rigid body biomechanical models used in motion
  analysis", Handbook of Human Motion), normalised by the distance from the ankle joint
  centre to the midpoint of the first and fifth metatarsal heads. We use it because that
  length is the one that markers give (ankle → MT5 in Winter's data), and the 2007 foot's
  own normalising length cannot be measured from them. Its mean length is the 2007 mean
  divided by the ratio between the corrected and the 2007 coefficients (the coefficients
  scale as 1/L).

Segment lengths are either measured (``Subject.segment_lengths_m``) or the tables' mean
lengths scaled by stature, ``L = L_mean · height / reference_height``, with the reference
statures of the source samples given in
[`REFERENCE_HEIGHT_M`][humanbody.model.anthropometry.REFERENCE_HEIGHT_M] (the sample means of
McConville et al. 1980 and Young et al. 1983 as usually quoted: 1.77 m and 1.61 m).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from types import MappingProxyType

import numpy as np

from .._validate import finite_array, float_in_range, one_of, positive_float
from ..exceptions import InputError

__all__ = [
    "BSIP_TABLES",
    "LOWER_SEGMENTS",
    "REFERENCE_HEIGHT_M",
    "UPPER_SEGMENTS",
    "WINTER_LEG_BSIP",
    "BodySegments",
    "Ellipsoid",
    "FootGeometry",
    "SegmentInertia",
    "Subject",
    "compute_body_segments",
    "compute_segment_inertia",
    "equivalent_ellipsoid",
    "load_dumas_table",
    "mirror_to_left",
]

SEXES = ("female", "male")

LOWER_SEGMENTS = ("pelvis", "thigh", "shank", "foot")
"""Segments of the legged model, in the tables' names → the package's names."""
UPPER_SEGMENTS = ("head_neck", "thorax", "arm", "forearm", "hand")
"""Segments of the upper body lumped onto the pelvis."""

_TABLE_NAMES = {
    "pelvis": "Pelvis",
    "thigh": "Thigh",
    "shank": "Leg",
    "foot": "Foot",
    "head_neck": "HeadNeck",
    "thorax": "Thorax",
    "arm": "Arm",
    "forearm": "Forearm",
    "hand": "Hand",
}

REFERENCE_HEIGHT_M = MappingProxyType({"male": 1.77, "female": 1.61})
"""Mean statures [m] of the samples behind the tables (McConville et al. 1980, 31 men; Young et al.
1983, 46 women), used to scale the mean segment lengths by stature."""

SHOULDER_BELOW_C7_FRAC = 0.17
"""Glenohumeral joint centre relative to the C7/T1 joint centre, as fractions of the thorax length:
0.17 L below and 0.38 L lateral. An assumption of this package (the tables give no shoulder
position); it puts the shoulders about 8 cm below C7 and 18 cm to the side for the mean man."""
SHOULDER_LATERAL_FRAC = 0.38

HIP_LATERAL_FRAC_OF_ASIS = 0.36
"""Hip joint centres lie 0.36 of the inter-ASIS width to each side of the pelvis midline (Bell,
Pedersen & Brand 1990, J. Biomech. 23:617–621), the width being the tables' AltPelvis mean
length scaled by stature."""


BSIP_TABLES = ("dumas2007", "winter1990", "model")
"""The body segment inertial parameter tables a subject can use."""

WINTER_LEG_BSIP = MappingProxyType(
    {
        "thigh": (0.100, 0.433, 0.323),
        "shank": (0.0465, 0.433, 0.302),
        "foot": (0.0145, 0.50, 0.475),
    }
)
"""Winter (1990), table 3.1 (after Dempster 1955): mass fraction of body mass, centre of mass from
the proximal end and sagittal radius of gyration about it, both as fractions of the segment
length (foot: ankle to the metatarsal heads)."""


@dataclass(frozen=True)
class DumasRow:
    """One segment of a Dumas table, in fractions of the segment length (right side)."""

    mass_frac: float
    com_frac: tuple[float, float, float]
    radii_signed_sq: tuple[tuple[float, float, float], ...]  # 3x3 signed squares
    mean_length_m: float


def _signed_square(text: str) -> float:
    text = text.strip()
    if text.endswith("j"):
        return -(float(text[:-1]) ** 2)
    return float(text) ** 2


@cache
def load_dumas_table(sex: str) -> Mapping[str, DumasRow]:
    """The Dumas (2007) table for one sex, keyed by the package's segment names.

    Args:
        sex: ``"female"`` or ``"male"``.

    Returns:
        A read-only mapping segment name → [`DumasRow`][humanbody.model.anthropometry.DumasRow];
        the foot is the corrected foot (see the module docstring) and the male shank mass is 0.048.
    """
    sex = one_of("sex", sex, SEXES)
    base = resources.files("humanbody") / "data" / "dumas2007"
    with (base / f"dumas2007_{sex}.csv").open(encoding="utf-8") as handle:
        rows_2007 = {row["segment"]: row for row in csv.DictReader(handle)}
    with (base / f"dumas_corrected_{sex}.csv").open(encoding="utf-8") as handle:
        corrected = {row["humod_variable"]: row for row in csv.DictReader(handle)}
    table: dict[str, DumasRow] = {}
    for name, table_name in _TABLE_NAMES.items():
        row = rows_2007[table_name]
        d = {k: _signed_square(row[f"r_{k}_frac_of_length_verbatim"]) for k in ("xy", "xz", "yz")}
        diag = [float(row[f"r_{k}_frac_of_length"]) ** 2 for k in ("xx", "yy", "zz")]
        mass = float(row["mass_frac_of_body_mass"])
        com = tuple(float(row[f"com_{k}_frac_of_length"]) for k in "xyz")
        mean_length = float(row["mean_segment_length_m"])
        if name == "shank" and sex == "male":
            mass = 0.048  # see the module docstring
        if name == "foot":
            foot = corrected["foot_R"]
            com_new = tuple(float(foot[f"com_{k}_frac_of_length"]) for k in "xyz")
            # Coefficients scale as 1/L: the corrected length is the 2007 one / ratio.
            mean_length *= com[0] / com_new[0]
            com = com_new
            diag = [float(foot[f"r_{k}_frac_of_length"]) ** 2 for k in ("xx", "yy", "zz")]
            d = {}
            for k in ("xy", "xz", "yz"):
                r = float(foot[f"r_{k}_signed"])
                d[k] = math.copysign(r * r, r)
            mass = float(foot["mass_frac_of_body_mass"])
        radii = (
            (diag[0], d["xy"], d["xz"]),
            (d["xy"], diag[1], d["yz"]),
            (d["xz"], d["yz"], diag[2]),
        )
        table[name] = DumasRow(mass, com, radii, mean_length)  # type: ignore[arg-type]
    # The inter-ASIS width, used for the hip joint centres.
    alt = rows_2007["AltPelvis"]
    table["asis_width"] = DumasRow(
        0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3, float(alt["mean_segment_length_m"])
    )
    return MappingProxyType(table)


@dataclass(frozen=True)
class FootGeometry:
    """Where the sole lies in the foot SCS (X along the sole, Y up, origin at the ankle).

    Attributes:
        ankle_height_m: Height of the ankle joint centre above the sole line [m].
        heel_behind_ankle_m: Distance from the ankle back to the heel contact [m].
        ball_ahead_of_ankle_m: Distance from the ankle forward to the metatarsal heads [m].
        toe_ahead_of_ankle_m: Distance from the ankle forward to the toe tip [m].
    """

    ankle_height_m: float
    heel_behind_ankle_m: float
    ball_ahead_of_ankle_m: float
    toe_ahead_of_ankle_m: float

    def __post_init__(self) -> None:
        for name in (
            "ankle_height_m",
            "heel_behind_ankle_m",
            "ball_ahead_of_ankle_m",
            "toe_ahead_of_ankle_m",
        ):
            object.__setattr__(
                self, name, positive_float(f"foot.{name}", getattr(self, name), "m")
            )
        if not self.ball_ahead_of_ankle_m < self.toe_ahead_of_ankle_m:
            raise InputError(
                "foot.ball_ahead_of_ankle_m must be smaller than foot.toe_ahead_of_ankle_m,"
                f" got {self.ball_ahead_of_ankle_m} and {self.toe_ahead_of_ankle_m}"
            )

    @classmethod
    def from_height(cls, height_m: float) -> FootGeometry:
        """Default foot from stature: foot length 0.152 H and ankle height 0.039 H
        (Drillis & Contini 1966, as drawn in Winter 2009, fig. 4.1); the ankle stands above
        the point 25 % of the foot length from the heel and the metatarsal heads 72 % (an
        assumption of this package)."""
        foot_length = 0.152 * height_m
        heel = 0.25 * foot_length
        return cls(
            ankle_height_m=0.039 * height_m,
            heel_behind_ankle_m=heel,
            ball_ahead_of_ankle_m=0.72 * foot_length - heel,
            toe_ahead_of_ankle_m=foot_length - heel,
        )

    def sole_points_m(self) -> np.ndarray:
        """The 4 contact points in the foot SCS, heel to toe: heel, midfoot (halfway from
        heel to ball), ball (metatarsal heads), toe tip. Shape (4, 3) [m]."""
        y = -self.ankle_height_m
        heel, ball = -self.heel_behind_ankle_m, self.ball_ahead_of_ankle_m
        xs = (heel, 0.5 * (heel + ball), ball, self.toe_ahead_of_ankle_m)
        return np.array([[x, y, 0.0] for x in xs])


@dataclass(frozen=True)
class Subject:
    """A person to model.

    Attributes:
        sex: ``"female"`` or ``"male"``: which Dumas table is used.
        body_mass_kg: Whole-body mass [kg], 1 to 500; plausible 10 to 300 (see
            ``check_plausible``).
        height_m: Stature [m], 0.5 to 2.5; scales every segment length not measured.
        segment_lengths_m: Measured lengths [m] by segment name (``pelvis``, ``thigh``,
            ``shank``, ``foot``, ``head_neck``, ``thorax``, ``arm``, ``forearm``, ``hand``),
            as the tables define them (joint centre to joint centre; foot: ankle joint
            centre to the midpoint of the metatarsal heads). Missing ones are scaled.
        foot: Sole geometry; default
            [`FootGeometry.from_height`][humanbody.model.anthropometry.FootGeometry.from_height].
        name: A label used in file names and reports.
        bsip: ``"dumas2007"`` (default) or ``"winter1990"``: the legs' (thigh, shank, foot)
            masses, centres of mass and sagittal radii of gyration from Winter's table
            (Dempster's data as Winter 1990, table 3.1, gives them), to compare with
            Winter's own link-segment moments; see
            [`WINTER_LEG_BSIP`][humanbody.model.anthropometry.WINTER_LEG_BSIP]; or
            ``"model"``: the legs' inertials given in ``leg_inertias`` (e.g. an OpenSim
            model's own,
            [`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]), the
            pelvis and upper body still Dumas'.
        check_plausible: Refuse a body outside the plausible ranges (default): body mass
            10 to 300 kg (a child starts walking at about 10 kg, one year old; 300 kg is
            beyond all but a few recorded adults) and BMI = mass / stature² 12 to 60 kg/m²
            (12 is below the 1st percentile of children's growth charts and at the limit of
            survival in anorexia; 60 is beyond class III obesity, ≥ 40). The Dumas tables
            were measured on adults of ordinary build, so a body outside these ranges is far
            more likely a unit mistake (pounds, centimetres) than a person. ``False``
            accepts any mass in 1 to 500 kg and stature in 0.5 to 2.5 m.
        leg_inertias: With ``bsip="model"``: ``"thigh"``, ``"shank"``, ``"foot"`` → the
            right side's [`SegmentInertia`][humanbody.model.anthropometry.SegmentInertia] in its
            SCS (the left is its mirror).
    """

    sex: str
    body_mass_kg: float
    height_m: float
    segment_lengths_m: Mapping[str, float] | None = None
    foot: FootGeometry | None = None
    name: str = "subject"
    bsip: str = "dumas2007"
    check_plausible: bool = True
    leg_inertias: Mapping[str, SegmentInertia] | None = None

    def __post_init__(self) -> None:
        one_of("sex", self.sex, SEXES)
        object.__setattr__(
            self,
            "body_mass_kg",
            float_in_range("body_mass_kg", self.body_mass_kg, 1.0, 500.0, "kg"),
        )
        object.__setattr__(
            self, "height_m", float_in_range("height_m", self.height_m, 0.5, 2.5, "m")
        )
        if not isinstance(self.check_plausible, bool | np.bool_):
            raise InputError(
                f"check_plausible must be True or False, got {self.check_plausible!r}"
            )
        object.__setattr__(self, "check_plausible", bool(self.check_plausible))
        if self.check_plausible:
            _check_plausible_body(self.body_mass_kg, self.height_m)
        lengths = dict(self.segment_lengths_m or {})
        valid = (*LOWER_SEGMENTS, *UPPER_SEGMENTS)
        for key, value in lengths.items():
            if key not in valid:
                raise InputError(
                    f"segment_lengths_m has an unknown segment {key!r}; valid: {', '.join(valid)}"
                )
            if value is None:
                raise InputError(
                    f"segment_lengths_m[{key!r}] is missing (None); give a length > 0 m"
                )
            lengths[key] = positive_float(f"segment_lengths_m[{key!r}]", value, "m")
        object.__setattr__(self, "segment_lengths_m", MappingProxyType(lengths))
        if self.foot is None:
            object.__setattr__(self, "foot", FootGeometry.from_height(self.height_m))
        elif not isinstance(self.foot, FootGeometry):
            raise InputError(f"foot must be a FootGeometry, got {type(self.foot).__name__}")
        one_of("bsip", self.bsip, BSIP_TABLES)
        _check_leg_inertias(self.bsip, self.leg_inertias, self.body_mass_kg)
        if self.leg_inertias is not None:
            object.__setattr__(self, "leg_inertias", MappingProxyType(dict(self.leg_inertias)))
        if not str(self.name).replace("_", "").replace("-", "").isalnum():
            raise InputError(f"name must be letters, digits, '_' or '-', got {self.name!r}")

    def segment_length_m(self, segment: str) -> float:
        """Length of one segment [m]: measured if given, else the mean scaled by stature."""
        one_of("segment", segment, (*LOWER_SEGMENTS, *UPPER_SEGMENTS, "asis_width"))
        if segment in self.segment_lengths_m:  # type: ignore[operator]
            return float(self.segment_lengths_m[segment])  # type: ignore[index]
        row = load_dumas_table(self.sex)[segment]
        return row.mean_length_m * self.height_m / REFERENCE_HEIGHT_M[self.sex]


PLAUSIBLE_BODY_MASS_KG = (10.0, 300.0)
"""Plausible whole-body mass [kg] and body-mass index [kg/m²] of a
[`Subject`][humanbody.model.anthropometry.Subject]."""
PLAUSIBLE_BMI_KG_M2 = (12.0, 60.0)


def _check_plausible_body(mass_kg: float, height_m: float) -> None:
    """Refuse a body mass or BMI outside the plausible ranges
    ([`Subject`][humanbody.model.anthropometry.Subject])."""
    bmi = mass_kg / height_m**2
    problems = []
    low, high = PLAUSIBLE_BMI_KG_M2
    if not low <= bmi <= high:
        problems.append(
            f"BMI {bmi:.3g} kg/m² (body_mass_kg {mass_kg:g} / height_m {height_m:g}²) is"
            f" outside {low:g} to {high:g} kg/m²"
        )
    low, high = PLAUSIBLE_BODY_MASS_KG
    if not low <= mass_kg <= high:
        problems.append(f"body_mass_kg {mass_kg:g} is outside {low:g} to {high:g} kg")
    if problems:
        raise InputError(
            f"implausible subject: {'; '.join(problems)} (a unit mistake? pass"
            " check_plausible=False to accept it)"
        )


@dataclass(frozen=True)
class SegmentInertia:
    """Mass, centre of mass and inertia of one rigid body, in its SCS.

    Attributes:
        name: Segment name (``pelvis``, ``right_thigh``, ...).
        mass_kg: Mass [kg].
        com_m: Centre of mass in the SCS [m], shape (3,).
        inertia_kg_m2: Inertia tensor about the centre of mass, SCS axes [kg·m²], (3, 3).
        length_m: The segment length that scaled the table [m] (0 for lumped bodies).
    """

    name: str
    mass_kg: float
    com_m: np.ndarray
    inertia_kg_m2: np.ndarray
    length_m: float = 0.0

    def __post_init__(self) -> None:
        positive_float(f"{self.name}.mass_kg", self.mass_kg, "kg")
        com = finite_array(f"{self.name}.com_m", self.com_m, (3,)).copy()
        inertia = finite_array(f"{self.name}.inertia_kg_m2", self.inertia_kg_m2, (3, 3)).copy()
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * max(1.0, abs(inertia).max())):
            raise InputError(f"{self.name}.inertia_kg_m2 must be symmetric")
        com.flags.writeable = False
        inertia.flags.writeable = False
        object.__setattr__(self, "com_m", com)
        object.__setattr__(self, "inertia_kg_m2", inertia)

    def principal_moments_kg_m2(self) -> np.ndarray:
        """Principal moments of inertia about the CoM, ascending [kg·m²]."""
        return np.linalg.eigvalsh(self.inertia_kg_m2)


def mirror_to_left(segment: SegmentInertia, name: str) -> SegmentInertia:
    """The left-side twin of a right-side segment: mirror through the sagittal plane."""
    mirror = np.diag([1.0, 1.0, -1.0])
    return SegmentInertia(
        name=name,
        mass_kg=segment.mass_kg,
        com_m=mirror @ segment.com_m,
        inertia_kg_m2=mirror @ segment.inertia_kg_m2 @ mirror,
        length_m=segment.length_m,
    )


MODEL_LEG_SEGMENTS = ("thigh", "shank", "foot")
"""The segments a ``bsip="model"`` subject gives (right side, in its SCS)."""


def _check_leg_inertias(bsip: str, leg_inertias: object, body_mass_kg: float) -> None:
    if bsip != "model":
        if leg_inertias is not None:
            raise InputError("leg_inertias is used only with bsip='model'; pass bsip='model'")
        return
    if not isinstance(leg_inertias, Mapping) or set(leg_inertias) != set(MODEL_LEG_SEGMENTS):
        raise InputError(
            f"bsip='model' needs leg_inertias with the keys {MODEL_LEG_SEGMENTS} (right side,"
            f" each a SegmentInertia in its SCS), got {leg_inertias!r}"
        )
    legs = 0.0
    for key, value in leg_inertias.items():
        if not isinstance(value, SegmentInertia):
            raise InputError(f"leg_inertias[{key!r}] must be a SegmentInertia")
        positive_float(f"leg_inertias[{key!r}].mass_kg", value.mass_kg, "kg")
        moments = np.linalg.eigvalsh(0.5 * (value.inertia_kg_m2 + value.inertia_kg_m2.T))
        # Principal moments of a real body: positive, each at most the sum of the others.
        if moments.min() <= 0.0 or moments.max() > moments.sum() - moments.max() + 1e-12:
            raise InputError(
                f"leg_inertias[{key!r}].inertia_kg_m2 is not a rigid body's (principal moments"
                f" {moments.tolist()} must be > 0 and satisfy the triangle inequality)"
            )
        legs += 2.0 * value.mass_kg
    if legs >= body_mass_kg:
        raise InputError(
            f"leg_inertias weigh {legs:g} kg for both legs, not less than the body mass"
            f" {body_mass_kg:g} kg"
        )


def compute_segment_inertia(
    subject: Subject, segment: str, name: str | None = None
) -> SegmentInertia:
    """The right-side inertial parameters of one Dumas segment for a subject.

    Args:
        subject: The person.
        segment: One of [`LOWER_SEGMENTS`][humanbody.model.anthropometry.LOWER_SEGMENTS] or
            [`UPPER_SEGMENTS`][humanbody.model.anthropometry.UPPER_SEGMENTS].
        name: Name given to the result; default ``segment``.

    Returns:
        Mass ``m = f_m · M``, CoM ``c = f_c · L`` and ``I = m L² R`` with ``R`` the signed
        squared radii of gyration (see the module docstring).
    """
    one_of("segment", segment, (*LOWER_SEGMENTS, *UPPER_SEGMENTS))
    row = load_dumas_table(subject.sex)[segment]
    length = subject.segment_length_m(segment)
    if subject.bsip == "model" and segment in MODEL_LEG_SEGMENTS:
        given = subject.leg_inertias[segment]  # type: ignore[index]
        return SegmentInertia(
            name or segment, given.mass_kg, given.com_m, given.inertia_kg_m2, length
        )
    if subject.bsip == "winter1990" and segment in WINTER_LEG_BSIP:
        return _winter_segment(subject, segment, row, length, name or segment)
    mass = row.mass_frac * subject.body_mass_kg
    return SegmentInertia(
        name=name or segment,
        mass_kg=mass,
        com_m=np.array(row.com_frac) * length,
        inertia_kg_m2=mass * length**2 * np.array(row.radii_signed_sq),
        length_m=length,
    )


def _winter_segment(
    subject: Subject, segment: str, row: DumasRow, length: float, name: str
) -> SegmentInertia:
    """A leg segment from Winter's table: the CoM on the segment line, the sagittal (and
    the other transverse) radius of gyration Winter's, the longitudinal one Dumas'
    (Winter's table has none)."""
    mass_frac, com_frac, radius = WINTER_LEG_BSIP[segment]
    mass = mass_frac * subject.body_mass_kg
    transverse = mass * (radius * length) ** 2
    if segment == "foot":
        foot = subject.foot
        line = np.array([foot.ball_ahead_of_ankle_m, -foot.ankle_height_m, 0.0])
        com = com_frac * length * line / np.linalg.norm(line)
        inertia = np.diag([mass * row.radii_signed_sq[0][0] * length**2, transverse, transverse])
    else:
        com = np.array([0.0, -com_frac * length, 0.0])
        inertia = np.diag([transverse, mass * row.radii_signed_sq[1][1] * length**2, transverse])
    return SegmentInertia(name, mass, com, inertia, length)


def _lump(name: str, parts: list[tuple[SegmentInertia, np.ndarray]]) -> SegmentInertia:
    """Combine bodies whose SCS are parallel, each given with its origin in the common
    frame, by the parallel-axis theorem."""
    mass = sum(seg.mass_kg for seg, _ in parts)
    com = sum(seg.mass_kg * (origin + seg.com_m) for seg, origin in parts) / mass
    inertia = np.zeros((3, 3))
    for seg, origin in parts:
        r = origin + seg.com_m - com
        inertia += seg.inertia_kg_m2 + seg.mass_kg * (r @ r * np.eye(3) - np.outer(r, r))
    return SegmentInertia(name, mass, com, 0.5 * (inertia + inertia.T))


@dataclass(frozen=True)
class BodySegments:
    """The rigid bodies of the legged model, each in its own SCS.

    Attributes:
        subject: Who they were computed for.
        pelvis: Pelvis, with the upper body lumped on it when ``upper_body`` is true.
        segments: Read-only mapping ``right_thigh``, ``right_shank``, ``right_foot`` and
            the ``left_`` ones → [`SegmentInertia`][humanbody.model.anthropometry.SegmentInertia].
        upper_body: Whether the upper body is lumped onto the pelvis.
        upper_body_mass_kg: Mass of the lumped upper body [kg] (0 without it).
        hip_centre_in_pelvis_m: Right hip joint centre in the pelvis SCS [m] (the left one
            has the opposite z).
    """

    subject: Subject
    pelvis: SegmentInertia
    segments: Mapping[str, SegmentInertia]
    upper_body: bool
    upper_body_mass_kg: float
    hip_centre_in_pelvis_m: np.ndarray = field(repr=False)

    @property
    def total_mass_kg(self) -> float:
        """Mass of every body of the model [kg]."""
        return self.pelvis.mass_kg + sum(s.mass_kg for s in self.segments.values())


def compute_body_segments(subject: Subject, upper_body: bool = True) -> BodySegments:
    """Every body of the 7-link model for a subject.

    The upper body (head-neck, thorax, two arms, forearms and hands) is lumped rigidly onto
    the pelvis when ``upper_body`` is true, so that the model carries the subject's whole
    mass (to the rounding of the tables: their fractions sum to 1 ± 0.01, and the
    difference is put into the lumped body so that the total is exact). Posture for lumping:
    standing upright, every upper-body SCS parallel to the pelvis SCS, the thorax on top of
    the lumbar joint (C7/T1 a thorax length above L5/S1), the head on C7/T1, the arms
    hanging along the trunk from the shoulders (see
    [`SHOULDER_BELOW_C7_FRAC`][humanbody.model.anthropometry.SHOULDER_BELOW_C7_FRAC]), the
    forearms and hands straight below them. Without it the model is the paper's seven links.

    Args:
        subject: The person.
        upper_body: Lump the upper body onto the pelvis (default) or leave it out.

    Returns:
        The bodies, the lumped mass and the hip joint centre in the pelvis SCS.

    Examples:
        The segments carry the subject's whole mass (the upper body lumped on the pelvis):

        >>> segments = compute_body_segments(Subject("male", body_mass_kg=75.0, height_m=1.77))
        >>> list(segments.segments)
        ['right_thigh', 'left_thigh', 'right_shank', 'left_shank', 'right_foot', 'left_foot']
        >>> total = segments.pelvis.mass_kg + sum(s.mass_kg for s in segments.segments.values())
        >>> round(total, 6)
        75.0
    """
    right = {
        seg: compute_segment_inertia(subject, seg, f"right_{seg}")
        for seg in ("thigh", "shank", "foot")
    }
    segments: dict[str, SegmentInertia] = {}
    for seg in ("thigh", "shank", "foot"):
        segments[f"right_{seg}"] = right[seg]
        segments[f"left_{seg}"] = mirror_to_left(right[seg], f"left_{seg}")
    pelvis = compute_segment_inertia(subject, "pelvis")
    upper_mass = 0.0
    if upper_body:
        thorax_length = subject.segment_length_m("thorax")
        c7 = np.array([0.0, thorax_length, 0.0])
        shoulder = c7 + thorax_length * np.array(
            [0.0, -SHOULDER_BELOW_C7_FRAC, SHOULDER_LATERAL_FRAC]
        )
        arm = compute_segment_inertia(subject, "arm")
        forearm = compute_segment_inertia(subject, "forearm")
        hand = compute_segment_inertia(subject, "hand")
        elbow = shoulder - np.array([0.0, arm.length_m, 0.0])
        wrist = elbow - np.array([0.0, forearm.length_m, 0.0])
        parts = [
            (compute_segment_inertia(subject, "thorax"), c7),
            (compute_segment_inertia(subject, "head_neck"), c7),
        ]
        flip = np.array([1.0, 1.0, -1.0])
        for seg, origin in ((arm, shoulder), (forearm, elbow), (hand, wrist)):
            parts.append((seg, origin))
            parts.append((mirror_to_left(seg, f"left_{seg.name}"), origin * flip))
        upper = _lump("upper_body", parts)
        legs_mass = pelvis.mass_kg + sum(s.mass_kg for s in segments.values())
        # Close the tables' rounding so the model weighs exactly what the subject does.
        upper_mass = subject.body_mass_kg - legs_mass
        scale = upper_mass / upper.mass_kg
        upper = SegmentInertia("upper_body", upper_mass, upper.com_m, upper.inertia_kg_m2 * scale)
        pelvis = _lump("pelvis", [(pelvis, np.zeros(3)), (upper, np.zeros(3))])
        pelvis = SegmentInertia(
            "pelvis",
            pelvis.mass_kg,
            pelvis.com_m,
            pelvis.inertia_kg_m2,
            subject.segment_length_m("pelvis"),
        )
    hip_lateral = HIP_LATERAL_FRAC_OF_ASIS * subject.segment_length_m("asis_width")
    hip = np.array([0.0, -subject.segment_length_m("pelvis"), hip_lateral])
    hip.flags.writeable = False
    return BodySegments(
        subject=subject,
        pelvis=pelvis,
        segments=MappingProxyType(segments),
        upper_body=upper_body,
        upper_body_mass_kg=upper_mass,
        hip_centre_in_pelvis_m=hip,
    )


@dataclass(frozen=True)
class Ellipsoid:
    """A uniform solid ellipsoid: centre, principal axes and semi-axes.

    Attributes:
        centre_m: Centre in the segment SCS [m].
        rotation_axes_to_scs: Columns are the principal axes in SCS coordinates (proper
            rotation), so ``p_scs = centre + R · p_axes``.
        semi_axes_m: Semi-axes along those columns [m].
    """

    centre_m: np.ndarray
    rotation_axes_to_scs: np.ndarray
    semi_axes_m: np.ndarray


def equivalent_ellipsoid(segment: SegmentInertia) -> Ellipsoid:
    """The uniform ellipsoid with the segment's mass, CoM and principal moments, as
    SimMechanics draws a body.

    For semi-axes a, b, c a uniform ellipsoid has I₁ = m(b² + c²)/5 and cyclically, so
    a² = 5 (I₂ + I₃ − I₁) / (2m). The triangle inequality of the principal moments keeps
    every a² ≥ 0.
    """
    moments, axes = np.linalg.eigh(segment.inertia_kg_m2)
    # Order the principal axes like the SCS axes they are closest to, pointing the same
    # way, so that the drawn ellipsoid's rotation stays near the identity.
    order = np.argmax(np.abs(axes), axis=1)
    if len(set(order.tolist())) == 3:
        moments, axes = moments[order], axes[:, order]
        axes = axes * np.sign(np.diag(axes))
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1.0
    total = moments.sum()
    squares = 5.0 * (total - 2.0 * moments) / (2.0 * segment.mass_kg)
    if np.any(squares < -1e-12 * abs(squares).max()):
        raise InputError(
            f"{segment.name}.inertia_kg_m2 violates the triangle inequality of principal"
            f" moments ({moments.tolist()}); no ellipsoid has them"
        )
    return Ellipsoid(segment.com_m.copy(), axes, np.sqrt(np.clip(squares, 0.0, None)))
