"""surena-sim: push recovery of a SURENA III-like humanoid in MuJoCo, with hip and ankle strategies.

Public API: :func:`run` (one scenario, returns a :class:`~surena_sim.runner.Result`) and
:func:`load_scenario`. Heavy modules are imported on first use. Importing the package points mediapy at
imageio-ffmpeg's ffmpeg binary (:mod:`surena_sim.media`): reading and writing videos needs no system ffmpeg.
"""

from __future__ import annotations

import os
from typing import Any

# One BLAS thread unless the user chose otherwise (read when a BLAS library loads: scipy's loads after this).
# The package's matrices are tiny; with OpenBLAS's default of one thread per core, each of the MPC's 60
# ``scipy.linalg.expm`` calls at controller set-up took 8-16 ms instead of 0.02 ms on a 2-core machine
# (threads waking for 9 x 9 products), about 1 s per run; stress workers are processes, one per core.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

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
