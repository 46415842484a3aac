"""`surena-sim stress` end to end on the fast lipm plant: outputs, backends, kill and resume."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from surena_sim.cli import main
from surena_sim.stress.report import CSV_COLUMNS

LIPM = ["--set", 'sim.plant="lipm"']
ROCK = ["stress", "paper-rock", "--controller", "cp_cmp", *LIPM, "--no-progress"]


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def cli(*args: str, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "SURENA_NO_PROGRESS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "surena_sim", *args], capture_output=True, text=True, env=env, **kw
    )


@pytest.mark.slow
def test_outputs_have_the_contract_columns_and_bound(tmp_path) -> None:
    out = tmp_path / "sweep"
    code = main([*ROCK, "--angles", "0,90", "--tolerance", "25", "--backend", "serial", "--out", str(out)])
    assert code == 0
    rows = read_csv(out / "stress.csv")
    assert tuple(rows[0].keys()) == CSV_COLUMNS
    assert [float(r["angle_deg"]) for r in rows] == [0.0, 90.0]
    data = json.loads((out / "stress.json").read_text())
    for row, d in zip(rows, data["directions"], strict=True):
        force, bound = d["max_force_N"], d["bound_force_N"]
        assert float(row["max_force_N"]) == pytest.approx(force, abs=1e-3)
        assert float(row["ratio"]) == pytest.approx(force / bound, abs=1e-4)
        assert float(row["impulse_Ns"]) == pytest.approx(force * 0.05, abs=1e-3)
        assert int(row["runs"]) == len(d["history"])
        # the search really bracketed the answer: recovered at max_force, failed within a tolerance above
        failed_above = [h["force_N"] for h in d["history"] if not h["recovered"] and h["force_N"] > force]
        assert any(h["recovered"] and h["force_N"] == force for h in d["history"]) or force == 0.0
        assert min(failed_above) - force <= 25.0
    assert data["bound"]["torque_limit_Nm"] > 0 and data["bound"]["support_kind"] == "point"
    # on a point contact along an axis the bound is the flywheel's alone: F = m w^2 d_fw / (1 - exp(-w dt))
    r = data["bound"]["robot"]
    w = math.sqrt(r["gravity_mps2"] / r["com_height_m"])
    for d in data["directions"]:
        k = 1 if d["angle_deg"] == 0.0 else 0  # the x CP is turned by the pitch, the y CP by the roll
        inertia = r["flywheel_inertia_kgm2"][k]
        # a push along +x is caught by a pitch about +y, along +y by a roll about -x: that sign's limit
        limits = r["flywheel_limits"]
        angle = limits["angle_rad"][k] if k == 1 else limits.get("angle_negative_rad", limits["angle_rad"])[k]
        t1 = math.sqrt(angle * inertia / r["torque_limit_Nm"])
        d_fw = r["torque_limit_Nm"] / (r["mass_kg"] * r["gravity_mps2"]) * (1 - math.exp(-w * t1)) ** 2
        expected = r["mass_kg"] * w**2 * d_fw / (1 - math.exp(-w * 0.05))
        assert d["bound_force_N"] == pytest.approx(expected, rel=1e-6)
        assert d["bound_ankle_only_N"] == 0.0
    assert set(data) >= {"settings", "bound", "directions", "versions"}
    assert (out / "stress.png").stat().st_size > 10_000


@pytest.mark.slow
def test_dask_in_process_and_from_the_cli_give_the_serial_answer(tmp_path) -> None:
    """One serial sweep, the reference of both: a dask cluster in this process, and the CLI with its own."""
    from dask.distributed import Client, LocalCluster

    from surena_sim.runner import resolve_scenario
    from surena_sim.stress.backends import DaskBackend, SerialBackend
    from surena_sim.stress.report import csv_text, write_results
    from surena_sim.stress.sweep import StressSettings, run_sweep

    scenario = resolve_scenario("paper-rock", "cp_cmp", ['sim.plant="lipm"'])
    settings = StressSettings(controller="cp_cmp", angles_deg=(45.0, 200.0), tolerance_N=40.0)
    serial = run_sweep(scenario, settings, out_dir=tmp_path / "s", backend=SerialBackend(), progress=False)
    write_results(serial, tmp_path / "s")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            dask = run_sweep(
                scenario, settings, out_dir=tmp_path / "d", backend=DaskBackend(client=client), progress=False
            )
    assert csv_text(dask.directions) == csv_text(serial.directions)
    assert [r.force_N for d in dask.directions for r in d.records] == [
        r.force_N for d in serial.directions for r in d.records
    ]
    # no scheduler given: the CLI starts a local cluster of two worker processes
    args = [*ROCK, "--angles", "45,200", "--tolerance", "40"]
    cli_dask = cli(*args, "--backend", "dask", "--workers", "2", "--out", str(tmp_path / "c"))
    assert cli_dask.returncode == 0, cli_dask.stderr
    assert "(dask, 2 workers)" in cli_dask.stdout
    assert (tmp_path / "c" / "stress.csv").read_text() == (tmp_path / "s" / "stress.csv").read_text()


@pytest.mark.slow
def test_sigkill_then_resume_loses_and_redoes_nothing(tmp_path) -> None:
    args = [*ROCK, "--angles", "0,225", "--tolerance", "20", "--backend", "serial"]
    reference = cli(*args, "--out", str(tmp_path / "ref"))
    assert reference.returncode == 0, reference.stderr
    out = tmp_path / "killed"
    env = {**os.environ, "SURENA_NO_PROGRESS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "surena_sim", *args, "--out", str(out)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 120
    done_before = 0
    while time.monotonic() < deadline:
        if journal.exists():
            done_before = len(journal.read_text().splitlines()) - 1
            if done_before >= 5:
                break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert done_before >= 5, "the sweep never got going"
    assert not (out / "stress.csv").exists(), "killed too late: the sweep had finished"
    journaled = len(journal.read_text().splitlines()) - 1

    resumed = cli(*args, "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert (out / "stress.csv").read_text() == (tmp_path / "ref" / "stress.csv").read_text()
    data = json.loads((out / "stress.json").read_text())
    ref = json.loads((tmp_path / "ref" / "stress.json").read_text())
    assert data["runs_reused"] == journaled
    assert data["runs_executed"] + data["runs_reused"] == ref["runs_executed"]
    keys = [
        (r["angle_deg"], r["push_duration_s"], r["force_N"])
        for r in map(json.loads, journal.read_text().splitlines()[1:])
    ]
    assert len(keys) == len(set(keys)) == ref["runs_executed"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--angles", "north"], "--angles"),
        (["--resume", "--out", "/nonexistent/nowhere"], "--resume"),
        (["--controller", "no_such_controller"], "no_such_controller"),
        (["--backend", "dask", "--workers", "0"], "--workers"),
        (["--push-body", "nowhere"], "--push-body: unknown body 'nowhere'"),
        (["--push-body", "torso", "--push-point", "0,0"], "--push-point"),
        (["--push-point", "0,0,0.1"], "--push-point: a push at the CoM"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(extra, message, capsys) -> None:
    args = ["stress", "paper-rock", *LIPM, "--no-progress", *extra]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("vary", "message"),
    [
        ("sim.control_delay=0.0,0.0025", "sim.control_delay: must be a whole number of timesteps"),
        ("mismatch.mass_scale=1.0,-1.0", "mismatch.mass_scale: must be > 0"),
        ("sim.control_delay", "--vary"),
    ],
)
def test_vary_bad_value_is_one_line_exit_2_and_writes_nothing(vary, message, tmp_path, capsys) -> None:
    """Every --vary value is validated before any map runs: one line, exit 2, the output folder untouched."""
    out = tmp_path / "rob"
    assert main(["stress", "paper-rock", *LIPM, "--no-progress", "--vary", vary, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow
def test_vary_writes_robustness_per_value_and_resumes(tmp_path, capsys) -> None:
    """Two values of the torque limit on the lipm plant: robustness.csv has one row per value with the
    per-direction ratios of each value's own stress.csv, and a --resume reuses every run."""
    out = tmp_path / "rob"
    args = [*ROCK, "--angles", "0", "--tolerance", "50", "--backend", "serial", "--out", str(out)]
    args += ["--vary", "controller.params.torque_limit=0.0,190.0"]
    assert main(args) == 0
    rows = read_csv(out / "robustness.csv")
    assert [r["value"] for r in rows] == ["0.0", "190.0"]
    for row in rows:
        per_value = read_csv(out / "vary" / f"controller.params.torque_limit={row['value']}" / "stress.csv")
        assert float(row["ratio_0deg"]) == pytest.approx(float(per_value[0]["ratio"]), abs=1e-4)
        assert float(row["min_ratio"]) == pytest.approx(float(per_value[0]["ratio"]), abs=1e-4)
    assert float(rows[1]["min_ratio"]) > float(rows[0]["min_ratio"])  # the hip strategy adds capacity
    assert (out / "robustness.png").stat().st_size > 1000
    capsys.readouterr()
    assert main([*args, "--resume"]) == 0
    assert capsys.readouterr().out.count("(0 runs simulated") == 2


@pytest.mark.slow
def test_vary_on_the_process_backend_runs_every_value(tmp_path) -> None:
    """Each value's sweep closes its backend: the next value must get a fresh pool, not a shut one."""
    out = tmp_path / "rob"
    args = [*ROCK, "--angles", "0", "--tolerance", "200", "--backend", "process", "--workers", "1"]
    args += ["--out", str(out), "--vary", "controller.params.torque_limit=0.0,190.0"]
    assert main(args) == 0
    rows = read_csv(out / "robustness.csv")
    assert [r["value"] for r in rows] == ["0.0", "190.0"]
    assert float(rows[1]["min_ratio"]) > float(rows[0]["min_ratio"])


def test_a_sweep_pushes_where_it_is_told():
    from surena_sim.runner import resolve_scenario
    from surena_sim.stress import sweep

    base = resolve_scenario("quiet-stance", None, [])
    settings = sweep.StressSettings(
        controller="cp_mpc", angles_deg=(90.0,), push_body="torso", push_point_m=(0.0, 0.0, 0.2)
    )
    push = sweep.stress_scenario(base, settings, 90.0, 0.15, 100.0).pushes[0]
    assert push.body == "torso" and push.point == (0.0, 0.0, 0.2) and push.duration == 0.15
    assert push.force == pytest.approx((0.0, 100.0, 0.0), abs=1e-9)
    assert settings.to_json()["push_body"] == "torso"
    # a CoM sweep's settings are those written before the push site existed (old journals resume)
    assert "push_body" not in sweep.StressSettings(controller="cp_mpc").to_json()
