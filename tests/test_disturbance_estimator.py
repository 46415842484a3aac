"""The push estimator: momentum balance with the measured ground reaction, on the lipm plant."""

import numpy as np
import pytest

from surena_sim.controller import BalanceCommand
from surena_sim.disturbance import PushEstimator
from surena_sim.plants.lipm import LipmPlant
from surena_sim.scenario import Push, Scenario, SimSpec
from surena_sim.state import RobotParams
from surena_sim.support import SupportPolygon

ROBOT = RobotParams.table_i()
FOOT = SupportPolygon.rectangle(np.array([0.0, 0.0]), 0.25, 0.15)


def run(push, lowpass, cop=(0.02, -0.01), torque=(3.0, -4.0), n=120):
    sc = Scenario(name="t", pushes=(push,), sim=SimSpec(plant="lipm", timestep=0.001))
    plant = LipmPlant(sc, ROBOT, FOOT, 0.001)
    est = PushEstimator(ROBOT.mass_kg, ROBOT.gravity_mps2, lowpass)
    est.reset(plant.reset())
    cmd = BalanceCommand(np.array(cop), np.array(torque), np.array(cop))
    out = []
    for _ in range(n):
        e = plant.step(cmd, (push,)).estimate
        out.append((e.time_s, est.update(e)))
    return out


def test_estimates_a_push_it_was_never_told_about():
    push = Push(0.03, 0.05, (250.0, -120.0, 0.0))
    out = run(push, lowpass=0.0)
    for t, f in out:
        inside = push.start + 0.0015 < t <= push.end - 1e-9
        outside = t <= push.start - 1e-9 or t > push.end + 0.0015
        if inside:
            np.testing.assert_allclose(f[:2], push.force[:2], atol=1.0)
        if outside:
            np.testing.assert_allclose(f[:2], 0.0, atol=1.0)


def test_lowpass_delays_but_converges():
    push = Push(0.02, 0.08, (300.0, 0.0, 0.0))
    out = dict(run(push, lowpass=0.005))
    t_after = min(t for t in out if t >= 0.02 + 0.005)
    assert 0.4 * 300 < out[t_after][0] < 0.8 * 300  # about 1 - 1/e after one time constant
    t_late = min(t for t in out if t >= 0.02 + 0.04)
    assert out[t_late][0] == pytest.approx(300.0, rel=0.01)


def test_repeated_time_leaves_the_estimate_unchanged():
    sc = Scenario(name="t", sim=SimSpec(plant="lipm"))
    plant = LipmPlant(sc, ROBOT, FOOT, 0.001)
    e0 = plant.reset()
    est = PushEstimator(ROBOT.mass_kg, ROBOT.gravity_mps2)
    est.reset(e0)
    np.testing.assert_allclose(est.update(e0), 0.0)
