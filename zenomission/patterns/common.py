"""Helpers shared by the patterns: Local points -> waypoints, leg limits."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from zenomission.area import LatLon
from zenomission.geo import FloatArray
from zenomission.mission import Mission, Waypoint
from zenomission.params import MAX_LEG_M, Params


def split_long_legs(
    points_local_m: Sequence[FloatArray], names: Sequence[str], max_leg_m: float = MAX_LEG_M
) -> tuple[list[FloatArray], list[str]]:
    """Insert points so that no leg is longer than ``max_leg_m`` (m); names get a suffix."""
    out_pts: list[FloatArray] = []
    out_names: list[str] = []
    for i, (p, name) in enumerate(zip(points_local_m, names, strict=True)):
        if i:
            prev = out_pts[-1]
            d = float(np.hypot(*(p - prev)))
            pieces = math.ceil(d / (max_leg_m * 0.999))
            for k in range(1, pieces):
                out_pts.append(prev + (p - prev) * k / pieces)
                out_names.append(f"{name}.{k}")
        out_pts.append(np.asarray(p, dtype=float))
        out_names.append(name)
    return out_pts, out_names


def build_mission(
    pattern: str,
    params: Params,
    start_ll_deg: LatLon,
    points_local_m: Sequence[FloatArray],
    names: Sequence[str],
    warnings: Sequence[str] = (),
    exact_ll_deg: dict[str, LatLon] | None = None,
) -> Mission:
    """A Mission from Local points (m) with the parameter file's speed, depth and mode.

    ``exact_ll_deg`` maps waypoint names to (lat, lon) used verbatim instead of the
    Local -> geodetic conversion (the work-area vertices keep the file's digits).
    """
    pts, labels = split_long_legs(points_local_m, names)
    area = params.area
    exact = exact_ll_deg or {}
    wps = []
    for p, label in zip(pts, labels, strict=True):
        lat, lon = exact[label] if label in exact else area.to_geodetic(p)
        wps.append(
            Waypoint(
                lat_deg=lat,
                lon_deg=lon,
                depth_m=params.depth_m,
                speed_mps=params.speed_mps,
                control_mode=params.control_mode,
                altitude_m=params.altitude_m,
                name=label,
            )
        )
    return Mission(
        pattern=pattern,
        waypoints=tuple(wps),
        home_ll_deg=(float(start_ll_deg[0]), float(start_ll_deg[1])),
        recovery_ll_deg=params.recovery_ll_deg,
        fence_ll_deg=area.vertices_ll_deg,
        warnings=tuple(warnings),
    )


def mission_local_path(mission: Mission, params: Params) -> FloatArray:
    """(N, 2) Local (a, b) metres of a mission's waypoints."""
    area = params.area
    return np.array([area.to_local(w.ll) for w in mission.waypoints]).reshape(-1, 2)
