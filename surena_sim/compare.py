"""The README comparison table: the paper scenarios for every built-in controller.

``python -m surena_sim.compare [--plant mujoco|lipm]`` (``make compare``) runs each paper scenario with each
controller, prints a markdown table (recovered, peak flywheel torque, final CP error, settle time) and writes
it, with the command that made it, to ``docs/sections/comparison.md`` (atomically).
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)

PAPER_SCENARIOS = ("paper-double-support", "paper-lumber", "paper-rock")
BUILT_IN_CONTROLLERS = ("cp_mpc", "cp_cmp", "ankle_cp")
DEFAULT_OUTPUT = Path("docs") / "sections" / "comparison.md"


@dataclass(frozen=True)
class CompareTask:
    """One run of the table: ``scenario`` name, ``controller`` name, ``plant`` name."""

    scenario: str
    controller: str
    plant: str


def run_one(task: CompareTask) -> dict[str, Any]:
    """Run one scenario (no files written) and return its summary."""
    from surena_sim import runner

    result = runner.run(
        task.scenario,
        controller=task.controller,
        overrides=[f'sim.plant="{task.plant}"'],
        write_outputs=False,
        progress=False,
    )
    return result.summary


def _fmt(value: Any, scale: float = 1.0, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{float(value) * scale:.{digits}f}"


def table_markdown(rows: Sequence[tuple[CompareTask, dict[str, Any]]]) -> str:
    """Return the markdown table of the summaries."""
    lines = [
        "| Scenario | Controller | Recovered | Peak flywheel torque x / y [N m] | Final CP error [mm] "
        "| Settle time [s] |",
        "|---|---|---|---|---|---|",
    ]
    for task, s in rows:
        torque = s.get("max_flywheel_torque_Nm") or [None, None]
        recovered = "yes" if s.get("recovered") else f"no ({s.get('failure') or 'not recovered'})"
        lines.append(
            f"| {task.scenario} | {task.controller} | {recovered} | {_fmt(torque[0], digits=0)} / "
            f"{_fmt(torque[1], digits=0)} | {_fmt(s.get('final_cp_error_m'), 1000.0, 1)} | "
            f"{_fmt(s.get('settle_time_s'), digits=2)} |"
        )
    return "\n".join(lines) + "\n"


def section_markdown(table: str, plant: str, command: str) -> str:
    """Return the README section around the table."""
    plant_words = {
        "mujoco": "the full-body robot in MuJoCo (whole-body QP, contacts)",
        "lipm": "the abstract LIPM + flywheel model (the paper's reduced model)",
    }.get(plant, plant)
    return (
        "## Comparison of the built-in controllers\n\n"
        f"The paper's three scenarios for each built-in controller, on {plant_words}. Regenerate with "
        f"`{command}`.\n\n"
        f"{table}\n"
        "Peak flywheel torque is the largest measured centroidal angular-momentum rate per axis; the final "
        "CP error is `|xi - xi_ref|` at the end of the run; the settle time is how long after the push ends "
        "the CP error stays below 2 cm for good. `ankle_cp` uses the CoP alone, so on the rock (a point: the "
        "CoP cannot move) any push is lost; `cp_cmp` is instantaneous CP feedback into the CMP "
        "(non-predictive hip + ankle); `cp_mpc` is the paper's capture-point MPC.\n"
    )


def compare(
    plant: str,
    scenarios: Sequence[str] = PAPER_SCENARIOS,
    controllers: Sequence[str] = BUILT_IN_CONTROLLERS,
    workers: int | None = None,
) -> list[tuple[CompareTask, dict[str, Any]]]:
    """Run every (scenario, controller) on ``plant``; rows in scenario-then-controller order."""
    from surena_sim.plants import plant_available
    from surena_sim.stress.backends import make_backend

    problem = plant_available(plant)
    if problem is not None:
        raise SurenaError(f"--plant {plant}: {problem}")
    tasks = [CompareTask(s, c, plant) for s in scenarios for c in controllers]
    n = max(1, min(len(tasks), workers or os.cpu_count() or 1))
    backend = make_backend("serial" if n == 1 else "process", n)
    try:
        futures = [backend.submit(run_one, t) for t in tasks]
        return [(t, f.result()) for t, f in zip(tasks, futures, strict=True)]
    finally:
        backend.close()


def main(argv: list[str] | None = None) -> int:
    """``python -m surena_sim.compare``: print the table and write the README section."""
    parser = argparse.ArgumentParser(prog="python -m surena_sim.compare", description=__doc__.splitlines()[0])
    parser.add_argument("--plant", choices=("mujoco", "lipm"), default="mujoco", help="plant to run on")
    parser.add_argument("--controllers", default=",".join(BUILT_IN_CONTROLLERS), help="comma-separated names")
    parser.add_argument("--scenarios", default=",".join(PAPER_SCENARIOS), help="comma-separated scenarios")
    parser.add_argument("--workers", type=int, default=None, help="parallel runs (default: cores)")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT, help="markdown file to write")
    parser.add_argument("--no-write", action="store_true", help="print the table only")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        rows = compare(
            args.plant,
            [s for s in args.scenarios.split(",") if s],
            [c for c in args.controllers.split(",") if c],
            args.workers,
        )
    except SurenaError as exc:
        print(f"surena_sim.compare: {exc}", file=sys.stderr)
        return 2
    table = table_markdown(rows)
    print(table, end="")
    if not args.no_write:
        from surena_sim.output.atomic import atomic_write_text

        command = (
            "make compare" if args.plant == "mujoco" else f"python -m surena_sim.compare --plant {args.plant}"
        )
        atomic_write_text(args.output, section_markdown(table, args.plant, command))
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
