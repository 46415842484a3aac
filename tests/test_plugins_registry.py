"""Controller discovery through entry points: broken plugins are listed with their error, nothing else breaks.

The plugins are real distributions: a ``*.dist-info`` folder with ``entry_points.txt`` in a temporary
directory on ``sys.path`` (in-process) or on ``PYTHONPATH`` (for the CLI in a subprocess).
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from surena_sim.controller import available_controllers, build_controller, discover_controllers
from surena_sim.errors import ControllerError
from surena_sim.state import RobotParams

BUILT_INS = ("ankle_cp", "cp_cmp", "cp_mpc")

MODULES = {
    "h5good_plugin.py": """
        import numpy as np
        from surena_sim.controller import BalanceCommand, BalanceController

        class Good(BalanceController):
            def step(self, estimate):
                cop = estimate.support.closest_point(estimate.capture_point_in_world)
                return BalanceCommand(cop, np.zeros(2), cop)
    """,
    "h5broken_plugin.py": "import h5_this_module_does_not_exist\n",
    "h5misfit_plugin.py": """
        class NoStep:
            def __init__(self, params, robot):
                pass

        NOT_CALLABLE = 42
    """,
    "h5raising_plugin.py": """
        class Raising:
            rate_hz = 100.0
            def __init__(self, params, robot):
                raise RuntimeError("boom in the constructor")
            def reset(self, estimate):
                pass
            def step(self, estimate):
                pass
    """,
}

ENTRY_POINTS = """
[surena_sim.controllers]
h5good = h5good_plugin:Good
h5broken = h5broken_plugin:Anything
h5misfit = h5misfit_plugin:NoStep
h5notcallable = h5misfit_plugin:NOT_CALLABLE
h5raising = h5raising_plugin:Raising
"""


@pytest.fixture
def plugin_dir(tmp_path: Path) -> Path:
    for name, code in MODULES.items():
        (tmp_path / name).write_text(textwrap.dedent(code))
    info = tmp_path / "h5_fake_plugins-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: h5-fake-plugins\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return tmp_path


def test_broken_plugins_are_reported_and_the_others_still_load(plugin_dir, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(plugin_dir))
    entries = discover_controllers()
    for name in (*BUILT_INS, "h5good", "h5raising"):
        assert entries[name].error is None, entries[name].error
    assert "failed to import: ModuleNotFoundError" in entries["h5broken"].error
    assert "h5_this_module_does_not_exist" in entries["h5broken"].error
    assert "does not fit the interface: missing reset, step" in entries["h5misfit"].error
    assert "not callable" in entries["h5notcallable"].error
    assert set(available_controllers()) == {*BUILT_INS, "h5good", "h5raising"}


def test_build_reports_each_failure_by_name(plugin_dir, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(plugin_dir))
    robot = RobotParams.table_i()
    assert build_controller("h5good", {}, robot).rate_hz == 100.0
    with pytest.raises(ControllerError, match=r"'h5raising' raised in its constructor: RuntimeError: boom"):
        build_controller("h5raising", {}, robot)
    with pytest.raises(ControllerError, match=r"'h5broken'.*failed to import"):
        build_controller("h5broken", {}, robot)
    with pytest.raises(ControllerError) as info:
        build_controller("no_such_controller", {}, robot)
    message = str(info.value)
    assert "unknown controller 'no_such_controller'" in message
    for name in (*BUILT_INS, "h5good"):
        assert name in message
    assert "h5broken" not in message


def cli(plugin_dir: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_dir), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [sys.executable, "-m", "surena_sim", *args], capture_output=True, text=True, env=env
    )


def test_list_shows_broken_plugins_with_their_error(plugin_dir) -> None:
    result = cli(plugin_dir, "list")
    assert result.returncode == 0, result.stderr
    lines = {line.split()[1]: line for line in result.stdout.splitlines() if line.startswith("controller")}
    for name in (*BUILT_INS, "h5good", "h5raising"):
        assert lines[name].endswith("[ok]")
    assert "BROKEN: failed to import: ModuleNotFoundError" in lines["h5broken"]
    assert "BROKEN: does not fit the interface" in lines["h5misfit"]


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("h5broken", "h5broken"),
        ("h5raising", "boom in the constructor"),
        ("no_such_controller", "available: ankle_cp, cp_cmp, cp_mpc, h5good"),
    ],
)
def test_run_with_a_bad_plugin_is_a_one_line_error(plugin_dir, tmp_path, name, message) -> None:
    result = cli(
        plugin_dir,
        "run",
        "quiet-stance",
        "--controller",
        name,
        "--set",
        'sim.plant="lipm"',
        "--out",
        str(tmp_path / "o"),
    )
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
