"""The navigation offset measured at the launch point, and the planner corrected by it."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, run_cli
from zenomission.geo import FastFrame
from zenomission.mission import Waypoint
from zenomission.params import Params, load_params
from zenomission.planning.command import CommandStats
from zenomission.planning.launch import LAUNCH_FIXES, LaunchOffset, Shifted
from zenomission.planning.robust import RobustTracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import NavError, require_scenario
from zenomission.sim.score import summary

SMALL = ROOT / "tests/data/small/small.yaml"


def _small(**changes: object) -> Params:
    params = load_params(SMALL).params
    assert params is not None
    return dataclasses.replace(params, **changes)  # type: ignore[arg-type]


def test_the_offset_is_the_mean_of_the_fixes_over_the_launch_period() -> None:
    offset = LaunchOffset((10.0, 20.0), within_m=3.0)
    rng = np.random.default_rng(3)
    notes = []
    k = 0
    while offset.measuring:
        n, e = 10.0 + 1.5 + rng.normal(0, 0.3), 20.0 - 1.0 + rng.normal(0, 0.3)
        notes.append(offset.add_fix(0.1 * k, n, e))
        k += 1
    assert k == LAUNCH_FIXES
    assert all(x is None for x in notes[:-1])
    assert notes[-1] is not None and "navigation offset at launch" in notes[-1]
    assert offset.ne_m == pytest.approx((1.5, -1.0), abs=0.1)
    assert offset.correct(11.5, 19.0) == pytest.approx((10.0, 20.0), abs=0.1)


def test_an_offset_larger_than_the_uncertainty_is_not_a_launch_there() -> None:
    offset = LaunchOffset((0.0, 0.0), within_m=2.0)
    notes = [offset.add_fix(0.1 * k, 3.0, 0.0) for k in range(50)]
    assert notes[-1] is not None and "no navigation offset measured" in notes[-1]
    assert not offset.measuring and offset.ne_m == (0.0, 0.0)
    assert offset.add_fix(10.0, 0.0, 0.0) is None
    # Told nothing of the navigation (nav_uncertainty_m 0), nothing is measured at all.
    assert not LaunchOffset((0.0, 0.0), within_m=0.0).measuring


def test_a_vehicle_carried_off_by_the_water_is_measured_where_it_was_let_go() -> None:
    offset = LaunchOffset((0.0, 0.0), within_m=2.0)
    rng = np.random.default_rng(5)
    for k in range(50):
        t = 0.1 * k
        offset.add_fix(t, 2.0 + 0.1 * t + rng.normal(0, 0.2), -0.07 * t + rng.normal(0, 0.2))
    assert offset.ne_m == pytest.approx((2.0, 0.0), abs=0.15)


class _Recorder:
    def __init__(self) -> None:
        self.lists: list[Sequence[Waypoint]] = []
        self.stats = CommandStats()

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        self.lists.append(waypoints)


def test_waypoints_are_shifted_into_the_vehicles_navigation() -> None:
    params = _small()
    fast = FastFrame(params.area.frame)
    offset = LaunchOffset((0.0, 0.0), within_m=5.0)
    offset.ne_m = (2.0, -1.0)
    inner = _Recorder()
    shifted = Shifted(inner, offset, fast)  # type: ignore[arg-type]
    lat, lon = fast.ned2ll(5.0, 5.0)
    shifted.replace([Waypoint(lat, lon, 1.5, 0.4, name="P0")])
    (got,) = inner.lists[0]
    assert fast.ll2ned(*got.ll) == pytest.approx((7.0, 4.0), abs=1e-6)
    assert (got.depth_m, got.speed_mps, got.name) == (1.5, 0.4, "P0")
    assert shifted.stats is inner.stats  # the rest is the wrapped commander's


def _biased_run(correct: bool) -> tuple[dict[str, object], object]:
    """The small area's round patch with a GPS 1.5 m north and 1 m west of the truth, the
    vehicle launched at the recovery point, the operator telling a 2.5 m uncertainty."""
    scen, _ = require_scenario(ROOT / "tests/data/small/round.yaml")
    params = _small(nav_uncertainty_m=2.5, correct_launch_offset=correct)
    world = dataclasses.replace(scen, start_ll_deg=None, nav=NavError((1.5, -1.0), 0.2, 0.0))
    result = simulate(params, world, RobustTracker(), max_time_s=900)
    return summary(result), result


def test_a_gps_offset_measured_at_the_launch_brings_the_vehicle_home_and_the_patch_in_place() -> (
    None
):
    doc, result = _biased_run(correct=True)
    events = [e for _, e in result.event_list]  # type: ignore[attr-defined]
    assert any(e.startswith("navigation offset at launch 1.8") for e in events), events[:5]
    assert doc["launch_offset_ne_m"] == pytest.approx([1.5, -1.0], abs=0.1)
    assert doc["finished"]
    score = doc["score"]
    assert isinstance(score, dict)
    assert score["final_distance_to_recovery_m"] <= 2.0, score
    assert score["max_outside_m"] <= 0.5 and score["max_intrusion_m"] <= 1.0, score
    plain, _ = _biased_run(correct=False)
    assert plain["launch_offset_ne_m"] is None
    plain_score = plain["score"]
    assert isinstance(plain_score, dict)
    # Without the correction the vehicle holds where it believes the point is: further off,
    # and the patch it maps sits where the GPS put it.
    assert (
        plain_score["final_distance_to_recovery_m"] >= score["final_distance_to_recovery_m"] + 1.0
    )
    best = max(p["iou"] for p in score["patches"])
    plain_best = max(p["iou"] for p in plain_score["patches"])
    assert best >= plain_best + 0.05, (best, plain_best)


def test_launch_and_its_switch_are_checked_like_every_key(tmp_path: Path) -> None:
    text = SMALL.read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "launch: [43.716, 10.4757]\ncorrect_launch_offset: maybe\n")
    proc = run_cli("validate", str(bad))
    assert proc.returncode == 1
    assert "launch: is 1" in proc.stderr and "m outside the work area" in proc.stderr, proc.stderr
    assert "correct_launch_offset: is" in proc.stderr and "true or false" in proc.stderr
    assert "Traceback" not in proc.stderr
    good = tmp_path / "good.yaml"
    good.write_text(text + "launch: [43.70600, 10.47529]\n")
    params = load_params(good).params
    assert params is not None and params.launch_ll_deg == (43.70600, 10.47529)
    assert params.correct_launch_offset
    assert _small().launch_ll_deg == _small().recovery_ll_deg
