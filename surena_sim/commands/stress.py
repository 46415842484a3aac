"""``surena-sim stress``: the largest recoverable push per direction, against the analytic bound.

Per direction a bisection on the push magnitude (horizontal, at the CoM, ``--push-duration`` long, from 1 s
into the run, judged by the run's own verdict over the 5 s after the push); directions run in parallel on a
process pool (default: one process per core) or a Dask cluster (``--backend dask``: a local cluster of
``--workers`` processes, or the one at ``--scheduler ADDRESS``).
Writes ``stress.csv``, ``stress.json``, ``stress.png`` and the journal ``journal.jsonl`` into ``--out``;
``--resume`` continues an interrupted sweep from its journal.

``--vary KEY=V1,V2,...`` runs the map once per value of a scenario key (``--set KEY=V``), each in
``--out``/vary/KEY=V/ with its own journal, and writes ``robustness.csv`` and ``robustness.png`` (capacity
against the value) into ``--out``.
"""

from __future__ import annotations

import argparse
import logging
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from surena_sim.commands.robot_arg import add_robot_argument, robot_overrides
from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``stress``."""
    from surena_sim.stress import sweep

    p = sub.add_parser(
        "stress",
        help="largest recoverable push per direction (bisection), against the analytic bound",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", metavar="SCENARIO", help="TOML file or bundled scenario name")
    p.add_argument(
        "--controller", metavar="NAME", default=None, help="registered controller (default: the scenario's)"
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--directions",
        metavar="K",
        type=int,
        default=None,
        help=f"K directions evenly spread from 0 deg (default {sweep.DEFAULT_DIRECTIONS})",
    )
    where.add_argument(
        "--angles", metavar="DEG,DEG,...", default=None, help="explicit push directions in degrees"
    )
    how_long = p.add_mutually_exclusive_group()
    how_long.add_argument(
        "--push-duration",
        metavar="S",
        type=float,
        default=None,
        help=f"push duration in s (default {sweep.DEFAULT_PUSH_DURATION_S})",
    )
    how_long.add_argument(
        "--durations", metavar="S,S,...", default=None, help="sweep several push durations (the impulse view)"
    )
    p.add_argument(
        "--push-body",
        metavar="BODY",
        default="com",
        help="where the push acts: com (default, the paper's), pelvis, torso or a body of the robot model",
    )
    p.add_argument(
        "--push-point",
        metavar="X,Y,Z",
        default=None,
        help="point of application in --push-body's frame, in m (default: its origin)",
    )
    p.add_argument(
        "--max-force",
        metavar="N",
        type=float,
        default=None,
        help=f"upper end of each search in N (default {sweep.DEFAULT_MAX_FORCE_FACTOR:g} x the bound)",
    )
    p.add_argument(
        "--tolerance",
        metavar="N",
        type=float,
        default=sweep.DEFAULT_TOLERANCE_N,
        help="bisection tolerance in N",
    )
    p.add_argument(
        "--settle",
        metavar="S",
        type=float,
        default=sweep.DEFAULT_SETTLE_S,
        help="simulated time after the push, in s (>= 5 for a judged run)",
    )
    p.add_argument(
        "--workers", metavar="N", type=int, default=None, help="processes of the pool (default: cores)"
    )
    p.add_argument(
        "--backend", choices=("serial", "process", "dask"), default="process", help="where runs execute"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="Dask scheduler, e.g. tcp://10.0.0.5:8786 (default with --backend dask: a local cluster)",
    )
    p.add_argument(
        "--out", metavar="DIR", type=Path, default=None, help="output folder (default runs/stress-...)"
    )
    p.add_argument("--resume", action="store_true", help="continue the sweep journaled in --out")
    p.add_argument(
        "--overlay",
        metavar="DIR",
        type=Path,
        action="append",
        default=[],
        help="another sweep to draw in stress.png",
    )
    p.add_argument(
        "--vary",
        metavar="KEY=V1,V2,...",
        default=None,
        help="run the map per value of a scenario key; writes robustness.csv / robustness.png",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        dest="overrides",
        action="append",
        default=[],
        help='override a scenario value (TOML), e.g. sim.plant="lipm"',
    )
    add_robot_argument(p)
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    from surena_sim.controller import build_controller
    from surena_sim.runner import resolve_scenario
    from surena_sim.stress import report, sweep
    from surena_sim.stress.backends import make_backend

    args.overrides = robot_overrides(args.robot) + list(args.overrides)
    scenario = resolve_scenario(args.scenario, args.controller, args.overrides)
    vary = None
    if args.vary is not None:
        from surena_sim.stress import robustness

        key, values = robustness.parse_vary(args.vary)
        # every value validated before anything runs or is written
        vary = [
            (v, resolve_scenario(args.scenario, args.controller, [*args.overrides, f"{key}={v}"]))
            for v in values
        ]
    if args.angles is not None:
        angles = sweep.sorted_unique(sweep.parse_floats(args.angles, "--angles"))
    else:
        angles = sweep.default_angles(
            args.directions if args.directions is not None else sweep.DEFAULT_DIRECTIONS
        )
    if args.durations is not None:
        durations = sweep.sorted_unique(sweep.parse_floats(args.durations, "--durations"))
    else:
        durations = (args.push_duration if args.push_duration is not None else sweep.DEFAULT_PUSH_DURATION_S,)
    if args.workers is not None and args.workers < 1:
        raise SurenaError(f"--workers: must be >= 1, got {args.workers}")
    push_body, push_point = _push_site(args, scenario)
    settings = sweep.StressSettings(
        controller=scenario.controller.name,
        angles_deg=angles,
        durations_s=durations,
        settle_s=args.settle,
        max_force_N=args.max_force,
        tolerance_N=args.tolerance,
        push_body=push_body,
        push_point_m=push_point,
    )
    out_dir = args.out or Path("runs") / f"stress-{scenario.name}-{scenario.controller.name}"
    if args.resume and vary is None and not (out_dir / "journal.jsonl").exists():
        raise SurenaError(f"--resume: no journal in {out_dir} (start the sweep without --resume)")
    geometry = sweep.scenario_geometry(scenario)
    build_controller(scenario.controller.name, scenario.controller.params, geometry.robot)  # fail fast

    def new_backend():
        return make_backend(args.backend, args.workers or os.cpu_count(), args.scheduler)

    if vary is not None:  # a sweep closes its backend when it ends: each value gets its own
        return _vary(args, key, vary, settings, out_dir, new_backend)
    backend = new_backend()
    _LOG.info(
        "stress %s / %s on the %s backend (%d workers)",
        scenario.name,
        settings.controller,
        backend.name,
        backend.workers,
    )
    result = sweep.run_sweep(
        scenario,
        settings,
        out_dir=out_dir,
        backend=backend,
        resume=args.resume,
        progress=not args.no_progress,
        geometry=geometry,
    )
    paths = report.write_results(result, out_dir, overlays=args.overlay)
    print(
        f"stress {result.scenario} / {result.controller} on {result.plant}: "
        f"{len(result.directions)} searches, {result.runs_executed} runs simulated, "
        f"{result.runs_reused} from the journal, {result.wall_s:.1f} s "
        f"({result.backend}, {result.workers} workers)"
    )
    print(report.csv_text(result.directions), end="")
    censored = [d for d in result.directions if d.bisection.censored]
    if censored:
        angles_text = ", ".join(f"{d.angle_deg:g}" for d in censored)
        print(f"note: recovered at the search's upper end in directions {angles_text} deg: lower bounds only")
    for name in ("csv", "json", "png"):
        if name in paths:
            print(f"{name}: {paths[name]}")
    return 0


def _push_site(args: argparse.Namespace, scenario) -> tuple[str, tuple[float, ...]]:
    """Validate ``--push-body`` / ``--push-point`` against the scenario's robot."""
    from surena_sim.scenario import push_body_problem, robot_body_names
    from surena_sim.stress import sweep

    body = args.push_body
    problem = push_body_problem(body, robot_body_names(scenario.robot.ref, scenario.robot.overrides))
    if problem:
        raise SurenaError(f"--push-body: {problem}")
    if args.push_point is None:
        return body, (0.0, 0.0, 0.0)
    return body, sweep.parse_floats(args.push_point, "--push-point")  # its length: StressSettings checks


def _vary(
    args: argparse.Namespace, key: str, vary: list, settings, out_dir: Path, new_backend: Callable[[], Any]
) -> int:
    """Run the map per value of ``key`` (on a fresh backend from ``new_backend``) and write the curves."""
    from surena_sim.stress import report, robustness, sweep

    rows = []
    for value, scenario in vary:
        folder = robustness.value_folder(out_dir, key, value)
        resume = bool(args.resume and (folder / "journal.jsonl").exists())
        result = sweep.run_sweep(
            scenario,
            settings,
            out_dir=folder,
            backend=new_backend(),
            resume=resume,
            progress=not args.no_progress,
            geometry=sweep.scenario_geometry(scenario),
        )
        report.write_results(result, folder)
        row = robustness.rows_for(key, value, scenario.terrain.kind, result.directions)
        rows.append(row)
        print(
            f"{key}={value}: min ratio {row['min_ratio']:.3f}, mean {row['mean_ratio']:.3f} "
            f"({result.runs_executed} runs simulated, {result.runs_reused} from the journal)"
        )
    paths = robustness.write_results(rows, out_dir, key, overlays=args.overlay)
    print(robustness.csv_text(rows), end="")
    for name in ("csv", "png"):
        print(f"{name}: {paths[name]}")
    return 0
