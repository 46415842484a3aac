"""A near-level stance sole keeps its footprint as support even when MuJoCo reports only some corners."""

import mujoco
import numpy as np

from surena_sim.contacts import SupportTracker
from surena_sim.scene import build_scene


def _pitched_foot_support(terrain: str, pitch_rad: float):
    scene = build_scene(terrain, "left")
    data = scene.make_data()
    data.qpos[scene.model.joint("left_ankle_pitch").qposadr[0]] += pitch_rad
    mujoco.mj_forward(scene.model, data)
    tracker = SupportTracker(scene)
    sole = scene.sole_geom_ids["left"]
    return tracker.support_polygon(data), len(tracker.contact_points_in_world(data, sole))


def test_heel_unloading_does_not_collapse_the_floor_footprint():
    poly, n_contacts = _pitched_foot_support("floor", 0.006)
    assert n_contacts < 4  # MuJoCo reports only the toe corners: the heel lifted
    lo, hi = poly.bounds()
    np.testing.assert_allclose(hi - lo, [0.25, 0.15], atol=2e-3)


def test_heel_unloading_does_not_collapse_the_beam_strip():
    poly, _ = _pitched_foot_support("lumber", 0.006)
    lo, hi = poly.bounds()
    assert hi[0] - lo[0] > 0.24
    assert hi[1] - lo[1] <= 0.02 + 1e-9
