"""State estimation: the :class:`~surena_sim.state.StateEstimate` of one tick from what the robot senses.

Inputs (what a real robot measures): joint encoders and an IMU-like base pose and velocity (``data.qpos``,
``data.qvel``), the ankle force/torque sensors (``data.sensordata``), and the contact geometry for the
support polygon (:mod:`surena_sim.contacts`).

Computed:

- CoM, CoM velocity, linear momentum and angular momentum about the CoM (world axes) with Pinocchio
  (``computeCentroidalMomentum``) from the state converted by :mod:`surena_sim.robot`.
- Per foot, the ground reaction wrench from the ankle sensor. MuJoCo's ``<force>`` / ``<torque>`` sensors give
  the wrench the parent (ankle link) applies to the foot body, at the sensor site, in the site frame. The
  foot body (its mass ``m_f``, CoM ``c_f``) lies between the sensor and the ground; it is compensated
  statically: ``f_ground = -f_parent - m_f g`` and ``tau_ground(site) = -tau_parent - (c_f - site) x m_f g``
  (the foot's own acceleration is neglected: in stance it is ~0). The wrench is then moved to the sole
  centre, and the foot CoP is where its line of action meets the sole plane.
- A foot counts as loaded (``in_contact``) when its normal force exceeds a threshold (20 N) **and** its
  sole touches the terrain (contact geometry, :mod:`surena_sim.contacts`): a swinging foot's own inertia
  can read as tens of newtons on the sensor, which must not enter the ground reaction.
- Overall: ground reaction force (sum over loaded feet), CoP on the horizontal support plane
  (``z = support height``), the measured flywheel torque = the moment of the ground reaction about the CoM,
  ``Hdot = sum_i (p_i - c) x f_i + tau_i``, the CMP (the line through the CoM parallel to the GRF meets the
  support plane), the capture point with ``omega = sqrt(g / (c_z - support height))``.
- Torso (the robot's torso body) tilt about world x and y: the horizontal rotation vector that turns
  world z onto the torso's z axis, ``angle * (-z_y, z_x) / sin(angle)`` with ``angle = acos(z_z)``
  (:func:`tilt_vector`). Its magnitude is the torso's true tilt (the verdict's, the flywheel's disc
  limit); the former per-axis angles ``atan2(-z_y, z_z)``, ``atan2(z_x, z_z)`` blow a small pitch up
  near a 1.3 rad roll (``z_z`` small) into a large one.

Timing: kinematic quantities (CoM, momenta) are those of the current ``qpos`` / ``qvel``; the sensor readings,
site frames and contacts are those MuJoCo computed in the last ``mj_step`` / ``mj_forward`` (after
``mj_step`` they belong to the state before the integration, a one-timestep sensing latency).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin

from surena_sim import robot as rb
from surena_sim.contacts import SupportTracker
from surena_sim.errors import ModelError
from surena_sim.robots.description import SIDES
from surena_sim.scene import Scene
from surena_sim.state import FootWrench, StateEstimate
from surena_sim.support import SupportPolygon

CONTACT_FORCE_THRESHOLD_N = 20.0  # a foot whose ground normal force exceeds this is "in contact"


def tilt_vector(zx: float, zy: float, zz: float) -> np.ndarray:
    """Rotation vector ``(about x, about y)`` in [rad] turning world z onto a body's z axis ``(zx, zy, zz)``.

    The rotation is the smallest one (about a horizontal axis): ``angle = acos(zz)`` about
    ``(-zy, zx) / sin(angle)``; shape ``(2,)``. Near upright it equals ``(atan2(-zy, zz), atan2(zx, zz))``.
    """
    s = math.hypot(zx, zy)
    angle = math.atan2(s, zz)
    scale = angle / s if s > 1e-9 else 1.0
    return np.array([-zy * scale, zx * scale])


def tilt_vector_rate(zx: float, zy: float, zz: float, wx: float, wy: float, wz: float) -> np.ndarray:
    """Time derivative of :func:`tilt_vector` for a body turning at ``omega`` (world axes), in [rad/s].

    ``zdot = omega x z``; the tilt ``k (-z_y, z_x)`` with ``k = angle / s``, ``s = |(z_x, z_y)|``,
    ``angle = atan2(s, z_z)`` differentiates to ``kdot (-z_y, z_x) + k (-zdot_y, zdot_x)``. A turn about
    the body's own z axis moves no tilt (``omega`` parallel to ``z``: ``zdot = 0``). Shape ``(2,)``.
    """
    dzx = wy * zz - wz * zy
    dzy = wz * zx - wx * zz
    dzz = wx * zy - wy * zx
    s = math.hypot(zx, zy)
    if s < 1e-6:  # upright: k = 1, kdot = 0
        return np.array([-dzy, dzx])
    angle = math.atan2(s, zz)
    k = angle / s
    ds = (zx * dzx + zy * dzy) / s
    dangle = ds * zz - s * dzz  # (z_x, z_y, z_z) is a unit vector
    dk = (dangle * s - angle * ds) / (s * s)
    return np.array([-zy * dk - dzy * k, zx * dk + dzx * k])


class StateEstimator:
    """Builds :class:`StateEstimate` objects from a scene's ``MjData``, reusing its buffers.

    Args:
        scene: the scene (sensor addresses, terrain, stance).
        pin_model: Pinocchio model of the robot (default: from the bundled MJCF).
        contact_force_threshold_N: normal force above which a foot counts as loaded, in [N].

    """

    def __init__(
        self,
        scene: Scene,
        pin_model: object | None = None,
        contact_force_threshold_N: float = CONTACT_FORCE_THRESHOLD_N,
    ) -> None:
        self.scene = scene
        self.model = scene.model
        self.pin_model = rb.pinocchio_model(robot=scene.robot) if pin_model is None else pin_model
        rb.check_joint_order(scene.robot_model, self.pin_model)
        self.pin_data = self.pin_model.createData()
        self.support_tracker = SupportTracker(scene)
        self.threshold_N = float(contact_force_threshold_N)
        self.mass_kg = float(sum(inertia.mass for inertia in self.pin_model.inertias))
        self.gravity_mps2 = float(np.linalg.norm(self.model.opt.gravity))
        self.support_height_m = float(scene.support_height_m)
        self._gravity = self.model.opt.gravity.copy()
        self._gravity_xyz = tuple(float(x) for x in self._gravity)
        self._q = np.zeros(self.pin_model.nq)
        self._v = np.zeros(self.pin_model.nv)
        self._R = np.zeros(9)
        self._feet = []
        for side in SIDES:
            body = scene.foot_body_ids[side]
            self._feet.append(
                (
                    side,
                    body,
                    float(self.model.body_mass[body]),
                    scene.ankle_site_ids[side],
                    scene.sole_site_ids[side],
                    scene.ankle_force_adr[side],
                    scene.ankle_torque_adr[side],
                )
            )
        self._torso = scene.torso_body_id
        self._torso_frame = self.pin_model.getFrameId(scene.robot.torso_body)
        if self._torso_frame >= self.pin_model.nframes:
            raise ModelError(
                f"{scene.robot.name}: no Pinocchio frame for the torso body {scene.robot.torso_body!r}"
            )

    # ----------------------------------------------------------------------------------------------
    def foot_wrench(self, data: mujoco.MjData, side: str) -> FootWrench:
        """Ground reaction wrench of one foot from its ankle sensor (see the module docstring).

        ``in_contact`` here uses the force threshold and the contact geometry of ``data``.
        """
        for foot in self._feet:
            if foot[0] == side:
                self.support_tracker.points_in_world(data)
                return self._foot_wrench(data, foot, self.support_tracker.touching[side])
        raise KeyError(f"unknown side {side!r}; valid: {', '.join(SIDES)}")

    def _foot_wrench(self, data: mujoco.MjData, foot: tuple, touching: bool = True) -> FootWrench:
        # 3-vector algebra on Python floats: numpy's per-call overhead dominates at this size
        _, body, mass, ankle, sole, f_adr, t_adr = foot
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = data.site_xmat[ankle].tolist()
        sensordata = data.sensordata
        fx, fy, fz = sensordata[f_adr : f_adr + 3].tolist()
        mx, my, mz = sensordata[t_adr : t_adr + 3].tolist()
        sx, sy, sz = data.site_xpos[ankle].tolist()
        bx, by, bz = data.xipos[body].tolist()
        gx, gy, gz = self._gravity_xyz
        wx, wy, wz = mass * gx, mass * gy, mass * gz
        # ground force: -f_parent - m_f g, with f_parent = R_site f_sensor
        force_x = -(r00 * fx + r01 * fy + r02 * fz) - wx
        force_y = -(r10 * fx + r11 * fy + r12 * fz) - wy
        force_z = -(r20 * fx + r21 * fy + r22 * fz) - wz
        # torque about the site: -t_parent - (c_f - site) x m_f g
        dx, dy, dz = bx - sx, by - sy, bz - sz
        tsx = -(r00 * mx + r01 * my + r02 * mz) - (dy * wz - dz * wy)
        tsy = -(r10 * mx + r11 * my + r12 * mz) - (dz * wx - dx * wz)
        tsz = -(r20 * mx + r21 * my + r22 * mz) - (dx * wy - dy * wx)
        px, py, pz = data.site_xpos[sole].tolist()
        # moved to the sole centre: + (site - sole) x force
        ex, ey, ez = sx - px, sy - py, sz - pz
        tx = tsx + (ey * force_z - ez * force_y)
        ty = tsy + (ez * force_x - ex * force_z)
        tz = tsz + (ex * force_y - ey * force_x)
        sole_rot = data.site_xmat[sole]
        nx, ny, nz = float(sole_rot[2]), float(sole_rot[5]), float(sole_rot[8])  # sole z axis
        fn = force_x * nx + force_y * ny + force_z * nz
        in_contact = touching and fn > self.threshold_N
        if fn > 1e-9:
            cop = np.array([px + (ny * tz - nz * ty) / fn, py + (nz * tx - nx * tz) / fn])
        else:
            cop = np.full(2, np.nan)
        return FootWrench(
            force_in_world=np.array([force_x, force_y, force_z]),
            torque_about_sole_in_world=np.array([tx, ty, tz]),
            sole_in_world=np.array([px, py, pz]),
            cop_in_world=cop,
            in_contact=bool(in_contact),
        )

    # ----------------------------------------------------------------------------------------------
    def estimate(
        self,
        data: mujoco.MjData,
        push_force_true_in_world: np.ndarray | None = None,
        support: SupportPolygon | None = None,
    ) -> StateEstimate:
        """Estimate the state at ``data``.

        Args:
            data: MuJoCo data after ``mj_step`` or ``mj_forward`` (sensors and contacts computed).
            push_force_true_in_world: the true push, shape ``(3,)`` in [N], passed through for controllers in
                an explicitly labelled oracle mode; ``None`` otherwise.
            support: a support polygon to report instead of the contact-geometry one (a plant that knows the
                region its whole-body layer can use); ``None``: :meth:`SupportTracker.support_polygon`.
                Which feet touch comes from the contact geometry either way.

        Returns:
            The StateEstimate (fresh arrays; nothing in it is reused by later calls).

        """
        q = rb.mj_to_pin_q(data.qpos, out=self._q)
        v = self._v
        mujoco.mju_quat2Mat(self._R, data.qpos[3:7])
        R = self._R.reshape(3, 3)
        v[0:3] = data.qvel[0:3] @ R  # R^T qvel_lin
        v[3:] = data.qvel[3:]
        hg = pin.computeCentroidalMomentum(self.pin_model, self.pin_data, q, v).vector  # [linear; angular]
        com = self.pin_data.com[0].copy()
        linear = hg[:3]
        angular = hg[3:]
        com_vel = linear / self.mass_kg

        tracker = self.support_tracker
        if support is None:
            support = tracker.support_polygon(data)  # also updates support_tracker.touching
        else:
            tracker.update_touching(data)  # which soles touch, as support_polygon would say
        touching = tracker.touching
        wrenches: dict[str, FootWrench] = {}
        cx, cy, cz = com.tolist()
        grf_x = grf_y = grf_z = 0.0
        hdot_x = hdot_y = hdot_z = 0.0
        origin_x = origin_y = 0.0  # ground torque about the world origin (x, y)
        for foot in self._feet:
            if not touching[foot[0]]:
                continue  # not in contact whatever its sensor reads
            w = self._foot_wrench(data, foot, True)
            if not w.in_contact:
                continue
            wrenches[foot[0]] = w
            fx, fy, fz = w.force_in_world.tolist()
            px, py, pz = w.sole_in_world.tolist()
            tx, ty, tz = w.torque_about_sole_in_world.tolist()
            grf_x += fx
            grf_y += fy
            grf_z += fz
            rx, ry, rz = px - cx, py - cy, pz - cz
            hdot_x += (ry * fz - rz * fy) + tx
            hdot_y += (rz * fx - rx * fz) + ty
            hdot_z += (rx * fy - ry * fx) + tz
            origin_x += (py * fz - pz * fy) + tx
            origin_y += (pz * fx - px * fz) + ty
        grf = np.array([grf_x, grf_y, grf_z])
        hdot = np.array([hdot_x, hdot_y, hdot_z])

        h = self.support_height_m
        height = max(cz - h, 1e-3)
        omega = math.sqrt(self.gravity_mps2 / height)
        if grf_z > self.threshold_N:
            # CoP on the plane z = h: torque about (p_x, p_y, h) has no horizontal part.
            tau_x = origin_x + h * grf_y
            tau_y = origin_y - h * grf_x
            cop = np.array([-tau_y / grf_z, tau_x / grf_z])
            cmp = np.array([cx - (cz - h) * grf_x / grf_z, cy - (cz - h) * grf_y / grf_z])
        else:
            cop = np.full(2, np.nan)
            cmp = np.full(2, np.nan)

        torso_rot = data.xmat[self._torso]
        zx, zy, zz = float(torso_rot[2]), float(torso_rot[5]), float(torso_rot[8])  # the torso's z axis
        tilt = tilt_vector(zx, zy, zz)
        # computeCentroidalMomentum ran the forward kinematics with v: the frame velocity is current
        wx, wy, wz = pin.getFrameVelocity(
            self.pin_model, self.pin_data, self._torso_frame, pin.LOCAL_WORLD_ALIGNED
        ).angular.tolist()
        tilt_rate = tilt_vector_rate(zx, zy, zz, wx, wy, wz)
        return StateEstimate(
            time_s=float(data.time),
            com_in_world=com,
            com_velocity_in_world=com_vel,
            linear_momentum_in_world=linear,
            angular_momentum_about_com_in_world=angular,
            angular_momentum_rate_about_com_in_world=hdot,
            capture_point_in_world=np.array([cx + float(com_vel[0]) / omega, cy + float(com_vel[1]) / omega]),
            cop_in_world=cop,
            cmp_in_world=cmp,
            ground_reaction_force_in_world=grf,
            support=support,
            omega_radps=omega,
            torso_tilt_in_world=tilt,
            torso_tilt_rate_in_world=tilt_rate,
            foot_wrenches=wrenches,
            push_force_true_in_world=None
            if push_force_true_in_world is None
            else np.asarray(push_force_true_in_world, dtype=float).copy(),
            model_mass_kg=self.mass_kg,
        )
