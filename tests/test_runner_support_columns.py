"""The trace's support columns (bounds, CP reference, CoP / CMP outside), row by row against the polygons.

``runner._fill_support_columns`` fills them per contiguous run of rows of one polygon (vectorised); here each
row is checked on its own with :meth:`SupportPolygon.distance_outside`, :meth:`bounds` and the centre,
including a recording whose polygon index is not in time order (the general path).
"""

import numpy as np
import pytest

from surena_sim import runner
from surena_sim.support import SupportPolygon

COLUMNS = ("support_xmin_m", "support_xmax_m", "support_ymin_m", "support_ymax_m", "cp_ref_x_m", "cp_ref_y_m")


def _polygons() -> list[SupportPolygon]:
    return [
        SupportPolygon(np.array([[0.02, -0.01]])),  # a point (the rock)
        SupportPolygon(np.array([[-0.1, 0.0], [0.1, 0.02]])),  # a segment (a line contact)
        SupportPolygon.rectangle(np.array([0.0, 0.0]), 0.25, 0.15),  # a sole
        SupportPolygon.rectangle(np.array([0.01, 0.005]), 0.2, 0.02),  # a beam strip
    ]


def _recording(index: np.ndarray, seed: int) -> runner.Recording:
    rng = np.random.default_rng(seed)
    n = len(index)
    table = np.full((n, len(runner.ALL_COLUMNS)), np.nan)
    table[:, runner._COP] = rng.uniform(-0.3, 0.3, (n, 2))
    table[:, runner._CMP] = rng.uniform(-0.3, 0.3, (n, 2))
    table[:, runner._CP] = rng.uniform(-0.3, 0.3, (n, 2))
    table[3, runner._COP] = np.nan  # no CoP (airborne): NaN distance
    return runner.Recording(table, _polygons(), index, np.zeros(3), 0.0)


@pytest.mark.parametrize(
    "index",
    [
        np.repeat([0, 1, 2, 3], [40, 1, 25, 34]),  # time order, as the loop records it
        np.repeat([0, 2, 3], [50, 30, 20]),  # a polygon with no rows
        np.array([2, 0, 3, 1] * 25),  # not in time order: the general path
    ],
)
def test_each_row_gets_its_own_polygons_figures(index) -> None:
    rec = _recording(np.asarray(index, dtype=np.int64), seed=len(index))
    runner._fill_support_columns(rec)
    tab, col = rec.table, runner._C
    for row, k in zip(tab, index, strict=True):
        poly = rec.supports[k]
        lo, hi = poly.bounds()
        centre = poly.center_in_world
        expected = [lo[0], hi[0], lo[1], hi[1], centre[0], centre[1]]
        assert [row[col[c]] for c in COLUMNS] == pytest.approx(expected, abs=1e-15)
        for name, cols in (("cop_outside_m", runner._COP), ("cmp_outside_m", runner._CMP)):
            point = row[cols]
            if np.isfinite(point).all():
                assert row[col[name]] == pytest.approx(poly.distance_outside(point), abs=1e-12)
            else:
                assert np.isnan(row[col[name]])
        assert row[col["cp_error_m"]] == pytest.approx(np.linalg.norm(row[runner._CP] - centre), abs=1e-15)
