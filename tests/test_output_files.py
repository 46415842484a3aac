"""Output files: atomic writes, trace.csv formatting, plot.png, and the off-screen video."""

from __future__ import annotations

import os

import numpy as np
import pytest

from surena_sim.output.atomic import atomic_path, atomic_write_text
from surena_sim.output.trace import COLUMNS, format_trace_csv, read_trace_csv, write_trace_csv
from surena_sim.scenario import load_scenario
from surena_sim.scene import build_scene, nominal_support_polygon

os.environ.setdefault("MUJOCO_GL", "egl")


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "a.json"
    atomic_write_text(target, "one")
    atomic_write_text(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
    mask = os.umask(0o022)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask  # the mode a plain open() gives, not mkstemp's 0600


def test_a_crash_while_writing_keeps_the_old_file(tmp_path):
    target = tmp_path / "summary.json"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half-writ")
        raise RuntimeError("crash")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_trace_csv_round_trips_with_fixed_formatting(tmp_path):
    rng = np.random.default_rng(1)
    cols = {name: rng.normal(size=5) for name in COLUMNS}
    cols["cop_x_m"][2] = np.nan
    text = format_trace_csv(cols)
    assert text.splitlines()[0] == ",".join(COLUMNS)
    assert len(text.splitlines()) == 6
    assert text == format_trace_csv({k: v.copy() for k, v in cols.items()})  # same values, same bytes
    path = write_trace_csv(tmp_path / "trace.csv", cols)
    back = read_trace_csv(path)
    for name in COLUMNS:
        np.testing.assert_allclose(back[name], cols[name], rtol=1e-8, equal_nan=True)
    assert "solve_us" not in text  # wall-clock timings would make identical runs differ


def _fake_trace(n=700):
    t = np.arange(1, n + 1) * 0.01
    trace = {name: np.zeros(n) for name in COLUMNS}
    trace["time_s"] = t
    trace["cp_x_m"] = 0.05 * np.exp(-np.maximum(t - 1.0, 0) / 0.3) * (t > 1.0)
    for a, lo, hi in (("x", -0.125, 0.125), ("y", -0.075, 0.075)):
        trace[f"support_{a}min_m"][:] = lo
        trace[f"support_{a}max_m"][:] = hi
    return trace


def test_plot_is_a_valid_png(tmp_path):
    from PIL import Image

    from surena_sim.output.plot import plot_run

    sc = load_scenario("paper-rock")
    summary = {
        "controller": "cp_mpc",
        "plant": "lipm",
        "recovered": False,
        "failure": "CP error 0.05 m at the end",
    }
    path = plot_run(tmp_path / "plot.png", sc, summary, _fake_trace())
    with Image.open(path) as image:
        image.verify()
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert 800 <= image.width <= 3000 and 600 <= image.height <= 3000
        pixels = np.asarray(image.convert("L"))
    assert pixels.std() > 10  # something is drawn
    assert [p.name for p in tmp_path.iterdir()] == ["plot.png"]


def _read_video(path):
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    return np.asarray(mediapy.read_video(path))


def test_video_renders_states_with_overlays(tmp_path):
    from surena_sim.output.video import FrameOverlay, render_video

    scene = build_scene("rock", "right")
    support = nominal_support_polygon("rock", "right")
    frames, overlays = [], []
    for k in range(12):
        qpos = scene.initial_qpos.copy()
        qpos[0] += 0.03 * k  # the robot slides along x: the picture must change
        frames.append(qpos)
        push = np.array([140.0, 100.0, 0.0]) if 3 <= k < 6 else np.zeros(3)
        overlays.append(
            FrameOverlay(
                k / 30,
                np.array([qpos[0], 0.0, 0.85]),
                np.array([0.05, 0.02]),
                np.zeros(2),
                np.array([-0.04, 0.0]),
                support.vertices_in_world,
                support.height_m,
                push,
                4.0 if k >= 6 else 1.0,
            )
        )
    path = render_video(
        tmp_path / "video.mp4", scene.model, frames, overlays, width=320, height=240, title="test"
    )
    video = _read_video(path)
    assert video.shape == (12, 240, 320, 3)
    body = video[:, 60:, :, :].astype(float)  # below the caption
    assert body.std() > 10  # not blank
    assert np.abs(body[0] - body[-1]).mean() > 1.0  # the robot moved
    assert [p.name for p in tmp_path.iterdir()] == ["video.mp4"]


def test_render_video_checks_lengths(tmp_path):
    from surena_sim.output.video import render_video

    with pytest.raises(ValueError, match="frames but"):
        render_video(tmp_path / "v.mp4", None, [np.zeros(3)], [])


def test_run_with_video_writes_the_frames_it_should(tmp_path):
    from surena_sim import runner

    overrides = ["duration=1.0", "video.width=320", "video.height=240", "video.fps=20"]
    result = runner.run("quiet-stance", out_dir=tmp_path, video=True, overrides=overrides, progress=False)
    assert set(result.paths) == {"summary", "trace", "plot", "video"}
    video = _read_video(result.paths["video"])
    assert video.shape[0] == len(runner.frame_times_s(result.scenario)) == 21
    assert video.shape[1:] == (240, 320, 3)
    assert video[:, 60:].astype(float).std() > 10
    assert np.abs(video[0, :40].astype(float) - video[-1, :40]).mean() > 0.1  # the clock in the caption runs


def test_lipm_runs_skip_the_video(tmp_path, caplog):
    from surena_sim import runner

    result = runner.run(
        "quiet-stance", out_dir=tmp_path, video=True, overrides=["sim.plant=lipm", "duration=0.5"]
    )
    assert "video" not in result.paths and not (tmp_path / "video.mp4").exists()
    assert "no video" in caplog.text
