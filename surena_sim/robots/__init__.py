"""Robots: the description of a humanoid (roles, MJCF), the registry, and adapting a foreign MJCF.

- :mod:`~surena_sim.robots.description`: :class:`RobotDescription` (one frozen object per robot).
- :mod:`~surena_sim.robots.surena3`: the built-in SURENA III-like robot.
- :mod:`~surena_sim.robots.registry`: ``resolve_robot(ROBOT)`` for registered names (entry-point group
  ``surena_sim.robots``), MJCF paths and ``robot_descriptions`` modules.
- :mod:`~surena_sim.robots.adapt`: roles found from a foreign model and its honest adaptation.
"""

from surena_sim.robots.description import SIDES, LegRoles, RobotDescription
from surena_sim.robots.registry import (
    DEFAULT_ROBOT,
    ENTRY_POINT_GROUP,
    registered_robot_names,
    resolve_robot,
)

__all__ = [
    "DEFAULT_ROBOT",
    "ENTRY_POINT_GROUP",
    "SIDES",
    "LegRoles",
    "RobotDescription",
    "registered_robot_names",
    "resolve_robot",
]
