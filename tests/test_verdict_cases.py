"""The recovery verdict on constructed runs: the baseline recovers, and each criterion alone flips it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from surena_sim.verdict import (
    CHECK_NAMES,
    TimedEvent,
    VerdictInputs,
    judge,
    settle_time_s,
)

N = 7001
T = np.linspace(0.0, 7.0, N)


def good_run(**changes) -> VerdictInputs:
    """A run that recovers: CP error decays after a push at 1.0-1.05 s, everything else quiet."""
    cp_error = np.where(T < 1.0, 0.0, 0.04 * np.exp(-(T - 1.0) / 0.3))
    base = VerdictInputs(
        time_s=T,
        com_height_m=np.full(N, 0.75),
        nominal_com_height_m=0.75,
        cp_error_m=cp_error,
        com_speed_mps=np.where(T < 1.0, 0.0, 0.2 * np.exp(-(T - 1.0) / 0.3)),
        torso_tilt_rad=np.where(T < 1.0, 0.0, 0.3 * np.exp(-(T - 1.0) / 0.5)),
        foot_slip_m=np.full(N, 0.001),
        foot_tilt_rad=np.full(N, 0.01),
        duration_s=7.0,
        last_push_end_s=1.05,
    )
    return replace(base, **changes)


def test_baseline_recovers():
    v = judge(good_run())
    assert v.recovered and v.failure is None and v.judged
    assert all(v.checks[name] for name in CHECK_NAMES)


def _spike(value_before, value, start, end=None):
    arr = np.full(N, value_before, dtype=float)
    arr[(T >= start) & (T < (end if end is not None else 99.0))] = value
    return arr


CASES = [
    ("no_illegal_contact", {"illegal_contact": TimedEvent(3.0, "torso")}, "fell: torso touched terrain"),
    ("com_height", {"com_height_m": _spike(0.75, 0.59, 3.0, 3.1)}, "fell: CoM below 0.8 x nominal height"),
    ("foot_slip", {"foot_slip_m": _spike(0.0, 0.03, 2.0)}, "stance foot slipped 0.030 m"),
    ("foot_tilt", {"foot_tilt_rad": _spike(0.0, 0.12, 2.0)}, "stance foot tilted 0.120 rad"),
    (
        "no_controller_error",
        {"controller_error": TimedEvent(1.2, "RuntimeError: boom")},
        "controller error: Runtime",
    ),
    (
        "no_plant_failure",
        {"plant_failure": TimedEvent(1.2, "flywheel past its limit")},
        "flywheel past its limit",
    ),
    ("finite_state", {"nan_state": TimedEvent(2.0, "NaN in state")}, "NaN in state"),
    ("final_cp_error", {"cp_error_m": _spike(0.0, 0.05, 6.5)}, "CP error 0.050 m at the end"),
    ("final_com_speed", {"com_speed_mps": _spike(0.0, 0.06, 6.9)}, "CoM speed 0.060 m/s at the end"),
    ("final_torso_tilt", {"torso_tilt_rad": _spike(0.0, 0.15, 5.0)}, "torso tilt 0.150 rad at the end"),
]


@pytest.mark.parametrize(("check", "changes", "reason"), CASES, ids=[c[0] for c in CASES])
def test_each_criterion_flips_the_verdict(check, changes, reason):
    v = judge(good_run(**changes))
    assert not v.recovered
    assert v.failure.startswith(reason), v.failure
    assert not v.checks[check]
    assert [name for name in CHECK_NAMES if not v.checks[name]] == [check]


@pytest.mark.parametrize(
    ("name", "limit"),
    [
        ("foot_slip_m", 0.02),
        ("foot_tilt_rad", 0.1),
        ("cp_error_m", 0.02),
        ("com_speed_mps", 0.05),
        ("torso_tilt_rad", 0.1),
    ],
)
def test_limits_are_strict_at_the_threshold(name, limit):
    below = judge(good_run(**{name: _spike(0.0, limit * 0.999, 6.0)}))
    at = judge(good_run(**{name: _spike(0.0, limit, 6.0)}))
    assert below.recovered and not at.recovered


def test_com_height_threshold_is_relative_to_nominal():
    assert judge(good_run(com_height_m=_spike(0.75, 0.601, 3.0, 3.1))).recovered
    assert not judge(good_run(com_height_m=_spike(0.75, 0.599, 3.0, 3.1))).recovered


def test_a_fallen_robot_is_never_recovered_even_if_it_ends_still():
    """Lying on the ground: CoM low, torso touching, but CP error, speed and final values look calm."""
    fallen = good_run(
        com_height_m=_spike(0.75, 0.12, 2.5),
        torso_tilt_rad=_spike(0.0, 0.05, 2.5),
        illegal_contact=TimedEvent(2.4, "torso"),
        cp_error_m=np.zeros(N),
        com_speed_mps=np.zeros(N),
    )
    v = judge(fallen)
    assert not v.recovered
    assert v.failure == "fell: torso touched terrain"  # the first thing that went wrong
    assert v.failure_time_s == pytest.approx(2.4)
    assert not v.checks["com_height"]


def test_the_earliest_failure_is_reported():
    v = judge(good_run(foot_slip_m=_spike(0.0, 0.05, 4.0), illegal_contact=TimedEvent(5.0, "left_shin")))
    assert v.failure.startswith("stance foot slipped") and v.failure_time_s == pytest.approx(4.0)


def test_a_run_that_stopped_early_is_not_recovered():
    k = 3000
    short = good_run(
        time_s=T[:k],
        com_height_m=np.full(k, 0.75),
        cp_error_m=np.zeros(k),
        com_speed_mps=np.zeros(k),
        torso_tilt_rad=np.zeros(k),
        foot_slip_m=np.zeros(k),
        foot_tilt_rad=np.zeros(k),
    )
    v = judge(short)
    assert not v.recovered and v.failure.startswith("run stopped early") and not v.checks["full_duration"]
    empty = good_run(
        time_s=np.zeros(0),
        com_height_m=np.zeros(0),
        cp_error_m=np.zeros(0),
        com_speed_mps=np.zeros(0),
        torso_tilt_rad=np.zeros(0),
        foot_slip_m=np.zeros(0),
        foot_tilt_rad=np.zeros(0),
    )
    assert not judge(empty).recovered


def test_short_runs_are_not_judged():
    t = np.linspace(0.0, 2.0, 2001)
    z = np.zeros_like(t)
    v = judge(VerdictInputs(t, z + 0.75, 0.75, z, z, z, z, z, duration_s=2.0, last_push_end_s=1.05))
    assert not v.recovered and not v.judged and v.failure.startswith("not judged")
    assert all(v.checks.values())  # every criterion passed; only the length is missing


def test_nan_values_fail_the_end_checks():
    v = judge(good_run(cp_error_m=_spike(0.0, np.nan, 6.9)))
    assert not v.recovered and not v.checks["final_cp_error"]


def test_settle_time():
    t = np.arange(0, 5001) * 0.001
    err = np.where(t < 1.0, 0.0, 0.05 * np.exp(-(t - 1.0) / 0.5))
    # independent: 0.05 exp(-s/0.5) < 0.02  <=>  s > 0.5 ln(2.5)
    expected = 0.5 * np.log(2.5)
    assert settle_time_s(t, err, 1.0) == pytest.approx(expected, abs=0.0015)
    assert settle_time_s(t, np.zeros_like(t), 1.0) == 0.0
    assert settle_time_s(t, np.full_like(t, 0.03), 1.0) is None
    bump = err.copy()
    bump[(t > 3.0) & (t < 3.2)] = 0.025  # a late excursion resets it
    assert settle_time_s(t, bump, 1.0) == pytest.approx(3.2 - 1.0, abs=0.0015)


LIMITS = {
    "no_illegal_contact": "illegal_contact",
    "com_height": "com_height",
    "foot_slip": "foot_slip",
    "foot_tilt": "foot_tilt",
    "no_controller_error": "controller_error",
    "no_plant_failure": "plant_failure",
    "finite_state": "finite_state",
    "final_cp_error": "final_cp_error",
    "final_com_speed": "final_com_speed",
    "final_torso_tilt": "final_torso_tilt",
}


@pytest.mark.parametrize(("check", "changes", "reason"), CASES, ids=[c[0] for c in CASES])
def test_the_failed_check_names_the_limit(check, changes, reason):
    v = judge(good_run(**changes))
    assert v.failed_check == check and v.limit == LIMITS[check]
    assert judge(good_run()).limit is None and judge(good_run()).failed_check is None


def test_limit_of_a_fall_and_of_the_flywheel_angle():
    fell = judge(good_run(time_s=T[:3000], stop_reason="fell: CP more than 1 m from the support centre"))
    assert fell.failed_check == "full_duration" and fell.limit == "fell"
    # no sole carries load: the state is finite, the CoP undefined: a fall, not a numerical failure
    unloaded = judge(good_run(nan_state=TimedEvent(1.47, "fell: no load on the stance sole (CoP undefined)")))
    assert unloaded.failed_check == "finite_state" and unloaded.limit == "fell"
    assert judge(good_run(nan_state=TimedEvent(1.47, "NaN in state"))).limit == "finite_state"
    angle = judge(good_run(plant_failure=TimedEvent(1.4, "flywheel past its angle limit (1.001 x ...)")))
    assert angle.failed_check == "no_plant_failure" and angle.limit == "flywheel_angle"
    # the earliest failure decides, whatever comes later
    both = judge(good_run(foot_slip_m=_spike(0.0, 0.03, 2.0), torso_tilt_rad=_spike(0.0, 0.15, 5.0)))
    assert both.limit == "foot_slip"
