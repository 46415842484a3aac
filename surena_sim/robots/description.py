"""The robot description: one frozen object holding the MJCF source and every role the package needs.

A :class:`RobotDescription` names the model's parts by their roles (the free-joint root, the two feet and
their sole geometry, the torso, the leg / waist / arm joint groups, the sensors) and carries the MJCF it was
built from, possibly adapted (:mod:`surena_sim.robots.adapt`: torque motors, ankle force/torque sensors, a
pelvis IMU, a sole box, a standing keyframe). Every other module reads the robot through it: no module
outside :mod:`surena_sim.robots` names a joint or a body of a particular robot.

What is measured from the model (mass, CoM height in the standing keyframe, foot size, joint and torque
limits, the reduced-model parameters) is computed by :mod:`surena_sim.robot` from the compiled model of a
description (:meth:`RobotDescription.mujoco_model`), never typed in.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from surena_sim.errors import ModelError

SIDES = ("left", "right")


@dataclass(frozen=True)
class LegRoles:
    """The joints and parts of one leg, by name.

    Attributes:
        foot_body: the foot body (carries the sole, the ankle sensor site and the sole site).
        sole_geom: the sole box geom the foot stands on (a box: its bottom face is the footprint).
        sole_site: a site at the centre of the sole's bottom face, axes along the sole box.
        ankle_site: the site of the ankle force/torque sensor, in the foot body.
        ankle_force_sensor, ankle_torque_sensor: the ``<force>`` / ``<torque>`` sensors at ``ankle_site``.
        joints: every hinge of the leg, root to foot.
        hip_roll, hip_pitch, knee, ankle_pitch: the named hinges (hip pitch is the summary's hip angle).
        ankle_roll: the ankle roll hinge; ``""`` when the leg has none (then the foot cannot roll).

    """

    foot_body: str
    sole_geom: str
    sole_site: str
    ankle_site: str
    ankle_force_sensor: str
    ankle_torque_sensor: str
    joints: tuple[str, ...]
    hip_roll: str
    hip_pitch: str
    knee: str
    ankle_pitch: str
    ankle_roll: str = ""


@dataclass(frozen=True)
class RobotDescription:
    """A humanoid for the bench: its MJCF and its roles.

    Attributes:
        name: how the robot is called (registry name or the MJCF file's stem).
        mjcf_path: the MJCF file it was built from, in [path].
        root_body: the body of the free joint (the pelvis); root_joint: the free joint.
        torso_body: the trunk body whose tilt the summary reports and the whole-body layer holds.
        legs: ``(left, right)`` :class:`LegRoles`.
        waist_joints: hinges between the pelvis and the torso (may be empty).
        waist_roll, waist_pitch: the waist hinges tilting the upper body about x / y (``""`` if none).
        arm_joints: hinges of both arms.
        upper_body_root: the body whose subtree is the upper body (trunk + arms), for the flywheel inertia.
        arm_root_bodies: the first body of each arm (their subtrees are the arms).
        stand_key: the standing keyframe (feet flat on z = 0).
        imu_site: the IMU site on the root body, at its origin; imu_quat_sensor, imu_gyro_sensor,
            imu_accel_sensor: its ``framequat`` / ``gyro`` / ``accelerometer`` sensors.
        flywheel_torque_cap_Nm: a cap on the flywheel torque limits from the motors, in [N m] (``None``:
            the motors' own limits).
        flywheel_angle_cap_rad: a cap on the flywheel angle limits from the joint ranges, in [rad].
        mjcf_xml: the adapted model as MJCF text (``None``: ``mjcf_path`` is used as it is).
        adaptations: one line per change made to the source model (``surena-sim model`` prints them).
        discovered: one line per role found from the model rather than given.

    """

    name: str
    mjcf_path: Path
    root_body: str
    root_joint: str
    torso_body: str
    legs: tuple[LegRoles, LegRoles]
    waist_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    upper_body_root: str
    arm_root_bodies: tuple[str, ...]
    waist_roll: str = ""
    waist_pitch: str = ""
    stand_key: str = "stand"
    imu_site: str = "imu"
    imu_quat_sensor: str = "imu_quat"
    imu_gyro_sensor: str = "imu_gyro"
    imu_accel_sensor: str = "imu_accel"
    flywheel_torque_cap_Nm: float | None = None
    flywheel_angle_cap_rad: float = 1.5
    mjcf_xml: str | None = field(default=None, repr=False)
    adaptations: tuple[str, ...] = ()
    discovered: tuple[str, ...] = ()

    # --- roles ---------------------------------------------------------------------------------------
    def leg(self, side: str) -> LegRoles:
        """Return the :class:`LegRoles` of ``side`` (``"left"`` / ``"right"``)."""
        if side not in SIDES:
            raise KeyError(f"unknown side {side!r}; valid: {', '.join(SIDES)}")
        return self.legs[SIDES.index(side)]

    def hip_pitch_joint(self, side: str) -> str:
        """Return the hip pitch hinge of ``side`` (the summary's ``max_hip_pitch_rad``)."""
        return self.leg(side).hip_pitch

    @property
    def leg_joints(self) -> tuple[str, ...]:
        """Every leg hinge, left leg then right leg."""
        return self.legs[0].joints + self.legs[1].joints

    # --- the model -----------------------------------------------------------------------------------
    def mujoco_spec(self) -> mujoco.MjSpec:
        """Return a fresh ``MjSpec`` of the robot alone, as adapted (parsed anew per call: edit it freely)."""
        try:
            if self.mjcf_xml is not None:
                spec = mujoco.MjSpec.from_string(self.mjcf_xml)
            else:
                spec = mujoco.MjSpec.from_file(str(self.mjcf_path))
        except ValueError as exc:
            raise ModelError(f"robot {self.name}: {self.mjcf_path}: does not compile: {exc}") from exc
        return spec

    def mujoco_model(self) -> mujoco.MjModel:
        """Return the compiled robot alone (cached per description; treat it as read-only)."""
        return _compiled(self)

    def model_file(self) -> Path:
        """Return a file holding the (adapted) MJCF, for readers that need a path (Pinocchio).

        The source file itself when nothing was adapted; otherwise the adapted text, written once per
        content (atomically) into the user's cache folder (``$XDG_CACHE_HOME/surena-sim/robots``).
        """
        if self.mjcf_xml is None:
            return self.mjcf_path
        return _cached_xml_file(self.name, self.mjcf_xml)


@functools.lru_cache(maxsize=8)
def _compiled(robot: RobotDescription) -> mujoco.MjModel:
    try:
        return robot.mujoco_spec().compile()
    except ValueError as exc:
        raise ModelError(f"robot {robot.name}: {robot.mjcf_path}: does not compile: {exc}") from exc


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "surena-sim" / "robots"


def _cached_xml_file(name: str, xml: str) -> Path:
    digest = hashlib.sha256(xml.encode()).hexdigest()[:16]
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    folder = _cache_dir()
    path = folder / f"{safe}-{digest}.xml"
    if path.is_file():
        return path
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{safe}-", suffix=".xml")
    with os.fdopen(fd, "w") as fh:
        fh.write(xml)
    os.replace(tmp, path)
    return path
