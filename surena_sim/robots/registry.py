"""Which robot a name refers to: registered robots, ``robot_descriptions`` modules, MJCF paths.

``resolve_robot(ROBOT)`` accepts, in this order:

1. a name registered under the entry-point group ``surena_sim.robots`` (``surena3`` is built in and
   registered the same way, in ``pyproject.toml``); an entry names a :class:`RobotDescription` or a
   callable returning one;
2. a path to an MJCF file (ends in ``.xml`` or names an existing file): its roles are found from the model
   and it is adapted honestly (:mod:`surena_sim.robots.adapt`);
3. a module of the ``robot_descriptions`` package (names end in ``_description``, e.g.
   ``g1_mj_description``): that package fetches Menagerie models on first use; offline, or without the
   package, it fails and the error says so in one line.

Every failure is a :class:`~surena_sim.errors.ModelError` of one line naming the robot and the problem.
"""

from __future__ import annotations

import functools
import importlib
import logging
from importlib import metadata
from pathlib import Path

from surena_sim.errors import ModelError
from surena_sim.robots.description import RobotDescription

ENTRY_POINT_GROUP = "surena_sim.robots"
DEFAULT_ROBOT = "surena3"
_BUILTIN = {"surena3": "surena_sim.robots.surena3:describe"}

_LOG = logging.getLogger(__name__)


def registered_robot_names() -> list[str]:
    """Names registered under ``surena_sim.robots`` (built-ins included), sorted."""
    return sorted(set(_BUILTIN) | set(metadata.entry_points(group=ENTRY_POINT_GROUP).names))


def _load_registered(name: str) -> RobotDescription:
    eps = {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}
    try:
        if name in eps:
            target = eps[name].load()
        else:  # a source tree without installed metadata: the built-in entry, as pyproject.toml registers it
            module, _, attr = _BUILTIN[name].partition(":")
            target = getattr(importlib.import_module(module), attr)
        robot = target() if callable(target) and not isinstance(target, RobotDescription) else target
    except ModelError:
        raise
    except Exception as exc:
        raise ModelError(f"robot {name}: its entry point fails: {type(exc).__name__}: {exc}") from exc
    if not isinstance(robot, RobotDescription):
        raise ModelError(
            f"robot {name}: its entry point gives {type(robot).__name__}, not a RobotDescription"
        )
    return robot


def _looks_like_path(ref: str) -> bool:
    return ref.endswith(".xml") or "/" in ref or "\\" in ref or Path(ref).is_file()


def _robot_descriptions_path(module_name: str) -> Path:
    """MJCF path of a ``robot_descriptions`` module (it downloads the model on first import)."""
    try:
        importlib.import_module("robot_descriptions")
    except ImportError:
        raise ModelError(
            f"robot {module_name}: could not be fetched offline: the robot_descriptions package is not "
            "installed (pip install robot_descriptions, with network) - or give the MJCF path"
        ) from None
    try:
        module = importlib.import_module(f"robot_descriptions.{module_name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"robot_descriptions.{module_name}":
            raise ModelError(f"robot {module_name}: no such robot_descriptions module") from None
        raise ModelError(f"robot {module_name}: could not be fetched offline ({exc})") from None
    except Exception as exc:  # a failed git clone: no network
        msg = " ".join(str(exc).split())[:120]
        raise ModelError(
            f"robot {module_name}: could not be fetched offline ({type(exc).__name__}: {msg})"
        ) from None
    path = getattr(module, "MJCF_PATH", None)
    if path is None:
        raise ModelError(f"robot {module_name}: the robot_descriptions module has no MJCF_PATH (URDF only)")
    return Path(path)


def resolve_robot(
    ref: str | Path | RobotDescription | None = None,
    overrides: tuple[tuple[str, str], ...] = (),
) -> RobotDescription:
    """Return the description of ``ref`` (default ``surena3``).

    Args:
        ref: a registered name, an MJCF path, a ``robot_descriptions`` module name, or a description.
        overrides: ``(role, value)`` pairs for a model whose roles are found from it: ``left_foot``,
            ``right_foot``, ``torso`` (body names), ``keyframe`` (a keyframe name).

    Raises:
        ModelError: one line naming the robot and the problem.

    """
    if isinstance(ref, RobotDescription):
        return ref
    ref = DEFAULT_ROBOT if ref is None or ref == "" else ref
    text = str(ref)
    if isinstance(ref, str) and text in registered_robot_names():
        if overrides:
            keys = ", ".join(k for k, _ in overrides)
            raise ModelError(
                f"robot {text}: is registered with its roles; the overrides {keys} apply to MJCF"
            )
        return _load_registered(text)
    if isinstance(ref, Path) or _looks_like_path(text):
        path = Path(text).expanduser()
        if not path.is_file():
            raise ModelError(f"robot {text}: no such MJCF file")
        return _describe_file(str(path.resolve()), path.stat().st_mtime_ns, tuple(overrides))
    if text.endswith("_description"):
        path = _robot_descriptions_path(text)
        return _describe_file(str(path.resolve()), path.stat().st_mtime_ns, tuple(overrides))
    raise ModelError(
        f"robot {text}: unknown (registered: {', '.join(registered_robot_names())}; or an MJCF path, or a "
        "robot_descriptions module name such as g1_mj_description)"
    )


@functools.lru_cache(maxsize=8)
def _describe_file(path: str, mtime_ns: int, overrides: tuple[tuple[str, str], ...]) -> RobotDescription:
    from surena_sim.robots.adapt import describe_mjcf

    del mtime_ns  # part of the cache key only
    return describe_mjcf(Path(path), dict(overrides))
