"""``cp_cmp``: instantaneous capture-point feedback through the CMP (a non-predictive hip-ankle baseline).

Reduced model per horizontal axis, in CMP-offset coordinates (Fz = m g):

* ``e = xi - xi_ref``: CP error, in [m]; ``edot = omega (e - (p - xi_ref) - u)``;
* ``u = cmp - p``: the flywheel's CMP offset (``u_x = Hdot_y / Fz``, ``u_y = -Hdot_x / Fz``), in [m];
* ``s``: flywheel momentum over Fz (``s_x = H_y / Fz``, ``s_y = -H_x / Fz``), in [m s]; ``sdot = u``;
* ``phi``: upper-body tilt (``phi_x`` = pitch, ``phi_y`` = -roll), in [rad]; ``phidot = (Fz / I) s``.

On a point contact the CoP is fixed (``p = xi_ref``) and the flywheel is the only input. Bringing the CP
*and* the upper body back then needs positive feedback of momentum and tilt into the CMP: the CoM is moved
past the contact so that gravity unwinds the momentum. The law ``u = kx e + ks s + kp phi`` places the
closed-loop poles of this three-state system at ``-cp_pole, -return_poles[0], -return_poles[1]``:

    kp = a1 a2 a3 / (omega c),   ks = (S2 + kp c) / omega,   kx = 1 + (a1 + a2 + a3 + ks) / omega,

with ``c = Fz / I`` and ``S2 = a1 a2 + a1 a3 + a2 a3``. The desired CMP is ``xi_ref + kx e + ks s + kp phi``.

Where the CoP can move (a foot, both feet, along a beam) the CoP takes as much of that CMP as the polygon
allows, after reserving a *negative* momentum / tilt feedback ``-(a s + b phi)`` for the flywheel that brings
the upper body back upright while the CoP holds the CP (``a = a2 + a3``, ``b = a2 a3 / c``). Whatever the
polygon cannot deliver goes into the flywheel, saturated at ``torque_limit`` per axis. Nothing is predicted:
this is the instantaneous counterpart of the ``cp_mpc`` controller.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from surena_controllers.ankle_cp import cp_reference_in_world, flywheel_coordinates, upright_return_gains

from surena_sim.controller import BalanceCommand, BalanceController
from surena_sim.state import RobotParams, StateEstimate
from surena_sim.support import DEFAULT_SUPPORT_MARGIN_M, SupportInset, check_inset


@dataclass(frozen=True)
class CpCmpParams:
    """Parameters of :class:`CpCmpController`.

    Attributes:
        torque_limit: largest flywheel torque per axis, in [N m] (>= 0; 0 disables the hip strategy).
        cp_pole: closed-loop pole of the CP on a point contact, in [1/s] (> 0).
        return_poles: closed-loop poles of the upper-body return (momentum and tilt), in [1/s] (> 0).
        rate_hz: how often the controller runs, in [Hz] (> 0).
        support_margin: safety inset of the support footprint the CoP is kept in, in [m] (>= 0; see
            ``SupportPolygon.inset``).

    """

    torque_limit: float = 190.0
    cp_pole: float = 3.5
    return_poles: tuple[float, float] = (1.2, 1.6)
    rate_hz: float = 500.0
    support_margin: float = DEFAULT_SUPPORT_MARGIN_M

    def __post_init__(self) -> None:
        check_inset(self.support_margin)
        if self.torque_limit < 0:
            raise ValueError(f"torque_limit must be >= 0, got {self.torque_limit}")
        if self.cp_pole <= 0 or min(self.return_poles) <= 0:
            raise ValueError(
                f"poles must be > 0, got cp_pole={self.cp_pole}, return_poles={self.return_poles}"
            )
        if self.rate_hz <= 0:
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")


@dataclass(frozen=True)
class CpCmpGains:
    """Feedback gains per axis (index 0: x / sagittal, 1: y / lateral).

    Attributes:
        cp: ``kx``, CMP offset per CP error (dimensionless), shape ``(2,)``.
        momentum: ``ks``, CMP offset per ``s``, in [1/s], shape ``(2,)``.
        tilt: ``kp``, CMP offset per tilt, in [m/rad], shape ``(2,)``.
        return_momentum: ``a``, flywheel CMP offset per ``s`` while the CoP is free, in [1/s], shape ``(2,)``.
        return_tilt: ``b``, flywheel CMP offset per tilt while the CoP is free, in [m/rad], shape ``(2,)``.

    """

    cp: np.ndarray
    momentum: np.ndarray
    tilt: np.ndarray
    return_momentum: np.ndarray
    return_tilt: np.ndarray


def point_contact_gains(params: CpCmpParams, robot: RobotParams) -> CpCmpGains:
    """Gains that place the poles of the point-contact model (see the module docstring)."""
    omega = robot.omega_radps
    fz = robot.weight_N
    a1, (a2, a3) = params.cp_pole, params.return_poles
    s1, s2, s3 = a1 + a2 + a3, a1 * a2 + a1 * a3 + a2 * a3, a1 * a2 * a3
    # x (sagittal) tilts about y, y (lateral) about x
    inertia = np.array([robot.flywheel_inertia_kgm2[1], robot.flywheel_inertia_kgm2[0]], dtype=float)
    c = fz / inertia
    kp = s3 / (omega * c)
    ks = np.full(2, (s2 + s3 / omega) / omega)
    kx = 1.0 + (s1 + ks) / omega
    a, b = upright_return_gains((a2, a3), robot)
    return CpCmpGains(cp=kx, momentum=ks, tilt=kp, return_momentum=a, return_tilt=b)


class CpCmpController(BalanceController):
    """CP feedback into the CMP: the CoP first, the flywheel for the rest, plus the upper-body return."""

    Params = CpCmpParams

    def __init__(self, params: Mapping[str, Any] | None, robot: RobotParams) -> None:
        super().__init__(params, robot)
        self.rate_hz = float(self.params.rate_hz)
        self.usable_support = SupportInset(self.params.support_margin)
        self.gains = point_contact_gains(self.params, robot)

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """Desired CMP from the CP, momentum and tilt; CoP clipped into the polygon; torque saturated."""
        fz = self.robot.weight_N
        xi = np.asarray(estimate.capture_point_in_world, dtype=float)[:2]
        support = self.usable_support(estimate.support)
        xi_ref = cp_reference_in_world(support)
        s, phi = flywheel_coordinates(estimate, self.robot)
        g = self.gains
        cmp_wanted = xi_ref + g.cp * (xi - xi_ref) + g.momentum * s + g.tilt * phi
        offset_preferred = -(g.return_momentum * s + g.return_tilt * phi)
        if self.params.torque_limit == 0.0:
            offset_preferred = np.zeros(2)
        cop = support.closest_point(cmp_wanted - offset_preferred)
        offset_limit = self.params.torque_limit / fz
        offset = np.clip(cmp_wanted - cop, -offset_limit, offset_limit)
        torque = np.array([-fz * offset[1], fz * offset[0]])  # [Hdot_x, Hdot_y]
        return BalanceCommand(
            cop_ref_in_world=cop,
            flywheel_torque_ref=torque,
            cmp_ref_in_world=cop + offset,
            diagnostics={
                "cp_ref_x": float(xi_ref[0]),
                "cp_ref_y": float(xi_ref[1]),
                "cmp_shortfall_m": float(np.linalg.norm(cmp_wanted - cop - offset)),
            },
        )
