"""The controllers' model of the robot with ``[mismatch]`` applied (the simulated robot is unchanged).

The balance controller's reduced-model parameters and the whole-body layer's and the estimator's
Pinocchio model get every body's mass scaled by ``mass_scale``, every rotational inertia (about the body's
CoM) by ``inertia_scale``, and the trunk's (the robot's torso body) CoM moved by ``com_offset`` in its frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from surena_sim import robot as rb
from surena_sim.robots.description import RobotDescription
from surena_sim.scenario import MismatchSpec
from surena_sim.state import RobotParams


def mismatched_pinocchio_model(mismatch: MismatchSpec, base=None, robot: RobotDescription | None = None):
    """Return a copy of the Pinocchio model ``base`` with ``mismatch`` applied.

    ``base`` defaults to :func:`surena_sim.robot.pinocchio_model`; it is returned itself when the mismatch is
    the identity (treat it as read-only). ``robot`` names the torso (default surena3).
    """
    robot = rb.default_robot() if robot is None else robot
    base = rb.pinocchio_model(robot=robot) if base is None else base
    if mismatch.is_identity:
        return base
    model = base.copy()
    torso_joint = model.frames[model.getFrameId(robot.torso_body)].parentJoint
    torso_frame = model.frames[model.getFrameId(robot.torso_body)]
    offset_in_joint = torso_frame.placement.rotation @ np.asarray(mismatch.com_offset, dtype=float)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        lever = np.array(inertia.lever)
        if j == torso_joint:
            lever = lever + offset_in_joint
        model.inertias[j] = pin.Inertia(
            float(inertia.mass) * mismatch.mass_scale,
            lever,
            np.array(inertia.inertia) * mismatch.inertia_scale,
        )
    return model


def mismatched_robot_params(robot: RobotParams, mismatch: MismatchSpec) -> RobotParams:
    """Return the reduced-model parameters the controllers believe: mass and flywheel inertia scaled."""
    if mismatch.is_identity:
        return robot
    return dataclasses.replace(
        robot,
        mass_kg=robot.mass_kg * mismatch.mass_scale,
        flywheel_inertia_kgm2=tuple(  # type: ignore[arg-type]
            float(x) * mismatch.mass_scale * mismatch.inertia_scale for x in robot.flywheel_inertia_kgm2
        ),
    )
