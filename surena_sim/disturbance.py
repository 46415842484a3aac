"""Estimating the external push from what a robot senses: momentum balance with the ground reaction.

Newton for the whole robot: ``dP/dt = GRF + m g + F_ext`` (``P`` the linear momentum, ``GRF`` the total
ground reaction measured by the foot sensors, ``g = (0, 0, -9.81)``). Two ways to get ``dP/dt``:

- :class:`InertialPushMeter` (the state estimator's, from the robot's sensors): the base acceleration the
  IMU measures plus the rate of the CoM velocity *relative to the base* from the joint kinematics,
  ``dP/dt = m (a_base + d/dt (cdot - v_base))``. A stance sole sliding over the terrain moves the
  leg-kinematics base velocity and the kinematic CoM velocity alike and cancels in the difference: the
  sliding foot that a "contact point fixed" base estimate misses (a few mm/s to cm/s on the beam, whose
  rate reads as hundreds of newtons of push) does not enter. It fills
  :attr:`~surena_sim.state.StateEstimate.external_force_in_world`.
- :class:`PushEstimator` (a controller's): that measurement when the estimate carries one, otherwise the
  finite difference of the estimate's linear momentum,

    F_ext ~= (P_k - P_{k-1}) / dt - GRF_k - m g

over each estimate interval, with the ground reaction measured at the interval's end: a new command
changes the ground reaction at the start of an interval, so the sample taken there belongs to the previous
command (a trapezoid rule would err by ``m omega^2 delta_cmp / 2``, ~10 N for a 1.5 cm CMP step), while
within an interval the reaction drifts only with the CoM (``m omega^2 v dt``, ~0.1 N at 1 kHz). Either
way, then a first-order low-pass of time constant ``lowpass_s`` (sensor noise). Plant-agnostic: it reads
only ``external_force_in_world``, or ``linear_momentum_in_world`` and ``ground_reaction_force_in_world``, of
:class:`~surena_sim.state.StateEstimate`, never the scenario.
The estimate lags a push by about one interval plus ``lowpass_s``; the MPC decides how an estimate is
extrapolated over its horizon (the push is not known to persist: see ``surena_controllers.cp_mpc``).
"""

from __future__ import annotations

import numpy as np

from surena_sim.state import StateEstimate

#: the push meter's low-pass with a noisy IMU or quantised encoders, in [s] (see :func:`meter_lowpass_s`)
NOISY_SENSOR_METER_LOWPASS_S = 0.008


class InertialPushMeter:
    """One-sample external-force measurement from the IMU, the joint kinematics and the ground reaction.

    ``F_ext = m (a_base + ((cdot - v_base)_k - (cdot - v_base)_{k-1}) / dt) - GRF_k - m g`` (see the module
    docstring), with ``a_base`` the accelerometer's acceleration of the base over the last physics step
    (rotated to the world, gravity added back) and ``cdot``, ``v_base`` from one kinematic state (the same
    base estimate), so that the base estimate's own error cancels. Then a first-order low-pass of time
    constant ``lowpass_s`` (0: none), for noisy sensors: the gyro's noise enters through ``omega x (c - p)``
    differentiated and quantised encoders through the differentiated joint velocities (see
    :func:`meter_lowpass_s`); consumers may filter further (:class:`PushEstimator`). A Kalman filter on
    ``c - p_base`` with the force as a state was tried in place of the difference: its lag and overshoot at a
    push's edges made the MPC's loop through it unstable in quiet stance.

    Args:
        gravity_in_world: gravity, shape ``(3,)`` in [m/s^2].
        lowpass_s: time constant of the low-pass on the measurement, in [s] (0: the raw measurement).

    """

    def __init__(self, gravity_in_world: np.ndarray, lowpass_s: float = 0.0) -> None:
        if not lowpass_s >= 0.0:
            raise ValueError(f"InertialPushMeter: need lowpass_s >= 0, got {lowpass_s}")
        self.gravity_in_world = np.array(gravity_in_world, dtype=float)
        self.lowpass_s = float(lowpass_s)
        self._time: float | None = None
        self._relative = np.zeros(3)
        self._force: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the last sample: the next :meth:`update` only starts the difference (returns ``None``)."""
        self._time = None
        self._force = None

    def update(
        self,
        time_s: float,
        base_acceleration_in_world: np.ndarray,
        com_velocity_in_world: np.ndarray,
        base_velocity_in_world: np.ndarray,
        ground_reaction_force_in_world: np.ndarray,
        mass_kg: float,
    ) -> np.ndarray | None:
        """Return this tick's measurement, shape ``(3,)`` in [N] (``None`` on the first tick after a reset).

        Args:
            time_s: time of the sample, in [s] (not after the previous one: the difference restarts).
            base_acceleration_in_world: IMU acceleration of the base over the last physics step (not the
                specific force), shape ``(3,)`` in [m/s^2].
            com_velocity_in_world: kinematic CoM velocity, shape ``(3,)`` in [m/s].
            base_velocity_in_world: the same state's base velocity, shape ``(3,)`` in [m/s].
            ground_reaction_force_in_world: measured ground reaction over the last step, [N].
            mass_kg: the model's mass, in [kg].

        """
        relative = np.asarray(com_velocity_in_world, dtype=float) - np.asarray(
            base_velocity_in_world, dtype=float
        )
        previous, t_prev = self._relative, self._time
        self._relative, self._time = relative, float(time_s)
        if t_prev is None or not time_s > t_prev + 1e-12:
            return None
        dt = float(time_s) - t_prev
        accel = np.asarray(base_acceleration_in_world, dtype=float) + (relative - previous) / dt
        force = mass_kg * (accel - self.gravity_in_world) - np.asarray(
            ground_reaction_force_in_world, dtype=float
        )
        if not bool(np.all(np.isfinite(force))):
            return None if self._force is None else self._force.copy()
        if self._force is None or self.lowpass_s <= 0.0:
            self._force = force
        else:
            self._force = self._force + dt / (self.lowpass_s + dt) * (force - self._force)
        return self._force.copy()


def meter_lowpass_s(gyro_noise_radps: float, accel_noise_mps2: float, encoder_resolution_rad: float) -> float:
    """Return the low-pass of :class:`InertialPushMeter` for a sensor datasheet, in [s].

    0 with an exact IMU and exact encoders (the raw measurement is then within the F/T noise of the truth),
    else ``NOISY_SENSOR_METER_LOWPASS_S``. Measured on the SURENA model on the rock in quiet stance at 1 kHz
    (raw measurement, std per horizontal axis): gyro 0.005 rad/s 72-84 N, 14-bit encoders 34-42 N,
    accelerometer 0.05 m/s^2 4.8 N, ankle F/T 1 N 1.0 N; with 10 ms of filtering (the meter's and the
    controller's) the gyro's share falls to 5 N and the encoders' to 11 N, where the paper push is still
    seen within about 10 ms of its start. F/T noise alone passes at its own size and is not filtered.

    Args:
        gyro_noise_radps: gyro noise std per sample, in [rad/s].
        accel_noise_mps2: accelerometer noise std per sample, in [m/s^2].
        encoder_resolution_rad: joint encoder resolution, in [rad] (0: exact).

    """
    if gyro_noise_radps > 0.0 or accel_noise_mps2 > 0.0 or encoder_resolution_rad > 0.0:
        return NOISY_SENSOR_METER_LOWPASS_S
    return 0.0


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
        self.gravity_mps2 = float(gravity_mps2)
        self.lowpass_s = float(lowpass_s)
        self.set_mass(mass_kg)
        self._prev: StateEstimate | None = None
        self._force = np.zeros(3)

    def set_mass(self, mass_kg: float) -> None:
        """Estimate with the robot's mass ``mass_kg``, in [kg] (> 0), from now on; the estimate is kept."""
        if not mass_kg > 0:
            raise ValueError(f"PushEstimator: need mass > 0, got {mass_kg}")
        self.mass_kg = float(mass_kg)
        self.weight_in_world = np.array([0.0, 0.0, -self.mass_kg * self.gravity_mps2])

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
        measured = estimate.external_force_in_world
        if measured is not None:
            raw = np.asarray(measured, dtype=float)
        else:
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
