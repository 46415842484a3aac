"""Third-party controllers installed with pip and used by name: the README example and examples/pd_cmp_plugin.

The README example is read from README.md (section "## Write your own controller") or, before the
coordinator pastes it there, from docs/sections/write-your-own-controller.md; its code blocks are installed
with pip into a temporary target and its shell commands run as written.
"""

import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADING = "## Write your own controller"


def readme_section() -> str:
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8") if readme.exists() else ""
    if HEADING not in text:
        text = (ROOT / "docs" / "sections" / "write-your-own-controller.md").read_text(encoding="utf-8")
    start = text.index(HEADING) + len(HEADING)
    end = text.find("\n## ", start)
    return text[start : end if end >= 0 else len(text)]


def code_blocks(section: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", section, flags=re.S | re.M)


def pip_install(project: Path, target: Path) -> None:
    cmd = [
        sys.executable,
        "-m",
        "pip",
        "install",
        "--quiet",
        "--no-deps",
        "--target",
        str(target),
        str(project),
    ]
    import setuptools

    major, minor = (int(x) for x in setuptools.__version__.split(".")[:2])
    if importlib.util.find_spec("wheel") is not None or (major, minor) >= (70, 1):
        cmd.insert(4, "--no-build-isolation")  # build offline with this environment's setuptools
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=project)
    assert result.returncode == 0, result.stdout + result.stderr


def surena(target: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(target), "SURENA_NO_PROGRESS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "surena_sim", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=600,
    )


def shell_commands(section: str) -> list[list[str]]:
    (block,) = code_blocks(section, "sh")
    joined = block.replace("\\\n", " ")
    commands = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        if words:
            commands.append(words)
    return commands


@pytest.mark.slow
def test_readme_example_installs_and_runs_by_name(tmp_path) -> None:
    section = readme_section()
    (module,) = code_blocks(section, "python")
    (pyproject,) = code_blocks(section, "toml")
    project = tmp_path / "my-cp"
    project.mkdir()
    (project / "my_cp.py").write_text(module)
    (project / "pyproject.toml").write_text(pyproject)
    target = tmp_path / "site"
    commands = shell_commands(section)
    assert commands[0][:2] == [".venv/bin/pip", "install"]
    pip_install(project, target)
    ran = []
    for words in commands[1:]:
        assert words[0] == ".venv/bin/surena-sim"
        result = surena(target, tmp_path, *words[1:])
        assert result.returncode == 0, f"{shlex.join(words)}\n{result.stdout}\n{result.stderr}"
        ran.append(words[1])
        if words[1] == "list":
            assert re.search(r"^controller\s+my_cp\s+my_cp:MyCpController\s+\[ok\]$", result.stdout, re.M)
    assert ran == ["list", "run", "stress"]
    summary = (tmp_path / "runs" / "paper-double-support-my_cp" / "summary.json").read_text()
    assert '"recovered": true' in summary and '"controller": "my_cp"' in summary
    assert (tmp_path / "runs" / "stress-paper-double-support-my_cp" / "stress.csv").exists()


@pytest.mark.slow
def test_example_package_is_found_by_name_after_pip_install(tmp_path) -> None:
    target = tmp_path / "site"
    project = tmp_path / "pd_cmp_plugin"  # a copy: building in place would leave build/ in the repo
    shutil.copytree(
        ROOT / "examples" / "pd_cmp_plugin", project, ignore=shutil.ignore_patterns("build", "*.egg-info")
    )
    pip_install(project, target)
    assert (target / "surena_pd_cmp" / "__init__.py").exists()
    listed = surena(target, tmp_path, "list")
    assert re.search(r"^controller\s+pd_cmp\s+surena_pd_cmp:PdCmpController\s+\[ok\]$", listed.stdout, re.M)
    out = tmp_path / "run"
    result = surena(
        target,
        tmp_path,
        "run",
        "paper-lumber",
        "--controller",
        "pd_cmp",
        "--set",
        'sim.plant="lipm"',
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert '"controller": "pd_cmp"' in (out / "summary.json").read_text()
    # without the package on the path, the name is unknown and the error lists what is available
    missing = subprocess.run(
        [
            sys.executable,
            "-m",
            "surena_sim",
            "run",
            "paper-lumber",
            "--controller",
            "pd_cmp",
            "--set",
            'sim.plant="lipm"',
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert missing.returncode == 2 and "unknown controller 'pd_cmp'" in missing.stderr


@pytest.mark.parametrize("language", ["python", "toml", "sh"])
def test_readme_section_has_one_block_of_each_kind(language) -> None:
    assert len(code_blocks(readme_section(), language)) == 1
