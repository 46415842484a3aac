"""The analytic capturability bound: the paper's numbers, closed-form cases, the oblique combination."""

import math

import numpy as np
import pytest

from surena_sim.state import RobotParams
from surena_sim.stress.bound import (
    capturability_bound,
    flywheel_cp_margin,
    max_force_1d,
    ray_distance,
)
from surena_sim.support import SupportPolygon

ROBOT = RobotParams.table_i()
ROCK = SupportPolygon.from_points(np.array([[0.3, -0.1]]))
FOOT = SupportPolygon.rectangle(np.array([0.3, -0.1]), 0.25, 0.15)
BEAM = SupportPolygon.from_points(np.array([[0.175, -0.1], [0.425, -0.1]]))


def test_paper_numbers():
    w = ROBOT.omega_radps
    assert flywheel_cp_margin(190.0, 1.5, 11.0, 98.0, 9.81, w) == pytest.approx(0.085, abs=0.001)
    assert capturability_bound(ROBOT, ROCK, 0.0, 0.05).max_force_N == pytest.approx(660, rel=0.01)
    assert capturability_bound(ROBOT, FOOT, 0.0, 0.05, torque_limit_Nm=0.0).max_force_N == pytest.approx(
        970, rel=0.01
    )
    assert capturability_bound(ROBOT, FOOT, 0.0, 0.05).max_force_N == pytest.approx(1630, rel=0.01)


def test_flywheel_margin_closed_form():
    tau, theta, inertia, m, g, w = 150.0, 1.2, 7.0, 80.0, 9.81, 3.3
    t1 = math.sqrt(theta * inertia / tau)
    # the CP shift of bang-bang +tau for t1, -tau for t1, integrated directly
    ts = np.linspace(0.0, 2 * t1, 200001)
    torque = np.where(ts < t1, tau, -tau)
    shift = np.trapezoid(w * np.exp(-w * ts) * torque / (m * g), ts)
    assert flywheel_cp_margin(tau, theta, inertia, m, g, w) == pytest.approx(shift, rel=1e-4)
    assert flywheel_cp_margin(0.0, theta, inertia, m, g, w) == 0.0
    assert flywheel_cp_margin(tau, 0.0, inertia, m, g, w) == 0.0


@pytest.mark.parametrize("support", [ROCK, FOOT, BEAM], ids=["rock", "foot", "beam"])
@pytest.mark.parametrize("angle", [0.0, 90.0, 180.0, 270.0])
def test_axis_aligned_equals_the_1d_formula(support, angle):
    b = capturability_bound(ROBOT, support, angle, 0.05)
    u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    d = support.margin_along(u)
    d_fw = b.flywheel_margin_m[0] if angle in (0.0, 180.0) else b.flywheel_margin_m[1]
    assert b.max_force_N == pytest.approx(
        max_force_1d(d + d_fw, 0.05, ROBOT.mass_kg, ROBOT.omega_radps), rel=1e-7
    )


def test_torque_zero_gives_the_ankle_only_formula():
    b = capturability_bound(ROBOT, FOOT, 90.0, 0.1, torque_limit_Nm=0.0)
    w = ROBOT.omega_radps
    assert b.max_force_N == pytest.approx(ROBOT.mass_kg * w**2 * 0.075 / (1 - math.exp(-w * 0.1)), rel=1e-12)
    assert capturability_bound(ROBOT, ROCK, 30.0, 0.05, torque_limit_Nm=0.0).max_force_N == 0.0


def test_per_axis_inertia():
    robot = RobotParams(mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(4.0, 11.0))
    b = capturability_bound(robot, ROCK, 0.0, 0.05)
    w = robot.omega_radps
    assert b.flywheel_margin_m[0] == pytest.approx(
        flywheel_cp_margin(190, 1.5, 11.0, 98, 9.81, w)
    )  # x from I_y
    assert b.flywheel_margin_m[1] == pytest.approx(
        flywheel_cp_margin(190, 1.5, 4.0, 98, 9.81, w)
    )  # y from I_x
    assert capturability_bound(robot, ROCK, 90.0, 0.05).max_force_N < b.max_force_N


def test_impulse_view():
    """Longer pushes need less force but carry more impulse; short pushes tend to J = m omega d."""
    durations = [0.005, 0.02, 0.05, 0.1, 0.3]
    forces = [capturability_bound(ROBOT, ROCK, 0.0, dt).max_force_N for dt in durations]
    impulses = [capturability_bound(ROBOT, ROCK, 0.0, dt).max_impulse_Ns for dt in durations]
    assert all(np.diff(forces) < 0) and all(np.diff(impulses) > 0)
    b = capturability_bound(ROBOT, ROCK, 0.0, 1e-6)
    assert b.max_impulse_Ns == pytest.approx(ROBOT.mass_kg * ROBOT.omega_radps * b.total_margin_m, rel=1e-5)


def test_oblique_is_the_minkowski_sum_ray():
    """Oblique pushes: s u must lie in polygon + flywheel box.

    For these supports (a point, an axis-aligned rectangle, a segment along x) the sum is the rectangle
    [-ax, ax] x [-ay, ay]: the ray distance is min(ax/|ux|, ay/|uy|).
    """
    rng = np.random.default_rng(0)
    for support, (hx, hy) in ((ROCK, (0.0, 0.0)), (FOOT, (0.125, 0.075)), (BEAM, (0.125, 0.0))):
        for angle in rng.uniform(0, 360, 8):
            b = capturability_bound(ROBOT, support, angle, 0.05)
            u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
            ax, ay = hx + b.flywheel_margin_m[0], hy + b.flywheel_margin_m[1]
            expected = min(ax / max(abs(u[0]), 1e-15), ay / max(abs(u[1]), 1e-15))
            assert b.total_margin_m == pytest.approx(expected, rel=1e-6)
            # never more than the support function of the sum
            assert (
                b.total_margin_m
                <= support.margin_along(u)
                + abs(u[0]) * b.flywheel_margin_m[0]
                + abs(u[1]) * b.flywheel_margin_m[1]
                + 1e-9
            )


def test_ray_distance_segment_and_outside():
    seg = np.array([[-0.1, 0.0], [0.2, 0.0]])
    assert ray_distance(seg, np.array([1.0, 0.0])) == pytest.approx(0.2)
    assert ray_distance(seg, np.array([0.0, 1.0])) == 0.0
    square = np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])
    assert ray_distance(square, np.array([1.0, 0.0])) == 0.0


def test_result_is_typed_and_serialisable():
    import json

    b = capturability_bound(ROBOT, FOOT, 45.0, 0.05)
    with pytest.raises(AttributeError):
        b.max_force_N = 1.0
    d = json.loads(json.dumps(b.to_dict()))
    assert d["angle_deg"] == 45.0 and len(d["flywheel_margin_m"]) == 2 and d["mass_kg"] == 98.0
