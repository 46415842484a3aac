"""The flywheel the robot's joints make: its inertia and its lean, per axis, measured in a stance.

The reduced model's flywheel turns about the CoM with one inertia over its whole angle range. A real upper
body turns about its joints, and which joints turn it changes on the way:

1. **legs stage**: the stance legs' hinges (the stance hip above all) turn the pelvis with everything on it
   (trunk, arms, lifted leg), the waist held;
2. **waist stage**: once the legs stage's first joint to stop (the stance hip, usually) is at its range, the
   waist hinge turns the trunk and arms, that joint held (the other leg joints still hold the CoM).

Each stage is measured at a configuration (the scene's initial state) by the motion that turns the torso at
1 rad/s about the world axis while the stance feet stay still (6D) and the CoM does not move horizontally
(a pure flywheel action: the legs' other joints hold the CoM), every joint outside the stage held, the
smallest joint velocity that does so (least squares). Its **inertia** is the centroidal angular momentum of
that motion about the axis, in [kg m^2] (momentum per torso rate); its **range** is the torso angle, towards
each sign, until the first of its joints reaches its range less ``margin_rad`` (linearised at the
configuration).

A flywheel that stops at an angle ``theta`` under a torque ``tau`` absorbs at most ``H^2 = 2 tau sum_k I_k
theta_k`` of momentum: stages in sequence add their ``I theta`` (momentum-angle capacity). The
**equivalent flywheel** per axis is the one of the same capacity over the same total angle (capped at the
robot's angle cap): ``theta = min(cap, sum theta_k)``, ``I = sum I_k theta_k / theta`` (stages taken in
order, the last one cut at the cap). The reduced model has one inertia per axis: the sign of the smaller
capacity gives it; each sign keeps its own angle (:class:`~surena_sim.flywheel.FlywheelLimits`'
``angle_negative_rad``), so the other sign's capacity is ``I`` times its angle, at most its own.
On ``surena3`` standing on its right foot the legs stage gives about 14 kg m^2 over 0.48 rad towards the
lifted leg, the waist stage about 5 kg m^2 over 0.63 rad: the equivalent is 9.1 kg m^2 over 1.1 rad in
roll towards the lifted leg (1.4 rad the other way), where the trunk and arms' inertia about the whole-body
CoM (the paper's Table I quantity, ``"composite"``) is 10.5 kg m^2 and the joint ranges' sum 1.5 rad.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from surena_sim.flywheel import LeanMap
from surena_sim.robots.description import RobotDescription

_LOG = logging.getLogger(__name__)

AXES = ("roll", "pitch")
"""World x (roll) and world y (pitch), the reduced model's flywheel axes."""


@dataclass(frozen=True)
class FlywheelStage:
    """One stage of the upper body's turn about one world axis, towards one sign.

    Attributes:
        name: ``"legs"`` or ``"waist"``.
        axis: ``"roll"`` (world x) or ``"pitch"`` (world y).
        sign: ``+1`` or ``-1``: the torso turns that way about the axis.
        inertia_kgm2: centroidal angular momentum about the axis per torso rate, in [kg m^2].
        range_rad: torso angle the stage has before ``limiting_joint`` reaches its range, in [rad] (>= 0).
        limiting_joint: the joint that reaches its range first.

    """

    name: str
    axis: str
    sign: int
    inertia_kgm2: float
    range_rad: float
    limiting_joint: str


@dataclass(frozen=True)
class JointFlywheel:
    """The stages per axis and the equivalent flywheel (see the module docstring).

    Attributes:
        stages: per axis (``roll``, ``pitch``) its stages, both signs, each sign's in order.
        inertia_kgm2: equivalent inertia per axis ``(x, y)``, in [kg m^2]: the smaller capacity's sign.
        angle_rad: angle limit per axis ``(roll, pitch)`` towards the positive sign, in [rad].
        angle_negative_rad: the same towards the negative sign, in [rad].
        sign: per axis the sign (``+1`` / ``-1``) whose capacity set the inertia.

    """

    stages: dict[str, tuple[FlywheelStage, ...]]
    inertia_kgm2: tuple[float, float]
    angle_rad: tuple[float, float]
    angle_negative_rad: tuple[float, float]
    sign: tuple[int, int]

    def lean_map(self) -> LeanMap:
        """Return the :class:`~surena_sim.flywheel.LeanMap` of these stages (each sign's capacity used)."""
        lean: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
        equivalent: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
        for k, axis in enumerate(AXES):
            per_sign_x, per_sign_y = [], []
            for sign, limit in ((1, self.angle_rad[k]), (-1, self.angle_negative_rad[k])):
                chain = [s for s in self.stages[axis] if s.sign == sign]
                x, phi = [0.0], [0.0]
                for stage, used in zip(chain, _angles_used(chain, limit)[0], strict=True):
                    if used > 0.0:
                        x.append(x[-1] + used)
                        phi.append(phi[-1] + stage.inertia_kgm2 * used)
                per_sign_x.append(tuple(x))
                per_sign_y.append(tuple(limit * p / phi[-1] for p in phi))
            lean.append((per_sign_x[0], per_sign_x[1]))
            equivalent.append((per_sign_y[0], per_sign_y[1]))
        return LeanMap((lean[0], lean[1]), (equivalent[0], equivalent[1]))


def _angles_used(chain: list[FlywheelStage], cap_rad: float) -> tuple[list[float], float]:
    """Return the torso angle each stage of ``chain`` turns before their sum reaches ``cap_rad``.

    Returns ``(angles, left)`` in [rad]: the stages in order, each its range or what the cap leaves it, and
    the cap's remainder.
    """
    angles, left = [], cap_rad
    for stage in chain:
        used = min(stage.range_rad, left)
        angles.append(used)
        left -= used
    return angles, left


def _dof(model: mujoco.MjModel, joint: str) -> int:
    return int(model.joint(joint).dofadr[0])


def _stage_motion(
    model: mujoco.MjModel,
    free_dofs: list[int],
    constraint: np.ndarray,
    target: np.ndarray,
) -> np.ndarray | None:
    """Least-norm joint velocity (base free) meeting ``constraint v = target``; ``None`` if not met."""
    cols = list(range(6)) + free_dofs
    A = constraint[:, cols]
    # the base's six velocities carry no cost of their own: weight them lightly so the joints do the work
    # that only joints can do, and the base follows
    scale = np.ones(len(cols))
    scale[:6] = 10.0
    sol, *_ = np.linalg.lstsq(A * scale, target, rcond=None)
    x = sol * scale
    if np.linalg.norm(A @ x - target) > 1e-6 * max(1.0, float(np.linalg.norm(target))):
        return None
    v = np.zeros(model.nv)
    v[cols] = x
    return v


def measure_joint_flywheel(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    robot: RobotDescription,
    stance_sides: tuple[str, ...],
    angle_cap_rad: float | None = None,
    margin_rad: float = 0.05,
) -> JointFlywheel | None:
    """Measure the stages and the equivalent flywheel of ``robot`` at ``qpos`` on ``stance_sides``.

    Args:
        model: a MuJoCo model holding the robot (alone or in a scene).
        qpos: the configuration, shape ``(nq,)``.
        robot: the description (roles: legs, waist hinges, torso, root).
        stance_sides: the legs whose feet stay still.
        angle_cap_rad: cap on each axis's equivalent angle, in [rad] (``None``: the robot's).
        margin_rad: joints are counted as stopping this far inside their range, in [rad] (the whole-body
            layer's margin).

    Returns:
        The :class:`JointFlywheel`, or ``None`` when an axis has no stage that turns the torso (a robot
        whose legs and waist cannot lean it; the caller keeps the composite inertia).

    """
    cap = robot.flywheel_angle_cap_rad if angle_cap_rad is None else float(angle_cap_rad)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    nv = model.nv
    root = model.body(robot.root_body).id
    torso = model.body(robot.torso_body).id
    rows = []
    jacp, jacr = np.zeros((3, nv)), np.zeros((3, nv))
    for side in stance_sides:
        mujoco.mj_jacBody(model, data, jacp, jacr, model.body(robot.leg(side).foot_body).id)
        rows += [jacp.copy(), jacr.copy()]
    mujoco.mj_jacSubtreeCom(model, data, jacp, root)
    rows.append(jacp[:2].copy())
    mujoco.mj_jacBody(model, data, np.zeros((3, nv)), jacr, torso)
    rows.append(jacr.copy())
    constraint = np.vstack(rows)
    n_fixed = constraint.shape[0] - 3
    every_leg = [_dof(model, j) for side in stance_sides for j in robot.leg(side).joints]
    stages: dict[str, tuple[FlywheelStage, ...]] = {}
    equivalent_inertia: list[float] = []
    angle_positive: list[float] = []
    angle_negative: list[float] = []
    signs: list[int] = []
    for k, axis in enumerate(AXES):
        waist = robot.waist_roll if axis == "roll" else robot.waist_pitch
        target = np.zeros(constraint.shape[0])
        target[n_fixed + k] = 1.0
        found: list[FlywheelStage] = []
        best: tuple[float, float, int] | None = None
        per_sign: dict[int, float] = {}
        for sign in (1, -1):
            chain: list[FlywheelStage] = []
            legs = _stage(
                model, data, qpos, "legs", axis, sign, every_leg, constraint, target, root, margin_rad
            )
            if legs is not None:
                chain.append(legs)
            if waist:
                held = _dof(model, legs.limiting_joint) if legs is not None else None
                dofs = [_dof(model, waist)] + [d for d in every_leg if d != held]
                upper = _stage(
                    model, data, qpos, "waist", axis, sign, dofs, constraint, target, root, margin_rad
                )
                if upper is not None:
                    chain.append(upper)
            found += chain
            shares, left = _angles_used(chain, cap)
            capacity = 0.0
            for stage, used in zip(chain, shares, strict=True):
                capacity += stage.inertia_kgm2 * used
            angle = cap - left
            if angle <= 0.0:
                return None
            per_sign[sign] = angle
            if best is None or capacity < best[0]:
                best = (capacity, angle, sign)
        stages[axis] = tuple(found)
        equivalent_inertia.append(best[0] / best[1])
        angle_positive.append(per_sign[1])
        angle_negative.append(per_sign[-1])
        signs.append(best[2])
    return JointFlywheel(
        stages,
        (equivalent_inertia[0], equivalent_inertia[1]),
        (angle_positive[0], angle_positive[1]),
        (angle_negative[0], angle_negative[1]),
        (signs[0], signs[1]),
    )


def _stage(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    qpos: np.ndarray,
    name: str,
    axis: str,
    sign: int,
    dofs: list[int],
    constraint: np.ndarray,
    target: np.ndarray,
    root: int,
    margin_rad: float,
) -> FlywheelStage | None:
    """One stage: the motion over ``dofs``, its momentum per torso rate and its range towards ``sign``."""
    v = _stage_motion(model, dofs, constraint, target)
    if v is None:
        _LOG.debug("joint flywheel: the %s stage cannot turn the torso in %s", name, axis)
        return None
    data.qvel[:] = v
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    inertia = float(data.subtree_angmom[root][AXES.index(axis)])
    data.qvel[:] = 0.0
    if inertia <= 0.0:
        return None
    best, which = np.inf, ""
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or not model.jnt_limited[j]:
            continue
        rate = sign * float(v[model.jnt_dofadr[j]])
        if abs(rate) < 1e-6:
            continue
        q = float(qpos[model.jnt_qposadr[j]])
        lo, hi = model.jnt_range[j]
        room = (hi - margin_rad - q) if rate > 0 else (q - lo - margin_rad)
        span = max(room, 0.0) / abs(rate)
        if span < best:
            best, which = span, model.joint(j).name
    if not np.isfinite(best):
        return None
    return FlywheelStage(name, axis, sign, inertia, float(best), which)
