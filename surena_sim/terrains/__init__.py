"""Terrains: one module per kind (floor, lumber, rock, mat) and the registry (:func:`get_terrain`)."""

from surena_sim.terrains.base import Terrain
from surena_sim.terrains.registry import TERRAINS, get_terrain, terrain_names

__all__ = ["TERRAINS", "Terrain", "get_terrain", "terrain_names"]
