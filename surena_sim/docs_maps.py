"""Regenerate the capturability maps in ``docs/maps/``: largest recoverable push per direction, per terrain.

``python -m surena_sim.docs_maps`` (``make docs``) runs a stress sweep of each terrain's paper scenario for
``cp_mpc`` and ``ankle_cp`` and draws both against the analytic LIPM + flywheel bound in
``docs/maps/{rock,lumber,floor}.png``; ``docs/maps/ratios.md`` lists max / bound per direction. The sweeps
are kept (with their journals) under ``--runs-dir``, so ``--resume`` continues an interrupted regeneration.
``--from DIR`` draws the figures and the table from finished sweeps instead (``DIR/<terrain>-<controller>/``
holding a ``stress.json``, as ``--runs-dir`` or ``surena-sim stress --out`` leave them) and runs nothing;
given more than once, each map comes from the last ``DIR`` that holds it (a release that reran one terrain
draws the others from the sweeps before it, no copies).
For a quick look: ``--plant lipm --directions 8``.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)

TERRAIN_SCENARIOS = {"rock": "paper-rock", "lumber": "paper-lumber", "floor": "paper-double-support"}
DEFAULT_CONTROLLERS = ("cp_mpc", "ankle_cp")


def regenerate(
    plant: str,
    terrains: list[str],
    controllers: list[str],
    directions: int,
    tolerance_N: float,
    backend_name: str,
    workers: int | None,
    runs_dir: Path,
    out_dir: Path,
    resume: bool,
    progress: bool,
    from_dirs: list[Path] | None = None,
) -> dict[str, dict]:
    """Run the sweeps (or read them from ``from_dirs``, the last holding a sweep wins) and draw the maps.

    Returns ``{terrain: {controller: ratios}}``, the max / bound per direction (first push duration).
    """
    from surena_sim.output.atomic import atomic_write_text
    from surena_sim.runner import resolve_scenario
    from surena_sim.stress import report, sweep
    from surena_sim.stress.backends import make_backend
    from surena_sim.stress.plot import load_sweep, plot_sweeps

    results: dict[str, dict] = {}
    lines = [
        f"# Max recoverable push / analytic bound ({plant} plant, {directions} directions, "
        f"{sweep.DEFAULT_PUSH_DURATION_S * 1000:g} ms pushes)",
        "",
    ]
    for terrain in terrains:
        if terrain not in TERRAIN_SCENARIOS:
            raise SurenaError(
                f"--terrains: unknown terrain {terrain!r} (valid: {', '.join(TERRAIN_SCENARIOS)})"
            )
        results[terrain] = {}
        dirs = []
        for controller in controllers:
            if from_dirs:
                held = [d / f"{terrain}-{controller}" for d in from_dirs]
                sweep_dir = next((d for d in reversed(held) if d.is_dir()), held[-1])
                data = load_sweep(sweep_dir)
                curve = data.curves[min(data.curves)]
                if len(curve.angles_deg) != directions or (data.plant and data.plant != plant):
                    raise SurenaError(
                        f"{sweep_dir}: a {data.plant or '?'}-plant sweep of {len(curve.angles_deg)} "
                        f"directions, not {plant} / {directions} (pass --plant and --directions to match)"
                    )
                ratios = [
                    float(f / b) if b > 0 else 0.0
                    for f, b in zip(curve.max_force_N, curve.bound_force_N, strict=True)
                ]
                note = f"drawn from {sweep_dir}"
            else:
                scenario = resolve_scenario(TERRAIN_SCENARIOS[terrain], controller, [f'sim.plant="{plant}"'])
                settings = sweep.StressSettings(
                    controller=controller,
                    angles_deg=sweep.default_angles(directions),
                    tolerance_N=tolerance_N,
                )
                sweep_dir = runs_dir / plant / f"{terrain}-{controller}"
                resumable = resume and (sweep_dir / "journal.jsonl").exists()
                result = sweep.run_sweep(
                    scenario,
                    settings,
                    out_dir=sweep_dir,
                    backend=make_backend(backend_name, workers or os.cpu_count(), None),
                    resume=resumable,
                    progress=progress,
                )
                report.write_results(result, sweep_dir)
                ratios = [d.ratio for d in result.directions]
                note = (
                    f"{result.runs_executed} runs simulated in {result.wall_s:.0f} s "
                    f"({result.runs_reused} taken from the journal)"
                )
            results[terrain][controller] = ratios
            dirs.append(sweep_dir)
            lines.append(
                f"- {terrain} / {controller}: min {min(ratios):.2f}, mean {sum(ratios) / len(ratios):.2f}, "
                f"max {max(ratios):.2f}; {note}"
            )
        figure = plot_sweeps(
            [load_sweep(d) for d in dirs],
            out_dir / f"{terrain}.png",
            title=f"{terrain}: largest recoverable push ({plant} plant)",
        )
        _LOG.info("wrote %s", figure)
        print(figure)
    lines += [
        "",
        "| terrain | controller | " + " | ".join(f"{a:g}" for a in sweep.default_angles(directions)) + " |",
    ]
    lines.append("|---|---|" + "---|" * directions)
    for terrain, by_controller in results.items():
        for controller, ratios in by_controller.items():
            cells = " | ".join(f"{r:.2f}" for r in ratios)
            lines.append(f"| {terrain} | {controller} | {cells} |")
    atomic_write_text(out_dir / "ratios.md", "\n".join(lines) + "\n")
    print(out_dir / "ratios.md")
    return results


def main(argv: list[str] | None = None) -> int:
    """``python -m surena_sim.docs_maps``: regenerate ``docs/maps``."""
    parser = argparse.ArgumentParser(
        prog="python -m surena_sim.docs_maps", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--plant", choices=("mujoco", "lipm"), default="mujoco")
    parser.add_argument("--directions", type=int, default=16)
    parser.add_argument("--tolerance", type=float, default=10.0, help="bisection tolerance in N")
    parser.add_argument(
        "--terrains", default=",".join(TERRAIN_SCENARIOS), help="comma-separated: rock,lumber,floor"
    )
    parser.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS), help="comma-separated names")
    parser.add_argument("--backend", choices=("serial", "process"), default="process")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    parser.add_argument(
        "--runs-dir", type=Path, default=Path("runs") / "docs_maps", help="where the sweeps go"
    )
    parser.add_argument("--out", type=Path, default=Path("docs") / "maps", help="where the figures go")
    parser.add_argument(
        "--resume", action="store_true", help="continue interrupted sweeps from their journals"
    )
    parser.add_argument(
        "--from",
        dest="from_dirs",
        type=Path,
        action="append",
        default=None,
        help="draw from finished sweeps in DIR/<terrain>-<controller>/stress.json; run nothing "
        "(repeatable: each map from the last DIR holding it)",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        regenerate(
            args.plant,
            [t for t in args.terrains.split(",") if t],
            [c for c in args.controllers.split(",") if c],
            args.directions,
            args.tolerance,
            args.backend,
            args.workers,
            args.runs_dir,
            args.out,
            args.resume,
            not args.no_progress,
            args.from_dirs,
        )
    except SurenaError as exc:
        print(f"surena_sim.docs_maps: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
