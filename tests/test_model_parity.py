"""Pinocchio (built from the same MJCF) against MuJoCo at random configurations and velocities.

The free-flyer conventions differ (see surena_sim.robot): MuJoCo's base linear velocity is in the world frame,
Pinocchio's in the pelvis frame. With v = T qvel (T = blockdiag(R^T, I)), the mass matrices satisfy
M_mj = T^T M_pin T, generalized forces tau_mj = T^T tau_pin, and accelerations
a_pin = T qacc + (d/dt T) qvel, whose only non-zero block is the base linear one: -w x (R^T xdot).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb

N_SAMPLES = 24


@pytest.fixture(scope="module")
def models():
    mj = rb.load_mujoco_model()
    pm = rb.pinocchio_model()
    return mj, pm


def _random_state(mj: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    qpos = np.zeros(mj.nq)
    qpos[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    lo, hi = mj.jnt_range[1:, 0], mj.jnt_range[1:, 1]
    qpos[7:] = rng.uniform(lo, hi)
    qvel = rng.normal(scale=1.0, size=mj.nv)
    qacc = rng.normal(scale=2.0, size=mj.nv)
    return qpos, qvel, qacc


def _T(qpos: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, qpos[3:7])
    T = np.eye(len(qpos) - 1)
    T[0:3, 0:3] = R.reshape(3, 3).T
    return T


def test_joint_order_matches(models):
    mj, pm = models
    rb.check_joint_order(mj, pm)
    assert tuple(mj.joint(i).name for i in range(1, mj.njnt)) == rb.JOINT_NAMES
    assert tuple(mj.actuator(i).name for i in range(mj.nu)) == rb.ACTUATOR_NAMES
    # actuator i drives hinge dof 6 + i
    assert [int(mj.jnt_dofadr[mj.actuator_trnid[i, 0]]) for i in range(mj.nu)] == list(range(6, mj.nv))


def test_total_mass(models):
    mj, pm = models
    assert sum(i.mass for i in pm.inertias) == pytest.approx(mj.body_subtreemass[0], abs=1e-9)


def test_state_conversion_round_trip():
    rng = np.random.default_rng(3)
    mj = rb.load_mujoco_model()
    for _ in range(5):
        qpos, qvel, _ = _random_state(mj, rng)
        q = rb.mj_to_pin_q(qpos)
        np.testing.assert_allclose(rb.pin_to_mj_q(q), qpos, atol=1e-15)
        v = rb.mj_to_pin_v(qpos, qvel)
        np.testing.assert_allclose(v, _T(qpos) @ qvel, atol=1e-12)
        np.testing.assert_allclose(rb.pin_to_mj_v(q, v), qvel, atol=1e-12)
        np.testing.assert_allclose(rb.mj_to_pin_velocity_map(qpos), _T(qpos), atol=1e-15)


def test_com_mass_matrix_momentum_dynamics(models):
    mj, pm = models
    rng = np.random.default_rng(7)
    md = mujoco.MjData(mj)
    pd = pm.createData()
    root = mj.body(rb.ROOT_BODY).id
    mass = mj.body_subtreemass[root]
    for _ in range(N_SAMPLES):
        qpos, qvel, _qacc = _random_state(mj, rng)
        md.qpos[:], md.qvel[:] = qpos, qvel
        mujoco.mj_forward(mj, md)
        mujoco.mj_subtreeVel(mj, md)
        q, v = rb.mj_to_pin_q(qpos), rb.mj_to_pin_v(qpos, qvel)
        T = _T(qpos)

        # CoM
        np.testing.assert_allclose(pin.centerOfMass(pm, pd, q), md.subtree_com[root], atol=1e-9)

        # mass matrix (armature on the diagonal in both)
        M_mj = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, md, M_mj)
        M_pin = pin.crba(pm, pd, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(T.T @ M_pin @ T, M_mj, atol=1e-8)

        # centroidal momentum (about the CoM, world axes)
        hg = pin.computeCentroidalMomentum(pm, pd, q, v)
        np.testing.assert_allclose(hg.linear, mass * md.subtree_linvel[root], atol=1e-8)
        np.testing.assert_allclose(hg.angular, md.subtree_angmom[root], atol=1e-8)


def test_rnea_matches_mj_inverse(models):
    _, pm = models
    mj = rb.load_mujoco_model()  # a fresh copy: its flags are changed below
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # no contacts, no joint limits
    rng = np.random.default_rng(11)
    md = mujoco.MjData(mj)
    pd = pm.createData()
    damping = mj.dof_damping.copy()
    assert np.all(damping[6:] > 0)  # the model has joint damping: make sure it is accounted for
    for _ in range(N_SAMPLES):
        qpos, qvel, qacc = _random_state(mj, rng)
        md.qpos[:], md.qvel[:], md.qacc[:] = qpos, qvel, qacc
        mujoco.mj_inverse(mj, md)
        q, v = rb.mj_to_pin_q(qpos), rb.mj_to_pin_v(qpos, qvel)
        T = _T(qpos)
        w_body = qvel[3:6]
        a = T @ qacc
        a[0:3] -= np.cross(w_body, v[0:3])
        tau_pin = pin.rnea(pm, pd, q, v, a)  # includes armature * a, not damping
        # MuJoCo: qfrc_inverse = M qacc + bias - qfrc_passive (damping force -b qvel)
        tau_mj_expected = T.T @ tau_pin + damping * qvel
        np.testing.assert_allclose(md.qfrc_inverse, tau_mj_expected, atol=1e-7, rtol=1e-9)
