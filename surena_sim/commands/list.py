"""``surena-sim list``: the bundled scenarios and the registered controllers, one line each."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``list``."""
    p = subparsers.add_parser(
        "list", help="bundled scenarios and registered controllers", description=__doc__
    )
    p.set_defaults(func=main)


def lines() -> list[str]:
    """Return the lines ``list`` prints: ``scenario NAME  description``, ``controller NAME  target [ok]``."""
    from surena_sim.controller import discover_controllers
    from surena_sim.scenario import list_bundled

    out = []
    scenarios = list_bundled()
    entries = discover_controllers()
    width = max([len(n) for n, _ in scenarios] + [len(n) for n in entries] + [8])
    for name, description in scenarios:
        out.append(f"scenario    {name:{width}s}  {description}")
    for name, entry in entries.items():
        status = f"BROKEN: {entry.error}" if entry.error else "ok"
        out.append(f"controller  {name:{width}s}  {entry.value}  [{status}]")
    return out


def main(args: argparse.Namespace) -> int:
    """Print the lines; exit code 0 (broken plugins are listed, not fatal)."""
    for line in lines():
        print(" ".join(line.split("\n")))
    return 0
