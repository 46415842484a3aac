"""The whole-body torque layer: an inverse-dynamics QP from the balance command to joint torques.

Every control tick (1 kHz by default) it

1. computes the Pinocchio terms at the measured state (:class:`TermsComputer`): mass matrix ``M``, nonlinear
   effects ``h`` (plus the model's joint damping), CoM, the stance/swing sole and torso Jacobians and their
   drift accelerations ``Jdot v``;
2. builds the QP (:meth:`WholeBodyQpBuilder.build`) over ``x = [qdd, f]`` with per-contact-point forces ``f``
   in the world frame:

   - equalities: the 6 floating-base rows of ``M qdd + h = S^T tau + G f`` (exact; ``G`` maps point forces
     to generalized forces), and zero acceleration of each stance foot in the directions its contact
     constrains (6D area, 5D line: rotation about the line free, 3D point: translation of the contact point
     only), with velocity damping;
   - inequalities: the joint torques ``tau = M_j qdd + h_j - G_j f`` inside the actuators' ``ctrlrange``,
     the joint accelerations that keep ``q + v T + qdd T^2 / 2`` inside the joint range, a linearised
     friction pyramid per point, ``fz >= 0`` per point (so each contact's CoP lies in its own support
     polygon); on one foot, the lifted sole above the floor and the lifted leg clear of the stance leg
     (:mod:`surena_sim.leg_clearance`: the legs collide in the simulation);
   - cost: the centroidal wrench from the balance command (the ground reaction force pointing from the CMP
     to the CoM with the CoM height held by a PD, its reference sinking with the torso's lean in double
     support, and an angular-momentum rate equal to the commanded
     flywheel torque, ``Hdot_z`` damping the yaw momentum), the free rotations
     of a line / point stance foot held at their start, a tiny torso-upright task, posture regularisation,
     and a flywheel-consistency task: the torso's angular acceleration about x, y equal to ``Hdot_ref / I``
     plus a rate feedback towards ``H / I`` (``I`` the balance controller's flywheel inertia). Without it
     the QP makes the momentum mostly by pitching the torso about the hip, an effective inertia of ~5 kg m^2
     against the 11 of the reduced model, and the torso turns 2-3x faster than the controller plans; with it
     the pelvis, arms and lifted leg make up the rest (~9-10 kg m^2 measured). The lifted leg has no task of
     its own (``w_swing = 0``): it keeps its joint posture and turns with the pelvis, a part of the flywheel;
     held at its start pose in the world it drove the lifted hip into its range as soon as the pelvis
     rolled, and a sideways push on one foot lost the flywheel torque it asked for;

   The centroidal wrench is written on the contact forces: with the floating-base rows as equalities, the
   wrench of ``f`` about the CoM equals ``Ag qdd + dAg v`` (centroidal dynamics without a push), so this is
   the momentum task ``Ag qdd + dAg v = [m cddot_des; Hdot_des]`` in a cheaper form (6 rows on ``f`` only).
3. solves it with ProxQP (:mod:`surena_sim.wholebody_qp`, one workspace per contact configuration,
   updated and warm-started each tick) and returns the torques, plus the joints' dry friction (MuJoCo
   ``frictionloss``, absent from Pinocchio's dynamics) in the planned direction; a failed solve falls back
   to the last good torques, decayed, and is counted.

Contacts (:class:`FootContact`, built each tick by the plant from the contact geometry): the floor's sole
corners (area, 6D); the strip where the sole overlaps a beam of real width (a thin area, 6D: a 2 cm box
beam resists roll, and a 5D line model with forces on its centre line left that moment unmodelled), a
true line (5D) for a beam narrower than a few millimetres; the rock's single point (3D), recomputed every
tick where the sphere meets the rolling sole.

Conventions: Pinocchio's free-flyer (base velocity in the base frame); Jacobians ``LOCAL_WORLD_ALIGNED``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from surena_sim.controller import BalanceCommand
from surena_sim.leg_clearance import HIP_LINKS, Capsule, LegClearance, distance_lower_bound
from surena_sim.state import GRAVITY_MPS2
from surena_sim.wholebody_qp import ProxQpWorkspace, TorqueMap, WbcProblem, WbcSolution

if TYPE_CHECKING:
    import mujoco

_LOG = logging.getLogger(__name__)

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
CONTACT_KINDS = ("area", "line", "point")


@dataclass(frozen=True)
class WholeBodyGains:
    """Task gains and weights of the whole-body QP (weights multiply squared residuals in SI units).

    Attributes:
        force_scale: scaling of the force variables, in [N].
        w_force_xy, w_force_z: weight of the horizontal / vertical ground-reaction-force task, per [N^2].
        w_torque_xy, w_torque_z: weight of the centroidal-moment task about x, y / z, per [(N m)^2].
        com_height_kp, com_height_kd: CoM height PD, in [1/s^2] and [1/s].
        com_height_sag_m: the CoM height reference sinks by ``com_height_sag_m (1 - cos tilt)`` with the
            torso's tilt from upright, in [m]; ``None`` (the default): set by the plant, in double support
            the robot's own figure, :func:`surena_sim.robot.upper_body_sag_m` (the sink of its CoM when
            its upper body leans about the waist), on one foot 0; 0: the start height always. Held at the
            start height in double support, the legs straighten while the hip strategy leans the trunk,
            reach the knees' bent floor (``knee_min_flex_rad``) and the lean stops making momentum (the
            floor's forward and diagonal pushes fell so). On one foot the stance knee has no such floor,
            and the sinking CoM lost pushes on the rock that the start height recovers (90, 180 and 270 deg).
        yaw_momentum_kd: ``Hdot_z = -kd H_z``, in [1/s].
        w_swing: weight of holding the lifted foot at its start pose in the world, per [(m/s^2)^2]; 0 (the
            default) drops the task: the lifted leg then keeps its joint posture relative to the pelvis and
            turns with the upper body as part of the flywheel. Held in the world, the foot made the lifted
            hip pitch run into its range as soon as the pelvis rolled (a sideways push on one foot), and the
            whole-body layer lost the flywheel torque the balance controller asked for.
        swing_kp, swing_kd: lifted-foot PD, in [1/s^2], [1/s].
        leg_clearance_rows: how many closest pairs of leg capsules get a hard distance row each tick
            (:mod:`surena_sim.leg_clearance`; the legs collide in the simulation).
        leg_clearance_m: the distance those rows keep between the legs' surfaces, in [m].
        leg_clearance_exact: with the MuJoCo model at hand, the rows' distances are the geoms' own
            (``mj_geomDistance``; the capsules only pick the candidates) and the stance leg's hip links are
            in the pairs; ``False``: the capsules' distances, hip links left out (the former rows, whose
            covers of the hip-roll boxes reach 2 cm past their faces and 7 cm past their ends: the lifted
            sole struck the stance hip-roll link on the rock at 112.5 deg, the lifted thigh on the beam at
            157.5 deg).
        swing_clearance_m: the lifted sole's centre stays this high above the floor (a hard row), in [m].
        swing_horizon_s: the lifted-leg rows bound the acceleration so that ``s + s' T + s'' T^2 / 2``
            keeps the distance ``s``, in [s].
        swing_acc_max: largest acceleration those rows may demand, in [m/s^2].
        w_stance_rotation: weight of holding the free rotations of a line / point stance foot, per
            [(rad/s^2)^2]. On a point the ground takes no moment: an ankle torque that is not holding the
            foot turns it, so the layer must not trade the foot's rotation for centroidal torque. At 100
            (against the wrench task's 1 per (N m)^2) it did: a 395 N sideways push on the rock (90 deg)
            rolled the stance foot 0.19 rad (lost at the 0.1 rad check) while the stance hip-roll motor sat
            at its 250 N m; at 1e4 the foot stays within 0.012 rad and the run recovers.
        stance_rotation_kp, stance_rotation_kd: its PD, in [1/s^2], [1/s].
        w_torso_tilt, w_torso_yaw: weights of the torso-orientation task about x, y / z (keep the tilt
            tiny: it fights the momentum task while the hip strategy acts; the balance controller brings
            it back).
        torso_kp, torso_kd: torso PD, in [1/s^2], [1/s].
        w_flywheel: weight of the flywheel-consistency task: the torso's angular acceleration about x, y
            equals ``Hdot_ref / I + kd (H / I - omega_torso)`` with ``I`` the reduced model's flywheel
            inertia, so that the torso turns as the balance controller's model predicts and the other links
            (pelvis, arms, lifted leg) make up the rest of the momentum; 0 disables it.
        flywheel_rate_kd: its rate gain, in [1/s].
        w_posture_legs, w_posture_upper: posture regularisation weights (legs / waist and arms).
        w_posture_upper_rigid: the waist and arms' posture weight, in place of ``w_posture_upper``, on a
            robot whose legs and waist cannot lean the torso about both axes in its stance (the reduced
            model's flywheel is then the trunk and arms' composite, a rigid body:
            :func:`surena_sim.robot.with_joint_flywheel`); set by the plant. With ``w_posture_upper`` the
            Unitree H1 (no waist pitch or roll, no ankle roll) spun its arms as reaction wheels during a
            floor push, its shoulders ran into their ranges and stayed there, and the torso stayed
            leaned (0.29 rad at the end of a 393 N push at 225 deg, 0.16 rad at 588 N at 112.5 deg); with
            0.01 and 0.1 both recover, and with 0.1 its 16-direction floor map goes min 0.518 -> 0.640
            (``docs/sweeps/2026-12-25-foreign-robots``).
        w_posture_leg_yaw: posture weight of each leg's hinge most nearly vertical in the start pose
            (the hip yaw, :func:`surena_sim.scene.leg_yaw_joint`), in place of ``w_posture_legs``. With
            the legs' weight the stance hip yaw ran to its range while a sideways push on the rock leaned
            the upper body: a yawed hip pitch added to the roll the hip roll had run out of, the robot
            stood twisted and its torso stayed leaned 1.07 rad for 1.3 s while the balance controller
            asked for the return (rock 67.5 deg, 390-420 N, lost at the end with the torso still tilted);
            ``None``: ``w_posture_legs``.
        w_posture_vertical_lean: posture weight added, once the torso leans far, to every hinge about the
            vertical in the start pose (the hip, waist and shoulder yaws,
            :func:`surena_sim.scene.vertical_hinges`): ``w * clip((tilt - a) / (b - a), 0, 1)`` with the
            torso's tilt from upright and ``(a, b) = posture_vertical_lean_rad``; 0 drops it. At a lean
            of 1.2 rad the waist yaw's axis is nearly horizontal and, without it, the layer used the yaw
            hinges as tilt joints until they reached their ranges; then every upper-body joint was at its
            range and the flywheel torque the balance controller asked for was not made (the rock at
            56.25 deg lost at 0.74 of the bound, the foot rolled or the torso stayed leaned). With 1.0
            the rock's 16-direction map goes min 0.833 -> 0.812 and off the grid 0.741 -> 0.812
            (``docs/sweeps/2026-12-24-yaw-schedule``); a torso that stays within 0.7 rad is untouched.
        posture_vertical_lean_rad: ``(a, b)``: the tilt where that weight starts and where it is whole, in
            [rad].
        posture_kp, posture_kd: posture PD towards the initial posture, in [1/s^2], [1/s].
        w_qdd_reg, w_force_reg: Tikhonov regularisation on accelerations and forces (per N^2).
        contact_kd: velocity damping on the stance-foot acceleration constraints, in [1/s].
        friction_comp_speed_radps: the joints' dry friction (MuJoCo ``frictionloss``, which Pinocchio's
            dynamics lack) is compensated by ``frictionloss tanh(v_plan / friction_comp_speed_radps)`` added
            to the QP's torques, ``v_plan = v + qdd friction_comp_horizon_s`` the velocity the plan asks
            for, in [rad/s]. The Menagerie G1 has 0.3 N m on every joint: uncompensated, a foot the plan
            left unloaded for 0.3 s in a sideways floor push did not follow its planned zero acceleration
            (the ankle's friction against a 0.6 kg foot) and rolled 0.053 rad; compensated 0.002. (Its
            floor map's min went 0.752 -> 0.792 of the bound; the forward 0.1 s push at the CoM it recovers
            13.43 -> 12.80 N s: the legs' friction had damped that lean.)
        friction_comp_horizon_s: see ``friction_comp_speed_radps``, in [s].
        limit_margin_rad: joints are kept this far inside their range, in [rad].
        knee_min_flex_rad: in double support the joint-limit rows keep each knee at least this bent, in
            [rad] (0: only the margin); a straight knee is a singularity of the CoM height
            (:func:`surena_sim.plants.mujoco.knee_range_kept_bent`).
        knee_min_flex_single_rad: the same on one foot, for the stance knee (0 by default: kept bent, the
            250 N sideways push on the rock swung the legs into each other).
        limit_horizon_s: the joint-limit rows bound ``qdd`` so that ``q + v T + qdd T^2 / 2`` stays in range.
        hip_pitch_limit_horizon_s: in double support, on a robot whose knees stand less bent than
            ``knee_min_flex_rad`` (their floor is then the standing posture, next to the straight leg's
            singularity: :func:`surena_sim.plants.mujoco.knee_stands_straighter`), the hip pitch joints'
            joint-limit rows use this horizon ``T``, in [s] (``None``: ``limit_horizon_s``). Far from its
            range a row's bound is ``2 (limit - q - v T) / T^2`` clipped to ``limit_qdd_max``, so ``T`` also
            bounds how fast the hip strategy may swing the torso: with 0.1 s the Unitree G1 (straight knees
            in its ``stand``) bowed at 6 rad/s in a 0.1 s forward push at the CoM, drove its knees onto their
            stops, the knee rows bent them at once and the soles lost their load (lost at 13.11 N s); with
            0.2 s (about 120-150 rad/s^2 of hip pitch at most) 15.9 N s is recovered. Robots standing on
            bent knees (``surena3``, the H1) keep 0.1 s: there it cost ``surena3``'s floor map 0.884 / 0.906
            -> 0.868 / 0.895 (min / mean) and nothing was gained (``docs/sweeps/2026-12-25-hip-horizon``).
        limit_qdd_max: largest acceleration a joint-limit row may demand, in [rad/s^2].
        friction_margin: the pyramid uses ``friction * friction_margin / sqrt(2)`` (inscribed in the cone).
        fz_max: upper bound on each point's normal force, in [N].
        fallback_decay: factor on the last good torques per failed tick.
        relax_joint_limits_on_failure: when a solve fails, solve again without the joint-limit rows
            (torque limits and contacts kept) before falling back to the decayed torques: near a range the
            joint-limit rows can ask for more than the motors give and make the problem infeasible.

    """

    force_scale: float = 100.0
    w_force_xy: float = 1.0
    w_force_z: float = 1.0
    w_torque_xy: float = 1.0
    w_torque_z: float = 0.1
    com_height_kp: float = 100.0
    com_height_kd: float = 20.0
    com_height_sag_m: float | None = None
    yaw_momentum_kd: float = 5.0
    w_swing: float = 0.0
    swing_kp: float = 400.0
    swing_kd: float = 40.0
    leg_clearance_rows: int = 4
    leg_clearance_m: float = 0.01
    leg_clearance_exact: bool = True
    swing_clearance_m: float = 0.05
    swing_horizon_s: float = 0.1
    swing_acc_max: float = 100.0
    w_stance_rotation: float = 1.0e4
    stance_rotation_kp: float = 400.0
    stance_rotation_kd: float = 40.0
    w_torso_tilt: float = 1e-3
    w_torso_yaw: float = 1.0
    torso_kp: float = 25.0
    torso_kd: float = 10.0
    w_flywheel: float = 10.0
    flywheel_rate_kd: float = 10.0
    w_posture_legs: float = 0.01
    w_posture_upper: float = 1e-3
    w_posture_upper_rigid: float = 0.1
    w_posture_leg_yaw: float | None = 1.0
    w_posture_vertical_lean: float = 1.0
    posture_vertical_lean_rad: tuple[float, float] = (0.7, 1.2)
    posture_kp: float = 25.0
    posture_kd: float = 10.0
    w_qdd_reg: float = 1e-5
    w_force_reg: float = 1e-6
    contact_kd: float = 20.0
    friction_comp_speed_radps: float = 0.05
    friction_comp_horizon_s: float = 0.01
    limit_margin_rad: float = 0.05
    knee_min_flex_rad: float = 0.15
    knee_min_flex_single_rad: float = 0.0
    limit_horizon_s: float = 0.1
    hip_pitch_limit_horizon_s: float | None = 0.2
    limit_qdd_max: float = 500.0
    friction_margin: float = 0.9
    fz_max: float = 5000.0
    fallback_decay: float = 0.9
    relax_joint_limits_on_failure: bool = True


class FootContact(NamedTuple):
    """One stance foot's believed contact this tick (recomputed every tick: the rock point rolls)."""

    side: str
    """``"left"`` or ``"right"``."""
    kind: str
    """``"area"`` (6D constraint), ``"line"`` (5D) or ``"point"`` (3D)."""
    points_in_world: np.ndarray
    """Contact points carrying a force variable each, shape ``(P, 3)`` in [m]."""
    free_axis_in_world: np.ndarray | None = None
    """Line contacts: the unit axis the foot may rotate about, shape ``(3,)``."""


class DynamicsTerms(NamedTuple):
    """Pinocchio terms at one state (Pinocchio ordering)."""

    M: np.ndarray
    """Mass matrix, shape ``(nv, nv)``."""
    h: np.ndarray
    """Nonlinear effects plus joint damping, shape ``(nv,)`` in [N, N m]."""
    com_in_world: np.ndarray
    """CoM, shape ``(3,)`` in [m]."""
    com_velocity_in_world: np.ndarray
    """CoM velocity, shape ``(3,)`` in [m/s]."""
    frame_rotation: dict[str, np.ndarray]
    """Per tracked frame (``left``, ``right``, ``torso``): rotation to world, shape ``(3, 3)``."""
    frame_position: dict[str, np.ndarray]
    """Per tracked frame: origin in world, shape ``(3,)`` in [m]."""
    frame_jacobian: dict[str, np.ndarray]
    """Per tracked frame: ``LOCAL_WORLD_ALIGNED`` Jacobian ``[linear; angular]``, shape ``(6, nv)``."""
    frame_drift: dict[str, np.ndarray]
    """Per tracked frame: classical acceleration at ``qdd = 0`` ``[linear; angular]``, shape ``(6,)``."""
    frame_velocity: dict[str, np.ndarray]
    """Per tracked frame: ``[linear; angular]`` velocity in world axes, shape ``(6,)``."""


class WbcTargets(NamedTuple):
    """References of the tasks that do not come from the balance command (set at reset)."""

    posture: np.ndarray
    """Joint positions to regularise towards, shape ``(nq,)`` (Pinocchio configuration)."""
    frame_rotation: dict[str, np.ndarray]
    """Start orientation per tracked frame, shape ``(3, 3)``."""
    frame_position: dict[str, np.ndarray]
    """Start origin per tracked frame, shape ``(3,)`` in [m]."""


class WbcOutput(NamedTuple):
    """What the whole-body layer returns for one tick."""

    tau: np.ndarray
    """Joint torques in Pinocchio's actuated order (``v[6:]``), shape ``(nv - 6,)`` in [N m]."""
    qdd: np.ndarray
    """Planned accelerations, shape ``(nv,)`` (zeros on a fallback)."""
    forces_in_world: np.ndarray
    """Planned contact-point forces, shape ``(P, 3)`` in [N] (zeros on a fallback)."""
    ok: bool
    """Whether this tick's QP solved."""
    fallback: bool
    """Whether the torques are the decayed last good ones."""
    solve_us: float
    """ProxQP solve time, in [us]."""
    total_us: float
    """Whole layer (terms, assembly, solve), in [us]."""
    iterations: int
    """Solver iterations."""


def _orientation_error(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Rotation vector (world axes) taking ``rotation`` to ``rotation_ref``, shape ``(3,)`` in [rad]."""
    return pin.log3(rotation_ref @ rotation.T)


class TermsComputer:
    """Computes :class:`DynamicsTerms` with one Pinocchio ``Data`` kept across ticks.

    One ``computeAllTerms`` call gives the mass matrix (full, symmetric), the nonlinear effects, the CoM and
    its velocity, the joint Jacobians and the joint accelerations at ``qdd = 0`` (the drift); one
    ``updateFramePlacements`` the frames.

    Args:
        model: Pinocchio model with a free-flyer root.
        frames: tracked frame name per key (``{"left": "left_sole", "right": "right_sole", "torso": ...}``).
        joint_damping: viscous damping per velocity coordinate (MuJoCo ``dof_damping``), shape ``(nv,)``.

    """

    def __init__(
        self, model: pin.Model, frames: dict[str, str], joint_damping: np.ndarray | None = None
    ) -> None:
        self.model = model
        self.data = model.createData()
        missing = [name for name in frames.values() if not model.existFrame(name)]
        if missing:
            valid = ", ".join(f.name for f in model.frames)
            raise ValueError(f"frames {missing} not in the Pinocchio model (frames: {valid})")
        self.frame_ids = {key: model.getFrameId(name) for key, name in frames.items()}
        self._frames = tuple(self.frame_ids.items())
        self.damping = np.zeros(model.nv) if joint_damping is None else np.asarray(joint_damping, dtype=float)

    def compute(self, q: np.ndarray, v: np.ndarray) -> DynamicsTerms:
        """Terms at configuration ``q`` (shape ``(nq,)``) and velocity ``v`` (shape ``(nv,)``)."""
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, v)  # M (both triangles), nle, com, vcom, J, a(qdd = 0)
        pin.updateFramePlacements(model, data)
        M = data.M.copy()
        h = data.nle + self.damping * v
        com = data.com[0].copy()
        vcom = data.vcom[0].copy()
        rot, pos, jac, drift, vel = {}, {}, {}, {}, {}
        oMf = data.oMf
        for key, fid in self._frames:
            homogeneous = oMf[fid].homogeneous  # a fresh (4, 4) array
            rot[key] = homogeneous[:3, :3]
            pos[key] = homogeneous[:3, 3]
            J = pin.getFrameJacobian(model, data, fid, _LWA)
            jac[key] = J
            drift[key] = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
            vel[key] = J @ v
        return DynamicsTerms(M, h, com, vcom, rot, pos, jac, drift, vel)


#: ``-skew(r)`` as (row, column, component of r, sign) entries: the nonzero pattern written per tick
_NEG_SKEW = (
    (0, 1, 2, 1.0),
    (0, 2, 1, -1.0),
    (1, 0, 2, -1.0),
    (1, 2, 0, 1.0),
    (2, 0, 1, 1.0),
    (2, 1, 0, -1.0),
)
_SKEW_COMPONENT = np.array([e[2] for e in _NEG_SKEW])
_SKEW_SIGN = np.array([e[3] for e in _NEG_SKEW])


class _Layout:
    """Preallocated arrays for one contact configuration (sizes fixed while it holds).

    Besides the QP matrices it holds the constant parts of the per-tick blocks:

    - ``E`` (``3 P + contact rows``, ``6 k``), ``k`` stance feet: ``E @ [J_1; ...; J_k]`` gives at once the
      transposed contact map ``-force_scale G^T`` (rows ``[I, -skew(p_i - o_f)]`` of each point, scaled)
      and the stance-foot acceleration rows (``[I, -skew(c_f - o_f)]`` for the contact centre ``c_f``,
      ``[0, I]`` for an area's rotation, ``[0, basis]`` for a line's);
    - ``WT`` (``3 P``, 6): the points' wrench about the CoM, transposed (rows ``[I, -skew(p_i - com)]``);
    - the task-row stack of the acceleration cost and its weights.
    """

    def __init__(
        self,
        nv: int,
        contacts: tuple[FootContact, ...],
        swing_side: str | None,
        with_flywheel: bool,
        gains: WholeBodyGains,
        friction: float,
    ):
        force_scale = gains.force_scale
        self.nv = nv
        self.na = nv - 6
        self.k = len(contacts)
        self.counts = [len(c.points_in_world) for c in contacts]
        self.p_total = int(sum(self.counts))
        p = self.p_total
        self.n = nv + 3 * p
        self.rows = [6 if c.kind == "area" else 5 if c.kind == "line" else 3 for c in contacts]
        self.n_eq = 6 + sum(self.rows)
        # the lifted leg's rows, last: the sole's floor clearance, then the leg clearance (WholeBodyLayer)
        self.swing_row = 2 * self.na + 5 * p
        self.n_in = self.swing_row + (1 + gains.leg_clearance_rows if swing_side is not None else 0)
        self.A = np.zeros((self.n_eq, self.n))
        self.b = np.zeros(self.n_eq)
        self.C = np.zeros((self.n_in, self.n))
        # lower and upper bounds as the two rows of one array: pairs of rows are written in one call
        self.lu = np.empty((2, self.n_in))
        self.lu[0] = -np.inf
        self.lu[1] = np.inf
        self.l = self.lu[0]
        self.u = self.lu[1]
        # friction pyramid (world z normal) and normal-force bounds: constant rows on the force block
        mu = friction * gains.friction_margin / np.sqrt(2.0)
        pyramid = np.array(
            [[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu], [0.0, 0.0, 1.0]]
        )
        block = np.kron(np.eye(p), pyramid) * force_scale
        self.C[self.na : 2 * self.na, 6:nv] = np.eye(self.na)
        self.C[2 * self.na : self.swing_row, nv:] = block
        lower = np.tile([-np.inf, -np.inf, -np.inf, -np.inf, 0.0], p)
        upper = np.tile([0.0, 0.0, 0.0, 0.0, gains.fz_max], p)
        self.l[2 * self.na : self.swing_row] = lower
        self.u[2 * self.na : self.swing_row] = upper
        self.H = np.zeros((self.n, self.n))
        self.g = np.zeros(self.n)
        self.H_flat = self.H.reshape(-1)  # 1-D views: fancy indexing on them is cheaper than ``.flat``
        diagonal = np.arange(self.n) * (self.n + 1)  # flat indices of H's diagonal
        self.diag_qq = diagonal[:nv]
        self.diag_ff = diagonal[nv:]
        # ---- contact map and stance-foot acceleration rows: E @ J_stack
        n_con = sum(self.rows)
        self.E = np.zeros((3 * p + n_con, 6 * self.k))
        # rows of E whose -skew part is written per tick: one per point (scaled), one per foot centre
        point_entries: list[tuple[int, int, float]] = []  # (E row, E column, scale) of each -skew block
        centre_entries: list[tuple[int, int, float]] = []
        start = 0
        row = 3 * p
        self.line_rows: dict[int, tuple[int, int]] = {}  # per line foot: (E row, E column) of its basis
        for f, (c, count) in enumerate(zip(contacts, self.counts, strict=True)):
            col = 6 * f
            for i in range(start, start + count):
                self.E[3 * i : 3 * i + 3, col : col + 3] = -force_scale * np.eye(3)
                point_entries.append((3 * i, col + 3, -force_scale))
            start += count
            self.E[row : row + 3, col : col + 3] = np.eye(3)
            centre_entries.append((row, col + 3, 1.0))
            if c.kind == "area":
                self.E[row + 3 : row + 6, col + 3 : col + 6] = np.eye(3)
            elif c.kind == "line":
                self.line_rows[f] = (row + 3, col + 3)
            row += 6 if c.kind == "area" else 5 if c.kind == "line" else 3
        ncol = self.E.shape[1]
        entries = point_entries + centre_entries  # the order of skew_points: points, then foot centres
        self.E_skew_index = np.array(
            [[(r0 + e[0]) * ncol + c0 + e[1] for e in _NEG_SKEW] for r0, c0, _ in entries]
        )  # (P + k, 6)
        self.E_skew_sign = np.array([sc for _, _, sc in entries])[:, None] * _SKEW_SIGN[None, :]  # (P + k, 6)
        self.skew_points = np.zeros((p + self.k, 3))  # points, then the foot centres (relative)
        self.points = np.zeros((p, 3))
        # per point its foot (0/1 rows, (P, k)), and the per-foot mean of the points ((k, P))
        self.point_of_foot = np.zeros((p, self.k))
        self.foot_mean = np.zeros((self.k, p))
        start = 0
        for f, count in enumerate(self.counts):
            self.point_of_foot[start : start + count, f] = 1.0
            self.foot_mean[f, start : start + count] = 1.0 / count
            start += count
        self.E_flat = self.E.reshape(-1)
        self.J_stack = np.zeros((6 * self.k, nv))
        # ---- centroidal wrench of the point forces about the CoM (transposed)
        self.WT = np.zeros((3 * p, 6))
        for i in range(p):
            self.WT[3 * i : 3 * i + 3, 0:3] = np.eye(3)
        self.WT_flat = self.WT.reshape(-1)
        self.WT_skew_index = np.array(
            [[(3 * i + e[0]) * 6 + 3 + e[1] for e in _NEG_SKEW] for i in range(p)]
        )  # (P, 6)
        # ---- acceleration task rows: lifted foot (6), free rotations of line (1) / point (3) stance feet,
        # torso orientation (3), flywheel consistency (2)
        self.with_swing_task = swing_side is not None and gains.w_swing > 0.0
        n_task = 6 if self.with_swing_task else 0
        for c in contacts:
            n_task += 0 if c.kind == "area" else 1 if c.kind == "line" else 3
        self.torso_row = n_task
        n_task += 3
        self.with_flywheel = with_flywheel
        if with_flywheel:
            n_task += 2
        self.Jt = np.zeros((n_task, nv))
        self.bt = np.zeros(n_task)
        # (weight, derivative gain, rows) of each task block, in the row order of Jt
        blocks = []
        if self.with_swing_task:
            blocks.append((gains.w_swing, gains.swing_kd, 6))
        for c in contacts:
            if c.kind in ("line", "point"):
                rows = 1 if c.kind == "line" else 3
                blocks.append((gains.w_stance_rotation, gains.stance_rotation_kd, rows))
        blocks += [(gains.w_torso_tilt, gains.torso_kd, 2), (gains.w_torso_yaw, gains.torso_kd, 1)]
        if with_flywheel:
            blocks.append((gains.w_flywheel, gains.flywheel_rate_kd, 2))
        self.wt = np.array([w for w, _, rows in blocks for _ in range(rows)], dtype=float)
        self.task_kd = np.array([kd for _, kd, rows in blocks for _ in range(rows)], dtype=float)


class WholeBodyQpBuilder:
    """Builds :class:`WbcProblem` from the terms, the contacts and the balance command (no solving here).

    Everything is written into the preallocated arrays of the contact configuration's :class:`_Layout`
    (the returned problem's arrays are those buffers: they change at the next build).

    Args:
        nv: velocity dimension (Pinocchio).
        mass_kg: total mass, in [kg].
        torque_lower, torque_upper: actuated-joint torque limits in Pinocchio's actuated order,
            shape ``(nv - 6,)`` in [N m].
        leg_dofs: boolean mask over the actuated joints marking the leg joints, shape ``(nv - 6,)``.
        friction: sole / terrain friction coefficient.
        gains: task gains and weights.
        joint_range: ``(na, 2)`` position limits of the actuated joints in [rad] (``None``: unlimited).
        flywheel_inertia: the balance controller's flywheel inertia about world x, y, shape ``(2,)`` in
            [kg m^2] (for the flywheel-consistency task; ``None`` disables it).
        swing_floor_z_m: height of the floor under the lifted foot, in [m].
        leg_yaw_dofs: boolean mask over the actuated joints marking the leg hinges about the vertical (they
            get ``gains.w_posture_leg_yaw``), shape ``(nv - 6,)``; ``None``: none.
        vertical_dofs: boolean mask over the actuated joints marking every hinge about the vertical in the
            start pose (``gains.w_posture_vertical_lean``), shape ``(nv - 6,)``; ``None``: none.
        limit_horizon_s: the joint-limit rows' horizon per actuated joint, shape ``(nv - 6,)`` in [s]
            (``None``: ``gains.limit_horizon_s`` for every joint).

    """

    def __init__(
        self,
        nv: int,
        mass_kg: float,
        torque_lower: np.ndarray,
        torque_upper: np.ndarray,
        leg_dofs: np.ndarray,
        friction: float,
        gains: WholeBodyGains,
        joint_range: np.ndarray | None = None,
        flywheel_inertia: np.ndarray | None = None,
        swing_floor_z_m: float = 0.0,
        leg_yaw_dofs: np.ndarray | None = None,
        vertical_dofs: np.ndarray | None = None,
        limit_horizon_s: np.ndarray | None = None,
    ) -> None:
        self.nv = nv
        self.swing_floor_z_m = float(swing_floor_z_m)
        self.flywheel_inertia = (
            None if flywheel_inertia is None else np.asarray(flywheel_inertia, dtype=float)
        )
        na = nv - 6
        if joint_range is None:
            joint_range = np.tile([-1e3, 1e3], (na, 1))
        rng = np.asarray(joint_range, dtype=float)
        self.q_lower = rng[:, 0] + gains.limit_margin_rad
        self.q_upper = rng[:, 1] - gains.limit_margin_rad
        self._q_limits = np.array([self.q_lower, self.q_upper])  # (2, na)
        # clipping is monotone: the clipped bounds stay ordered where the range is
        self._limits_ordered = bool(np.all(self.q_lower <= self.q_upper))
        self.limit_horizon_s = (
            np.full(na, gains.limit_horizon_s) if limit_horizon_s is None else limit_horizon_s
        )
        self.mass = float(mass_kg)
        self.torque_lower = np.asarray(torque_lower, dtype=float)
        self.torque_upper = np.asarray(torque_upper, dtype=float)
        self._torque_limits = np.array([self.torque_lower, self.torque_upper])  # (2, na)
        self.friction = float(friction)
        self.gains = gains
        posture_w = np.where(np.asarray(leg_dofs, dtype=bool), gains.w_posture_legs, gains.w_posture_upper)
        if leg_yaw_dofs is not None and gains.w_posture_leg_yaw is not None:
            posture_w = np.where(np.asarray(leg_yaw_dofs, dtype=bool), gains.w_posture_leg_yaw, posture_w)
        self.posture_weight = posture_w
        # constant diagonal of the acceleration Hessian: posture weights (joints) plus the regularisation
        self._qdd_diagonal = np.full(nv, gains.w_qdd_reg)
        self._qdd_diagonal[6:] += posture_w
        self._posture_kp_w = posture_w * gains.posture_kp
        self._posture_kd_w = posture_w * gains.posture_kd
        # the lean-scheduled posture weight's joints (velocity indices) and the cosine of the tilt where it
        # starts
        vertical = np.zeros(na, dtype=bool) if vertical_dofs is None else np.asarray(vertical_dofs, bool)
        lean_dofs = 6 + np.flatnonzero(vertical)
        self._lean_dofs = lean_dofs if gains.w_posture_vertical_lean > 0.0 and lean_dofs.size else None
        start, full = (float(a) for a in gains.posture_vertical_lean_rad)
        if not 0.0 <= start < full:
            raise ValueError(f"posture_vertical_lean_rad must be 0 <= a < b, got {(start, full)}")
        self._lean_start_cos = math.cos(start)
        self._with_flywheel = self.flywheel_inertia is not None and gains.w_flywheel > 0.0
        self._inertia_xy = (
            (float(self.flywheel_inertia[0]), float(self.flywheel_inertia[1]))
            if self._with_flywheel
            else None
        )
        self._layouts: dict[tuple, _Layout] = {}
        self._wrench_weight_scaled = gains.force_scale * np.array(
            [
                gains.w_force_xy,
                gains.w_force_xy,
                gains.w_force_z,
                gains.w_torque_xy,
                gains.w_torque_xy,
                gains.w_torque_z,
            ]
        )
        self._target = np.zeros(6)
        self._wrench_weight_hessian = gains.force_scale * self._wrench_weight_scaled
        self._wrench_weight_gradient_xyz = tuple((-self._wrench_weight_scaled).tolist())

    def layout(self, contacts: tuple[FootContact, ...], swing_side: str | None = None) -> _Layout:
        """Return the preallocated layout of a contact configuration (created on first use)."""
        key = (swing_side, *((c.side, c.kind, len(c.points_in_world)) for c in contacts))
        layout = self._layouts.get(key)
        if layout is None:
            layout = _Layout(self.nv, contacts, swing_side, self._with_flywheel, self.gains, self.friction)
            self._layouts[key] = layout
        return layout

    @property
    def limit_horizon_s(self) -> np.ndarray:
        """The joint-limit rows' horizon ``T`` per actuated joint, shape ``(nv - 6,)`` in [s] (a copy)."""
        return self._limit_horizon_s.copy()

    @limit_horizon_s.setter
    def limit_horizon_s(self, horizon_s: np.ndarray) -> None:
        horizon = np.array(horizon_s, dtype=float).reshape(self.nv - 6)
        if not np.all(horizon > 0):
            raise ValueError("the joint-limit horizon must be > 0 for every joint")
        self._limit_horizon_s = horizon
        self._limit_gain = 2.0 / (horizon * horizon)  # (nv - 6,) in [1/s^2]

    def build(
        self,
        terms: DynamicsTerms,
        v: np.ndarray,
        q: np.ndarray,
        contacts: tuple[FootContact, ...],
        command: BalanceCommand,
        targets: WbcTargets,
        angular_momentum: np.ndarray,
        swing_side: str | None,
    ) -> tuple[WbcProblem, TorqueMap]:
        """Assemble the QP of this tick.

        Args:
            terms: Pinocchio terms at the state.
            v: velocity, shape ``(nv,)``.
            q: configuration, shape ``(nq,)``.
            contacts: the stance feet's contacts.
            command: the balance command (CoP and flywheel torque references).
            targets: posture and frame references from the start.
            angular_momentum: measured centroidal angular momentum, shape ``(3,)`` in [kg m^2/s].
            swing_side: the lifted foot (``"left"``/``"right"``), or ``None`` in double support.

        """
        g = self.gains
        nv, fs = self.nv, g.force_scale
        lay = self.layout(contacts, swing_side)
        A, b, C, H, gvec = lay.A, lay.b, lay.C, lay.H, lay.g
        na, p_total = lay.na, lay.p_total
        M, h = terms.M, terms.h
        com = terms.com_in_world
        frame_jacobian = terms.frame_jacobian
        frame_drift = terms.frame_drift
        frame_velocity = terms.frame_velocity
        frame_position = terms.frame_position

        # ---- dynamics rows: floating base (equalities) and joint torques (inequalities)
        # tau = M_j qdd + h_j - G_j f in [lower, upper]
        A[:6, :nv] = M[:6]
        np.negative(h[:6], out=b[:6])
        C[:na, :nv] = M[6:]
        h_j = h[6:]
        lu = lay.lu
        np.subtract(self._torque_limits, h_j, out=lu[:, :na])

        # ---- contact map G and the stance-foot acceleration rows: one product E @ [J_1; ...; J_k]
        # r: the points (then the foot centres) relative to their foot's sole origin, shape (P + k, 3)
        r = lay.skew_points
        if lay.k == 1:
            c0 = contacts[0]
            points = c0.points_in_world
            origin = frame_position[c0.side]
            np.subtract(points, origin, out=r[:p_total])
            if p_total > 1:
                np.subtract(np.add.reduce(points, axis=0) / p_total, origin, out=r[p_total])
            else:
                r[p_total] = r[0]
            J_stack = frame_jacobian[c0.side]
        else:
            points = np.concatenate([c.points_in_world for c in contacts], axis=0, out=lay.points)
            origins = np.array([frame_position[c.side] for c in contacts])  # (k, 3)
            np.subtract(points, lay.point_of_foot @ origins, out=r[:p_total])
            np.subtract(lay.foot_mean @ points, origins, out=r[p_total:])  # the foot centres
            J_stack = np.concatenate([frame_jacobian[c.side] for c in contacts], axis=0, out=lay.J_stack)
        E = lay.E
        lay.E_flat[lay.E_skew_index] = r[:, _SKEW_COMPONENT] * lay.E_skew_sign
        for f, (e_row, e_col) in lay.line_rows.items():
            E[e_row : e_row + 2, e_col : e_col + 3] = _complement(contacts[f].free_axis_in_world)
        EJ = E @ J_stack  # (3 P + contact rows, nv)
        GT = EJ[: 3 * p_total]  # -fs G^T
        A[:6, nv:] = GT[:, :6].T
        C[:na, nv:] = GT[:, 6:].T
        A[6:, :nv] = EJ[3 * p_total :]
        # right-hand sides: zero acceleration of the contact centre (and the constrained rotations)
        kd = g.contact_kd
        row = 6
        for f, c in enumerate(contacts):
            drift = frame_drift[c.side].tolist()
            vel = frame_velocity[c.side].tolist()
            rx, ry, rz = r[p_total + f].tolist()
            wx, wy, wz = vel[3], vel[4], vel[5]
            ax, ay, az = drift[3], drift[4], drift[5]
            # w x r, then w x (w x r) and drift_ang x r
            qx, qy, qz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
            b[row : row + 3] = (
                -(drift[0] + (ay * rz - az * ry) + (wy * qz - wz * qy)) - kd * (vel[0] + qx),
                -(drift[1] + (az * rx - ax * rz) + (wz * qx - wx * qz)) - kd * (vel[1] + qy),
                -(drift[2] + (ax * ry - ay * rx) + (wx * qy - wy * qx)) - kd * (vel[2] + qz),
            )
            if c.kind == "area":
                b[row + 3 : row + 6] = (-ax - kd * wx, -ay - kd * wy, -az - kd * wz)
            elif c.kind == "line":
                basis = _complement(c.free_axis_in_world)
                b[row + 3 : row + 5] = basis @ np.array([-ax - kd * wx, -ay - kd * wy, -az - kd * wz])
            row += 6 if c.kind == "area" else 5 if c.kind == "line" else 3

        # joint limits: q + v T + qdd T^2 / 2 inside the range (bounded demand, lower <= upper always)
        pred = q[7:] + v[6:] * self._limit_horizon_s
        bounds = lu[:, na : 2 * na]
        np.subtract(self._q_limits, pred, out=bounds)
        bounds *= self._limit_gain
        np.minimum(bounds, g.limit_qdd_max, out=bounds)
        np.maximum(bounds, -g.limit_qdd_max, out=bounds)
        if not self._limits_ordered:
            low = np.minimum(bounds[0], bounds[1])
            bounds[1] = np.maximum(bounds[0], bounds[1])
            bounds[0] = low

        # ---- cost on the forces: centroidal wrench
        cz = float(com[2])
        z_ref = float(targets.frame_position["com"][2])
        if g.com_height_sag_m:
            z_ref -= g.com_height_sag_m * (1.0 - float(terms.frame_rotation["torso"][2, 2]))
        fz_des = self.mass * (
            GRAVITY_MPS2
            + g.com_height_kp * (z_ref - cz)
            - g.com_height_kd * float(terms.com_velocity_in_world[2])
        )
        fz_des = max(fz_des, 0.1 * self.mass * GRAVITY_MPS2)
        torque = np.asarray(command.flywheel_torque_ref, dtype=float)
        tx, ty = float(torque[0]), float(torque[1])
        cop = command.cop_ref_in_world
        cmp_x = float(cop[0]) + ty / fz_des
        cmp_y = float(cop[1]) - tx / fz_des
        ground_z = float(np.add.reduce(points[:, 2]) / p_total) if p_total > 1 else float(points[0, 2])
        height = max(cz - ground_z, 0.1)
        # the desired wrench [f; Hdot], times -fs diag(w) (the gradient's weights)
        w0, w1, w2, w3, w4, w5 = self._wrench_weight_gradient_xyz
        target = self._target
        target[:] = (
            w0 * (fz_des * (float(com[0]) - cmp_x) / height),
            w1 * (fz_des * (float(com[1]) - cmp_y) / height),
            w2 * fz_des,
            w3 * tx,
            w4 * ty,
            w5 * (-g.yaw_momentum_kd * float(angular_momentum[2])),
        )
        WT = lay.WT
        lay.WT_flat[lay.WT_skew_index] = (points - com)[:, _SKEW_COMPONENT] * _SKEW_SIGN
        # H_ff = fs^2 W^T diag(w) W + reg, g_f = -fs W^T diag(w) target
        np.matmul(WT * self._wrench_weight_hessian, WT.T, out=H[nv:, nv:])
        lay.H_flat[lay.diag_ff] += g.w_force_reg * fs * fs
        np.matmul(WT, target, out=gvec[nv:])
        # the acceleration / force cross blocks stay zero (set at layout creation)

        # ---- cost on the accelerations: stacked task rows (J qdd = a_des - drift) and a diagonal
        # every row's target is  kp e - kd (J v) - drift  with the row's own e, kp, kd (lay.task_kd)
        Jt = lay.Jt
        kp_e: list[float] = []
        drift_rows: list[float] = []
        row = 0
        if swing_side is not None:
            self._swing_rows(lay, terms, swing_side)
        if lay.with_swing_task:
            e_pos = (targets.frame_position[swing_side] - frame_position[swing_side]).tolist()
            e_rot = _orientation_error(targets.frame_rotation[swing_side], terms.frame_rotation[swing_side])
            kp = g.swing_kp
            kp_e += [kp * e for e in e_pos] + [kp * e for e in e_rot.tolist()]
            drift_rows += frame_drift[swing_side].tolist()
            Jt[0:6] = frame_jacobian[swing_side]
            row = 6
        for c in contacts:
            if c.kind == "area":
                continue
            J = frame_jacobian[c.side][3:]
            e_rot = _orientation_error(targets.frame_rotation[c.side], terms.frame_rotation[c.side])
            drift = frame_drift[c.side][3:]
            kp = g.stance_rotation_kp
            if c.kind == "line":
                axis = np.asarray(c.free_axis_in_world, dtype=float)
                Jt[row] = axis @ J
                kp_e.append(kp * float(axis @ e_rot))
                drift_rows.append(float(axis @ drift))
                row += 1
            else:
                Jt[row : row + 3] = J
                kp_e += [kp * e for e in e_rot.tolist()]
                drift_rows += drift.tolist()
                row += 3
        J = frame_jacobian["torso"][3:]
        torso_drift = frame_drift["torso"][3:].tolist()
        e_rot = _orientation_error(targets.frame_rotation["torso"], terms.frame_rotation["torso"])
        kp = g.torso_kp
        kp_e += [kp * e for e in e_rot.tolist()]
        drift_rows += torso_drift
        Jt[row : row + 3] = J
        if lay.with_flywheel:
            # the torso turns like the reduced model's flywheel: omega_xy -> H_xy / I, alpha = Hdot / I,
            # alpha_des = Hdot / I + kd (H / I - omega)
            ix, iy = self._inertia_xy
            kd_f = g.flywheel_rate_kd
            hx, hy = float(angular_momentum[0]), float(angular_momentum[1])
            kp_e += [tx / ix + kd_f * (hx / ix), ty / iy + kd_f * (hy / iy)]
            drift_rows += torso_drift[:2]
            Jt[row + 3 : row + 5] = J[:2]
        bt = lay.bt
        np.matmul(Jt, v, out=bt)  # the task rows' velocities
        bt *= lay.task_kd
        np.subtract(kp_e, bt, out=bt)
        bt -= drift_rows
        JtD = Jt.T * lay.wt
        np.matmul(JtD, Jt, out=H[:nv, :nv])
        lay.H_flat[lay.diag_qq] += self._qdd_diagonal
        gq = gvec[:nv]
        bt *= -1.0
        np.matmul(JtD, bt, out=gq)
        # posture: qdd_j = kp (q0 - q) - kd v_j, diagonal
        q_err = targets.posture[7:] - q[7:]
        gq[6:] -= self._posture_kp_w * q_err - self._posture_kd_w * v[6:]
        if self._lean_dofs is not None:
            torso_up = float(terms.frame_rotation["torso"][2, 2])  # cos of the torso's tilt from upright
            if torso_up < self._lean_start_cos:
                self._lean_posture(lay, gq, q_err, v, torso_up)

        torque_map = TorqueMap(C[:na], h_j)
        return WbcProblem(H, gvec, A, b, C, lay.l, lay.u), torque_map

    def _lean_posture(
        self, lay: _Layout, gq: np.ndarray, q_err: np.ndarray, v: np.ndarray, torso_up: float
    ) -> None:
        """Add the lean-scheduled posture weight of the vertical hinges (``w_posture_vertical_lean``)."""
        g = self.gains
        start, full = g.posture_vertical_lean_rad
        tilt = math.acos(max(-1.0, min(1.0, torso_up)))
        w = g.w_posture_vertical_lean * min(1.0, (tilt - start) / (full - start))
        dofs = self._lean_dofs
        lay.H_flat[lay.diag_qq[dofs]] += w
        gq[dofs] -= w * (g.posture_kp * q_err[dofs - 6] - g.posture_kd * v[dofs])

    def _swing_rows(self, lay: _Layout, terms: DynamicsTerms, swing_side: str) -> None:
        """Write the lifted sole's floor-clearance row (the first of the lifted leg's rows).

        ``z + z' T + (J_z qdd + drift_z) T^2 / 2 >= floor + swing_clearance_m`` over ``T =
        swing_horizon_s``, the demanded acceleration capped at ``swing_acc_max``. The rows after it (the leg
        clearance, :mod:`surena_sim.leg_clearance`) are written by :class:`WholeBodyLayer`.
        """
        g = self.gains
        r0 = lay.swing_row
        lay.C[r0, : self.nv] = terms.frame_jacobian[swing_side][2]
        lay.l[r0] = distance_lower_bound(
            float(terms.frame_position[swing_side][2]),
            self.swing_floor_z_m + g.swing_clearance_m,
            float(terms.frame_velocity[swing_side][2]),
            float(terms.frame_drift[swing_side][2]),
            g.swing_horizon_s,
            g.swing_acc_max,
        )


def _complement(axis: np.ndarray) -> np.ndarray:
    """Two unit vectors orthogonal to ``axis`` and to each other, shape ``(2, 3)``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    return np.vstack([e1, e2])


class WholeBodyLayer:
    """The whole-body torque layer: terms, QP build, ProxQP solve, safe fallback.

    Args:
        model: Pinocchio model (free-flyer root) of the robot.
        sole_frames: ``{"left": frame, "right": frame}``: the sole frames (origin at the sole centre).
        torso_frame: frame of the torso (upper body).
        torque_lower, torque_upper: torque limits in Pinocchio's actuated order, shape ``(nv - 6,)``.
        leg_dofs: mask of leg joints in the actuated order, shape ``(nv - 6,)``.
        mass_kg: total mass, in [kg].
        friction: the scenario's friction coefficient.
        joint_damping: MuJoCo ``dof_damping`` in Pinocchio's velocity order, shape ``(nv,)``.
        gains: task gains and weights.
        joint_range: position limits of the actuated joints, shape ``(nv - 6, 2)`` in [rad].
        flywheel_inertia: reduced-model flywheel inertia about world x, y, shape ``(2,)`` in [kg m^2].
        leg_capsules: per side the leg's collision capsules (:func:`surena_sim.leg_clearance.leg_capsules`,
            every body of the leg): with them the lifted leg is kept clear of the stance leg (``None``: no
            such rows).
        leg_geom_model: the MuJoCo model the capsules come from (``gains.leg_clearance_exact``).
        leg_yaw_dofs: mask of the leg hinges about the vertical in the actuated order, shape ``(nv - 6,)``
            (``gains.w_posture_leg_yaw``; ``None``: none).
        vertical_dofs: mask of every hinge about the vertical in the start pose, in the actuated order,
            shape ``(nv - 6,)`` (``gains.w_posture_vertical_lean``; ``None``: none).
        joint_friction: MuJoCo ``dof_frictionloss`` in Pinocchio's velocity order, shape ``(nv,)`` in [N m]
            (``None`` or zeros: no compensation; see ``WholeBodyGains.friction_comp_speed_radps``).
        limit_horizon_s: the joint-limit rows' horizon per actuated joint, shape ``(nv - 6,)`` in [s]
            (``None``: ``gains.limit_horizon_s`` for every joint).

    """

    def __init__(
        self,
        model: pin.Model,
        sole_frames: dict[str, str],
        torso_frame: str,
        torque_lower: np.ndarray,
        torque_upper: np.ndarray,
        leg_dofs: np.ndarray,
        mass_kg: float,
        friction: float = 1.0,
        joint_damping: np.ndarray | None = None,
        gains: WholeBodyGains | None = None,
        joint_range: np.ndarray | None = None,
        flywheel_inertia: np.ndarray | None = None,
        leg_capsules: dict[str, tuple[Capsule, ...]] | None = None,
        leg_yaw_dofs: np.ndarray | None = None,
        leg_geom_model: mujoco.MjModel | None = None,
        vertical_dofs: np.ndarray | None = None,
        joint_friction: np.ndarray | None = None,
        limit_horizon_s: np.ndarray | None = None,
    ) -> None:
        self.gains = gains or WholeBodyGains()
        friction_nm = None if joint_friction is None else np.asarray(joint_friction, dtype=float)[6:]
        #: dry friction of the actuated joints, shape ``(nv - 6,)`` in [N m]; ``None`` where there is none
        self.joint_friction = friction_nm if friction_nm is not None and friction_nm.any() else None
        frames = {"left": sole_frames["left"], "right": sole_frames["right"], "torso": torso_frame}
        g = self.gains
        exact = g.leg_clearance_exact and leg_geom_model is not None
        self.leg_clearance = (
            None
            if leg_capsules is None or g.leg_clearance_rows <= 0
            else LegClearance(
                model,
                leg_capsules,
                rows=g.leg_clearance_rows,
                min_distance_m=g.leg_clearance_m,
                horizon_s=g.swing_horizon_s,
                acc_max=g.swing_acc_max,
                geom_model=leg_geom_model if exact else None,
                # the stance leg's hip links only with exact geometry (their capsule covers are too coarse);
                # the lifted leg's never, although the stance thigh can reach them (see the module
                # docstring of leg_clearance: putting them in was screened and not adopted)
                lifted_min_depth=HIP_LINKS,
                stance_min_depth=0 if exact else HIP_LINKS,
            )
        )
        self.terms = TermsComputer(model, frames, joint_damping)
        self.builder = WholeBodyQpBuilder(
            model.nv,
            mass_kg,
            torque_lower,
            torque_upper,
            leg_dofs,
            friction,
            self.gains,
            joint_range,
            flywheel_inertia,
            leg_yaw_dofs=leg_yaw_dofs,
            vertical_dofs=vertical_dofs,
            limit_horizon_s=limit_horizon_s,
        )
        self.workspace = ProxQpWorkspace()
        self.nv = model.nv
        self.targets: WbcTargets | None = None
        self.last_tau = np.zeros(model.nv - 6)
        self.failures = 0
        self.solves = 0
        self.relaxed_solves = 0
        self.last_problem: WbcProblem | None = None
        self.last_solve_us = 0.0
        #: time of the last tick's Pinocchio terms / QP assembly, in [us]
        self.last_terms_us = 0.0
        self.last_build_us = 0.0

    def _solve_without_joint_limits(self, problem: WbcProblem, failed: WbcSolution) -> WbcSolution:
        """Re-solve ``problem`` with its joint-limit rows dropped (after ``failed``, a failed solve).

        Near a joint's range the row ``q + v T + qdd T^2 / 2 <= q_max`` can ask for more deceleration than
        the motors give: with the torque rows and the contacts the problem is then infeasible and every tick
        fails until the joint has stopped (the layer went limp for 80 ms at a time near the stress limit).
        Without those rows the torque limits and contacts stay hard and MuJoCo's own joint limits stop the
        joint; the tick counts in :attr:`relaxed_solves`.
        """
        na = self.nv - 6
        lower, upper = problem.l.copy(), problem.u.copy()
        lower[na : 2 * na] = -np.inf
        upper[na : 2 * na] = np.inf
        retry = self.workspace.solve(problem._replace(l=lower, u=upper))
        self.relaxed_solves += int(retry.ok)
        return retry._replace(solve_us=failed.solve_us + retry.solve_us)

    def _friction_compensation(self, v: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Return the joints' dry friction in the direction the plan moves them, shape ``(nv - 6,)`` in [N m].

        ``frictionloss tanh(v_plan / speed)``, ``v_plan = v + qdd horizon`` (``v``, ``qdd`` shape ``(nv,)``):
        smooth through zero, so a joint at rest gets none and the feed-forward does not chatter.
        """
        g = self.gains
        planned = v[6:] + qdd[6:] * g.friction_comp_horizon_s
        return self.joint_friction * np.tanh(planned / g.friction_comp_speed_radps)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Take the current posture, feet and torso as the references; forget the solver state."""
        terms = self.terms.compute(q, v)
        positions = dict(terms.frame_position)
        positions["com"] = terms.com_in_world.copy()
        self.targets = WbcTargets(np.array(q, dtype=float), dict(terms.frame_rotation), positions)
        self.workspace.reset()
        self.failures = 0
        self.solves = 0
        self.relaxed_solves = 0
        # the first fallback (before any good solve) is gravity compensation of the joints
        self.last_tau = np.clip(terms.h[6:], self.builder.torque_lower, self.builder.torque_upper)

    def step(
        self,
        q: np.ndarray,
        v: np.ndarray,
        contacts: tuple[FootContact, ...],
        command: BalanceCommand,
        angular_momentum: np.ndarray,
        swing_side: str | None,
    ) -> WbcOutput:
        """Torques for this tick (never NaN: a failed solve returns the last good torques, decayed)."""
        if self.targets is None:
            raise RuntimeError("WholeBodyLayer.step before reset")
        start = time.perf_counter()
        terms = self.terms.compute(q, v)
        built = time.perf_counter()
        problem, torque_map = self.builder.build(
            terms, v, q, contacts, command, self.targets, angular_momentum, swing_side
        )
        if swing_side is not None and self.leg_clearance is not None:
            rows = slice(problem.C.shape[0] - self.gains.leg_clearance_rows, None)  # the layout's last rows
            self.leg_clearance.write(self.terms.data, v, swing_side, problem.C[rows], problem.l[rows])
        self.last_terms_us = (built - start) * 1e6
        self.last_build_us = (time.perf_counter() - built) * 1e6
        self.last_problem = problem
        solution = self.workspace.solve(problem)
        if not solution.ok and self.gains.relax_joint_limits_on_failure:
            solution = self._solve_without_joint_limits(problem, solution)
        self.last_solve_us = solution.solve_us
        self.solves += 1
        p_total = (problem.H.shape[0] - self.nv) // 3
        if solution.ok:
            tau = torque_map.T @ solution.x
            tau += torque_map.t
            if self.joint_friction is not None:
                tau += self._friction_compensation(v, solution.x[: self.nv])
            ok = bool(np.isfinite(tau).all())
        else:
            ok = False
        if ok:
            np.maximum(tau, self.builder.torque_lower, out=tau)  # clip to the limits
            np.minimum(tau, self.builder.torque_upper, out=tau)
            self.last_tau = tau
            qdd = solution.x[: self.nv]
            forces = solution.x[self.nv :].reshape(p_total, 3) * self.gains.force_scale
            fallback = False
        else:
            self.failures += 1
            self.last_tau = self.last_tau * self.gains.fallback_decay
            tau = self.last_tau
            qdd = np.zeros(self.nv)
            forces = np.zeros((p_total, 3))
            fallback = True
            _LOG.debug("whole-body QP failed (%d so far); decayed fallback torques", self.failures)
        total_us = (time.perf_counter() - start) * 1e6
        return WbcOutput(
            tau.copy(), qdd, forces, ok, fallback, solution.solve_us, total_us, solution.iterations
        )
