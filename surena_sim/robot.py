"""The robot's model: MuJoCo and Pinocchio models of a robot description, state conversion, measurements.

The roles (which body is the root, the feet, the torso; which joints are the legs ...) come from a
:class:`~surena_sim.robots.description.RobotDescription` (default: the built-in ``surena3``); every function
here that needs them takes ``robot`` (``None``: ``surena3``). The module-level names (``ROOT_BODY``,
``JOINT_NAMES``, ``foot_body`` ...) are those of ``surena3``, kept for code written before robots were
selectable; new code reads them from the description.

State conventions (the only place they are converted):

- MuJoCo free joint: ``qpos[0:3]`` pelvis position (world), ``qpos[3:7]`` quaternion ``(w, x, y, z)``;
  ``qvel[0:3]`` linear velocity of the pelvis origin **in the world frame**, ``qvel[3:6]`` angular velocity
  **in the pelvis frame**.
- Pinocchio free flyer: ``q[3:7]`` quaternion ``(x, y, z, w)``; ``v[0:6]`` the spatial velocity of the pelvis
  **all in the pelvis frame** (linear first): ``v[0:3] = R^T qvel[0:3]``, ``v[3:6] = qvel[3:6]``.
- The hinge joints come in the same order in both (depth-first body order; checked by
  :func:`check_joint_order`).

Upper-body ("flywheel") inertia, the quantity of the paper's Table I (trunk 8 kg m^2, arms 3 kg m^2), is
measured by :func:`upper_body_inertia` as the composite inertia of the trunk (the upper-body root's subtree
minus the arms: for ``surena3`` waist links, torso, head) and of the two arms **about the whole-body CoM,
world x and y axes, in the standing keyframe**: the axes about which the reduced model's flywheel turns.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from surena_sim.errors import ModelError
from surena_sim.flywheel import FlywheelLimits
from surena_sim.joint_flywheel import measure_joint_flywheel
from surena_sim.robots import surena3 as _surena3
from surena_sim.robots.description import SIDES, RobotDescription
from surena_sim.state import GRAVITY_MPS2, RobotParams

_LOG = logging.getLogger(__name__)

_S3 = _surena3.describe()

# ``surena3``'s roles under their historical names (read them from a RobotDescription in new code)
ROOT_BODY = _S3.root_body
ROOT_JOINT = _S3.root_joint
TORSO_BODY = _S3.torso_body
STAND_KEY = _S3.stand_key
IMU_SITE = _S3.imu_site
LEG_JOINTS = _surena3.LEG_JOINTS
WAIST_JOINTS = _surena3.WAIST_JOINTS
ARM_JOINTS = _surena3.ARM_JOINTS

#: Hinge joints in model order; every actuator has its joint's name.
JOINT_NAMES: tuple[str, ...] = _S3.leg_joints + _S3.waist_joints + _S3.arm_joints
ACTUATOR_NAMES = JOINT_NAMES

#: Bodies whose subtrees make up the arms; the trunk is the subtree of ``WAIST_ROOT_BODY`` minus the arms.
WAIST_ROOT_BODY = _S3.upper_body_root
ARM_ROOT_BODIES = _S3.arm_root_bodies

IMU_QUAT_SENSOR = _S3.imu_quat_sensor
IMU_GYRO_SENSOR = _S3.imu_gyro_sensor
IMU_ACCEL_SENSOR = _S3.imu_accel_sensor


def default_robot() -> RobotDescription:
    """Return the built-in ``surena3`` description."""
    return _S3


def foot_body(side: str) -> str:
    """Name of the foot body of ``side`` (``"left"`` / ``"right"``) of ``surena3``."""
    return _S3.leg(side).foot_body


def sole_site(side: str) -> str:
    """Name of the site at the sole centre, on the sole surface (``surena3``)."""
    return _S3.leg(side).sole_site


def sole_geom(side: str) -> str:
    """Name of the sole box geom (``surena3``)."""
    return _S3.leg(side).sole_geom


def ankle_site(side: str) -> str:
    """Name of the site of the ankle force/torque sensor (in the foot body; ``surena3``)."""
    return _S3.leg(side).ankle_site


def ankle_force_sensor(side: str) -> str:
    """Name of the ankle ``<force>`` sensor (force on the foot from its parent, site frame; ``surena3``)."""
    return _S3.leg(side).ankle_force_sensor


def ankle_torque_sensor(side: str) -> str:
    """Name of the ankle ``<torque>`` sensor (torque about the site, site frame; ``surena3``)."""
    return _S3.leg(side).ankle_torque_sensor


def hip_pitch_joint(side: str) -> str:
    """Name of the hip pitch joint of ``side`` (``surena3``)."""
    return _S3.hip_pitch_joint(side)


# --------------------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------------------


def load_mujoco_model(path: Path | None = None, robot: RobotDescription | None = None) -> mujoco.MjModel:
    """Load the robot alone as a fresh compiled MuJoCo model: ``path``, else ``robot`` (default surena3)."""
    if path is None:
        robot = _S3 if robot is None else robot
        if robot.mjcf_xml is not None:
            try:
                return robot.mujoco_spec().compile()
            except ValueError as exc:
                raise ModelError(f"robot {robot.name}: does not compile: {exc}") from exc
        path = robot.mjcf_path
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"robot model not found: {path}")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"{path}: {exc}") from exc


@functools.lru_cache(maxsize=4)
def _pinocchio_model_cached(path: str):
    import pinocchio as pin

    return pin.buildModelFromMJCF(path)


def pinocchio_model(path: Path | None = None, robot: RobotDescription | None = None):
    """Pinocchio model (free flyer root) from the same MJCF; cached per path, treat it as read-only.

    ``path`` (a file), else ``robot``'s model file (default surena3). Callers create their own
    ``model.createData()``.
    """
    path = (_S3 if robot is None else robot).model_file() if path is None else Path(path)
    if not path.is_file():
        raise ModelError(f"robot model not found: {path}")
    try:
        return _pinocchio_model_cached(str(path.resolve()))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{path}: Pinocchio cannot read it: {' '.join(str(exc).split())[:160]}") from exc


def check_joint_order(mj_model: mujoco.MjModel, pin_model) -> None:
    """Raise ModelError unless the two models have the same hinge joints in the same order."""
    mj_names = [mj_model.joint(i).name for i in range(mj_model.njnt)]
    pin_names = list(pin_model.names)[1:]  # drop "universe"
    if mj_names != pin_names:
        raise ModelError(f"joint order differs: MuJoCo {mj_names} vs Pinocchio {pin_names}")
    if mj_model.nv != pin_model.nv or mj_model.nq != pin_model.nq:
        raise ModelError("MuJoCo and Pinocchio models differ in nq / nv")


def torque_limits(model: mujoco.MjModel) -> np.ndarray:
    """Torque limit of every actuator, in [N m], shape ``(nu,)`` (actuator i drives hinge dof ``6 + i``).

    Pinocchio's MJCF parser ignores actuators (its ``effortLimit`` is infinite): read the limits here.
    """
    return model.actuator_ctrlrange[:, 1] * np.abs(model.actuator_gear[:, 0])


# --------------------------------------------------------------------------------------------------------
# State conversion (MuJoCo <-> Pinocchio), the only place it is done
# --------------------------------------------------------------------------------------------------------


def base_rotation_from_mj_quat(quat_wxyz: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrix pelvis -> world, shape ``(3, 3)``, from a MuJoCo quaternion ``(w, x, y, z)``."""
    R = np.empty(9) if out is None else out.reshape(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat_wxyz, dtype=float))
    return R.reshape(3, 3)


def mj_to_pin_q(qpos: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Pinocchio configuration from MuJoCo ``qpos`` (quaternion wxyz -> xyzw), shape ``(nq,)``."""
    q = np.empty_like(qpos, dtype=float) if out is None else out
    q[0:3] = qpos[0:3]
    q[3:6] = qpos[4:7]
    q[6] = qpos[3]
    q[7:] = qpos[7:]
    return q


def pin_to_mj_q(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """MuJoCo ``qpos`` from a Pinocchio configuration (quaternion xyzw -> wxyz), shape ``(nq,)``."""
    qpos = np.empty_like(q, dtype=float) if out is None else out
    qpos[0:3] = q[0:3]
    qpos[3] = q[6]
    qpos[4:7] = q[3:6]
    qpos[7:] = q[7:]
    return qpos


def mj_to_pin_v(qpos: np.ndarray, qvel: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Pinocchio velocity from MuJoCo ``qvel``: base linear velocity to the pelvis frame, shape ``(nv,)``."""
    v = np.empty_like(qvel, dtype=float) if out is None else out
    R = base_rotation_from_mj_quat(qpos[3:7])
    v[0:3] = R.T @ qvel[0:3]
    v[3:] = qvel[3:]
    return v


def pin_to_mj_v(q: np.ndarray, v: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """MuJoCo ``qvel`` from a Pinocchio configuration and velocity, shape ``(nv,)``."""
    qvel = np.empty_like(v, dtype=float) if out is None else out
    quat_wxyz = np.array([q[6], q[3], q[4], q[5]])
    R = base_rotation_from_mj_quat(quat_wxyz)
    qvel[0:3] = R @ v[0:3]
    qvel[3:] = v[3:]
    return qvel


def mj_to_pin_velocity_map(qpos: np.ndarray) -> np.ndarray:
    """Matrix ``T`` with ``v_pin = T qvel_mj``, shape ``(nv, nv)``: identity but the base block ``R^T``.

    A MuJoCo mass matrix transforms as ``M_pin = T^-T M_mj T^-1`` (kinetic energy is the same).
    """
    nv = len(qpos) - 1
    T = np.eye(nv)
    T[0:3, 0:3] = base_rotation_from_mj_quat(qpos[3:7]).T
    return T


# --------------------------------------------------------------------------------------------------------
# Parameters measured from the model
# --------------------------------------------------------------------------------------------------------


class UpperBodyInertia(NamedTuple):
    """Composite inertias about the whole-body CoM, world axes, in [kg m^2], each shape ``(3,)`` (x, y, z)."""

    trunk_kgm2: np.ndarray
    arms_kgm2: np.ndarray
    trunk_mass_kg: float
    arms_mass_kg: float

    @property
    def total_kgm2(self) -> np.ndarray:
        """Trunk plus arms, shape ``(3,)``."""
        return self.trunk_kgm2 + self.arms_kgm2


def _subtree_bodies(model: mujoco.MjModel, root_name: str) -> list[int]:
    root = model.body(root_name).id
    out = []
    for b in range(model.nbody):
        a = b
        while a > 0:
            if a == root:
                out.append(b)
                break
            a = int(model.body_parentid[a])
    return out


def _composite_inertia(
    model: mujoco.MjModel, data: mujoco.MjData, bodies: list[int], point: np.ndarray
) -> np.ndarray:
    out = np.zeros((3, 3))
    for b in bodies:
        R = data.ximat[b].reshape(3, 3)
        r = data.xipos[b] - point
        out += R @ np.diag(model.body_inertia[b]) @ R.T + model.body_mass[b] * (
            r @ r * np.eye(3) - np.outer(r, r)
        )
    return out


def stand_data(model: mujoco.MjModel, robot: RobotDescription | None = None) -> mujoco.MjData:
    """MjData at the standing keyframe after ``mj_forward`` (raises ModelError without the keyframe)."""
    key_name = (_S3 if robot is None else robot).stand_key
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key_name)
    if key < 0:
        raise ModelError(f"model has no keyframe {key_name!r}")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    return data


def upper_body_inertia(
    model: mujoco.MjModel, data: mujoco.MjData | None = None, robot: RobotDescription | None = None
) -> UpperBodyInertia:
    """Trunk and arm inertia about the whole-body CoM (world axes) at ``data`` (default the standing key).

    Trunk = the subtree of the robot's upper-body root (``surena3``: ``waist_yaw_link``: waist links, torso,
    head) minus the arms; arms = the subtrees of its arm root bodies. Diagonal terms about world x, y, z,
    in [kg m^2].
    """
    robot = _S3 if robot is None else robot
    data = stand_data(model, robot) if data is None else data
    root = model.body(robot.root_body).id
    com = data.subtree_com[root].copy()
    arms = [b for name in robot.arm_root_bodies for b in _subtree_bodies(model, name)]
    trunk = [b for b in _subtree_bodies(model, robot.upper_body_root) if b not in arms]
    return UpperBodyInertia(
        trunk_kgm2=np.diag(_composite_inertia(model, data, trunk, com)).copy(),
        arms_kgm2=np.diag(_composite_inertia(model, data, arms, com)).copy(),
        trunk_mass_kg=float(model.body_mass[trunk].sum()),
        arms_mass_kg=float(model.body_mass[arms].sum()),
    )


def upper_body_sag_m(
    model: mujoco.MjModel, data: mujoco.MjData | None = None, robot: RobotDescription | None = None
) -> float:
    """How far the whole-body CoM sinks per unit of ``1 - cos(tilt)`` of the upper body, in [m].

    The upper body (the subtree of the robot's upper-body root, ``surena3``: ``waist_yaw_link``, 33 of its
    98 kg) tilted by ``tilt`` about its root's origin with the legs and pelvis unmoved lowers the CoM by
    ``m_upper h / m (1 - cos tilt)``, ``h`` the height of its CoM above that origin (at ``data``, default
    the standing key): ``surena3`` 0.106 m, so 4 cm at a 0.9 rad lean. The whole-body layer lets the CoM
    height sink so much (:attr:`surena_sim.wholebody.WholeBodyGains.com_height_sag_m`) instead of
    straightening the legs to hold it while the hip strategy leans the trunk.
    """
    robot = _S3 if robot is None else robot
    data = stand_data(model, robot) if data is None else data
    upper = model.body(robot.upper_body_root).id
    total = float(model.body_subtreemass[model.body(robot.root_body).id])
    height = float(data.subtree_com[upper][2] - data.xpos[upper][2])
    return float(model.body_subtreemass[upper]) * max(height, 0.0) / total


@dataclass(frozen=True)
class ModelFacts:
    """Facts of the robot model as built, for the parameter table and the tests.

    Attributes:
        mass_kg: total mass, in [kg].
        com_height_m: CoM height above the soles in the standing keyframe, in [m].
        standing_height_m: highest point of the robot's geoms in the standing keyframe, in [m].
        foot_length_m, foot_width_m: sole box size, in [m].
        inertia: trunk / arm inertia about the whole-body CoM (world axes) in the standing keyframe.
        timestep_s: simulation timestep, in [s].

    """

    mass_kg: float
    com_height_m: float
    standing_height_m: float
    foot_length_m: float
    foot_width_m: float
    inertia: UpperBodyInertia
    timestep_s: float


def _geom_top(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Highest z of a geom (exact for spheres, boxes and capsules/cylinders), in [m]."""
    t = model.geom_type[g]
    size = model.geom_size[g]
    pos = data.geom_xpos[g]
    R = data.geom_xmat[g].reshape(3, 3)
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(pos[2] + size[0])
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return float(pos[2] + np.abs(R[2, :]) @ size)
    if t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        axis_z = abs(R[2, 2]) * size[1]
        radial = size[0] * np.sqrt(max(0.0, 1.0 - R[2, 2] ** 2))
        cap = size[0] if t == mujoco.mjtGeom.mjGEOM_CAPSULE else radial
        return float(pos[2] + axis_z + cap)
    return float(pos[2] + model.geom_rbound[g])


def model_facts(model: mujoco.MjModel | None = None, robot: RobotDescription | None = None) -> ModelFacts:
    """Measure the robot model (default ``robot``'s, surena3) in its standing keyframe."""
    robot = _S3 if robot is None else robot
    model = load_mujoco_model(robot=robot) if model is None else model
    data = stand_data(model, robot)
    root = model.body(robot.root_body).id
    sole_z = np.mean([data.site(robot.leg(s).sole_site).xpos[2] for s in SIDES])
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    top = max(_geom_top(model, data, g) for g in robot_geoms)
    sole = model.geom(robot.leg("left").sole_geom)
    return ModelFacts(
        mass_kg=float(model.body_subtreemass[root]),
        com_height_m=float(data.subtree_com[root][2] - sole_z),
        standing_height_m=float(top - sole_z),
        foot_length_m=float(2.0 * sole.size[0]),
        foot_width_m=float(2.0 * sole.size[1]),
        inertia=upper_body_inertia(model, data, robot),
        timestep_s=float(model.opt.timestep),
    )


PAPER_TORQUE_LIMIT_NM = _surena3.PAPER_TORQUE_LIMIT_NM
"""The paper's flywheel torque limit (Table I), in [N m] (``surena3``'s cap on its motors' limits)."""

PAPER_ANGLE_LIMIT_RAD = _surena3.PAPER_ANGLE_LIMIT_RAD
"""The paper's hip limit, in [rad]: the largest lean of the upper body, whatever its direction (a disc)."""


def _actuator_limit(model: mujoco.MjModel, joint: str) -> float | None:
    """Torque limit of the motor driving ``joint``, in [N m] (``None`` if it has none)."""
    j = model.joint(joint).id
    for a in range(model.nu):
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == j:
            return float(model.actuator_ctrlrange[a][1] * model.actuator_gear[a][0])
    return None


def flywheel_limits(
    model: mujoco.MjModel,
    stance_sides: tuple[str, ...] = SIDES,
    torque_cap_Nm: float | None = None,
    angle_cap_rad: float | None = None,
    robot: RobotDescription | None = None,
) -> FlywheelLimits:
    """Flywheel limits per world axis, derived from the robot's joint ranges and torque limits.

    The upper body turns as a flywheel about the stance hip(s): about x through hip roll and waist roll, about
    y through hip pitch and waist pitch. Per axis:

    - torque: the smallest stance-hip motor limit about that axis (the hip carries the whole upper body),
      capped at ``torque_cap_Nm`` (default: the robot's cap, ``surena3``: the paper's 190 N m); a **box**
      (roll and pitch motors are independent);
    - angle: the range left from the standing keyframe to the nearer joint limit, hip plus waist, for the
      tighter stance leg, capped at ``angle_cap_rad`` (default the robot's, the paper's 1.5 rad); a **disc**
      (the paper's limit is the lean of one rigid upper body, which cannot lean the full angle in pitch and
      in roll at once).

    Args:
        model: the robot model (the description's hip and waist joints and standing keyframe).
        stance_sides: the legs that carry the robot.
        torque_cap_Nm: the cap on the torque limits, in [N m] (``None``: the robot's).
        angle_cap_rad: the cap on the angle limits, in [rad] (``None``: the robot's).
        robot: the description (default surena3).

    """
    robot = _S3 if robot is None else robot
    if torque_cap_Nm is None:
        torque_cap_Nm = robot.flywheel_torque_cap_Nm
    if angle_cap_rad is None:
        angle_cap_rad = robot.flywheel_angle_cap_rad
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, robot.stand_key)
    qpos0 = model.key_qpos[key] if key >= 0 else model.qpos0
    torque, angle = [], []
    for axis in ("roll", "pitch"):
        taus = [] if torque_cap_Nm is None else [torque_cap_Nm]
        ranges = []
        waist_name = robot.waist_roll if axis == "roll" else robot.waist_pitch
        waist_range = 0.0
        if waist_name:
            w = model.joint(waist_name)
            lo, hi = w.range
            q = qpos0[w.qposadr[0]]
            waist_range = min(hi - q, q - lo)
        for side in stance_sides:
            leg = robot.leg(side)
            j = model.joint(leg.hip_roll if axis == "roll" else leg.hip_pitch)
            tau = _actuator_limit(model, j.name)
            if tau is not None:
                taus.append(tau)
            lo, hi = j.range
            q = qpos0[j.qposadr[0]]
            ranges.append(min(hi - q, q - lo) + waist_range)
        torque.append(float(min(taus)) if taus else 0.0)
        angle.append(float(min(angle_cap_rad, *ranges)))
    return FlywheelLimits(torque_Nm=(torque[0], torque[1]), angle_rad=(angle[0], angle[1]))


def robot_params(
    model_or_scene: object | None = None,
    torque_limit_Nm: float | None = None,
    robot: RobotDescription | None = None,
    flywheel: str = "joints",
) -> RobotParams:
    """Reduced-model parameters measured from a robot model or a :class:`~surena_sim.scene.Scene`.

    Args:
        model_or_scene: a ``mujoco.MjModel`` of the robot (measured in its standing keyframe: CoM height
            above the soles); a Scene (measured at its initial state: CoM height above the stance support,
            e.g. 0.76 m on one leg with the other lifted; its robot is the scene's); or ``None`` for the
            robot's own model.
        torque_limit_Nm: cap on the flywheel torque, in [N m] (``None``: the robot's cap, the paper's 190
            for surena3; a robot without a cap: its hip motors' limits).
        robot: the description (default: the scene's, else surena3).
        flywheel: ``"joints"`` (default): the flywheel's inertia and angle limits are the equivalent
            flywheel of the stance legs and the waist
            (:func:`surena_sim.joint_flywheel.measure_joint_flywheel`, at the scene's initial state, else
            the standing keyframe on both feet); ``"composite"``: the
            inertia is the trunk and arms' about the whole-body CoM and the angle limits the hip and waist
            ranges (:func:`flywheel_limits`). The torque limits are :func:`flywheel_limits`' in both.

    Returns:
        RobotParams with mass, CoM height, flywheel inertia (world x, y), foot size, gravity, and the
        flywheel limits from the model.

    Raises:
        ValueError: ``flywheel`` is not one of ``"joints"``, ``"composite"``.

    """
    if flywheel not in ("joints", "composite"):
        raise ValueError(f"flywheel must be 'joints' or 'composite', got {flywheel!r}")
    scene = model_or_scene if hasattr(model_or_scene, "robot_model") else None
    if robot is None:
        robot = getattr(scene, "robot", None) or _S3
    model = (
        load_mujoco_model(robot=robot)
        if model_or_scene is None
        else getattr(model_or_scene, "robot_model", model_or_scene)
    )
    if not isinstance(model, mujoco.MjModel):
        raise ModelError(f"robot_params needs an MjModel or a Scene, got {type(model_or_scene).__name__}")
    facts = model_facts(model, robot)
    com_height = facts.com_height_m
    total = facts.inertia.total_kgm2
    if scene is not None:
        data = scene.make_data()
        com_height = float(data.subtree_com[scene.root_body_id][2] - scene.support_height_m)
        total = upper_body_inertia(scene.model, data, robot).total_kgm2
        model = scene.model
    g = float(np.linalg.norm(model.opt.gravity)) or GRAVITY_MPS2
    stance = scene.stance_sides if scene is not None else SIDES
    cap = robot.flywheel_torque_cap_Nm if torque_limit_Nm is None else torque_limit_Nm
    limits = flywheel_limits(getattr(scene, "robot_model", model), stance, torque_cap_Nm=cap, robot=robot)
    params = RobotParams(
        mass_kg=facts.mass_kg,
        com_height_m=com_height,
        flywheel_inertia_kgm2=(float(total[0]), float(total[1])),
        torque_limit_Nm=float(cap if cap is not None else max(limits.torque_Nm)),
        foot_length_m=facts.foot_length_m,
        foot_width_m=facts.foot_width_m,
        gravity_mps2=g,
        flywheel_angle_limit_rad=float(robot.flywheel_angle_cap_rad),
        flywheel_limits=limits,
    )
    if flywheel == "composite":
        return params
    if scene is not None:
        return with_joint_flywheel(params, scene.model, scene.initial_qpos, scene.stance_sides, robot)
    return with_joint_flywheel(params, model, stand_data(model, robot).qpos, SIDES, robot)


def with_joint_flywheel(
    params: RobotParams,
    model: mujoco.MjModel,
    qpos: np.ndarray,
    stance_sides: tuple[str, ...],
    robot: RobotDescription,
) -> RobotParams:
    """Return ``params`` with the flywheel the joints make at ``qpos`` on ``stance_sides``.

    The inertia and the two signs' angle limits become those of
    :func:`surena_sim.joint_flywheel.measure_joint_flywheel` (the torque limits stay), and ``flywheel_lean``
    the map of the torso's lean to that flywheel's angle (:meth:`JointFlywheel.lean_map`); when the legs
    and the waist cannot turn the torso about both axes there (a joint already at its range), ``params`` are
    returned unchanged and a warning is logged.
    """
    measured = measure_joint_flywheel(model, qpos, robot, stance_sides)
    if measured is None:
        _LOG.warning(
            "%s: the legs and the waist cannot turn the torso about both axes in this stance; the flywheel "
            "is the trunk and arms' composite inertia",
            robot.name,
        )
        return params
    limits = replace(
        params.flywheel, angle_rad=measured.angle_rad, angle_negative_rad=measured.angle_negative_rad
    )
    return replace(
        params,
        flywheel_inertia_kgm2=measured.inertia_kgm2,
        flywheel_limits=limits,
        flywheel_lean=measured.lean_map(),
    )


def parameter_table(
    model: mujoco.MjModel | None = None, robot: RobotDescription | None = None
) -> list[tuple[str, str, str]]:
    """Rows ``(quantity, value, note)`` describing the robot model as built (for ``surena-sim model``)."""
    robot = _S3 if robot is None else robot
    model = load_mujoco_model(robot=robot) if model is None else model
    facts = model_facts(model, robot)
    ine = facts.inertia
    rows: list[tuple[str, str, str]] = [
        ("mass", f"{facts.mass_kg:.2f} kg", "sum of the bodies' `<inertial>` masses"),
        ("CoM height", f"{facts.com_height_m:.4f} m", f"above the soles, keyframe `{robot.stand_key}`"),
        (
            "standing height",
            f"{facts.standing_height_m:.3f} m",
            f"top of the head, keyframe `{robot.stand_key}`",
        ),
        (
            "foot (sole box)",
            f"{facts.foot_length_m:.3f} x {facts.foot_width_m:.3f} m",
            "length (x) x width (y)",
        ),
        (
            "trunk inertia",
            f"{ine.trunk_kgm2[0]:.2f} / {ine.trunk_kgm2[1]:.2f} kg m^2",
            f"x / y about the whole-body CoM, world axes, `{robot.stand_key}`; "
            f"above the waist, {ine.trunk_mass_kg:.1f} kg",
        ),
        (
            "arms inertia",
            f"{ine.arms_kgm2[0]:.2f} / {ine.arms_kgm2[1]:.2f} kg m^2",
            f"x / y about the whole-body CoM, world axes, `{robot.stand_key}`; "
            f"both arms, {ine.arms_mass_kg:.1f} kg",
        ),
        *_joint_flywheel_rows(model, robot),
        ("timestep", f"{facts.timestep_s * 1e3:g} ms", f"integrator {_integrator_name(model)}"),
        (
            "contact",
            f"cone {_cone_name(model)}, impratio {model.opt.impratio:g}",
            f"margin 0; sole solref {model.geom_solref[model.geom(robot.leg('left').sole_geom).id][0]:g} s "
            f"(>= 2 timesteps)",
        ),
    ]
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        name = model.joint(j).name
        tau = _actuator_limit(model, name)
        lo, hi = model.jnt_range[j]
        dof = model.jnt_dofadr[j]
        rows.append(
            (
                f"joint `{name}`",
                f"{float('nan') if tau is None else tau:g} N m",
                f"range [{lo:+.2f}, {hi:+.2f}] rad, armature {model.dof_armature[dof]:g} kg m^2, "
                f"damping {model.dof_damping[dof]:g} N m s",
            )
        )
    return rows


def _joint_flywheel_rows(model: mujoco.MjModel, robot: RobotDescription) -> list[tuple[str, str, str]]:
    """Return the ``model`` rows of the legs-and-waist flywheel on both feet (none if it has none)."""
    measured = measure_joint_flywheel(model, stand_data(model, robot).qpos, robot, SIDES)
    if measured is None:
        return []
    (ix, iy), (ax, ay), (nx, ny) = measured.inertia_kgm2, measured.angle_rad, measured.angle_negative_rad
    return [
        (
            "flywheel (joints)",
            f"{ix:.2f} / {iy:.2f} kg m^2 over +{ax:.2f} -{nx:.2f} / +{ay:.2f} -{ny:.2f} rad",
            f"x / y: the legs and the waist turning the torso, CoM held, both feet, `{robot.stand_key}` "
            "(`robot.flywheel`; on one foot it is measured in the scene)",
        )
    ]


def _integrator_name(model: mujoco.MjModel) -> str:
    return mujoco.mjtIntegrator(model.opt.integrator).name.removeprefix("mjINT_").lower()


def _cone_name(model: mujoco.MjModel) -> str:
    return mujoco.mjtCone(model.opt.cone).name.removeprefix("mjCONE_").lower()
