"""The kinematic-inertial base estimator: IMU attitude filter + stance-foot kinematics fused with the IMU.

It reads only :class:`~surena_sim.estimation.sensors.SensorReadings` (pelvis gyro and accelerometer, joint
encoders, ankle force/torque), never the free joint's ``qpos`` / ``qvel``. Per control tick:

1. **Joints**: encoder positions and velocities as read; when the encoders are quantised, a Kalman filter per
   joint on ``[q, qd]`` predicted with the accelerations the whole-body layer planned (process noise
   ``joint_accel_std``), with a fading-memory gate: a joint whose innovation exceeds
   ``joint_innovation_gate`` (its NIS) moves unplanned (an impact, a foot rocking) and has its covariance
   scaled up so the filter follows it.
2. **Translation prediction**: the base (pelvis) acceleration in the world is ``R_imu a_imu + g`` (the
   accelerometer reads the specific force); position and velocity are integrated as MuJoCo's
   semi-implicit integrator does (``v += a dt``, ``p += v dt``).
3. **Attitude** (a Mahony complementary filter): the base orientation integrates the gyro minus the
   estimated bias, corrected towards the accelerometer's gravity direction with gain ``attitude_kp``
   [rad/s] (the bias by ``attitude_ki`` [rad/s^2]); the correction fades out when the specific force's
   magnitude is more than 2 m/s^2 away from g (the robot accelerating). Yaw is the integrated gyro.
4. **Leg kinematics** (a Kalman filter, per axis ``[p, v]``, one covariance shared by the three axes):
   each stance foot that carries load (the ankle F/T sensor's ground normal force above
   ``contact_force_threshold_N``) gives a position and a velocity measurement of the base: its contact
   point does not move. On the floor and the beam the contact point is the sole centre, fixed at where it
   was when the foot last came under load (the start, a calibrated initial pose); the measurement is
   trusted less as the sole tilts away from level (a foot rolling onto an edge), by the factor
   ``1 + (tilt / 0.02 rad)^2`` on its variances. On the rock the foot rolls: the fixed point is the
   sphere's centre ``c`` (the terrain map: its centre and radius ``r``); the contact point on the sole is
   ``c + r z_sole``, and the material point of the sole touching it moves over the sole by
   ``r (omega_foot x z_sole) dt`` per tick (rolling without slipping), while that material point's velocity
   is zero.
   The default tuning (0.5 m/s^2 of acceleration process noise, 0.01 m/s of contact velocity) trusts the
   fixed contact; trusting the IMU more (``accel_process_std`` 0.01-0.05, ``velocity_std`` 0.03-0.05)
   follows a sole sliding across the beam but lets the position drift (12 mm over 5 s on a backward
   lumber push, which it lost): see the README.
5. The estimated ``qpos`` / ``qvel`` (MuJoCo convention) go into :attr:`data` (kinematics computed), whose
   ``sensordata`` is the tick's readings: :class:`surena_sim.estimate.StateEstimator` turns it into the
   controller's :class:`~surena_sim.state.StateEstimate` as it does the simulator's data in the
   ``ground_truth`` oracle.

A slipping stance foot breaks the "contact point fixed" assumption: the base estimate drifts by the
slip (the summary's ``max_state_estimate_error`` shows it). The initial pose and velocity are the
simulator's at reset (the robot starts calibrated, as a real one after an initialisation routine); the
initial gyro bias estimate is the plant's standstill calibration (the mean of 0.2 s of gyro readings at
the initial pose, :meth:`SensorModel.standstill_gyro_mean`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from surena_sim import robot as rb
from surena_sim.estimation.linalg import solve as _solve
from surena_sim.estimation.sensors import SensorReadings
from surena_sim.scene import Scene
from surena_sim.terrains import get_terrain

TILT_TRUST_RAD = 0.05  # a sole tilted this far from level has its kinematic measurement variance doubled

_E_Z = np.array([0.0, 0.0, 1.0])
_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return ``a x b`` of two 3-vectors (``np.cross``'s floating-point operations, without its overhead)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


class KinematicInertialEstimator:
    """Estimates the floating base from the robot's sensors (see the module docstring).

    Args:
        scene: the scene (model, stance, terrain map: the rock's centre and radius).
        period_s: time between two :meth:`update` calls, in [s].
        attitude_kp: accelerometer correction gain of the attitude filter, in [rad/s].
        attitude_ki: gyro bias gain, in [rad/s^2].
        accel_process_std: acceleration process noise of the Kalman filter, in [m/s^2].
        position_std: leg-kinematics position measurement noise, in [m].
        velocity_std: leg-kinematics velocity measurement noise, in [m/s].
        quantised_velocity_std: the same with quantised encoders, whose differentiated velocities are
            noisy, in [m/s]: the default makes the filter lean on the position measurement and the IMU.
        joint_velocity_cutoff_hz: low-pass cutoff of the differentiated quantised encoders, in [Hz].
        contact_force_threshold_N: ground normal force above which a foot counts as loaded, in [N].
        accel_noise_std: the accelerometer's noise std per sample (the sensor's datasheet figure), added
            to ``accel_process_std`` in quadrature, in [m/s^2] (the plant passes ``sensors.accel_noise``).
        joint_accel_std: process noise of the quantised-encoder joint filter, in [rad/s^2].
        joint_innovation_gate: NIS above which a joint's covariance fades (0: off), dimensionless. 4 (9
            until the twenty-fifth session): with 9 the filter lagged the joints through a push on two feet
            and a sole rolled onto its heel corner (the floor's rear diagonals, 135 / 225 deg, lost by the
            foot's tilt at 0.71 of the bound with the realistic set, 0.89 with ideal sensors; 14-bit
            encoders alone lose 1470-1630 N there); with 4 the realistic set recovers 5 of 6 runs there (0
            with 9) and the realistic floor map goes min / mean 0.708 / 0.830 -> 0.792 / 0.849 (0.93 of the
            ideal 0.851), the realistic rock map 0.599 / 0.968 -> 0.721 / 0.988 (0.89 of the ideal 0.812). A
            resting joint's rounding error alone stays under the gate (uniform: NIS <= 3). The process noise
            raised to 30 rad/s^2 instead recovered all 6 but raised the push estimate's noise in quiet stance
            on the rock with the realistic set from 11-12 N to 29-31 N std per axis (20 N is the cp_mpc
            return's threshold). ``docs/sweeps/2026-12-25-joint-filter``.

    """

    def __init__(
        self,
        scene: Scene,
        period_s: float,
        *,
        attitude_kp: float = 0.3,
        attitude_ki: float = 0.03,
        accel_process_std: float = 0.5,
        accel_noise_std: float = 0.0,
        position_std: float = 0.002,
        velocity_std: float = 0.01,
        joint_velocity_cutoff_hz: float = 40.0,
        quantised_velocity_std: float = 1.0,
        contact_force_threshold_N: float = 20.0,
        aiding_time_constant_s: float = 0.02,
        slip_velocity_std: float = 1.0,
        encoder_resolution_rad: float = 0.0,
        joint_accel_std: float = 3.0,
        joint_innovation_gate: float = 4.0,
    ) -> None:
        model = scene.model
        self.model = model
        self.scene = scene
        self.dt = float(period_s)
        self.kp = float(attitude_kp)
        self.ki = float(attitude_ki)
        self.q_accel = float(accel_process_std) ** 2 + float(accel_noise_std) ** 2
        self.r_pos = float(position_std) ** 2
        self.r_vel = float(velocity_std) ** 2
        self.r_vel_quantised = float(quantised_velocity_std) ** 2
        self.r_vel_slip = float(slip_velocity_std) ** 2
        tau = 1.0 / (2.0 * math.pi * float(joint_velocity_cutoff_hz))
        self._alpha = self.dt / (tau + self.dt)
        self._beta = self.dt / (float(aiding_time_constant_s) + self.dt)
        self._accel_error = np.zeros(3)
        self._a_world = np.zeros(3)
        self._aided = False
        self.threshold_N = float(contact_force_threshold_N)
        #: the estimated state: ``qpos`` / ``qvel`` estimated, kinematics computed, ``sensordata`` as read
        self.data = mujoco.MjData(model)
        self._gravity = model.opt.gravity.copy()
        self._g = float(np.linalg.norm(self._gravity))
        robot = scene.robot if scene.robot is not None else rb.default_robot()
        imu = model.site(robot.imu_site)
        self._imu_body = int(imu.bodyid[0])
        if self._imu_body != scene.root_body_id:
            raise ValueError("the IMU site must be on the root (pelvis) body")
        self._R_site_in_body = np.zeros(9)
        mujoco.mju_quat2Mat(self._R_site_in_body, model.site_quat[imu.id])
        self._R_site_in_body = self._R_site_in_body.reshape(3, 3)
        self._imu_offset = model.site_pos[imu.id].copy()
        if np.linalg.norm(self._imu_offset) > 1e-9:
            raise ValueError("the IMU site must be at the root body's origin")
        self._stance = tuple(scene.stance_sides)
        self._foot_body = {s: int(scene.foot_body_ids[s]) for s in self._stance}
        self._foot_mass = {s: float(model.body_mass[scene.foot_body_ids[s]]) for s in self._stance}
        self._sole_site = {s: int(scene.sole_site_ids[s]) for s in self._stance}
        self._ankle_site = {s: int(scene.ankle_site_ids[s]) for s in self._stance}
        self._force_adr = {s: int(scene.ankle_force_adr[s]) for s in self._stance}
        self._torque_adr = {s: int(scene.ankle_torque_adr[s]) for s in self._stance}
        # the ankle sensor site in its foot body, and the sole plane's height in the sensor frame
        self._ankle_in_foot = {}
        for s in self._stance:
            site = self._ankle_site[s]
            if int(model.site_bodyid[site]) != self._foot_body[s]:
                raise ValueError(f"the {s} ankle F/T site must be on the foot body")
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, model.site_quat[site])
            R = R.reshape(3, 3)
            sole_in_site = R.T @ (model.site_pos[self._sole_site[s]] - model.site_pos[site])
            self._ankle_in_foot[s] = (model.site_pos[site].copy(), R, float(sole_in_site[2]))
        self._rock = get_terrain(scene.terrain).point_contact
        support = scene.support_geom_id
        self._rock_centre = model.geom_pos[support].copy()
        self._rock_radius = float(model.geom_size[support][0]) if self._rock else 0.0
        self._R_body = np.zeros(9)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._p = np.zeros(3)
        self._v = np.zeros(3)
        self._bias = np.zeros(3)
        self._P = np.eye(6) * 1e-8
        self._R = np.zeros((6, 6))
        eye = np.eye(3)
        self._F = np.block([[eye, self.dt * eye], [np.zeros((3, 3)), eye]])
        b = np.concatenate([self.dt * self.dt * eye, self.dt * eye])  # (6, 3)
        self._Q = self.q_accel * (b @ b.T)
        self._q_prev = np.zeros(model.nq - 7)
        self._qd = np.zeros(model.nv - 6)
        self._qj = np.zeros(model.nq - 7)
        self._qdd_input: np.ndarray | None = None
        bj = np.array([self.dt * self.dt, self.dt])
        self._Qj = float(joint_accel_std) ** 2 * np.outer(bj, bj)
        self._rj = max(float(encoder_resolution_rad), 1e-9) ** 2 / 12.0
        self.joint_gate = float(joint_innovation_gate)
        nj = model.nq - 7
        # per joint 2x2 covariance [[P00, P01], [P01, P11]] of [q, qd], as three (nj,) arrays
        self._Pj = (np.full(nj, self._rj), np.zeros(nj), np.full(nj, 1e-8))
        self._point_in_foot: dict[str, np.ndarray] = {}
        self._anchor_in_world: dict[str, np.ndarray] = {}
        self._anchor_pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._sole_centre_in_foot: dict[str, np.ndarray] = {}
        self._loaded: dict[str, bool] = {}
        #: per stance side, whether it gave a kinematic measurement at the last update
        self.measured: dict[str, bool] = {s: False for s in self._stance}

    # ----------------------------------------------------------------------------------------------
    def reset(
        self, qpos0: np.ndarray, qvel0: np.ndarray, gyro_bias0: np.ndarray | None = None
    ) -> mujoco.MjData:
        """Start from the calibrated initial state ``qpos0`` / ``qvel0`` (shapes ``(nq,)``, ``(nv,)``).

        ``gyro_bias0``: the gyro bias from a standstill calibration, IMU frame, shape ``(3,)`` in [rad/s]
        (default zero).
        """
        self._p = np.array(qpos0[0:3], dtype=float)
        self._quat = np.array(qpos0[3:7], dtype=float)
        self._v = np.array(qvel0[0:3], dtype=float)
        self._bias = np.zeros(3) if gyro_bias0 is None else np.array(gyro_bias0, dtype=float)
        self._P = np.eye(6) * 1e-8
        self._accel_error = np.zeros(3)
        self._a_world = np.zeros(3)
        self._aided = False
        self._q_prev = np.array(qpos0[7:], dtype=float)
        self._qj = np.array(qpos0[7:], dtype=float)
        self._qd = np.array(qvel0[6:], dtype=float)
        nj = len(self._qj)
        self._Pj = (np.full(nj, self._rj), np.zeros(nj), np.full(nj, 1e-8))
        self._qdd_input = None
        d = self.data
        d.qpos[:] = qpos0
        d.qvel[:] = qvel0
        d.time = 0.0
        self._kinematics()
        for s in self._stance:
            self._anchor(s)
            self._loaded[s] = True
        return d

    def _kinematics(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def _anchor(self, side: str) -> None:
        """Fix the contact point of a foot that (re)gains load at the current estimate."""
        d = self.data
        body = self._foot_body[side]
        R_foot = d.xmat[body].reshape(3, 3)
        site = self._sole_site[side]
        sole = d.site_xpos[site]
        if self._rock:
            n = d.site_xmat[site].reshape(3, 3)[:, 2]
            c = self._rock_centre
            contact = c + float((sole - c) @ n) * n  # the sphere centre projected on the sole plane
            self._anchor_in_world[side] = c.copy()
        else:
            contact = sole.copy()
            self._anchor_in_world[side] = sole.copy()
        self._point_in_foot[side] = R_foot.T @ (contact - d.xpos[body])
        self._sole_centre_in_foot[side] = R_foot.T @ (sole - d.xpos[body])
        self._anchor_pose[side] = (R_foot.copy(), d.xpos[body].copy())

    def _cop_in_foot(self, side: str, sensordata: np.ndarray) -> tuple[np.ndarray, float]:
        """Return the foot's CoP on its sole plane (foot body frame, [m]) and its normal force [N].

        From the ankle F/T sensor, the foot's weight compensated with the estimated orientation.
        """
        d = self.data
        site = self._ankle_site[side]
        R_site = d.site_xmat[site].reshape(3, 3)
        pos, R_in_foot, h = self._ankle_in_foot[side]
        fa, ta = self._force_adr[side], self._torque_adr[side]
        weight = self._foot_mass[side] * (R_site.T @ self._gravity)  # in the site frame
        body = self._foot_body[side]
        lever = R_site.T @ (d.xipos[body] - d.site_xpos[site])
        f = -sensordata[fa : fa + 3] - weight
        tau = -sensordata[ta : ta + 3] - _cross(lever, weight)
        fz = float(f[2])
        if fz <= 1e-6:
            return np.full(3, np.nan), fz
        x = (h * f[0] - tau[1]) / fz
        y = (tau[0] + h * f[1]) / fz
        return pos + R_in_foot @ np.array([x, y, h]), fz

    def _ground_normal_force(self, side: str, sensordata: np.ndarray) -> float:
        d = self.data
        R = d.site_xmat[self._ankle_site[side]].reshape(3, 3)
        adr = self._force_adr[side]
        f_parent = R @ sensordata[adr : adr + 3]
        return float(-f_parent[2] - self._foot_mass[side] * self._gravity[2])

    def set_joint_acceleration_input(self, qdd: np.ndarray | None) -> None:
        """Give the joint accelerations the whole-body layer planned for the torques just sent.

        ``qdd``: shape ``(nv - 6,)`` in [rad/s^2] (``None``: unknown, predicted as zero). The
        quantised-encoder filter predicts with it (the robot knows what it commanded); without
        quantisation it is unused.
        """
        self._qdd_input = None if qdd is None else np.array(qdd, dtype=float)

    def _joint_filter(self, q_counts: np.ndarray) -> np.ndarray:
        """One step of the per-joint Kalman filter on quantised encoders; returns the filtered positions.

        State per joint ``[q, qd]``, predicted with the planned acceleration
        (:meth:`set_joint_acceleration_input`) as MuJoCo integrates (``qd += dt qdd``, ``q += dt qd``),
        process noise ``joint_accel_std`` on the acceleration; measurement: the encoder position,
        variance ``resolution^2 / 12`` (uniform rounding). Each joint has its own covariance: a joint whose
        innovation is more than ``sqrt(joint_innovation_gate)`` standard deviations off (its motion is not
        the planned one: a foot rocking on the beam, an impact) has its predicted covariance scaled up by
        ``NIS / gate`` (fading memory), so the filter follows it instead of lagging behind it.
        """
        dt = self.dt
        u = self._qdd_input if self._qdd_input is not None else 0.0
        self._qd = self._qd + dt * u
        self._qj = self._qj + dt * self._qd
        P00, P01, P11 = self._Pj
        Q = self._Qj
        p00 = P00 + 2.0 * dt * P01 + dt * dt * P11 + Q[0, 0]
        p01 = P01 + dt * P11 + Q[0, 1]
        p11 = P11 + Q[1, 1]
        innovation = q_counts - self._qj
        if self.joint_gate > 0.0:
            nis = innovation * innovation / (p00 + self._rj)
            fade = np.maximum(1.0, nis / self.joint_gate)
            p00, p01, p11 = p00 * fade, p01 * fade, p11 * fade
        s = p00 + self._rj
        k0, k1 = p00 / s, p01 / s
        self._qj = self._qj + k0 * innovation
        self._qd = self._qd + k1 * innovation
        self._Pj = ((1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01)
        return self._qj

    # ----------------------------------------------------------------------------------------------
    def update(self, readings: SensorReadings) -> mujoco.MjData:
        """Advance the estimate by one period with ``readings``; returns :attr:`data` (estimated state)."""
        dt = self.dt
        d = self.data
        # 1. joints
        q = readings.joint_position_rad
        if readings.joint_velocity_radps is not None:
            self._qd = np.array(readings.joint_velocity_radps, dtype=float)
            self._q_prev = np.array(q, dtype=float)
        else:
            q = self._joint_filter(q)
        r_vel = self.r_vel if readings.joint_velocity_radps is not None else self.r_vel_quantised
        # 2. translation prediction with the previous attitude
        R_body = self._R_body
        mujoco.mju_quat2Mat(R_body, self._quat)
        R_site = R_body.reshape(3, 3) @ self._R_site_in_body
        accel = readings.accel_in_imu
        norm_a = math.sqrt(float(accel.dot(accel)))  # what np.linalg.norm computes for a vector
        a_world = R_site @ accel + self._gravity if norm_a > 1e-6 else np.zeros(3)
        self._a_world = a_world
        self._v = self._v + dt * a_world
        self._p = self._p + dt * self._v
        self._P = self._F @ self._P @ self._F.T + self._Q
        # 3. attitude
        omega_site = readings.gyro_in_imu - self._bias
        if self._aided:
            # velocity-aided: a roll / pitch error shows as an acceleration error of the prediction that the
            # leg kinematics correct: dv/dt = -g (dtheta x e_z), so e_z x dv/dt / g = -dtheta (horizontal)
            error = R_site.T @ (_cross(_E_Z, self._accel_error) / self._g)
        elif norm_a > 1e-6:
            up_measured = accel / norm_a
            up_predicted = R_site.T @ _E_Z
            trust = min(1.0, max(0.0, 1.0 - abs(norm_a - self._g) / 2.0))
            error = _cross(up_measured, up_predicted) * trust
        else:
            error = np.zeros(3)
        correction = self.kp * error
        self._bias -= self.ki * error * dt
        omega_body = self._R_site_in_body @ omega_site
        mujoco.mju_quatIntegrate(self._quat, self._R_site_in_body @ (omega_site + correction), dt)
        mujoco.mju_normalize4(self._quat)
        # 4. leg kinematics at the predicted state
        d.qpos[0:3] = self._p
        d.qpos[3:7] = self._quat
        d.qpos[7:] = q
        d.qvel[0:3] = self._v
        d.qvel[3:6] = omega_body
        d.qvel[6:] = self._qd
        d.sensordata[:] = readings.sensordata
        d.time = readings.time_s
        self._kinematics()
        X = np.concatenate([self._p, self._v])  # (6,): [p, v] of the base in the world
        P = self._P
        any_measured = False
        for s in self._stance:
            loaded = self._ground_normal_force(s, readings.sensordata) > self.threshold_N
            if loaded and not self._loaded[s]:
                self._anchor(s)
            self._loaded[s] = loaded
            self.measured[s] = loaded
            if not loaded:
                continue
            body = self._foot_body[s]
            R_foot = d.xmat[body].reshape(3, 3)
            cop, fz = self._cop_in_foot(s, readings.sensordata)
            cop_ok = fz > 5.0 * self.threshold_N and np.isfinite(cop).all()
            if self._rock:
                # the sole point touching the rock is where the ankle sensor puts the foot's CoP (a point
                # contact): this also follows a sole creeping (slipping) over the rock
                if cop_ok:
                    self._point_in_foot[s] = cop
            else:
                # floor / beam: the sole point under the CoP does not move, also when the sole rolls about
                # an edge (the CoP is then on that edge, whose points stay put); it is where the foot's
                # pose at loading puts it
                self._point_in_foot[s] = cop if cop_ok else self._sole_centre_in_foot[s]
            point = d.xpos[body] + R_foot @ self._point_in_foot[s]
            mujoco.mj_jac(self.model, d, self._jacp, self._jacr, point, body)
            v_point = self._jacp @ d.qvel
            z_sole = d.site_xmat[self._sole_site[s]].reshape(3, 3)[:, 2]
            R = self._R
            R[:] = 0.0
            if self._rock:
                target = self._anchor_in_world[s] + self._rock_radius * z_sole
                # position: isotropic; velocity: only the sole-normal component of the contact point's
                # velocity is zero (the sole rolls on the sphere); along the sole it may slip
                R[0:3, 0:3] = self.r_pos * _EYE3
                nn = np.outer(z_sole, z_sole)
                R[3:6, 3:6] = r_vel * nn + self.r_vel_slip * (_EYE3 - nn)
            else:
                R0, p0 = self._anchor_pose[s]
                target = p0 + R0 @ self._point_in_foot[s]
                tilt = math.acos(max(-1.0, min(1.0, float(z_sole[2]))))
                scale = 1.0 + (tilt / TILT_TRUST_RAD) ** 2
                R[0:3, 0:3] = self.r_pos * scale * _EYE3
                R[3:6, 3:6] = r_vel * scale * _EYE3
            Y = np.concatenate([target - point, -v_point])
            K = _solve(P + R, P).T  # P (P + R)^-1, both symmetric
            X = X + K @ Y
            P = P - K @ P
            any_measured = True
            if self._rock:
                omega_foot = self._jacr @ d.qvel
                self._point_in_foot[s] = self._point_in_foot[s] + R_foot.T @ (
                    self._rock_radius * _cross(omega_foot, z_sole) * dt
                )
        self._P = 0.5 * (P + P.T)
        accel_error = (X[3:6] - self._v) / dt
        self._accel_error += self._beta * (accel_error - self._accel_error)
        self._aided = any_measured
        self._p, self._v = X[0:3].copy(), X[3:6].copy()
        if any_measured:
            d.qpos[0:3] = self._p
            d.qvel[0:3] = self._v
            self._kinematics()
        return d

    @property
    def base_acceleration_in_world(self) -> np.ndarray:
        """The base (IMU site) acceleration of the last update, ``R a_imu + g``, shape ``(3,)`` in [m/s^2].

        It is what the accelerometer measured over the last physics step, whatever the feet did: a sliding
        stance sole does not enter it (it does enter the leg-kinematics velocity).
        """
        return self._a_world.copy()

    @property
    def gyro_bias_estimate(self) -> np.ndarray:
        """The attitude filter's gyro bias estimate, in the IMU frame, shape ``(3,)`` in [rad/s]."""
        return self._bias.copy()
