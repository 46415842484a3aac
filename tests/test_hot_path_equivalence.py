"""The per-tick fast paths (issue 12) against the straightforward computations they replace.

Each fast path (a LAPACK call without its set-up, in-place model writes, a per-tick memo) must give the
same bits as the plain call; the memo is checked at states taken from a closed-loop run on each terrain.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from surena_sim import robot as rb
from surena_sim.controller import build_controller
from surena_sim.estimation import kinematic_inertial as ki
from surena_sim.estimation.adaptation import ModelAdaptation
from surena_sim.plants import robot_params_for
from surena_sim.plants.mujoco import MujocoPlant
from surena_sim.scenario import Push, Scenario, StanceSpec, TerrainSpec


@pytest.fixture(scope="module", params=[("floor", "both"), ("rock", "right"), ("lumber", "left")])
def pushed_plant(request):
    """A plant 0.25 s into a sideways push, with its controller (feet loaded, the base moving)."""
    terrain, support = request.param
    scenario = Scenario(
        name="hot-path",
        duration=1.0,
        terrain=TerrainSpec(kind=terrain),
        stance=StanceSpec(support=support),
        pushes=(Push(start=0.05, duration=0.05, force=(60.0, 90.0, 0.0)),),
    )
    plant = MujocoPlant(scenario)
    ctrl = build_controller("cp_mpc", {}, robot_params_for(scenario))
    est = plant.reset()
    ctrl.reset(est)
    for _ in range(250):
        est = plant.step(ctrl.step(est), scenario.pushes).estimate
    return plant


def test_kalman_gain_solve_is_numpy_solve() -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        a = rng.normal(size=(6, 6))
        a = a @ a.T + 6 * np.eye(6)
        b = rng.normal(size=(6, 6))
        np.testing.assert_array_equal(ki._solve(a, b), np.linalg.solve(a, b))
    with pytest.raises(np.linalg.LinAlgError):
        with np.errstate(invalid="ignore", divide="ignore"):
            ki._solve(np.zeros((6, 6)), np.eye(6))


def test_adaptation_in_place_equals_new_inertias() -> None:
    """Writing mass, inertia and the trunk lever in place gives the model pin.Inertia(m s, c, I s) gives."""
    robot = rb.default_robot()
    model = rb.pinocchio_model().copy()
    reference = rb.pinocchio_model().copy()
    adapt = ModelAdaptation(model, robot.torso_body, 9.81, 1e-3)
    adapt.mass_scale = 1.0731
    adapt.trunk_offset_in_body = np.array([0.004, -0.011, 0.002])
    adapt._apply()
    trunk = adapt._trunk_joint
    for j, (mass, lever, inertia) in enumerate(adapt._nominal):
        if j == 0:
            continue
        if j == trunk:
            lever = lever + adapt._trunk_rotation_in_joint @ adapt.trunk_offset_in_body
        reference.inertias[j] = pin.Inertia(mass * 1.0731, lever, inertia * 1.0731)
    for got, want in zip(model.inertias, reference.inertias, strict=True):
        np.testing.assert_array_equal(got.toDynamicParameters(), want.toDynamicParameters())
    assert sum(i.mass for i in model.inertias) == pytest.approx(1.0731 * adapt.nominal_mass_kg)


def test_corner_memo_gives_the_corners_of_each_state(pushed_plant) -> None:
    """Within one estimate the memo serves each (state, sole) once; it is off outside it."""
    plant = pushed_plant
    tracker = plant.tracker
    assert tracker.corner_memo is None
    sole = plant.scene.sole_geom_ids[plant.scene.stance_sides[0]]
    sense, truth = plant._sense_data, plant.data
    fresh = {id(d): tracker.sole_corners_in_world(d, sole).copy() for d in (sense, truth)}
    tracker.corner_memo = {}
    try:
        for d in (sense, truth, sense):
            np.testing.assert_array_equal(tracker.sole_corners_in_world(d, sole), fresh[id(d)])
        assert len(tracker.corner_memo) == (1 if sense is truth else 2)
    finally:
        tracker.corner_memo = None
    # the corners are where the sole box's bottom face is
    R = truth.geom_xmat[sole].reshape(3, 3)
    half = plant.model.geom_size[sole]
    corner = truth.geom_xpos[sole] + R @ np.array([half[0], half[1], -half[2]])
    assert np.min(np.linalg.norm(fresh[id(truth)] - corner, axis=1)) < 1e-12
