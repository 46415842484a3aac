"""``surena-sim model [--robot ROBOT]``: print the robot's parameter table as built (markdown by default).

For a foreign MJCF the table is followed by what was adapted (motors, sole boxes, sensors, keyframe) and which
roles were found from the model.
"""

from __future__ import annotations

import argparse
import sys

from surena_sim.commands.robot_arg import add_robot_argument
from surena_sim.robot import load_mujoco_model, parameter_table


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``model`` subcommand."""
    p = subparsers.add_parser("model", help="print the robot model's parameters (mass, CoM, inertia, joints)")
    p.add_argument(
        "--markdown",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="markdown table (default) or plain aligned text (--no-markdown)",
    )
    add_robot_argument(p)
    p.set_defaults(func=run)


def format_table(rows: list[tuple[str, str, str]], markdown: bool = True) -> str:
    """Format the rows ``(quantity, value, note)`` as a markdown table or as aligned plain text."""
    header = ("quantity", "value", "note")
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|---|---|---|"]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(3)]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in [header, *rows]
    )


def run(args: argparse.Namespace) -> int:
    """Print the table of the robot (default the bundled surena3); exit code 0."""
    from surena_sim.robots import resolve_robot

    robot = resolve_robot(getattr(args, "robot", None))
    rows = parameter_table(load_mujoco_model(robot=robot), robot)
    if robot.adaptations or robot.discovered:
        rows = [("robot", robot.name, str(robot.mjcf_path)), *rows]
        rows += [("adapted", "-", note) for note in robot.adaptations]
        rows += [("role found", "-", note) for note in robot.discovered]
    sys.stdout.write(format_table(rows, markdown=args.markdown) + "\n")
    return 0
