"""Command-line interface: ``surena-sim run | view | stress | list | bench | model``.

Each subcommand lives in its own module under ``surena_sim.commands`` with ``add_parser(subparsers)``,
which registers its arguments and sets ``func`` (``args -> exit code``). Errors a user can cause are
:class:`~surena_sim.errors.SurenaError`: they print one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from surena_sim.errors import SurenaError

SUBCOMMANDS = ("run", "view", "stress", "list", "bench", "model")


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(prog="surena-sim", description="Humanoid push-recovery bench.")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{" + ",".join(SUBCOMMANDS) + "}")
    for name in SUBCOMMANDS:
        importlib.import_module(f"surena_sim.commands.{name}").add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``surena-sim`` program; returns its exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one-line usage error
        return int(exc.code or 0) if exc.code in (0, None) else 2
    logging.basicConfig(
        level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
    except SurenaError as exc:
        print(f"surena-sim: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("surena-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
