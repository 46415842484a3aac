"""The runner's closed loop, summary and outputs, on small fakes (no simulator) and on the real plants."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_runner_fakes import FakeCpController, FakeLipmPlant

from surena_sim import runner
from surena_sim.errors import ControllerError, ScenarioError
from surena_sim.scenario import load_scenario
from surena_sim.support import SupportPolygon

CONTRACT_FIELDS = [
    "scenario", "controller", "terrain", "support", "recovered", "failure", "push_impulse_Ns",
    "max_flywheel_torque_Nm", "max_flywheel_torque_cmd_Nm", "max_hip_pitch_rad", "max_cp_error_m",
    "final_cp_error_m", "max_cop_outside_support_m", "max_cmp_outside_support_m", "max_torso_tilt_rad",
    "final_torso_tilt_rad", "settle_time_s", "foot_slip_m", "foot_tilt_rad", "sim_time_s", "wall_time_s",
    "real_time_factor", "mpc_solve_us", "wbc_solve_us", "seed", "versions",
]  # fmt: skip


def fake_run(overrides=(), plant_kw=None, ctrl_kw=None, **kw):
    sc = load_scenario("paper-double-support", ["sim.plant=lipm", *overrides])
    plant = FakeLipmPlant(sc, **(plant_kw or {}))
    ctrl = FakeCpController(**(ctrl_kw or {}))
    rec = runner.simulate(sc, ctrl, plant, **kw)
    return sc, ctrl, rec, runner.summarize(sc, "fake", "fake", rec)


def test_fake_run_recovers_and_has_every_contract_field():
    _, ctrl, rec, s = fake_run()
    for name in CONTRACT_FIELDS:
        assert name in s, name
    assert s["recovered"] and s["failure"] is None
    assert len(rec.table) == 7000
    assert s["sim_time_s"] == pytest.approx(7.0)
    # the controller runs at its own rate (100 Hz) while the loop runs at 1 kHz
    assert ctrl.calls == s["controller_steps"] == 700
    # the impulse actually applied: 360 N x 0.05 s
    assert s["push_impulse_Ns"] == pytest.approx([18.0, 7.0, 0.0], abs=1e-9)
    assert s["mpc_solve_us"]["median"] >= 100.0 and s["wbc_solve_us"] == {"median": 50.0, "p99": 50.0}
    assert s["max_hip_pitch_rad"] == pytest.approx(0.02)  # both legs stand
    assert 0.0 < s["settle_time_s"] < 1.0
    assert s["max_cp_error_m"] > 0.02 and s["final_cp_error_m"] < 1e-6
    json.dumps(s)  # JSON-clean (no NaN, no numpy types)


def test_the_command_is_held_between_controller_steps():
    _, _, rec, _ = fake_run()
    col = runner.ALL_COLUMNS.index("cop_cmd_x_m")
    cop = rec.table[:, col]
    # 10 ticks per controller step: the command is constant within each block
    blocks = cop[: 7000 // 10 * 10].reshape(-1, 10)
    assert np.all(blocks == blocks[:, :1])
    assert len(np.unique(blocks[100:110, 0])) > 1  # and changes after the push


def test_only_the_stance_leg_counts_for_hip_pitch():
    sc = load_scenario("paper-rock", ["sim.plant=lipm"])  # right foot only
    rec = runner.simulate(sc, FakeCpController(), FakeLipmPlant(sc))
    s = runner.summarize(sc, "fake", "fake", rec)
    assert s["max_hip_pitch_rad"] == pytest.approx(0.02)
    sc = load_scenario("paper-rock", ["sim.plant=lipm", "stance.support=left"])
    rec = runner.simulate(sc, FakeCpController(), FakeLipmPlant(sc))
    assert runner.summarize(sc, "fake", "fake", rec)["max_hip_pitch_rad"] == pytest.approx(0.01)


def test_a_large_push_is_not_recovered_and_cop_stays_in_support():
    _, _, _, s = fake_run(["push.0.force=[3000, 0, 0]"])
    assert not s["recovered"]
    assert s["max_cop_outside_support_m"] == pytest.approx(0.0, abs=1e-12)
    assert s["max_cp_error_m"] > 0.1


def test_a_controller_exception_is_a_failure_and_ends_the_run():
    _, _, _, s = fake_run(ctrl_kw={"raise_at_s": 2.0})
    assert not s["recovered"]
    assert s["failure"] == "controller error: RuntimeError: solver exploded"
    assert s["stopped_early"] == "controller error"
    assert s["sim_time_s"] == pytest.approx(2.0, abs=0.011)


def test_a_non_finite_command_is_a_controller_error():
    class NanController(FakeCpController):
        def step(self, estimate):
            cmd = super().step(estimate)
            if estimate.time_s > 0.5:
                return type(cmd)(np.array([np.nan, 0.0]), cmd.flywheel_torque_ref, cmd.cmp_ref_in_world)
            return cmd

    sc = load_scenario("quiet-stance", ["sim.plant=lipm"])
    rec = runner.simulate(sc, NanController(), FakeLipmPlant(sc))
    s = runner.summarize(sc, "nan", "fake", rec)
    assert not s["recovered"] and s["failure"].startswith("controller error: non-finite command")


def test_nan_state_and_a_fall_end_the_run_early():
    _, _, _, s = fake_run(plant_kw={"nan_at_s": 1.5})
    assert not s["recovered"] and s["failure"] == "NaN in state" and s["sim_time_s"] < 1.6
    _, _, _, s = fake_run(plant_kw={"drop_com_at_s": 2.0})
    assert not s["recovered"] and s["failure"].startswith("fell: CoM below 0.8 x nominal height")
    assert s["stopped_early"].startswith("fell") and s["sim_time_s"] < 3.0


def test_illegal_contact_and_slip_fail_and_stop_on_failure_stops():
    _, _, _, s = fake_run(plant_kw={"illegal_contact_at_s": 3.0})
    # the verdict is settled: the run goes on FAILURE_GRACE_S to show the fall, then ends
    assert s["failure"] == "fell: torso touched terrain"
    assert s["sim_time_s"] == pytest.approx(3.0 + runner.FAILURE_GRACE_S, abs=0.002)
    _, _, _, s = fake_run(plant_kw={"illegal_contact_at_s": 3.0}, stop_on_failure=True)
    assert s["failure"] == "fell: torso touched terrain" and s["sim_time_s"] == pytest.approx(3.0, abs=0.002)
    _, _, _, s = fake_run(plant_kw={"slip_rate_mps": 0.01})
    assert s["failure"].startswith("stance foot slipped")
    assert s["foot_slip_m"] == pytest.approx(0.01 * (2.0 + runner.FAILURE_GRACE_S), abs=1e-3)


def test_short_run_with_allow_short_is_not_judged():
    _, _, _, s = fake_run(["sim.allow_short=true", "duration=2.0"])
    assert not s["recovered"] and not s["judged"] and s["failure"].startswith("not judged")
    assert all(v for k, v in s["checks"].items())


def test_distance_outside_matches_support_polygon():
    rng = np.random.default_rng(0)
    polys = [
        SupportPolygon.rectangle(np.array([0.1, -0.05]), 0.25, 0.15),
        SupportPolygon.from_points(np.array([[0.0, 0.0], [0.2, 0.05], [0.05, 0.3], [-0.1, 0.1]])),
        SupportPolygon.from_points(np.array([[-0.1, 0.0], [0.15, 0.02]])),
        SupportPolygon.from_points(np.array([[0.02, -0.01]])),
    ]
    pts = rng.uniform(-0.5, 0.5, size=(300, 2))
    for poly in polys:
        got = runner.distance_outside_polygon(poly, pts)
        want = np.array([poly.distance_outside(p) for p in pts])
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_frame_times_with_slow_motion():
    sc = load_scenario("paper-rock", ["video.fps=10", "video.slow_motion=4", "video.slow_window=0.5"])
    t = runner.frame_times_s(sc)
    # 7 s at 10 fps = 71 frames, plus 0.5 s at 40 fps instead of 10: +15
    assert len(t) == 71 + 15
    assert np.allclose(np.diff(t)[(t[:-1] >= 1.0) & (t[:-1] < 1.49)], 0.025)


def test_run_writes_nothing_with_write_outputs_false(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _patch_fakes(monkeypatch)
    result = runner.run("paper-double-support", write_outputs=False, overrides=["sim.plant=lipm"])
    assert result.paths == {} and not any(tmp_path.iterdir())
    assert set(runner.ALL_COLUMNS) <= set(result.trace)
    assert result.recovered is True and "recovered" in repr(result)


def test_run_writes_its_files_atomically(tmp_path, monkeypatch):
    _patch_fakes(monkeypatch)
    out = tmp_path / "out"
    result = runner.run("paper-double-support", out_dir=out, overrides=["sim.plant=lipm"], seed=5)
    assert set(result.paths) == {"summary", "trace", "plot"}
    names = sorted(p.name for p in out.iterdir())
    assert names == ["plot.png", "summary.json", "trace.csv"]  # no temporary file left
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 5 and summary["recovered"] is True
    assert summary["files"] == {"trace": "trace.csv", "plot": "plot.png", "summary": "summary.json"}


def test_default_out_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _patch_fakes(monkeypatch)
    result = runner.run("paper-double-support", overrides=["sim.plant=lipm"])
    assert result.paths["summary"] == runner.Path("runs/paper-double-support-cp_mpc/summary.json")


def test_controller_switch_drops_the_scenarios_params():
    sc = runner.resolve_scenario("paper-rock", controller="ankle_cp")
    assert sc.controller.name == "ankle_cp" and dict(sc.controller.params) == {}
    sc = runner.resolve_scenario(
        "paper-rock", controller="ankle_cp", overrides=["controller.params.gain=2.0"]
    )
    assert dict(sc.controller.params) == {"gain": 2.0}
    sc = runner.resolve_scenario("paper-rock", controller="cp_mpc")
    assert sc.controller.params["torque_limit"] == 190.0
    with pytest.raises(ScenarioError, match="unknown controller 'nope'"):
        runner.resolve_scenario("paper-rock", controller="nope")


def _patch_fakes(monkeypatch):
    import surena_sim.plants as plants

    monkeypatch.setattr(runner, "build_controller", lambda name, params, robot: FakeCpController())
    monkeypatch.setattr(
        plants, "make_plant", lambda sc, oracle=False, robot=None, support_inset=None: FakeLipmPlant(sc)
    )


# ---------------------------------------------------------------------------------------------------------
# The real plants
# ---------------------------------------------------------------------------------------------------------

BUNDLED = ["quiet-stance", "paper-double-support", "paper-lumber", "paper-rock"]


@pytest.mark.parametrize("name", BUNDLED)
def test_every_bundled_scenario_recovers_on_the_lipm_plant(name):
    """The paper's claim, on the paper's own abstract model: every bundled push is recovered (full 7 s)."""
    result = runner.run(name, overrides=["sim.plant=lipm"], write_outputs=False, progress=False)
    s = result.summary
    assert s["recovered"], s["failure"]
    assert s["sim_time_s"] == pytest.approx(result.scenario.duration)
    if result.scenario.pushes:
        push = result.scenario.pushes[0]
        assert s["push_impulse_Ns"] == pytest.approx(list(np.asarray(push.force) * push.duration), abs=1e-6)
        assert s["max_cp_error_m"] > 0.005


@pytest.mark.slow
def test_same_scenario_and_seed_give_identical_trace_on_lipm(tmp_path):
    """Bit-identical with a controller that has no QP (ankle_cp), sensor noise drawn from the seed."""
    args = {
        "overrides": ["sim.plant=lipm", "sim.sensor_noise=0.5", "duration=6.05"],
        "progress": False,
        "controller": "ankle_cp",
    }
    a = runner.run("paper-double-support", out_dir=tmp_path / "a", seed=3, **args)
    b = runner.run("paper-double-support", out_dir=tmp_path / "b", seed=3, **args)
    assert (tmp_path / "a" / "trace.csv").read_bytes() == (tmp_path / "b" / "trace.csv").read_bytes()
    assert a.summary["max_cp_error_m"] == b.summary["max_cp_error_m"]


def _max_trace_difference(a, b) -> float:
    worst = 0.0
    for name in runner.COLUMNS:
        x, y = a.trace[name], b.trace[name]
        assert x.shape == y.shape and np.array_equal(np.isnan(x), np.isnan(y)), name
        if x.size:
            worst = max(worst, float(np.nanmax(np.abs(x - y), initial=0.0)))
    return worst


def test_cp_mpc_runs_reproduce_bit_for_bit_on_lipm():
    """cp_mpc on the rock, the full 7 s: ProxQP's plain build is reproducible, so the traces are equal."""
    args = {"overrides": ["sim.plant=lipm"], "progress": False, "write_outputs": False, "seed": 3}
    a = runner.run("paper-rock", **args)
    b = runner.run("paper-rock", **args)
    assert _max_trace_difference(a, b) == 0.0
    assert a.summary["recovered"] == b.summary["recovered"]


def test_bad_controller_params_fail_before_anything_is_written(tmp_path):
    with pytest.raises(ControllerError, match=r"nonsense"):
        runner.run(
            "paper-rock", out_dir=tmp_path / "x", overrides=["sim.plant=lipm", "controller.params.nonsense=1"]
        )
    assert not (tmp_path / "x").exists()


def _short(name: str) -> list[str]:
    """A shortened run: the push moved to 0.2 s, 1.0 s in all; allow_short marks it not judged."""
    return (
        ["sim.allow_short=true", "duration=1.0", "push.0.start=0.2"]
        if name != "quiet-stance"
        else ["duration=1.0"]
    )


@pytest.mark.parametrize("name", BUNDLED)
def test_every_bundled_scenario_runs_on_the_mujoco_plant(name):
    result = runner.run(name, overrides=_short(name), write_outputs=False, progress=False)
    s = result.summary
    assert s["sim_time_s"] == pytest.approx(1.0), s["failure"]
    for check in (
        "no_illegal_contact",
        "com_height",
        "finite_state",
        "no_controller_error",
        "no_plant_failure",
    ):
        assert s["checks"][check], (check, s["failure"])
    assert s["judged"] == (name == "quiet-stance")
    if result.scenario.pushes:
        push = result.scenario.pushes[0]
        assert s["push_impulse_Ns"] == pytest.approx(list(np.asarray(push.force) * push.duration), rel=1e-6)


def test_a_controller_that_fails_at_once_still_writes_every_file(tmp_path, monkeypatch):
    import surena_sim.plants as plants

    monkeypatch.setattr(
        runner, "build_controller", lambda name, params, robot: FakeCpController(raise_at_s=0.0)
    )
    monkeypatch.setattr(
        plants, "make_plant", lambda sc, oracle=False, robot=None, support_inset=None: FakeLipmPlant(sc)
    )
    result = runner.run("paper-rock", out_dir=tmp_path, overrides=["sim.plant=lipm"])
    assert not result.recovered and result.summary["failure"].startswith("controller error: RuntimeError")
    assert result.summary["sim_time_s"] == 0.0
    assert (tmp_path / "trace.csv").read_text().count("\n") == 1  # the header alone
    assert (tmp_path / "plot.png").stat().st_size > 1000
    json.loads((tmp_path / "summary.json").read_text())
