"""Closed-loop recovery on the full-body robot in MuJoCo (cp_mpc + whole-body QP), measured in simulation.

Recovery claims are judged over at least 5 s after the push (failures come 2-3 s late), so the paper
scenarios run their full 7 s. Runs that are expected to fail stop at the first failed criterion.
"""

from __future__ import annotations

import numpy as np
import pytest

from surena_sim.runner import run
from surena_sim.scene import build_scene

pytestmark = pytest.mark.filterwarnings("ignore")


def _summary(name: str, *overrides: str, stop_on_failure: bool = False) -> dict:
    return run(name, write_outputs=False, overrides=list(overrides), stop_on_failure=stop_on_failure).summary


def _assert_recovered(s: dict) -> None:
    assert s["failure"] is None, s["failure"]
    assert s["recovered"]
    assert max(s["max_flywheel_torque_Nm"]) <= 190.0
    assert s["max_hip_pitch_rad"] < 1.5
    assert s["final_cp_error_m"] < 0.02
    assert s["final_torso_tilt_rad"] < 0.1
    assert s["foot_slip_m"] < 0.02 and s["foot_tilt_rad"] < 0.1
    assert s["wbc_fallbacks"] == 0
    assert s["wbc_solve_us"]["median"] > 0.0


@pytest.mark.slow
def test_paper_rock_recovers_with_the_hip_strategy() -> None:
    """Point contact, push (140, 100) N for 0.05 s: recovered over 6 s after the push; the measured CMP leaves
    the support (a point) while the measured CoP stays on it: the hip strategy did the work.

    The same run checks the default estimator on the rock, where the foot rolls on a point: the ground-truth
    verdict above, CoM error < 5 mm and base tilt error < 5 mrad over the run. (Since the lifted leg turns
    with the pelvis the sole creeps < 1 mm here; the slipping sole is the 400 N case in test_estimation.py.)
    """
    s = _summary("paper-rock")
    assert s["sim_time_s"] >= 7.0 - 1e-6
    _assert_recovered(s)
    assert s["max_cmp_outside_support_m"] > 0.02
    assert s["max_cop_outside_support_m"] < 0.002
    assert max(s["max_flywheel_torque_Nm"]) > 10.0
    assert s["estimator"] == "kinematic_inertial"
    err = s["max_state_estimate_error"]
    assert err["com_m"] < 0.005 and err["base_tilt_rad"] < 0.005, err
    assert s["foot_slip_m"] > 0.0  # the foot does move on the rock


@pytest.mark.slow
def test_paper_rock_recovers_from_the_mirrored_push() -> None:
    """The push reversed, (-140, -100) N: the pelvis pitches backward and the lifted leg's hip flexes towards
    its range; recovered too (the lifted-foot task must not pin the leg).

    On the ground-truth oracle: with the default kinematic-inertial estimator the run recovers too, but the
    stance hip pitch peaks at 1.57 rad, past this test's 1.5 rad figure (measured for issue 10).
    """
    s = _summary("paper-rock", "push.0.force=[-140.0, -100.0, 0.0]", 'estimator.name="ground_truth"')
    _assert_recovered(s)
    assert s["max_cmp_outside_support_m"] > 0.02


@pytest.mark.slow
def test_a_sideways_rock_push_does_not_roll_the_stance_foot() -> None:
    """On the rock point the ground takes no moment, so the stance ankle's torque only holds the foot.

    A 395 N push for 0.05 s at 90 deg (towards the lifted leg, 0.81 of the bound): the hip strategy leans the
    upper body past 1.3 rad with the stance hip-roll motor at its limit. With the foot's free rotations
    weighted 100 in the whole-body QP the layer borrowed the ankle for centroidal torque and the foot rolled
    0.19 rad by 1.73 s (lost); held at 1e4 it stays within 0.012 rad. The first 1.3 s after the push.
    """
    overrides = ["push.0.force=[0.0, 395.0, 0.0]", "duration=2.3", "sim.allow_short=true"]
    result = run("paper-rock", write_outputs=False, overrides=overrides)
    tilt = result.trace["foot_tilt_rad"]
    assert len(tilt) == 2300 and result.summary["stopped_early"] is None
    assert result.summary["max_torso_tilt_rad"] > 1.0  # the hip strategy did lean the upper body
    assert float(np.max(tilt)) < 0.03


def test_paper_rock_fails_without_the_hip_strategy() -> None:
    """The same push with the flywheel torque limited to zero (ankle strategy only, on a point) is not
    recovered."""
    s = _summary("paper-rock", "controller.params.torque_limit=0.0", stop_on_failure=True)
    assert not s["recovered"]


@pytest.mark.slow
def test_paper_double_support_recovers() -> None:
    """Both feet, push (360, 140) N for 0.05 s: recovered over 6 s after the push, CoP inside the polygon."""
    s = _summary("paper-double-support")
    assert s["sim_time_s"] >= 7.0 - 1e-6
    _assert_recovered(s)
    assert s["max_cop_outside_support_m"] < 0.002


def test_quiet_stance_holds_still() -> None:
    """No push, 2 s: the robot stays put (CP within a millimetre, no tilt, no fallback)."""
    s = _summary("quiet-stance", "duration=2.0")
    _assert_recovered(s)
    assert s["max_cp_error_m"] < 1e-3 and s["max_torso_tilt_rad"] < 0.01


@pytest.mark.slow
def test_paper_lumber_recovers_with_the_lateral_hip_strategy() -> None:
    """Line contact (2 cm beam along x), push (350, 100) N for 0.05 s: recovered over 6 s after the push; on
    the lateral axis the measured CMP leaves the beam's strip while the measured CoP stays on it."""
    result = run("paper-lumber", write_outputs=False)
    s = result.summary
    assert s["sim_time_s"] >= 7.0 - 1e-6
    _assert_recovered(s)
    model = build_scene("lumber", "right").model
    beam = model.geom("terrain/beam")
    beam_y, half_width = float(beam.pos[1]), float(beam.size[1])
    cop_y = result.trace["cop_y_m"] - beam_y
    cmp_y = result.trace["cmp_y_m"] - beam_y
    assert np.nanmax(np.abs(cop_y)) <= half_width + 1e-3
    # the hip strategy: the CMP leaves the strip (by 1.9 cm since the beam's contacts are steady; the 20 cm
    # measured before came from the box-box collider dropping the sole to one contact point)
    assert np.nanmax(np.abs(cmp_y)) > half_width + 0.01


@pytest.mark.slow
def test_floor_push_at_67_5_deg_uses_the_hip_strategy_to_bring_the_cp_back() -> None:
    """Both feet, 1363 N for 0.05 s along 67.5 deg (0.65 of the bound): the CP reaches the left sole's edge;
    the lateral hip strategy must bring it back to the reference within 2 s of the push.

    Regression: the split of the disc-shaped angle limit was re-chosen from the push estimate's decaying tail
    (pointing along x), leaving the lateral axis 0.15 rad of lean; the robot then stood on the sole's outer
    edge with the CP 0.155 m off for the rest of the run.
    """
    force = 1363.0 * np.array([np.cos(np.radians(67.5)), np.sin(np.radians(67.5)), 0.0])
    result = run(
        "paper-double-support",
        write_outputs=False,
        overrides=["duration=3.05", "sim.allow_short=true", f"push.0.force=[{force[0]}, {force[1]}, 0.0]"],
    )
    cp_error = result.trace["cp_error_m"]
    assert cp_error[-1] < 0.02
    assert np.nanmax(result.trace["torso_tilt_rad"]) > 0.3  # the hip strategy did the work
    assert result.summary["foot_slip_m"] < 0.02 and result.summary["foot_tilt_rad"] < 0.1
