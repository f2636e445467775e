"""The robust tracker's law, its waypoint geometry, and the safe return."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path
from typing import cast

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from conftest import ROOT, bench_summary
from zenomission.params import Params
from zenomission.perception.patch import PatchEstimate
from zenomission.planning.command import Commander
from zenomission.planning.planner import Planner
from zenomission.planning.robust import (
    RobustTracker,
    arc_points,
    fit_circle,
    fit_rate,
    sliding_turn_rate,
)
from zenomission.route import Router, into

LAW = {"level": 50.0, "omega_max": 0.35, "gamma": 0.2, "delta": 5.0, "eps": 1.0}


class Quiet:
    """A link that accepts everything and is always RUNNING."""

    def state(self) -> str:
        return "RUNNING"

    def upload(self, w: object, steered: bool = False) -> None: ...
    def start(self) -> None: ...
    def pause(self) -> None: ...
    def delete(self) -> None: ...


def quiet() -> Commander:
    """A :class:`Quiet` link where the planner wants a commander (it wraps it in its guard,
    which calls no more than that)."""
    return cast("Commander", Quiet())


def turn(c: float, c_dot: float, direction: int = 1) -> float:
    return sliding_turn_rate(
        c, c_dot, LAW["level"], direction, LAW["omega_max"], LAW["gamma"], LAW["delta"], LAW["eps"]
    )


def test_inside_and_rising_turns_away_from_the_patch() -> None:
    # Patch on the right (direction +1): too high or rising -> turn left (negative).
    assert turn(70.0, 0.0) < 0
    assert turn(50.0, 3.0) < 0
    # Too low and not rising -> turn right, towards the patch.
    assert turn(30.0, 0.0) > 0
    # The other way round the patch mirrors the command.
    assert turn(70.0, 0.0, -1) == -turn(70.0, 0.0)


def test_on_the_level_and_steady_goes_straight_and_saturates_far_from_it() -> None:
    assert turn(50.0, 0.0) == 0.0
    assert abs(turn(90.0, 5.0)) == LAW["omega_max"]
    assert abs(turn(10.0, -5.0)) == LAW["omega_max"]


@given(st.floats(0, 100), st.floats(-20, 20))
@settings(max_examples=200, deadline=None)
def test_turn_rate_is_bounded(c: float, c_dot: float) -> None:
    assert abs(turn(c, c_dot)) <= LAW["omega_max"] + 1e-12


def test_fit_rate_recovers_a_ramp_through_noise() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(0, 2.0, 0.1)
    c = 40.0 + 2.5 * t + rng.normal(0, 0.3, t.size)
    value, slope = fit_rate(t, c)
    assert abs(slope - 2.5) < 0.5 and abs(value - (40 + 2.5 * t[-1])) < 0.5


@given(
    st.lists(st.floats(0.01, 2.0), min_size=3, max_size=60),
    st.integers(0, 2**32 - 1),
)
@settings(max_examples=200, deadline=None)
def test_fit_rate_is_np_polyfit_to_the_bit(steps: list[float], seed: int) -> None:
    # fit_rate repeats polyfit's steps without its checks: the tracker's decisions, and so
    # every log, must not move.
    t = np.cumsum(steps) + 100.0
    c = np.random.default_rng(seed).normal(50.0, 20.0, t.size)
    strided = np.column_stack([t, c])  # the tracker passes the columns of one array
    slope, intercept = np.polyfit(t - t[-1], c, 1)
    assert fit_rate(strided[:, 0], strided[:, 1]) == (float(intercept), float(slope))


@given(st.floats(-math.pi, math.pi), st.floats(-0.35, 0.35))
@settings(max_examples=100, deadline=None)
def test_arc_points_lie_on_the_commanded_arc(heading: float, omega: float) -> None:
    pts = arc_points(10.0, 20.0, heading, omega, 0.5, (1.5, 3.0))
    # Chord lengths never exceed the arc length, and are close to it for gentle turns.
    for (x, y), d in zip(pts, (1.5, 3.0), strict=True):
        chord = math.hypot(x - 10.0, y - 20.0)
        assert chord <= d + 1e-9 and chord >= d * 0.8
    if abs(omega) > 1e-3:
        # Positive omega turns clockwise (to the right of the heading, towards +b from +a).
        side = math.cos(heading) * (pts[1][1] - 20.0) - math.sin(heading) * (pts[1][0] - 10.0)
        assert (side > 0) == (omega > 0)


@given(st.floats(0.2, 0.8), st.floats(0.2, 0.8), st.floats(3.0, 10.0), st.floats(0.5, 3.0))
@settings(max_examples=40, deadline=None)
def test_routes_never_cross_the_grown_patch(
    lake: Params, u: float, v: float, radius: float, margin: float
) -> None:
    verts = lake.area.vertices_local_m
    centre = verts[0] + u * (verts[2] - verts[0]) + v * (verts[1] - verts[3]) * 0.3
    patch = Point(centre).buffer(radius)
    free = lake.area.inner(lake.border_clearance_m)
    router = Router(free, patch, margin)
    a = np.asarray(free.exterior.coords[0])
    b = np.asarray(free.exterior.coords[2])
    path = router.route(a, b)
    if path is None:
        return
    for p, q in itertools.pairwise(path):
        seg = LineString([p, q])
        assert seg.distance(patch) >= margin - 1e-6
        assert free.buffer(1e-3).covers(seg)


def test_a_start_inside_the_margin_steps_out_first(lake: Params) -> None:
    free = lake.area.inner(lake.border_clearance_m)
    centre = np.asarray(free.centroid.coords[0])
    patch = Point(centre).buffer(5.0)
    router = Router(free, patch, 2.0)
    start = centre + np.array([6.0, 0.0])  # 1 m from the patch: inside the 2 m margin
    goal = np.asarray(free.exterior.coords[0])
    path = router.route(start, goal)
    assert path is not None
    assert Point(path[1]).distance(patch) >= 2.0 - 1e-6
    for p, q in itertools.pairwise(path[1:]):
        assert LineString([p, q]).distance(patch) >= 2.0 - 1e-6


def test_a_start_inside_the_patch_leaves_it_outwards(lake: Params) -> None:
    """The nearest way out of a long patch may lie across it: the route starts outward."""
    free = lake.area.inner(lake.border_clearance_m)
    centre = np.asarray(free.centroid.coords[0])
    half = np.array([12.0, 0.0])
    patch = LineString([centre - half, centre + half]).buffer(3.0)
    start = centre + np.array([-8.0, 2.5])  # inside, 0.5 m from the +b side
    router = Router(free, patch, 1.0)
    path = router.route(start, centre + np.array([0.0, 20.0]))
    assert path is not None
    first = LineString([path[0], path[1]])
    # It steps out on its own side, never deeper than it started.
    assert path[1][1] > start[1]
    along = [first.interpolate(f, normalized=True) for f in np.linspace(0, 1, 11)]
    depth = [patch.exterior.distance(p) if patch.contains(p) else 0.0 for p in along]
    assert max(depth) <= depth[0] + 0.1


@given(st.floats(3.0, 15.0), st.floats(-3.0, 3.0), st.floats(0.3, 2.5))
@settings(max_examples=30, deadline=None)
def test_fit_circle_recovers_an_arc(radius: float, start: float, span: float) -> None:
    angles = np.linspace(start, start + span, 25)
    pts = np.column_stack([4.0 + radius * np.cos(angles), -2.0 + radius * np.sin(angles)])
    circle = fit_circle(pts)
    assert circle is not None
    assert math.hypot(circle[0] - 4.0, circle[1] + 2.0) < 1e-6 * radius + 1e-6
    assert abs(circle[2] - radius) < 1e-6 * radius + 1e-6
    assert fit_circle(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) is None


def test_inside_the_patch_the_tracker_heads_down_the_gradient(lake: Params) -> None:
    """Deep inside (c >= soglia) the leg runs down the gradient the last readings show,
    whichever way the vehicle is heading."""
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Fly

    tracker = RobustTracker()
    planner = Planner(lake, tracker, quiet(), lambda t, s: None)
    planner.nav = NavStatus(10.0, *lake.recovery_ll_deg, 0.0, 0.0, 0.5, "RUNNING", 0)
    planner.t_s = 10.0
    centre = np.array([30.0, 40.0])
    # The vehicle has circled (radius 1 m) where c rises along +a: 70 + 5 (a - 30).
    for k in range(40):
        ang = k * 2 * math.pi / 40
        a, b = centre + np.array([math.cos(ang), math.sin(ang)])
        planner.recent.append((10.0 - 3.9 + k * 0.1, 70.0 + 5.0 * (a - 30.0), a, b))
    planner.pos_local = (30.0, 40.0)
    leg = tracker._leg(planner, "circumnavigate")
    assert isinstance(leg, Fly)
    (a1, b1), (a2, _) = leg.points_local_m
    assert a1 < 30.0 - 1.4 and abs(b1 - 40.0) < 0.1 and a2 < a1


def test_inside_the_patch_standing_the_tracker_heads_back_where_it_was_below_the_level(
    lake: Params,
) -> None:
    """Deep inside and standing (its last readings all from one spot: no gradient to fit,
    as for a vehicle that stands through each replacement, bench lake noise5_2 at
    1.0 m/s: 1.13 m in), the leg heads for the last place it was below the level tracked,
    not round in the law's circles."""
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Fly

    tracker = RobustTracker()
    planner = Planner(lake, tracker, quiet(), lambda t, s: None)
    planner.nav = NavStatus(10.0, *lake.recovery_ll_deg, 0.0, 0.0, 0.1, "RUNNING", 0)
    planner.t_s = 10.0
    for k in range(40):
        planner.recent.append((10.0 - 3.9 + k * 0.1, 70.0, 30.0, 40.0))
    level = tracker._level(planner)
    # Below the level 3 m off along -b, then in along +b to where it stands.
    tracker.samples = [(30.0, 37.0, level - 5.0, 0.0), (30.0, 39.7, level + 10.0, 2.7)]
    planner.pos_local = (30.0, 40.0)
    leg = tracker._leg(planner, "circumnavigate")
    assert isinstance(leg, Fly)
    (a1, b1), (_, b2) = leg.points_local_m
    assert abs(a1 - 30.0) < 0.01 and b1 < 40.0 - 1.4 and b2 < b1


def test_standing_inside_the_patch_at_1_m_s_the_vehicle_backs_out(tmp_path: Path) -> None:
    """The bench's lake noise5_2 at 1.0 m/s: in from the approach and standing through
    each replacement, the vehicle crept 1.13 m into the patch while the law turned it on
    the spot; heading back to where it was below the level, it stays within 1 m."""
    doc = bench_summary(tmp_path, "noise5", "lake", "noise5_2", RobustTracker(), speed_mps=1.0)
    assert doc["score"]["max_intrusion_m"] <= 1.0, doc["score"]


class _LoopOnly(RobustTracker):
    """The tracker, its estimate never replaced on the way round: the loop only."""

    def _replace_due(self, planner: Planner, law: tuple[float, float, float]) -> bool:
        return False


def _planner(
    lake: Params, pos: tuple[float, float], tracker: RobustTracker | None = None
) -> Planner:
    planner = Planner(lake, tracker or RobustTracker(), quiet(), lambda t, s: None)
    planner.pos_local = pos
    planner.t_s = 100.0
    return planner


def test_a_vehicle_inside_the_border_clearance_first_goes_well_inside(lake: Params) -> None:
    free = lake.area.inner(lake.border_clearance_m)
    a0, b0 = free.exterior.coords[0]
    centre = np.asarray(free.centroid.coords[0])
    out = np.asarray((a0, b0)) + 0.6 * (np.asarray((a0, b0)) - centre) / np.hypot(
        *(np.asarray((a0, b0)) - centre)
    )
    planner = _planner(lake, (float(out[0]), float(out[1])))
    assert lake.area.distance_to_border_m(*out) < lake.border_clearance_m
    start, first = planner._route_start(lake.border_clearance_m)
    assert first == [(float(start[0]), float(start[1]))]
    # Beyond a 1 m acceptance radius, and deeper than the clearance.
    assert math.dist(first[0], planner.pos_local) > 1.0
    assert lake.area.distance_to_border_m(*start) >= lake.border_clearance_m + 1.0
    inside = _planner(lake, (float(centre[0]), float(centre[1])))
    start, first = inside._route_start(lake.border_clearance_m)
    assert first == [] and tuple(start) == inside.pos_local


def test_a_patch_has_moved_when_readings_rise_away_from_it(lake: Params) -> None:
    planner = _planner(lake, (40.0, 40.0))
    assert not planner.known_patch_moved()  # no patch gone round yet
    planner.patches = Point(30.0, 40.0).buffer(5.0)  # 5 m from the vehicle
    for k in range(10):
        planner.recent.append((99.1 + 0.1 * k, 50.0, 40.0, 40.0))  # 50 % >= 0.8 x 60 %
    assert planner.known_patch_moved()
    planner.pos_local = (36.0, 40.0)  # 1 m from the patch: its own halo
    assert not planner.known_patch_moved()
    planner.pos_local = (40.0, 40.0)
    planner.revisits = 3
    assert not planner.known_patch_moved()
    # Gone round as often as it may be, the patch is still gone round again rather than
    # crossed: readings at soglia itself mean the vehicle is in it.
    planner.recent.clear()
    planner.recent.extend((99.1 + 0.1 * k, 61.0, 40.0, 40.0) for k in range(10))
    assert planner.known_patch_moved()
    planner.revisits = 0
    planner.recent.clear()
    for k in range(10):
        planner.recent.append((99.1 + 0.1 * k, 40.0, 40.0, 40.0))
    assert not planner.known_patch_moved()


def _estimate(
    centre: tuple[float, float], radius_m: float, completed: bool = True
) -> PatchEstimate:
    return PatchEstimate(Point(centre).buffer(radius_m), 0.0, 1.0, completed, 80.0, None, 8.0)


def test_a_patch_gone_round_again_gives_one_estimate_not_two(lake: Params) -> None:
    planner = _planner(lake, (40.0, 40.0))
    first = _estimate((30.0, 40.0), 1.5)  # a loop "closed" round part of the patch
    planner.keep_estimate(first)
    # Another patch, well apart: a second estimate.
    other = _estimate((80.0, 40.0), 5.0)
    planner.keep_estimate(other)
    assert planner.patch_estimates == [first, other]
    # The first one gone round again, properly: it replaces the first estimate, even
    # though the two do not overlap (within MOVED_DISTANCE_M of each other).
    whole = _estimate((30.0, 48.0), 6.0)
    assert "replacing patch 0" in planner.keep_estimate(whole)
    assert planner.patch_estimates == [whole, other]
    # An open arc of it does not replace a closed loop, nor does a loop round a corner of it.
    assert "kept" in planner.keep_estimate(_estimate((30.0, 45.0), 5.0, completed=False))
    assert "kept" in planner.keep_estimate(_estimate((30.0, 52.0), 2.0))
    assert planner.patch_estimates == [whole, other]
    # A patch that moved far: the planner knows it went round the same one again.
    planner._going_round_again = True
    moved = _estimate((30.0, 70.0), 6.0)
    assert "replacing patch 0" in planner.keep_estimate(moved)
    assert planner.patch_estimates == [moved, other]


def test_turning_on_the_spot_with_a_noisy_position_closes_no_loop(lake: Params) -> None:
    # Fixes 0.4 m noisy while the vehicle turns a full circle where it stands: the steps
    # between fixes add up to metres, the distance travelled does not.
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Finished

    planner = _planner(lake, (40.0, 40.0), _LoopOnly())
    tracker = planner.tracker
    assert isinstance(tracker, RobustTracker)
    tracker.start, tracker.start_t = (40.0, 40.0), 100.0
    level = tracker._level(planner)
    rng = np.random.default_rng(3)
    for k in range(160):  # 80 s, two full turns
        t = 100.0 + 0.5 * k
        planner.t_s = t
        yaw = math.radians(9.0 * k)
        planner.nav = NavStatus(t, 0.0, 0.0, 0.0, yaw, 0.02, "RUNNING", 0)
        planner.pos_local = (40.0 + rng.normal(0, 0.4), 40.0 + rng.normal(0, 0.4))
        planner.recent.append((t, level, *planner.pos_local))
        step = tracker.update(planner)
        assert not (isinstance(step, Finished) and step.completed), f"closed at {t} s"


def test_a_vehicle_that_reports_no_speed_still_closes_its_loop(lake: Params) -> None:
    # Some vehicles send 0 for their speed: the distance comes from the filtered track.
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Finished

    planner = _planner(lake, (40.0, 40.0), _LoopOnly())
    tracker = planner.tracker
    assert isinstance(tracker, RobustTracker)
    level = tracker._level(planner)
    centre_n, centre_e = planner.fast.local2ned(40.0, 40.0)
    radius, speed = 6.0, 0.5
    done = None
    for k in range(1200):  # 120 s at 10 Hz: 1.6 turns
        t = 100.0 + 0.1 * k
        angle = speed * (t - 100.0) / radius
        n, e = centre_n + radius * math.cos(angle), centre_e + radius * math.sin(angle)
        yaw = angle + math.pi / 2
        planner.on_nav(
            NavStatus(t, *planner.fast.ned2ll(n, e), 0.0, yaw, 0.0, "RUNNING", 0, (n, e))
        )
        planner.t_s = t
        planner.recent.append((t, level, *planner.pos_local))
        if k == 10:
            tracker.start, tracker.start_t = planner.pos_local, t
        if k % 5 == 0 and tracker.start is not None:
            step = tracker.update(planner)
            if isinstance(step, Finished):
                done = (t, step)
                break
    assert not planner.speed_reported
    assert done is not None and done[1].completed
    assert 2 * math.pi * radius / speed - 10 < done[0] - 100.0 < 2 * math.pi * radius / speed + 20


def test_where_a_filament_joins_the_body_the_vehicle_turns_away_in_time(tmp_path: Path) -> None:
    """The bench's lake polygon_6: going round the filament, the level turns sharply where
    it joins the body, which the field model (fitted along the filament) does not foresee.
    Readings climbing past the level as if heading in give way to the law's turn at once:
    0.69 m deep, 4.2 m while the model's stretch was flown on until halfway to soglia."""
    doc = bench_summary(tmp_path, "polygon", "lake", "polygon_6", RobustTracker())
    assert doc["circumnavigation"]["completed"] and doc["finished"]
    assert doc["score"]["max_intrusion_m"] <= 1.0


def test_going_deeper_past_halfway_to_soglia_the_law_turns_away(tmp_path: Path) -> None:
    """The bench's lake polygon_1: along a polygon's straight edge the field model's level
    (a quadratic in log c) curved in; re-planned halfway from the level to soglia, the
    tracker sent the model's stretch again and followed it 2.06 m deep. Going deeper past
    halfway, the law's turn away is sent instead."""
    doc = bench_summary(tmp_path, "polygon", "lake", "polygon_1", RobustTracker())
    assert doc["circumnavigation"]["completed"] and doc["finished"]
    assert doc["score"]["max_intrusion_m"] <= 1.0, doc["score"]


def test_a_spin_off_the_level_closes_no_loop_and_is_not_counted(lake: Params) -> None:
    # Past a filament's tip the vehicle loses the level and circles back: a full turn
    # with readings far below the level. It goes round nothing: no loop is closed, and
    # its turn is taken off what the loop round the patch has turned.
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Finished

    events: list[str] = []
    planner = Planner(lake, _LoopOnly(), quiet(), lambda t, s: events.append(s))
    planner.pos_local, planner.t_s = (40.0, 40.0), 100.0
    tracker = planner.tracker
    assert isinstance(tracker, RobustTracker)
    tracker.lost_s = 1e9  # the spin's low readings alone must not end the circumnavigation
    level = tracker._level(planner)
    centre_n, centre_e = planner.fast.local2ned(40.0, 40.0)
    radius, speed = 2.5, 0.5
    closed = []
    for k in range(800):  # 80 s at 10 Hz: 2.5 turns of 15.7 m
        t = 100.0 + 0.1 * k
        angle = speed * (t - 100.0) / radius
        n, e = centre_n + radius * math.cos(angle), centre_e + radius * math.sin(angle)
        planner.on_nav(
            NavStatus(t, *planner.fast.ned2ll(n, e), 0.0, angle + math.pi / 2, speed, "RUNNING", 0)
        )
        planner.t_s = t
        planner.recent.append((t, 0.2 * level, *planner.pos_local))
        if k == 10:
            tracker.start, tracker.start_t = planner.pos_local, t
        if k % 5 == 0 and tracker.start is not None:
            step = tracker.update(planner)
            if isinstance(step, Finished):
                closed.append((t, step))
    assert not closed, closed
    # 2.5 turns flown; full spins taken off: what is left is less than one turn.
    assert abs(tracker.turned_rad) < 2 * math.pi
    assert any("spin off the level" in text for text in events)


def test_an_out_and_back_round_a_filament_is_not_the_loop_round_the_patch(
    tmp_path: Path,
) -> None:
    """The bench's lake polygon_3: the tracked level runs up a filament too thin to follow;
    the vehicle circles at its tip with the readings far below the level, comes back, and
    (the spin counted as a turn) "closed" its loop round the filament alone: a 29 m2
    estimate with IoU 0, then an exploration line across the body 4.2 m deep.

    Flown without looking beside the line: the vehicle loses the patch at the filament
    (899 s) and, looking beside its line there 5 s later, comes back to it along another
    way, where the loss repeats (a weakness of the law at a filament, not of the loop
    check this holds)."""
    doc = bench_summary(tmp_path, "polygon", "lake", "polygon_3", RobustTracker(look_beside=False))
    assert doc["circumnavigation"]["completed"] and doc["finished"]
    assert doc["score"]["max_intrusion_m"] <= 1.0
    assert max(p["iou"] for p in doc["score"]["patches"]) >= 0.85


def test_turned_back_in_a_corner_the_vehicle_backs_out_away_from_the_patch(
    tmp_path: Path,
) -> None:
    """The bench's lake vertex_0: a patch in a corner, no gap between it and one border.
    Going round it again, the vehicle stood squeezing at the border with the readings
    near the level for longer than the recent readings go back, and turned back towards
    the inside of the area: the patch lay between, 1.5 m into it. It now backs out
    towards where the readings were last below the level."""
    doc = bench_summary(tmp_path, "vertex", "lake", "vertex_0", RobustTracker())
    assert doc["finished"] and doc["circumnavigation"]["completed"]
    assert doc["score"]["max_intrusion_m"] <= 1.0


def test_a_patch_in_a_pocket_of_the_border_ends_its_arc_and_the_mission(tmp_path: Path) -> None:
    """The bench's reach vertex_2: gone round again, the patch blocks the contour against the
    border both ways. Turned back, the vehicle met the border again at once, before the
    5 m that count the arc as covered, and turned back again: 4170 s to and fro in the
    pocket until the time budget sent it home, 23.7 m short of the recovery point."""
    doc = bench_summary(tmp_path, "vertex", "reach", "vertex_2", RobustTracker())
    assert doc["finished"] and not doc["timed_out"]
    assert doc["duration_s"] < 4000.0
    assert doc["score"]["final_distance_to_recovery_m"] <= 3.0


def test_retracing_the_track_after_turning_back_at_the_border_closes_no_loop(
    tmp_path: Path,
) -> None:
    """The bench's held-out reach vertex_9: a patch in a corner, met 3 m from one side.
    The vehicle went round it to the other side, turned back there and retraced its
    track; coming back past where it began "closed the loop", the part of the patch on
    the first side never gone round, and the estimate (from a track that only doubled
    back) lay beside the patch, IoU 0.006. A loop now closes only on track flown since
    the turn back: the vehicle goes on to the border on the first side."""
    doc = bench_summary(tmp_path, "vertex", "reach", "vertex_9", RobustTracker())
    assert doc["finished"]
    assert any("covered from border to border" in note for note in doc["notes"]), doc["notes"]
    assert doc["score"]["patches"][0]["iou"] >= 0.8
    assert doc["score"]["max_intrusion_m"] <= 1.0


def test_a_small_patch_at_the_border_is_estimated_where_it_was_gone_round(
    tmp_path: Path,
) -> None:
    """The bench's reach drift_6: a 6 m2 patch against the border, its arc flown, then the
    vehicle backed off beside it. The ground it backed off over made the larger piece of
    the arc's patch side, and was taken for the patch: IoU 0."""
    doc = bench_summary(tmp_path, "drift", "reach", "drift_6", RobustTracker())
    assert doc["finished"]
    assert doc["score"]["patches"][0]["iou"] >= 0.6


def _blocked_way_in(lake: Params) -> tuple[Planner, np.ndarray, Polygon]:
    """A vehicle 0.5 m inside the border at the middle of a side, and a patch gone round
    right between it and the nearest point well inside the clearance."""
    v = lake.area.vertices_local_m
    mid = (v[0] + v[1]) / 2
    inward = np.array([-(v[1] - v[0])[1], (v[1] - v[0])[0]]) / np.hypot(*(v[1] - v[0]))
    if lake.area.distance_to_border_m(*(mid + inward)) < 0:
        inward = -inward
    pos = mid + 0.5 * inward
    planner = _planner(lake, (float(pos[0]), float(pos[1])))
    return planner, inward, Point(pos + 2.5 * inward).buffer(1.5)


def test_back_inside_the_clearance_beside_a_patch_not_across_it(lake: Params) -> None:
    """A vehicle that ended its arc at the border went straight to the nearest point inside
    the clearance, across the patch it had just gone round (the 1.5 m/s runs' vertex
    family: 2-3.6 m deep). The way in now goes beside it."""
    planner, _, patch = _blocked_way_in(lake)
    planner.patches = patch
    pos = np.array(planner.pos_local)
    well_inside = lake.area.inner(lake.border_clearance_m + 1.5)
    assert LineString([pos, into(well_inside, pos)]).intersects(patch)  # the old way in
    start, first = planner._route_start(lake.border_clearance_m)
    assert well_inside.buffer(1e-6).covers(Point(start))
    assert not LineString([pos, *first]).intersects(patch)


def test_with_no_straight_way_in_the_vehicle_goes_back_the_way_it_came(lake: Params) -> None:
    """An estimate that reaches the border leaves no straight way in from a pocket between
    the patch and the border: the vehicle goes back along the arc it flew in by, where its
    readings were below soglia."""
    planner, inward, _ = _blocked_way_in(lake)
    region = lake.area.inner(lake.border_clearance_m + 1.5)
    pos = np.array(planner.pos_local)
    along = np.array([inward[1], -inward[0]])
    # A patch wide along the border, from beyond it to 3 m inside, ending 6 m along.
    wall = LineString([pos - 20 * along, pos + 6 * along]).buffer(3.0, cap_style="flat")
    planner.patches = wall.difference(Point(pos).buffer(0.5))  # the vehicle in a notch
    # The arc came from well inside, beyond the wall's end, to the border, and along it.
    corner = pos + 7.0 * along
    track = np.concatenate(
        [
            np.linspace(pos + 9.0 * along + 5.0 * inward, corner, 30),
            np.linspace(corner, pos, 70),
        ]
    )
    readings = np.full(len(track), 100.0 * 0.9 * lake.soglia)
    planner._arc_track = np.column_stack([track, readings])
    assert planner._way_in(pos, region, planner.patches) is None  # no straight way
    start, first = planner._route_start(lake.border_clearance_m)
    assert len(first) > 1  # along the track
    assert region.covers(Point(start))
    assert not Point(start).intersects(planner.patches)
    assert all(Point(p).distance(LineString(track)) < 1e-6 for p in first)


def test_a_boat_at_1_5_m_s_back_off_a_border_patch_keeps_out_of_it(tmp_path: Path) -> None:
    """The bench's lake vertex_1 at 1.5 m/s: the arc ends between the patch and the border,
    and the exploration resumed across the patch, 2.65 m deep."""
    doc = bench_summary(tmp_path, "vertex", "lake", "vertex_1", RobustTracker(), speed_mps=1.5)
    assert doc["circumnavigation"]["completed"] and doc["finished"]
    assert doc["score"]["max_intrusion_m"] <= 1.0


def test_a_union_of_patches_with_a_sliver_in_it_still_has_a_way_out(lake: Params) -> None:
    """Patches gone round are a union, which a sliver turns into a GeometryCollection: it
    has no boundary, so every signed distance was NaN and no leg counted as outward (the
    way back inside took an old arc 127 m long, the basin's border_1 at 1.5 m/s)."""
    from shapely.geometry import GeometryCollection

    from zenomission.route import out_or_outward, outward

    disc = Point(0.0, 0.0).buffer(2.0)
    patches = GeometryCollection([disc, LineString([(10.0, 10.0), (11.0, 11.0)])])
    far, away = np.array([50.0, 50.0]), np.array([52.0, 52.0])
    for rule in (outward, out_or_outward):
        assert rule(patches, far, away) and rule(disc, far, away)
        assert not rule(patches, np.array([5.0, 0.0]), np.array([-5.0, 0.0]))
        assert rule(patches, np.array([1.0, 0.0]), np.array([5.0, 0.0]))  # out of it
        sliver_only = GeometryCollection([LineString([(0.0, 0.0), (1.0, 1.0)])])
        assert rule(sliver_only, np.array([-1.0, 1.0]), np.array([2.0, -1.0]))


def test_a_fast_boat_goes_round_a_border_patch_as_near_the_border_as_zeno(
    tmp_path: Path,
) -> None:
    """The bench's lake border_1 at 1.5 m/s: going round at the 0.5 m/s contour speed, the
    tracker kept at the border the 3 m more that the exploration's 1.5 m/s corners need,
    never saw the patch's edge along the border (area 17 % short); the return held 3 m
    further in too (2.9 m from the recovery point). Neither needs the cruise's corners'
    margin."""
    doc = bench_summary(tmp_path, "border", "lake", "border_1", RobustTracker(), speed_mps=1.5)
    sc = doc["score"]
    assert doc["circumnavigation"]["completed"], doc["circumnavigation"]
    assert abs(sc["patches"][0]["area_error"]) <= 0.15, sc["patches"]
    assert sc["final_distance_to_recovery_m"] <= 2.0 and sc["max_outside_m"] == 0.0, sc


def test_a_drifting_patch_gone_round_three_times_is_not_crossed(tmp_path: Path) -> None:
    """The bench's lake drift_4: a patch drifting at 0.012 m/s, gone round four times by
    1660 s. It then drifted across an exploration line that kept clear of where it had
    been, and with no revisit left the vehicle flew straight through it (4.7 m deep,
    readings up to 89 %). Readings at soglia send it round again whatever the count."""
    doc = bench_summary(tmp_path, "drift", "lake", "drift_4", RobustTracker())
    assert doc["score"]["max_intrusion_m"] < 1.5
    assert doc["score"]["contour_coverage"] >= 0.95 and doc["finished"]


def test_the_way_home_goes_round_a_drifting_patch_where_it_has_drifted(lake: Params) -> None:
    """A patch gone round 1000 s ago drifting at 0.01 m/s has moved 10 m: the way home
    keeps clear of where it is now, not of where the estimate left it."""
    rec = np.asarray(lake.area.to_local(lake.recovery_ll_deg))
    centre = np.asarray(lake.area.polygon.centroid.coords[0])
    start = rec + 0.8 * (centre - rec)
    # Gone round at 30 % of the way home, drifting 10 m towards the middle of it by now.
    was = rec + 0.55 * (start - rec)
    unit = (start - rec) / np.hypot(*(start - rec))
    side = np.array([-unit[1], unit[0]])
    est = PatchEstimate(
        Point(*(was + 10.0 * side)).buffer(4.0),
        0.0,
        100.0,
        True,
        80.0,
        (float(-side[0] * 0.01), float(-side[1] * 0.01)),
        8.0,
    )
    planner = _planner(lake, (float(start[0]), float(start[1])))
    planner.t_s = 1100.0
    planner.patch_estimates.append(est)
    planner.patches = est.region_m
    now = planner.drifted_patches()
    assert now.centroid.distance(Point(*was)) < 0.1  # moved 10 m, onto the straight way
    ahead = planner.drifted_patches(100.0)
    assert ahead.area > now.area  # and the ground it drifts over meanwhile
    path = LineString([planner.pos_local, *planner.safe_return()])
    assert path.distance(now) >= 2.0
    # Without a drift the estimate stays where it was gone round.
    planner.patch_estimates[0] = dataclasses.replace(est, drift_local_mps=None)
    assert planner.drifted_patches().is_empty


def test_the_way_home_looks_as_far_ahead_for_a_drifting_patch_as_the_budget_does(
    lake: Params,
) -> None:
    """Against a current the way home is slower, and a drifting patch drifts further
    meanwhile: the way home keeps clear of where it will be by the time the time budget
    reckons the vehicle home (at the cruise speed less the current), not by the time it
    would be home at the cruise speed."""
    from zenomission.planning.planner import RETURN_DETOUR

    rec = np.asarray(lake.area.to_local(lake.recovery_ll_deg))
    centre = np.asarray(lake.area.polygon.centroid.coords[0])
    start = (float(centre[0]), float(centre[1]))
    est = PatchEstimate(
        Point(*(centre + 10.0)).buffer(3.0), 0.0, 100.0, True, 50.0, (0.01, 0.0), 8.0
    )
    against = dataclasses.replace(lake, max_current_mps=0.3)
    asked: list[float] = []

    class Spied(Planner):
        def drifted_patches(self, ahead_s: float = 0.0) -> BaseGeometry:
            asked.append(ahead_s)
            return super().drifted_patches(ahead_s)

    for params, speed in ((lake, lake.speed_mps), (against, lake.speed_mps - 0.3)):
        planner = Spied(params, RobustTracker(), quiet(), lambda t, s: None)
        planner.pos_local, planner.t_s = start, 100.0
        planner.patch_estimates.append(est)
        asked.clear()
        planner.safe_return()
        assert asked == [RETURN_DETOUR * math.dist(start, rec) / speed]


def test_a_slow_vehicle_escaping_is_sent_waypoints_it_has_not_reached_yet(tmp_path: Path) -> None:
    """The bench's lake current_3 at 0.3 m/s: the law's escape arc (half the tracking
    speed at the full turn rate) had a 0.43 m radius, its waypoints 0.85 m and 0.29 m from
    the vehicle, inside the 1 m acceptance radius: every list was reached as soon as it
    was sent, and the vehicle, never thrusting, drifted with the 0.12 m/s current 8.9 m
    into the patch. The arcs are now never tighter than 0.7 of the acceptance radius."""
    doc = bench_summary(tmp_path, "current", "lake", "current_3", RobustTracker(), speed_mps=0.3)
    assert doc["score"]["max_intrusion_m"] <= 1.0, doc["score"]
    assert doc["score"]["contour_coverage"] >= 0.95


@pytest.mark.parametrize(("rtt_s", "protocol"), [(0.2, "mavlink"), (0.6, "ros")])
def test_approaching_over_a_link_that_stops_the_vehicle_climbs_to_the_level(
    lake: Params, rtt_s: float, protocol: str
) -> None:
    """The lake's round patch, met at 40 % for a 51 % level, over links where every
    replacement stops Zeno for a while. The law, reading each restart as no rise, kept
    turning the vehicle round below the level: 960 s approaching over the MAVLink protocol
    at a 0.2 s round trip, 661 s over ROS at 0.6 s. It now climbs the readings' gradient."""
    from zenomission.sim.link import LinkModel
    from zenomission.sim.run import simulate
    from zenomission.sim.scenario import require_scenario
    from zenomission.sim.score import summary

    scen, _ = require_scenario(ROOT / "templates" / "scenarios" / "round.yaml")
    scen = dataclasses.replace(scen, link=LinkModel(rtt_s, 0.0, protocol))
    doc = summary(simulate(lake, scen, RobustTracker()))
    assert doc["circumnavigation"]["completed"]
    assert doc["phase_durations_s"]["approach"] < 90.0
    assert doc["score"]["max_intrusion_m"] <= 1.0


def test_a_patch_gone_round_again_has_drifted_by_as_much_as_its_centre_moved() -> None:
    from shapely.geometry import Point as P

    from zenomission.planning.planner import drift_since

    def est(
        a: float, r: float, t_end: float, drift: tuple[float, float] | None = None
    ) -> PatchEstimate:
        return PatchEstimate(P(a, 10.0).buffer(r), t_end - 100.0, t_end, True, 80.0, drift, 8.0)

    got = drift_since(est(10.0, 5.0, 1000.0), est(13.0, 5.0, 1300.0))
    assert got.drift_local_mps == pytest.approx((0.01, 0.0), abs=1e-4)
    # Its own loop's drift stands; a move under DRIFT_MIN_M, or a patch that grew, is no drift.
    assert drift_since(
        est(10.0, 5.0, 1000.0), est(13.0, 5.0, 1300.0, (0.0, 0.02))
    ).drift_local_mps == (0.0, 0.02)
    assert drift_since(est(10.0, 5.0, 1000.0), est(11.0, 5.0, 1300.0)).drift_local_mps is None
    assert drift_since(est(10.0, 5.0, 1000.0), est(13.0, 7.0, 1300.0)).drift_local_mps is None


def test_the_way_home_keeps_clear_of_a_patch_whose_drift_only_its_revisits_showed(
    tmp_path: Path,
) -> None:
    """The bench's held-out basin drift_8: a slowly drifting patch gone round three times.
    The third loop's own fit missed the drift by a hair, the estimate was taken as still,
    and the way home, 1400 s later, crossed the patch 4.8 m deep."""
    doc = bench_summary(tmp_path, "drift", "basin", "drift_8", RobustTracker())
    assert doc["finished"] and doc["circumnavigation"]["completed"]
    assert doc["score"]["max_intrusion_m"] <= 1.0
    assert any(p["drift_mps"] for p in doc["patches"]), doc["patches"]


def test_trackers_compare_and_print_whatever_their_loop() -> None:
    # The loop's columns are an array: left out of equality (no truth value) and of repr.
    a, b = RobustTracker(), RobustTracker()
    assert a == b
    a._loop_record((1.0, 2.0), 50.0)
    assert a != b and "loop_cols" not in repr(a)
    assert a.loop_cols[0].tolist() == [1.0, 2.0, 0.0, 0.0, 1.0]  # open: it may close the loop
