"""The robot model meets its design targets and the structure the package relies on (MJCF and compiled)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from surena_sim import robot as rb
from surena_sim.paths import robot_xml, terrain_xml


@pytest.fixture(scope="module")
def xml_root():
    return ET.parse(robot_xml()).getroot()


@pytest.fixture(scope="module")
def model():
    return rb.load_mujoco_model()


@pytest.fixture(scope="module")
def stand(model):
    return rb.stand_data(model)


def test_mass_com_height_and_size(model, stand):
    facts = rb.model_facts(model)
    assert facts.mass_kg == pytest.approx(98.0, rel=0.01)
    assert facts.com_height_m == pytest.approx(0.75, abs=0.02)
    assert facts.standing_height_m == pytest.approx(1.9, abs=0.05)
    assert facts.foot_length_m == pytest.approx(0.25, abs=1e-9)
    assert facts.foot_width_m == pytest.approx(0.15, abs=1e-9)
    # independent: the geom's own size and the subtree CoM
    assert 2 * model.geom(rb.sole_geom("right")).size[:2] == pytest.approx([0.25, 0.15])
    assert stand.subtree_com[1][2] == pytest.approx(facts.com_height_m, abs=1e-9)


def test_stand_soles_flat_on_floor_and_com_between_them(model, stand):
    for side in rb.SIDES:
        site = stand.site(rb.sole_site(side))
        assert abs(site.xpos[2]) < 1e-6
        np.testing.assert_allclose(site.xmat.reshape(3, 3), np.eye(3), atol=1e-6)
        # the sole site is on the bottom face of the sole box
        g = stand.geom(rb.sole_geom(side))
        bottom = g.xpos[2] - model.geom(rb.sole_geom(side)).size[2]
        assert abs(bottom - site.xpos[2]) < 1e-9
    yl, yr = stand.site("left_sole").xpos[1], stand.site("right_sole").xpos[1]
    assert 0.07 <= yl <= 0.15 and -0.15 <= yr <= -0.07
    com = stand.subtree_com[1]
    assert abs(com[0] - stand.site("left_sole").xpos[0]) < 1e-3
    assert abs(com[1]) < 1e-6


def test_upper_body_inertia_near_table_i(model, stand):
    ine = rb.upper_body_inertia(model)
    assert ine.trunk_kgm2[:2] == pytest.approx([8.0, 8.0], abs=0.5)
    assert ine.arms_kgm2[:2] == pytest.approx([3.0, 3.0], abs=0.6)
    # independent computation of the arms' Iyy: parallel axis theorem written out per body
    arms = [b for name in rb.ARM_ROOT_BODIES for b in rb._subtree_bodies(model, name)]
    assert len(arms) == 8
    c = stand.subtree_com[1]
    Iyy = 0.0
    for b in arms:
        R = stand.ximat[b].reshape(3, 3)
        I_world = R @ np.diag(model.body_inertia[b]) @ R.T
        r = stand.xipos[b] - c
        Iyy += I_world[1, 1] + model.body_mass[b] * (r[0] ** 2 + r[2] ** 2)
    assert ine.arms_kgm2[1] == pytest.approx(Iyy, rel=1e-12)
    assert ine.trunk_mass_kg + ine.arms_mass_kg < model.body_subtreemass[1]


def test_joint_structure(model, xml_root):
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert model.joint(0).name == rb.ROOT_JOINT
    assert model.body(model.jnt_bodyid[0]).name == rb.ROOT_BODY
    hinges = [model.joint(j).name for j in range(1, model.njnt)]
    assert all(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in range(1, model.njnt))
    for side in rb.SIDES:
        for j in rb.LEG_JOINTS + rb.ARM_JOINTS:
            assert f"{side}_{j}" in hinges
    assert {"waist_pitch", "waist_roll"} <= set(hinges)
    # each joint in its own body
    bodies = [int(model.jnt_bodyid[j]) for j in range(model.njnt)]
    assert len(set(bodies)) == len(bodies)
    assert model.body(rb.foot_body("left")).id == model.jnt_bodyid[model.joint("left_ankle_roll").id]
    hp = model.joint("left_hip_pitch").range
    assert hp[0] <= -1.5 and hp[1] >= 1.5
    # armature and (small) damping on every hinge
    assert np.all((model.dof_armature[6:] >= 0.05) & (model.dof_armature[6:] <= 0.2))
    assert np.all((model.dof_damping[6:] > 0) & (model.dof_damping[6:] <= 2.0))
    assert np.all(model.jnt_limited[1:])


def test_every_body_has_explicit_inertial(xml_root):
    bodies = xml_root.find("worldbody").iter("body")
    for body in bodies:
        assert body.find("inertial") is not None, body.get("name")
        assert float(body.find("inertial").get("mass")) > 0


def test_actuators_are_torque_motors_with_limits(model, xml_root):
    act = xml_root.find("actuator")
    kinds = {child.tag for child in act}
    assert kinds == {"motor"}
    assert model.nu == model.njnt - 1
    for a in range(model.nu):
        name = model.actuator(a).name
        assert model.joint(model.actuator_trnid[a, 0]).name == name
        assert model.actuator_gear[a, 0] == 1.0
        assert model.actuator_ctrllimited[a]
        lo, hi = model.actuator_ctrlrange[a]
        assert lo == -hi and 40.0 <= hi <= 350.0
    limit = {model.actuator(a).name: model.actuator_ctrlrange[a, 1] for a in range(model.nu)}
    assert list(rb.torque_limits(model)) == [limit[n] for n in rb.ACTUATOR_NAMES]
    # the hip strategy needs ~190 N m of flywheel torque from the waist and hips
    assert limit["waist_pitch"] >= 190 and limit["left_hip_pitch"] >= 190 and limit["left_knee"] >= 190


def test_no_include_frame_equality_and_contact_settings(model, xml_root):
    for tag in ("include", "frame", "equality"):
        assert xml_root.find(f".//{tag}") is None, tag
    assert model.neq == 0
    assert model.opt.timestep <= 0.001
    assert np.all(model.geom_margin == 0)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio >= 5
    assert np.all(model.geom_solref[:, 0] >= 2 * model.opt.timestep)

    # robot geoms: always robot-terrain; robot-robot only between the left and the right leg (MuJoCo's
    # filter: a pair collides when contype_a & conaffinity_b or contype_b & conaffinity_a)
    def collide(a: int, b: int) -> bool:
        ct, ca = model.geom_contype, model.geom_conaffinity
        return bool((ct[a] & ca[b]) or (ct[b] & ca[a]))

    def leg(g: int) -> str | None:
        body = int(model.geom_bodyid[g])
        while body > 0:
            name = model.body(body).name
            if name in ("left_hip_yaw_link", "right_hip_yaw_link"):
                return name.split("_")[0]
            body = int(model.body_parentid[body])
        return None

    terrain_bits = (1, 2)  # the terrain files' contype / conaffinity
    for g in range(model.ngeom):
        assert (model.geom_contype[g] & terrain_bits[1]) and (model.geom_conaffinity[g] & terrain_bits[0])
    legs = [leg(g) for g in range(model.ngeom)]
    for a in range(model.ngeom):
        for b in range(a + 1, model.ngeom):
            want = {legs[a], legs[b]} == {"left", "right"}
            assert collide(a, b) == want, (model.geom(a).name, model.geom(b).name)
    for kind in ("floor", "lumber", "rock"):
        t = mujoco.MjModel.from_xml_path(str(terrain_xml(kind)))
        for g in range(t.ngeom):
            if t.geom_contype[g] == 0 and t.geom_conaffinity[g] == 0:
                continue  # a shape drawn and measured, colliding through a twin (the lumber's beam box)
            assert t.geom_contype[g] == 1 and t.geom_conaffinity[g] == 2
            assert t.geom_margin[g] == 0


def test_sensors_present(model):
    for side in rb.SIDES:
        force = model.sensor(rb.ankle_force_sensor(side))
        torque = model.sensor(rb.ankle_torque_sensor(side))
        assert force.type == mujoco.mjtSensor.mjSENS_FORCE and torque.type == mujoco.mjtSensor.mjSENS_TORQUE
        site = model.site(rb.ankle_site(side))
        assert force.objid == site.id == torque.objid
        assert model.site_bodyid[site.id] == model.body(rb.foot_body(side)).id
        assert model.site(rb.sole_site(side)).bodyid == model.body(rb.foot_body(side)).id
    for name in (rb.IMU_QUAT_SENSOR, rb.IMU_GYRO_SENSOR, rb.IMU_ACCEL_SENSOR):
        model.sensor(name)


def test_terrain_files_load_alone():
    beam = mujoco.MjModel.from_xml_path(str(terrain_xml("lumber")))
    g = beam.geom("beam")
    assert 2 * g.size[1] <= 0.02 + 1e-12 and g.pos[2] + g.size[2] > 0.02
    rock = mujoco.MjModel.from_xml_path(str(terrain_xml("rock")))
    r = rock.geom("rock")
    assert 0.01 <= r.size[0] <= 0.03 and r.condim == 6
    floor = mujoco.MjModel.from_xml_path(str(terrain_xml("floor")))
    assert floor.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE and floor.geom("floor").pos[2] == 0
    for m in (beam, rock, floor):
        assert m.nlight >= 1


def test_parameter_table_lists_every_joint_with_its_limit(model):
    rows = rb.parameter_table(model)
    text = "\n".join(" ".join(r) for r in rows)
    for a in range(model.nu):
        name = model.actuator(a).name
        assert f"`{name}`" in text
    row = {r[0]: r for r in rows}
    assert row["mass"][1] == f"{model.body_subtreemass[1]:.2f} kg"
    assert row["joint `left_knee`"][1] == f"{model.actuator('left_knee').ctrlrange[1]:g} N m"


def test_robot_params_from_model(model):
    p = rb.robot_params(model, flywheel="composite")
    ine = rb.upper_body_inertia(model)
    assert p.mass_kg == pytest.approx(98.0, rel=0.01)
    assert p.flywheel_inertia_kgm2 == pytest.approx(tuple(ine.total_kgm2[:2]))
    assert p.torque_limit_Nm == 190.0
    assert p.gravity_mps2 == pytest.approx(9.81)


def test_upper_body_sag_against_a_tilted_waist(model, stand):
    """``upper_body_sag_m`` against MuJoCo: pitching the waist by +-theta (about the upper body's root, whose
    origin is on the waist axes) lowers the whole-body CoM by ``sag (1 - cos theta)`` on average (the
    CoM's small fore-aft offset from the axis adds +-sin theta terms that cancel)."""
    sag = rb.upper_body_sag_m(model)
    assert sag == pytest.approx(33.0 * 0.313 / 98.0, rel=0.02)  # 33 kg upper body, CoM 0.31 m up
    z0 = stand.subtree_com[1][2]
    waist = model.joint("waist_pitch")
    for theta in (0.3, 0.7):
        drops = []
        for sign in (1.0, -1.0):
            d = mujoco.MjData(model)
            d.qpos[:] = stand.qpos
            d.qpos[waist.qposadr[0]] = sign * theta
            mujoco.mj_kinematics(model, d)
            mujoco.mj_comPos(model, d)
            drops.append(z0 - d.subtree_com[1][2])
        assert np.mean(drops) == pytest.approx(sag * (1.0 - np.cos(theta)), rel=1e-6)
