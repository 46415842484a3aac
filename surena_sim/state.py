"""What a balance controller knows: the robot's parameters and the state estimate of one control tick.

Both plants (full-body MuJoCo and the abstract LIPM + flywheel) produce the same ``StateEstimate``, so a
controller never knows which plant it runs on. Every field is in SI units; names carry their frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from surena_sim.flywheel import FlywheelLimits, LeanMap
from surena_sim.support import SupportPolygon

GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class RobotParams:
    """Parameters of the robot that the reduced (LIPM + flywheel) model needs.

    Attributes:
        mass_kg: total mass, in [kg].
        com_height_m: nominal CoM height above the support in keyframe ``stand``, in [m].
        flywheel_inertia_kgm2: upper-body ("flywheel") inertia about the x and y axes through the CoM,
            shape ``(2,)`` in [kg m^2] (Table I: trunk 8 + arms 3).
        flywheel_angle_limit_rad: largest allowed flywheel (upper-body) rotation, in [rad] (the paper's
            hip limit; the default of ``flywheel_limits``).
        torque_limit_Nm: largest flywheel torque the upper body can produce, in [N m] (the default of
            ``flywheel_limits``).
        foot_length_m, foot_width_m: sole size, in [m].
        gravity_mps2: gravity magnitude, in [m/s^2].
        flywheel_limits: per-axis torque and angle limits with their shapes (box or disc); ``None``: the
            scalars above on both axes, torque a box, angle a disc (see :mod:`surena_sim.flywheel`).
        flywheel_lean: the robot's torso lean mapped to the equivalent flywheel's angle
            (:class:`~surena_sim.flywheel.LeanMap`, from its joint stages); ``None``: the lean is the angle
            (the reduced model itself, the ``lipm`` plant).

    """

    mass_kg: float
    com_height_m: float
    flywheel_inertia_kgm2: tuple[float, float] = (11.0, 11.0)
    flywheel_angle_limit_rad: float = 1.5
    torque_limit_Nm: float = 190.0
    foot_length_m: float = 0.25
    foot_width_m: float = 0.15
    gravity_mps2: float = GRAVITY_MPS2
    flywheel_limits: FlywheelLimits | None = None
    flywheel_lean: LeanMap | None = None

    @property
    def flywheel(self) -> FlywheelLimits:
        """The flywheel's torque and angle limits that the bound, the lipm plant and cp_mpc all apply."""
        if self.flywheel_limits is not None:
            return self.flywheel_limits
        return FlywheelLimits(
            torque_Nm=(self.torque_limit_Nm, self.torque_limit_Nm),
            angle_rad=(self.flywheel_angle_limit_rad, self.flywheel_angle_limit_rad),
        )

    @classmethod
    def table_i(cls) -> RobotParams:
        """Return the paper's Table I values (for tests and the abstract model without a robot file)."""
        return cls(mass_kg=98.0, com_height_m=0.75)

    @property
    def omega_radps(self) -> float:
        """LIPM natural frequency ``sqrt(g / z)``, in [1/s]."""
        return float(np.sqrt(self.gravity_mps2 / self.com_height_m))

    @property
    def weight_N(self) -> float:
        """``m g``, in [N]."""
        return self.mass_kg * self.gravity_mps2


@dataclass(frozen=True)
class FootWrench:
    """Measured wrench of one foot's contact, from its ankle force/torque sensor.

    Attributes:
        force_in_world: ground reaction force on the foot, shape ``(3,)`` in [N].
        torque_about_sole_in_world: ground reaction torque about the sole centre, shape ``(3,)`` in [N m].
        sole_in_world: sole centre (site ``<side>_sole``), shape ``(3,)`` in [m].
        cop_in_world: the foot's CoP on its sole plane, shape ``(2,)`` in [m]; NaN without load.
        in_contact: whether the foot carries load (normal force above a threshold).

    """

    force_in_world: np.ndarray
    torque_about_sole_in_world: np.ndarray
    sole_in_world: np.ndarray
    cop_in_world: np.ndarray
    in_contact: bool


@dataclass(frozen=True)
class StateEstimate:
    """The state estimate of one control tick, computed from what the robot senses.

    Attributes:
        time_s: simulation time, in [s].
        com_in_world: CoM position, shape ``(3,)`` in [m].
        com_velocity_in_world: CoM velocity, shape ``(3,)`` in [m/s].
        linear_momentum_in_world: ``m * com_velocity``, shape ``(3,)`` in [kg m/s].
        angular_momentum_about_com_in_world: centroidal angular momentum, shape ``(3,)`` in [kg m^2/s].
        angular_momentum_rate_about_com_in_world: measured flywheel torque, the moment of the ground
            reaction about the CoM, shape ``(3,)`` in [N m].
        capture_point_in_world: ``xi = c + cdot / omega`` (horizontal), shape ``(2,)`` in [m].
        cop_in_world: overall measured CoP, shape ``(2,)`` in [m].
        cmp_in_world: measured CMP (the GRF line through the CoM meets the ground), shape ``(2,)`` in [m].
        ground_reaction_force_in_world: total ground reaction force, shape ``(3,)`` in [N].
        support: support polygon of the current contact, from the contact geometry.
        omega_radps: LIPM natural frequency used for the CP, in [1/s].
        torso_tilt_in_world: upper-body rotation about world x and y (roll, pitch), shape ``(2,)`` in [rad].
        torso_tilt_rate_in_world: time derivative of ``torso_tilt_in_world``, shape ``(2,)`` in [rad/s];
            ``None`` where the estimator gives none.
        foot_wrenches: measured wrench per foot in contact, keyed ``"left"`` / ``"right"``.
        push_force_true_in_world: the true external push, shape ``(3,)`` in [N]; set only for
            controllers in an explicitly labelled oracle mode, ``None`` otherwise.
        external_force_in_world: the state estimator's measurement of the external force at the CoM from
            the robot's sensors (one sample, unfiltered), shape ``(3,)`` in [N]; ``None`` where the
            estimator gives none (then a controller's push estimate differentiates the linear momentum).
        model_mass_kg: the total mass of the model this estimate was computed with, in [kg]: the
            estimator's, which ``[estimator] adapt_model`` scales to the weight the ankle F/T sensors measure
            in quiet stance (a robot weighs itself); ``None`` where the estimator gives none. A controller
            whose reduced model was built for another mass may follow it (``cp_mpc``:
            ``model_mass_tolerance``).

    """

    time_s: float
    com_in_world: np.ndarray
    com_velocity_in_world: np.ndarray
    linear_momentum_in_world: np.ndarray
    angular_momentum_about_com_in_world: np.ndarray
    angular_momentum_rate_about_com_in_world: np.ndarray
    capture_point_in_world: np.ndarray
    cop_in_world: np.ndarray
    cmp_in_world: np.ndarray
    ground_reaction_force_in_world: np.ndarray
    support: SupportPolygon
    omega_radps: float
    torso_tilt_in_world: np.ndarray = field(default_factory=lambda: np.zeros(2))
    torso_tilt_rate_in_world: np.ndarray | None = None
    foot_wrenches: dict[str, FootWrench] = field(default_factory=dict)
    push_force_true_in_world: np.ndarray | None = None
    external_force_in_world: np.ndarray | None = None
    model_mass_kg: float | None = None

    def replaced(self, **changes: object) -> StateEstimate:
        """Return a copy with ``changes`` (``dataclasses.replace`` without re-running ``__init__``).

        The fields are plain values set once (no ``__post_init__``), so copying them is what ``replace``
        does; the per-tick path replaces two estimates each tick. An unknown field is a ``TypeError``.
        """
        unknown = changes.keys() - _ESTIMATE_FIELDS
        if unknown:
            raise TypeError(f"StateEstimate has no field(s) {sorted(unknown)}")
        new = object.__new__(type(self))
        fields_of_new = new.__dict__
        fields_of_new.update(self.__dict__)
        fields_of_new.update(changes)
        return new


_ESTIMATE_FIELDS = frozenset(StateEstimate.__dataclass_fields__)
