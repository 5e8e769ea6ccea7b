"""``humanbody bench``: how fast the simulation runs, against MuJoCo and the C++ ABA.

One process, one model: Winter's planar body with its 8 sole contact points. Measured
(all wall-clock, every figure the median of interleaved rounds, with its quartiles):

1. **One simulation step** of [`simulate`][humanbody.dynamics.forward.simulate] (contact,
   passive
   joints, ABA, semi-implicit Euler) over a run of ``steps`` steps (5,000 by default):
   the body dropped 2 cm onto the ground with a 0.1 m/s push, landing on both feet and
   rocking onto its toes (flight, heel-and-toe and toe-only contact; both feet).
2. **MuJoCo's** ``mj_step`` on the same URDF (MuJoCo's URDF compiler through
   ``MjSpec``: out-of-plane joints fixed, planar root = slide x, slide y, hinge z, a floor
   and a 5 mm sphere on each of the 8 contact frames, the same joint springs, gravity and
   step), from a Python loop and natively (``mj_step(m, d, n)``), same scenario.
3. **Batched rollouts** of [`simulate_batch`][humanbody.dynamics.batch.simulate_batch] for N
   = 64, 256, 1024 on
   1 and 2 threads, per state-step, starting from N states of the scenario after landing
   (so that the feet are on the ground); against ``mujoco.rollout`` with the same N and
   threads, from MuJoCo's own states of its run at the same times.
4. **The limit**: ``pin.abaInParallel`` alone, one thread, 4,096 states, per state.
5. **Inverse dynamics of Winter's stride** with the tuned soft contact
   ([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics]) and **one contact
   tuning**
   ([`fit_contact`][humanbody.dynamics.tuning.fit_contact], default options), wall time.
6. **Inverse dynamics of an OpenSim trial** (``--opensim-setup``, by default the shipped
   subject01 walk), against **OpenSim's own** ``InverseDynamicsTool.run()`` on the same
   setup in the same rounds
   ([`run_opensim_inverse_dynamics`][humanbody.io.opensim_tool.run_opensim_inverse_dynamics],
   its ``wall_s``: ``run()`` alone, which reads the model and the files, filters, computes
   and writes its .sto): (a) from the files to the moments in one process,
   [`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]
   + [`load_model`][humanbody.model.load.load_model]
   + [`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics] with the measured
   reactions (each stage
   also reported on its own); (c) the core inverse dynamics alone, the trial's q, v, a and
   reactions given, per call over many calls. Ratios ``trial_id_vs_opensim_id_tool`` and
   ``trial_core_id_vs_opensim_id_tool``. Needs ``opensim`` (``humanbody[opensim]``):
   without it the bench says so and measures the rest. `run_trial_benchmark` runs
   this part alone (``--trial-only``).

MuJoCo is optional (``pip install humanbody[bench]``): without it the bench says so and
measures the rest. The contact models differ (MuJoCo's default soft constraints against
the paper's spring-dampers); what is compared is the cost of a step of each on the same
bodies and motion. ``--json`` prints one object with ``"timings_us"`` (every median),
``"spread_us"`` (quartiles, min, max, rounds), ``"ratios"`` and the machine. Ratios are
ratios of medians measured in the same rounds; the targets are issue 6's (and issue 11's
for the trial).

Exit codes: 0 success (targets are reported, not enforced), 1 an error reported in one
line, 2 bad usage (argparse).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..exceptions import HumanbodyError

__all__ = [
    "DEFAULT_TRIAL_SETUP",
    "TARGETS",
    "add_arguments",
    "build_mujoco_model",
    "format_report",
    "main",
    "run",
    "run_benchmark",
    "run_trial_benchmark",
]

#: Winter measured the right leg only: his stride's left foot is the right half a stride later.
WINTER_LEFT = "shifted_right"

#: Issue 6's targets (and issue 11's, ``trial_*``): ratios (≤) and wall times [µs] (≤).
TARGETS = {
    "step_vs_mujoco_step": 1.0,
    "batch256_vs_mujoco_rollout": 0.3,
    "batch256_vs_cpp_aba_limit": 1.5,
    "inverse_dynamics_stride_us": 1.0e3,
    "contact_tuning_us": 2.0e6,
    "trial_id_vs_opensim_id_tool": 0.1,
    "trial_core_id_vs_opensim_id_tool": 0.01,
}
#: The trial measured by default: OpenSim's subject01 walk shipped in humanbody/data.
DEFAULT_TRIAL_SETUP = os.path.join(
    os.path.dirname(os.path.abspath(__file__)),
    "data",
    "opensim_subject01_walk1",
    "subject01_Setup_InverseDynamics.xml",
)
BATCH_SIZES = (64, 256, 1024)
THREADS = (1, 2)
ABA_LIMIT_STATES = 4096
_SPHERE_RADIUS_M = 0.005


@dataclass(frozen=True)
class _Settings:
    steps: int  # steps of the single-step runs
    rounds: int  # interleaved repetitions of every measurement
    state_steps: int  # rollouts × steps per batched measurement
    id_calls: int  # inverse-dynamics calls per round
    trial_core_calls: int  # core trial inverse-dynamics calls per round


_FULL = _Settings(steps=5000, rounds=5, state_steps=25_600, id_calls=40, trial_core_calls=200)
_QUICK = _Settings(steps=1000, rounds=2, state_steps=2_048, id_calls=1, trial_core_calls=5)


# --- scenario ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Scenario:
    body: object
    q0: object
    v0: object
    contact: object
    drives: dict
    dt_s: float


def _scenario():
    """Winter's body, legs straight, feet flat, leaning at the ankles so that its centre
    of mass is over the middle of the sole points; 2 cm above the ground, pushed forward
    at 0.1 m/s, joints held by springs at that pose."""
    import numpy as np
    import pinocchio as pin
    import scipy.optimize

    from ..contact.params import ContactParams
    from ..dynamics.drives import PassiveJoint
    from ..model.load import load_model
    from ..model.subjects import winter_subject

    body = load_model(winter_subject())
    model, data = body.model, body.create_data()
    frames = [f for side in ("right", "left") for f in body.contact_frame_ids[side]]

    def pose(lean_rad: float):
        q = body.neutral()
        q[2], q[3] = math.cos(lean_rad), math.sin(lean_rad)
        for side in ("right", "left"):
            q[body.q_index(f"{side}_ankle")] = -lean_rad
        return q

    def com_ahead_m(lean_rad: float) -> float:
        q = pose(lean_rad)
        pin.centerOfMass(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        return data.com[0][0] - np.mean([data.oMf[f].translation[0] for f in frames])

    q0 = pose(scipy.optimize.brentq(com_ahead_m, -0.3, 0.3, xtol=1e-12))
    pin.framesForwardKinematics(model, data, q0)
    q0[1] += 0.02 - max(data.oMf[f].translation[1] for f in frames)
    v0 = np.zeros(model.nv)
    v0[0] = 0.1
    drives = {
        name: PassiveJoint(1500.0, 10.0, rest_angle_rad=float(q0[body.q_index(name)]))
        for name in body.sagittal_joint_names
    }
    return _Scenario(body, q0, v0, ContactParams(5e4, 5e4, 300.0, 300.0), drives, 2e-4)


# --- MuJoCo ------------------------------------------------------------------------------


def build_mujoco_model(body, drives: dict, dt_s: float, sphere_radius_m: float = 0.005):
    """The body in MuJoCo: its URDF through ``MjSpec``, planar, with a floor and soles.

    The out-of-plane joints are made fixed; the pelvis gets slide x, slide y and hinge z
    (the planar root); the ground is a plane through y = 0 facing +Y; each contact frame
    gets a sphere whose bottom is at the frame (its centre ``sphere_radius_m`` above it
    along the foot's Y), the only geoms that collide; passive joints become MuJoCo joint
    springs and dampers; gravity is −9.81 m/s² along Y.

    Args:
        body: A planar [`BodyModel`][humanbody.model.load.BodyModel].
        drives: Joint name → [`PassiveJoint`][humanbody.dynamics.forward.PassiveJoint].
        dt_s: Time step in [s].
        sphere_radius_m: Radius of the sole spheres in [m].

    Returns:
        The compiled ``mujoco.MjModel``.

    Raises:
        ImportError: MuJoCo is not installed.
    """
    import mujoco

    from ..model.load import GRAVITY_M_S2, OUT_OF_PLANE_JOINTS
    from ..model.urdf import SIDES, contact_frame_names

    text = body.urdf_text
    for joint in OUT_OF_PLANE_JOINTS:
        text = re.sub(rf'(<joint name="{joint}" type=")revolute(")', r"\1fixed\2", text)
    spec = mujoco.MjSpec.from_string(text)
    spec.option.gravity = [0.0, -GRAVITY_M_S2, 0.0]
    spec.option.timestep = dt_s
    pelvis = spec.body("pelvis")
    for name, kind, axis in (
        ("root_x", mujoco.mjtJoint.mjJNT_SLIDE, [1.0, 0.0, 0.0]),
        ("root_y", mujoco.mjtJoint.mjJNT_SLIDE, [0.0, 1.0, 0.0]),
        ("root_rz", mujoco.mjtJoint.mjJNT_HINGE, [0.0, 0.0, 1.0]),
    ):
        pelvis.add_joint(name=name, type=kind, axis=axis)
    half = math.sqrt(0.5)  # a quarter turn about −X takes the plane's normal Z to Y
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[50.0, 50.0, 0.1],
        quat=[half, -half, 0.0, 0.0],
        contype=0,
        conaffinity=1,
    )
    for side in SIDES:
        for frame in contact_frame_names(side):
            spec.body(frame).add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[sphere_radius_m, 0.0, 0.0],
                pos=[0.0, sphere_radius_m, 0.0],
                contype=1,
                conaffinity=0,
                density=0.0,
            )
    for joint in spec.joints:
        spring = drives.get(joint.name)
        if spring is not None:
            joint.stiffness = [spring.stiffness_Nm_per_rad, 0.0, 0.0]
            joint.damping = [spring.damping_Nms_per_rad, 0.0, 0.0]
            joint.springref = spring.rest_angle_rad
    return spec.compile()


def _to_mujoco(body, mj_model, q, v):
    """MuJoCo (qpos, qvel) of a Pinocchio state: root (x, y, θ) and joints by name."""
    import numpy as np

    theta = math.atan2(q[3], q[2])
    qpos, qvel = np.zeros(mj_model.nq), np.zeros(mj_model.nv)
    qpos[:3] = q[0], q[1], theta
    # The planar root's linear velocity is in the pelvis frame; the slides are world axes.
    qvel[:3] = (
        math.cos(theta) * v[0] - math.sin(theta) * v[1],
        math.sin(theta) * v[0] + math.cos(theta) * v[1],
        v[2],
    )
    for name in body.sagittal_joint_names:
        joint = mj_model.joint(name)
        qpos[joint.qposadr[0]] = q[body.q_index(name)]
        qvel[joint.dofadr[0]] = v[body.v_index(name)]
    return qpos, qvel


# --- timing ------------------------------------------------------------------------------


def _summary(values_us: list[float]) -> dict:
    ordered = sorted(values_us)
    if len(ordered) > 1:
        q1, _, q3 = statistics.quantiles(ordered, n=4, method="inclusive")
    else:
        q1 = q3 = ordered[0]
    return {
        "median": statistics.median(ordered),
        "q1": q1,
        "q3": q3,
        "min": ordered[0],
        "max": ordered[-1],
        "rounds": len(ordered),
    }


def _machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "cpu": cpu,
        "nproc": len(os.sched_getaffinity(0))
        if hasattr(os, "sched_getaffinity")
        else os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "load_average_at_start": load,
    }


def _versions() -> dict:
    import numpy as np
    import pinocchio as pin

    from .. import __version__

    versions = {"humanbody": __version__, "pinocchio": pin.__version__, "numpy": np.__version__}
    try:
        import mujoco

        versions["mujoco"] = mujoco.__version__
    except ImportError:
        versions["mujoco"] = None
    try:
        import opensim

        versions["opensim"] = opensim.__version__
    except ImportError:
        versions["opensim"] = None
    return versions


# --- the measurements --------------------------------------------------------------------


def _single_step(scenario: _Scenario, steps: int) -> Callable[[], float]:
    from ..dynamics.forward import simulate

    s = scenario

    def measure() -> float:
        result = simulate(
            s.body,
            s.q0,
            s.v0,
            steps * s.dt_s,
            s.dt_s,
            contact=s.contact,
            drives=s.drives,
            record_every=steps,
        )
        return result.us_per_step

    return measure


def _batch_states(scenario: _Scenario, steps: int, n: int):
    """n states (step, q, v) of the scenario's run after landing, evenly spaced in time."""
    import numpy as np

    from ..dynamics.forward import simulate

    s = scenario
    result = simulate(
        s.body, s.q0, s.v0, steps * s.dt_s, s.dt_s, contact=s.contact, drives=s.drives
    )
    touching = np.flatnonzero(result.total_contact_force_N[:, 1] > 0.0)
    landed = int(touching[0]) if touching.size else 0
    # From a little after touchdown (10 % of what follows), when both feet are down.
    rows = np.linspace(landed + (steps - landed) // 10, steps, n).round().astype(int)
    return rows, result.q[rows], result.v[rows]


def _batch(scenario: _Scenario, q, v, threads: int, state_steps: int) -> Callable[[], float]:
    from ..dynamics.batch import simulate_batch

    s = scenario
    steps = max(10, state_steps // q.shape[0])

    def measure() -> float:
        result = simulate_batch(
            s.body,
            q,
            v,
            steps * s.dt_s,
            s.dt_s,
            contact=s.contact,
            drives=s.drives,
            num_threads=threads,
            record_every=None,
        )
        return result.us_per_state_step

    return measure


def _aba_limit(body, q, v, threads: int) -> Callable[[], float]:
    import numpy as np
    import pinocchio as pin

    reps = -(-ABA_LIMIT_STATES // q.shape[0])
    q_rows = np.ascontiguousarray(np.tile(q, (reps, 1))[:ABA_LIMIT_STATES])
    v_rows = np.ascontiguousarray(np.tile(v, (reps, 1))[:ABA_LIMIT_STATES])
    tau_rows = np.zeros_like(v_rows)
    a_rows = np.empty_like(v_rows)
    pool = pin.ModelPool(body.model, threads)

    def measure() -> float:
        start = time.perf_counter()
        pin.abaInParallel(threads, pool, q_rows.T, v_rows.T, tau_rows.T, a_rows.T)
        return 1e6 * (time.perf_counter() - start) / ABA_LIMIT_STATES

    return measure


def _mujoco_measurements(scenario: _Scenario, settings: _Settings, rows_of) -> dict:
    """name → measure() of MuJoCo's step (Python loop, native) and rollouts."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    s = scenario
    mj_model = build_mujoco_model(s.body, s.drives, s.dt_s, _SPHERE_RADIUS_M)
    qpos0, qvel0 = _to_mujoco(s.body, mj_model, s.q0, s.v0)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(mj_model, full)

    def start_data():
        data = mujoco.MjData(mj_model)
        data.qpos[:], data.qvel[:] = qpos0, qvel0
        mujoco.mj_forward(mj_model, data)
        return data

    # MuJoCo's own run of the scenario: its states at the steps the batch starts from.
    data = start_data()
    states = np.empty((settings.steps + 1, size))
    mujoco.mj_getState(mj_model, data, states[0], full)
    for k in range(1, settings.steps + 1):
        mujoco.mj_step(mj_model, data)
        mujoco.mj_getState(mj_model, data, states[k], full)

    def python_loop() -> float:
        data = start_data()
        step = mujoco.mj_step
        start = time.perf_counter()
        for _ in range(settings.steps):
            step(mj_model, data)
        return 1e6 * (time.perf_counter() - start) / settings.steps

    def native() -> float:
        data = start_data()
        start = time.perf_counter()
        mujoco.mj_step(mj_model, data, settings.steps)
        return 1e6 * (time.perf_counter() - start) / settings.steps

    measures = {"step_mujoco_python": python_loop, "step_mujoco_native": native}
    for n in BATCH_SIZES:
        initial = np.ascontiguousarray(states[rows_of[n]])
        steps = max(10, settings.state_steps // n)
        for threads in THREADS:
            datas = [mujoco.MjData(mj_model) for _ in range(threads)]

            def roll(initial=initial, steps=steps, datas=datas, threads=threads) -> float:
                # A pool per measurement, closed after it: an idle pool's threads left
                # open slowed the other measurements of the round by up to 15 %.
                # nthread=0 runs on the calling thread: one thread, no pool.
                pool = rollout.Rollout(nthread=0 if threads == 1 else threads)
                try:
                    start = time.perf_counter()
                    pool.rollout(mj_model, datas, initial, nstep=steps)
                    elapsed = time.perf_counter() - start
                finally:
                    pool.close()
                return 1e6 * elapsed / (initial.shape[0] * steps)

            measures[f"mujoco_rollout_n{n}_t{threads}"] = roll
    return measures


def _gait_measurements(settings: _Settings, notes: list[str]) -> tuple[dict, dict]:
    """(name → measure() of the inverse dynamics and the tuning, one-off timings [µs]).

    The first tuning of a process also loads the compiled kernels (``humanbody.contact.kernels``)
    and warms numpy and scipy: it is reported apart, as ``contact_tuning_first_call``.
    """
    try:
        from ..compare import winter_reference
        from ..dynamics.inverse import inverse_dynamics
        from ..dynamics.tuning import fit_contact
        from ..io.winter import winter_stride_trajectory
        from ..io.winter_tables import load_winter
        from ..model.load import load_model
        from ..model.subjects import winter_subject
    except ImportError as error:
        notes.append(f"inverse dynamics and contact tuning not available: {error}")
        return {}, {}
    gait = load_winter()
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body, gait)
    start = time.perf_counter()
    try:
        fit = fit_contact(body, stride, winter_reference(gait, stride), left_foot=WINTER_LEFT)
    except HumanbodyError as error:
        notes.append(f"contact tuning failed, inverse dynamics not measured: {error}")
        return {}, {}
    once = {"contact_tuning_first_call": 1e6 * (time.perf_counter() - start)}
    notes.append(
        f"inverse dynamics: Winter's stride, {stride.n_samples} samples, tuned contact on"
        " both feet; contact tuning: fit_contact with its defaults"
    )

    def stride_id() -> float:
        start = time.perf_counter()
        for _ in range(settings.id_calls):
            inverse_dynamics(
                body, stride, fit.params, sole_offsets_m=fit.sole_offsets_m, left_foot=WINTER_LEFT
            )
        return 1e6 * (time.perf_counter() - start) / settings.id_calls

    def tuning() -> float:
        start = time.perf_counter()
        fit_contact(body, stride, winter_reference(gait, stride), left_foot=WINTER_LEFT)
        return 1e6 * (time.perf_counter() - start)

    return {"inverse_dynamics_stride": stride_id, "contact_tuning": tuning}, once


#: The stages of the trial's inverse dynamics from its files, each also reported alone.
TRIAL_STAGES = ("trial_stage_load_opensim_trial", "trial_stage_load_model", "trial_stage_inverse")


def _trial_measurements(
    settings: _Settings, notes: list[str], setup: str, strict: bool
) -> tuple[dict, dict[str, list[float]]]:
    """(name → measure() of the trial's inverse dynamics from its files, of the core
    inverse dynamics alone and of OpenSim's InverseDynamicsTool; the per-stage samples of
    the from-files measure, filled as it runs).

    Without ``opensim`` nothing is measured (a note says so). A trial that fails to load
    raises when ``strict`` (a setup the user named), else becomes a note.
    """
    from ..dynamics.inverse import inverse_dynamics
    from ..exceptions import MissingDependencyError
    from ..io.opensim_tool import run_opensim_inverse_dynamics
    from ..io.opensim_trial import load_opensim_trial
    from ..model.load import load_model

    try:
        trial = load_opensim_trial(setup)
        body = load_model(trial.subject)
    except MissingDependencyError as error:
        notes.append(
            f"trial inverse dynamics and OpenSim's InverseDynamicsTool not measured: {error}"
        )
        return {}, {}
    except HumanbodyError as error:
        if strict:
            raise
        notes.append(f"trial inverse dynamics not measured, the trial does not load: {error}")
        return {}, {}
    stages: dict[str, list[float]] = {name: [] for name in TRIAL_STAGES}
    recording = [False]  # the warm-up call is not recorded

    def id_of(body, trial):
        return inverse_dynamics(
            body, trial.trajectory, measured_grf=trial, left_foot="model", periodic=False
        )

    def from_files() -> float:
        start = time.perf_counter()
        loaded = load_opensim_trial(setup)
        loaded_at = time.perf_counter()
        model = load_model(loaded.subject)
        modelled_at = time.perf_counter()
        id_of(model, loaded)
        end = time.perf_counter()
        if recording[0]:
            for name, span in zip(
                TRIAL_STAGES,
                (loaded_at - start, modelled_at - loaded_at, end - modelled_at),
                strict=True,
            ):
                stages[name].append(1e6 * span)
        recording[0] = True
        return 1e6 * (end - start)

    def core() -> float:
        start = time.perf_counter()
        for _ in range(settings.trial_core_calls):
            id_of(body, trial)
        return 1e6 * (time.perf_counter() - start) / settings.trial_core_calls

    def opensim_tool() -> float:
        return 1e6 * run_opensim_inverse_dynamics(setup).wall_s

    notes.append(
        f"trial: {os.path.basename(setup)}, {trial.trajectory.n_samples} frames"
        f" {trial.trajectory.time_s[0]:g}–{trial.trajectory.time_s[-1]:g} s, measured"
        " reactions on both feet; from files = load_opensim_trial + load_model +"
        " inverse_dynamics (no file written); OpenSim = InverseDynamicsTool.run() alone"
        f" (reads, filters, computes, writes its .sto); core: {settings.trial_core_calls}"
        " calls per round"
    )
    measures = {
        "trial_id_from_files": from_files,
        "trial_core_id": core,
        "opensim_id_tool": opensim_tool,
    }
    return measures, stages


def _ratio(timings: dict, numerator: str, denominator: str) -> float | None:
    if numerator in timings and denominator in timings and timings[denominator] > 0.0:
        return timings[numerator] / timings[denominator]
    return None


def _trial_ratios(timings: dict) -> dict:
    return {
        "trial_id_vs_opensim_id_tool": _ratio(timings, "trial_id_from_files", "opensim_id_tool"),
        "trial_core_id_vs_opensim_id_tool": _ratio(timings, "trial_core_id", "opensim_id_tool"),
    }


def _ratios(timings: dict) -> dict:
    ratios = {
        "step_vs_mujoco_step": _ratio(timings, "step_simulate", "step_mujoco_python"),
        "step_vs_mujoco_native": _ratio(timings, "step_simulate", "step_mujoco_native"),
        "batch256_vs_mujoco_rollout": _ratio(timings, "batch_n256_t1", "mujoco_rollout_n256_t1"),
        "batch256_vs_cpp_aba_limit": _ratio(timings, "batch_n256_t1", "aba_limit_t1"),
        **_trial_ratios(timings),
    }
    for n in BATCH_SIZES:
        for threads in THREADS:
            key = f"batch_n{n}_t{threads}"
            ratios[f"{key}_vs_mujoco_rollout_t{threads}"] = _ratio(
                timings, key, f"mujoco_rollout_n{n}_t{threads}"
            )
            ratios[f"{key}_vs_cpp_aba_limit_t{threads}"] = _ratio(
                timings, key, f"aba_limit_t{threads}"
            )
    return ratios


def _rounds(measures: dict[str, Callable[[], float]], rounds: int) -> dict[str, list[float]]:
    """Every measure once to warm up (first calls allocate, import and compile), then
    ``rounds`` interleaved rounds: name → samples."""
    samples: dict[str, list[float]] = {name: [] for name in measures}
    for measure in measures.values():
        measure()
    for _ in range(rounds):
        for name, measure in measures.items():
            samples[name].append(measure())
    return samples


def run_trial_benchmark(setup: str | None = None, quick: bool = False) -> dict:
    """Only the trial's measurements (item 6 of the module docstring), in interleaved rounds.

    Args:
        setup: An OpenSim InverseDynamicsTool setup .xml (default
            `DEFAULT_TRIAL_SETUP`, OpenSim's subject01 walk).
        quick: 2 rounds and 5 core calls per round instead of 5 and 200.

    Returns:
        ``{"machine", "versions", "settings", "timings_us", "spread_us", "ratios",
        "targets", "notes"}`` as `run_benchmark`, with the trial's entries only
        (``timings_us`` and ``ratios`` empty, and a note, without ``opensim``).

    Raises:
        HumanbodyError: The trial cannot be loaded or OpenSim's tool fails on it.
    """
    settings = _QUICK if quick else _FULL
    notes: list[str] = []
    setup = DEFAULT_TRIAL_SETUP if setup is None else os.fspath(setup)
    measures, stages = _trial_measurements(settings, notes, setup, strict=True)
    samples = _rounds(measures, settings.rounds)
    samples.update({name: values for name, values in stages.items() if values})
    spread = {name: _summary(values) for name, values in samples.items()}
    timings = {name: summary["median"] for name, summary in spread.items()}
    notes.append(f"{settings.rounds} interleaved rounds after one warm-up call of each")
    return {
        "machine": _machine(),
        "versions": _versions(),
        "settings": {
            "quick": quick,
            "rounds": settings.rounds,
            "trial_setup": setup,
            "trial_core_calls": settings.trial_core_calls,
        },
        "timings_us": timings,
        "spread_us": spread,
        "ratios": {k: v for k, v in _trial_ratios(timings).items() if v is not None},
        "targets": {k: v for k, v in TARGETS.items() if k.startswith("trial_")},
        "notes": notes,
    }


def run_benchmark(
    quick: bool = False,
    use_mujoco: bool = True,
    trial: bool = True,
    opensim_setup: str | None = None,
) -> dict:
    """Run every measurement in interleaved rounds; the JSON document of ``--json``.

    Args:
        quick: A short run (1,000 steps, 2 rounds, small batches) for tests.
        use_mujoco: Measure MuJoCo when it is installed.
        trial: Measure an OpenSim trial's inverse dynamics against OpenSim's tool when
            ``opensim`` is installed.
        opensim_setup: The trial's InverseDynamicsTool setup (default
            `DEFAULT_TRIAL_SETUP`); a setup given that does not load is an error,
            the default one that does not load a note.

    Returns:
        ``{"machine", "versions", "settings", "timings_us", "spread_us", "ratios",
        "targets", "notes"}``; timings are medians in [µs] per step, per state-step,
        per state (ABA) or per call.
    """
    import numpy as np

    settings = _QUICK if quick else _FULL
    notes: list[str] = []
    scenario = _scenario()
    measures: dict[str, Callable[[], float]] = {
        "step_simulate": _single_step(scenario, settings.steps)
    }
    largest = max(BATCH_SIZES)
    rows, q_all, v_all = _batch_states(scenario, settings.steps, largest)
    rows_of, starts = {}, {}
    for n in BATCH_SIZES:
        pick = np.linspace(0, largest - 1, n).round().astype(int)
        rows_of[n], starts[n] = rows[pick], (q_all[pick], v_all[pick])
    if use_mujoco:
        try:
            mujoco_measures = _mujoco_measurements(scenario, settings, rows_of)
        except ImportError:
            notes.append(
                "MuJoCo is not installed (pip install mujoco, or humanbody[bench]):"
                " its measurements and ratios are skipped"
            )
        else:
            measures.update(mujoco_measures)
    else:
        notes.append("MuJoCo not measured (use_mujoco=False)")
    for n in BATCH_SIZES:
        for threads in THREADS:
            q, v = starts[n]
            measures[f"batch_n{n}_t{threads}"] = _batch(
                scenario, q, v, threads, settings.state_steps
            )
    for threads in THREADS:
        measures[f"aba_limit_t{threads}"] = _aba_limit(scenario.body, q_all, v_all, threads)
    gait_measures, once = _gait_measurements(settings, notes)
    measures.update(gait_measures)
    stages: dict[str, list[float]] = {}
    if trial:
        trial_setup = DEFAULT_TRIAL_SETUP if opensim_setup is None else os.fspath(opensim_setup)
        trial_measures, stages = _trial_measurements(
            settings, notes, trial_setup, strict=opensim_setup is not None
        )
        measures.update(trial_measures)
    else:
        notes.append("trial inverse dynamics not measured (trial=False)")
    samples = _rounds(measures, settings.rounds)
    samples.update({name: values for name, values in stages.items() if values})
    for name, value in once.items():
        samples[name] = [value]
    spread = {name: _summary(values) for name, values in samples.items()}
    timings = {name: summary["median"] for name, summary in spread.items()}
    notes.append(
        f"single step: {settings.steps} steps of {scenario.dt_s:g} s; batches:"
        f" {settings.state_steps} state-steps per measurement; ABA limit:"
        f" {ABA_LIMIT_STATES} states; {settings.rounds} interleaved rounds"
    )
    return {
        "machine": _machine(),
        "versions": _versions(),
        "settings": {
            "quick": quick,
            "steps": settings.steps,
            "rounds": settings.rounds,
            "dt_s": scenario.dt_s,
            "batch_state_steps": settings.state_steps,
            "batch_sizes": list(BATCH_SIZES),
            "threads": list(THREADS),
            "trial_setup": (DEFAULT_TRIAL_SETUP if opensim_setup is None else opensim_setup)
            if trial
            else None,
            "trial_core_calls": settings.trial_core_calls,
        },
        "timings_us": timings,
        "spread_us": spread,
        "ratios": _ratios(timings),
        "targets": dict(TARGETS),
        "notes": notes,
    }


# --- the report --------------------------------------------------------------------------

_LABELS = {
    "step_simulate": ("one step: humanbody simulate", "µs/step"),
    "step_mujoco_python": ("one step: MuJoCo mj_step, Python loop", "µs/step"),
    "step_mujoco_native": ("one step: MuJoCo mj_step(m, d, n)", "µs/step"),
    "aba_limit_t1": ("C++ limit: abaInParallel, 1 thread", "µs/state"),
    "aba_limit_t2": ("abaInParallel, 2 threads", "µs/state"),
    "inverse_dynamics_stride": ("inverse dynamics of the stride", "µs/stride"),
    "contact_tuning": ("contact tuning (fit_contact)", "µs"),
    "contact_tuning_first_call": ("contact tuning, first call of the process", "µs"),
    "trial_id_from_files": ("trial ID from its files (load + model + ID)", "µs/trial"),
    "trial_stage_load_opensim_trial": ("  of which load_opensim_trial", "µs/trial"),
    "trial_stage_load_model": ("  of which load_model", "µs/trial"),
    "trial_stage_inverse": ("  of which inverse_dynamics", "µs/trial"),
    "trial_core_id": ("trial ID, core (q, v, a, reactions given)", "µs/trial"),
    "opensim_id_tool": ("OpenSim InverseDynamicsTool.run()", "µs/trial"),
}


def _label(name: str) -> tuple[str, str]:
    if name in _LABELS:
        return _LABELS[name]
    match = re.fullmatch(r"(batch|mujoco_rollout)_n(\d+)_t(\d+)", name)
    if match:
        kind, n, threads = match.groups()
        who = "simulate_batch" if kind == "batch" else "MuJoCo rollout"
        return f"{who}, N = {n}, {threads} thread{'s' if threads != '1' else ''}", "µs/state-step"
    return name, "µs"


def format_report(document: dict) -> str:
    """The table of medians, spreads and ratios of a `run_benchmark` document."""
    machine, versions = document["machine"], document["versions"]
    lines = [
        f"humanbody bench: {machine['cpu']}, {machine['nproc']} CPUs, load average"
        f" {machine['load_average_at_start']} at start; pinocchio {versions['pinocchio']},"
        f" numpy {versions['numpy']}, MuJoCo {versions['mujoco'] or 'not installed'},"
        f" OpenSim {versions.get('opensim') or 'not installed'}",
        "",
        f"{'measurement':<44}{'median':>11}{'q1 – q3':>21}  unit",
    ]
    for name, summary in document["spread_us"].items():
        label, unit = _label(name)
        spread = f"{summary['q1']:.3g} – {summary['q3']:.3g}"
        lines.append(f"{label:<44}{summary['median']:>11.4g}{spread:>21}  {unit}")
    lines += ["", f"{'ratio':<44}{'measured':>11}{'target':>12}"]
    targets = document["targets"]
    for name, value in document["ratios"].items():
        if value is None:
            continue
        target = targets.get(name)
        verdict = (
            "" if target is None else f"≤ {target:g} {'met' if value <= target else 'not met'}"
        )
        lines.append(f"{name:<44}{value:>11.4g}{verdict:>16}")
    timings = document["timings_us"]
    for name in ("inverse_dynamics_stride", "contact_tuning"):
        target = targets.get(f"{name}_us")
        if name in timings and target is not None:
            verdict = "met" if timings[name] <= target else "not met"
            lines.append(
                f"{name + ' [µs]':<44}{timings[name]:>11.4g}{f'≤ {target:g} {verdict}':>16}"
            )
    if document["notes"]:
        lines += ["", *(f"note: {note}" for note in document["notes"])]
    return "\n".join(lines)


# --- command line ------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``humanbody bench`` to a parser."""
    parser.description = (
        "Time one simulation step, batched rollouts, the C++ ABA limit, the inverse dynamics"
        " of Winter's stride and one contact tuning, against MuJoCo when it is installed,"
        " and an OpenSim trial's inverse dynamics against OpenSim's InverseDynamicsTool"
        " when opensim is installed, in one process; print medians with their spread and"
        " the ratios."
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--quick", action="store_true", help="a short run (fewer steps and rounds), for tests"
    )
    parser.add_argument(
        "--no-mujoco", action="store_true", help="do not measure MuJoCo even if installed"
    )
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="the OpenSim trial whose inverse dynamics is timed against OpenSim's"
        " InverseDynamicsTool (default: the shipped subject01 walk)",
    )
    trial = parser.add_mutually_exclusive_group()
    trial.add_argument(
        "--trial-only",
        action="store_true",
        help="measure only the trial's inverse dynamics against OpenSim's tool",
    )
    trial.add_argument(
        "--no-trial", action="store_true", help="do not measure the trial (nor OpenSim)"
    )
    parser.add_argument("--out", default=None, help="also write the JSON document to this file")


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody bench`` with parsed arguments; returns the exit code."""
    from ..exceptions import InputError

    if args.no_trial and args.opensim_setup is not None:
        raise InputError("--opensim-setup names the trial that --no-trial leaves out")
    if args.trial_only:
        document = run_trial_benchmark(args.opensim_setup, quick=args.quick)
    else:
        document = run_benchmark(
            quick=args.quick,
            use_mujoco=not args.no_mujoco,
            trial=not args.no_trial,
            opensim_setup=args.opensim_setup,
        )
    if args.out:
        from ..io.staging import write_text_atomic

        write_text_atomic(args.out, json.dumps(document, indent=2) + "\n", overwrite=True)
    print(json.dumps(document) if args.json else format_report(document))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``humanbody bench`` as a stand-alone program (through the
    ``humanbody`` command, so errors and exit codes are its own)."""
    from .main import main as humanbody_main

    return humanbody_main(["bench", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
