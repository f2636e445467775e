"""One benchmark mission: run it and reduce it to the metrics of the report."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from zenomission.errors import InputError
from zenomission.params import Params, load_params
from zenomission.planning.trackers import make_tracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import Scenario, nav_error_claim_m, require_scenario
from zenomission.sim.score import summary

#: A mission has this much simulated time per square metre of area, plus a base (s).
TIME_PER_M2_S = 0.6
BASE_TIME_S = 2400.0


def family_of(scenario_path: Path) -> str:
    """``round_3.yaml`` -> ``round``."""
    return scenario_path.stem.rsplit("_", 1)[0]


def told(params: Params, scen: Scenario, max_time_s: float) -> Params:
    """The parameters of an operator who heeds ``validate --scenario``: the planner is told
    the sensor's lag, how wrong the navigation may be over ``max_time_s`` (s), the
    strongest current, and where the vehicle is launched (the team stands there)."""
    return dataclasses.replace(
        params,
        launch_ll_deg=scen.start_ll_deg or params.launch_ll_deg,
        sensor_lag_s=scen.lag_s,
        max_current_mps=max(
            params.max_current_mps, math.ceil(100 * math.hypot(*scen.current_ne_mps)) / 100
        ),
        nav_uncertainty_m=max(
            params.nav_uncertainty_m, math.ceil(10 * nav_error_claim_m(scen, max_time_s)) / 10
        ),
    )


def run_mission(
    params_path: str,
    scenario_path: str,
    tracker: str,
    exploration: str | None = None,
    autopilot: str = "zeno",
) -> dict[str, Any]:
    """Run one mission with ``tracker`` (exploring with ``exploration``, default the
    tracker's own) on ``autopilot`` (``zeno`` or ``ardupilot``) and return its metrics
    (one CSV row)."""
    params = load_params(params_path).params
    if params is None:
        raise InputError(f"{params_path}: not a usable parameter file")
    scen, _ = require_scenario(scenario_path)
    max_time = BASE_TIME_S + TIME_PER_M2_S * params.area.area_m2
    params = told(params, scen, max_time)
    result = simulate(
        params, scen, make_tracker(tracker, exploration), max_time_s=max_time, autopilot=autopilot
    )
    doc = summary(result)
    sc = doc["score"]
    circ = doc["circumnavigation"]
    has_contour = bool(sc.get("contour_length_m"))
    coverage = sc.get("contour_coverage")
    if has_contour:
        completed = bool(coverage is not None and coverage >= 0.95)
    else:
        completed = bool(doc["finished"] and not doc["patch_found"])
    circ_time = None
    ratio = None
    if circ["start_t_s"] is not None and circ["end_t_s"] is not None and has_contour:
        circ_time = circ["end_t_s"] - circ["start_t_s"]
        lower = sc["contour_length_m"] / params.speed_mps
        ratio = circ_time / lower if lower > 0 else None
    final = sc.get("final_distance_to_recovery_m", math.inf)
    explore = doc["exploration"]
    lawnmower = explore["lawnmower_estimate_s"]
    # The least a mission can take: a lawnmower, and each contour once at the tracking speed.
    least = (
        lawnmower + (sc.get("contour_length_m") or 0.0) / params.contour_speed_mps
        if lawnmower
        else None
    )
    return {
        "area": Path(params_path).name.removesuffix(".params.yaml"),
        "family": family_of(Path(scenario_path)),
        "scenario": Path(scenario_path).stem,
        "tracker": tracker,
        "completed": completed,
        "coverage": coverage,
        "mean_distance_m": sc.get("mean_distance_m"),
        "p95_distance_m": sc.get("p95_distance_m"),
        "max_intrusion_m": sc.get("max_intrusion_m", 0.0),
        "time_outside_area_s": sc.get("time_outside_area_s", 0.0),
        "max_outside_m": sc.get("max_outside_m", 0.0),
        "circumnavigation_s": None if circ_time is None else round(circ_time, 1),
        "circ_over_lower_bound": None if ratio is None else round(ratio, 3),
        "mission_time_s": doc["duration_s"],
        "return_reached": bool(doc["finished"] and final <= 2.0),
        "final_distance_m": None if math.isinf(final) else final,
        "timed_out": doc["timed_out"],
        "detection_t_s": doc["detection_t_s"],
        "exploration_s": explore["duration_s"],
        "area_coverage": explore["area_coverage"],
        "lawnmower_s": lawnmower,
        "mission_over_least": round(doc["duration_s"] / least, 3) if least else None,
        # One value per completed circumnavigation, ";"-joined (see report._values).
        **{
            column: ";".join(
                str(q[key])
                for p, q in zip(doc["patches"], sc["patches"], strict=True)
                if p["completed"] and q.get(key) is not None
            )
            for column, key in (
                ("patch_iou", "iou"),
                ("patch_hausdorff_m", "hausdorff_m"),
                ("patch_area_error", "area_error"),
            )
        },
    }
