"""The MPC's QP: ProxQP's solutions checked by KKT residuals and against a second solver (daqp)."""

from ctypes import c_int

import numpy as np
import pytest
from surena_controllers.cp_mpc import CpMpcController
from surena_controllers.cp_mpc.qp import INF, ProxQpWorkspace, QpData

from surena_sim.errors import ControllerError
from surena_sim.state import RobotParams

daqp = pytest.importorskip("daqp")

ROBOT = RobotParams.table_i()


def kkt_residuals(d: QpData, x, y, z_in, z_box):
    """Stationarity, primal infeasibility and complementarity (ProxQP's sign convention: z > 0 upper)."""
    stat = d.H @ x + d.g + d.A.T @ y + d.C.T @ z_in + z_box
    cx = d.C @ x
    prim = max(
        float(np.max(np.abs(d.A @ x - d.b), initial=0.0)),
        float(np.max(np.maximum(d.l - cx, 0.0), initial=0.0)),
        float(np.max(np.maximum(cx - d.u, 0.0), initial=0.0)),
        float(np.max(np.maximum(d.l_box - x, 0.0))),
        float(np.max(np.maximum(x - d.u_box, 0.0))),
    )

    def compl(z, v, lo, hi):
        # a multiplier on a side without a bound is itself the violation (its gap is infinite)
        gap_hi = np.where(hi < INF, hi - v, 1.0 / max(1e-300, 1e-12))
        gap_lo = np.where(lo > -INF, v - lo, 1.0 / max(1e-300, 1e-12))
        up = np.where(z > 0, z * np.abs(gap_hi), 0.0)
        dn = np.where(z < 0, -z * np.abs(gap_lo), 0.0)
        return float(np.max(np.concatenate([up, dn, [0.0]])))

    comp = max(compl(z_in, cx, d.l, d.u), compl(z_box, x, d.l_box, d.u_box))
    return float(np.max(np.abs(stat))), prim, comp


def solve_daqp(d: QpData):
    A = np.vstack([d.A, d.C])
    bu = np.minimum(np.concatenate([d.u_box, d.b, d.u]), 1e30)
    bl = np.maximum(np.concatenate([d.l_box, d.b, d.l]), -1e30)
    sense = np.concatenate([np.zeros(d.n), np.full(len(d.b), 5), np.zeros(len(d.l))]).astype(c_int)
    x, _, flag, info = daqp.solve(d.H, d.g, A, bu, bl, sense)
    assert flag == 1, f"daqp exit flag {flag}"
    lam = np.asarray(info["lam"])
    n, ne = d.n, len(d.b)
    return np.asarray(x), lam[n : n + ne], lam[n + ne :], lam[:n]


def random_states(rng, n, half_width=0.0):
    """States after pushes of up to ~ the capturable size (the CP beyond the CoP limits: active bounds)."""
    for _ in range(n):
        xi = rng.uniform(-1.0, 1.0) * (half_width + 0.04)
        yield np.array(
            [
                xi * rng.uniform(0.0, 0.8),  # c
                xi,  # xi
                rng.uniform(-0.1, 0.1),  # p (clipped below)
                rng.uniform(-60, 60),  # tau
                rng.uniform(-200, 200),  # F
                rng.uniform(-5, 5),  # H
                rng.uniform(-0.3, 0.3),  # theta
            ]
        )


@pytest.mark.parametrize(
    ("params", "bounds", "cp_inside"),
    [
        ({}, (-0.125, 0.125), None),
        ({}, (-0.125, 0.125), (-0.115, 0.115)),
        ({}, (0.0, 0.0), None),
        ({"paper": True}, (-0.125, 0.125), None),
        ({"paper": True}, (0.0, 0.0), None),
    ],
    ids=["default-foot", "default-foot-cp-inside", "default-point", "paper-foot", "paper-point"],
)
def test_proxqp_kkt_and_daqp_agree(params, bounds, cp_inside):
    ctl = CpMpcController(params, ROBOT)
    axis = ctl.axes[0]
    ws = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in)
    rng = np.random.default_rng(7)
    n_active = 0
    n_fallback = 0
    n_states = 14
    for x0 in random_states(rng, n_states, bounds[1]):
        x0 = x0[: axis.model.n_states]
        x0[2] = np.clip(x0[2], *bounds)
        d = axis.qp.build(x0, 0.0, bounds, cp_inside_bounds=cp_inside)
        res = ws.solve(d)
        assert res.ok, res.status
        if res.fallback != "none":
            # the paper's nearly singular cost can exhaust ProxQP's iterations, and so can one warm start
            # from an unrelated state with the CP-inside rows' slack (weight 1e9; none at 1e10 or 3e9): the
            # workspace fell back to daqp, whose plan it returns
            assert params.get("paper") or cp_inside is not None, res.status
            if not params.get("paper"):
                np.testing.assert_allclose(res.z, solve_daqp(d)[0], atol=1e-6)
            n_fallback += 1
            continue
        qp = ws._qp
        z = np.asarray(qp.results.z)
        y = np.asarray(qp.results.y)
        zin, zbox = z[: len(d.l)], z[len(d.l) :]
        scale = 1.0 + np.abs(d.g).max()
        stat, prim, comp = kkt_residuals(d, res.z, y, zin, zbox)
        assert stat <= 1e-5 * scale and prim <= 1e-5 and comp <= 1e-4 * scale, (stat, prim, comp)
        xd, yd, zind, zboxd = solve_daqp(d)
        stat, prim, comp = kkt_residuals(d, xd, yd, zind, zboxd)
        assert stat <= 1e-6 * scale and prim <= 1e-6 and comp <= 1e-5 * scale, (stat, prim, comp)
        if not params.get("paper"):
            # the default cost makes the plan unique: the two plans agree where it matters, the first CoP and
            # torque knots (SI). (The paper's cost leaves the CoP path almost free: KKT residuals only.)
            plan_pq, plan_d = axis.qp.unscale(res.z, x0), axis.qp.unscale(xd, x0)
            assert abs(plan_pq.states[0, 2] - plan_d.states[0, 2]) < 1e-4
            assert abs(plan_pq.states[0, 3] - plan_d.states[0, 3]) < 0.05
        at_box = np.minimum(np.abs(res.z - d.l_box), np.abs(res.z - d.u_box)) < 1e-7
        cz = d.C @ res.z
        at_row = np.minimum(np.abs(cz - d.l), np.abs(cz - d.u)) < 1e-7
        n_active += int(at_box.any() or at_row.any())
    assert n_active + n_fallback >= n_states // 2, (n_active, n_fallback)  # active constraints exercised
    if not params.get("paper"):
        assert n_fallback <= (0 if cp_inside is None else 1), n_fallback


def test_fifty_states_with_active_constraints_default_formulation():
    """50+ random states across the support kinds, ProxQP (warm-started sequence) vs daqp by KKT."""
    ctl = CpMpcController({}, ROBOT)
    rng = np.random.default_rng(11)
    count = 0
    for axis in ctl.axes:
        ws = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in)
        for i in range(26):
            bounds = [(-0.125, 0.125), (0.0, 0.0), (-0.075, 0.075)][i % 3]
            x0 = next(random_states(rng, 1, bounds[1]))
            x0[2] = np.clip(x0[2], *bounds)
            d = axis.qp.build(x0, 0.0, bounds)
            res = ws.solve(d)
            assert res.ok
            xd, *_ = solve_daqp(d)
            plan_pq, plan_d = axis.qp.unscale(res.z, x0), axis.qp.unscale(xd, x0)
            np.testing.assert_allclose(plan_pq.states[:3, 2], plan_d.states[:3, 2], atol=2e-4)
            np.testing.assert_allclose(plan_pq.states[:3, 3], plan_d.states[:3, 3], atol=0.1)
            count += 1
    assert count >= 50


def test_plans_respect_hard_bounds():
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[1]
    x0 = np.array([0.0, 0.12, 0.0, 0.0, 100.0, 0.0, 0.0])
    d = axis.qp.build(x0, 0.0, (-0.075, 0.075))
    res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
    plan = axis.qp.unscale(res.z, x0)
    assert np.all(plan.states[:, 2] <= 0.075 + 1e-6) and np.all(plan.states[:, 2] >= -0.075 - 1e-6)
    assert np.all(np.abs(plan.states[:, 3]) <= 190.0 + 1e-3)
    assert np.all(np.abs(plan.states[:, 6]) <= 1.5 + 1e-4)
    assert plan.angle_slack_rad < 1e-6 and np.max(np.abs(plan.terminal_slack)) < 1e-3


def test_beyond_capturability_uses_slack_and_still_solves():
    """A push no one could survive: the QP stays solvable (slack reported), no exception."""
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[0]
    x0 = np.array([0.0, 0.4, 0.0, 0.0, 3000.0, 0.0, 0.0])
    d = axis.qp.build(x0, 0.0, (0.0, 0.0))
    res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
    assert res.ok
    plan = axis.qp.unscale(res.z, x0)
    assert max(np.max(np.abs(plan.terminal_slack)), plan.angle_slack_rad) > 1e-3
    assert np.all(np.abs(plan.states[:, 3]) <= 190.0 + 1e-3)  # the physical bounds stay hard


def test_two_sided_angle_limits_bound_each_side_on_its_own():
    """``angle_rad = (below, above)``: a CP error driving the flywheel up meets ``above``, not ``below``."""
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[1]
    results = {}
    for sign in (1.0, -1.0):
        x0 = np.array([0.0, sign * 0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
        d = axis.qp.build(x0, 0.0, (-0.075, 0.075), angle_rad=(0.1, 0.3) if sign > 0 else (0.3, 0.1))
        res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
        plan = axis.qp.unscale(res.z, x0)
        theta = plan.states[:, 6]
        assert plan.angle_slack_rad < 1e-6
        # bounded at every other knot (flywheel_angle_stride): between them within the 0.02 rad margin
        assert np.all(theta <= (0.3 if sign > 0 else 0.1) + 0.02)
        assert np.all(theta >= -(0.1 if sign > 0 else 0.3) - 0.02)
        results[sign] = theta
    # the two mirrored problems are the same problem: mirrored plans
    np.testing.assert_allclose(results[1.0], -results[-1.0], atol=1e-4)
    # and the plan used more than the short side's limit on the pushed side
    assert results[1.0].max() > 0.1 + 1e-3


def test_terminal_cop_bounds_end_the_plan_inside_and_leave_the_other_knots_alone():
    """The last CoP knot (and so, ``xi_N = p_N``, the CP) keeps inside; the earlier knots may use the edge."""
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[0]
    # CP near the front edge after a push, the flywheel already leaning forward: the plan holds the CoP there
    x0 = np.array([0.09, 0.112, 0.115, 0.0, 0.0, 0.0, 1.2])
    plans = {}
    for name, terminal in (("edge", None), ("inside", (-0.095, 0.095))):
        d = axis.qp.build(x0, 0.0, (-0.115, 0.115), terminal_cop_bounds=terminal)
        assert d.u_box[axis.qp.n_u - 2] * axis.qp.D[axis.qp.n_u - 2] == pytest.approx(
            0.115 if terminal is None else 0.095
        )
        res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
        assert res.ok
        plans[name] = axis.qp.unscale(res.z, x0)
    inside = plans["inside"]
    assert inside.states[-1, 2] <= 0.095 + 1e-6
    assert abs(inside.states[-1, 1] - inside.states[-1, 2]) < 1e-3  # the CP ends on the CoP
    assert inside.states[:-1, 2].max() > 0.095 + 1e-3  # earlier knots still hold the CoP beyond it
    assert np.max(np.abs(inside.terminal_slack)) < 1e-3


def test_terminal_cop_bounds_outside_the_box_are_clipped_into_it():
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[1]
    x0 = np.zeros(7)
    d = axis.qp.build(x0, 0.0, (0.0, 0.0), terminal_cop_bounds=(0.01, -0.01))  # a point: nothing to keep
    k = axis.qp.n_u - 2
    assert d.l_box[k] * axis.qp.D[k] == pytest.approx(0.0) and d.u_box[k] * axis.qp.D[k] == pytest.approx(0.0)


def test_a_constant_theta_offset_is_the_same_qp_as_the_angle_shifted_by_it():
    """Closed form: theta enters nothing but the angle rows, so offsetting every knot's predicted angle by c
    is the QP of the initial angle shifted by c (both well inside the limits)."""
    ctl = CpMpcController({}, ROBOT)
    for axis in ctl.axes:
        x0 = np.array([0.01, 0.05, 0.0, 20.0, 100.0, 3.0, 0.1])
        shifted = x0.copy()
        shifted[6] += 0.2
        n_knots = axis.qp.prediction.n_steps
        a = axis.qp.build(x0, 0.0, (-0.075, 0.075), theta_offset=np.full(n_knots, 0.2))
        b = axis.qp.build(shifted, 0.0, (-0.075, 0.075))
        np.testing.assert_allclose(a.g, b.g, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.l, b.l, rtol=1e-12)
        np.testing.assert_allclose(a.u, b.u, rtol=1e-12)
        np.testing.assert_array_equal(a.b, b.b)


def test_a_rising_theta_offset_makes_the_plan_lean_less():
    """The torso moving faster than ``H / I`` (a positive residual rate, 0.15 rad more over the horizon): the
    plan's own angle, the part its torques make, ends lower."""
    ctl = CpMpcController({}, ROBOT)
    axis = ctl.axes[0]
    x0 = np.array([0.0, 0.09, 0.0, 0.0, 0.0, 0.0, 0.0])
    times = np.cumsum(axis.qp.prediction.steps_s)
    ends = {}
    for name, offset in (("none", None), ("rising", 0.5 * 0.3 * -np.expm1(-times / 0.3))):
        d = axis.qp.build(x0, 0.0, (-0.075, 0.075), theta_offset=offset)
        res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
        assert res.ok
        ends[name] = axis.qp.unscale(res.z, x0).states[:, 6]
    assert ends["none"].max() > 0.05  # the CP error made it lean
    assert ends["rising"].max() < ends["none"].max()
    assert ends["rising"][-1] < ends["none"][-1] - 0.05


def _receding_return(room_rad: float, seconds: float, cap: tuple[float, float] = (1.2, 1.2)) -> np.ndarray:
    """The x axis's receding-horizon plan, re-solved every 10 ms on a point support from rest with the torso
    leaning -0.318 rad beyond a 0.13 rad bound (a split that gives the pitch little; ``cap`` the lean the
    robot's limits leave), each solve starting from its own plan's state 10 ms on; returns the angle after
    each re-solve."""
    ctl = CpMpcController({"flywheel_return_room": room_rad}, ROBOT)
    axis = ctl.axes[0]
    knots = ctl.knot_times_s
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.318])
    workspace = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in)
    angles = []
    for _ in range(round(seconds / 0.01)):
        d = axis.qp.build(
            x, 0.0, (0.0, 0.0), angle_rad=(0.13, 0.13), terminal_cop_bounds=(0.0, 0.0), room_cap_rad=cap
        )
        plan = axis.qp.unscale(workspace.solve(d).z, x)
        # the plan leans further than now by the room at most (1 mrad at least), never past the cap
        # (bounded at every other knot: between them within the 0.02 rad margin)
        bound = max(0.13, -x[6] + 1e-3, min(-x[6] + room_rad, cap[0]))
        assert np.all(plan.states[:, 6] >= -bound - 0.02)
        states = np.vstack([x, plan.states])
        x = np.array([np.interp(0.01, knots, states[:, j]) for j in range(states.shape[1])])
        angles.append(x[6])
    return np.array(angles)


def test_return_room_lets_a_lean_past_its_bound_start_back_at_once():
    """On a point the return from a lean starts with a turn further into it. Bounded at the current angle
    (1 mrad of room) the plan can only creep there and puts the return at the end of its horizon; with
    0.05 rad it turns at once and is within 0.1 rad by 1.5 s."""
    tight = _receding_return(1e-3, 1.5)
    roomy = _receding_return(0.05, 1.5)
    assert abs(tight[99]) > 0.3 and abs(tight[-1]) > 0.15  # still leaning after 1 s, halfway at 1.5 s
    assert abs(roomy[99]) < 0.25 and abs(roomy[-1]) < 0.1
    assert roomy.min() < -0.318 - 0.01  # it did turn further in first
    # the room never reaches past the robot's own lean: capped at the current angle, it is the tight plan
    np.testing.assert_allclose(_receding_return(0.05, 0.3, cap=(0.3, 0.3)), tight[:30], atol=1e-9)


def test_return_room_must_be_positive():
    with pytest.raises(ControllerError, match="flywheel_return_room"):
        CpMpcController({"flywheel_return_room": 0.0}, ROBOT)


def _plan_from_a_lean_with_the_cp_near_the_edge(cp_inside):
    """The CP 2 mm inside the usable front edge after a push, the CoP on that edge, the flywheel leaning
    1 rad forward and turning back (-2 N m s): the state the Unitree H1 reached on the floor (67.5 deg)."""
    axis = CpMpcController({}, ROBOT).axes[0]
    assert axis.qp.cp_inside  # the default QP carries the rows (off unless bounds are given)
    x0 = np.array([0.105, 0.113, 0.115, 0.0, 0.0, -2.0, 1.0])  # c, xi, p, tau, f, H, theta
    lo, hi = -0.115, 0.115
    data = axis.qp.build(
        x0,
        0.0,
        (lo, hi),
        torque_Nm=190.0,
        angle_rad=(1.46, 1.46),
        terminal_cop_bounds=(lo + 0.02, hi - 0.02),
        cp_inside_bounds=cp_inside,
    )
    result = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(data)
    assert result.ok
    return x0, axis.qp.unscale(result.z, x0)


def test_the_cp_inside_rows_keep_a_returning_plan_from_taking_the_cp_out():
    """Without the rows the plan returns the torso first and takes the CP past the CoP's reach (the flywheel
    to fetch it later); with them (1 cm inside, the default slack weight 1e9) it lets the CP at most 1 mm
    further out than it is (0.8 mm measured; 6.7 mm without the rows), the slack is the largest excursion at
    the rows' knots, it turns further into the lean at once (+3.6 N m measured) to bring the CP in, and the
    CP ends inside. (With the first weight, 1e10: no further out at all, +10 N m.)"""
    x0, free = _plan_from_a_lean_with_the_cp_near_the_edge(None)
    assert free.states[:, 1].max() > x0[1] + 5e-3 and abs(free.cp_inside_slack_m) < 1e-9
    x0, kept = _plan_from_a_lean_with_the_cp_near_the_edge((-0.105, 0.105))
    assert kept.states[:, 1].max() <= x0[1] + 1e-3
    knots = CpMpcController({}, ROBOT).axes[0].qp.cp_inside_knots
    assert len(knots) == 15 and knots[-1] == len(kept.states) - 1
    assert kept.cp_inside_slack_m == pytest.approx(kept.states[knots, 1].max() - 0.105, abs=1e-6)
    assert kept.states[0, 3] > free.states[0, 3] + 2.0  # the hip strategy fetches the CP first
    assert kept.states[-1, 1] <= 0.095 + 1e-4


def test_cp_inside_rows_off_give_the_plan_without_them():
    """Rows built but off (``cp_inside_bounds=None``) are the QP without rows: the same plan."""
    with_rows = CpMpcController({}, ROBOT).axes[0]
    without = CpMpcController({"cp_inside_margin": None}, ROBOT).axes[0]
    assert with_rows.qp.cp_inside and not without.qp.cp_inside
    assert with_rows.qp.n_z == without.qp.n_z + 1
    rng = np.random.default_rng(3)
    for x0 in random_states(rng, 5, 0.125):
        x0[2] = np.clip(x0[2], -0.125, 0.125)
        plans = []
        for axis in (with_rows, without):
            d = axis.qp.build(x0, 0.0, (-0.125, 0.125))
            res = ProxQpWorkspace(axis.qp.n_z, axis.qp.n_eq, axis.qp.n_in).solve(d)
            assert res.ok
            plans.append(axis.qp.unscale(res.z, x0))
        np.testing.assert_allclose(plans[0].states, plans[1].states, atol=1e-5)
