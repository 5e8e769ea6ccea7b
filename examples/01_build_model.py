"""Build a subject's body model and print a summary.

Shows: a `Subject` from the Dumas (2007) tables, its URDF written to a temporary folder,
the Pinocchio model loaded from it. Prints each segment's mass, length and centre of mass,
the model's total mass, and its joints.
"""

import tempfile
from pathlib import Path

from humanbody.model.anthropometry import compute_body_segments
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.model.urdf import write_urdf


def main() -> None:
    subject = winter_subject()
    segments = compute_body_segments(subject)
    print(f"{subject.name}: {subject.sex}, {subject.body_mass_kg} kg, {subject.height_m} m")
    for seg in [segments.pelvis, *segments.segments.values()]:
        com = ", ".join(f"{c:+.3f}" for c in seg.com_m)
        print(f"  {seg.name:<12} {seg.mass_kg:6.2f} kg  L = {seg.length_m:.3f} m  CoM ({com}) m")
    with tempfile.TemporaryDirectory() as folder:
        path = write_urdf(Path(folder) / "winter.urdf", subject)
        body = load_model(path)
    print(f"model: {body.body_mass_kg:.3f} kg, nq = {body.model.nq}, nv = {body.model.nv}")
    print("sagittal joints:", ", ".join(body.sagittal_joint_names))


if __name__ == "__main__":
    main()
