"""The kinematic-inertial base estimator: IMU attitude filter + stance-foot kinematics fused with the IMU.

It reads only :class:`~surena_sim.estimation.sensors.SensorReadings` (pelvis gyro and accelerometer, joint
encoders, ankle force/torque), never the free joint's ``qpos`` / ``qvel``. Per control tick:

1. **Joints**: encoder positions as read; velocities from the encoders, or, when they are quantised, by
   differentiating the positions through a first-order low-pass (``joint_velocity_cutoff_hz``).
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
from surena_sim.estimation.sensors import SensorReadings
from surena_sim.scene import Scene
from surena_sim.terrains import get_terrain

TILT_TRUST_RAD = 0.02  # a sole tilted this far from level has its kinematic measurement variance doubled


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

    """

    def __init__(
        self,
        scene: Scene,
        period_s: float,
        *,
        attitude_kp: float = 0.3,
        attitude_ki: float = 0.03,
        accel_process_std: float = 0.5,
        position_std: float = 0.002,
        velocity_std: float = 0.01,
        joint_velocity_cutoff_hz: float = 40.0,
        quantised_velocity_std: float = 1.0,
        contact_force_threshold_N: float = 20.0,
        aiding_time_constant_s: float = 0.02,
    ) -> None:
        model = scene.model
        self.model = model
        self.scene = scene
        self.dt = float(period_s)
        self.kp = float(attitude_kp)
        self.ki = float(attitude_ki)
        self.q_accel = float(accel_process_std) ** 2
        self.r_pos = float(position_std) ** 2
        self.r_vel = float(velocity_std) ** 2
        self.r_vel_quantised = float(quantised_velocity_std) ** 2
        tau = 1.0 / (2.0 * math.pi * float(joint_velocity_cutoff_hz))
        self._alpha = self.dt / (tau + self.dt)
        self._beta = self.dt / (float(aiding_time_constant_s) + self.dt)
        self._accel_error = np.zeros(3)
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
        self._jacp = np.zeros((3, model.nv))
        self._R_body = np.zeros(9)
        self._gravity_xyz = tuple(float(x) for x in self._gravity)
        self._jacr = np.zeros((3, model.nv))
        self._quat = np.array([1.0, 0.0, 0.0, 0.0])
        self._p = np.zeros(3)
        self._v = np.zeros(3)
        self._bias = np.zeros(3)
        self._P = np.eye(2) * 1e-8
        self._q_prev = np.zeros(model.nq - 7)
        self._qd = np.zeros(model.nv - 6)
        self._point_in_foot: dict[str, np.ndarray] = {}
        self._anchor_in_world: dict[str, np.ndarray] = {}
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
        self._P = np.eye(2) * 1e-8
        self._accel_error = np.zeros(3)
        self._aided = False
        self._q_prev = np.array(qpos0[7:], dtype=float)
        self._qd = np.array(qvel0[6:], dtype=float)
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

    def _cop_in_foot(self, side: str, sensordata: np.ndarray) -> tuple[np.ndarray, float]:
        """Return the foot's CoP on its sole plane (foot body frame, [m]) and its normal force [N].

        From the ankle F/T sensor, the foot's weight compensated with the estimated orientation.
        """
        # 3-vector algebra on Python floats: numpy's per-call overhead dominates at this size
        d = self.data
        site = self._ankle_site[side]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = d.site_xmat[site].tolist()
        pos, R_in_foot, h = self._ankle_in_foot[side]
        fa, ta = self._force_adr[side], self._torque_adr[side]
        m = self._foot_mass[side]
        gx, gy, gz = self._gravity_xyz
        # the foot's weight in the site frame: m R_site^T g
        wx = m * (r00 * gx + r10 * gy + r20 * gz)
        wy = m * (r01 * gx + r11 * gy + r21 * gz)
        wz = m * (r02 * gx + r12 * gy + r22 * gz)
        bx, by, bz = d.xipos[self._foot_body[side]].tolist()
        sx, sy, sz = d.site_xpos[site].tolist()
        ex, ey, ez = bx - sx, by - sy, bz - sz
        lx = r00 * ex + r10 * ey + r20 * ez  # lever = R_site^T (c_foot - site)
        ly = r01 * ex + r11 * ey + r21 * ez
        lz = r02 * ex + r12 * ey + r22 * ez
        f0, f1, f2 = sensordata[fa : fa + 3].tolist()
        t0, t1, _ = sensordata[ta : ta + 3].tolist()
        fx, fy, fz = -f0 - wx, -f1 - wy, -f2 - wz
        tau_x = -t0 - (ly * wz - lz * wy)
        tau_y = -t1 - (lz * wx - lx * wz)
        if fz <= 1e-6:
            return np.full(3, np.nan), fz
        x = (h * fx - tau_y) / fz
        y = (tau_x + h * fy) / fz
        return pos + R_in_foot @ np.array([x, y, h]), fz

    def _ground_normal_force(self, side: str, sensordata: np.ndarray) -> float:
        R = self.data.site_xmat[self._ankle_site[side]]
        adr = self._force_adr[side]
        f0, f1, f2 = sensordata[adr : adr + 3].tolist()
        f_parent_z = float(R[6]) * f0 + float(R[7]) * f1 + float(R[8]) * f2
        return -f_parent_z - self._foot_mass[side] * self._gravity_xyz[2]

    # ----------------------------------------------------------------------------------------------
    def update(self, readings: SensorReadings) -> mujoco.MjData:
        """Advance the estimate by one period with ``readings``; returns :attr:`data` (estimated state)."""
        # The per-axis Kalman filter's 2x2 covariance and the 3-vectors are handled as Python floats:
        # numpy's per-call overhead (np.cross, a 2x2 inverse) dominated this tick at these sizes.
        dt = self.dt
        d = self.data
        # 1. joints
        q = readings.joint_position_rad
        if readings.joint_velocity_radps is not None:
            self._qd = np.array(readings.joint_velocity_radps, dtype=float)
        else:
            self._qd += self._alpha * ((q - self._q_prev) / dt - self._qd)
        r_vel = self.r_vel if readings.joint_velocity_radps is not None else self.r_vel_quantised
        self._q_prev = np.array(q, dtype=float)
        # 2. translation prediction with the previous attitude
        R_body = self._R_body
        mujoco.mju_quat2Mat(R_body, self._quat)
        R_site = R_body.reshape(3, 3) @ self._R_site_in_body
        s00, s01, s02, s10, s11, s12, s20, s21, s22 = R_site.ravel().tolist()
        ax, ay, az = readings.accel_in_imu.tolist()
        norm_a = math.sqrt(ax * ax + ay * ay + az * az)
        gx, gy, gz = self._gravity_xyz
        px, py, pz = self._p.tolist()
        vx, vy, vz = self._v.tolist()
        if norm_a > 1e-6:
            vx += dt * (s00 * ax + s01 * ay + s02 * az + gx)
            vy += dt * (s10 * ax + s11 * ay + s12 * az + gy)
            vz += dt * (s20 * ax + s21 * ay + s22 * az + gz)
        px += dt * vx
        py += dt * vy
        pz += dt * vz
        # P <- F P F^T + q b b^T with F = [[1, dt], [0, 1]], b = [dt^2, dt]
        p00, p01, p10, p11 = self._P.ravel().tolist()
        qa = self.q_accel
        p00, p01, p10 = (
            p00 + dt * p10 + dt * (p01 + dt * p11) + qa * (dt * dt) * (dt * dt),
            p01 + dt * p11 + qa * (dt * dt) * dt,
            p10 + dt * p11 + qa * dt * (dt * dt),
        )
        p11 = p11 + qa * dt * dt
        # 3. attitude
        bx, by, bz = self._bias.tolist()
        gyro_x, gyro_y, gyro_z = readings.gyro_in_imu.tolist()
        wx, wy, wz = gyro_x - bx, gyro_y - by, gyro_z - bz
        if self._aided:
            # velocity-aided: a roll / pitch error shows as an acceleration error of the prediction that the
            # leg kinematics correct: dv/dt = -g (dtheta x e_z), so e_z x dv/dt / g = -dtheta (horizontal)
            e0, e1, _ = self._accel_error.tolist()
            cx, cy = -e1 / self._g, e0 / self._g  # e_z x accel_error / g (its z component is 0)
            ex = s00 * cx + s10 * cy
            ey = s01 * cx + s11 * cy
            ez = s02 * cx + s12 * cy
        elif norm_a > 1e-6:
            mx, my, mz = ax / norm_a, ay / norm_a, az / norm_a  # measured up
            ux, uy, uz = s20, s21, s22  # predicted up: R_site^T e_z
            trust = min(1.0, max(0.0, 1.0 - abs(norm_a - self._g) / 2.0))
            ex = (my * uz - mz * uy) * trust
            ey = (mz * ux - mx * uz) * trust
            ez = (mx * uy - my * ux) * trust
        else:
            ex = ey = ez = 0.0
        kp, ki = self.kp, self.ki
        self._bias = np.array([bx - ki * ex * dt, by - ki * ey * dt, bz - ki * ez * dt])
        Rb = self._R_site_in_body
        omega_body = Rb @ np.array([wx, wy, wz])
        mujoco.mju_quatIntegrate(self._quat, Rb @ np.array([wx + kp * ex, wy + kp * ey, wz + kp * ez]), dt)
        mujoco.mju_normalize4(self._quat)
        # 4. leg kinematics at the predicted state
        qpos, qvel = d.qpos, d.qvel
        qpos[0:3] = (px, py, pz)
        qpos[3:7] = self._quat
        qpos[7:] = q
        qvel[0:3] = (vx, vy, vz)
        qvel[3:6] = omega_body
        qvel[6:] = self._qd
        d.sensordata[:] = readings.sensordata
        d.time = readings.time_s
        self._kinematics()
        x_p = [px, py, pz]  # the state per axis: position, velocity
        x_v = [vx, vy, vz]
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
            if self._rock:
                # the sole point touching the rock is where the ankle sensor puts the foot's CoP (a point
                # contact): this also follows a sole creeping over the rock
                cop, fz = self._cop_in_foot(s, readings.sensordata)
                if fz > 5.0 * self.threshold_N and np.isfinite(cop).all():
                    self._point_in_foot[s] = cop
            point = d.xpos[body] + R_foot @ self._point_in_foot[s]
            mujoco.mj_jac(self.model, d, self._jacp, self._jacr, point, body)
            v_point = (self._jacp @ qvel).tolist()
            sole_rot = d.site_xmat[self._sole_site[s]]
            zx, zy, zz = float(sole_rot[2]), float(sole_rot[5]), float(sole_rot[8])  # the sole's z axis
            ox, oy, oz = self._anchor_in_world[s].tolist()
            if self._rock:
                rr = self._rock_radius
                target = (ox + rr * zx, oy + rr * zy, oz + rr * zz)
                scale = 1.0
            else:
                target = (ox, oy, oz)
                tilt = math.acos(max(-1.0, min(1.0, zz)))
                scale = 1.0 + (tilt / TILT_TRUST_RAD) ** 2
            # S = P + diag(r_pos, r_vel) scale, K = P S^-1, X += K Y, P = (I - K) P
            s00, s01, s10, s11 = p00 + self.r_pos * scale, p01, p10, p11 + r_vel * scale
            det = s00 * s11 - s01 * s10
            i00, i01, i10, i11 = s11 / det, -s01 / det, -s10 / det, s00 / det
            k00 = p00 * i00 + p01 * i10
            k01 = p00 * i01 + p01 * i11
            k10 = p10 * i00 + p11 * i10
            k11 = p10 * i01 + p11 * i11
            for axis, (t, pt, vp) in enumerate(zip(target, point.tolist(), v_point, strict=True)):
                y_pos, y_vel = t - pt, -vp
                x_p[axis] += k00 * y_pos + k01 * y_vel
                x_v[axis] += k10 * y_pos + k11 * y_vel
            p00, p01, p10, p11 = (
                (1.0 - k00) * p00 - k01 * p10,
                (1.0 - k00) * p01 - k01 * p11,
                -k10 * p00 + (1.0 - k11) * p10,
                -k10 * p01 + (1.0 - k11) * p11,
            )
            any_measured = True
            if self._rock:
                o0, o1, o2 = (self._jacr @ qvel).tolist()  # the foot's angular velocity
                step = self._rock_radius * dt
                roll = np.array(
                    [(o1 * zz - o2 * zy) * step, (o2 * zx - o0 * zz) * step, (o0 * zy - o1 * zx) * step]
                )
                self._point_in_foot[s] = self._point_in_foot[s] + R_foot.T @ roll
        sym = 0.5 * (p01 + p10)
        self._P = np.array([[p00, sym], [sym, p11]])
        beta = self._beta
        err = self._accel_error
        self._accel_error = np.array(
            [e + beta * ((xv - v) / dt - e) for e, xv, v in zip(err.tolist(), x_v, (vx, vy, vz), strict=True)]
        )
        self._aided = any_measured
        self._p, self._v = np.array(x_p), np.array(x_v)
        if any_measured:
            qpos[0:3] = x_p
            qvel[0:3] = x_v
            self._kinematics()
        return d

    @property
    def gyro_bias_estimate(self) -> np.ndarray:
        """The attitude filter's gyro bias estimate, in the IMU frame, shape ``(3,)`` in [rad/s]."""
        return self._bias.copy()
