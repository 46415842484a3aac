"""The push estimate: momentum balance with the measured ground reaction (lipm plant), and the inertial
measurement from the IMU and the joint kinematics (closed form, and on the full body on the beam)."""

import dataclasses

import numpy as np
import pytest

from surena_sim.controller import BalanceCommand
from surena_sim.disturbance import (
    NOISY_SENSOR_METER_LOWPASS_S,
    InertialPushMeter,
    PushEstimator,
    meter_lowpass_s,
)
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


# --- the inertial push meter (IMU + joint kinematics + ground reaction) ------------------------------------

G = np.array([0.0, 0.0, -9.81])


def test_inertial_meter_is_newton_with_the_base_acceleration_and_the_relative_com_rate():
    """Closed form: base acceleration a, CoM velocity relative to the base rising by r per second, GRF f:
    F_ext = m (a + r) - f - m g; a base velocity that jumps (a foot sliding under the kinematics) cancels."""
    meter = InertialPushMeter(G)
    m, a, r = 90.0, np.array([0.5, -0.2, 0.1]), np.array([0.3, 0.4, 0.0])
    grf = np.array([10.0, -20.0, 900.0])
    assert meter.update(0.0, a, np.zeros(3), np.zeros(3), grf, m) is None  # the first sample starts it
    dt = 0.001
    for k, jump in enumerate([0.0, 0.05, -0.2, 0.0], start=1):
        v_base = np.array([jump, 2 * jump, 0.0])
        cdot = v_base + r * k * dt
        force = meter.update(k * dt, a, cdot, v_base, grf, m)
        np.testing.assert_allclose(force, m * (a + r) - grf - m * G, atol=1e-6)
    meter.reset()
    assert meter.update(1.0, a, np.zeros(3), np.zeros(3), grf, m) is None


def test_inertial_meter_lowpass_is_a_first_order_filter():
    """A ground reaction stepping by -df at the second sample: the k-th filtered sample reads
    ``df (1 - (tau / (tau + dt))^k)`` (the first sample starts the filter at its own value, 0 here)."""
    tau, dt, m = 0.008, 0.001, 80.0
    meter = InertialPushMeter(G, lowpass_s=tau)
    weight = -m * G
    meter.update(0.0, np.zeros(3), np.zeros(3), np.zeros(3), weight, m)
    np.testing.assert_allclose(meter.update(dt, np.zeros(3), np.zeros(3), np.zeros(3), weight, m), 0.0)
    step = np.array([30.0, -60.0, 0.0])
    for k in range(1, 40):
        force = meter.update((k + 1) * dt, np.zeros(3), np.zeros(3), np.zeros(3), weight - step, m)
        np.testing.assert_allclose(force, step * (1.0 - (tau / (tau + dt)) ** k), atol=1e-9)
    meter.reset()
    assert meter.update(1.0, np.zeros(3), np.zeros(3), np.zeros(3), weight, m) is None
    with pytest.raises(ValueError, match="lowpass_s"):
        InertialPushMeter(G, lowpass_s=-1.0)


def test_meter_lowpass_follows_the_sensor_datasheet():
    """Exact IMU and encoders: the raw measurement; any IMU noise or encoder quantisation: the filter."""
    assert meter_lowpass_s(0.0, 0.0, 0.0) == 0.0
    for noisy in [(0.005, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, 2 * np.pi / 2**14)]:
        assert meter_lowpass_s(*noisy) == NOISY_SENSOR_METER_LOWPASS_S > 0.0


def test_realistic_sensors_leave_a_small_push_estimate_in_quiet_stance():
    """MEMS IMU, 14-bit encoders and the F/T noise on the rock, no push: the cp_mpc push estimate stays
    under 20 N std per horizontal axis with the datasheet's meter filter (33 N unfiltered, measured), and
    ``estimator.push_lowpass`` overrides the choice."""
    from surena_sim.controller import build_controller
    from surena_sim.plants import make_plant, robot_params_for
    from surena_sim.runner import resolve_scenario, simulate

    realistic = [
        "sensors.gyro_noise=0.005",
        "sensors.accel_noise=0.05",
        f"sensors.encoder_resolution={2 * np.pi / 2**14!r}",
        "sensors.force_noise=1.0",
        "sensors.torque_noise=0.05",
    ]
    quiet = ["duration=0.95", "sim.allow_short=true", "push.0.start=0.9", "push.0.duration=0.01"]
    quiet.append("push.0.force=[0.0, 0.0, 0.0]")
    sc = resolve_scenario("paper-rock", None, [*quiet, *realistic], None)
    robot = robot_params_for(sc)
    ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
    plant = make_plant(sc, robot=robot)
    assert plant.push_meter is not None and plant.push_meter.lowpass_s == NOISY_SENSOR_METER_LOWPASS_S
    rows = []
    step = plant.step

    def recording_step(command, pushes):
        sample = step(command, pushes)
        rows.append((sample.estimate.time_s, *ctrl.estimator.force_in_world[:2]))
        return sample

    plant.step = recording_step
    simulate(sc, ctrl, plant)
    table = np.array(rows)
    quiet_part = table[table[:, 0] > 0.2, 1:3]
    assert float(np.max(np.std(quiet_part, axis=0))) < 20.0
    override = resolve_scenario("paper-rock", None, [*quiet, *realistic, "estimator.push_lowpass=0.0"], None)
    assert make_plant(override, robot=robot).push_meter.lowpass_s == 0.0
    ideal = resolve_scenario("paper-rock", None, quiet, None)
    assert make_plant(ideal, robot=robot).push_meter.lowpass_s == 0.0


def test_push_estimator_uses_the_measurement_an_estimate_carries():
    """With ``external_force_in_world`` set the momentum difference is not used (it would read 0 here)."""
    sc = Scenario(name="t", sim=SimSpec(plant="lipm"))
    plant = LipmPlant(sc, ROBOT, FOOT, 0.001)
    e0 = plant.reset()
    est = PushEstimator(ROBOT.mass_kg, ROBOT.gravity_mps2, lowpass_s=0.0)
    est.reset(e0)
    weight = np.array([0.0, 0.0, ROBOT.mass_kg * ROBOT.gravity_mps2])
    e1 = dataclasses.replace(
        e0,
        time_s=0.001,
        ground_reaction_force_in_world=weight,
        external_force_in_world=np.array([120.0, -40.0, 0.0]),
    )
    np.testing.assert_allclose(est.update(e1), [120.0, -40.0, 0.0])
    e2 = dataclasses.replace(e1, time_s=0.002, external_force_in_world=None)
    np.testing.assert_allclose(est.update(e2), 0.0, atol=1e-9)  # momentum unchanged, GRF = weight


@pytest.mark.slow
def test_a_beam_push_is_estimated_from_the_sensors_while_the_sole_slides():
    """500 N across the beam for 0.05 s (the right sole slides over the beam, > 2 mm, while the upper body
    swings; 400 N did until the hip yaws held their posture, 0.8 mm since): the cp_mpc push estimate from
    the kinematic_inertial estimate follows the true push (within 25 N from 10 ms after its start to its
    end) and reads no push afterwards (rms < 15 N over the next 0.6 s). Differentiating the leg-kinematics
    momentum read the sole's sliding as pushes of 250 N."""
    from surena_sim.controller import build_controller
    from surena_sim.plants import make_plant, robot_params_for
    from surena_sim.runner import resolve_scenario, simulate, summarize

    sc = resolve_scenario(
        "paper-lumber", None, ["push.0.force=[0.0, 500.0, 0.0]", "duration=1.7", "sim.allow_short=true"], None
    )
    robot = robot_params_for(sc)
    ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
    plant = make_plant(sc, robot=robot)
    rows = []
    step = plant.step

    def recording_step(command, pushes):
        sample = step(command, pushes)
        rows.append(
            (sample.estimate.time_s, *ctrl.estimator.force_in_world[:2], *sample.push_force_in_world[:2])
        )
        return sample

    plant.step = recording_step
    summary = summarize(sc, sc.controller.name, plant.name, simulate(sc, ctrl, plant))
    assert summary["foot_slip_m"] > 0.002
    table = np.array(rows)
    t, est, true = table[:, 0], table[:, 1:3], table[:, 3:5]
    during = (t > 1.01) & (t < 1.05 - 1e-9)
    after = (t > 1.06) & (t < 1.7)
    assert float(np.max(np.abs(est[during] - true[during]))) < 25.0
    assert float(np.sqrt(np.mean(np.sum(est[after] ** 2, axis=1)))) < 15.0
