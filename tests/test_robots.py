"""Robot descriptions: registry, surena3's roles, discovery and adaptation of a foreign MJCF, bad input.

The foreign model here is a small humanoid written in the test (sphere feet, position servos, no sensors,
no keyframe), so discovery and adaptation are checked without any downloaded robot; the Unitree G1 / H1
checks are in ``test_robots_unitree.py``.
"""

from __future__ import annotations

from importlib import metadata

import mujoco
import numpy as np
import pytest

from surena_sim import robot as rb
from surena_sim.cli import main
from surena_sim.errors import ModelError
from surena_sim.robots import ENTRY_POINT_GROUP, registered_robot_names, resolve_robot
from surena_sim.robots.adapt import STAND_COM_FRACTION


def _leg(side: str, y: float, feet: bool = True, actuated: bool = True) -> tuple[str, str]:
    foot = (
        "".join(
            f'<geom type="sphere" size="0.01" pos="{x} {dy} -0.04" contype="1" conaffinity="1"/>'
            for x in (-0.06, 0.12)
            for dy in (-0.035, 0.035)
        )
        if feet
        else ""
    )
    body = f"""
      <body name="{side}_hip" pos="0 {y} -0.05">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="{side}_hip_roll" axis="1 0 0" range="-0.5 0.5" actuatorfrcrange="-80 80"/>
        <body name="{side}_thigh">
          <inertial pos="0 0 -0.15" mass="3" diaginertia="0.03 0.03 0.005"/>
          <joint name="{side}_hip_pitch" axis="0 1 0" range="-2 2" actuatorfrcrange="-90 90"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04"/>
          <body name="{side}_shank" pos="0 0 -0.3">
            <inertial pos="0 0 -0.15" mass="2" diaginertia="0.02 0.02 0.003"/>
            <joint name="{side}_knee" axis="0 1 0" range="-0.1 2.4" actuatorfrcrange="-120 120"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.035"/>
            <body name="{side}_ankle" pos="0 0 -0.3">
              <inertial pos="0 0 0" mass="0.2" diaginertia="0.001 0.001 0.001"/>
              <joint name="{side}_ankle_pitch" axis="0 1 0" range="-0.9 0.9" actuatorfrcrange="-40 40"/>
              <body name="{side}_foot_link">
                <inertial pos="0.03 0 -0.03" mass="0.6" diaginertia="0.002 0.002 0.001"/>
                <joint name="{side}_ankle_roll" axis="1 0 0" range="-0.4 0.4" actuatorfrcrange="-30 30"/>
                {foot}
              </body>
            </body>
          </body>
        </body>
      </body>"""
    joints = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
    acts = (
        "".join(f'<position name="{side}_{j}" joint="{side}_{j}" kp="300"/>' for j in joints)
        if actuated
        else ""
    )
    return body, acts


def humanoid_xml(free: bool = True, two_feet: bool = True, leg_actuators: bool = True) -> str:
    left, la = _leg("left", 0.1, actuated=leg_actuators)
    right, ra = _leg("right", -0.1, feet=two_feet, actuated=leg_actuators)
    arms = "".join(
        f"""
          <body name="{s}_arm" pos="0 {y} 0.3">
            <inertial pos="0 0 -0.15" mass="1.5" diaginertia="0.01 0.01 0.002"/>
            <joint name="{s}_shoulder" axis="0 1 0" range="-2 2" actuatorfrcrange="-20 20"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/>
          </body>"""
        for s, y in (("left", 0.2), ("right", -0.2))
    )
    arm_acts = "".join(
        f'<position name="{s}_shoulder" joint="{s}_shoulder" kp="50"/>' for s in ("left", "right")
    )
    return f"""<mujoco model="toy">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <body name="base" pos="0 0 0.75">
      {'<freejoint name="float"/>' if free else ""}
      <inertial pos="0 0 0" mass="6" diaginertia="0.05 0.05 0.05"/>
      <geom type="box" size="0.1 0.15 0.05"/>
      {left}{right}
      <body name="belly" pos="0 0 0.1">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="waist_pitch" axis="0 1 0" range="-0.6 0.6" actuatorfrcrange="-60 60"/>
        <body name="chest" pos="0 0 0.05">
          <inertial pos="0 0 0.2" mass="10" diaginertia="0.3 0.25 0.1"/>
          <geom type="box" size="0.1 0.15 0.2" pos="0 0 0.2"/>
          {arms}
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>{la}{ra}<position name="waist_pitch" joint="waist_pitch" kp="200"/>{arm_acts}</actuator>
</mujoco>"""


@pytest.fixture()
def toy_xml(tmp_path):
    path = tmp_path / "toy.xml"
    path.write_text(humanoid_xml())
    return path


def test_surena3_is_registered_through_the_entry_point_group():
    assert "surena3" in {ep.name for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}
    assert "surena3" in registered_robot_names()
    robot = resolve_robot("surena3")
    assert robot == resolve_robot(None) == rb.default_robot()
    assert robot.mjcf_xml is None and robot.adaptations == ()


def test_surena3_roles_name_the_bundled_model():
    robot = rb.default_robot()
    model = rb.load_mujoco_model()
    hinges = [model.joint(j).name for j in range(1, model.njnt)]
    assert list(robot.leg_joints + robot.waist_joints + robot.arm_joints) == hinges
    for leg in robot.legs:
        assert model.geom(leg.sole_geom).type == mujoco.mjtGeom.mjGEOM_BOX
        assert model.site(leg.sole_site).bodyid == model.body(leg.foot_body).id
        assert model.sensor(leg.ankle_force_sensor).type == mujoco.mjtSensor.mjSENS_FORCE
    assert rb.ROOT_BODY == robot.root_body and rb.JOINT_NAMES == tuple(hinges)
    assert rb.robot_params().flywheel.torque_Nm == (190.0, 190.0)


def test_toy_roles_are_found_from_the_model(toy_xml):
    robot = resolve_robot(str(toy_xml))
    assert robot.root_body == "base" and robot.root_joint == "float"
    assert (
        robot.leg("left").foot_body == "left_foot_link" and robot.leg("right").foot_body == "right_foot_link"
    )
    left = robot.leg("left")
    assert (left.hip_roll, left.hip_pitch, left.knee, left.ankle_pitch, left.ankle_roll) == (
        "left_hip_roll",
        "left_hip_pitch",
        "left_knee",
        "left_ankle_pitch",
        "left_ankle_roll",
    )
    assert robot.torso_body == "chest" and robot.waist_pitch == "waist_pitch" and robot.waist_roll == ""
    assert robot.arm_root_bodies == ("left_arm", "right_arm")
    assert robot.upper_body_root == "belly"


def test_toy_adaptation_motors_sole_box_sensors(toy_xml):
    robot = resolve_robot(str(toy_xml))
    model = robot.mujoco_model()
    source = mujoco.MjModel.from_xml_path(str(toy_xml))
    for a in range(model.nu):
        j = model.actuator_trnid[a, 0]
        assert model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE  # no servo left
        assert model.actuator_gainprm[a, 0] == 1.0 and model.actuator_gear[a, 0] == 1.0
        assert model.actuator_ctrlrange[a, 1] == pytest.approx(source.jnt_actfrcrange[j, 1])
    for side in ("left", "right"):
        leg = robot.leg(side)
        sole = model.geom(leg.sole_geom)
        # the four spheres' lowest points: x -0.06 .. 0.12, y -0.035 .. 0.035, bottom z -0.05
        assert 2 * sole.size[0] == pytest.approx(0.18) and 2 * sole.size[1] == pytest.approx(0.07)
        assert sole.pos[2] - sole.size[2] == pytest.approx(-0.05)
        foot = model.body(leg.foot_body).id
        spheres = [g for g in range(model.ngeom) if model.geom_bodyid[g] == foot and g != sole.id]
        assert spheres and all(model.geom_contype[g] == 0 == model.geom_conaffinity[g] for g in spheres)
        assert model.sensor(leg.ankle_torque_sensor).type == mujoco.mjtSensor.mjSENS_TORQUE
    assert model.site(robot.imu_site).bodyid == model.body("base").id
    assert any("servos -> torque motors" in n for n in robot.adaptations)
    assert any("sole box" in n for n in robot.adaptations)


def test_toy_standing_keyframe_is_computed_feet_flat(toy_xml):
    robot = resolve_robot(str(toy_xml))
    model = robot.mujoco_model()
    data = rb.stand_data(model, robot)
    for leg in robot.legs:
        site = model.site(leg.sole_site).id
        # the keyframe goes through the MJCF text (to_xml writes about 8 significant digits)
        assert data.site_xpos[site][2] == pytest.approx(0.0, abs=1e-6)
        assert data.site_xmat[site][8] == pytest.approx(1.0, abs=1e-9)
    knee = model.joint(robot.leg("left").knee)
    assert data.qpos[knee.qposadr[0]] > 0.1  # bent
    soles = np.mean([data.site_xpos[model.site(leg.sole_site).id] for leg in robot.legs], axis=0)
    assert data.subtree_com[1][0] == pytest.approx(soles[0], abs=1e-5)
    # independent: the straight-leg CoM height from qpos0 with the soles on the floor
    straight = mujoco.MjData(model)
    mujoco.mj_forward(model, straight)
    h0 = straight.subtree_com[1][2] - straight.site_xpos[model.site(robot.leg("left").sole_site).id][2]
    h = data.subtree_com[1][2]
    assert h == pytest.approx(STAND_COM_FRACTION * h0, abs=2e-3)


def test_toy_parameters_and_overrides(toy_xml):
    params = rb.robot_params(robot=resolve_robot(str(toy_xml)))
    assert params.mass_kg == pytest.approx(6 + 2 * (1 + 3 + 2 + 0.2 + 0.6) + 1 + 10 + 3)
    assert params.foot_length_m == pytest.approx(0.18)
    # torque: the stance hips' motors, no cap (roll 80, pitch 90)
    assert params.flywheel.torque_Nm == (80.0, 90.0)
    swapped = resolve_robot(
        str(toy_xml), (("left_foot", "right_foot_link"), ("right_foot", "left_foot_link"))
    )
    assert swapped.leg("left").foot_body == "right_foot_link"


@pytest.mark.parametrize(
    ("xml", "overrides", "expected"),
    [
        ("<mujoco><worldbody><body></mujoco>", (), "does not compile"),
        (humanoid_xml(free=False), (), "no free joint"),
        (humanoid_xml(two_feet=False), (), "two feet"),
        (humanoid_xml(leg_actuators=False), (), "no actuators on the legs"),
        (humanoid_xml(), (("torso", "nowhere"),), "no body 'nowhere'"),
        (humanoid_xml(), (("keyframe", "crouch"),), "no keyframe 'crouch'"),
    ],
)
def test_bad_robot_files_are_one_line_errors(tmp_path, capsys, xml, overrides, expected):
    path = tmp_path / "bad.xml"
    path.write_text(xml)
    with pytest.raises(ModelError, match=expected) as info:
        resolve_robot(str(path), overrides)
    assert "\n" not in str(info.value) and str(info.value).startswith("robot bad:")
    out = tmp_path / "out"
    sets = [f"--set=robot.{k}={v}" for k, v in overrides]
    code = main(["run", "quiet-stance", "--robot", str(path), "--out", str(out), *sets])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and expected in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("robot", "expected"),
    [
        ("g1_mj_description", "could not be fetched offline"),
        ("nosuch", "unknown (registered: surena3"),
        ("missing/robot.xml", "no such MJCF file"),
    ],
)
def test_unknown_or_unreachable_robot_names(tmp_path, capsys, robot, expected):
    out = tmp_path / "out"
    assert main(["run", "quiet-stance", "--robot", robot, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err and robot in err
    assert not out.exists()
    assert main(["model", "--robot", robot]) == 2


def test_model_command_reports_the_adaptation(toy_xml, capsys):
    assert main(["model", "--robot", str(toy_xml)]) == 0
    out = capsys.readouterr().out
    assert (
        "| adapted | - |" in out and "sole box 0.180 x 0.070 m" in out and "keyframe 'stand' computed" in out
    )


def test_scenario_robot_section(toy_xml):
    from surena_sim.scenario import loads_scenario

    text = f'name = "t"\nduration = 6.0\n[robot]\npath = "{toy_xml}"\nscale_push = true\n'
    text += "[[push]]\nstart = 0.5\nduration = 0.05\nforce = [98.0, 0.0, 0.0]\n"
    sc = loads_scenario(text)
    mass = rb.robot_params(robot=resolve_robot(str(toy_xml))).mass_kg
    assert sc.robot.push_scale == pytest.approx(mass / 98.0)
    assert sc.pushes[0].force[0] == pytest.approx(mass)  # same impulse per kg as 98 N on 98 kg
