"""The scorer's searches along a track give the same floats as searching every point."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from zenomission.sim.score import _farthest_m, _nearest_m


def _track(seed: int, size: int) -> np.ndarray:
    """A wandering track (m), 0.05-0.5 m a step, now and then a jump."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, rng.uniform(0.05, 0.5), (size, 2))
    steps[rng.random(size) < 0.002] *= 100.0
    return np.cumsum(steps, axis=0)


def _brute(pts: np.ndarray, track: np.ndarray) -> np.ndarray:
    tree = shapely.STRtree(shapely.points(track))
    return tree.query_nearest(shapely.points(pts), return_distance=True, all_matches=False)[1]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4000), st.integers(1, 300))
def test_the_nearest_point_of_a_track_is_found_in_the_stretches_kept(
    seed: int, size: int, count: int
) -> None:
    track = _track(seed, size)
    rng = np.random.default_rng(seed + 1)
    lo, hi = track.min(axis=0) - 5, track.max(axis=0) + 5
    pts = rng.uniform(lo, hi, (count, 2))
    assert np.array_equal(_nearest_m(pts, track), _brute(pts, track))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4000), st.integers(1, 300))
def test_the_farthest_point_of_a_track_is_found_from_its_representatives(
    seed: int, size: int, count: int
) -> None:
    track = _track(seed, size)
    rng = np.random.default_rng(seed + 2)
    lo, hi = track.min(axis=0), track.max(axis=0)
    to = rng.uniform(lo, hi, (count, 2))
    assert _farthest_m(to, track) == float(_brute(track, to).max())
