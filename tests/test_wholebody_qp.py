"""The whole-body QP against independent computations (MuJoCo Jacobians and dynamics, a second solver).

The problems are built at the initial stances of the real scenes (robot + terrain from the bundled model),
with a non-zero flywheel-torque command so that the solution is not the trivial static one.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb
from surena_sim.controller import BalanceCommand
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.scenario import Scenario, StanceSpec, TerrainSpec
from surena_sim.scene import vertical_hinges
from surena_sim.wholebody import WholeBodyGains
from surena_sim.wholebody_qp import WbcSolution

CASES = [("floor", "both", "area", 6), ("lumber", "right", "area", 6), ("rock", "right", "point", 3)]


def _plant(terrain: str, support: str, gains: WholeBodyGains | None = None) -> MujocoPlant:
    sc = Scenario(
        name="t", duration=1.0, terrain=TerrainSpec(kind=terrain), stance=StanceSpec(support=support)
    )
    plant = MujocoPlant(sc, gains=gains)
    plant.reset()
    return plant


def _solve(plant: MujocoPlant, torque=(8.0, 12.0)):
    est = plant._estimate  # the state the layer sees
    com = est.com_in_world[:2]
    command = BalanceCommand(com.copy(), np.array(torque), com.copy())
    contacts = plant.believed_contacts()
    out = plant.wbc.step(plant._q, plant._v, contacts, command, np.zeros(3), plant._swing)
    return out, contacts, command


@pytest.mark.parametrize(("terrain", "support", "kind", "rows"), CASES)
def test_contact_constraint_rank_and_solution(terrain: str, support: str, kind: str, rows: int) -> None:
    """Each stance foot contributes the rows its contact constrains; the solve succeeds on every terrain."""
    plant = _plant(terrain, support)
    out, contacts, _ = _solve(plant)
    assert out.ok and not out.fallback
    assert {c.kind for c in contacts} == {kind}
    problem = plant.wbc.last_problem
    assert problem.A.shape[0] == 6 + rows * len(contacts)
    assert np.linalg.matrix_rank(problem.A) == problem.A.shape[0]


@pytest.mark.parametrize(("terrain", "support", "kind", "rows"), CASES)
def test_torques_reproduce_dynamics_with_mujoco_jacobians(
    terrain: str, support: str, kind: str, rows: int
) -> None:
    """Pinocchio's rnea with the QP's accelerations, minus the contact forces mapped through MuJoCo's own
    point Jacobians, gives zero on the floating base and the QP's torques on the joints."""
    plant = _plant(terrain, support)
    out, contacts, _ = _solve(plant)
    m, d = plant.model, plant.data
    pin_model = rb.pinocchio_model()
    pin_data = pin_model.createData()
    q, v = plant._q, plant._v
    tau_full = pin.rnea(pin_model, pin_data, q, v, out.qdd) + m.dof_damping * v
    generalized_mj = np.zeros(m.nv)
    jac = np.zeros((3, m.nv))
    k = 0
    for c in contacts:
        body = plant.scene.foot_body_ids[c.side]
        for p in c.points_in_world:
            mujoco.mj_jac(m, d, jac, None, p, body)
            generalized_mj += jac.T @ out.forces_in_world[k]
            k += 1
    # MuJoCo base coordinates: v_pin = T qvel, so generalized forces map as f_pin = T^-T f_mj
    T = rb.mj_to_pin_velocity_map(d.qpos)
    generalized_pin = np.linalg.solve(T.T, generalized_mj)
    residual = tau_full - generalized_pin
    scale = np.abs(tau_full).max()
    assert np.abs(residual[:6]).max() < 1e-6 * scale
    np.testing.assert_allclose(residual[6:], out.tau, atol=1e-6 * scale)
    # the contact forces respect the friction pyramid and unilaterality
    f = out.forces_in_world
    assert np.all(f[:, 2] >= -1e-6)
    assert np.all(np.abs(f[:, :2]) <= f[:, 2:3] * plant.scenario.terrain.friction + 1e-6)


@pytest.mark.parametrize(("terrain", "support"), [("floor", "both"), ("rock", "right")])
def test_torques_applied_in_mujoco_give_the_planned_motion(terrain: str, support: str) -> None:
    """At the (static) initial state, MuJoCo driven by the QP's torques reproduces its joint accelerations
    and total ground reaction to a tolerance (MuJoCo's contact is soft, the QP's rigid)."""
    plant = _plant(terrain, support)
    out, _, _ = _solve(plant)
    m = plant.model
    d = mujoco.MjData(m)
    plant.scene.reset_data(d)
    d.ctrl[:] = out.tau[plant._act_dof - 6] / plant._gear
    mujoco.mj_forward(m, d)
    # qvel = 0: the MuJoCo -> Pinocchio acceleration map is the velocity map
    qacc_pin = rb.mj_to_pin_velocity_map(d.qpos) @ d.qacc
    assert np.abs(qacc_pin[6:] - out.qdd[6:]).max() < 0.1 + 0.02 * np.abs(out.qdd).max()
    grf = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f6)
        force = d.contact[i].frame.reshape(3, 3).T @ f6[:3]
        grf += force if d.contact[i].geom[1] in plant.scene.sole_geom_ids.values() else -force
    planned = out.forces_in_world.sum(axis=0)
    assert np.linalg.norm(grf - planned) < 0.03 * planned[2]


def test_solution_matches_a_second_solver() -> None:
    """The same problem solved by DAQP (an active-set solver) gives the same accelerations and forces."""
    daqp = pytest.importorskip("daqp")
    plant = _plant("rock", "right")
    out, _, _ = _solve(plant)
    p = plant.wbc.last_problem
    n = p.H.shape[0]
    finite_l = np.where(np.isfinite(p.l), p.l, -1e30)
    finite_u = np.where(np.isfinite(p.u), p.u, 1e30)
    A = np.vstack([p.A, p.C])
    bupper = np.concatenate([p.b, finite_u])
    blower = np.concatenate([p.b, finite_l])
    sense = np.concatenate([np.full(len(p.b), 5), np.zeros(len(p.l))]).astype(np.int32)  # 5: equality
    x, _, exitflag, _ = daqp.solve(p.H, p.g, A, bupper, blower, sense)
    assert exitflag >= 1
    scale = np.concatenate([np.ones(plant.wbc.nv), np.full(n - plant.wbc.nv, plant.wbc.gains.force_scale)])
    np.testing.assert_allclose(out.qdd, x[: plant.wbc.nv], atol=1e-3)
    np.testing.assert_allclose(out.forces_in_world.reshape(-1), (x * scale)[plant.wbc.nv :], atol=0.5)


@pytest.mark.slow
def test_failed_solve_falls_back_to_decayed_torques_and_never_nan(monkeypatch: pytest.MonkeyPatch) -> None:
    """An injected solver failure returns the last good torques times the decay, counted, finite; a NaN state
    is a failed solve too (nothing non-finite reaches MuJoCo)."""
    plant = _plant("rock", "right")
    good, _, _ = _solve(plant)
    assert good.ok
    wbc = plant.wbc

    def failing(problem):
        return WbcSolution(np.full(problem.H.shape[0], np.nan), False, 0, 1.0)

    monkeypatch.setattr(wbc.workspace, "solve", failing)
    first, _, _ = _solve(plant)
    second, _, _ = _solve(plant)
    decay = wbc.gains.fallback_decay
    assert first.fallback and second.fallback and not first.ok
    np.testing.assert_allclose(first.tau, good.tau * decay)
    np.testing.assert_allclose(second.tau, good.tau * decay**2)
    assert wbc.failures == 2
    monkeypatch.undo()
    plant._q[8] = np.nan  # a corrupted state: the real solver is given a NaN problem
    bad, _, _ = _solve(plant)
    assert bad.fallback and np.all(np.isfinite(bad.tau))
    # the plant steps MuJoCo with finite controls and keeps going
    est = plant._estimate
    cmd = BalanceCommand(est.com_in_world[:2].copy(), np.zeros(2), est.com_in_world[:2].copy())
    sample = plant.step(cmd, ())
    assert np.all(np.isfinite(plant.data.ctrl))
    assert sample.failure is None


def _infeasible_joint_limit_state(plant: MujocoPlant) -> int:
    """Put the waist pitch 0.1 rad inside its row's limit, turning towards it at 50 rad/s: both bounds of
    its joint-limit row are then clipped to ``-limit_qdd_max``, pinning its acceleration to -500 rad/s^2,
    which the rest of the problem cannot meet (the solver fails); returns its index in the actuated order."""
    m = plant.model
    j = m.joint("waist_pitch")
    upper = float(m.jnt_range[j.id][1])
    plant._q[j.qposadr[0]] = upper - plant.wbc.gains.limit_margin_rad - 0.1
    plant._v[j.dofadr[0]] = 50.0
    return int(j.dofadr[0]) - 6


def test_failed_solve_is_retried_without_the_joint_limit_rows() -> None:
    """A problem that fails on a joint-limit row (a joint running into its range) is retried: the layer
    returns the solution of the same problem without the joint-limit rows, checked against DAQP, every
    torque inside its limit; with the retry switched off the same state falls back to the decayed torques."""
    daqp = pytest.importorskip("daqp")

    plant = _plant("rock", "right")
    joint = _infeasible_joint_limit_state(plant)
    wbc = plant.wbc
    strict = wbc.workspace.solve(wbc.builder.build(*_build_args(plant))[0])
    assert not strict.ok  # the problem with its joint-limit rows is infeasible
    out, _, _ = _solve(plant)
    assert out.ok and not out.fallback and wbc.relaxed_solves == 1
    assert np.all(out.tau >= wbc.builder.torque_lower - 1e-6)
    assert np.all(out.tau <= wbc.builder.torque_upper + 1e-6)
    p = wbc.last_problem
    na = wbc.nv - 6
    assert not p.l[na + joint] <= out.qdd[6 + joint] <= p.u[na + joint]  # it breaks the dropped row
    lower = np.where(np.isfinite(p.l), p.l, -1e30)
    upper = np.where(np.isfinite(p.u), p.u, 1e30)
    lower[na : 2 * na], upper[na : 2 * na] = -1e30, 1e30
    A = np.vstack([p.A, p.C])
    sense = np.concatenate([np.full(len(p.b), 5), np.zeros(len(p.l))]).astype(np.int32)
    b_upper, b_lower = np.concatenate([p.b, upper]), np.concatenate([p.b, lower])
    x, _, exitflag, _ = daqp.solve(p.H, p.g, A, b_upper, b_lower, sense)
    assert exitflag >= 1
    np.testing.assert_allclose(out.qdd, x[: wbc.nv], atol=1e-3)

    plant = _plant("rock", "right")
    plant.wbc.gains = dataclasses.replace(plant.wbc.gains, relax_joint_limits_on_failure=False)
    _infeasible_joint_limit_state(plant)
    out, _, _ = _solve(plant)
    assert out.fallback and plant.wbc.relaxed_solves == 0


def _build_args(plant: MujocoPlant):
    est = plant._estimate
    com = est.com_in_world[:2]
    command = BalanceCommand(com.copy(), np.array((8.0, 12.0)), com.copy())
    terms = plant.wbc.terms.compute(plant._q, plant._v)
    return (
        terms,
        plant._v,
        plant._q,
        plant.believed_contacts(),
        command,
        plant.wbc.targets,
        np.zeros(3),
        plant._swing,
    )


@pytest.mark.parametrize(("terrain", "support"), [("floor", "both"), ("rock", "right")])
def test_joint_limit_rows_look_ahead_each_joints_horizon(terrain: str, support: str) -> None:
    """The joint-limit rows bound ``qdd`` so that ``q + v T + qdd T^2 / 2`` stays in range, clipped to
    ``limit_qdd_max``, with ``T`` per joint. ``surena3`` stands on bent knees: every joint gets
    ``limit_horizon_s``. Then a horizon drawn per joint is set and the bounds checked against that closed
    form with every joint moving; a horizon <= 0 is refused."""
    plant = _plant(terrain, support)
    wbc, na = plant.wbc, plant.model.nv - 6
    g = wbc.gains
    np.testing.assert_array_equal(wbc.builder.limit_horizon_s, np.full(na, g.limit_horizon_s))
    rng = np.random.default_rng(3)
    horizon = rng.uniform(0.05, 0.3, na)
    wbc.builder.limit_horizon_s = horizon
    plant._v[6:] = rng.uniform(-3.0, 3.0, na)
    problem = wbc.builder.build(*_build_args(plant))[0]
    q, v = plant._q[7:], plant._v[6:]
    for limit, row in ((wbc.builder.q_lower, problem.l), (wbc.builder.q_upper, problem.u)):
        want = np.clip(2.0 * (limit - q - v * horizon) / horizon**2, -g.limit_qdd_max, g.limit_qdd_max)
        np.testing.assert_allclose(row[na : 2 * na], want, rtol=1e-12, atol=1e-9)
    assert np.any(np.abs(problem.l[na : 2 * na]) < g.limit_qdd_max)  # not every row clipped
    horizon[0] = 0.0
    with pytest.raises(ValueError, match="horizon"):
        wbc.builder.limit_horizon_s = horizon


def test_vertical_hinges_posture_weight_grows_with_the_torso_lean() -> None:
    """``w_posture_vertical_lean`` adds ``w * clip((tilt - a) / (b - a), 0, 1)`` to the posture weight of the
    hinges about the vertical (hip, waist and shoulder yaws on SURENA) and of no other joint; upright, the
    problem is the one without it exactly."""
    weight, (start, full) = 2.0, (0.7, 1.2)
    default = _plant("rock", "right").wbc.gains
    assert default.w_posture_vertical_lean == 1.0 and default.posture_vertical_lean_rad == (start, full)
    base = _plant("rock", "right", dataclasses.replace(default, w_posture_vertical_lean=0.0))
    gains = dataclasses.replace(default, w_posture_vertical_lean=weight)
    leaning = _plant("rock", "right", gains)
    names = vertical_hinges(base.model, base.scene.make_data())
    assert set(names) == {
        "left_hip_yaw", "right_hip_yaw", "waist_yaw", "left_shoulder_yaw", "right_shoulder_yaw"
    }  # fmt: skip
    dofs = np.array([base.model.joint(n).dofadr[0] for n in names])  # velocity indices (Pinocchio's too)
    args = _build_args(base)
    p0, _ = base.wbc.builder.build(*args)
    H0, g0 = p0.H.copy(), p0.g.copy()
    p1, _ = leaning.wbc.builder.build(*args)
    np.testing.assert_array_equal(p1.H, H0)  # upright: nothing added
    np.testing.assert_array_equal(p1.g, g0)
    terms, v, q, *rest = args
    posture = leaning.wbc.targets.posture
    kp, kd = gains.posture_kp, gains.posture_kd
    for tilt in (0.9, 1.4):
        c, s = np.cos(tilt), np.sin(tilt)
        rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # the torso pitched by tilt
        leaned = terms._replace(frame_rotation={**terms.frame_rotation, "torso": rotation})
        p0, _ = base.wbc.builder.build(leaned, v, q, *rest)
        H0, g0 = p0.H.copy(), p0.g.copy()
        p1, _ = leaning.wbc.builder.build(leaned, v, q, *rest)
        w = weight * min(1.0, (tilt - start) / (full - start))
        expected_H, expected_g = H0.copy(), g0.copy()
        expected_H[dofs, dofs] += w
        expected_g[dofs] -= w * (kp * (posture[dofs + 1] - q[dofs + 1]) - kd * v[dofs])
        np.testing.assert_allclose(p1.H, expected_H, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p1.g, expected_g, rtol=0, atol=1e-9)
        assert np.count_nonzero(p1.H != H0) == len(dofs)


def test_vertical_lean_posture_range_must_be_ordered() -> None:
    gains = dataclasses.replace(
        _plant("rock", "right").wbc.gains, w_posture_vertical_lean=1.0, posture_vertical_lean_rad=(1.2, 0.7)
    )
    with pytest.raises(ValueError, match="posture_vertical_lean_rad"):
        _plant("rock", "right", gains)
