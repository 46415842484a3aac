"""The benchmarks' JSON keeps the keys of CONTRACT.md "Benchmarks", and its ratios are what they say."""

import json

import pytest

from surena_sim import bench_wbc
from surena_sim.cli import main


def test_wbc_bench_covers_every_terrain_and_reports_the_worst_ratio():
    result = bench_wbc.run_wbc_benchmarks(ticks=40)
    assert set(result["terrains"]) == {"rock", "lumber", "floor"}
    for terrain, r in result["terrains"].items():
        assert r["tick_over_step"] == pytest.approx(r["tick_us"]["median"] / r["mj_step_us"]["median"])
        # the tick holds a physics step, an estimate and a whole-body solve: it is slower than a bare step
        assert r["tick_us"]["median"] > r["mj_step_us"]["median"], terrain
        assert r["wbc_us"]["median"] >= r["qp_solve_us"]["median"] > 0.0, terrain
        assert r["tick_over_step_cpu"] == pytest.approx(r["tick_cpu_us_mean"] / r["mj_step_cpu_us_mean"])
        assert r["tick_cpu_us_mean"] > r["mj_step_cpu_us_mean"] > 0.0, terrain
    worst = max(r["tick_over_step"] for r in result["terrains"].values())
    assert result["tick_over_step"] == worst
    assert result["tick_over_step_cpu"] == max(r["tick_over_step_cpu"] for r in result["terrains"].values())
    assert result["terrains"][result["worst_terrain"]]["tick_over_step"] == worst
    assert result["real_time_factor"] == min(r["real_time_factor"] for r in result["terrains"].values())


def test_bench_json_has_the_contract_keys(tmp_path, monkeypatch, capsys):
    from surena_sim import bench_mpc

    real_mpc = bench_mpc.run_mpc_benchmark
    monkeypatch.setattr(bench_mpc, "run_mpc_benchmark", lambda: real_mpc(n_solves=20, repeats=1))
    real_wbc = bench_wbc.run_wbc_benchmarks
    monkeypatch.setattr(bench_wbc, "run_wbc_benchmarks", lambda: real_wbc(ticks=20))
    path = tmp_path / "bench.json"
    assert main(["bench", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data == json.loads(capsys.readouterr().out)
    assert data["wbc"]["tick_over_step"] > 1.0 and data["wbc"]["real_time_factor"] > 0.0
    mpc = data["mpc"]
    assert mpc["in_run_controller_solve_us"]["median"] > 0.0
    for solver in ("proxqp_warm", "daqp_cold", "quadprog_cold"):
        assert mpc["solvers"][solver]["axis_x"]["median"] > 0.0, solver
    cold = mpc["in_run_cold_us"][mpc["in_run_best_cold"]]["median"]
    assert mpc["in_run_over_best_cold_median"] == pytest.approx(
        mpc["in_run_controller_solve_us"]["median"] / cold
    )
    # the cold solvers solve every QP of the run, both axes per solve
    assert mpc["in_run_cold_us"]["daqp_cold"]["n"] == mpc["in_run_controller_solve_us"]["n"]
