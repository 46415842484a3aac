"""Point mediapy at the ffmpeg binary that ``imageio-ffmpeg`` ships, so no system ffmpeg is needed.

mediapy looks for a program called ``ffmpeg`` on ``PATH`` when it reads or writes a video.
``import surena_sim`` calls :func:`use_bundled_ffmpeg`: if mediapy is already imported it is configured at
once, otherwise a one-shot import hook configures it right after its first import (importing mediapy
eagerly would cost ~0.6 s of matplotlib). A path the user gave mediapy themselves
(``mediapy.set_ffmpeg``) is left alone.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import logging
import sys
from types import ModuleType
from typing import Any

_LOG = logging.getLogger(__name__)

_MEDIAPY_DEFAULT = "ffmpeg"
"""mediapy's own default program name; any other value was chosen by the user."""


def bundled_ffmpeg_path() -> str | None:
    """Return the path of imageio-ffmpeg's ffmpeg binary, or ``None`` when it cannot be found."""
    try:
        import imageio_ffmpeg

        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except Exception as exc:  # a missing or broken imageio-ffmpeg: mediapy keeps its own search
        _LOG.warning("imageio-ffmpeg gives no ffmpeg binary (%s): mediapy will look on PATH", exc)
        return None


def configure_mediapy(mediapy: ModuleType) -> bool:
    """Give an imported mediapy the bundled ffmpeg unless the user set one; returns whether it did."""
    config = getattr(mediapy, "_config", None)
    current = getattr(config, "ffmpeg_name_or_path", _MEDIAPY_DEFAULT)
    if str(current) != _MEDIAPY_DEFAULT:
        return False
    path = bundled_ffmpeg_path()
    if path is None:
        return False
    mediapy.set_ffmpeg(path)
    return True


class _ConfiguringLoader(importlib.abc.Loader):
    """Wraps mediapy's loader: runs the module, then :func:`configure_mediapy`."""

    def __init__(self, inner: importlib.abc.Loader) -> None:
        self._inner = inner

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self._inner.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self._inner.exec_module(module)
        configure_mediapy(module)


class _MediapyImportHook(importlib.abc.MetaPathFinder):
    """A one-shot finder that wraps mediapy's loader the first time mediapy is imported."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "mediapy":
            return None
        _remove_hook()
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _ConfiguringLoader(spec.loader)
        return spec


def _remove_hook() -> None:
    sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _MediapyImportHook)]


def use_bundled_ffmpeg() -> None:
    """Make mediapy use imageio-ffmpeg's binary, now (mediapy imported) or on its first import."""
    module = sys.modules.get("mediapy")
    if module is not None:
        configure_mediapy(module)
        return
    if not any(isinstance(f, _MediapyImportHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _MediapyImportHook())
