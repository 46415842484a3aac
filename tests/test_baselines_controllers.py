"""The built-in baselines ankle_cp and cp_cmp: gains, parameters, closed-loop behaviour on the lipm plant."""

import numpy as np
import pytest
from surena_controllers.ankle_cp import AnkleCpController
from surena_controllers.cp_cmp import CpCmpController, CpCmpParams, point_contact_gains

from surena_sim import runner
from surena_sim.controller import build_controller
from surena_sim.errors import ControllerError
from surena_sim.state import RobotParams

LIPM = ['sim.plant="lipm"']
ROBOT = RobotParams(mass_kg=98.0, com_height_m=0.75, flywheel_inertia_kgm2=(11.2, 10.5))


@pytest.mark.parametrize(
    ("cp_pole", "return_poles"), [(3.5, (1.2, 1.6)), (5.0, (0.8, 2.5)), (2.0, (1.0, 1.0))]
)
def test_cp_cmp_gains_place_the_point_contact_poles(cp_pole, return_poles) -> None:
    params = CpCmpParams(cp_pole=cp_pole, return_poles=return_poles)
    g = point_contact_gains(params, ROBOT)
    w = ROBOT.omega_radps
    inertia = [ROBOT.flywheel_inertia_kgm2[1], ROBOT.flywheel_inertia_kgm2[0]]  # x tilts about y
    for axis in range(2):
        c = ROBOT.weight_N / inertia[axis]
        # state [e, s, phi]: edot = w (e - u), sdot = u, phidot = c s, u = kx e + ks s + kp phi
        A = np.array([[w, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, c, 0.0]])
        B = np.array([[-w], [1.0], [0.0]])
        K = np.array([[g.cp[axis], g.momentum[axis], g.tilt[axis]]])
        poles = np.sort(np.linalg.eigvals(A + B @ K).real)
        assert poles == pytest.approx(np.sort([-cp_pole, *(-p for p in return_poles)]), rel=1e-6)
        # momentum and tilt are fed back positively into the CMP (NOTES section 5)
        assert g.momentum[axis] > 0 and g.tilt[axis] > 0
        # while the CoP holds the CP, the flywheel's own return law has the return poles
        A2 = np.array([[-g.return_momentum[axis], -g.return_tilt[axis]], [c, 0.0]])
        assert np.sort(np.linalg.eigvals(A2).real) == pytest.approx(
            np.sort([-p for p in return_poles]), rel=1e-6
        )


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("ankle_cp", {"gain": -1.0}, "gain must be > 0"),
        ("ankle_cp", {"gains": 1.0}, "unknown parameter"),
        ("cp_cmp", {"torque_limit": "lots"}, "must be a number"),
        ("cp_cmp", {"return_poles": [1.0]}, "must have 2 elements"),
        ("cp_cmp", {"cp_pole": 0.0}, "poles must be > 0"),
    ],
)
def test_bad_params_are_controller_errors(name, params, message) -> None:
    with pytest.raises(ControllerError, match=message):
        build_controller(name, params, ROBOT)


def test_registry_builds_the_baselines() -> None:
    assert isinstance(build_controller("ankle_cp", {}, ROBOT), AnkleCpController)
    cp = build_controller("cp_cmp", {"torque_limit": 100.0, "rate_hz": 250.0}, ROBOT)
    assert isinstance(cp, CpCmpController) and cp.rate_hz == 250.0


def run(scenario: str, controller: str, *overrides: str):
    return runner.run(
        scenario, controller=controller, overrides=[*LIPM, *overrides], write_outputs=False, progress=False
    )


def assert_commands_are_feasible(result, torque_limit: float) -> None:
    t = result.trace
    lo_x, hi_x = t["support_xmin_m"], t["support_xmax_m"]
    lo_y, hi_y = t["support_ymin_m"], t["support_ymax_m"]
    eps = 1e-9
    assert np.all((t["cop_cmd_x_m"] >= lo_x - eps) & (t["cop_cmd_x_m"] <= hi_x + eps))
    assert np.all((t["cop_cmd_y_m"] >= lo_y - eps) & (t["cop_cmd_y_m"] <= hi_y + eps))
    assert np.nanmax(np.abs(t["torque_cmd_x_Nm"])) <= torque_limit + 1e-9
    assert np.nanmax(np.abs(t["torque_cmd_y_Nm"])) <= torque_limit + 1e-9


@pytest.mark.parametrize("scenario", ["paper-double-support", "paper-lumber", "paper-rock"])
def test_cp_cmp_recovers_the_paper_pushes(scenario) -> None:
    result = run(scenario, "cp_cmp")
    assert result.recovered, result.summary["failure"]
    assert_commands_are_feasible(result, 190.0)
    assert result.summary["final_cp_error_m"] < 0.02


def test_cp_cmp_brings_the_torso_back_after_a_large_push_on_the_rock() -> None:
    result = run("paper-rock", "cp_cmp", "push.0.force=[400.0, 0.0, 0.0]")
    assert result.recovered, result.summary["failure"]
    tilt = result.trace["flywheel_angle_y_rad"]
    assert np.nanmax(np.abs(tilt)) > 0.2  # the hip strategy was used ...
    assert abs(tilt[-1]) < 0.02  # ... and the upper body came back upright
    assert result.summary["max_flywheel_torque_cmd_Nm"][1] > 100.0


def test_ankle_cp_uses_the_cop_only() -> None:
    result = run("paper-double-support", "ankle_cp")
    assert result.recovered, result.summary["failure"]
    assert_commands_are_feasible(result, 0.0)
    assert np.all(result.trace["torque_cmd_x_Nm"] == 0.0) and np.all(result.trace["torque_cmd_y_Nm"] == 0.0)


def test_ankle_cp_cannot_balance_a_push_on_a_point_contact() -> None:
    # on a point the CoP cannot move: the CP diverges from the contact after any push
    result = run("paper-rock", "ankle_cp")
    assert not result.recovered
    assert "fell" in result.summary["failure"]


def test_cp_cmp_without_torque_is_an_ankle_strategy() -> None:
    result = run("paper-double-support", "cp_cmp", "controller.params.torque_limit=0.0")
    assert result.recovered, result.summary["failure"]
    assert np.all(result.trace["torque_cmd_x_Nm"] == 0.0) and np.all(result.trace["torque_cmd_y_Nm"] == 0.0)
    rock = run("paper-rock", "cp_cmp", "controller.params.torque_limit=0.0")
    assert not rock.recovered
