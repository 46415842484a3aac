"""The built wheel carries the models and scenarios, and works from a fresh virtual environment.

The wheel is built (``python -m build --wheel``) from a copy of the source tree, so nothing is written into
the checkout, and installed with ``--no-deps`` into a new venv. The dependencies (mujoco, pinocchio, ...)
are borrowed from the test's own environment through a ``.pth`` file that calls ``site.addsitedir`` on it
(Pinocchio's wheel needs its own ``.pth`` processed). That directory also holds the editable install's
finder; it is appended to ``sys.meta_path`` after the normal path finder, and the check asserts that
``surena_sim`` and its data really come from the new venv, run with ``python -I`` in an empty directory.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
COPY_IGNORE = shutil.ignore_patterns(
    ".venv", ".git", "runs", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".ruff_cache"
)

CHECK = textwrap.dedent(
    """
    import json, sys
    import surena_sim, surena_controllers
    from surena_sim import paths
    from surena_sim.robot import load_mujoco_model, model_facts
    from surena_sim.scene import build_scene
    facts = model_facts(load_mujoco_model())
    scene = build_scene("rock", "left")
    print(json.dumps({
        "surena_sim": surena_sim.__file__,
        "surena_controllers": surena_controllers.__file__,
        "robot_xml": str(paths.robot_xml()),
        "terrain": str(paths.terrain_xml("lumber")),
        "scenarios_dir": str(paths.scenarios_dir()),
        "scenarios": sorted(p.name for p in paths.scenarios_dir().glob("*.toml")),
        "mass": facts.mass_kg,
        "scene_nq": scene.model.nq,
    }))
    """
)


def _run(cmd: list[str], cwd: Path, timeout: float = 240) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


@pytest.mark.slow
def test_wheel_installs_and_loads_its_data(tmp_path):
    pytest.importorskip("build")
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=COPY_IGNORE)
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "build", "--wheel", "--outdir", str(dist), str(src)], cwd=tmp_path)
    (wheel,) = dist.glob("surena_sim-*.whl")

    names = zipfile.ZipFile(wheel).namelist()
    for required in (
        "surena_sim/data/models/surena3.xml",
        "surena_sim/data/models/terrain/floor.xml",
        "surena_sim/data/models/terrain/lumber.xml",
        "surena_sim/data/models/terrain/rock.xml",
    ):
        assert required in names
    bundled = sorted(
        Path(n).name for n in names if n.startswith("surena_sim/data/scenarios/") and n.endswith(".toml")
    )
    assert bundled == sorted(p.name for p in (REPO / "scenarios").glob("*.toml"))

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], cwd=tmp_path)
    py = venv / "bin" / "python"
    _run([str(py), "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", str(wheel)], cwd=tmp_path)
    purelib = Path(
        _run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=tmp_path
        ).stdout.strip()
    )
    deps = sysconfig.get_paths()["purelib"]
    (purelib / "zz_test_dependencies.pth").write_text(f"import site; site.addsitedir({deps!r})\n")

    empty = tmp_path / "cwd"
    empty.mkdir()
    out = json.loads(_run([str(py), "-I", "-c", CHECK], cwd=empty).stdout.strip().splitlines()[-1])
    root = venv.resolve()
    for key in ("surena_sim", "surena_controllers", "robot_xml", "terrain", "scenarios_dir"):
        assert Path(out[key]).resolve().is_relative_to(root), (key, out[key])
    assert Path(out["robot_xml"]).name == "surena3.xml"
    assert out["scenarios"] == bundled
    assert out["mass"] == pytest.approx(98.0, rel=0.01)
    assert out["scene_nq"] == 30
