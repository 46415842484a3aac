"""A foreign humanoid MJCF: its roles found from the model, and its honest adaptation through ``MjSpec``.

Roles (each can be overridden in ``[robot]``: ``left_foot``, ``right_foot``, ``torso``, ``keyframe``):

- root: the body of the free joint (it must be a child of the world);
- feet: the two lowest bodies carrying colliding geoms, in two different chains down from the root, the one
  with the larger y is the left foot; the leg is the chain from the root to the foot, its hinges classified
  by their axis in the world at the reference pose (x: roll, y: pitch, z: yaw): hip pitch, knee and ankle
  pitch are the first three pitch hinges, hip roll the first roll hinge, ankle roll a roll hinge below the
  knee (none on a robot without one);
- torso: down from the root's heaviest non-leg child, the first body where the chain branches (the arms);
  the waist joints are the hinges on the way, the arms the hinged subtrees branching off the torso sideways.

Adaptation (each change is listed in ``RobotDescription.adaptations``; ``surena-sim model`` prints them):

- every actuator becomes a torque motor (gear 1) whose control range is its joint's force range
  (``actuatorfrcrange``, else the actuator's ``forcerange``): position / velocity servos are never kept;
- robot geoms collide with the terrain (``contype 2`` / ``conaffinity 1``, as ``surena3``), margin 0, and
  the two legs with each other (below their first two bodies, the hip links at the pelvis; the soles
  included): left ``contype 6`` / ``conaffinity 9``, right ``10`` / ``5``, as ``surena3``'s legs;
- a foot that collides through spheres, capsules or meshes gets a sole box spanning their ground contact
  points (sphere centres, capsule ends, mesh box corners at the bottom), as low as their lowest point; their
  own collisions are turned off (the box replaces them, it does not add to them);
- ankle force/torque sensors at the foot bodies' origins, a pelvis IMU at the root origin (framequat, gyro,
  accelerometer), a sole site at the centre of each sole's bottom face;
- elliptic friction cones, impratio 10, sole solref 0.01 s (the bench's contact settings);
- a standing keyframe ``stand`` when the model has no usable one: legs bent (knee ``k``, hip and ankle pitch
  ``-k / 2`` each, in the world) until the CoM is at ``STAND_COM_FRACTION`` of its straight-leg height, the
  CoM leaned over the midpoint of the soles (hip and ankle pitch, soles kept flat), soles on ``z = 0``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import mujoco
import numpy as np

from surena_sim.errors import ModelError
from surena_sim.robots.description import SIDES, LegRoles, RobotDescription

_LOG = logging.getLogger(__name__)

STAND_COM_FRACTION = 0.95
"""CoM height of a computed standing keyframe over its straight-leg height."""

SOLE_THICKNESS_M = 0.01
FOOT_CONTACT_BAND_M = 0.005
"""Contact points of a foot's geoms this close to its lowest point span its sole box, in [m]."""

FLAT_TOLERANCE_RAD = 0.01
"""A keyframe whose soles tilt more than this, or differ in height by more than 2 mm, is not used."""

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
LEG_COLLISION_BITS = {"left": (6, 9), "right": (10, 5)}
"""Per leg (contype, conaffinity): each leg touches the terrain (bits 1 / 2) and the other leg (bit 4 / 8)."""
LEG_SKIPPED_BODIES = 2
"""The first bodies of a leg (its hip links, next to the pelvis) keep the terrain-only bits."""


def _fail(name: str, problem: str) -> ModelError:
    return ModelError(f"robot {name}: {' '.join(problem.split())}")


def _children(model: mujoco.MjModel, body: int) -> list[int]:
    return [b for b in range(1, model.nbody) if int(model.body_parentid[b]) == body and b != body]


def _chain(model: mujoco.MjModel, root: int, body: int) -> list[int]:
    """Bodies from just below ``root`` down to ``body`` (inclusive); empty if ``body`` is not below root."""
    out = []
    b = body
    while b != root:
        if b == 0:
            return []
        out.append(b)
        b = int(model.body_parentid[b])
    return out[::-1]


def _subtree(model: mujoco.MjModel, body: int) -> list[int]:
    return [b for b in range(model.nbody) if body in _chain(model, 0, b) or b == body]


def _hinges(model: mujoco.MjModel, bodies: list[int]) -> list[int]:
    return [
        j
        for b in bodies
        for j in range(model.njnt)
        if int(model.jnt_bodyid[j]) == b and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    ]


def _colliding(model: mujoco.MjModel, g: int) -> bool:
    return bool(model.geom_contype[g] or model.geom_conaffinity[g])


def _geom_points_in_body(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Corners of a geom's bounding box in its body's frame, shape ``(8, 3)`` in [m]."""
    centre, half = model.geom_aabb[g][:3], model.geom_aabb[g][3:]
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    local = centre + signs * half
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    return model.geom_pos[g] + local @ R.reshape(3, 3).T


def _contact_points_in_body(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Where a geom meets a floor below it, as points in its body's frame, shape ``(k, 3)`` in [m].

    Sphere: its lowest point; capsule: the lowest points of its two end caps; others: bounding-box corners.
    """
    t = model.geom_type[g]
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    R = R.reshape(3, 3)
    pos, size = model.geom_pos[g], model.geom_size[g]
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return (pos - np.array([0.0, 0.0, size[0]]))[None, :]
    if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        ends = np.array([pos + R[:, 2] * size[1], pos - R[:, 2] * size[1]])
        ends[:, 2] -= size[0]
        return ends
    return _geom_points_in_body(model, g)


def _name_free(existing: set[str], wanted: str) -> str:
    name = wanted
    while name in existing:
        name = "surena_sim_" + name
    existing.add(name)
    return name


def describe_mjcf(path: Path, overrides: dict[str, str] | None = None) -> RobotDescription:
    """Find the roles of a humanoid MJCF and adapt it (see the module docstring).

    Args:
        path: the MJCF file.
        overrides: role overrides ``left_foot``, ``right_foot``, ``torso`` (body names), ``keyframe``.

    Raises:
        ModelError: one line naming the robot and what is wrong (does not compile, no free joint, no two
            feet, no actuators on the legs, an override naming nothing in the model, ...).

    """
    overrides = dict(overrides or {})
    name = path.stem
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        for attr in ("meshdir", "texturedir"):
            folder = getattr(spec, attr)
            base = path.parent / folder if folder else path.parent
            setattr(spec, attr, str(base.resolve()))
        model = spec.compile()
    except ValueError as exc:
        raise _fail(name, f"does not compile: {exc}") from None
    body_names = {model.body(b).name for b in range(model.nbody)}
    notes: list[str] = []
    found: list[str] = []

    for role in ("left_foot", "right_foot", "torso"):
        if role in overrides and overrides[role] not in body_names:
            raise _fail(name, f"[robot] {role}: no body {overrides[role]!r} in the model")

    # --- root ---------------------------------------------------------------------------------------------
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if not free:
        raise _fail(name, "has no free joint (a humanoid needs a floating base)")
    root = int(model.jnt_bodyid[free[0]])
    if int(model.body_parentid[root]) != 0 or free[0] != 0:
        raise _fail(name, "its free joint must be the first joint, on a child of the world")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)

    # --- feet and legs ------------------------------------------------------------------------------------
    lowest = {}
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b == 0 or not _colliding(model, g) or (not _chain(model, root, b) and b != root):
            continue
        R = data.xmat[b].reshape(3, 3)
        z = float((data.xpos[b] + _geom_points_in_body(model, g) @ R.T)[:, 2].min())
        lowest[b] = min(z, lowest.get(b, np.inf))
    by_height = sorted((z, b) for b, z in lowest.items() if b != root)
    feet: dict[str, int] = {}
    if "left_foot" in overrides or "right_foot" in overrides:
        for side in SIDES:
            if f"{side}_foot" in overrides:
                feet[side] = int(model.body(overrides[f"{side}_foot"]).id)
    if len(feet) < 2:
        candidates = []
        for _, b in by_height:
            branch = _chain(model, root, b)[0]
            if all(_chain(model, root, c)[0] != branch for c in candidates) and b not in feet.values():
                candidates.append(b)
            if len(candidates) == 2:
                break
        taken = set(feet.values())
        candidates = [c for c in candidates if c not in taken][: 2 - len(feet)]
        if len(feet) + len(candidates) < 2:
            raise _fail(name, "has no two feet: no two legs with colliding bodies below the free-joint root")
        if not feet:
            a, b = candidates
            feet = {"left": a, "right": b} if data.xpos[a][1] >= data.xpos[b][1] else {"left": b, "right": a}
        else:
            missing = "right" if "left" in feet else "left"
            feet[missing] = candidates[0]
        found.append(
            f"feet {model.body(feet['left']).name} / {model.body(feet['right']).name} (lowest colliding)"
        )
    if abs(lowest.get(feet["left"], 0.0) - lowest.get(feet["right"], 0.0)) > 0.05:
        raise _fail(name, "has no two feet at the same height (the lowest colliding bodies differ by > 5 cm)")

    actuated = {
        int(model.actuator_trnid[a, 0])
        for a in range(model.nu)
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
    }
    legs = []
    for side in SIDES:
        chain = _chain(model, root, feet[side])
        hinges = _hinges(model, chain)
        if not hinges:
            raise _fail(name, f"{side} leg has no hinge joints")
        unactuated = [model.joint(j).name for j in hinges if j not in actuated]
        if len(unactuated) == len(hinges):
            raise _fail(name, "has no actuators on the legs")
        if unactuated:
            raise _fail(name, f"{side} leg joints without an actuator: {', '.join(unactuated)}")
        axes = {j: np.abs(data.xaxis[j]) for j in hinges}
        pitch = [j for j in hinges if int(np.argmax(axes[j])) == 1]
        roll = [j for j in hinges if int(np.argmax(axes[j])) == 0]
        if len(pitch) < 3:
            raise _fail(
                name,
                f"has no two feet: the {side} leg down to {model.body(feet[side]).name} needs hip pitch, knee"
                f" and ankle pitch hinges (found {len(pitch)} pitch hinges)",
            )
        if not roll:
            raise _fail(name, f"{side} leg: has no hip roll hinge")
        hip_pitch, knee, ankle_pitch = pitch[0], pitch[1], pitch[2]
        hip_roll = roll[0]
        ankle_roll = next((j for j in roll if hinges.index(j) > hinges.index(knee)), -1)
        legs.append(
            dict(
                chain=chain,
                hinges=hinges,
                hip_roll=hip_roll,
                hip_pitch=hip_pitch,
                knee=knee,
                ankle_pitch=ankle_pitch,
                ankle_roll=ankle_roll,
            )
        )
        if ankle_roll < 0:
            notes.append(f"{side} leg has no ankle roll: the foot cannot hold a roll moment")

    # --- torso, waist, arms -------------------------------------------------------------------------------
    leg_branches = {legs[0]["chain"][0], legs[1]["chain"][0]}
    others = [c for c in _children(model, root) if c not in leg_branches]
    if "torso" in overrides:
        torso = int(model.body(overrides["torso"]).id)
        if not _chain(model, root, torso):
            raise _fail(name, f"[robot] torso: {overrides['torso']!r} is not below the free-joint root")
    else:
        if not others:
            raise _fail(name, "has no torso: nothing above the pelvis but the legs")
        torso = max(others, key=lambda c: float(model.body_subtreemass[c]))
        while True:
            kids = [c for c in _children(model, torso) if model.body_subtreemass[c] > 0]
            if len(kids) != 1:
                break
            torso = kids[0]
        found.append(f"torso {model.body(torso).name} (where the upper body branches)")
    upper_root = _chain(model, root, torso)[0]
    waist = _hinges(model, _chain(model, root, torso))
    waist_roll = next((j for j in waist if int(np.argmax(np.abs(data.xaxis[j]))) == 0), -1)
    waist_pitch = next((j for j in waist if int(np.argmax(np.abs(data.xaxis[j]))) == 1), -1)
    arm_roots = [
        c
        for c in _children(model, torso)
        if _hinges(model, _subtree(model, c)) and abs(float((data.xpos[c] - data.xpos[torso])[1])) > 0.05
    ]
    arm_roots.sort(key=lambda c: -float(data.xpos[c][1]))
    arm_joints = [j for c in arm_roots for j in _hinges(model, _subtree(model, c))]

    # --- adaptation on the spec ---------------------------------------------------------------------------
    joint_names = {model.joint(j).name for j in range(model.njnt)}
    site_names = {s.name for s in spec.sites}
    geom_names = {g.name for g in spec.geoms}
    sensor_names = {s.name for s in spec.sensors}
    root_joint = model.joint(free[0]).name
    if not root_joint:
        root_joint = _name_free(joint_names, "root")
        spec.joints[0].name = root_joint
        notes.append(f"free joint named {root_joint!r}")

    kinds = {}
    for a, act in enumerate(spec.actuators):
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            raise _fail(name, f"actuator {act.name or a}: only joint actuators are supported")
        j = int(model.actuator_trnid[a, 0])
        if model.jnt_actfrclimited[j]:
            limit = float(np.max(np.abs(model.jnt_actfrcrange[j])))
        elif model.actuator_forcelimited[a]:
            limit = float(np.max(np.abs(model.actuator_forcerange[a])))
        elif model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE and model.actuator_ctrllimited[a]:
            limit = float(np.max(np.abs(model.actuator_ctrlrange[a])) * abs(model.actuator_gear[a, 0]))
        else:
            raise _fail(name, f"actuator {act.name or a}: no force range to make a torque motor of")
        servo = model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_NONE or model.actuator_gainprm[a, 0] != 1
        kinds["servo" if servo else "motor"] = kinds.get("servo" if servo else "motor", 0) + 1
        act.set_to_motor()
        act.gear = np.array([1.0, 0, 0, 0, 0, 0])
        act.ctrlrange = np.array([-limit, limit])
        act.ctrllimited = 1
        act.forcelimited = 0
        if not act.name:
            act.name = model.joint(j).name
    if kinds.get("servo"):
        notes.append(
            f"{kinds['servo']} position/velocity servos -> torque motors (gear 1, the joints' force ranges)"
        )
    if kinds.get("motor"):
        notes.append(f"{kinds['motor']} torque motors kept (gear 1, the same force ranges)")

    robot_geoms = leg_geoms = 0
    # the legs below their hip links also collide with the other leg
    leg_bits = {
        b: LEG_COLLISION_BITS[side]
        for side, leg in zip(SIDES, legs, strict=True)
        for b in leg["chain"][LEG_SKIPPED_BODIES:]
    }
    geom_specs = list(spec.geoms)  # compiled geom i is geom_specs[i] (before geoms are added)
    for g, gs in enumerate(geom_specs):
        body = int(model.geom_bodyid[g])
        if body != 0 and _colliding(model, g):
            gs.contype, gs.conaffinity = leg_bits.get(body, (ROBOT_CONTYPE, ROBOT_CONAFFINITY))
            gs.margin = 0.0
            robot_geoms += 1
            leg_geoms += body in leg_bits
    notes.append(f"{robot_geoms} robot collision geoms: contype 2 / conaffinity 1 (the terrain), margin 0")
    notes.append(f"{leg_geoms} leg collision geoms also collide with the other leg (as surena3's legs)")

    leg_roles = []
    for side, leg in zip(SIDES, legs, strict=True):
        foot = feet[side]
        foot_spec = spec.body(model.body(foot).name)
        geoms = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == foot and _colliding(model, g)]
        if not geoms:
            raise _fail(name, f"{side} foot {model.body(foot).name} has no colliding geom")
        points = np.concatenate([_contact_points_in_body(model, g) for g in geoms])
        bottom = float(points[:, 2].min())
        band = points[points[:, 2] <= bottom + FOOT_CONTACT_BAND_M]
        lo, hi = band[:, :2].min(axis=0), band[:, :2].max(axis=0)
        if np.any(hi - lo < 0.02):
            raise _fail(name, f"{side} foot: its contact points span less than 2 cm ({hi - lo} m)")
        half = np.array([(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, SOLE_THICKNESS_M / 2])
        centre = np.array([(hi[0] + lo[0]) / 2, (hi[1] + lo[1]) / 2, bottom + half[2]])
        kinds_f = sorted(
            {mujoco.mjtGeom(model.geom_type[g]).name.removeprefix("mjGEOM_").lower() for g in geoms}
        )
        for g in geoms:
            geom_specs[g].contype = 0
            geom_specs[g].conaffinity = 0
        sole = foot_spec.add_geom()
        sole.name = _name_free(geom_names, f"{side}_sole_geom")
        sole.type = mujoco.mjtGeom.mjGEOM_BOX
        sole.size = half
        sole.pos = centre
        sole.contype, sole.conaffinity = LEG_COLLISION_BITS[side]
        sole.margin = 0.0
        sole.condim = 3
        sole.solref = np.array([0.01, 1.0])
        sole.friction = np.array([1.0, 0.005, 0.0001])
        sole.density = 0.0
        sole.mass = 0.0
        sole.group = 3
        sole.rgba = np.array([0.3, 0.3, 0.35, 0.4])
        notes.append(
            f"{side} foot: sole box {2 * half[0]:.3f} x {2 * half[1]:.3f} m added spanning its "
            f"{len(geoms)} {'/'.join(kinds_f)} geom(s), whose collisions are turned off"
        )
        sole_site = foot_spec.add_site()
        sole_site.name = _name_free(site_names, f"{side}_sole")
        sole_site.pos = np.array([centre[0], centre[1], bottom])
        ankle = foot_spec.add_site()
        ankle.name = _name_free(site_names, f"{side}_ankle_ft")
        force = spec.add_sensor()
        force.name = _name_free(sensor_names, f"{side}_ankle_force")
        force.type = mujoco.mjtSensor.mjSENS_FORCE
        force.objtype = mujoco.mjtObj.mjOBJ_SITE
        force.objname = ankle.name
        torque = spec.add_sensor()
        torque.name = _name_free(sensor_names, f"{side}_ankle_torque")
        torque.type = mujoco.mjtSensor.mjSENS_TORQUE
        torque.objtype = mujoco.mjtObj.mjOBJ_SITE
        torque.objname = ankle.name
        jn = model.joint
        leg_roles.append(
            LegRoles(
                foot_body=model.body(foot).name,
                sole_geom=sole.name,
                sole_site=sole_site.name,
                ankle_site=ankle.name,
                ankle_force_sensor=force.name,
                ankle_torque_sensor=torque.name,
                joints=tuple(jn(j).name for j in leg["hinges"]),
                hip_roll=jn(leg["hip_roll"]).name,
                hip_pitch=jn(leg["hip_pitch"]).name,
                knee=jn(leg["knee"]).name,
                ankle_pitch=jn(leg["ankle_pitch"]).name,
                ankle_roll=jn(leg["ankle_roll"]).name if leg["ankle_roll"] >= 0 else "",
            )
        )
    notes.append("ankle force/torque sensors added at the foot bodies' origins")

    root_spec = spec.body(model.body(root).name)
    imu = root_spec.add_site()
    imu.name = _name_free(site_names, "imu")
    imu_sensors = []
    for kind, stype in (
        ("quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT),
        ("gyro", mujoco.mjtSensor.mjSENS_GYRO),
        ("accel", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
    ):
        s = spec.add_sensor()
        s.name = _name_free(sensor_names, f"imu_{kind}")
        s.type = stype
        s.objtype = mujoco.mjtObj.mjOBJ_SITE
        s.objname = imu.name
        imu_sensors.append(s.name)
    notes.append(
        f"pelvis IMU (site {imu.name!r} at the {model.body(root).name} origin: framequat, gyro,"
        " accelerometer)"
    )
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    notes.append("elliptic friction cones, impratio 10, sole solref 0.01 s")

    description = RobotDescription(
        name=name,
        mjcf_path=path,
        root_body=model.body(root).name,
        root_joint=root_joint,
        torso_body=model.body(torso).name,
        legs=(leg_roles[0], leg_roles[1]),
        waist_joints=tuple(model.joint(j).name for j in waist),
        waist_roll=model.joint(waist_roll).name if waist_roll >= 0 else "",
        waist_pitch=model.joint(waist_pitch).name if waist_pitch >= 0 else "",
        arm_joints=tuple(model.joint(j).name for j in arm_joints),
        upper_body_root=model.body(upper_root).name,
        arm_root_bodies=tuple(model.body(c).name for c in arm_roots),
        imu_site=imu.name,
        imu_quat_sensor=imu_sensors[0],
        imu_gyro_sensor=imu_sensors[1],
        imu_accel_sensor=imu_sensors[2],
        flywheel_torque_cap_Nm=None,
    )
    key_name, key_note = _standing_keyframe(spec, description, overrides.get("keyframe"))
    notes.append(key_note)
    try:
        xml = spec.to_xml()
        mujoco.MjSpec.from_string(xml).compile()
    except ValueError as exc:
        raise _fail(name, f"the adapted model does not compile: {exc}") from None
    import dataclasses

    return dataclasses.replace(
        description, stand_key=key_name, mjcf_xml=xml, adaptations=tuple(notes), discovered=tuple(found)
    )


def _soles_flat(model: mujoco.MjModel, data: mujoco.MjData, robot: RobotDescription) -> bool:
    zs, ok = [], True
    for leg in robot.legs:
        site = model.site(leg.sole_site).id
        zs.append(float(data.site_xpos[site][2]))
        ok &= float(data.site_xmat[site][8]) >= np.cos(FLAT_TOLERANCE_RAD)
    return ok and abs(zs[0] - zs[1]) < 0.002


def _standing_keyframe(spec: mujoco.MjSpec, robot: RobotDescription, wanted: str | None) -> tuple[str, str]:
    """Pick or compute the standing keyframe; add it to ``spec``; return its name and a report line."""
    model = spec.compile()
    data = mujoco.MjData(model)
    keys = [model.key(k).name for k in range(model.nkey)]
    if wanted is not None:
        if wanted not in keys:
            raise _fail(
                robot.name, f"[robot] keyframe: no keyframe {wanted!r} (keyframes: {', '.join(keys) or '-'})"
            )
        return wanted, f"keyframe {wanted!r} used as given ([robot] keyframe)"
    own_key = False
    q = model.qpos0.copy()
    if "stand" in keys:
        mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
        mujoco.mj_forward(model, data)
        if _soles_flat(model, data, robot):
            own_key = True
            q = data.qpos.copy()
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    per_leg = []
    for leg in robot.legs:
        signs = [
            1.0 if data.xaxis[model.joint(j).id][1] >= 0 else -1.0
            for j in (leg.hip_pitch, leg.knee, leg.ankle_pitch)
        ]
        per_leg.append(
            ([int(model.joint(j).qposadr[0]) for j in (leg.hip_pitch, leg.knee, leg.ankle_pitch)], signs)
        )
    sole_ids = [model.site(leg.sole_site).id for leg in robot.legs]
    root = model.body(robot.root_body).id

    def pose(k: float, lean: float) -> np.ndarray:
        out = q.copy()
        for (hip, knee, ankle), (sh, sk, sa) in per_leg:
            out[hip] += sh * (-0.5 * k + lean)
            out[knee] += sk * k
            out[ankle] += sa * (-0.5 * k - lean)
        return out

    def com_over_soles(k: float, lean: float) -> tuple[float, float]:
        data.qpos[:] = pose(k, lean)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        soles = np.mean([data.site_xpos[s] for s in sole_ids], axis=0)
        com = data.subtree_com[root]
        return float(com[2] - soles[2]), float(com[0] - soles[0])

    def balanced(k: float) -> float:
        lean = 0.0
        for _ in range(30):
            _, ex = com_over_soles(k, lean)
            if abs(ex) < 1e-7:
                break
            _, ex2 = com_over_soles(k, lean + 1e-5)
            lean -= ex / ((ex2 - ex) / 1e-5)
        return lean

    if own_key:  # the model's own standing pose, leaned (hip / ankle pitch, soles flat) over the soles
        lean = balanced(0.0)
        qpos = pose(0.0, lean)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        qpos[0:3] -= np.mean([data.site_xpos[s] for s in sole_ids], axis=0)
        spec.key("stand").qpos = qpos
        return "stand", (
            f"keyframe 'stand' of the model used (soles flat), hip / ankle pitch leaned {lean:+.4f} rad"
            " to put the CoM over the soles' midpoint"
        )
    straight, _ = com_over_soles(0.0, balanced(0.0))
    target = STAND_COM_FRACTION * straight
    lo, hi = 0.0, 1.5
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        h, _ = com_over_soles(mid, balanced(mid))
        lo, hi = (mid, hi) if h > target else (lo, mid)
    k = 0.5 * (lo + hi)
    lean = balanced(k)
    qpos = pose(k, lean)
    for j in range(1, model.njnt):
        if model.jnt_limited[j]:
            a = qpos[model.jnt_qposadr[j]]
            lo_j, hi_j = model.jnt_range[j]
            if not lo_j <= a <= hi_j:
                raise _fail(robot.name, f"computed standing pose puts {model.joint(j).name} out of its range")
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    soles = np.mean([data.site_xpos[s] for s in sole_ids], axis=0)
    qpos[0:3] -= soles
    key = spec.add_key()
    name = "stand" if "stand" not in keys else "surena_sim_stand"
    key.name = name
    key.qpos = qpos
    key.time = 0.0
    h, _ = com_over_soles(k, lean)
    return name, (
        f"keyframe {name!r} computed: knees bent {k:.3f} rad, CoM {h:.3f} m above the soles "
        f"({STAND_COM_FRACTION:g} of straight-leg), over the soles' midpoint"
    )
