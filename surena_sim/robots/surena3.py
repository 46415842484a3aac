"""The built-in SURENA III-like robot (``models/surena3.xml``): its roles, named once.

The model already has everything the bench needs (torque motors, ankle force/torque sensors, a pelvis IMU,
box soles, keyframe ``stand``), so it is used as it is, without adaptation.
"""

from __future__ import annotations

from surena_sim.paths import robot_xml
from surena_sim.robots.description import SIDES, LegRoles, RobotDescription

NAME = "surena3"

PAPER_TORQUE_LIMIT_NM = 190.0
"""The paper's flywheel torque limit (Table I), in [N m]: a cap on the per-axis limits from the motors."""

PAPER_ANGLE_LIMIT_RAD = 1.5
"""The paper's hip limit, in [rad]: the largest lean of the upper body, whatever its direction (a disc)."""

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
WAIST_JOINTS = ("waist_yaw", "waist_pitch", "waist_roll")
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")


def _leg(side: str) -> LegRoles:
    return LegRoles(
        foot_body=f"{side}_foot",
        sole_geom=f"{side}_sole_geom",
        sole_site=f"{side}_sole",
        ankle_site=f"{side}_ankle_ft",
        ankle_force_sensor=f"{side}_ankle_force",
        ankle_torque_sensor=f"{side}_ankle_torque",
        joints=tuple(f"{side}_{j}" for j in LEG_JOINTS),
        hip_roll=f"{side}_hip_roll",
        hip_pitch=f"{side}_hip_pitch",
        knee=f"{side}_knee",
        ankle_pitch=f"{side}_ankle_pitch",
        ankle_roll=f"{side}_ankle_roll",
    )


def describe() -> RobotDescription:
    """Return the description of ``models/surena3.xml`` (the ``surena_sim.robots`` entry ``surena3``)."""
    return RobotDescription(
        name=NAME,
        mjcf_path=robot_xml(),
        root_body="pelvis",
        root_joint="root",
        torso_body="torso",
        legs=(_leg("left"), _leg("right")),
        waist_joints=WAIST_JOINTS,
        waist_roll="waist_roll",
        waist_pitch="waist_pitch",
        arm_joints=tuple(f"{s}_{j}" for s in SIDES for j in ARM_JOINTS),
        upper_body_root="waist_yaw_link",
        arm_root_bodies=("left_shoulder_pitch_link", "right_shoulder_pitch_link"),
        stand_key="stand",
        imu_site="imu",
        imu_quat_sensor="imu_quat",
        imu_gyro_sensor="imu_gyro",
        imu_accel_sensor="imu_accel",
        flywheel_torque_cap_Nm=PAPER_TORQUE_LIMIT_NM,
        flywheel_angle_cap_rad=PAPER_ANGLE_LIMIT_RAD,
    )
