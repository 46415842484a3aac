"""Sensor models of the full-body plant: what the robot's own sensors read each control tick.

Sensors (``models/surena3.xml``): the pelvis IMU (``imu_gyro``: angular velocity in the IMU site frame;
``imu_accel``: specific force ``R^T (a - g)`` in the site frame), the joint encoders (MuJoCo ``qpos[7:]``)
and the ankle force/torque sensors (``<side>_ankle_force`` / ``_torque``).

Imperfections (``[sensors]``, all 0 = ideal), Gaussian noise drawn per sample from one generator seeded
by the run's seed:

- gyro: ``gyro_noise`` std per axis, plus a constant ``gyro_bias`` on every axis, in [rad/s];
- accelerometer: ``accel_noise`` std per axis, in [m/s^2];
- encoders: positions rounded to ``encoder_resolution`` [rad per count]; with a resolution the encoders
  give no velocity (the estimator differentiates); without, the exact joint velocity;
- ankle F/T: ``force_noise`` [N] and ``torque_noise`` [N m] std per axis (``sim.sensor_noise`` is the alias).

Timing: the readings are those of the last ``mj_step`` (the accelerometer and F/T are acceleration-stage
sensors: they belong to the state before the last integration, a one-timestep latency).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from surena_sim import robot as rb
from surena_sim.robots.description import SIDES
from surena_sim.scene import Scene


@dataclass
class SensorReadings:
    """One tick's sensor readings (arrays owned by the caller; copies).

    Attributes:
        time_s: simulation time of the sample, in [s].
        joint_position_rad: encoder positions in MuJoCo's hinge order (``qpos[7:]``), shape ``(nq - 7,)``.
        joint_velocity_radps: joint velocities, shape ``(nv - 6,)``; ``None`` when the encoders are
            quantised (the estimator differentiates the positions).
        gyro_in_imu: angular velocity in the IMU site frame, shape ``(3,)`` in [rad/s].
        accel_in_imu: specific force in the IMU site frame, shape ``(3,)`` in [m/s^2].
        sensordata: the whole ``sensordata`` vector with the ankle F/T entries as measured, shape
            ``(nsensordata,)``.

    """

    time_s: float
    joint_position_rad: np.ndarray
    joint_velocity_radps: np.ndarray | None
    gyro_in_imu: np.ndarray
    accel_in_imu: np.ndarray
    sensordata: np.ndarray


class SensorModel:
    """Reads the robot's sensors from ``MjData`` with the ``[sensors]`` imperfections.

    Args:
        scene: the scene (sensor addresses).
        gyro_noise, gyro_bias: in [rad/s]; accel_noise: in [m/s^2]; encoder_resolution: in [rad];
        force_noise: in [N]; torque_noise: in [N m] (see the module docstring).
        seed: seed of the noise generator.

    """

    def __init__(
        self,
        scene: Scene,
        *,
        gyro_noise: float = 0.0,
        gyro_bias: float = 0.0,
        accel_noise: float = 0.0,
        encoder_resolution: float = 0.0,
        force_noise: float = 0.0,
        torque_noise: float = 0.0,
        seed: int = 0,
    ) -> None:
        for name, value in (
            ("gyro_noise", gyro_noise),
            ("gyro_bias", gyro_bias),
            ("accel_noise", accel_noise),
            ("encoder_resolution", encoder_resolution),
            ("force_noise", force_noise),
            ("torque_noise", torque_noise),
        ):
            if not value >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        model = scene.model
        self.gyro_noise = float(gyro_noise)
        self.gyro_bias = float(gyro_bias)
        self.accel_noise = float(accel_noise)
        self.encoder_resolution = float(encoder_resolution)
        self.force_noise = float(force_noise)
        self.torque_noise = float(torque_noise)
        self.seed = int(seed)
        robot = scene.robot if scene.robot is not None else rb.default_robot()
        self._gyro_adr = int(model.sensor_adr[model.sensor(robot.imu_gyro_sensor).id])
        self._accel_adr = int(model.sensor_adr[model.sensor(robot.imu_accel_sensor).id])
        self._force_idx = np.array([scene.ankle_force_adr[s] + i for s in SIDES for i in range(3)], dtype=int)
        self._torque_idx = np.array(
            [scene.ankle_torque_adr[s] + i for s in SIDES for i in range(3)], dtype=int
        )
        self.reset()

    def reset(self) -> None:
        """Restart the noise generator from the seed."""
        self._rng = np.random.default_rng([self.seed, 10])

    @property
    def quantised(self) -> bool:
        """Whether the encoders are quantised (then they give no velocity)."""
        return self.encoder_resolution > 0.0

    def standstill_gyro_mean(self, data: mujoco.MjData, samples: int = 5000) -> np.ndarray:
        """Return the mean of ``samples`` gyro readings at ``data``'s state, shape ``(3,)`` in [rad/s].

        The robot's standstill calibration before a run (held still in its initial pose, 0.2 s at 1 kHz by
        default): the mean is the bias plus ``gyro_noise / sqrt(samples)`` of noise (and whatever the
        robot's true angular velocity is, zero at rest).
        """
        gyro = data.sensordata[self._gyro_adr : self._gyro_adr + 3] + self.gyro_bias
        if self.gyro_noise > 0.0:
            gyro = gyro + self._rng.normal(0.0, self.gyro_noise, (int(samples), 3)).mean(axis=0)
        return np.array(gyro, dtype=float)

    def read(self, data: mujoco.MjData) -> SensorReadings:
        """Return this tick's readings from ``data`` (after ``mj_step`` / ``mj_step1``)."""
        rng = self._rng
        sd = data.sensordata.copy()
        gyro = sd[self._gyro_adr : self._gyro_adr + 3] + self.gyro_bias
        accel = sd[self._accel_adr : self._accel_adr + 3].copy()
        if self.gyro_noise > 0.0:
            gyro += rng.normal(0.0, self.gyro_noise, 3)
        if self.accel_noise > 0.0:
            accel += rng.normal(0.0, self.accel_noise, 3)
        if self.force_noise > 0.0:
            sd[self._force_idx] += rng.normal(0.0, self.force_noise, len(self._force_idx))
        if self.torque_noise > 0.0:
            sd[self._torque_idx] += rng.normal(0.0, self.torque_noise, len(self._torque_idx))
        q = data.qpos[7:].copy()
        qd: np.ndarray | None = data.qvel[6:].copy()
        if self.encoder_resolution > 0.0:
            q = np.round(q / self.encoder_resolution) * self.encoder_resolution
            qd = None
        return SensorReadings(float(data.time), q, qd, gyro, accel, sd)
