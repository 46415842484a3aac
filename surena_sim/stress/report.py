"""The result files of a stress sweep: ``stress.csv``, ``stress.json`` (and ``stress.png`` via ``plot``).

``stress.csv`` has one row per (push duration, direction), CONTRACT.md's columns ``angle_deg, max_force_N,
impulse_Ns, bound_force_N, ratio, runs`` followed by ``push_duration_s`` and ``limit`` (the verdict check
that failed first in the smallest failed push of that direction; empty when none failed). ``stress.json``
holds the settings, the bound's parameters, the support polygon, every direction's bisection history and
the versions. Every file is written atomically.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from surena_sim.output.atomic import atomic_write_text
from surena_sim.stress.sweep import DirectionResult, StressResult

CSV_COLUMNS = (
    "angle_deg",
    "max_force_N",
    "impulse_Ns",
    "bound_force_N",
    "ratio",
    "runs",
    "push_duration_s",
    "limit",
)
STRESS_JSON_VERSION = 1


def csv_text(directions: Sequence[DirectionResult]) -> str:
    """Return the content of ``stress.csv``."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for d in sorted(directions, key=lambda x: (x.push_duration_s, x.angle_deg)):
        writer.writerow(
            [
                f"{d.angle_deg:g}",
                f"{d.max_force_N:.3f}",
                f"{d.impulse_Ns:.4f}",
                f"{d.bound_force_N:.3f}",
                f"{d.ratio:.4f}" if math.isfinite(d.ratio) else "nan",
                d.runs,
                f"{d.push_duration_s:g}",
                d.limit,
            ]
        )
    return buffer.getvalue()


def _versions() -> dict[str, str | None]:
    from surena_sim.runner import versions

    out = dict(versions())
    from importlib import metadata

    for dist in ("numpy", "dask", "distributed"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def result_json(result: StressResult) -> dict[str, Any]:
    """Return the content of ``stress.json``."""
    geo = result.geometry
    return {
        "format_version": STRESS_JSON_VERSION,
        "scenario": result.scenario,
        "controller": result.controller,
        "plant": result.plant,
        "settings": result.settings.to_json(),
        "bound": {
            "model": "LIPM + flywheel, bang-bang torque (Pratt et al. 2006): surena_sim.stress.bound",
            "robot": dataclasses.asdict(geo.robot),
            "omega_radps": geo.robot.omega_radps,
            "torque_limit_Nm": geo.robot.torque_limit_Nm,
            "flywheel_limits": geo.robot.flywheel.to_dict(),
            "support_kind": geo.support.kind,
            "support_vertices_in_world": geo.support.vertices_in_world.tolist(),
            "cp_ref_in_world": [float(v) for v in geo.cp_ref_in_world],
        },
        "directions": [
            {
                "angle_deg": d.angle_deg,
                "push_duration_s": d.push_duration_s,
                "max_force_N": d.max_force_N,
                "impulse_Ns": d.impulse_Ns,
                "bound_force_N": d.bound_force_N,
                "bound_ankle_only_N": d.bound_ankle_only_N,
                "bound_detail": d.bound_detail,
                "ratio": d.ratio if math.isfinite(d.ratio) else None,
                "runs": d.runs,
                "limit": d.limit,
                "search_upper_N": d.bisection.max_force_N,
                "lower_bound_only": d.bisection.censored,
                "history": [
                    {
                        "force_N": r.force_N,
                        "recovered": r.recovered,
                        "failure": r.failure,
                        "wall_s": r.wall_s,
                        "metrics": dict(r.metrics),
                    }
                    for r in d.records
                ],
            }
            for d in sorted(result.directions, key=lambda x: (x.push_duration_s, x.angle_deg))
        ],
        "runs_executed": result.runs_executed,
        "runs_reused": result.runs_reused,
        "wall_s": result.wall_s,
        "backend": result.backend,
        "workers": result.workers,
        "versions": _versions(),
    }


def write_results(
    result: StressResult, out_dir: Path, overlays: Sequence[Path] = (), plot: bool = True
) -> dict[str, Path]:
    """Write ``stress.csv``, ``stress.json`` and (``plot``) ``stress.png`` into ``out_dir``.

    Args:
        result: the finished sweep.
        out_dir: output folder.
        overlays: other sweeps' folders (their ``stress.json``) drawn in the same figure.
        plot: draw ``stress.png``.

    Returns:
        ``{"csv": ..., "json": ..., "png": ...}`` of the files written.

    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = result_json(result)
    paths = {
        "csv": atomic_write_text(out_dir / "stress.csv", csv_text(result.directions)),
        "json": atomic_write_text(out_dir / "stress.json", json.dumps(data, indent=2) + "\n"),
    }
    if plot:
        from surena_sim.stress.plot import load_sweep, plot_sweeps, sweep_from_json

        sweeps = [sweep_from_json(data), *(load_sweep(p) for p in overlays)]
        paths["png"] = plot_sweeps(sweeps, out_dir / "stress.png")
    result.paths.update(paths)
    return paths
