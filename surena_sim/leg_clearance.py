"""Keeping the lifted leg clear of the stance leg: capsules on both legs, distance rows for the whole-body QP.

The legs collide with each other in the simulation (``models/surena3.xml``), as a real robot's do. On one foot
the whole-body layer lets the lifted leg turn with the pelvis (it is part of the upper body's flywheel), and
a sideways push towards the lifted leg turns it towards the stance leg. These rows keep the two apart.

Each leg's collision geometry is approximated by capsules (a segment and a radius) in its bodies' frames
(:func:`leg_capsules`, from the MuJoCo model: capsules and cylinders as they are, a box as capsules side by
side that contain it (:func:`_box_cover`), a sphere as a point, any other shape (a mesh) by its bounding box
as a box). Every tick :class:`LegClearance` takes the ``rows`` closest pairs (lifted capsule,
stance capsule), with ``d`` the distance between the surfaces and ``n`` the unit vector between the closest
points, and bounds ``d + d' T + d'' T^2 / 2 >= d_min`` with
``d'' = n . ((J_a - J_b) qdd + drift_a - drift_b)`` (the change of ``n`` neglected) over the horizon ``T``;
pairs farther apart than ``activation_m`` get no bound. The demanded acceleration is capped, so an already
violated row is a bounded push apart, not an infeasible problem.

**Exact geometry.** Given the MuJoCo model (``geom_model``), the capsules only pick the candidates: they
contain their geoms, so a capsule pair's distance is a lower bound of its two geoms' distance. The geom pairs
are taken in the order of that bound, each one's exact distance and closest points computed by MuJoCo
(``mj_geomDistance``, on the geoms placed at the estimated posture: the Pinocchio body frame times the geom's
pose in its body), until the bound of the next one is no closer than the ``rows``-th exact distance found.
The rows then keep the real surfaces apart, not the covers (a box's cover reaches up to ``(sqrt 2 - 1) c``
past its faces and ``c sqrt 2`` past its ends, ``c`` its smallest half-size: 2 cm and 7 cm on SURENA's
hip-roll boxes). With exact geometry the stance leg's hip links can be in the rows
(``leg_capsules(skip_depth=0)``) while the whole-body layer leaves the lifted leg's out of the pairs
(``lifted_min_depth``). They do not only move with the pelvis: the stance thigh, bending and yawing with the
stance hip, can strike the lifted hip-roll link (the rock at 326.25 deg, 565 N: 5.2 kN). Putting them in
was screened and not adopted: it costs the rock's 67.5 deg, and without the pairs of two hip links too,
191.25 deg (``docs/sweeps/2026-12-24-return-room``).
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import mujoco
import numpy as np
import pinocchio as pin

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
try:  # the ufunc np.clip calls for two bounds, without its Python wrappers (about 4 us a call)
    from numpy._core.umath import clip as _clip
except ImportError:  # pragma: no cover - another numpy layout
    _clip = np.clip

HIP_LINKS = 2
"""How many of a leg's first bodies (the hip links) move with the pelvis: ``leg_capsules``' ``skip_depth``."""


class Capsule(NamedTuple):
    """A segment with a radius, fixed in a body's frame."""

    frame: str
    """Body (Pinocchio frame) name."""
    p0_in_body: np.ndarray
    """First end of the segment in the body frame, shape ``(3,)`` in [m]."""
    p1_in_body: np.ndarray
    """Second end, shape ``(3,)`` in [m] (equal to the first for a sphere)."""
    radius_m: float
    """Radius, in [m]."""
    geom: int = -1
    """The MuJoCo geom the capsule covers (``-1``: not known)."""
    depth: int = 0
    """How many bodies below the leg's first body the geom's body lies (0: the first body)."""


def _depth_below(model: mujoco.MjModel, body: int, root: int) -> int | None:
    """How many bodies ``body`` lies below ``root`` (0: it is ``root``), or ``None`` if not below it."""
    depth = 0
    while body > 0:
        if body == root:
            return depth
        body = int(model.body_parentid[body])
        depth += 1
    return None


def leg_capsules(
    model: mujoco.MjModel, leg_root_body: str, skip_depth: int = HIP_LINKS
) -> tuple[Capsule, ...]:
    """Capsules of every colliding geom of the leg whose first body is ``leg_root_body``.

    Args:
        model: the MuJoCo model of the robot.
        leg_root_body: the body of the leg's first joint (e.g. ``left_hip_yaw_link``).
        skip_depth: geoms on the first ``skip_depth`` bodies of the leg (the hip links, which move with the
            pelvis and never reach the other leg) are left out.

    Returns:
        One :class:`Capsule` per geom with a nonzero ``contype`` or ``conaffinity``, in its body's frame.

    """
    root = model.body(leg_root_body).id
    out = []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        depth = _depth_below(model, body, root)
        if depth is None or depth < skip_depth or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        pos = model.geom_pos[g].copy()
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        rot = rot.reshape(3, 3)
        size = model.geom_size[g]
        kind = int(model.geom_type[g])
        if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            half, radius = float(size[1]), float(size[0])
            axis = rot[:, 2]
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            half, radius, axis = 0.0, float(size[0]), np.zeros(3)
        else:
            # a box, or any other shape by its bounding box in the geom frame (a mesh, an ellipsoid):
            # capsules along the longest axis, the box's full length, side by side across its middle
            # axis; see _box_cover (they contain the box)
            if kind != mujoco.mjtGeom.mjGEOM_BOX:
                pos = pos + rot @ model.geom_aabb[g, :3]
                size = model.geom_aabb[g, 3:]
            name = model.body(body).name
            out += [
                Capsule(name, pos + rot @ p0, pos + rot @ p1, r, g, depth) for p0, p1, r in _box_cover(size)
            ]
            continue
        out.append(Capsule(model.body(body).name, pos - half * axis, pos + half * axis, radius, g, depth))
    return tuple(out)


def _box_cover(half_sizes: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules ``(p0, p1, radius)`` in the box's frame whose union contains the box of ``half_sizes``.

    With half-sizes ``a >= b >= c`` (along the box's own axes, in [m]): segments along the ``a`` axis over
    the full length ``[-a, a]``, ``n = ceil((b - c) / c) + 1`` of them (2 for a cube) spaced evenly across
    ``[-(b - c), b - c]`` on the ``b`` axis, radius ``c sqrt(2)``. A point of the box is within ``c`` of the
    nearest segment along ``b`` (spacing ``<= 2 c``, the outer ones ``c`` inside the faces) and within ``c``
    along ``c``: within ``c sqrt(2)`` of a segment. Two capsules on the long edges with radius ``c`` (the
    former cover) left the middle of a sole's faces and its corners out: a lifted sole's toe reached the
    stance ankle with 7 mm of capsule distance left.
    """
    size = np.asarray(half_sizes, dtype=float)
    order = np.argsort(size)[::-1]
    a, b, c = (float(size[k]) for k in order)
    c = max(c, 1e-6)
    axis, across = np.eye(3)[order[0]], np.eye(3)[order[1]]
    span = max(b - c, 0.0)
    n = max(2, math.ceil(span / c - 1e-9) + 1) if span > 0 else 1
    offsets = np.linspace(-span, span, n) if n > 1 else np.zeros(1)
    radius = c * math.sqrt(2.0)
    return [(o * across - a * axis, o * across + a * axis, radius) for o in offsets]


def closest_points(
    a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Closest points of segment pairs ``[a0, a1]`` and ``[b0, b1]``, each array of shape ``(K, 3)``.

    Returns ``(pa, pb)``, shape ``(K, 3)`` each (the standard clamped solution; degenerate segments are
    points).
    """
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    eps = 1e-12
    denom = a * e - b * b
    s = np.where(denom > eps, _clip((b * f - c * e) / np.maximum(denom, eps), 0.0, 1.0), 0.0)
    s = np.where(a > eps, s, 0.0)
    t = np.where(e > eps, (b * s + f) / np.maximum(e, eps), 0.0)
    # t outside [0, 1]: clamp it and recompute s
    t_clamped = _clip(t, 0.0, 1.0)
    s_again = np.where(a > eps, _clip((t_clamped * b - c) / np.maximum(a, eps), 0.0, 1.0), 0.0)
    s = np.where((t < 0.0) | (t > 1.0), s_again, s)
    t = t_clamped
    return a0 + d1 * s[:, None], b0 + d2 * t[:, None]


def distance_lower_bound(
    distance_m: float,
    min_distance_m: float,
    rate_mps: float,
    drift_mps2: float,
    horizon_s: float,
    acc_max: float,
) -> float:
    """Return the lower bound on ``J qdd`` that keeps ``d + d' T + d'' T^2 / 2 >= d_min`` over ``T``.

    With ``d'' = J qdd + drift``: ``J qdd >= min(2 (d_min - d - d' T) / T^2, acc_max) - drift``; the cap
    makes an already violated distance a bounded push back, not an infeasible problem. Units: [m], [m/s],
    [m/s^2], [s].
    """
    demand = 2.0 / (horizon_s * horizon_s) * (min_distance_m - distance_m - rate_mps * horizon_s)
    return min(demand, acc_max) - drift_mps2


class _PairLayout(NamedTuple):
    """Where one lifted side's (lifted, stance) capsule pairs find their ends in both legs' stacked ends."""

    frames: list[int]
    """Both legs' distinct frames (the lifted leg's first)."""
    end_frame: np.ndarray
    """Each stacked end's frame, an index into ``frames``, shape ``(2 n,)`` (first ends, then second)."""
    ends_in_body: np.ndarray
    """The stacked ends in their bodies' frames, shape ``(2 n, 3)`` in [m]."""
    lifted_first: np.ndarray
    """Per pair, the stack row of the lifted capsule's first end, shape ``(K,)``."""
    lifted_second: np.ndarray
    """Per pair, the lifted capsule's second end."""
    stance_first: np.ndarray
    """Per pair, the stance capsule's first end."""
    stance_second: np.ndarray
    """Per pair, the stance capsule's second end."""
    lifted_radius_m: np.ndarray
    """Per pair, the lifted capsule's radius, shape ``(K,)`` in [m]."""
    stance_radius_m: np.ndarray
    """Per pair, the stance capsule's radius, shape ``(K,)`` in [m]."""


class PairTerms(NamedTuple):
    """One capsule pair's distance and its derivatives' terms this tick."""

    distance_m: float
    """Distance between the two surfaces, in [m] (< 0: overlapping)."""
    row: np.ndarray
    """``n . (J_a - J_b)``: the distance's acceleration per ``qdd``, shape ``(nv,)``."""
    rate_mps: float
    """The distance's rate ``n . (v_a - v_b)``, in [m/s]."""
    drift_mps2: float
    """The distance's acceleration at ``qdd = 0`` (the normal's turn neglected), in [m/s^2]."""


class LegClearance:
    """Distance rows between the lifted leg's capsules and the stance leg's (see the module docstring).

    Args:
        model: the Pinocchio model (body frames named as in the MJCF).
        capsules: per side (``"left"``, ``"right"``) the leg's capsules.
        rows: how many closest pairs get a row each tick.
        min_distance_m: the surfaces are kept this far apart, in [m].
        activation_m: pairs farther apart than this get no bound, in [m].
        horizon_s: the rows' horizon ``T``, in [s].
        acc_max: largest separating acceleration a row may demand, in [m/s^2].
        geom_model: the MuJoCo model the capsules were taken from: with it the distances are the geoms'
            own (exact geometry, see the module docstring); ``None``: the capsules' distances.
        lifted_min_depth, stance_min_depth: the lifted / stance leg's capsules less than this many bodies
            below the leg's first body are left out of the pairs.

    """

    def __init__(
        self,
        model: pin.Model,
        capsules: dict[str, tuple[Capsule, ...]],
        rows: int = 3,
        min_distance_m: float = 0.01,
        activation_m: float = 0.1,
        horizon_s: float = 0.1,
        acc_max: float = 100.0,
        geom_model: mujoco.MjModel | None = None,
        lifted_min_depth: int = 0,
        stance_min_depth: int = 0,
    ) -> None:
        self.model = model
        self.rows = int(rows)
        self.min_distance_m = float(min_distance_m)
        self.activation_m = float(activation_m)
        self.horizon_s = float(horizon_s)
        self.acc_max = float(acc_max)
        self._caps = {}
        self._geoms: dict[str, np.ndarray] = {}
        depths: dict[str, np.ndarray] = {}
        self._frames: dict[str, tuple[list[int], np.ndarray]] = {}
        for side, caps in capsules.items():
            ids = [int(model.getFrameId(c.frame)) for c in caps]
            if any(i >= model.nframes for i in ids):
                raise ValueError(f"leg capsule frames not in the Pinocchio model: {[c.frame for c in caps]}")
            p0 = np.array([c.p0_in_body for c in caps])
            p1 = np.array([c.p1_in_body for c in caps])
            radius = np.array([c.radius_m for c in caps])
            self._caps[side] = (ids, p0, p1, radius)
            self._geoms[side] = np.array([c.geom for c in caps], dtype=int)
            depths[side] = np.array([c.depth for c in caps], dtype=int)
            # the distinct frames (a box gives two capsules on one body), and each capsule's among them
            unique = list(dict.fromkeys(ids))
            self._frames[side] = (unique, np.array([unique.index(i) for i in ids], dtype=int))
        # every (lifted, stance) capsule pair, per lifted side: indices into the two sides' capsules
        self._pairs = {}
        for swing, stance in (("left", "right"), ("right", "left")):
            if swing in self._caps and stance in self._caps:
                ii, jj = np.meshgrid(
                    np.arange(len(self._caps[swing][0])), np.arange(len(self._caps[stance][0])), indexing="ij"
                )
                ii, jj = ii.ravel(), jj.ravel()
                keep = (depths[swing][ii] >= int(lifted_min_depth)) & (
                    depths[stance][jj] >= int(stance_min_depth)
                )
                self._pairs[swing] = (ii[keep], jj[keep])
        # per lifted side: both legs' distinct frames, each capsule end's frame among them, the ends in their
        # bodies, where each pair's four ends are in that stack (see _pair_ends), and the pairs' radii
        self._layout: dict[str, _PairLayout] = {}
        for swing, (ii, jj) in self._pairs.items():
            stance = "left" if swing == "right" else "right"
            fa, ia_ = self._frames[swing]
            fb, ib_ = self._frames[stance]
            na, nb = len(ia_), len(ib_)
            cap_frame = np.concatenate([ia_, len(fa) + ib_])
            p0 = np.concatenate([self._caps[swing][1], self._caps[stance][1]])
            p1 = np.concatenate([self._caps[swing][2], self._caps[stance][2]])
            self._layout[swing] = _PairLayout(
                [*fa, *fb],
                np.concatenate([cap_frame, cap_frame]),
                np.concatenate([p0, p1]),
                ii,
                na + nb + ii,
                na + jj,
                2 * na + nb + jj,
                self._caps[swing][3][ii],
                self._caps[stance][3][jj],
            )
        self._mj = geom_model
        if geom_model is not None:
            if any(np.any(g < 0) for g in self._geoms.values()):
                raise ValueError("exact leg clearance needs every capsule's geom (leg_capsules gives them)")
            self._mj_data = mujoco.MjData(geom_model)
            # each geom's pose in its body: position (3,) and rotation (3, 3)
            self._geom_pose = {}
            for g in {int(x) for arr in self._geoms.values() for x in arr}:
                rot = np.empty(9)
                mujoco.mju_quat2Mat(rot, geom_model.geom_quat[g])
                self._geom_pose[g] = (geom_model.geom_pos[g].copy(), rot.reshape(3, 3))
            self._fromto = np.zeros(6)
        self.last_min_distance_m = np.inf

    def _pair_ends(
        self, data: pin.Data, swing_side: str, placed: dict[int, tuple[np.ndarray, np.ndarray]]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the segment ends of every (lifted, stance) capsule pair in the world, each ``(K, 3)``.

        Each end is its body's placement applied to it (``R p + t``, one ``einsum("nij,nj->ni")`` row per end:
        a row does not depend on the rows beside it, so these are the bits of one leg's ends at a time), in
        one pass over both legs' frames. Adds the frames' placements to ``placed``: frame id ->
        ``(rotation, translation)`` as Pinocchio gives them (its arrays).
        """
        lay = self._layout[swing_side]
        placements = [data.oMf[i] for i in lay.frames]
        rotations = [m.rotation for m in placements]
        translations = [m.translation for m in placements]
        placed.update(zip(lay.frames, zip(rotations, translations, strict=True), strict=True))
        world = np.array(translations)[lay.end_frame] + np.einsum(
            "nij,nj->ni", np.array(rotations)[lay.end_frame], lay.ends_in_body
        )
        return (
            world[lay.lifted_first],
            world[lay.lifted_second],
            world[lay.stance_first],
            world[lay.stance_second],
        )

    def closest_pairs(self, data: pin.Data, v: np.ndarray, swing_side: str) -> list[PairTerms]:
        """Return the ``rows`` closest (lifted, stance) pairs within ``activation_m``, closest first.

        The pairs are the capsules', or with ``geom_model`` the geoms' (exact geometry).

        ``data`` holds the kinematics, Jacobians and zero-acceleration drift of this tick (after
        ``computeAllTerms`` and ``updateFramePlacements``); ``v`` the velocity, shape ``(nv,)``.
        """
        stance_side = "left" if swing_side == "right" else "right"
        placed: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # frame -> (rotation, translation)
        ia, ib = self._caps[swing_side][0], self._caps[stance_side][0]
        ii, jj = self._pairs[swing_side]
        pa, pb = closest_points(*self._pair_ends(data, swing_side, placed))
        gap = pa - pb
        centre = np.linalg.norm(gap, axis=1)
        lay = self._layout[swing_side]
        dist = centre - lay.lifted_radius_m - lay.stance_radius_m
        # per chosen pair: (lifted frame, stance frame, lifted point, stance point, unit normal, distance)
        if self._mj is None:
            self.last_min_distance_m = float(dist.min()) if len(dist) else np.inf
            chosen = []
            for p in np.argsort(dist)[: self.rows].tolist():
                if dist[p] > self.activation_m:
                    break
                n = gap[p] / max(float(centre[p]), 1e-9)
                chosen.append(
                    (
                        ia[int(ii[p])],
                        ib[int(jj[p])],
                        pa[p].tolist(),
                        pb[p].tolist(),
                        n.tolist(),
                        float(dist[p]),
                    )
                )
        else:
            chosen = self._exact_pairs(placed, swing_side, stance_side, dist, gap, centre)
        if not chosen:
            return []
        model = self.model
        # the two ends of each chosen pair (2 i: the lifted capsule's point, 2 i + 1: the stance one's); each
        # frame's Jacobian, drift and origin fetched once (a frame carries several capsules and pairs)
        frame_of = []
        for fa, fb, *_ in chosen:
            frame_of += [fa, fb]
        unique = list(dict.fromkeys(frame_of))
        which = [unique.index(f) for f in frame_of]
        jac_u = np.array([pin.getFrameJacobian(model, data, f, _LWA) for f in unique])  # (u, 6, nv)
        acc_u = np.array([pin.getFrameClassicalAcceleration(model, data, f, _LWA).vector for f in unique])
        w_u = np.matmul(jac_u[:, 3:], v).tolist()  # each frame's angular velocity, the bits of J[3:] @ v
        origin_u = [placed[f][1].tolist() for f in unique]
        # c = [n, r x n] per end: n . (point velocity) = c . (J v), n . (point acceleration at qdd = 0)
        # = c . [a; alpha] + n . (w x (w x r)), with w x (w x r) = w (w . r) - r |w|^2
        c = np.empty((len(frame_of), 6))
        geometry = []
        for i, (_, _, point_a, point_b, normal, _) in enumerate(chosen):
            n0, n1, n2 = normal
            for e, (px, py, pz) in ((2 * i, point_a), (2 * i + 1, point_b)):
                ox, oy, oz = origin_u[which[e]]
                r0, r1, r2 = px - ox, py - oy, pz - oz
                c[e] = (n0, n1, n2, r1 * n2 - r2 * n1, r2 * n0 - r0 * n2, r0 * n1 - r1 * n0)
                geometry.append((n0, n1, n2, r0, r1, r2))
        # per end c @ J and c . [a; alpha], stacked (the same BLAS products as one call per end)
        c_jac = np.matmul(c[:, None, :], jac_u[which])[:, 0, :]
        c_acc = np.matmul(c[:, None, :], acc_u[which][:, :, None])[:, 0, 0].tolist()
        # each row is (0 + c_a J_a) + (-(c_b J_b)): the bits of a zero row with the lifted end's part added
        # and the stance end's subtracted, for every pair at once
        rows = (c_jac[0::2] + 0.0) + -c_jac[1::2]
        out = []
        for i, pair in enumerate(chosen):
            drift = 0.0
            for e, sign in ((2 * i, 1.0), (2 * i + 1, -1.0)):
                n0, n1, n2, r0, r1, r2 = geometry[e]
                w0, w1, w2 = w_u[which[e]]
                w_n = w0 * n0 + w1 * n1 + w2 * n2
                w_r = w0 * r0 + w1 * r1 + w2 * r2
                r_n = r0 * n0 + r1 * n1 + r2 * n2
                drift += sign * (c_acc[e] + w_n * w_r - r_n * (w0 * w0 + w1 * w1 + w2 * w2))
            row = rows[i]
            out.append(PairTerms(pair[5], row, float(row @ v), drift))
        return out

    def _exact_pairs(
        self,
        frames: dict[int, tuple[np.ndarray, np.ndarray]],
        swing_side: str,
        stance_side: str,
        bound: np.ndarray,
        gap: np.ndarray,
        centre: np.ndarray,
    ) -> list[tuple[int, int, tuple[float, ...], tuple[float, ...], tuple[float, ...], float]]:
        """Return the ``rows`` closest geom pairs by MuJoCo's exact distance (see the module docstring).

        ``frames``: this tick's frame placements, ``(rotation, translation)`` per frame id, as Pinocchio gives
        them (its own arrays: a C-ordered copy would round a product differently); ``bound``: every capsule
        pair's distance (a lower bound of its geoms'), ``gap`` / ``centre`` the vector / distance between
        the capsule pair's segments (the normal where the geoms' closest points coincide).
        """
        ii, jj = self._pairs[swing_side]
        ids_a, ids_b = self._caps[swing_side][0], self._caps[stance_side][0]
        geoms_a, geoms_b = self._geoms[swing_side], self._geoms[stance_side]
        md, fromto, placed = self._mj_data, self._fromto, set()
        # per geom pair: its chosen-pair tuple, or None when out of reach
        found: dict[tuple[int, int], tuple[int, int, tuple, tuple, tuple, float] | None] = {}
        best: list[float] = []  # the exact distances found, ascending
        for p in np.argsort(bound).tolist():
            lower = float(bound[p])
            if lower > self.activation_m or (len(best) >= self.rows and lower >= best[self.rows - 1]):
                break
            i, j = int(ii[p]), int(jj[p])
            ga, gb = int(geoms_a[i]), int(geoms_b[j])
            if (ga, gb) in found:
                continue
            for g, frame in ((ga, ids_a[i]), (gb, ids_b[j])):
                if g not in placed:
                    body_rotation, body_translation = frames[frame]
                    pos, rot = self._geom_pose[g]
                    md.geom_xpos[g] = body_translation + body_rotation @ pos
                    md.geom_xmat[g] = (body_rotation @ rot).ravel()
                    placed.add(g)
            distance = float(mujoco.mj_geomDistance(self._mj, md, ga, gb, self.activation_m, fromto))
            if distance >= self.activation_m:
                found[(ga, gb)] = None
                continue
            # on Python floats (the bits of the numpy 3-vector algebra: a 3-element dot is summed in order)
            ax, ay, az, bx, by, bz = fromto.tolist()
            dx, dy, dz = ax - bx, ay - by, az - bz
            length = math.sqrt(dx * dx + dy * dy + dz * dz)  # np.linalg.norm's sqrt(v . v)
            point_a, point_b = (ax, ay, az), (bx, by, bz)
            # separated: from the stance point to the lifted one; overlapping: the other way
            if length > 1e-9:
                sign = 1.0 if distance >= 0.0 else -1.0
                normal = (dx / length * sign, dy / length * sign, dz / length * sign)
            else:
                normal = tuple((gap[p] / max(float(centre[p]), 1e-9)).tolist())
            found[(ga, gb)] = (ids_a[i], ids_b[j], point_a, point_b, normal, distance)
            bisect.insort(best, distance)
        pairs = sorted((f for f in found.values() if f is not None), key=lambda f: f[5])
        self.last_min_distance_m = pairs[0][5] if pairs else (float(bound.min()) if len(bound) else np.inf)
        return pairs[: self.rows]

    def write(self, data: pin.Data, v: np.ndarray, swing_side: str, C: np.ndarray, lower: np.ndarray) -> None:
        """Write ``rows`` rows into ``C`` (shape ``(rows, >= nv)``, the acceleration block) and ``lower``.

        Rows beyond the pairs within ``activation_m`` are left free (zero row, ``-inf`` bound).
        """
        nv = self.model.nv
        C[:, :nv] = 0.0
        lower[:] = -np.inf
        for k, pair in enumerate(self.closest_pairs(data, v, swing_side)):
            C[k, :nv] = pair.row
            lower[k] = distance_lower_bound(
                pair.distance_m,
                self.min_distance_m,
                pair.rate_mps,
                pair.drift_mps2,
                self.horizon_s,
                self.acc_max,
            )
