"""Scoring a run against the scenario's true field, and the run's summary.

The true contour is the level ``soglia x 100`` percent of the field (the planner tracks
pollutant x reliability >= soglia; with full reliability that is this level), taken at
the middle of the circumnavigation (or at the end of the run when there was none), on
a grid of at most 800 x 800 points over the work area, clipped to the area. Time
outside the area counts from the first record inside it (launch points are usually on
the shore). Geometry is in NED metres, x = east, y = north.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections import Counter
from typing import Any

import contourpy
import numpy as np
import shapely
from shapely.geometry import MultiLineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from zenomission.collector import collector_paused
from zenomission.errors import ZenoError
from zenomission.geo import FloatArray
from zenomission.params import Params
from zenomission.perception.patch import filled_region
from zenomission.record import RunResult
from zenomission.sim.field import representatives

SAMPLE_STEP_M = 0.25


def area_polygon_en(result: RunResult) -> Polygon:
    """The work area in (east, north) metres of the run's NED frame."""
    area = result.params.area
    pts = [area.frame.local2ned(a, b) for a, b in area.vertices_local_m]
    return Polygon([(float(e), float(n)) for n, e in pts])


def true_contours(
    result: RunResult,
    level_pct: float,
    t_s: float,
    grid_max: int = 800,
    within_en_m: tuple[FloatArray, FloatArray] | None = None,
) -> list[FloatArray]:
    """Lines (each (N, 2) east, north) of the true field at ``level_pct`` at ``t_s``.

    With ``within_en_m`` (the (east, north) m corners, low and high, of a rectangle), only
    the grid's cells over that rectangle: the same points of the same lines, those that
    lie within the cells (a contour's points are where it crosses a cell's edge, worked
    out from that edge's two corners alone)."""
    assert result.field_ is not None
    poly = area_polygon_en(result)
    x0, y0, x1, y1 = poly.bounds
    step = max(SAMPLE_STEP_M, max(x1 - x0, y1 - y0) / grid_max)
    xs = np.arange(x0 - step, x1 + 2 * step, step)
    ys = np.arange(y0 - step, y1 + 2 * step, step)
    if within_en_m is not None:
        xs = _covering(xs, float(within_en_m[0][0]), float(within_en_m[1][0]))
        ys = _covering(ys, float(within_en_m[0][1]), float(within_en_m[1][1]))
    ee, nn = np.meshgrid(xs, ys)
    z = result.field_.value_for_level(nn, ee, t_s, level_pct)
    if z.max() < level_pct:
        return []
    lines = contourpy.contour_generator(xs, ys, z).lines(level_pct)
    return [np.asarray(line) for line in lines if len(line) >= 2]


def _covering(axis: FloatArray, lo: float, hi: float) -> FloatArray:
    """The stretch of a grid axis (increasing, m) that covers ``lo``..``hi`` (as much of it
    as the axis does), two points at least."""
    i0 = max(0, int(np.searchsorted(axis, lo, side="right")) - 1)
    i1 = min(len(axis), int(np.searchsorted(axis, hi, side="left")) + 1)
    return axis[i0 : max(i1, i0 + 2)]


def true_region_local(result: RunResult, level_pct: float, t_s: float) -> BaseGeometry:
    """Where the true field is at or above ``level_pct`` at ``t_s``, in Local metres
    (a, b) of the work area, clipped to it (grid as :func:`true_contours`)."""
    assert result.field_ is not None
    area = result.params.area
    x0, y0, x1, y1 = area.polygon.bounds
    step = max(SAMPLE_STEP_M, max(x1 - x0, y1 - y0) / 800)
    xs = np.arange(x0 - step, x1 + 2 * step, step)
    ys = np.arange(y0 - step, y1 + 2 * step, step)
    aa, bb = np.meshgrid(xs, ys)
    nn, ee = area.frame.local2ned(aa, bb)
    z = result.field_.value_for_level(nn, ee, t_s, level_pct)
    return filled_region(xs, ys, z, level_pct).intersection(area.polygon)


#: Parts of the true region smaller than this (m2) are no patch to score an estimate against.
MIN_PART_M2 = 0.01


def patch_scores(result: RunResult) -> list[dict[str, Any]]:
    """Each patch estimate against the true soglia region at the middle of its
    circumnavigation (the part of it that the estimate overlaps, or the nearest part):
    intersection over union, Hausdorff distance (m) and area error (fraction of the true
    area)."""
    if result.field_ is None or result.planner is None:
        return []
    level = 100.0 * result.params.soglia
    out = []
    for est in result.planner.patch_estimates:
        truth = true_region_local(result, level, 0.5 * (est.t_start_s + est.t_end_s))
        out.append(estimate_score(est.region_m, truth))
    return out


def estimate_score(estimate: BaseGeometry, truth: BaseGeometry) -> dict[str, Any]:
    """One patch estimate (Local m) against the true region: against the parts of it that
    the estimate touches, or else the nearest part (IoU, Hausdorff m, area error)."""
    # Pieces of no area that clipping to the work area leaves (lines, points, slivers)
    # would make any estimate touching one look thousands of times too large.
    parts = [g for g in getattr(truth, "geoms", [truth]) if g.area > MIN_PART_M2]
    if not parts:
        return {"iou": 0.0, "hausdorff_m": None, "area_error": None}
    touching = [g for g in parts if g.intersects(estimate)]
    mine = unary_union(touching) if touching else min(parts, key=lambda g: g.distance(estimate))
    union = mine.union(estimate).area
    return {
        "iou": round(float(mine.intersection(estimate).area / union), 4) if union > 0 else 0.0,
        "hausdorff_m": round(float(shapely.hausdorff_distance(mine, estimate)), 3),
        "area_error": round(float(estimate.area / mine.area - 1.0), 4),
        "true_area_m2": round(float(mine.area), 1),
    }


def path_en(result: RunResult) -> FloatArray:
    """(N, 2) east, north of every record."""
    if not result.t:
        return np.zeros((0, 2))
    _, n, e = result.arrays()
    return np.column_stack([e, n])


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
    track = len(path) > 0
    dt = 1.0 / (len(result.t) / t_end) if t_end > 0 and result.t else 0.0
    inside = (
        shapely.contains_xy(poly.buffer(1e-6), path[:, 0], path[:, 1])
        if len(path)
        else np.array([], bool)
    )
    # The launch point is usually on the shore: count only after the vehicle first got in.
    entered = int(np.argmax(inside)) if inside.any() else len(inside)
    out: dict[str, Any] = {
        "level_pct": level,
        "contour_at_t_s": round(t_mid, 1),
        "time_outside_area_s": round(float((~inside[entered:]).sum()) * dt, 1),
        "max_outside_m": _max_outside_m(poly, path[entered:][~inside[entered:]]),
    }
    rec = result.params.area.frame.local2ned(
        *result.params.area.to_local(result.params.recovery_ll_deg)
    )
    if len(path):
        out["final_distance_to_recovery_m"] = round(
            math.hypot(path[-1][0] - float(rec[1]), path[-1][1] - float(rec[0])), 2
        )
    if result.field_ is None:  # no simulated world: nothing true to score against
        out.update(
            contour_length_m=None,
            contour_coverage=None,
            mean_distance_m=None,
            p95_distance_m=None,
            max_intrusion_m=None,
        )
        return out
    lines = true_contours(result, level, t_mid)
    clipped = shapely.intersection(MultiLineString(lines), poly) if lines else None
    length = float(clipped.length) if clipped is not None else 0.0
    out["contour_length_m"] = round(length, 1)
    if clipped is None or length == 0 or not track:
        out.update(
            contour_coverage=None, mean_distance_m=None, p95_distance_m=None, max_intrusion_m=0.0
        )
        return out
    # Distances to the track from points every SAMPLE_STEP_M along the contour; the track is
    # its records (5 cm apart at 0.5 m/s and 10 Hz), searched with an STR tree.
    n_samples = max(2, int(length / SAMPLE_STEP_M))
    parts = [g for g in getattr(clipped, "geoms", [clipped]) if g.length > 0]
    samples = np.concatenate(
        [
            shapely.get_coordinates(
                shapely.line_interpolate_point(
                    g, np.linspace(0, g.length, max(2, int(n_samples * g.length / length)))
                )
            )
            for g in parts
        ]
    )
    dist = _nearest_m(samples, path)
    out["contour_coverage"] = round(float(np.mean(dist <= params.radius_m)), 4)
    out["mean_distance_m"] = round(float(np.mean(dist)), 3)
    out["p95_distance_m"] = round(float(np.percentile(dist, 95)), 3)
    # A field that does not drift has the same contour at every time: drawn once.
    still = tuple(result.field_.drift_ne_mps) == (0.0, 0.0)
    out["max_intrusion_m"] = round(max_intrusion(result, level, lines=lines if still else None), 3)
    return out


def max_intrusion(
    result: RunResult,
    level_pct: float,
    bin_s: float = 30.0,
    lines: list[FloatArray] | None = None,
) -> float:
    """Deepest the vehicle went inside the true level (m): for each record inside it, the
    distance to the level's contour at that time (contours every ``bin_s`` seconds; a
    field that does not drift has one contour for the whole run: ``lines``, if the caller
    has drawn it)."""
    assert result.field_ is not None
    t, n, e = result.arrays()
    deep = np.flatnonzero(result.field_.at_or_above(n, e, t, level_pct))
    if len(deep) == 0:
        return 0.0
    path = path_en(result)
    if tuple(result.field_.drift_ne_mps) == (0.0, 0.0):
        groups = [(0.0, deep)]
    else:
        bins = np.floor(t[deep] / bin_s).astype(int)
        groups = [((b + 0.5) * bin_s, deep[bins == b]) for b in np.unique(bins)]
    worst = 0.0
    for t_s, idx in groups:
        if lines is None:
            worst = max(worst, _deepest_at(result, level_pct, t_s, path[idx]))
        elif lines:
            worst = max(worst, _farthest_m(np.concatenate(lines), path[idx]))
    return worst


#: The true contour of a drifting field is drawn first over the points inside it and this
#: margin (m) round them: what the whole area's contour gives, wherever none is deeper.
WINDOW_MARGIN_M = 5.0


def _deepest_at(result: RunResult, level_pct: float, t_s: float, deep_en_m: FloatArray) -> float:
    """The largest distance (m) from one of ``deep_en_m`` ((N, 2) east, north m, inside the
    level at ``t_s``) to the true contour at ``t_s`` (0 with no contour): the contour over
    their rectangle widened by WINDOW_MARGIN_M first; it holds every point of the
    whole contour within that margin of them, so a largest distance within the margin is
    the whole contour's too; else the whole contour."""
    lo, hi = deep_en_m.min(axis=0) - WINDOW_MARGIN_M, deep_en_m.max(axis=0) + WINDOW_MARGIN_M
    near = true_contours(result, level_pct, t_s, within_en_m=(lo, hi))
    if near:
        deepest = _farthest_m(np.concatenate(near), deep_en_m)
        if deepest <= WINDOW_MARGIN_M:
            return deepest
    whole = true_contours(result, level_pct, t_s)
    return _farthest_m(np.concatenate(whole), deep_en_m) if whole else 0.0


def _nearest_in(tree: shapely.STRtree, points: np.ndarray) -> FloatArray:
    """For each of ``points`` (shapely points, m), the distance (m) to the nearest of
    ``tree``."""
    return tree.query_nearest(points, return_distance=True, all_matches=False)[1]


def _nearest_m(pts_en_m: FloatArray, track_en_m: FloatArray, block: int = 16) -> FloatArray:
    """For each of ``pts_en_m`` ((M, 2) m), the distance (m) to the nearest point of
    ``track_en_m`` (consecutive points of a track, (N, 2) m): the same floats as searching
    every point, searching only the stretches of the track that can hold a nearest one
    (a point no farther from ``pts_en_m`` than the farthest of their distances to every
    ``block``-th point of the track, give or take the way to that point)."""
    keep = np.arange(len(track_en_m))
    pts = shapely.points(pts_en_m)  # made once: a point costs more than its three queries
    if len(track_en_m) >= 2 * block and len(pts_en_m):
        rep, picked = representatives(len(track_en_m), block)
        every = shapely.points(track_en_m[picked])
        upper = _nearest_in(shapely.STRtree(every), pts)
        d = np.empty(len(track_en_m))
        d[picked] = _nearest_in(shapely.STRtree(pts), every)
        away = np.hypot(*(track_en_m - track_en_m[rep]).T) * (1 + 1e-9) + 1e-9
        keep = np.flatnonzero(d[rep] - away <= float(upper.max()))
    return _nearest_in(shapely.STRtree(shapely.points(track_en_m[keep])), pts)


def _farthest_m(to_en_m: FloatArray, track_en_m: FloatArray, block: int = 16) -> float:
    """The largest distance (m) from a point of ``track_en_m`` (consecutive points of a
    track, (N, 2)) to the nearest of ``to_en_m``, the same float as measuring every point:
    measured at every ``block``-th point, then at the points that could be farther (a
    point is no farther than its representative's distance plus the way between them)."""
    tree = shapely.STRtree(shapely.points(to_en_m))
    if len(track_en_m) < 2 * block:
        return float(_nearest_in(tree, shapely.points(track_en_m)).max())
    rep, picked = representatives(len(track_en_m), block)
    d = np.full(len(track_en_m), -np.inf)
    d[picked] = _nearest_in(tree, shapely.points(track_en_m[picked]))
    best = float(d[picked].max())
    bound = d[rep] + np.hypot(*(track_en_m - track_en_m[rep]).T) * (1 + 1e-9) + 1e-9
    maybe = np.flatnonzero((bound >= best) & np.isneginf(d))
    if len(maybe):
        best = max(best, float(_nearest_in(tree, shapely.points(track_en_m[maybe])).max()))
    return best


def _max_outside_m(poly: Any, outside_en_m: np.ndarray) -> float:
    """Farthest (m) the points outside the area polygon are from it (0 if none)."""
    if not len(outside_en_m):
        return 0.0
    d = shapely.distance(poly, shapely.points(outside_en_m[:, 0], outside_en_m[:, 1]))
    return round(float(np.max(d)), 2)


@collector_paused()  # tens of thousands of shapely points, no cycles
def summary(result: RunResult) -> dict[str, Any]:
    """The run's summary: phases, path, detection, circumnavigation, and its score."""
    period = float(np.median(np.diff(result.arrays()[0]))) if len(result.t) > 1 else 0.0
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
        "stopped": result.stopped,
        "cut_short": result.planner.cut_short if result.planner else None,
        # The navigation's offset measured at the launch (m north, east), None if none was.
        "launch_offset_ne_m": _launch_offset(result),
        "unexplored_fraction": (
            round(result.planner.unexplored_fraction(), 4) if result.planner else None
        ),
        "patches": patch_figures(result),
        "exploration": exploration_figures(result),
        "score": {**score(result), "patches": patch_scores(result)},
    }
    if result.planner is not None:
        doc["commands"] = command_figures(result, phases)
    return doc


def _launch_offset(result: RunResult) -> list[float] | None:
    """The offset (m north, east) the planner took off every position, or None."""
    launch = result.planner.launch if result.planner else None
    if launch is None or launch.ne_m == (0.0, 0.0):
        return None
    return [round(launch.ne_m[0], 2), round(launch.ne_m[1], 2)]


def exploration_figures(result: RunResult) -> dict[str, Any]:
    """How long exploring took (s), the share of the work area within r of the true path
    while exploring (0..1), and what a lawnmower (``plan --pattern transects``, lines 2 r
    apart, from the same launch point to the recovery point) is estimated to take (s)."""
    params = result.params
    period = float(np.median(np.diff(result.arrays()[0]))) if len(result.t) > 1 else 0.0
    exploring = np.asarray(result.phase, dtype=object) == "explore"
    path = path_en(result)[exploring]
    poly = area_polygon_en(result)
    coverage = 0.0
    if len(path) > 1:
        # Thinned first (the records are 10 a second), by plain Douglas-Peucker: as close
        # to the whole track's figure as the topology-preserving kind (within 2e-3 of it
        # on 18 bench missions, both), at a seventh of the cost; a buffer needs no valid
        # line.
        swept = (
            shapely.LineString(path).simplify(0.05, preserve_topology=False).buffer(params.radius_m)
        )
        coverage = float(swept.intersection(poly).area / poly.area)
    lawnmower_s = None
    if result.t:
        frame = params.area.frame
        lat, lon = frame.local2geodetic(*frame.ned2local(result.n[0], result.e[0]))
        lawnmower_s = lawnmower_estimate_s(_lawnmower_key(params), (float(lat), float(lon)))
    explore_s = round(float(exploring.sum()) * period, 1)
    return {
        "duration_s": explore_s,
        "area_coverage": round(coverage, 4),
        "lawnmower_estimate_s": lawnmower_s,
        "over_lawnmower": round(explore_s / lawnmower_s, 3) if lawnmower_s else None,
    }


def _lawnmower_key(params: Params) -> Params:
    """``params`` with what the bench tells each mission's planner and a lawnmower does not
    depend on (the sensor's lag, the strongest current: :func:`zenomission.bench.runner.told`)
    set to their defaults: the same lawnmower, remembered once for all of an area's
    missions with the same launch point and navigation uncertainty, not once per mission
    (it was a fifth of a bench's CPU)."""
    return dataclasses.replace(params, sensor_lag_s=0.0, max_current_mps=0.0)


@functools.lru_cache(maxsize=64)
def lawnmower_estimate_s(params: Params, start_ll_deg: tuple[float, float]) -> float | None:
    """What ``plan --pattern transects`` (lines 2 r apart) from ``start_ll_deg`` (lat, lon)
    is estimated to take (s, 0.1 s), or None where no transect fits. Cached: a bench
    worker scores many missions on one area from few launch points."""
    from zenomission.estimate import estimate_duration_s, vehicle_model
    from zenomission.patterns.transects import transects

    try:
        mission = transects(params, start_ll_deg)
    except ZenoError:  # an area no transect fits in: no figure to compare with
        return None
    return round(estimate_duration_s(mission, vehicle_model(params)), 1)


def patch_figures(result: RunResult) -> list[dict[str, Any]]:
    """The patches gone round, as estimated (the properties of ``--patches``)."""
    from zenomission.export.patches import patch_properties

    if result.planner is None:
        return []
    area = result.params.area
    out = []
    for k, est in enumerate(result.planner.patch_estimates):
        props = patch_properties(area, k, est)
        props.pop("role")
        out.append(props)
    return out


#: Record states in which the vehicle is not flying a list (Zeno's mission manager), or
#: holds (ArduPilot).
STANDING_STATES = ("IDLE", "READY", "PAUSED", "HOLD", "POSHOLD")


def command_figures(result: RunResult, phases: Counter[str] | None = None) -> dict[str, Any]:
    """What the commands cost: uploads (all, and steered stretches while going round a
    patch), the circumnavigation time per upload, and the fraction of the mission (from
    the first record flying a list) the vehicle stood (states in STANDING_STATES).
    ``phases``: the records counted by phase, where the caller has them already."""
    assert result.planner is not None
    stats = result.planner.commander.stats
    steered = sum(1 for _, steer in stats.upload_times if steer)
    if phases is None:
        phases = Counter(result.phase)
    tracking = sum(phases[p] for p in ("approach", "circumnavigate", "reverse"))
    period = (result.t[-1] - result.t[0]) / (len(result.t) - 1) if len(result.t) > 1 else 0.0
    tracking_s = tracking * period
    states = result.state
    first = next((k for k, s in enumerate(states) if s not in STANDING_STATES), len(states))
    counts = Counter(states)
    # Every record before the first flying one stands.
    standing = sum(counts[s] for s in STANDING_STATES) - first
    flown = len(states) - first
    latencies = [b - a for a, b in stats.replacements]
    return {
        "uploads": stats.uploads,
        "uploads_circumnavigating": steered,
        "tracking_s": round(tracking_s, 1),
        "tracking_s_per_upload": round(tracking_s / steered, 2) if steered else None,
        "standstill_fraction": round(standing / flown, 4) if flown else 0.0,
        "replace_latency_s_median": round(float(np.median(latencies)), 2) if latencies else None,
        "refusals": sum(1 for _, text in result.event_list if text.startswith("refused")),
    }
