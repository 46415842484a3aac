"""The MPC's model: exact discretisation vs a fine integration, condensing vs stepping, horizon steps."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from surena_controllers.cp_mpc.model import (
    XI,
    AxisModel,
    F,
    build_prediction,
    horizon_steps,
    step_matrices,
)

from surena_sim.state import RobotParams

ROBOT = RobotParams.table_i()


def model(**kw):
    base = dict(omega_radps=ROBOT.omega_radps, mass_kg=98.0, gravity_mps2=9.81, inertia_kgm2=11.0)
    base.update(kw)
    return AxisModel(**base)


@pytest.mark.parametrize("push_model", ["decay", "hold"])
@pytest.mark.parametrize("flywheel", [True, False])
def test_zoh_matches_fine_integration(push_model, flywheel):
    m = model(with_flywheel=flywheel, push_model=push_model, push_decay_s=0.04)
    A, B = m.continuous()
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=m.n_states) * np.array([0.05, 0.05, 0.05, 50, 300, 10, 0.5][: m.n_states])
    u = np.array([0.3, 400.0])
    T = 0.037
    Ad, Bd = m.discrete(T)
    sol = solve_ivp(lambda t, x: A @ x + B @ u, (0, T), x0, rtol=1e-12, atol=1e-14, method="DOP853")
    np.testing.assert_allclose(Ad @ x0 + Bd @ u, sol.y[:, -1], rtol=1e-9, atol=1e-11)


def test_push_acts_with_factor_T():
    # erratum 1: over one step a push F moves xi by about T F / (m omega), not F / (m omega)
    m = model(push_model="hold")
    Ad, _ = m.discrete(0.01)
    expected = 0.01 / (98.0 * ROBOT.omega_radps)
    assert Ad[XI, F] == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize("first", [0.05, 0.01, 0.003])
def test_horizon_steps(first):
    steps = horizon_steps(1.5, 30, first)
    assert steps.shape == (30,)
    assert steps.sum() == pytest.approx(1.5, rel=1e-12)
    assert steps[0] == pytest.approx(first, rel=1e-6)
    assert np.all(np.diff(steps) >= -1e-15)


def test_horizon_steps_rejects_bad_first_step():
    with pytest.raises(ValueError):
        horizon_steps(1.5, 30, 0.06)


@pytest.mark.parametrize("push_model", ["decay", "first_step", "hold"])
def test_condensed_prediction_equals_stepping(push_model):
    m = model(push_model=push_model)
    steps = horizon_steps(1.5, 30, 0.01)
    pred = build_prediction(m, steps)
    mats = step_matrices(m, steps)
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = rng.normal(size=m.n_states)
        U = rng.normal(size=(30, 2)) * np.array([1.0, 100.0])
        X = (pred.phi @ x + pred.gamma @ U.ravel()).reshape(30, m.n_states)
        for k, (Ad, Bd) in enumerate(mats):
            x = Ad @ x + Bd @ U[k]
            np.testing.assert_allclose(X[k], x, rtol=1e-10, atol=1e-10 * (1 + np.abs(x).max()))


def test_first_step_push_model_drops_the_push_after_one_step():
    m = model(push_model="first_step")
    pred = build_prediction(m, np.full(30, 0.05))
    x0 = np.zeros(7)
    x0[F] = 100.0
    X = (pred.phi @ x0).reshape(30, 7)
    assert X[0, XI] > 0
    np.testing.assert_allclose(X[:, F], 0.0)
    # after the first step the CP only diverges from what the push did in step 0
    Ad, _ = m.discrete(0.05)
    assert X[1, XI] == pytest.approx(Ad[XI, XI] * X[0, XI] + Ad[XI, 0] * X[0, 0], rel=1e-12)
