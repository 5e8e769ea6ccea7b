"""Tests of batched rollouts (humanbody.dynamics.batch) against the single-rollout path, and of the
benchmark command (humanbody.cli.bench, benchmarks/humanbody_bench)."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pinocchio as pin
import pytest

from humanbody.contact.forces import ContactState, step_contact_forces
from humanbody.contact.joint_forces import point_forces_to_joint_forces
from humanbody.contact.params import ContactParams
from humanbody.dynamics.batch import BatchContactState, compute_batch_dynamics, simulate_batch
from humanbody.dynamics.drives import (
    ConstantTorque,
    JointDrive,
    PassiveJoint,
    PDTorque,
    StepTorque,
    planar_root_pitch,
)
from humanbody.dynamics.forward import simulate
from humanbody.dynamics.results import BatchResult, SimulationResult
from humanbody.exceptions import InputError, SimulationError
from humanbody.model.load import BodyModel, load_model
from humanbody.model.subjects import winter_subject

DT_S = 2e-4


@pytest.fixture(scope="module")
def winter() -> BodyModel:
    return load_model(winter_subject())


def contact_frames(body: BodyModel) -> list[int]:
    return [f for side in ("right", "left") for f in body.contact_frame_ids[side]]


def sole_heights_m(body: BodyModel, q: np.ndarray) -> np.ndarray:
    data = body.create_data()
    pin.framesForwardKinematics(body.model, data, q)
    return np.array([data.oMf[f].translation[1] for f in contact_frames(body)])


def dropped_states(body: BodyModel, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n upright poses a few mm above the ground, bent and pushed at random."""
    rng = np.random.default_rng(seed)
    q = np.tile(body.neutral(), (n, 1))
    q[:, 4:] += rng.normal(0.0, 0.05, (n, 6))
    pitch = rng.normal(0.0, 0.05, n)
    q[:, 2], q[:, 3] = np.cos(pitch), np.sin(pitch)
    for i in range(n):
        q[i, 1] -= sole_heights_m(body, q[i]).min() - rng.uniform(0.0, 0.005)
    v = rng.normal(0.0, 0.2, (n, body.model.nv))
    return q, v


def springs(body: BodyModel, q: np.ndarray) -> dict:
    return {
        name: PassiveJoint(1500.0, 10.0, rest_angle_rad=float(q[body.q_index(name)]))
        for name in body.sagittal_joint_names
    }


def assert_same_rollouts(batch: BatchResult, singles: list[SimulationResult]) -> None:
    for i, single in enumerate(singles):
        np.testing.assert_array_equal(batch.time_s, single.time_s)
        # 1e-9 on q [m, rad] and v [m/s, rad/s]: the paths differ by rounding only (Jᵀf
        # against joint wrenches, numpy against Eigen kinematics, ~1e-15 per step); over
        # these few hundred steps of stiff contact the gap stays below ~1e-11 (measured
        # ~5e-12 at most).
        np.testing.assert_allclose(batch.q[i], single.q, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(batch.v[i], single.v, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(batch.tau[i], single.tau, rtol=0.0, atol=1e-9)
        # Accelerations and forces are the stiff contact's K·Δx: up to ~1e4 m/s² and
        # ~1e3 N, so the same relative rounding reads 1e-9 of their largest value.
        scale_a = max(1.0, np.abs(single.a).max())
        np.testing.assert_allclose(batch.a[i], single.a, rtol=0.0, atol=1e-9 * scale_a)
        scale_f = max(1.0, np.abs(single.contact_force_N).max())
        np.testing.assert_allclose(
            batch.contact_force_N[i], single.contact_force_N, rtol=0.0, atol=1e-9 * scale_f
        )


# --- the batch against N single rollouts ---------------------------------------------------


def test_batch_is_n_single_rollouts_with_contact_and_springs(winter):
    q0, v0 = dropped_states(winter, 4, seed=1)
    contact = ContactParams(5e4, 5e4, 300.0, 300.0)
    drives = springs(winter, winter.neutral())
    batch = simulate_batch(
        winter, q0, v0, 0.12, DT_S, contact=contact, drives=drives, record_every=5
    )
    singles = [
        simulate(winter, q0[i], v0[i], 0.12, DT_S, contact=contact, drives=drives, record_every=5)
        for i in range(4)
    ]
    # The rollouts do land: every one has points on the ground at the end.
    assert all(np.count_nonzero(s.contact_force_N[-1, :, 1]) > 0 for s in singles)
    assert_same_rollouts(batch, singles)
    np.testing.assert_allclose(batch.q_final, batch.q[:, -1], atol=0.0)
    assert batch.steps == singles[0].steps == 600


def test_batch_with_one_contact_per_rollout_covers_every_rule(winter):
    # Friction on some rollouts and not others, the clamp off on one, a ground height.
    contacts = [
        ContactParams(5e4, 5e4, 300.0, 300.0),
        ContactParams(3e4, 6e4, 200.0, 400.0, friction_coefficient=0.3),
        ContactParams(5e4, 5e4, 300.0, 800.0, clamp_adhesion=False),
        ContactParams(4e4, 5e4, 300.0, 300.0, ground_height_m=0.002, friction_coefficient=0.1),
    ]
    q0, v0 = dropped_states(winter, 4, seed=2)
    v0[:, 0] += 0.5  # sliding feet make the friction limit act
    drives = springs(winter, winter.neutral())
    batch = simulate_batch(winter, q0, v0, 0.08, DT_S, contact=contacts, drives=drives)
    singles = [
        simulate(winter, q0[i], v0[i], 0.08, DT_S, contact=contacts[i], drives=drives)
        for i in range(4)
    ]
    # The raw law (no clamp) pulls: some negative vertical force appears in rollout 2.
    assert singles[2].contact_force_N[..., 1].min() < 0.0
    # The feet slide: the friction limit |F_x| = μ·F_y binds on loaded points.
    for i in (1, 3):
        f_x, f_y = np.moveaxis(singles[i].contact_force_N, -1, 0)
        mu = contacts[i].friction_coefficient
        assert np.count_nonzero(np.isclose(np.abs(f_x), mu * f_y) & (f_y > 0.0)) > 100
    assert_same_rollouts(batch, singles)


def test_batch_drives_and_per_rollout_torques(winter):
    q0, v0 = dropped_states(winter, 3, seed=3)
    q0[:, 1] += 1.0  # in the air: the torques alone move the body
    torques = np.zeros((3, winter.model.nv))
    torques[:, winter.v_index("left_knee")] = [-4.0, 0.0, 6.0]
    drives = {
        "right_hip": JointDrive(
            passive=PassiveJoint(50.0, 1.0),
            actuation=PDTorque(80.0, 4.0, 0.0, planar_root_pitch, sign=-1.0),
        ),
        "right_knee": StepTorque((0.01, 0.03), (5.0, -3.0)),
        "right_ankle": ConstantTorque(1.5),
        # Any callable: evaluated rollout by rollout.
        "left_hip": lambda t_s, q, v: -20.0 * q[7] - math.sin(40.0 * t_s),
    }
    batch = simulate_batch(winter, q0, v0, 0.05, DT_S, drives=drives, torques=torques)
    singles = []
    for i in range(3):
        extra = {"left_knee": ConstantTorque(float(torques[i, winter.v_index("left_knee")]))}
        singles.append(simulate(winter, q0[i], v0[i], 0.05, DT_S, drives={**drives, **extra}))
    assert_same_rollouts(batch, singles)


def test_callable_torques_see_the_batch_state(winter):
    q0, v0 = dropped_states(winter, 2, seed=4)
    ankle = winter.v_index("right_ankle")

    def torques(t_s, q, v):
        tau = np.zeros_like(v)
        tau[:, ankle] = -30.0 * v[:, ankle]  # a damper, one per rollout
        return tau

    batch = simulate_batch(winter, q0, v0, 0.02, DT_S, torques=torques)
    damper = {"right_ankle": PassiveJoint(0.0, 30.0)}
    for i in range(2):
        single = simulate(winter, q0[i], v0[i], 0.02, DT_S, drives=damper)
        np.testing.assert_allclose(batch.v[i], single.v, atol=1e-12)  # rounding only


def test_threads_change_nothing(winter):
    q0, v0 = dropped_states(winter, 5, seed=5)
    contact = ContactParams(5e4, 5e4, 300.0, 300.0)
    one, two = (
        simulate_batch(winter, q0, v0, 0.02, DT_S, contact=contact, num_threads=n) for n in (1, 2)
    )
    # Each state's ABA is the same code on its own Data: bit for bit.
    np.testing.assert_array_equal(one.q, two.q)
    np.testing.assert_array_equal(one.contact_force_N, two.contact_force_N)
    assert two.num_threads == 2


def test_column_major_fallback_gives_the_same_rollouts(winter, monkeypatch):
    import humanbody.dynamics.batch

    q0, v0 = dropped_states(winter, 3, seed=10)
    contact = ContactParams(5e4, 5e4, 300.0, 300.0)
    direct = simulate_batch(winter, q0, v0, 0.02, DT_S, contact=contact)
    # Pretend abaInParallel did not take row-major blocks: transposed copies instead.
    monkeypatch.setattr(humanbody.dynamics.batch, "_aba_reads_row_blocks", lambda *args: False)
    copied = simulate_batch(winter, q0, v0, 0.02, DT_S, contact=contact)
    np.testing.assert_array_equal(direct.q, copied.q)  # the same ABA on the same numbers
    np.testing.assert_array_equal(direct.a, copied.a)


def test_final_states_only_and_rollout_view(winter):
    q0, v0 = dropped_states(winter, 2, seed=6)
    contact = ContactParams(5e4, 5e4, 300.0, 300.0)
    final = simulate_batch(winter, q0, v0, 0.01, DT_S, contact=contact, record_every=None)
    full = simulate_batch(winter, q0, v0, 0.01, DT_S, contact=contact)
    assert final.time_s.shape == (0,) and final.q.shape == (2, 0, winter.model.nq)
    np.testing.assert_array_equal(final.q_final, full.q_final)
    single = full.rollout(1)
    assert isinstance(single, SimulationResult) and single.steps == full.steps == 50
    np.testing.assert_array_equal(single.q, full.q[1])
    assert full.us_per_state_step > 0.0
    with pytest.raises(ValueError):
        full.q[0, 0, 0] = 1.0  # read-only


# --- the batched step against the straightforward one ---------------------------------------


def reference_dynamics(body, q, v, tau, params, state):
    """One state by Pinocchio's own frames: point placements and velocities per frame,
    the law of step_contact_forces, joint wrenches, then pin.aba."""
    model, data = body.model, body.create_data()
    frames = contact_frames(body)
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    position = np.array([data.oMf[f].translation for f in frames])
    velocity = np.array(
        [pin.getFrameVelocity(model, data, f, pin.LOCAL_WORLD_ALIGNED).linear for f in frames]
    )
    force = step_contact_forces(position[:, :2], velocity[:, :2], params, state)
    force3 = np.column_stack([force, np.zeros(len(frames))])
    fext = point_forces_to_joint_forces(model, data, frames, position, force3)
    return pin.aba(model, data, q, v, tau, fext), force


@pytest.mark.parametrize(
    "params",
    [
        ContactParams(3e4, 5e4, 300.0, 700.0),
        ContactParams(3e4, 5e4, 300.0, 700.0, friction_coefficient=0.2),
        ContactParams(3e4, 5e4, 300.0, 700.0, clamp_adhesion=False),
    ],
)
def test_batched_step_matches_the_straightforward_one(winter, params):
    model = winter.model
    rng = np.random.default_rng(7)
    pin.seed(7)  # randomConfiguration draws from Pinocchio's own generator
    n = 16
    bound = 0.6 * np.ones(model.nq)
    q = np.array([pin.randomConfiguration(model, -bound, bound) for _ in range(n)])
    v = rng.normal(0.0, 1.0, (n, model.nv))
    tau = rng.normal(0.0, 5.0, (n, model.nv))
    tau[:, :3] = 0.0
    # The ground through the middle of each state's points: some touch, some do not.
    ground = [float(np.median(sole_heights_m(winter, q[i]))) for i in range(n)]
    contacts = [
        ContactParams(
            params.K_x_N_per_m,
            params.K_y_N_per_m,
            params.D_x_Ns_per_m,
            params.D_y_Ns_per_m,
            ground_height_m=g,
            friction_coefficient=params.friction_coefficient,
            clamp_adhesion=params.clamp_adhesion,
        )
        for g in ground
    ]
    anchors = rng.normal(0.0, 0.01, (n, 8))
    touching_before = rng.random((n, 8)) < 0.5  # some points touch down now
    state = BatchContactState(anchors.copy(), touching_before.copy())
    a, force = compute_batch_dynamics(winter, q, v, tau, contacts, state, num_threads=2)
    for i in range(n):
        single = ContactState(anchors[i].tolist(), touching_before[i].tolist())
        a_ref, force_ref = reference_dynamics(winter, q[i], v[i], tau[i], contacts[i], single)
        assert 0 < np.count_nonzero(force_ref[:, 1]) < 8
        # 1e-9 N: forces of O(1e3) N computed in two orders differ by rounding only.
        np.testing.assert_allclose(force[i], force_ref, rtol=0.0, atol=1e-9)
        # 1e-8 of the largest acceleration: Jᵀf against joint wrenches through ABA.
        np.testing.assert_allclose(a[i], a_ref, rtol=0.0, atol=1e-8 * np.abs(a_ref).max())
        np.testing.assert_array_equal(state.in_contact[i], single.in_contact)
        np.testing.assert_allclose(state.anchor_x_m[i], single.anchor_x_m, atol=1e-12)


def test_batched_step_without_contact_is_aba(winter):
    model = winter.model
    rng = np.random.default_rng(8)
    q = np.tile(winter.neutral(), (3, 1))
    q[:, 4:] = rng.normal(0.0, 0.3, (3, 6))
    v = rng.normal(0.0, 1.0, (3, model.nv))
    tau = np.zeros((3, model.nv))
    a, force = compute_batch_dynamics(winter, q, v, tau)
    assert force.shape == (3, 8, 2) and not force.any()
    for i in range(3):
        # ABA alone, one state at a time: rounding only.
        np.testing.assert_allclose(a[i], pin.aba(model, model.createData(), q[i], v[i], tau[i]))


# --- refusals ---------------------------------------------------------------------------------


def test_batch_needs_the_planar_body():
    body = load_model(winter_subject(), base="free-flyer")
    with pytest.raises(InputError, match="planar root"):
        simulate_batch(body, body.neutral()[None], np.zeros((1, body.model.nv)), 0.01, DT_S)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"q0": np.zeros((2, 9))}, "q0"),
        ({"v0": np.zeros((3, 9))}, "v0"),
        ({"duration_s": 0.0}, "duration_s"),
        ({"dt_s": -1.0}, "dt_s"),
        ({"num_threads": 0}, "num_threads"),
        ({"record_every": 0}, "record_every"),
        ({"contact": [ContactParams(5e4, 5e4, 0.0, 0.0)]}, "contact"),
        ({"torques": np.ones((2, 9))}, "torques"),
        ({"drives": {"pelvis": ConstantTorque(1.0)}}, "drives"),
    ],
)
def test_bad_batch_inputs_raise_input_error_naming_them(winter, changes, field):
    q0 = np.tile(winter.neutral(), (2, 1))
    args = {"q0": q0, "v0": np.zeros((2, 9)), "duration_s": 0.01, "dt_s": DT_S}
    args.update(changes)
    with pytest.raises(InputError, match=field):
        simulate_batch(winter, **args)


def test_a_diverging_rollout_is_named(winter):
    q0, v0 = dropped_states(winter, 3, seed=9)
    q0[[0, 2], 1] += 0.05  # in the air for the first steps
    q0[1, 1] -= 0.02  # rollout 1 starts 2 cm deep in a very stiff ground
    contact = ContactParams(5e6, 5e6, 0.0, 0.0)
    with pytest.raises(SimulationError, match="rollout 1"):
        simulate_batch(winter, q0, v0, 0.05, 1e-3, contact=contact)


# --- the benchmark command ----------------------------------------------------------------


def run_bench_json(capsys, argv) -> dict:
    from humanbody.cli.bench import main

    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_bench_quick_json_has_every_timing_and_the_ratios(capsys):
    pytest.importorskip("mujoco")
    document = run_bench_json(capsys, ["--quick", "--json"])
    timings = document["timings_us"]
    assert set(document["spread_us"]) == set(timings)
    expected = {
        "step_simulate",
        "step_mujoco_python",
        "step_mujoco_native",
        "aba_limit_t1",
        "batch_n256_t1",
        "mujoco_rollout_n256_t1",
    }
    assert expected <= set(timings)
    assert all(value > 0.0 for value in timings.values())
    for ratio in (
        "step_vs_mujoco_step",
        "batch256_vs_mujoco_rollout",
        "batch256_vs_cpp_aba_limit",
    ):
        assert document["ratios"][ratio] > 0.0
    ratio = document["ratios"]["step_vs_mujoco_step"]
    assert ratio == timings["step_simulate"] / timings["step_mujoco_python"]
    assert document["machine"]["nproc"] >= 1 and document["machine"]["cpu"]


@pytest.mark.slow
def test_bench_runs_and_says_so_without_mujoco(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    document = run_bench_json(capsys, ["--quick", "--json"])
    assert any("MuJoCo is not installed" in note for note in document["notes"])
    assert document["versions"]["mujoco"] is None
    assert document["ratios"]["step_vs_mujoco_step"] is None
    assert document["ratios"]["batch256_vs_cpp_aba_limit"] > 0.0
    assert "step_simulate" in document["timings_us"]


def test_power_law_contact_is_refused_not_run_linear(winter):
    q0, v0 = dropped_states(winter, 2, seed=3)
    contact = ContactParams(5e4, 5e4, 300.0, 300.0, vertical_exponent=0.6)
    with pytest.raises(InputError, match="vertical_exponent"):
        simulate_batch(winter, q0, v0, 1e-3, 2e-4, contact=contact)
