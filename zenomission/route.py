"""Shortest paths among obstacles inside a polygon: a visibility graph on shapely geometry.

Used by the offline backup pattern and by the planner's return, so that no leg comes
closer than a margin to the (estimated) patch and none leaves the area.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from zenomission.geo import FloatArray

_EPS_M = 1e-6


class Router:
    """Shortest paths inside ``free`` that keep ``margin_m`` from ``patch`` (visibility graph).

    Nodes are the corners of ``free``, the ``extra`` points that lie in it, and the
    corners of the patch grown a little beyond the margin, with ``round_patch`` (so that
    paths can go round it).
    ``patch`` may be empty or several polygons.
    """

    def __init__(
        self,
        free: Polygon,
        patch: BaseGeometry,
        margin_m: float,
        extra: Sequence[FloatArray] = (),
        round_patch: bool = True,
    ) -> None:
        self.free = free
        self.free_tol = free.buffer(_EPS_M * 10)
        shapely.prepare(self.free_tol)
        self.patch = patch
        shapely.prepare(self.patch)
        self.margin_m = margin_m
        nodes = [np.asarray(c) for c in free.exterior.coords[:-1]]
        ring_pts: list[FloatArray] = []
        if round_patch and not patch.is_empty:
            grown = patch.buffer(margin_m + 0.3, quad_segs=3).simplify(0.3)
            for poly in getattr(grown, "geoms", [grown]):
                ring_pts += [np.asarray(c) for c in poly.exterior.coords[:-1]]
        nodes += [np.asarray(p) for p in (*extra, *ring_pts) if self.free_tol.covers(Point(p))]
        self.nodes = nodes

    def clear(self, a: FloatArray, b: FloatArray) -> bool:
        """True if the straight leg a -> b stays inside and keeps the margin."""
        seg: BaseGeometry = LineString([a, b]) if np.hypot(*(b - a)) > 1e-9 else Point(a)
        return bool(self.free_tol.covers(seg) and seg.distance(self.patch) >= self.margin_m - 1e-6)

    def escape_points(self, a: FloatArray) -> list[FloatArray]:
        """``[a]`` itself, or, if it lies within the margin of the patch, points just outside
        the margin (inside the free polygon), nearest first: where a route may start."""
        if self.patch.is_empty or Point(a).distance(self.patch) >= self.margin_m - 1e-6:
            return [a]
        ring = self.patch.buffer(self.margin_m + 0.2, quad_segs=8).boundary.intersection(self.free)
        if ring.is_empty:
            return [a]
        pts = []
        for part in getattr(ring, "geoms", [ring]):
            if part.length == 0:
                continue
            n = max(2, int(part.length))
            pts += [
                np.array(c)
                for c in shapely.get_coordinates(
                    shapely.line_interpolate_point(part, np.linspace(0, part.length, n))
                )
            ]
        pts.sort(key=lambda p: float(np.hypot(*(p - a))))
        out = [p for p in pts if outward(self.patch, a, p)]
        return out[:24] or pts[:24] or [a]

    def route(self, a: FloatArray, b: FloatArray) -> list[FloatArray] | None:
        """Points from a to b (both included), or None if no such path exists.

        A start within the margin (a vehicle that has just gone round the patch) first
        steps out to the nearest point outside it from which b can be reached.
        """
        starts = self.escape_points(a)
        if len(starts) > 1 or starts[0] is not a:
            for out in starts:
                rest = self._route(out, b)
                if rest is not None:
                    return [a, *rest]
            return None
        return self._route(a, b)

    def clear_from(self, a: FloatArray, targets: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`clear` for the legs a -> each row of ``targets`` (bool array)."""
        segs = shapely.linestrings(np.stack([np.broadcast_to(a, targets.shape), targets], axis=1))
        ok = shapely.covers(self.free_tol, segs)
        if not self.patch.is_empty:
            ok &= shapely.distance(segs, self.patch) >= self.margin_m - 1e-6
        return np.asarray(ok, dtype=bool)

    def _route(self, a: FloatArray, b: FloatArray) -> list[FloatArray] | None:
        if self.clear(a, b):
            return [a, b]
        pts = np.array([a, b, *self.nodes], dtype=float)
        n = len(pts)
        dist = np.full(n, math.inf)
        prev = np.full(n, -1)
        done = np.zeros(n, dtype=bool)
        dist[0] = 0.0
        heap = [(0.0, 0)]
        while heap:
            d, i = heapq.heappop(heap)
            if done[i]:
                continue
            done[i] = True
            if i == 1:
                break
            steps = np.hypot(*(pts - pts[i]).T)
            better = ~done & (d + steps < dist)
            js = np.flatnonzero(better)
            if len(js) == 0:
                continue
            ok = self.clear_from(pts[i], pts[js])
            for j in js[ok]:
                dist[j] = d + steps[j]
                prev[j] = i
                heapq.heappush(heap, (float(dist[j]), int(j)))
        if math.isinf(dist[1]):
            return None
        path = [1]
        while path[-1] != 0:
            path.append(int(prev[path[-1]]))
        return [pts[k] for k in reversed(path)]


def outward(patch: BaseGeometry, a: FloatArray, b: FloatArray, step_m: float = 0.5) -> bool:
    """True if the straight leg a -> b (Local m) never goes deeper into ``patch`` than it
    already is: its signed distance to the patch (m, negative inside), sampled every
    ``step_m``, never falls by more than 10 cm along the way. (A nearer way out may lie
    across the patch.)"""
    signed = _signed_along(patch, a, b, step_m)
    return bool(np.all(signed >= np.maximum.accumulate(signed) - 0.1))


def _signed_along(patch: BaseGeometry, a: FloatArray, b: FloatArray, step_m: float) -> FloatArray:
    """Signed distance (m, negative inside) to ``patch`` at points ``step_m`` apart along
    the leg a -> b (Local m), both ends included."""
    if patch.geom_type == "GeometryCollection":  # a union of patches with a sliver in it
        patch = patch.buffer(0)
    n = max(2, int(np.hypot(*(b - a)) / step_m) + 1)
    if patch.is_empty:  # nothing with an area: no distance to fall
        return np.full(n, np.inf)
    pts = shapely.points(np.linspace(a, b, n))
    signed = shapely.distance(pts, patch.boundary)
    return np.where(shapely.contains(patch, pts), -signed, signed)


def out_or_outward(patch: BaseGeometry, a: FloatArray, b: FloatArray, step_m: float = 0.5) -> bool:
    """True if the straight leg a -> b (Local m) goes into ``patch`` by no more than 10 cm
    once it is out of it, and, while in it, never deeper than it already is (the signed
    distance, m, negative inside, sampled every ``step_m``). Unlike :func:`outward` the
    leg may come back near the patch from outside (past a notch in an estimate)."""
    signed = _signed_along(patch, a, b, step_m)
    best = np.maximum.accumulate(signed)
    return bool(np.all(signed >= np.where(best >= 0.0, 0.0, best) - 0.1))


def into(free: Polygon, p: FloatArray) -> FloatArray:
    """The point of ``free`` nearest p (p itself if inside)."""
    pt = Point(p)
    if free.covers(pt):
        return np.asarray(p, dtype=float)
    q = nearest_points(free, pt)[0]
    return np.array([q.x, q.y])
