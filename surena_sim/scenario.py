"""Scenarios: the typed schema of a scenario TOML file.

Loading, validation and ``--set`` overrides live in this module too (see :func:`load_scenario`).
Field names match the TOML keys; every quantity is SI. Every problem with a scenario raises
:class:`~surena_sim.errors.ScenarioError` with one line ``<file>: <key>: <problem>``.

Rules beyond types and ranges: a push must end ``MIN_TIME_AFTER_PUSH_S`` (5 s) before the run does
(CONTRACT.md), unless ``[sim] allow_short = true``, which marks the run as not judged; ``both`` feet fit only
on the floor; the control period is a whole number of physics steps; ``controller.name`` must be registered
under the ``surena_sim.controllers`` entry points (its ``params`` are validated by the controller itself).
A scenario file without ``name`` takes its file name.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from surena_sim.errors import ScenarioError
from surena_sim.paths import scenarios_dir
from surena_sim.terrains.registry import get_terrain, terrain_names

TERRAINS = terrain_names()
ESTIMATORS = ("kinematic_inertial", "ground_truth")
CENTROIDAL_MODES = ("ft_fusion", "kinematic")  # [estimator] centroidal
PUSH_ROLES = ("com", "pelvis", "torso")
SUPPORTS = ("both", "left", "right")
PLANTS = ("mujoco", "lipm")


@dataclass(frozen=True)
class TerrainSpec:
    """``[terrain]``: ``kind`` one of TERRAINS; ``friction`` sole/terrain friction coefficient (> 0)."""

    kind: str = "floor"
    friction: float = 1.0


@dataclass(frozen=True)
class RobotSpec:
    """``[robot]``: which robot, and role overrides for a model whose roles are found from it.

    Attributes:
        name: a registered robot (``surena3``, the default; more through the ``surena_sim.robots`` entry
            points), a ``robot_descriptions`` module name (``g1_mj_description``) or an MJCF path.
        path: an MJCF file (instead of ``name``); a relative path is taken from the working folder, else
            from the scenario file's folder.
        left_foot, right_foot, torso: body names overriding the roles found from the model.
        keyframe: the standing keyframe to use (else ``stand``, else one is computed).
        scale_push: multiply every push force by the robot's mass over ``surena3``'s (98 kg), so that a
            scenario written for ``surena3`` gives the same impulse per kg; ``push_scale`` holds the factor.
        push_scale: the factor applied to the pushes (1 unless ``scale_push``).
        flywheel: how the reduced model's flywheel is measured from the robot: ``"joints"`` (default: the
            inertia and lean the stance legs and the waist give, :mod:`surena_sim.joint_flywheel`) or
            ``"composite"`` (the trunk and arms' inertia about the whole-body CoM, the paper's Table I
            quantity, over the hip and waist ranges).

    """

    name: str = "surena3"
    path: str | None = None
    left_foot: str | None = None
    right_foot: str | None = None
    torso: str | None = None
    keyframe: str | None = None
    scale_push: bool = False
    push_scale: float = 1.0
    flywheel: str = "joints"

    @property
    def ref(self) -> str:
        """What :func:`~surena_sim.robots.registry.resolve_robot` is given: the path, else the name."""
        return self.path if self.path is not None else self.name

    @property
    def overrides(self) -> tuple[tuple[str, str], ...]:
        """The role overrides given, as ``(role, value)`` pairs."""
        return tuple(
            (k, v)
            for k in ROBOT_ROLE_KEYS
            if (v := getattr(self, k)) is not None  # type: ignore[misc]
        )


ROBOT_ROLE_KEYS = ("left_foot", "right_foot", "torso", "keyframe")


@dataclass(frozen=True)
class StanceSpec:
    """``[stance]``: ``support`` one of SUPPORTS (``both`` only on the floor)."""

    support: str = "both"


@dataclass(frozen=True)
class Push:
    """``[[push]]``: a rectangular push, its force in the world frame.

    Attributes:
        start: start time, in [s].
        duration: how long it acts, in [s] (> 0).
        force: force, shape ``(3,)`` in [N], world frame.
        body: where it acts: ``"com"`` (the whole-body CoM, the paper's; default), a robot role
            (``"pelvis"``, ``"torso"``) or a body name of the robot model.
        point: point of application in that body's frame, shape ``(3,)`` in [m] (ignored for ``"com"``).

    """

    start: float
    duration: float
    force: tuple[float, float, float]
    body: str = "com"
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def end(self) -> float:
        """End time, in [s]."""
        return self.start + self.duration

    @property
    def impulse_Ns(self) -> np.ndarray:
        """``force * duration``, shape ``(3,)`` in [N s]."""
        return np.asarray(self.force) * self.duration


def active_pushes(pushes: tuple[Push, ...], time_s: float) -> tuple[Push, ...]:
    """Return the pushes acting at ``time_s`` (half-open windows ``[start, end)``)."""
    return tuple(p for p in pushes if p.start <= time_s < p.end)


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
            [N m] (0 disables it); drawn from the run's seed. An alias of ``[sensors] force_noise`` and
            ``torque_noise``, used for each of them that ``[sensors]`` leaves at 0.
        control_delay: time from a sensor sample to the torques computed from it taking effect, in [s];
            a whole number of timesteps, shorter than the run (0: they act in the same timestep).
        allow_short: allow a run that ends less than ``MIN_TIME_AFTER_PUSH_S`` after its last push (for
            quick smoke tests). Such a run is never judged recovered: its summary says ``judged: false``.

    """

    plant: str = "mujoco"
    timestep: float = 0.001
    control_rate: float = 1000.0
    sensor_noise: float = 0.0
    allow_short: bool = False
    control_delay: float = 0.0


@dataclass(frozen=True)
class EstimatorSpec:
    """``[estimator]``: ``name`` one of ESTIMATORS.

    ``kinematic_inertial`` (default) estimates the base from the pelvis IMU, the joint encoders and the
    ankle force/torque sensors only; ``ground_truth`` reads the simulator's free joint (an oracle).
    ``adapt_model`` (default true; ``kinematic_inertial`` only): adapt the controllers' model's total mass
    and CoM to the ankle F/T sensors in quiet stance (:mod:`surena_sim.estimation.adaptation`).
    ``centroidal`` (``kinematic_inertial`` only): ``"ft_fusion"`` (default) fuses the kinematic CoM,
    CoM velocity and angular momentum with the ankle F/T sensors' momentum rates
    (:mod:`surena_sim.estimation.centroidal`); ``"kinematic"`` gives the kinematic ones as they are.
    ``push_lowpass`` (``kinematic_inertial`` only): time constant of the low-pass on the IMU push
    measurement, in [s]; absent (``None``): chosen from ``[sensors]`` by
    :func:`surena_sim.disturbance.meter_lowpass_s` (0 with an exact IMU and encoders).
    ``adapt_time_constant``: time constant of the model adaptation's CoM-offset integrator, in [s]
    (:class:`surena_sim.estimation.adaptation.AdaptationGains`, ``com_time_constant_s``).
    """

    name: str = "kinematic_inertial"
    adapt_model: bool = True
    centroidal: str = "ft_fusion"
    push_lowpass: float | None = None
    adapt_time_constant: float = 0.25


@dataclass(frozen=True)
class SensorSpec:
    """``[sensors]``: sensor imperfections of the full-body plant (all 0 = ideal); noise is Gaussian, seeded.

    Attributes:
        gyro_noise: pelvis gyro noise, std per sample, in [rad/s].
        gyro_bias: constant gyro bias on each axis, in [rad/s].
        accel_noise: pelvis accelerometer noise, std per sample, in [m/s^2].
        encoder_resolution: joint encoder resolution, in [rad per count] (0 = exact).
        force_noise: ankle F/T force noise, std per sample, in [N] (0: ``sim.sensor_noise``).
        torque_noise: ankle F/T torque noise, std per sample, in [N m] (0: ``sim.sensor_noise``).

    """

    gyro_noise: float = 0.0
    gyro_bias: float = 0.0
    accel_noise: float = 0.0
    encoder_resolution: float = 0.0
    force_noise: float = 0.0
    torque_noise: float = 0.0


@dataclass(frozen=True)
class MismatchSpec:
    """``[mismatch]``: what the controllers' and the whole-body layer's model get wrong.

    The simulated robot is unchanged.

    Attributes:
        mass_scale: factor on every body's mass in the controllers' model (> 0).
        inertia_scale: factor on every body's rotational inertia in the controllers' model (> 0).
        com_offset: added to the trunk's (body ``torso``) CoM in the controllers' model, shape ``(3,)``
            in [m], in the torso frame.
        friction: the friction coefficient the controllers assume; ``None`` (default): the true
            ``terrain.friction``.

    """

    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    friction: float | None = None

    @property
    def is_identity(self) -> bool:
        """Whether the controllers' model is the simulated robot's."""
        return self.mass_scale == 1.0 and self.inertia_scale == 1.0 and not any(self.com_offset)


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
        terrain, stance, pushes, controller, sim, video, estimator, sensors, mismatch: the sections
            above.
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
    estimator: EstimatorSpec = field(default_factory=EstimatorSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    mismatch: MismatchSpec = field(default_factory=MismatchSpec)
    robot: RobotSpec = field(default_factory=RobotSpec)

    @property
    def force_noise_N(self) -> float:
        """Ankle F/T force noise, in [N]: ``[sensors] force_noise``, else its alias ``sim.sensor_noise``."""
        return self.sensors.force_noise or self.sim.sensor_noise

    @property
    def torque_noise_Nm(self) -> float:
        """Ankle F/T torque noise, in [N m]: ``[sensors] torque_noise``, else ``sim.sensor_noise``."""
        return self.sensors.torque_noise or self.sim.sensor_noise

    def stance_sides(self) -> tuple[str, ...]:
        """Return the feet in contact: ``("left", "right")`` for ``both``, else the one named."""
        return ("left", "right") if self.stance.support == "both" else (self.stance.support,)


# --------------------------------------------------------------------------------------------------
# Loading and validation
# --------------------------------------------------------------------------------------------------

MIN_TIME_AFTER_PUSH_S = 5.0
"""A run lasts at least this long after its last push ends (CONTRACT.md), in [s]."""

MAX_DURATION_S = 3600.0
"""Longest run a scenario may ask for, in [s]."""

_BARE_WORD = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
_REPR_MAX = 60


def push_body_problem(body: str, robot_bodies: Sequence[str]) -> str | None:
    """Return why ``body`` cannot carry a push, ``None`` if it can (a role or a body of the robot model)."""
    if body in PUSH_ROLES or body in robot_bodies:
        return None
    return (
        f"unknown body {_short_repr(body)} (valid: {', '.join(PUSH_ROLES)} or a body of the robot"
        f" model: {_brief(', '.join(robot_bodies), 60)})"
    )


def _short_repr(value: Any) -> str:
    text = repr(value)
    if len(text) > _REPR_MAX:
        text = text[: _REPR_MAX - 3] + "..."
    return text.replace("\n", "\\n").replace("\r", "\\r")


def _brief(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class _Checker:
    """Reads typed values out of a raw TOML mapping, raising ScenarioError naming ``label: key: problem``."""

    def __init__(self, label: str, overridden: Mapping[str, str]) -> None:
        self.label = label
        self.overridden = overridden

    def fail(self, key: str, problem: str, related: Sequence[str] = ()) -> ScenarioError:
        message = f"{self.label}: {key}: {problem}" if key else f"{self.label}: {problem}"
        for set_key, text in self.overridden.items():
            if any(k == set_key or k.startswith((set_key + ".", set_key + "[")) for k in (key, *related)):
                message += f" (from --set {_brief(text)})"
                break
        return ScenarioError(_one_line(message))

    def table(
        self, value: Any, key: str, valid: Sequence[str], required: Sequence[str] = ()
    ) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"must be a table, got {_short_repr(value)}")
        prefix = f"{key}." if key else ""
        for name in value:
            if not isinstance(name, str) or name not in valid:
                raise self.fail(f"{prefix}{name}", f"unknown key (valid: {', '.join(valid)})")
        for name in required:
            if name not in value:
                raise self.fail(f"{prefix}{name}", "required key is missing")
        return value

    def number(
        self,
        value: Any,
        key: str,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, f"must be a number, got {_short_repr(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise self.fail(key, f"must be finite, got {_short_repr(value)}") from None
        if not math.isfinite(number):
            raise self.fail(key, f"must be finite, got {number}")
        if gt is not None and not number > gt:
            raise self.fail(key, f"must be > {gt:g}, got {number:g}")
        if ge is not None and not number >= ge:
            raise self.fail(key, f"must be >= {ge:g}, got {number:g}")
        if le is not None and not number <= le:
            raise self.fail(key, f"must be <= {le:g}, got {number:g}")
        return number

    def integer(self, value: Any, key: str, *, ge: int, le: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {_short_repr(value)}")
        if not ge <= value <= le:
            raise self.fail(key, f"must be in [{ge}, {le}], got {_short_repr(value)}")
        return int(value)

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, got {_short_repr(value)}")
        return value

    def string(self, value: Any, key: str, choices: Sequence[str] | None = None, what: str = "value") -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, got {_short_repr(value)}")
        if choices is not None and value not in choices:
            raise self.fail(key, f"unknown {what} {_short_repr(value)} (valid: {', '.join(choices)})")
        return value

    def vector(self, value: Any, key: str, length: int) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise self.fail(key, f"must be an array of {length} numbers, got {_short_repr(value)}")
        if len(value) != length:
            raise self.fail(key, f"must have {length} elements, got {len(value)}")
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(value))


_TOP_KEYS = (
    "name",
    "description",
    "duration",
    "seed",
    "terrain",
    "stance",
    "push",
    "controller",
    "sim",
    "video",
    "estimator",
    "sensors",
    "mismatch",
    "robot",
)
FLYWHEEL_MODELS = ("joints", "composite")
_ROBOT_KEYS = ("name", "path", *ROBOT_ROLE_KEYS, "scale_push", "flywheel")
_ESTIMATOR_KEYS = ("name", "adapt_model", "centroidal", "push_lowpass", "adapt_time_constant")
_SENSOR_KEYS = ("gyro_noise", "gyro_bias", "accel_noise", "encoder_resolution", "force_noise", "torque_noise")
_MISMATCH_KEYS = ("mass_scale", "inertia_scale", "com_offset", "friction")
_TERRAIN_KEYS = ("kind", "friction")
_STANCE_KEYS = ("support",)
_PUSH_KEYS = ("start", "duration", "force", "body", "point")
_PUSH_REQUIRED = ("start", "duration", "force")
_CONTROLLER_KEYS = ("name", "params")
_SIM_KEYS = ("plant", "timestep", "control_rate", "sensor_noise", "allow_short", "control_delay")
_VIDEO_KEYS = ("width", "height", "fps", "slow_motion", "slow_window")


def registered_controller_names() -> list[str]:
    """Names registered under the ``surena_sim.controllers`` entry-point group (without importing them)."""
    from surena_sim.controller import ENTRY_POINT_GROUP

    return sorted(set(metadata.entry_points(group=ENTRY_POINT_GROUP).names))


def scenario_from_dict(
    raw: Any,
    label: str = "<scenario>",
    source: Path | None = None,
    overridden: Mapping[str, str] | None = None,
) -> Scenario:
    """Validate a raw scenario mapping (parsed TOML) and build the :class:`Scenario`.

    Args:
        raw: the parsed TOML document.
        label: how error messages name the source (a file path, usually).
        source: the file it came from, stored in ``Scenario.source``.
        overridden: dotted keys set by ``--set`` (``push[0].force`` form) mapped to the ``--set`` text,
            so an error on them says so.

    Raises:
        ScenarioError: one line ``label: key: problem``.

    """
    chk = _Checker(label, overridden or {})
    top = chk.table(raw, "", _TOP_KEYS)
    default_name = source.stem if source is not None else "scenario"
    name = chk.string(top.get("name", default_name), "name")
    if not name.strip() or any(c in name for c in "/\\\0") or name in (".", ".."):
        raise chk.fail("name", f"must be a non-empty name without path separators, got {_short_repr(name)}")
    description = chk.string(top.get("description", ""), "description")
    duration = chk.number(top.get("duration", Scenario.duration), "duration", gt=0.0, le=MAX_DURATION_S)
    seed = chk.integer(top.get("seed", 0), "seed", ge=0, le=2**63 - 1)

    t = chk.table(top.get("terrain", {}), "terrain", _TERRAIN_KEYS)
    terrain = TerrainSpec(
        kind=chk.string(t.get("kind", TerrainSpec.kind), "terrain.kind", TERRAINS, "terrain"),
        friction=chk.number(t.get("friction", TerrainSpec.friction), "terrain.friction", gt=0.0, le=100.0),
    )
    st = chk.table(top.get("stance", {}), "stance", _STANCE_KEYS)
    support = chk.string(st.get("support", StanceSpec.support), "stance.support", SUPPORTS, "support")
    hosts = get_terrain(terrain.kind).supports
    if support not in hosts:
        raise chk.fail(
            "stance.support",
            f"terrain {terrain.kind!r} cannot host support {support!r} (valid there: {', '.join(hosts)})",
        )

    robot_spec, robot_bodies, push_scale = _robot_section(chk, top.get("robot", {}), source)

    raw_pushes = top.get("push", [])
    if isinstance(raw_pushes, Mapping):
        raw_pushes = [raw_pushes]
    if not isinstance(raw_pushes, list):
        raise chk.fail("push", f"must be an array of tables ([[push]]), got {_short_repr(raw_pushes)}")
    pushes = []
    for i, rp in enumerate(raw_pushes):
        key = f"push[{i}]"
        p = chk.table(rp, key, _PUSH_KEYS, required=_PUSH_REQUIRED)
        body = chk.string(p.get("body", "com"), f"{key}.body")
        problem = push_body_problem(body, robot_bodies)
        if problem:
            raise chk.fail(f"{key}.body", problem)
        force = chk.vector(p["force"], f"{key}.force", 3)
        if push_scale != 1.0:
            force = tuple(push_scale * f for f in force)
        push = Push(
            start=chk.number(p["start"], f"{key}.start", ge=0.0),
            duration=chk.number(p["duration"], f"{key}.duration", gt=0.0),
            force=force,  # type: ignore[arg-type]
            body=body,
            point=chk.vector(p.get("point", [0.0, 0.0, 0.0]), f"{key}.point", 3),  # type: ignore[arg-type]
        )
        pushes.append(push)

    c = chk.table(top.get("controller", {}), "controller", _CONTROLLER_KEYS)
    controller_name = chk.string(c.get("name", ControllerSpec.name), "controller.name")
    registered = registered_controller_names()
    if controller_name not in registered:
        from surena_sim.controller import available_controllers

        valid = ", ".join(available_controllers()) or "-"
        raise chk.fail("controller.name", f"unknown controller {controller_name!r} (available: {valid})")
    params = c.get("params", {})
    if not isinstance(params, Mapping):
        raise chk.fail("controller.params", f"must be a table, got {_short_repr(params)}")
    controller = ControllerSpec(name=controller_name, params=dict(params))

    s = chk.table(top.get("sim", {}), "sim", _SIM_KEYS)
    timestep = chk.number(s.get("timestep", SimSpec.timestep), "sim.timestep", gt=0.0, le=0.01)
    control_rate = chk.number(s.get("control_rate", SimSpec.control_rate), "sim.control_rate", gt=0.0)
    steps_per_tick = (1.0 / control_rate) / timestep
    if steps_per_tick < 1.0 - 1e-9:
        raise chk.fail(
            "sim.control_rate",
            f"must not exceed the physics rate 1/timestep = {1.0 / timestep:g} Hz, got {control_rate:g}",
            related=("sim.timestep",),
        )
    if abs(steps_per_tick - round(steps_per_tick)) > 1e-6 * max(1.0, steps_per_tick):
        raise chk.fail(
            "sim.control_rate",
            f"the control period 1/{control_rate:g} s must be a whole number of timesteps ({timestep:g} s)",
            related=("sim.timestep",),
        )
    sim = SimSpec(
        plant=chk.string(s.get("plant", SimSpec.plant), "sim.plant", PLANTS, "plant"),
        timestep=timestep,
        control_rate=control_rate,
        sensor_noise=chk.number(s.get("sensor_noise", SimSpec.sensor_noise), "sim.sensor_noise", ge=0.0),
        allow_short=chk.boolean(s.get("allow_short", SimSpec.allow_short), "sim.allow_short"),
        control_delay=chk.number(s.get("control_delay", 0.0), "sim.control_delay", ge=0.0),
    )
    if duration < 1.0 / control_rate:
        raise chk.fail(
            "duration", f"must last at least one control period ({1.0 / control_rate:g} s), got {duration:g}"
        )
    delay_steps = sim.control_delay / timestep
    if abs(delay_steps - round(delay_steps)) > 1e-6 * max(1.0, delay_steps):
        raise chk.fail(
            "sim.control_delay",
            f"must be a whole number of timesteps ({timestep:g} s), got {sim.control_delay:g}",
            related=("sim.timestep",),
        )
    if sim.control_delay >= duration:
        raise chk.fail(
            "sim.control_delay",
            f"must be shorter than the run ({duration:g} s), got {sim.control_delay:g}",
            related=("duration",),
        )

    e = chk.table(top.get("estimator", {}), "estimator", _ESTIMATOR_KEYS)
    estimator = EstimatorSpec(
        name=chk.string(e.get("name", EstimatorSpec.name), "estimator.name", ESTIMATORS, "estimator"),
        adapt_model=chk.boolean(e.get("adapt_model", EstimatorSpec.adapt_model), "estimator.adapt_model"),
        centroidal=chk.string(
            e.get("centroidal", EstimatorSpec.centroidal),
            "estimator.centroidal",
            CENTROIDAL_MODES,
            "centroidal estimate",
        ),
        push_lowpass=(
            None
            if e.get("push_lowpass") is None
            else chk.number(e["push_lowpass"], "estimator.push_lowpass", ge=0.0, le=1.0)
        ),
        adapt_time_constant=chk.number(
            e.get("adapt_time_constant", EstimatorSpec.adapt_time_constant),
            "estimator.adapt_time_constant",
            gt=0.0,
            le=10.0,
        ),
    )
    se = chk.table(top.get("sensors", {}), "sensors", _SENSOR_KEYS)
    sensors = SensorSpec(**{k: chk.number(se.get(k, 0.0), f"sensors.{k}", ge=0.0) for k in _SENSOR_KEYS})
    mm = chk.table(top.get("mismatch", {}), "mismatch", _MISMATCH_KEYS)
    mismatch_friction = mm.get("friction")
    mismatch = MismatchSpec(
        mass_scale=chk.number(mm.get("mass_scale", 1.0), "mismatch.mass_scale", gt=0.0, le=100.0),
        inertia_scale=chk.number(mm.get("inertia_scale", 1.0), "mismatch.inertia_scale", gt=0.0, le=100.0),
        com_offset=chk.vector(mm.get("com_offset", [0.0, 0.0, 0.0]), "mismatch.com_offset", 3),  # type: ignore[arg-type]
        friction=None
        if mismatch_friction is None
        else chk.number(mismatch_friction, "mismatch.friction", gt=0.0, le=100.0),
    )

    for i, push in enumerate(pushes):
        latest_end = duration - (0.0 if sim.allow_short else MIN_TIME_AFTER_PUSH_S)
        if push.end > latest_end + 1e-9:
            rule = (
                "must end within the run"
                if sim.allow_short
                else f"must end by duration - {MIN_TIME_AFTER_PUSH_S:g} s = {latest_end:g} s (a run lasts"
                f" {MIN_TIME_AFTER_PUSH_S:g} s after its last push; [sim] allow_short = true for smoke tests)"
            )
            raise chk.fail(f"push[{i}]", f"{rule}, ends at {push.end:g} s", related=("duration",))

    v = chk.table(top.get("video", {}), "video", _VIDEO_KEYS)
    video = VideoSpec(
        width=chk.integer(v.get("width", VideoSpec.width), "video.width", ge=16, le=4096),
        height=chk.integer(v.get("height", VideoSpec.height), "video.height", ge=16, le=4096),
        fps=chk.integer(v.get("fps", VideoSpec.fps), "video.fps", ge=1, le=240),
        slow_motion=chk.number(
            v.get("slow_motion", VideoSpec.slow_motion), "video.slow_motion", ge=1.0, le=100.0
        ),
        slow_window=chk.number(v.get("slow_window", VideoSpec.slow_window), "video.slow_window", gt=0.0),
    )
    return Scenario(
        name=name,
        description=description,
        duration=duration,
        terrain=terrain,
        stance=StanceSpec(support=support),
        pushes=tuple(pushes),
        controller=controller,
        sim=sim,
        video=video,
        seed=seed,
        source=source,
        estimator=estimator,
        sensors=sensors,
        mismatch=mismatch,
        robot=robot_spec,
    )


def _robot_section(chk: _Checker, raw: Any, source: Path | None) -> tuple[RobotSpec, tuple[str, ...], float]:
    """Validate ``[robot]``; resolve the robot (so a bad robot fails at load); its body names; push scale."""
    from surena_sim.errors import ModelError

    r = chk.table(raw, "robot", _ROBOT_KEYS)
    name = chk.string(r.get("name", RobotSpec.name), "robot.name")
    path = r.get("path")
    if path is not None:
        path = chk.string(path, "robot.path")
        if "name" in r:
            raise chk.fail("robot", "give name or path, not both", related=("robot.name", "robot.path"))
        candidate = Path(path).expanduser()
        if not candidate.is_absolute() and not candidate.exists() and source is not None:
            candidate = source.parent / candidate
        path = str(candidate)
    roles = {k: chk.string(r[k], f"robot.{k}") for k in ROBOT_ROLE_KEYS if k in r}
    scale_push = chk.boolean(r.get("scale_push", False), "robot.scale_push")
    flywheel = chk.string(r.get("flywheel", RobotSpec.flywheel), "robot.flywheel", choices=FLYWHEEL_MODELS)
    spec = RobotSpec(name=name, path=path, scale_push=scale_push, flywheel=flywheel, **roles)
    key = "robot.path" if path is not None else "robot.name"
    try:
        bodies = robot_body_names(spec.ref, spec.overrides)
        scale = robot_mass_kg(spec.ref, spec.overrides) / robot_mass_kg() if scale_push else 1.0
    except ModelError as exc:
        raise chk.fail(key, str(exc), related=tuple(f"robot.{k}" for k in roles)) from None
    return dataclasses.replace(spec, push_scale=scale), bodies, scale


@functools.lru_cache(maxsize=8)
def robot_body_names(ref: str = "surena3", overrides: tuple[tuple[str, str], ...] = ()) -> tuple[str, ...]:
    """Body names of a robot model (valid ``push[].body`` values besides PUSH_ROLES); default surena3."""
    from surena_sim.robots import resolve_robot

    model = resolve_robot(ref, overrides).mujoco_model()
    return tuple(model.body(i).name for i in range(1, model.nbody))


@functools.lru_cache(maxsize=8)
def robot_mass_kg(ref: str = "surena3", overrides: tuple[tuple[str, str], ...] = ()) -> float:
    """Total mass of a robot model, in [kg] (``[robot] scale_push`` divides by surena3's)."""
    from surena_sim.robots import resolve_robot

    robot = resolve_robot(ref, overrides)
    return float(robot.mujoco_model().body_subtreemass[robot.mujoco_model().body(robot.root_body).id])


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """Return the TOML-shaped mapping of a scenario (``scenario_from_dict`` of it gives it back)."""
    return {
        "name": scenario.name,
        "description": scenario.description,
        "duration": scenario.duration,
        "seed": scenario.seed,
        "terrain": {"kind": scenario.terrain.kind, "friction": scenario.terrain.friction},
        "stance": {"support": scenario.stance.support},
        "push": [_push_to_dict(p) for p in scenario.pushes],
        "controller": {"name": scenario.controller.name, "params": _plain(scenario.controller.params)},
        "sim": {
            "plant": scenario.sim.plant,
            "timestep": scenario.sim.timestep,
            "control_rate": scenario.sim.control_rate,
            "sensor_noise": scenario.sim.sensor_noise,
            "allow_short": scenario.sim.allow_short,
            "control_delay": scenario.sim.control_delay,
        },
        "estimator": _estimator_to_dict(scenario.estimator),
        "sensors": dataclasses.asdict(scenario.sensors),
        "mismatch": _mismatch_to_dict(scenario.mismatch),
        "robot": _robot_to_dict(scenario.robot),
        "video": {
            "width": scenario.video.width,
            "height": scenario.video.height,
            "fps": scenario.video.fps,
            "slow_motion": scenario.video.slow_motion,
            "slow_window": scenario.video.slow_window,
        },
    }


def _push_to_dict(push: Push) -> dict[str, Any]:
    out: dict[str, Any] = {"start": push.start, "duration": push.duration, "force": list(push.force)}
    if push.body != "com" or any(push.point):
        out["body"] = push.body
        out["point"] = list(push.point)
    return out


def _robot_to_dict(robot: RobotSpec) -> dict[str, Any]:
    # the pushes are written as applied (already scaled): scale_push is not written again
    out: dict[str, Any] = {"path": robot.path} if robot.path is not None else {"name": robot.name}
    out.update(dict(robot.overrides))
    if robot.flywheel != RobotSpec.flywheel:
        out["flywheel"] = robot.flywheel
    return out


def _estimator_to_dict(estimator: EstimatorSpec) -> dict[str, Any]:
    """``[estimator]`` as TOML: ``push_lowpass`` only when set (TOML has no null; absent means automatic)."""
    out: dict[str, Any] = {
        "name": estimator.name,
        "adapt_model": estimator.adapt_model,
        "centroidal": estimator.centroidal,
        "adapt_time_constant": estimator.adapt_time_constant,
    }
    if estimator.push_lowpass is not None:
        out["push_lowpass"] = estimator.push_lowpass
    return out


def _mismatch_to_dict(mismatch: MismatchSpec) -> dict[str, Any]:
    out: dict[str, Any] = {
        "mass_scale": mismatch.mass_scale,
        "inertia_scale": mismatch.inertia_scale,
        "com_offset": list(mismatch.com_offset),
    }
    if mismatch.friction is not None:
        out["friction"] = mismatch.friction
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """Parse one ``KEY=VALUE`` override.

    KEY is a dotted path (``push.0.force``, ``terrain.friction``, ``controller.params.horizon``; a
    numeric part indexes an array of tables), VALUE a TOML value (``[200.0, 0, 0]``, ``0.8``, ``"rock"``).
    A bare word (``rock``, ``lipm``) is taken as a string, since shells strip the quotes.

    Returns:
        The key path and the parsed value.

    Raises:
        ScenarioError: no ``=``, an empty key part, or a VALUE that is not a TOML value.

    """
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(
            _one_line(f"--set {_brief(text)}: expected KEY=VALUE (e.g. push.0.force=[200, 0, 0])")
        )
    key, _, value_text = text.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not key or any(not part.strip() for part in parts):
        raise ScenarioError(
            _one_line(f"--set {_brief(text)}: KEY must be a dotted path like terrain.friction, got {key!r}")
        )
    path: list[str | int] = [int(part) if part.strip().isdigit() else part.strip() for part in parts]
    value_text = value_text.strip()
    if _BARE_WORD.match(value_text) and value_text not in ("true", "false", "inf", "nan"):
        return path, value_text
    try:
        value = tomllib.loads(f"v = {value_text}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise ScenarioError(_one_line(f"--set {_brief(text)}: VALUE is not a TOML value ({exc})")) from None
    return path, value


def _display_key(path: Sequence[str | int]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def apply_override(raw: dict[str, Any], text: str) -> str:
    """Apply one ``KEY=VALUE`` override to a raw scenario mapping in place; returns the key as errors show it.

    Missing tables along the path are created; an index equal to an array's length appends a table
    (``push.1.start=...`` on a one-push scenario adds a second push, which then needs all its keys).

    Raises:
        ScenarioError: malformed override, or a path through something that is not a table or array.

    """
    path, value = parse_override(text)
    node: Any = raw
    for depth, part in enumerate(path):
        last = depth == len(path) - 1
        where = _display_key(path[:depth]) or "the scenario"
        if isinstance(node, list):
            if not isinstance(part, int):
                raise ScenarioError(
                    _one_line(f"--set {_brief(text)}: {where} is an array, index it with a number")
                )
            if part > len(node):
                raise ScenarioError(
                    _one_line(
                        f"--set {_brief(text)}: {where} has {len(node)} entries, index {part} is out of range"
                    )
                )
            if last:
                if part == len(node):
                    node.append(value)
                else:
                    node[part] = value
            else:
                if part == len(node):
                    node.append({})
                node = node[part]
        elif isinstance(node, dict):
            part_key = str(part)
            if last:
                node[part_key] = value
            else:
                if part_key not in node:
                    node[part_key] = [] if isinstance(path[depth + 1], int) else {}
                node = node[part_key]
        else:
            raise ScenarioError(_one_line(f"--set {_brief(text)}: {where} is a value, not a table or array"))
    return _display_key(path)


def _resolve_source(source: str | Path) -> tuple[Path, str]:
    """Path of a scenario file given a path or a bundled name, and the label errors use for it."""
    path = Path(source)
    if path.suffix == ".toml" or path.exists() or len(path.parts) > 1:
        if not path.is_file():
            raise ScenarioError(
                _one_line(
                    f"{source}: no such scenario file (bundled scenarios: {', '.join(bundled_names())})"
                )
            )
        return path, str(source)
    bundled = scenarios_dir() / f"{source}.toml"
    if not bundled.is_file():
        raise ScenarioError(
            _one_line(f"{source}: not a file nor a bundled scenario (bundled: {', '.join(bundled_names())})")
        )
    return bundled, _label_for(bundled)


def _label_for(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def loads_scenario(
    text: str, overrides: Sequence[str] = (), label: str = "<string>", source: Path | None = None
) -> Scenario:
    """Parse, override and validate scenario TOML text (what :func:`load_scenario` does after reading).

    Raises:
        ScenarioError: a TOML syntax error (with its line), a bad override, or an invalid scenario.

    """
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(_one_line(f"{label}: TOML syntax error: {exc}")) from None
    except RecursionError:
        raise ScenarioError(f"{label}: TOML syntax error: nested too deeply") from None
    overridden = _apply_overrides(raw, overrides, label)
    return scenario_from_dict(raw, label=label, source=source, overridden=overridden)


def _apply_overrides(raw: dict[str, Any], overrides: Sequence[str], label: str) -> dict[str, str]:
    overridden: dict[str, str] = {}
    for text in overrides:
        try:
            overridden[apply_override(raw, text)] = text
        except ScenarioError as exc:
            raise ScenarioError(f"{label}: {exc}") from None
    return overridden


def load_scenario(source: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Load a scenario from a TOML file path or a bundled name (``surena-sim list`` shows them).

    Args:
        source: a path to a ``.toml`` file, or the name of a bundled scenario (``paper-rock``).
        overrides: ``KEY=VALUE`` strings applied to the raw TOML before validation (see
            :func:`apply_override`).

    Raises:
        ScenarioError: one line naming the file, the key and the problem.

    """
    path, label = _resolve_source(source)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(_one_line(f"{label}: not UTF-8 text ({exc})")) from None
    except OSError as exc:
        raise ScenarioError(_one_line(f"{label}: cannot read ({exc.strerror or exc})")) from None
    return loads_scenario(text, overrides, label=label, source=path)


def with_overrides(scenario: Scenario, overrides: Sequence[str]) -> Scenario:
    """Return the scenario with ``KEY=VALUE`` overrides applied, validated like a loaded file."""
    if not overrides:
        return scenario
    raw = scenario_to_dict(scenario)
    label = _label_for(scenario.source) if scenario.source is not None else scenario.name
    overridden = _apply_overrides(raw, overrides, label)
    return scenario_from_dict(raw, label=label, source=scenario.source, overridden=overridden)


def bundled_names() -> list[str]:
    """Names of the bundled scenarios (file stems in :func:`~surena_sim.paths.scenarios_dir`)."""
    return sorted(p.stem for p in scenarios_dir().glob("*.toml"))


def list_bundled() -> list[tuple[str, str]]:
    """Return the bundled scenarios as ``(name, description)``; a broken file shows its error."""
    out = []
    for name in bundled_names():
        try:
            out.append((name, load_scenario(name).description))
        except ScenarioError as exc:
            out.append((name, f"INVALID: {exc}"))
    return out
