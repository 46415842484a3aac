"""`surena-sim view`: MuJoCo's interactive viewer, tested for real under a virtual X server (Xvfb).

The display tests start their own Xvfb on a free display number (``-displayfd``), take screenshots with
ImageMagick's ``import`` and press keys with ``xdotool`` (``.ci/run`` installs all three). They skip only
outside CI when the tools are missing; under ``CI=true`` a missing tool fails them.
"""

import os
import shutil
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest

from surena_sim.scenario import Push

TOOLS = ("Xvfb", "import", "xdotool")


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["SURENA_NO_PROGRESS"] = "1"
    env.update(extra)
    return env


def _view(*args: str, env: dict[str, str], **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "surena_sim", "view", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


@pytest.fixture(scope="module")
def display():
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"CI: {', '.join(missing)} missing (.ci/run installs xvfb, imagemagick, xdotool)")
        pytest.skip(
            f"not under CI and {', '.join(missing)} missing: apt-get install xvfb imagemagick xdotool"
        )
    read_fd, write_fd = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        pass_fds=(write_fd,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_fd)
    with os.fdopen(read_fd) as f:
        number = f.readline().strip()
    assert number.isdigit(), "Xvfb gave no display number"
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def _screenshot(display_name: str) -> np.ndarray | None:
    out = subprocess.run(
        ["import", "-display", display_name, "-window", "root", "-depth", "8", "rgb:-"],
        capture_output=True,
        timeout=30,
    )
    if out.returncode != 0 or len(out.stdout) != 1280 * 800 * 3:
        return None
    return np.frombuffer(out.stdout, dtype=np.uint8).reshape(800, 1280, 3)


def _wait_for_frame(proc: subprocess.Popen, display_name: str, timeout_s: float = 120.0) -> np.ndarray:
    """Poll screenshots until the viewer shows a non-blank window; returns that screenshot."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        shot = _screenshot(display_name)
        if shot is not None and shot.astype(float).std() > 20.0:
            return shot
        time.sleep(0.5)
    out, err = proc.communicate(timeout=60) if proc.poll() is not None else ("", "")
    raise AssertionError(f"no viewer frame appeared (exit {proc.poll()}): {out} {err}")


def test_without_a_display_it_exits_2_with_one_line() -> None:
    proc = _view("paper-rock", env=_env())
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "display" in lines[0] and "run SCENARIO --video" in lines[0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["paper-rock", "--controller", "no_such_controller"], "no_such_controller"),
        (["paper-rock", "--set", 'sim.plant="lipm"'], 'sim.plant = "mujoco"'),
        (["paper-rock", "--set", "terrain.friction=-1"], "terrain.friction"),
        (["paper-rock", "--duration", "-1"], "--duration"),
    ],
)
def test_bad_input_exits_2_before_any_window(args, message) -> None:
    proc = _view(*args, env=_env(DISPLAY=":987654"))  # a display that does not exist: input is checked first
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_a_display_that_cannot_be_opened_exits_2() -> None:
    proc = _view("quiet-stance", env=_env(DISPLAY=":987654"))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "cannot open the display" in err and len(err.strip().splitlines()) == 1


def test_it_opens_draws_runs_and_exits_0_when_recovered(display) -> None:
    proc = _view("quiet-stance", "--duration", "1.5", env=_env(DISPLAY=display))
    shot = _wait_for_frame(proc, display)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "quiet-stance / cp_mpc in the viewer: recovered (1.50 s simulated" in out
    # the window (top-left part of the screen) shows the floor's checker and the status text: not blank
    window = shot[:500, :800].astype(float)
    assert window.std() > 20.0
    assert len(np.unique(shot[:500, :800].reshape(-1, 3), axis=0)) > 50


def test_a_key_push_acts_on_the_robot_and_the_exit_code_follows_the_verdict(display) -> None:
    proc = _view("quiet-stance", "--duration", "2.0", env=_env(DISPLAY=display))
    _wait_for_frame(proc, display)
    subprocess.run(["xdotool", "mousemove", "400", "300", "key", "Up"], env=_env(DISPLAY=display), check=True)
    out, err = proc.communicate(timeout=300)
    assert "push key forward: (150, 0, 0) N for 0.05 s" in out, out + err
    # the applied impulse the summary measured: 150 N x 0.05 s forward
    impulse = out.split("push impulse (")[1].split(")")[0].split(", ")
    assert float(impulse[0]) == pytest.approx(7.5, abs=0.2) and abs(float(impulse[1])) < 1e-9
    # a run that ends < 5 s after its last push is not judged: not recovered, exit 1
    assert proc.returncode == 1
    assert "NOT recovered: not judged" in out


def test_enter_replays_the_scenario_push(display) -> None:
    # paper-rock pushes (140, 100, 0) N for 0.05 s at 1 s; the session ends at 0.9 s, before that push:
    # all the impulse measured comes from the replay
    proc = _view("paper-rock", "--duration", "0.9", env=_env(DISPLAY=display))
    _wait_for_frame(proc, display)
    subprocess.run(
        ["xdotool", "mousemove", "400", "300", "key", "Return"], env=_env(DISPLAY=display), check=True
    )
    out, err = proc.communicate(timeout=300)
    assert "push Enter: scenario push: (140, 100, 0) N for 0.05 s" in out, out + err
    impulse = [float(x) for x in out.split("push impulse (")[1].split(")")[0].split(", ")]
    assert impulse == pytest.approx([7.0, 5.0, 0.0], abs=0.15)
    assert proc.returncode == 1  # 0.9 s is not 5 s after the push: not judged


# --- the viewer's pieces without a window ------------------------------------------------------------------


def test_key_pushes_replay_the_scenario_and_push_in_four_directions() -> None:
    from surena_sim import viewer
    from surena_sim.scenario import load_scenario

    rock = load_scenario("paper-rock")  # (140, 100, 0) N for 0.05 s at 1 s
    [replay] = viewer.key_pushes(rock, viewer.KEY_ENTER, 3.25)
    assert replay.push == Push(start=3.25, duration=0.05, force=(140.0, 100.0, 0.0))
    magnitude = float(np.hypot(140.0, 100.0))
    expected = {
        viewer.KEY_UP: (magnitude, 0.0),
        viewer.KEY_DOWN: (-magnitude, 0.0),
        viewer.KEY_LEFT: (0.0, magnitude),
        viewer.KEY_RIGHT: (0.0, -magnitude),
    }
    for key, (fx, fy) in expected.items():
        [kp] = viewer.key_pushes(rock, key, 2.0)
        assert kp.push.start == 2.0 and kp.push.duration == 0.05
        assert kp.push.force == pytest.approx((fx, fy, 0.0))
    assert viewer.key_pushes(rock, viewer.KEY_SPACE, 2.0) == []
    quiet = load_scenario("quiet-stance")  # no push: the defaults
    [kp] = viewer.key_pushes(quiet, viewer.KEY_ENTER, 1.0)
    assert kp.push.force == (viewer.DEFAULT_KEY_PUSH_N, 0.0, 0.0)


def _pull(session, body: str, offset_in_world) -> mujoco.MjvPerturb:
    """Grab ``body`` as a mouse double-click + Ctrl drag does, with the mouse ``offset_in_world`` away."""
    plant = session.plant
    model, data = plant.model, plant.data
    pert = mujoco.MjvPerturb()
    mujoco.mjv_defaultPerturb(pert)
    pert.select = model.body(body).id
    pert.localpos[:] = 0.0
    scene, camera = mujoco.MjvScene(model, 1000), mujoco.MjvCamera()
    mujoco.mjv_updateScene(
        model, data, mujoco.MjvOption(), pert, camera, int(mujoco.mjtCatBit.mjCAT_ALL), scene
    )
    mujoco.mjv_initPerturb(model, data, scene, pert)  # as the viewer does on the Ctrl press
    pert.refselpos[:] = data.xpos[pert.select] + np.asarray(offset_in_world)  # where the mouse drags to
    pert.active = int(mujoco.mjtPertBit.mjPERT_TRANSLATE)
    return pert


def test_a_mouse_pull_is_a_physical_push_the_controller_must_estimate() -> None:
    from surena_sim.runner import ALL_COLUMNS, load_scenario, simulate
    from surena_sim.viewer import PacedPlant, ViewerSession

    sc = load_scenario("quiet-stance", ["duration=0.6"])
    results = {}
    for pulled in (False, True):
        session = ViewerSession(sc, duration_s=0.6)  # no window: the loop runs, nothing is drawn
        session.plant.reset()
        if pulled:
            session.perturb = _pull(session, "torso", (0.0, 0.5, 0.0))  # pull the torso to the left (+y)
        else:
            session.perturb = mujoco.MjvPerturb()
        paced = PacedPlant(session.plant, session)
        seen = []
        step = session.controller.step

        def spy(estimate, step=step, seen=seen):
            assert estimate.push_force_true_in_world is None  # the controller is not told
            command = step(estimate)
            seen.append(command.diagnostics.get("push_estimate_y_N", 0.0))
            return command

        session.controller.step = spy
        rec = simulate(sc, session.controller, paced)
        com_y = rec.table[:, ALL_COLUMNS.index("com_y_m")]
        push = ALL_COLUMNS.index("push_x_N")
        results[pulled] = (float(com_y[-1] - com_y[0]), max(seen), rec.table[:, push : push + 3])
    moved_quiet, estimate_quiet, _ = results[False]
    moved_pulled, estimate_pulled, push_columns = results[True]
    assert moved_pulled > moved_quiet + 0.002  # the pull moved the CoM to the left
    assert estimate_pulled > 10.0 > abs(estimate_quiet)  # and the controller's push estimate saw it
    assert not push_columns.any()  # the trace's push columns hold the scenario's pushes only (none)


def test_keys_pause_reset_and_queue_pushes_on_the_simulation_thread() -> None:
    from surena_sim import viewer
    from surena_sim.scenario import load_scenario

    session = viewer.ViewerSession(load_scenario("paper-rock"), duration_s=1.0)
    for key in (viewer.KEY_SPACE, viewer.KEY_LEFT):
        session.on_key(key)
    assert not session.paused and not session.active_pushes(0.0)  # nothing happens until the loop looks
    session.handle_keys(0.4)
    assert session.paused
    [push] = session.active_pushes(0.4)
    assert push.start == 0.4 and push.force[1] > 0.0
    assert session.active_pushes(0.46) == ()  # over after its 0.05 s
    session.on_key(viewer.KEY_SPACE)
    session.on_key(viewer.KEY_BACKSPACE)
    session.handle_keys(0.5)
    assert not session.paused and session.stop_requested == "reset"


def test_the_loop_is_held_to_real_time() -> None:
    from types import SimpleNamespace

    from test_runner_fakes import FakeCpController, FakeLipmPlant

    from surena_sim.runner import load_scenario, simulate
    from surena_sim.viewer import PacedPlant, ViewerSession

    sc = load_scenario("quiet-stance", ["duration=0.8"])

    class FakeWithModel(FakeLipmPlant):  # what PacedPlant reads besides the plant interface
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        external_wrench_in_world = None

        @property
        def data(self):
            return SimpleNamespace(time=getattr(self, "t", 0.0))

    unpaced = simulate(sc, FakeCpController(), FakeWithModel(sc)).wall_time_s
    assert unpaced < 0.4  # a fake plant runs far faster than real time
    session = ViewerSession(sc, duration_s=0.8)
    session.perturb = mujoco.MjvPerturb()
    paced = simulate(sc, FakeCpController(), PacedPlant(FakeWithModel(sc), session))
    assert len(paced.table) == 800
    assert paced.wall_time_s >= 0.8 - 0.01  # never ahead of the wall clock
