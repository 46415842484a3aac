"""The floor: a plane at z = 0; both feet or one foot (the other lifted) stand on it with the whole sole."""

from __future__ import annotations

import mujoco
import numpy as np

from surena_sim.terrains.base import Terrain


class Floor(Terrain):
    """Flat floor (``models/terrain/floor.xml``): area contact, every stance."""

    name = "floor"
    supports = ("both", "left", "right")
    support_geom = "floor"
    description = "flat floor, area contact (both feet or one)"

    def stance_target_xy(self, model: mujoco.MjModel, geom_id: int, stand_sole_xy: np.ndarray) -> np.ndarray:
        """One-foot stance on the floor keeps the stance sole where it was in the standing keyframe."""
        return stand_sole_xy
