"""Scenes: robot + terrain + stance built in memory; the initial state is a standing robot at rest."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from surena_sim import robot as rb
from surena_sim.errors import ModelError, SurenaError
from surena_sim.paths import models_dir
from surena_sim.scene import SWING_CLEARANCE_M, build_scene, valid_supports

CASES = [
    ("floor", "both"),
    ("floor", "left"),
    ("floor", "right"),
    ("lumber", "left"),
    ("lumber", "right"),
    ("rock", "left"),
    ("rock", "right"),
]


@pytest.mark.parametrize(("terrain", "support"), CASES)
def test_initial_state_stands_at_rest_on_the_support(terrain, support):
    scene = build_scene(terrain, support)
    data = scene.make_data()
    m = scene.model
    # contact forces carry the weight with the holding torques: the robot starts at rest
    assert np.abs(data.qacc).max() < 1e-3
    assert np.all(np.abs(scene.initial_ctrl) <= m.actuator_ctrlrange[:, 1])
    # only the stance soles touch the terrain, and each of them does
    touching = {int(g) for i in range(data.ncon) for g in data.contact[i].geom} - set(scene.terrain_geom_ids)
    assert touching == {scene.sole_geom_ids[s] for s in scene.stance_sides}
    # the weight is carried by the support geom (through its collision geom)
    support_contacts = [
        i for i in range(data.ncon) if scene.support_collision_geom_id in data.contact[i].geom
    ]
    assert len(support_contacts) == data.ncon
    # soles flat, on the support top (within the static penetration, < 3 mm)
    for side in scene.stance_sides:
        sole = data.site_xpos[scene.sole_site_ids[side]]
        assert -3e-3 < sole[2] - scene.support_height_m < 0.0
        z = data.site_xmat[scene.sole_site_ids[side]].reshape(3, 3)[:, 2]
        assert z[2] > 1 - 1e-9
    com = data.subtree_com[scene.root_body_id]
    if support == "both":
        mid = np.mean([data.site_xpos[scene.sole_site_ids[s]][:2] for s in rb.SIDES], axis=0)
        np.testing.assert_allclose(com[:2], mid, atol=1e-3)
    else:
        (side,) = scene.stance_sides
        (swing,) = scene.swing_sides
        sole = data.site_xpos[scene.sole_site_ids[side]]
        np.testing.assert_allclose(com[:2], sole[:2], atol=1e-6)  # CoM above the stance sole centre
        lift = data.site_xpos[scene.sole_site_ids[swing]][2] - sole[2]
        assert SWING_CLEARANCE_M - 0.01 < lift < 0.15
        if terrain != "floor":  # stance sole centre above the beam line / rock apex
            np.testing.assert_allclose(sole[:2], m.geom_pos[scene.support_geom_id][:2], atol=1e-6)
    assert com[2] - scene.support_height_m == pytest.approx(0.75, abs=0.03)


@pytest.mark.parametrize(("terrain", "support"), [("floor", "both"), ("lumber", "right"), ("rock", "left")])
def test_posture_hold_keeps_standing_for_half_a_second(terrain, support):
    scene = build_scene(terrain, support)
    data = scene.make_data()
    target = scene.initial_qpos[7:].copy()
    com0 = data.subtree_com[1].copy()
    for _ in range(500):
        data.ctrl[:] = scene.initial_ctrl + 400.0 * (target - data.qpos[7:]) - 20.0 * data.qvel[6:]
        mujoco.mj_step(scene.model, data)
    assert np.linalg.norm(data.subtree_com[1] - com0) < 1e-3
    assert np.all(np.isfinite(data.qpos))


def test_rock_stance_is_a_real_unstable_equilibrium():
    """Without a balance controller a small nudge grows: the point contact gives no support moment."""
    scene = build_scene("rock", "left")
    data = scene.make_data()
    target = scene.initial_qpos[7:].copy()
    data.qvel[0] = 0.02
    com0 = data.subtree_com[1].copy()
    for _ in range(1200):
        data.ctrl[:] = scene.initial_ctrl + 400.0 * (target - data.qpos[7:]) - 20.0 * data.qvel[6:]
        mujoco.mj_step(scene.model, data)
    assert data.subtree_com[1][0] - com0[0] > 0.03


def test_friction_and_timestep_are_applied():
    scene = build_scene("floor", "both", friction=0.4, timestep=0.0005)
    m = scene.model
    assert m.opt.timestep == 0.0005
    assert m.geom_friction[scene.sole_geom_ids["left"], 0] == 0.4
    assert all(m.geom_friction[g, 0] == 0.4 for g in scene.terrain_geom_ids)


def test_invalid_inputs_list_the_valid_options():
    with pytest.raises(ModelError, match="valid: left, right"):
        build_scene("lumber", "both")
    with pytest.raises(ModelError, match="valid: left, right"):
        build_scene("rock", "both")
    with pytest.raises(ModelError, match="floor, lumber, rock"):
        build_scene("ice", "both")
    with pytest.raises(SurenaError):
        build_scene("floor", "both", friction=0.0)
    assert valid_supports("floor") == ("both", "left", "right")


def test_building_scenes_writes_no_files():
    before = sorted(p.name for p in models_dir().rglob("*"))
    build_scene("rock", "right")
    assert sorted(p.name for p in models_dir().rglob("*")) == before


def test_scene_ids_are_consistent():
    scene = build_scene("lumber", "left")
    m = scene.model
    assert m.geom(scene.sole_geom_ids["left"]).name == rb.sole_geom("left")
    assert m.body(scene.foot_body_ids["right"]).name == rb.foot_body("right")
    assert m.site(scene.ankle_site_ids["left"]).name == rb.ankle_site("left")
    assert m.sensor_adr[m.sensor(rb.ankle_torque_sensor("right")).id] == scene.ankle_torque_adr["right"]
    terrain = {m.geom(g).name for g in scene.terrain_geom_ids}
    assert terrain == {"terrain/floor", "terrain/beam", "terrain/beam_collision"}
    assert m.geom(scene.support_collision_geom_id).name == "terrain/beam_collision"
    assert set(scene.robot_geom_ids).isdisjoint(scene.terrain_geom_ids)
    assert len(scene.robot_geom_ids) + len(scene.terrain_geom_ids) == m.ngeom
    assert scene.robot_model.nq == m.nq
    params = rb.robot_params(scene)
    data = scene.make_data()
    assert params.com_height_m == pytest.approx(data.subtree_com[1][2] - scene.support_height_m)
    assert params.com_height_m == pytest.approx(0.76, abs=0.02)
    assert params.mass_kg == pytest.approx(rb.robot_params().mass_kg)
    composite = rb.robot_params(scene, flywheel="composite").flywheel_inertia_kgm2
    assert composite == pytest.approx(rb.robot_params(flywheel="composite").flywheel_inertia_kgm2, rel=0.1)
