"""The online exploration against the ``transects`` plan: on each bench area with no
patch, the mission takes at most 1.10 x the lawnmower's estimate and its true path
comes within r of >= 95 % of the area; clessidra-rombo stays available."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import bench_summary
from zenomission.bench.families import write_suite
from zenomission.estimate import estimate_duration_s, vehicle_model
from zenomission.params import load_params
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
