"""Estimating the external push from what a robot senses: momentum balance with the ground reaction.

Newton for the whole robot: ``dP/dt = GRF + m g + F_ext`` (``P`` the linear momentum, ``GRF`` the total
ground reaction measured by the foot sensors, ``g = (0, 0, -9.81)``), so

    F_ext ~= (P_k - P_{k-1}) / dt - GRF_k - m g

over each estimate interval, with the ground reaction measured at the interval's end: a new command
changes the ground reaction at the start of an interval, so the sample taken there belongs to the previous
command (a trapezoid rule would err by ``m omega^2 delta_cmp / 2``, ~10 N for a 1.5 cm CMP step), while
within an interval the reaction drifts only with the CoM (``m omega^2 v dt``, ~0.1 N at 1 kHz). Then a
first-order low-pass
of time constant ``lowpass_s`` (sensor noise). Plant-agnostic: it reads only ``linear_momentum_in_world``
and ``ground_reaction_force_in_world`` of :class:`~surena_sim.state.StateEstimate`, never the scenario.
The estimate lags a push by about one interval plus ``lowpass_s``; the MPC decides how an estimate is
extrapolated over its horizon (the push is not known to persist: see ``surena_controllers.cp_mpc``).
"""

from __future__ import annotations

import numpy as np

from surena_sim.state import StateEstimate


class PushEstimator:
    """Finite-difference momentum-balance estimate of the external force at the CoM.

    Args:
        mass_kg: robot mass, in [kg].
        gravity_mps2: gravity magnitude, in [m/s^2].
        lowpass_s: time constant of the first-order low-pass on the raw estimate, in [s] (0: none).

    """

    def __init__(self, mass_kg: float, gravity_mps2: float, lowpass_s: float = 0.002) -> None:
        if mass_kg <= 0 or lowpass_s < 0:
            raise ValueError(f"PushEstimator: need mass > 0 and lowpass >= 0, got {mass_kg}, {lowpass_s}")
        self.mass_kg = float(mass_kg)
        self.weight_in_world = np.array([0.0, 0.0, -mass_kg * gravity_mps2])
        self.lowpass_s = float(lowpass_s)
        self._prev: StateEstimate | None = None
        self._force = np.zeros(3)

    @property
    def force_in_world(self) -> np.ndarray:
        """The current estimate, shape ``(3,)`` in [N]."""
        return self._force.copy()

    def reset(self, estimate: StateEstimate) -> None:
        """Start from ``estimate`` with a zero push estimate."""
        self._prev = estimate
        self._force = np.zeros(3)

    def update(self, estimate: StateEstimate) -> np.ndarray:
        """Fold in a new estimate; returns the push estimate, shape ``(3,)`` in [N].

        An estimate at the same time as the previous one (or earlier) leaves the estimate unchanged.
        """
        prev = self._prev
        if prev is None:
            self.reset(estimate)
            return self.force_in_world
        dt = estimate.time_s - prev.time_s
        if dt <= 1e-9:
            return self.force_in_world
        dpdt = (
            np.asarray(estimate.linear_momentum_in_world) - np.asarray(prev.linear_momentum_in_world)
        ) / dt
        grf = np.asarray(estimate.ground_reaction_force_in_world, dtype=float)
        raw = dpdt - grf - self.weight_in_world
        if not np.all(np.isfinite(raw)):
            return self.force_in_world
        a = dt / (self.lowpass_s + dt)
        self._force = self._force + a * (raw - self._force)
        self._prev = estimate
        return self.force_in_world
