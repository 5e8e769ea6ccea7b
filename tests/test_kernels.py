"""The compiled contact kernel against its Python reference, and its use by the simulation."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from humanbody import _kernels
from humanbody.cli_bench import _scenario
from humanbody.contact import ContactParams, ContactState, _make_planar_feet_law
from humanbody.forward import _FootArrays, simulate


def random_poses(rng, n_feet):
    """Per foot (oₓ, o_y, r₀₀, r₀₁, r₁₀, r₁₁, cₓ, c_y, ω) near the ground, tilted."""
    poses = []
    for _ in range(n_feet):
        theta = rng.uniform(-0.5, 0.5)
        c, s = math.cos(theta), math.sin(theta)
        ox, oy = rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.06)
        cx, cy, omega = rng.normal(0.0, 0.5, 3)
        poses.append((ox, oy, c, -s, s, c, cx, cy, omega))
    return poses


def as_pinocchio_rows(poses):
    """The kernel's inputs: oMi rows (R column-major, origin, z = 0) and local twists."""
    placements, twists = [], []
    for ox, oy, r00, r01, r10, r11, cx, cy, omega in poses:
        placements.append([r00, r10, 0.0, r01, r11, 0.0, 0.0, 0.0, 1.0, ox, oy, 0.0])
        # Local linear velocity l = Rᵀ·c: the kernel forms R·l back.
        twists.append([r00 * cx + r10 * cy, r01 * cx + r11 * cy, 0.0, 0.0, 0.0, omega])
    return np.array(placements), np.array(twists)


@pytest.mark.parametrize("clamp", [True, False])
@pytest.mark.parametrize("friction", [None, 0.4])
def test_kernel_equals_the_python_law(clamp, friction):
    """Same operations in the same order: the kernel's forces, wrenches and anchors equal
    the Python law's to the last bit, over 300 random steps that take points in and out
    of contact, unloaded and slipping."""
    rng = np.random.default_rng(21)
    feet = [rng.uniform(-0.05, 0.15, (4, 2)).tolist() for _ in range(2)]
    params = ContactParams(
        3e4, 5e4, 300.0, 700.0, clamp_adhesion=clamp, friction_coefficient=friction
    )
    law = _make_planar_feet_law(params, feet)
    kernel = _kernels.planar_feet_contact()
    offsets = np.array([p for points in feet for p in points])
    first_point = np.array([0, 4, 8])
    state, reference = ContactState.initial(8), ContactState.initial(8)
    wrenches, forces = np.zeros((2, 6)), np.zeros((8, 2))
    seen = {"contact": 0, "free": 0, "unloaded": 0}
    for _ in range(300):
        poses = random_poses(rng, 2)
        placements, twists = as_pinocchio_rows(poses)
        # The reference takes c in world axes; the kernel gets it back as R·(Rᵀ·c), which
        # may differ in the last bit: give both the kernel's c.
        for k, (r00, r10, _, r01, r11, *_rest) in enumerate(placements.tolist()):
            l0, l1 = twists[k, 0], twists[k, 1]
            poses[k] = (*poses[k][:6], r00 * l0 + r01 * l1, r10 * l0 + r11 * l1, poses[k][8])
        expected_forces, expected_wrenches = law(poses, reference.anchor_x_m, reference.in_contact)
        kernel(
            placements, twists, offsets, first_point, state.anchor_x_m, state.in_contact,
            wrenches, forces, params.K_x_N_per_m, params.K_y_N_per_m, params.D_x_Ns_per_m,
            params.D_y_Ns_per_m, params.ground_height_m, clamp, friction is not None,
            friction or 0.0,
        )  # fmt: skip
        np.testing.assert_array_equal(forces, np.array(expected_forces))
        np.testing.assert_array_equal(wrenches[:, [0, 1, 5]], np.array(expected_wrenches))
        np.testing.assert_array_equal(wrenches[:, 2:5], 0.0)
        assert state == reference
        seen["contact"] += int(state.in_contact.sum())
        seen["free"] += int((~state.in_contact).sum())
        seen["unloaded"] += int((state.in_contact & (forces[:, 1] == 0.0)).sum())
    # The draw exercises every branch it can reach.
    assert seen["contact"] > 100 and seen["free"] > 100
    assert (seen["unloaded"] > 0) == clamp


def test_simulation_reads_and_writes_pinocchio_memory_in_place(monkeypatch):
    """The kernel works on views of data.oMi, data.v and fext (no copies) on this
    Pinocchio, and the copying fallback gives the same trajectory to the last bit."""
    s = _scenario()
    model = s.body.model
    data = model.createData()
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    feet = [model.getJointId(f"{side}_ankle") for side in ("right", "left")]
    arrays = _FootArrays(data, fext, feet)
    assert arrays.aliased
    q, v = s.q0.copy(), np.random.default_rng(2).normal(0.0, 0.5, model.nv)
    pin.forwardKinematics(model, data, q, v)
    for k, j in enumerate(feet):
        np.testing.assert_array_equal(arrays.placements[k, :9], data.oMi[j].rotation.ravel("F"))
        np.testing.assert_array_equal(arrays.placements[k, 9:], data.oMi[j].translation)
        np.testing.assert_array_equal(arrays.twists[k], data.v[j].vector)
        arrays.wrenches[k] = [k + 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        np.testing.assert_array_equal(fext[j].vector, arrays.wrenches[k])

    def run():
        return simulate(s.body, s.q0, s.v0, 0.2, s.dt_s, contact=s.contact, drives=s.drives)

    aliased = run()
    aliased_init = _FootArrays.__init__

    def copying_init(self, *args):
        aliased_init(self, *args)
        self.aliased = False
        self.placements, self.twists = self.placements.copy(), self.twists.copy()
        self.wrenches = self.wrenches.copy()

    monkeypatch.setattr(_FootArrays, "__init__", copying_init)
    copied = run()
    assert aliased.contact_force_N[:, :, 1].max() > 100.0  # the feet did land
    np.testing.assert_array_equal(copied.q, aliased.q)
    np.testing.assert_array_equal(copied.contact_force_N, aliased.contact_force_N)
