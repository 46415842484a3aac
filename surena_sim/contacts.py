"""The support polygon of the current contact, from the contact geometry, every tick.

Which soles support: those MuJoCo reports in contact with the terrain (or, with no reported contact, a
stance sole within ``FALLBACK_GAP_M`` of it). What each supporting stance sole contributes is its footprint on
the terrain, from the geometry, while it is near level (within ``EDGE_TILT_RAD``); a sole rolled onto an
edge, or a swing sole that touches, contributes its reported contact points. The
support polygon is the convex hull (:meth:`SupportPolygon.from_points`) on the ground plane:

What a stance sole contributes on each terrain kind comes from :mod:`surena_sim.terrains`:

- floor (and mat): the four sole corners projected on the ground;
- lumber: the strip where the sole's footprint overlaps the beam top (a convex clip, at most the beam's
  width across);
- rock (a point-contact terrain): always computed geometrically, every tick: the point where the sphere
  meets the sole plane,
  ``centre + r * z_foot`` (z_foot: the sole's outward normal reversed), which moves as the foot rolls.
  MuJoCo's own sphere-box contact point is this point up to half the penetration along the normal.

Nothing is typed in per scenario: the geometry is read from the compiled model (geom sizes and poses).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from surena_sim.support import SupportPolygon
from surena_sim.terrains import get_terrain

if TYPE_CHECKING:
    from surena_sim.scene import Scene

FALLBACK_GAP_M = 0.005  # a sole within this height of the support with no reported contact uses the fallback
ROCK_CONTACT_RADIUS_M = 0.01  # a stance-sole contact this close to the rock point is the rock's own
REUSE_TOLERANCE_M = 1e-6
EDGE_TILT_RAD = 0.02  # a stance sole tilted more than this from level supports on its reported contacts only
_COS_EDGE_TILT = float(
    np.cos(EDGE_TILT_RAD)
)  # the previous polygon is returned when no support point moved more than this

_NO_POINTS = np.empty((0, 3))
_NO_POINTS.flags.writeable = False

#: Sole corners in the sole geom's frame, as multiples of its half sizes, bottom face (z = -1).
_CORNERS = np.array([[1.0, 1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, -1.0], [1.0, -1.0, -1.0]])


class SupportTracker:
    """Computes the support polygon of a scene's stance from ``MjData``, reusing its buffers.

    Args:
        scene: the scene (terrain kind, sole and terrain geom ids).

    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        model = scene.model
        self._model = model
        self._sole_ids = tuple(int(scene.sole_geom_ids[s]) for s in scene.stance_sides)
        self._all_sole_ids = tuple(int(scene.sole_geom_ids[s]) for s in ("left", "right"))
        self._terrain_ids = np.array(scene.terrain_geom_ids, dtype=int)
        self._support_id = scene.support_geom_id
        self._kind = scene.terrain
        self.terrain = get_terrain(scene.terrain)
        self._point_contact = self.terrain.point_contact
        self.model = model
        self.height_m = self._height = scene.support_height_m
        self._support_pos = model.geom_pos[self._support_id].copy()
        self._support_size = model.geom_size[self._support_id].copy()
        self._rock_radius = float(self._support_size[0])
        self._rock_centre = tuple(float(x) for x in self._support_pos)
        self._corner_scale = {int(g): _CORNERS * model.geom_size[g] for g in self._all_sole_ids}
        self._sole_of_geom = np.full(model.ngeom, -1, dtype=int)
        self._sole_of_geom[list(self._all_sole_ids)] = self._all_sole_ids
        self._last: SupportPolygon | None = None
        #: a memo of the sole corners per ``(id(data), sole geom)`` (and of the beam strip per ``(id(data),
        #: sole geom, 1)``) while one state is read (``None``: off; set by the plant around its estimate):
        #: the plant's estimate asks for the same corners several times a tick
        self.corner_memo: dict[tuple[int, ...], np.ndarray] | None = None
        #: per side, whether that sole touched the terrain at the last :meth:`support_polygon` call
        self.touching: dict[str, bool] = {"left": False, "right": False}
        self._last_points = np.empty((0, 2))

    # ----------------------------------------------------------------------------------------------
    def _contact_soles(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Per active contact, the sole geom it involves with the terrain (-1 if none), and the positions."""
        n = data.ncon
        if n == 0:
            return np.empty(0, dtype=int), np.empty((0, 3))
        contact = data.contact
        geom = contact.geom[:n]
        # The collision filter (robot contype 2 / conaffinity 1, terrain 1 / 2) leaves only robot-terrain
        # pairs, so a contact involving a sole is a sole-terrain contact.
        sole = np.maximum(self._sole_of_geom[geom[:, 0]], self._sole_of_geom[geom[:, 1]])
        sole[contact.efc_address[:n] < 0] = -1
        return sole, contact.pos[:n]

    def contact_points_in_world(self, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Positions of the active contacts between one sole and the terrain, shape ``(n, 3)`` in [m]."""
        sole, pos = self._contact_soles(data)
        return pos[sole == sole_geom_id]

    def sole_corners_in_world(self, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Return the four bottom corners of a sole box, shape ``(4, 3)`` in [m] (do not modify it).

        With :attr:`corner_memo` set (the caller guarantees ``data`` does not change meanwhile) the corners
        of one ``(data, sole)`` are computed once and the same array is returned again.
        """
        memo = self.corner_memo
        if memo is not None:
            key = (id(data), int(sole_geom_id))
            corners = memo.get(key)
            if corners is None:
                R = data.geom_xmat[sole_geom_id].reshape(3, 3)
                corners = memo[key] = data.geom_xpos[sole_geom_id] + self._corner_scale[key[1]] @ R.T
            return corners
        R = data.geom_xmat[sole_geom_id].reshape(3, 3)
        return data.geom_xpos[sole_geom_id] + self._corner_scale[int(sole_geom_id)] @ R.T

    def rock_point_in_world(self, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Where the rock sphere meets the sole plane: ``centre + r * z_sole``, shape ``(3,)`` in [m]."""
        z_sole = data.geom_xmat[sole_geom_id].reshape(3, 3)[:, 2]
        return self._support_pos + self._support_size[0] * z_sole

    def beam_strip_in_world(self, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Overlap of the sole footprint with the beam top, shape ``(k, 2)`` in [m] (empty if none).

        Memoised with the corners (:attr:`corner_memo`; do not modify the array returned).
        """
        memo = self.corner_memo
        key = (id(data), int(sole_geom_id), 1)
        if memo is not None:
            strip = memo.get(key)
            if strip is not None:
                return strip
        foot = self.sole_corners_in_world(data, sole_geom_id)[:, :2]
        cx, cy = self._support_pos[:2]
        hx, hy = self._support_size[:2]
        strip = clip_polygon_to_box(foot, cx - hx, cx + hx, cy - hy, cy + hy)
        if memo is not None:
            memo[key] = strip
        return strip

    def _sole_gap(self, data: mujoco.MjData, sole_geom_id: int) -> float:
        """Height of the sole above the support, in [m] (negative when penetrating)."""
        return self.terrain.sole_gap(self, data, sole_geom_id)

    def _fallback(self, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        return self.terrain.fallback_points(self, data, sole_geom_id, sole_geom_id in self._sole_ids)

    # ----------------------------------------------------------------------------------------------
    def points_in_world(self, data: mujoco.MjData) -> np.ndarray:
        """Support points (contacts or fallback) of every sole in contact, shape ``(n, 2)`` in [m].

        Also updates :attr:`touching` (per side: whether that sole touches the terrain this tick).
        """
        chunks = []
        sole, pos = self._contact_soles(data)
        soles_in_contact = set(sole.tolist())
        for side, g in zip(("left", "right"), self._all_sole_ids, strict=True):
            stance = g in self._sole_ids
            pts = pos[sole == g] if g in soles_in_contact else _NO_POINTS
            touching = len(pts) > 0
            if self._point_contact and stance:
                apex, gap = self._rock_apex_and_gap(data, g)
                if gap <= FALLBACK_GAP_M:
                    touching = True
                    chunks.append(apex[None, :2])
                    # keep contacts elsewhere (e.g. the sole's edge on the floor), drop the rock's own
                    if len(pts):
                        ax, ay, az = apex.tolist()
                        keep = [
                            i
                            for i, (x, y, z) in enumerate(pts.tolist())
                            if (x - ax) ** 2 + (y - ay) ** 2 + (z - az) ** 2 > ROCK_CONTACT_RADIUS_M**2
                        ]
                        pts = pts[keep]
                if len(pts):
                    chunks.append(pts[:, :2])
            elif touching:
                # A stance sole in contact supports with its whole footprint on the terrain (the sole
                # corners, or the strip on the beam), not only with the points MuJoCo reports this tick:
                # those collapse to an edge or a corner as soon as the soft contact lets the heel unload,
                # which would make the support (and a controller's reference at its centre) jump.
                # Only a sole clearly rolled onto an edge (tilted past EDGE_TILT_RAD) supports on its
                # reported contacts alone.
                flat = data.geom_xmat[g][8] >= _COS_EDGE_TILT  # z of the sole axis in the world
                chunks.append(self._fallback(data, g) if stance and flat else pts[:, :2])
            elif stance and self._sole_gap(data, g) <= FALLBACK_GAP_M:
                fb = self._fallback(data, g)
                if len(fb):
                    touching = True
                    chunks.append(fb)
            self.touching[side] = touching
        if not chunks:
            return np.empty((0, 2))
        return chunks[0] if len(chunks) == 1 else np.concatenate(chunks, axis=0)

    def update_touching(self, data: mujoco.MjData) -> dict[str, bool]:
        """Update :attr:`touching` exactly as :meth:`points_in_world` does, without building the points.

        For a caller that has its support polygon already and needs only which soles touch. Returns
        :attr:`touching`.
        """
        sole, _ = self._contact_soles(data)
        soles_in_contact = set(sole.tolist())
        for side, g in zip(("left", "right"), self._all_sole_ids, strict=True):
            stance = g in self._sole_ids
            touching = g in soles_in_contact
            if self._point_contact and stance:
                touching = touching or self._rock_apex_and_gap(data, g)[1] <= FALLBACK_GAP_M
            elif not touching and stance and self._sole_gap(data, g) <= FALLBACK_GAP_M:
                touching = len(self._fallback(data, g)) > 0
            self.touching[side] = touching
        return self.touching

    def _rock_apex_and_gap(self, data: mujoco.MjData, sole_geom_id: int) -> tuple[np.ndarray, float]:
        """Return the rock point (:meth:`rock_point_in_world`, shape ``(3,)``) and :meth:`_sole_gap` [m]."""
        rot = data.geom_xmat[sole_geom_id]
        zx, zy, zz = float(rot[2]), float(rot[5]), float(rot[8])  # the sole's z axis in the world
        gx, gy, gz = data.geom_xpos[sole_geom_id].tolist()
        half = float(self._model.geom_size[sole_geom_id][2])
        radius = self._rock_radius
        cx, cy, cz = self._rock_centre
        ax, ay, az = cx + radius * zx, cy + radius * zy, cz + radius * zz
        gap = (gx - half * zx - ax) * zx + (gy - half * zy - ay) * zy + (gz - half * zz - az) * zz
        return np.array([ax, ay, az]), gap

    def nominal_points_in_world(self, data: mujoco.MjData) -> np.ndarray:
        """Geometric support points of the stance soles regardless of contact, shape ``(n, 2)`` in [m]."""
        chunks = [self._fallback(data, g) for g in self._sole_ids]
        chunks = [c for c in chunks if len(c)]
        if not chunks:  # a lumber sole entirely off the beam: its own footprint
            chunks = [self.sole_corners_in_world(data, g)[:, :2] for g in self._sole_ids]
        return np.concatenate(chunks, axis=0)

    def support_polygon(self, data: mujoco.MjData) -> SupportPolygon:
        """Support polygon at ``data`` (contacts of the last ``mj_forward`` / ``mj_step``).

        With no sole in contact (the robot airborne or fallen), the stance soles' geometric support.
        """
        pts = self.points_in_world(data)
        if len(pts) == 0:
            pts = self.nominal_points_in_world(data)
        if (
            self._last is not None
            and pts.shape == self._last_points.shape
            and np.max(np.abs(pts - self._last_points)) <= REUSE_TOLERANCE_M
        ):
            return self._last
        self._last_points = pts
        self._last = SupportPolygon(small_convex_hull(pts), self._height)
        return self._last


def clip_polygon_to_box(
    polygon: np.ndarray, x_lo: float, x_hi: float, y_lo: float, y_hi: float
) -> np.ndarray:
    """Clip a convex polygon to an axis-aligned box (Sutherland-Hodgman).

    Args:
        polygon: vertices in order, shape ``(n, 2)``.
        x_lo: lower x bound, in [m].
        x_hi: upper x bound, in [m].
        y_lo: lower y bound, in [m].
        y_hi: upper y bound, in [m].

    Returns:
        The clipped polygon's vertices, shape ``(k, 2)`` (``k = 0`` when they do not overlap).

    """
    # on Python floats: for the four-to-eight vertices of a sole, numpy's per-element overhead dominated
    # (the same IEEE operations in the same order, so the same result)
    pts: list[list[float]] = np.asarray(polygon, dtype=float).reshape(-1, 2).tolist()
    for axis, bound, keep_below in ((0, x_hi, True), (0, x_lo, False), (1, y_hi, True), (1, y_lo, False)):
        if not pts:
            break
        out = []
        prev = pts[-1]
        prev_in = prev[axis] <= bound if keep_below else prev[axis] >= bound
        for cur in pts:
            cur_in = cur[axis] <= bound if keep_below else cur[axis] >= bound
            if cur_in != prev_in:
                t = (bound - prev[axis]) / (cur[axis] - prev[axis])
                out.append([prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])])
            if cur_in:
                out.append(cur)
            prev, prev_in = cur, cur_in
        pts = out
    return np.array(pts, dtype=float).reshape(-1, 2)


def small_convex_hull(points_in_world: np.ndarray) -> np.ndarray:
    """Convex hull of a few planar points (same result as :func:`surena_sim.support.convex_hull`), faster.

    Monotone chain on Python floats: for the handful of contact points of one tick this avoids numpy's
    per-element overhead.

    Args:
        points_in_world: points, shape ``(n, 2)`` in [m], n >= 1.

    Returns:
        Hull vertices counter-clockwise, shape ``(K, 2)``; K = 1 or 2 for degenerate sets.

    """
    pts = sorted(
        set(map(tuple, np.round(np.asarray(points_in_world, dtype=float).reshape(-1, 2), 9).tolist()))
    )
    if not pts:
        raise ValueError("small_convex_hull needs at least one point")
    if len(pts) <= 2:
        if len(pts) == 2 and np.hypot(pts[1][0] - pts[0][0], pts[1][1] - pts[0][1]) < 1e-6:
            return np.array(pts[:1])
        return np.array(pts)

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    upper: list[tuple] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:  # collinear: the two extremes of the lexicographic order
        return np.array([pts[0], pts[-1]])
    return np.array(hull)
