"""The kinematic-inertial estimator's quantised-encoder joint filter (issue 10) against an exact trajectory.

The reference is independent of the filter: a joint trajectory integrated here (MuJoCo's semi-implicit
rule), its positions rounded to 14-bit counts, and the naive finite difference of the same counts.
"""

from __future__ import annotations

import math

import numpy as np

from surena_sim.estimation.kinematic_inertial import KinematicInertialEstimator
from surena_sim.scene import build_scene

RESOLUTION = 2 * math.pi / 2**14  # a 14-bit encoder, [rad per count]


def _joint_run(qdd_of_t, planned_of_t, seconds: float, **kw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate every joint with ``qdd_of_t`` (semi-implicit, 1 kHz), quantise, filter with the planned
    accelerations ``planned_of_t``; return the times, the true and the filtered velocities, ``(n, nj)``."""
    scene = build_scene("rock", "right", 1.0, 0.001)
    est = KinematicInertialEstimator(scene, 0.001, encoder_resolution_rad=RESOLUTION, **kw)
    m = scene.model
    qpos0 = m.key_qpos[0].copy() if m.nkey else np.zeros(m.nq)
    est.reset(qpos0, np.zeros(m.nv))
    nj = m.nq - 7
    q, qd = qpos0[7:].copy(), np.zeros(nj)
    times, true_v, est_v = [], [], []
    dt = 0.001
    for k in range(round(seconds / dt)):
        t = k * dt
        qdd = qdd_of_t(t) * np.ones(nj)
        qd = qd + dt * qdd
        q = q + dt * qd
        est.set_joint_acceleration_input(planned_of_t(t) * np.ones(nj))
        est._joint_filter(np.round(q / RESOLUTION) * RESOLUTION)
        times.append(t + dt)
        true_v.append(qd.copy())
        est_v.append(est._qd.copy())
    return np.array(times), np.array(true_v), np.array(est_v)


def test_joint_filter_with_the_planned_acceleration_beats_differentiating_the_counts() -> None:
    """A 2 Hz, 0.05 rad swing read by a 14-bit encoder: with the exact planned acceleration the filtered
    velocity is within 5 mrad/s rms of the truth (after 0.1 s), at least ten times better than the finite
    difference of the counts (about res / dt / sqrt(6) = 0.16 rad/s rms)."""
    w = 2 * math.pi * 2.0

    def qdd(t: float) -> float:
        return -0.05 * w * w * math.sin(w * t)

    t, v_true, v_est = _joint_run(qdd, qdd, 1.0)
    keep = t > 0.1
    rms = float(np.sqrt(np.mean((v_est[keep] - v_true[keep]) ** 2)))
    assert rms < 0.005, rms
    # the finite difference of the same quantised positions (an independent, naive estimate)
    scene_q = np.cumsum(v_true[:, 0]) * 0.001
    counts = np.round(scene_q / RESOLUTION) * RESOLUTION
    fd = np.diff(counts) / 0.001
    rms_fd = float(np.sqrt(np.mean((fd[100:] - v_true[1:, 0][100:]) ** 2)))
    assert rms < 0.1 * rms_fd, (rms, rms_fd)


def test_joint_filter_fades_onto_a_motion_that_was_not_planned() -> None:
    """An impact-like burst the plan does not know (200 rad/s^2 for 10 ms, 2 rad/s gained; the plan says
    0): with the innovation fade (its default gate, NIS 4) the filter's worst velocity error over the
    following 0.2 s is under 0.6 of the filter's without it (measured 0.57 vs 1.39 rad/s) and its mean error
    under half (0.022 vs 0.088), which lags behind on its 3 rad/s^2 process noise; the former gate (NIS 9)
    fades later and lags more (0.62 rad/s at worst, 0.027 mean)."""

    def qdd(t: float) -> float:
        return 200.0 if 0.2 <= t < 0.21 else 0.0

    def planned(t: float) -> float:
        return 0.0

    t, v_true, v_fade = _joint_run(qdd, planned, 0.4)
    _, _, v_plain = _joint_run(qdd, planned, 0.4, joint_innovation_gate=0.0)
    _, _, v_late = _joint_run(qdd, planned, 0.4, joint_innovation_gate=9.0)
    window = t > 0.2
    err_fade = np.abs(v_fade[window, 0] - v_true[window, 0])
    err_plain = np.abs(v_plain[window, 0] - v_true[window, 0])
    assert v_true[-1, 0] > 1.9  # the burst gave the joint 2 rad/s
    assert err_fade.max() < 0.6 * err_plain.max(), (err_fade.max(), err_plain.max())
    assert err_fade.mean() < 0.5 * err_plain.mean(), (err_fade.mean(), err_plain.mean())
    err_late = np.abs(v_late[window, 0] - v_true[window, 0])
    assert err_fade.max() < err_late.max() and err_fade.mean() < err_late.mean()
