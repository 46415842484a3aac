"""``surena-sim view SCENARIO``: the scenario live in MuJoCo's interactive viewer; push the robot yourself.

Paced to real time (the status text shows the factor when the machine cannot keep up), with the CP, CoP,
CMP and CoM markers and the support polygon in the scene. Keys: Enter replays the scenario's push, the
arrows push forward / backward / left / right, Space pauses, Backspace resets; Ctrl + right drag pulls the
body double-clicked (a push the controller is not told about). Exit codes: with --duration S, 0 recovered
and 1 not after S simulated seconds; without, 0 when the window is closed; 2 bad input or no display.
"""

from __future__ import annotations

import argparse

from surena_sim.commands.robot_arg import add_robot_argument, robot_overrides


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``view``."""
    p = subparsers.add_parser(
        "view",
        help="watch a scenario live in MuJoCo's viewer and push the robot (needs a display)",
        description=__doc__,
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file or a bundled name (see `list`)")
    p.add_argument(
        "--controller", metavar="NAME", default=None, help="registered controller replacing the scenario's"
    )
    p.add_argument(
        "--seed", metavar="N", type=int, default=None, help="seed of every random draw (default: scenario)"
    )
    p.add_argument(
        "--duration",
        metavar="S",
        type=float,
        default=None,
        help="close after S simulated seconds with the verdict (exit 0 recovered, 1 not)",
    )
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a scenario key, as for `run` (dotted KEY, TOML VALUE); repeatable",
    )
    add_robot_argument(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Open the viewer; return its exit code."""
    from surena_sim.viewer import view

    return view(
        args.scenario,
        controller=args.controller,
        overrides=robot_overrides(args.robot) + list(args.overrides),
        seed=args.seed,
        duration_s=args.duration,
    )
