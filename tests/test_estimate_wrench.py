"""The state estimator against independent computations: MuJoCo contact forces, finite differences."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from surena_sim import robot as rb
from surena_sim.estimate import StateEstimator, tilt_vector, tilt_vector_rate
from surena_sim.scene import build_scene


def _hold(scene, data, target, steps, kp=600.0, kd=40.0, forward=False, callback=None):
    """PD posture hold around ``target`` joint positions plus the scene's static torques (test-only)."""
    for k in range(steps):
        tgt = target(k) if callable(target) else target
        data.ctrl[:] = scene.initial_ctrl + kp * (tgt - data.qpos[7:]) - kd * data.qvel[6:]
        mujoco.mj_step(scene.model, data)
        if forward:
            mujoco.mj_forward(scene.model, data)
        if callback is not None:
            callback(k)


def _joint_waves(scene, waves):
    """Posture target per step ``k``: the initial posture plus ``amp sin(2 pi f k dt)`` on each named joint
    (``waves``: joint name -> ``(amp [rad], f [Hz])``)."""
    m = scene.model
    base = scene.initial_qpos[7:].copy()
    dt = m.opt.timestep
    index = {m.joint(name).qposadr[0] - 7: wave for name, wave in waves.items()}

    def target(k):
        tgt = base.copy()
        for i, (amp, freq) in index.items():
            tgt[i] += amp * math.sin(2 * math.pi * freq * k * dt)
        return tgt

    return target


def _contact_wrench_about(scene, data, side, point):
    """Ground wrench on a sole from mj_contactForce (contact frame -> world), about ``point``."""
    g = scene.sole_geom_ids[side]
    f6 = np.zeros(6)
    force, torque = np.zeros(3), np.zeros(3)
    for i in range(data.ncon):
        c = data.contact[i]
        if g not in (c.geom[0], c.geom[1]) or c.efc_address < 0:
            continue
        mujoco.mj_contactForce(scene.model, data, i, f6)
        frame = c.frame.reshape(3, 3)  # rows: normal, tangent 1, tangent 2
        f_world, t_world = frame.T @ f6[:3], frame.T @ f6[3:]
        sign = 1.0 if c.geom[1] == g else -1.0  # the force acts on geom[1]
        force += sign * f_world
        torque += sign * (np.cross(c.pos - point, f_world) + t_world)
    return force, torque


def _offset_target(scene, offsets):
    m = scene.model
    tgt = scene.initial_qpos[7:].copy()
    for name, delta in offsets.items():
        tgt[m.joint(name).qposadr[0] - 7] += delta
    return tgt


@pytest.mark.parametrize(
    ("terrain", "support", "offsets"),
    [
        ("floor", "both", {"left_ankle_pitch": 0.04, "right_ankle_pitch": 0.04, "left_ankle_roll": 0.03}),
        ("floor", "right", {"right_ankle_pitch": -0.02, "right_ankle_roll": 0.01}),
        ("lumber", "left", {"left_ankle_pitch": 0.02}),
        ("rock", "right", {}),
    ],
)
def test_foot_cop_and_force_match_contact_forces(terrain, support, offsets):
    scene = build_scene(terrain, support)
    data = scene.make_data()
    _hold(scene, data, _offset_target(scene, offsets), 400)
    mujoco.mj_forward(scene.model, data)
    est = StateEstimator(scene).estimate(data)
    total = np.zeros(3)
    for side in scene.stance_sides:
        w = est.foot_wrenches[side]
        p0 = data.site_xpos[scene.sole_site_ids[side]].copy()
        force, torque = _contact_wrench_about(scene, data, side, p0)
        np.testing.assert_allclose(w.force_in_world, force, atol=0.5)
        n = data.site_xmat[scene.sole_site_ids[side]].reshape(3, 3)[:, 2]
        cop = (p0 + np.cross(n, torque) / (force @ n))[:2]
        assert np.linalg.norm(w.cop_in_world - cop) < 1e-3
        total += force
    np.testing.assert_allclose(est.ground_reaction_force_in_world, total, atol=1.0)
    if support == "both":  # the lean moved the CoPs off the sole centres: the comparison is not trivial
        side = scene.stance_sides[0]
        off = est.foot_wrenches[side].cop_in_world - data.site_xpos[scene.sole_site_ids[side]][:2]
        assert np.linalg.norm(off) > 5e-3
    assert est.support.contains(est.cop_in_world, tolerance_m=1e-3)


def test_momentum_rate_matches_finite_differences_on_the_floor():
    """Measured Hdot (ground reaction moment about the CoM) = d/dt of the centroidal angular momentum."""
    scene = build_scene("floor", "both")
    data = scene.make_data()
    estimator = StateEstimator(scene)
    m = scene.model
    dt = m.opt.timestep
    target = _joint_waves(scene, {"waist_pitch": (0.3, 3.0), "left_shoulder_roll": (0.5, 2.0)})
    H, Hdot, L, F = [], [], [], []

    def record(_k):
        e = estimator.estimate(data)
        H.append(e.angular_momentum_about_com_in_world)
        Hdot.append(e.angular_momentum_rate_about_com_in_world)
        L.append(e.linear_momentum_in_world)
        F.append(e.ground_reaction_force_in_world)

    _hold(scene, data, target, 250, forward=True, callback=record)
    H, Hdot, L, F = map(np.array, (H, Hdot, L, F))
    fd = (H[2:] - H[:-2]) / (2 * dt)
    assert np.abs(Hdot[:, 1]).max() > 50.0  # the motion really produced a sizeable flywheel torque
    assert np.abs(fd - Hdot[1:-1]).max() < 3.0
    mass = m.body_subtreemass[1]
    fd_lin = (L[2:] - L[:-2]) / (2 * dt)
    np.testing.assert_allclose(fd_lin, F[1:-1] + mass * m.opt.gravity, atol=5.0)


def test_cmp_capture_point_and_consistency():
    scene = build_scene("floor", "both")
    data = scene.make_data()
    _hold(scene, data, _offset_target(scene, {"waist_pitch": 0.2}), 60)
    mujoco.mj_forward(scene.model, data)
    e = StateEstimator(scene).estimate(data)
    c, f = e.com_in_world, e.ground_reaction_force_in_world
    # CMP: on the line through the CoM parallel to the GRF, at the ground
    t = -c[2] / f[2]
    np.testing.assert_allclose(e.cmp_in_world, (c + t * f)[:2], atol=1e-12)
    # NOTES sign convention: cmp_x = p_x + Hdot_y / Fz, cmp_y = p_y - Hdot_x / Fz
    hd = e.angular_momentum_rate_about_com_in_world
    np.testing.assert_allclose(e.cmp_in_world[0], e.cop_in_world[0] + hd[1] / f[2], atol=1e-9)
    np.testing.assert_allclose(e.cmp_in_world[1], e.cop_in_world[1] - hd[0] / f[2], atol=1e-9)
    assert abs(hd[1]) > 1.0
    omega = math.sqrt(9.81 / c[2])
    assert e.omega_radps == pytest.approx(omega)
    np.testing.assert_allclose(e.capture_point_in_world, c[:2] + e.com_velocity_in_world[:2] / omega)
    # CoM and momenta against MuJoCo's own subtree quantities
    mujoco.mj_subtreeVel(scene.model, data)
    np.testing.assert_allclose(c, data.subtree_com[1], atol=1e-9)
    np.testing.assert_allclose(
        e.linear_momentum_in_world, 98.0 * data.subtree_linvel[1], rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(e.angular_momentum_about_com_in_world, data.subtree_angmom[1], atol=1e-8)


def test_cp_uses_height_above_the_support():
    scene = build_scene("rock", "left")
    e = StateEstimator(scene).estimate(scene.make_data())
    assert e.omega_radps == pytest.approx(math.sqrt(9.81 / (e.com_in_world[2] - scene.support_height_m)))
    assert e.support.kind == "point"


def test_torso_tilt_and_push_pass_through():
    scene = build_scene("floor", "both")
    data = scene.make_data()
    data.qpos[scene.model.joint("waist_pitch").qposadr[0]] += 0.3
    data.qpos[scene.model.joint("waist_roll").qposadr[0]] += 0.2
    mujoco.mj_forward(scene.model, data)
    estimator = StateEstimator(scene)
    e = estimator.estimate(data, push_force_true_in_world=np.array([100.0, 0.0, 0.0]))
    z = data.xmat[scene.torso_body_id].reshape(3, 3)[:, 2]
    # independent: turning world z about the tilt vector's axis by its length gives the torso axis
    tilt = np.asarray(e.torso_tilt_in_world)
    assert tilt[1] > 0.25 and abs(tilt[0]) > 0.15
    angle = float(np.linalg.norm(tilt))
    axis = np.array([tilt[0], tilt[1], 0.0]) / angle
    rotated = np.cos(angle) * np.array([0.0, 0.0, 1.0]) + np.sin(angle) * np.cross(axis, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(rotated, z, atol=1e-12)
    np.testing.assert_array_equal(e.push_force_true_in_world, [100.0, 0.0, 0.0])
    assert estimator.estimate(data).push_force_true_in_world is None


def test_estimates_do_not_share_buffers():
    scene = build_scene("floor", "both")
    data = scene.make_data()
    estimator = StateEstimator(scene)
    first = estimator.estimate(data)
    saved = first.com_in_world.copy(), first.angular_momentum_about_com_in_world.copy()
    data.qvel[:] = np.random.default_rng(0).normal(size=scene.model.nv)
    data.qpos[0] += 0.1
    second = estimator.estimate(data)
    np.testing.assert_array_equal(first.com_in_world, saved[0])
    np.testing.assert_array_equal(first.angular_momentum_about_com_in_world, saved[1])
    assert not np.allclose(second.com_in_world, saved[0])


def test_foot_wrench_in_the_air_is_zero_and_not_in_contact():
    scene = build_scene("floor", "left")
    data = scene.make_data()
    mujoco.mj_forward(scene.model, data)
    est = StateEstimator(scene)
    w = est.foot_wrench(data, "right")
    assert not w.in_contact
    np.testing.assert_allclose(w.force_in_world, 0.0, atol=1e-6)
    assert set(est.estimate(data).foot_wrenches) == {"left"}
    with pytest.raises(KeyError):
        est.foot_wrench(data, "middle")
    assert rb.SIDES == ("left", "right")


def test_a_swinging_foot_does_not_enter_the_ground_reaction():
    """The swing foot's own inertia loads its ankle sensor; without terrain contact it is not 'in contact'."""
    scene = build_scene("floor", "left")
    data = scene.make_data()
    estimator = StateEstimator(scene)
    m = scene.model
    base = scene.initial_qpos[7:].copy()
    ih = m.joint("right_hip_pitch").qposadr[0] - 7
    ik = m.joint("right_knee").qposadr[0] - 7
    dt = m.opt.timestep
    raw, in_contact = [], []

    def target(k):
        tgt = base.copy()
        tgt[ih] += 0.25 * math.sin(2 * math.pi * 4 * k * dt)
        tgt[ik] += 0.25 * math.sin(2 * math.pi * 4 * k * dt)
        return tgt

    def record(_k):
        e = estimator.estimate(data)
        in_contact.append("right" in e.foot_wrenches)
        raw.append(abs(estimator._foot_wrench(data, estimator._feet[1], True).force_in_world[2]))

    _hold(scene, data, target, 150, kp=1500.0, kd=60.0, callback=record)
    assert max(raw) > estimator.threshold_N  # the sensor alone would have said "loaded"
    assert not any(in_contact)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 0.05, 1.3, 2.5])
@pytest.mark.parametrize("heading", [0.0, 0.7, 2.0, -2.6])
def test_tilt_vector_is_the_rotation_vector_of_a_horizontal_axis_turn(angle, heading):
    # closed form: a turn by ``angle`` about the horizontal axis at ``heading`` takes world z to z_body
    axis = np.array([math.cos(heading), math.sin(heading), 0.0])
    z_body = math.cos(angle) * np.array([0.0, 0.0, 1.0]) + math.sin(angle) * np.cross(axis, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(tilt_vector(*z_body), angle * axis[:2], atol=1e-12)


def test_tilt_vector_keeps_a_small_pitch_small_at_a_large_roll():
    # roll 1.3 rad, then pitch 0.1 rad about the rolled body's y: the per-axis atan2 angles read the pitch as
    # atan2(z_x, z_z) = 0.34 rad; the rotation vector's component stays near the 0.1 rad turned
    roll, pitch = 1.3, 0.1
    rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    z_body = (rx @ ry)[:, 2]
    assert math.atan2(z_body[0], z_body[2]) > 0.3
    tilt = tilt_vector(*z_body)
    assert abs(tilt[1]) < 0.15
    assert float(np.linalg.norm(tilt)) == pytest.approx(math.acos(z_body[2]))


@pytest.mark.parametrize("angle", [0.0, 0.3, 1.1, 2.4])
@pytest.mark.parametrize("omega", [(0.4, -1.3, 0.0), (-2.0, 0.5, 3.0), (0.0, 0.0, 1.5)])
def test_tilt_vector_rate_is_the_derivative_of_the_tilt(angle, omega):
    # a body tilted about a horizontal axis at 0.7 rad heading turns at a constant omega (world): the tilt's
    # central difference over +-1 us against the closed-form derivative
    axis = np.array([math.cos(0.7), math.sin(0.7), 0.0])
    z0 = math.cos(angle) * np.array([0.0, 0.0, 1.0]) + math.sin(angle) * np.cross(axis, [0.0, 0.0, 1.0])
    w = np.asarray(omega, dtype=float)
    h = 1e-6

    def z_at(t):
        rot = np.zeros(9)
        quat = np.zeros(4)
        mujoco.mju_axisAngle2Quat(quat, w / max(np.linalg.norm(w), 1e-300), float(np.linalg.norm(w)) * t)
        mujoco.mju_quat2Mat(rot, quat)
        return rot.reshape(3, 3) @ z0

    numeric = (tilt_vector(*z_at(h)) - tilt_vector(*z_at(-h))) / (2 * h)
    np.testing.assert_allclose(tilt_vector_rate(*z0, *w), numeric, atol=1e-6)


def test_tilt_vector_rate_ignores_a_turn_about_the_body_axis():
    z_body = np.array([math.sin(0.9), 0.0, math.cos(0.9)])
    np.testing.assert_allclose(tilt_vector_rate(*z_body, *(2.0 * z_body)), 0.0, atol=1e-12)


def test_torso_tilt_rate_matches_finite_differences_of_the_tilt():
    """Pinocchio's torso velocity through tilt_vector_rate = d/dt of the tilt MuJoCo's torso frame gives."""
    scene = build_scene("floor", "both")
    data = scene.make_data()
    estimator = StateEstimator(scene)
    dt = scene.model.opt.timestep
    waves = {"waist_pitch": (0.4, 2.0), "waist_roll": (0.3, 3.0), "waist_yaw": (0.5, 1.5)}
    target = _joint_waves(scene, waves)
    tilt, rate = [], []

    def record(_k):
        e = estimator.estimate(data)
        tilt.append(e.torso_tilt_in_world)
        rate.append(e.torso_tilt_rate_in_world)

    _hold(scene, data, target, 250, forward=True, callback=record)
    tilt, rate = np.array(tilt), np.array(rate)
    # MuJoCo's implicit-fast Euler: q_k = q_{k-1} + dt v_k, so the backward difference is the rate at v_k
    # (up to the tilt's curvature over one step, ~dt/2 |d rate/dt|); reading the torso's world omega_xy as
    # the tilt rate instead would be off by ~1 rad/s here (the waist yaws at up to 4.7 rad/s, tilted)
    fd = (tilt[1:] - tilt[:-1]) / dt
    assert np.abs(rate).max() > 1.0  # the torso really turned
    np.testing.assert_allclose(rate[1:], fd, atol=0.015)
