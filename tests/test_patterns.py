"""Patterns: the seed's exact sequences, containment, leg limits, transects and backup."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from strategies import convex_quads
from zenomission.area import WorkArea
from zenomission.errors import PlanningError
from zenomission.params import Params
from zenomission.patterns import plan_exploration
from zenomission.patterns.backup import backup, patch_from_circle
from zenomission.patterns.clessidra import SEQUENCES
from zenomission.patterns.common import mission_local_path

#: The digest's table (Listing 2.7), written out independently of the code.
DIGEST = {
    0: "V0 V2 V3 V1 M01 M12 M23 M30 V0",
    1: "V1 V3 V2 V0 M01 M12 M23 M30 V0",
    2: "V2 V0 V1 V3 M23 M30 M01 M12 V0",
    3: "V3 V1 V0 V2 M23 M30 M01 M12 V0",
}


def params_for(quad: tuple[tuple[float, float], ...], clearance: float = 1.0) -> Params:
    area = WorkArea.from_vertices(quad)
    v0, v1, v2, v3 = area.vertices_ll_deg
    v = (v0, v1, v2, v3)
    return Params(
        source="<test>",
        olocal_ned_m=(0, 0, 0),
        cell_m=(1, 1),
        radius_m=3,
        window_cells=7,
        frequency_hz=10,
        std_perc=0.0026,
        soglia=0.6,
        soglia_avvicinamento=0.4,
        vertices_ll_deg=v,
        vertices_as_typed=v,
        recovery_ll_deg=v[0],
        border_clearance_m=clearance,
    )


@pytest.mark.parametrize("k", range(4))
def test_clessidra_sequence_from_each_vertex(lake: Params, k: int) -> None:
    start = lake.vertices_ll_deg[k]
    mission = plan_exploration("clessidra-rombo", lake, start)
    assert " ".join(w.name for w in mission.waypoints) == DIGEST[k]
    assert SEQUENCES[k] == tuple(DIGEST[k].split())
    assert len(mission.waypoints) == 9
    assert mission.home_ll_deg == start
    # Vertices keep the file's digits; midpoints are the Local midpoints.
    v = lake.vertices_ll_deg
    for w in mission.waypoints:
        if w.name.startswith("V"):
            assert w.ll == v[int(w.name[1])]
        else:
            i, j = int(w.name[1]), int(w.name[2])
            mid = lake.area.midpoint_local_m(i, j)
            assert np.allclose(lake.area.to_local(w.ll), mid, atol=1e-6)


def test_clessidra_starts_at_the_vertex_nearest_the_launch(lake: Params) -> None:
    near_v3 = (43.70560, 10.47575)
    assert plan_exploration("clessidra-rombo", lake, near_v3).waypoints[0].name == "V3"


def _inside(params: Params, mission_path: np.ndarray, tol: float = 1e-3) -> bool:
    return all(params.area.polygon.distance(Point(p)) <= tol for p in mission_path)


@given(convex_quads(), st.integers(0, 3))
@settings(max_examples=60, deadline=None)
def test_clessidra_waypoints_inside_and_legs_under_1km(quad, k) -> None:  # type: ignore[no-untyped-def]
    params = params_for(quad)
    mission = plan_exploration("clessidra-rombo", params, params.vertices_ll_deg[k])
    path = mission_local_path(mission, params)
    assert _inside(params, path)
    assert max(mission.leg_lengths_m()) <= 1000.0


@given(convex_quads(), st.floats(2.0, 30.0))
@settings(max_examples=40, deadline=None)
def test_transects_inside_the_clearance_and_end_at_recovery(quad, spacing) -> None:  # type: ignore[no-untyped-def]
    params = params_for(quad)
    if params.area.inner(params.border_clearance_m).is_empty:
        return
    mission = plan_exploration("transects", params, params.vertices_ll_deg[2], spacing_m=spacing)
    path = mission_local_path(mission, params)
    inner = params.area.inner(params.border_clearance_m).buffer(1e-3)
    assert all(inner.covers(Point(p)) for p in path[:-1])
    assert mission.waypoints[-1].ll == params.recovery_ll_deg
    assert _inside(params, path)
    assert max(mission.leg_lengths_m()) <= 1000.0


def _lines_one_heading(region: Polygon, heading_rad: float, spacing_m: float) -> list[np.ndarray]:
    """sweep_lines as it was written before the headings were cut out in one call: the
    reference the batch must equal to the bit."""
    d = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    nrm = np.array([-d[1], d[0]])
    pts = np.asarray(region.exterior.coords)
    off, along = pts @ nrm, pts @ d
    lo, hi = float(off.min()), float(off.max())
    count = max(1, math.ceil((hi - lo) / spacing_m - 1e-9))
    first = lo + ((hi - lo) - (count - 1) * spacing_m) / 2
    reach = float(along.max() - along.min()) + 10.0
    base = float(along.min()) - 5.0
    o = first + spacing_m * np.arange(count)
    ends = np.stack([nrm * o[:, None] + d * base, nrm * o[:, None] + d * (base + reach)], axis=1)
    lines = []
    for seg in shapely.intersection(shapely.linestrings(ends), region):
        if seg.is_empty or seg.length < 1e-6:
            continue
        geom = seg if seg.geom_type == "LineString" else max(seg.geoms, key=lambda g: g.length)
        coords = np.asarray(geom.coords)
        lines.append(np.array([coords[0], coords[-1]]))
    return lines


@given(convex_quads(), st.floats(1.0, 30.0), st.booleans())
@settings(max_examples=40, deadline=None)
def test_sweep_lines_of_many_headings_are_those_of_one_at_a_time(quad, spacing, bay) -> None:  # type: ignore[no-untyped-def]
    from zenomission.patterns.transects import sweep_lines_many

    region = params_for(quad).area.polygon
    if bay:  # a hole in it: some lines cross it in two pieces
        c = region.centroid
        region = region.difference(Point(c.x, c.y).buffer(0.3 * math.sqrt(region.area)))
        region = max(getattr(region, "geoms", [region]), key=lambda g: g.area)
    headings = [math.radians(deg) for deg in range(0, 180, 7)]
    many = sweep_lines_many(region, headings, spacing)
    for h, lines in zip(headings, many, strict=True):
        expected = _lines_one_heading(region, h, spacing)
        assert len(lines) == len(expected)
        assert all(np.array_equal(a, b) for a, b in zip(lines, expected, strict=True))


def test_transects_on_the_lake(lake: Params) -> None:
    start = (43.70600, 10.47500)
    m6 = plan_exploration("transects", lake, start, spacing_m=6)
    m7 = plan_exploration("transects", lake, start, spacing_m=7)
    cov6 = lake.area.path_coverage(mission_local_path(m6, lake), 3)
    cov7 = lake.area.path_coverage(mission_local_path(m7, lake), 3)
    assert cov6 > cov7 > 0.75 and m6.length_m() > m7.length_m()
    # Starts at the end nearest the launch point among the shortest sweep's ends.
    first = lake.area.to_local(m6.waypoints[0].ll)
    launch = lake.area.to_local(start)
    assert np.hypot(*(first - launch)) < 20


def test_transects_default_spacing_is_2r(lake: Params) -> None:
    a = plan_exploration("transects", lake, lake.vertices_ll_deg[0])
    b = plan_exploration("transects", lake, lake.vertices_ll_deg[0], spacing_m=6.0)
    assert a == b


def test_shortest_sweep_remembered_but_not_shared(lake: Params) -> None:
    """The sweep search is remembered (same inputs, same points), and the points a caller
    gets are its own: changing them does not change what the next caller gets."""
    from zenomission.patterns.transects import shortest_sweep, side_headings_rad

    region = lake.area.inner(lake.clearance_m)
    v = lake.area.vertices_local_m
    first = shortest_sweep(region, v[0], v[2], 6.0, side_headings_rad(lake))
    expected = [p.copy() for p in first]
    first[0][:] = 1e6
    again = shortest_sweep(region, v[0], v[2], 6.0, side_headings_rad(lake))
    assert all(np.array_equal(a, b) for a, b in zip(again, expected, strict=True))
    assert all(a.flags.writeable for a in again)


def test_transects_refuse_bad_spacing(lake: Params) -> None:
    with pytest.raises(PlanningError):
        plan_exploration("transects", lake, lake.vertices_ll_deg[0], spacing_m=0)


def _check_backup(params: Params, mission, patch, margin: float) -> None:  # type: ignore[no-untyped-def]
    path = mission_local_path(mission, params)
    for a, b in itertools.pairwise(path):
        seg = LineString([a, b])
        assert seg.distance(patch) >= margin - 1e-3
        assert params.area.polygon.buffer(1e-3).covers(seg)
    assert mission.waypoints[-1].ll == params.recovery_ll_deg


def test_backup_round_patch_goes_round_once(lake: Params) -> None:
    patch = patch_from_circle(lake, (43.70615, 10.47549), 8.0)
    mission = backup(lake, (43.70600, 10.47500), patch, 3.0)
    names = [w.name for w in mission.waypoints]
    assert names[:5] == ["B1", "B2", "B3", "B4", "B1"]
    assert mission.warnings == ()
    _check_backup(lake, mission, patch, 3.0)
    # The first corner is the one nearest the launch point.
    launch = lake.area.to_local((43.70600, 10.47500))
    corners = mission_local_path(mission, lake)[:4]
    assert np.argmin(np.hypot(*(corners - launch).T)) == 0


def test_backup_patch_at_the_border_flies_the_reachable_arc(lake: Params) -> None:
    patch = patch_from_circle(lake, (43.70640, 10.47575), 12.0)
    mission = backup(lake, (43.70600, 10.47500), patch, 3.0)
    assert any("does not fit" in w for w in mission.warnings)
    _check_backup(lake, mission, patch, 3.0)
    inner = lake.area.inner(lake.border_clearance_m).buffer(1e-3)
    b_points = [
        p
        for p, w in zip(mission_local_path(mission, lake), mission.waypoints, strict=True)
        if w.name.startswith("B")
    ]
    assert all(inner.covers(Point(p)) for p in b_points)


def test_backup_patch_covering_the_area_is_refused(lake: Params) -> None:
    patch = patch_from_circle(lake, (43.70615, 10.47549), 80.0)
    with pytest.raises(PlanningError, match=r"nothing can be flown|no way back"):
        backup(lake, (43.70600, 10.47500), patch, 3.0)


def test_backup_patch_outside_the_area_is_refused(lake: Params) -> None:
    patch = patch_from_circle(lake, (43.7100, 10.4800), 5.0)
    with pytest.raises(PlanningError, match="not in the work area"):
        backup(lake, (43.70600, 10.47500), patch, 3.0)


@given(st.floats(0.2, 0.8), st.floats(0.2, 0.8), st.floats(2.0, 15.0), st.floats(0.5, 5.0))
@settings(max_examples=40, deadline=None)
def test_backup_never_comes_within_the_margin(
    u: float, v: float, radius: float, margin: float
) -> None:
    from conftest import TEMPLATE
    from zenomission.params import load_params

    lake = load_params(TEMPLATE).params
    assert lake is not None
    verts = lake.area.vertices_local_m
    centre = verts[0] + u * (verts[1] - verts[0]) + v * (verts[3] - verts[0]) * (1 - u)
    if not lake.area.polygon.contains(Point(centre)):
        return
    patch = Point(centre).buffer(radius, quad_segs=32)
    try:
        mission = backup(lake, lake.vertices_ll_deg[2], patch, margin)
    except PlanningError:
        return
    _check_backup(lake, mission, patch, margin)
    assert math.isfinite(mission.length_m())


def test_interleaved_orders() -> None:
    from zenomission.patterns.transects import interleaved

    lines = [np.array([[float(i), 0.0], [float(i), 1.0]]) for i in range(7)]

    def order(k: int = 2, backwards: bool = False) -> list[int]:
        return [int(seg[0, 0]) for seg in interleaved(lines, k, backwards)]

    assert order() == [0, 2, 4, 6, 5, 3, 1]  # what the online lawnmower flies
    assert order(k=3) == [0, 3, 6, 4, 1, 2, 5]
    assert order(k=3, backwards=True) == [2, 5, 4, 1, 0, 3, 6]
    assert order(k=1) == list(range(7))


def test_coarse_first_orders() -> None:
    from zenomission.patterns.transects import coarse_first

    lines = [np.array([[float(i), 0.0], [float(i), 1.0]]) for i in range(10)]

    def order(k: int = 4, first: int = 0) -> list[int]:
        return [int(seg[0, 0]) for seg in coarse_first(lines, k, first)]

    assert order() == [0, 4, 8, 9, 7, 6, 5, 3, 2, 1]  # what the online lawnmower flies
    assert order(first=1) == [1, 5, 9, 8, 7, 6, 4, 3, 2, 0]  # ends on the last line
    assert order(k=2) == [0, 2, 4, 6, 8, 9, 7, 5, 3, 1]
    assert order(k=1) == list(range(10))
    assert order(k=20) == [0, *range(9, 0, -1)]


@given(st.integers(0, 40), st.integers(1, 8), st.data())
def test_coarse_first_flies_every_line_once(n: int, k: int, data: st.DataObject) -> None:
    from zenomission.patterns.transects import coarse_first

    first = data.draw(st.integers(0, k - 1))
    lines = [np.array([[float(i), 0.0], [float(i), 1.0]]) for i in range(n)]
    got = [int(seg[0, 0]) for seg in coarse_first(lines, k, first)]
    assert sorted(got) == list(range(n))
    coarse = list(range(first, n, k)) if k > 1 else list(range(n))
    assert got[: len(coarse)] == coarse
    # The second pass comes back over the others, in order.
    rest = got[len(coarse) :]
    assert rest == sorted(rest, reverse=True)


@pytest.mark.parametrize("k", [1, 4])
def test_sweeps_fly_the_lines_as_boustrophedon_does(k: int) -> None:
    import math

    from conftest import TEMPLATE
    from zenomission.params import load_params
    from zenomission.patterns import transects as tr

    lake = load_params(TEMPLATE).params
    assert lake is not None
    region = lake.area.inner(1.0)
    sides = tuple(tr.side_headings_rad(lake))
    headings = sorted({math.radians(d) for d in range(180)} | {h % math.pi for h in sides})
    every = [lines for lines in tr._lines(region, tuple(headings), 6.0) if lines]
    sweeps = tr._sweeps(region, 6.0, sides, k)
    assert len(every) == len(sweeps)
    for lines, variants in zip(every, sweeps, strict=True):
        expected = [
            np.asarray(tr.boustrophedon(tr.coarse_first(order, k, first), flip))
            for order in (lines, lines[::-1])
            for first in range(k)
            for flip in (False, True)
        ]
        assert len(variants) == len(expected)
        for sweep, pts in zip(variants, expected, strict=True):
            assert np.array_equal(sweep.pts, pts)
            assert sweep.length_m == float(np.hypot(*np.diff(pts, axis=0).T).sum())
        # The trips worked out together are the floats worked out sweep by sweep.
        start, end = np.array([3.25, -7.5]), np.array([40.125, 12.0])
        assert variants.trips_m(start, end) == [
            float(np.hypot(*(s.pts[0] - start))) + s.length_m + float(np.hypot(*(s.pts[-1] - end)))
            for s in variants
        ]
