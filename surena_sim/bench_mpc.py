"""MPC benchmark: solve times of the capture-point MPC's QPs over a receding-horizon run after a push.

One closed-loop run on the ``lipm`` plant (a push on the rock, the point contact that uses the hip on both
axes) records every QP the controller solves. The ``n_solves`` consecutive QPs per axis from the push on
are then solved again, in the same order and on the same data: by a fresh warm-started ProxQP workspace
(the controller's configuration: ``update`` + ``WARM_START_WITH_PREVIOUS_RESULT``; ``proxqp_warm`` is the
solver as the controller runs it, ``proxqp_warm_polished`` adds the optional active-set polish, which the
controller no longer applies: proxsuite's plain build is reproducible without it), and cold by quadprog
and daqp (both active-set solvers; optional test dependencies, reported as missing if absent). Times are
wall-clock per QP (one axis), in microseconds. ``in_run_controller_solve_us`` is the controller's whole
solve (both axes) per solve of the run, ``in_run_cold_us`` the cold solvers on the same QPs (both axes
summed) and ``in_run_over_best_cold_median`` the ratio of the medians (the goal: at most 1).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from ctypes import c_int
from typing import Any

import numpy as np
from surena_controllers.cp_mpc.controller import CpMpcController
from surena_controllers.cp_mpc.qp import INF, ProxQpWorkspace, QpData

from surena_sim.plants.lipm import LipmPlant, simulate
from surena_sim.scenario import Push, Scenario, SimSpec
from surena_sim.state import RobotParams
from surena_sim.support import SupportPolygon

_LOG = logging.getLogger(__name__)


def _stats(us: list[float]) -> dict[str, float]:
    a = np.asarray(us, dtype=float)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "n": len(a)}


def _quadprog_solver() -> Callable[[QpData], np.ndarray] | None:
    try:
        import quadprog
    except ImportError:
        return None

    def solve(d: QpData) -> np.ndarray:
        eq_box = (d.l_box == d.u_box) & (np.abs(d.l_box) < INF)
        lo_box = (d.l_box > -INF) & ~eq_box
        hi_box = (d.u_box < INF) & ~eq_box
        eye = np.eye(d.n)
        lo, hi = d.l > -INF, d.u < INF
        C = np.vstack([d.A, eye[eq_box], eye[lo_box], -eye[hi_box], d.C[lo], -d.C[hi]])
        b = np.concatenate([d.b, d.l_box[eq_box], d.l_box[lo_box], -d.u_box[hi_box], d.l[lo], -d.u[hi]])
        meq = len(d.b) + int(eq_box.sum())
        return quadprog.solve_qp(d.H, -d.g, C.T, b, meq)[0]

    return solve


def _daqp_solver() -> Callable[[QpData], np.ndarray] | None:
    try:
        import daqp
    except ImportError:
        return None

    def solve(d: QpData) -> np.ndarray:
        A = np.vstack([d.A, d.C])
        bu = np.minimum(np.concatenate([d.u_box, d.b, d.u]), 1e30)
        bl = np.maximum(np.concatenate([d.l_box, d.b, d.l]), -1e30)
        sense = np.concatenate([np.zeros(d.n), np.full(len(d.b), 5), np.zeros(len(d.l))]).astype(c_int)
        x, _, flag, _ = daqp.solve(d.H, d.g, A, bu, bl, sense)
        if flag != 1:
            raise RuntimeError(f"daqp exit flag {flag}")
        return np.asarray(x)

    return solve


def record_run(
    force_N: tuple[float, float] = (300.0, 200.0),
    duration_s: float = 5.0,
    params: dict[str, Any] | None = None,
) -> tuple[CpMpcController, list[float]]:
    """Run cp_mpc on the lipm plant (rock, push at 1 s for 0.05 s), recording its QPs.

    Returns:
        The controller (``recorded_qps`` holds ``(axis, QpData)`` in solve order) and the per-tick solve
        times of both axes together, in [us].

    """
    robot = RobotParams.table_i()
    rock = SupportPolygon.from_points(np.array([[0.0, -0.1]]))
    push = Push(1.0, 0.05, (float(force_N[0]), float(force_N[1]), 0.0))
    scenario = Scenario(name="bench-mpc", pushes=(push,), sim=SimSpec(plant="lipm", timestep=0.001))
    controller = CpMpcController(params or {}, robot)
    controller.record_qps = True
    plant = LipmPlant(scenario, robot, rock, 0.001, oracle=controller.wants_oracle)
    run = simulate(plant, controller, (push,), duration_s)
    if run.failure is not None:
        _LOG.warning("bench_mpc: the recorded run failed (%s)", run.failure)
    return controller, run.solve_us


def run_mpc_benchmark(n_solves: int = 300, repeats: int = 3) -> dict[str, Any]:
    """Run the MPC benchmark (see the module docstring).

    Args:
        n_solves: consecutive QPs per axis from the push on.
        repeats: each QP is timed this many times per solver; the fastest counts (less scheduler noise).

    Returns:
        A JSON-able dict: per solver and axis ``{"median", "p99", "n"}`` in [us], the ratio of ProxQP's warm
        median to the best cold active-set median, and the in-run controller solve time (both axes).

    """
    controller, in_run_us = record_run()
    p = controller.params
    solvers: dict[str, Callable[[QpData], np.ndarray] | None] = {
        "quadprog_cold": _quadprog_solver(),
        "daqp_cold": _daqp_solver(),
    }
    out: dict[str, Any] = {
        "scenario": "lipm, rock (point contact), push (300, 200) N for 0.05 s at 1 s",
        "n_solves_per_axis": n_solves,
        "qp_size": {
            "n": controller.axes[0].qp.n_z,
            "n_eq": controller.axes[0].qp.n_eq,
            "n_in": controller.axes[0].qp.n_in,
            "n_box": controller.axes[0].qp.n_z,
        },
        "in_run_controller_solve_us": _stats(in_run_us),
        "solvers": {},
    }
    first_push_solve = None
    for axis in (0, 1):
        qps = [d for i, d in controller.recorded_qps if i == axis]
        n_before = round(1.0 / p.resolve_period)  # solves before the push (one per resolve period)
        first_push_solve = n_before
        seq = qps[n_before : n_before + n_solves]
        # ProxQP warm: replay the sequence through a fresh workspace, exactly as the controller does; once
        # with the active-set polish the controller applies for reproducibility, once without (the solver)
        for key, polish in (("proxqp_warm", False), ("proxqp_warm_polished", True)):
            best = np.full(len(seq), np.inf)
            fallbacks = 0
            for _ in range(repeats):
                ws = ProxQpWorkspace(
                    seq[0].n, len(seq[0].b), len(seq[0].l), eps_abs=p.eps_abs, max_iter=p.max_iter
                )
                ws.use_polish = polish
                for k, d in enumerate(qps[:n_before] + seq):
                    t0 = time.perf_counter()
                    res = ws.solve(d)
                    dt = (time.perf_counter() - t0) * 1e6
                    if k >= n_before:
                        best[k - n_before] = min(best[k - n_before], dt)
                        fallbacks += res.fallback != "none"
            out["solvers"].setdefault(key, {})[f"axis_{'xy'[axis]}"] = {
                **_stats(list(best)),
                "fallbacks": fallbacks // repeats,
            }
        for name, solve in solvers.items():
            if solve is None:
                out["solvers"][name] = "not installed"
                continue
            times = []
            for d in seq:
                t_best = np.inf
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    solve(d)
                    t_best = min(t_best, (time.perf_counter() - t0) * 1e6)
                times.append(t_best)
            out["solvers"].setdefault(name, {})[f"axis_{'xy'[axis]}"] = _stats(times)
    for key in ("proxqp_warm", "proxqp_warm_polished"):
        ratios = {}
        for axis in ("axis_x", "axis_y"):
            cold = [
                v[axis]["median"]
                for k, v in out["solvers"].items()
                if not k.startswith("proxqp") and isinstance(v, dict)
            ]
            if cold:
                ratios[axis] = out["solvers"][key][axis]["median"] / min(cold)
        out[f"{key}_over_best_cold_median"] = ratios
    out["first_push_solve_index"] = first_push_solve
    # the in-run solve against the best cold solver on the same QPs: every solve of the run, both axes
    out.update(_in_run_against_cold(controller.recorded_qps, in_run_us, solvers, repeats))
    return out


def _in_run_against_cold(
    recorded: list[tuple[int, QpData]],
    in_run_us: list[float],
    solvers: dict[str, Callable[[QpData], np.ndarray] | None],
    repeats: int,
) -> dict[str, Any]:
    """Cold solves of every QP the run solved, summed over the axes per solve, against the in-run times.

    ``in_run_us[k]`` is the controller's solve ``k`` (both axes, the workspace's whole ``solve``: update,
    ProxQP, fallbacks). Each cold solver is timed on the same QPs, the fastest of ``repeats`` per QP.
    """
    n_axes = len({axis for axis, _ in recorded})
    per_solve = [recorded[k : k + n_axes] for k in range(0, len(recorded), n_axes)]
    out: dict[str, Any] = {"in_run_cold_us": {}}
    best_cold_median = np.inf
    best_cold = None
    for name, solve in solvers.items():
        if solve is None:
            continue
        totals = []
        for qps in per_solve:
            total = 0.0
            for _, d in qps:
                t_best = np.inf
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    solve(d)
                    t_best = min(t_best, (time.perf_counter() - t0) * 1e6)
                total += t_best
            totals.append(total)
        stats = _stats(totals)
        out["in_run_cold_us"][name] = stats
        if stats["median"] < best_cold_median:
            best_cold_median, best_cold = stats["median"], name
    if best_cold is not None:
        out["in_run_best_cold"] = best_cold
        out["in_run_over_best_cold_median"] = float(np.median(in_run_us)) / best_cold_median
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run_mpc_benchmark(), indent=2))
