"""The offline backup circumnavigation: a rectangle around a known patch, then home.

The report's own conclusion: a crude, offline path around the patch would have saved
the data collection when the adaptive method failed. The rectangle is the minimum
rotated rectangle around the patch grown by ``margin_m``; routes to and from it are
shortest paths on a visibility graph that keep the margin and stay inside the area
shrunk by ``border_clearance``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import linemerge

from zenomission.area import LatLon
from zenomission.errors import PlanningError
from zenomission.geo import FloatArray
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns.common import build_mission
from zenomission.route import Router, into

_EPS_M = 1e-6
_QUAD_SEGS = 32


def patch_from_circle(params: Params, center_ll_deg: LatLon, radius_m: float) -> Polygon:
    """A circular patch (centre lat, lon deg; radius m) as a Local polygon (m)."""
    if not radius_m > 0 or not math.isfinite(radius_m):
        raise PlanningError(f"patch radius {radius_m} m: must be a positive number of metres")
    c = params.area.to_local(center_ll_deg)
    return Point(c).buffer(radius_m, quad_segs=_QUAD_SEGS)


def patch_from_ll(params: Params, ring_ll_deg: Sequence[LatLon]) -> Polygon:
    """A patch polygon from (lat, lon) deg vertices as a valid Local polygon (m)."""
    pts = [params.area.to_local(p) for p in ring_ll_deg]
    poly = Polygon(pts)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
        poly = max(getattr(poly, "geoms", [poly]), key=lambda g: getattr(g, "area", 0.0))
    if not isinstance(poly, Polygon) or poly.area <= 0:
        raise PlanningError("the patch polygon encloses no area")
    return poly


def backup(params: Params, start_ll_deg: LatLon, patch: Polygon, margin_m: float) -> Mission:
    """Rectangle around ``patch`` (Local m) grown by ``margin_m`` (m), flown once, then home.

    Starts at the rectangle corner nearest ``start_ll_deg``. If the rectangle does not
    fit inside the area shrunk by ``border_clearance``, flies the longest reachable arc
    from border to border and says so in the mission's warnings. Raises
    :class:`PlanningError` when nothing can be flown.
    """
    if not margin_m >= 0 or not math.isfinite(margin_m):
        raise PlanningError(f"--margin {margin_m}: must be a number of metres >= 0")
    area = params.area
    free = area.inner(params.clearance_m)
    if free.is_empty or free.area <= 0:
        raise PlanningError(
            f"border_clearance {params.border_clearance_m:g} m leaves nothing of the work area"
        )
    if not patch.intersects(area.polygon.buffer(margin_m)):
        raise PlanningError("the patch is not in the work area (nor within --margin of it)")
    # A buffer is a polygon inscribed in the true offset curve: grow it by the chord error
    # so that its supporting lines (the rectangle's sides) keep the full margin.
    grown = patch.buffer(margin_m / math.cos(math.pi / (4 * _QUAD_SEGS)), quad_segs=_QUAD_SEGS)
    rect = grown.minimum_rotated_rectangle
    free_tol = free.buffer(_EPS_M * 10)
    start = area.to_local(start_ll_deg)
    recovery = area.to_local(params.recovery_ll_deg)
    warnings: list[str] = []
    corners = [np.asarray(c) for c in rect.exterior.coords[:-1]]

    if free_tol.covers(rect):
        k = int(np.argmin([np.hypot(*(c - start)) for c in corners]))
        loop = [corners[(k + i) % 4] for i in range(5)]
        names = ["B1", "B2", "B3", "B4", "B1"]
    else:
        pieces = shapely.intersection(rect.exterior, free)
        merged = linemerge(pieces) if pieces.geom_type == "MultiLineString" else pieces
        lines = [
            g
            for g in getattr(merged, "geoms", [merged])
            if g.geom_type == "LineString" and g.length > 0.5
        ]
        if not lines:
            raise PlanningError(
                "the patch grown by the margin leaves no part of its rectangle inside the work area "
                f"(shrunk by border_clearance {params.border_clearance_m:g} m): nothing can be flown"
            )
        arc = max(lines, key=lambda g: g.length)
        coords = [np.asarray(c) for c in arc.coords]
        if np.hypot(*(coords[-1] - start)) < np.hypot(*(coords[0] - start)):
            coords = coords[::-1]
        loop = coords
        names = [f"B{i + 1}" for i in range(len(coords))]
        warnings.append(
            f"the patch grown by {margin_m:g} m does not fit inside the work area: flying the reachable arc "
            f"from border to border ({arc.length:.0f} m of the rectangle's {rect.length:.0f} m); "
            "the vehicle turns back at the border"
        )
        if len(lines) > 1:
            warnings.append(
                f"{len(lines) - 1} other reachable part(s) of the rectangle are not flown (cut off by the border)"
            )

    router = Router(free, patch, margin_m, corners, round_patch=False)
    approach = router.route(into(free, start), loop[0])
    points: list[FloatArray] = []
    labels: list[str] = []
    if approach is None:
        warnings.append(
            "no way from the launch point to the first corner keeps the margin: the first leg is direct"
        )
    else:
        for i, p in enumerate(approach[1:-1]):
            points.append(p)
            labels.append(f"A{i + 1}")
    points += loop
    labels += names
    home_entry = into(free, recovery)
    back = router.route(loop[-1], home_entry)
    if back is None:
        raise PlanningError(
            "no way back to the recovery point keeps the margin from the patch inside the work area"
        )
    if (
        LineString([home_entry, recovery]).distance(patch) < margin_m - 1e-6
        if np.hypot(*(home_entry - recovery)) > 1e-9
        else False
    ):
        raise PlanningError("the recovery point is within --margin of the patch")
    for i, p in enumerate(back[1:]):
        points.append(p)
        labels.append(f"H{i + 1}")
    if np.hypot(*(points[-1] - recovery)) > 1e-3:
        points.append(recovery)
        labels.append("R")
    else:
        labels[-1] = "R"
    return build_mission(
        "backup",
        params,
        start_ll_deg,
        points,
        labels,
        warnings,
        exact_ll_deg={"R": params.recovery_ll_deg},
    )
