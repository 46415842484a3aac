"""Sensing, delay, model mismatch and pushes on a body (issue 10).

The kinematic-inertial estimator is checked against the simulator's truth (an independent source: MuJoCo's
own free joint and Pinocchio on the true state), closed loop: quiet stance on the floor, a paper push on
the rock (the foot rolls on a point), and with realistic sensors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from surena_sim import robot as rb
from surena_sim.controller import BalanceCommand
from surena_sim.errors import ScenarioError
from surena_sim.estimation.mismatch import mismatched_pinocchio_model, mismatched_robot_params
from surena_sim.estimation.sensors import SensorModel
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.runner import run
from surena_sim.scenario import (
    EstimatorSpec,
    MismatchSpec,
    Push,
    Scenario,
    SensorSpec,
    SimSpec,
    StanceSpec,
    TerrainSpec,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)
from surena_sim.scene import build_scene
from surena_sim.stress import robustness

REALISTIC = [
    "sensors.gyro_noise=0.005",
    "sensors.gyro_bias=0.002",
    "sensors.accel_noise=0.05",
    f"sensors.encoder_resolution={2 * math.pi / 2**14!r}",
    "sensors.force_noise=1.0",
    "sensors.torque_noise=0.05",
]


def _hold(est) -> BalanceCommand:
    c = np.asarray(est.com_in_world[:2], dtype=float)
    return BalanceCommand(c.copy(), np.zeros(2), c.copy())


def test_quiet_stance_estimate_tracks_the_truth_and_never_reads_the_free_joint() -> None:
    """Ideal sensors on the floor: CoM within 0.5 mm, CoM velocity within 2 mm/s, tilt within 0.5 mrad; the
    estimate does not move when the simulator's free joint is overwritten between samples' reads."""
    sc = Scenario(name="t", duration=1.0, stance=StanceSpec("both"))
    plant = MujocoPlant(sc)
    assert plant.estimator_name == "kinematic_inertial" and plant.truth_estimator is not None
    est = plant.reset()
    worst = np.zeros(3)
    for _ in range(300):
        sample = plant.step(_hold(est), ())
        est = sample.estimate
        worst = np.maximum(worst, sample.estimate_error)
    assert worst[0] < 5e-4 and worst[1] < 2e-3 and worst[2] < 5e-4, worst
    # the estimator's input is the sensor readings: corrupting the free joint leaves a reading unchanged
    readings = plant.sensors.read(plant.data)
    saved = plant.data.qpos[:7].copy()
    plant.data.qpos[0:3] += 0.5
    plant.data.qpos[3:7] = (0.0, 1.0, 0.0, 0.0)
    again = plant.sensors.read(plant.data)
    plant.data.qpos[:7] = saved
    np.testing.assert_array_equal(readings.gyro_in_imu, again.gyro_in_imu)
    np.testing.assert_array_equal(readings.joint_position_rad, again.joint_position_rad)


# The default estimator on the rock's paper push (recovered, CoM error < 5 mm, tilt error < 5 mrad) is
# checked on the same run as the hip strategy: tests/test_fullbody_recovery.py.


def test_realistic_sensors_quiet_rock_errors_stay_bounded() -> None:
    """MEMS IMU, 14-bit encoders, noisy F/T on the rock, no push: CoM error < 5 mm, CoM velocity < 0.05 m/s,
    tilt < 5 mrad; the gyro bias estimate moves towards the true bias about the horizontal axes."""
    sc = load_scenario("quiet-stance", ['terrain.kind="rock"', 'stance.support="right"', *REALISTIC])
    plant = MujocoPlant(sc)
    est = plant.reset()
    worst = np.zeros(3)
    for _ in range(2000):
        sample = plant.step(_hold(est), ())
        est = sample.estimate
        worst = np.maximum(worst, sample.estimate_error)
    assert worst[0] < 0.005 and worst[1] < 0.05 and worst[2] < 0.005, worst
    bias = plant.base_estimator.gyro_bias_estimate
    assert bias[0] > 1e-4 and bias[1] > 1e-4  # true bias 0.002 on every axis (converges over ~10 s)


def test_sensor_model_quantises_biases_and_is_seeded() -> None:
    """Encoders round to whole counts and give no velocity; the gyro carries its bias; seeded noise."""
    scene = build_scene("floor", "both", 1.0, 0.001)
    import mujoco

    data = mujoco.MjData(scene.model)
    scene.reset_data(data)
    mujoco.mj_forward(scene.model, data)
    res = 0.01
    a = SensorModel(scene, encoder_resolution=res, gyro_bias=0.1, gyro_noise=0.01, seed=3).read(data)
    b = SensorModel(scene, encoder_resolution=res, gyro_bias=0.1, gyro_noise=0.01, seed=3).read(data)
    counts = a.joint_position_rad / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.max(np.abs(a.joint_position_rad - data.qpos[7:])) <= res / 2 + 1e-12
    assert a.joint_velocity_radps is None
    np.testing.assert_array_equal(a.gyro_in_imu, b.gyro_in_imu)
    gyro_adr = scene.model.sensor_adr[scene.model.sensor(rb.IMU_GYRO_SENSOR).id]
    assert np.all(np.abs(a.gyro_in_imu - data.sensordata[gyro_adr : gyro_adr + 3] - 0.1) < 0.05)
    with pytest.raises(ValueError, match="gyro_noise"):
        SensorModel(scene, gyro_noise=-1.0)


def test_control_delay_holds_the_torques_for_that_long() -> None:
    """With a 5 ms delay the initial static torques act for the first 5 steps, then each computed torque
    acts 5 steps after its sample."""
    sc = Scenario(
        name="t", duration=1.0, sim=SimSpec(control_delay=0.005), estimator=EstimatorSpec("ground_truth")
    )
    plant = MujocoPlant(sc)
    est = plant.reset()
    applied, computed = [], []
    for _ in range(12):
        queue_before = len(plant._ctrl_queue)
        sample = plant.step(_hold(est), ())
        est = sample.estimate
        applied.append(plant.data.ctrl.copy())
        computed.append(
            plant._ctrl_queue[-1][1].copy() if len(plant._ctrl_queue) > queue_before - 1 else None
        )
    for k in range(4):
        np.testing.assert_array_equal(applied[k], plant._ctrl0)
    for k in range(5, 12):
        np.testing.assert_array_equal(applied[k], computed[k - 5])


def test_push_on_the_torso_reports_its_moment_about_the_com() -> None:
    """A push at a torso point: the summary's angular impulse about the CoM is (point - CoM) x F dt, checked
    against the true CoM and the torso pose at the push; a CoM push has none."""
    push = Push(start=0.0, duration=0.01, force=(100.0, 0.0, 0.0), body="torso", point=(0.0, 0.0, 0.3))
    sc = Scenario(name="t", duration=1.0, pushes=(push,), estimator=EstimatorSpec("ground_truth"))
    plant = MujocoPlant(sc)
    est = plant.reset()
    d = plant.data
    body = plant.scene.torso_body_id
    point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ np.array(push.point)
    expected = np.cross(point - d.subtree_com[plant.scene.root_body_id], push.force) * push.duration
    total = np.zeros(3)
    for _ in range(10):
        sample = plant.step(_hold(est), (push,))
        est = sample.estimate
        total += sample.push_moment_about_com_Nm * plant.control_period_s
    np.testing.assert_allclose(total, expected, rtol=0.05, atol=0.01)
    assert expected[1] > 0.3  # pushing forward above the CoM pitches it forward (about +y)
    com_push = Scenario(name="t", duration=1.0, pushes=(Push(0.0, 0.01, (100.0, 0.0, 0.0)),))
    plant = MujocoPlant(com_push)
    est = plant.reset()
    sample = plant.step(_hold(est), com_push.pushes)
    np.testing.assert_array_equal(sample.push_moment_about_com_Nm, 0.0)


def test_mismatched_model_scales_masses_and_moves_the_trunk_com() -> None:
    """Total mass x mass_scale; the model's CoM moves by m_torso * offset / M (independent arithmetic)."""
    import pinocchio as pin

    base = rb.pinocchio_model()
    offset = np.array([0.03, 0.0, 0.0])
    model = mismatched_pinocchio_model(MismatchSpec(mass_scale=1.1, com_offset=tuple(offset)))
    mass0 = sum(i.mass for i in base.inertias)
    assert sum(i.mass for i in model.inertias) == pytest.approx(1.1 * mass0)
    q = pin.neutral(base)
    c0 = pin.centerOfMass(base, base.createData(), q)
    c_offset = pin.centerOfMass(
        mismatched_pinocchio_model(MismatchSpec(com_offset=tuple(offset))),
        base.createData(),
        q,
    )
    torso_mass = base.inertias[base.frames[base.getFrameId(rb.TORSO_BODY)].parentJoint].mass
    np.testing.assert_allclose(c_offset - c0, torso_mass * offset / mass0, atol=1e-9)
    assert mismatched_pinocchio_model(MismatchSpec()) is base
    params = rb.robot_params()
    assert mismatched_robot_params(params, MismatchSpec(mass_scale=0.9)).mass_kg == pytest.approx(
        0.9 * params.mass_kg
    )


def test_the_stress_bound_is_the_simulated_robots_not_the_mismatched_belief() -> None:
    """A 5 % mass error changes what the controllers believe, not the bound of the robot they balance."""
    from surena_sim.plants import robot_params_for
    from surena_sim.stress.bound import capturability_bound
    from surena_sim.stress.sweep import scenario_geometry

    true = load_scenario("paper-rock")
    wrong = load_scenario("paper-rock", ["mismatch.mass_scale=1.05", "mismatch.com_offset=[0.01, 0.0, 0.0]"])
    believed = robot_params_for(wrong)
    assert believed.mass_kg == pytest.approx(1.05 * robot_params_for(true).mass_kg)
    assert robot_params_for(wrong, believed=False) == robot_params_for(true)
    geo_true, geo_wrong = scenario_geometry(true), scenario_geometry(wrong)
    assert geo_wrong.robot == geo_true.robot
    for angle in (67.5, 202.5):
        bound_true = capturability_bound(geo_true.robot, geo_true.support, angle, 0.05).max_force_N
        bound_wrong = capturability_bound(geo_wrong.robot, geo_wrong.support, angle, 0.05).max_force_N
        assert bound_wrong == pytest.approx(bound_true, rel=1e-12)
    # and the belief's bound would differ (the test above could not pass by accident)
    assert capturability_bound(believed, geo_true.support, 67.5, 0.05).max_force_N != pytest.approx(
        capturability_bound(geo_true.robot, geo_true.support, 67.5, 0.05).max_force_N, rel=1e-3
    )


@pytest.mark.parametrize(
    ("overrides", "pattern"),
    [
        (["sensors.gyro_noise=-0.1"], r"paper-rock.toml: sensors.gyro_noise: must be >= 0"),
        (["sensors.encoder_resolution=-1e-3"], r"sensors.encoder_resolution: must be >= 0"),
        (["sim.control_delay=0.0025"], r"sim.control_delay: must be a whole number of timesteps"),
        (["sim.control_delay=7.0"], r"sim.control_delay: must be shorter than the run"),
        (["mismatch.mass_scale=0.0"], r"mismatch.mass_scale: must be > 0"),
        (["mismatch.inertia_scale=-1.0"], r"mismatch.inertia_scale: must be > 0"),
        (['push.0.body="elbow_of_nothing"'], r"push\[0\].body: unknown body 'elbow_of_nothing'"),
        (
            ['estimator.name="magic"'],
            r"estimator.name: unknown estimator 'magic' \(valid: kinematic_inertial",
        ),
        (["sensors.bogus=1.0"], r"sensors.bogus: unknown key"),
        (
            ['estimator.centroidal="kalman"'],
            r"estimator.centroidal: unknown centroidal estimate 'kalman' \(valid: ft_fusion, kinematic\)",
        ),
        (["estimator.push_lowpass=-0.01"], r"paper-rock.toml: estimator.push_lowpass: must be >= 0"),
        (['estimator.push_lowpass="auto"'], r"estimator.push_lowpass: must be a number, got 'auto'"),
        (
            ["estimator.adapt_time_constant=0.0"],
            r"paper-rock.toml: estimator.adapt_time_constant: must be > 0",
        ),
    ],
)
def test_bad_sensing_input_is_one_line_naming_file_and_key(overrides, pattern) -> None:
    with pytest.raises(ScenarioError, match=pattern) as info:
        load_scenario("paper-rock", overrides)
    assert "\n" not in str(info.value)


def test_new_keys_round_trip_and_alias() -> None:
    """The new sections survive to_dict / from_dict; ``sim.sensor_noise`` feeds the F/T noise it aliases."""
    sc = load_scenario(
        "paper-rock",
        [
            *REALISTIC,
            "sim.control_delay=0.002",
            "mismatch.mass_scale=1.05",
            "mismatch.friction=0.5",
            "estimator.push_lowpass=0.02",
            "estimator.adapt_time_constant=0.1",
            'push.0.body="torso"',
            "push.0.point=[0.0, 0.0, 0.2]",
        ],
    )
    again = scenario_from_dict(scenario_to_dict(sc), source=sc.source)
    assert again == sc
    assert sc.pushes[0].body == "torso" and sc.mismatch.friction == 0.5
    assert sc.estimator.push_lowpass == 0.02
    assert sc.estimator.adapt_time_constant == 0.1
    assert "push_lowpass" not in scenario_to_dict(load_scenario("paper-rock"))["estimator"]  # absent: auto
    alias = Scenario(name="t", sim=SimSpec(sensor_noise=0.7), sensors=SensorSpec(torque_noise=0.1))
    assert alias.force_noise_N == 0.7 and alias.torque_noise_Nm == 0.1


def test_parse_vary_and_robustness_rows(tmp_path) -> None:
    """Commas inside brackets stay in the value; rows give min / mean ratio; the files are written."""
    key, values = robustness.parse_vary("mismatch.com_offset=[0.0,0.0,0.0],[0.01,0.0,0.0]")
    assert key == "mismatch.com_offset" and values == ["[0.0,0.0,0.0]", "[0.01,0.0,0.0]"]
    with pytest.raises(Exception, match="--vary"):
        robustness.parse_vary("sim.control_delay")

    class D:
        def __init__(self, angle, ratio):
            self.angle_deg, self.ratio, self.push_duration_s = angle, ratio, 0.05

    row = robustness.rows_for("k", "0.1", "rock", [D(0.0, 0.8), D(90.0, 0.6)])
    assert row["min_ratio"] == pytest.approx(0.6) and row["mean_ratio"] == pytest.approx(0.7)
    paths = robustness.write_results([row, {**row, "value": "0.2", "min_ratio": 0.5}], tmp_path, "k")
    assert paths["png"].stat().st_size > 1000
    assert robustness.read_csv(paths["csv"])[1]["min_ratio"] == "0.5000"


def test_a_slipping_foot_shows_as_a_reported_estimate_error() -> None:
    """A push on the right foot slides it over a low-friction floor: the "contact point fixed" assumption
    breaks, and the CoM estimate error (against the truth) is of the order of the slip, not hidden."""
    push = Push(start=0.05, duration=0.1, force=(0.0, -250.0, 0.0), body="right_foot")
    sc = Scenario(
        name="t",
        duration=1.0,
        terrain=TerrainSpec("floor", friction=0.3),
        stance=StanceSpec("both"),
        pushes=(push,),
    )
    plant = MujocoPlant(sc)
    est = plant.reset()
    worst = np.zeros(3)
    for _ in range(300):
        sample = plant.step(_hold(est), (push,))
        est = sample.estimate
        worst = np.maximum(worst, sample.estimate_error)
    slip = sample.stance_foot_slip_m
    assert slip > 0.02
    assert 0.2 * slip < worst[0] < slip + 0.005, (slip, worst)


def test_a_large_rock_push_keeps_the_estimate_on_the_truth_while_the_sole_slips() -> None:
    """679 N at 315 deg on the rock (hip strategy; the sole slips 3.7 mm over the rock and rolls, 5.4 mm
    until the whole-body layer held the yaw hinges once the torso leans far; 636 N at 135 deg slipped 4.6 mm
    until the leg clearance used the geoms' exact distances, 1 mm since): with ideal sensors the estimate
    stays within 2 mm (CoM) and 20 mm/s (CoM velocity) of the simulator's truth over the push and the second
    after it (0.66 mm, 19.6 mm/s). Measuring the slipping sole point's velocity as zero gave 7 mm / 83 mm/s
    (at 636 N, 135 deg)."""
    result = run(
        "paper-rock",
        overrides=["push.0.force=[480.0, -480.0, 0.0]", "duration=2.0", "sim.allow_short=true"],
        write_outputs=False,
    )
    s = result.summary
    err = s["max_state_estimate_error"]
    assert s["foot_slip_m"] > 0.003  # the sole did slip over the rock
    assert err["com_m"] < 0.002 and err["com_velocity_mps"] < 0.02, err
