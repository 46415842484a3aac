"""Support polygons: convex hulls of contact points on the ground plane, and distances to them.

A support polygon is stored as its vertices in the world frame, ``(K, 2)`` metres, counter-clockwise.
``K == 1`` is a point contact (the rock), ``K == 2`` a line contact (the beam), ``K >= 3`` an area.
The geometry that produces the vertices (which contacts the feet make) lives in ``surena_sim.contacts``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_DEGENERATE_M = 1e-6  # hull extents below this collapse to a segment or a point, in [m]


def convex_hull(points_in_world: np.ndarray) -> np.ndarray:
    """Convex hull (monotone chain) of planar points.

    Args:
        points_in_world: points, shape ``(n, 2)`` in [m], n >= 1.

    Returns:
        Hull vertices counter-clockwise, shape ``(K, 2)``; K = 1 or 2 for degenerate sets.

    """
    pts = np.unique(np.round(np.asarray(points_in_world, dtype=float).reshape(-1, 2), 9), axis=0)
    if len(pts) == 0:
        raise ValueError("convex_hull needs at least one point")
    if len(pts) <= 2:
        if len(pts) == 2 and np.linalg.norm(pts[1] - pts[0]) < _DEGENERATE_M:
            return pts[:1]
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    hull = np.array(lower[:-1] + upper[:-1])
    if len(hull) < 3:
        # collinear set: keep the two extreme points
        direction = pts[-1] - pts[0]
        proj = pts @ direction
        return np.array([pts[np.argmin(proj)], pts[np.argmax(proj)]])
    return hull


DEFAULT_SUPPORT_MARGIN_M = 0.01
"""The built-in controllers' default safety inset of the support footprint, in [m] (a CoP planned on an edge
tips the foot; the whole-body layer's contact points lie as far inside the sole edges)."""


DEFAULT_SUPPORT_MARGIN_FRACTION = 0.4
"""The largest fraction of an edge's distance from the centre the built-in controllers' inset takes: a 2 cm
beam keeps its middle 1.2 cm (0.5, the middle half, until the thirteenth session: with it the ``lipm``
plant's beam map stayed at 0.88-0.89 of the bound, 0.90 with 0.4; 0.25 gave 0.91 there, but the full body's
stance foot then tilted past 0.1 rad at smaller sideways pushes: lumber map mean 0.919 -> 0.884, with 0.4
0.915). A sole (7.5 cm from its centre across) loses the full 1 cm margin."""


@dataclass(frozen=True)
class SupportPolygon:
    """Convex support region on the ground, in the world frame.

    Attributes:
        vertices_in_world: counter-clockwise vertices, shape ``(K, 2)`` in [m].
        height_m: ground height of the contact, in [m] (z of the contact points).

    """

    vertices_in_world: np.ndarray
    height_m: float = 0.0

    @classmethod
    def from_points(cls, points_in_world: np.ndarray, height_m: float = 0.0) -> SupportPolygon:
        """Support polygon as the convex hull of contact points, shape ``(n, 2)`` in [m]."""
        return cls(convex_hull(points_in_world), float(height_m))

    @classmethod
    def rectangle(cls, center_in_world: np.ndarray, length_m: float, width_m: float) -> SupportPolygon:
        """Axis-aligned rectangle of ``length_m`` along x and ``width_m`` along y."""
        cx, cy = float(center_in_world[0]), float(center_in_world[1])
        hx, hy = 0.5 * length_m, 0.5 * width_m
        return cls.from_points(
            np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])
        )

    @property
    def kind(self) -> str:
        """``"point"``, ``"line"`` or ``"area"``."""
        return {1: "point", 2: "line"}.get(len(self.vertices_in_world), "area")

    @property
    def center_in_world(self) -> np.ndarray:
        """Centroid of the region (area centroid for polygons), shape ``(2,)`` in [m]."""
        v = self.vertices_in_world
        if len(v) < 3:
            return v.mean(axis=0)
        x, y = v[:, 0], v[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cross = x * yn - xn * y
        area = 0.5 * cross.sum()
        if abs(area) < 1e-12:
            return v.mean(axis=0)
        return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounding box ``(lower, upper)``, each shape ``(2,)`` in [m]."""
        return self.vertices_in_world.min(axis=0), self.vertices_in_world.max(axis=0)

    def closest_point(self, point_in_world: np.ndarray) -> np.ndarray:
        """Closest point of the region to ``point_in_world`` (itself if inside), shape ``(2,)``."""
        p = np.asarray(point_in_world, dtype=float)[:2]
        v = self.vertices_in_world
        if len(v) == 1:
            return v[0].copy()
        if len(v) >= 3 and self._inside(p):
            return p.copy()
        best, best_d = v[0], np.inf
        for a, b in zip(v, np.roll(v, -1, axis=0)[: len(v) if len(v) >= 3 else 1], strict=False):
            ab = b - a
            t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
            q = a + t * ab
            d = float(np.linalg.norm(p - q))
            if d < best_d:
                best, best_d = q, d
        return np.asarray(best, dtype=float)

    def distance_outside(self, point_in_world: np.ndarray) -> float:
        """Distance from the region to a point, 0 when inside, in [m]."""
        p = np.asarray(point_in_world, dtype=float)[:2]
        return float(np.linalg.norm(p - self.closest_point(p)))

    def contains(self, point_in_world: np.ndarray, tolerance_m: float = 1e-9) -> bool:
        """Whether the point lies in the region, up to ``tolerance_m``."""
        return self.distance_outside(point_in_world) <= tolerance_m

    def halfspaces(self) -> tuple[np.ndarray, np.ndarray]:
        """Inequalities ``A p <= b`` describing an area polygon: ``A`` shape ``(K, 2)``, ``b`` shape ``(K,)``.

        For a point or line contact this is the axis-aligned bounding box (4 rows), which is exact for a
        point and for a line along x or y.
        """
        v = self.vertices_in_world
        if len(v) < 3:
            lo, hi = self.bounds()
            A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
            return A, np.array([hi[0], -lo[0], hi[1], -lo[1]])
        edges = np.roll(v, -1, axis=0) - v
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return normals, np.einsum("ij,ij->i", normals, v)

    def margin_along(
        self, direction_in_world: np.ndarray, from_point_in_world: np.ndarray | None = None
    ) -> float:
        """Distance from a point (default the centre) to the boundary along a unit direction, in [m]."""
        d = np.asarray(direction_in_world, dtype=float)[:2]
        d = d / max(np.linalg.norm(d), 1e-12)
        p0 = self.center_in_world if from_point_in_world is None else np.asarray(from_point_in_world)[:2]
        # support function of the region in direction d, minus the point's projection
        return max(0.0, float(np.max(self.vertices_in_world @ d) - p0 @ d))

    def inset(self, margin_m: float, max_fraction: float = DEFAULT_SUPPORT_MARGIN_FRACTION) -> SupportPolygon:
        """Return the region shrunk by a safety margin: each edge moved inwards, the ends of a line pulled in.

        Each edge (of an area) or end (of a line) moves towards the centre by ``min(margin_m, max_fraction *
        its distance from the centre)``: a 0.25 x 0.15 m sole with 0.01 m loses 1 cm on every side, a 2 cm
        beam strip keeps its middle 1.2 cm across (the default fraction, the controllers') and loses 1 cm at
        its ends; a point stays a point.

        Args:
            margin_m: the margin, in [m] (>= 0; 0 returns the region itself).
            max_fraction: the largest fraction of an edge's distance from the centre it may move, in (0, 1).

        """
        if margin_m < 0 or not 0 < max_fraction < 1:
            raise ValueError(
                f"inset: margin must be >= 0 and max_fraction in (0, 1), got {margin_m}, {max_fraction}"
            )
        v = self.vertices_in_world
        if margin_m == 0 or len(v) == 1:
            return self
        c = self.center_in_world
        if len(v) == 2:
            out = np.array(
                [p + min(margin_m, max_fraction * np.linalg.norm(c - p)) * _unit(c - p) for p in v]
            )
            return SupportPolygon(out, self.height_m)
        A, b = self.halfspaces()
        b = b - np.minimum(margin_m, max_fraction * (b - A @ c))
        points = []
        for i in range(len(A)):
            for j in range(i + 1, len(A)):
                det = A[i, 0] * A[j, 1] - A[i, 1] * A[j, 0]
                if abs(det) < 1e-12:
                    continue
                p = np.array([b[i] * A[j, 1] - b[j] * A[i, 1], A[i, 0] * b[j] - A[j, 0] * b[i]]) / det
                if np.all(A @ p <= b + 1e-12):
                    points.append(p)
        return SupportPolygon(convex_hull(np.array(points)), self.height_m)

    def _inside(self, p: np.ndarray) -> bool:
        A, b = self.halfspaces()
        return bool(np.all(A @ p <= b + 1e-12))


def check_inset(
    margin_m: float, max_fraction: float = DEFAULT_SUPPORT_MARGIN_FRACTION, margin_key: str = "support_margin"
) -> None:
    """Check a safety inset: ``margin_m >= 0`` [m] and ``0 < max_fraction < 1``.

    Raises ``ValueError`` naming the controllers' key (``margin_key``, ``support_margin_fraction``); the
    controllers' parameters and :class:`SupportInset` check them the same way.
    """
    if not margin_m >= 0:
        raise ValueError(f"{margin_key} must be >= 0, got {margin_m}")
    if not 0 < max_fraction < 1:
        raise ValueError(f"support_margin_fraction must be in (0, 1), got {max_fraction}")


class SupportInset:
    """A controller's view of the support: the footprint inset by a margin (:meth:`SupportPolygon.inset`).

    The estimate's polygon object changes only when the footprint does, so the inset is cached on it.

    Args:
        margin_m: the safety margin, in [m] (>= 0).
        max_fraction: the largest fraction of an edge's distance from the centre the margin takes, in (0, 1)
            (a narrow beam keeps ``1 - max_fraction`` of its width).

    """

    def __init__(
        self,
        margin_m: float = DEFAULT_SUPPORT_MARGIN_M,
        max_fraction: float = DEFAULT_SUPPORT_MARGIN_FRACTION,
    ) -> None:
        check_inset(margin_m, max_fraction)
        self.margin_m = float(margin_m)
        self.max_fraction = float(max_fraction)
        self._footprint: SupportPolygon | None = None
        self._usable: SupportPolygon | None = None

    def set_margin(self, margin_m: float) -> None:
        """Use another margin from now on, in [m] (>= 0): a controller choosing it per stance at reset."""
        check_inset(margin_m, self.max_fraction)
        if float(margin_m) != self.margin_m:
            self.margin_m = float(margin_m)
            self._footprint = self._usable = None

    def __call__(self, footprint: SupportPolygon) -> SupportPolygon:
        """Return the usable region of ``footprint``."""
        if footprint is not self._footprint:
            self._footprint = footprint
            self._usable = footprint.inset(self.margin_m, self.max_fraction)
        return self._usable


def controller_support_inset(controller: object) -> SupportInset | None:
    """Return a balance controller's inset of the footprint (its ``usable_support``), or ``None``.

    A controller that plans its CoP in an inset footprint says so with a :class:`SupportInset` attribute
    ``usable_support`` (``cp_mpc``: ``support_margin``, ``support_margin_fraction``); the plant's
    whole-body layer then keeps a beam strip's contact forces in the same region. ``None`` (a controller
    without one): the layer uses the default inset.
    """
    inset = getattr(controller, "usable_support", None)
    return inset if isinstance(inset, SupportInset) else None


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else np.zeros_like(v)
