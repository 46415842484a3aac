"""Scenarios: the typed schema of a scenario TOML file.

Loading, validation and ``--set`` overrides live in this module too (see ``load_scenario``).
Field names match the TOML keys; every quantity is SI.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

TERRAINS = ("floor", "lumber", "rock")
SUPPORTS = ("both", "left", "right")
PLANTS = ("mujoco", "lipm")


@dataclass(frozen=True)
class TerrainSpec:
    """``[terrain]``: ``kind`` one of TERRAINS; ``friction`` sole/terrain friction coefficient (> 0)."""

    kind: str = "floor"
    friction: float = 1.0


@dataclass(frozen=True)
class StanceSpec:
    """``[stance]``: ``support`` one of SUPPORTS (``both`` only on the floor)."""

    support: str = "both"


@dataclass(frozen=True)
class Push:
    """``[[push]]``: a rectangular push at the whole-body CoM, in the world frame.

    Attributes:
        start: start time, in [s].
        duration: how long it acts, in [s] (> 0).
        force: force, shape ``(3,)`` in [N], world frame.
    """

    start: float
    duration: float
    force: tuple[float, float, float]

    @property
    def end(self) -> float:
        """End time, in [s]."""
        return self.start + self.duration

    @property
    def impulse_Ns(self) -> np.ndarray:
        """``force * duration``, shape ``(3,)`` in [N s]."""
        return np.asarray(self.force) * self.duration


def push_force_at(pushes: tuple[Push, ...], time_s: float) -> np.ndarray:
    """Sum of the pushes acting at ``time_s`` (half-open windows ``[start, end)``), shape ``(3,)`` in [N]."""
    total = np.zeros(3)
    for push in pushes:
        if push.start <= time_s < push.end:
            total += push.force
    return total


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: ``name`` a registered controller; ``params`` its parameters (validated by it)."""

    name: str = "cp_mpc"
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SimSpec:
    """``[sim]``: the plant and its rates.

    Attributes:
        plant: ``mujoco`` (full body) or ``lipm`` (abstract model).
        timestep: physics step, in [s] (MuJoCo ``opt.timestep``; the lipm integration step).
        control_rate: rate of the control loop (state estimate, whole-body layer), in [Hz]; a multiple
            of the timestep's rate. The balance controller may run slower (its own ``rate_hz``).
        sensor_noise: standard deviation of additive noise on the ankle force/torque sensors, in [N] and
            [N m] (0 disables it); drawn from the run's seed.
    """

    plant: str = "mujoco"
    timestep: float = 0.001
    control_rate: float = 1000.0
    sensor_noise: float = 0.0


@dataclass(frozen=True)
class VideoSpec:
    """``[video]``: off-screen video settings.

    Attributes:
        width, height: frame size, in pixels.
        fps: frames per second of the output file.
        slow_motion: playback slow-down factor inside the window around each push (1 = real time).
        slow_window: how long after each push start the slow motion lasts, in [s].
    """

    width: int = 640
    height: int = 480
    fps: int = 30
    slow_motion: float = 1.0
    slow_window: float = 1.0


@dataclass(frozen=True)
class Scenario:
    """A whole scenario.

    Attributes:
        name: scenario name (used for the default output folder).
        description: one line for humans.
        duration: simulated time, in [s].
        terrain, stance, pushes, controller, sim, video: the sections above.
        seed: seed of every random draw of the run.
        source: the file it was loaded from, if any.
    """

    name: str
    description: str = ""
    duration: float = 7.0
    terrain: TerrainSpec = field(default_factory=TerrainSpec)
    stance: StanceSpec = field(default_factory=StanceSpec)
    pushes: tuple[Push, ...] = ()
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    sim: SimSpec = field(default_factory=SimSpec)
    video: VideoSpec = field(default_factory=VideoSpec)
    seed: int = 0
    source: Path | None = None

    def stance_sides(self) -> tuple[str, ...]:
        """The feet in contact: ``("left", "right")`` for ``both``, else the one named."""
        return ("left", "right") if self.stance.support == "both" else (self.stance.support,)
