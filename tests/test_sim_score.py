"""The scorer's searches give the same floats as searching everything: along a track,
and the true contour of a drifting field drawn only round the points inside it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from zenomission.params import load_params
from zenomission.planning.trackers import make_tracker
from zenomission.record import RunResult
from zenomission.sim import score
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import _farthest_m, _nearest_m, true_contours

DATA = Path(__file__).parent / "data" / "small"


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


@pytest.fixture(scope="module")
def drifting(tmp_path_factory: pytest.TempPathFactory) -> RunResult:
    """A few seconds of the small area with the templates' drift: a run whose field moves."""
    scen = tmp_path_factory.mktemp("drift") / "drift.yaml"
    scen.write_text((DATA / "round.yaml").read_text() + "drift: [-0.01, 0.02]\n")
    params = load_params(DATA / "small.yaml").params
    assert params is not None
    return simulate(params, require_scenario(scen)[0], make_tracker("robust"), max_time_s=20.0)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.0, 200.0),
    st.sampled_from([0.05, 0.5, 5.0]),
    st.integers(1, 400),
)
def test_the_deepest_point_in_a_drifting_patch_is_measured_as_over_the_whole_area(
    drifting: RunResult, seed: int, t_s: float, margin_m: float, count: int
) -> None:
    """The contour drawn round the points first gives the whole area's figure, to the
    bit, whether or not the margin holds the nearest contour (then the whole area's)."""
    level = 100.0 * drifting.params.soglia
    whole = true_contours(drifting, level, t_s)
    assert whole
    region = shapely.Polygon(max(whole, key=len))
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = region.bounds
    # A stretch of track inside: points round one point of the patch.
    centre = rng.uniform((x0, y0), (x1, y1))
    pts = centre + rng.normal(0.0, rng.choice([0.1, 0.5, 3.0]), (count, 2))
    pts = pts[shapely.contains_xy(region, pts[:, 0], pts[:, 1])]
    if not len(pts):
        return
    expect = _farthest_m(np.concatenate(whole), pts)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(score, "WINDOW_MARGIN_M", margin_m)
        assert score._deepest_at(drifting, level, t_s, pts) == expect


def test_one_lawnmower_for_missions_told_another_lag_and_current() -> None:
    """The bench tells each mission's planner its scenario's lag and current: the lawnmower
    compared with does not depend on them, so it is remembered across them, and what is
    remembered is what working it out afresh for those parameters gives."""
    import dataclasses

    params = load_params(str(DATA / "small.yaml")).params
    assert params is not None
    start = params.recovery_ll_deg
    told = [
        dataclasses.replace(params, sensor_lag_s=lag, max_current_mps=current)
        for lag, current in ((0.0, 0.0), (2.0, 0.0), (0.0, 0.15), (1.5, 0.1))
    ]
    score.lawnmower_estimate_s.cache_clear()
    got = [score.lawnmower_estimate_s(score._lawnmower_key(p), start) for p in told]
    info = score.lawnmower_estimate_s.cache_info()
    assert (info.misses, info.hits) == (1, 3)
    fresh = [score.lawnmower_estimate_s.__wrapped__(p, start) for p in told]
    assert got == fresh and got[0] is not None and got[0] > 0
    # The navigation uncertainty changes the lawnmower (its lines keep further in): not
    # remembered across.
    wider = dataclasses.replace(params, nav_uncertainty_m=params.nav_uncertainty_m + 3.0)
    assert score.lawnmower_estimate_s(score._lawnmower_key(wider), start) != got[0]
