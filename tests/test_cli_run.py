"""``surena-sim run`` and ``list`` through the real program (``python -m surena_sim``): exit codes 0, 1, 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


def cli(*args: str, cwd=None) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.run(
        [sys.executable, "-m", "surena_sim", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=env,
    )


def test_recovered_exits_0_and_prints_where_the_files_are(tmp_path):
    out = tmp_path / "rock"
    proc = cli("run", "paper-rock", "--set", "sim.plant=lipm", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "recovered" in proc.stdout
    for name in ("summary.json", "trace.csv", "plot.png"):
        assert str(out / name) in proc.stdout
        assert (out / name).is_file()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["recovered"] is True and summary["scenario"] == "paper-rock"
    assert summary["push_impulse_Ns"] == pytest.approx([7.0, 5.0, 0.0], abs=1e-6)
    assert "Traceback" not in proc.stderr


def test_not_recovered_exits_1_and_set_changes_the_run(tmp_path):
    """The ankle alone cannot hold a point contact against a push: exit 1; the --set push is applied."""
    proc = cli(
        "run", "paper-rock", "--controller", "ankle_cp", "--set", "sim.plant=lipm",
        "--set", "push.0.force=[300.0, 0.0, 0.0]", "--out", str(tmp_path), "--seed", "4",
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    assert "NOT recovered" in proc.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["recovered"] is False and summary["failure"]
    assert summary["controller"] == "ankle_cp"
    assert summary["push_impulse_Ns"] == pytest.approx([15.0, 0.0, 0.0], abs=1e-6)  # the --set push
    assert summary["seed"] == 4


def test_duration_shortcut_and_allow_short(tmp_path):
    proc = cli("run", "quiet-stance", "--set", "sim.plant=lipm", "--duration", "0.5", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "summary.json").read_text())["sim_time_s"] == pytest.approx(0.5)


BAD_INPUTS = [
    (
        ["run", "paper-rock", "--set", "push.0.duration=-0.1"],
        "paper-rock.toml: push[0].duration: must be > 0, got -0.1",
    ),
    (["run", "no-such-scenario"], "no-such-scenario: not a file nor a bundled scenario"),
    (["run", "missing.toml"], "missing.toml: no such scenario file"),
    (
        ["run", "paper-rock", "--set", "terrain.kind=sand"],
        "terrain.kind: unknown terrain 'sand' (valid: floor",
    ),
    (["run", "paper-rock", "--controller", "nope"], "controller.name: unknown controller 'nope' (available:"),
    (["run", "paper-rock", "--set", "stance.support=both"], "terrain 'rock' cannot host support 'both'"),
    (["run", "paper-rock", "--set", "oops"], "--set oops: expected KEY=VALUE"),
    (["run", "paper-rock", "--duration", "3"], "push[0]: must end by duration - 5 s"),
    (["run", "paper-rock", "--set", "controller.params.nonsense=1", "--set", "sim.plant=lipm"], "nonsense"),
    (["run", "paper-rock", "--seed", "x"], "invalid int value"),
]


@pytest.mark.parametrize(("args", "expected"), BAD_INPUTS, ids=[a[-1] for a, _ in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line(tmp_path, monkeypatch, capsys, args, expected):
    """In-process through ``cli.main`` (the same code path as the program, without a Python start-up each)."""
    from surena_sim import cli as cli_module

    monkeypatch.chdir(tmp_path)
    code = cli_module.main([*args, "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2, (captured.out, captured.err)
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert expected in captured.err, captured.err
    if "invalid int value" not in expected:  # argparse prints its usage line too
        assert len(lines) == 1, captured.err
    assert not (tmp_path / "out").exists()  # nothing written


def test_bad_input_from_the_program_has_no_traceback(tmp_path):
    proc = cli("run", "paper-rock", "--set", "push.0.force=[1, 2]", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert (
        proc.stderr.strip()
        == (
            "surena-sim: scenarios/paper-rock.toml: push[0].force: must have 3 elements, got 2"
            " (from --set push.0.force=[1, 2])"
        )
        or "paper-rock.toml: push[0].force: must have 3 elements, got 2" in proc.stderr
    )
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_toml_syntax_error_exits_2_naming_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\nduration = 7.0\n[terrain\n')
    proc = cli("run", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "bad.toml: TOML syntax error" in proc.stderr and "line 3" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_list_shows_scenarios_and_controllers():
    proc = cli("list")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    for name in ("quiet-stance", "paper-double-support", "paper-lumber", "paper-rock"):
        assert any(line.startswith("scenario") and f" {name} " in line for line in lines), name
    for name in ("cp_mpc", "ankle_cp"):
        assert any(line.startswith("controller") and f" {name} " in line for line in lines), name


def test_list_reports_a_broken_plugin_and_keeps_going(monkeypatch, capsys):
    from importlib import metadata

    from surena_sim.commands import list as list_command

    real = metadata.entry_points

    def entry_points(**kw):
        eps = list(real(**kw))
        if kw.get("group") == "surena_sim.controllers":
            eps.append(
                metadata.EntryPoint("broken_one", "no_such_module_xyz:Thing", "surena_sim.controllers")
            )
        return metadata.EntryPoints(eps)

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    assert list_command.main(None) == 0
    out = capsys.readouterr().out
    assert "broken_one" in out and "BROKEN: failed to import" in out
    assert " cp_mpc " in out
