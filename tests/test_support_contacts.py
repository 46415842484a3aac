"""Support polygons from the contact geometry, for each terrain, and their geometric fallback."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from surena_sim.contacts import SupportTracker, clip_polygon_to_box, small_convex_hull
from surena_sim.scene import build_scene, nominal_support_polygon
from surena_sim.support import convex_hull


def _sole_xy(scene, data, side):
    return data.site_xpos[scene.sole_site_ids[side]][:2].copy()


def test_floor_both_feet_spans_both_soles():
    scene = build_scene("floor", "both")
    data = scene.make_data()
    poly = SupportTracker(scene).support_polygon(data)
    lo, hi = poly.bounds()
    yl, yr = _sole_xy(scene, data, "left")[1], _sole_xy(scene, data, "right")[1]
    assert poly.kind == "area" and len(poly.vertices_in_world) == 4
    np.testing.assert_allclose(lo, [-0.125, yr - 0.075], atol=1e-6)
    np.testing.assert_allclose(hi, [0.125, yl + 0.075], atol=1e-6)
    assert poly.height_m == 0.0


@pytest.mark.parametrize("side", ["left", "right"])
def test_floor_one_foot_is_the_sole(side):
    poly = nominal_support_polygon("floor", side)
    lo, hi = poly.bounds()
    np.testing.assert_allclose(hi - lo, [0.25, 0.15], atol=1e-6)
    y = 0.09 if side == "left" else -0.09
    np.testing.assert_allclose(poly.center_in_world, [0.0, y], atol=1e-3)


@pytest.mark.parametrize("side", ["left", "right"])
def test_lumber_is_a_strip_along_the_beam(side):
    scene = build_scene("lumber", side)
    poly = SupportTracker(scene).support_polygon(scene.make_data())
    lo, hi = poly.bounds()
    beam = scene.model.geom(scene.support_geom_id)
    assert hi[1] - lo[1] <= 2 * beam.size[1] + 1e-9 <= 0.02 + 1e-9
    assert hi[0] - lo[0] == pytest.approx(0.25, abs=1e-6)  # the sole's length lies on the beam
    assert poly.height_m == pytest.approx(beam.pos[2] + beam.size[2])


@pytest.mark.parametrize("side", ["left", "right"])
def test_rock_is_a_point_under_the_sole_that_moves_when_the_foot_rolls(side):
    scene = build_scene("rock", side)
    tracker = SupportTracker(scene)
    data = scene.make_data()
    poly = tracker.support_polygon(data)
    rock = scene.model.geom(scene.support_geom_id)
    assert poly.kind == "point"
    np.testing.assert_allclose(poly.vertices_in_world[0], rock.pos[:2], atol=1e-6)
    # MuJoCo's own contact point agrees (it sits half a penetration depth off the sole plane)
    assert data.ncon == 1
    np.testing.assert_allclose(data.contact.pos[0][:2], poly.vertices_in_world[0], atol=1e-4)

    # roll the foot: pitch the ankle by 0.1 rad, keep the sole touching the sphere
    theta = 0.1
    data.qpos[scene.model.joint(f"{side}_ankle_pitch").qposadr[0]] += theta
    mujoco.mj_forward(scene.model, data)
    moved = tracker.support_polygon(data).vertices_in_world[0]
    # independent: the sphere point whose normal is the sole's normal, r * sin(theta) along x
    z = data.geom_xmat[scene.sole_geom_ids[side]].reshape(3, 3)[:, 2]
    expected = rock.pos[:2] + rock.size[0] * z[:2]
    np.testing.assert_allclose(moved, expected, atol=1e-9)
    tilt = np.arccos(z[2])
    assert tilt > 0.09
    assert np.linalg.norm(moved - rock.pos[:2]) == pytest.approx(rock.size[0] * np.sin(tilt), rel=1e-6)
    if data.ncon == 1:  # the rolled sole still touches the sphere: MuJoCo's contact point moved with it
        np.testing.assert_allclose(data.contact.pos[0][:2], moved, atol=2e-4)


def test_fallback_when_mujoco_reports_no_contact():
    scene = build_scene("floor", "right")
    tracker = SupportTracker(scene)
    data = scene.make_data()
    with_contacts = tracker.support_polygon(data)
    data.qpos[2] += 0.003  # sole 1-2 mm above the floor: no contact, within the fallback gap
    mujoco.mj_forward(scene.model, data)
    assert data.ncon == 0
    fallback = SupportTracker(scene).support_polygon(data)
    np.testing.assert_allclose(fallback.vertices_in_world, with_contacts.vertices_in_world, atol=2e-4)
    # lumber fallback: the clipped strip
    scene = build_scene("lumber", "left")
    data = scene.make_data()
    data.qpos[2] += 0.003
    mujoco.mj_forward(scene.model, data)
    assert data.ncon == 0
    lo, hi = SupportTracker(scene).support_polygon(data).bounds()
    np.testing.assert_allclose(hi - lo, [0.25, 0.02], atol=1e-6)


def test_tracker_follows_a_tilted_foot_on_the_floor():
    """A foot rolled onto its outer edge supports on that edge only (contacts, not the nominal corners)."""
    scene = build_scene("floor", "left")
    data = scene.make_data()
    data.qpos[scene.model.joint("left_ankle_roll").qposadr[0]] += 0.05
    mujoco.mj_forward(scene.model, data)
    poly = SupportTracker(scene).support_polygon(data)
    assert poly.kind in ("line", "area")
    lo, hi = poly.bounds()
    assert hi[1] - lo[1] < 0.15 - 1e-3


def test_small_convex_hull_equals_the_reference_hull():
    rng = np.random.default_rng(0)
    for i in range(300):
        pts = rng.normal(size=(int(rng.integers(1, 12)), 2))
        if i % 3 == 0:
            pts[:, 1] = 0.5 * pts[:, 0] + 1.0  # collinear
        if i % 5 == 0:
            pts = np.round(pts, 1)  # duplicates
        np.testing.assert_allclose(small_convex_hull(pts), convex_hull(pts))


def test_clip_polygon_to_box():
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    clipped = clip_polygon_to_box(square, -0.5, 2.0, -0.01, 0.01)
    lo, hi = clipped.min(axis=0), clipped.max(axis=0)
    np.testing.assert_allclose([lo, hi], [[-0.5, -0.01], [1.0, 0.01]])
    assert len(clip_polygon_to_box(square, 2.0, 3.0, 0.0, 1.0)) == 0
    # a rotated square clipped to a thin strip: width of the overlap on y = 0
    c, s = np.cos(0.3), np.sin(0.3)
    rot = square @ np.array([[c, s], [-s, c]])
    strip = clip_polygon_to_box(rot, -5, 5, -1e-3, 1e-3)
    half_chord = 1.0 / c  # the rotated square's chord along x through its centre
    assert strip[:, 0].max() == pytest.approx(half_chord, abs=5e-3)


def test_clip_polygon_to_box_matches_a_grid_count_of_the_overlap():
    """Random rotated soles against random boxes: the clipped polygon's area against a point count."""
    rng = np.random.default_rng(4)
    grid = np.stack(np.meshgrid(np.linspace(-0.3, 0.3, 601), np.linspace(-0.3, 0.3, 601)), -1).reshape(-1, 2)
    cell = (0.6 / 600) ** 2
    for _ in range(12):
        a = rng.uniform(0, np.pi)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        half = np.array([0.125, 0.075])
        sole = (np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half) @ R.T + rng.uniform(-0.05, 0.05, 2)
        x_lo, y_lo = rng.uniform(-0.2, 0.0, 2)
        x_hi, y_hi = x_lo + rng.uniform(0.01, 0.3), y_lo + rng.uniform(0.01, 0.3)
        clipped = clip_polygon_to_box(sole, x_lo, x_hi, y_lo, y_hi)
        x, y = clipped[:, 0], clipped[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) if len(clipped) else 0.0
        local = (grid - sole.mean(axis=0)) @ R  # the grid in the sole's frame
        inside = np.all(np.abs(local) <= half, axis=1)
        inside &= (grid[:, 0] >= x_lo) & (grid[:, 0] <= x_hi) & (grid[:, 1] >= y_lo) & (grid[:, 1] <= y_hi)
        assert area == pytest.approx(inside.sum() * cell, abs=2e-4)


@pytest.mark.parametrize(
    ("terrain", "stance"), [("floor", "both"), ("floor", "left"), ("lumber", "right"), ("rock", "left")]
)
def test_update_touching_says_what_points_in_world_says(terrain, stance):
    """The points-free touching update (the estimate's, given a support polygon) against the full one,
    over heights from pressed in to clear of the fallback gap, with the feet shifted and tilted."""
    scene = build_scene(terrain, stance)
    model = scene.model
    data = scene.make_data()
    q0 = data.qpos.copy()
    full, lean = SupportTracker(scene), SupportTracker(scene)
    rng = np.random.default_rng(4)
    seen = set()
    for dz in np.linspace(-0.002, 0.012, 15):
        for _ in range(4):
            data.qpos[:] = q0
            data.qpos[2] += dz
            data.qpos[0:2] += rng.uniform(-0.02, 0.02, 2)
            for joint in ("left_ankle_roll", "right_ankle_pitch", "left_hip_roll"):
                data.qpos[model.joint(joint).qposadr[0]] += rng.uniform(-0.05, 0.05)
            mujoco.mj_forward(model, data)
            full.points_in_world(data)
            want = dict(full.touching)
            assert lean.update_touching(data) == want
            seen.add(tuple(want.values()))
    assert len(seen) > 1  # both touching and lifted soles were compared
