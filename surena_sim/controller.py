"""The balance-controller interface, the balance command, and the entry-point registry.

A balance controller turns a :class:`~surena_sim.state.StateEstimate` into a :class:`BalanceCommand`: a CoP
reference and a flywheel-torque (centroidal angular-momentum rate) reference. It never sees which plant runs
it. Controllers are found through the entry-point group ``surena_sim.controllers``; the built-in ones are
registered there the same way a third-party package would register its own.

Lifecycle: the runner builds a controller once per run with ``cls(params, robot)`` (``params`` a plain
mapping from the scenario's ``[controller.params]``, validated by the controller, errors raised as
:class:`~surena_sim.errors.ControllerError`), calls ``reset(estimate)`` with the first estimate, then
``step(estimate)`` every ``1 / rate_hz`` seconds of simulated time; the command is held in between.

Each tick it receives a :class:`~surena_sim.state.StateEstimate` (CoM, capture point, measured CoP and CMP,
centroidal momentum and its rate, upper-body tilt, foot wrenches, the current support polygon; world frame,
SI units) and returns a :class:`BalanceCommand` (CoP reference inside the support polygon, flywheel torque
``[Hdot_x, Hdot_y]``, the implied CMP). ``robot`` (:class:`~surena_sim.state.RobotParams`) carries the
reduced-model parameters measured from the robot model. ``rate_hz`` is the controller's own rate (the
runner's control loop runs at ``[sim] control_rate``, 1 kHz by default; a ``rate_hz`` that does not divide it
is rounded to whole control periods by the runner). A controller that raises in ``step`` ends the run as a
failure. Only an explicitly labelled oracle mode (``wants_oracle = True``) sees the true push.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from surena_sim.errors import ControllerError
from surena_sim.state import RobotParams, StateEstimate

_LOG = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "surena_sim.controllers"


@dataclass(frozen=True)
class BalanceCommand:
    """What a balance controller asks of the whole-body layer (or of the abstract plant).

    Attributes:
        cop_ref_in_world: CoP reference, shape ``(2,)`` in [m].
        flywheel_torque_ref: centroidal angular-momentum rate reference ``[Hdot_x, Hdot_y]``, shape
            ``(2,)`` in [N m]. The CMP follows as ``cmp = cop + [Hdot_y, -Hdot_x] / Fz``.
        cmp_ref_in_world: the CMP the command implies (or the controller predicts), shape ``(2,)`` in [m].
        diagnostics: scalar diagnostics (solve time in [us], iterations, slack used, ...).

    """

    cop_ref_in_world: np.ndarray
    flywheel_torque_ref: np.ndarray
    cmp_ref_in_world: np.ndarray
    diagnostics: Mapping[str, float] = field(default_factory=dict)


def cmp_from_cop_and_torque(
    cop_in_world: np.ndarray, flywheel_torque: np.ndarray, normal_force_N: float
) -> np.ndarray:
    """CMP from the CoP and the flywheel torque: ``cmp_x = p_x + Hdot_y / Fz``, ``cmp_y = p_y - Hdot_x / Fz``.

    Args:
        cop_in_world: shape ``(2,)`` in [m].
        flywheel_torque: ``[Hdot_x, Hdot_y]`` in [N m].
        normal_force_N: vertical ground reaction ``Fz``, in [N].

    Returns:
        CMP, shape ``(2,)`` in [m].

    """
    fz = max(float(normal_force_N), 1e-6)
    return np.array([cop_in_world[0] + flywheel_torque[1] / fz, cop_in_world[1] - flywheel_torque[0] / fz])


@runtime_checkable
class Controller(Protocol):
    """What the runner needs of a balance controller (structural: no base class required).

    Attributes:
        rate_hz: how often ``step`` wants to be called, in [Hz].
        wants_oracle: if true, estimates passed to ``step`` carry the true push (an oracle mode, to be
            labelled as such in its name or params); false for every honest controller.

    """

    rate_hz: float
    wants_oracle: bool

    def reset(self, estimate: StateEstimate) -> None:
        """Prepare for a new run, starting from ``estimate``."""

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """Return the balance command for this tick."""


class BalanceController:
    """Convenience base class: parameter validation from a frozen dataclass ``Params``.

    Subclasses set ``Params`` to a frozen dataclass with defaults for every field; ``__init__`` validates the
    scenario's mapping against it (unknown keys, types, finiteness) and stores the result as ``self.params``.
    """

    Params: ClassVar[type] = type(None)
    rate_hz: float = 100.0
    wants_oracle: bool = False

    def __init__(self, params: Mapping[str, Any] | None, robot: RobotParams) -> None:
        self.params = validate_params(self.Params, params or {}, owner=type(self).__name__)
        self.robot = robot

    def reset(self, estimate: StateEstimate) -> None:
        """Default: nothing to reset."""

    def step(self, estimate: StateEstimate) -> BalanceCommand:
        """Return the command for this tick (subclasses implement it)."""
        raise NotImplementedError


def validate_params(params_type: type, params: Mapping[str, Any], owner: str) -> Any:
    """Build ``params_type`` (a dataclass) from a mapping, raising ControllerError on bad keys or values."""
    if not dataclasses.is_dataclass(params_type):
        if params:
            raise ControllerError(f"{owner} takes no params, got {sorted(params)}")
        return None
    hints = typing.get_type_hints(params_type)
    names = [f.name for f in dataclasses.fields(params_type)]
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise ControllerError(
            f"controller.params.{unknown[0]}: unknown parameter of {owner} (valid: {', '.join(names)})"
        )
    values: dict[str, Any] = {}
    for name, value in params.items():
        values[name] = _coerce(hints[name], value, f"controller.params.{name}")
    try:
        return params_type(**values)
    except (TypeError, ValueError) as exc:
        raise ControllerError(f"controller.params: {exc}") from exc


def _coerce(hint: Any, value: Any, key: str) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None and len(args) < len(typing.get_args(hint)):
            return None
        if len(args) == 1:
            return _coerce(args[0], value, key)
    if hint is bool:
        if not isinstance(value, bool):
            raise ControllerError(f"{key}: must be a boolean, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ControllerError(f"{key}: must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ControllerError(f"{key}: must be finite, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ControllerError(f"{key}: must be an integer, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ControllerError(f"{key}: must be a string, got {value!r}")
        return value
    origin = typing.get_origin(hint)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ControllerError(f"{key}: must be an array, got {value!r}")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ControllerError(f"{key}: must have {len(args)} elements, got {len(value)}")
        return tuple(_coerce(a, v, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))
    return value


@dataclass(frozen=True)
class RegistryEntry:
    """One entry of the controller registry.

    Attributes:
        name: entry-point name (what ``--controller`` takes).
        value: the entry point's target, ``module:attr``.
        factory: the loaded class or factory, ``None`` if loading failed.
        error: why loading failed, ``None`` if it did not.

    """

    name: str
    value: str
    factory: Any = None
    error: str | None = None


def discover_controllers() -> dict[str, RegistryEntry]:
    """Load every controller registered under ``surena_sim.controllers``; failures keep their error."""
    entries: dict[str, RegistryEntry] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in entries:
            continue
        try:
            factory = ep.load()
        except Exception as exc:
            entries[ep.name] = RegistryEntry(
                ep.name, ep.value, None, f"failed to import: {type(exc).__name__}: {exc}"
            )
            continue
        problem = _interface_problem(factory)
        entries[ep.name] = RegistryEntry(ep.name, ep.value, None if problem else factory, problem)
    return dict(sorted(entries.items()))


def _interface_problem(factory: Any) -> str | None:
    if not callable(factory):
        return f"does not fit the interface: {factory!r} is not callable"
    if isinstance(factory, type):
        missing = [attr for attr in ("reset", "step") if not callable(getattr(factory, attr, None))]
        if missing:
            return f"does not fit the interface: missing {', '.join(missing)}"
    return None


def available_controllers() -> list[str]:
    """Names of the controllers that loaded and fit the interface."""
    return [name for name, entry in discover_controllers().items() if entry.error is None]


def build_controller(name: str, params: Mapping[str, Any] | None, robot: RobotParams) -> Controller:
    """Build the controller registered as ``name``.

    Raises:
        ControllerError: unknown name (the message lists the available ones), a plugin that failed to
            load, a constructor that raised, or an object that does not fit :class:`Controller`.

    """
    entries = discover_controllers()
    entry = entries.get(name)
    if entry is None:
        raise ControllerError(
            f"controller.name: unknown controller {name!r} (available: {', '.join(available_controllers())})"
        )
    if entry.error is not None:
        raise ControllerError(f"controller {name!r} ({entry.value}) {entry.error}")
    try:
        controller = entry.factory(dict(params or {}), robot)
    except ControllerError:
        raise
    except Exception as exc:
        raise ControllerError(
            f"controller {name!r} raised in its constructor: {type(exc).__name__}: {exc}"
        ) from exc
    for attr in ("reset", "step"):
        if not callable(getattr(controller, attr, None)):
            raise ControllerError(f"controller {name!r} does not fit the interface: no {attr}()")
    rate = getattr(controller, "rate_hz", None)
    if not isinstance(rate, int | float) or not math.isfinite(rate) or rate <= 0:
        raise ControllerError(
            f"controller {name!r} does not fit the interface: rate_hz must be > 0, got {rate!r}"
        )
    if not hasattr(controller, "wants_oracle"):
        controller.wants_oracle = False
    return controller
