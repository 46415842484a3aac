"""``surena-sim bench``: the performance benchmarks (MPC solve times, the full-body control tick)."""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import platform
from pathlib import Path
from typing import Any

from surena_sim.output.atomic import atomic_write_text

_LOG = logging.getLogger(__name__)

BENCHMARKS = {
    "mpc": ("surena_sim.bench_mpc", "run_mpc_benchmark"),
    "wbc": ("surena_sim.bench_wbc", "run_wbc_benchmarks"),
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``bench``."""
    parser = sub.add_parser("bench", help="performance benchmarks", description=__doc__)
    parser.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    parser.add_argument(
        "--only", choices=sorted(BENCHMARKS), action="append", default=None, help="run only this benchmark"
    )
    parser.set_defaults(func=_main)


def run_benchmarks(names: list[str] | None = None) -> dict[str, Any]:
    """Run the named benchmarks (all by default) and return their results keyed by name."""
    results: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "processor": platform.machine()}
    }
    for name in names or sorted(BENCHMARKS):
        module_name, func_name = BENCHMARKS[name]
        func = getattr(importlib.import_module(module_name), func_name)
        _LOG.info("running benchmark %s", name)
        results[name] = func()
    return results


def _main(args: argparse.Namespace) -> int:
    results = run_benchmarks(args.only)
    text = json.dumps(results, indent=2, default=float)
    print(text)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.json, text + "\n")
    return 0
