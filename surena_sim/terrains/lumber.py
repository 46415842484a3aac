"""The lumber: a 2 cm wide beam along x; one foot stands across it, touching it in a strip (a line)."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from surena_sim.terrains.base import EDGE_MARGIN_M, Terrain

LINE_WIDTH_M = 0.004
"""A beam strip narrower than this is modelled as a line contact, in [m]."""


class Lumber(Terrain):
    """Lumber (``models/terrain/lumber.xml``): the strip where the sole overlaps the beam top, one foot."""

    name = "lumber"
    support_geom = "beam"
    support_collision_geom = "beam_collision"  # a mesh of the box: MuJoCo's box-box collider drops contacts
    description = "a 2 cm wide beam, line contact (one foot)"

    def footprint_points(self, tracker, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Return the strip of the sole over the beam top (the sole's corners if it has left the beam)."""
        strip = tracker.beam_strip_in_world(data, sole_geom_id)
        if len(strip):
            return np.asarray(strip, dtype=float)[:, :2]
        return tracker.sole_corners_in_world(data, sole_geom_id)[:, :2]

    def fallback_points(self, tracker, data: mujoco.MjData, sole_geom_id: int, stance: bool) -> np.ndarray:
        """Return a stance sole's strip on the beam (may be empty); a swing sole's corners."""
        if stance:
            return tracker.beam_strip_in_world(data, sole_geom_id)
        return tracker.sole_corners_in_world(data, sole_geom_id)[:, :2]

    def believed_contact(self, plant: Any, data: mujoco.MjData, side: str, sole_geom_id: int) -> Any:
        """Return the strip as a rectangle along / across the beam: a thin area, or a line.

        A beam of real width (a box) holds the foot like a thin area (6D, its four corners carry the forces,
        so the CoP stays on the strip); a beam narrower than LINE_WIDTH_M is a line: 5D, rotation about the
        beam free, forces at the two ends.
        """
        from surena_sim.wholebody import FootContact

        tracker, support = plant.tracker, plant.scene.support_geom_id
        strip = tracker.beam_strip_in_world(data, sole_geom_id)
        R = data.geom_xmat[support].reshape(3, 3)
        axis = R[:, 0]
        centre = data.geom_xpos[support]
        if len(strip) == 0:
            strip = tracker.sole_corners_in_world(data, sole_geom_id)[:, :2]
        across_axis = R[:, 1]
        rel = strip - centre[:2]
        along = rel @ axis[:2]
        across = rel @ across_axis[:2]
        a0, a1 = along.min() + EDGE_MARGIN_M, along.max() - EDGE_MARGIN_M
        c0, c1 = across.min(), across.max()
        # keep the planned CoP off the strip's edges (a CoP on an edge rolls the foot): each edge moves in as
        # the controller's inset moves it (SupportPolygon.inset: the margin, at most its fraction of the
        # edge's distance from the strip's middle), so the layer's strip is the controller's usable one
        inset = plant.support_inset
        shrink = min(inset.margin_m, inset.max_fraction * (0.5 * (c1 - c0)))
        c0, c1 = c0 + shrink, c1 - shrink
        top = plant.scene.support_height_m
        base = np.array([centre[0], centre[1], top])
        if c1 - c0 < LINE_WIDTH_M:
            mid = 0.5 * (c0 + c1)
            ends = np.array([base + a0 * axis + mid * across_axis, base + a1 * axis + mid * across_axis])
            ends[:, 2] = top
            return FootContact(side, "line", ends, axis.copy())
        corners = np.array(
            [base + a * axis + c * across_axis for a, c in ((a1, c1), (a0, c1), (a0, c0), (a1, c0))]
        )
        corners[:, 2] = top
        return FootContact(side, "area", corners)
