"""The analytic capturability bound of the LIPM + flywheel (Pratt et al. 2006), for the stress test.

One axis. With the CMP ``cmp = p + tau / (m g)`` the capture point obeys ``xidot = omega (xi - cmp) + F /
(m omega)``; it stays bounded iff ``xi(0) + int_0^inf e^{-omega t} F(t) / (m omega) dt =
int_0^inf omega e^{-omega t} cmp(t) dt``. Starting balanced (``xi(0)`` at the reference), a rectangular push
``F`` for ``dt`` asks the CMP's exponentially weighted average to move by

    s = F (1 - exp(-omega dt)) / (m omega^2).

The CoP can contribute any point of the support polygon (hold it there); the flywheel, with
``|tau| <= tau_max`` and ``|theta| <= theta_max``, at most (bang-bang ``+tau_max`` for ``t1``, ``-tau_max``
for ``t1``, ending at rest at ``theta_max``, ``t1 = sqrt(theta_max I / tau_max)``)

    d_fw = (tau_max / (m g)) (1 - exp(-omega t1))^2.

So the push is recoverable iff ``s <= d + d_fw`` (``d`` the CoP margin from the reference in the push
direction): ``F_max = m omega^2 (d + d_fw) / (1 - exp(-omega dt))`` (NOTES section 2). Table I (m 98 kg,
z 0.75 m, tau 190 N m, I 8 + 3 kg m^2, theta 1.5 rad): d_fw = 0.085 m; dt = 0.05 s: point contact 660 N;
a foot along x (d = 0.125 m) 970 N with the ankle only, 1630 N with the hip.

Oblique directions. The axes decouple: the x-axis CP is moved by the torque about y (inertia ``I_y``) and
the pitch, the y-axis CP by the torque about x (``I_x``) and the roll. The limits are the robot's
:class:`~surena_sim.flywheel.FlywheelLimits`, each quantity a box (per axis) or a disc (magnitude). Given a
split of the disc-shaped budgets between the axes (:meth:`FlywheelLimits.split`, angle ``phi``), the axes are
independent boxes and the set of CMP averages reachable is the Minkowski sum
``K(phi) = (P - xi_ref) + [-d_fw_x, d_fw_x] x [-d_fw_y, d_fw_y]`` of the support polygon (relative to its
centre) and the flywheel box. A push along the unit vector ``u`` is recoverable iff ``s u`` lies in
``K(phi)`` for some split: the margin along ``u`` is the largest *ray distance* from the centre to the
boundary of ``K(phi)`` over ``phi`` (sampled every ``90 / SPLIT_SAMPLES`` deg, then refined). With both
limits boxes there is one split and this is the exact box of the earlier bound. Angle limits of two signs
(one foot: the lean towards the lifted leg is the shorter) are taken for the lean the push asks for
(:meth:`FlywheelLimits.toward`). For an axis-aligned direction
and a polygon symmetric about its centre it is exactly the 1-D ``d + d_fw`` (the whole disc to that axis).
The bound is ideal (instant CoP motion, bang-bang torque from the push's start, known push): no controller
with these limits can exceed it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from surena_sim.flywheel import FlywheelLimits, flywheel_cp_margin
from surena_sim.state import RobotParams
from surena_sim.support import SupportPolygon, convex_hull

__all__ = [
    "CapturabilityBound",
    "capturability_bound",
    "flywheel_cp_margin",
    "max_force_1d",
    "ray_distance",
]


def max_force_1d(margin_m: float, push_duration_s: float, mass_kg: float, omega_radps: float) -> float:
    """Largest rectangular push force for a total CMP margin ``margin_m`` [m] (``d + d_fw``), in [N]."""
    if push_duration_s <= 0:
        raise ValueError(f"push duration must be > 0, got {push_duration_s}")
    return mass_kg * omega_radps**2 * margin_m / (1.0 - math.exp(-omega_radps * push_duration_s))


def ray_distance(vertices: np.ndarray, direction: np.ndarray) -> float:
    """Distance from the origin to the boundary of a convex polygon along a unit direction, in [m].

    Args:
        vertices: the polygon (any order: its hull is taken), shape ``(K, 2)``; a point or a segment allowed.
        direction: unit vector, shape ``(2,)``.

    Returns:
        ``max {r >= 0 : r u in hull}``; 0 if the origin is outside the hull.

    """
    u = np.asarray(direction, dtype=float)
    u = u / max(np.linalg.norm(u), 1e-12)
    hull = convex_hull(np.asarray(vertices, dtype=float).reshape(-1, 2))
    if len(hull) == 1:
        return 0.0
    if len(hull) == 2:
        a, b = hull
        ab = b - a
        cross = ab[0] * u[1] - ab[1] * u[0]
        if abs(cross) > 1e-12 * max(np.linalg.norm(ab), 1e-12):
            return 0.0  # the ray leaves a segment at once, unless it runs along it
        r = [float(v @ u) for v in hull if abs(v[0] * u[1] - v[1] * u[0]) < 1e-12]
        return max([0.0, *r]) if len(r) == 2 else 0.0
    best = math.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        n = np.array([b[1] - a[1], a[0] - b[0]])  # outward normal of a counter-clockwise edge
        offset = float(n @ a)
        if offset < -1e-12:
            return 0.0  # origin outside
        nu = float(n @ u)
        if nu > 1e-15:
            best = min(best, offset / nu)
    return 0.0 if not math.isfinite(best) else best


SPLIT_SAMPLES = 90
"""Split angles sampled over [0, 90] deg when a limit is a disc (then refined around the best)."""


@dataclass(frozen=True)
class CapturabilityBound:
    """The bound for one push direction, with every parameter it used (for ``stress.json``).

    Attributes:
        angle_deg: push direction in the horizontal plane (0 = +x, 90 = +y), in [deg].
        push_duration_s: rectangular push duration, in [s].
        mass_kg, com_height_m, gravity_mps2, omega_radps: the LIPM.
        torque_limit_Nm: flywheel torque bound per axis, in [N m] (the larger of the two axes).
        angle_limit_rad: flywheel angle bound, in [rad] (the larger of the two axes).
        inertia_kgm2: flywheel inertia about x and y, ``(I_x, I_y)`` in [kg m^2].
        flywheel_margin_m: ``(d_fw_x, d_fw_y)``: CP margins of the flywheel along x (from ``I_y``) and y
            (from ``I_x``), in [m].
        support_margin_m: ray distance from the polygon centre to its boundary along the direction, in [m].
        total_margin_m: ray distance to the boundary of polygon + flywheel box, in [m].
        max_force_N: the largest recoverable force, in [N].
        max_impulse_Ns: ``max_force_N * push_duration_s``, in [N s].
        flywheel_limits: the limits used (``FlywheelLimits.to_dict()``).
        split_deg: the split of the disc-shaped budgets that gives the bound, in [deg] (0: all to x).

    """

    angle_deg: float
    push_duration_s: float
    mass_kg: float
    com_height_m: float
    gravity_mps2: float
    omega_radps: float
    torque_limit_Nm: float
    angle_limit_rad: float
    inertia_kgm2: tuple[float, float]
    flywheel_margin_m: tuple[float, float]
    support_margin_m: float
    total_margin_m: float
    max_force_N: float
    max_impulse_Ns: float
    flywheel_limits: dict[str, Any] | None = None
    split_deg: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict of every field."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _flywheel_box(
    limits: FlywheelLimits, phi_rad: float, robot: RobotParams, inertia: tuple[float, float]
) -> tuple[float, float]:
    """``(d_fw_x, d_fw_y)`` of one split: the x CP from the torque about y and pitch, y from x and roll."""
    (tau_x, tau_y), (roll, pitch) = limits.split(phi_rad)
    w, m, g = robot.omega_radps, robot.mass_kg, robot.gravity_mps2
    ix, iy = inertia
    return (
        flywheel_cp_margin(tau_y, pitch, iy, m, g, w),
        flywheel_cp_margin(tau_x, roll, ix, m, g, w),
    )


def _total_margin(rel: np.ndarray, box_half: tuple[float, float], u: np.ndarray) -> float:
    dx, dy = box_half
    box = np.array([[dx, dy], [-dx, dy], [-dx, -dy], [dx, -dy]])
    return ray_distance((rel[:, None, :] + box[None, :, :]).reshape(-1, 2), u)


def best_split(
    limits: FlywheelLimits,
    support_rel_vertices: np.ndarray,
    direction: np.ndarray,
    robot: RobotParams,
    min_split_rad: float = 0.0,
) -> tuple[float, float]:
    """Find the split of the disc-shaped flywheel budgets that lets the CMP go farthest along ``direction``.

    Args:
        limits: the flywheel limits (with both limits boxes there is nothing to split: ``phi = 0``); with
            limits of two signs, those of the lean ``direction`` asks for (:meth:`FlywheelLimits.toward`).
        support_rel_vertices: the support polygon relative to the CP reference, shape ``(K, 2)`` in [m].
        direction: unit horizontal direction, shape ``(2,)``.
        robot: mass, gravity, LIPM frequency and the flywheel inertia ``(I_x, I_y)``.
        min_split_rad: keep ``phi`` in ``[min_split, pi/2 - min_split]`` (a controller leaves each axis a
            little of the budget; the bound uses 0).

    Returns:
        ``(phi, margin)``: the split angle in [rad] (:meth:`FlywheelLimits.split`) and the ray distance
        from the reference to the boundary of support + flywheel box along ``direction``, in [m].

    """
    inertia = (float(robot.flywheel_inertia_kgm2[0]), float(robot.flywheel_inertia_kgm2[1]))
    rel = np.asarray(support_rel_vertices, dtype=float).reshape(-1, 2)
    u = np.asarray(direction, dtype=float)
    limits = limits.toward(u)
    lo, hi = float(min_split_rad), 0.5 * math.pi - float(min_split_rad)
    if limits.torque_shape == "box" and limits.angle_shape == "box":
        return 0.0, _total_margin(rel, _flywheel_box(limits, 0.0, robot, inertia), u)
    coarse = np.linspace(lo, hi, SPLIT_SAMPLES + 1)
    scores = [_total_margin(rel, _flywheel_box(limits, p, robot, inertia), u) for p in coarse]
    k = int(np.argmax(scores))
    step = (hi - lo) / SPLIT_SAMPLES
    fine = np.linspace(max(lo, coarse[k] - step), min(hi, coarse[k] + step), 41)
    best_phi, best = float(coarse[k]), float(scores[k])
    for phi in fine:
        d = _total_margin(rel, _flywheel_box(limits, float(phi), robot, inertia), u)
        if d > best + 1e-15:
            best_phi, best = float(phi), d
    return best_phi, best


def capturability_bound(
    robot: RobotParams,
    support: SupportPolygon,
    angle_deg: float,
    push_duration_s: float,
    torque_limit_Nm: float | None = None,
    angle_limit_rad: float | None = None,
    limits: FlywheelLimits | None = None,
) -> CapturabilityBound:
    """Return the bound for a push along ``angle_deg`` lasting ``push_duration_s`` (see the module doc).

    Args:
        robot: mass, CoM height, flywheel inertia ``(I_x, I_y)`` and flywheel limits (``robot.flywheel``).
        support: the support polygon; the CP reference is its centre.
        angle_deg: push direction, in [deg] (0 = +x, 90 = +y).
        push_duration_s: push duration, in [s] (> 0).
        torque_limit_Nm: the same torque limit on both axes instead of the robot's (0: the ankle strategy
            alone).
        angle_limit_rad: the same angle limit on both axes instead of the robot's.
        limits: flywheel limits instead of ``robot.flywheel`` (the two overrides above then apply to them).

    """
    lim = robot.flywheel if limits is None else limits
    if torque_limit_Nm is not None:
        lim = replace(lim, torque_Nm=(float(torque_limit_Nm), float(torque_limit_Nm)))
    if angle_limit_rad is not None:
        lim = replace(
            lim, angle_rad=(float(angle_limit_rad), float(angle_limit_rad)), angle_negative_rad=None
        )
    w, m = robot.omega_radps, robot.mass_kg
    inertia = (float(robot.flywheel_inertia_kgm2[0]), float(robot.flywheel_inertia_kgm2[1]))
    a = math.radians(angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    lim = lim.toward(u)  # the lean this push asks for: its sign's angle limits
    rel = support.vertices_in_world - support.center_in_world
    d_support = ray_distance(rel, u)
    best_phi, d_total = best_split(lim, rel, u, robot)
    best_box = _flywheel_box(lim, best_phi, robot, inertia)
    force = max_force_1d(d_total, push_duration_s, m, w)
    return CapturabilityBound(
        angle_deg=float(angle_deg),
        push_duration_s=float(push_duration_s),
        mass_kg=m,
        com_height_m=robot.com_height_m,
        gravity_mps2=robot.gravity_mps2,
        omega_radps=w,
        torque_limit_Nm=float(max(lim.torque_Nm)),
        angle_limit_rad=float(max(lim.angle_rad)),
        inertia_kgm2=inertia,
        flywheel_margin_m=best_box,
        support_margin_m=d_support,
        total_margin_m=d_total,
        max_force_N=force,
        max_impulse_Ns=force * push_duration_s,
        flywheel_limits=lim.to_dict(),
        split_deg=math.degrees(best_phi),
    )
