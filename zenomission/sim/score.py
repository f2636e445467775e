"""Scoring a run against the scenario's true field, and the run's summary.

The true contour is the level ``soglia x 100`` percent of the field (the planner tracks
pollutant x reliability >= soglia; with full reliability that is this level), taken at
the middle of the circumnavigation (or at the end of the run when there was none), on
a grid of at most 800 x 800 points over the work area, clipped to the area. Time
outside the area counts from the first record inside it (launch points are usually on
the shore). Geometry is in NED metres, x = east, y = north.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import contourpy
import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon

from zenomission.geo import FloatArray
from zenomission.sim.run import RunResult

SAMPLE_STEP_M = 0.25


def area_polygon_en(result: RunResult) -> Polygon:
    """The work area in (east, north) metres of the run's NED frame."""
    area = result.params.area
    pts = [area.frame.local2ned(a, b) for a, b in area.vertices_local_m]
    return Polygon([(float(e), float(n)) for n, e in pts])


def true_contours(
    result: RunResult, level_pct: float, t_s: float, grid_max: int = 800
) -> list[FloatArray]:
    """Lines (each (N, 2) east, north) of the true field at ``level_pct`` at ``t_s``."""
    assert result.field_ is not None
    poly = area_polygon_en(result)
    x0, y0, x1, y1 = poly.bounds
    step = max(SAMPLE_STEP_M, max(x1 - x0, y1 - y0) / grid_max)
    xs = np.arange(x0 - step, x1 + 2 * step, step)
    ys = np.arange(y0 - step, y1 + 2 * step, step)
    ee, nn = np.meshgrid(xs, ys)
    z = result.field_.value(nn, ee, t_s)
    if z.max() < level_pct:
        return []
    lines = contourpy.contour_generator(xs, ys, z).lines(level_pct)
    return [np.asarray(line) for line in lines if len(line) >= 2]


def path_en(result: RunResult) -> FloatArray:
    """(N, 2) east, north of every record."""
    return np.column_stack([result.e, result.n]) if result.t else np.zeros((0, 2))


def score(result: RunResult) -> dict[str, Any]:
    """The run scored against the true field (see the module docstring)."""
    params = result.params
    level = 100.0 * params.soglia
    outcome = result.planner.outcome if result.planner else None
    t_end = result.t[-1] if result.t else 0.0
    if outcome and outcome.circumnavigation_start_t_s is not None:
        t_mid = 0.5 * (
            outcome.circumnavigation_start_t_s + (outcome.circumnavigation_end_t_s or t_end)
        )
    else:
        t_mid = t_end
    poly = area_polygon_en(result)
    path = path_en(result)
    track = LineString(path) if len(path) >= 2 else (Point(path[0]) if len(path) else None)
    dt = 1.0 / (len(result.t) / t_end) if t_end > 0 and result.t else 0.0
    inside = (
        shapely.contains_xy(poly.buffer(1e-6), path[:, 0], path[:, 1])
        if len(path)
        else np.array([], bool)
    )
    out: dict[str, Any] = {
        "level_pct": level,
        "contour_at_t_s": round(t_mid, 1),
        "time_outside_area_s": round(float((~inside).sum()) * dt, 1),
    }
    rec = result.params.area.frame.local2ned(
        *result.params.area.to_local(result.params.recovery_ll_deg)
    )
    if len(path):
        out["final_distance_to_recovery_m"] = round(
            math.hypot(path[-1][0] - float(rec[1]), path[-1][1] - float(rec[0])), 2
        )
    lines = true_contours(result, level, t_mid)
    clipped = shapely.intersection(MultiLineString(lines), poly) if lines else None
    length = float(clipped.length) if clipped is not None else 0.0
    out["contour_length_m"] = round(length, 1)
    if clipped is None or length == 0 or track is None:
        out.update(
            contour_coverage=None, mean_distance_m=None, p95_distance_m=None, max_intrusion_m=0.0
        )
        return out
    near = shapely.intersection(clipped, track.buffer(params.radius_m, quad_segs=8))
    out["contour_coverage"] = round(float(near.length) / length, 4)
    n_samples = max(2, int(length / SAMPLE_STEP_M))
    samples = shapely.line_interpolate_point(
        shapely.line_merge(clipped), np.linspace(0, 1, n_samples), normalized=True
    )
    dist = shapely.distance(samples, track)
    out["mean_distance_m"] = round(float(np.mean(dist)), 3)
    out["p95_distance_m"] = round(float(np.percentile(dist, 95)), 3)
    assert result.field_ is not None
    c_true = result.field_.value_track(result.n, result.e, result.t)
    deep = c_true >= level
    if deep.any():
        contour_lines = MultiLineString(lines)
        depths = shapely.distance(shapely.points(path[deep]), contour_lines)
        out["max_intrusion_m"] = round(float(depths.max()), 3)
    else:
        out["max_intrusion_m"] = 0.0
    return out


def summary(result: RunResult) -> dict[str, Any]:
    """The run's summary: phases, path, detection, circumnavigation, and its score."""
    period = (result.t[1] - result.t[0]) if len(result.t) > 1 else 0.0
    phases = Counter(result.phase)
    path = path_en(result)
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    outcome = result.planner.outcome if result.planner else None
    doc: dict[str, Any] = {
        "scenario": result.scenario.name,
        "params": result.params.source,
        "tracker": result.tracker,
        "seed": result.seed,
        "duration_s": round(result.t[-1], 1) if result.t else 0.0,
        "timed_out": result.timed_out,
        "phase_durations_s": {
            p: round(phases[p] * period, 1)
            for p in ("explore", "approach", "circumnavigate", "reverse", "return", "done")
            if phases[p]
        },
        "path_length_m": round(length, 1),
        "patch_found": bool(outcome and outcome.patch_found),
        "detection_t_s": outcome.detection_t_s if outcome else None,
        "circumnavigation": {
            "start_t_s": outcome.circumnavigation_start_t_s if outcome else None,
            "end_t_s": outcome.circumnavigation_end_t_s if outcome else None,
            "completed": bool(outcome and outcome.circumnavigation_completed),
        },
        "finished": bool(outcome and outcome.finished),
        "notes": list(outcome.notes) if outcome else [],
        "events": len(result.event_list),
        "score": score(result),
    }
    return doc
