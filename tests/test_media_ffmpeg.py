"""Videos with no system ffmpeg: ``import surena_sim`` points mediapy at imageio-ffmpeg's binary."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest


def _no_ffmpeg_env(tmp_path) -> dict[str, str]:
    empty = tmp_path / "empty-bin"
    empty.mkdir(exist_ok=True)
    env = {**os.environ, "PATH": str(empty), "SURENA_NO_PROGRESS": "1"}
    assert shutil.which("ffmpeg", path=env["PATH"]) is None
    return env


def _python(code: str, env: dict[str, str], cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.fixture()
def existing_video(tmp_path):
    import imageio_ffmpeg
    import mediapy

    frames = np.zeros((6, 32, 48, 3), dtype=np.uint8)
    frames[:, :, :24] = 200  # left half bright
    path = tmp_path / "existing.mp4"
    saved = mediapy._config.ffmpeg_name_or_path
    try:
        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
        mediapy.write_video(path, frames, fps=10)
    finally:
        mediapy.set_ffmpeg(saved)
    return path


@pytest.mark.parametrize("imports", ["import mediapy, surena_sim", "import surena_sim, mediapy"])
def test_reading_an_existing_video_needs_no_system_ffmpeg(tmp_path, existing_video, imports) -> None:
    code = f"{imports}\nv = mediapy.read_video({str(existing_video)!r})\nprint(v.shape, int(v[0, 16, 5, 0]))"
    out = _python(code, _no_ffmpeg_env(tmp_path), tmp_path)
    assert out.returncode == 0, out.stderr
    shape, left = out.stdout.split(") ")
    assert shape + ")" == "(6, 32, 48, 3)"
    assert abs(int(left) - 200) < 20


def test_without_surena_sim_mediapy_finds_no_ffmpeg(tmp_path, existing_video) -> None:
    # the control case: the PATH really has no ffmpeg, so the test above cannot pass by accident
    code = f"import mediapy\nmediapy.read_video({str(existing_video)!r})"
    out = _python(code, _no_ffmpeg_env(tmp_path), tmp_path)
    assert out.returncode != 0 and "ffmpeg" in out.stderr


def test_a_path_the_user_chose_is_kept() -> None:
    import mediapy

    from surena_sim import media

    saved = mediapy._config.ffmpeg_name_or_path
    try:
        mediapy.set_ffmpeg("/opt/my/ffmpeg")
        assert media.configure_mediapy(mediapy) is False
        assert mediapy._config.ffmpeg_name_or_path == "/opt/my/ffmpeg"
        mediapy.set_ffmpeg("ffmpeg")
        assert media.configure_mediapy(mediapy) is True
        assert mediapy._config.ffmpeg_name_or_path == media.bundled_ffmpeg_path()
    finally:
        mediapy.set_ffmpeg(saved)


def test_the_readme_python_example_is_the_notebooks_first_cell() -> None:
    """The README's Python block runs as written: the notebook test executes it, with no ffmpeg on PATH.

    (It ran here on its own before; the notebook's first cell repeated the same run, so the block is that
    cell now and ``tests/test_notebook.py`` checks its output: recovered, a video of > 200 frames.)
    """
    import nbformat

    root = Path(__file__).resolve().parents[1]
    text = (root / "README.md").read_text()
    block = text.split("From Python:\n\n```python\n", 1)[1].split("```", 1)[0]
    assert "surena_sim.run(" in block and "video=True" in block
    nb = nbformat.read(root / "examples" / "quickstart.ipynb", as_version=4)
    first = next(c for c in nb.cells if c.cell_type == "code")
    assert first.source.strip() == block.strip()
