"""cp_mpc as a controller: parameters, registry, axis pairing, diagnostics, the infeasible case."""

import dataclasses

import numpy as np
import pytest
from surena_controllers.cp_mpc import CpMpcController
from surena_controllers.cp_mpc.controller import PushEvent, PushOver

from surena_sim.controller import BalanceController, build_controller
from surena_sim.errors import ControllerError
from surena_sim.flywheel import FlywheelLimits, LeanMap
from surena_sim.state import FootWrench, RobotParams, StateEstimate
from surena_sim.support import SupportPolygon

ROBOT = RobotParams.table_i()
ROCK = SupportPolygon.from_points(np.array([[0.0, -0.1]]))


def estimate(t=0.0, com=(0.0, -0.1), vel=(0.0, 0.0), support=ROCK, push=None):
    m, w = ROBOT.mass_kg, ROBOT.omega_radps
    com, vel = np.asarray(com, float), np.asarray(vel, float)
    return StateEstimate(
        time_s=t,
        com_in_world=np.array([*com, 0.75]),
        com_velocity_in_world=np.array([*vel, 0.0]),
        linear_momentum_in_world=np.array([*(m * vel), 0.0]),
        angular_momentum_about_com_in_world=np.zeros(3),
        angular_momentum_rate_about_com_in_world=np.zeros(3),
        capture_point_in_world=com + vel / w,
        cop_in_world=support.center_in_world.copy(),
        cmp_in_world=support.center_in_world.copy(),
        ground_reaction_force_in_world=np.array([0.0, 0.0, m * 9.81]),
        support=support,
        omega_radps=w,
        push_force_true_in_world=push,
    )


def test_is_a_balance_controller_with_frozen_params():
    ctl = CpMpcController({}, ROBOT)
    assert isinstance(ctl, BalanceController)
    with pytest.raises(AttributeError):
        ctl.params.step = 0.1
    assert ctl.params.step == 0.05 and ctl.params.horizon == 1.5 and ctl.limits.torque_Nm == (190.0, 190.0)
    assert ctl.params.w_torque_rate is None and ctl.params.w_cp == (1e6, 1e6)
    assert ctl.params.torque_rate_weights(ctl.robot) == pytest.approx((1.0, 0.1))  # Table I's 98 kg
    assert len(ctl.steps_s) == 30 and ctl.steps_s.sum() == pytest.approx(1.5)


@pytest.mark.parametrize(
    "params",
    [
        {"no_such_key": 1.0},
        {"step": -0.05},
        {"step": "fast"},
        {"terminal": "never"},
        {"push_model": "guess"},
        {"w_cp": [1.0]},
        {"first_step": 0.2},
        {"terminal_cop_margin": -0.01},
        {"flywheel_rate_residual": -0.3},
        {"torque_limit": -1.0},
        {"oracle": 1},
        {"support_margin_double": -0.01},
        {"w_torque_rate_return": [0.1, 0.0]},
        {"return_after": 0.0},
    ],
)
def test_bad_params_raise_controller_error(params):
    with pytest.raises(ControllerError):
        CpMpcController(params, ROBOT)


def test_registered_entry_point_builds():
    ctl = build_controller("cp_mpc", {"torque_limit": 150.0}, ROBOT)
    assert isinstance(ctl, CpMpcController) and ctl.params.torque_limit == 150.0


def test_oracle_param_sets_wants_oracle():
    assert CpMpcController({"oracle": True}, ROBOT).wants_oracle
    assert not CpMpcController({}, ROBOT).wants_oracle


def test_paper_mode_drops_the_flywheel_states_and_uses_uniform_steps():
    ctl = CpMpcController({"paper": True}, ROBOT)
    assert ctl.axes[0].model.n_states == 5 and ctl.terminal == "paper"
    np.testing.assert_allclose(ctl.steps_s, 0.05)


@pytest.mark.parametrize("oracle", [True, False])
def test_axis_pairing_and_signs(oracle):
    """A +x push is met by +Hdot_y (CMP ahead of the CoP), a +y push by -Hdot_x (cmp_y = p_y - Hdot_x/Fz)."""
    for push, check in [
        ((300.0, 0.0), lambda tq: tq[1] > 0.1 and abs(tq[0]) < 1e-6),
        ((0.0, 300.0), lambda tq: tq[0] < -0.1 and abs(tq[1]) < 1e-6),
    ]:
        ctl = CpMpcController({"oracle": oracle}, ROBOT)
        ctl.reset(estimate())
        m, w = ROBOT.mass_kg, ROBOT.omega_radps
        # a push has acted for 10 ms: the CoM moved a little and gained velocity
        vel = np.array(push) * 0.01 / m
        est = estimate(
            0.01,
            com=(0.0 + vel[0] * 0.005, -0.1 + vel[1] * 0.005),
            vel=vel,
            push=np.array([*push, 0.0]) if oracle else None,
        )
        if not oracle:  # the estimator needs the momentum change: step once at t = 0.01 from rest
            ctl.step(estimate(0.0))
        cmd = ctl.step(est)
        assert check(cmd.flywheel_torque_ref), cmd.flywheel_torque_ref
        expected_cmp = cmd.cop_ref_in_world + np.array(
            [cmd.flywheel_torque_ref[1], -cmd.flywheel_torque_ref[0]]
        ) / (m * 9.81)
        np.testing.assert_allclose(cmd.cmp_ref_in_world, expected_cmp, atol=1e-12)
        assert w > 0


def test_diagnostics_report_solve_time_and_status():
    ctl = CpMpcController({}, ROBOT)
    ctl.reset(estimate())
    cmd = ctl.step(estimate(0.0))
    for key in ("solve_us", "iterations", "slack", "status"):
        assert key in cmd.diagnostics
    assert cmd.diagnostics["solve_us"] > 0 and cmd.diagnostics["status"] == 0.0
    # between re-solves no solve is reported
    assert "solve_us" not in ctl.step(estimate(0.001)).diagnostics


def test_unsurvivable_state_returns_a_command_and_reports_slack():
    ctl = CpMpcController({"oracle": True}, ROBOT)
    ctl.reset(estimate())
    cmd = ctl.step(estimate(0.0, com=(0.1, -0.1), vel=(1.5, 0.0), push=np.array([2000.0, 0.0, 0.0])))
    assert np.all(np.isfinite(cmd.cop_ref_in_world)) and np.all(np.isfinite(cmd.flywheel_torque_ref))
    assert cmd.diagnostics["slack_used"] == 1.0
    assert max(cmd.diagnostics["slack"], cmd.diagnostics["angle_slack_rad"]) > 1e-3
    assert abs(cmd.flywheel_torque_ref[1]) <= 190.0 + 1e-6


def test_push_event_direction_is_the_impulse_not_the_decaying_tail():
    """A 0.05 s push along 67.5 deg, then a tail along +x (its y part decayed first): the event's impulse
    keeps pointing along the push (within a degree); a quiet gap longer than ``gap_s`` starts a new event."""
    event = PushEvent(threshold_N=20.0)
    push = 1363.0 * np.array([np.cos(np.radians(67.5)), np.sin(np.radians(67.5))])
    t = 0.0
    for _ in range(50):
        t += 1e-3
        assert event.update(t, push)
    for tail in ([40.0, 5.0], [30.0, 0.0], [25.0, -3.0]):
        t += 1e-3
        assert event.update(t, np.array(tail))
    angle = np.degrees(np.arctan2(event.impulse_Ns[1], event.impulse_Ns[0]))
    assert angle == pytest.approx(67.5, abs=1.0)
    assert np.linalg.norm(event.impulse_Ns) == pytest.approx(1363.0 * 0.05, rel=0.05)
    t += 1e-3
    assert not event.update(t, np.array([5.0, 5.0]))  # quiet: the impulse is kept
    assert np.linalg.norm(event.impulse_Ns) > 60.0
    t += 2 * event.gap_s
    assert event.update(t, np.array([0.0, -100.0]))  # loud after a long gap: a new event
    assert event.impulse_Ns[0] == 0.0 and event.impulse_Ns[1] < 0.0


def test_unset_torque_rate_weights_scale_with_the_robot_mass_and_given_ones_do_not():
    """The default torque-rate weights are set for Table I's 98 kg: a robot a third as heavy makes torques a
    third as large, so its weights are 9x (the same torque jerk relative to its weight costs the same)."""
    light = dataclasses.replace(ROBOT, mass_kg=ROBOT.mass_kg / 3.0)
    unset = CpMpcController({}, ROBOT).params
    assert unset.torque_rate_weights(light) == pytest.approx((9.0, 0.9))
    given = CpMpcController({"w_torque_rate": [2.0, 0.5]}, ROBOT).params
    assert given.torque_rate_weights(light) == (2.0, 0.5) and given.torque_rate_weights(ROBOT) == (2.0, 0.5)
    assert CpMpcController({"paper": True}, ROBOT).params.torque_rate_weights(light) == (3.0, 1.0)


def test_flywheel_momentum_weights_scale_with_the_robot_mass():
    """The momentum weights are set for Table I's 98 kg: a robot a third as heavy gets 9x, on every support,
    in the QPs the controller builds (Table I's own mass: exactly the parameters)."""
    light = dataclasses.replace(ROBOT, mass_kg=ROBOT.mass_kg / 3.0)
    params = CpMpcController({}, ROBOT).params
    assert params.flywheel_momentum_weights(ROBOT) == (300.0, 100.0)
    assert params.flywheel_momentum_weights(ROBOT, point=True) == (300.0, 100.0)
    assert params.flywheel_momentum_weights(light) == pytest.approx((2700.0, 900.0))
    assert params.flywheel_momentum_weights(light, point=True) == pytest.approx((2700.0, 900.0))
    point = CpMpcController({"w_flywheel_momentum_point": [300.0, 1000.0]}, ROBOT).params
    assert point.flywheel_momentum_weights(light, point=True) == pytest.approx((2700.0, 9000.0))
    ctl = CpMpcController({}, light)
    assert [ax.qp.weights.flywheel_momentum for ax in ctl.axes] == pytest.approx([2700.0, 900.0])


def _plan_from_the_stranded_state(w_cp: float) -> np.ndarray:
    """The CP planned from a state the full body reached on the floor (135 deg, 1560 N): the CP 4 mm inside
    the usable heel edge, the torso 0.30 rad back with -0.62 N m s of momentum, the CoP on that edge."""
    ctl = CpMpcController({"w_cp": [w_cp, w_cp]}, ROBOT)
    ax = ctl.axes[0]
    x0 = np.array([-0.118, -0.1174, -0.1218, 2.41, 0.0, -0.62, -0.3035])  # c, xi, p, tau, f, H, theta
    lo, hi = -0.1218, 0.1163
    data = ax.qp.build(
        x0, 0.0, (lo, hi), torque_Nm=190.0, angle_rad=(1.46, 1.46), terminal_cop_bounds=(lo + 0.02, hi - 0.02)
    )
    result = ax.workspace.solve(data)
    assert result.ok
    return ax.qp.unscale(result.z, x0).states[:, 1]


def test_a_cp_stranded_on_the_usable_edge_is_planned_back_inside():
    """With the default CP weight (1e6) the plan moves the stranded CP inward from its first step and ends
    it 8 cm inside; with the former 1e5 the flywheel's angle cost (3e5 / rad^2 at 0.3 rad) wins: the plan
    returns the torso first and takes the CP past the usable edge, and since the body did not return the
    torso as planned every re-solve planned the same (the floor's 135 / 225 deg pushes ended so)."""
    assert CpMpcController({}, ROBOT).params.w_cp == (1e6, 1e6)
    xi = _plan_from_the_stranded_state(1e6)
    assert np.all(np.diff(xi) > -1e-5) and xi[-1] > -0.04
    former = _plan_from_the_stranded_state(1e5)
    assert former.min() < -0.1218 - 1e-3


def test_the_momentum_weights_follow_the_support_kind():
    """On a point support (the rock) the plan weighs the flywheel momentum with ``w_flywheel_momentum_point``,
    on a line or area support with ``w_flywheel_momentum``; the choice is made at ``reset``."""
    ctl = CpMpcController(
        {"w_flywheel_momentum": [300.0, 100.0], "w_flywheel_momentum_point": [300.0, 1000.0]}, ROBOT
    )
    assert [ax.qp.weights.flywheel_momentum for ax in ctl.axes] == [300.0, 100.0]
    ctl.reset(estimate(support=ROCK))
    assert [ax.qp.weights.flywheel_momentum for ax in ctl.axes] == [300.0, 1000.0]
    ctl.step(estimate(t=0.0, support=ROCK))  # the rebuilt axes solve
    assert ctl.n_solves == 1 and ctl.n_failures == 0
    sole = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)
    ctl.reset(estimate(com=(0.0, -0.1), support=sole))
    assert [ax.qp.weights.flywheel_momentum for ax in ctl.axes] == [300.0, 100.0]


def test_the_angle_weights_follow_the_support_kind():
    """``w_flywheel_angle_point`` on a point support, ``w_flywheel_angle`` on the others (chosen at
    ``reset``), and the rebuilt QP's angle cost is that weight."""
    ctl = CpMpcController({"w_flywheel_angle": [3e5, 1e5], "w_flywheel_angle_point": [1e6, 3e5]}, ROBOT)
    assert [ax.qp.weights.flywheel_angle for ax in ctl.axes] == [3e5, 1e5]
    ctl.reset(estimate(support=ROCK))
    assert [ax.qp.weights.flywheel_angle for ax in ctl.axes] == [1e6, 3e5]
    ctl.step(estimate(t=0.0, support=ROCK))
    assert ctl.n_solves == 1 and ctl.n_failures == 0
    sole = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)
    ctl.reset(estimate(com=(0.0, -0.1), support=sole))
    assert [ax.qp.weights.flywheel_angle for ax in ctl.axes] == [3e5, 1e5]
    # a torso 0.12 rad over, at rest, the CP on the rock: both plans first turn further into the lean (the
    # return on a point starts so) and return late; the heavier angle cost ends the horizon nearer upright
    # (0.031 against 0.061 rad when this was written)
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.12])  # c, xi, p, tau, f, H, theta
    end_angle = []
    for weights in ([3e5, 1e5], [1e6, 3e5]):
        point = CpMpcController({"w_flywheel_angle_point": weights}, ROBOT)
        point.reset(estimate(support=ROCK))
        ax = point.axes[0]
        result = ax.workspace.solve(ax.qp.build(x0, 0.0, (0.0, 0.0), torque_Nm=190.0, angle_rad=(1.4, 1.4)))
        assert result.ok
        end_angle.append(float(ax.qp.unscale(result.z, x0).states[-1, -1]))
    assert 0.0 < end_angle[1] < 0.7 * end_angle[0]


def _feet(*loaded: str) -> dict[str, FootWrench]:
    w = 98.0 * 9.81 / max(len(loaded), 1)
    return {
        side: FootWrench(
            np.array([0.0, 0.0, w if side in loaded else 0.0]),
            np.zeros(3),
            np.array([0.0, y, 0.0]),
            np.array([0.0, y]) if side in loaded else np.full(2, np.nan),
            side in loaded,
        )
        for side, y in (("left", 0.1), ("right", -0.1))
    }


def test_the_inset_on_two_feet_is_support_margin_double():
    """Both soles loaded at ``reset``: the plan's CoP stays ``support_margin_double`` inside the polygon's
    edges; one sole: ``support_margin``; unset (the default): ``support_margin`` on both. The whole-body layer
    holds the same object (its identity kept)."""
    both = SupportPolygon.rectangle(np.array([0.0, 0.0]), 0.25, 0.35)
    sole = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)
    ctl = CpMpcController({"support_margin_double": 0.03}, ROBOT)
    inset = ctl.usable_support
    assert ctl.params.support_margin == 0.01
    on_both = dataclasses.replace(
        estimate(com=(0.0, 0.0), support=both), foot_wrenches=_feet("left", "right")
    )
    ctl.reset(on_both)
    lo, hi = ctl.usable_support(both).bounds()
    assert ctl.usable_support is inset
    np.testing.assert_allclose([*lo, *hi], [-0.095, -0.145, 0.095, 0.145], atol=1e-12)
    ctl.step(on_both)
    assert ctl.n_solves == 1 and ctl.n_failures == 0
    ctl.reset(dataclasses.replace(estimate(support=sole), foot_wrenches=_feet("right")))
    lo, hi = ctl.usable_support(sole).bounds()
    np.testing.assert_allclose([*lo, *hi], [-0.115, -0.165, 0.115, -0.035], atol=1e-12)
    same = CpMpcController({}, ROBOT)
    assert same.params.support_margin_double is None  # off by default: one inset
    same.reset(on_both)
    lo, hi = same.usable_support(both).bounds()
    np.testing.assert_allclose([*lo, *hi], [-0.115, -0.165, 0.115, 0.165], atol=1e-12)


def test_a_push_is_over_when_its_low_passed_estimate_has_been_quiet():
    """Nothing is over before a push; 30 N noise peaks on a 10 N bias (the realistic set's estimate after a
    push) keep the per-sample loudness flickering but not the low-passed estimate; a new push restarts."""
    over = PushOver(threshold_N=20.0, after_s=1.0)
    rng = np.random.default_rng(0)
    assert not any(over.update(0.001 * k, np.array([10.0, 0.0])) for k in range(2000))
    assert not over.update(2.0, np.array([500.0, 0.0]))  # a 50 ms push
    for k in range(1, 50):
        over.update(2.0 + 0.001 * k, np.array([500.0, 0.0]))
    states, loud_samples = [], 0
    for k in range(50, 3000):
        noise = rng.normal(0.0, 8.0, 2) + (np.array([25.0, 0.0]) if k % 97 == 0 else 0.0)
        force = np.array([10.0, 0.0]) + noise
        loud_samples += np.hypot(*force) > 20.0
        states.append(over.update(2.0 + 0.001 * k, force))
    assert loud_samples > 50  # the per-sample estimate crosses 20 N again and again
    first = states.index(True)
    # over after the push (50 ms), the low-pass's decay from 500 N to 20 N (0.3 s) and 1 s; for good
    assert 1.3 <= 0.001 * (first + 50) <= 1.4 and all(states[first:])
    again = [over.update(5.0 + 0.001 * k, np.array([300.0, 0.0])) for k in range(20)]
    assert not again[-1] and sum(again) < 10  # a new push: not over within a few ms of it
    over.reset()
    assert not over.update(6.0, np.zeros(2))


def test_on_a_point_the_return_weights_follow_the_push():
    """On the rock the torque-rate weights drop to ``w_torque_rate_return`` (scaled by the mass like the
    default) once the push estimate has been quiet ``return_after`` seconds, and come back with the next push;
    never before the first push, never off a point; the plans carried over."""
    ctl = CpMpcController({}, ROBOT)
    default = [1.0, 0.1]
    weights = lambda c: [ax.qp.weights.torque_rate for ax in c.axes]  # noqa: E731
    push = np.array([300.0, 0.0, 0.0])
    ctl.reset(estimate(support=ROCK))
    for k in range(150):  # 1.5 s at 100 Hz before any push: quiet, but nothing to return from
        ctl.step(estimate(t=0.01 * k, support=ROCK))
    assert weights(ctl) == default
    oracle = CpMpcController({"oracle": True}, ROBOT)  # the true push as its estimate
    oracle.reset(estimate(support=ROCK))
    for k in range(300):
        t = 0.01 * k
        oracle.step(estimate(t=t, support=ROCK, push=push if 1.5 <= t < 1.55 else None))
        if abs(t - 2.5) < 1e-9:  # 0.96 s after the last loud sample
            assert weights(oracle) == default
    assert weights(oracle) == pytest.approx([0.01, 0.001])
    plan = oracle.axes[0].plan
    assert plan is not None
    oracle.step(estimate(t=3.0, support=ROCK, push=push))
    assert weights(oracle) == default and oracle.n_failures == 0
    light = dataclasses.replace(ROBOT, mass_kg=ROBOT.mass_kg / 3.0)
    assert oracle.params.torque_rate_weights(light, returning=True) == pytest.approx((0.09, 0.009))
    sole = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)
    flat = CpMpcController({"oracle": True}, ROBOT)
    flat.reset(estimate(support=sole))
    for k in range(300):
        t = 0.01 * k
        flat.step(estimate(t=t, support=sole, push=push if 1.5 <= t < 1.55 else None))
    assert weights(flat) == default


def test_the_return_weights_plan_a_firmer_return_of_a_lean_on_the_rock():
    """A torso 0.12 rad over at rest on the rock: with the return's torque-rate weight the plan asks larger
    torques and ends its horizon nearer upright (max |tau| 14.0 against 4.4 N m, end 0.033 against 0.061
    rad when this was written)."""
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.12])  # c, xi, p, tau, f, H, theta
    out = []
    for returning in (False, True):
        ctl = CpMpcController({}, ROBOT)
        ctl.reset(estimate(support=ROCK))
        ax = ctl._make_axes(point=True, returning=returning)[0]
        result = ax.workspace.solve(ax.qp.build(x0, 0.0, (0.0, 0.0), torque_Nm=190.0, angle_rad=(1.4, 1.4)))
        assert result.ok
        states = ax.qp.unscale(result.z, x0).states
        out.append((float(np.abs(states[:, 3]).max()), float(states[-1, -1])))
    (tau_default, end_default), (tau_return, end_return) = out
    assert tau_return > 1.5 * tau_default and 0.0 < end_return < 0.8 * end_default


def test_the_lean_map_gives_the_plan_the_equivalent_flywheels_angle():
    """Roll: 14 kg m^2 over 0.5 rad then 5 over 0.6 (the equivalent 1.1 rad reached at the ranges' end);
    pitch: one stage (the lean is the angle). The plan's angle state and its room follow the map."""
    lean = LeanMap(
        (((0.0, 0.5, 1.1), (0.0, 0.5, 1.1)), ((0.0, 1.5), (0.0, 1.5))),
        (((0.0, 0.77, 1.1), (0.0, 0.77, 1.1)), ((0.0, 1.5), (0.0, 1.5))),
    )
    limits = FlywheelLimits(angle_rad=(1.1, 1.5), angle_shape="box")
    robot = dataclasses.replace(ROBOT, flywheel_lean=lean, flywheel_limits=limits)
    est = dataclasses.replace(estimate(), torso_tilt_in_world=np.array([0.25, -0.3]))
    force = np.zeros(3)
    mapped = CpMpcController({"flywheel_lean_map": True}, robot)
    plain = CpMpcController({}, robot)
    overridden = CpMpcController({"flywheel_lean_map": True, "flywheel_angle_limit": 1.0}, robot)
    # the x axis's angle state is the pitch, the y axis's minus the roll
    assert mapped._axis_state(est, 0, force)[-1] == pytest.approx(-0.3)
    assert mapped._axis_state(est, 1, force)[-1] == pytest.approx(-0.385)  # 1.1 * 14 * 0.25 / 10
    assert plain._axis_state(est, 1, force)[-1] == pytest.approx(-0.25)
    assert overridden._axis_state(est, 1, force)[-1] == pytest.approx(-0.25)  # other limits: no map
    # a disc: the pitch's room is what the roll leaves, the mapped roll on the map
    disc = dataclasses.replace(robot, flywheel_limits=dataclasses.replace(limits, angle_shape="disc"))
    for params, roll in (({"flywheel_lean_map": True}, 0.385), ({}, 0.25)):
        (below, above), _ = CpMpcController(params, disc)._room_caps(est, 0.0)
        assert below == pytest.approx(above) == pytest.approx(1.5 * np.sqrt(1.0 - (roll / 1.1) ** 2))


def test_the_robot_params_carry_the_lean_map_on_the_full_body_only():
    from surena_sim.plants import robot_params_for
    from surena_sim.scenario import load_scenario

    full = robot_params_for(load_scenario("paper-rock"))
    lipm = robot_params_for(load_scenario("paper-rock", ['sim.plant="lipm"']))
    assert full.flywheel_lean is not None and lipm.flywheel_lean is None
    assert full.flywheel_inertia_kgm2 == lipm.flywheel_inertia_kgm2
    limits = full.flywheel
    # the map ends at each sign's angle limit: the body at its ranges is the flywheel at its limit
    np.testing.assert_allclose(
        full.flywheel_lean.equivalent(np.array(limits.angle_rad)), limits.angle_rad, rtol=1e-12
    )
    np.testing.assert_allclose(
        full.flywheel_lean.equivalent(-np.array(limits.angle_toward_negative_rad)),
        -np.array(limits.angle_toward_negative_rad),
        rtol=1e-12,
    )


def _pushed(t, mass_kg):
    """An estimate 10 ms into a +x, +y push (the CoM moving), computed with a model of ``mass_kg``."""
    vel = np.array([0.3, 0.2])
    est = estimate(t, com=(0.002, -0.098), vel=vel, push=np.array([400.0, 300.0, 0.0]))
    return dataclasses.replace(est, model_mass_kg=mass_kg)


def test_the_plan_follows_the_estimators_model_mass_beyond_the_tolerance():
    heavy = dataclasses.replace(
        ROBOT,
        mass_kg=ROBOT.mass_kg * 1.05,
        flywheel_inertia_kgm2=tuple(1.05 * x for x in ROBOT.flywheel_inertia_kgm2),
    )
    following = CpMpcController({"oracle": True, "model_mass_tolerance": 0.005}, heavy)
    following.reset(estimate())
    cmd = following.step(_pushed(0.0, ROBOT.mass_kg))  # the estimator has weighed the robot: 5 % lighter
    assert following.n_model_updates == 1 and following.built_robot is heavy
    assert following.robot.mass_kg == ROBOT.mass_kg and following.normal_force_N == pytest.approx(
        ROBOT.weight_N
    )
    np.testing.assert_allclose(following.robot.flywheel_inertia_kgm2, ROBOT.flywheel_inertia_kgm2, rtol=1e-12)
    assert following.estimator.mass_kg == ROBOT.mass_kg
    # an independent build for the adapted robot plans the same command from the same state
    direct = CpMpcController({"oracle": True}, ROBOT)
    direct.reset(estimate())
    ref = direct.step(_pushed(0.0, ROBOT.mass_kg))
    np.testing.assert_allclose(cmd.cop_ref_in_world, ref.cop_ref_in_world, atol=1e-9)
    np.testing.assert_allclose(cmd.flywheel_torque_ref, ref.flywheel_torque_ref, rtol=1e-6, atol=1e-6)
    for a, b in zip(following.axes, direct.axes, strict=True):  # the whole planned torque path
        np.testing.assert_allclose(a.knots_tau, b.knots_tau, rtol=1e-5, atol=1e-3)
    # and it differs from the belief's plan: the test can fail
    stale = CpMpcController({"oracle": True}, heavy)  # the default: the model as built
    stale.reset(estimate())
    stale.step(_pushed(0.0, ROBOT.mass_kg))
    assert stale.n_model_updates == 0 and stale.robot is heavy
    gap = max(np.max(np.abs(a.knots_tau - b.knots_tau)) for a, b in zip(stale.axes, direct.axes, strict=True))
    assert gap > 1.0, gap
    # a mass within the tolerance leaves the model; a new run starts from the built one
    following.step(_pushed(0.01, ROBOT.mass_kg * 1.004))
    assert following.n_model_updates == 1 and following.robot.mass_kg == ROBOT.mass_kg
    following.reset(estimate())
    assert following.robot is heavy and following.normal_force_N == heavy.weight_N


def test_model_mass_tolerance_must_be_non_negative():
    with pytest.raises(ControllerError, match="model_mass_tolerance"):
        CpMpcController({"model_mass_tolerance": -0.01}, ROBOT)


def _cp_rows_on(ctl, index: int = 0) -> bool:
    """Whether the last recorded QP of axis ``index`` bounds its CP-inside rows (finite bounds)."""
    axis = ctl.axes[index]
    n_rows = 2 * len(axis.qp.cp_inside_knots)
    data = [qp for axis_index, qp in ctl.recorded_qps if axis_index == index][-1]
    upper = data.u[-n_rows : -n_rows // 2]
    return bool(np.all(np.isfinite(upper)) and np.all(np.abs(upper) < 1e19))


def test_the_cp_inside_rows_follow_the_push_and_the_support():
    """On a sole the QPs carry the CP-inside rows, bounded only once a push has been ``cp_inside_after``
    over (never before the first push, off again with the next); on a point (the rock), in paper mode and
    with ``cp_inside_margin = None`` there are none."""
    sole = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)
    push = np.array([300.0, 0.0, 0.0])
    ctl = CpMpcController({"oracle": True}, ROBOT)
    ctl.reset(estimate(support=sole))
    assert all(ax.qp.cp_inside for ax in ctl.axes)
    ctl.record_qps = True
    seen = {}
    for k in range(300):
        t = 0.01 * k
        ctl.step(estimate(t=t, support=sole, push=push if 1.5 <= t < 1.55 else None))
        seen[round(t, 2)] = _cp_rows_on(ctl)
    # on 0.2 s after the low-passed estimate (0.1 s, peaking near 120 N) is below 20 N, 0.17 s after the push
    assert not any(v for t, v in seen.items() if t < 1.88) and ctl.params.cp_inside_after == 0.2
    assert all(v for t, v in seen.items() if t >= 1.94) and ctl.last_diagnostics["cp_inside_slack_m"] >= 0.0
    ctl.step(estimate(t=3.0, support=sole, push=push))
    assert not _cp_rows_on(ctl) and ctl.n_failures == 0
    ctl.reset(estimate(support=ROCK))
    assert not any(ax.qp.cp_inside for ax in ctl.axes)
    ctl.reset(estimate(support=sole))
    assert all(ax.qp.cp_inside for ax in ctl.axes)
    for params in ({"paper": True}, {"cp_inside_margin": None}):
        other = CpMpcController(params, ROBOT)
        other.reset(estimate(support=sole))
        assert not any(ax.qp.cp_inside for ax in other.axes)


@pytest.mark.parametrize(
    "params",
    [{"cp_inside_margin": -0.01}, {"cp_inside_stride": 0}, {"w_cp_inside": 0.0}, {"cp_inside_after": 0.0}],
)
def test_bad_cp_inside_params_raise_controller_error(params):
    with pytest.raises(ControllerError):
        CpMpcController(params, ROBOT)


def test_the_cp_inside_rows_leave_an_axis_across_a_beam_alone():
    """Along a beam (a line support) the CP-inside rows bound the CP after a push; across it, where the
    usable support spans less than four margins, they do not (as on a point, the CoP cannot fetch the CP)."""
    beam = SupportPolygon.from_points(np.array([[-0.125, -0.1], [0.125, -0.1]]))
    ctl = CpMpcController({"oracle": True}, ROBOT)
    ctl.reset(estimate(support=beam))
    ctl.record_qps = True
    push = np.array([200.0, 50.0, 0.0])
    for k in range(250):
        t = 0.01 * k
        ctl.step(estimate(t=t, support=beam, push=push if 1.5 <= t < 1.55 else None))
    assert all(ax.qp.cp_inside for ax in ctl.axes)
    assert _cp_rows_on(ctl, 0) and not _cp_rows_on(ctl, 1)
