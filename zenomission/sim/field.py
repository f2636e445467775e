"""The pollutant field: rotated Gaussian blobs and polygons of any shape, summed and
capped at 100 percent.

Blob value at a point: ``peak * exp(-0.5 * ((u/s1)^2 + (v/s2)^2))`` with (u, v) the
metric offset from the centre along the major axis and its perpendicular. Polygon
value: ``peak / (1 + exp(d / falloff_m))`` with d the signed distance (m) to the
polygon's boundary, negative inside (half the peak on the boundary; a concave bay or a
thin filament keeps its shape at the level). Positions are NED north, east metres at
the work area's origin; every patch drifts with the scenario's ``drift`` (m/s north, east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import LinearRing, Polygon

from zenomission.geo import FastFrame, FloatArray
from zenomission.sim.pointfield import PointField, polygon_edges
from zenomission.sim.scenario import Scenario


def _prepared(vertices_ne_m: list[tuple[float, float]]) -> tuple[Polygon, LinearRing]:
    """A polygon (NED m) and its boundary, prepared for many distance and containment queries."""
    poly = Polygon(vertices_ne_m)
    ring = poly.exterior
    shapely.prepare(poly)
    shapely.prepare(ring)
    return poly, ring


@dataclass(frozen=True)
class Field:
    """Blobs in NED metres: centres (K, 2) north/east, peaks (K,), sigmas (K, 2), headings (K,) rad."""

    centres_ne_m: FloatArray
    peaks_pct: FloatArray
    sigmas_m: FloatArray
    headings_rad: FloatArray
    drift_ne_mps: tuple[float, float] = (0.0, 0.0)
    #: Polygon patches: (polygon in NED (north, east) m, its boundary, peak percent, falloff m).
    polygons: tuple[tuple[Polygon, LinearRing, float, float], ...] = ()

    @classmethod
    def from_scenario(cls, scenario: Scenario, frame: FastFrame) -> Field:
        """The scenario's blobs in the NED frame of ``frame``."""
        centres = [frame.ll2ned(*b.center_ll_deg) for b in scenario.patches]
        return cls(
            centres_ne_m=np.array(centres, dtype=float).reshape(-1, 2),
            peaks_pct=np.array([b.peak_pct for b in scenario.patches], dtype=float),
            sigmas_m=np.array([b.sigma_m for b in scenario.patches], dtype=float).reshape(-1, 2),
            headings_rad=np.radians([b.heading_deg for b in scenario.patches]),
            drift_ne_mps=scenario.drift_ne_mps,
            polygons=tuple(
                (*_prepared([frame.ll2ned(*v) for v in p.vertices_ll_deg]), p.peak_pct, p.falloff_m)
                for p in scenario.polygons
            ),
        )

    def _polygons_at(self, n: FloatArray, e: FloatArray, t: ArrayLike) -> FloatArray:
        """Sum of the polygon patches (percent) at NED points (arrays), times ``t`` (s)."""
        total = np.zeros(np.broadcast(n, e).shape)
        if not self.polygons:
            return total
        t = np.asarray(t, dtype=float)
        pn = np.broadcast_to(n - self.drift_ne_mps[0] * t, total.shape)
        pe = np.broadcast_to(e - self.drift_ne_mps[1] * t, total.shape)
        pts = shapely.points(pn, pe)
        for poly, ring, peak, falloff in self.polygons:
            d = shapely.distance(ring, pts)
            d = np.where(shapely.contains_xy(poly, pn, pe), -d, d)
            total += peak / (1.0 + np.exp(np.clip(d / falloff, -50.0, 50.0)))
        return total

    def centres_at(self, t_s: float) -> FloatArray:
        """Blob centres (K, 2) north/east (m) at time ``t_s`` (s)."""
        return self.centres_ne_m + np.array(self.drift_ne_mps) * t_s

    def value(self, n_m: ArrayLike, e_m: ArrayLike, t_s: float = 0.0) -> FloatArray:
        """Concentration (percent, 0..100) at NED points (any shape), at time ``t_s`` (s)."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        total = np.zeros(np.broadcast(n, e).shape)
        for (cn, ce), peak, (s1, s2), h in zip(
            self.centres_at(t_s), self.peaks_pct, self.sigmas_m, self.headings_rad, strict=True
        ):
            dn, de = n - cn, e - ce
            u = dn * math.cos(h) + de * math.sin(h)
            v = -dn * math.sin(h) + de * math.cos(h)
            total += peak * np.exp(-0.5 * ((u / s1) ** 2 + (v / s2) ** 2))
        total += self._polygons_at(n, e, t_s)
        return np.minimum(total, 100.0)

    def value_at(self, n_m: float, e_m: float, t_s: float = 0.0) -> float:
        """Concentration (percent) at one NED point: the scalar fast path of :meth:`value`
        (:attr:`point`'s)."""
        return self.point.value_at(n_m, e_m, t_s)

    @cached_property
    def point(self) -> PointField:
        """The field as plain floats, for the value at one point at a time: what the
        simulated sensor reads (within 1e-9 percent of :meth:`value`)."""
        blobs = [
            (
                float(c[0]),
                float(c[1]),
                math.cos(h),
                math.sin(h),
                float(s[0]),
                float(s[1]),
                float(p),
            )
            for c, h, s, p in zip(
                self.centres_ne_m, self.headings_rad, self.sigmas_m, self.peaks_pct, strict=True
            )
        ]
        polygons = [
            (polygon_edges([(float(x), float(y)) for x, y in poly.exterior.coords]), peak, falloff)
            for poly, _, peak, falloff in self.polygons
        ]
        return PointField(blobs, polygons, self.drift_ne_mps)

    def value_track(self, n_m: ArrayLike, e_m: ArrayLike, t_s: ArrayLike) -> FloatArray:
        """Concentration (percent) at each (n, e, t) of a track (arrays of one length)."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        t = np.asarray(t_s, dtype=float)
        total = np.zeros(n.shape)
        for (cn, ce), peak, (s1, s2), h in zip(
            self.centres_ne_m, self.peaks_pct, self.sigmas_m, self.headings_rad, strict=True
        ):
            dn = n - cn - self.drift_ne_mps[0] * t
            de = e - ce - self.drift_ne_mps[1] * t
            u = dn * math.cos(h) + de * math.sin(h)
            v = -dn * math.sin(h) + de * math.cos(h)
            total += peak * np.exp(-0.5 * ((u / s1) ** 2 + (v / s2) ** 2))
        total += self._polygons_at(n, e, t)
        return np.minimum(total, 100.0)

    @cached_property
    def slope_bound_pct_per_m(self) -> float:
        """An upper bound (percent per metre) on how fast the field changes with position at
        any one time: each blob's steepest slope, ``peak / (sigma_min * sqrt(e))``, and each
        polygon's, ``peak / (4 falloff)`` (its signed distance changes by at most a metre a
        metre), summed; the cap at 100 percent only flattens it."""
        blobs = sum(
            float(p) / (float(min(s)) * math.sqrt(math.e))
            for p, s in zip(self.peaks_pct, self.sigmas_m, strict=True)
        )
        return blobs + sum(peak / (4.0 * falloff) for _, _, peak, falloff in self.polygons)

    def value_for_level(
        self, n_m: ArrayLike, e_m: ArrayLike, t_s: float, level_pct: float, block: int = 8
    ) -> FloatArray:
        """:meth:`value` on a regular grid of NED points (2-D arrays, any orientation), for
        drawing the contour of ``level_pct`` from it: the same bits as :meth:`value` on
        every corner of a grid cell that the level crosses and wherever the value is
        within a slope bound of the level; elsewhere a value on the same side of the level
        (at or above it, or below) as :meth:`value`'s. Contour lines and filled regions at
        ``level_pct`` are then the same as from :meth:`value`, at the cost of the points
        near the level and one point in ``block`` x ``block`` (the scorer's 0.25 m grids
        spend most of their time far from the contour).

        The side is known from the nearest of every ``block``-th point in each direction:
        within its distance (m) times :attr:`slope_bound_pct_per_m` of it."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        if n.ndim != 2 or n.shape != e.shape or min(n.shape) < 2 * block:
            return self.value(n, e, t_s)
        rows = _every(n.shape[0], block)
        cols = _every(n.shape[1], block)
        near_r = _nearest_of(rows, n.shape[0])
        near_c = _nearest_of(cols, n.shape[1])
        coarse = self.value(n[np.ix_(rows, cols)], e[np.ix_(rows, cols)], t_s)
        z = coarse[np.ix_(near_r, near_c)]
        rep = np.ix_(rows[near_r], cols[near_c])
        away_m = np.hypot(n - n[rep], e - e[rep])
        exact = np.abs(z - level_pct) <= _widened(self.slope_bound_pct_per_m * away_m)
        z[exact] = self.value(n[exact], e[exact], t_s)
        # Every side is now right; the corners of the cells the level crosses, exact too.
        cut = np.zeros((n.shape[0] - 1, n.shape[1] - 1), dtype=bool)
        for up in (z >= level_pct, z > level_pct):  # whichever side the level itself counts on
            cut |= (up[:-1, :-1] != up[1:, :-1]) | (up[:-1, :-1] != up[:-1, 1:])
            cut |= up[:-1, :-1] != up[1:, 1:]
        corner = np.zeros(n.shape, dtype=bool)
        corner[:-1, :-1] |= cut
        corner[1:, :-1] |= cut
        corner[:-1, 1:] |= cut
        corner[1:, 1:] |= cut
        todo = corner & ~exact
        z[todo] = self.value(n[todo], e[todo], t_s)
        return z

    def at_or_above(
        self, n_m: ArrayLike, e_m: ArrayLike, t_s: ArrayLike, level_pct: float, block: int = 16
    ) -> np.ndarray:
        """Whether :meth:`value_track` is at or above ``level_pct`` at each (n, e, t) of a
        track (NED m, s; arrays of one length), the same booleans, at the cost of one point
        in ``block`` and those near the level: a track's points are close together, and
        the field changes by at most :attr:`slope_bound_pct_per_m` a metre (and as fast as
        its drift carries that)."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        t = np.asarray(t_s, dtype=float)
        if len(n) < 2 * block:
            return self.value_track(n, e, t) >= level_pct
        rep, picked = representatives(len(n), block)
        z = np.empty(len(n))
        z[picked] = self.value_track(n[picked], e[picked], t[picked])
        z = z[rep]
        away_m = np.hypot(n - n[rep], e - e[rep]) + math.hypot(*self.drift_ne_mps) * np.abs(
            t - t[rep]
        )
        near = np.abs(z - level_pct) <= _widened(self.slope_bound_pct_per_m * away_m)
        z[near] = self.value_track(n[near], e[near], t[near])
        return z >= level_pct


def _widened(bound_pct: FloatArray) -> FloatArray:
    """A slope bound (percent) widened for rounding: values are within 1e-9 percent of
    their floats."""
    return bound_pct * (1 + 1e-6) + 1e-6


def _every(size: int, block: int) -> np.ndarray:
    """Indices 0, block, 2 block, ... and the last one, of an axis of ``size``."""
    return np.unique(np.r_[np.arange(0, size, block), size - 1])


def _nearest_of(picked: np.ndarray, size: int) -> np.ndarray:
    """For each index 0..size-1, the position in ``picked`` (sorted) of the nearest one."""
    idx = np.arange(size)
    k = np.clip(np.searchsorted(picked, idx), 1, len(picked) - 1)
    return np.where(idx - picked[k - 1] <= picked[k] - idx, k - 1, k)


def representatives(size: int, block: int) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``size`` track points, the index of its representative (the nearest of
    every ``block``-th point and the last), and those representatives' indices."""
    picked = _every(size, block)
    return picked[_nearest_of(picked, size)], picked
