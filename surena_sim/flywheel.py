"""The flywheel's limits: how much torque and how much tilt the upper body has, per horizontal axis.

The reduced model (LIPM + flywheel) lumps the upper body into a flywheel with momentum ``H = [H_x, H_y]``
and angle ``theta = [roll, pitch]`` (about world x and y). Its torque ``Hdot`` and its angle are bounded.
Two shapes are offered for each bound (``"box"`` or ``"disc"``):

- ``"box"``: each axis on its own, ``|v_x| <= L_x`` and ``|v_y| <= L_y``; right when two independent motors
  (hip roll and hip pitch) give the two components.
- ``"disc"``: the magnitude, ``(v_x / L_x)^2 + (v_y / L_y)^2 <= 1`` (an ellipse with the per-axis limits as
  semi-axes; a disc when they are equal); right for one rigid upper body whose lean is limited as a whole,
  which cannot lean ``L`` in pitch and ``L`` in roll at once (``sqrt(2) L`` on a diagonal).

The defaults of :func:`surena_sim.robot.robot_params` (derived from the robot's joint ranges and torque
limits there) are a **box on the torque** (the hip roll and pitch motors are independent) and a **disc on the
angle** (the paper's 1.5 rad limit is the lean of the upper body, whatever its direction). The angle limit may
differ between the two signs of an axis (``angle_negative_rad``): on one foot the stance hip is already
rolled towards the lifted leg and has less range that way (:mod:`surena_sim.joint_flywheel`). A push is
caught by a lean along it, so the bound takes the limits of that sign (:meth:`FlywheelLimits.toward`) and
``cp_mpc``'s per-axis QPs bound their angle state by the two signs' limits on the two sides. The stress bound,
the ``lipm`` plant and ``cp_mpc`` all apply the same :class:`FlywheelLimits`.

A per-axis controller (``cp_mpc`` solves one QP per axis) cannot express a disc. It splits the disc into a
box whose corner lies on the disc (:meth:`FlywheelLimits.split`). The bound maximises over all splits;
``cp_mpc`` takes the bound's best split for the direction of the push it estimates
(:func:`surena_sim.stress.bound.best_split`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

SHAPES = ("box", "disc")

MIN_SPLIT_RAD = 0.1
"""Smallest split angle a controller uses, away from either axis, in [rad]: the minor axis keeps
``sin(0.1)`` (10 %) of its range, so a small error in the push direction never leaves it without any."""


def flywheel_cp_margin(
    torque_limit_Nm: float,
    angle_limit_rad: float,
    inertia_kgm2: float,
    mass_kg: float,
    gravity_mps2: float,
    omega_radps: float,
) -> float:
    """Flywheel CP margin ``d_fw = (tau / (m g)) (1 - exp(-omega t1))^2``, ``t1 = sqrt(theta I / tau)`` [m].

    Zero when the torque, the angle limit or the inertia is zero (no hip strategy).
    """
    if torque_limit_Nm <= 0 or angle_limit_rad <= 0 or inertia_kgm2 <= 0:
        return 0.0
    t1 = math.sqrt(angle_limit_rad * inertia_kgm2 / torque_limit_Nm)
    return torque_limit_Nm / (mass_kg * gravity_mps2) * (1.0 - math.exp(-omega_radps * t1)) ** 2


@dataclass(frozen=True)
class LeanMap:
    """The torso's measured lean mapped to the equivalent flywheel's angle, per axis and sign.

    The reduced model's flywheel has one inertia over its whole angle; the robot's upper body turns first on
    the stance legs (a large inertia), then on the waist (a small one) (:mod:`surena_sim.joint_flywheel`).
    The equivalent flywheel of the same momentum-angle capacity ``sum_k I_k theta_k`` reaches its angle limit
    when the body reaches its joints' ranges, but in between the body's lean is not the flywheel's angle: a
    lean on the legs has used more of the capacity than its share of the angle, one on the waist less. The
    map is the capacity used, ``theta_eq = theta_lim phi(lean) / phi(lean_lim)`` with ``phi`` the
    capacity up to ``lean``: piecewise linear, 0 at 0 and the angle limit at the ranges' end (beyond it, the
    last stage's slope). A controller that plans with ``theta_dot = H / I`` then sees the room the body has
    left, not the room of a flywheel that turned like its torso.

    Attributes:
        lean_rad: per axis ``(roll, pitch)``, per sign ``(+, -)``: the breakpoints of the lean's magnitude,
            increasing from 0, in [rad].
        equivalent_rad: the equivalent angle's magnitude at those breakpoints, in [rad].

    """

    lean_rad: tuple[tuple[tuple[float, ...], tuple[float, ...]], tuple[tuple[float, ...], tuple[float, ...]]]
    equivalent_rad: tuple[
        tuple[tuple[float, ...], tuple[float, ...]], tuple[tuple[float, ...], tuple[float, ...]]
    ]

    def __post_init__(self) -> None:
        for axis in (0, 1):
            for sign in (0, 1):
                x, y = self.lean_rad[axis][sign], self.equivalent_rad[axis][sign]
                if len(x) < 2 or len(x) != len(y) or x[0] != 0.0 or y[0] != 0.0:
                    raise ValueError("a lean map's breakpoints start at (0, 0), two or more per sign")
                if np.any(np.diff(x) <= 0.0) or np.any(np.diff(y) < 0.0):
                    raise ValueError("a lean map's breakpoints must increase")

    def equivalent(self, lean_rad: np.ndarray) -> np.ndarray:
        """Return the equivalent flywheel's angle ``[roll, pitch]`` of a lean ``[roll, pitch]``, in [rad]."""
        lean = np.asarray(lean_rad, dtype=float)[:2]
        out = np.empty(2)
        for axis in (0, 1):
            value = float(lean[axis])
            sign = 0 if value >= 0.0 else 1
            x, y = self.lean_rad[axis][sign], self.equivalent_rad[axis][sign]
            magnitude = abs(value)
            if magnitude <= x[-1]:
                mapped = float(np.interp(magnitude, x, y))
            else:  # past the ranges' end: the last stage's slope
                mapped = y[-1] + (magnitude - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])
            out[axis] = mapped if sign == 0 else -mapped
        return out


@dataclass(frozen=True)
class FlywheelLimits:
    """Torque and angle limits of the flywheel, per world axis ``(x, y)``.

    Attributes:
        torque_Nm: ``(|Hdot_x|, |Hdot_y|)`` limits, in [N m] (>= 0; 0 disables that axis's hip strategy).
        angle_rad: ``(roll, pitch)`` limits towards the positive sign (a turn about +x, +y), in [rad] (> 0);
            both signs unless ``angle_negative_rad`` is given.
        torque_shape: ``"box"`` or ``"disc"`` (see the module docstring).
        angle_shape: ``"box"`` or ``"disc"``.
        angle_negative_rad: ``(roll, pitch)`` limits towards the negative sign (about -x, -y), in [rad] (> 0);
            ``None``: the same as ``angle_rad``. On one foot the stance hip is already rolled towards the
            lifted leg, so the lean that way is shorter than the other (:mod:`surena_sim.joint_flywheel`).

    """

    torque_Nm: tuple[float, float] = (190.0, 190.0)
    angle_rad: tuple[float, float] = (1.5, 1.5)
    torque_shape: str = "box"
    angle_shape: str = "disc"
    angle_negative_rad: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("torque_shape", "angle_shape"):
            if getattr(self, name) not in SHAPES:
                raise ValueError(f"{name} must be one of {', '.join(SHAPES)}, got {getattr(self, name)!r}")
        if min(self.torque_Nm) < 0 or len(self.torque_Nm) != 2:
            raise ValueError(f"torque limits must be two values >= 0, got {self.torque_Nm}")
        if min(self.angle_rad) <= 0 or len(self.angle_rad) != 2:
            raise ValueError(f"angle limits must be two values > 0, got {self.angle_rad}")
        neg = self.angle_negative_rad
        if neg is not None and (len(neg) != 2 or min(neg) <= 0):
            raise ValueError(f"negative-side angle limits must be two values > 0, got {neg}")

    @property
    def angle_toward_negative_rad(self) -> tuple[float, float]:
        """``(roll, pitch)`` limits towards the negative sign, in [rad] (``angle_rad`` when symmetric)."""
        return self.angle_rad if self.angle_negative_rad is None else self.angle_negative_rad

    def toward(self, direction: np.ndarray | None) -> FlywheelLimits:
        """Return the symmetric limits of the lean a push along ``direction`` (world x, y) asks for.

        A push along +x is caught by a pitch about +y (the upper body leans with the push), a push along +y
        by a roll about -x. Per axis the limit of that sign is kept for both signs; an axis the push does
        not drive (a zero component, or no direction) keeps the smaller of its two.
        """
        if self.angle_negative_rad is None:
            return self
        pos, neg = self.angle_rad, self.angle_toward_negative_rad
        u = np.zeros(2) if direction is None else np.asarray(direction, dtype=float)[:2]
        # roll (index 0) answers the y component with the opposite sign, pitch (index 1) the x component
        lean = (-float(u[1]), float(u[0]))
        angle = tuple(
            pos[k] if lean[k] > 0 else neg[k] if lean[k] < 0 else min(pos[k], neg[k]) for k in (0, 1)
        )
        return replace(self, angle_rad=(angle[0], angle[1]), angle_negative_rad=None)

    # --- one quantity ---------------------------------------------------------------------------------

    @staticmethod
    def _norm(
        value: np.ndarray,
        limits: tuple[float, float],
        shape: str,
        negative: tuple[float, float] | None = None,
    ) -> float:
        """How far ``value`` is into its limit set: <= 1 inside (inf on an axis whose limit is 0).

        ``negative``: the limits of negative components (default ``limits``).
        """
        raw = np.asarray(value, dtype=float)[:2]
        v = np.abs(raw)
        lim = [negative[k] if negative is not None and raw[k] < 0 else limits[k] for k in (0, 1)]
        ratio = np.array([v[k] / lim[k] if lim[k] > 0 else (math.inf if v[k] > 0 else 0.0) for k in (0, 1)])
        return float(np.max(ratio)) if shape == "box" else float(math.hypot(ratio[0], ratio[1]))

    def angle_ratio(self, angle_rad: np.ndarray) -> float:
        """``angle_rad`` ([roll, pitch]) over its limit: > 1 means past the limit (box: per axis).

        Each component is measured against the limit of its own sign.
        """
        return self._norm(angle_rad, self.angle_rad, self.angle_shape, self.angle_negative_rad)

    def angle_left_rad(self, angle_rad: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
        """How far each axis may lean, each sign, with the other axis where ``angle_rad`` has it.

        ``angle_rad``: the current ``[roll, pitch]``, in [rad]. Returns ``(towards +, towards -)``, each
        ``(roll, pitch)`` magnitudes in [rad]: the axis's own limit of that sign (box), or where the disc
        (an ellipse, each sign's own semi-axes) meets that sign's half-line at the other axis's current
        angle (0 once the other axis alone is past the disc).
        """
        value = np.asarray(angle_rad, dtype=float)[:2]
        pos, neg = self.angle_rad, self.angle_toward_negative_rad
        if self.angle_shape == "box":
            return (pos[0], pos[1]), (neg[0], neg[1])
        # the other component's share of the disc, each measured against the limit of its own sign
        share = [abs(float(value[k])) / (pos[k] if value[k] >= 0 else neg[k]) for k in (0, 1)]
        room = [math.sqrt(max(0.0, 1.0 - share[1 - k] ** 2)) for k in (0, 1)]
        return (pos[0] * room[0], pos[1] * room[1]), (neg[0] * room[0], neg[1] * room[1])

    def clip_torque(self, torque_Nm: np.ndarray) -> np.ndarray:
        """Return ``torque_Nm`` ([Hdot_x, Hdot_y]) brought inside the torque limit, shape ``(2,)``.

        Box: clipped per axis. Disc: scaled down along its own direction.
        """
        tau = np.asarray(torque_Nm, dtype=float)[:2].copy()
        lim = np.asarray(self.torque_Nm, dtype=float)
        if self.torque_shape == "box":
            return np.clip(tau, -lim, lim)
        r = self._norm(tau, self.torque_Nm, "disc")
        return tau / r if r > 1.0 else tau

    # --- the per-axis split ---------------------------------------------------------------------------

    def split(self, phi_rad: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Per-axis box limits for a split angle ``phi`` in [0, pi/2] (0: all to the x axis's quantities).

        Returns ``(torque (x, y), angle (roll, pitch))`` in [N m] and [rad]. A box-shaped quantity keeps its
        limits whatever ``phi``; a disc-shaped one gets the corner ``(L_x sin phi, L_y cos phi)`` of its
        ellipse, where ``phi`` measures how much of it goes to the y-axis CP: the **x** CP is moved by the
        torque about **y** and the pitch, the y CP by the torque about x and the roll.
        """
        torque, (positive, _) = self.split_signed(phi_rad)
        return torque, positive

    def split_signed(
        self, phi_rad: float
    ) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
        """:meth:`split` with both signs: ``(torque (x, y), (angle towards +, angle towards -))``.

        Each angle pair is ``(roll, pitch)`` in [rad], the disc's corner taken on each sign's own limits.
        """
        c, s = math.cos(phi_rad), math.sin(phi_rad)
        tx, ty = self.torque_Nm
        torque = (tx, ty) if self.torque_shape == "box" else (tx * s, ty * c)
        out = []
        for ax, ay in (self.angle_rad, self.angle_toward_negative_rad):
            out.append((ax, ay) if self.angle_shape == "box" else (ax * s, ay * c))
        return torque, (out[0], out[1])

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON dict (for ``stress.json`` and ``surena-sim model``)."""
        out: dict[str, object] = {
            "torque_Nm": list(self.torque_Nm),
            "angle_rad": list(self.angle_rad),
            "torque_shape": self.torque_shape,
            "angle_shape": self.angle_shape,
        }
        if self.angle_negative_rad is not None:
            out["angle_negative_rad"] = list(self.angle_negative_rad)
        return out
