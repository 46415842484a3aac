"""Where the bundled models and scenarios live, in a source checkout and in an installed wheel.

In a wheel they are installed as package data under ``surena_sim/data``; in a source checkout (or an
editable install) they are the top-level ``models/`` and ``scenarios/`` folders of the repository.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def _first_existing(*candidates: Path) -> Path:
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    return candidates[0]


def models_dir() -> Path:
    """Folder holding ``surena3.xml`` and ``terrain/``."""
    return _first_existing(_PACKAGE_DIR / "data" / "models", _PACKAGE_DIR.parent / "models")


def scenarios_dir() -> Path:
    """Folder holding the bundled ``*.toml`` scenarios."""
    return _first_existing(_PACKAGE_DIR / "data" / "scenarios", _PACKAGE_DIR.parent / "scenarios")


def robot_xml() -> Path:
    """Path of the robot MJCF, ``models/surena3.xml``."""
    return models_dir() / "surena3.xml"


def terrain_xml(kind: str) -> Path:
    """Path of a terrain MJCF, ``models/terrain/<kind>.xml``."""
    return models_dir() / "terrain" / f"{kind}.xml"
