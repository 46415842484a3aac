"""``surena-sim model``: print the robot model's parameter table as built (markdown by default)."""

from __future__ import annotations

import argparse
import sys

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
    """Print the table of the bundled model; exit code 0."""
    sys.stdout.write(format_table(parameter_table(load_mujoco_model()), markdown=args.markdown) + "\n")
    return 0
