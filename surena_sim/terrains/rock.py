"""The rock: a small sphere (2 cm radius) on a post; one foot stands on it, a point contact that rolls."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from surena_sim.terrains.base import Terrain


class Rock(Terrain):
    """Rock (``models/terrain/rock.xml``): point contact, one foot.

    The contact point is where the sphere meets the sole plane, ``centre + r * z_sole``, recomputed every
    tick: it moves as the foot rolls.
    """

    name = "rock"
    support_geom = "rock"
    point_contact = True
    description = "a 2 cm rock, point contact (one foot)"

    def footprint_points(self, tracker, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Return the rock point, shape ``(1, 2)`` in [m]."""
        return tracker.rock_point_in_world(data, sole_geom_id)[None, :2]

    def fallback_points(self, tracker, data: mujoco.MjData, sole_geom_id: int, stance: bool) -> np.ndarray:
        """Return the rock point, shape ``(1, 2)`` in [m]."""
        return tracker.rock_point_in_world(data, sole_geom_id)[None, :2]

    def sole_gap(self, tracker, data: mujoco.MjData, sole_geom_id: int) -> float:
        """Distance of the sole's bottom face from the rock point along the sole normal, in [m]."""
        z_sole = data.geom_xmat[sole_geom_id].reshape(3, 3)[:, 2]
        bottom_centre = data.geom_xpos[sole_geom_id] - tracker.model.geom_size[sole_geom_id][2] * z_sole
        return float((bottom_centre - tracker.rock_point_in_world(data, sole_geom_id)) @ z_sole)

    def believed_contact(self, plant: Any, data: mujoco.MjData, side: str, sole_geom_id: int) -> Any:
        """Return a point contact at the rock point."""
        from surena_sim.wholebody import FootContact

        point = plant.tracker.rock_point_in_world(data, sole_geom_id)
        return FootContact(side, "point", point[None, :])
