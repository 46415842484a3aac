"""The whole-body inverse-dynamics QP: typed problem data, and a persistent ProxQP workspace that solves it.

The problem is built elsewhere (:mod:`surena_sim.wholebody`); this module only holds its data and solves it,
so a problem can be checked without a solver and solved by another solver in tests.

Variables ``x = [qdd (nv), f / force_scale (3 P)]``: generalized accelerations (Pinocchio's convention, base
velocity in the base frame) and per-contact-point ground reaction forces in the world frame, scaled by
``force_scale`` [N] so that both blocks have similar magnitudes. Torques are eliminated (they follow from
``x`` through :class:`TorqueMap`).
"""

from __future__ import annotations

import logging
import time
from typing import NamedTuple

import numpy as np

from surena_sim.proxsuite_build import proxqp

_LOG = logging.getLogger(__name__)


class WbcProblem(NamedTuple):
    """One tick's QP: ``min 1/2 x^T H x + g^T x  s.t.  A x = b,  l <= C x <= u``.

    ``n = nv + 3 P``, ``n_eq = 6 + contact rows``, ``n_in = actuated joints + 5 P``.
    """

    H: np.ndarray
    """Hessian, shape ``(n, n)``, symmetric positive definite."""
    g: np.ndarray
    """Linear cost, shape ``(n,)``."""
    A: np.ndarray
    """Equality matrix (floating-base dynamics, stance-foot accelerations), shape ``(n_eq, n)``."""
    b: np.ndarray
    """Equality right-hand side, shape ``(n_eq,)``."""
    C: np.ndarray
    """Inequality matrix (joint torques, friction pyramids, normal forces), shape ``(n_in, n)``."""
    l: np.ndarray  # noqa: E741 - the solver's name
    """Inequality lower bounds, shape ``(n_in,)`` (``-inf`` allowed)."""
    u: np.ndarray
    """Inequality upper bounds, shape ``(n_in,)`` (``+inf`` allowed)."""


class TorqueMap(NamedTuple):
    """Joint torques as an affine function of the QP variables: ``tau = T x + t``."""

    T: np.ndarray
    """Shape ``(na, n)``: the actuated rows ``[M_j, -G_j force_scale]``."""
    t: np.ndarray
    """Shape ``(na,)``: the actuated rows of the nonlinear effects ``h_j``, in [N m]."""


class WbcSolution(NamedTuple):
    """The solver's answer for one tick."""

    x: np.ndarray
    """Primal solution, shape ``(n,)`` (a copy)."""
    ok: bool
    """Whether the solver reported success and the solution is finite."""
    iterations: int
    """Solver iterations."""
    solve_us: float
    """Wall time of the solve, in [us]."""


class ProxQpWorkspace:
    """A dense ProxQP solver kept across ticks: ``init`` once per problem size, ``update`` + warm start after.

    The size changes only when the contact configuration does (number of points, constrained directions).
    """

    def __init__(self, eps_abs: float = 1e-5, max_iter: int = 200) -> None:
        self._eps_abs = eps_abs
        self._max_iter = max_iter
        self._qp: proxqp.dense.QP | None = None
        self._dims: tuple[int, int, int] | None = None
        self._solved_once = False
        self.inits = 0
        self.retries = 0

    def _new_solver(self, problem: WbcProblem) -> None:
        n, n_eq, n_in = problem.H.shape[0], problem.A.shape[0], problem.C.shape[0]
        qp = proxqp.dense.QP(n, n_eq, n_in)
        qp.settings.eps_abs = self._eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self._max_iter
        qp.settings.verbose = False
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.init(problem.H, problem.g, problem.A, problem.b, problem.C, problem.l, problem.u)
        self._qp = qp
        self._dims = (n, n_eq, n_in)
        self.inits += 1

    def reset(self) -> None:
        """Forget the workspace (the next solve initialises a fresh one)."""
        self._qp = None
        self._dims = None

    def solve(self, problem: WbcProblem) -> WbcSolution:
        """Solve ``problem``; never raises on a solver failure (``ok`` is false then).

        A warm-started solve that fails is retried once from a fresh workspace (a cold start) in the same
        call.
        """
        start = time.perf_counter()
        dims = (problem.H.shape[0], problem.A.shape[0], problem.C.shape[0])
        warm = self._qp is not None and dims == self._dims
        x, ok, iterations = self._attempt(problem, dims, warm)
        if not ok and warm:
            self.retries += 1
            x, ok, more = self._attempt(problem, dims, False)
            iterations += more
        if not ok:
            # a failed solve leaves a bad warm start behind: start the next one fresh
            self.reset()
        return WbcSolution(x, ok, iterations, (time.perf_counter() - start) * 1e6)

    def _attempt(
        self, problem: WbcProblem, dims: tuple[int, int, int], warm: bool
    ) -> tuple[np.ndarray, bool, int]:
        try:
            if warm:
                self._qp.update(problem.H, problem.g, problem.A, problem.b, problem.C, problem.l, problem.u)
            else:
                self._new_solver(problem)
            self._qp.solve()
            results = self._qp.results
            ok = results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
            x = np.array(results.x)
            iterations = int(results.info.iter)
        except (RuntimeError, ValueError) as exc:  # a malformed problem: report as a failed solve
            _LOG.warning("whole-body QP raised: %s", exc)
            self.reset()
            return np.zeros(dims[0]), False, 0
        return x, ok and bool(np.isfinite(x).all()), iterations
