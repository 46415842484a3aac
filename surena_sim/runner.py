"""The closed loop of one run: scenario -> controller -> plant -> trace -> verdict -> files.

:func:`run` is the public entry (``surena_sim.run``); :func:`simulate` is the loop alone, taking a built
controller and plant (tests drive it with small fakes). Per control tick the loop copies the sample into a
preallocated array (a few microseconds); support-polygon distances, the verdict and the summary are computed
after the loop, vectorised.

Timing: the plant advances ``plant.control_period_s`` per tick; the controller's ``step`` is called at
``t = 0`` and then every ``1 / controller.rate_hz`` of simulated time (the command is held in between).
Row ``i`` of the trace is the state at the end of tick ``i`` (``t = (i + 1) * period``), with the command
that acted during that tick and the push applied in it.

The run ends early when the robot has clearly fallen (CoM below ``FALLEN_COM_FRACTION`` of its nominal
height, the CP farther than ``FALLEN_CP_ERROR_M`` from the support centre, or a non-finite state), when the
controller raises, when the plant reports a failure, or ``FAILURE_GRACE_S`` after the first failed whole-run
criterion: the verdict is settled by then. ``stop_on_failure`` ends it at that first failure (for sweeps).
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim import verdict as verdict_mod
from surena_sim.controller import BalanceCommand, build_controller
from surena_sim.errors import ScenarioError, SurenaError
from surena_sim.output.trace import COLUMNS
from surena_sim.output.video import configure_headless_gl
from surena_sim.scenario import Scenario, load_scenario, scenario_to_dict, with_overrides
from surena_sim.support import SupportPolygon, controller_support_inset

configure_headless_gl()  # before anything imports mujoco (the plants do)

_LOG = logging.getLogger(__name__)

FALLEN_COM_FRACTION = 0.5
"""The run stops once the CoM is below this fraction of its nominal height (clearly fallen)."""

FAILURE_GRACE_S = 1.5
"""Once a whole-run criterion has failed (a geom touched the terrain, CoM below 0.8 x nominal, the stance foot
slipped or tilted past its limit) the verdict cannot change: the run goes on this long, to show the fall in
the plot and the video, then ends, in [s]."""

FALLEN_CP_ERROR_M = 1.0
"""The run stops once the CP is this far from the support centre (clearly fallen: no recovery without a
step is possible from there), in [m]. This also ends runs on the lipm plant, whose CoM never drops."""

TIMING_COLUMNS = ("mpc_solve_us", "wbc_solve_us")
"""Columns of ``Result.trace`` holding wall-clock timings (not in ``trace.csv``, which is deterministic)."""

ALL_COLUMNS = (*COLUMNS, *TIMING_COLUMNS)
_C = {name: i for i, name in enumerate(ALL_COLUMNS)}


def _col(first: str, count: int = 1) -> slice:
    start = _C[first]
    return slice(start, start + count)


_T = _C["time_s"]
_COM = _col("com_x_m", 3)
_COMV = _col("com_vx_mps", 3)
_CP = _col("cp_x_m", 2)
_COP = _col("cop_x_m", 2)
_CMP = _col("cmp_x_m", 2)
_COP_CMD = _col("cop_cmd_x_m", 2)
_CMP_CMD = _col("cmp_cmd_x_m", 2)
_TAU_CMD = _col("torque_cmd_x_Nm", 2)
_TAU = _col("torque_x_Nm", 2)
_PUSH = _col("push_x_N", 3)
_HIP = _col("hip_pitch_left_rad", 2)
_TILT = _C["torso_tilt_rad"]
_FLY = _col("flywheel_angle_x_rad", 2)
_GRFZ = _C["grf_z_N"]
_SLIP = _C["foot_slip_m"]
_FTILT = _C["foot_tilt_rad"]
_MPC_US = _C["mpc_solve_us"]
_WBC_US = _C["wbc_solve_us"]
_FALLBACK = _C["wbc_fallback"]


@dataclass(frozen=True)
class Result:
    """The outcome of one run.

    Attributes:
        scenario: the scenario as run (overrides applied).
        summary: the content of ``summary.json`` (CONTRACT.md's fields and a few more).
        trace: column -> values per control tick, shape ``(n,)`` (``trace.csv``'s columns plus timings).
        paths: files written: ``summary``, ``trace``, ``plot``, ``video`` (those that were).

    """

    scenario: Scenario
    summary: dict[str, Any]
    trace: dict[str, np.ndarray] = field(repr=False)
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def recovered(self) -> bool:
        """Whether the robot recovered (CONTRACT.md's verdict)."""
        return bool(self.summary["recovered"])

    def __repr__(self) -> str:
        s = self.summary
        outcome = "recovered" if s["recovered"] else f"not recovered ({s['failure']})"
        files = ", ".join(f"{k}={v}" for k, v in self.paths.items()) or "no files"
        return f"Result({s['scenario']} / {s['controller']} on {s['plant']}: {outcome}; {files})"


@dataclass
class Recording:
    """What :func:`simulate` recorded (raw; :func:`summarize` turns it into the summary).

    Attributes:
        table: one row per tick completed, columns ``ALL_COLUMNS``, shape ``(n, len(ALL_COLUMNS))``.
        supports: the distinct support polygons seen, in order.
        support_index: which of ``supports`` each row had, shape ``(n,)``.
        initial_com_in_world: CoM at reset, shape ``(3,)`` in [m].
        initial_support_height_m: support height at reset, in [m].
        controller_error, plant_failure, illegal_contact, nan_state: first such event, if any.
        stopped_early: why the loop ended before the scenario's duration, if it did.
        wall_time_s: wall-clock time of the loop, in [s].
        controller_steps: how many times the controller's ``step`` ran.
        frames: ``(row index, qpos)`` saved for the video.
        period_s: control period, in [s].
        estimator: the plant's state estimator (``ground_truth`` when the estimate is the truth).
        max_estimate_error: largest ``(CoM [m], CoM velocity [m/s], base tilt [rad])`` error of the
            estimate against the simulator's truth over the run.
        push_angular_impulse_about_com_Nms: time integral of the push's moment about the CoM, shape
            ``(3,)`` in [N m s].

    """

    table: np.ndarray
    supports: list[SupportPolygon]
    support_index: np.ndarray
    initial_com_in_world: np.ndarray
    initial_support_height_m: float
    controller_error: verdict_mod.TimedEvent | None = None
    plant_failure: verdict_mod.TimedEvent | None = None
    illegal_contact: verdict_mod.TimedEvent | None = None
    nan_state: verdict_mod.TimedEvent | None = None
    stopped_early: str | None = None
    wall_time_s: float = 0.0
    controller_steps: int = 0
    frames: list[tuple[int, np.ndarray]] = field(default_factory=list)
    period_s: float = 0.001
    estimator: str = "ground_truth"
    max_estimate_error: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    push_angular_impulse_about_com_Nms: np.ndarray = field(default_factory=lambda: np.zeros(3))


def frame_times_s(scenario: Scenario) -> np.ndarray:
    """Return the simulated times of the video frames, shape ``(k,)`` in [s].

    Frames are ``1 / fps`` of simulated time apart, or ``1 / (fps * slow_motion)`` inside the window
    ``[push.start, push.start + slow_window)`` of each push (played back at ``fps``: slow motion).
    """
    spec = scenario.video
    windows = [(p.start, p.start + spec.slow_window) for p in scenario.pushes] if spec.slow_motion > 1 else []
    times = []
    t = 0.0
    eps = 1e-9
    while t <= scenario.duration + eps:
        times.append(t)
        slow = any(a - eps <= t < b - eps for a, b in windows)
        nxt = t + 1.0 / (spec.fps * (spec.slow_motion if slow else 1.0))
        for a, _ in windows:  # a slow window starts on a frame
            if t + eps < a < nxt - eps:
                nxt = a
        t = nxt
    return np.asarray(times)


def _same_polygon(a: SupportPolygon, b: SupportPolygon) -> bool:
    return a is b or (
        a.height_m == b.height_m
        and a.vertices_in_world.shape == b.vertices_in_world.shape
        and bool(np.array_equal(a.vertices_in_world, b.vertices_in_world))
    )


def _check_command(command: Any) -> str | None:
    """Why a controller's return value is not a usable command, or ``None`` (cheap: runs every step)."""
    if not isinstance(command, BalanceCommand):
        return f"step() returned {type(command).__name__}, not a BalanceCommand"
    cop, tau, cmp = command.cop_ref_in_world, command.flywheel_torque_ref, command.cmp_ref_in_world
    try:
        if len(cop) != 2 or len(tau) != 2 or len(cmp) != 2:
            return f"command vectors must have 2 elements, got {len(cop)}, {len(tau)}, {len(cmp)}"
        if math.isfinite(float(cop[0] + cop[1] + tau[0] + tau[1] + cmp[0] + cmp[1])):
            return None
    except (TypeError, ValueError) as exc:
        return f"malformed command: {exc}"
    return f"non-finite command: cop {list(cop)}, torque {list(tau)}, cmp {list(cmp)}"


def simulate(
    scenario: Scenario,
    controller: Any,
    plant: Any,
    *,
    progress: bool = False,
    frame_times: np.ndarray | None = None,
    stop_on_failure: bool = False,
) -> Recording:
    """Run the closed loop: ``plant.reset``, ``controller.reset``, then one ``plant.step`` per control tick.

    Args:
        scenario: the scenario (duration, pushes, stance).
        controller: a built controller (``rate_hz``, ``reset``, ``step``).
        plant: a built plant (``control_period_s``, ``reset``, ``step``).
        progress: show a tqdm bar on stderr.
        frame_times: simulated times at which to save ``qpos`` for the video (``None``: none).
        stop_on_failure: end at the first failed criterion (illegal contact, CoM below 0.8 x nominal,
            foot slip or tilt past the limits), not only when the robot has clearly fallen.

    """
    period = float(plant.control_period_s)
    n_ticks = max(1, round(scenario.duration / period))
    table = np.full((n_ticks, len(ALL_COLUMNS)), np.nan)
    support_index = np.zeros(n_ticks, dtype=np.int64)
    pushes = scenario.pushes
    ctrl_period = 1.0 / float(controller.rate_hz)

    est = plant.reset()
    controller.reset(est)
    # the trace and the verdict follow the simulator's truth (the estimate may differ from it)
    obs0 = getattr(plant, "true_state", None) or est
    supports: list[SupportPolygon] = [obs0.support]
    last_support = obs0.support
    com0 = np.array(obs0.com_in_world, dtype=float)
    h_support0 = float(obs0.support.height_m)
    nominal_height = float(com0[2] - h_support0)
    fallen_z = h_support0 + FALLEN_COM_FRACTION * nominal_height
    low_z = h_support0 + verdict_mod.COM_HEIGHT_FRACTION * nominal_height
    rec = Recording(table, supports, support_index, com0, h_support0, period_s=period)
    rec.estimator = str(getattr(plant, "estimator_name", "ground_truth"))
    max_error = rec.max_estimate_error

    frame_rows: list[int] = []
    if frame_times is not None and len(frame_times):
        frame_rows = [min(n_ticks - 1, max(0, round(t / period) - 1)) for t in frame_times]
    next_frame = 0

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=round(n_ticks * period, 3), unit="s", desc=scenario.name, file=sys.stderr, leave=False
        )
    bar_every = max(1, round(0.1 / period))

    grace_s = 0.0 if stop_on_failure else FAILURE_GRACE_S
    first_failure_s: float | None = None
    command: BalanceCommand | None = None
    centre_of, centre = obs0.support, obs0.support.center_in_world
    next_ctrl_tick_time = 0.0
    rows = 0
    wall0 = time.perf_counter()
    try:
        for i in range(n_ticks):
            t_now = i * period
            stepped = False
            if t_now >= next_ctrl_tick_time - 1e-9 or command is None:
                try:
                    new_command = controller.step(est)
                    problem = _check_command(new_command)
                except Exception as exc:
                    problem = f"{type(exc).__name__}: {exc}"
                if problem is not None:
                    rec.controller_error = verdict_mod.TimedEvent(t_now, " ".join(problem.split())[:200])
                    rec.stopped_early = "controller error"
                    break
                command = new_command
                rec.controller_steps += 1
                next_ctrl_tick_time = rec.controller_steps * ctrl_period  # no accumulated rounding
                stepped = True
            try:
                sample = plant.step(command, pushes)
            except SurenaError as exc:
                rec.plant_failure = verdict_mod.TimedEvent(t_now + period, f"plant error: {exc}")
                rec.stopped_early = "plant error"
                break
            est = sample.estimate
            obs = est if sample.true_state is None else sample.true_state
            if sample.estimate_error is not None:
                for k, e in enumerate(sample.estimate_error):
                    if not e <= max_error[k]:
                        max_error[k] = e
            if sample.push_moment_about_com_Nm is not None:
                rec.push_angular_impulse_about_com_Nms += sample.push_moment_about_com_Nm * period
            row = table[i]
            row[_T] = obs.time_s
            row[_COM] = obs.com_in_world
            row[_COMV] = obs.com_velocity_in_world
            row[_CP] = obs.capture_point_in_world
            row[_COP] = obs.cop_in_world
            row[_CMP] = obs.cmp_in_world
            row[_COP_CMD] = command.cop_ref_in_world
            row[_CMP_CMD] = command.cmp_ref_in_world
            row[_TAU_CMD] = command.flywheel_torque_ref
            row[_TAU] = obs.angular_momentum_rate_about_com_in_world[:2]
            row[_PUSH] = sample.push_force_in_world
            row[_HIP] = sample.hip_pitch_rad
            row[_TILT] = sample.torso_tilt_rad
            row[_FLY] = sample.flywheel_angle_rad
            row[_GRFZ] = obs.ground_reaction_force_in_world[2]
            row[_SLIP] = sample.stance_foot_slip_m
            row[_FTILT] = sample.stance_foot_tilt_rad
            row[_FALLBACK] = 1.0 if sample.wbc_fallback else 0.0
            if sample.wbc_solve_us is not None:
                row[_WBC_US] = sample.wbc_solve_us
            if stepped:
                solve_us = command.diagnostics.get("solve_us") if command.diagnostics else None
                if solve_us is not None:
                    row[_MPC_US] = solve_us
            support = obs.support
            if support is not last_support:
                if not _same_polygon(support, last_support):
                    supports.append(support)
                last_support = support
            support_index[i] = len(supports) - 1
            rows = i + 1
            while next_frame < len(frame_rows) and frame_rows[next_frame] == i:
                if sample.qpos is not None:
                    rec.frames.append((i, np.array(sample.qpos, dtype=float)))
                next_frame += 1
            if bar is not None and rows % bar_every == 0:
                bar.update(round(bar_every * period, 6))

            time_s = rows * period
            if sample.illegal_contact is not None and rec.illegal_contact is None:
                rec.illegal_contact = verdict_mod.TimedEvent(time_s, str(sample.illegal_contact))
            if sample.failure is not None:
                rec.plant_failure = verdict_mod.TimedEvent(time_s, str(sample.failure))
                rec.stopped_early = "plant failure"
                break
            z = row[_COM.start + 2]
            if not math.isfinite(float(np.add.reduce(row[_COM.start : _CP.stop]))):
                rec.nan_state = verdict_mod.TimedEvent(time_s, "NaN in state")
                rec.stopped_early = "NaN in state"
                break
            if not math.isfinite(float(np.add.reduce(row[_COP.start : _CMP.stop]))):
                # the state is finite but no sole carries load: the CoP (and CMP) are undefined
                what = "fell: no load on the stance sole (CoP undefined)"
                rec.nan_state = verdict_mod.TimedEvent(time_s, what)
                rec.stopped_early = what
                break
            if z < fallen_z:
                rec.stopped_early = f"fell: CoM below {FALLEN_COM_FRACTION:g} x nominal height"
                break
            if support is not centre_of:
                centre_of, centre = support, support.center_in_world
            if math.hypot(row[_CP.start] - centre[0], row[_CP.start + 1] - centre[1]) > FALLEN_CP_ERROR_M:
                rec.stopped_early = f"fell: CP more than {FALLEN_CP_ERROR_M:g} m from the support centre"
                break
            if first_failure_s is None and (
                rec.illegal_contact is not None
                or z < low_z
                or row[_SLIP] >= verdict_mod.MAX_FOOT_SLIP_M
                or row[_FTILT] >= verdict_mod.MAX_FOOT_TILT_RAD
            ):
                first_failure_s = time_s
            if first_failure_s is not None and time_s >= first_failure_s + grace_s - 1e-9:
                rec.stopped_early = (
                    "stop_on_failure"
                    if stop_on_failure
                    else f"failed {grace_s:g} s earlier, the verdict is settled"
                )
                break
    finally:
        rec.wall_time_s = time.perf_counter() - wall0
        if bar is not None:
            bar.close()
    rec.table = table[:rows]
    rec.support_index = support_index[:rows]
    return rec


# ---------------------------------------------------------------------------------------------------------
# After the loop: distances to the support, verdict, summary
# ---------------------------------------------------------------------------------------------------------


def distance_outside_polygon(polygon: SupportPolygon, points_in_world: np.ndarray) -> np.ndarray:
    """Distance of each point from the support region (0 inside), vectorised.

    Args:
        polygon: the support region (point, segment or convex polygon).
        points_in_world: shape ``(n, 2)`` in [m].

    Returns:
        Distances, shape ``(n,)`` in [m] (NaN for non-finite points).

    """
    p = np.asarray(points_in_world, dtype=float).reshape(-1, 2)
    v = np.asarray(polygon.vertices_in_world, dtype=float)
    if len(v) == 1:
        return np.linalg.norm(p - v[0], axis=1)
    edges = [(v[0], v[1])] if len(v) == 2 else list(zip(v, np.roll(v, -1, axis=0), strict=True))
    best = np.full(len(p), np.inf)
    for a, b in edges:
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-18), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    if len(v) >= 3:
        A, b = polygon.halfspaces()
        with np.errstate(invalid="ignore"):
            inside = np.all(p @ A.T <= b + 1e-12, axis=1)
        best[inside] = 0.0
    best[~np.isfinite(p).all(axis=1)] = np.nan
    return best


def _fill_support_columns(rec: Recording) -> None:
    tab = rec.table
    if not len(tab):
        return
    index = rec.support_index
    # the loop appends polygons in time order, so each one's rows are a contiguous run: slice them (a
    # boolean mask per polygon was quadratic in the run's length on the rock, where the support point
    # rolls and the polygon changes nearly every tick)
    ordered = bool(np.all(index[1:] >= index[:-1]))
    if ordered:
        ks = np.arange(len(rec.supports))
        bounds = zip(np.searchsorted(index, ks, "left"), np.searchsorted(index, ks, "right"), strict=True)
    for k, poly in enumerate(rec.supports):
        if ordered:
            start, stop = next(bounds)
            if start == stop:
                continue
            sel = slice(int(start), int(stop))
        else:
            sel = index == k
            if not sel.any():
                continue
        lo, hi = poly.bounds()
        tab[sel, _C["support_xmin_m"]] = lo[0]
        tab[sel, _C["support_xmax_m"]] = hi[0]
        tab[sel, _C["support_ymin_m"]] = lo[1]
        tab[sel, _C["support_ymax_m"]] = hi[1]
        centre = poly.center_in_world
        tab[sel, _C["cp_ref_x_m"]] = centre[0]
        tab[sel, _C["cp_ref_y_m"]] = centre[1]
        tab[sel, _C["cop_outside_m"]] = distance_outside_polygon(poly, tab[sel][:, _COP])
        tab[sel, _C["cmp_outside_m"]] = distance_outside_polygon(poly, tab[sel][:, _CMP])
    ref = tab[:, _C["cp_ref_x_m"] : _C["cp_ref_y_m"] + 1]
    tab[:, _C["cp_error_m"]] = np.linalg.norm(tab[:, _CP] - ref, axis=1)


def _nanmax(values: np.ndarray) -> float | None:
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None


def _nanmin(values: np.ndarray) -> float | None:
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else None


def _last(values: np.ndarray) -> float | None:
    return float(values[-1]) if len(values) and np.isfinite(values[-1]) else None


def _stats_us(values: np.ndarray) -> dict[str, float] | None:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    return {"median": float(np.median(values)), "p99": float(np.percentile(values, 99))}


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def versions() -> dict[str, str | None]:
    """Versions of the simulator stack: mujoco, pinocchio, proxsuite (and which of its builds), surena_sim."""
    from surena_sim import __version__, proxsuite_build

    return {
        "mujoco": _version("mujoco"),
        "pinocchio": _version("pin"),
        "proxsuite": _version("proxsuite"),
        "proxsuite_build": proxsuite_build.loaded_build(),
        "surena_sim": __version__,
    }


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    return value


def summarize(scenario: Scenario, controller_name: str, plant_name: str, rec: Recording) -> dict[str, Any]:
    """Build the ``summary.json`` content of a recorded run (CONTRACT.md's fields, measured).

    Also fills the derived trace columns (support bounds, CP reference and error, distances outside).
    """
    _fill_support_columns(rec)
    tab = rec.table
    n = len(tab)
    time_s = tab[:, _T]
    col = {name: tab[:, i] for i, name in enumerate(ALL_COLUMNS)}
    period = rec.period_s
    h0 = float(rec.initial_com_in_world[2] - rec.initial_support_height_m)
    last_push_end = max((p.end for p in scenario.pushes), default=None)
    com_speed = np.linalg.norm(tab[:, _COMV], axis=1)
    inputs = verdict_mod.VerdictInputs(
        time_s=time_s,
        com_height_m=tab[:, _COM.start + 2] - rec.initial_support_height_m,
        nominal_com_height_m=h0,
        cp_error_m=col["cp_error_m"],
        com_speed_mps=com_speed,
        torso_tilt_rad=col["torso_tilt_rad"],
        foot_slip_m=col["foot_slip_m"],
        foot_tilt_rad=col["foot_tilt_rad"],
        duration_s=scenario.duration,
        last_push_end_s=last_push_end,
        illegal_contact=rec.illegal_contact,
        controller_error=rec.controller_error,
        plant_failure=rec.plant_failure,
        nan_state=rec.nan_state,
        stop_reason=rec.stopped_early,
    )
    if rec.stopped_early and n and time_s[-1] >= scenario.duration - 1e-6:
        rec.stopped_early = None
    result = verdict_mod.judge(inputs)
    stance_cols = [_HIP.start + (0 if side == "left" else 1) for side in scenario.stance_sides()]
    sim_time = float(n * period)
    impulse = (tab[:, _PUSH] * period).sum(axis=0) if n else np.zeros(3)
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "controller": controller_name,
        "terrain": scenario.terrain.kind,
        "support": scenario.stance.support,
        "plant": plant_name,
        "recovered": bool(result.recovered),
        "failure": result.failure,
        "failure_time_s": result.failure_time_s,
        "judged": bool(result.judged),
        "checks": result.checks,
        "failed_check": result.failed_check,
        "limit": result.limit,
        "stopped_early": rec.stopped_early,
        "push_impulse_Ns": [float(x) for x in impulse],
        "push_angular_impulse_about_com_Nms": [float(x) for x in rec.push_angular_impulse_about_com_Nms],
        "estimator": rec.estimator,
        "max_state_estimate_error": {
            "com_m": float(rec.max_estimate_error[0]),
            "com_velocity_mps": float(rec.max_estimate_error[1]),
            "base_tilt_rad": float(rec.max_estimate_error[2]),
        },
        "max_flywheel_torque_Nm": [_nanmax(np.abs(tab[:, _TAU.start + k])) for k in range(2)],
        "max_flywheel_torque_cmd_Nm": [_nanmax(np.abs(tab[:, _TAU_CMD.start + k])) for k in range(2)],
        "max_hip_pitch_rad": _nanmax(np.abs(tab[:, stance_cols])) if n else None,
        "max_cp_error_m": _nanmax(col["cp_error_m"]),
        "final_cp_error_m": _last(col["cp_error_m"]),
        "max_cop_outside_support_m": _nanmax(col["cop_outside_m"]),
        "max_cmp_outside_support_m": _nanmax(col["cmp_outside_m"]),
        "max_torso_tilt_rad": _nanmax(col["torso_tilt_rad"]),
        "final_torso_tilt_rad": _last(col["torso_tilt_rad"]),
        "settle_time_s": verdict_mod.settle_time_s(time_s, col["cp_error_m"], last_push_end or 0.0),
        "settle_threshold_m": verdict_mod.SETTLE_CP_ERROR_M,
        "foot_slip_m": _nanmax(col["foot_slip_m"]),
        "foot_tilt_rad": _nanmax(col["foot_tilt_rad"]),
        "final_com_speed_mps": _last(com_speed),
        "min_com_height_m": _nanmin(tab[:, _COM.start + 2] - rec.initial_support_height_m),
        "nominal_com_height_m": h0,
        "sim_time_s": sim_time,
        "wall_time_s": float(rec.wall_time_s),
        "real_time_factor": sim_time / rec.wall_time_s if rec.wall_time_s > 0 else None,
        "mpc_solve_us": _stats_us(col["mpc_solve_us"]),
        "wbc_solve_us": _stats_us(col["wbc_solve_us"]),
        "wbc_fallbacks": int(np.nansum(col["wbc_fallback"])) if n else 0,
        "controller_steps": rec.controller_steps,
        "control_period_s": period,
        "seed": scenario.seed,
        "versions": versions(),
        "settings": scenario_to_dict(scenario),
    }
    return _finite_or_none(summary)


# ---------------------------------------------------------------------------------------------------------
# The public entry
# ---------------------------------------------------------------------------------------------------------


def resolve_scenario(
    scenario: Scenario | str | Path,
    controller: str | None = None,
    overrides: Sequence[str] = (),
    seed: int | None = None,
) -> Scenario:
    """Return the scenario a run uses: loaded, then ``--controller``, ``--seed`` and ``--set`` applied.

    A ``controller`` other than the scenario's drops the scenario's ``[controller.params]`` (they belong to
    the other controller); ``--set controller.params.X=...`` overrides still apply after that.
    """
    extra: list[str] = []
    if seed is not None:
        extra.append(f"seed={int(seed)}")
    if isinstance(scenario, Scenario):
        sc = scenario
        if controller is not None and controller != sc.controller.name:
            sc = replace(sc, controller=replace(sc.controller, name=controller, params={}))
        return with_overrides(sc, [*extra, *overrides])
    if controller is None:
        return load_scenario(scenario, [*extra, *overrides])
    try:
        base_name: str | None = load_scenario(scenario).controller.name
    except ScenarioError:
        base_name = None
    pre = [f"controller.name={json.dumps(str(controller))}"]
    if controller != base_name:
        pre.append("controller.params={}")
    return load_scenario(scenario, [*pre, *extra, *overrides])


def default_out_dir(scenario: Scenario) -> Path:
    """Return ``runs/<scenario>-<controller>``, relative to the working directory."""
    return Path("runs") / f"{scenario.name}-{scenario.controller.name}"


def build_closed_loop(scenario: Scenario) -> tuple[Any, Any]:
    """Return ``(controller, plant)`` for a resolved scenario, as :func:`run` simulates them.

    The robot's reduced-model parameters (``robot_params_for``), the scenario's registered controller built
    with them, and its plant with the controller's oracle wish and support inset; pass both to
    :func:`simulate`.

    Raises:
        ControllerError, ModelError: an unknown controller or a robot model that cannot be loaded.

    """
    from surena_sim.plants import make_plant, robot_params_for

    robot = robot_params_for(scenario)
    ctrl = build_controller(scenario.controller.name, scenario.controller.params, robot)
    plant = make_plant(
        scenario,
        oracle=bool(getattr(ctrl, "wants_oracle", False)),
        robot=robot,
        support_inset=controller_support_inset(ctrl),
    )
    return ctrl, plant


def run(
    scenario: Scenario | str | Path,
    *,
    controller: str | None = None,
    out_dir: str | Path | None = None,
    video: bool = False,
    overrides: Sequence[str] = (),
    seed: int | None = None,
    write_outputs: bool = True,
    progress: bool | None = None,
    stop_on_failure: bool = False,
) -> Result:
    """Run one scenario in closed loop and write its outputs.

    Args:
        scenario: a :class:`Scenario`, a TOML file path, or a bundled scenario name.
        controller: a registered controller name replacing the scenario's (its params are dropped).
        out_dir: where to write (default ``runs/<scenario>-<controller>``).
        video: also render ``video.mp4`` (mujoco plant only; skipped with a warning on lipm).
        overrides: ``KEY=VALUE`` strings, as ``--set``.
        seed: replaces the scenario's seed.
        write_outputs: write summary.json, trace.csv, plot.png (and the video); false writes nothing.
        progress: show a progress bar (default: when stderr is a terminal).
        stop_on_failure: end the run at the first failed criterion (faster sweeps; the verdict is the same).

    Returns:
        The :class:`Result`.

    Raises:
        ScenarioError, ControllerError, ModelError: bad input (before anything is simulated or written).

    """
    sc = resolve_scenario(scenario, controller, overrides, seed)
    ctrl, plant = build_closed_loop(sc)
    render = bool(video and write_outputs)
    if render and plant.name != "mujoco":
        _LOG.warning("the %s plant has no full-body state to render: no video", plant.name)
        render = False
    out = Path(out_dir) if out_dir is not None else default_out_dir(sc)
    if write_outputs:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise SurenaError(
                f"--out {out}: cannot create the output folder ({exc.strerror or exc})"
            ) from exc
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)()) and not os.environ.get(
            "SURENA_NO_PROGRESS"
        )
    rec = simulate(
        sc,
        ctrl,
        plant,
        progress=progress,
        frame_times=frame_times_s(sc) if render else None,
        stop_on_failure=stop_on_failure,
    )
    summary = summarize(sc, sc.controller.name, plant.name, rec)
    trace = {name: rec.table[:, i].copy() for i, name in enumerate(ALL_COLUMNS)}
    paths: dict[str, Path] = {}
    if write_outputs:
        paths = write_outputs_for(sc, summary, trace, rec, out, plant if render else None)
    return Result(scenario=sc, summary=summary, trace=trace, paths=paths)


def write_outputs_for(
    scenario: Scenario,
    summary: dict[str, Any],
    trace: dict[str, np.ndarray],
    rec: Recording,
    out: Path,
    render_plant: Any | None,
) -> dict[str, Path]:
    """Write trace.csv, plot.png, video.mp4 (when ``render_plant``) and summary.json into ``out``."""
    from surena_sim.output.atomic import atomic_write_text
    from surena_sim.output.plot import plot_run
    from surena_sim.output.trace import write_trace_csv

    paths: dict[str, Path] = {}
    paths["trace"] = write_trace_csv(out / "trace.csv", {c: trace[c] for c in COLUMNS})
    paths["plot"] = plot_run(out / "plot.png", scenario, summary, trace)
    if render_plant is not None:
        from surena_sim.output.video import render_run_video

        video_path = render_run_video(out / "video.mp4", scenario, summary, trace, rec, render_plant)
        if video_path is not None:
            paths["video"] = video_path
    paths["summary"] = out / "summary.json"
    summary["files"] = {k: v.name for k, v in paths.items()}
    atomic_write_text(paths["summary"], json.dumps(summary, indent=2, default=str) + "\n")
    return paths
