"""The numpy segment-distance reference: analytic cases and seeded random properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from lwl2_ros.core.collision.segment_distance import capsule_signed_distance, closest_points, closest_points_batch

P = np.array


@pytest.mark.parametrize(
    "seg1, seg2, expected",
    [
        (([0, 0, 0], [1, 0, 0]), ([0, 1, 0], [1, 1, 0]), 1.0),  # parallel, overlapping in x
        (([0, 0, 0], [1, 0, 0]), ([2, 1, 0], [3, 1, 0]), np.sqrt(2)),  # parallel, disjoint: end points
        (([-1, 0, 0], [1, 0, 0]), ([0, -1, 0.5], [0, 1, 0.5]), 0.5),  # crossing at right angles
        (([-1, 0, 0], [1, 0, 0]), ([0, -1, 0], [0, 1, 0]), 0.0),  # intersecting
        (([0, 0, 0], [0, 0, 0]), ([3, 4, 0], [3, 4, 0]), 5.0),  # two points
        (([0, 0, 0], [0, 0, 0]), ([-1, 2, 0], [1, 2, 0]), 2.0),  # point to segment interior
        (([0, 0, 0], [1, 0, 0]), ([2, 0, 0], [2, 0, 0]), 1.0),  # segment to point beyond its end
        (([0, 0, 0], [1, 0, 0]), ([1.5, 0, 0], [3, 0, 0]), 0.5),  # collinear, end to end
        (([0, 0, 0], [1, 1, 1]), ([0, 0, 0], [-1, 2, 0]), 0.0),  # shared end point
    ],
)
def test_analytic_cases(seg1, seg2, expected):
    d, s, t = closest_points(P(seg1[0], float), P(seg1[1], float), P(seg2[0], float), P(seg2[1], float))
    assert d == pytest.approx(expected, abs=1e-12)
    assert 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0
    batch, _, _ = closest_points_batch(*(P([v], float) for v in (*seg1, *seg2)))
    assert batch[0] == pytest.approx(expected, abs=1e-12)


def test_signed_distance_negative_when_penetrating():
    seg1, seg2 = P([[0, 0, 0], [1, 0, 0]], float), P([[0, 0.1, 0], [1, 0.1, 0]], float)
    assert capsule_signed_distance(seg1, 0.08, seg2, 0.07) == pytest.approx(-0.05)
    assert capsule_signed_distance(seg1, 0.04, seg2, 0.05) == pytest.approx(0.01)


coord = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord, coord).map(np.array)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(point, point, point, point)
def test_symmetry_and_minimality(p1, q1, p2, q2):
    d12, s, t = closest_points(p1, q1, p2, q2)
    d21, _, _ = closest_points(p2, q2, p1, q1)
    assert d12 == pytest.approx(d21, abs=1e-9)
    # the distance is the minimum over both segments: no sampled pair of points is closer
    grid = np.linspace(0, 1, 21)
    a = p1 + grid[:, None] * (q1 - p1)
    b = p2 + grid[:, None] * (q2 - p2)
    sampled = np.linalg.norm(a[:, None] - b[None], axis=2).min()
    assert d12 <= sampled + 1e-9
    # and it is attained by the returned parameters
    attained = np.linalg.norm(p1 + s * (q1 - p1) - p2 - t * (q2 - p2))
    assert attained == pytest.approx(d12, abs=1e-12)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(point, point, point, point, st.integers(0, 2**31 - 1))
def test_rigid_motion_invariance(p1, q1, p2, q2, seed):
    rot = Rotation.random(random_state=seed).as_matrix()
    shift = np.random.default_rng(seed).uniform(-5, 5, 3)
    moved = [rot @ v + shift for v in (p1, q1, p2, q2)]
    assert closest_points(*moved)[0] == pytest.approx(closest_points(p1, q1, p2, q2)[0], abs=1e-9)


def test_batch_matches_scalar(rng):
    pts = rng.uniform(-1, 1, size=(4, 500, 3))
    pts[1, :50] = pts[0, :50]  # degenerate first segments
    pts[3, 50:100] = pts[2, 50:100]  # degenerate second segments
    pts[3, 100:150] = pts[2, 100:150] + (pts[1, 100:150] - pts[0, 100:150])  # parallel
    batch, s, t = closest_points_batch(*pts)
    scalar = np.array([closest_points(*pts[:, k])[0] for k in range(500)])
    np.testing.assert_allclose(batch, scalar, atol=1e-12)
    assert np.all((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1))
