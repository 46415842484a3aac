"""SupportPolygon geometry against closed-form cases."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surena_sim.support import SupportPolygon, convex_hull


def test_rectangle_center_bounds_and_margins():
    poly = SupportPolygon.rectangle(np.array([0.1, -0.2]), 0.25, 0.15)
    np.testing.assert_allclose(poly.center_in_world, [0.1, -0.2], atol=1e-12)
    lo, hi = poly.bounds()
    np.testing.assert_allclose(lo, [-0.025, -0.275])
    np.testing.assert_allclose(hi, [0.225, -0.125])
    assert poly.kind == "area"
    assert poly.margin_along([1.0, 0.0]) == pytest.approx(0.125)
    assert poly.margin_along([0.0, -1.0]) == pytest.approx(0.075)
    # diagonal: support function of the corner
    d = np.array([1.0, 1.0]) / np.sqrt(2.0)
    assert poly.margin_along(d) == pytest.approx((0.125 + 0.075) / np.sqrt(2.0))


def test_distance_outside_rectangle():
    poly = SupportPolygon.rectangle(np.zeros(2), 0.2, 0.1)
    assert poly.distance_outside([0.05, 0.02]) == 0.0
    assert poly.contains([0.1, 0.05])
    assert poly.distance_outside([0.3, 0.0]) == pytest.approx(0.2)
    assert poly.distance_outside([0.13, 0.09]) == pytest.approx(np.hypot(0.03, 0.04))
    np.testing.assert_allclose(poly.closest_point([0.3, 0.0]), [0.1, 0.0])


def test_point_and_line_contacts():
    point = SupportPolygon.from_points(np.array([[0.02, 0.03]]))
    assert point.kind == "point"
    assert point.distance_outside([0.05, 0.07]) == pytest.approx(0.05)
    np.testing.assert_allclose(point.center_in_world, [0.02, 0.03])
    line = SupportPolygon.from_points(np.array([[-0.1, 0.0], [0.0, 0.0], [0.1, 0.0]]))
    assert line.kind == "line"
    assert len(line.vertices_in_world) == 2
    assert line.distance_outside([0.05, 0.01]) == pytest.approx(0.01)
    assert line.distance_outside([0.2, 0.0]) == pytest.approx(0.1)
    assert line.margin_along([1.0, 0.0]) == pytest.approx(0.1)
    assert line.margin_along([0.0, 1.0]) == pytest.approx(0.0)
    A, b = line.halfspaces()
    assert np.all(A @ np.array([0.05, 0.0]) <= b + 1e-12)
    assert not np.all(A @ np.array([0.05, 0.01]) <= b + 1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=30))
def test_hull_contains_its_points_and_is_convex(points):
    pts = np.array(points)
    hull = convex_hull(pts)
    poly = SupportPolygon(hull)
    for p in pts:
        # extents below _DEGENERATE_M (1 um) collapse to a segment or a point by design
        assert poly.distance_outside(p) <= 1e-6
    if len(hull) >= 3:
        edges = np.roll(hull, -1, axis=0) - hull
        cross = (
            edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        )
        assert np.all(cross > 0)  # counter-clockwise and strictly convex


def test_polygon_centroid_of_triangle():
    tri = SupportPolygon.from_points(np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]]))
    np.testing.assert_allclose(tri.center_in_world, [1.0, 1.0])
