"""Bisection on the push magnitude of one direction: the largest force the run's verdict accepts.

The search is a small state machine so that it can be driven by any backend (serial, a process pool, a Dask
cluster) and replayed from a journal: ``next_force()`` says which force to try next (``None`` when done),
``record(force, recovered)`` feeds back the verdict. The sequence of forces depends only on the verdicts, so
every backend and every resumed sweep tries exactly the same forces.

Order: first the upper end ``max_force`` (the bracket check). If the robot recovers from it, the search stops
and ``max_force`` is reported as a lower bound only (``censored``). Otherwise the interval ``[0, max_force]``
is halved until it is at most ``tolerance`` wide; the result is the largest force that recovered (0 if none
did). Recovery is assumed monotone in the force: a non-monotone verdict is not detected, only bracketed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Trial:
    """One run of the search.

    Attributes:
        force_N: push magnitude, in [N].
        recovered: the run's verdict.
        failure: the run's failure reason, ``None`` when recovered.

    """

    force_N: float
    recovered: bool
    failure: str | None = None


def planned_runs(max_force_N: float, tolerance_N: float) -> int:
    """Count the runs of a search whose bracket check fails: ``1 + ceil(log2(max_force / tolerance))``."""
    if max_force_N <= tolerance_N:
        return 1
    return 1 + math.ceil(math.log2(max_force_N / tolerance_N) - 1e-12)


@dataclass
class Bisection:
    """Bisection state of one direction.

    Attributes:
        max_force_N: upper end of the search, in [N] (> 0).
        tolerance_N: final interval width, in [N] (> 0).
        lower_N: largest force known to recover, in [N] (0 before any recovered run).
        upper_N: smallest force known to fail, in [N] (``max_force_N`` before the bracket check).
        trials: the runs so far, in order.

    """

    max_force_N: float
    tolerance_N: float
    lower_N: float = 0.0
    upper_N: float = field(default=math.nan)
    trials: list[Trial] = field(default_factory=list)
    censored: bool = False

    def __post_init__(self) -> None:
        if not (self.max_force_N > 0 and math.isfinite(self.max_force_N)):
            raise ValueError(f"max_force_N must be > 0, got {self.max_force_N}")
        if not (self.tolerance_N > 0 and math.isfinite(self.tolerance_N)):
            raise ValueError(f"tolerance_N must be > 0, got {self.tolerance_N}")
        if math.isnan(self.upper_N):
            self.upper_N = self.max_force_N

    @property
    def done(self) -> bool:
        """Whether the search has its answer."""
        return self.next_force() is None

    def next_force(self) -> float | None:
        """Return the force to try next, in [N], or ``None`` when the search is over."""
        if not self.trials:
            return self.max_force_N
        if self.censored or self.upper_N - self.lower_N <= self.tolerance_N:
            return None
        return 0.5 * (self.lower_N + self.upper_N)

    def record(self, force_N: float, recovered: bool, failure: str | None = None) -> None:
        """Feed back the verdict of the run at ``force_N`` (must be the force ``next_force`` returned)."""
        expected = self.next_force()
        if expected is None or force_N != expected:
            raise ValueError(f"bisection expected a run at {expected!r} N, got {force_N!r} N")
        self.trials.append(Trial(float(force_N), bool(recovered), failure))
        if len(self.trials) == 1 and recovered:
            self.censored = True
            self.lower_N = force_N
        elif recovered:
            self.lower_N = force_N
        else:
            self.upper_N = force_N

    @property
    def result_N(self) -> float:
        """Largest force that recovered, in [N] (a lower bound only when ``censored``)."""
        return self.lower_N

    @property
    def planned_runs(self) -> int:
        """Total runs this search will take, given what is known now."""
        if self.censored:
            return 1
        return planned_runs(self.max_force_N, self.tolerance_N)
