"""The safety guard: no list reaches the vehicle with a waypoint outside the work area,
whichever tracker asked for it."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from conftest import ROOT, bench_summary
from strategies import convex_quads
from zenomission.area import WorkArea
from zenomission.mission import Waypoint
from zenomission.params import load_params
from zenomission.planning.guard import INSIDE_M, clamp_into_area
from zenomission.planning.planner import Fly, Planner, Step
from zenomission.planning.robust import RobustTracker
from zenomission.planning.seed import SeedTracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import summary


@settings(max_examples=25)
@given(
    convex_quads(),
    st.lists(st.tuples(st.floats(-1.5, 2.5), st.floats(-1.5, 2.5)), min_size=1, max_size=8),
)
def test_clamped_waypoints_are_inside_and_inside_ones_are_untouched(
    quad: tuple[tuple[float, float], ...], uv: list[tuple[float, float]]
) -> None:
    area = WorkArea.from_vertices(quad)
    v = area.vertices_local_m
    # Points spread over and around the area: v0 + u (v1 - v0) + w (v3 - v0).
    pts = [v[0] + u * (v[1] - v[0]) + w * (v[3] - v[0]) for u, w in uv]
    wps = [
        Waypoint(*area.to_geodetic(p), depth_m=1.0, speed_mps=0.7, name=f"P{i}")
        for i, p in enumerate(pts)
    ]
    safe, moved = clamp_into_area(wps, area)
    moved_ix = {i for i, _ in moved}
    assert len(safe) == len(wps)
    for i, (before, after) in enumerate(zip(wps, safe, strict=True)):
        q = area.to_local(after.ll)
        assert area.polygon.distance(Point(q)) <= 0.01, (i, q)
        assert (after.depth_m, after.speed_mps, after.name) == (1.0, 0.7, f"P{i}")
        if i not in moved_ix:
            on_border = area.polygon.boundary.distance(Point(area.to_local(before.ll))) <= 0.01
            if on_border:  # moved in unlogged: flown along, the border line leaks by rounding
                assert area.distance_to_border_m(*q) >= 0.99 * INSIDE_M
            else:
                assert after == before
        else:
            # Moved just inside, near where it was (a mitred acute corner moves it a little
            # further than INSIDE_M along the bisector).
            outside_m = area.polygon.distance(Point(area.to_local(before.ll)))
            shift_m = math.dist(area.to_local(before.ll), q)
            assert outside_m > 0.01 and shift_m <= outside_m + 1.0
            assert area.distance_to_border_m(*q) >= 0.99 * INSIDE_M


class _Reckless(RobustTracker):
    """A tracker that, once on the patch, asks for a leg 30 m beyond the nearest border."""

    def update(self, planner: Planner) -> Step | None:
        a, b = planner.pos_local
        far = [(a + 30.0 * k, b) for k in (1, 2)]  # +a: out through the WP0-WP1 side
        flying = planner.flying
        if (
            planner.phase == "circumnavigate"
            and flying is not None
            and not planner.commander.busy
            and flying.points_local_m[-1] != far[-1]
        ):
            return Fly(tuple(far), planner.phase)
        return super().update(planner)


def test_no_tracker_can_send_the_vehicle_out_of_the_area() -> None:
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    result = simulate(small, scen, _Reckless(), max_time_s=400)
    guarded = [
        e for _, e in result.event_list if e.startswith("guard: waypoint outside the area, clamped")
    ]
    assert guarded, "the reckless legs were not clamped"
    area = small.area
    entered = False
    worst = 0.0
    for n, e in zip(result.n, result.e, strict=True):
        a, b = area.frame.ned2local(n, e)
        d = -area.distance_to_border_m(float(a), float(b))
        entered = entered or d <= 0
        if entered:
            worst = max(worst, d)
    # The vehicle brakes at the clamped waypoint 0.1 m inside: it stays (all but) in.
    assert worst < 0.5


def test_a_fast_vehicle_is_kept_inside_by_insetting_the_patterns_for_its_corners() -> None:
    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    boat = dataclasses.replace(small, speed_mps=1.5)
    result = simulate(boat, scen, RobustTracker(), max_time_s=900)
    doc = summary(result)
    assert any(
        e.startswith("corners at 1.5 m/s: the pattern is inset") for _, e in result.event_list
    )
    assert doc["score"]["max_outside_m"] <= 0.5 and doc["finished"]
    # The same mission at Zeno's 0.5 m/s needs no more than the clearance.
    slow = simulate(small, scen, RobustTracker(), max_time_s=900)
    assert not any(e.startswith("corners at") for _, e in slow.event_list)


def test_a_fast_vehicle_with_a_wrong_gps_is_kept_inside_by_its_navigation_uncertainty() -> None:
    """The same boat, its GPS 1.8 m off (the vehicle steers by it): the patterns are flown
    by the model where the vehicle believes it is, so its corners must stay inside the area
    shrunk by the navigation uncertainty it is told."""
    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    scen, _ = require_scenario(ROOT / "tests/data/small/biased.yaml")
    boat = dataclasses.replace(small, speed_mps=1.5, nav_uncertainty_m=2.0)
    doc = summary(simulate(boat, scen, RobustTracker(), max_time_s=900))
    assert doc["finished"] and doc["score"]["max_outside_m"] <= 0.5


def test_a_slow_vehicle_set_out_by_a_current_not_yet_measured_is_kept_inside(
    tmp_path: Path,
) -> None:
    """The bench's lake current_2 at 0.3 m/s: 0.11 m/s across the first line, which runs
    along the border. The legs were cut for an unknown current only for the first 27 m,
    the estimate took 107 s to be trusted, and the long leg between set the vehicle 1.23 m
    out; the exploration then resumed along a leg that closed on the line only at its far
    end (95.6 s outside). The legs are now cut until the estimate can be had, and a
    vehicle set out of the margin goes back in first."""
    doc = bench_summary(tmp_path, "current", "lake", "current_2", RobustTracker(), speed_mps=0.3)
    assert doc["score"]["max_outside_m"] <= 0.5, doc["score"]
    assert doc["score"]["time_outside_area_s"] <= 5.0, doc["score"]


def test_a_stretch_cut_for_an_unknown_current_is_not_re_cut_across_a_patch(
    tmp_path: Path,
) -> None:
    """The bench's reach round_5 at 1.0 m/s: the patch is found and gone round before the
    current is estimated (it is estimated only while exploring). Passing the end of the
    first cut stretch later, the exploration was re-cut as it was first planned, not routed
    round the patch: the vehicle crossed it 4.06 m deep, its detection held off by the
    patch being known. A stretch is re-cut only while it is the one being flown."""
    doc = bench_summary(tmp_path, "round", "reach", "round_5", RobustTracker(), speed_mps=1.0)
    assert doc["score"]["max_intrusion_m"] <= 1.0, doc["score"]


@pytest.mark.parametrize("scenario", ["round", "border"])
def test_the_faithful_tracker_guarded_stays_in_the_area(scenario: str) -> None:
    """The seed tracker explores through the vertices and reverses at the border, as the
    report did: flown as asked, the vehicle overshoots the border by about its turning
    radius. The guard flies each list with the vehicle model and moves such waypoints in."""
    scen, _ = require_scenario(ROOT / f"tests/data/small/{scenario}.yaml")
    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    result = simulate(small, scen, SeedTracker(), max_time_s=1500)
    doc = summary(result)
    assert doc["score"]["time_outside_area_s"] == 0.0, doc["score"]
    assert any(
        e.startswith("guard: flown as asked, the vehicle would leave the area by")
        for _, e in result.event_list
    )


def test_the_faithful_tracker_guarded_stays_in_the_area_with_a_wrong_gps(tmp_path: Path) -> None:
    """The bench's lake nav_4 (GPS 1.6 m off, the vehicle steering by it), the planner told
    the navigation uncertainty: the guard's model flights keep half of it inside the area
    (flown against the area itself, the vehicle went 1.17 m outside)."""
    doc = bench_summary(tmp_path, "nav", "lake", "nav_4", SeedTracker())
    assert doc["score"]["max_outside_m"] <= 0.5, doc["score"]


class _Inner:
    """A commander that keeps the last list it was given."""

    sent: tuple[Waypoint, ...] = ()

    def replace(self, waypoints: tuple[Waypoint, ...], steer: bool = False) -> None:
        self.sent = waypoints


def test_a_u_turn_at_speed_near_the_border_is_slowed_not_moved_in(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A vehicle at 1.0 m/s, 1.4 m inside the border, heading away from the way home: the
    turn onto the list (2.9 m radius) would take it 0.4 m out. The guard slows the first
    leg rather than move the list's waypoints in (that ended the way home 3.75 m short
    of the recovery point on every basin mission at 1.0 m/s)."""
    from zenomission.bench.families import AREAS, params_text
    from zenomission.estimate import vehicle_model
    from zenomission.planning.guard import Guard

    path = tmp_path / "basin.yaml"
    path.write_text(params_text(AREAS[1]) + "speed: 1.0\n")
    basin = load_params(path).params
    assert basin is not None
    area = basin.area

    local = [(124.01, 82.93, 1.0), (124.07, 83.92, 0.5), (125.18, 84.95, 0.5)]
    home = tuple(Waypoint(*area.to_geodetic((a, b)), speed_mps=v) for a, b, v in local)
    logs: list[str] = []
    inner = _Inner()
    state = ((122.86, 65.88), math.radians(-92.0), 1.0, (0.0, 0.0))
    guard = Guard(inner, area, logs.append, lambda: state, vehicle_model(basin))  # type: ignore[arg-type]
    guard.replace(home)
    assert [w.ll for w in inner.sent] == [w.ll for w in home]
    # Half speed passes within a centimetre of the border: a quarter keeps the margin.
    assert inner.sent[0].speed_mps == 0.25 and logs
    assert "on the turn onto the list: its first leg slowed to 0.25 m/s" in logs[-1]


def test_a_vehicle_left_standing_outside_is_sent_back_in_but_a_launch_is_not() -> None:
    """The seed tracker reversing at a corner of the bench's reach (border_1, border_6)
    re-sent the same two waypoints, both within the vehicle's 1 m acceptance radius, while
    it stood 0.11 m outside the area: 1560 s outside. A list that would leave a vehicle
    standing outside, once it has been in, starts with a waypoint back inside."""
    from zenomission.planning.guard import BACK_IN_M, Guard
    from zenomission.sim.vehicle import VehicleModel

    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area

    v = area.vertices_local_m
    side = (v[1] - v[0]) / math.hypot(*(v[1] - v[0]))
    normal = area.vertices_local_m.mean(axis=0) - v[0]
    mid = v[0] + 0.5 * (v[1] - v[0])
    inward = np.array([-side[1], side[0]])
    if np.dot(inward, normal) < 0:
        inward = -inward
    outside = mid - 0.11 * inward  # 0.11 m out through the side v0-v1
    near = [mid + 0.3 * inward + 0.2 * side, mid + 0.4 * inward - 0.3 * side]
    wps = tuple(Waypoint(*area.to_geodetic(p), speed_mps=0.5) for p in near)
    state: list[tuple[tuple[float, float], float, float, tuple[float, float]]] = []
    inner, logs = _Inner(), list[str]()
    guard = Guard(inner, area, logs.append, lambda: state[-1], VehicleModel())  # type: ignore[arg-type]

    state.append(((float(outside[0]), float(outside[1])), 0.0, 0.0, (0.0, 0.0)))
    guard.replace(wps)  # a launch from outside: as asked
    assert [w.ll for w in inner.sent] == [w.ll for w in wps]

    inside = mid + 5.0 * inward
    state.append(((float(inside[0]), float(inside[1])), 0.0, 0.0, (0.0, 0.0)))
    guard.replace(wps)
    state.append(((float(outside[0]), float(outside[1])), 0.0, 0.0, (0.0, 0.0)))
    guard.replace(wps)
    first = np.asarray(area.to_local(inner.sent[0].ll))
    assert area.distance_to_border_m(*first) > 0
    assert math.dist(first, outside) >= VehicleModel().accept_radius_m + 0.99 * BACK_IN_M
    assert [w.ll for w in inner.sent[1:]] == [w.ll for w in wps[1:]]
    assert any("outside the area and would stand there" in text for text in logs)


def _side_frame(area: WorkArea) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The midpoint of side v0-v1 (Local m), the unit vector along it, and the one inward."""
    v = area.vertices_local_m
    side = (v[1] - v[0]) / math.hypot(*(v[1] - v[0]))
    inward = np.array([-side[1], side[0]])
    if np.dot(inward, v.mean(axis=0) - v[0]) < 0:
        inward = -inward
    return v[0] + 0.5 * (v[1] - v[0]), side, inward


def test_a_vehicle_standing_at_the_border_facing_out_turns_inwards_before_it_sets_off() -> None:
    """The seed tracker leaves the vehicle standing on the border facing out, and the way
    home starts with a waypoint off to one side: the vehicle turns on the spot until that
    waypoint is abeam, then sets off outwards while it turns (the bench's reach border_1
    and border_6: 0.35 and 0.42 m out), however slow the first leg. The guard sends it to
    a waypoint straight inwards first: abeam of that one, it faces along the border."""
    from zenomission.estimate import excursion_leg_m
    from zenomission.planning.guard import Guard
    from zenomission.sim.vehicle import VehicleModel

    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area
    mid, side, inward = _side_frame(area)
    here = mid + 0.03 * inward
    out_yaw = math.atan2(-inward[1], -inward[0])
    home = [mid + 3.0 * inward - 6.0 * side, mid + 8.0 * inward - 6.0 * side]
    wps = tuple(Waypoint(*area.to_geodetic(p), speed_mps=0.5) for p in home)
    as_asked, _ = excursion_leg_m(
        [tuple(p) for p in home], tuple(here), out_yaw, area, 0.2, VehicleModel()
    )
    assert as_asked > 0.05  # even with the first leg at the guard's slowest
    inner, logs = _Inner(), list[str]()
    state = ((float(here[0]), float(here[1])), out_yaw, 0.0, (0.0, 0.0))
    guard = Guard(inner, area, logs.append, lambda: state, VehicleModel())  # type: ignore[arg-type]
    guard.replace(wps)
    first = np.asarray(area.to_local(inner.sent[0].ll)) - here
    assert (
        abs(np.dot(first, side)) < 0.05 and np.dot(first, inward) > VehicleModel().accept_radius_m
    )
    assert [w.ll for w in inner.sent[1:]] == [w.ll for w in wps]
    flown, _ = excursion_leg_m(
        [tuple(area.to_local(w.ll)) for w in inner.sent],
        tuple(here),
        out_yaw,
        area,
        [w.speed_mps for w in inner.sent],
        VehicleModel(),
    )
    assert flown <= 0.01
    assert any("it first turns inwards where it stands" in text for text in logs)


def test_a_vehicle_on_the_border_is_sent_back_in_before_it_creeps_out() -> None:
    """Standing on the border (inside by less than a centimetre) and re-sent waypoints it
    reaches where it stands, the vehicle crept out a few millimetres a list (the bench's
    reach border_1 with the seed tracker: 10 s outside at 0.01 m)."""
    from zenomission.planning.guard import Guard
    from zenomission.sim.vehicle import VehicleModel

    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area
    mid, side, inward = _side_frame(area)
    states = [mid + 5.0 * inward, mid + 0.004 * inward]
    near = [mid + 0.3 * inward + 0.2 * side, mid + 0.4 * inward - 0.3 * side]
    wps = tuple(Waypoint(*area.to_geodetic(p), speed_mps=0.5) for p in near)
    inner, logs = _Inner(), list[str]()
    k = [0]
    guard = Guard(
        inner,  # type: ignore[arg-type]
        area,
        logs.append,
        lambda: ((float(states[k[0]][0]), float(states[k[0]][1])), 0.0, 0.0, (0.0, 0.0)),
        VehicleModel(),
    )
    guard.replace(wps)
    assert [w.ll for w in inner.sent] == [w.ll for w in wps]
    k[0] = 1
    guard.replace(wps)
    first = np.asarray(area.to_local(inner.sent[0].ll))
    assert area.distance_to_border_m(*first) > VehicleModel().accept_radius_m
    assert any("on the border and would stand there" in text for text in logs)


@pytest.mark.parametrize("stem", ["border_1", "border_6", "noise5_3", "noise2_0"])
def test_the_faithful_tracker_guarded_never_leaves_the_bench_reach(
    tmp_path: Path, stem: str
) -> None:
    """The bench missions on which the guarded seed tracker had time outside: a turn from
    the border facing out (0.35 and 0.42 m), a creep on the border, a way home along the
    border itself (59 s at 2 mm), and a corner of the way home 2 cm inside the border
    (3 s at 2.6 mm: the model turned there a step's travel from where the vehicle did)."""
    family = stem.rsplit("_", 1)[0]
    doc = bench_summary(tmp_path, family, "reach", stem, SeedTracker())
    assert doc["score"]["time_outside_area_s"] == 0.0, doc["score"]


def test_a_flight_begun_within_the_margin_counts_going_further_out() -> None:
    """The model's excursions are counted from the first moment inside the area shrunk
    by the margin (a launch from the shore is not one). A vehicle standing 2 cm inside
    the border, within the guard's margin, that sets off along it and drifts out was
    counted as never in: 0 (the bench's reach border_6, seed tracker, 0.03 m out). What
    counts there is how much further out than it began it goes; a launch heading in
    and a vehicle flying straight in from the band still count 0."""
    from zenomission.estimate import excursion_leg_m
    from zenomission.sim.vehicle import VehicleModel

    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area
    mid, side, inward = _side_frame(area)
    here = mid + 0.02 * inward
    along = math.atan2(side[1], side[0])

    def flown(points: list[np.ndarray], start: np.ndarray, yaw: float, inset_m: float) -> float:
        return excursion_leg_m(
            [tuple(p) for p in points],
            tuple(start),
            yaw,
            area,
            0.5,
            VehicleModel(),
            inset_m=inset_m,
        )[0]

    # Facing along the border, its next waypoint 0.3 m beyond it: the turn towards it
    # takes the vehicle out.
    away = [mid + 6.0 * side - 0.3 * inward, mid + 12.0 * side + 3.0 * inward]
    assert flown(away, here, along, 0.07) >= flown(away, here, along, 0.0) > 0.0
    straight_in = [mid + 5.0 * inward]
    towards = math.atan2(inward[1], inward[0])
    assert flown(straight_in, here, towards, 0.07) == 0.0
    assert flown(straight_in, mid - 2.0 * inward, towards, 0.07) == 0.0  # a launch


def test_a_launch_set_along_the_border_outside_counts_once_past_its_first_waypoint() -> None:
    """A vehicle launched from the shore whose water sets it outward along the border
    never gets in: counted from its first moment inside, its whole first leg outside was
    no excursion (the seed tracker on the bench's reach current_2: 60 s at 0.14 m out).
    From its first waypoint on, going further out counts; in still water it does not go
    out, and a launch straight in still counts 0."""
    from zenomission.estimate import excursion_leg_m
    from zenomission.sim.vehicle import VehicleModel

    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area
    mid, side, inward = _side_frame(area)
    shore = mid - 0.2 * inward
    # Along the border 0.3 m inside it (a long leg, as the seed's first).
    legs = [mid - 3.0 * side + 0.3 * inward, mid - 10.0 * side + 0.3 * inward]
    along = math.atan2(-side[1], -side[0])

    def flown(water: np.ndarray) -> float:
        return excursion_leg_m(
            [tuple(p) for p in legs],
            tuple(shore),
            along,
            area,
            0.5,
            VehicleModel(),
            current_mps=(float(water[0]), float(water[1])),
            inset_m=0.07,
        )[0]

    assert flown(-0.08 * inward) > 0.1
    assert flown(0.0 * inward) == 0.0
    towards = math.atan2(inward[1], inward[0])
    assert excursion_leg_m([tuple(mid + 5.0 * inward)], tuple(shore), towards, area, 0.5)[0] == 0.0


def test_the_guard_allows_for_a_current_not_yet_measured(tmp_path: Path) -> None:
    """The bench's reach current_2 (0.07 m/s across the reach), seed tracker, the planner
    told ``max_current`` as the bench tells it: until the current is measured the guard's
    model flies each list in it from eight directions, and the first leg along the border
    is moved in far enough (it was 60 s at 0.14 m outside)."""
    doc = bench_summary(tmp_path, "current", "reach", "current_2", SeedTracker())
    assert doc["score"]["time_outside_area_s"] == 0.0, doc["score"]


def _random_line(
    seed: int, spread: float | None, below: int
) -> tuple[WorkArea, np.random.Generator, tuple[float, float], list[tuple[float, float]]]:
    """The small test area, the generator drawn from, and a random line in Local m (a start
    and 1 to ``below`` - 2 points) round the area's centre, within ``spread`` of its
    half-size (drawn from 0.2..1.3 when None): inside, near the border, or across it."""
    small = load_params(ROOT / "tests/data/small/small.yaml").params
    assert small is not None
    area = small.area
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = area.polygon.bounds
    c, half = np.array([x0 + x1, y0 + y1]) / 2, np.array([x1 - x0, y1 - y0]) / 2
    scale = half * (rng.uniform(0.2, 1.3) if spread is None else spread)
    start, *pts = [
        (float(a), float(b))
        for a, b in c + scale * rng.uniform(-1, 1, (int(rng.integers(2, below)), 2))
    ]
    return area, rng, start, pts


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 3.0))
def test_a_list_deep_inside_is_not_flown_and_gets_what_a_flight_gives(
    seed: int, inset_m: float
) -> None:
    """excursion_leg_m skips the model flight of a list whose line keeps the model's wander
    bound inside the area: it must give what the flight gives, near the border too."""
    from zenomission.estimate import _deep_inside, _excursion_m, excursion_leg_m
    from zenomission.sim.vehicle import VehicleModel

    # Every other list in the middle: deep inside.
    area, rng, start, pts = _random_line(seed, 0.3 if seed % 2 else 1.0, 6)
    yaw, speed, model = float(rng.uniform(-3, 3)), float(rng.uniform(0, 0.6)), VehicleModel()
    got = excursion_leg_m(pts, start, yaw, area, 0.5, model, start_speed_mps=speed, inset_m=inset_m)
    flown = _excursion_m(
        tuple(pts), start, yaw, area, 0.5, model, 4 * 3600.0, (0.0, 0.0), speed, False, inset_m
    )
    assert got == flown
    deep = _deep_inside(pts, start, area, inset_m + model.wander_bound_m(max(speed, 0.5), 0.1))
    assert not deep or got == (0.0, 0)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 8.0))
def test_a_line_well_inside_by_its_corners_is_what_geos_says(seed: int, depth_m: float) -> None:
    """_deep_inside answers from the inner area's sides where every corner of the line is
    well inside (a convex zone holds the legs between them), and asks GEOS otherwise: the
    same answer as GEOS's for lines anywhere, across the border too."""
    import shapely

    from zenomission.estimate import _deep_inside

    area, _, start, pts = _random_line(seed, None, 7)
    zone = area.inner(depth_m)
    geos = (not zone.is_empty) and bool(zone.contains(shapely.LineString([start, *pts])))
    assert _deep_inside(pts, start, area, depth_m) == geos
