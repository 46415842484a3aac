"""``surena-sim run SCENARIO``: one scenario in closed loop; writes summary.json, trace.csv, plot.png, video.

Exit codes: 0 recovered, 1 ran but did not recover, 2 bad input (one line on stderr naming file and field).
"""

from __future__ import annotations

import argparse
import os
import sys

from surena_sim.commands.robot_arg import add_robot_argument, robot_overrides

# Off-screen rendering backend: must be chosen before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
if os.environ["MUJOCO_GL"] == "egl":
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``run``."""
    p = subparsers.add_parser(
        "run",
        help="run one scenario (exit 0 recovered, 1 not recovered, 2 bad input)",
        description=__doc__,
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file or a bundled name (see `list`)")
    p.add_argument(
        "--controller", metavar="NAME", default=None, help="registered controller replacing the scenario's"
    )
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output folder (default runs/<scenario>-<controller>)"
    )
    p.add_argument(
        "--video", action=argparse.BooleanOptionalAction, default=False, help="also write video.mp4"
    )
    p.add_argument(
        "--seed", metavar="N", type=int, default=None, help="seed of every random draw (default: scenario)"
    )
    p.add_argument("--duration", metavar="S", default=None, help="shortcut for --set duration=S")
    add_robot_argument(p)
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a scenario key: dotted KEY (push.0.force, terrain.friction,"
        ' controller.params.horizon), TOML VALUE ([200.0, 0, 0], 0.8, "rock"); repeatable',
    )
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Run the scenario, print where the files are and the verdict; return the exit code."""
    from surena_sim.runner import run

    overrides = robot_overrides(args.robot) + list(args.overrides)
    if args.duration is not None:
        overrides.insert(0, f"duration={args.duration}")
    result = run(
        args.scenario,
        controller=args.controller,
        out_dir=args.out,
        video=args.video,
        overrides=overrides,
        seed=args.seed,
    )
    s = result.summary
    verdict = "recovered" if result.recovered else f"NOT recovered: {s['failure']}"
    rtf = s.get("real_time_factor")
    speed = f", {rtf:.2f}x real time" if rtf else ""
    what = f"{s['scenario']} / {s['controller']} on {s['plant']}"
    print(f"{what}: {verdict} ({s['sim_time_s']:.2f} s simulated{speed})")
    for key in ("summary", "trace", "plot", "video"):
        if key in result.paths:
            print(f"  {key:8s} {result.paths[key]}")
    sys.stdout.flush()
    return 0 if result.recovered else 1
