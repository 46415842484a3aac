"""The plant interface: what the runner steps, whichever model stands behind it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from surena_sim.controller import BalanceCommand
from surena_sim.scenario import Push
from surena_sim.state import RobotParams, StateEstimate


@dataclass(frozen=True)
class PlantSample:
    """What the plant measured at the end of one control period (for the trace and the verdict).

    Attributes:
        estimate: the state estimate the controller sees next.
        push_force_in_world: push actually applied during the period (time average), shape ``(3,)`` in [N].
        hip_pitch_rad: hip pitch joint angle of the left and right leg, shape ``(2,)`` in [rad]
            (the lipm plant reports its flywheel pitch angle on both).
        torso_tilt_rad: angle between the torso's z axis and the world's z axis, in [rad].
        flywheel_angle_rad: upper-body rotation about world x and y, shape ``(2,)`` in [rad].
        stance_foot_slip_m: largest horizontal displacement of a stance sole since the start, in [m].
        stance_foot_tilt_rad: largest tilt of a stance sole from its start orientation, in [rad].
        illegal_contact: name of a robot geom other than a stance sole touching the terrain, or ``None``.
        failure: a plant-level failure (NaN state, flywheel past its limit, ...), or ``None``.
        wbc_solve_us: whole-body QP solve time of this period, in [us] (``None`` without one).
        wbc_fallback: whether the whole-body layer fell back to its last good torques this period.
        qpos: MuJoCo generalized positions for rendering, shape ``(nq,)`` (``None`` on the lipm plant).
        true_state: the simulator's true state, for the trace and the verdict, when the estimate is not
            the truth (an estimator from sensors, or a controllers' model with mismatch); ``None``: the
            estimate is the truth.
        estimate_error: ``(CoM [m], CoM velocity [m/s], base tilt [rad])`` errors of the estimate against
            ``true_state`` (norms; the tilt is the angle between the estimated and true pelvis z axes),
            or ``None``.
        push_moment_about_com_Nm: moment of the push about the whole-body CoM (time average over the
            period), shape ``(3,)`` in [N m]; zero for pushes at the CoM.

    """

    estimate: StateEstimate
    push_force_in_world: np.ndarray
    hip_pitch_rad: np.ndarray
    torso_tilt_rad: float
    flywheel_angle_rad: np.ndarray
    stance_foot_slip_m: float = 0.0
    stance_foot_tilt_rad: float = 0.0
    illegal_contact: str | None = None
    failure: str | None = None
    wbc_solve_us: float | None = None
    wbc_fallback: bool = False
    qpos: np.ndarray | None = field(default=None, repr=False)
    true_state: StateEstimate | None = field(default=None, repr=False)
    estimate_error: tuple[float, float, float] | None = None
    push_moment_about_com_Nm: np.ndarray | None = None


class Plant(Protocol):
    """A simulated robot that takes balance commands.

    Attributes:
        name: ``"mujoco"`` or ``"lipm"``.
        robot: the reduced-model parameters of the robot it simulates.
        control_period_s: how much simulated time one ``step`` advances, in [s].
        nominal_com_height_m: CoM height at the start, in [m] (for the verdict).

    """

    name: str
    robot: RobotParams
    control_period_s: float
    nominal_com_height_m: float

    def reset(self) -> StateEstimate:
        """Put the robot in its initial stance and return the first estimate."""

    def step(self, command: BalanceCommand, pushes: tuple[Push, ...]) -> PlantSample:
        """Advance one control period under ``command``, applying the pushes that act in it."""
