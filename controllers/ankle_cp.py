"""``ankle_cp``: capture-point feedback through the CoP alone (the ankle-only baseline).

Per tick the controller reads the measured capture point ``xi`` and puts the CoP at

    p = xi + k (xi - xi_ref) - u_posture,   clipped into the support polygon,

In the LIPM ``xidot = omega (xi - cmp)``, so while the CoP is not saturated the CP error decays as
``exp(-k omega t)``; once it saturates the CoP sits on the polygon edge, which is the best an ankle strategy
can do. On a point contact the CoP cannot move at all and any push that moves the CP off the contact point
is lost: that is the point of the baseline.

There is no hip strategy. The only flywheel torque is a small, saturated *posture* term that holds the upper
body upright (``|torque| <= posture_torque_limit`` per axis, default 30 N m; 0 gives exactly zero torque):
``u_posture = -(a s + b phi)`` as a CMP offset, with ``s`` the centroidal angular momentum over ``Fz`` and
``phi`` the upper-body tilt (see ``cp_cmp``; poles ``posture_poles``). On the abstract lipm plant the upper
body only moves when torque is commanded, so this term stays zero there; on the full-body robot it keeps the
torso from drifting. The CoP subtracts it, so the CMP is still the one the CP law asks for.

The CP reference ``xi_ref`` is the centre of the support polygon (the contact point on the rock, the beam's
middle on the lumber, the middle of both feet on the floor), as in the verdict.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from surena_sim.controller import BalanceCommand, BalanceController
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.support import DEFAULT_SUPPORT_MARGIN_M, SupportInset, SupportPolygon, check_inset


def cp_reference_in_world(support: SupportPolygon) -> np.ndarray:
    """Return the CP reference of the baselines: the support polygon's centre, shape ``(2,)`` in [m]."""
    return np.asarray(support.center_in_world, dtype=float)[:2].copy()


def flywheel_coordinates(estimate: StateEstimate, robot: RobotParams) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(s, phi)`` per horizontal axis in CMP-offset coordinates (index 0: x, 1: y).

    ``s = [H_y, -H_x] / Fz`` in [m s] (so that ``sdot = cmp - cop``) and ``phi = [pitch, -roll]`` in [rad].
    """
    h = np.asarray(estimate.angular_momentum_about_com_in_world, dtype=float)
    tilt = np.asarray(estimate.torso_tilt_in_world, dtype=float)
    return np.array([h[1], -h[0]]) / robot.weight_N, np.array([tilt[1], -tilt[0]])


def upright_return_gains(poles: tuple[float, float], robot: RobotParams) -> tuple[np.ndarray, np.ndarray]:
    """Gains ``(a, b)`` per axis of ``u = -(a s + b phi)``, whose (s, phi) loop has the given poles.

    With ``sdot = u`` and ``phidot = c s``, ``c = Fz / I`` (x tilts about y, y about x), the loop is
    ``phi'' + a phi' + b c phi = 0``: ``a = p1 + p2`` [1/s], ``b = p1 p2 / c`` [m/rad].
    """
    inertia = np.array([robot.flywheel_inertia_kgm2[1], robot.flywheel_inertia_kgm2[0]], dtype=float)
    c = robot.weight_N / inertia
    p1, p2 = poles
    return np.full(2, p1 + p2), p1 * p2 / c


@dataclass(frozen=True)
class AnkleCpParams:
    """Parameters of :class:`AnkleCpController`.

    Attributes:
        gain: CP feedback gain ``k`` (dimensionless, > 0); the CP error decays at ``k omega`` [1/s].
        posture_torque_limit: largest posture torque per axis, in [N m] (>= 0; 0: no flywheel torque).
        posture_poles: poles of the upper-body posture loop, in [1/s] (> 0).
        rate_hz: how often the controller runs, in [Hz] (> 0).
        support_margin: safety inset of the support footprint the CoP is kept in, in [m] (>= 0; see
            ``SupportPolygon.inset``).

    """

    gain: float = 3.0
    posture_torque_limit: float = 30.0
    posture_poles: tuple[float, float] = (1.2, 1.6)
    rate_hz: float = 500.0
    support_margin: float = DEFAULT_SUPPORT_MARGIN_M

    def __post_init__(self) -> None:
        check_inset(self.support_margin)
        if self.gain <= 0:
            raise ValueError(f"gain must be > 0, got {self.gain}")
        if self.posture_torque_limit < 0:
            raise ValueError(f"posture_torque_limit must be >= 0, got {self.posture_torque_limit}")
        if min(self.posture_poles) <= 0:
            raise ValueError(f"posture_poles must be > 0, got {self.posture_poles}")
        if self.rate_hz <= 0:
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")


class AnkleCpController(BalanceController):
    """CP feedback through the CoP only, saturated at the support polygon; no hip strategy."""

    Params = AnkleCpParams

    def __init__(self, params: Mapping[str, Any] | None, robot: RobotParams) -> None:
        super().__init__(params, robot)
        self.rate_hz = float(self.params.rate_hz)
        self.usable_support = SupportInset(self.params.support_margin)
        self._posture_a, self._posture_b = upright_return_gains(self.params.posture_poles, robot)

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """CoP = ``xi + k (xi - xi_ref) - u_posture`` clipped into the polygon; posture torque only."""
        fz = self.robot.weight_N
        xi = np.asarray(estimate.capture_point_in_world, dtype=float)[:2]
        support = self.usable_support(estimate.support)
        xi_ref = cp_reference_in_world(support)
        s, phi = flywheel_coordinates(estimate, self.robot)
        limit = self.params.posture_torque_limit / fz
        posture = np.clip(-(self._posture_a * s + self._posture_b * phi), -limit, limit)
        cmp_wanted = xi + self.params.gain * (xi - xi_ref)
        cop = support.closest_point(cmp_wanted - posture)
        torque = np.array([-fz * posture[1], fz * posture[0]])  # [Hdot_x, Hdot_y]
        return BalanceCommand(
            cop_ref_in_world=cop,
            flywheel_torque_ref=torque,
            cmp_ref_in_world=cop + posture,
            diagnostics={
                "cp_ref_x": float(xi_ref[0]),
                "cp_ref_y": float(xi_ref[1]),
                "cop_saturation_m": float(np.linalg.norm(cmp_wanted - posture - cop)),
            },
        )
