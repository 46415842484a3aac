"""The terrain kinds by name: adding one is a module in this package and an entry here."""

from __future__ import annotations

from surena_sim.errors import ModelError
from surena_sim.terrains.base import Terrain
from surena_sim.terrains.floor import Floor
from surena_sim.terrains.lumber import Lumber
from surena_sim.terrains.mat import Mat
from surena_sim.terrains.rock import Rock

TERRAINS: dict[str, Terrain] = {t.name: t for t in (Floor(), Lumber(), Rock(), Mat())}
"""Every terrain kind, by ``[terrain] kind`` name."""


def terrain_names() -> tuple[str, ...]:
    """Return the terrain kinds, in registry order."""
    return tuple(TERRAINS)


def get_terrain(kind: str) -> Terrain:
    """Return the terrain ``kind`` (a one-line ModelError listing the kinds if it is unknown)."""
    try:
        return TERRAINS[kind]
    except KeyError:
        raise ModelError(f"unknown terrain {kind!r}; valid: {', '.join(TERRAINS)}") from None
