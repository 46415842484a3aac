"""``surena-sim view``: watch a scenario live in MuJoCo's interactive viewer and push the robot yourself.

The viewer is MuJoCo's own (``mujoco.viewer.launch_passive``); the closed loop is the runner's
(:func:`surena_sim.runner.simulate`, the same plant, controller and verdict as ``run``), driven through
:class:`PacedPlant`, a thin wrapper of the plant that, once per control tick, paces the loop to real time,
applies the pushes asked for in the viewer and, about :data:`FRAME_RATE_HZ` times a second, copies the state
into the viewer's own ``MjData`` with the markers and the status text.

Pushes made in the viewer are physical pushes the controller is not told about (it estimates them like the
scenario's): the mouse perturbation (double-click a body, then Ctrl + right drag to pull it) is turned into
a wrench by ``mjv_applyPerturbForce`` at the plant's current state in every control tick and acts through
:attr:`~surena_sim.plants.mujoco.MujocoPlant.external_wrench_in_world`; key pushes are ordinary
:class:`~surena_sim.scenario.Push` windows at the whole-body CoM and show in the trace's push columns. The
viewer draws from a copy of the state, so nothing done in its panels (reset, sliders) touches the physics.

Keys (:data:`KEY_HELP`): Enter replays the scenario's push(es) from now, the arrow keys push at the CoM
forward (+x), backward, left (+y) and right with the scenario's first push magnitude and duration, Space
pauses, Backspace resets (robot and controller). ``duration_s`` ends the session after that much simulated
time with the run's verdict; without it a session lasts :data:`SESSION_S` of simulated time, ends early
once the robot has fallen (as ``run`` does) and then waits, showing the verdict, for a reset or the window
to close.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import queue
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.errors import SurenaError
from surena_sim.scenario import Push, Scenario

_LOG = logging.getLogger(__name__)

FRAME_RATE_HZ = 30.0
"""How often the viewer's copy of the state, the markers and the status text are updated, in [Hz] (wall)."""

MAX_LAG_S = 0.1
"""When the simulation falls this far behind the wall clock it is re-anchored (no catch-up burst), in [s]."""

SESSION_S = 300.0
"""Simulated length of a session without ``--duration``, in [s] (the runner's trace is preallocated)."""

DEFAULT_KEY_PUSH_N = 150.0
"""Magnitude of an arrow-key push when the scenario has no push of its own, in [N]."""

DEFAULT_KEY_PUSH_S = 0.05
"""Duration of an arrow-key push when the scenario has no push of its own, in [s]."""

HIP_STRATEGY_TORQUE_NM = 5.0
"""A commanded flywheel torque above this is reported as the hip strategy in the status text, in [N m]."""

# GLFW key codes (the values MuJoCo's viewer passes to ``key_callback``)
KEY_ENTER, KEY_SPACE, KEY_BACKSPACE = 257, 32, 259
KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 262, 263, 264, 265

ARROW_DIRECTIONS = {
    KEY_UP: ("forward", (1.0, 0.0)),
    KEY_DOWN: ("backward", (-1.0, 0.0)),
    KEY_LEFT: ("left", (0.0, 1.0)),
    KEY_RIGHT: ("right", (0.0, -1.0)),
}
"""Arrow key -> (name, horizontal unit direction in the world frame)."""

KEY_HELP = (
    ("Enter", "replay the scenario's push"),
    ("Arrows", "push forward / back / left / right"),
    ("Ctrl+right drag", "pull the body double-clicked"),
    ("Space", "pause / resume"),
    ("Backspace", "reset"),
)


def check_display() -> None:
    """Raise :class:`SurenaError` (one line) unless a display the viewer can open is there."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise SurenaError(
            "view needs a display and none is set (DISPLAY is empty); without one, "
            "`surena-sim run SCENARIO --video` renders the run off-screen"
        )
    try:
        import glfw
    except Exception as exc:  # glfw is a dependency of mujoco; a broken install lands here
        raise SurenaError(f"view needs the glfw package ({type(exc).__name__}: {exc})") from exc
    with warnings.catch_warnings():  # glfw warns (GLFWError) before returning False: one line is enough
        warnings.simplefilter("ignore")
        opened = glfw.init()
    if not opened:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        raise SurenaError(
            f"view cannot open the display {where!r}; without one, `surena-sim run SCENARIO --video` "
            "renders the run off-screen"
        )


@dataclasses.dataclass(frozen=True)
class KeyPush:
    """A push asked for in the viewer: what it was and the push itself (start in simulated time)."""

    label: str
    push: Push


def key_pushes(scenario: Scenario, key: int, now_s: float) -> list[KeyPush]:
    """Return the pushes a key asks for at simulated time ``now_s`` (none for a key that is not a push key).

    Enter replays the scenario's pushes with their spacing, the first starting at ``now_s`` (a forward push
    of :data:`DEFAULT_KEY_PUSH_N` when the scenario has none); an arrow pushes horizontally in its direction
    with the horizontal magnitude and the duration of the scenario's first push.
    """
    pushes = scenario.pushes
    if key == KEY_ENTER:
        if not pushes:
            key = KEY_UP
        else:
            first = min(p.start for p in pushes)
            return [
                KeyPush("Enter: scenario push", dataclasses.replace(p, start=now_s + p.start - first))
                for p in pushes
            ]
    if key not in ARROW_DIRECTIONS:
        return []
    name, (ux, uy) = ARROW_DIRECTIONS[key]
    if pushes:
        magnitude = math.hypot(pushes[0].force[0], pushes[0].force[1]) or DEFAULT_KEY_PUSH_N
        duration = pushes[0].duration
    else:
        magnitude, duration = DEFAULT_KEY_PUSH_N, DEFAULT_KEY_PUSH_S
    force = (magnitude * ux, magnitude * uy, 0.0)
    return [KeyPush(f"key {name}", Push(start=now_s, duration=duration, force=force))]


def perturbation_wrench(model: Any, data: Any, perturb: Any, out: np.ndarray) -> bool:
    """Fill ``out`` with the mouse perturbation's wrench at ``data``'s state; returns whether there is one.

    ``mjv_applyPerturbForce`` writes the selected body's ``xfrc_applied`` (a spring-damper pulling the grabbed
    point towards the mouse, scaled by the body's mass); it is computed on ``data`` and copied out, and
    ``data.xfrc_applied`` is left zero (the plant sets it in every physics step).

    Args:
        model: the ``MjModel``.
        data: the plant's ``MjData`` (kinematics up to date).
        perturb: the viewer's ``MjvPerturb``.
        out: receives the wrench, shape ``(nbody, 6)`` in [N], [N m].

    """
    import mujoco

    out[:] = 0.0
    if not int(perturb.active) or int(perturb.select) <= 0:
        return False
    data.xfrc_applied[:] = 0.0
    mujoco.mjv_applyPerturbForce(model, data, perturb)
    out[:] = data.xfrc_applied
    data.xfrc_applied[:] = 0.0
    return bool(np.any(out))


class ViewerInterruptError(SurenaError):
    """Ends the runner's loop from inside a plant step (reset or window closed); not a user error."""


@dataclasses.dataclass
class LiveStatus:
    """What the status text shows, updated once per frame."""

    time_s: float = 0.0
    cp_error_m: float = 0.0
    real_time_factor: float = 1.0
    controller_state: str = ""
    balance: str = "standing"
    paused: bool = False
    last_push: str = ""


class PacedPlant:
    """A plant wrapper that paces :func:`~surena_sim.runner.simulate` to real time and feeds the viewer.

    It has the plant interface (``name``, ``robot``, ``control_period_s``, ``nominal_com_height_m``,
    ``reset``, ``step``) and forwards to ``plant``; ``session`` is the :class:`ViewerSession` it reports to.
    """

    def __init__(self, plant: Any, session: ViewerSession) -> None:
        self.plant = plant
        self.session = session
        self.name = plant.name
        self.robot = plant.robot
        self.control_period_s = plant.control_period_s
        self.nominal_com_height_m = plant.nominal_com_height_m
        self.model = plant.model
        self._wrench = np.zeros((plant.model.nbody, 6))
        self._wall_anchor = 0.0
        self._sim_anchor = 0.0
        self._next_frame = 0.0
        self._rtf_wall = 0.0
        self._rtf_sim = 0.0

    def reset(self) -> Any:
        """Reset the plant and the pacing clock; draws the first frame."""
        self.plant.external_wrench_in_world = None
        estimate = self.plant.reset()
        self._anchor(0.0)
        self._rtf_wall, self._rtf_sim = time.perf_counter(), 0.0
        self.session.on_tick(None, estimate, None, force_frame=True)
        return estimate

    def _anchor(self, sim_time_s: float) -> None:
        self._wall_anchor = time.perf_counter()
        self._sim_anchor = sim_time_s

    def step(self, command: Any, pushes: tuple[Push, ...]) -> Any:
        """One control period: viewer pushes in, the plant's step, a frame when due, then pace."""
        session = self.session
        session.handle_keys(self.plant.data.time)
        while session.paused and not session.stop_requested:
            session.on_tick(None, None, command, force_frame=True)
            time.sleep(1.0 / FRAME_RATE_HZ)
            session.handle_keys(self.plant.data.time)
            self._anchor(float(self.plant.data.time))
        if session.stop_requested:
            raise ViewerInterruptError(session.stop_requested)
        active = perturbation_wrench(self.plant.model, self.plant.data, session.perturb, self._wrench)
        self.plant.external_wrench_in_world = self._wrench if active else None
        sample = self.plant.step(command, (*pushes, *session.active_pushes(self.plant.data.time)))
        sim_t = float(sample.estimate.time_s)
        now = time.perf_counter()
        if now >= self._next_frame:
            if now - self._rtf_wall >= 0.5:
                self.session.status.real_time_factor = (sim_t - self._rtf_sim) / (now - self._rtf_wall)
                self._rtf_wall, self._rtf_sim = now, sim_t
            session.on_tick(sample, sample.estimate, command)
            self._next_frame = now + 1.0 / FRAME_RATE_HZ
        ahead = (sim_t - self._sim_anchor) - (time.perf_counter() - self._wall_anchor)
        if ahead > 0.0:
            time.sleep(ahead)
        elif ahead < -MAX_LAG_S:
            self._anchor(sim_t)
        return sample


class _TextWorker:
    """Hands the status text to the viewer from its own thread.

    ``set_texts`` waits for a rendered frame (a third of a second on software GL); the loop must not.
    """

    def __init__(self, handle: Any) -> None:
        self._handle = handle
        self._latest: Any = None
        self._wake = threading.Condition()
        self._stop = False
        self._thread = threading.Thread(target=self._loop, name="surena-view-texts", daemon=True)
        self._thread.start()

    def post(self, texts: Any) -> None:
        """Show ``texts`` as soon as the viewer takes them (older unshown texts are dropped)."""
        with self._wake:
            self._latest = texts
            self._wake.notify()

    def _loop(self) -> None:
        while True:
            with self._wake:
                while self._latest is None and not self._stop:
                    self._wake.wait()
                if self._stop:
                    return
                texts, self._latest = self._latest, None
            if self._handle.is_running():
                self._handle.set_texts(texts)

    def stop(self) -> None:
        """End the thread (after the text it is handing over, if any)."""
        with self._wake:
            self._stop = True
            self._wake.notify()
        self._thread.join(timeout=2.0)


class ViewerSession:
    """One interactive session: the scenario's plant and controller in MuJoCo's viewer.

    Args:
        scenario: the resolved scenario (``--controller``, ``--set``, ``--seed`` applied).
        duration_s: end after this much simulated time with the verdict (``None``: :data:`SESSION_S`, and
            the window stays open after the run ends).
        launch: opens the viewer, ``launch(model, data, key_callback) -> handle`` (default
            ``mujoco.viewer.launch_passive`` without its side panels).

    """

    def __init__(
        self,
        scenario: Scenario,
        duration_s: float | None = None,
        launch: Callable[..., Any] | None = None,
    ) -> None:
        from surena_sim.runner import build_closed_loop

        if scenario.sim.plant != "mujoco":
            raise SurenaError(
                f"view: sim.plant = {scenario.sim.plant!r} has no full-body model to show; the viewer needs "
                'sim.plant = "mujoco" (use `surena-sim run` for the lipm plant)'
            )
        if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0.0):
            raise SurenaError(f"--duration: must be a positive number of seconds, got {duration_s!r}")
        self.scenario = scenario
        self.duration_s = duration_s
        self.controller, self.plant = build_closed_loop(scenario)  # as ``run`` builds them
        self._launch = launch
        self._keys: queue.SimpleQueue[int] = queue.SimpleQueue()
        self._pushes: list[KeyPush] = []
        self.applied: list[KeyPush] = []
        self.paused = False
        self.stop_requested: str | None = None
        self.status = LiveStatus()
        self.handle: Any = None
        self.perturb: Any = None
        self._view_data: Any = None
        self._support_centre = np.zeros(2)
        self._lock = threading.Lock()
        self.summary: dict[str, Any] | None = None
        self.frames_drawn = 0

    # --- keys (called on the viewer's thread) -------------------------------------------------------------

    def on_key(self, key: int) -> None:
        """``key_callback`` of the viewer: queue the key for the simulation thread."""
        self._keys.put(int(key))

    def handle_keys(self, now_s: float) -> None:
        """Act on the keys pressed since the last tick (on the simulation thread)."""
        while True:
            try:
                key = self._keys.get_nowait()
            except queue.Empty:
                return
            if key == KEY_SPACE:
                self.paused = not self.paused
                _LOG.info("%s at %.3f s", "paused" if self.paused else "resumed", now_s)
            elif key == KEY_BACKSPACE:
                self.stop_requested = "reset"
            else:
                for kp in key_pushes(self.scenario, key, float(now_s)):
                    self._pushes.append(kp)
                    self.applied.append(kp)
                    p = kp.push
                    text = f"{kp.label}: ({p.force[0]:.0f}, {p.force[1]:.0f}, {p.force[2]:.0f}) N"
                    text += f" for {p.duration:g} s at {p.start:.3f} s"
                    self.status.last_push = text
                    print(f"push {text}", flush=True)

    def active_pushes(self, now_s: float) -> tuple[Push, ...]:
        """Return the key pushes not yet over at ``now_s`` (expired ones are dropped)."""
        if not self._pushes:
            return ()
        self._pushes = [kp for kp in self._pushes if kp.push.end > now_s]
        return tuple(kp.push for kp in self._pushes)

    # --- drawing ------------------------------------------------------------------------------------------

    def on_tick(self, sample: Any, estimate: Any, command: Any, force_frame: bool = False) -> None:
        """Copy the state into the viewer with the markers and the status text (about once a frame)."""
        handle = self.handle
        if handle is None:
            return
        if not handle.is_running():
            self.stop_requested = self.stop_requested or "closed"
            return
        import mujoco

        from surena_sim.output.video import FrameOverlay, draw_overlay

        plant = self.plant
        st = self.status
        st.paused = self.paused
        if estimate is not None:
            st.time_s = float(estimate.time_s)
            support = estimate.support
            self._support_centre = np.asarray(support.center_in_world, dtype=float)
            cp = np.asarray(estimate.capture_point_in_world, dtype=float)
            st.cp_error_m = float(np.linalg.norm(cp - self._support_centre[:2]))
            self._overlay = FrameOverlay(
                time_s=st.time_s,
                com_in_world=np.asarray(estimate.com_in_world, dtype=float),
                cp_in_world=cp,
                cop_in_world=np.asarray(estimate.cop_in_world, dtype=float),
                cmp_in_world=np.asarray(estimate.cmp_in_world, dtype=float),
                support_vertices_in_world=np.asarray(support.vertices_in_world, dtype=float),
                support_height_m=float(support.height_m),
                push_force_in_world=(
                    np.asarray(sample.push_force_in_world, dtype=float) if sample is not None else np.zeros(3)
                ),
            )
            st.balance = self._balance_text(sample, estimate)
        if command is not None:
            st.controller_state = self._controller_text(command)
        view = self._view_data
        with handle.lock():
            src = plant.data
            view.qpos[:] = src.qpos
            view.qvel[:] = src.qvel
            view.time = src.time
            mujoco.mj_forward(plant.model, view)
            scn = handle.user_scn
            scn.ngeom = 0
            overlay = getattr(self, "_overlay", None)
            if overlay is not None:
                draw_overlay(scn, overlay)
        self._text_worker.post(self._texts())
        handle.sync()
        self.frames_drawn += 1

    def _balance_text(self, sample: Any, estimate: Any) -> str:
        from surena_sim import verdict

        if sample is not None and sample.illegal_contact is not None:
            return f"FALLEN: {sample.illegal_contact} touched the terrain"
        h0 = self.plant.nominal_com_height_m
        height = float(estimate.com_in_world[2]) - float(estimate.support.height_m)
        if height < verdict.COM_HEIGHT_FRACTION * h0:
            return "FALLEN: CoM low"
        speed = float(np.linalg.norm(estimate.com_velocity_in_world))
        tilt = float(sample.torso_tilt_rad) if sample is not None else 0.0
        if (
            self.status.cp_error_m < verdict.MAX_FINAL_CP_ERROR_M
            and speed < verdict.MAX_FINAL_COM_SPEED_MPS
            and tilt < verdict.MAX_FINAL_TORSO_TILT_RAD
        ):
            pushed = bool(self.applied) or any(p.start < self.status.time_s for p in self.scenario.pushes)
            return "recovered" if pushed else "standing"
        return f"recovering (torso tilt {tilt:.2f} rad)"

    def _controller_text(self, command: Any) -> str:
        tau = np.asarray(command.flywheel_torque_ref, dtype=float)
        magnitude = float(np.linalg.norm(tau))
        strategy = "hip strategy" if magnitude > HIP_STRATEGY_TORQUE_NM else "ankle strategy"
        text = f"{self.scenario.controller.name}: {strategy}, flywheel torque {magnitude:.0f} N m"
        diag = command.diagnostics or {}
        if "push_estimate_x_N" in diag:
            fx, fy = diag["push_estimate_x_N"], diag.get("push_estimate_y_N", 0.0)
            text += f", push estimate ({fx:.0f}, {fy:.0f}) N"
        return text

    def _texts(self) -> list[tuple[Any, Any, str, str]]:
        import mujoco

        st = self.status
        rtf = st.real_time_factor
        speed = f"x{rtf:.2f}" + (" (this machine cannot keep up)" if rtf < 0.95 else "")
        state = "PAUSED" if st.paused else st.balance
        sc = self.scenario
        left = "\n".join(("scenario", "time", "real time", "CP error", "controller", "state", "last push"))
        right = "\n".join(
            (
                f"{sc.name} ({sc.terrain.kind}, {sc.stance.support})",
                f"{st.time_s:.2f} s" + (f" of {self.duration_s:g} s" if self.duration_s else ""),
                speed,
                f"{st.cp_error_m * 100:.1f} cm",
                st.controller_state or sc.controller.name,
                state,
                st.last_push or "none",
            )
        )
        keys_left = "\n".join(k for k, _ in KEY_HELP)
        keys_right = "\n".join(v for _, v in KEY_HELP)
        legend = "CP red, CoP blue, CMP green, CoM white, support yellow"
        return [
            (mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT, left, right),
            (mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, keys_left, keys_right),
            (mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_BOTTOMRIGHT, legend, ""),
        ]

    # --- the session --------------------------------------------------------------------------------------

    def _open(self) -> None:
        import mujoco

        from surena_sim.output.video import FOOT_ALPHA, foot_geom_ids

        model = self.plant.model
        for g in foot_geom_ids(
            model, mujoco, getattr(self.plant.scene, "robot", None)
        ):  # see the CoP and CP markers under the sole (visual only)
            model.geom_rgba[g, 3] = min(float(model.geom_rgba[g, 3]), FOOT_ALPHA)
        self._view_data = mujoco.MjData(model)
        self.plant.scene.reset_data(self._view_data)
        on_key = self._keys.put  # the viewer's thread keeps only the queue, not the session
        if self._launch is not None:
            handle = self._launch(model, self._view_data, on_key)
        else:
            import mujoco.viewer

            handle = mujoco.viewer.launch_passive(
                model, self._view_data, key_callback=on_key, show_left_ui=False, show_right_ui=False
            )
        # shadows and reflections cost several times the frame on software GL (visual only)
        model.light_castshadow[:] = 0
        model.mat_reflectance[:] = 0.0
        with handle.lock():
            cam = handle.cam
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = int(self.plant.scene.root_body_id)
            cam.distance, cam.azimuth, cam.elevation = 3.6, 150.0, -12.0
            handle.opt.flags[mujoco.mjtVisFlag.mjVIS_PERTFORCE] = 1
        self.handle = handle
        self.perturb = handle.perturb
        self._text_worker = _TextWorker(handle)

    def run(self) -> int:
        """Open the viewer and run until the duration ends or the window closes; returns the exit code.

        With ``duration_s``: 0 if the run recovered (the runner's verdict), 1 if not (a window closed
        early stops the run early, which is not a recovery). Without: 0 when the window is closed.
        """
        from surena_sim.runner import simulate, summarize

        self._open()
        length = self.duration_s if self.duration_s is not None else max(SESSION_S, self.scenario.duration)
        run_scenario = dataclasses.replace(self.scenario, duration=float(length))
        try:
            while True:
                self.stop_requested = None
                self._pushes, self.applied = [], []
                self.status = LiveStatus()
                self.controller = self._rebuild_controller()
                rec = simulate(run_scenario, self.controller, PacedPlant(self.plant, self))
                reason = self.stop_requested
                if reason == "reset":
                    _LOG.info("reset")
                    continue
                all_pushes = (*run_scenario.pushes, *(kp.push for kp in self.applied))
                judged = dataclasses.replace(run_scenario, pushes=tuple(sorted(all_pushes, key=_start)))
                if reason is not None:  # the window closed: what ran is judged as stopped early
                    rec.plant_failure = None
                    rec.stopped_early = rec.stopped_early or "viewer closed"
                self.summary = summarize(judged, self.scenario.controller.name, self.plant.name, rec)
                self._print_verdict()
                if reason is not None:
                    return 1 if self.duration_s is not None else 0
                if self.duration_s is not None:
                    return 0 if self.summary["recovered"] else 1
                if not self._wait_after_run():
                    return 0
        finally:
            self.close()

    def _rebuild_controller(self) -> Any:
        """Return a fresh controller for each run after the first (``run`` builds one per run too)."""
        if self.frames_drawn == 0:
            return self.controller
        from surena_sim.controller import build_controller

        sc = self.scenario
        return build_controller(sc.controller.name, sc.controller.params, self.plant.robot)

    def _wait_after_run(self) -> bool:
        """Show the verdict until Backspace (returns True: run again) or the window closes (False)."""
        s = self.summary or {}
        self.status.balance = "RECOVERED" if s.get("recovered") else f"ENDED: {s.get('failure')}"
        self.status.balance += " (Backspace: reset)"
        while True:
            self.on_tick(None, None, None)
            if self.stop_requested == "closed":
                return False
            try:
                key = self._keys.get(timeout=1.0 / FRAME_RATE_HZ)
            except queue.Empty:
                continue
            if key == KEY_BACKSPACE:
                return True

    def _print_verdict(self) -> None:
        s = self.summary or {}
        verdict = "recovered" if s.get("recovered") else f"NOT recovered: {s.get('failure')}"
        rtf = s.get("real_time_factor")
        pushes = len(self.applied)
        impulse = ", ".join(f"{x:.2f}" for x in s.get("push_impulse_Ns") or (0.0, 0.0, 0.0))
        print(
            f"{s.get('scenario')} / {s.get('controller')} in the viewer: {verdict} "
            f"({s.get('sim_time_s', 0.0):.2f} s simulated, {rtf or 0.0:.2f}x real time, "
            f"{pushes} key push{'es' if pushes != 1 else ''}, push impulse ({impulse}) N s, "
            f"{self.frames_drawn} frames)",
            flush=True,
        )

    def close(self) -> None:
        """Close the viewer window (idempotent)."""
        handle, self.handle = self.handle, None
        if handle is not None:
            self._text_worker.stop()
            handle.close()
            # the viewer's window thread must finish tearing the window down before the process exits
            # (exiting under it crashes in glXSwapBuffers); launch_passive does not return the thread
            for thread in threading.enumerate():
                if thread is not threading.current_thread() and "_launch_internal" in thread.name:
                    thread.join(timeout=10.0)


def _start(push: Push) -> float:
    return push.start


def view(
    scenario: Scenario | str | Path,
    *,
    controller: str | None = None,
    overrides: Sequence[str] = (),
    seed: int | None = None,
    duration_s: float | None = None,
) -> int:
    """Open the interactive viewer on a scenario; returns the exit code (see :meth:`ViewerSession.run`).

    Raises:
        SurenaError: bad input (scenario, controller, plant) or no display, before a window opens.

    """
    from surena_sim.runner import resolve_scenario

    sc = resolve_scenario(scenario, controller, overrides, seed)
    session = ViewerSession(sc, duration_s=duration_s)
    check_display()
    return session.run()
