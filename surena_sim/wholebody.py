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
     polygon);
   - cost: the centroidal wrench from the balance command (the ground reaction force pointing from the CMP
     to the CoM with the CoM height held by a PD, and an angular-momentum rate equal to the commanded
     flywheel torque, ``Hdot_z`` damping the yaw momentum), the lifted foot held in place, the free rotations
     of a line / point stance foot held at their start, a tiny torso-upright task, posture regularisation,
     and a flywheel-consistency task: the torso's angular acceleration about x, y equal to ``Hdot_ref / I``
     plus a rate feedback towards ``H / I`` (``I`` the balance controller's flywheel inertia). Without it
     the QP makes the momentum mostly by pitching the torso about the hip, an effective inertia of ~5 kg m^2
     against the 11 of the reduced model, and the torso turns 2-3x faster than the controller plans; with it
     the pelvis, arms and lifted leg make up the rest (~9-10 kg m^2 measured);

   The centroidal wrench is written on the contact forces: with the floating-base rows as equalities, the
   wrench of ``f`` about the CoM equals ``Ag qdd + dAg v`` (centroidal dynamics without a push), so this is
   the momentum task ``Ag qdd + dAg v = [m cddot_des; Hdot_des]`` in a cheaper form (6 rows on ``f`` only).
3. solves it with ProxQP (:mod:`surena_sim.wholebody_qp`, one workspace per contact configuration,
   updated and warm-started each tick) and returns the torques; a failed solve falls back to the last good
   torques, decayed, and is counted.

Contacts (:class:`FootContact`, built each tick by the plant from the contact geometry): the floor's sole
corners (area, 6D); the strip where the sole overlaps a beam of real width (a thin area, 6D: a 2 cm box
beam resists roll, and a 5D line model with forces on its centre line left that moment unmodelled), a
true line (5D) for a beam narrower than a few millimetres; the rock's single point (3D), recomputed every
tick where the sphere meets the rolling sole.

Conventions: Pinocchio's free-flyer (base velocity in the base frame); Jacobians ``LOCAL_WORLD_ALIGNED``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from surena_sim.controller import BalanceCommand
from surena_sim.state import GRAVITY_MPS2
from surena_sim.wholebody_qp import ProxQpWorkspace, TorqueMap, WbcProblem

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
        yaw_momentum_kd: ``Hdot_z = -kd H_z``, in [1/s].
        w_swing: weight of the lifted-foot task, per [(m/s^2)^2].
        swing_kp, swing_kd: lifted-foot PD, in [1/s^2], [1/s].
        w_stance_rotation: weight of holding the free rotations of a line / point stance foot.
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
        posture_kp, posture_kd: posture PD towards the initial posture, in [1/s^2], [1/s].
        w_qdd_reg, w_force_reg: Tikhonov regularisation on accelerations and forces (per N^2).
        contact_kd: velocity damping on the stance-foot acceleration constraints, in [1/s].
        limit_margin_rad: joints are kept this far inside their range, in [rad].
        limit_horizon_s: the joint-limit rows bound ``qdd`` so that ``q + v T + qdd T^2 / 2`` stays in range.
        limit_qdd_max: largest acceleration a joint-limit row may demand, in [rad/s^2].
        friction_margin: the pyramid uses ``friction * friction_margin / sqrt(2)`` (inscribed in the cone).
        fz_max: upper bound on each point's normal force, in [N].
        fallback_decay: factor on the last good torques per failed tick.

    """

    force_scale: float = 100.0
    w_force_xy: float = 1.0
    w_force_z: float = 1.0
    w_torque_xy: float = 1.0
    w_torque_z: float = 0.1
    com_height_kp: float = 100.0
    com_height_kd: float = 20.0
    yaw_momentum_kd: float = 5.0
    w_swing: float = 1.0
    swing_kp: float = 400.0
    swing_kd: float = 40.0
    w_stance_rotation: float = 100.0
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
    posture_kp: float = 25.0
    posture_kd: float = 10.0
    w_qdd_reg: float = 1e-5
    w_force_reg: float = 1e-6
    contact_kd: float = 20.0
    limit_margin_rad: float = 0.05
    limit_horizon_s: float = 0.1
    limit_qdd_max: float = 500.0
    friction_margin: float = 0.9
    fz_max: float = 5000.0
    fallback_decay: float = 0.9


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


def _skew_into(out: np.ndarray, r: np.ndarray) -> None:
    """Write ``skew(r_i)`` for each row of ``r`` (shape ``(P, 3)``) into ``out`` (shape ``(P, 3, 3)``)."""
    out[:, 0, 1] = -r[:, 2]
    out[:, 0, 2] = r[:, 1]
    out[:, 1, 0] = r[:, 2]
    out[:, 1, 2] = -r[:, 0]
    out[:, 2, 0] = -r[:, 1]
    out[:, 2, 1] = r[:, 0]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors without ``np.cross``'s fixed overhead, shape ``(3,)``."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _orientation_error(rotation_ref: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Rotation vector (world axes) taking ``rotation`` to ``rotation_ref``, shape ``(3,)`` in [rad]."""
    return pin.log3(rotation_ref @ rotation.T)


class TermsComputer:
    """Computes :class:`DynamicsTerms` with one Pinocchio ``Data`` kept across ticks.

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
        self.damping = np.zeros(model.nv) if joint_damping is None else np.asarray(joint_damping, dtype=float)
        self._zero = np.zeros(model.nv)
        self._iu = np.triu_indices(model.nv, 1)

    def compute(self, q: np.ndarray, v: np.ndarray) -> DynamicsTerms:
        """Terms at configuration ``q`` (shape ``(nq,)``) and velocity ``v`` (shape ``(nv,)``)."""
        model, data = self.model, self.data
        M = pin.crba(model, data, q).copy()
        M[self._iu[1], self._iu[0]] = M[self._iu]
        h = pin.nonLinearEffects(model, data, q, v) + self.damping * v
        com = pin.centerOfMass(model, data, q, v).copy()
        vcom = data.vcom[0].copy()
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.updateFramePlacements(model, data)
        rot, pos, jac, drift, vel = {}, {}, {}, {}, {}
        for key, fid in self.frame_ids.items():
            placement = data.oMf[fid]
            rot[key] = placement.rotation.copy()
            pos[key] = placement.translation.copy()
            J = pin.getFrameJacobian(model, data, fid, _LWA)
            jac[key] = J
            acc = pin.getFrameClassicalAcceleration(model, data, fid, _LWA)
            drift[key] = np.concatenate([acc.linear, acc.angular])
            vel[key] = J @ v
        return DynamicsTerms(M, h, com, vcom, rot, pos, jac, drift, vel)


class _Layout:
    """Preallocated arrays for one contact configuration (sizes fixed while it holds)."""

    def __init__(
        self,
        nv: int,
        contacts: tuple[FootContact, ...],
        force_scale: float,
        friction: float,
        margin: float,
        fz_max: float,
    ):
        self.nv = nv
        self.na = nv - 6
        self.counts = [len(c.points_in_world) for c in contacts]
        self.p_total = int(sum(self.counts))
        self.n = nv + 3 * self.p_total
        self.rows = [6 if c.kind == "area" else 5 if c.kind == "line" else 3 for c in contacts]
        self.n_eq = 6 + sum(self.rows)
        self.n_in = 2 * self.na + 5 * self.p_total
        self.A = np.zeros((self.n_eq, self.n))
        self.b = np.zeros(self.n_eq)
        self.C = np.zeros((self.n_in, self.n))
        self.l = np.full(self.n_in, -np.inf)
        self.u = np.full(self.n_in, np.inf)
        # friction pyramid (world z normal) and normal-force bounds: constant rows on the force block
        mu = friction * margin / np.sqrt(2.0)
        pyramid = np.array(
            [[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu], [0.0, 0.0, 1.0]]
        )
        p = self.p_total
        block = np.kron(np.eye(p), pyramid) * force_scale
        self.C[self.na : 2 * self.na, 6:nv] = np.eye(self.na)
        self.C[2 * self.na :, nv:] = block
        lower = np.tile([-np.inf, -np.inf, -np.inf, -np.inf, 0.0], p)
        upper = np.tile([0.0, 0.0, 0.0, 0.0, fz_max], p)
        self.l[2 * self.na :] = lower
        self.u[2 * self.na :] = upper
        self.H = np.zeros((self.n, self.n))
        self.g = np.zeros(self.n)
        self.skew = np.zeros((max(p, 1), 3, 3))
        self.wrench = np.zeros((6, 3 * p))
        self.wrench[0:3, :] = np.tile(np.eye(3), p)
        self.G = np.zeros((nv, 3 * p))
        self.foot_wrench = []
        for count in self.counts:
            wf = np.zeros((6, 3 * count))
            wf[0:3, :] = np.tile(np.eye(3), count)
            self.foot_wrench.append(wf)


class WholeBodyQpBuilder:
    """Builds :class:`WbcProblem` from the terms, the contacts and the balance command (no solving here).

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
    ) -> None:
        self.nv = nv
        self.flywheel_inertia = (
            None if flywheel_inertia is None else np.asarray(flywheel_inertia, dtype=float)
        )
        na = nv - 6
        if joint_range is None:
            joint_range = np.tile([-1e3, 1e3], (na, 1))
        rng = np.asarray(joint_range, dtype=float)
        self.q_lower = rng[:, 0] + gains.limit_margin_rad
        self.q_upper = rng[:, 1] - gains.limit_margin_rad
        self.mass = float(mass_kg)
        self.torque_lower = np.asarray(torque_lower, dtype=float)
        self.torque_upper = np.asarray(torque_upper, dtype=float)
        self.friction = float(friction)
        self.gains = gains
        posture_w = np.where(np.asarray(leg_dofs, dtype=bool), gains.w_posture_legs, gains.w_posture_upper)
        self.posture_weight = posture_w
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

    def layout(self, contacts: tuple[FootContact, ...]) -> _Layout:
        """Return the preallocated layout of a contact configuration (created on first use)."""
        key = tuple((c.side, c.kind, len(c.points_in_world)) for c in contacts)
        layout = self._layouts.get(key)
        if layout is None:
            g = self.gains
            layout = _Layout(self.nv, contacts, g.force_scale, self.friction, g.friction_margin, g.fz_max)
            self._layouts[key] = layout
        return layout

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
        lay = self.layout(contacts)
        A, b, C, H, gvec = lay.A, lay.b, lay.C, lay.H, lay.g
        na = lay.na
        com = terms.com_in_world
        points = np.concatenate([c.points_in_world for c in contacts], axis=0)  # (P, 3)

        # ---- contact map G (nv, 3P) and the stance-foot acceleration rows, one pass per foot
        # G_foot = J^T W_foot with W_foot = [I I ..; skew(r_1) skew(r_2) ..], the point forces' wrench
        A[:6, :nv] = terms.M[:6]
        b[:6] = -terms.h[:6]
        G = lay.G
        kd = g.contact_kd
        row = 6
        start = 0
        for c, count, k, Wf in zip(contacts, lay.counts, lay.rows, lay.foot_wrench, strict=True):
            side = c.side
            J = terms.frame_jacobian[side]
            origin = terms.frame_position[side]
            sk = lay.skew[:count]
            _skew_into(sk, c.points_in_world - origin)
            Wf[3:6].reshape(3, count, 3)[:] = sk.transpose(1, 0, 2)
            G[:, 3 * start : 3 * (start + count)] = J.T @ Wf
            start += count
            drift = terms.frame_drift[side]
            vel = terms.frame_velocity[side]
            w = vel[3:]
            r = c.points_in_world.mean(axis=0) - origin
            A[row : row + 3, :nv] = J[:3] - _skew(r) @ J[3:]
            wr = _cross(w, r)
            b[row : row + 3] = -(drift[:3] + _cross(drift[3:], r) + _cross(w, wr)) - kd * (vel[:3] + wr)
            if c.kind == "area":
                A[row + 3 : row + 6, :nv] = J[3:]
                b[row + 3 : row + 6] = -drift[3:] - kd * w
            elif c.kind == "line":
                basis = _complement(c.free_axis_in_world)  # (2, 3)
                A[row + 3 : row + 5, :nv] = basis @ J[3:]
                b[row + 3 : row + 5] = basis @ (-drift[3:] - kd * w)
            row += k
        A[:6, nv:] = -fs * G[:6]

        # ---- inequalities: torques tau = M_j qdd + h_j - G_j f in [lower, upper]
        C[:na, :nv] = terms.M[6:]
        C[:na, nv:] = -fs * G[6:]
        lay.l[:na] = self.torque_lower - terms.h[6:]
        lay.u[:na] = self.torque_upper - terms.h[6:]
        # joint limits: q + v T + qdd T^2 / 2 inside the range (bounded demand, lower <= upper always)
        T = g.limit_horizon_s
        pred = q[7:] + v[6:] * T
        scale = 2.0 / (T * T)
        lo = np.clip((self.q_lower - pred) * scale, -g.limit_qdd_max, g.limit_qdd_max)
        hi = np.clip((self.q_upper - pred) * scale, -g.limit_qdd_max, g.limit_qdd_max)
        lay.l[na : 2 * na] = np.minimum(lo, hi)
        lay.u[na : 2 * na] = np.maximum(hi, lo)

        # ---- cost on the forces: centroidal wrench
        fz_des = self.mass * (
            GRAVITY_MPS2
            + g.com_height_kp * (targets.frame_position["com"][2] - com[2])
            - g.com_height_kd * terms.com_velocity_in_world[2]
        )
        fz_des = max(fz_des, 0.1 * self.mass * GRAVITY_MPS2)
        torque = np.asarray(command.flywheel_torque_ref, dtype=float)
        cop = np.asarray(command.cop_ref_in_world, dtype=float)
        cmp = np.array([cop[0] + torque[1] / fz_des, cop[1] - torque[0] / fz_des])
        ground_z = float(points[:, 2].mean())
        height = max(com[2] - ground_z, 0.1)
        f_des = np.array([fz_des * (com[0] - cmp[0]) / height, fz_des * (com[1] - cmp[1]) / height, fz_des])
        hdot_des = np.array([torque[0], torque[1], -g.yaw_momentum_kd * float(angular_momentum[2])])
        W = lay.wrench
        sk = lay.skew[: lay.p_total]
        _skew_into(sk, points - com)
        W[3:6, :] = sk.transpose(1, 0, 2).reshape(3, 3 * lay.p_total)
        target = np.concatenate([f_des, hdot_des])
        WtD = W.T * self._wrench_weight_scaled  # (3P, 6): fs * W^T diag(w)
        Hff = WtD @ W
        Hff *= fs
        Hff.flat[:: 3 * lay.p_total + 1] += g.w_force_reg * fs * fs
        H[nv:, nv:] = Hff
        gvec[nv:] = -WtD @ target
        # the acceleration / force cross blocks stay zero (set at layout creation)

        # ---- cost on the accelerations: stacked task rows (J qdd = a_des - drift) and a diagonal
        task_rows, task_targets, task_weights = [], [], []
        if swing_side is not None:
            J = terms.frame_jacobian[swing_side]
            vel = terms.frame_velocity[swing_side]
            e_pos = targets.frame_position[swing_side] - terms.frame_position[swing_side]
            e_rot = _orientation_error(targets.frame_rotation[swing_side], terms.frame_rotation[swing_side])
            a_des = g.swing_kp * np.concatenate([e_pos, e_rot]) - g.swing_kd * vel
            task_rows.append(J)
            task_targets.append(a_des - terms.frame_drift[swing_side])
            task_weights.append(np.full(6, g.w_swing))
        for c in contacts:
            if c.kind == "area":
                continue
            J = terms.frame_jacobian[c.side][3:]
            drift = terms.frame_drift[c.side][3:]
            w = terms.frame_velocity[c.side][3:]
            e_rot = _orientation_error(targets.frame_rotation[c.side], terms.frame_rotation[c.side])
            a_des = g.stance_rotation_kp * e_rot - g.stance_rotation_kd * w - drift
            if c.kind == "line":
                axis = np.asarray(c.free_axis_in_world, dtype=float)[None, :]
                task_rows.append(axis @ J)
                task_targets.append(axis @ a_des)
                task_weights.append(np.array([g.w_stance_rotation]))
            else:
                task_rows.append(J)
                task_targets.append(a_des)
                task_weights.append(np.full(3, g.w_stance_rotation))
        J = terms.frame_jacobian["torso"][3:]
        w_torso = terms.frame_velocity["torso"][3:]
        e_rot = _orientation_error(targets.frame_rotation["torso"], terms.frame_rotation["torso"])
        a_des = g.torso_kp * e_rot - g.torso_kd * w_torso
        task_rows.append(J)
        task_targets.append(a_des - terms.frame_drift["torso"][3:])
        task_weights.append(np.array([g.w_torso_tilt, g.w_torso_tilt, g.w_torso_yaw]))
        if self.flywheel_inertia is not None and g.w_flywheel > 0.0:
            # the torso turns like the reduced model's flywheel: omega_xy -> H_xy / I, alpha = Hdot / I
            inertia = self.flywheel_inertia
            h_xy = np.asarray(angular_momentum, dtype=float)[:2]
            a_fly = torque / inertia + g.flywheel_rate_kd * (h_xy / inertia - w_torso[:2])
            task_rows.append(J[:2])
            task_targets.append(a_fly - terms.frame_drift["torso"][3:5])
            task_weights.append(np.full(2, g.w_flywheel))
        Jt = np.concatenate(task_rows, axis=0)
        bt = np.concatenate(task_targets)
        wt = np.concatenate(task_weights)
        JtD = Jt.T * wt
        H[:nv, :nv] = JtD @ Jt
        Hqq = H[:nv, :nv]
        gvec[:nv] = -JtD @ bt
        # posture: qdd_j = kp (q0 - q) - kd v_j, diagonal
        q_err = targets.posture[7:] - q[7:]
        post_des = g.posture_kp * q_err - g.posture_kd * v[6:]
        Hqq.flat[(nv + 1) * 6 :: nv + 1] += self.posture_weight
        gvec[6:nv] -= self.posture_weight * post_des
        Hqq.flat[:: nv + 1] += g.w_qdd_reg

        T = C[:na]
        torque_map = TorqueMap(T, terms.h[6:])
        return WbcProblem(H, gvec, A, b, C, lay.l, lay.u), torque_map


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
    ) -> None:
        self.gains = gains or WholeBodyGains()
        frames = {"left": sole_frames["left"], "right": sole_frames["right"], "torso": torso_frame}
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
        )
        self.workspace = ProxQpWorkspace()
        self.nv = model.nv
        self.targets: WbcTargets | None = None
        self.last_tau = np.zeros(model.nv - 6)
        self.failures = 0
        self.solves = 0
        self.last_problem: WbcProblem | None = None
        self.last_solve_us = 0.0

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Take the current posture, feet and torso as the references; forget the solver state."""
        terms = self.terms.compute(q, v)
        positions = dict(terms.frame_position)
        positions["com"] = terms.com_in_world.copy()
        self.targets = WbcTargets(np.array(q, dtype=float), dict(terms.frame_rotation), positions)
        self.workspace.reset()
        self.failures = 0
        self.solves = 0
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
        problem, torque_map = self.builder.build(
            terms, v, q, contacts, command, self.targets, angular_momentum, swing_side
        )
        self.last_problem = problem
        solution = self.workspace.solve(problem)
        self.last_solve_us = solution.solve_us
        self.solves += 1
        p_total = sum(len(c.points_in_world) for c in contacts)
        if solution.ok:
            tau = torque_map.T @ solution.x + torque_map.t
            ok = bool(np.all(np.isfinite(tau)))
        else:
            ok = False
        if ok:
            tau = np.clip(tau, self.builder.torque_lower, self.builder.torque_upper)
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
