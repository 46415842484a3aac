"""The robot a scenario runs: its ``[robot]`` section resolved to a :class:`RobotDescription`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from surena_sim.robots.description import RobotDescription
from surena_sim.robots.registry import resolve_robot

if TYPE_CHECKING:
    from surena_sim.scenario import Scenario


def robot_for(scenario: Scenario) -> RobotDescription:
    """Return the description of the robot ``scenario`` names (``[robot]``, default ``surena3``)."""
    spec = getattr(scenario, "robot", None)
    if spec is None:
        return resolve_robot(None)
    return resolve_robot(spec.ref, spec.overrides)
