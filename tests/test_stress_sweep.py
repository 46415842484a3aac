"""The sweep orchestration: identical results on every backend, resume without loss or rework.

These tests use a synthetic verdict (a known recovery threshold per direction) so they check the
orchestration alone; tests/test_stress_lipm.py runs real simulations.
"""

import math

import numpy as np
import pytest

from surena_sim.scenario import Scenario, SimSpec
from surena_sim.state import RobotParams
from surena_sim.stress import report
from surena_sim.stress.backends import DaskBackend, ProcessBackend, SerialBackend
from surena_sim.stress.bisect import planned_runs
from surena_sim.stress.sweep import Geometry, RunOutcome, RunTask, StressSettings, run_sweep
from surena_sim.support import SupportPolygon

BASE = Scenario(name="synthetic", sim=SimSpec(plant="lipm"))
GEOMETRY = Geometry(
    RobotParams.table_i(),
    SupportPolygon.rectangle(np.zeros(2), 0.25, 0.15),
    np.zeros(2),
)
SETTINGS = StressSettings(
    controller="ankle_cp", angles_deg=(0.0, 45.0, 90.0, 180.0, 270.0), durations_s=(0.05, 0.1)
)


def threshold_N(angle_deg: float, duration_s: float) -> float:
    return (400.0 + 150.0 * math.cos(math.radians(angle_deg))) * 0.05 / duration_s


def synthetic_evaluate(task: RunTask) -> RunOutcome:
    # the push really is in the scenario the runner would get
    (push,) = task.scenario.pushes
    force = math.hypot(push.force[0], push.force[1])
    assert abs(force - task.force_N) < 1e-9 and push.duration == task.push_duration_s
    ok = task.force_N <= threshold_N(task.angle_deg, task.push_duration_s)
    return RunOutcome(ok, None if ok else "fell", 0.0, {"final_cp_error_m": 0.0})


CALLS: list[float] = []


def counting_evaluate(task: RunTask) -> RunOutcome:
    CALLS.append(task.force_N)
    return synthetic_evaluate(task)


class KilledError(Exception):
    pass


def evaluate_then_die(task: RunTask) -> RunOutcome:
    if len(CALLS) >= 13:
        raise KilledError
    return counting_evaluate(task)


def sweep(tmp_path, name, backend, evaluate=synthetic_evaluate, resume=False):
    return run_sweep(
        BASE,
        SETTINGS,
        out_dir=tmp_path / name,
        backend=backend,
        resume=resume,
        progress=False,
        evaluate=evaluate,
        geometry=GEOMETRY,
    )


def histories(result):
    return [
        (d.angle_deg, d.push_duration_s, [(t.force_N, t.recovered) for t in d.bisection.trials])
        for d in result.directions
    ]


def test_serial_sweep_finds_each_threshold(tmp_path) -> None:
    result = sweep(tmp_path, "serial", SerialBackend())
    for d in result.directions:
        thr = threshold_N(d.angle_deg, d.push_duration_s)
        assert d.max_force_N <= thr < d.max_force_N + SETTINGS.tolerance_N
        assert d.runs == planned_runs(1.3 * d.bound_force_N, SETTINGS.tolerance_N)
        assert d.impulse_Ns == pytest.approx(d.max_force_N * d.push_duration_s)
        assert d.ratio == pytest.approx(d.max_force_N / d.bound_force_N)
    assert result.runs_executed == sum(d.runs for d in result.directions)


def test_process_and_dask_backends_give_identical_results(tmp_path) -> None:
    from dask.distributed import Client, LocalCluster

    serial = sweep(tmp_path, "serial", SerialBackend())
    pool = sweep(tmp_path, "pool", ProcessBackend(2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            dask = sweep(tmp_path, "dask", DaskBackend(client=client))
    assert histories(pool) == histories(serial) == histories(dask)
    assert (
        report.csv_text(pool.directions)
        == report.csv_text(serial.directions)
        == report.csv_text(dask.directions)
    )


def test_resume_after_a_crash_loses_nothing_and_redoes_nothing(tmp_path) -> None:
    full = sweep(tmp_path, "full", SerialBackend())
    CALLS.clear()
    with pytest.raises(KilledError):
        sweep(tmp_path, "crash", SerialBackend(), evaluate=evaluate_then_die)
    first = list(CALLS)
    assert len(first) == 13
    CALLS.clear()
    resumed = sweep(tmp_path, "crash", SerialBackend(), evaluate=counting_evaluate, resume=True)
    assert resumed.runs_reused == 13
    assert resumed.runs_executed == len(CALLS) == full.runs_executed - 13
    assert histories(resumed) == histories(full)
    assert report.csv_text(resumed.directions) == report.csv_text(full.directions)
