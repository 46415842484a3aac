"""Centroidal estimator: CoM velocity and angular momentum fused with the ankle force/torque sensors.

The kinematic path (:mod:`~surena_sim.estimation.kinematic_inertial`, then Pinocchio) gives the CoM
position precisely (a 14-bit encoder is 0.4 mrad) but its velocity, and the centroidal angular momentum,
only through differentiated encoder counts: noisy by tens of mm/s. The ankle F/T sensors measure what
changes the centroidal momentum (the standard momentum-based approach):

- **linear**: ``m cddot = GRF + m g + F_ext`` with ``GRF`` the sum of the loaded feet's ground reaction
  (:attr:`~surena_sim.state.StateEstimate.ground_reaction_force_in_world`, the foot below each sensor
  compensated statically, :mod:`surena_sim.estimate`), so ``a = GRF / m + g`` is a measured input;
- **angular**: ``hdot = sum_i (p_i - c) x f_i + tau_i + M_ext``, the moment of the ground reaction about
  the CoM (:attr:`~surena_sim.state.StateEstimate.angular_momentum_rate_about_com_in_world`) is a
  measured input.

Per axis (x, y and z alike; the axes share one covariance), two small Kalman filters:

- ``[c, cdot, b]`` with ``b = F_ext / m`` a random walk (the push, and whatever bias the input has: a
  mass error, a tilted sensor frame), predicted with the F/T acceleration as MuJoCo integrates
  (semi-implicit Euler: ``cdot += dt (a + b)``, ``c += dt cdot``), measured by the kinematic CoM
  (variance ``com_position_std^2``) and, optionally, the kinematic CoM velocity (``com_velocity_std``;
  ``inf``: not measured);
- ``[h, M]`` with ``M`` the external moment about the CoM as a random walk (a push off the CoM, and the
  bias ``F_z delta`` of a CoM error ``delta``), predicted with the F/T moment, measured by the kinematic
  angular momentum (``momentum_std``).

Timing: the F/T readings of a tick are the wrench of the physics step that led to it (MuJoCo's
acceleration-stage sensors after ``mj_step``), which is exactly the interval the prediction spans. What it
neglects: the feet's own acceleration below the sensors (a stance foot's is ~0; a 3.5 kg foot rolling on
the rock at 1 m/s^2 is 3.5 N against the robot's 960 N, measured in ``tests/test_estimation_centroidal.py``)
and the ground reaction of a foot that is not counted as loaded. It reads only the
:class:`~surena_sim.state.StateEstimate` built from the robot's sensors: never the simulator's state or
the push.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from surena_sim.estimation.linalg import solve
from surena_sim.state import StateEstimate


@dataclass(frozen=True)
class CentroidalNoise:
    """Noise settings of :class:`CentroidalEstimator` (standard deviations).

    Attributes:
        com_position_std: kinematic CoM measurement, in [m].
        com_velocity_std: kinematic CoM velocity measurement, in [m/s] (``inf``: not used).
        accel_input_std: F/T acceleration input, per sample, in [m/s^2].
        force_walk_std: random-walk intensity of ``F_ext / m``, in [m/s^2 / sqrt(s)].
        momentum_std: kinematic angular momentum measurement, in [N m s].
        rate_input_std: F/T moment input, per sample, in [N m].
        moment_walk_std: random-walk intensity of the external moment, in [N m / sqrt(s)].

    """

    com_position_std: float = 0.005
    com_velocity_std: float = 0.03
    accel_input_std: float = 0.05
    force_walk_std: float = 20.0
    momentum_std: float = 2.0
    rate_input_std: float = 1.0
    moment_walk_std: float = 50.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not value > 0.0:
                raise ValueError(f"CentroidalNoise.{f.name} must be > 0, got {value}")


@dataclass(frozen=True)
class CentroidalState:
    """One tick's output of :class:`CentroidalEstimator` (fresh arrays, world axes).

    Attributes:
        com_in_world: CoM position, shape ``(3,)`` in [m].
        com_velocity_in_world: CoM velocity, shape ``(3,)`` in [m/s].
        external_force_in_world: external force at the CoM (the push), shape ``(3,)`` in [N].
        angular_momentum_about_com_in_world: centroidal angular momentum, shape ``(3,)`` in [N m s].
        external_moment_about_com_in_world: external moment about the CoM, shape ``(3,)`` in [N m].

    """

    com_in_world: np.ndarray
    com_velocity_in_world: np.ndarray
    external_force_in_world: np.ndarray
    angular_momentum_about_com_in_world: np.ndarray
    external_moment_about_com_in_world: np.ndarray


class CentroidalEstimator:
    """Kalman filters on ``[c, cdot, F_ext / m]`` and ``[h, M_ext]`` per axis (see the module docstring).

    Args:
        period_s: nominal time between two updates, in [s] (the filter uses the actual time step).
        gravity_in_world: gravity, shape ``(3,)`` in [m/s^2] (default ``(0, 0, -9.81)``).
        noise: the noise settings.

    """

    def __init__(
        self,
        period_s: float,
        gravity_in_world: np.ndarray | None = None,
        noise: CentroidalNoise | None = None,
    ) -> None:
        if not period_s > 0.0:
            raise ValueError(f"CentroidalEstimator: period_s must be > 0, got {period_s}")
        self.period_s = float(period_s)
        self.gravity_in_world = np.array(
            (0.0, 0.0, -9.81) if gravity_in_world is None else gravity_in_world, dtype=float
        )
        self.noise = CentroidalNoise() if noise is None else noise
        self._dt = -1.0
        self._time: float | None = None
        self._X = np.zeros((3, 3))  # rows c, cdot, b; columns x, y, z
        self._P = np.zeros((3, 3))
        self._Y = np.zeros((2, 3))  # rows h, M
        self._Ph = np.zeros((2, 2))
        n = self.noise
        # the measurement (kinematic CoM, and its velocity when it is used) does not depend on the step
        self._use_velocity = math.isfinite(n.com_velocity_std)
        if self._use_velocity:
            self._H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            self._R = np.diag([n.com_position_std**2, n.com_velocity_std**2])
        else:
            self._H = np.array([[1.0, 0.0, 0.0]])
            self._R = np.array([[n.com_position_std**2]])
        self._matrices(self.period_s)

    def _matrices(self, dt: float) -> None:
        if dt == self._dt:
            return
        n = self.noise
        self._dt = dt
        self._A = np.array([[1.0, dt, dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        self._Bu = np.array([dt * dt, dt, 0.0])
        self._Q = n.accel_input_std**2 * np.outer(self._Bu, self._Bu)
        self._Q[2, 2] += n.force_walk_std**2 * dt
        self._Ah = np.array([[1.0, dt], [0.0, 1.0]])
        self._Bh = np.array([dt, 0.0])
        self._Qh = n.rate_input_std**2 * np.outer(self._Bh, self._Bh)
        self._Qh[1, 1] += n.moment_walk_std**2 * dt

    def restart(self) -> None:
        """Forget the state: the next :meth:`update` starts the filter from its measurements."""
        self._time = None

    def reset(self, time_s: float, com: np.ndarray, com_velocity: np.ndarray, momentum: np.ndarray) -> None:
        """Start at ``time_s`` [s] with zero external force and moment.

        ``com`` [m], ``com_velocity`` [m/s], ``momentum`` [N m s]: shape ``(3,)`` each.
        """
        n = self.noise
        self._time = float(time_s)
        self._X[:] = 0.0
        self._X[0] = com
        self._X[1] = com_velocity
        self._P = np.diag([min(n.com_position_std, 0.01) ** 2, min(n.com_velocity_std, 0.1) ** 2, 1e-4])
        self._Y[:] = 0.0
        self._Y[0] = momentum
        self._Ph = np.diag([min(n.momentum_std, 1.0) ** 2, 1.0])

    def update(
        self,
        time_s: float,
        com: np.ndarray,
        com_velocity: np.ndarray,
        momentum: np.ndarray,
        ground_reaction_force: np.ndarray,
        moment_about_com: np.ndarray,
        mass_kg: float,
    ) -> CentroidalState:
        """Fold in one tick; returns the fused state.

        Args:
            time_s: time of the sample, in [s]; not after the previous one: the filter restarts there.
            com: kinematic CoM, shape ``(3,)`` in [m].
            com_velocity: kinematic CoM velocity, shape ``(3,)`` in [m/s].
            momentum: kinematic angular momentum about the CoM, shape ``(3,)`` in [N m s].
            ground_reaction_force: measured ground reaction over the last interval, shape ``(3,)`` in [N].
            moment_about_com: its moment about the CoM, shape ``(3,)`` in [N m].
            mass_kg: the robot's mass (the model's, adapted), in [kg].

        """
        if self._time is None or not time_s > self._time + 1e-12:
            self.reset(time_s, com, com_velocity, momentum)
            return self.state(mass_kg)
        dt = float(time_s) - self._time
        self._time = float(time_s)
        self._matrices(dt)
        # linear: predict with the F/T acceleration, measure the kinematic CoM (and velocity)
        accel = np.asarray(ground_reaction_force, dtype=float) / mass_kg + self.gravity_in_world
        X = self._A @ self._X + self._Bu[:, None] * accel  # np.outer's product
        P = self._A @ self._P @ self._A.T + self._Q
        H = self._H
        if self._use_velocity:
            Z = np.array([np.asarray(com, dtype=float), np.asarray(com_velocity, dtype=float)])
        else:
            Z = np.asarray(com, dtype=float)[None, :]
        S = H @ P @ H.T + self._R
        K = solve(S, H @ P).T  # P H^T S^-1 (S, P symmetric)
        self._X = X + K @ (Z - H @ X)
        P = P - K @ H @ P
        self._P = 0.5 * (P + P.T)
        # angular: predict with the F/T moment, measure the kinematic momentum
        Y = self._Ah @ self._Y + self._Bh[:, None] * np.asarray(moment_about_com, dtype=float)
        Ph = self._Ah @ self._Ph @ self._Ah.T + self._Qh
        s = Ph[0, 0] + self.noise.momentum_std**2
        k = Ph[:, 0] / s
        self._Y = Y + k[:, None] * (np.asarray(momentum, dtype=float) - Y[0])
        Ph = Ph - k[:, None] * Ph[0]
        self._Ph = 0.5 * (Ph + Ph.T)
        return self.state(mass_kg)

    def state(self, mass_kg: float) -> CentroidalState:
        """Return the current fused state (``mass_kg`` [kg] turns ``F_ext / m`` into a force)."""
        return CentroidalState(
            com_in_world=self._X[0].copy(),
            com_velocity_in_world=self._X[1].copy(),
            external_force_in_world=mass_kg * self._X[2],
            angular_momentum_about_com_in_world=self._Y[0].copy(),
            external_moment_about_com_in_world=self._Y[1].copy(),
        )

    def fuse(self, estimate: StateEstimate, mass_kg: float) -> StateEstimate:
        """Return ``estimate`` with the fused CoM, CoM velocity, momenta and capture point.

        ``estimate``: the kinematic estimate of this tick (its CoM, CoM velocity and angular momentum are
        the measurements, its ground reaction and moment about the CoM the inputs); ``mass_kg``: the
        model's mass, in [kg]. The CoP, CMP, measured moment, support and the rest are kept.
        """
        st = self.update(
            estimate.time_s,
            np.asarray(estimate.com_in_world, dtype=float),
            np.asarray(estimate.com_velocity_in_world, dtype=float),
            np.asarray(estimate.angular_momentum_about_com_in_world, dtype=float),
            np.asarray(estimate.ground_reaction_force_in_world, dtype=float),
            np.asarray(estimate.angular_momentum_rate_about_com_in_world, dtype=float),
            mass_kg,
        )
        com, vel = st.com_in_world, st.com_velocity_in_world
        omega = float(estimate.omega_radps)
        return estimate.replaced(
            com_in_world=com,
            com_velocity_in_world=vel,
            linear_momentum_in_world=mass_kg * vel,
            angular_momentum_about_com_in_world=st.angular_momentum_about_com_in_world,
            capture_point_in_world=np.array([com[0] + vel[0] / omega, com[1] + vel[1] / omega]),
        )
