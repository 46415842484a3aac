"""The full-body plant: the robot in MuJoCo under the whole-body torque layer.

One ``step`` is one control period: the whole-body layer turns the balance command into joint torques at the
measured state, then MuJoCo advances ``round(1 / (control_rate * timestep))`` physics steps with those torques
held, the push applied at the whole-body CoM only inside its window. Honest physics: the feet touch the
terrain only through MuJoCo contacts (no welds, equality constraints or helper forces); the only external
force is the push; the controllers see sensed quantities only (``oracle=True`` fills
``StateEstimate.push_force_true_in_world``, for an explicitly labelled oracle controller). The interactive
viewer's mouse push is a push too: it sets ``external_wrench_in_world``, which acts in every physics step
and is never shown to the controllers.

Stepping uses ``mj_step1`` / ``mj_step2``: after ``mj_step1`` the kinematics of the current state are
up to date (for the estimate and the whole-body layer), the torques are set, then ``mj_step2`` integrates.

``PlantSample.wbc_solve_us`` is the whole layer's time per control period (Pinocchio terms, QP assembly and
the ProxQP solve), not the solve alone. The support polygon in the estimate is the stance soles' true
footprint on the terrain (``support_from_geometry``: the sole rectangles, the sole's overlap with the beam,
the rock point); the controllers keep their own safety inset of it (their ``support_margin`` parameter), and
the summary's CoP / CMP-outside figures and the stress bound use the footprint itself. Ankle-sensor noise
follows ``sim.sensor_noise``, seeded by the scenario's seed.

Sensing (``[estimator]``, ``[sensors]``): with ``kinematic_inertial`` (the default) the controller and the
whole-body layer see the state estimated by
:class:`~surena_sim.estimation.kinematic_inertial.KinematicInertialEstimator` from the sensor readings of
:class:`~surena_sim.estimation.sensors.SensorModel` (IMU, encoders, ankle F/T, with noise); their kinematic
quantities (contacts, sole and torso frames) come from the estimated configuration against the terrain map.
``ground_truth`` (an oracle) reads the simulator's state, with F/T noise only. Either way the verdict is
judged on the simulator's truth (``PlantSample.true_state``), and the estimate's error is reported.

Latency (``sim.control_delay``): the torques computed from a sensor sample act that long later (a FIFO
over physics steps; until the first computed torques arrive, the scene's initial static torques act).

Model mismatch (``[mismatch]``): the estimator's and the whole-body layer's Pinocchio model has scaled
masses / inertias and a trunk CoM offset, and the whole-body layer assumes ``mismatch.friction``.

Pushes (``push[].body``, ``push[].point``): at the whole-body CoM (``"com"``, the paper's) or at a point of a
body (``"pelvis"``, ``"torso"`` or a body name), applied through ``xfrc_applied`` as the force and its
moment about that body's CoM; the sample reports the push's moment about the whole-body CoM.

``mode="posture"`` replaces the whole-body QP by a joint PD towards the initial posture plus the initial
static torques (a placeholder that ignores the balance command); ``mode="wbc"`` (default) is the QP.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import logging
import math
from collections.abc import Iterable

import mujoco
import numpy as np

from surena_sim import robot as rb
from surena_sim.contacts import small_convex_hull
from surena_sim.controller import BalanceCommand
from surena_sim.disturbance import InertialPushMeter, meter_lowpass_s
from surena_sim.errors import ModelError
from surena_sim.estimate import StateEstimator
from surena_sim.estimation.adaptation import AdaptationGains, ModelAdaptation
from surena_sim.estimation.centroidal import CentroidalEstimator
from surena_sim.estimation.kinematic_inertial import KinematicInertialEstimator
from surena_sim.estimation.mismatch import mismatched_pinocchio_model, mismatched_robot_params
from surena_sim.estimation.sensors import SensorModel
from surena_sim.leg_clearance import leg_capsules
from surena_sim.plants.base import PlantSample
from surena_sim.robots.description import SIDES
from surena_sim.robots.selection import robot_for
from surena_sim.scenario import Push, Scenario, active_pushes
from surena_sim.scene import Scene, build_scene, leg_yaw_joint, vertical_hinges
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.support import SupportInset, SupportPolygon
from surena_sim.terrains import get_terrain
from surena_sim.terrains.base import EDGE_MARGIN_M
from surena_sim.terrains.lumber import LINE_WIDTH_M  # noqa: F401 (importable from here)
from surena_sim.wholebody import FootContact, WholeBodyGains, WholeBodyLayer

_LOG = logging.getLogger(__name__)


def _norm3(x: np.ndarray) -> float:
    """``float(np.linalg.norm(x))`` of a float vector: the same ``sqrt(x . x)``, without its overhead."""
    return math.sqrt(float(x.dot(x)))


@functools.lru_cache(maxsize=1)
def _reference_mass_kg() -> float:
    """Mass of the robot the default gains were tuned on (the built-in ``surena3``), in [kg]."""
    return rb.model_facts(robot=rb.default_robot()).mass_kg


def gains_for_mass(mass_kg: float) -> WholeBodyGains:
    """Return the default whole-body gains for a robot of ``mass_kg``, in [kg].

    The defaults were tuned on ``surena3`` (98 kg). The force and centroidal-moment tasks weigh squared
    residuals in newtons, so for a robot ``s = 98 / mass`` times lighter their weights scale by ``s^2``,
    the force scaling and the normal-force bound by ``1 / s``; the acceleration tasks (swing foot, torso,
    posture, contact) are mass-independent and stay. ``surena3`` gets the defaults unchanged.
    """
    base = WholeBodyGains()
    s = _reference_mass_kg() / float(mass_kg)
    if s == 1.0:
        return base
    return dataclasses.replace(
        base,
        force_scale=base.force_scale / s,
        w_force_xy=base.w_force_xy * s * s,
        w_force_z=base.w_force_z * s * s,
        w_torque_xy=base.w_torque_xy * s * s,
        w_torque_z=base.w_torque_z * s * s,
        w_force_reg=base.w_force_reg * s * s,
        fz_max=base.fz_max / s,
    )


def knee_bends_positive(knee_range: np.ndarray) -> bool:
    """Whether a knee bends towards positive angles (its larger side of ``[lower, upper]``, in [rad])."""
    return abs(float(knee_range[1])) >= abs(float(knee_range[0]))


def knee_range_kept_bent(
    knee_range: np.ndarray, standing_rad: float, min_flex_rad: float, margin_rad: float
) -> np.ndarray:
    """Return a knee's range for the whole-body layer's joint-limit rows, ``[lower, upper]`` in [rad].

    The rows keep a joint ``margin_rad`` inside the range they get; this one narrows the knee's on its
    straight side so that the rows keep it at least ``min_flex_rad`` bent (bent = the side of the larger
    range; never straighter than the standing posture ``standing_rad`` allows). A straight knee is a
    singularity of the CoM height: with both knees straight after a large backward push the layer could no
    longer lower the hips, so it could not bring the torso back without raising the CoM and held it leaning
    back 0.68 rad to the end. MuJoCo's own range is unchanged. The plant applies it in double support
    only: on one foot the stance knee's straightening is part of the sideways recoveries (kept bent, a
    250 N push at 90 deg on the rock swung the legs into each other, 300 N fell).
    """
    lo, hi = float(knee_range[0]), float(knee_range[1])
    if min_flex_rad <= 0:
        return np.array([lo, hi])
    if knee_bends_positive(knee_range):
        floor = min(min_flex_rad, standing_rad) - margin_rad
        return np.array([max(lo, floor), hi])
    floor = max(-min_flex_rad, standing_rad) + margin_rad
    return np.array([lo, min(hi, floor)])


def knee_stands_straighter(knee_range: np.ndarray, standing_rad: float, min_flex_rad: float) -> bool:
    """Whether a knee stands less bent than ``min_flex_rad`` (the Unitree G1's ``stand``: 0 rad).

    :func:`knee_range_kept_bent` then puts its straight-side floor at the standing posture. ``knee_range``
    is the knee's own range ``[lower, upper]`` in [rad] (:func:`knee_bends_positive`).
    """
    if min_flex_rad <= 0:
        return False
    bend_rad = standing_rad if knee_bends_positive(knee_range) else -standing_rad
    return bend_rad < min_flex_rad


class MujocoPlant:
    """The robot in MuJoCo with the whole-body layer, as a :class:`~surena_sim.plants.base.Plant`.

    Args:
        scenario: the scenario (terrain, stance, friction, timestep, control rate).
        oracle: fill ``push_force_true_in_world`` in the estimates (oracle-mode controllers only).
        mode: ``"wbc"`` (the whole-body QP) or ``"posture"`` (joint PD placeholder).
        gains: whole-body task gains (default: :class:`WholeBodyGains` scaled to the robot's mass by
            :func:`gains_for_mass`; given gains are not scaled). The stance sets two of either: the CoM
            height's sag when ``com_height_sag_m`` is ``None``, and the waist and arms' posture weight
            (``w_posture_upper_rigid``) where the legs and the waist cannot lean the torso
            (``rigid_upper_body``).
        support_from_geometry: give the controller the stance soles' footprint from the contact geometry
            instead of the estimator's instantaneous-contact polygon (see :meth:`_make_estimate`).
        support_inset: the balance controller's safety inset of the footprint (its ``usable_support``,
            :class:`~surena_sim.support.SupportInset`; default: the controllers' default inset). The
            whole-body layer's contact on a narrow beam keeps the forces in the same strip the controller
            plans its CoP in (:meth:`surena_sim.terrains.lumber.Lumber.believed_contact`): one inset, the
            controller's parameter, for both layers.

    """

    name = "mujoco"

    def __init__(
        self,
        scenario: Scenario,
        oracle: bool = False,
        mode: str = "wbc",
        gains: WholeBodyGains | None = None,
        support_from_geometry: bool = True,
        support_inset: SupportInset | None = None,
    ) -> None:
        self.support_from_geometry = bool(support_from_geometry)
        #: the controller's inset of the footprint, which the beam's believed contact applies across it
        self.support_inset = support_inset if support_inset is not None else SupportInset()
        self._geom_support: SupportPolygon | None = None
        self._geom_key = np.empty(0)
        self._contacts: tuple[FootContact, ...] | None = None
        self._force_noise = float(scenario.force_noise_N)
        self._torque_noise = float(scenario.torque_noise_Nm)
        self._rng = np.random.default_rng(scenario.seed)
        self.estimator_name = scenario.estimator.name
        if mode not in ("wbc", "posture"):
            raise ModelError(f"MujocoPlant mode must be 'wbc' or 'posture', got {mode!r}")
        self.scenario = scenario
        self.oracle = bool(oracle)
        self.mode = mode
        sim = scenario.sim
        self.robot_description = robot_for(scenario)
        self.scene: Scene = build_scene(
            scenario.terrain.kind,
            scenario.stance.support,
            scenario.terrain.friction,
            sim.timestep,
            robot=self.robot_description,
        )
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.true_robot: RobotParams = rb.robot_params(
            self.scene, robot=self.robot_description, flywheel=scenario.robot.flywheel
        )
        #: the legs and the waist cannot lean the torso about both axes in this stance: the reduced model's
        #: flywheel is the trunk and arms' composite, and the whole-body layer holds the arms to it (the
        #: joint flywheel measured above gives a lean map; where there is none, the composite has no map)
        self.rigid_upper_body = scenario.robot.flywheel == "joints" and self.true_robot.flywheel_lean is None
        #: the reduced-model parameters the controllers believe (``[mismatch]`` applied)
        self.robot: RobotParams = mismatched_robot_params(self.true_robot, scenario.mismatch)
        base_pin = rb.pinocchio_model(robot=self.robot_description)
        self._pin_model = mismatched_pinocchio_model(scenario.mismatch, base_pin, self.robot_description)
        substeps = sim.timestep * sim.control_rate
        self.substeps = max(1, round(1.0 / substeps))
        if abs(self.substeps * substeps - 1.0) > 1e-6:
            raise ModelError(
                f"sim.control_rate {sim.control_rate} Hz is not a whole fraction of "
                f"1 / timestep ({1.0 / sim.timestep} Hz)"
            )
        self.control_period_s = self.substeps * sim.timestep
        self.delay_steps = round(sim.control_delay / sim.timestep)
        self._kinematic = self.estimator_name == "kinematic_inertial"
        #: the slow adaptation of the controllers' model to the F/T sensors (None: off)
        self.adaptation: ModelAdaptation | None = None
        if self._kinematic and scenario.estimator.adapt_model:
            self._pin_model = self._pin_model.copy()  # adapted in place: never the shared cached model
            self.adaptation = ModelAdaptation(
                self._pin_model,
                self.robot_description.torso_body,
                float(np.linalg.norm(self.model.opt.gravity)),
                self.control_period_s,
                AdaptationGains(com_time_constant_s=scenario.estimator.adapt_time_constant),
            )
        self.estimator = StateEstimator(self.scene, pin_model=self._pin_model)
        #: the simulator's truth, for the verdict and the estimate's error (None: the estimate is the truth)
        self.truth_estimator: StateEstimator | None = None
        if self._kinematic or not scenario.mismatch.is_identity:
            self.truth_estimator = StateEstimator(self.scene)
        self.sensors = SensorModel(
            self.scene,
            gyro_noise=scenario.sensors.gyro_noise,
            gyro_bias=scenario.sensors.gyro_bias,
            accel_noise=scenario.sensors.accel_noise,
            encoder_resolution=scenario.sensors.encoder_resolution,
            force_noise=self._force_noise,
            torque_noise=self._torque_noise,
            seed=scenario.seed,
        )
        self.base_estimator: KinematicInertialEstimator | None = None
        if self._kinematic:
            self.base_estimator = KinematicInertialEstimator(
                self.scene,
                self.control_period_s,
                encoder_resolution_rad=scenario.sensors.encoder_resolution,
                accel_noise_std=scenario.sensors.accel_noise,
            )
        #: the F/T-fused CoM velocity and angular momentum (``[estimator] centroidal``; None: kinematic)
        self.centroidal: CentroidalEstimator | None = None
        if self._kinematic and scenario.estimator.centroidal == "ft_fusion":
            self.centroidal = CentroidalEstimator(self.control_period_s, self.model.opt.gravity)
        #: the push measured from the IMU and the joint kinematics (kinematic_inertial only; see
        #: :mod:`surena_sim.disturbance`)
        self.push_meter: InertialPushMeter | None = None
        if self._kinematic:
            lowpass = scenario.estimator.push_lowpass
            if lowpass is None:
                lowpass = meter_lowpass_s(
                    scenario.sensors.gyro_noise,
                    scenario.sensors.accel_noise,
                    scenario.sensors.encoder_resolution,
                )
            self.push_meter = InertialPushMeter(self.model.opt.gravity, lowpass)
        self._force_idx = np.array(
            [self.scene.ankle_force_adr[s] + i for s in SIDES for i in range(3)], dtype=int
        )
        self._torque_idx = np.array(
            [self.scene.ankle_torque_adr[s] + i for s in SIDES for i in range(3)], dtype=int
        )
        self.tracker = self.estimator.support_tracker
        self._sense_data = self.data  # the data the controllers' kinematics come from
        m = self.model
        self._root = self.scene.root_body_id
        self._torso = self.scene.torso_body_id
        self._stance = self.scene.stance_sides
        self._swing = self.scene.swing_sides[0] if self.scene.swing_sides else None
        self._act_dof = np.array([m.jnt_dofadr[m.actuator_trnid[a, 0]] for a in range(m.nu)], dtype=int)
        self._gear = m.actuator_gear[:, 0].copy()
        self._act_index = self._act_dof - 6  # actuated-joint index (Pinocchio's v[6:] order) per actuator
        robot = self.robot_description
        self._hip_qadr = np.array([m.joint(robot.hip_pitch_joint(s)).qposadr[0] for s in SIDES], dtype=int)
        self._terrain = np.zeros(m.ngeom, dtype=bool)
        self._terrain[list(self.scene.terrain_geom_ids)] = True
        self._allowed = np.zeros(m.ngeom, dtype=bool)
        self._allowed[[self.scene.sole_geom_ids[s] for s in self._stance]] = True
        self._allowed |= self._terrain
        self._terrain_set = frozenset(np.flatnonzero(self._terrain).tolist())
        self._allowed_set = frozenset(np.flatnonzero(self._allowed).tolist())
        self._sole_geom = {s: self.scene.sole_geom_ids[s] for s in SIDES}
        # sole bottom corners (sole geom frame) EDGE_MARGIN_M inside the edges, shape (4, 3) per side
        corner_signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        self._inner_corners = {}
        for s in SIDES:
            half = m.geom_size[self._sole_geom[s]]
            inner = np.zeros((4, 3))
            inner[:, :2] = corner_signs * (half[:2] - EDGE_MARGIN_M)
            inner[:, 2] = -half[2]
            self._inner_corners[s] = inner
        self._foot_body = {s: self.scene.foot_body_ids[s] for s in SIDES}
        self._sole_site = {s: self.scene.sole_site_ids[s] for s in SIDES}
        self._support_geom = self.scene.support_geom_id
        self._terrain_kind = self.scene.terrain
        self._terrain_model = get_terrain(self.scene.terrain)
        self._wbc: WholeBodyLayer | None = None
        if mode == "wbc":
            self._wbc = self._make_wbc(gains)
        self._q = np.zeros(m.nq)
        self._v = np.zeros(m.nv)
        self._push_sum = np.zeros(3)
        self._wrench = np.zeros(6)
        self._estimate: StateEstimate | None = None
        self._truth: StateEstimate | None = None
        self._push_moment = np.zeros(3)
        self._error: tuple[float, float, float] | None = None
        self._ctrl_queue: collections.deque = collections.deque()
        self._qdd_queue: collections.deque = collections.deque()
        self._physics_step = 0
        self._push_body = {}
        for push in scenario.pushes:
            if push.body == "com":
                continue
            name = {"pelvis": robot.root_body, "torso": robot.torso_body}.get(push.body, push.body)
            try:
                self._push_body[push.body] = int(m.body(name).id)
            except KeyError as exc:
                raise ModelError(f"push body {push.body!r} is not a body of the robot model") from exc
        self.nominal_com_height_m = self.true_robot.com_height_m
        self._external_applied = False
        self.external_wrench_in_world: np.ndarray | None = None
        """Extra wrench per body ``[force, torque]`` at each body's CoM, shape ``(nbody, 6)`` in [N], [N m]
        (MuJoCo's ``xfrc_applied`` layout), added to the pushes in every physics step; ``None``: none. The
        viewer's mouse perturbation; the controllers are not told (they estimate it like any push)."""

    # ------------------------------------------------------------------------------------------
    def _make_wbc(self, gains: WholeBodyGains | None) -> WholeBodyLayer:
        m = self.model
        pin_model = self._pin_model
        rb.check_joint_order(self.scene.robot_model, pin_model)
        na = m.nv - 6
        lower, upper = np.zeros(na), np.zeros(na)
        lower[self._act_dof - 6] = m.actuator_ctrlrange[:, 0] * self._gear
        upper[self._act_dof - 6] = m.actuator_ctrlrange[:, 1] * self._gear
        joint_range = np.zeros((na, 2))
        for j in range(1, m.njnt):
            joint_range[m.jnt_dofadr[j] - 6] = m.jnt_range[j] if m.jnt_limited[j] else (-1e3, 1e3)

        def actuated_mask(names: Iterable[str | None]) -> np.ndarray:
            """Boolean mask over the actuated joints (Pinocchio's order) marking the named joints."""
            mask = np.zeros(na, dtype=bool)
            mask[[m.joint(n).dofadr[0] - 6 for n in names if n is not None]] = True
            return mask

        robot = self.robot_description
        start = self.scene.make_data()
        legs = actuated_mask(robot.leg_joints)
        yaws = actuated_mask(leg_yaw_joint(m, start, robot.leg(side).joints) for side in SIDES)
        verticals = actuated_mask(vertical_hinges(m, start))
        gains = gains if gains is not None else gains_for_mass(self.true_robot.mass_kg)
        if self.rigid_upper_body:  # the flywheel is the trunk and arms' composite (see WholeBodyGains)
            gains = dataclasses.replace(gains, w_posture_upper=gains.w_posture_upper_rigid)
        if gains.com_height_sag_m is None:  # in double support only (see WholeBodyGains)
            sag = 0.0 if self.scene.swing_sides else rb.upper_body_sag_m(self.scene.robot_model, robot=robot)
            gains = dataclasses.replace(gains, com_height_sag_m=sag)
        knee_floor = gains.knee_min_flex_single_rad if self.scene.swing_sides else gains.knee_min_flex_rad
        straight_knees = False
        for side in self.scene.stance_sides:
            joint = m.joint(robot.leg(side).knee)
            bent = float(self.scene.initial_qpos[joint.qposadr[0]])
            straight_knees |= knee_stands_straighter(joint_range[joint.dofadr[0] - 6], bent, knee_floor)
            joint_range[joint.dofadr[0] - 6] = knee_range_kept_bent(
                joint_range[joint.dofadr[0] - 6], bent, knee_floor, gains.limit_margin_rad
            )
        limit_horizon = np.full(na, gains.limit_horizon_s)
        hip_horizon = gains.hip_pitch_limit_horizon_s  # see WholeBodyGains
        if straight_knees and not self.scene.swing_sides and hip_horizon is not None:
            hips = actuated_mask(robot.leg(s).hip_pitch for s in SIDES)
            limit_horizon[hips] = hip_horizon
        return WholeBodyLayer(
            pin_model,
            {s: robot.leg(s).sole_site for s in SIDES},
            robot.torso_body,
            lower,
            upper,
            legs,
            self.robot.mass_kg,
            friction=self.scenario.terrain.friction
            if self.scenario.mismatch.friction is None
            else self.scenario.mismatch.friction,
            joint_damping=m.dof_damping.copy(),
            gains=gains,
            joint_range=joint_range,
            flywheel_inertia=np.asarray(self.robot.flywheel_inertia_kgm2),
            leg_capsules={
                s: leg_capsules(m, m.body(m.joint(robot.leg(s).joints[0]).bodyid[0]).name, skip_depth=0)
                for s in SIDES
            },
            leg_yaw_dofs=yaws,
            leg_geom_model=m,
            vertical_dofs=verticals,
            joint_friction=m.dof_frictionloss.copy(),
            limit_horizon_s=limit_horizon,
        )

    def inner_sole_corners(self, side: str) -> np.ndarray:
        """Return the sole's bottom corners ``EDGE_MARGIN_M`` inside its edges (sole frame), ``(4, 3)``."""
        return self._inner_corners[side]

    def reset(self) -> StateEstimate:
        """Put the robot in the scene's initial stance and return the first estimate."""
        m, d = self.model, self.data
        self.scene.reset_data(d)
        self._rng = np.random.default_rng(self.scenario.seed)
        self._ctrl0 = self.scene.initial_ctrl.copy()
        self._qpos0 = d.qpos.copy()
        self._sole_pos0 = {s: d.site_xpos[self._sole_site[s]].copy() for s in self._stance}
        self._sole_rot0 = {s: d.site_xmat[self._sole_site[s]].reshape(3, 3).copy() for s in self._stance}
        self._sole_xy0 = {s: tuple(self._sole_pos0[s][:2].tolist()) for s in self._stance}
        self._sole_rot0_flat = {s: self._sole_rot0[s].ravel().tolist() for s in self._stance}
        self._time = 0.0
        self._physics_step = 0
        self._ctrl_queue.clear()
        self._qdd_queue.clear()
        self.sensors.reset()
        mujoco.mj_step1(m, d)
        if self.base_estimator is not None:
            # standstill calibration of the gyro bias (the robot held still in its initial pose)
            bias0 = self.sensors.standstill_gyro_mean(d)
            self._sense_data = self.base_estimator.reset(d.qpos, d.qvel, gyro_bias0=bias0)
        if self.adaptation is not None:
            self.adaptation.reset()
            self._set_model_mass(self.adaptation.mass_kg)
        if self.centroidal is not None:
            self.centroidal.restart()
        if self.push_meter is not None:
            self.push_meter.reset()
        if self._wbc is not None:
            rb.mj_to_pin_q(d.qpos, self._q)
            rb.mj_to_pin_v(d.qpos, d.qvel, self._v)
            self._wbc.reset(self._q, self._v)
        self._estimate = self._make_estimate(np.zeros(3))
        return self._estimate

    # ------------------------------------------------------------------------------------------
    def believed_contacts(self, data: mujoco.MjData | None = None) -> tuple[FootContact, ...]:
        """Return the stance contacts the whole-body layer assumes this tick (recomputed from geometry).

        ``data``: the configuration to compute them at (default: the controllers' estimated state; the
        terrain is the map, the feet where the estimate puts them).
        """
        d = self._sense_data if data is None else data
        terrain = self._terrain_model
        out = [terrain.believed_contact(self, d, s, self._sole_geom[s]) for s in self._stance]
        return tuple(out)

    def footprint_points_in_world(self, data: mujoco.MjData | None = None) -> np.ndarray:
        """Return the stance soles' true footprint on the terrain as hull points, shape ``(k, 2)`` in [m].

        Floor: the sole boxes' bottom corners. Lumber: where the sole overlaps the beam top (the sole's
        corners if it has left the beam). Rock: where the rock meets the sole plane. No safety margin: the
        whole-body layer's believed contact points (:meth:`believed_contacts`) lie inside this.
        """
        d, tracker = (self.data if data is None else data), self.tracker
        parts = [self._terrain_model.footprint_points(tracker, d, self._sole_geom[s]) for s in self._stance]
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=0)

    def _control(self, command: BalanceCommand) -> tuple[float | None, bool]:
        """Set ``data.ctrl`` for this control period; returns (layer time in [us], fallback)."""
        m, d = self.model, self.data
        if self._wbc is None:
            q_err = self._qpos0[7:] - d.qpos[7:]
            tau = self._ctrl0 * self._gear + 0.0
            dof_tau = 400.0 * q_err[self._act_dof - 6] - 20.0 * d.qvel[self._act_dof]
            d.ctrl[:] = np.clip(
                (tau + dof_tau) / self._gear, m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
            )
            return None, False
        sd = self._sense_data
        rb.mj_to_pin_q(sd.qpos, self._q)
        rb.mj_to_pin_v(sd.qpos, sd.qvel, self._v)
        est = self._estimate
        momentum = np.asarray(est.angular_momentum_about_com_in_world) if est is not None else np.zeros(3)
        contacts = self._contacts if self._contacts is not None else self.believed_contacts()
        out = self._wbc.step(self._q, self._v, contacts, command, momentum, self._swing)
        ctrl = out.tau[self._act_index] / self._gear
        if self.base_estimator is not None:
            # the robot knows the accelerations it planned, and when their torques act (its own latency)
            self._qdd_queue.append(out.qdd[6:].copy() if out.ok else None)
            lag = round(self.delay_steps / self.substeps)
            acting = self._qdd_queue[0] if len(self._qdd_queue) > lag else None
            while len(self._qdd_queue) > lag:
                acting = self._qdd_queue.popleft()
            self.base_estimator.set_joint_acceleration_input(acting)
        if not np.isfinite(ctrl).all():  # never send NaN to MuJoCo
            ctrl = np.zeros(m.nu)
        if self.delay_steps == 0:
            d.ctrl[:] = ctrl
        else:
            self._ctrl_queue.append((self._physics_step + self.delay_steps, ctrl))
        return out.total_us, out.fallback

    def step(self, command: BalanceCommand, pushes: tuple[Push, ...]) -> PlantSample:
        """Advance one control period under ``command``, applying the pushes that act in it."""
        m, d = self.model, self.data
        solve_us, fallback = self._control(command)
        dt = m.opt.timestep
        push_sum = np.zeros(3)
        moment_sum = np.zeros(3)
        failure = None
        pushed = False
        extra = self.external_wrench_in_world
        if extra is None:
            if self._external_applied:  # the external wrench was just removed: clear it everywhere
                d.xfrc_applied[:] = 0.0
                self._external_applied = False
            d.xfrc_applied[self._root] = 0.0
        else:
            self._external_applied = True
        queue = self._ctrl_queue
        for k in range(self.substeps):
            if k > 0:
                mujoco.mj_step1(m, d)
            if self.delay_steps:
                if not queue and self._physics_step < self.delay_steps:
                    d.ctrl[:] = self._ctrl0
                while queue and queue[0][0] <= self._physics_step:
                    d.ctrl[:] = queue.popleft()[1]
            if extra is not None:
                d.xfrc_applied[:] = extra
            elif pushed:
                d.xfrc_applied[:] = 0.0
            pushed = False
            if pushes:
                acting = active_pushes(pushes, self._time + 0.5 * dt)
                com = d.subtree_com[self._root]
                for push in acting:
                    force = np.asarray(push.force, dtype=float)
                    if not force.any():
                        continue
                    if push.body == "com":
                        d.xfrc_applied[self._root, :3] += force
                        d.xfrc_applied[self._root, 3:] += np.cross(com - d.xipos[self._root], force)
                    else:
                        body = self._push_body[push.body]
                        point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ np.asarray(push.point)
                        d.xfrc_applied[body, :3] += force
                        d.xfrc_applied[body, 3:] += np.cross(point - d.xipos[body], force)
                        moment_sum += np.cross(point - com, force)
                    push_sum += force
                    pushed = True
            mujoco.mj_step2(m, d)
            self._time += dt
            self._physics_step += 1
        if pushed and extra is None:
            d.xfrc_applied[:] = 0.0
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            failure = "NaN in the MuJoCo state"
        mujoco.mj_step1(m, d)
        push_avg = push_sum / self.substeps
        self._push_moment = moment_sum / self.substeps
        estimate = self._make_estimate(push_avg) if failure is None else self._estimate
        self._estimate = estimate
        return self._sample(estimate, push_avg, solve_us, fallback, failure)

    # ------------------------------------------------------------------------------------------
    def _make_estimate(self, push: np.ndarray) -> StateEstimate:
        """Estimate the state from the sensors (H1's :class:`~surena_sim.estimate.StateEstimator`).

        With ``support_from_geometry`` the support polygon is the stance soles' true footprint
        (:meth:`footprint_points_in_world`): the convex hull of the soles' overlap with the terrain. The
        instantaneous MuJoCo contact set, the estimator's default, collapses to a corner when a heel unloads
        by a fraction of a millimetre on the soft contacts, and a controller whose reference follows it is
        thrown off.

        Ankle F/T noise (``[sensors] force_noise`` / ``torque_noise``, alias ``sim.sensor_noise``) is drawn
        from the scenario's seed. With ``kinematic_inertial`` the estimate comes from the sensor readings
        (:class:`SensorModel`) through the base estimator; the simulator's truth is estimated alongside
        (noise-free, the true model) for the verdict and the estimate's error.
        """
        # every sole corner asked for while this tick's states are read is computed once (one memo for
        # the estimator's and the truth's trackers: keyed by the data, the geometry is the scene's)
        memo: dict = {}
        trackers = [self.tracker] + (
            [] if self.truth_estimator is None else [self.truth_estimator.support_tracker]
        )
        for tracker in trackers:
            tracker.corner_memo = memo
        try:
            return self._estimate_now(push)
        finally:
            for tracker in trackers:
                tracker.corner_memo = None

    def _estimate_now(self, push: np.ndarray) -> StateEstimate:
        """:meth:`_make_estimate` itself (the trackers' corner memo set)."""
        if self._kinematic:
            readings = self.sensors.read(self.data)
            sense = self.base_estimator.update(readings)  # type: ignore[union-attr]
        else:
            sense = self.data
            sensordata = sense.sensordata
            if self._force_noise > 0.0 or self._torque_noise > 0.0:
                # the historical stream of the ``sim.sensor_noise`` alias: one draw per F/T entry
                noise = self._rng.normal(0.0, 1.0, 12)
                noise = noise.reshape(2, 2, 3)
                noise[:, 0] *= self._force_noise
                noise[:, 1] *= self._torque_noise
                for i, side in enumerate(SIDES):
                    fa, ta = self.scene.ankle_force_adr[side], self.scene.ankle_torque_adr[side]
                    sensordata[fa : fa + 3] += noise[i, 0]
                    sensordata[ta : ta + 3] += noise[i, 1]
        self._sense_data = sense
        # the contacts of this state, for the estimate's support and the next control tick's QP
        self._contacts = self.believed_contacts(sense)
        support = self._footprint(sense) if self.support_from_geometry else None
        estimate = self.estimator.estimate(sense, push if self.oracle else None, support)
        if self.adaptation is not None:
            rate = _norm3(sense.qvel[3:6])
            trunk = sense.xmat[self._torso].reshape(3, 3)
            if self.adaptation.update(estimate, rate, trunk):
                self._set_model_mass(self.adaptation.mass_kg)
        if self.push_meter is not None:
            force = self.push_meter.update(
                estimate.time_s,
                self.base_estimator.base_acceleration_in_world,  # type: ignore[union-attr]
                estimate.com_velocity_in_world,
                sense.qvel[0:3],
                estimate.ground_reaction_force_in_world,
                self.estimator.mass_kg,
            )
            if force is not None:
                estimate = estimate.replaced(external_force_in_world=force)
        if self.centroidal is not None:
            estimate = self.centroidal.fuse(estimate, self.estimator.mass_kg)
        if self.truth_estimator is None:
            self._truth, self._error = None, None
            return estimate
        truth_support = self._footprint(self.data, cache=False) if self.support_from_geometry else None
        truth = self.truth_estimator.estimate(self.data, None, truth_support)
        z_est = sense.xmat[self._root].reshape(3, 3)[:, 2]
        z_true = self.data.xmat[self._root].reshape(3, 3)[:, 2]
        self._truth = truth
        self._error = (
            _norm3(estimate.com_in_world - truth.com_in_world),
            _norm3(estimate.com_velocity_in_world - truth.com_velocity_in_world),
            float(math.acos(max(-1.0, min(1.0, float(z_est @ z_true))))),
        )
        return estimate

    def _set_model_mass(self, mass_kg: float) -> None:
        """Tell the estimator and the whole-body layer the adapted model's total mass, in [kg]."""
        self.estimator.mass_kg = float(mass_kg)
        if self._wbc is not None:
            self._wbc.mass = float(mass_kg)

    def _footprint(self, data: mujoco.MjData, cache: bool = True) -> SupportPolygon:
        """Return the soles' footprint at ``data`` as a polygon (cached while it stays, with ``cache``)."""
        points = self.footprint_points_in_world(data)
        if not cache:
            return SupportPolygon(small_convex_hull(points), self.scene.support_height_m)
        key = points.round(4)
        changed = key.shape != self._geom_key.shape or not (key == self._geom_key).all()
        if self._geom_support is None or changed:
            self._geom_key = key
            self._geom_support = SupportPolygon(small_convex_hull(points), self.scene.support_height_m)
        return self._geom_support

    def _illegal_contact(self) -> str | None:
        d = self.data
        n = d.ncon
        if n == 0:
            return None
        terrain, allowed = self._terrain_set, self._allowed_set
        for g0, g1 in d.contact.geom[:n].tolist():
            other = g1 if g0 in terrain else g0 if g1 in terrain else -1
            if other >= 0 and other not in allowed:
                return self.model.geom(other).name
        return None

    def _sample(
        self,
        estimate: StateEstimate,
        push: np.ndarray,
        solve_us: float | None,
        fallback: bool,
        failure: str | None,
    ) -> PlantSample:
        d = self.data
        slip, tilt = 0.0, 0.0
        site_xpos, site_xmat = d.site_xpos, d.site_xmat
        for s in self._stance:
            site = self._sole_site[s]
            x, y = site_xpos[site][:2].tolist()
            x0, y0 = self._sole_xy0[s]
            slip = max(slip, math.hypot(x - x0, y - y0))
            # angle of R0^T R: trace(R0^T R) is the sum of the elementwise products
            trace = sum(a * b for a, b in zip(self._sole_rot0_flat[s], site_xmat[site].tolist(), strict=True))
            tilt = max(tilt, float(math.acos(max(-1.0, min(1.0, 0.5 * (trace - 1.0))))))
        torso_zz = float(d.xmat[self._torso][8])
        return PlantSample(
            estimate=estimate,
            push_force_in_world=push,
            hip_pitch_rad=d.qpos[self._hip_qadr],  # fancy indexing: a copy
            torso_tilt_rad=float(math.acos(max(-1.0, min(1.0, torso_zz)))),
            flywheel_angle_rad=np.asarray(estimate.torso_tilt_in_world).copy(),
            stance_foot_slip_m=slip,
            stance_foot_tilt_rad=tilt,
            illegal_contact=self._illegal_contact(),
            failure=failure,
            wbc_solve_us=solve_us,
            wbc_fallback=fallback,
            qpos=d.qpos.copy(),
            true_state=self._truth,
            estimate_error=self._error,
            push_moment_about_com_Nm=self._push_moment.copy(),
        )

    @property
    def true_state(self) -> StateEstimate | None:
        """The simulator's truth at the last estimate (``None`` when the estimate is the truth)."""
        return self._truth

    @property
    def wbc(self) -> WholeBodyLayer | None:
        """The whole-body layer (``None`` in posture mode)."""
        return self._wbc
