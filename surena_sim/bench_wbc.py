"""Benchmark of the full-body control tick against a bare ``mj_step`` loop on the same scene, in the same run.

One control tick = the state estimate, the balance controller (amortised: it runs at its own rate), the
whole-body QP (Pinocchio terms, assembly, ProxQP) and the physics step(s). The ratio of its median to the
median of a bare ``mj_step`` is robust to the machine's load; the goal is a tick at most 10x a bare step
(real-time factor 3 or more at 1 kHz with a ~30-50 us step).
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np

from surena_sim.controller import build_controller
from surena_sim.scenario import Scenario, StanceSpec, TerrainSpec


def _stats(samples_us: np.ndarray) -> dict[str, float]:
    return {"median": float(np.median(samples_us)), "p99": float(np.percentile(samples_us, 99))}


def run_wbc_benchmark(
    terrain: str = "rock", support: str = "right", ticks: int = 2000, controller: str = "cp_mpc"
) -> dict[str, Any]:
    """Time the full control tick and a bare ``mj_step`` on the same scene.

    Args:
        terrain: the scene's terrain (default: the rock).
        support: the stance (default: the right foot).
        ticks: control ticks to time (after a 200-tick warm-up).
        controller: the balance controller to run.

    Returns:
        ``{"scene", "ticks", "tick_us": {median, p99}, "wbc_us": {median, p99}`` (terms, assembly, solve),
        ``"qp_solve_us", "wbc_terms_us"`` (Pinocchio), ``"wbc_assembly_us"`` (the QP build), each
        ``{median, p99}``,
        ``"controller_us_mean"`` (the balance controller, amortised),
        ``"estimate_us": {median, p99}`` (the state estimate, timed again apart), ``"mj_step_us": {median,
        p99}, "tick_over_step"``: ratio of medians, ``"real_time_factor"``: simulated over wall time of the
        control loop (without the extra estimate timing), ``"tick_cpu_us_mean", "mj_step_cpu_us_mean",
        "tick_over_step_cpu"``: the same ratio on this thread's CPU time (means; ``time.thread_time``),
        which other processes' load on a shared machine distorts less than wall time``}``.

    """
    from surena_sim.plants import robot_params_for
    from surena_sim.plants.mujoco import MujocoPlant

    scenario = Scenario(
        name="bench-wbc",
        duration=float(ticks) * 1e-3,
        terrain=TerrainSpec(kind=terrain),
        stance=StanceSpec(support=support),
    )
    plant = MujocoPlant(scenario)
    robot = robot_params_for(scenario)
    ctrl = build_controller(controller, {}, robot)
    est = plant.reset()
    ctrl.reset(est)
    period = plant.control_period_s
    ctrl_every = max(1, round(1.0 / (ctrl.rate_hz * period)))
    command = ctrl.step(est)
    warmup = 200
    tick_us = np.empty(ticks)
    ctrl_us = np.zeros(ticks)
    est_us = np.empty(ticks)
    wbc_us = np.empty(ticks)
    qp_us = np.empty(ticks)
    terms_us = np.full(ticks, np.nan)
    build_us = np.full(ticks, np.nan)
    tick_cpu_us = np.empty(ticks)
    loop_start = None
    for i in range(warmup + ticks):
        if i == warmup:
            loop_start = time.perf_counter()
        c0 = time.thread_time()
        t0 = time.perf_counter()
        if i % ctrl_every == 0:
            command = ctrl.step(est)
        tc = time.perf_counter()
        sample = plant.step(command, ())
        est = sample.estimate
        t1 = time.perf_counter()
        c1 = time.thread_time()
        if i >= warmup:
            k = i - warmup
            tick_us[k] = (t1 - t0) * 1e6
            tick_cpu_us[k] = (c1 - c0) * 1e6
            ctrl_us[k] = (tc - t0) * 1e6
            te = time.perf_counter()
            plant.estimator.estimate(plant.data)  # timed again on its own (same state, result unused)
            est_us[k] = (time.perf_counter() - te) * 1e6
            wbc_us[k] = sample.wbc_solve_us or np.nan
            if plant.wbc is not None:
                qp_us[k] = plant.wbc.last_solve_us
                terms_us[k] = plant.wbc.last_terms_us
                build_us[k] = plant.wbc.last_build_us
            else:
                qp_us[k] = np.nan
    loop_wall = time.perf_counter() - loop_start - float(np.sum(est_us)) * 1e-6

    model = plant.model
    data = mujoco.MjData(model)
    plant.scene.reset_data(data)
    step_us = np.empty(ticks)
    step_cpu_us = np.empty(ticks)
    for _ in range(warmup):
        mujoco.mj_step(model, data)
    plant.scene.reset_data(data)
    for k in range(ticks):
        c0 = time.thread_time()
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        step_us[k] = (time.perf_counter() - t0) * 1e6
        step_cpu_us[k] = (time.thread_time() - c0) * 1e6
    step_stats = _stats(step_us * plant.substeps)
    tick_stats = _stats(tick_us)
    step_cpu_mean = float(np.mean(step_cpu_us)) * plant.substeps
    tick_cpu_mean = float(np.mean(tick_cpu_us))
    return {
        "scene": f"{terrain}/{support}",
        "ticks": ticks,
        "tick_us": tick_stats,
        "wbc_us": _stats(wbc_us),
        "qp_solve_us": _stats(qp_us),
        "wbc_terms_us": _stats(terms_us),
        "wbc_assembly_us": _stats(build_us),
        "controller_us_mean": float(np.mean(ctrl_us)),
        "estimate_us": _stats(est_us),
        "mj_step_us": step_stats,
        "tick_over_step": tick_stats["median"] / step_stats["median"],
        "tick_cpu_us_mean": tick_cpu_mean,
        "mj_step_cpu_us_mean": step_cpu_mean,
        "tick_over_step_cpu": tick_cpu_mean / step_cpu_mean,
        "real_time_factor": ticks * period / loop_wall,
    }


#: the scenes of :func:`run_wbc_benchmarks`: each terrain with its paper stance
SCENES = (("rock", "right"), ("lumber", "right"), ("floor", "both"))
#: the goal on ``tick_over_step`` (issue 12; the moonshot is 5)
TICK_OVER_STEP_GOAL = 10.0


def run_wbc_benchmarks(ticks: int = 2000, controller: str = "cp_mpc") -> dict[str, Any]:
    """Run :func:`run_wbc_benchmark` on every terrain (:data:`SCENES`).

    Returns:
        ``{"terrains": {terrain: run_wbc_benchmark(...)}, "tick_over_step": worst terrain's ratio,
        "tick_over_step_cpu": worst terrain's CPU-time ratio,
        "real_time_factor": worst terrain's factor, "worst_terrain", "goal_tick_over_step"}``.

    """
    per_terrain = {t: run_wbc_benchmark(t, s, ticks, controller) for t, s in SCENES}
    worst = max(per_terrain, key=lambda t: per_terrain[t]["tick_over_step"])
    return {
        "tick_over_step": per_terrain[worst]["tick_over_step"],
        "tick_over_step_cpu": max(r["tick_over_step_cpu"] for r in per_terrain.values()),
        "real_time_factor": min(r["real_time_factor"] for r in per_terrain.values()),
        "worst_terrain": worst,
        "goal_tick_over_step": TICK_OVER_STEP_GOAL,
        "terrains": per_terrain,
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m surena_sim.bench_wbc [--terrain T --support S | --all] [--ticks N]``: print the JSON."""
    import argparse
    import json

    parser = argparse.ArgumentParser(
        prog="python -m surena_sim.bench_wbc", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--terrain", default="rock", help="terrain of the scene (default: rock)")
    parser.add_argument("--support", default="right", help="stance (default: right)")
    parser.add_argument("--ticks", type=int, default=2000, help="timed control ticks (default: 2000)")
    parser.add_argument("--controller", default="cp_mpc", help="balance controller (default: cp_mpc)")
    parser.add_argument("--all", action="store_true", help="every terrain with its paper stance (SCENES)")
    args = parser.parse_args(argv)
    if args.all:
        result = run_wbc_benchmarks(args.ticks, args.controller)
    else:
        result = run_wbc_benchmark(args.terrain, args.support, args.ticks, args.controller)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
