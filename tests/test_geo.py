"""Frames: pyproj NED against the report's flat-earth formula, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zenomission.geo import (
    FLAT_ERROR_M,
    FLAT_RADIUS_M,
    FastFrame,
    LocalFrame,
    distance_m,
    geodetic2ned,
    ll2ne,
    ned2geodetic,
)


def test_ned_of_a_point_north_is_north() -> None:
    n, e, d = geodetic2ned(43.001, 10.0, 0.0, 43.0, 10.0)
    assert 110.0 < float(n) < 112.0
    assert abs(float(e)) < 1e-6
    assert float(d) > 0  # the ellipsoid curves below the tangent plane


def test_ned_matches_geodesic_distance() -> None:
    n, e, _ = geodetic2ned(43.7065, 10.4759, 0.0, 43.7061, 10.4752)
    assert math.hypot(float(n), float(e)) == pytest.approx(
        distance_m((43.7061, 10.4752), (43.7065, 10.4759)), abs=1e-3
    )


def test_flat_earth_ll2ne_error_at_1km_lake_latitude() -> None:
    """The docstring's figure: the report's ll2ne is off by about 9 cm at 1 km here."""
    origin = (43.706144064520120, 10.476042510093047)
    worst = 0.0
    for bearing in range(0, 360, 15):
        n0 = 1000 * math.cos(math.radians(bearing))
        e0 = 1000 * math.sin(math.radians(bearing))
        lat, lon, _ = ned2geodetic(n0, e0, 0.0, *origin)
        n, e = ll2ne(origin, (float(lat), float(lon)))
        worst = max(worst, math.hypot(n - n0, e - e0))
    assert 0.05 < worst < 0.10


@given(st.floats(-80, 80), st.floats(-180, 180))
@settings(max_examples=60, deadline=None)
def test_flat_earth_error_grows_with_latitude(lat0: float, lon0: float) -> None:
    lat, lon, _ = ned2geodetic(700.0, 700.0, 0.0, lat0, lon0)
    n, e = ll2ne((lat0, lon0), (float(lat), float(lon)))
    # ll2ne has no wrap-around: skip points across the antimeridian, which it cannot do.
    if abs(float(lon) - lon0) > 180:
        return
    # ~1 km away: under 1 cm at the equator, ~9 cm at 44 deg, ~0.5 m at 80 deg.
    assert math.hypot(n - 700.0, e - 700.0) < 0.01 + 0.6 * (abs(lat0) / 80) ** 2


@given(
    st.floats(-80, 80),
    st.floats(-180, 180),
    st.floats(0, math.pi / 2, exclude_max=True),
    st.floats(-600, 600),
    st.floats(-600, 600),
)
@settings(max_examples=100, deadline=None)
def test_local_round_trip_under_1mm(
    lat0: float, lon0: float, alpha: float, n: float, e: float
) -> None:
    frame = LocalFrame((lat0, lon0), alpha, (-50.0, 20.0))
    lat, lon, _ = ned2geodetic(n, e, 0.0, lat0, lon0)
    a, b = frame.geodetic2local(lat, lon)
    lat2, lon2 = frame.local2geodetic(a, b)
    assert distance_m((float(lat), float(lon)), (float(lat2), float(lon2))) < 1e-3
    n2, e2 = frame.local2ned(a, b)
    assert np.allclose([n2, e2], [n, e], atol=1e-4)


@given(
    st.floats(-80, 80),
    st.floats(-180, 180),
    st.floats(0, FLAT_RADIUS_M),
    st.floats(-math.pi, math.pi),
)
@settings(max_examples=100, deadline=None)
def test_the_loops_flat_frame_is_within_its_error_of_pyproj(
    lat0: float, lon0: float, r: float, bearing: float
) -> None:
    fast = FastFrame(LocalFrame((lat0, lon0), 0.3, (0.0, 0.0)))
    n, e = r * math.cos(bearing), r * math.sin(bearing)
    exact = fast.ned2ll(n, e)
    flat = fast.ned2ll_flat(n, e)
    assert -180.0 <= flat[1] < 180.0
    assert distance_m(exact, flat) < FLAT_ERROR_M


def test_the_loops_flat_frame_error_at_1km_on_the_lake() -> None:
    fast = FastFrame(LocalFrame((43.706, 10.4755), 0.0, (0.0, 0.0)))
    worst = max(
        distance_m(
            fast.ned2ll(1000 * math.cos(a), 1000 * math.sin(a)),
            fast.ned2ll_flat(1000 * math.cos(a), 1000 * math.sin(a)),
        )
        for a in np.linspace(-math.pi, math.pi, 73)
    )
    assert 1e-6 < worst < 5e-5  # 0.013 mm: the third-order terms, r^3 / R^2


@given(
    st.floats(-80, 80),
    st.floats(-180, 180),
    st.floats(-math.pi, math.pi),
    st.integers(0, 2**32 - 1),
)
@settings(max_examples=60, deadline=None)
def test_a_few_points_converted_one_by_one_are_the_floats_of_the_array_path(
    lat0: float, lon0: float, alpha: float, seed: int
) -> None:
    """Up to POINTWISE_MAX points go through pyproj's scalar path: bit for bit what the
    array functions give (the planner's waypoints must not depend on how many it sends)."""
    from zenomission.geo import POINTWISE_MAX

    rng = np.random.default_rng(seed)
    frame = LocalFrame((lat0, lon0), alpha, tuple(rng.uniform(-500, 500, 2).tolist()))
    n = POINTWISE_MAX * 3  # more than POINTWISE_MAX: the array path
    a, b = rng.uniform(-2000, 2000, n), rng.uniform(-2000, 2000, n)
    a[:2] = 0.0
    lat, lon = frame.local2geodetic(a, b)
    back_a, back_b = frame.geodetic2local(lat, lon)
    for k in range(0, n, POINTWISE_MAX):
        few = slice(k, k + POINTWISE_MAX)
        got_lat, got_lon = frame.local2geodetic(a[few], b[few])
        assert got_lat.tobytes() == lat[few].tobytes() and got_lon.tobytes() == lon[few].tobytes()
        got_a, got_b = frame.geodetic2local(lat[few], lon[few])
        assert got_a.tobytes() == back_a[few].tobytes() and got_b.tobytes() == back_b[few].tobytes()
    one_lat, one_lon = frame.local2geodetic(float(a[3]), float(b[3]))
    assert np.shape(one_lat) == () and (float(one_lat), float(one_lon)) == (lat[3], lon[3])
