"""WorkArea: canonical order, the Local frame's non-negative coordinates, containment."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from strategies import convex_quads
from zenomission.area import WorkArea, canonical_order, turn_sines
from zenomission.geo import distance_m

LAKE = (
    (43.706144064520120, 10.476042510093047),
    (43.706683743126035, 10.475253099163552),
    (43.706108194470780, 10.474939590251552),
    (43.705697317829156, 10.475719979341854),
)


def test_lake_is_already_canonical() -> None:
    assert canonical_order(LAKE) == (0, 1, 2, 3)


def test_any_permutation_of_the_lake_gives_the_same_canonical_vertices() -> None:
    import itertools

    for perm in itertools.permutations(range(4)):
        typed = tuple(LAKE[i] for i in perm)
        assert WorkArea.from_vertices(typed).vertices_ll_deg == LAKE


def test_lake_grid_and_figures() -> None:
    area = WorkArea.from_vertices(LAKE)
    assert area.grid_shape == (67, 95)
    assert 4900 < area.area_m2 < 5000
    assert abs(sum(area.side_lengths_m) - area.perimeter_m) < 1e-6


@given(convex_quads())
@settings(max_examples=150, deadline=None)
def test_canonical_order_is_ccw_from_the_easternmost(quad: tuple[tuple[float, float], ...]) -> None:
    area = WorkArea.from_vertices(quad)
    ned = np.array([area.frame.local2ned(*p) for p in area.vertices_local_m])
    assert np.all(turn_sines(ned) > 0), "canonical order must be counter-clockwise"
    assert int(np.argmax(ned[:, 1])) == 0, "WP0 must be the easternmost"


@given(convex_quads(), st.lists(st.floats(0, 1), min_size=4, max_size=4))
@settings(max_examples=150, deadline=None)
def test_every_point_of_the_area_has_non_negative_local_coordinates(
    quad: tuple[tuple[float, float], ...], weights: list[float]
) -> None:
    area = WorkArea.from_vertices(quad)
    v = area.vertices_local_m
    assert np.all(v >= 0)
    w = np.asarray(weights) + 1e-9
    inside = (w[:, None] * v).sum(axis=0) / w.sum()
    lat, lon = area.to_geodetic(inside)
    back = area.to_local((lat, lon))
    assert np.all(back >= 0)
    assert distance_m((lat, lon), area.to_geodetic(back)) < 1e-3
    rows, cols = area.grid_shape
    r, c = area.cell_of(*back)
    assert 0 <= r < rows and 0 <= c < cols


@given(convex_quads())
@settings(max_examples=80, deadline=None)
def test_vertices_round_trip_under_1mm(quad: tuple[tuple[float, float], ...]) -> None:
    area = WorkArea.from_vertices(quad)
    for ll, local in zip(area.vertices_ll_deg, area.vertices_local_m, strict=True):
        assert distance_m(ll, area.to_geodetic(local)) < 1e-3


def test_contains_and_signed_distance() -> None:
    area = WorkArea.from_vertices(LAKE)
    centre = area.vertices_local_m.mean(axis=0)
    assert area.contains_local(*centre)
    assert area.distance_to_border_m(*centre) > 10
    assert not area.contains_local(-5.0, -5.0)
    assert area.distance_to_border_m(-5.0, -5.0) < 0


def test_path_coverage_of_a_path_that_runs_back_along_itself() -> None:
    """The small test area's sweeps flown every 4th line first: on the way back the path
    runs along its own turns, and GEOS draws some of those paths' buffers as
    self-intersecting polygons (the bench's intersection with the area then raised a
    TopologyException). The share comes from the union of the segments' buffers: the
    same region, within what drawing arcs with 4 segments a quarter circle costs."""
    import shapely

    from conftest import DATA
    from zenomission.params import load_params
    from zenomission.patterns import transects

    params = load_params(DATA / "small" / "small.yaml").params
    assert params is not None
    area, r = params.area, params.radius_m
    sides = tuple(transects.side_headings_rad(params))
    checked = 0
    for variants in transects._sweeps(area.inner(0.5), 2 * r, sides, 4):
        for sweep in variants:
            if shapely.LineString(sweep.pts).buffer(r, quad_segs=4).is_valid:
                continue
            checked += 1
            pts = sweep.pts
            segments = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
            fine = shapely.union_all(shapely.buffer(segments, r, quad_segs=64))
            expected = fine.intersection(area.polygon).area / area.area_m2
            assert abs(area.path_coverage(pts, r, quad_segs=4) - expected) < 0.005
    assert checked > 0  # the case this test is about is still there


@given(
    st.floats(-80, 80),
    st.floats(-180, 179.99),
    st.floats(0.0002, 0.008),
    st.floats(0.0002, 0.008),
    st.permutations(range(4)),
)
@settings(max_examples=150, deadline=None)
def test_a_rectangle_drawn_along_meridians_has_one_canonical_order(
    lat0: float, lon0: float, dlat: float, dlon: float, perm: list[int]
) -> None:
    """Two vertices on one meridian are equally far east: whichever is typed first, the
    canonical vertices are the same, and canonical vertices are canonical (``init``
    wrote a rectangle drawn in QGIS that ``validate`` then refused)."""
    corners = ((lat0, lon0), (lat0, lon0 + dlon), (lat0 + dlat, lon0 + dlon), (lat0 + dlat, lon0))
    typed = tuple(corners[i] for i in perm)
    canonical = WorkArea.from_vertices(typed).vertices_ll_deg
    assert canonical == WorkArea.from_vertices(corners).vertices_ll_deg
    assert canonical_order(canonical) == (0, 1, 2, 3)


@given(
    convex_quads(),
    st.floats(0.0, 30.0),
    st.lists(st.tuples(st.floats(-0.3, 1.3), st.floats(-0.3, 1.3)), min_size=1, max_size=20),
)
@settings(max_examples=150, deadline=None)
def test_inner_edges_give_the_distance_geos_gives(
    quad: tuple[tuple[float, float], ...],
    clearance_m: float,
    where: list[tuple[float, float]],
) -> None:
    """The depth from the inner area's sides is GEOS's distance to its border inside (to
    1e-9 m), and negative outside: what lets the guard skip GEOS for points well inside."""
    from shapely.geometry import Point

    from zenomission.estimate import depth_inside_m as depth_m

    area = WorkArea.from_vertices(quad)
    zone = area.inner(clearance_m)
    edges = area.inner_edges(clearance_m)
    if zone.is_empty:
        assert edges == ()
        return
    assert len(edges) >= 3
    lo, hi = area.vertices_local_m.min(axis=0), area.vertices_local_m.max(axis=0)
    for fa, fb in where:
        a, b = lo + (hi - lo) * np.array([fa, fb])
        depth = depth_m(edges, float(a), float(b))
        p = Point(a, b)
        if zone.covers(p):
            assert abs(depth - zone.exterior.distance(p)) < 1e-9
        else:
            assert depth < 1e-9


@given(convex_quads(), st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), max_size=12))
@settings(max_examples=60, deadline=None)
def test_to_local_many_is_to_local_one_by_one(
    quad: tuple[tuple[float, float], ...], where: list[tuple[float, float]]
) -> None:
    """Converted together, remembered or not, the same floats as one at a time."""
    area = WorkArea.from_vertices(quad)
    lo, hi = area.vertices_local_m.min(axis=0), area.vertices_local_m.max(axis=0)
    lls = [area.to_geodetic(lo + (hi - lo) * np.array(f)) for f in where]
    fresh = WorkArea.from_vertices(quad)
    single = [tuple(fresh.to_local(ll).tolist()) for ll in lls]
    assert area.to_local_many(lls[: len(lls) // 2]) == single[: len(lls) // 2]
    assert area.to_local_many(lls) == single  # half of them remembered by now
    assert area.to_local_many([]) == []


def test_to_local_many_keeps_every_point_asked_for_when_its_memory_is_full() -> None:
    """A memory about to overflow is emptied: the points asked for that it held before
    must be converted again with the new ones (they were lost, a KeyError)."""
    from zenomission.area import _LOCAL_OF_SIZE

    area = WorkArea.from_vertices(LAKE)
    lo, hi = area.vertices_local_m.min(axis=0), area.vertices_local_m.max(axis=0)
    old, new = (area.to_geodetic(lo + (hi - lo) * np.array(f)) for f in ((0.3, 0.4), (0.6, 0.5)))
    want = [tuple(WorkArea.from_vertices(LAKE).to_local(ll).tolist()) for ll in (old, new)]
    area.to_local_many([old])
    for k in range(_LOCAL_OF_SIZE - 1):  # full up to the last entry
        area._local_of[(-1.0, float(k))] = (0.0, 0.0)
    assert area.to_local_many([old, new]) == want
    assert len(area._local_of) == 2
