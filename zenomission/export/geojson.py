"""GeoJSON (RFC 7946) FeatureCollection. Coordinates here are **[lon, lat]**.

Features: the work area (Polygon, closed, counter-clockwise), the path (LineString),
one Point per waypoint (properties: index, name, speed, depth), the launch point and
the recovery point. Each feature has a ``role`` property saying which it is.
"""

from __future__ import annotations

import json
from typing import Any

from zenomission.area import LatLon
from zenomission.mission import Mission


def _lonlat(p: LatLon) -> list[float]:
    return [p[1], p[0]]


def _feature(role: str, geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": {"role": role, **props}, "geometry": geometry}


def render(mission: Mission) -> str:
    """The mission as GeoJSON text ([lon, lat] degrees; depth m, speed m/s in properties)."""
    features = []
    if mission.fence_ll_deg:
        ring = [_lonlat(p) for p in mission.fence_ll_deg]
        ring.append(ring[0])
        features.append(_feature("work_area", {"type": "Polygon", "coordinates": [ring]}))
    features.append(
        _feature(
            "path",
            {"type": "LineString", "coordinates": [_lonlat(w.ll) for w in mission.waypoints]},
            pattern=mission.pattern,
        )
    )
    for i, w in enumerate(mission.waypoints):
        features.append(
            _feature(
                "waypoint",
                {"type": "Point", "coordinates": _lonlat(w.ll)},
                index=i,
                name=w.name,
                speed=w.speed_mps,
                depth=w.depth_m,
            )
        )
    features.append(
        _feature("launch", {"type": "Point", "coordinates": _lonlat(mission.home_ll_deg)})
    )
    features.append(
        _feature("recovery", {"type": "Point", "coordinates": _lonlat(mission.recovery_ll_deg)})
    )
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=2) + "\n"
