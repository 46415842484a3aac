"""The terrain interface: what a terrain kind tells the scene builder, the support tracker and the plant.

One module per kind (:mod:`.floor`, :mod:`.lumber`, :mod:`.rock`, :mod:`.mat`) subclasses :class:`Terrain`;
:mod:`.registry` maps the kind names to them. Nothing outside this package branches on a terrain's name.

Each kind gives:

- its model (``models/terrain/<kind>.xml``) and the geom the stance sole stands on;
- the stances it hosts (``both`` / ``left`` / ``right``);
- where the stance sole is placed (:meth:`Terrain.stance_target_xy`);
- the stance sole's footprint on it from the contact geometry (:meth:`Terrain.footprint_points`), also the
  support polygon's fallback when MuJoCo reports no contact (:meth:`Terrain.fallback_points`), and the
  sole's height above it (:meth:`Terrain.sole_gap`);
- the contact the whole-body layer assumes (:meth:`Terrain.believed_contact`: an area, a line or a point).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from surena_sim.errors import ModelError
from surena_sim.paths import terrain_xml

if TYPE_CHECKING:
    from pathlib import Path

    from surena_sim.contacts import SupportTracker

EDGE_MARGIN_M = 0.01
"""Planned contact points lie this far inside the sole / strip edges, in [m]."""


class Terrain:
    """A terrain kind (subclass it: one module per kind, one registry entry).

    Attributes:
        name: the kind, as ``[terrain] kind`` names it.
        supports: the stances it hosts.
        support_geom: name of the geom (in the terrain file) the stance sole(s) stand on: its shape and pose
            are the terrain's geometry.
        support_collision_geom: the geom the soles collide with there (default: ``support_geom`` itself; a
            twin of it where MuJoCo's collider for that shape is not reliable, see ``lumber``).
        point_contact: the stance sole touches it in one point that rolls with the sole (the rock).
        description: one line for the README / ``list``.

    """

    name: str = ""
    supports: tuple[str, ...] = ("left", "right")
    support_geom: str = ""
    support_collision_geom: str = ""
    point_contact: bool = False
    description: str = ""

    @property
    def collision_geom(self) -> str:
        """Name of the geom the stance soles collide with (``support_collision_geom`` or ``support_geom``)."""
        return self.support_collision_geom or self.support_geom

    def model_path(self) -> Path:
        """Path of its MJCF, ``models/terrain/<name>.xml``."""
        return terrain_xml(self.name)

    def support_top(self, model: mujoco.MjModel, geom_id: int) -> float:
        """Height of the highest point of the (static) support geom, in [m]."""
        t = model.geom_type[geom_id]
        pos, size = model.geom_pos[geom_id], model.geom_size[geom_id]
        if t == mujoco.mjtGeom.mjGEOM_PLANE:
            return float(pos[2])
        if t == mujoco.mjtGeom.mjGEOM_BOX:
            return float(pos[2] + size[2])
        if t == mujoco.mjtGeom.mjGEOM_SPHERE:
            return float(pos[2] + size[0])
        raise ModelError(f"unsupported support geom type {t} for {model.geom(geom_id).name}")

    def stance_target_xy(self, model: mujoco.MjModel, geom_id: int, stand_sole_xy: np.ndarray) -> np.ndarray:
        """Where the stance sole centre goes in one-foot stance, shape ``(2,)`` in [m]: above the support."""
        return model.geom_pos[geom_id][:2].copy()

    # --- geometry of a stance sole on it ---------------------------------------------------------------
    def footprint_points(self, tracker: SupportTracker, data: mujoco.MjData, sole_geom_id: int) -> np.ndarray:
        """Return the sole's true footprint on the terrain, shape ``(k, 2)`` in [m] (default: its corners)."""
        return tracker.sole_corners_in_world(data, sole_geom_id)[:, :2]

    def fallback_points(
        self, tracker: SupportTracker, data: mujoco.MjData, sole_geom_id: int, stance: bool
    ) -> np.ndarray:
        """Support points of a sole near the terrain with no reported contact, shape ``(k, 2)`` in [m]."""
        return tracker.sole_corners_in_world(data, sole_geom_id)[:, :2]

    def sole_gap(self, tracker: SupportTracker, data: mujoco.MjData, sole_geom_id: int) -> float:
        """Height of the sole above the support, in [m] (negative when penetrating)."""
        return float(tracker.sole_corners_in_world(data, sole_geom_id)[:, 2].min()) - tracker.height_m

    def believed_contact(self, plant: Any, data: mujoco.MjData, side: str, sole_geom_id: int) -> Any:
        """Return the contact the whole-body layer assumes (a ``FootContact``): the sole's inner corners.

        The sole's bottom corners pulled in by ``EDGE_MARGIN_M`` along both sole axes (a CoP on an edge tips
        the foot): fixed points in the sole frame.
        """
        from surena_sim.wholebody import FootContact

        R = data.geom_xmat[sole_geom_id].reshape(3, 3)
        corners = data.geom_xpos[sole_geom_id] + plant.inner_sole_corners(side) @ R.T
        return FootContact(side, "area", corners)
