"""cp_mpc closed loop on the lipm plant: the paper's scenarios, the hip strategy's worth, the bound."""

import numpy as np
import pytest
from surena_controllers.cp_mpc import CpMpcController

from surena_sim.plants.lipm import LipmPlant, LipmRun, simulate
from surena_sim.scenario import Push, Scenario, SimSpec
from surena_sim.state import RobotParams
from surena_sim.stress.bound import capturability_bound
from surena_sim.support import SupportPolygon

ROBOT = RobotParams.table_i()
SUPPORTS = {
    "floor": SupportPolygon.rectangle(np.zeros(2), 0.25, 0.35),  # both feet at y = +-0.1, 0.15 wide
    "lumber": SupportPolygon.from_points(np.array([[-0.125, -0.1], [0.125, -0.1]])),  # line along x
    "rock": SupportPolygon.from_points(np.array([[0.0, -0.1]])),  # point
}
PUSH_START, DURATION = 1.0, 7.0  # the bundled scenarios: push at 1 s, 7 s in all (> 5 s after the push)


def run(terrain, force, params=None, duration=DURATION, push_duration=0.05) -> LipmRun:
    push = Push(PUSH_START, push_duration, (float(force[0]), float(force[1]), 0.0))
    scenario = Scenario(name="t", pushes=(push,), sim=SimSpec(plant="lipm", timestep=0.001))
    controller = CpMpcController(params or {}, ROBOT)
    plant = LipmPlant(scenario, ROBOT, SUPPORTS[terrain], 0.001, oracle=controller.wants_oracle)
    return simulate(plant, controller, (push,), duration)


def cp_error_at(r: LipmRun, t: float) -> float:
    i = min(int(np.searchsorted(r.time_s, t)), len(r.time_s) - 1)
    return float(np.linalg.norm(r.cp[i] - r.xi_ref))


@pytest.mark.parametrize(
    ("terrain", "force"),
    [("floor", (360.0, 140.0)), ("lumber", (350.0, 100.0)), ("rock", (140.0, 100.0))],
    ids=["double-support", "lumber", "rock"],
)
def test_paper_scenarios_recover(terrain, force):
    r = run(terrain, force)
    assert r.failure is None
    assert r.recovered()
    support = r.support
    # the CP returns to the support centre within the 1.5 s horizon after the push
    assert cp_error_at(r, PUSH_START + 0.05 + 1.5) < 0.02
    # the CoP never leaves the polygon (the plant would clip it: check the command too)
    assert max(support.distance_outside(p) for p in r.cop_cmd) < 1e-6
    cp_out = np.array([support.distance_outside(p) for p in r.cp])
    cmp_out = np.array([support.distance_outside(p) for p in r.cmp])
    if support.kind == "area":
        # the CMP leaves the polygon only when the CP is outside it
        assert np.all(cmp_out[cp_out < 1e-4] < 1e-3)
    else:
        # on a point or a line the torso's return needs torque, so the CMP leaves while the CP is on the
        # contact (bringing the upper body back is exactly that: NOTES section 5); it is bounded by tau / Fz
        assert cmp_out.max() <= 190.0 / ROBOT.weight_N + 1e-9
        assert cmp_out.max() > 0.01
    assert np.abs(r.torque).max() <= 190.0 + 1e-9


def test_double_support_push_uses_the_ankle_only():
    """The paper's 'human-like' claim: a push whose CP stays inside the polygon gets no hip torque.
    (360 N for 0.05 s moves the CP ~5 cm, inside the feet: NOTES erratum 2.)"""
    r = run("floor", (360.0, 140.0), duration=4.0)
    assert max(r.support.distance_outside(p) for p in r.cp) == 0.0
    assert np.abs(r.torque_cmd).max() < 1.0
    assert np.abs(r.cop - r.xi_ref).max() > 0.02  # the ankle did the work


def test_line_and_point_contacts_use_the_hip():
    r = run("rock", (140.0, 100.0), duration=3.0)
    peak = np.abs(r.torque_cmd).max(axis=0)
    assert peak[0] > 10.0 and peak[1] > 10.0  # both axes need the flywheel on a point


@pytest.mark.parametrize(("terrain", "force"), [("rock", (140.0, 100.0)), ("lumber", (0.0, 100.0))])
def test_without_the_hip_the_same_controller_fails(terrain, force):
    assert run(terrain, force).recovered()
    r = run(terrain, force, {"torque_limit": 0.0}, duration=4.0)
    assert not r.recovered() and r.failure is not None and r.failure.startswith("fell")


@pytest.mark.parametrize("angle", [0.0, 45.0, 90.0, 135.0])
def test_point_contact_capacity_against_the_bound(angle):
    """Physics check and capacity goal: a push 2 % above the analytic bound is never recovered; 0.85 of it is
    (the bisected maximum is ~0.94 of the bound, see H2_FIGURES.md)."""
    bound = capturability_bound(ROBOT, SUPPORTS["rock"], angle, 0.05).max_force_N
    u = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
    assert run("rock", 0.85 * bound * u).recovered()
    assert not run("rock", 1.02 * bound * u, duration=3.0).recovered()


def test_a_diagonal_push_splits_the_disc_and_stays_inside_it():
    """On a diagonal the angle limit is a disc: cp_mpc splits it between its axes and the lean stays in it.

    With the box on the angle instead, the same controller (told box) plans 1.5 rad on each axis and the
    plant, whose limit is the disc, reports the lean past it.
    """
    angle = 45.0
    bound = capturability_bound(ROBOT, SUPPORTS["rock"], angle, 0.05)
    assert bound.split_deg == pytest.approx(45.0, abs=1.0)  # Table I: equal inertias
    u = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
    r = run("rock", 0.9 * bound.max_force_N * u)
    assert r.recovered()
    lean = np.hypot(r.flywheel_angle[:, 0], r.flywheel_angle[:, 1])
    assert lean.max() <= ROBOT.flywheel.angle_rad[0] and lean.max() > 1.2  # the disc used, not left
    boxed = run("rock", 0.9 * bound.max_force_N * u, {"angle_limit_shape": "box"}, duration=3.0)
    assert not boxed.recovered() and "angle limit" in (boxed.failure or "")


@pytest.mark.slow
def test_after_a_push_near_the_limit_the_cp_comes_back_within_3_s():
    """0.88 of the bound on the floor: the hip strategy leaves the CP near the edge with the flywheel leaning;
    the default weights bring the CP back (within 2 cm) 2 s after the push (without the CP-inside rows 4 cm
    off then, back by 3 s). Table I's CP and torque-rate weights (with the CoP weight as small) return the
    flywheel first and, without the rows, leave the CP on the edge for 3 s; with them it is back by then."""
    bound = capturability_bound(ROBOT, SUPPORTS["floor"], 0.0, 0.05).max_force_N
    after = PUSH_START + 0.05
    r = run("floor", (0.88 * bound, 0.0))
    assert r.recovered()
    assert np.abs(r.flywheel_angle[:, 1]).max() > 1.0  # the hip strategy was needed
    assert cp_error_at(r, after + 2.0) < 0.02
    no_rows = run("floor", (0.88 * bound, 0.0), {"cp_inside_margin": None})
    assert cp_error_at(no_rows, after + 2.0) > 0.03 and cp_error_at(no_rows, after + 3.0) < 0.02
    table_i_weights = {"w_cp": [1.0, 1.0], "w_torque_rate": [3.0, 1.0], "w_cop": [1.0, 1.0]}
    table_i = run("floor", (0.88 * bound, 0.0), {**table_i_weights, "cp_inside_margin": None})
    assert cp_error_at(table_i, after + 3.0) > 0.05
    assert cp_error_at(run("floor", (0.88 * bound, 0.0), table_i_weights), after + 3.0) < 0.02


def test_the_residual_rate_is_zero_where_the_flywheel_is_the_model():
    """On the lipm plant the torso is the model's flywheel (``theta_dot = H / I`` exactly): the residual rate
    correction adds nothing and the run is the default's, bit for bit."""
    force = (300.0, 120.0)
    base = run("lumber", force, duration=2.0)
    corrected = run("lumber", force, {"flywheel_rate_residual": 0.3}, duration=2.0)
    assert np.abs(base.flywheel_angle).max() > 0.1  # the hip strategy acted
    np.testing.assert_array_equal(corrected.torque_cmd, base.torque_cmd)
    np.testing.assert_array_equal(corrected.cop_cmd, base.cop_cmd)
