"""Slow adaptation of the controllers' model to what the ankle force/torque sensors measure.

A controller's model of the robot is never exact (``[mismatch]``: masses, the trunk's CoM), and a base
estimate can sit a millimetre off the terrain map. On a point contact a 1 mm error in where the CoM is
relative to the contact is about 1 N m of unmodelled moment: the robot leans. Two quantities of the
model are observable from the ankle F/T sensors while the robot stands quietly:

- **total mass**: the ground reaction's vertical component is ``m (g + cddot_z)``; in quiet stance
  ``cddot_z ~ 0``, so ``m = F_z / g``. Adapted as a uniform scale on every body's mass and rotational
  inertia (only the total is observable this way).
- **horizontal CoM**: the moment of the ground reaction about the *true* CoM is the true angular momentum
  rate. About the model's CoM ``c_model`` the same wrench gives ``Hdot_meas`` (the estimate's
  ``angular_momentum_rate_about_com_in_world``), and with ``c_true = c_model + delta``
  (``delta_z`` neglected)::

      Hdot_meas_x - Ldot_x =  F_z delta_y
      Hdot_meas_y - Ldot_y = -F_z delta_x

  ``Ldot`` is the model's angular momentum rate (the rate of the estimated momentum, low-passed;
  zero in quasi-static stance: then the measured CoP is the CoM's ground projection). ``delta`` is
  integrated into a CoM offset of the trunk body (``mismatch.com_offset``'s body) scaled by
  ``M / m_trunk`` so that the whole-body CoM moves by ``delta``.

Both integrate only while the robot is quiet (CoM speed, base angular rate and the model's angular
momentum below thresholds, a loaded support), with time constants of a fraction of a second, so a push and
the recovery after it do not feed the adaptation; it resumes as the robot settles. The corrections are
written into the Pinocchio model the estimator and the whole-body layer share (a private copy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from surena_sim.scenario import EstimatorSpec
from surena_sim.state import StateEstimate


@dataclass(frozen=True)
class AdaptationGains:
    """Settings of :class:`ModelAdaptation`.

    Attributes:
        com_time_constant_s: time constant of the CoM offset integrator, in [s] (default: the scenario's
            ``[estimator] adapt_time_constant`` default).
        mass_time_constant_s: time constant of the mass-scale low-pass, in [s].
        quiet_com_speed_mps: adapt only while the CoM speed is below this, in [m/s].
        quiet_angular_rate_radps: ... and the base angular rate (gyro) below this, in [rad/s].
        quiet_angular_momentum_Nms: ... and the model's horizontal angular momentum below this, in [N m s].
        min_load_fraction: ... and the vertical ground reaction above this fraction of the model's weight.
        max_com_offset_m: bound on the whole-body CoM correction, in [m].
        mass_scale_range: bounds on the adapted mass scale (relative to the model as given).
        momentum_filter_s: time constant of the low-pass on the angular momentum whose rate is taken, in [s].

    """

    com_time_constant_s: float = EstimatorSpec.adapt_time_constant
    mass_time_constant_s: float = 0.2
    quiet_com_speed_mps: float = 0.05
    quiet_angular_rate_radps: float = 0.2
    quiet_angular_momentum_Nms: float = 3.0
    min_load_fraction: float = 0.5
    max_com_offset_m: float = 0.03
    mass_scale_range: tuple[float, float] = (0.7, 1.3)
    momentum_filter_s: float = 0.05


class ModelAdaptation:
    """Adapts ``pin_model``'s total mass and trunk CoM in place (see the module docstring).

    Args:
        pin_model: the controllers' Pinocchio model (a private copy: it is modified in place).
        trunk_body: name of the body whose CoM is moved (the frame ``mismatch.com_offset`` uses).
        gravity_mps2: magnitude of gravity, in [m/s^2].
        period_s: time between two :meth:`update` calls, in [s].
        gains: the settings.

    """

    def __init__(
        self,
        pin_model,
        trunk_body: str,
        gravity_mps2: float,
        period_s: float,
        gains: AdaptationGains | None = None,
    ) -> None:
        self.model = pin_model
        self.gains = AdaptationGains() if gains is None else gains
        self.g = float(gravity_mps2)
        self.dt = float(period_s)
        frame = pin_model.frames[pin_model.getFrameId(trunk_body)]
        self._trunk_joint = int(frame.parentJoint)
        self._trunk_rotation_in_joint = np.array(frame.placement.rotation)
        self._nominal = [(float(i.mass), np.array(i.lever), np.array(i.inertia)) for i in pin_model.inertias]
        # the model's inertias, written in place each adapted tick (the lever changes on the trunk only)
        self._inertias = pin_model.inertias
        self._scaled = [
            (self._inertias[j], m, lever, inertia) for j, (m, lever, inertia) in enumerate(self._nominal)
        ]
        self.nominal_mass_kg = float(sum(m for m, _, _ in self._nominal))
        self._trunk_mass = self._nominal[self._trunk_joint][0]
        self._previous_momentum: np.ndarray | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the adaptation: the model as given."""
        self.mass_scale = 1.0
        #: the whole-body CoM correction applied, world x / y, shape ``(2,)`` in [m]
        self.com_offset_in_world = np.zeros(2)
        #: the trunk CoM offset applied, trunk body frame, shape ``(3,)`` in [m]
        self.trunk_offset_in_body = np.zeros(3)
        self._previous_momentum = None
        self.quiet = False
        self._apply()

    @property
    def mass_kg(self) -> float:
        """The model's total mass now, in [kg]."""
        return self.nominal_mass_kg * self.mass_scale

    def update(self, estimate: StateEstimate, base_rate_radps: float, trunk_rotation: np.ndarray) -> bool:
        """Adapt one period from ``estimate`` (computed with the model as it is now).

        Args:
            estimate: this tick's state estimate (model CoM, measured ground reaction and its moment).
            base_rate_radps: the base's measured angular rate magnitude (gyro), in [rad/s].
            trunk_rotation: the trunk body's orientation in the world (estimated), shape ``(3, 3)``.

        Returns:
            Whether the model changed (the robot was quiet).

        """
        gains = self.gains
        momentum = np.asarray(estimate.angular_momentum_about_com_in_world, dtype=float)
        previous = self._previous_momentum
        # the momentum low-passed before its rate is taken (the joint-velocity noise of quantised encoders
        # differentiated at the control rate would swamp the rate)
        if previous is None:
            self._previous_momentum = momentum.copy()
        else:
            k_l = self.dt / (gains.momentum_filter_s + self.dt)
            self._previous_momentum = previous + k_l * (momentum - previous)
        fz = float(estimate.ground_reaction_force_in_world[2])
        velocity = estimate.com_velocity_in_world
        speed = math.sqrt(float(velocity.dot(velocity)))  # np.linalg.norm's sqrt(v . v)
        self.quiet = (
            previous is not None
            and fz > gains.min_load_fraction * self.mass_kg * self.g
            and speed < gains.quiet_com_speed_mps
            and base_rate_radps < gains.quiet_angular_rate_radps
            and math.hypot(float(momentum[0]), float(momentum[1])) < gains.quiet_angular_momentum_Nms
        )
        if not self.quiet:
            return False
        assert previous is not None
        momentum_rate = (self._previous_momentum - previous) / self.dt
        residual = np.asarray(estimate.angular_momentum_rate_about_com_in_world, dtype=float) - momentum_rate
        delta = np.array([-residual[1], residual[0]]) / fz  # c_true - c_model, world x / y
        k_com = self.dt / gains.com_time_constant_s
        offset = self.com_offset_in_world + k_com * delta
        norm = math.sqrt(float(offset.dot(offset)))  # np.linalg.norm's sqrt(v . v)
        if norm > gains.max_com_offset_m:
            offset *= gains.max_com_offset_m / norm
        self.com_offset_in_world = offset
        k_mass = self.dt / (gains.mass_time_constant_s + self.dt)
        measured_scale = fz / (self.g * self.nominal_mass_kg)
        lo, hi = gains.mass_scale_range
        self.mass_scale = min(hi, max(lo, self.mass_scale + k_mass * (measured_scale - self.mass_scale)))
        # the trunk CoM offset that moves the whole-body CoM by com_offset_in_world (horizontal, world)
        shift_in_world = np.array([offset[0], offset[1], 0.0]) * (self.nominal_mass_kg / self._trunk_mass)
        self.trunk_offset_in_body = np.asarray(trunk_rotation, dtype=float).T @ shift_in_world
        self._apply()
        return True

    def _apply(self) -> None:
        s = self.mass_scale
        # in place: the same values as ``model.inertias[j] = pin.Inertia(mass * s, lever, inertia * s)``
        for j, (body, mass, _, inertia) in enumerate(self._scaled):
            if j == 0:
                continue
            body.mass = mass * s
            body.inertia = inertia * s
        trunk = self._trunk_joint
        lever = self._nominal[trunk][1] + self._trunk_rotation_in_joint @ self.trunk_offset_in_body
        self._scaled[trunk][0].lever = lever
