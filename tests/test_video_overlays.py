"""The video's overlays: marker discs, support outline, push arrow, and the side panel (strip chart, map).

Geometry is checked on the scene geoms MuJoCo builds; the panel is checked against an independent
projection of the trace and by the pixels it draws.
"""

import mujoco
import numpy as np
import pytest

from surena_sim.output import strip_chart as sc_mod
from surena_sim.output.strip_chart import SidePanelRenderer, StripChart, moving_mean, push_direction
from surena_sim.output.video import (
    MARKER_RADII_M,
    PUSH_ARROW_M_PER_N,
    FrameOverlay,
    draw_overlay,
)
from surena_sim.scenario import Push
from surena_sim.support import SupportPolygon


def _scene() -> mujoco.MjvScene:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    return mujoco.MjvScene(model, 500)


def _overlay(push=(0.0, 0.0, 0.0), verts=((0.0, 0.0),), cp=(0.0, 0.0), cmp=(0.0, 0.0)) -> FrameOverlay:
    return FrameOverlay(
        time_s=1.0,
        com_in_world=np.array([0.01, 0.0, 0.85]),
        cp_in_world=np.array(cp),
        cop_in_world=np.array([0.0, 0.0]),
        cmp_in_world=np.array(cmp),
        support_vertices_in_world=np.array(verts, dtype=float),
        support_height_m=0.1,
        push_force_in_world=np.array(push, dtype=float),
    )


def _geoms(scene, geom_type):
    return [scene.geoms[i] for i in range(scene.ngeom) if scene.geoms[i].type == geom_type]


def test_coincident_points_are_stacked_discs_of_decreasing_size() -> None:
    scene = _scene()
    draw_overlay(scene, _overlay())
    discs = _geoms(scene, mujoco.mjtGeom.mjGEOM_CYLINDER)
    z_by_radius = {round(float(g.size[0]), 4): float(g.pos[2]) for g in discs}
    # CoP, CMP, CP discs (and the small CoM disc): distinct radii, stacked upwards smallest on top
    z = [z_by_radius[round(MARKER_RADII_M[key], 4)] for key in ("cop", "cmp", "cp")]
    assert MARKER_RADII_M["cop"] > MARKER_RADII_M["cmp"] > MARKER_RADII_M["cp"]
    assert z[0] < z[1] < z[2]
    assert all(0.1 < float(g.pos[2]) < 0.13 for g in discs)  # just above the support surface
    assert len({tuple(np.round(g.rgba[:3], 2)) for g in discs}) == 4  # blue, green, red, white


def test_a_point_support_is_drawn_as_a_ring_around_it() -> None:
    scene = _scene()
    draw_overlay(scene, _overlay(verts=((0.3, -0.1),)))
    capsules = _geoms(scene, mujoco.mjtGeom.mjGEOM_CAPSULE)
    yellow = [g for g in capsules if g.rgba[0] > 0.9 and g.rgba[1] > 0.8 and g.rgba[2] < 0.1]
    assert len(yellow) == 16
    distances = [np.hypot(g.pos[0] - 0.3, g.pos[1] + 0.1) for g in yellow]
    assert min(distances) > 0.06  # a ring around the point, outside the CoP disc
    assert max(distances) < 0.08


def test_the_push_arrow_scales_with_the_force_and_ends_at_the_com() -> None:
    lengths = []
    for magnitude in (100.0, 300.0):
        scene = _scene()
        draw_overlay(scene, _overlay(push=(magnitude * 0.6, magnitude * 0.8, 0.0)))
        [arrow] = _geoms(scene, mujoco.mjtGeom.mjGEOM_ARROW)
        lengths.append(float(arrow.size[2]))
        # mjv_connector puts the arrow's base at the tail; its axis points along the force
        axis = np.asarray(arrow.mat).reshape(3, 3)[:, 2]
        assert axis == pytest.approx([0.6, 0.8, 0.0], abs=1e-6)
        tip = np.asarray(arrow.pos) + axis * arrow.size[2]
        assert tip == pytest.approx([0.01, 0.0, 0.85], abs=1e-6)
    assert lengths == pytest.approx([100.0 * PUSH_ARROW_M_PER_N, 300.0 * PUSH_ARROW_M_PER_N])


def test_no_arrow_without_a_push() -> None:
    scene = _scene()
    draw_overlay(scene, _overlay())
    assert not _geoms(scene, mujoco.mjtGeom.mjGEOM_ARROW)


def test_moving_mean_against_a_plain_loop() -> None:
    rng = np.random.default_rng(3)
    v = rng.normal(size=40)
    v[[5, 6, 20]] = np.nan
    for w in (1, 3, 4, 7):
        got = moving_mean(v, w)
        for i in range(v.size):
            lo = i - w // 2  # np.convolve "same" alignment
            window = v[max(0, lo) : max(0, lo + w)]
            window = window[np.isfinite(window)]
            want = window.mean() if window.size else np.nan
            if w == 1:
                want = v[i]
            assert got[i] == pytest.approx(want, nan_ok=True)


def _trace(n=2000, dt=0.001):
    t = (np.arange(n) + 1) * dt
    trace = {"time_s": t}
    # a CP that runs out along +y and back, the CMP out further, the CoP stays at the centre
    bump = np.exp(-(((t - 1.2) / 0.2) ** 2))
    for key, amp in (("cp", 0.03), ("cop", 0.0), ("cmp", 0.06)):
        trace[f"{key}_x_m"] = np.full(n, 0.5)
        trace[f"{key}_y_m"] = 0.2 + amp * bump
    return trace


def test_the_chart_projects_each_point_on_the_push_direction_from_the_support_centre() -> None:
    trace = _trace()
    square = SupportPolygon(np.array([[0.45, 0.15], [0.55, 0.15], [0.55, 0.25], [0.45, 0.25]]), 0.0)
    pushes = [Push(start=1.0, duration=0.05, force=(0.0, 120.0, 0.0))]
    chart = StripChart.from_run(trace, [square], np.zeros(trace["time_s"].size, int), pushes, 2.0)
    assert push_direction(pushes) == pytest.approx([0.0, 1.0])
    assert chart.direction_deg == pytest.approx(90.0)
    assert np.nanmax(chart.series_m["cp"]) == pytest.approx(0.03, abs=1e-4)  # unsmoothed
    assert np.nanmax(chart.series_m["cmp"]) == pytest.approx(0.06, abs=2e-4)  # 25 ms mean of a smooth bump
    assert np.allclose(chart.series_m["cop"], 0.0)
    assert chart.support_lo_m == pytest.approx(np.full(2000, -0.05))
    assert chart.support_hi_m == pytest.approx(np.full(2000, 0.05))
    assert chart.push_windows_s == ((1.0, 1.05),)
    oblique = StripChart.from_run(
        trace, [square], np.zeros(2000, int), [Push(0.5, 0.1, (3.0, 4.0, 0.0))], 2.0
    )
    assert np.nanmax(oblique.series_m["cp"]) == pytest.approx(0.8 * 0.03, abs=1e-4)
    assert oblique.support_hi_m[0] == pytest.approx(0.05 * 0.6 + 0.05 * 0.8)  # the square's corner


def test_the_panel_draws_the_cmp_above_the_support_band_and_on_the_map() -> None:
    trace = _trace()
    square = SupportPolygon(np.array([[0.49, 0.19], [0.51, 0.19], [0.51, 0.21], [0.49, 0.21]]), 0.0)
    chart = StripChart.from_run(
        trace, [square], np.zeros(2000, int), [Push(1.0, 0.05, (0.0, 120.0, 0.0))], 2.0
    )
    panel = SidePanelRenderer(chart, 240, 480)
    overlay = _overlay(verts=square.vertices_in_world, cp=(0.5, 0.23), cmp=(0.5, 0.26))
    overlay = FrameOverlay(**{**overlay.__dict__, "cop_in_world": np.array([0.5, 0.2])})
    image = panel.render(1.2, overlay).astype(int)
    assert image.shape == (480, 240, 3)
    green = (image[:, :, 1] > 180) & (image[:, :, 0] < 80) & (image[:, :, 2] < 110)
    x0, y0, x1, y1 = panel._box
    chart_green = np.argwhere(green[y0:y1, x0:x1])
    zero_row = float(panel._y(0.0)) - y0
    # the CMP line (0.06 m out at t = 1.2 s) is drawn well above the zero line, i.e. out of the support
    assert chart_green.size and chart_green[:, 0].min() < zero_row - 0.4 * (y1 - y0) / 2
    mx0, my0, mx1, my1 = panel._map
    map_green = np.argwhere(green[my0:my1, mx0:mx1])
    centre_row = (my1 - my0) / 2
    # on the map (+y up) the CMP dot sits 6 cm above the support centre, beyond the CP dot
    rows = map_green[:, 0]
    scale = (mx1 - mx0) / (2 * panel._map_half)
    assert np.median(rows) == pytest.approx(centre_row - 0.06 * scale, abs=4)
    red = (image[:, :, 0] > 200) & (image[:, :, 1] < 60) & (image[:, :, 2] < 60)
    map_red = np.argwhere(red[my0:my1, mx0:mx1])
    assert np.median(map_red[:, 0]) == pytest.approx(centre_row - 0.03 * scale, abs=4)
    assert sc_mod.MAP_MIN_HALF_WIDTH_M <= panel._map_half
