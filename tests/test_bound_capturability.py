"""The analytic capturability bound: the paper's numbers, closed-form cases, the oblique combination."""

import math
from dataclasses import replace

import numpy as np
import pytest

from surena_sim.flywheel import FlywheelLimits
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
BOX = FlywheelLimits(angle_shape="box", torque_shape="box")
ROBOT_BOX = RobotParams(mass_kg=98.0, com_height_m=0.75, flywheel_limits=BOX)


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
    robot = RobotParams(
        mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(4.0, 11.0), flywheel_limits=BOX
    )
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
            b = capturability_bound(ROBOT_BOX, support, angle, 0.05)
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


def test_disc_angle_on_a_diagonal_is_the_equal_split():
    """Point contact, equal inertias and limits, 45 deg: the best split gives each axis theta / sqrt(2)."""
    robot = RobotParams(mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(11.0, 11.0))
    assert robot.flywheel.angle_shape == "disc" and robot.flywheel.torque_shape == "box"
    w = robot.omega_radps
    b = capturability_bound(robot, ROCK, 45.0, 0.05)
    d = flywheel_cp_margin(190.0, 1.5 / math.sqrt(2.0), 11.0, 98.0, 9.81, w)
    assert b.total_margin_m == pytest.approx(math.sqrt(2.0) * d, rel=1e-6)
    assert b.split_deg == pytest.approx(45.0, abs=0.1)
    # the box lets both axes use the whole 1.5 rad: larger on the diagonal, equal on the axes
    box = capturability_bound(replace(robot, flywheel_limits=BOX), ROCK, 45.0, 0.05)
    d_box = flywheel_cp_margin(190.0, 1.5, 11.0, 98.0, 9.81, w)
    assert box.total_margin_m == pytest.approx(math.sqrt(2.0) * d_box, rel=1e-7)
    assert box.max_force_N > b.max_force_N
    for angle in (0.0, 90.0, 180.0, 270.0):
        assert capturability_bound(robot, ROCK, angle, 0.05).max_force_N == pytest.approx(
            capturability_bound(replace(robot, flywheel_limits=BOX), ROCK, angle, 0.05).max_force_N, rel=1e-9
        )


def test_disc_torque_and_angle_on_a_diagonal():
    """Both discs, equal limits: on the diagonal each axis gets tau / sqrt(2) and theta / sqrt(2)."""
    limits = FlywheelLimits(torque_shape="disc", angle_shape="disc")
    robot = RobotParams(
        mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(11.0, 11.0), flywheel_limits=limits
    )
    w = robot.omega_radps
    b = capturability_bound(robot, ROCK, 45.0, 0.05)
    d = flywheel_cp_margin(190.0 / math.sqrt(2), 1.5 / math.sqrt(2.0), 11.0, 98.0, 9.81, w)
    assert b.total_margin_m == pytest.approx(math.sqrt(2.0) * d, rel=1e-6)
    # the 1-D formula with the full disc along the push: the same, because the bang-bang scales
    assert math.sqrt(2.0) * d == pytest.approx(flywheel_cp_margin(190.0, 1.5, 11.0, 98.0, 9.81, w), rel=1e-9)


@pytest.mark.parametrize("support", [ROCK, FOOT, BEAM], ids=["rock", "foot", "beam"])
def test_disc_never_above_box(support):
    for angle in np.linspace(0.0, 360.0, 17):
        disc = capturability_bound(ROBOT, support, angle, 0.05).max_force_N
        box = capturability_bound(ROBOT_BOX, support, angle, 0.05).max_force_N
        assert disc <= box * (1 + 1e-9)


def test_flywheel_limits_from_the_joint_ranges():
    """surena3: stance hip + waist ranges from `stand` exceed 1.5 rad on both axes; motors exceed 190 N m."""
    from surena_sim import robot as rb

    model = rb.load_mujoco_model()
    lim = rb.flywheel_limits(model)
    assert lim.torque_Nm == (190.0, 190.0) and lim.angle_rad == (1.5, 1.5)
    assert (lim.torque_shape, lim.angle_shape) == ("box", "disc")
    # with no cap, the joint ranges and motors themselves: hip roll 0.8 + waist roll 0.8 about x; hip pitch
    # 1.6 - 0.4618 (flexion side, nearer) + waist pitch 0.8 about y; hip roll 250 N m, hip pitch 300 N m
    raw = rb.flywheel_limits(model, torque_cap_Nm=1e9, angle_cap_rad=1e9)
    assert raw.angle_rad[0] == pytest.approx(1.6, abs=1e-6)
    assert raw.angle_rad[1] == pytest.approx(1.6 - 0.461847589 + 0.8, abs=1e-6)
    assert raw.torque_Nm == (250.0, 300.0)


def test_two_sided_angle_limits_take_the_lean_the_push_asks_for():
    """A push along +y is caught by a roll about -x, along +x by a pitch about +y (the body leans with it)."""
    two = FlywheelLimits(angle_rad=(1.4, 1.5), angle_negative_rad=(1.1, 0.9))
    assert two.toward(np.array([0.0, 1.0])).angle_rad == (1.1, 0.9)  # roll -; pitch not driven: the smaller
    assert two.toward(np.array([0.0, -1.0])).angle_rad == (1.4, 0.9)
    assert two.toward(np.array([1.0, 0.0])).angle_rad == (1.1, 1.5)
    assert two.toward(np.array([-1.0, 1.0])).angle_rad == (1.1, 0.9)
    assert two.toward(None).angle_rad == (1.1, 0.9) and two.toward(None).angle_negative_rad is None
    # each component against its own sign's limit
    assert two.angle_ratio(np.array([-1.2, 0.0])) > 1.0 > two.angle_ratio(np.array([1.2, 0.0]))
    robot = RobotParams(
        mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(11.0, 11.0), flywheel_limits=two
    )
    for angle, roll, pitch in ((90.0, 1.1, 0.9), (270.0, 1.4, 0.9), (0.0, 1.1, 1.5), (180.0, 1.1, 0.9)):
        one = replace(robot, flywheel_limits=FlywheelLimits(angle_rad=(roll, pitch)))
        assert capturability_bound(robot, ROCK, angle, 0.05).max_force_N == pytest.approx(
            capturability_bound(one, ROCK, angle, 0.05).max_force_N, rel=1e-12
        )
    # on the point contact along y the bound is the closed form with that side's roll
    w = robot.omega_radps
    for angle, roll in ((90.0, 1.1), (270.0, 1.4)):
        d = flywheel_cp_margin(190.0, roll, 11.0, 98.0, 9.81, w)
        assert capturability_bound(robot, ROCK, angle, 0.05).total_margin_m == pytest.approx(d, rel=1e-6)


def test_angle_left_is_the_disc_at_the_other_axis_angle():
    """Closed form: a box leaves each axis its own limit; a disc (an ellipse with each sign's semi-axes)
    leaves ``L sqrt(1 - s^2)``, ``s`` the other axis's share of its own sign's limit."""
    box = FlywheelLimits(angle_rad=(1.0, 0.8), angle_shape="box", angle_negative_rad=(0.6, 0.8))
    assert box.angle_left_rad(np.array([0.5, -0.7])) == ((1.0, 0.8), (0.6, 0.8))
    disc = FlywheelLimits(angle_rad=(1.0, 0.8), angle_shape="disc", angle_negative_rad=(0.6, 0.8))
    (pos, neg) = disc.angle_left_rad(np.array([0.0, 0.0]))
    assert pos == pytest.approx((1.0, 0.8)) and neg == pytest.approx((0.6, 0.8))
    # roll -0.3 (half its negative limit 0.6), pitch +0.4 (half of 0.8): each axis keeps sqrt(3) / 2
    (pos, neg) = disc.angle_left_rad(np.array([-0.3, 0.4]))
    k = math.sqrt(0.75)
    assert pos == pytest.approx((1.0 * k, 0.8 * k)) and neg == pytest.approx((0.6 * k, 0.8 * k))
    # the point it names is on the disc: the roll left at that pitch gives angle_ratio 1
    assert disc.angle_ratio(np.array([pos[0], 0.4])) == pytest.approx(1.0)
    # the other axis alone past the disc leaves nothing
    assert disc.angle_left_rad(np.array([0.0, 0.9]))[0][0] == 0.0
