"""``video.mp4``: off-screen rendering of the saved states, with balance overlays.

Works with no display, no GPU and no system ffmpeg: MuJoCo renders through EGL (``MUJOCO_GL=egl`` unless the
user chose another backend; it must be set before ``mujoco`` is first imported, which
:func:`configure_headless_gl` does when called early), and mediapy encodes through the ffmpeg binary that
``imageio-ffmpeg`` ships.

Each frame renders one saved ``qpos`` (the runner saves them at the frame times, not every tick) seen by a
free camera that follows the CoM from the front-left. Drawn into the scene: CP (red), CoP (blue), CMP (green)
and the CoM's ground projection (white) as small spheres just above the support, the support polygon outline
(yellow), and an arrow (magenta) for the push while it acts. A caption gives scenario, controller, time and
the push; inside the slow-motion window it also says so. Shadows and reflections are off (they cost ~5x on
software GL).
"""

from __future__ import annotations

import itertools
import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.errors import SurenaError
from surena_sim.output.atomic import atomic_path
from surena_sim.output.strip_chart import SidePanelRenderer, StripChart

_LOG = logging.getLogger(__name__)

MARKER_COLORS = {
    "cp": (0.95, 0.1, 0.1, 1.0),
    "cop": (0.1, 0.35, 1.0, 1.0),
    "cmp": (0.1, 0.85, 0.2, 1.0),
    "com": (1.0, 1.0, 1.0, 1.0),
}
SUPPORT_COLOR = (1.0, 0.85, 0.0, 1.0)
PUSH_COLOR = (0.95, 0.0, 0.95, 1.0)
MARKER_RADII_M = {"cop": 0.065, "cmp": 0.045, "cp": 0.027}
"""Radii of the flat discs marking the CoP, CMP and CP, in [m]: stacked smallest on top, so coincident
points read as a bull's-eye (blue, green, red) and each one shows when it moves off the others. At the
video's default framing (3.6 m away, 480 px for ~3 m) the CoP disc is ~21 px wide, the CP disc ~9 px."""
MARKER_THICKNESS_M = 0.002
"""Half-height of each marker disc, in [m] (the discs are stacked this far apart above the support)."""
COM_LINE_WIDTH_M = 0.006
"""Radius of the white plumb line from the CoM down to its ground projection, in [m]."""
SUPPORT_LINE_WIDTH_M = 0.009
"""Radius of the support-polygon outline, in [m] (a point support is drawn as a ring of this width)."""
POINT_SUPPORT_RING_M = 0.075
"""Radius of the ring around a point support (the rock), in [m], so that it shows around the foot."""
MARKER_RADIUS_M = MARKER_RADII_M["cop"]
"""The largest marker radius, in [m] (kept for callers of the single-radius version)."""
FOOT_ALPHA = 0.35
"""Opacity of the feet in the video, so that the CoP and CP markers under them show."""
PUSH_ARROW_M_PER_N = 1.0 / 400.0
"""Length of the push arrow per newton, in [m/N] (0.25 m for 100 N): the arrow scales with the force."""
PUSH_ARROW_WIDTH_M = 0.025
"""Radius of the push arrow's shaft, in [m]."""
CHART_WIDTH_FRACTION = 0.375
"""Share of the frame width given to the strip chart beside the robot (240 of 640 px)."""


def configure_headless_gl() -> str:
    """Choose EGL for MuJoCo's off-screen rendering unless ``MUJOCO_GL`` is set; returns the backend."""
    backend = os.environ.setdefault("MUJOCO_GL", "egl")
    if backend == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    return backend


@dataclass(frozen=True)
class FrameOverlay:
    """What is drawn over one frame (world frame, metres).

    Attributes:
        time_s: simulated time of the frame, in [s].
        com_in_world: CoM, shape ``(3,)``.
        cp_in_world, cop_in_world, cmp_in_world: shape ``(2,)`` each.
        support_vertices_in_world: support polygon, shape ``(K, 2)``.
        support_height_m: height of the support surface, in [m].
        push_force_in_world: push acting at that time, shape ``(3,)`` in [N] (zero when none).
        slow_motion: playback slow-down factor at that frame (1 = real time).

    """

    time_s: float
    com_in_world: np.ndarray
    cp_in_world: np.ndarray
    cop_in_world: np.ndarray
    cmp_in_world: np.ndarray
    support_vertices_in_world: np.ndarray
    support_height_m: float
    push_force_in_world: np.ndarray
    slow_motion: float = 1.0


def _add_geom(
    scene: Any,
    mujoco: Any,
    geom_type: int,
    size: Sequence[float],
    pos: Sequence[float],
    rgba: Sequence[float],
) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        geom_type,
        np.asarray(size, dtype=float),
        np.asarray(pos, dtype=float),
        np.eye(3).ravel(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _add_connector(
    scene: Any, mujoco: Any, geom_type: int, width: float, a: np.ndarray, b: np.ndarray, rgba: Sequence[float]
) -> None:
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(b - a) < 1e-6:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom, geom_type, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.asarray(rgba, np.float32)
    )
    mujoco.mjv_connector(geom, geom_type, width, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    scene.ngeom += 1


def foot_geom_ids(model: Any, mujoco: Any, robot: Any = None) -> frozenset[int]:
    """Ids of the geoms of the robot's two foot bodies (drawn faded over the markers; default surena3)."""
    if robot is None:
        from surena_sim.robot import default_robot

        robot = default_robot()
    feet = set()
    for leg in robot.legs:
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, leg.foot_body)
        if body >= 0:
            feet.add(body)
    return frozenset(int(g) for g in range(model.ngeom) if int(model.geom_bodyid[g]) in feet)


def _fade_geoms(scene: Any, mujoco: Any, geom_ids: frozenset[int]) -> None:
    if not geom_ids:
        return
    geom_obj = int(mujoco.mjtObj.mjOBJ_GEOM)
    for k in range(scene.ngeom):
        geom = scene.geoms[k]
        if geom.objtype == geom_obj and geom.objid in geom_ids:
            geom.rgba[3] = FOOT_ALPHA


def _ring(
    scene: Any, mujoco: Any, centre: np.ndarray, radius: float, width: float, rgba: Sequence[float]
) -> None:
    """Add a horizontal ring of capsules around ``centre`` (shape ``(3,)``) to the scene."""
    angles = np.linspace(0.0, 2.0 * np.pi, 17)
    points = centre + radius * np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    for a, b in itertools.pairwise(points):
        _add_connector(scene, mujoco, capsule, width, a, b, rgba)


def draw_overlay(scene: Any, overlay: FrameOverlay) -> None:
    """Append the overlay geoms to an updated ``mjvScene`` (after ``update_scene``).

    The support outline (yellow capsules; a ring around a point support), the CoP, CMP and CP as flat
    discs of decreasing size stacked on the support (see :data:`MARKER_RADII_M`), a white plumb line from
    the CoM down to the support height with a small disc at its foot, and the push arrow (magenta, its
    length :data:`PUSH_ARROW_M_PER_N` per newton, its tip at the CoM) while a push acts.
    """
    import mujoco

    h = float(overlay.support_height_m)
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
    verts = np.asarray(overlay.support_vertices_in_world, dtype=float)
    zs = h + 0.004
    if len(verts) == 1:
        _ring(
            scene,
            mujoco,
            np.array([verts[0][0], verts[0][1], zs]),
            POINT_SUPPORT_RING_M,
            0.006,
            SUPPORT_COLOR,
        )
        _add_geom(
            scene, mujoco, mujoco.mjtGeom.mjGEOM_SPHERE, (0.012, 0, 0), (*verts[0][:2], zs), SUPPORT_COLOR
        )
    elif len(verts) >= 2:
        pairs = (
            [(verts[0], verts[1])]
            if len(verts) == 2
            else list(zip(verts, np.roll(verts, -1, axis=0), strict=True))
        )
        for a, b in pairs:
            _add_connector(
                scene,
                mujoco,
                capsule,
                SUPPORT_LINE_WIDTH_M,
                np.array([a[0], a[1], zs]),
                np.array([b[0], b[1], zs]),
                SUPPORT_COLOR,
            )
    for k, key in enumerate(("cop", "cmp", "cp")):
        point = {"cop": overlay.cop_in_world, "cmp": overlay.cmp_in_world, "cp": overlay.cp_in_world}[key]
        point = np.asarray(point, dtype=float)
        if point.shape[0] >= 2 and np.all(np.isfinite(point[:2])):
            z = h + 0.006 + 2.0 * MARKER_THICKNESS_M * (k + 0.5)
            size = (MARKER_RADII_M[key], MARKER_THICKNESS_M, 0.0)
            _add_geom(scene, mujoco, cylinder, size, (point[0], point[1], z), MARKER_COLORS[key])
    com = np.asarray(overlay.com_in_world, dtype=float)
    if np.all(np.isfinite(com)):
        foot = np.array([com[0], com[1], h + 0.006])
        _add_connector(scene, mujoco, capsule, COM_LINE_WIDTH_M, foot, com, MARKER_COLORS["com"])
        _add_geom(
            scene,
            mujoco,
            cylinder,
            (0.016, 0.001, 0.0),
            foot + np.array([0.0, 0.0, 0.014]),
            MARKER_COLORS["com"],
        )
    force = np.asarray(overlay.push_force_in_world, dtype=float)
    magnitude = float(np.linalg.norm(force))
    if magnitude > 1e-6 and np.all(np.isfinite(com)):
        length = magnitude * PUSH_ARROW_M_PER_N
        tail = com - force / magnitude * length
        _add_connector(scene, mujoco, mujoco.mjtGeom.mjGEOM_ARROW, PUSH_ARROW_WIDTH_M, tail, com, PUSH_COLOR)


def _caption_drawer(width: int) -> Callable[..., np.ndarray]:
    from PIL import Image, ImageDraw, ImageFont

    size = max(12, width // 40)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()

    def draw(frame: np.ndarray, text: str, box_width: int | None = None) -> np.ndarray:
        image = Image.fromarray(frame)
        pen = ImageDraw.Draw(image)
        lines = text.split("\n")
        box_h = (size + 4) * len(lines) + 6
        pen.rectangle((0, 0, box_width or image.width, box_h), fill=(0, 0, 0))
        for k, line in enumerate(lines):
            pen.text((6, 3 + k * (size + 4)), line, fill=(255, 255, 255), font=font)
        return np.asarray(image)

    return draw


def render_video(
    path: str | Path,
    model: Any,
    qpos_frames: Sequence[np.ndarray],
    overlays: Sequence[FrameOverlay],
    *,
    width: int = 640,
    height: int = 480,
    fps: int = 30,
    title: str = "",
    camera_distance_m: float = 3.6,
    camera_azimuth_deg: float = 150.0,
    camera_elevation_deg: float = -20.0,
    chart: StripChart | None = None,
    robot: Any = None,
) -> Path:
    """Render states to an MP4 file, written atomically.

    Args:
        path: output ``.mp4``.
        model: the ``mujoco.MjModel`` the states belong to.
        qpos_frames: one ``qpos`` (shape ``(nq,)``) per frame.
        overlays: one :class:`FrameOverlay` per frame.
        width: frame width, in pixels.
        height: frame height, in pixels.
        fps: playback rate of the file.
        title: first caption line (scenario and controller).
        camera_distance_m: distance of the following camera from the CoM, in [m].
        camera_azimuth_deg: its azimuth, in [deg] (180 looks along +x, i.e. from in front of a robot
            facing +x; 150 is from its front-left).
        camera_elevation_deg: its elevation, in [deg] (negative looks down).
        chart: a strip chart drawn beside the robot (the right :data:`CHART_WIDTH_FRACTION` of the frame;
            the robot's view keeps the full height, so its size in the frame is the same); ``None``: none.
        robot: the :class:`~surena_sim.robots.description.RobotDescription` whose feet are drawn faded
            (default surena3).

    Returns:
        The path written.

    """
    configure_headless_gl()
    import mediapy
    import mujoco

    from surena_sim.media import configure_mediapy

    if len(qpos_frames) != len(overlays):
        raise ValueError(f"{len(qpos_frames)} frames but {len(overlays)} overlays")
    configure_mediapy(mediapy)
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    data = mujoco.MjData(model)
    chart_w = round(width * CHART_WIDTH_FRACTION) if chart is not None else 0
    view_w = width - chart_w
    charts = SidePanelRenderer(chart, chart_w, height) if chart is not None else None
    faded_geoms = foot_geom_ids(model, mujoco, robot)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance = camera_distance_m
    camera.azimuth = camera_azimuth_deg
    camera.elevation = camera_elevation_deg
    option = mujoco.MjvOption()
    caption = _caption_drawer(width)
    target = Path(path)
    lookat = None
    try:
        renderer_cm = mujoco.Renderer(model, height=height, width=view_w)
    except Exception as exc:
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise SurenaError(
            f"cannot render the video with MUJOCO_GL={backend} (off-screen needs MUJOCO_GL=egl or osmesa set"
            f" before mujoco is first imported): {type(exc).__name__}: {exc}"
        ) from exc
    with renderer_cm as renderer, atomic_path(target) as tmp:
        with mediapy.VideoWriter(tmp, shape=(height, width), fps=fps) as writer:
            for qpos, overlay in zip(qpos_frames, overlays, strict=True):
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                com = np.asarray(overlay.com_in_world, dtype=float)
                if not np.all(np.isfinite(com)):
                    com = data.subtree_com[1].copy()
                goal = np.array([com[0], com[1], com[2]])
                lookat = goal if lookat is None else lookat + 0.3 * (goal - lookat)
                camera.lookat[:] = lookat
                renderer.update_scene(data, camera=camera, scene_option=option)
                scene = renderer.scene
                scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
                _fade_geoms(scene, mujoco, faded_geoms)
                draw_overlay(scene, overlay)
                frame = renderer.render()
                if charts is not None:
                    frame = np.concatenate([frame, charts.render(overlay.time_s, overlay)], axis=1)
                force = overlay.push_force_in_world
                line2 = f"t = {overlay.time_s:6.3f} s"
                if np.linalg.norm(force) > 1e-6:
                    line2 += f"   PUSH ({force[0]:.0f}, {force[1]:.0f}, {force[2]:.0f}) N"
                if overlay.slow_motion > 1.0:
                    line2 += f"   slow motion x{overlay.slow_motion:g}"
                if charts is None:
                    line2 += "\nCP red  CoP blue  CMP green  CoM white  support yellow"
                writer.add_image(caption(frame, f"{title}\n{line2}", view_w))
    return target


def render_run_video(
    path: str | Path,
    scenario: Any,
    summary: dict[str, Any],
    trace: dict[str, np.ndarray],
    recording: Any,
    plant: Any,
) -> Path | None:
    """Render a run's saved frames (``recording.frames``) with the plant's model; ``None`` without frames."""
    model = getattr(plant, "model", None)
    if model is None:
        model = getattr(getattr(plant, "scene", None), "model", None)
    if model is None:
        from surena_sim.robots.selection import robot_for
        from surena_sim.scene import build_scene

        model = build_scene(
            scenario.terrain.kind,
            scenario.stance.support,
            scenario.terrain.friction,
            scenario.sim.timestep,
            robot=robot_for(scenario),
        ).model
    if not recording.frames:
        _LOG.warning("no states were saved for the video (the plant gave no qpos): no video")
        return None
    windows = [(p.start, p.start + scenario.video.slow_window) for p in scenario.pushes]
    overlays = []
    qpos_frames = []
    for row, qpos in recording.frames:
        t = float(trace["time_s"][row])
        poly = recording.supports[int(recording.support_index[row])]
        slow = scenario.video.slow_motion if any(a <= t < b for a, b in windows) else 1.0
        overlays.append(
            FrameOverlay(
                time_s=t,
                com_in_world=np.array([trace[f"com_{a}_m"][row] for a in "xyz"]),
                cp_in_world=np.array([trace["cp_x_m"][row], trace["cp_y_m"][row]]),
                cop_in_world=np.array([trace["cop_x_m"][row], trace["cop_y_m"][row]]),
                cmp_in_world=np.array([trace["cmp_x_m"][row], trace["cmp_y_m"][row]]),
                support_vertices_in_world=poly.vertices_in_world,
                support_height_m=float(poly.height_m),
                push_force_in_world=np.array([trace[f"push_{a}_N"][row] for a in "xyz"]),
                slow_motion=slow,
            )
        )
        qpos_frames.append(qpos)
    title = (
        f"{scenario.name} | {summary.get('controller')} | {scenario.terrain.kind}, {scenario.stance.support}"
    )
    chart = StripChart.from_run(
        trace, recording.supports, recording.support_index, scenario.pushes, scenario.duration
    )
    return render_video(
        path,
        model,
        qpos_frames,
        overlays,
        width=scenario.video.width,
        height=scenario.video.height,
        fps=scenario.video.fps,
        title=title,
        chart=chart,
        robot=getattr(getattr(plant, "scene", None), "robot", None),
    )
