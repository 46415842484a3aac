"""The stress sweep: per push direction (and push duration), the largest push the robot recovers from.

Each direction runs its own :class:`~surena_sim.stress.bisect.Bisection` on the force magnitude; the runs
of one direction are sequential, the directions run in parallel on a backend. Every decision (which force to
try next) is taken here, in the calling process, from the verdicts alone, and each run is deterministic, so
serial, process-pool and Dask sweeps try the same forces and give identical results. Each finished run is
appended to the journal before the next one of its direction is submitted; ``resume`` replays the journal and
submits only what is missing.

A stress run is the base scenario with its pushes replaced by one horizontal push at the CoM (or at a point of
a body: ``push_body`` / ``push_point_m``),
``force = F (cos a, sin a, 0)`` from ``push_start_s`` for ``push_duration_s``, and a duration of
``push_start_s + push_duration_s + settle_s`` (at least the 5 s after the push the verdict requires).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.errors import SurenaError
from surena_sim.scenario import Push, Scenario
from surena_sim.state import RobotParams
from surena_sim.stress.backends import Backend, SerialBackend
from surena_sim.stress.bisect import Bisection
from surena_sim.stress.bound import capturability_bound
from surena_sim.stress.journal import JOURNAL_NAME, Journal, RunRecord, run_key
from surena_sim.support import SupportPolygon

_LOG = logging.getLogger(__name__)

DEFAULT_DIRECTIONS = 16
DEFAULT_PUSH_DURATION_S = 0.05
DEFAULT_PUSH_START_S = 1.0
DEFAULT_SETTLE_S = 5.0
DEFAULT_TOLERANCE_N = 10.0
DEFAULT_MAX_FORCE_FACTOR = 1.3

#: summary.json fields kept per run in the journal.
RUN_METRICS = (
    "limit",
    "max_flywheel_torque_Nm",
    "max_cp_error_m",
    "final_cp_error_m",
    "settle_time_s",
    "max_torso_tilt_rad",
)


def default_angles(directions: int) -> tuple[float, ...]:
    """``directions`` push angles evenly spread over the circle, from 0 deg, in [deg]."""
    if directions < 1:
        raise SurenaError(f"--directions: must be >= 1, got {directions}")
    return tuple(360.0 * k / directions for k in range(directions))


@dataclass(frozen=True)
class StressSettings:
    """What a sweep does (everything that changes its results).

    Attributes:
        controller: registered controller name.
        angles_deg: push directions, in [deg] (0 = +x forward, 90 = +y left).
        durations_s: push durations, in [s]; one bisection per (duration, angle).
        push_start_s: push start, in [s].
        settle_s: simulated time after the push ends, in [s] (>= 5 for a judged run).
        max_force_N: upper end of every search, in [N]; ``None``: ``max_force_factor`` x the bound.
        max_force_factor: upper end as a multiple of the direction's bound (when ``max_force_N`` is None).
        tolerance_N: final bisection interval, in [N].
        push_body: where the push acts: ``"com"`` (the paper's; default), ``"pelvis"``, ``"torso"`` or a body
            of the robot model (as ``push[].body``).
        push_point_m: point of application in that body's frame, shape ``(3,)`` in [m] (not for the CoM).

    """

    controller: str
    angles_deg: tuple[float, ...] = field(default_factory=lambda: default_angles(DEFAULT_DIRECTIONS))
    durations_s: tuple[float, ...] = (DEFAULT_PUSH_DURATION_S,)
    push_start_s: float = DEFAULT_PUSH_START_S
    settle_s: float = DEFAULT_SETTLE_S
    max_force_N: float | None = None
    max_force_factor: float = DEFAULT_MAX_FORCE_FACTOR
    tolerance_N: float = DEFAULT_TOLERANCE_N
    push_body: str = "com"
    push_point_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not self.angles_deg:
            raise SurenaError("--angles: give at least one angle")
        if not self.durations_s or min(self.durations_s) <= 0:
            raise SurenaError(f"--push-duration: must be > 0, got {self.durations_s}")
        if not self.tolerance_N > 0:
            raise SurenaError(f"--tolerance: must be > 0, got {self.tolerance_N}")
        if self.max_force_N is not None and not self.max_force_N > 0:
            raise SurenaError(f"--max-force: must be > 0, got {self.max_force_N}")
        if not self.max_force_factor > 0:
            raise SurenaError(f"max_force_factor must be > 0, got {self.max_force_factor}")
        if self.push_start_s < 0 or self.settle_s <= 0:
            raise SurenaError("push start must be >= 0 and settle time > 0")
        if len(self.push_point_m) != 3 or not all(math.isfinite(x) for x in self.push_point_m):
            raise SurenaError(f"--push-point: give 3 finite numbers X,Y,Z in [m], got {self.push_point_m}")
        if self.push_body == "com" and any(self.push_point_m):
            raise SurenaError(
                "--push-point: a push at the CoM has no point of application (give --push-body)"
            )

    def to_json(self) -> dict[str, Any]:
        """Return the settings as a JSON object."""
        return {
            "controller": self.controller,
            "angles_deg": list(self.angles_deg),
            "durations_s": list(self.durations_s),
            "push_start_s": self.push_start_s,
            "settle_s": self.settle_s,
            "max_force_N": self.max_force_N,
            "max_force_factor": self.max_force_factor,
            "tolerance_N": self.tolerance_N,
            # only off the CoM, so journals of CoM sweeps written before these keys still resume
            **(
                {"push_body": self.push_body, "push_point_m": list(self.push_point_m)}
                if self.push_body != "com"
                else {}
            ),
        }


@dataclass(frozen=True)
class RunTask:
    """One simulation of a sweep (picklable; runs on any backend).

    Attributes:
        scenario: the stress scenario (one push, duration set).
        controller: registered controller name.
        angle_deg, push_duration_s, force_N: the push, in [deg], [s], [N].

    """

    scenario: Scenario
    controller: str
    angle_deg: float
    push_duration_s: float
    force_N: float


@dataclass(frozen=True)
class RunOutcome:
    """The verdict of one run: ``recovered``, ``failure``, ``wall_s`` [s] and a few summary ``metrics``."""

    recovered: bool
    failure: str | None
    wall_s: float
    metrics: Mapping[str, Any]


class _LogCollector(logging.Handler):
    """Keeps the count and the first message of the warnings logged during one run."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.count = 0
        self.first: str | None = None

    def emit(self, record: logging.LogRecord) -> None:
        self.count += 1
        if self.first is None:
            self.first = record.getMessage()[:300]


def evaluate_run(task: RunTask) -> RunOutcome:
    """Simulate one stress run with the runner (no files written) and return its verdict.

    Warnings logged during the run (a controller's per-tick solver messages, say) are not printed, which
    would flood a sweep's output: their count and the first one go into the run's metrics and the journal.
    """
    from surena_sim import runner

    root = logging.getLogger()
    collector = _LogCollector()
    saved_handlers, saved_level = root.handlers[:], root.level
    root.handlers = [collector]
    root.setLevel(logging.WARNING)
    t0 = time.perf_counter()
    try:
        result = runner.run(
            task.scenario,
            controller=task.controller,
            write_outputs=False,
            progress=False,
            stop_on_failure=True,
        )
    finally:
        root.handlers = saved_handlers
        root.setLevel(saved_level)
    summary = result.summary
    metrics = {k: _jsonable(summary.get(k)) for k in RUN_METRICS if k in summary}
    if collector.count:
        metrics["warnings"] = collector.count
        metrics["first_warning"] = collector.first
    return RunOutcome(bool(result.recovered), summary.get("failure"), time.perf_counter() - t0, metrics)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def push_direction(angle_deg: float) -> np.ndarray:
    """Return the unit horizontal direction of a push angle, shape ``(2,)``."""
    a = math.radians(angle_deg)
    return np.array([math.cos(a), math.sin(a)])


def stress_scenario(
    base: Scenario, settings: StressSettings, angle_deg: float, push_duration_s: float, force_N: float
) -> Scenario:
    """Return the base scenario with one push of ``force_N`` along ``angle_deg``, of the sweep's length."""
    d = push_direction(angle_deg)
    push = Push(
        start=settings.push_start_s,
        duration=float(push_duration_s),
        force=(float(force_N * d[0]), float(force_N * d[1]), 0.0),
        body=settings.push_body,
        point=tuple(float(x) for x in settings.push_point_m),
    )
    duration = settings.push_start_s + push_duration_s + settings.settle_s
    return dataclasses.replace(base, pushes=(push,), duration=float(duration))


@dataclass(frozen=True)
class Geometry:
    """What the bound needs of a scenario: the robot's parameters, its support polygon and CP reference."""

    robot: RobotParams
    support: SupportPolygon
    cp_ref_in_world: np.ndarray


def scenario_geometry(scenario: Scenario) -> Geometry:
    """Robot parameters and support polygon of a scenario, from its plant's initial state.

    The parameters are the simulated robot's own (``[mismatch]`` is what the controllers believe, not what
    bounds the robot): a 5 % mass error must not raise the bound the controllers are measured against.
    """
    from surena_sim.plants import make_plant, robot_params_for

    robot = robot_params_for(scenario, believed=False)
    support = make_plant(scenario, robot=robot).reset().support
    return Geometry(robot, support, np.asarray(support.center_in_world, dtype=float))


@dataclass
class DirectionResult:
    """The search of one (push duration, angle).

    Attributes:
        angle_deg: push direction, in [deg].
        push_duration_s: push duration, in [s].
        bound_force_N: the analytic bound for this direction and duration, in [N].
        bisection: the search state (history, result).
        records: the journal records of its runs, in order.
        bound_ankle_only_N: the same bound without the flywheel (ankle strategy alone), in [N].
        bound_detail: every parameter and intermediate of the bound (``CapturabilityBound.to_dict()``).

    """

    angle_deg: float
    push_duration_s: float
    bound_force_N: float
    bisection: Bisection
    records: list[RunRecord] = field(default_factory=list)
    bound_ankle_only_N: float = math.nan
    bound_detail: dict[str, Any] = field(default_factory=dict)

    @property
    def max_force_N(self) -> float:
        """Largest recovered force, in [N]."""
        return self.bisection.result_N

    @property
    def impulse_Ns(self) -> float:
        """``max_force_N * push_duration_s``, in [N s]."""
        return self.max_force_N * self.push_duration_s

    @property
    def ratio(self) -> float:
        """``max_force_N / bound_force_N``."""
        return self.max_force_N / self.bound_force_N if self.bound_force_N > 0 else math.nan

    @property
    def runs(self) -> int:
        """How many runs the search took."""
        return len(self.bisection.trials)

    @property
    def limit(self) -> str:
        """What failed first in the smallest failed push (the verdict's ``limit``); ``""`` if none failed.

        ``"unknown"`` for a journal written before runs recorded it.
        """
        failed = [r for r in self.records if not r.recovered]
        if not failed:
            return ""
        smallest = min(failed, key=lambda r: r.force_N)
        return str(smallest.metrics.get("limit") or "unknown")


@dataclass
class StressResult:
    """A finished sweep.

    Attributes:
        scenario: the base scenario's name.
        controller: the controller's name.
        plant: the plant the runs used.
        settings: the sweep's settings.
        geometry: robot parameters and support polygon the bound used.
        directions: one result per (duration, angle), sorted.
        runs_executed: runs simulated by this call.
        runs_reused: runs taken from the journal (``resume``).
        wall_s: wall-clock time of this call, in [s].
        backend: backend name; workers: its parallelism.

    """

    scenario: str
    controller: str
    plant: str
    settings: StressSettings
    geometry: Geometry
    directions: list[DirectionResult]
    runs_executed: int
    runs_reused: int
    wall_s: float
    backend: str
    workers: int
    paths: dict[str, Path] = field(default_factory=dict)


def journal_identity(base: Scenario, settings: StressSettings) -> dict[str, Any]:
    """Return what a journal must match to be resumed: the scenario's content and the settings."""
    from surena_sim.scenario import scenario_to_dict

    scenario = scenario_to_dict(dataclasses.replace(base, pushes=(), duration=0.0, source=None))
    return {"scenario": scenario, "settings": settings.to_json()}


def run_sweep(
    base: Scenario,
    settings: StressSettings,
    *,
    out_dir: Path,
    backend: Backend | None = None,
    resume: bool = False,
    progress: bool = True,
    evaluate: Callable[[RunTask], RunOutcome] = evaluate_run,
    geometry: Geometry | None = None,
) -> StressResult:
    """Run (or resume) a sweep; writes only the journal (see ``report`` for the result files).

    Args:
        base: the scenario to stress (terrain, stance, controller params, plant).
        settings: directions, durations, search range and tolerance.
        out_dir: folder of the journal.
        backend: where runs execute (default serial, in this process).
        resume: continue from the journal in ``out_dir`` instead of starting over.
        progress: show a progress bar on stderr.
        evaluate: the function that simulates one run (a picklable top-level function).
        geometry: robot and support for the bound (default: from the scenario's plant).

    Raises:
        SurenaError: bad settings, a journal of other settings on ``resume``, or a run that raised one.

    """
    t0 = time.perf_counter()
    backend = backend or SerialBackend()
    geometry = geometry or scenario_geometry(base)
    out_dir = Path(out_dir)
    directions: list[DirectionResult] = []
    for duration in settings.durations_s:
        for angle in settings.angles_deg:
            full = capturability_bound(geometry.robot, geometry.support, angle, duration)
            ankle = capturability_bound(
                geometry.robot, geometry.support, angle, duration, torque_limit_Nm=0.0
            )
            bound = full.max_force_N
            upper = (
                settings.max_force_N
                if settings.max_force_N is not None
                else settings.max_force_factor * bound
            )
            if not upper > 0:
                raise SurenaError(f"direction {angle:g} deg: the bound is {bound:g} N; give --max-force")
            directions.append(
                DirectionResult(
                    angle,
                    duration,
                    bound,
                    Bisection(upper, settings.tolerance_N),
                    bound_ankle_only_N=ankle.max_force_N,
                    bound_detail=full.to_dict(),
                )
            )

    journal = Journal(out_dir / JOURNAL_NAME, journal_identity(base, settings), resume=resume)
    bar = _progress_bar(sum(d.bisection.planned_runs for d in directions), base, settings, progress)
    pending: dict[Any, tuple[DirectionResult, float]] = {}
    counts = {"executed": 0, "reused": 0}

    def advance(d: DirectionResult) -> None:
        while (force := d.bisection.next_force()) is not None:
            record = journal.get(run_key(d.angle_deg, d.push_duration_s, force))
            if record is None:
                task = RunTask(
                    stress_scenario(base, settings, d.angle_deg, d.push_duration_s, force),
                    settings.controller,
                    d.angle_deg,
                    d.push_duration_s,
                    force,
                )
                pending[backend.submit(evaluate, task)] = (d, force)
                return
            d.bisection.record(force, record.recovered, record.failure)
            d.records.append(record)
            counts["reused"] += 1
            bar.update(1)
        if d.bisection.censored:
            _LOG.warning(
                "direction %g deg, %g s: recovered at the search's upper end %.1f N (a lower bound only)",
                d.angle_deg,
                d.push_duration_s,
                d.bisection.max_force_N,
            )
        bar.total = sum(x.bisection.planned_runs for x in directions)
        bar.refresh()

    try:
        for d in directions:
            advance(d)
        while pending:
            done, _ = backend.wait_any(list(pending))
            for future in sorted(done, key=lambda f: _order(pending[f])):
                d, force = pending.pop(future)
                outcome: RunOutcome = future.result()
                record = RunRecord(
                    d.angle_deg,
                    d.push_duration_s,
                    force,
                    outcome.recovered,
                    outcome.failure,
                    outcome.wall_s,
                    dict(outcome.metrics),
                )
                journal.append(record)
                counts["executed"] += 1
                bar.update(1)
                d.bisection.record(force, record.recovered, record.failure)
                d.records.append(record)
                advance(d)
    finally:
        bar.close()
        journal.close()
        backend.close()

    return StressResult(
        scenario=base.name,
        controller=settings.controller,
        plant=base.sim.plant,
        settings=settings,
        geometry=geometry,
        directions=directions,
        runs_executed=counts["executed"],
        runs_reused=counts["reused"],
        wall_s=time.perf_counter() - t0,
        backend=backend.name,
        workers=backend.workers,
    )


def _order(item: tuple[DirectionResult, float]) -> tuple[float, float]:
    d, _ = item
    return (d.push_duration_s, d.angle_deg)


class _NoBar:
    total = 0

    def update(self, n: int = 1) -> None:
        pass

    def refresh(self) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, base: Scenario, settings: StressSettings, enabled: bool) -> Any:
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(
        total=total, desc=f"stress {base.name} / {settings.controller}", unit="run", dynamic_ncols=True
    )


def parse_floats(text: str, option: str) -> tuple[float, ...]:
    """Comma-separated numbers (``"0,45,90"``) as floats; SurenaError naming ``option`` otherwise."""
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError as exc:
        raise SurenaError(f"{option}: expected comma-separated numbers, got {text!r}") from exc
    if not values or not all(math.isfinite(v) for v in values):
        raise SurenaError(f"{option}: expected finite comma-separated numbers, got {text!r}")
    return values


def sorted_unique(values: Sequence[float]) -> tuple[float, ...]:
    """Values without duplicates, in the given order."""
    seen: list[float] = []
    for v in values:
        if v not in seen:
            seen.append(v)
    return tuple(seen)
