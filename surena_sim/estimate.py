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
- Torso (body ``torso``) tilt about world x and y: angles of its z axis, ``roll = atan2(-z_y, z_z)``,
  ``pitch = atan2(z_x, z_z)``.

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
from surena_sim.scene import Scene
from surena_sim.state import FootWrench, StateEstimate

CONTACT_FORCE_THRESHOLD_N = 20.0  # a foot whose ground normal force exceeds this is "in contact"


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (``np.cross`` has a large fixed overhead), shape ``(3,)``."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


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
        self.pin_model = rb.pinocchio_model() if pin_model is None else pin_model
        rb.check_joint_order(scene.robot_model, self.pin_model)
        self.pin_data = self.pin_model.createData()
        self.support_tracker = SupportTracker(scene)
        self.threshold_N = float(contact_force_threshold_N)
        self.mass_kg = float(sum(inertia.mass for inertia in self.pin_model.inertias))
        self.gravity_mps2 = float(np.linalg.norm(self.model.opt.gravity))
        self.support_height_m = float(scene.support_height_m)
        self._gravity = self.model.opt.gravity.copy()
        self._q = np.zeros(self.pin_model.nq)
        self._v = np.zeros(self.pin_model.nv)
        self._R = np.zeros(9)
        self._feet = []
        for side in rb.SIDES:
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

    # ----------------------------------------------------------------------------------------------
    def foot_wrench(self, data: mujoco.MjData, side: str) -> FootWrench:
        """Ground reaction wrench of one foot from its ankle sensor (see the module docstring).

        ``in_contact`` here uses the force threshold and the contact geometry of ``data``.
        """
        for foot in self._feet:
            if foot[0] == side:
                self.support_tracker.points_in_world(data)
                return self._foot_wrench(data, foot, self.support_tracker.touching[side])
        raise KeyError(f"unknown side {side!r}; valid: {', '.join(rb.SIDES)}")

    def _foot_wrench(self, data: mujoco.MjData, foot: tuple, touching: bool = True) -> FootWrench:
        _, body, mass, ankle, sole, f_adr, t_adr = foot
        R_site = data.site_xmat[ankle].reshape(3, 3)
        f_parent = R_site @ data.sensordata[f_adr : f_adr + 3]
        t_parent = R_site @ data.sensordata[t_adr : t_adr + 3]
        p_site = data.site_xpos[ankle]
        weight = mass * self._gravity
        force = -f_parent - weight
        torque_site = -t_parent - _cross(data.xipos[body] - p_site, weight)
        p_sole = data.site_xpos[sole].copy()
        torque_sole = torque_site + _cross(p_site - p_sole, force)
        n = data.site_xmat[sole].reshape(3, 3)[:, 2]
        fn = float(force @ n)
        in_contact = touching and fn > self.threshold_N
        if fn > 1e-9:
            cop3 = p_sole + _cross(n, torque_sole) / fn
            cop = cop3[:2].copy()
        else:
            cop = np.full(2, np.nan)
        return FootWrench(
            force_in_world=force,
            torque_about_sole_in_world=torque_sole,
            sole_in_world=p_sole,
            cop_in_world=cop,
            in_contact=bool(in_contact),
        )

    # ----------------------------------------------------------------------------------------------
    def estimate(
        self, data: mujoco.MjData, push_force_true_in_world: np.ndarray | None = None
    ) -> StateEstimate:
        """Estimate the state at ``data``.

        Args:
            data: MuJoCo data after ``mj_step`` or ``mj_forward`` (sensors and contacts computed).
            push_force_true_in_world: the true push, shape ``(3,)`` in [N], passed through for controllers in
                an explicitly labelled oracle mode; ``None`` otherwise.

        Returns:
            The StateEstimate (fresh arrays; nothing in it is reused by later calls).

        """
        q = rb.mj_to_pin_q(data.qpos, out=self._q)
        v = self._v
        mujoco.mju_quat2Mat(self._R, data.qpos[3:7])
        R = self._R.reshape(3, 3)
        v[0:3] = data.qvel[0:3] @ R  # R^T qvel_lin
        v[3:] = data.qvel[3:]
        hg = pin.computeCentroidalMomentum(self.pin_model, self.pin_data, q, v)
        com = self.pin_data.com[0].copy()
        linear = np.array(hg.linear)
        angular = np.array(hg.angular)
        com_vel = linear / self.mass_kg

        support = self.support_tracker.support_polygon(data)  # also updates support_tracker.touching
        touching = self.support_tracker.touching
        wrenches: dict[str, FootWrench] = {}
        grf = np.zeros(3)
        hdot = np.zeros(3)
        torque_about_origin = np.zeros(3)  # ground torque about the world origin
        for foot in self._feet:
            w = self._foot_wrench(data, foot, touching[foot[0]])
            if not w.in_contact:
                continue
            wrenches[foot[0]] = w
            grf += w.force_in_world
            hdot += _cross(w.sole_in_world - com, w.force_in_world) + w.torque_about_sole_in_world
            torque_about_origin += _cross(w.sole_in_world, w.force_in_world) + w.torque_about_sole_in_world

        h = self.support_height_m
        height = max(float(com[2] - h), 1e-3)
        omega = math.sqrt(self.gravity_mps2 / height)
        fz = float(grf[2])
        if fz > self.threshold_N:
            # CoP on the plane z = h: torque about (p_x, p_y, h) has no horizontal part.
            tau_x = torque_about_origin[0] + h * grf[1]
            tau_y = torque_about_origin[1] - h * grf[0]
            cop = np.array([-tau_y / fz, tau_x / fz])
            cmp = com[:2] - (com[2] - h) * grf[:2] / fz
        else:
            cop = np.full(2, np.nan)
            cmp = np.full(2, np.nan)

        z_torso = data.xmat[self._torso].reshape(3, 3)[:, 2]
        tilt = np.array([math.atan2(-z_torso[1], z_torso[2]), math.atan2(z_torso[0], z_torso[2])])
        return StateEstimate(
            time_s=float(data.time),
            com_in_world=com,
            com_velocity_in_world=com_vel,
            linear_momentum_in_world=linear,
            angular_momentum_about_com_in_world=angular,
            angular_momentum_rate_about_com_in_world=hdot,
            capture_point_in_world=com[:2] + com_vel[:2] / omega,
            cop_in_world=cop,
            cmp_in_world=cmp,
            ground_reaction_force_in_world=grf,
            support=support,
            omega_radps=omega,
            torso_tilt_in_world=tilt,
            foot_wrenches=wrenches,
            push_force_true_in_world=None
            if push_force_true_in_world is None
            else np.asarray(push_force_true_in_world, dtype=float).copy(),
        )
