"""The simulated world beyond the kind one: patches of any shape, water that moves, a
navigation that is wrong by metres, a sensor that lags and loses readings."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ROOT, run_cli
from zenomission.geo import FastFrame
from zenomission.params import Params, load_params
from zenomission.planning.command import CommandStats
from zenomission.planning.robust import RobustTracker
from zenomission.sim.clock import StubClock
from zenomission.sim.field import Field
from zenomission.sim.navigation import NavErrorModel
from zenomission.sim.run import simulate
from zenomission.sim.scenario import NavError, PolygonPatch, Scenario, require_scenario
from zenomission.sim.score import summary
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import Vehicle

SMALL = ROOT / "tests/data/small/small.yaml"


class _NullCommander:
    """A commander that takes every list and flies none (for the planner alone)."""

    stats = CommandStats()
    failure = None
    busy = False
    completed = False
    stalled = False

    def state_name(self) -> str:
        return "IDLE"

    def replace(self, waypoints: object, steer: bool = False) -> None:
        pass

    def step(self, t_s: float) -> None:
        pass

    def replace_cost_s(self) -> float:
        return 0.0

    def lead_m(self, speed_mps: float) -> float:
        return 0.0

    def notice_s(self) -> float:
        return 0.0


#: A concave "C" opening east, about 14 m x 12 m, in the small test area (lat, lon).
C_SHAPE = (
    (43.70590, 10.47545),
    (43.70602, 10.47545),
    (43.70602, 10.47560),
    (43.70598, 10.47560),
    (43.70598, 10.47550),
    (43.70594, 10.47550),
    (43.70594, 10.47560),
    (43.70590, 10.47560),
)


def _small() -> Params:
    params = load_params(SMALL).params
    assert params is not None
    return params


def _c_field(params: Params, falloff_m: float = 1.0) -> tuple[Field, FastFrame]:
    fast = FastFrame(params.area.frame)
    scen = Scenario("", "c", 0, (), polygons=(PolygonPatch(C_SHAPE, 100.0, falloff_m),))
    return Field.from_scenario(scen, fast), fast


def test_a_polygon_patch_is_half_its_peak_on_the_boundary_and_keeps_its_bay() -> None:
    params = _small()
    world, fast = _c_field(params)
    ne = np.array([fast.ll2ned(*v) for v in C_SHAPE])
    # On every vertex and edge midpoint: peak / 2.
    mids = 0.5 * (ne + np.roll(ne, -1, axis=0))
    for n, e in np.vstack([ne, mids]):
        assert abs(world.value_at(n, e) - 50.0) < 1e-6
    # Deep in the C's back (3 m in from the west side): nearly the peak.
    n_back, e_back = fast.ll2ned(43.70596, 10.47547)
    assert world.value_at(n_back, e_back) > 80.0
    # In the bay (inside the convex hull, outside the polygon): low, the bay is kept.
    n_bay, e_bay = fast.ll2ned(43.70596, 10.47557)
    assert world.value_at(n_bay, e_bay) < 20.0


@settings(max_examples=25)
@given(st.floats(-40, 40), st.floats(-40, 40), st.floats(0, 300))
def test_polygon_scalar_and_vectorised_values_agree(n: float, e: float, t: float) -> None:
    params = _small()
    world, _ = _c_field(params, 2.0)
    drifting = dataclasses.replace(world, drift_ne_mps=(0.02, -0.01))
    for f in (world, drifting):
        scalar = f.value_at(n, e, t)
        assert abs(scalar - float(f.value(np.array([n]), np.array([e]), t)[0])) < 1e-9
        assert abs(scalar - float(f.value_track([n], [e], [t])[0])) < 1e-9


def test_the_current_sets_a_vehicle_that_stands_and_one_that_flies() -> None:
    still = Vehicle(lambda la, lo: (la, lo), 0.0, 0.0)
    still.current_ne_mps = (0.1, -0.05)
    for _ in range(100):
        still.advance(0.1)
    assert math.isclose(still.n, 1.0, abs_tol=1e-9) and math.isclose(still.e, -0.5, abs_tol=1e-9)
    assert still.ground_velocity_ne_mps() == (0.1, -0.05)


def test_the_navigation_error_is_a_bias_a_walk_and_noise_from_its_own_seed() -> None:
    error = NavError((2.0, -1.0), noise_std_m=0.5, walk_m_per_sqrt_s=0.02)
    a = NavErrorModel(error, np.random.default_rng(5))
    b = NavErrorModel(error, np.random.default_rng(5))
    offsets = np.array([a.offset_ne_m(0.1 * k) for k in range(20000)])
    assert np.array_equal(offsets, [b.offset_ne_m(0.1 * k) for k in range(20000)])
    # Over 2000 s the walk wanders about 0.02 * sqrt(2000) = 0.9 m per axis.
    assert np.allclose(offsets.mean(axis=0), (2.0, -1.0), atol=1.5)
    # White noise: consecutive fixes differ by about sqrt(2) x 0.5 m per axis.
    step_std = np.diff(offsets, axis=0).std(axis=0)
    assert np.all(np.abs(step_std - math.sqrt(2) * 0.5) < 0.03)
    bias_only = NavErrorModel(NavError((2.0, -1.0)), np.random.default_rng(5))
    assert bias_only.offset_ne_m(3.0) == (2.0, -1.0)


def test_the_sensor_lags_by_its_time_constant_and_loses_its_dropout() -> None:
    params = _small()
    world, fast = _c_field(params, 0.5)
    inside, outside = fast.ll2ned(43.70596, 10.47547), (-100.0, -100.0)
    scen = Scenario("", "s", 0, (), std_perc=0.0, lag_s=1.5, dropout=0.2)
    sensor = Sensor.for_scenario(
        world, scen, params, np.random.default_rng(1), np.random.default_rng(2)
    )
    final = world.value_at(*inside)
    got: list[float | None] = [sensor.sample(*outside, 0.0)]
    got += [sensor.sample(*inside, 0.1 * k) for k in range(1, 301)]
    # A step from 0: 1 - 1/e of the way after one time constant (15 samples at 10 Hz).
    sensor_b = Sensor.for_scenario(world, scen, params, np.random.default_rng(1), None)
    sensor_b.sample(*outside, 0.0)
    values = [sensor_b.read_percent(*inside, 0.1 * k) for k in range(1, 301)]
    assert abs(values[14] / final - (1 - math.exp(-1))) < 0.01
    assert abs(values[-1] - final) < 0.01
    lost = sum(v is None for v in got)
    assert 40 <= lost <= 80  # 20 % of 301


def test_simulate_logs_the_true_path_and_what_the_planner_was_told(tmp_path: Path) -> None:
    params = _small()
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    world = dataclasses.replace(
        scen,
        nav=NavError((2.0, -1.0), 0.2, 0.0),
        current_ne_mps=(0.05, 0.0),
        lag_s=0.5,
        dropout=0.05,
    )
    result = simulate(params, world, RobustTracker(), max_time_s=300)
    told = np.column_stack([result.nav_n, result.nav_e])
    true = np.column_stack([result.n, result.e])
    assert len(told) == len(true) > 0
    offset = (told - true)[10:]
    assert np.allclose(offset.mean(axis=0), (2.0, -1.0), atol=0.1)
    # The vehicle steers by what it reports: its hold point is reached in the reported
    # frame, so the true end is the bias away from it.
    assert result.planner is not None and result.planner.phase == "done"
    hold = result.planner.area.to_local(params.recovery_ll_deg)
    end_told = result.planner.area.frame.ned2local(*told[-1])
    assert math.dist(end_told, hold) <= 2.0
    lines = list(result.log_lines())
    first = json.loads(lines[5])
    assert {"lat", "lon", "nav_lat", "nav_lon"} <= set(first)
    # About 5 % of the readings lost: fewer records than sensor instants (10 Hz).
    instants = round(result.t[-1] * 10) + 1
    assert instants > 1000 and 0.92 <= len(result.t) / instants <= 0.98
    again = simulate(params, world, RobustTracker(), max_time_s=300)
    assert list(again.log_lines()) == lines


def test_the_served_stub_reports_the_erroneous_position_and_samples_the_true_one() -> None:
    params = _small()
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    clock = StubClock(params, dataclasses.replace(scen, nav=NavError((3.0, 0.0))))
    told: list[tuple[float, float]] = []
    clock.advance_to(1.0, lambda: told.append(clock.reported_ne_m), lambda c: None)
    v = clock.vehicle
    assert told and all(math.isclose(n - v.n, 3.0) and e == v.e for n, e in told)
    # It steers by that same estimate (the bias and the walk; the fixes' noise aside).
    assert (v.nav_dn_m, v.nav_de_m) == (3.0, 0.0)


def test_a_concave_patch_scenario_runs_from_the_cli(tmp_path: Path) -> None:
    scen = tmp_path / "c.yaml"
    poly = ", ".join(f"[{la}, {lo}]" for la, lo in C_SHAPE)
    scen.write_text(
        "seed: 3\ncurrent: [0.02, 0.01]\n"
        "nav: {bias_m: [0.5, 0.0], noise_std_m: 0.1}\n"
        "sensor: {lag_s: 0.5, dropout: 0.01}\n"
        f"patches:\n  - polygon: [{poly}]\n    peak: 100\n    falloff_m: 1.0\n"
    )
    log = tmp_path / "run.jsonl"
    proc = run_cli(
        "simulate", str(SMALL), "--scenario", str(scen), "--log", str(log), "--max-time", "300"
    )
    assert proc.returncode in (0, 1), proc.stderr
    assert "Traceback" not in proc.stderr
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert records and all("nav_lat" in r for r in records[1:])


@pytest.mark.parametrize("seed", [1, 2])
def test_a_noisy_sensor_still_keeps_the_vehicle_out_of_the_patch(seed: int) -> None:
    """Readings 5 % of full scale noisy (the bench's noise5 family): the field model is
    fitted to a longer stretch of the contour, so its curvature does not follow the noise
    into the patch (0.33 m and 0.14 m deep; 1.17 m and 1.11 m with the usual 12 m)."""
    params = _small()
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    noisy = dataclasses.replace(scen, std_perc=0.05)
    doc = summary(simulate(params, noisy, RobustTracker(), seed=seed))
    sc = doc["score"]
    assert doc["circumnavigation"]["completed"] and sc["contour_coverage"] >= 0.95
    assert sc["max_intrusion_m"] <= 0.6


def test_the_planner_told_the_sensor_lag_places_readings_where_the_water_was() -> None:
    params = _small()
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    slow = dataclasses.replace(scen, lag_s=1.5)
    told = dataclasses.replace(params, sensor_lag_s=1.5)
    # Flown into the patch head on (the clessidra-rombo's diagonal), where a late turn shows.
    naive = summary(simulate(params, slow, RobustTracker(exploration="clessidra-rombo")))["score"]
    aware = summary(simulate(told, slow, RobustTracker(exploration="clessidra-rombo")))["score"]
    # Not told, the vehicle turns 1.5 s late: deeper into the patch (1.06 m against 0.65 m).
    # (Its mean distance to the contour is no worse on this one patch: 0.58 m against 0.65.)
    assert naive["max_intrusion_m"] > aware["max_intrusion_m"] + 0.3
    assert aware["max_intrusion_m"] < 0.8 and aware["contour_coverage"] >= 0.95
    assert aware["mean_distance_m"] < 1.0


def test_a_planner_with_a_sensor_lag_finds_the_water_behind_the_vehicle() -> None:
    params = dataclasses.replace(_small(), sensor_lag_s=1.0)
    from zenomission.nav import NavStatus
    from zenomission.planning.planner import Planner

    planner = Planner(params, RobustTracker(), _NullCommander(), lambda t, e: None)
    fast = planner.fast
    for k in range(31):  # 1 m/s north for 3 s, fixes at 10 Hz
        n, e = 0.1 * k, 5.0
        planner.on_nav(NavStatus(0.1 * k, *fast.ned2ll(n, e), 0.0, 0.0, 1.0, "RUNNING", 0, (n, e)))
    a, b = planner.sensed_at(3.0)
    assert np.allclose(fast.local2ned(a, b), (2.0, 5.0), atol=1e-6)


def test_an_estimate_is_scored_against_the_part_of_the_truth_it_touches() -> None:
    import pytest
    from shapely.geometry import GeometryCollection, LineString, Point

    from zenomission.sim.score import estimate_score

    big = Point(0.0, 0.0).buffer(10.0)
    small = Point(30.0, 0.0).buffer(3.0)
    # A line of no area that clipping to the work area left next to the estimate.
    graze = LineString([(0.0, 20.0), (0.0, 25.0)])
    truth = GeometryCollection([big, small, graze])
    got = estimate_score(Point(0.0, 0.0).buffer(9.0), truth)
    assert got["area_error"] == pytest.approx(0.81 - 1.0, abs=0.01)
    assert got["iou"] == pytest.approx(0.81, abs=0.01)
    # An estimate by the grazing line is scored against the nearest part with an area.
    near = estimate_score(Point(0.0, 22.0).buffer(1.0), truth)
    assert near["true_area_m2"] == pytest.approx(big.area, rel=1e-3)
    assert near["iou"] == 0.0


def _blob_and_c(params: Params, blob: tuple[float, float, float, float, float]) -> Field:
    """The C polygon (falloff 1.5 m) and one blob (north, east m from the C's corner, peak
    percent, sigma m, heading rad), drifting."""
    world, fast = _c_field(params, 1.5)
    dn, de, peak, sigma, heading = blob
    n0, e0 = fast.ll2ned(*C_SHAPE[0])
    return dataclasses.replace(
        world,
        centres_ne_m=np.array([[n0 + dn, e0 + de]]),
        peaks_pct=np.array([peak]),
        sigmas_m=np.array([[sigma, 0.6 * sigma]]),
        headings_rad=np.array([heading]),
        drift_ne_mps=(0.01, -0.02),
    )


@settings(max_examples=30, deadline=None)
@given(
    st.tuples(
        st.floats(-20, 20), st.floats(-20, 20), st.floats(5, 90), st.floats(0.5, 6), st.floats(0, 3)
    ),
    st.floats(5, 95),
    st.floats(0, math.pi),
    st.floats(0.1, 0.6),
    st.floats(0, 200),
)
def test_a_grid_drawn_for_a_level_gives_the_same_contours_as_the_whole_field(
    blob: tuple[float, float, float, float, float],
    level: float,
    angle: float,
    step: float,
    t: float,
) -> None:
    import contourpy

    from zenomission.perception.patch import filled_region

    world = _blob_and_c(_small(), blob)
    xs = np.arange(-30.0, 30.0, step)
    ys = np.arange(-25.0, 35.0, step)
    aa, bb = np.meshgrid(xs, ys)
    n0, e0 = world.polygons[0][0].exterior.coords[0]
    nn = n0 + aa * math.cos(angle) - bb * math.sin(angle)  # a rotated grid, as Local's
    ee = e0 + aa * math.sin(angle) + bb * math.cos(angle)
    full = world.value(nn, ee, t)
    fast = world.value_for_level(nn, ee, t, level)
    assert np.array_equal(full >= level, fast >= level)
    assert np.array_equal(full > level, fast > level)
    lines = [np.asarray(a) for a in contourpy.contour_generator(xs, ys, full).lines(level)]
    same = [np.asarray(a) for a in contourpy.contour_generator(xs, ys, fast).lines(level)]
    assert len(lines) == len(same)
    assert all(np.array_equal(a, b) for a, b in zip(lines, same, strict=True))
    assert filled_region(xs, ys, full, level).equals_exact(filled_region(xs, ys, fast, level), 0)


def test_a_grid_drawn_for_a_level_skips_the_water_far_from_it() -> None:
    world = _blob_and_c(_small(), (0.0, 0.0, 0.0, 1.0, 0.0))  # the C alone (no blob)
    xs = np.arange(-40.0, 40.0, 0.25)
    nn, ee = np.meshgrid(xs, xs)
    n0, e0 = world.polygons[0][0].exterior.coords[0]
    full = world.value(nn + n0, ee + e0)
    fast = world.value_for_level(nn + n0, ee + e0, 0.0, 50.0)
    # Most of the grid is only on its side of the level, not worked out.
    assert np.count_nonzero(fast == full) < 0.2 * full.size


@settings(max_examples=30, deadline=None)
@given(
    st.tuples(
        st.floats(-20, 20), st.floats(-20, 20), st.floats(5, 90), st.floats(0.5, 6), st.floats(0, 3)
    ),
    st.floats(5, 95),
    st.integers(0, 2**32 - 1),
)
def test_a_track_is_at_or_above_a_level_where_the_whole_field_says(
    blob: tuple[float, float, float, float, float], level: float, seed: int
) -> None:
    world = _blob_and_c(_small(), blob)
    rng = np.random.default_rng(seed)
    n0, e0 = world.polygons[0][0].exterior.coords[0]
    steps = rng.normal(0.0, 0.3, (3000, 2))  # a wandering track, 0.1 s apart
    n = n0 - 10 + np.cumsum(steps[:, 0])
    e = e0 - 10 + np.cumsum(steps[:, 1])
    t = 0.1 * np.arange(len(n))
    assert np.array_equal(world.at_or_above(n, e, t, level), world.value_track(n, e, t) >= level)
