"""The patches an online run went round, as GeoJSON (RFC 7946). Coordinates are **[lon, lat]**.

A FeatureCollection: the work area (``role: work_area``), then one Feature per patch
(``role: patch``), a Polygon (or MultiPolygon where the work area's border cuts it) of
the estimated ``soglia`` contour, with properties:

* ``index`` (0, 1, ... in the order gone round), ``area_m2``, ``perimeter_m``;
* ``centroid``: [lon, lat] degrees;
* ``max_reading_pct``: the highest reading while going round (percent of full scale);
* ``t_start``, ``t_end``: seconds since the mission started;
* ``completed``: whether the circumnavigation closed (or ran border to border);
* ``drift_mps``: [north, east] m/s, estimated, for a patch that moved while it was gone
  round; null otherwise.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from zenomission.area import WorkArea
from zenomission.perception.patch import PatchEstimate


def _ring(area: WorkArea, coords: Any) -> list[list[float]]:
    xy = np.asarray(coords, dtype=float)
    lat, lon = area.frame.local2geodetic(xy[:, 0], xy[:, 1])
    return [[round(float(x), 8), round(float(y), 8)] for x, y in zip(lon, lat, strict=True)]


def _polygon(area: WorkArea, poly: Polygon) -> list[list[list[float]]]:
    poly = poly if poly.exterior.is_ccw else Polygon(poly.exterior.coords[::-1], poly.interiors)
    rings = [_ring(area, poly.exterior.coords)]
    for hole in poly.interiors:
        coords = hole.coords if not hole.is_ccw else hole.coords[::-1]
        rings.append(_ring(area, coords))
    return rings


def geometry_ll(area: WorkArea, region_m: BaseGeometry) -> dict[str, Any]:
    """A Local region (m) as a GeoJSON Polygon or MultiPolygon ([lon, lat], exterior rings
    counter-clockwise as RFC 7946 asks)."""
    parts = [g for g in getattr(region_m, "geoms", [region_m]) if isinstance(g, Polygon)]
    parts = [g for g in parts if not g.is_empty]
    if len(parts) == 1:
        return {"type": "Polygon", "coordinates": _polygon(area, parts[0])}
    return {"type": "MultiPolygon", "coordinates": [_polygon(area, g) for g in parts]}


def drift_ne_mps(area: WorkArea, drift_local_mps: tuple[float, float]) -> tuple[float, float]:
    """A Local velocity (m/s along a, b) as north, east m/s."""
    n1, e1 = area.frame.local2ned(*drift_local_mps)
    n0, e0 = area.frame.local2ned(0.0, 0.0)
    return float(n1 - n0), float(e1 - e0)


def patch_properties(area: WorkArea, index: int, est: PatchEstimate) -> dict[str, Any]:
    """A patch's GeoJSON properties (see the module docstring)."""
    c = est.region_m.centroid
    lat, lon = area.to_geodetic((c.x, c.y))
    drift = drift_ne_mps(area, est.drift_local_mps) if est.drift_local_mps else None
    return {
        "role": "patch",
        "index": index,
        "area_m2": round(float(est.region_m.area), 1),
        "perimeter_m": round(float(est.region_m.length), 1),
        "centroid": [round(lon, 8), round(lat, 8)],
        "max_reading_pct": round(est.max_reading_pct, 2),
        "t_start": round(est.t_start_s, 1),
        "t_end": round(est.t_end_s, 1),
        "completed": est.completed,
        "drift_mps": [round(drift[0], 4), round(drift[1], 4)] if drift else None,
    }


def render(area: WorkArea, estimates: Sequence[PatchEstimate]) -> str:
    """The work area and the patches as GeoJSON text (see the module docstring)."""
    features: list[dict[str, Any]] = [
        {
            "type": "Feature",
            "properties": {"role": "work_area"},
            "geometry": geometry_ll(area, area.polygon),
        }
    ]
    for k, est in enumerate(estimates):
        features.append(
            {
                "type": "Feature",
                "properties": patch_properties(area, k, est),
                "geometry": geometry_ll(area, est.region_m),
            }
        )
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=2) + "\n"
