"""Inverse dynamics of Winter's stride, with his measured ground reaction and with the
tuned soft contact.

Shows: `inverse_dynamics` with Winter's measured ground reaction at his centre of pressure
(the check of the model and the signs), then `fit_contact` tuning K, D, the sole offsets
and the friction coefficient so that the model's ground reactions match Winter's, and the
inverse dynamics with that contact. Prints the right-leg moment errors of the first run,
the tuned constants, and the metrics of the tuned contact over the right stance.
"""

from humanbody.compare import compute_metrics, winter_reference
from humanbody.dynamics.inverse import inverse_dynamics
from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.tuning.fit import fit_contact


def main() -> None:
    gait = load_winter()
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body, gait)
    reference = winter_reference(gait, stride)

    measured = compute_metrics(
        inverse_dynamics(body, stride, measured_grf=load_winter_trial(body, gait)), reference
    )
    print("Winter's measured GRF at his CoP, right stance:")
    for joint in ("ankle", "knee", "hip"):
        rmse, r = measured[f"{joint}_moment_rmse_Nm_per_kg"], measured[f"{joint}_moment_r"]
        print(f"  {joint:<5} moment RMSE {rmse:.3f} N·m/kg, r {r:.4f}")

    # Winter measured the right leg only: the left foot is the right half a stride later.
    fit = fit_contact(body, stride, reference, left_foot="shifted_right")
    p = fit.params
    print(f"tuned contact ({fit.wall_time_s:.1f} s, {fit.n_evaluations} evaluations):")
    print(f"  K_x {p.K_x_N_per_m:.4g} N/m, K_y {p.K_y_N_per_m:.4g} N/m per point")
    print(f"  D_x {p.D_x_Ns_per_m:.4g} N·s/m, D_y {p.D_y_Ns_per_m:.4g} N·s/m per point")
    print(f"  friction coefficient {p.friction_coefficient:.3f}")
    for name, (dx, dy) in zip(("heel", "1", "2", "toe"), fit.sole_offsets_m, strict=True):
        print(f"  sole point {name:<4} offset x {dx * 1e3:+6.1f} mm, y {dy * 1e3:+6.1f} mm")
    m = fit.metrics
    print("tuned contact, right stance:")
    print(f"  vertical GRF   RMSE {m['grf_vertical_rmse_bw']:.3f} BW, r {m['grf_vertical_r']:.3f}")
    print(
        f"  horizontal GRF RMSE {m['grf_horizontal_rmse_bw']:.3f} BW,"
        f" r {m['grf_horizontal_r']:.3f}"
    )
    for joint in ("ankle", "knee", "hip"):
        rmse, r = m[f"{joint}_moment_rmse_Nm_per_kg"], m[f"{joint}_moment_r"]
        print(f"  {joint:<5} moment   RMSE {rmse:.3f} N·m/kg, r {r:+.3f}")
    force, moment = m["root_residual_rms_N"], m["root_residual_rms_Nm"]
    print(f"  root residual  {force:.0f} N, {moment:.0f} N·m RMS")


if __name__ == "__main__":
    main()
