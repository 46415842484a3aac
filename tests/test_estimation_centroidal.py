"""The centroidal estimator: CoM velocity and angular momentum fused with the ankle F/T momentum rates.

Checked against closed forms (a constant force input integrates to ``v0 + a t``; a constant external force
is found), against independent physics (the F/T momentum rate against the finite difference of
Pinocchio's centroidal momentum on MuJoCo's true state, the push added), and closed loop against the
simulator's truth.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from surena_sim.controller import build_controller
from surena_sim.errors import ScenarioError
from surena_sim.estimation.centroidal import CentroidalEstimator, CentroidalNoise
from surena_sim.plants import make_plant, robot_params_for
from surena_sim.runner import resolve_scenario, simulate, summarize
from surena_sim.scenario import load_scenario, scenario_from_dict, scenario_to_dict

G = np.array([0.0, 0.0, -9.81])
M = 98.0
DT = 0.001
QUIET = CentroidalNoise(
    com_position_std=1e6,
    com_velocity_std=math.inf,
    force_walk_std=1e-9,
    momentum_std=1e6,
    moment_walk_std=1e-9,
)


def test_a_constant_force_input_gives_the_integrated_velocity() -> None:
    """No informative measurement: the filter integrates the F/T input. After 1 s of a ground reaction
    ``m (a - g)`` the velocity is ``v0 + a t`` (closed form, to 1e-9), the position ``c0 + v0 t + a t^2 / 2``
    to within the semi-implicit step's ``a dt t / 2``; a constant moment gives ``h0 + tau t``."""
    f = CentroidalEstimator(DT, G, QUIET)
    c0, v0, h0 = np.array([0.1, -0.2, 0.75]), np.array([0.05, 0.0, -0.01]), np.array([1.0, -2.0, 0.5])
    a, tau = np.array([0.3, -0.7, 0.2]), np.array([4.0, -3.0, 1.0])
    f.reset(0.0, c0, v0, h0)
    n = 1000
    for k in range(1, n + 1):
        st = f.update(k * DT, np.zeros(3), np.zeros(3), np.zeros(3), M * (a - G), tau, M)
    t = n * DT
    np.testing.assert_allclose(st.com_velocity_in_world, v0 + a * t, atol=1e-9)
    closed = c0 + v0 * t + 0.5 * a * t * t
    assert np.all(np.abs(st.com_in_world - closed) <= 0.5 * np.abs(a) * DT * t + 1e-9)
    np.testing.assert_allclose(st.angular_momentum_about_com_in_world, h0 + tau * t, atol=1e-9)
    np.testing.assert_allclose(st.external_force_in_world, 0.0, atol=1e-9)


def _push_trajectory(n: int, force: np.ndarray, moment: np.ndarray, start: int) -> tuple:
    """Closed-form truth: standing still, then a constant external force / moment from tick ``start``."""
    t = np.arange(n + 1) * DT
    on = np.clip(t - start * DT, 0.0, None)
    c = np.array([0.0, 0.0, 0.75]) + 0.5 * np.outer(on * on, force / M)
    v = np.outer(on, force / M)
    h = np.outer(on, moment)
    return t, c, v, h


def test_an_external_force_and_moment_are_found_from_the_kinematics() -> None:
    """The ground reaction stays ``m g`` (the F/T sensors do not see a push) while a 140 N / 30 N m push acts
    from 0.1 s; exact kinematic measurements: 0.2 s into the push the estimated external force is within
    5 % of it, the velocity within 1 mm/s and the momentum within 0.05 N m s of the closed form."""
    force, moment = np.array([140.0, -100.0, 0.0]), np.array([30.0, 0.0, -10.0])
    n, start = 300, 100
    t, c, v, h = _push_trajectory(n, force, moment, start)
    f = CentroidalEstimator(DT, G)
    for k in range(n + 1):
        st = f.update(t[k], c[k], v[k], h[k], -M * G, np.zeros(3), M)
    np.testing.assert_allclose(st.external_force_in_world, force, atol=0.05 * np.linalg.norm(force))
    np.testing.assert_allclose(st.com_velocity_in_world, v[-1], atol=1e-3)
    np.testing.assert_allclose(st.external_moment_about_com_in_world, moment, atol=0.05 * 30.0)
    np.testing.assert_allclose(st.angular_momentum_about_com_in_world, h[-1], atol=0.05)


def test_noisy_kinematics_are_smoothed_by_the_ft_input() -> None:
    """A known force profile (a 0.3 s swing of the ground reaction) integrated in closed form is the truth;
    the kinematic velocity and momentum measurements carry 20 mm/s and 0.3 N m s of white noise, the F/T
    input 1 N / 1 N m: the fused velocity's rms error is under 0.45 of the measurement noise (the external
    force state, a random walk fast enough to learn a push in ~20 ms, follows part of it), the momentum's
    under a third of its noise."""
    rng = np.random.default_rng(3)
    n = 3000
    t = np.arange(n + 1) * DT
    accel = np.zeros((n + 1, 3))
    accel[:, 0] = 0.5 * np.sin(2 * math.pi * t / 0.3)
    rate = np.zeros((n + 1, 3))
    rate[:, 1] = 5.0 * np.cos(2 * math.pi * t / 0.5)
    # semi-implicit Euler truth, the input of tick k acting over (k-1, k]
    v = np.zeros((n + 1, 3))
    c = np.zeros((n + 1, 3))
    h = np.zeros((n + 1, 3))
    c[0, 2] = 0.75
    for k in range(1, n + 1):
        v[k] = v[k - 1] + DT * accel[k]
        c[k] = c[k - 1] + DT * v[k]
        h[k] = h[k - 1] + DT * rate[k]
    f = CentroidalEstimator(DT, G)
    ev, eh = [], []
    for k in range(n + 1):
        st = f.update(
            t[k],
            c[k] + rng.normal(0.0, 5e-4, 3),
            v[k] + rng.normal(0.0, 0.02, 3),
            h[k] + rng.normal(0.0, 0.3, 3),
            M * (accel[k] - G) + rng.normal(0.0, 1.0, 3),
            rate[k] + rng.normal(0.0, 1.0, 3),
            M,
        )
        if k > 500:
            ev.append(st.com_velocity_in_world - v[k])
            eh.append(st.angular_momentum_about_com_in_world - h[k])
    rms_v = float(np.sqrt(np.mean(np.square(ev))))
    rms_h = float(np.sqrt(np.mean(np.square(eh))))
    assert rms_v < 0.45 * 0.02, rms_v
    assert rms_h < 0.3 / 3.0, rms_h


def test_bad_noise_settings_raise() -> None:
    with pytest.raises(ValueError, match="com_position_std"):
        CentroidalNoise(com_position_std=0.0)
    with pytest.raises(ValueError, match="period_s"):
        CentroidalEstimator(0.0)


def _closed_loop(scenario: str, overrides: list[str], noise: CentroidalNoise | None = None) -> tuple:
    """Run ``scenario`` in closed loop; returns the per-tick rows and the summary."""
    sc = resolve_scenario(scenario, None, overrides, None)
    robot = robot_params_for(sc)
    ctrl = build_controller(sc.controller.name, sc.controller.params, robot)
    plant = make_plant(sc, oracle=False, robot=robot)
    if noise is not None:
        plant.centroidal = CentroidalEstimator(plant.control_period_s, plant.model.opt.gravity, noise)
    rows = []
    step = plant.step

    def recording_step(command, pushes):
        sample = step(command, pushes)
        est = sample.estimate
        truth = sample.true_state if sample.true_state is not None else est
        rows.append(
            (
                est.time_s,
                np.asarray(est.com_velocity_in_world) - truth.com_velocity_in_world,
                np.asarray(est.angular_momentum_about_com_in_world)
                - truth.angular_momentum_about_com_in_world,
                truth.linear_momentum_in_world.copy(),
                truth.angular_momentum_about_com_in_world.copy(),
                est.ground_reaction_force_in_world.copy(),
                est.angular_momentum_rate_about_com_in_world.copy(),
                sample.push_force_in_world.copy(),
                plant.estimator.mass_kg,
            )
        )
        return sample

    plant.step = recording_step
    rec = simulate(sc, ctrl, plant)
    return rows, summarize(sc, sc.controller.name, plant.name, rec)


def _only_the_short_end_fails(summary: dict) -> None:
    """A run cut short after the push: every check holds but the torso's end-state tilt (on the rock the upper
    body is back below 0.1 rad 3.6 s after the push, `cp_mpc`'s point-support momentum weight) and the
    duration (a short run is not judged)."""
    cut_short = {"full_duration", "final_torso_tilt"}
    failed = [name for name, ok in summary["checks"].items() if not ok and name not in cut_short]
    assert not failed, summary["failure"]


@pytest.mark.slow
def test_ft_momentum_rate_matches_pinocchio_on_the_simulated_state_through_a_paper_push() -> None:
    """The oracle run of paper-rock (MuJoCo's state, Pinocchio's momentum on it, noise-free F/T): the F/T
    ground reaction plus weight plus the push is the finite difference of the linear momentum within 1 N,
    the F/T moment about the CoM that of the angular momentum within 0.5 N m, every tick of the run: the
    feet below the sensors (3.5 kg each, compensated statically, their acceleration neglected) are
    negligible against the 960 N the robot weighs and the 140 N push."""
    rows, summary = _closed_loop(
        "paper-rock", ['estimator.name="ground_truth"', "duration=3.0", "sim.allow_short=true"]
    )
    _only_the_short_end_fails(summary)
    t = np.array([r[0] for r in rows])
    p = np.array([r[3] for r in rows])
    h = np.array([r[4] for r in rows])
    grf = np.array([r[5] for r in rows])
    moment = np.array([r[6] for r in rows])
    push = np.array([r[7] for r in rows])
    mass = rows[0][8]
    dt = np.diff(t)[:, None]
    linear = (np.diff(p, axis=0) / dt) - (grf[1:] + mass * G + push[1:])
    angular = (np.diff(h, axis=0) / dt) - moment[1:]
    assert np.abs(push).max() > 100.0  # the push acted in the window compared
    assert np.abs(linear).max() < 1.0, np.abs(linear).max()
    assert np.abs(angular).max() < 0.5, np.abs(angular).max()


@pytest.mark.slow
def test_noise_free_sensors_fused_estimate_tracks_the_truth_on_quiet_stance_and_a_paper_push() -> None:
    """Ideal sensors on paper-rock with the default tuning (the F/T path carries the velocity; the kinematic
    velocity is trusted to 0.03 m/s only): no check fails in the 3.5 s run but the end-state tilt; the CoM
    velocity is within 6.5 mm/s of the truth over the push (the push is learned from the kinematics,
    measured 5.0) and within 0.5 mm/s before it and after 2.25 s (measured 0.23 before, 0.37 after; at 2.0 s
    0.51 since the MPC's CP weight brings the CP back faster, with the body still accelerating there); the
    angular momentum within 0.07 N m s throughout (measured 0.036 while the torso's return took 1.75 s, 0.064
    since the point-support momentum weight slowed it to 3.6 s: the error grows with the upper body's motion,
    the estimator is the same)."""
    rows, summary = _closed_loop("paper-rock", ["duration=3.5", "sim.allow_short=true"], CentroidalNoise())
    _only_the_short_end_fails(summary)
    t = np.array([r[0] for r in rows])
    ev = np.array([np.linalg.norm(r[1]) for r in rows])
    eh = np.array([np.linalg.norm(r[2]) for r in rows])
    quiet = (t < 1.0) | (t > 2.25)
    assert ev[quiet].max() < 5e-4, ev[quiet].max()
    assert ev.max() < 6.5e-3, ev.max()
    assert eh.max() < 0.07, eh.max()


def test_centroidal_key_round_trips_and_bad_values_are_one_line() -> None:
    sc = load_scenario("paper-rock", ['estimator.centroidal="kinematic"'])
    assert sc.estimator.centroidal == "kinematic"
    assert scenario_from_dict(scenario_to_dict(sc), source=sc.source) == sc
    assert load_scenario("paper-rock").estimator.centroidal == "ft_fusion"
    with pytest.raises(ScenarioError, match=r"estimator.centroidal: unknown centroidal estimate 'x'") as info:
        load_scenario("paper-rock", ['estimator.centroidal="x"'])
    assert "\n" not in str(info.value)
