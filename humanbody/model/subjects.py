"""The subjects shipped with the package: Winter's walker and the Dumas mean man and woman.

Winter's subject (Winter 1990, Appendix A): female, 56.7 kg, about 1.56 m (a secondary
source; the stature only scales the segments the markers do not give: pelvis, trunk, head
and arms). Joint centres are taken at Winter's markers, as he did for his own link-segment
analysis: hip = greater trochanter, knee = lateral femoral epicondyle, ankle = lateral
malleolus. The marker distances vary over the stride (skin motion, ~3.5 cm hip→ankle), so
the lengths are the medians over the right stance (frames 28–69), where the chain must
reach the ground:

* thigh = |hip − knee|, shank = |knee − ankle|, foot = |ankle − MT5| (the corrected Dumas
  foot length: ankle joint centre to the metatarsal heads, MT5 standing for their
  midpoint in the sagittal plane);
* sole geometry, over the foot-flat frames of the stance (both heel and toe markers
  within 1.5 cm of their lowest heights of the stance: frames 37–52): the ankle height
  above the lowest foot marker, and the heel, MT5 and toe markers' distances along the
  walking direction from the ankle. The markers sit on the skin, above the floor: the
  contact tuning fits the ground height that absorbs that distance.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..exceptions import InputError
from .anthropometry import REFERENCE_HEIGHT_M, FootGeometry, Subject

__all__ = [
    "WINTER_HEIGHT_M",
    "dumas_mean_subject",
    "shipped_subjects",
    "winter_subject",
    "write_shipped_urdfs",
]

WINTER_HEIGHT_M = 1.56
_MEAN_MASS_KG = {"male": 75.0, "female": 60.0}
"""Body masses [kg] of the Dumas mean subjects: round values chosen by us (the tables' statures are
the source samples' means; their masses are not used by the tables)."""


def dumas_mean_subject(sex: str) -> Subject:
    """A subject at the Dumas tables' reference stature, with their mean segment lengths."""
    if sex not in REFERENCE_HEIGHT_M:
        raise InputError(f"sex must be 'female' or 'male', got {sex!r}")
    return Subject(sex, _MEAN_MASS_KG[sex], REFERENCE_HEIGHT_M[sex], name=f"dumas_mean_{sex}")


@cache
def winter_subject(bsip: str = "dumas2007") -> Subject:
    """Winter's (1990) walker, segment lengths and sole from the Appendix A markers.

    Args:
        bsip: ``"dumas2007"`` (default) or ``"winter1990"`` for Winter's own leg segment
            parameters (see [`Subject`][humanbody.model.anthropometry.Subject]).

    Examples:
        >>> subject = winter_subject()
        >>> subject.sex, subject.body_mass_kg, subject.height_m
        ('female', 56.7, 1.56)
    """
    from ..io.winter_tables import load_winter

    gait = load_winter()
    markers = gait.markers_m
    first, last = gait.events.stride_start_frame, gait.events.stride_toe_off_frame
    stance = (gait.frame >= first) & (gait.frame < last)

    def median_distance(a: str, b: str) -> float:
        return float(np.median(np.linalg.norm(markers[a][stance] - markers[b][stance], axis=1)))

    heel_y, toe_y = markers["heel"][stance, 1], markers["toe"][stance, 1]
    flat = (heel_y < heel_y.min() + 0.015) & (toe_y < toe_y.min() + 0.015)
    ankle = markers["ankle"][stance][flat]
    lowest = np.minimum.reduce([markers[m][stance][flat, 1] for m in ("heel", "mt5", "toe")])

    def ahead(marker: str) -> float:
        return float(np.median(markers[marker][stance][flat, 0] - ankle[:, 0]))

    foot = FootGeometry(
        ankle_height_m=float(np.median(ankle[:, 1] - lowest)),
        heel_behind_ankle_m=-ahead("heel"),
        ball_ahead_of_ankle_m=ahead("mt5"),
        toe_ahead_of_ankle_m=ahead("toe"),
    )
    lengths = {
        "thigh": median_distance("hip", "knee"),
        "shank": median_distance("knee", "ankle"),
        "foot": median_distance("ankle", "mt5"),
    }
    return Subject(
        "female",
        gait.body_mass_kg,
        WINTER_HEIGHT_M,
        segment_lengths_m={k: round(v, 4) for k, v in lengths.items()},
        foot=FootGeometry(**{k: round(v, 4) for k, v in foot.__dict__.items()}),
        name="winter" if bsip == "dumas2007" else f"winter_{bsip}",
        bsip=bsip,
    )


def shipped_subjects() -> dict[str, Subject]:
    """The subjects whose URDFs are checked in under ``urdf/``, by file stem."""
    return {
        "winter": winter_subject(),
        "dumas_mean_female": dumas_mean_subject("female"),
        "dumas_mean_male": dumas_mean_subject("male"),
    }


def write_shipped_urdfs(directory: str) -> list[str]:
    """Regenerate the checked-in URDFs (``urdf/``) from the builder; returns the paths."""
    from pathlib import Path

    from .urdf import write_urdf

    folder = Path(directory)
    return [
        str(write_urdf(folder / f"{stem}.urdf", subject))
        for stem, subject in shipped_subjects().items()
    ]
