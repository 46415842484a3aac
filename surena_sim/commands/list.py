"""``surena-sim list``: the bundled scenarios, the registered controllers and robots, one line each."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``list``."""
    p = subparsers.add_parser(
        "list", help="bundled scenarios and registered controllers", description=__doc__
    )
    p.set_defaults(func=main)


def lines() -> list[str]:
    """Return the lines ``list`` prints, one per scenario, controller and robot.

    ``scenario NAME  description``, ``controller NAME  target [ok]``, ``robot NAME  target`` (robots are
    not loaded: a Menagerie robot needs its asset package).
    """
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
    for name, target in robot_entries().items():
        out.append(f"robot       {name:{width}s}  {target}")
    return out


def robot_entries() -> dict[str, str]:
    """Return the registered robots (group ``surena_sim.robots``, built-ins too) and their targets."""
    from importlib import metadata

    from surena_sim.robots.registry import _BUILTIN, ENTRY_POINT_GROUP

    entries = dict(_BUILTIN)
    entries.update({ep.name: ep.value for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)})
    return dict(sorted(entries.items()))


def main(args: argparse.Namespace) -> int:
    """Print the lines; exit code 0 (broken plugins are listed, not fatal)."""
    for line in lines():
        print(" ".join(line.split("\n")))
    return 0
