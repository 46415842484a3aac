"""The recovery verdict of CONTRACT.md, as a pure function over the arrays of a run.

A run is ``recovered`` only if, over the whole run:

1. no robot geom other than the stance sole(s) touches the terrain;
2. the CoM stays above ``COM_HEIGHT_FRACTION`` (0.8) of its nominal height above the support;
3. the stance foot slips less than ``MAX_FOOT_SLIP_M`` (0.02 m) and tilts less than ``MAX_FOOT_TILT_RAD``
   (0.1 rad);
4. there is no controller error, no plant failure and no NaN in the state;

and at the end of the run: ``|xi - xi_ref| < MAX_FINAL_CP_ERROR_M`` (0.02 m), ``|CoM velocity| <
MAX_FINAL_COM_SPEED_MPS`` (0.05 m/s) and torso tilt ``< MAX_FINAL_TORSO_TILT_RAD`` (0.1 rad). A run that
stopped early, or that ends less than 5 s after its last push (``[sim] allow_short``), is never recovered.
``xi_ref`` is the centre of the tick's support polygon.

When several criteria fail, ``failure`` names the one that failed first in time (the end-state checks fail at
the end of the run); ``checks`` tells each criterion apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from surena_sim.scenario import MIN_TIME_AFTER_PUSH_S

COM_HEIGHT_FRACTION = 0.8
MAX_FOOT_SLIP_M = 0.02
MAX_FOOT_TILT_RAD = 0.1
MAX_FINAL_CP_ERROR_M = 0.02
MAX_FINAL_COM_SPEED_MPS = 0.05
MAX_FINAL_TORSO_TILT_RAD = 0.1
SETTLE_CP_ERROR_M = 0.02
"""CP error below which the robot counts as settled (``settle_time_s``), in [m]."""

CHECK_NAMES = (
    "no_illegal_contact",
    "com_height",
    "foot_slip",
    "foot_tilt",
    "no_controller_error",
    "no_plant_failure",
    "finite_state",
    "final_cp_error",
    "final_com_speed",
    "final_torso_tilt",
    "full_duration",
)


LIMIT_NAMES = {name: name.removeprefix("no_") for name in CHECK_NAMES}
"""The name of each check as a stress map's ``limit`` (``no_illegal_contact`` -> ``illegal_contact``)."""


def limit_name(check: str | None, reason: str | None) -> str | None:
    """Name what limited a failed run, for a stress map's ``limit`` column; ``None`` when nothing failed.

    The name of the first failed check (:data:`LIMIT_NAMES`), made more specific for the checks that cover
    several causes: a run stopped early because the robot clearly fell, or whose stance sole carries no load
    (a finite state with an undefined CoP: ``fell``, not ``finite_state``), and the lipm plant's flywheel
    reaching its angle limit (``flywheel_angle``).
    """
    if check is None:
        return None
    text = (reason or "").lower()
    if check in ("full_duration", "finite_state") and "fell" in text:
        return "fell"
    if check == "no_plant_failure" and "angle limit" in text:
        return "flywheel_angle"
    if check == "no_plant_failure" and "fell" in text:
        return "fell"
    return LIMIT_NAMES.get(check, check)


@dataclass(frozen=True)
class TimedEvent:
    """Something that happened at one time: ``time_s`` in [s] and a short ``what``."""

    time_s: float
    what: str


@dataclass(frozen=True)
class VerdictInputs:
    """What the verdict needs of a run; arrays have one entry per control tick, shape ``(n,)``.

    Attributes:
        time_s: tick times, in [s].
        com_height_m: CoM height above the initial support height, in [m].
        nominal_com_height_m: the same at the start of the run, in [m].
        cp_error_m: ``|xi - xi_ref|`` per tick, in [m].
        com_speed_mps: ``|CoM velocity|`` per tick, in [m/s].
        torso_tilt_rad: torso tilt from upright per tick, in [rad].
        foot_slip_m: largest stance-sole slip so far per tick, in [m].
        foot_tilt_rad: largest stance-sole tilt so far per tick, in [rad].
        duration_s: the scenario's duration, in [s].
        last_push_end_s: end of the last push, in [s] (``None`` without pushes).
        illegal_contact: first tick where a geom other than a stance sole touched the terrain.
        controller_error: the controller's exception, if it raised.
        plant_failure: the plant's reported failure, if any.
        nan_state: first tick with a non-finite state, if any.
        stop_reason: why the run stopped before its duration, if it did (said in the failure).

    """

    time_s: np.ndarray
    com_height_m: np.ndarray
    nominal_com_height_m: float
    cp_error_m: np.ndarray
    com_speed_mps: np.ndarray
    torso_tilt_rad: np.ndarray
    foot_slip_m: np.ndarray
    foot_tilt_rad: np.ndarray
    duration_s: float
    last_push_end_s: float | None = None
    illegal_contact: TimedEvent | None = None
    controller_error: TimedEvent | None = None
    plant_failure: TimedEvent | None = None
    nan_state: TimedEvent | None = None
    stop_reason: str | None = None


@dataclass(frozen=True)
class Verdict:
    """The outcome of :func:`judge`.

    Attributes:
        recovered: CONTRACT.md's definition, see the module docstring.
        failure: short reason of the first failed criterion, ``None`` when recovered.
        failure_time_s: when that criterion first failed, in [s] (``None`` when recovered).
        judged: false when the run was too short after its last push to be judged (never recovered then).
        checks: each criterion of ``CHECK_NAMES`` -> passed.
        failed_check: the criterion of ``failure`` (the first to fail), ``None`` when recovered.
        limit: :func:`limit_name` of ``failed_check`` (what a stress map reports), ``None`` when recovered.

    """

    recovered: bool
    failure: str | None
    failure_time_s: float | None
    judged: bool
    checks: dict[str, bool] = field(default_factory=dict)
    failed_check: str | None = None
    limit: str | None = None


def _first_true(mask: np.ndarray) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else None


def judge(inputs: VerdictInputs) -> Verdict:
    """Apply the recovery criteria to a run (a pure function of its arrays)."""
    t = np.asarray(inputs.time_s, dtype=float)
    failures: list[tuple[float, int, str, str]] = []  # (time, priority, check, reason)
    n = t.size
    end_time = float(t[-1]) if n else 0.0

    def add(check: str, time_s: float, reason: str) -> None:
        failures.append((time_s, CHECK_NAMES.index(check), check, reason))

    if inputs.illegal_contact is not None:
        add(
            "no_illegal_contact",
            inputs.illegal_contact.time_s,
            f"fell: {inputs.illegal_contact.what} touched terrain",
        )
    if inputs.controller_error is not None:
        add(
            "no_controller_error",
            inputs.controller_error.time_s,
            f"controller error: {inputs.controller_error.what}",
        )
    if inputs.plant_failure is not None:
        add("no_plant_failure", inputs.plant_failure.time_s, inputs.plant_failure.what)
    if inputs.nan_state is not None:
        add("finite_state", inputs.nan_state.time_s, inputs.nan_state.what)

    nominal = float(inputs.nominal_com_height_m)
    height = np.asarray(inputs.com_height_m, dtype=float)
    with np.errstate(invalid="ignore"):
        low = _first_true(~(height >= COM_HEIGHT_FRACTION * nominal))
    if low is not None and np.isfinite(height[low]):
        add(
            "com_height",
            float(t[low]),
            f"fell: CoM below {COM_HEIGHT_FRACTION:g} x nominal height"
            f" ({height[low]:.3f} m of {nominal:.3f} m)",
        )
    slip = np.asarray(inputs.foot_slip_m, dtype=float)
    with np.errstate(invalid="ignore"):
        i = _first_true(slip >= MAX_FOOT_SLIP_M)
    if i is not None:
        add("foot_slip", float(t[i]), f"stance foot slipped {np.nanmax(slip):.3f} m")
    tilt = np.asarray(inputs.foot_tilt_rad, dtype=float)
    with np.errstate(invalid="ignore"):
        i = _first_true(tilt >= MAX_FOOT_TILT_RAD)
    if i is not None:
        add("foot_tilt", float(t[i]), f"stance foot tilted {np.nanmax(tilt):.3f} rad")

    stopped_early = n == 0 or end_time < inputs.duration_s - 1e-6
    if stopped_early:
        why = f": {inputs.stop_reason}" if inputs.stop_reason else ""
        add("full_duration", end_time, f"run stopped early at {end_time:.3f} s{why}")
    else:
        cp_end = float(inputs.cp_error_m[-1])
        if not cp_end < MAX_FINAL_CP_ERROR_M:
            add("final_cp_error", end_time, f"CP error {cp_end:.3f} m at the end")
        speed_end = float(inputs.com_speed_mps[-1])
        if not speed_end < MAX_FINAL_COM_SPEED_MPS:
            add("final_com_speed", end_time, f"CoM speed {speed_end:.3f} m/s at the end")
        tilt_end = float(inputs.torso_tilt_rad[-1])
        if not tilt_end < MAX_FINAL_TORSO_TILT_RAD:
            add("final_torso_tilt", end_time, f"torso tilt {tilt_end:.3f} rad at the end")

    checks = {name: True for name in CHECK_NAMES}
    for _, _, check, _ in failures:
        checks[check] = False
    judged = (
        inputs.last_push_end_s is None
        or inputs.duration_s - inputs.last_push_end_s >= MIN_TIME_AFTER_PUSH_S - 1e-9
    )
    if failures:
        time_s, _, check, reason = min(failures)
        return Verdict(False, reason, float(time_s), judged, checks, check, limit_name(check, reason))
    if not judged:
        after = inputs.duration_s - (inputs.last_push_end_s or 0.0)
        reason = f"not judged: the run ends {after:.2f} s after its last push (< {MIN_TIME_AFTER_PUSH_S:g} s)"
        return Verdict(False, reason, end_time, False, checks, "full_duration", "not_judged")
    return Verdict(True, None, None, True, checks)


def settle_time_s(time_s: np.ndarray, cp_error_m: np.ndarray, after_s: float) -> float | None:
    """Time after ``after_s`` (the last push's end) from which the CP error stays below ``SETTLE_CP_ERROR_M``.

    It is ``t* - after_s`` where ``t*`` is the earliest tick time ``>= after_s`` such that the error at
    every tick from ``t*`` to the end is below the threshold; 0 if it never rises above it after
    ``after_s``; ``None`` if it is still above it at the last tick (never settles).

    Args:
        time_s: tick times, shape ``(n,)`` in [s].
        cp_error_m: ``|xi - xi_ref|``, shape ``(n,)`` in [m].
        after_s: when to start counting, in [s].

    """
    t = np.asarray(time_s, dtype=float)
    err = np.asarray(cp_error_m, dtype=float)
    sel = t >= after_s - 1e-12
    t, err = t[sel], err[sel]
    if t.size == 0:
        return None
    with np.errstate(invalid="ignore"):
        bad = ~(err < SETTLE_CP_ERROR_M)
    if not bad.any():
        return 0.0
    last_bad = int(np.flatnonzero(bad)[-1])
    if last_bad == t.size - 1:
        return None
    return float(t[last_bad + 1] - after_s)
