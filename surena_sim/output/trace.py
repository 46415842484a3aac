"""``trace.csv``: one row per control tick, fixed columns, fixed float formatting.

Identical runs give byte-identical files: every value is written with ``%.9g`` (NaN as ``nan``), and no
wall-clock timing is written (solve times live in ``summary.json`` and ``Result.trace``).
Columns carry their unit as a suffix (``_m``, ``_mps``, ``_N``, ``_Nm``, ``_rad``, ``_us``, ``_s``).
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from surena_sim.output.atomic import atomic_write_text

COLUMNS: tuple[str, ...] = (
    "time_s",
    "com_x_m", "com_y_m", "com_z_m",
    "com_vx_mps", "com_vy_mps", "com_vz_mps",
    "cp_x_m", "cp_y_m",
    "cp_ref_x_m", "cp_ref_y_m",
    "cop_x_m", "cop_y_m",
    "cmp_x_m", "cmp_y_m",
    "cop_cmd_x_m", "cop_cmd_y_m",
    "cmp_cmd_x_m", "cmp_cmd_y_m",
    "torque_cmd_x_Nm", "torque_cmd_y_Nm",
    "torque_x_Nm", "torque_y_Nm",
    "push_x_N", "push_y_N", "push_z_N",
    "support_xmin_m", "support_xmax_m", "support_ymin_m", "support_ymax_m",
    "hip_pitch_left_rad", "hip_pitch_right_rad",
    "torso_tilt_rad",
    "flywheel_angle_x_rad", "flywheel_angle_y_rad",
    "grf_z_N",
    "foot_slip_m", "foot_tilt_rad",
    "cp_error_m", "cop_outside_m", "cmp_outside_m",
    "wbc_fallback",
)  # fmt: skip
"""Column order of ``trace.csv`` (and keys of ``Result.trace``)."""

FLOAT_FORMAT = "%.9g"


def format_trace_csv(columns: Mapping[str, np.ndarray]) -> str:
    """CSV text of the trace: a header line, then one line per row; columns in ``COLUMNS`` order first."""
    names = [c for c in COLUMNS if c in columns] + [c for c in columns if c not in COLUMNS]
    if not names:
        return "\n"
    table = np.column_stack([np.asarray(columns[c], dtype=float) for c in names])
    buffer = io.StringIO()
    buffer.write(",".join(names) + "\n")
    if table.size:
        np.savetxt(buffer, table, fmt=FLOAT_FORMAT, delimiter=",")
    return buffer.getvalue()


def write_trace_csv(path: str | Path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write ``trace.csv`` atomically; returns its path."""
    return atomic_write_text(path, format_trace_csv(columns))


def read_trace_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a ``trace.csv`` back: column name -> values, shape ``(n,)``."""
    text = Path(path).read_text(encoding="utf-8")
    header, _, body = text.partition("\n")
    names = header.strip().split(",")
    if not body.strip():
        return {name: np.zeros(0) for name in names}
    data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    return {name: data[:, i].copy() for i, name in enumerate(names)}
