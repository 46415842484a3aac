"""Scenes: the robot, a terrain and a stance, composed in memory with MjSpec (no files written).

``build_scene(terrain, support, robot=...)`` loads the robot's MJCF (a
:class:`~surena_sim.robots.description.RobotDescription`, default ``surena3``) and
``models/terrain/<terrain>.xml``, attaches
the terrain to the robot's world (terrain names get the prefix ``terrain/``), sets the friction and the
timestep, and computes the initial state:

- ``both`` (floor only): the robot's standing keyframe, both soles flat on the floor.
- ``left`` / ``right``: the other leg lifted (hip and knee bent, foot kept flat) so its sole is
  ``SWING_CLEARANCE_M`` above the stance sole (a little less, ~0.118 m, after the lean); both legs leaned
  (hip roll / ankle roll, hip pitch / ankle pitch, pelvis upright, soles flat; signs from the joint axes)
  until the whole-body CoM is
  above the stance sole centre; then the robot is translated so the stance sole centre sits above the
  support: on the floor where it was in ``stand``, on the lumber above the beam's centre line, on the rock
  above its apex.
- Contact settling: the stance sole(s) are lowered by the static contact penetration, found by a
  root search on the vertical base force of ``mj_inverse`` at zero velocity and acceleration, so the
  contact forces carry the weight and the robot starts at rest (no penetration transient). The joint
  torques of that static equilibrium (``Scene.initial_ctrl``, also from ``mj_inverse``) hold the posture.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from surena_sim.errors import ModelError
from surena_sim.robots.description import SIDES, RobotDescription
from surena_sim.support import SupportPolygon
from surena_sim.terrains import Terrain, get_terrain

log = logging.getLogger(__name__)

TERRAIN_PREFIX = "terrain/"
SWING_CLEARANCE_M = 0.12


@dataclass(frozen=True)
class Scene:
    """A compiled scene and its initial state.

    Attributes:
        model: the compiled robot + terrain model.
        robot_model: the robot alone (compiled from its MJCF), for parameters in the standing keyframe.
        initial_qpos: initial generalized positions, shape ``(nq,)``.
        initial_qvel: initial generalized velocities (zero), shape ``(nv,)``.
        initial_ctrl: joint torques of the initial static equilibrium, shape ``(nu,)`` in [N m].
        terrain: ``"floor"``, ``"lumber"`` or ``"rock"``.
        support: ``"both"``, ``"left"`` or ``"right"``.
        stance_sides: the sides whose soles carry the robot, e.g. ``("left", "right")``.
        swing_sides: the other sides (lifted feet).
        friction: sole / terrain sliding friction coefficient.
        support_height_m: height of the stance support's top (0 floor, beam top, rock apex), in [m].
        support_geom_id: geom the stance sole(s) stand on (floor plane, beam box or rock sphere).
        support_collision_geom_id: the geom the soles collide with there (``support_geom_id``, or its
            collision twin: the beam's mesh).
        terrain_geom_ids: every terrain geom.
        robot_geom_ids: every robot geom.
        sole_geom_ids, foot_body_ids, sole_site_ids, ankle_site_ids: per side ``"left"`` / ``"right"``.
        ankle_force_adr, ankle_torque_adr: per side, index of the 3 values of the ankle force / torque
            sensor in ``data.sensordata``.
        root_body_id, torso_body_id: pelvis and torso bodies.
        robot: the robot description (roles and MJCF).

    """

    model: mujoco.MjModel
    robot_model: mujoco.MjModel
    initial_qpos: np.ndarray
    initial_qvel: np.ndarray
    initial_ctrl: np.ndarray
    terrain: str
    support: str
    stance_sides: tuple[str, ...]
    swing_sides: tuple[str, ...]
    friction: float
    support_height_m: float
    support_geom_id: int
    terrain_geom_ids: tuple[int, ...]
    robot_geom_ids: tuple[int, ...]
    sole_geom_ids: dict[str, int] = field(default_factory=dict)
    foot_body_ids: dict[str, int] = field(default_factory=dict)
    sole_site_ids: dict[str, int] = field(default_factory=dict)
    ankle_site_ids: dict[str, int] = field(default_factory=dict)
    ankle_force_adr: dict[str, int] = field(default_factory=dict)
    ankle_torque_adr: dict[str, int] = field(default_factory=dict)
    root_body_id: int = 1
    torso_body_id: int = -1
    robot: RobotDescription | None = None
    support_collision_geom_id: int = -1

    @property
    def support_geom_type(self) -> int:
        """MuJoCo geom type (``mjtGeom``) of the support geom."""
        return int(self.model.geom_type[self.support_geom_id])

    def make_data(self) -> mujoco.MjData:
        """Make a fresh MjData at the initial state (``initial_ctrl`` applied), after ``mj_forward``."""
        data = mujoco.MjData(self.model)
        self.reset_data(data)
        return data

    def reset_data(self, data: mujoco.MjData) -> None:
        """Put ``data`` back at the initial state and run ``mj_forward``."""
        mujoco.mj_resetData(self.model, data)
        data.qpos[:] = self.initial_qpos
        data.qvel[:] = self.initial_qvel
        data.ctrl[:] = self.initial_ctrl
        mujoco.mj_forward(self.model, data)


def valid_supports(terrain: str) -> tuple[str, ...]:
    """Return the supports a terrain allows (raises ModelError for an unknown terrain)."""
    return get_terrain(terrain).supports


def build_scene(
    terrain: str,
    support: str,
    friction: float = 1.0,
    timestep: float = 0.001,
    robot: RobotDescription | None = None,
) -> Scene:
    """Compose robot + terrain + stance in memory.

    Args:
        terrain: ``"floor"``, ``"lumber"`` or ``"rock"``.
        support: ``"both"`` (floor only), ``"left"`` or ``"right"``.
        friction: sliding friction coefficient of the soles and the terrain (> 0).
        timestep: simulation timestep, in [s] (> 0, at most 0.002).
        robot: the robot (default ``surena3``).

    Returns:
        The compiled Scene with its initial state.

    """
    supports = valid_supports(terrain)
    if support not in supports:
        raise ModelError(f"support {support!r} is not valid on {terrain!r}; valid: {', '.join(supports)}")
    if not friction > 0.0:
        raise ModelError(f"friction must be > 0, got {friction}")
    if not 0.0 < timestep <= 0.002:
        raise ModelError(f"timestep must be in (0, 0.002] s, got {timestep}")

    if robot is None:
        from surena_sim.robot import default_robot

        robot = default_robot()
    terrain_path = get_terrain(terrain).model_path()
    for p in (robot.mjcf_path, terrain_path):
        if not p.is_file():
            raise ModelError(f"model file not found: {p}")
    spec = robot.mujoco_spec()
    robot_model = spec.compile()
    terrain_spec = mujoco.MjSpec.from_file(str(terrain_path))
    spec.attach(terrain_spec, frame=spec.worldbody.add_frame(), prefix=TERRAIN_PREFIX)
    spec.option.timestep = timestep
    for side in SIDES:
        spec.geom(robot.leg(side).sole_geom).friction[0] = friction
    for g in spec.geoms:
        if g.name.startswith(TERRAIN_PREFIX):
            g.friction[0] = friction
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(f"scene {terrain}/{support} does not compile: {exc}") from exc

    stance = ("left", "right") if support == "both" else (support,)
    swing = tuple(s for s in SIDES if s not in stance)
    kind = get_terrain(terrain)
    support_geom_id = model.geom(TERRAIN_PREFIX + kind.support_geom).id
    support_height = kind.support_top(model, support_geom_id)

    ids = _ids(model, robot)
    qpos = _stance_qpos(model, robot, kind, stance, swing, support_height, support_geom_id)
    qpos, ctrl = _settle_contact(model, qpos)

    scene = Scene(
        model=model,
        robot_model=robot_model,
        initial_qpos=qpos,
        initial_qvel=np.zeros(model.nv),
        initial_ctrl=ctrl,
        terrain=terrain,
        support=support,
        stance_sides=stance,
        swing_sides=swing,
        friction=float(friction),
        support_height_m=support_height,
        support_geom_id=support_geom_id,
        support_collision_geom_id=model.geom(TERRAIN_PREFIX + kind.collision_geom).id,
        robot=robot,
        **ids,
    )
    _check_initial_contacts(scene)
    return scene


def _ids(model: mujoco.MjModel, robot: RobotDescription) -> dict:
    terrain_geoms = tuple(g for g in range(model.ngeom) if model.geom(g).name.startswith(TERRAIN_PREFIX))
    robot_geoms = tuple(g for g in range(model.ngeom) if model.geom_bodyid[g] != 0)

    def sensor_adr(name: str) -> int:
        return int(model.sensor_adr[model.sensor(name).id])

    return dict(
        terrain_geom_ids=terrain_geoms,
        robot_geom_ids=robot_geoms,
        sole_geom_ids={s: model.geom(robot.leg(s).sole_geom).id for s in SIDES},
        foot_body_ids={s: model.body(robot.leg(s).foot_body).id for s in SIDES},
        sole_site_ids={s: model.site(robot.leg(s).sole_site).id for s in SIDES},
        ankle_site_ids={s: model.site(robot.leg(s).ankle_site).id for s in SIDES},
        ankle_force_adr={s: sensor_adr(robot.leg(s).ankle_force_sensor) for s in SIDES},
        ankle_torque_adr={s: sensor_adr(robot.leg(s).ankle_torque_sensor) for s in SIDES},
        root_body_id=model.body(robot.root_body).id,
        torso_body_id=model.body(robot.torso_body).id,
    )


def _jadr(model: mujoco.MjModel, name: str) -> int:
    return int(model.joint(name).qposadr[0])


def _stance_qpos(
    model: mujoco.MjModel,
    robot: RobotDescription,
    kind: Terrain,
    stance: tuple[str, ...],
    swing: tuple[str, ...],
    support_height: float,
    support_geom: int,
) -> np.ndarray:
    """Compute the initial configuration, stance sole(s) touching the support top (no penetration yet)."""
    data = mujoco.MjData(model)
    key = model.key(robot.stand_key).id
    qpos = model.key_qpos[key].copy()

    def kin(q: np.ndarray) -> None:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)

    if swing:
        (st,), (sw,) = stance, swing
        stand_sole = None
        kin(qpos)
        stand_sole = data.site(robot.leg(st).sole_site).xpos.copy()
        qpos = _lift_swing_leg(model, robot, data, qpos, st, sw)

        # Lean both legs (pelvis upright, soles flat) until the CoM is above the stance sole centre.
        # per leg (hip roll, ankle roll, hip pitch, ankle pitch): qpos address and the sign of its axis along
        # world x (roll) / y (pitch) in the keyframe, so a positive lean turns the same way on any robot
        kin(qpos)
        lean_joints = []
        for side in SIDES:
            leg = robot.leg(side)
            for name, axis, sign in (
                (leg.hip_roll, 0, 1.0),
                (leg.ankle_roll, 0, -1.0),
                (leg.hip_pitch, 1, 1.0),
                (leg.ankle_pitch, 1, -1.0),
            ):
                if name:
                    lean_joints.append((_jadr(model, name), axis, sign * _axis_sign(model, data, name, axis)))

        def lean(q: np.ndarray, roll: float, pitch: float) -> np.ndarray:
            q = q.copy()
            for adr, axis, sign in lean_joints:
                q[adr] += sign * (roll if axis == 0 else pitch)
            return q

        def com_error(q: np.ndarray) -> np.ndarray:
            kin(q)
            return data.subtree_com[1][:2] - data.site(robot.leg(st).sole_site).xpos[:2]

        def solve_lean(q0: np.ndarray) -> np.ndarray:
            x = np.zeros(2)
            for _ in range(20):
                err = com_error(lean(q0, *x))
                if np.linalg.norm(err) < 1e-10:
                    break
                J = np.empty((2, 2))
                for k in range(2):
                    dx = np.zeros(2)
                    dx[k] = 1e-6
                    J[:, k] = (com_error(lean(q0, *(x + dx))) - err) / 1e-6
                x -= np.linalg.solve(J, err)
            else:
                raise ModelError(
                    f"could not put the CoM above the {st} sole (residual {np.linalg.norm(err):.2e} m)"
                )
            return lean(q0, *x)

        # a robot whose hip and ankle axes are not parallel tilts the sole in the lean: level it with the
        # stance ankle, lean again (a robot with parallel axes, surena3, needs no pass of this)
        qpos = solve_lean(qpos)
        for _ in range(5):
            leveled = _level_sole(model, data, robot, qpos, st)
            if leveled is None:
                break
            qpos = solve_lean(leveled)
        target_xy = kind.stance_target_xy(model, support_geom, stand_sole[:2])
    else:
        kin(qpos)
        target_xy = np.mean([data.site(robot.leg(s).sole_site).xpos[:2] for s in stance], axis=0)

    kin(qpos)
    sole = np.mean([data.site(robot.leg(s).sole_site).xpos for s in stance], axis=0)
    qpos[0:2] += target_xy - sole[:2]
    qpos[2] += support_height - sole[2]
    return qpos


VERTICAL_HINGE_MAX_DEG = 25.0
"""A hinge whose axis is within this angle of the vertical counts as one about the vertical, in [deg]."""


def leg_yaw_joint(model: mujoco.MjModel, data: mujoco.MjData, joints: tuple[str, ...]) -> str | None:
    """Return the hinge of ``joints`` most nearly vertical at ``data`` (a leg's hip yaw), if any is vertical.

    Vertical: one of :func:`vertical_hinges`; ``None`` when none is. ``data`` must hold a pose after
    ``mj_kinematics`` (its ``xaxis`` are the joints' world axes). The stance builder turns a sole with it;
    the whole-body layer gives it its own posture weight.
    """
    vertical = set(vertical_hinges(model, data))
    return max(
        (name for name in joints if name in vertical),
        key=lambda name: abs(float(data.xaxis[model.joint(name).id][2])),
        default=None,
    )


def vertical_hinges(
    model: mujoco.MjModel, data: mujoco.MjData, max_angle_deg: float = VERTICAL_HINGE_MAX_DEG
) -> tuple[str, ...]:
    """Return every hinge of the model whose axis is within ``max_angle_deg`` of the vertical at ``data``.

    ``data`` must hold a pose after ``mj_kinematics``. On SURENA in its standing keyframe: the hip yaws,
    the waist yaw and the shoulder yaws (the arms hang down). The whole-body layer weights their posture
    more once the torso leans far (``WholeBodyGains.w_posture_vertical_lean``).
    """
    cos_max = math.cos(math.radians(max_angle_deg))
    return tuple(
        model.joint(j).name
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and abs(float(data.xaxis[j][2])) > cos_max
    )


def _level_sole(
    model: mujoco.MjModel, data: mujoco.MjData, robot: RobotDescription, qpos: np.ndarray, side: str
) -> np.ndarray | None:
    """Level ``side``'s sole with its ankle, and point it along world x with its hip yaw; ``None`` if it is.

    The ankle turns in pitch (and roll if it has one) until the sole is level, the hip yaw (the leg's most
    vertical hinge) until the sole's x axis lies along world x, the beam's axis: a robot whose hip axes are
    not parallel (the Menagerie G1) turns its foot by a few hundredths of a radian about z in the lean.
    """
    leg = robot.leg(side)
    site = model.site(leg.sole_site).id
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    yaw = leg_yaw_joint(model, data, leg.joints)
    adrs = [_jadr(model, j) for j in (leg.ankle_pitch, leg.ankle_roll, yaw) if j]

    def tilt(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        rot = data.site_xmat[site].reshape(3, 3)
        # the sole normal's x, y and the sole's x axis's y, in the world
        return np.array([rot[0, 2], rot[1, 2], rot[1, 0]]) if yaw else rot[:2, 2].copy()

    q = qpos.copy()
    err = tilt(q)
    if np.linalg.norm(err) < 1e-9:
        return None
    for _ in range(20):
        J = np.empty((len(err), len(adrs)))
        for k, adr in enumerate(adrs):
            dq = q.copy()
            dq[adr] += 1e-6
            J[:, k] = (tilt(dq) - err) / 1e-6
        step = np.linalg.lstsq(J, -err, rcond=None)[0]
        for k, adr in enumerate(adrs):
            q[adr] += step[k]
        err = tilt(q)
        if np.linalg.norm(err) < 1e-10:
            break
    if np.linalg.norm(err[:2]) > 1e-6:
        why = "" if leg.ankle_roll else " (its leg has no ankle roll)"
        raise ModelError(
            f"robot {robot.name}: cannot stand on the {side} foot with the sole flat and the pelvis"
            f" upright{why}"
        )
    return q


def _axis_sign(model: mujoco.MjModel, data: mujoco.MjData, joint: str, axis: int) -> float:
    """Sign (+1 / -1) of a hinge's axis along world axis ``axis`` at ``data`` (kinematics computed)."""
    return 1.0 if data.xaxis[model.joint(joint).id][axis] >= 0.0 else -1.0


def _lift_swing_leg(
    model: mujoco.MjModel, robot: RobotDescription, data: mujoco.MjData, qpos: np.ndarray, st: str, sw: str
) -> np.ndarray:
    """Bend the swing leg's hip, knee and ankle (foot kept flat) until its sole clears the stance sole."""
    leg = robot.leg(sw)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    # in the world: the knee turns +2e about +y (the shank back), hip and ankle -e each (the thigh forward,
    # the foot flat); in joint angles, divided by the sign of each axis along world y
    hip_s, knee_s, ankle_s = (
        _axis_sign(model, data, j, 1) for j in (leg.hip_pitch, leg.knee, leg.ankle_pitch)
    )
    hip, knee, ankle = (_jadr(model, j) for j in (leg.hip_pitch, leg.knee, leg.ankle_pitch))
    base = qpos.copy()
    sole_sw, sole_st = robot.leg(sw).sole_site, robot.leg(st).sole_site

    def bent(extra: float) -> np.ndarray:
        q = base.copy()
        q[hip] -= hip_s * extra
        q[knee] += knee_s * 2.0 * extra
        q[ankle] -= ankle_s * extra
        return q

    def rise(extra: float) -> float:
        data.qpos[:] = bent(extra)
        mujoco.mj_kinematics(model, data)
        return float(data.site(sole_sw).xpos[2] - data.site(sole_st).xpos[2])

    lo, hi = 0.0, 1.0
    if rise(hi) < SWING_CLEARANCE_M:
        raise ModelError("swing leg cannot reach the clearance")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rise(mid) < SWING_CLEARANCE_M else (lo, mid)
    return bent(hi)


def _settle_contact(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower the robot by the static contact penetration; return the qpos and the holding joint torques.

    The soft contact's force at zero velocity grows with penetration. ``mj_inverse`` with qvel = qacc = 0
    gives the generalized force needed for equilibrium; its vertical base component (no actuator there) must
    vanish. Bisection on the height offset finds it; the hinge components are the joint torques.
    """
    data = mujoco.MjData(model)
    data.qvel[:] = 0.0
    data.qacc[:] = 0.0

    def residual(dz: float) -> float:
        data.qpos[:] = qpos
        data.qpos[2] -= dz
        data.qacc[:] = 0.0
        mujoco.mj_inverse(model, data)
        return float(data.qfrc_inverse[2])

    lo, hi = 0.0, 0.02
    if residual(lo) <= 0.0 or residual(hi) >= 0.0:
        raise ModelError("contact settling failed: no equilibrium penetration within 2 cm")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if residual(mid) > 0.0 else (lo, mid)
    dz = 0.5 * (lo + hi)
    residual(dz)
    out = qpos.copy()
    out[2] -= dz
    ctrl = np.zeros(model.nu)
    for a in range(model.nu):
        dof = model.jnt_dofadr[model.actuator_trnid[a, 0]]
        ctrl[a] = data.qfrc_inverse[dof] / model.actuator_gear[a, 0]
    log.debug("contact penetration %.3f mm, base residual %s", dz * 1e3, data.qfrc_inverse[:6])
    return out, ctrl


def _check_initial_contacts(scene: Scene) -> None:
    """Raise ModelError if, at the initial state, anything but a stance sole touches the terrain."""
    data = scene.make_data()
    soles = {scene.sole_geom_ids[s] for s in scene.stance_sides}
    terrain = set(scene.terrain_geom_ids)
    touching = set()
    for i in range(data.ncon):
        c = data.contact[i]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        robot_geom = g1 if g2 in terrain else g2 if g1 in terrain else None
        if robot_geom is not None:
            touching.add(robot_geom)
    wrong = touching - soles
    if wrong:
        names = ", ".join(scene.model.geom(g).name for g in sorted(wrong))
        raise ModelError(f"initial state of {scene.terrain}/{scene.support}: {names} touch the terrain")
    missing = soles - touching
    if missing:
        names = ", ".join(scene.model.geom(g).name for g in sorted(missing))
        raise ModelError(f"initial state of {scene.terrain}/{scene.support}: {names} not in contact")


def nominal_support_polygon(
    terrain: str, support: str, robot: RobotDescription | None = None
) -> SupportPolygon:
    """Support polygon of a scene's initial state: builds the scene, ``mj_forward``, contact geometry."""
    from surena_sim.contacts import SupportTracker

    scene = build_scene(terrain, support, robot=robot)
    return SupportTracker(scene).support_polygon(scene.make_data())
