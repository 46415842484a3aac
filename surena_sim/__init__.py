"""surena-sim: push recovery of a SURENA III-like humanoid in MuJoCo, with hip and ankle strategies.

Public API: :func:`run` (one scenario, returns a :class:`~surena_sim.runner.Result`) and
:func:`load_scenario`. Heavy modules are imported on first use. Importing the package points mediapy at
imageio-ffmpeg's ffmpeg binary (:mod:`surena_sim.media`): reading and writing videos needs no system ffmpeg.
"""

from __future__ import annotations

from typing import Any

from surena_sim.media import use_bundled_ffmpeg

use_bundled_ffmpeg()

__version__ = "0.1.0"

__all__ = ["Result", "__version__", "load_scenario", "run"]


def __getattr__(name: str) -> Any:
    if name in ("run", "Result"):
        from surena_sim import runner

        return getattr(runner, name)
    if name == "load_scenario":
        from surena_sim.scenario import load_scenario

        return load_scenario
    raise AttributeError(f"module 'surena_sim' has no attribute {name!r}")
