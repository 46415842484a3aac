"""The flywheel the joints make (surena_sim.joint_flywheel), checked against independent computations.

The stage motions are rebuilt here from the reported stages and checked with Pinocchio (centroidal momentum
from ``ccrba``, foot and CoM velocities from its Jacobians), not with MuJoCo's subtree momentum the module
uses; the ranges by stepping the configuration along the motion until a joint reaches its range.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb
from surena_sim.flywheel import LeanMap
from surena_sim.joint_flywheel import (
    AXES,
    FlywheelStage,
    JointFlywheel,
    _stage_motion,
    measure_joint_flywheel,
)
from surena_sim.scene import build_scene

MARGIN = 0.05


@pytest.fixture(scope="module")
def rock_right():
    scene = build_scene("rock", "right")
    return scene, measure_joint_flywheel(scene.model, scene.initial_qpos, scene.robot, scene.stance_sides)


def _constraint(scene, data):
    """The module's constraint rows, rebuilt: stance feet 6D, CoM x y, torso angular velocity."""
    m, robot = scene.model, scene.robot
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    rows = []
    for side in scene.stance_sides:
        mujoco.mj_jacBody(m, data, jacp, jacr, m.body(robot.leg(side).foot_body).id)
        rows += [jacp.copy(), jacr.copy()]
    mujoco.mj_jacSubtreeCom(m, data, jacp, m.body(robot.root_body).id)
    rows.append(jacp[:2].copy())
    mujoco.mj_jacBody(m, data, np.zeros((3, m.nv)), jacr, m.body(robot.torso_body).id)
    rows.append(jacr.copy())
    return np.vstack(rows)


def _legs_motion(scene, axis):
    m = scene.model
    data = mujoco.MjData(m)
    data.qpos[:] = scene.initial_qpos
    mujoco.mj_forward(m, data)
    constraint = _constraint(scene, data)
    target = np.zeros(constraint.shape[0])
    target[-3 + AXES.index(axis)] = 1.0
    dofs = [int(m.joint(j).dofadr[0]) for s in scene.stance_sides for j in scene.robot.leg(s).joints]
    return _stage_motion(m, dofs, constraint, target)


@pytest.mark.parametrize("axis", AXES)
def test_legs_stage_inertia_is_pinocchios_centroidal_momentum(rock_right, axis):
    scene, jf = rock_right
    v_mj = _legs_motion(scene, axis)
    assert v_mj is not None
    pm = rb.pinocchio_model(robot=scene.robot)
    pd = pm.createData()
    q = rb.mj_to_pin_q(scene.initial_qpos)
    v = rb.mj_to_pin_v(scene.initial_qpos, v_mj)
    pin.ccrba(pm, pd, q, v)
    h = pd.Ag @ v
    k = AXES.index(axis)
    legs = [s for s in jf.stages[axis] if s.name == "legs"]
    assert legs and all(s.inertia_kgm2 == pytest.approx(h[3 + k], rel=1e-6) for s in legs)
    # the motion is a pure flywheel turn: CoM still horizontally, stance foot still, torso at 1 rad/s
    pin.computeAllTerms(pm, pd, q, v)
    assert np.abs(pd.vcom[0][:2]).max() < 1e-9
    pin.updateFramePlacements(pm, pd)
    foot = pm.getFrameId(scene.robot.leg("right").foot_body)
    twist = pin.getFrameVelocity(pm, pd, foot, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
    assert np.abs(twist).max() < 1e-9
    torso = pm.getFrameId(scene.robot.torso_body)
    omega = pin.getFrameVelocity(pm, pd, torso, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).angular
    np.testing.assert_allclose(omega, np.eye(3)[k], atol=1e-9)


@pytest.mark.parametrize("axis", AXES)
def test_legs_stage_range_ends_where_a_joint_reaches_its_range(rock_right, axis):
    scene, jf = rock_right
    m = scene.model
    v = _legs_motion(scene, axis)
    for stage in (s for s in jf.stages[axis] if s.name == "legs"):
        j = m.joint(stage.limiting_joint)
        lo, hi = m.jnt_range[j.id]
        qpos = scene.initial_qpos.copy()
        mujoco.mj_integratePos(m, qpos, stage.sign * v, stage.range_rad)
        q = qpos[j.qposadr[0]]
        assert min(q - lo, hi - q) == pytest.approx(MARGIN, abs=1e-9)
        # and no other joint went past its range on the way
        for other in range(1, m.njnt):
            if m.jnt_limited[other]:
                qo = qpos[m.jnt_qposadr[other]]
                lo_o, hi_o = m.jnt_range[other]
                assert (
                    lo_o + MARGIN - 1e-9 <= qo <= hi_o - MARGIN + 1e-9 or abs(v[m.jnt_dofadr[other]]) < 1e-6
                )


def test_equivalent_has_the_smaller_sides_capacity_and_each_sides_angle(rock_right):
    _, jf = rock_right
    cap = 1.5
    for k, axis in enumerate(AXES):
        capacity = {}
        for sign in (1, -1):
            left, total = cap, 0.0
            for stage in (s for s in jf.stages[axis] if s.sign == sign):
                used = min(stage.range_rad, left)
                total += stage.inertia_kgm2 * used
                left -= used
            capacity[sign] = (total, cap - left)
        chosen = capacity[jf.sign[k]]
        assert chosen[0] == pytest.approx(min(c[0] for c in capacity.values()))
        assert jf.inertia_kgm2[k] == pytest.approx(chosen[0] / chosen[1])
        assert jf.angle_rad[k] == pytest.approx(capacity[1][1])
        assert jf.angle_negative_rad[k] == pytest.approx(capacity[-1][1])
        # the other sign's modelled capacity (one inertia, its own angle) never exceeds its measured one
        for sign, angle in ((1, jf.angle_rad[k]), (-1, jf.angle_negative_rad[k])):
            assert jf.inertia_kgm2[k] * angle <= capacity[sign][0] + 1e-9


def test_on_one_foot_the_lean_towards_the_lifted_leg_is_the_short_one(rock_right):
    _, jf = rock_right
    # standing on the right foot the stance hip is already rolled towards the lifted (left) leg: a torso
    # turn about -x (its top towards +y) has the short hip range, the legs stage ends at the stance hip roll
    assert jf.sign[0] == -1
    roll_legs = {s.sign: s for s in jf.stages["roll"] if s.name == "legs"}
    assert roll_legs[-1].limiting_joint == "right_hip_roll"
    assert roll_legs[-1].range_rad < roll_legs[1].range_rad
    # the pelvis carries the lifted leg in the legs stage: more inertia than the waist stage's trunk alone
    waist = [s for s in jf.stages["roll"] if s.name == "waist"]
    assert waist and all(w.inertia_kgm2 < roll_legs[-1].inertia_kgm2 for w in waist)
    # mirrored stance, mirrored sign, same numbers
    left = build_scene("rock", "left")
    jl = measure_joint_flywheel(left.model, left.initial_qpos, left.robot, left.stance_sides)
    assert jl.sign[0] == 1
    np.testing.assert_allclose(jl.inertia_kgm2, jf.inertia_kgm2, rtol=1e-6)
    np.testing.assert_allclose(jl.angle_rad, [jf.angle_negative_rad[0], jf.angle_rad[1]], rtol=1e-6)
    np.testing.assert_allclose(jl.angle_negative_rad, [jf.angle_rad[0], jf.angle_negative_rad[1]], rtol=1e-6)


def test_robot_params_take_the_joint_flywheel_unless_composite_is_asked():
    scene = build_scene("rock", "right")
    joints = rb.robot_params(scene)
    composite = rb.robot_params(scene, flywheel="composite")
    jf = measure_joint_flywheel(scene.model, scene.initial_qpos, scene.robot, scene.stance_sides)
    assert joints.flywheel_inertia_kgm2 == pytest.approx(jf.inertia_kgm2)
    assert joints.flywheel_limits.angle_rad == pytest.approx(jf.angle_rad)
    assert joints.flywheel_limits.angle_negative_rad == pytest.approx(jf.angle_negative_rad)
    assert composite.flywheel_limits.angle_negative_rad is None
    ine = rb.upper_body_inertia(scene.model, scene.make_data(), scene.robot)
    assert composite.flywheel_inertia_kgm2 == pytest.approx(tuple(ine.total_kgm2[:2]))
    assert composite.flywheel_limits.torque_Nm == joints.flywheel_limits.torque_Nm
    with pytest.raises(ValueError, match="flywheel"):
        rb.robot_params(scene, flywheel="rigid")


def test_lean_map_is_the_capacity_used_closed_form():
    """Two stages, I = 14 over 0.5 rad then 5 over 0.6 rad (cap 1.5: all of both), towards -x only."""
    stages = {
        "roll": (
            FlywheelStage("legs", "roll", 1, 10.0, 0.7, "hip_roll"),
            FlywheelStage("legs", "roll", -1, 14.0, 0.5, "hip_roll"),
            FlywheelStage("waist", "roll", -1, 5.0, 0.6, "waist_roll"),
        ),
        # pitch: the stages sum past the cap (1.2 + 0.9 > 1.5): the waist stage is cut at 0.3 rad
        "pitch": (
            FlywheelStage("legs", "pitch", 1, 12.0, 1.2, "hip_pitch"),
            FlywheelStage("waist", "pitch", 1, 6.0, 0.9, "waist_pitch"),
            FlywheelStage("legs", "pitch", -1, 12.0, 1.5, "ankle_pitch"),
        ),
    }
    jf = JointFlywheel(stages, (9.09, 12.0), (0.7, 1.5), (1.1, 1.5), (-1, 1))
    lean = jf.lean_map()
    # towards -x: capacity 14 * 0.5 + 5 * 0.6 = 10 over 1.1 rad; half-way through the legs stage (0.25 rad)
    # 3.5 of it is used: 1.1 * 3.5 / 10 = 0.385 rad of the equivalent flywheel
    np.testing.assert_allclose(lean.equivalent(np.array([-0.25, 0.0])), [-0.385, 0.0], atol=1e-12)
    np.testing.assert_allclose(lean.equivalent(np.array([-0.5, 0.0])), [-0.77, 0.0], atol=1e-12)
    np.testing.assert_allclose(lean.equivalent(np.array([-1.1, 0.0])), [-1.1, 0.0], atol=1e-12)
    # past the ranges' end, the waist stage's slope (1.1 * 5 / 10)
    np.testing.assert_allclose(lean.equivalent(np.array([-1.2, 0.0])), [-1.1 - 0.1 * 0.55, 0.0], atol=1e-12)
    # one stage: the lean is the angle; pitch + is cut at the cap: 12 * 1.2 + 6 * 0.3 = 16.2 over 1.5 rad
    np.testing.assert_allclose(lean.equivalent(np.array([0.35, -0.8])), [0.35, -0.8], atol=1e-12)
    np.testing.assert_allclose(lean.equivalent(np.array([0.0, 1.2])), [0.0, 1.5 * 14.4 / 16.2], atol=1e-12)
    np.testing.assert_allclose(lean.equivalent(np.array([0.0, 1.5])), [0.0, 1.5], atol=1e-12)


def test_lean_map_of_the_rock_stance_meets_each_signs_limit_and_slopes_with_the_stage_inertia(rock_right):
    _, jf = rock_right
    lean = jf.lean_map()
    for k, axis in enumerate(AXES):
        for sign, limit in ((1, jf.angle_rad[k]), (-1, jf.angle_negative_rad[k])):
            unit = np.zeros(2)
            unit[k] = sign
            assert lean.equivalent(unit * limit)[k] == pytest.approx(sign * limit)
            chain = [s for s in jf.stages[axis] if s.sign == sign]
            first = chain[0]
            # inside the first stage the map's slope is its inertia over the sign's mean inertia
            capacity, left = 0.0, limit
            for stage in chain:
                used = min(stage.range_rad, left)
                capacity += stage.inertia_kgm2 * used
                left -= used
            probe = 0.5 * min(first.range_rad, limit)
            slope = lean.equivalent(unit * probe)[k] / (sign * probe)
            assert slope == pytest.approx(first.inertia_kgm2 * limit / capacity)
    # the binding sign of roll (towards the lifted leg, -x): its slope is I_legs / I_equivalent
    legs = next(s for s in jf.stages["roll"] if s.sign == -1 and s.name == "legs")
    slope = lean.equivalent(np.array([-0.1, 0.0]))[0] / -0.1
    assert slope == pytest.approx(legs.inertia_kgm2 / jf.inertia_kgm2[0])
    assert slope > 1.2  # the legs stage turns a heavier flywheel than the equivalent one


def test_lean_maps_reject_breakpoints_that_do_not_increase():
    with pytest.raises(ValueError, match="increase"):
        LeanMap((((0.0, 0.5, 0.4), (0.0, 1.0)),) * 2, (((0.0, 0.6, 0.7), (0.0, 1.0)),) * 2)
    with pytest.raises(ValueError, match="start at"):
        LeanMap((((0.1, 0.5), (0.0, 1.0)),) * 2, (((0.0, 0.6), (0.0, 1.0)),) * 2)
