"""Honest mission-time estimates: fly the plan with the stub's own vehicle model.

Ground stations divide the path length by the speed; a small vehicle that turns on the
spot at 20 deg/s and accelerates at 0.25 m/s2 takes noticeably longer at every corner.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Final

import numpy as np
import shapely

from zenomission.area import WorkArea
from zenomission.geo import FastFrame, LocalFrame
from zenomission.mission import Mission, Waypoint
from zenomission.params import Params
from zenomission.sim.vehicle import State, Vehicle, VehicleModel

STEP_S: Final = 0.1
#: :func:`depth_inside_m` (m) by which a point counts as inside without asking GEOS (far
#: more than the two computations' rounding, 1e-13 m at a work area's size).
DEPTH_SLACK_M: Final = 1e-6


def depth_inside_m(edges: Sequence[tuple[float, float, float]], a_m: float, b_m: float) -> float:
    """How far (m) Local (a, b) lies inside the convex polygon bounded by ``edges``
    (:meth:`WorkArea.inner_edges`): its distance to the border, negative outside."""
    return min(na * a_m + nb * b_m - c for na, nb, c in edges)


def well_inside(
    edges: Sequence[tuple[float, float, float]], a_m: float, b_m: float, margin_m: float = 0.0
) -> bool:
    """Whether Local (a, b) (m) lies more than ``margin_m`` (m) inside the convex polygon
    bounded by ``edges``, by more than DEPTH_SLACK_M: what GEOS would say, without asking
    it (False where it may not be, or there are no edges: then ask GEOS)."""
    return bool(edges) and depth_inside_m(edges, a_m, b_m) > margin_m + DEPTH_SLACK_M


def estimate_duration_s(
    mission: Mission, model: VehicleModel | None = None, max_s: float = 24 * 3600.0
) -> float:
    """Seconds (s) the stub's vehicle model takes from the launch point, at rest and facing
    the first waypoint, to the last waypoint of ``mission``."""
    frame = FastFrame(LocalFrame(mission.home_ll_deg, 0.0, (0.0, 0.0)))
    vehicle = Vehicle(frame.ll2ned, 0.0, 0.0, model=model or VehicleModel())
    n1, e1 = frame.ll2ned(*mission.waypoints[0].ll)
    vehicle.yaw = math.atan2(e1, n1) if (n1 or e1) else 0.0
    vehicle.upload(mission.waypoints)
    vehicle.start()
    t = 0.0
    while vehicle.state is State.RUNNING and t < max_s:
        straight = vehicle.straight_steps(STEP_S)
        if straight > 1:  # a straight stretch at once, the clock summed as step by step
            steps = 0
            while steps < straight and t < max_s:
                t += STEP_S
                steps += 1
            vehicle.cruise(steps, STEP_S)
            continue
        vehicle.advance(STEP_S)
        t += STEP_S
    return t


def vehicle_model(params: Params) -> VehicleModel:
    """The vehicle's motion limits from a parameter file's envelope (``turn_rate_deg_s``,
    ``accel_mps2``, ``waypoint_stop``; the other limits as Zeno's): what the stubs fly and
    the planner plans with."""
    return VehicleModel(
        max_turn_rate_dps=params.turn_rate_deg_s,
        max_accel_mps2=params.accel_mps2,
        stop_at_waypoints=params.waypoint_stop,
    )


def model_text(model: VehicleModel | None = None) -> str:
    """The vehicle model's parameters, for summaries."""
    m = model or VehicleModel()
    reach = (
        "stops at every waypoint of a mission"
        if m.stop_at_waypoints
        else f"waypoint reached within {m.accept_radius_m:g} m"
    )
    return f"turns <= {m.max_turn_rate_dps:g} deg/s, acceleration <= {m.max_accel_mps2:g} m/s2, {reach}"


def excursion_leg_m(
    points_local_m: Sequence[tuple[float, float]],
    start_local_m: tuple[float, float],
    yaw_local_rad: float,
    area: WorkArea,
    speed_mps: float | Sequence[float],
    model: VehicleModel | None = None,
    max_s: float = 4 * 3600.0,
    current_mps: tuple[float, float] = (0.0, 0.0),
    start_speed_mps: float = 0.0,
    steered: bool = False,
    inset_m: float = 0.0,
) -> tuple[float, int]:
    """How far (m) outside ``area`` (shrunk by ``inset_m``, m: the vehicle's own navigation
    error, when the model's track is where the vehicle believes it is) the stub's vehicle
    model goes flying these Local points
    (m) at ``speed_mps`` (one speed, or one per point) from ``start_local_m``, heading
    ``yaw_local_rad``, in water moving at ``current_mps`` (Local m/s), moving at
    ``start_speed_mps`` (m/s) to begin with, as a ``steered`` stretch or a mission (0 if it
    stays in; counted from the first moment inside: a launch on the shore is not an
    excursion; one begun within ``inset_m`` of the border counts, until then, how much
    further out it goes; one launched outside, from its first waypoint on, if it is not in
    by then), and the index of the point it was flying to when farthest out (0: on the
    turn onto the list from where it is)."""
    if not len(points_local_m):
        return 0.0, 0
    if current_mps[0] == 0.0 and current_mps[1] == 0.0:
        top = speed_mps if isinstance(speed_mps, int | float) else max(speed_mps)
        wander_m = (model or VehicleModel()).wander_bound_m(max(start_speed_mps, top), STEP_S)
        if _deep_inside(points_local_m, start_local_m, area, inset_m + wander_m):
            return 0.0, 0  # what the flight would find: it never comes near the border
    return _excursion_m(
        tuple((float(a), float(b)) for a, b in points_local_m),
        (float(start_local_m[0]), float(start_local_m[1])),
        float(yaw_local_rad),
        area,
        float(speed_mps) if isinstance(speed_mps, int | float) else tuple(map(float, speed_mps)),
        model,
        float(max_s),
        (float(current_mps[0]), float(current_mps[1])),
        float(start_speed_mps),
        bool(steered),
        float(inset_m),
    )


def _deep_inside(
    points_local_m: Sequence[tuple[float, float]],
    start_local_m: tuple[float, float],
    area: WorkArea,
    depth_m: float,
) -> bool:
    """Whether the line from ``start_local_m`` through ``points_local_m`` (Local m) keeps
    ``depth_m`` (m) inside ``area``'s border all along."""
    edges = area.inner_edges(depth_m)
    if edges:
        corners = [(float(start_local_m[0]), float(start_local_m[1]))]
        corners.extend((float(a), float(b)) for a, b in points_local_m)
        if all(well_inside(edges, a, b) for a, b in corners):
            # Every corner well inside the convex zone, so is every leg between them:
            # what GEOS would say, without asking it.
            return True
    zone = area.inner(depth_m)
    if zone.is_empty:
        return False
    shapely.prepare(zone)
    line = shapely.LineString([start_local_m, *points_local_m])
    return bool(zone.contains(line))


@functools.lru_cache(maxsize=256)
def _excursion_m(
    points_local_m: tuple[tuple[float, float], ...],
    start_local_m: tuple[float, float],
    yaw_local_rad: float,
    area: WorkArea,
    speed_mps: float | tuple[float, ...],
    model: VehicleModel | None,
    max_s: float,
    current_mps: tuple[float, float],
    start_speed_mps: float,
    steered: bool,
    inset_m: float = 0.0,
) -> tuple[float, int]:
    """:func:`excursion_leg_m` on hashable arguments, remembered: a bench or a sweep checks the
    same first pattern from the same few launch points many times over."""
    # The unicycle only needs a right-handed metric frame: Local is a rotation of NED.
    vehicle = Vehicle(lambda n, e: (n, e), *start_local_m, yaw_rad=yaw_local_rad, model=model)
    vehicle.current_ne_mps = current_mps
    vehicle.speed = start_speed_mps
    speeds = (
        [float(speed_mps)] * len(points_local_m)
        if isinstance(speed_mps, int | float)
        else list(speed_mps)
    )
    # Local metres as the "lat, lon" of waypoints: to_ned above passes them through.
    vehicle.steer(
        [Waypoint(a, b, speed_mps=v) for (a, b), v in zip(points_local_m, speeds, strict=True)],
        steered=steered,
    )
    # The track (every 0.2 s) as two columns: no tuple per point, one array each at the end.
    track_a: list[float] = []
    track_b: list[float] = []
    legs: list[int] = []
    steps = 0
    while vehicle.state is State.RUNNING and steps * STEP_S < max_s:
        straight = vehicle.straight_steps(STEP_S)
        if straight > 1:  # a straight stretch at once (most of a lawnmower's lines)
            k = 0
            while k < straight and (steps + k) * STEP_S < max_s:
                k += 1
            n, e = vehicle.cruise(k, STEP_S)
            every = np.arange(1 + (steps + 1) % 2, k + 1, 2) - 1  # the even step counts
            track_a.extend(n[every].tolist())
            track_b.extend(e[every].tolist())
            legs.extend([vehicle.index] * len(every))
            steps += k
            continue
        vehicle.advance(STEP_S)
        steps += 1
        if steps % 2 == 0:  # every 0.2 s: an excursion lasts seconds
            track_a.append(vehicle.n)
            track_b.append(vehicle.e)
            legs.append(vehicle.index)
    if not track_a:
        return 0.0, 0
    xa, xb = np.array(track_a), np.array(track_b)
    zone = area.inner(inset_m) if inset_m > 0 else area.polygon
    inside = shapely.contains_xy(zone, xa, xb)
    first_in = int(np.argmax(inside)) if inside.any() else len(inside)
    worst_m, worst_leg = 0.0, 0
    # Until it is in the zone, what counts is going further out than it was: at the start,
    # for a flight begun inside the area within inset_m of the border; on the way to its
    # second waypoint, for a launch from outside (the shore), which the water may set
    # along the border outside without ever getting in.
    if area.polygon.covers(shapely.Point(start_local_m)):
        k0, ref_m = 0, float(zone.distance(shapely.Point(start_local_m)))
    else:
        past = np.flatnonzero(np.asarray(legs[:first_in]) >= 1)
        k0 = int(past[0]) if len(past) else first_in
        ref_m = float(zone.distance(shapely.Point(xa[k0], xb[k0]))) if k0 < first_in else 0.0
    if k0 < first_in:
        pre = shapely.distance(zone, shapely.points(xa[k0:first_in], xb[k0:first_in]))
        k = int(np.argmax(pre - ref_m))
        if pre[k] - ref_m > 0:
            worst_m, worst_leg = float(pre[k] - ref_m), legs[k0 + k]
    out = np.flatnonzero(~inside[first_in:]) + first_in
    if len(out):
        d = shapely.distance(zone, shapely.points(xa[out], xb[out]))
        k = int(np.argmax(d))
        if d[k] > worst_m:
            worst_m, worst_leg = float(d[k]), legs[int(out[k])]
    return worst_m, worst_leg
