"""The robot: names (once), the Pinocchio model from the MJCF, the MuJoCo <-> Pinocchio state conversion.

Everything else in the package takes body, site, joint, actuator and sensor names from here.

State conventions (the only place they are converted):

- MuJoCo free joint: ``qpos[0:3]`` pelvis position (world), ``qpos[3:7]`` quaternion ``(w, x, y, z)``;
  ``qvel[0:3]`` linear velocity of the pelvis origin **in the world frame**, ``qvel[3:6]`` angular velocity
  **in the pelvis frame**.
- Pinocchio free flyer: ``q[3:7]`` quaternion ``(x, y, z, w)``; ``v[0:6]`` the spatial velocity of the pelvis
  **all in the pelvis frame** (linear first): ``v[0:3] = R^T qvel[0:3]``, ``v[3:6] = qvel[3:6]``.
- The hinge joints come in the same order in both (depth-first body order; checked by
  :func:`check_joint_order`).

Upper-body ("flywheel") inertia, the quantity of the paper's Table I (trunk 8 kg m^2, arms 3 kg m^2), is
measured by :func:`upper_body_inertia` as the composite inertia of the trunk (waist links, torso, head:
everything above the waist joints minus the arms) and of the two arms **about the whole-body CoM, world x and
y axes, in keyframe ``stand``**: the axes about which the reduced model's flywheel turns.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from surena_sim.errors import ModelError
from surena_sim.flywheel import FlywheelLimits
from surena_sim.paths import robot_xml
from surena_sim.state import GRAVITY_MPS2, RobotParams

SIDES = ("left", "right")
ROOT_BODY = "pelvis"
ROOT_JOINT = "root"
TORSO_BODY = "torso"
STAND_KEY = "stand"
IMU_SITE = "imu"

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
WAIST_JOINTS = ("waist_yaw", "waist_pitch", "waist_roll")
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")

#: Hinge joints in model order; every actuator has its joint's name.
JOINT_NAMES: tuple[str, ...] = (
    tuple(f"{s}_{j}" for s in SIDES for j in LEG_JOINTS)
    + WAIST_JOINTS
    + tuple(f"{s}_{j}" for s in SIDES for j in ARM_JOINTS)
)
ACTUATOR_NAMES = JOINT_NAMES

#: Bodies whose subtrees make up the arms; the trunk is the subtree of ``WAIST_ROOT_BODY`` minus the arms.
WAIST_ROOT_BODY = "waist_yaw_link"
ARM_ROOT_BODIES = ("left_shoulder_pitch_link", "right_shoulder_pitch_link")

IMU_QUAT_SENSOR = "imu_quat"
IMU_GYRO_SENSOR = "imu_gyro"
IMU_ACCEL_SENSOR = "imu_accel"


def foot_body(side: str) -> str:
    """Name of the foot body of ``side`` (``"left"`` / ``"right"``)."""
    return f"{side}_foot"


def leg_root_body(side: str) -> str:
    """Name of the body of a leg's first joint (the leg's subtree starts there)."""
    return f"{side}_hip_yaw_link"


def sole_site(side: str) -> str:
    """Name of the site at the sole centre, on the sole surface."""
    return f"{side}_sole"


def sole_geom(side: str) -> str:
    """Name of the sole box geom."""
    return f"{side}_sole_geom"


def ankle_site(side: str) -> str:
    """Name of the site of the ankle force/torque sensor (in the foot body)."""
    return f"{side}_ankle_ft"


def ankle_force_sensor(side: str) -> str:
    """Name of the ankle ``<force>`` sensor (force on the foot from its parent, site frame)."""
    return f"{side}_ankle_force"


def ankle_torque_sensor(side: str) -> str:
    """Name of the ankle ``<torque>`` sensor (torque about the site, site frame)."""
    return f"{side}_ankle_torque"


def hip_pitch_joint(side: str) -> str:
    """Name of the hip pitch joint of ``side``."""
    return f"{side}_hip_pitch"


# --------------------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------------------


def load_mujoco_model(path: Path | None = None) -> mujoco.MjModel:
    """Load the robot alone as a compiled MuJoCo model (default ``models/surena3.xml``)."""
    path = robot_xml() if path is None else Path(path)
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


def pinocchio_model(path: Path | None = None):
    """Pinocchio model (free flyer root) from the same MJCF; cached per path, treat it as read-only.

    Callers create their own ``model.createData()``.
    """
    path = robot_xml() if path is None else Path(path)
    if not path.is_file():
        raise ModelError(f"robot model not found: {path}")
    return _pinocchio_model_cached(str(path.resolve()))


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


def stand_data(model: mujoco.MjModel) -> mujoco.MjData:
    """MjData at keyframe ``stand`` after ``mj_forward`` (raises ModelError without the keyframe)."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, STAND_KEY)
    if key < 0:
        raise ModelError(f"model has no keyframe {STAND_KEY!r}")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    return data


def upper_body_inertia(model: mujoco.MjModel, data: mujoco.MjData | None = None) -> UpperBodyInertia:
    """Trunk and arm inertia about the whole-body CoM (world axes) at ``data`` (default keyframe ``stand``).

    Trunk = the subtree of ``waist_yaw_link`` (waist links, torso, head) minus the arms; arms = the subtrees
    of the two ``*_shoulder_pitch_link`` bodies. Diagonal terms about world x, y, z, in [kg m^2].
    """
    data = stand_data(model) if data is None else data
    root = model.body(ROOT_BODY).id
    com = data.subtree_com[root].copy()
    arms = [b for name in ARM_ROOT_BODIES for b in _subtree_bodies(model, name)]
    trunk = [b for b in _subtree_bodies(model, WAIST_ROOT_BODY) if b not in arms]
    return UpperBodyInertia(
        trunk_kgm2=np.diag(_composite_inertia(model, data, trunk, com)).copy(),
        arms_kgm2=np.diag(_composite_inertia(model, data, arms, com)).copy(),
        trunk_mass_kg=float(model.body_mass[trunk].sum()),
        arms_mass_kg=float(model.body_mass[arms].sum()),
    )


@dataclass(frozen=True)
class ModelFacts:
    """Facts of the robot model as built, for the parameter table and the tests.

    Attributes:
        mass_kg: total mass, in [kg].
        com_height_m: CoM height above the soles in ``stand``, in [m].
        standing_height_m: highest point of the robot's geoms in ``stand``, in [m].
        foot_length_m, foot_width_m: sole box size, in [m].
        inertia: trunk / arm inertia about the whole-body CoM (world axes) in ``stand``.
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


def model_facts(model: mujoco.MjModel | None = None) -> ModelFacts:
    """Measure the robot model (default the bundled one) in keyframe ``stand``."""
    model = load_mujoco_model() if model is None else model
    data = stand_data(model)
    root = model.body(ROOT_BODY).id
    sole_z = np.mean([data.site(sole_site(s)).xpos[2] for s in SIDES])
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    top = max(_geom_top(model, data, g) for g in robot_geoms)
    sole = model.geom(sole_geom("left"))
    return ModelFacts(
        mass_kg=float(model.body_subtreemass[root]),
        com_height_m=float(data.subtree_com[root][2] - sole_z),
        standing_height_m=float(top - sole_z),
        foot_length_m=float(2.0 * sole.size[0]),
        foot_width_m=float(2.0 * sole.size[1]),
        inertia=upper_body_inertia(model, data),
        timestep_s=float(model.opt.timestep),
    )


PAPER_TORQUE_LIMIT_NM = 190.0
"""The paper's flywheel torque limit (Table I), in [N m]: a cap on the per-axis limits from the motors."""

PAPER_ANGLE_LIMIT_RAD = 1.5
"""The paper's hip limit, in [rad]: the largest lean of the upper body, whatever its direction (a disc)."""

_FLYWHEEL_AXES = (("hip_roll", "waist_roll"), ("hip_pitch", "waist_pitch"))
"""Per world axis (x: roll, y: pitch): the stance-leg hip joint and the waist joint tilting the upper body."""


def flywheel_limits(
    model: mujoco.MjModel,
    stance_sides: tuple[str, ...] = SIDES,
    torque_cap_Nm: float = PAPER_TORQUE_LIMIT_NM,
    angle_cap_rad: float = PAPER_ANGLE_LIMIT_RAD,
) -> FlywheelLimits:
    """Flywheel limits per world axis, derived from the robot's joint ranges and torque limits.

    The upper body turns as a flywheel about the stance hip(s): about x through hip roll and waist roll, about
    y through hip pitch and waist pitch. Per axis:

    - torque: the smallest stance-hip motor limit about that axis (the hip carries the whole upper body),
      capped at ``torque_cap_Nm`` (the paper's 190 N m); a **box** (roll and pitch motors are independent);
    - angle: the range left from keyframe ``stand`` to the nearer joint limit, hip plus waist, for the
      tighter stance leg, capped at ``angle_cap_rad`` (the paper's 1.5 rad); a **disc** (the paper's limit is
      the lean of one rigid upper body, which cannot lean the full angle in pitch and in roll at once).

    Args:
        model: the robot model (joints ``{side}_hip_roll`` ... and keyframe ``stand``).
        stance_sides: the legs that carry the robot.
        torque_cap_Nm: the cap on the torque limits, in [N m].
        angle_cap_rad: the cap on the angle limits, in [rad].

    """
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, STAND_KEY)
    qpos0 = model.key_qpos[key] if key >= 0 else model.qpos0
    torque, angle = [], []
    for hip, waist in _FLYWHEEL_AXES:
        taus, ranges = [torque_cap_Nm], []
        w = model.joint(waist)
        lo, hi = w.range
        q = qpos0[w.qposadr[0]]
        waist_range = min(hi - q, q - lo)
        for side in stance_sides:
            j = model.joint(f"{side}_{hip}")
            act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{side}_{hip}")
            if act >= 0:
                taus.append(float(model.actuator_ctrlrange[act][1] * model.actuator_gear[act][0]))
            lo, hi = j.range
            q = qpos0[j.qposadr[0]]
            ranges.append(min(hi - q, q - lo) + waist_range)
        torque.append(float(min(taus)))
        angle.append(float(min(angle_cap_rad, *ranges)))
    return FlywheelLimits(torque_Nm=(torque[0], torque[1]), angle_rad=(angle[0], angle[1]))


def robot_params(model_or_scene: object | None = None, torque_limit_Nm: float = 190.0) -> RobotParams:
    """Reduced-model parameters measured from a robot model or a :class:`~surena_sim.scene.Scene`.

    Args:
        model_or_scene: a ``mujoco.MjModel`` of the robot (measured in keyframe ``stand``: CoM height above
            the soles); a Scene (measured at its initial state: CoM height above the stance support, e.g.
            0.76 m on one leg with the other lifted); or ``None`` for the bundled model.
        torque_limit_Nm: flywheel torque limit, in [N m] (the paper's 190 by default).

    Returns:
        RobotParams with mass, CoM height, flywheel inertia = trunk + arms about the whole-body CoM (world x,
        y), foot size, gravity, and the flywheel limits (:func:`flywheel_limits`) from the model.

    """
    scene = model_or_scene if hasattr(model_or_scene, "robot_model") else None
    model = (
        load_mujoco_model()
        if model_or_scene is None
        else getattr(model_or_scene, "robot_model", model_or_scene)
    )
    if not isinstance(model, mujoco.MjModel):
        raise ModelError(f"robot_params needs an MjModel or a Scene, got {type(model_or_scene).__name__}")
    facts = model_facts(model)
    com_height = facts.com_height_m
    total = facts.inertia.total_kgm2
    if scene is not None:
        data = scene.make_data()
        com_height = float(data.subtree_com[scene.root_body_id][2] - scene.support_height_m)
        total = upper_body_inertia(scene.model, data).total_kgm2
        model = scene.model
    g = float(np.linalg.norm(model.opt.gravity)) or GRAVITY_MPS2
    stance = scene.stance_sides if scene is not None else SIDES
    limits = flywheel_limits(getattr(scene, "robot_model", model), stance, torque_cap_Nm=torque_limit_Nm)
    return RobotParams(
        mass_kg=facts.mass_kg,
        com_height_m=com_height,
        flywheel_inertia_kgm2=(float(total[0]), float(total[1])),
        torque_limit_Nm=float(torque_limit_Nm),
        foot_length_m=facts.foot_length_m,
        foot_width_m=facts.foot_width_m,
        gravity_mps2=g,
        flywheel_limits=limits,
    )


def parameter_table(model: mujoco.MjModel | None = None) -> list[tuple[str, str, str]]:
    """Rows ``(quantity, value, note)`` describing the robot model as built (for ``surena-sim model``)."""
    model = load_mujoco_model() if model is None else model
    facts = model_facts(model)
    ine = facts.inertia
    rows: list[tuple[str, str, str]] = [
        ("mass", f"{facts.mass_kg:.2f} kg", "sum of the bodies' `<inertial>` masses"),
        ("CoM height", f"{facts.com_height_m:.4f} m", "above the soles, keyframe `stand`"),
        ("standing height", f"{facts.standing_height_m:.3f} m", "top of the head, keyframe `stand`"),
        (
            "foot (sole box)",
            f"{facts.foot_length_m:.3f} x {facts.foot_width_m:.3f} m",
            "length (x) x width (y)",
        ),
        (
            "trunk inertia",
            f"{ine.trunk_kgm2[0]:.2f} / {ine.trunk_kgm2[1]:.2f} kg m^2",
            f"x / y about the whole-body CoM, world axes, `stand`; "
            f"above the waist, {ine.trunk_mass_kg:.1f} kg",
        ),
        (
            "arms inertia",
            f"{ine.arms_kgm2[0]:.2f} / {ine.arms_kgm2[1]:.2f} kg m^2",
            f"x / y about the whole-body CoM, world axes, `stand`; both arms, {ine.arms_mass_kg:.1f} kg",
        ),
        ("timestep", f"{facts.timestep_s * 1e3:g} ms", f"integrator {_integrator_name(model)}"),
        (
            "contact",
            f"cone {_cone_name(model)}, impratio {model.opt.impratio:g}",
            f"margin 0; sole solref {model.geom_solref[model.geom(sole_geom('left')).id][0]:g} s "
            f"(>= 2 timesteps)",
        ),
    ]
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        name = model.joint(j).name
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        tau = model.actuator_ctrlrange[act][1] if act >= 0 else float("nan")
        lo, hi = model.jnt_range[j]
        dof = model.jnt_dofadr[j]
        rows.append(
            (
                f"joint `{name}`",
                f"{tau:g} N m",
                f"range [{lo:+.2f}, {hi:+.2f}] rad, armature {model.dof_armature[dof]:g} kg m^2, "
                f"damping {model.dof_damping[dof]:g} N m s",
            )
        )
    return rows


def _integrator_name(model: mujoco.MjModel) -> str:
    return mujoco.mjtIntegrator(model.opt.integrator).name.removeprefix("mjINT_").lower()


def _cone_name(model: mujoco.MjModel) -> str:
    return mujoco.mjtCone(model.opt.cone).name.removeprefix("mjCONE_").lower()
