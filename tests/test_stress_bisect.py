"""The bisection state machine against a known recovery threshold."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surena_sim.stress.bisect import Bisection, planned_runs


def search(threshold_N: float, max_force_N: float, tolerance_N: float) -> Bisection:
    b = Bisection(max_force_N, tolerance_N)
    while (force := b.next_force()) is not None:
        b.record(force, force <= threshold_N)
    return b


@settings(max_examples=200, deadline=None)
@given(
    threshold=st.floats(0.0, 2000.0),
    max_force=st.floats(50.0, 2000.0),
    tolerance=st.floats(0.5, 40.0),
)
def test_result_brackets_the_threshold(threshold: float, max_force: float, tolerance: float) -> None:
    b = search(threshold, max_force, tolerance)
    if threshold >= max_force:
        assert b.censored and b.result_N == max_force and len(b.trials) == 1
        return
    assert not b.censored
    # the largest recovered force is at most the threshold and within one tolerance of it
    assert b.result_N <= threshold < b.result_N + tolerance + 1e-9
    assert b.upper_N - b.lower_N <= tolerance
    assert len(b.trials) == b.planned_runs == planned_runs(max_force, tolerance)
    # every recovered trial is below every failed one
    recovered = [t.force_N for t in b.trials if t.recovered]
    failed = [t.force_N for t in b.trials if not t.recovered]
    assert max(recovered, default=0.0) < min(failed)


def test_first_run_is_the_bracket_check_then_midpoints() -> None:
    b = Bisection(800.0, 100.0)
    assert b.next_force() == 800.0
    b.record(800.0, False)
    assert b.next_force() == 400.0
    b.record(400.0, True)
    assert b.next_force() == 600.0
    b.record(600.0, False)
    assert b.next_force() == 500.0
    b.record(500.0, False)
    assert b.next_force() is None
    assert b.result_N == 400.0
    assert [t.force_N for t in b.trials] == [800.0, 400.0, 600.0, 500.0]
    assert planned_runs(800.0, 100.0) == 1 + math.ceil(math.log2(8.0)) == 4


def test_nothing_recovers_gives_zero() -> None:
    b = search(-1.0, 100.0, 10.0)
    assert b.result_N == 0.0 and not b.censored
    assert all(not t.recovered for t in b.trials)


def test_out_of_order_verdict_is_refused() -> None:
    b = Bisection(100.0, 10.0)
    with pytest.raises(ValueError, match=r"expected a run at 100\.0"):
        b.record(50.0, True)


@pytest.mark.parametrize(("max_force", "tolerance"), [(0.0, 10.0), (100.0, 0.0), (math.inf, 1.0)])
def test_bad_search_range(max_force: float, tolerance: float) -> None:
    with pytest.raises(ValueError):
        Bisection(max_force, tolerance)
