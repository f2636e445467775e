"""The online exploration against the ``transects`` plan: on each bench area with no
patch, the mission takes at most 1.10 x the lawnmower's estimate and its true path
comes within r of >= 95 % of the area; clessidra-rombo stays available."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import bench_summary
from zenomission.bench.families import write_suite
from zenomission.estimate import estimate_duration_s, vehicle_model
from zenomission.mission import Waypoint
from zenomission.params import Params, load_params
from zenomission.patterns.transects import transects
from zenomission.planning.robust import RobustTracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import summary


@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    pairs = write_suite(tmp_path_factory.mktemp("suite"), ("none",), seeds=1)
    return {p.name.removesuffix(".params.yaml"): (p, s) for p, s in pairs}


@pytest.mark.parametrize("area", ["lake", "basin", "reach"])
def test_no_patch_costs_a_lawnmower(bare: dict[str, tuple[Path, Path]], area: str) -> None:
    params_path, scen_path = bare[area]
    params = load_params(params_path).params
    assert params is not None
    scen, _ = require_scenario(scen_path)
    result = simulate(params, scen, RobustTracker(), max_time_s=3 * 3600)
    doc = summary(result)
    start = scen.start_ll_deg or params.recovery_ll_deg
    lawnmower_s = estimate_duration_s(transects(params, start), vehicle_model(params))
    assert doc["finished"] and not doc["patch_found"]
    assert doc["exploration"]["lawnmower_estimate_s"] == pytest.approx(lawnmower_s, abs=0.11)
    assert doc["duration_s"] <= 1.10 * lawnmower_s, (doc["duration_s"], lawnmower_s)
    assert doc["exploration"]["area_coverage"] >= 0.95
    assert doc["score"]["max_outside_m"] == 0.0
    # The lines cover the area: nothing is left for a sweep of what they missed.
    assert not any("not yet covered" in text for _, text in result.event_list)


def test_clessidra_rombo_is_still_there(bare: dict[str, tuple[Path, Path]]) -> None:
    params_path, scen_path = bare["lake"]
    params = load_params(params_path).params
    assert params is not None
    scen, _ = require_scenario(scen_path)
    result = simulate(
        params, scen, RobustTracker(exploration="clessidra-rombo"), max_time_s=3 * 3600
    )
    texts = [text for _, text in result.event_list]
    assert any(t.startswith("exploration: clessidra-rombo from ") for t in texts)
    assert any("exploring the part not yet covered" in t for t in texts)
    doc = summary(result)
    assert doc["finished"] and doc["exploration"]["area_coverage"] >= 0.95


def test_slowing_down_on_the_way_round_a_patch_keeps_the_route_round_it(tmp_path: Path) -> None:
    """The bench's reach round_4 at 1.5 m/s: the sweep of what was not covered is routed
    round the patch gone round; re-sent at the contour speed where the readings rose, it
    was re-sent from the leg nearest the vehicle, a later one, and flown straight across
    the patch (1.45 m in). Re-sent from the leg the vehicle is on, it keeps out."""
    doc = bench_summary(tmp_path, "round", "reach", "round_4", RobustTracker(), speed_mps=1.5)
    assert doc["score"]["max_intrusion_m"] <= 1.0, doc["score"]


def test_a_patch_beside_the_line_is_looked_for_there(tmp_path: Path) -> None:
    """The bench's basin round_4: its first line passes the patch with readings up to
    14 %, short of sogliaAvvicinamento (40 %); without looking, the lawnmower met the
    patch only at 2234 s, on a line flown on the way back. Looking 2 r to either side of
    where the readings peaked, it is met at once, and the mission costs no more than a
    percent: the vehicle goes on along the line it left (resumed from the nearest leg
    instead, off the line, it skipped to the next line's and swept the gap later, 13 %
    longer)."""
    looking = bench_summary(tmp_path / "a", "round", "basin", "round_4", RobustTracker())
    plain = bench_summary(
        tmp_path / "b", "round", "basin", "round_4", RobustTracker(look_beside=False)
    )
    assert plain["detection_t_s"] > 2000.0
    assert looking["detection_t_s"] < 300.0
    assert looking["duration_s"] <= 1.01 * plain["duration_s"]
    assert looking["exploration"]["area_coverage"] >= 0.95
    assert looking["score"]["contour_coverage"] >= 0.95


def test_a_look_long_flown_leaves_no_resume_point_behind(tmp_path: Path) -> None:
    """The bench's basin noise5_5: three looks beside the line find nothing (readings of
    10-11 % in 5 % noise); the patch is met at 2556 s, on a line flown on the way back
    within 2 r of a look's point. That look's resume point, kept until then, sent the
    vehicle back to the waypoint it was flying to at the time of the look, and it flew the
    lines between again: 5970 s. Dropped once the vehicle is back on its line, the mission
    takes 4085 s."""
    doc = bench_summary(tmp_path, "noise5", "basin", "noise5_5", RobustTracker())
    assert doc["finished"] and doc["patch_found"]
    assert doc["duration_s"] < 4500.0, doc["duration_s"]


def test_an_exploration_list_ends_slowly_enough_to_turn_at_its_end(lake: Params) -> None:
    """At 1.5 m/s the last stretch of every exploration list is flown at the speed that
    stops within ARRIVAL_COAST_M (a braking waypoint added where it starts, once: a list
    re-sent is not cut again); at Zeno's 0.5 m/s the list is sent as it is."""
    from zenomission.planning.planner import ARRIVAL_COAST_M, Planner

    sent: list[tuple[Waypoint, ...]] = []

    class Recorder:
        busy = False

        def replace(self, waypoints: tuple[Waypoint, ...], steer: bool = False) -> None:
            sent.append(tuple(waypoints))

    fast = dataclasses.replace(lake, speed_mps=1.5)
    planner = Planner(fast, RobustTracker(), Recorder(), lambda t, s: None)  # type: ignore[arg-type]
    v = lake.area.vertices_local_m
    centre = v.mean(axis=0)
    planner.pos_local = (float(centre[0]), float(centre[1]))
    line = [tuple(centre + f * (v[1] - centre)) for f in (0.2, 0.5, 0.8)]
    planner._send_exploration(planner.waypoints(line))
    slow = math.sqrt(2.0 * fast.accel_mps2 * ARRIVAL_COAST_M)
    first = sent[-1]
    assert [w.speed_mps for w in first] == [1.5, 1.5, 1.5, pytest.approx(slow)]
    # The braking waypoint: (1.5^2 - slow^2) / (2 accel) + the 1 m acceptance radius short.
    brake_m = (1.5**2 - slow**2) / (2.0 * fast.accel_mps2) + 1.0
    ends = [np.asarray(lake.area.to_local(w.ll)) for w in first[-2:]]
    assert np.hypot(*(ends[1] - ends[0])) == pytest.approx(brake_m, abs=1e-6)
    # Re-sent as it is (a new speed, the same waypoints): no second braking waypoint.
    planner._send_exploration(tuple(dataclasses.replace(w, speed_mps=1.5) for w in first))
    assert [w.ll for w in sent[-1]] == [w.ll for w in first]
    assert [w.speed_mps for w in sent[-1]] == [w.speed_mps for w in first]
    zeno = Planner(lake, RobustTracker(), Recorder(), lambda t, s: None)  # type: ignore[arg-type]
    zeno.pos_local = planner.pos_local
    zeno._send_exploration(zeno.waypoints(line))
    assert sent[-1] == zeno.waypoints(line)


def test_a_fast_boat_turns_home_from_the_last_line_without_leaving_the_area(
    tmp_path: Path,
) -> None:
    """The bench's basin noise5_5 at 1.5 m/s: the exploration's last line ended 3.6 m from
    the border with the boat heading out at 1.5 m/s (a 4.3 m turning radius at 20 deg/s),
    and the way home from there went 0.98 m out on the turn. Its end flown slowly, the
    turn is tight enough."""
    doc = bench_summary(tmp_path, "noise5", "basin", "noise5_5", RobustTracker(), speed_mps=1.5)
    assert doc["score"]["max_outside_m"] == 0.0, doc["score"]
    assert doc["score"]["final_distance_to_recovery_m"] < 3.0


@given(
    st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40)), min_size=1, max_size=300),
    st.floats(0.25, 3.0),
    st.floats(0.25, 3.0),
)
@settings(max_examples=60, deadline=None)
def test_cells_region_is_the_union_of_the_cells_boxes(
    cells: list[tuple[int, int]], cell_a: float, cell_b: float
) -> None:
    # The planner's maps as polygons (unvisited ground, a patch's cells): the boxes made
    # in one call must merge to what one box at a time gave, to the bit.
    from shapely.geometry import box
    from shapely.ops import unary_union

    from zenomission.planning.planner import cells_region

    idx = np.array(sorted(set(cells)))
    expected = unary_union(
        [box(i * cell_a, j * cell_b, (i + 1) * cell_a, (j + 1) * cell_b) for i, j in idx]
    )
    assert cells_region(idx, cell_a, cell_b).wkb == expected.wkb


def test_waypoints_remembered_are_the_ones_converted_afresh(lake: Params) -> None:
    """The planner remembers each Local point's geodetic position: a list sent again (the
    exploration at each restart), or one that shares points with an earlier one, gets
    the same floats as all its points converted at once."""
    from zenomission.planning.planner import Planner

    class Recorder:
        busy = False

        def replace(self, waypoints: tuple[Waypoint, ...], steer: bool = False) -> None:
            pass

    planner = Planner(lake, RobustTracker(), Recorder(), lambda t, s: None)  # type: ignore[arg-type]
    v = lake.area.vertices_local_m
    pts = [tuple(v[0] + f * (v[2] - v[0])) for f in np.linspace(0.1, 0.9, 7)]
    first = planner.waypoints(pts[:4])
    again = planner.waypoints(pts, speed_mps=0.3)
    lat, lon = lake.area.frame.local2geodetic([p[0] for p in pts], [p[1] for p in pts])
    assert [w.ll for w in again] == list(zip(lat.tolist(), lon.tolist(), strict=True))
    assert [w.ll for w in first] == [w.ll for w in again[:4]]
    assert [w.name for w in again] == [f"P{i}" for i in range(7)]
    assert {w.speed_mps for w in again} == {0.3} and {w.speed_mps for w in first} == {
        lake.speed_mps
    }
    assert planner.waypoints([]) == ()
