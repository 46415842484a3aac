"""The lipm plant: exact integration, clipping, pushes, ground reaction, failures."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from surena_sim.controller import BalanceCommand
from surena_sim.plants.lipm import LipmPlant
from surena_sim.scenario import Push, Scenario, SimSpec
from surena_sim.state import RobotParams
from surena_sim.support import SupportPolygon

ROBOT = RobotParams.table_i()
FOOT = SupportPolygon.rectangle(np.array([0.0, -0.1]), 0.25, 0.15)


def plant(support=FOOT, pushes=(), timestep=0.001, period=0.001, oracle=False):
    sc = Scenario(name="t", pushes=tuple(pushes), sim=SimSpec(plant="lipm", timestep=timestep))
    return LipmPlant(sc, ROBOT, support, period, oracle=oracle)


def command(cop, torque=(0.0, 0.0)):
    cop = np.asarray(cop, float)
    return BalanceCommand(cop, np.asarray(torque, float), cop.copy())


def test_starts_at_rest_over_the_support_centre():
    est = plant().reset()
    np.testing.assert_allclose(est.com_in_world[:2], FOOT.center_in_world)
    assert est.com_in_world[2] == pytest.approx(0.75)
    np.testing.assert_allclose(est.capture_point_in_world, FOOT.center_in_world)
    assert est.push_force_true_in_world is None


def test_integration_matches_an_independent_ode_solve():
    """CoM, flywheel momentum and angle after 0.3 s with a held CoP, torque and push vs solve_ivp."""
    push = Push(0.0, 1.0, (120.0, -80.0, 0.0))
    p = plant(pushes=(push,), timestep=0.002, period=0.01)
    p.reset()
    cop, torque = np.array([0.05, -0.12]), np.array([-20.0, 30.0])  # [Hdot_x, Hdot_y]
    for _ in range(30):
        sample = p.step(command(cop, torque), (push,))
    m, w, fz = ROBOT.mass_kg, ROBOT.omega_radps, ROBOT.weight_N
    cmp = np.array([cop[0] + torque[1] / fz, cop[1] - torque[0] / fz])
    inertia = np.array(ROBOT.flywheel_inertia_kgm2)

    def rhs(t, y):
        c, v, h = y[0:2], y[2:4], y[4:6]
        return np.concatenate([v, w * w * (c - cmp) + np.array(push.force[:2]) / m, torque, h / inertia])

    y0 = np.concatenate([FOOT.center_in_world, np.zeros(6)])
    sol = solve_ivp(rhs, (0, 0.3), y0, rtol=1e-11, atol=1e-13)
    est = sample.estimate
    np.testing.assert_allclose(est.com_in_world[:2], sol.y[0:2, -1], atol=1e-9)
    np.testing.assert_allclose(est.com_velocity_in_world[:2], sol.y[2:4, -1], atol=1e-8)
    np.testing.assert_allclose(est.angular_momentum_about_com_in_world[:2], sol.y[4:6, -1], atol=1e-9)
    np.testing.assert_allclose(sample.flywheel_angle_rad, sol.y[6:8, -1], atol=1e-9)
    np.testing.assert_allclose(est.torso_tilt_in_world, sol.y[6:8, -1], atol=1e-9)
    assert sample.hip_pitch_rad[0] == sample.hip_pitch_rad[1] == pytest.approx(sol.y[7, -1])


def test_cop_clipped_to_polygon_and_torque_to_limit():
    p = plant()
    p.reset()
    sample = p.step(command([0.5, 0.3], [500.0, -500.0]), ())
    est = sample.estimate
    assert FOOT.contains(est.cop_in_world)
    np.testing.assert_allclose(est.cop_in_world, [0.125, -0.025])
    np.testing.assert_allclose(est.angular_momentum_rate_about_com_in_world[:2], [190.0, -190.0])


def test_push_integrated_exactly_even_when_it_starts_mid_substep():
    push = Push(0.0103, 0.0504, (300.0, 0.0, 0.0))
    p = plant(pushes=(push,), timestep=0.001, period=0.01)
    p.reset()
    impulse = np.zeros(3)
    for _ in range(10):
        impulse += p.step(command(FOOT.center_in_world), (push,)).push_force_in_world * 0.01
    np.testing.assert_allclose(impulse, push.impulse_Ns, rtol=1e-9)


def test_ground_reaction_is_consistent_with_momentum_balance():
    """m dv/dt = GRF_xy + F_ext (the GRF reported is the one acting at the sample time)."""
    push = Push(0.0, 1.0, (100.0, 50.0, 0.0))
    p = plant(pushes=(push,), timestep=1e-4, period=1e-4, oracle=True)
    est0 = p.reset()
    cmd = command([0.06, -0.08], [5.0, -10.0])
    e1 = p.step(cmd, (push,)).estimate
    e2 = p.step(cmd, (push,)).estimate
    dpdt = (e2.linear_momentum_in_world - e1.linear_momentum_in_world) / 1e-4
    grf = 0.5 * (e1.ground_reaction_force_in_world + e2.ground_reaction_force_in_world)
    np.testing.assert_allclose(dpdt[:2], grf[:2] + np.array(push.force[:2]), rtol=1e-6, atol=1e-6)
    assert grf[2] == pytest.approx(ROBOT.weight_N)
    np.testing.assert_allclose(e2.push_force_true_in_world, push.force)
    assert est0.push_force_true_in_world is not None


def test_flywheel_past_its_limit_is_a_failure():
    p = plant()
    p.reset()
    p.momentum = np.array([0.0, 20.0])  # a spinning upper body, no torque: the angle grows at H / I
    failure = None
    for _ in range(2000):
        failure = p.step(command(FOOT.center_in_world), ()).failure
        if failure:
            break
    assert failure is not None and "angle limit" in failure


def test_falling_is_a_failure():
    rock = SupportPolygon.from_points(np.array([[0.0, 0.0]]))
    push = Push(0.0, 0.05, (300.0, 0.0, 0.0))
    p = plant(support=rock, pushes=(push,), period=0.01)
    p.reset()
    failures = [p.step(command([0.0, 0.0]), (push,)).failure for _ in range(300)]
    assert any(f is not None and f.startswith("fell") for f in failures)
