"""The per-tick fast paths (issue 12) against the straightforward computations they replace.

Each fast path (a LAPACK call without its set-up, in-place model writes, a per-tick memo) must give the
same bits as the plain call; the memo is checked at states taken from a closed-loop run on each terrain.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb
from surena_sim.controller import build_controller
from surena_sim.estimation import linalg
from surena_sim.estimation.adaptation import ModelAdaptation
from surena_sim.plants import robot_params_for
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.scenario import Push, Scenario, StanceSpec, TerrainSpec


@pytest.fixture(scope="module", params=[("floor", "both"), ("rock", "right"), ("lumber", "left")])
def pushed_plant(request):
    """A plant 0.25 s into a sideways push, with its controller (feet loaded, the base moving)."""
    terrain, support = request.param
    scenario = Scenario(
        name="hot-path",
        duration=1.0,
        terrain=TerrainSpec(kind=terrain),
        stance=StanceSpec(support=support),
        pushes=(Push(start=0.05, duration=0.05, force=(60.0, 90.0, 0.0)),),
    )
    plant = MujocoPlant(scenario)
    ctrl = build_controller("cp_mpc", {}, robot_params_for(scenario))
    est = plant.reset()
    ctrl.reset(est)
    for _ in range(250):
        est = plant.step(ctrl.step(est), scenario.pushes).estimate
    return plant


@pytest.mark.parametrize(("m", "n"), [(6, 6), (2, 3), (1, 3)])
def test_kalman_gain_solve_is_numpy_solve(m, n) -> None:
    """The filters' gains (the base's 6 x 6, the centroidal 2 x 3 and 1 x 3) are np.linalg.solve's bits."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        a = rng.normal(size=(m, m))
        a = a @ a.T + m * np.eye(m)
        b = rng.normal(size=(m, n))
        np.testing.assert_array_equal(linalg.solve(a, b), np.linalg.solve(a, b))
    with pytest.raises(np.linalg.LinAlgError):
        with np.errstate(invalid="ignore", divide="ignore"):
            linalg.solve(np.zeros((m, m)), np.eye(m))


def test_broadcast_product_is_np_outer() -> None:
    """The centroidal filter's ``a[:, None] * b`` (np.outer without its wrapper) gives np.outer's bits."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        a, b = rng.normal(size=3) * 10.0 ** rng.integers(-6, 6), rng.normal(size=3)
        np.testing.assert_array_equal(a[:, None] * b, np.outer(a, b))


def test_adaptation_in_place_equals_new_inertias() -> None:
    """Writing mass, inertia and the trunk lever in place gives the model pin.Inertia(m s, c, I s) gives."""
    robot = rb.default_robot()
    model = rb.pinocchio_model().copy()
    reference = rb.pinocchio_model().copy()
    adapt = ModelAdaptation(model, robot.torso_body, 9.81, 1e-3)
    adapt.mass_scale = 1.0731
    adapt.trunk_offset_in_body = np.array([0.004, -0.011, 0.002])
    adapt._apply()
    trunk = adapt._trunk_joint
    for j, (mass, lever, inertia) in enumerate(adapt._nominal):
        if j == 0:
            continue
        if j == trunk:
            lever = lever + adapt._trunk_rotation_in_joint @ adapt.trunk_offset_in_body
        reference.inertias[j] = pin.Inertia(mass * 1.0731, lever, inertia * 1.0731)
    for got, want in zip(model.inertias, reference.inertias, strict=True):
        np.testing.assert_array_equal(got.toDynamicParameters(), want.toDynamicParameters())
    assert sum(i.mass for i in model.inertias) == pytest.approx(1.0731 * adapt.nominal_mass_kg)


def test_corner_memo_gives_the_corners_of_each_state(pushed_plant) -> None:
    """Within one estimate the memo serves each (state, sole) once; it is off outside it."""
    plant = pushed_plant
    tracker = plant.tracker
    assert tracker.corner_memo is None
    sole = plant.scene.sole_geom_ids[plant.scene.stance_sides[0]]
    sense, truth = plant._sense_data, plant.data
    fresh = {id(d): tracker.sole_corners_in_world(d, sole).copy() for d in (sense, truth)}
    tracker.corner_memo = {}
    try:
        for d in (sense, truth, sense):
            np.testing.assert_array_equal(tracker.sole_corners_in_world(d, sole), fresh[id(d)])
        assert len(tracker.corner_memo) == (1 if sense is truth else 2)
    finally:
        tracker.corner_memo = None
    # the corners are where the sole box's bottom face is
    R = truth.geom_xmat[sole].reshape(3, 3)
    half = plant.model.geom_size[sole]
    corner = truth.geom_xpos[sole] + R @ np.array([half[0], half[1], -half[2]])
    assert np.min(np.linalg.norm(fresh[id(truth)] - corner, axis=1)) < 1e-12


def _side_ends(lc, data, side):
    """One leg's capsule ends in the world, that leg alone (what the two legs' stacked pass replaces)."""
    ids, p0, p1, radius = lc._caps[side]
    rot = np.array([data.oMf[i].rotation for i in ids])
    pos = np.array([data.oMf[i].translation for i in ids])
    return ids, pos + np.einsum("nij,nj->ni", rot, p0), pos + np.einsum("nij,nj->ni", rot, p1), radius


def _pairs_one_by_one(lc, data, v, swing_side):
    """The leg-clearance rows computed pair by pair, end by end (the plain loop the batched one replaces)."""
    from surena_sim.leg_clearance import _LWA, closest_points

    stance_side = "left" if swing_side == "right" else "right"
    ia, a0, a1, ra = _side_ends(lc, data, swing_side)
    ib, b0, b1, rb_ = _side_ends(lc, data, stance_side)
    ii, jj = lc._pairs[swing_side]
    pa, pb = closest_points(a0[ii], a1[ii], b0[jj], b1[jj])
    gap = pa - pb
    centre = np.linalg.norm(gap, axis=1)
    dist = centre - ra[ii] - rb_[jj]
    out = []
    for p in np.argsort(dist)[: lc.rows].tolist():
        if dist[p] > lc.activation_m:
            break
        n0, n1, n2 = (gap[p] / max(float(centre[p]), 1e-9)).tolist()
        row, drift = np.zeros(lc.model.nv), 0.0
        for fid, point, sign in ((ia[int(ii[p])], pa[p], 1.0), (ib[int(jj[p])], pb[p], -1.0)):
            jac = pin.getFrameJacobian(lc.model, data, fid, _LWA)
            acc = pin.getFrameClassicalAcceleration(lc.model, data, fid, _LWA).vector
            r0, r1, r2 = (point - data.oMf[fid].translation).tolist()
            c = np.array([n0, n1, n2, r1 * n2 - r2 * n1, r2 * n0 - r0 * n2, r0 * n1 - r1 * n0])
            row += sign * (c @ jac)
            w0, w1, w2 = (jac[3:] @ v).tolist()
            w_n, w_r = w0 * n0 + w1 * n1 + w2 * n2, w0 * r0 + w1 * r1 + w2 * r2
            r_n = r0 * n0 + r1 * n1 + r2 * n2
            drift += sign * (float(c @ acc) + w_n * w_r - r_n * (w0 * w0 + w1 * w1 + w2 * w2))
        out.append((float(dist[p]), row, float(row @ v), drift))
    return out


def test_batched_leg_clearance_rows_are_the_pair_by_pair_bits() -> None:
    """On random lifted-leg postures and velocities the batched rows equal the one-by-one loop bit for bit."""
    from surena_sim.leg_clearance import LegClearance, leg_capsules

    mj, model = rb.load_mujoco_model(), rb.pinocchio_model()
    capsules = {s: leg_capsules(mj, f"{s}_hip_yaw_link") for s in rb.SIDES}
    lc = LegClearance(model, capsules, rows=4, activation_m=0.3)
    data = model.createData()
    rng = np.random.default_rng(9)
    q0 = rb.mj_to_pin_q(mj.key("stand").qpos.copy())
    compared = 0
    for trial in range(25):
        q = q0.copy()
        q[7:] += rng.normal(scale=0.15, size=model.nq - 7)
        v = rng.normal(scale=0.5, size=model.nv)
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)
        side = "left" if trial % 2 else "right"
        got = lc.closest_pairs(data, v, side)
        want = _pairs_one_by_one(lc, data, v, side)
        assert len(got) == len(want)
        for pair, (dist, row, rate, drift) in zip(got, want, strict=True):
            assert pair.distance_m == dist and pair.rate_mps == rate and pair.drift_mps2 == drift
            np.testing.assert_array_equal(pair.row, row)
            compared += 1
    assert compared > 25  # most postures have pairs within reach


def test_estimate_replaced_is_dataclasses_replace(pushed_plant) -> None:
    """The per-tick copy with changes keeps every other field (the same objects) as dataclasses.replace."""
    import dataclasses

    est = pushed_plant.true_state
    force = np.array([1.0, -2.0, 3.0])
    fast, plain = (
        est.replaced(external_force_in_world=force),
        dataclasses.replace(est, external_force_in_world=force),
    )
    assert type(fast) is type(plain) and fast is not est
    for f in dataclasses.fields(est):
        assert getattr(fast, f.name) is getattr(plain, f.name), f.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.time_s = 0.0
    with pytest.raises(TypeError, match="no field"):
        est.replaced(not_a_field=1.0)
