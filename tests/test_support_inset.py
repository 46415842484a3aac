"""The safety inset of a support footprint (controllers' ``support_margin``) against closed-form cases."""

import numpy as np
import pytest

from surena_sim.support import SupportInset, SupportPolygon, convex_hull


def test_sole_loses_the_margin_on_every_side():
    sole = SupportPolygon.rectangle(np.array([0.3, -0.1]), 0.25, 0.15)
    lo, hi = sole.inset(0.01).bounds()
    np.testing.assert_allclose(lo, [0.3 - 0.115, -0.1 - 0.065], atol=1e-12)
    np.testing.assert_allclose(hi, [0.3 + 0.115, -0.1 + 0.065], atol=1e-12)


def test_thin_strip_keeps_its_middle_half_across():
    strip = SupportPolygon.rectangle(np.array([0.0, 0.2]), 0.25, 0.02)
    lo, hi = strip.inset(0.01, max_fraction=0.5).bounds()
    np.testing.assert_allclose(lo, [-0.115, 0.195], atol=1e-12)
    np.testing.assert_allclose(hi, [0.115, 0.205], atol=1e-12)


def test_the_controllers_view_keeps_six_tenths_of_a_thin_strip_across():
    # the controllers' default: the inset takes at most 0.4 of an edge's distance from the centre
    strip = SupportPolygon.rectangle(np.array([0.0, 0.2]), 0.25, 0.02)
    lo, hi = SupportInset(0.01)(strip).bounds()
    np.testing.assert_allclose(lo, [-0.115, 0.194], atol=1e-12)
    np.testing.assert_allclose(hi, [0.115, 0.206], atol=1e-12)
    lo, hi = SupportInset(0.01, max_fraction=0.5)(strip).bounds()
    np.testing.assert_allclose([lo[1], hi[1]], [0.195, 0.205], atol=1e-12)
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError, match="support_margin_fraction"):
            SupportInset(0.01, max_fraction=bad)


def test_point_line_and_zero_margin():
    point = SupportPolygon.from_points(np.array([[0.1, 0.2]]))
    assert point.inset(0.05) is point
    line = SupportPolygon.from_points(np.array([[0.0, 0.0], [0.2, 0.0]]))
    np.testing.assert_allclose(np.sort(line.inset(0.01).vertices_in_world[:, 0]), [0.01, 0.19], atol=1e-12)
    ends = np.sort(line.inset(0.5, max_fraction=0.5).vertices_in_world[:, 0])
    np.testing.assert_allclose(ends, [0.05, 0.15], atol=1e-12)
    sole = SupportPolygon.rectangle(np.zeros(2), 0.25, 0.15)
    assert sole.inset(0.0) is sole
    with pytest.raises(ValueError):
        sole.inset(-0.01)


def test_random_convex_polygons_move_each_edge_by_its_share():
    rng = np.random.default_rng(3)
    for _ in range(30):
        poly = SupportPolygon(convex_hull(rng.uniform(-0.2, 0.2, (12, 2))))
        margin = rng.uniform(0.0, 0.05)
        inner = poly.inset(margin, max_fraction=0.5)
        A, b = poly.halfspaces()
        c = poly.center_in_world
        # inside the original, and each original edge moved in by min(margin, half its distance from c)
        assert np.all(inner.vertices_in_world @ A.T <= b + 1e-12)
        shift = np.minimum(margin, 0.5 * (b - A @ c))
        support_values = (inner.vertices_in_world @ A.T).max(axis=0)
        assert np.all(support_values <= b - shift + 1e-9)
        assert np.isclose(support_values, b - shift, atol=1e-9).sum() >= 3


def test_the_controllers_view_is_cached_on_the_footprint_object():
    view = SupportInset(0.01)
    sole = SupportPolygon.rectangle(np.zeros(2), 0.25, 0.15)
    first = view(sole)
    assert view(sole) is first
    other = SupportPolygon.rectangle(np.ones(2), 0.25, 0.15)
    assert view(other) is not first
    with pytest.raises(ValueError):
        SupportInset(-1.0)


@pytest.mark.parametrize("margin", [-0.01, float("nan")])
def test_every_controller_rejects_a_bad_margin_as_the_inset_does(margin):
    from surena_controllers.ankle_cp import AnkleCpParams
    from surena_controllers.cp_cmp import CpCmpParams
    from surena_controllers.cp_mpc.controller import CpMpcParams

    for params in (AnkleCpParams, CpCmpParams, CpMpcParams, SupportInset):
        with pytest.raises(ValueError, match="support_margin must be >= 0"):
            params(margin) if params is SupportInset else params(support_margin=margin)
    with pytest.raises(ValueError, match="support_margin_fraction"):
        CpMpcParams(support_margin_fraction=1.0)
