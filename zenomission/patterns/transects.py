"""Transects (lawnmower) inside the work area, clear of the border.

Parallel lines ``spacing_m`` apart across the area shrunk by ``border_clearance``,
flown back and forth. The sweep direction, the end to start from and the order of the
lines are the ones (direction tried every degree and along every side) that make the
whole trip shortest: launch point -> first line, the lines, last line -> recovery point.
So the pattern starts at the end nearest the launch point and ends at the recovery point.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from shapely.geometry import LineString, Polygon

from zenomission.area import LatLon
from zenomission.errors import PlanningError
from zenomission.geo import FloatArray
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns.common import build_mission


def sweep_lines(region: Polygon, heading_rad: float, spacing_m: float) -> list[FloatArray]:
    """Segments (2x2 arrays, Local m) across ``region`` along ``heading_rad``, ``spacing_m`` apart.

    The heading is measured in the Local (a, b) plane from the a axis. Lines are centred
    so that the margins at both sides are equal; a region narrower than one spacing
    gets a single line through its middle.
    """
    d = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    nrm = np.array([-d[1], d[0]])
    pts = np.asarray(region.exterior.coords)
    off = pts @ nrm
    along = pts @ d
    lo, hi = float(off.min()), float(off.max())
    width = hi - lo
    count = max(1, math.ceil(width / spacing_m - 1e-9))
    first = lo + (width - (count - 1) * spacing_m) / 2
    reach = float(along.max() - along.min()) + 10.0
    base = float(along.min()) - 5.0
    lines = []
    for k in range(count):
        o = first + k * spacing_m
        seg = LineString([nrm * o + d * base, nrm * o + d * (base + reach)]).intersection(region)
        if seg.is_empty or seg.length < 1e-6:
            continue
        coords = np.asarray(
            seg.coords
            if seg.geom_type == "LineString"
            else max(seg.geoms, key=lambda g: g.length).coords
        )
        lines.append(np.array([coords[0], coords[-1]]))
    return lines


def boustrophedon(lines: list[FloatArray], flip_first: bool) -> list[FloatArray]:
    """Points flying the lines back and forth, the first one reversed if ``flip_first``."""
    pts: list[FloatArray] = []
    for i, seg in enumerate(lines):
        forward = (i % 2 == 0) != flip_first
        a, b = (seg[0], seg[1]) if forward else (seg[1], seg[0])
        pts.extend([a, b])
    return pts


def _path_length(pts: list[FloatArray]) -> float:
    return float(sum(np.hypot(*(b - a)) for a, b in itertools.pairwise(pts)))


def transects(params: Params, start_ll_deg: LatLon, spacing_m: float | None = None) -> Mission:
    """Lawnmower pattern: ``spacing_m`` (m, default 2 r) apart, shortest sweep direction.

    Raises :class:`PlanningError` when the area shrunk by ``border_clearance`` is empty
    or the spacing is not positive.
    """
    spacing = 2 * params.radius_m if spacing_m is None else float(spacing_m)
    if not spacing > 0 or not math.isfinite(spacing):
        raise PlanningError(f"--spacing {spacing_m}: must be a positive number of metres")
    area = params.area
    region = area.inner(params.clearance_m)
    if region.is_empty or region.area <= 0:
        raise PlanningError(
            f"border_clearance {params.border_clearance_m:g} m leaves nothing of the work area to cover"
        )
    region = region.simplify(0)
    start = area.to_local(start_ll_deg)
    recovery = area.to_local(params.recovery_ll_deg)
    v = area.vertices_local_m
    headings = {math.radians(deg) for deg in range(180)}
    for i in range(4):
        e = v[(i + 1) % 4] - v[i]
        headings.add(math.atan2(e[1], e[0]) % math.pi)
    best: tuple[float, list[FloatArray]] | None = None
    for h in sorted(headings):
        lines = sweep_lines(region, h, spacing)
        if not lines:
            continue
        for order in (lines, lines[::-1]):
            for flip in (False, True):
                pts = boustrophedon(order, flip)
                # What the vehicle flies: launch -> first line, the lines, last -> recovery.
                key = (
                    float(np.hypot(*(pts[0] - start)))
                    + _path_length(pts)
                    + float(np.hypot(*(pts[-1] - recovery)))
                )
                if best is None or key < best[0] - 1e-9:
                    best = (key, pts)
    if best is None:
        raise PlanningError("no transect fits inside the work area")
    pts = list(best[1])
    names = [f"T{i + 1:02d}" for i in range(len(pts))]
    if float(np.hypot(*(pts[-1] - recovery))) > 1e-3:
        pts.append(recovery)
        names.append("R")
    return build_mission(
        "transects", params, start_ll_deg, pts, names, exact_ll_deg={"R": params.recovery_ll_deg}
    )
