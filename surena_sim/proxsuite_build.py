"""Which of proxsuite's compiled builds the package solves with: the plain one, for bit-identical runs.

proxsuite's wheel ships three builds of its bindings, ``proxsuite_pywrap_avx512``, ``proxsuite_pywrap_avx2``
and ``proxsuite_pywrap`` (x86-64 baseline, SSE2), and ``import proxsuite`` loads the widest one the CPU
supports. The AVX2 and AVX-512 builds give results that depend on where ProxQP's internal buffers lie in
memory (Eigen's vectorised kernels handle the unaligned head of a buffer apart from its aligned body, so a
sum rounds differently when the heap hands out another address): the same QP sequence solved in two
processes (another ``PYTHONHASHSEED``, another heap history) gave solutions 1e-12 apart, and full-body runs
whose traces differed from the first tick after the push on. The baseline build's 16-byte vectors fit the
heap's 16-byte alignment: it gives the same bits whatever the heap layout, on the same machine and
instruction set.

This module selects that build before proxsuite is first imported (only one build can be loaded in a
process: the three register the same nanobind types). Every module of the package that solves with ProxQP
imports :data:`proxqp` from here. ``SURENA_PROXSUITE_BUILD`` overrides the choice: ``plain`` (default),
``avx2``, ``avx512`` (fastest where the CPU has it, not reproducible across processes) or ``auto``
(proxsuite's own choice). If proxsuite was imported before this module, its build stays and a warning says
so; :func:`loaded_build` tells which build is in use (``summary.json`` records it).
"""

from __future__ import annotations

import logging
import os
import sys
import types

from surena_sim.errors import SurenaError

_LOG = logging.getLogger(__name__)

#: environment variable that selects the build
BUILD_ENV = "SURENA_PROXSUITE_BUILD"
#: the builds, narrowest first, by the suffix of their module name
BUILDS = ("plain", "avx2", "avx512", "auto")
_INSTRUCTION_SET = "proxsuite.instructionset"


def requested_build() -> str:
    """Return the build asked for by ``SURENA_PROXSUITE_BUILD`` (``"plain"`` when unset).

    Raises:
        SurenaError: the variable names no build.

    """
    build = os.environ.get(BUILD_ENV, "plain").strip().lower() or "plain"
    if build not in BUILDS:
        raise SurenaError(f"{BUILD_ENV}={build!r}: valid values are {', '.join(BUILDS)}")
    return build


def _real_instruction_set() -> types.ModuleType | None:
    """Load proxsuite's ``instructionset`` extension without running the package's ``__init__``."""
    import importlib.machinery
    import importlib.util

    spec = importlib.util.find_spec("proxsuite")
    for folder in (spec.submodule_search_locations or []) if spec is not None else []:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = os.path.join(folder, "instructionset" + suffix)
            if os.path.exists(path):
                loader = importlib.machinery.ExtensionFileLoader(_INSTRUCTION_SET, path)
                module_spec = importlib.util.spec_from_file_location(_INSTRUCTION_SET, path, loader=loader)
                module = importlib.util.module_from_spec(module_spec)
                loader.exec_module(module)
                return module
    return None


def _import_proxsuite(build: str) -> types.ModuleType:
    """Import proxsuite with ``build`` (its package picks a build from ``instructionset``'s answers)."""
    if "proxsuite" in sys.modules or build == "auto":
        import proxsuite

        return proxsuite
    # proxsuite/__init__.py asks ``instructionset.has_AVX512F()`` then ``has_AVX2()`` and loads the first
    # build whose answer is true (the baseline when none is): a stand-in answers for the build wanted (never
    # beyond what the CPU has), for the duration of the import only
    real = _real_instruction_set() if build != "plain" else None
    stand_in = types.ModuleType(_INSTRUCTION_SET)
    stand_in.has_AVX512F = lambda: build == "avx512" and real is not None and real.has_AVX512F()  # type: ignore[attr-defined]
    stand_in.has_AVX2 = lambda: build == "avx2" and real is not None and real.has_AVX2()  # type: ignore[attr-defined]
    sys.modules[_INSTRUCTION_SET] = stand_in
    try:
        import proxsuite
    finally:
        if sys.modules.get(_INSTRUCTION_SET) is stand_in:
            del sys.modules[_INSTRUCTION_SET]
    return proxsuite


def loaded_build() -> str:
    """Return the build proxsuite loaded in this process: ``"plain"``, ``"avx2"`` or ``"avx512"``."""
    module = sys.modules.get("proxsuite")
    submodule = getattr(module, "_submodule", None) if module is not None else None
    name = getattr(submodule, "__name__", "") if submodule is not None else ""
    suffix = name.rsplit(".", 1)[-1]
    if suffix.startswith("proxsuite_pywrap_"):
        return suffix.removeprefix("proxsuite_pywrap_")
    return "plain" if suffix == "proxsuite_pywrap" else "unknown"


_already_imported = "proxsuite" in sys.modules
_requested = requested_build()
proxsuite = _import_proxsuite(_requested)
#: ``proxsuite.proxqp`` of the selected build
proxqp = proxsuite.proxqp
if _requested != "auto" and loaded_build() != _requested:
    _LOG.warning(
        "proxsuite's %s build is in use, not the %s one%s: runs may not be bit-reproducible",
        loaded_build(),
        _requested,
        " (proxsuite was imported before surena_sim)" if _already_imported else "",
    )
