"""``--robot ROBOT``, shared by ``run``, ``stress``, ``view`` and ``model``: a ``[robot]`` override."""

from __future__ import annotations

import argparse
import json

ROBOT_HELP = (
    "robot: a registered name (surena3, the default; see `list`), a robot_descriptions module name"
    " (g1_mj_description) or an MJCF path; same as --set robot.name=... / robot.path=..."
)


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """Register ``--robot ROBOT`` on a subcommand's parser."""
    parser.add_argument("--robot", metavar="ROBOT", default=None, help=ROBOT_HELP)


def robot_overrides(robot: str | None) -> list[str]:
    """Return the ``--set`` overrides ``--robot ROBOT`` stands for (none without it)."""
    if robot is None:
        return []
    from surena_sim.robots.registry import _looks_like_path

    key = "robot.path" if _looks_like_path(robot) else "robot.name"
    return [f"{key}={json.dumps(robot)}"]
