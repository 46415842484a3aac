"""``plot.png``: a run at a glance, in the style of the paper's Fig. 5 and 6.

Left column sagittal (x), right column frontal (y). Top row: CP, CoP, CMP and CoM against time with the
support bounds shaded and the push window marked; middle row: flywheel torque (the centroidal angular
momentum rate), measured and commanded, about the axis that moves that coordinate (``Hdot_y`` for x,
``Hdot_x`` for y); bottom row: hip pitch angles and the flywheel (upper-body) angle, and the torso tilt.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.output.atomic import atomic_path
from surena_sim.scenario import Scenario

_COLORS = {"cp": "tab:red", "cop": "tab:blue", "cmp": "tab:green", "com": "black", "cmd": "tab:orange"}


def _mark_events(ax: Any, scenario: Scenario, summary: Mapping[str, Any], label: bool) -> None:
    failure_s = summary.get("failure_time_s")
    if failure_s is not None and not summary.get("recovered"):
        ax.axvline(failure_s, color="darkred", lw=1.0, ls="-.", label="first failure" if label else None)
    for k, push in enumerate(scenario.pushes):
        ax.axvspan(
            push.start,
            push.end,
            color="tab:purple",
            alpha=0.25,
            lw=0,
            label="push" if label and k == 0 else None,
        )


def plot_run(
    path: str | Path,
    scenario: Scenario,
    summary: Mapping[str, Any],
    trace: Mapping[str, np.ndarray],
    dpi: int = 100,
) -> Path:
    """Draw the run's figure and write it atomically as a PNG; returns the path."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    t = np.asarray(trace["time_s"])
    # fixed margins and legend corners: matplotlib's constrained layout draws the figure once more to
    # measure it and ``loc="best"`` scans every line's 7000 points per legend, together 57 % of the
    # figure's time; the traces settle after the push, so their upper right is where the curves are not
    fig = Figure(figsize=(13, 10), dpi=dpi)
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.055, top=0.9, wspace=0.16, hspace=0.2)
    axes = fig.subplots(3, 2, sharex=True)
    for col, axis in enumerate("xy"):
        ax = axes[0, col]
        lo, hi = trace[f"support_{axis}min_m"], trace[f"support_{axis}max_m"]
        ax.fill_between(t, lo, hi, color="0.85", step="post", label="support bounds", lw=0)
        ax.plot(t, lo, color="0.55", lw=0.8, drawstyle="steps-post")  # visible for a point or a line
        ax.plot(t, hi, color="0.55", lw=0.8, drawstyle="steps-post")
        _mark_events(ax, scenario, summary, label=True)
        ax.plot(t, trace[f"com_{axis}_m"], color=_COLORS["com"], lw=1.2, label="CoM")
        ax.plot(t, trace[f"cp_{axis}_m"], color=_COLORS["cp"], lw=1.6, label="CP")
        ax.plot(t, trace[f"cop_{axis}_m"], color=_COLORS["cop"], lw=1.0, label="CoP (measured)")
        ax.plot(t, trace[f"cmp_{axis}_m"], color=_COLORS["cmp"], lw=1.0, label="CMP (measured)")
        ax.plot(t, trace[f"cop_cmd_{axis}_m"], color=_COLORS["cop"], lw=0.8, ls="--", label="CoP (commanded)")
        ax.plot(t, trace[f"cp_ref_{axis}_m"], color="0.4", lw=0.8, ls=":", label="CP reference")
        ax.set_ylabel(f"{axis} [m]")
        ax.set_title(f"{'sagittal' if axis == 'x' else 'frontal'} ({axis}): CP, CoP, CMP, CoM")
        _zoom(
            ax,
            [
                trace[f"com_{axis}_m"],
                trace[f"cp_{axis}_m"],
                trace[f"cop_{axis}_m"],
                trace[f"cmp_{axis}_m"],
                lo,
                hi,
            ],
        )
        ax.legend(loc="upper right", fontsize=8, ncols=2)

        ax = axes[1, col]
        about = "y" if axis == "x" else "x"
        _mark_events(ax, scenario, summary, label=False)
        ax.plot(t, trace[f"torque_{about}_Nm"], color="tab:brown", lw=1.2, label=f"Hdot_{about} measured")
        ax.plot(
            t,
            trace[f"torque_cmd_{about}_Nm"],
            color=_COLORS["cmd"],
            lw=1.0,
            ls="--",
            label=f"Hdot_{about} commanded",
        )
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_ylabel("flywheel torque [N m]")
        ax.set_title(f"flywheel torque about {about} (moves the CMP along {axis})")
        ax.legend(loc="upper right", fontsize=8)

    ax = axes[2, 0]
    _mark_events(ax, scenario, summary, label=False)
    ax.plot(t, trace["hip_pitch_left_rad"], lw=1.0, label="hip pitch left")
    ax.plot(t, trace["hip_pitch_right_rad"], lw=1.0, label="hip pitch right")
    ax.plot(t, trace["flywheel_angle_y_rad"], lw=1.0, ls="--", color="k", label="flywheel angle about y")
    ax.set_ylabel("angle [rad]")
    ax.set_title("hip pitch and flywheel (upper-body) pitch")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("time [s]")

    ax = axes[2, 1]
    _mark_events(ax, scenario, summary, label=False)
    ax.plot(t, trace["torso_tilt_rad"], lw=1.2, color="tab:red", label="torso tilt")
    ax.plot(t, trace["flywheel_angle_x_rad"], lw=1.0, ls="--", color="k", label="flywheel angle about x")
    ax.axhline(0.1, color="tab:red", lw=0.6, ls=":", label="final tilt limit 0.1 rad")
    ax.set_ylabel("angle [rad]")
    ax.set_title("torso tilt and flywheel (upper-body) roll")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("time [s]")

    outcome = "RECOVERED" if summary.get("recovered") else f"NOT RECOVERED: {summary.get('failure')}"
    pushes = (
        "; ".join(
            f"({p.force[0]:g}, {p.force[1]:g}, {p.force[2]:g}) N at {p.start:g} s for {p.duration:g} s"
            for p in scenario.pushes
        )
        or "no push"
    )
    fig.suptitle(
        f"{scenario.name} | controller {summary.get('controller')} | plant {summary.get('plant')} | "
        f"{scenario.terrain.kind}, support {scenario.stance.support} | {pushes}\n{outcome}",
        fontsize=11,
        color="black" if summary.get("recovered") else "darkred",
    )
    target = Path(path)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format="png")
    return target


def _zoom(ax: Any, series: list[np.ndarray]) -> None:
    values = np.concatenate([np.asarray(s, dtype=float).ravel() for s in series])
    values = values[np.isfinite(values)]
    if not values.size:
        return
    lo, hi = np.percentile(values, [0.5, 99.5])
    pad = max(0.02, 0.1 * (hi - lo))
    ax.set_ylim(lo - pad, hi + pad)
