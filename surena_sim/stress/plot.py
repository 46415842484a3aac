"""Polar plots of stress sweeps: the largest recoverable push per direction against the analytic bound.

Seen from above, forward (+x, 0 deg) up and left (+y, 90 deg) to the left. One panel per push duration;
each sweep (controller, scenario) is one curve, the bound a dashed one; a hollow marker is a lower bound only
(the robot recovered at the search's upper end). Beside each point a letter says what limits that direction
(``stress.csv``'s ``limit``: the check that failed first just above the maximum), explained under the plot.

``python -m surena_sim.stress.plot DIR [DIR ...] -o combined.png`` overlays finished sweeps (their
``stress.json``) in one figure.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.errors import SurenaError
from surena_sim.output.atomic import atomic_path


@dataclass(frozen=True)
class SweepCurve:
    """The points of one sweep at one push duration, sorted by angle.

    Attributes:
        angles_deg, max_force_N, bound_force_N: per direction, shape ``(K,)``.
        lower_bound_only: per direction, whether the result is a lower bound only, shape ``(K,)``.
        limits: per direction, what limits it (``""`` when nothing failed), length ``K``.

    """

    angles_deg: np.ndarray
    max_force_N: np.ndarray
    bound_force_N: np.ndarray
    lower_bound_only: np.ndarray
    limits: tuple[str, ...] = ()


LIMIT_CODES = {
    "final_torso_tilt": "T",
    "foot_slip": "S",
    "foot_tilt": "F",
    "illegal_contact": "C",
    "com_height": "H",
    "fell": "X",
    "final_cp_error": "P",
    "final_com_speed": "V",
    "flywheel_angle": "A",
    "controller_error": "E",
    "plant_failure": "E",
    "finite_state": "N",
    "unknown": "?",
}
"""One letter per ``limit`` value, drawn beside the points."""


@dataclass(frozen=True)
class SweepData:
    """A finished sweep as read back from ``stress.json``: its labels and curves per push duration."""

    scenario: str
    controller: str
    plant: str
    curves: Mapping[float, SweepCurve]


def sweep_from_json(data: Mapping[str, Any]) -> SweepData:
    """Build a :class:`SweepData` from the content of ``stress.json``."""
    by_duration: dict[float, list[Mapping[str, Any]]] = {}
    for d in data["directions"]:
        by_duration.setdefault(float(d["push_duration_s"]), []).append(d)
    curves = {}
    for duration, rows in sorted(by_duration.items()):
        rows = sorted(rows, key=lambda r: float(r["angle_deg"]))
        curves[duration] = SweepCurve(
            np.array([float(r["angle_deg"]) for r in rows]),
            np.array([float(r["max_force_N"]) for r in rows]),
            np.array([float(r["bound_force_N"]) for r in rows]),
            np.array([bool(r.get("lower_bound_only", False)) for r in rows]),
            tuple(str(r.get("limit") or "") for r in rows),
        )
    return SweepData(str(data["scenario"]), str(data["controller"]), str(data.get("plant", "")), curves)


def load_sweep(path: str | Path) -> SweepData:
    """Read a sweep from its output folder (or its ``stress.json`` file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "stress.json"
    try:
        return sweep_from_json(json.loads(p.read_text(encoding="utf-8")))
    except FileNotFoundError as exc:
        raise SurenaError(
            f"{p}: no stress.json (run `surena-sim stress ... --out {p.parent}` first)"
        ) from exc
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise SurenaError(f"{p}: not a stress.json ({exc})") from exc


def _closed(angles_deg: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    theta = np.radians(angles_deg)
    if len(theta) > 2:
        return np.append(theta, theta[0]), np.append(values, values[0])
    return theta, values


def plot_sweeps(sweeps: Sequence[SweepData], out_path: str | Path, title: str | None = None) -> Path:
    """Draw the sweeps into one polar figure (one panel per push duration); written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not sweeps:
        raise SurenaError("plot: no sweeps to draw")
    durations = sorted({dur for s in sweeps for dur in s.curves})
    scenarios = list(dict.fromkeys(s.scenario for s in sweeps))
    plants = list(dict.fromkeys(s.plant for s in sweeps))
    fig, axes = plt.subplots(
        1,
        len(durations),
        subplot_kw={"projection": "polar"},
        figsize=(5.2 * len(durations), 5.6),
        squeeze=False,
    )
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    used_codes: dict[str, str] = {}
    for ax, duration in zip(axes[0], durations, strict=True):
        ax.set_theta_zero_location("N")
        drawn_bounds: list[str] = []
        for i, sweep in enumerate(sweeps):
            curve = sweep.curves.get(duration)
            if curve is None:
                continue
            label = sweep.controller if len(scenarios) == 1 else f"{sweep.controller} ({sweep.scenario})"
            color = colors[i % len(colors)]
            if sweep.scenario not in drawn_bounds:
                drawn_bounds.append(sweep.scenario)
                bound_label = "LIPM + flywheel bound" if len(scenarios) == 1 else f"bound ({sweep.scenario})"
                ax.plot(
                    *_closed(curve.angles_deg, curve.bound_force_N),
                    "--",
                    color="0.35",
                    lw=1.2,
                    label=bound_label,
                )
            ax.plot(*_closed(curve.angles_deg, curve.max_force_N), "-", color=color, lw=1.8, label=label)
            full = ~curve.lower_bound_only
            theta = np.radians(curve.angles_deg)
            ax.plot(theta[full], curve.max_force_N[full], "o", color=color, ms=4)
            for th, force, limit in zip(theta, curve.max_force_N, curve.limits, strict=False):
                if not limit:
                    continue
                code = LIMIT_CODES.get(limit, limit[:1].upper())
                used_codes[code] = limit
                ax.annotate(
                    code, (th, force), xytext=(4, 4), textcoords="offset points", fontsize=7, color=color
                )
            if curve.lower_bound_only.any():
                ax.plot(
                    theta[~full],
                    curve.max_force_N[~full],
                    "o",
                    mfc="none",
                    mec=color,
                    ms=7,
                    label=f"{label}: lower bound",
                )
        ax.set_title(f"push {duration * 1000:g} ms [N]", pad=14)
        ax.legend(loc="lower left", bbox_to_anchor=(-0.12, -0.22), fontsize=8, frameon=False)
    heading = (
        title
        or f"Largest recoverable push: {', '.join(scenarios)} ({', '.join(p for p in plants if p)} plant)"
    )
    fig.suptitle(heading + "\n0 deg = +x forward, 90 deg = +y left", fontsize=10)
    fig.tight_layout()
    if used_codes:
        legend = ", ".join(f"{c} {name.replace('_', ' ')}" for c, name in sorted(used_codes.items()))
        fig.text(0.5, 0.005, f"what fails first just above the maximum: {legend}", ha="center", fontsize=7)
    out = Path(out_path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m surena_sim.stress.plot DIR [DIR ...] -o FILE``: overlay finished sweeps."""
    parser = argparse.ArgumentParser(
        prog="python -m surena_sim.stress.plot", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "dirs", nargs="+", type=Path, help="output folders of `surena-sim stress` (or stress.json files)"
    )
    parser.add_argument(
        "-o", "--output", type=Path, default=Path("stress-combined.png"), help="figure to write"
    )
    parser.add_argument("--title", default=None, help="figure title")
    args = parser.parse_args(argv)
    try:
        out = plot_sweeps([load_sweep(d) for d in args.dirs], args.output, args.title)
    except SurenaError as exc:
        print(f"surena_sim.stress.plot: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
