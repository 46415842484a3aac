"""``pd_cmp``: an example third-party balance controller for surena-sim (a CoM PD law through the CMP)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from surena_sim.controller import BalanceCommand, BalanceController
from surena_sim.state import StateEstimate

__all__ = ["PdCmpController", "PdCmpParams"]


@dataclass(frozen=True)
class PdCmpParams:
    """``[controller.params]`` of ``pd_cmp``.

    Attributes:
        kp: CoM stiffness, in [1/s^2].
        kd: CoM damping, in [1/s].
        tilt_gain: upper-body tilt feedback while the CoP is free, in [N m / rad].
        rate_gain: upper-body momentum feedback while the CoP is free, in [1/s].
        torque_limit: flywheel torque limit per axis, in [N m].
    """

    kp: float = 20.0
    kd: float = 9.0
    tilt_gain: float = 60.0
    rate_gain: float = 2.5
    torque_limit: float = 190.0

    def __post_init__(self) -> None:
        if min(self.kp, self.kd, self.torque_limit) < 0:
            raise ValueError("kp, kd and torque_limit must be >= 0")


class PdCmpController(BalanceController):
    """CoM PD in the LIPM, realised by the CoP first and the flywheel torque for the rest."""

    Params = PdCmpParams
    rate_hz = 200.0

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """One tick: wanted CMP from the CoM PD law, split into CoP and flywheel torque."""
        p = self.params
        fz = self.robot.weight_N
        omega2 = estimate.omega_radps**2
        com = estimate.com_in_world[:2]
        vel = estimate.com_velocity_in_world[:2]
        ref = estimate.support.center_in_world
        cmp_wanted = com + (p.kp * (com - ref) + p.kd * vel) / omega2
        # while the CoP is free, spend a little of it on bringing the upper body back
        tilt = estimate.torso_tilt_in_world  # [roll, pitch]
        h = estimate.angular_momentum_about_com_in_world[:2]  # [H_x, H_y]
        torque_back = -(p.tilt_gain * tilt + p.rate_gain * h)  # [Hdot_x, Hdot_y]
        offset_back = np.array([torque_back[1], -torque_back[0]]) / fz  # CMP offset of that torque
        cop = estimate.support.closest_point(cmp_wanted - offset_back)
        offset = np.clip(cmp_wanted - cop, -p.torque_limit / fz, p.torque_limit / fz)
        torque = np.array([-fz * offset[1], fz * offset[0]])
        return BalanceCommand(cop, torque, cop + offset, {"cmp_wanted_x": float(cmp_wanted[0])})
