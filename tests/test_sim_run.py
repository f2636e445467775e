"""Whole missions in closed loop: detection, determinism, silence, no patch, the CLI."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest

from conftest import DATA, ROOT, bench_summary, run_cli
from zenomission.params import Params, load_params
from zenomission.planning.robust import RobustTracker
from zenomission.planning.seed import SeedTracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import load_scenario, require_scenario
from zenomission.sim.score import summary

SCENARIOS = ROOT / "templates" / "scenarios"


def test_a_time_budget_brings_the_vehicle_home_before_it_runs_out(lake: Params) -> None:
    scen, _ = require_scenario(SCENARIOS / "round.yaml")
    budget = dataclasses.replace(lake, max_mission_s=900.0)
    result = simulate(budget, scen, RobustTracker())
    doc = summary(result)
    # Home (at the recovery point) before the budget, and the summary says it was cut short.
    assert doc["duration_s"] <= 900.0 and result.planner is not None
    assert result.planner.phase == "done" and doc["score"]["final_distance_to_recovery_m"] < 3.0
    assert doc["cut_short"].startswith("time budget (max_mission_s 900 s): headed home at")
    assert result.stopped is not None and result.stopped.startswith("cut short")
    assert 0.05 < doc["unexplored_fraction"] < 0.95


def test_the_time_budget_reckons_the_way_home_against_the_current(
    lake: Params, tmp_path: Path
) -> None:
    """The bench's reach current_3 at 0.3 m/s: a 0.11 m/s current, and the way home was
    reckoned at the cruise speed. Headed home 561 s before --max-time, 114 m from the
    recovery point, it was still 9 m from it when the time ran out. Reckoned at the
    cruise speed less the current, it is home in time."""
    from zenomission.planning.planner import Planner

    def homeward_mps(max_current_mps: float) -> float:
        slow = dataclasses.replace(lake, speed_mps=0.3, max_current_mps=max_current_mps)
        quiet = cast(Any, None)  # no command is sent
        return Planner(slow, RobustTracker(), quiet, lambda t, s: None)._homeward_mps()

    assert homeward_mps(0.11) == pytest.approx(0.19)
    assert homeward_mps(0.5) == pytest.approx(0.075)  # never under a quarter of the speed
    doc = bench_summary(tmp_path, "current", "reach", "current_3", RobustTracker(), speed_mps=0.3)
    assert doc["finished"] and doc["cut_short"].startswith("time budget")
    assert doc["score"]["final_distance_to_recovery_m"] < 3.0, doc["score"]


def test_near_the_budgets_end_the_way_home_is_routed_and_the_longer_counts(lake: Params) -> None:
    """The bench's reach nav_1 at 0.3 m/s (at c27c096): the patch gone round spanned the
    thin reach, so the way home from its far side ran round it, 4 x the straight line.
    Reckoned at 1.4 x the straight line, the vehicle headed home 761 s before --max-time
    and was still on its way when the time ran out. Within 4 x the crude reckoning of the
    budget's end the way home is routed (every 30 s), and the longer reckoning counts."""
    from zenomission.planning.planner import Planner

    sent: list[object] = []

    class Recorder:
        def replace(self, waypoints: object, steer: bool = False) -> None:
            sent.append(waypoints)

    # Crude: 1.4 x 30 m at 0.5 m/s, plus 30 s: 114 s. Routed: 120 m out and 150 m back,
    # 540 s, plus 30 s of reserve and 30 s until the next routing.
    routed: list[tuple[float, bool]] = []

    class TheLongWay(Planner):
        def home_points(self, quiet: bool = False) -> list[tuple[float, float]]:
            routed.append((self.t_s, quiet))
            home = np.array(self._recovery_local)
            into_area = np.array(self.area.polygon.centroid.coords[0]) - home
            far = home + 150.0 * into_area / np.hypot(*into_area)
            return [(float(far[0]), float(far[1])), (float(home[0]), float(home[1]))]

    params = dataclasses.replace(lake, max_mission_s=1000.0)
    planner = TheLongWay(params, RobustTracker(), cast(Any, Recorder()), lambda t, s: None)
    home = np.array(planner._recovery_local)
    into_area = np.array(planner.area.polygon.centroid.coords[0]) - home
    planner.pos_local = tuple(home + 30.0 * into_area / np.hypot(*into_area))
    planner.t_s = 500.0  # 500 + 4 x 114 s is before the end: not routed
    planner._check_budget()
    assert not routed and planner.cut_short is None
    planner.t_s = 560.0  # within 4 x of it: routed, 560 + 600 s is past it: home now
    planner._check_budget()
    assert planner.cut_short is not None, routed
    assert "about 600 s from the recovery point" in planner.cut_short
    # Routed quietly to reckon, then as the way home flown.
    assert routed == [(560.0, True), (560.0, False)]
    assert planner.phase == "return" and sent


def test_every_bundled_scenario_loads() -> None:
    files = sorted(SCENARIOS.glob("*.yaml"))
    assert len(files) >= 6
    for path in files:
        scen, problems = load_scenario(path)
        assert scen is not None and not [p for p in problems if p.severity == "error"], path


def test_seed_mission_detects_the_round_patch(lake: Params) -> None:
    scen, _ = require_scenario(SCENARIOS / "round.yaml")
    result = simulate(lake, scen, SeedTracker(), max_time_s=900)
    doc = summary(result)
    assert doc["patch_found"] and 60 < doc["detection_t_s"] < 200
    assert "circumnavigate" in doc["phase_durations_s"]
    # The report's tracker creeps in sub-metre steps and loses the patch again and again:
    # it does not close the loop on its own (the closing note says why).
    assert any("patch lost" in e for _, e in result.event_list)
    uploads = [e for _, e in result.event_list if e.startswith("upload")]
    assert uploads[0] == "upload 9 waypoints"  # the exploration, uploaded once
    assert sum(e == "upload 9 waypoints" for e in uploads) == 1


def test_robust_mission_goes_round_and_comes_home(lake: Params) -> None:
    scen, _ = require_scenario(SCENARIOS / "round.yaml")
    doc = summary(simulate(lake, scen, RobustTracker()))
    assert doc["finished"] and doc["circumnavigation"]["completed"]
    sc = doc["score"]
    assert sc["contour_coverage"] >= 0.95 and sc["mean_distance_m"] <= 1.5
    assert sc["max_intrusion_m"] <= 1.0 and sc["time_outside_area_s"] == 0.0
    assert sc["final_distance_to_recovery_m"] <= 1.5


def test_a_loop_of_uneven_width_round_a_still_patch_is_not_taken_for_a_drift() -> None:
    """The small area's round patch, met after a look beside the line: the contour's
    first quarter ran about 1 m inside the rest, which a circle moving 5.4 m during the
    60 s loop (more than the patch's 3.5 m radius) fitted 4 x better than a fixed one.
    The estimate came out "drifting", 52 m2 for 39 m2 (IoU 0.73)."""
    small = load_params(DATA / "small" / "small.yaml").params
    assert small is not None
    scen, _ = require_scenario(DATA / "small" / "round.yaml")
    result = simulate(small, scen, RobustTracker())
    assert any("beside the line: looking" in text for _, text in result.event_list)
    assert result.planner is not None
    (estimate,) = result.planner.patch_estimates
    assert estimate.drift_local_mps is None
    (score,) = summary(result)["score"]["patches"]
    assert score["iou"] >= 0.9 and abs(score["area_error"]) <= 0.1


def test_a_fast_boat_slows_down_for_the_patch_and_goes_round_it_at_the_contour_speed() -> None:
    """1.5 m/s at Zeno's 20 deg/s turns 4.3 m wide: it explores at 1.5 m/s, slows to
    0.5 m/s where the readings rise, goes round at 0.5 m/s and explores on at 1.5 m/s."""
    small = load_params(DATA / "small" / "small.yaml").params
    assert small is not None
    scen, _ = require_scenario(DATA / "small" / "round.yaml")
    slow = summary(simulate(small, scen, RobustTracker()))
    fast = dataclasses.replace(small, speed_mps=1.5)
    result = simulate(fast, scen, RobustTracker())
    doc = summary(result)
    assert doc["finished"] and doc["circumnavigation"]["completed"]
    sc = doc["score"]
    assert sc["contour_coverage"] >= 0.95 and sc["max_intrusion_m"] <= 1.0
    assert sc["time_outside_area_s"] <= 0.5 and sc["final_distance_to_recovery_m"] <= 3.0
    # Three times Zeno's speed is not a third of its time on a 34 m x 26 m area: turns,
    # slowing down round the patch, and a wider inset that leaves a gap to sweep.
    assert doc["duration_s"] < 0.75 * slow["duration_s"]
    events = [text for _, text in result.event_list]
    assert any(text.startswith("readings rising") for text in events)
    assert any(text.startswith("readings low again: exploring at 1.5 m/s") for text in events)
    # Speed over ground (m/s) from the records, going round and exploring.
    t, n, e = np.asarray(result.t), np.asarray(result.n), np.asarray(result.e)
    v = np.hypot(np.diff(n), np.diff(e)) / np.diff(t)
    phase = np.asarray(result.phase[1:])
    assert v[phase == "circumnavigate"].max() <= 0.55
    assert v[phase == "explore"].max() >= 1.45


def test_a_fast_boat_brakes_at_the_first_sign_of_a_small_patch(tmp_path: Path) -> None:
    """The bench's reach noise2_2 at 1.5 m/s: a 3 m blob read with 2 % noise rises from
    2 % to the level in 3 m, and braking to the contour speed takes 4 m. Slowing down only
    once the trend could be extrapolated through the noise (at 16 %), it stopped 1.76 m
    in; slowing where the readings first stand above the water behind, it stays out."""
    doc = bench_summary(tmp_path, "noise2", "reach", "noise2_2", RobustTracker(), speed_mps=1.5)
    sc = doc["score"]
    assert sc["max_intrusion_m"] <= 1.0 and doc["circumnavigation"]["completed"], sc


def test_no_patch_explores_and_comes_home(lake: Params) -> None:
    scen, _ = require_scenario(SCENARIOS / "none.yaml")
    result = simulate(lake, scen, SeedTracker())
    doc = summary(result)
    assert not doc["patch_found"] and "no patch found" in doc["notes"]
    assert doc["finished"] and doc["score"]["contour_coverage"] is None
    # The clessidra-rombo on the lake is about 560 m from V2: 18.6 min plus turns.
    assert 1100 < doc["duration_s"] < 1300


def test_link_silence_is_logged_and_the_plan_held(lake: Params) -> None:
    scen, _ = require_scenario(SCENARIOS / "none.yaml")
    scen = dataclasses.replace(scen, nav_silence=((30.0, 5.0),))
    result = simulate(lake, scen, SeedTracker())
    events = [(t, e) for t, e in result.event_list if "silence" in e or "restored" in e]
    assert len(events) == 2
    (t_silent, silent), (t_back, back) = events
    assert 32.0 <= t_silent <= 32.2 and "link silence" in silent
    assert 35.0 <= t_back <= 35.2 and "resuming" in back
    assert summary(result)["finished"]


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path: Path) -> None:
    logs = []
    for name, seed in (("a", "7"), ("b", "7"), ("c", "8")):
        log = tmp_path / f"{name}.jsonl"
        proc = run_cli(
            "simulate",
            "templates/laghetti_campo.yaml",
            "--scenario",
            "templates/scenarios/silence.yaml",
            "--seed",
            seed,
            "--log",
            str(log),
            "--max-time",
            "300",
        )
        # Cut short by the time limit: the vehicle sent home in time to be back by then,
        # exit 1, the log kept whole.
        assert proc.returncode == 1, proc.stderr
        assert "cut short by the time budget (--max-time 300 s)" in proc.stderr
        logs.append(log.read_bytes())
        recs = [json.loads(line) for line in log.read_text().splitlines()]
        assert "time budget (--max-time 300 s): headed home" in log.read_text()
        assert recs[-1]["t"] <= 300.0
        # Home: the last record is done, or carries the change to done (its sample came
        # before the navigation message of the same instant).
        assert recs[-1]["phase"] == "done" or "-> done" in recs[-1].get("event", "")
        assert not (tmp_path / f"{name}.jsonl.part").exists()
    assert logs[0] == logs[1]
    assert logs[0] != logs[2]


def test_simulate_cli_writes_log_summary_plot(tmp_path: Path) -> None:
    log, summ, png = tmp_path / "run.jsonl", tmp_path / "run.json", tmp_path / "run.png"
    patches = tmp_path / "run.geojson"
    proc = run_cli(
        "simulate",
        "templates/laghetti_campo.yaml",
        "--scenario",
        "templates/scenarios/round.yaml",
        "--log",
        str(log),
        "--summary",
        str(summ),
        "--plot",
        str(png),
        "--patches",
        str(patches),
    )
    assert proc.returncode == 0, proc.stderr
    assert "patch 0 estimate" in proc.stdout and "IoU" in proc.stdout
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert {"t", "lat", "lon", "depth", "yaw_deg", "state", "phase", "c", "wp"} <= set(records[0])
    assert records[1]["t"] == pytest.approx(0.1)
    assert any("event" in r and "upload" in r["event"] for r in records)
    assert "RUNNING" in {r["state"] for r in records}
    # IDLE -> READY -> RUNNING, each command answered a round trip (0.2 s) later.
    first = "; ".join(r.get("event", "") for r in records if r["t"] <= 1.0)
    # The lake's lawnmower: 12 lines, 24 waypoints and the first minute's legs cut (the
    # current is not known yet: 19 more), uploaded whole before the start.
    assert "exploration: 12 transects 6 m apart; upload 43 waypoints" in first
    assert first.index("upload") < first.index("start")
    assert records[0]["state"] == "IDLE" and records[10]["state"] == "RUNNING"
    doc = json.loads(summ.read_text())
    for key in ("phase_durations_s", "path_length_m", "detection_t_s", "circumnavigation", "score"):
        assert key in doc
    explored = doc["exploration"]
    assert explored["duration_s"] == doc["phase_durations_s"]["explore"]
    assert 0.85 <= explored["area_coverage"] <= 1.0  # the patch itself is gone round, not crossed
    assert explored["lawnmower_estimate_s"] == pytest.approx(1806.2, abs=1.0)
    assert "exploration" in proc.stdout and "lawnmower" in proc.stdout
    for key in (
        "contour_coverage",
        "mean_distance_m",
        "max_intrusion_m",
        "time_outside_area_s",
        "final_distance_to_recovery_m",
    ):
        assert key in doc["score"]
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    # The patch as the deliverable: one Feature, scored against the true soglia region.
    features = json.loads(patches.read_text())["features"]
    (patch,) = [f for f in features if f["properties"]["role"] == "patch"]
    props = patch["properties"]
    assert patch["geometry"]["type"] == "Polygon" and props["completed"]
    assert 150 < props["area_m2"] < 260 and props["drift_mps"] is None  # true: 205 m2
    lon, lat = props["centroid"]
    assert abs(lat - 43.70615) < 2e-5 and abs(lon - 10.47549) < 3e-5
    (score,) = doc["score"]["patches"]
    assert score["iou"] >= 0.9 and score["hausdorff_m"] <= 2.0 and abs(score["area_error"]) <= 0.1
    # show draws it over the area; backup plans the offline circumnavigation round it.
    shown = run_cli("show", str(patches), "-o", str(tmp_path / "patches.png"))
    assert shown.returncode == 0, shown.stderr
    assert "patch 0" in shown.stdout and (tmp_path / "patches.png").stat().st_size > 20_000
    backup = run_cli(
        "backup",
        "templates/laghetti_campo.yaml",
        "--patch-geojson",
        str(patches),
        "--margin",
        "3",
        "--start",
        "43.70600,10.47500",
        "-o",
        str(tmp_path / "backup.plan"),
        "--plot",
        str(tmp_path / "backup.png"),
    )
    assert backup.returncode == 0, backup.stderr
    wrong = run_cli(
        "backup",
        "templates/laghetti_campo.yaml",
        "--patch-geojson",
        str(patches),
        "--patch-index",
        "3",
        "--margin",
        "3",
        "--start",
        "43.70600,10.47500",
        "-o",
        str(tmp_path / "other.plan"),
    )
    assert wrong.returncode == 1 and "--patch-index 3 is out of range" in wrong.stderr
    again = run_cli(
        "simulate",
        "templates/laghetti_campo.yaml",
        "--scenario",
        "templates/scenarios/round.yaml",
        "--log",
        str(log),
    )
    assert again.returncode == 1 and "--force" in again.stderr


@pytest.mark.parametrize("name", sorted(p.name for p in (DATA / "bad_scenarios").glob("*.yaml")))
def test_bad_scenario_exit_1_with_the_key(name: str, tmp_path: Path) -> None:
    path = f"tests/data/bad_scenarios/{name}"
    proc = run_cli(
        "simulate",
        "templates/laghetti_campo.yaml",
        "--scenario",
        path,
        "--log",
        str(tmp_path / "x.jsonl"),
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert any(line.startswith(path) for line in proc.stderr.splitlines()), proc.stderr
    assert not (tmp_path / "x.jsonl").exists()


def test_a_fast_vehicle_comes_home_slowly_enough_to_stop_there(lake: Params) -> None:
    """At 1.5 m/s the vehicle coasts 4.5 m after the mission manager's last waypoint (at
    0.25 m/s2): the way home ends at a speed that stops it within ARRIVAL_COAST_M; at
    Zeno's 0.5 m/s the list is the plain one."""
    from zenomission.estimate import vehicle_model
    from zenomission.geo import FastFrame
    from zenomission.mission import Waypoint
    from zenomission.planning.planner import ARRIVAL_COAST_M, Planner
    from zenomission.sim.vehicle import State, Vehicle

    class Quiet:
        def replace(self, *args: object, **kwargs: object) -> None: ...

    fast = dataclasses.replace(lake, speed_mps=1.5)
    planner = Planner(fast, RobustTracker(), Quiet(), lambda t, s: None)  # type: ignore[arg-type]
    v = lake.area.vertices_local_m
    planner.pos_local = (float(v.mean(axis=0)[0]), float(v.mean(axis=0)[1]))
    far = (float(v[0][0] + 0.3 * (v[2][0] - v[0][0])), float(v[0][1] + 0.3 * (v[2][1] - v[0][1])))
    home = planner.arriving([far])
    # Braking from 1.5 to 0.5 m/s takes 4 m (plus 1 m of acceptance): a waypoint there.
    assert [w.speed_mps for w in home] == [1.5, 0.5]
    frame = FastFrame(lake.area.frame)

    def stop_past_m(waypoints: tuple[Waypoint, ...]) -> float:
        n0, e0 = frame.local2ned(*planner.pos_local)
        end = frame.ll2ned(*waypoints[-1].ll)
        vehicle = Vehicle(frame.ll2ned, n0, e0, model=vehicle_model(fast))
        vehicle.yaw = float(np.arctan2(end[1] - e0, end[0] - n0))
        vehicle.speed = 1.5
        vehicle.upload(waypoints)
        vehicle.start()
        for _ in range(3000):
            vehicle.advance(0.1)
            if vehicle.state is State.COMPLETED and vehicle.speed == 0.0:
                break
        return float(np.hypot(vehicle.n - end[0], vehicle.e - end[1]))

    assert stop_past_m(home) <= ARRIVAL_COAST_M + 0.1
    assert stop_past_m(planner.waypoints([far])) > 3.0
    zeno = Planner(lake, RobustTracker(), Quiet(), lambda t, s: None)  # type: ignore[arg-type]
    zeno.pos_local = planner.pos_local
    assert zeno.arriving([far]) == zeno.waypoints([far])
