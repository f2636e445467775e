"""Transects (lawnmower) inside the work area, clear of the border.

Parallel lines ``spacing_m`` apart across the area shrunk by ``border_clearance``,
flown back and forth. The sweep direction, the end to start from and the order of the
lines are the ones (direction tried every degree and along every side) that make the
whole trip shortest: launch point -> first line, the lines, last line -> recovery point.
So the pattern starts at the end nearest the launch point and ends at the recovery point.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Sequence
from typing import TypeVar

import numpy as np
import shapely
from shapely.geometry import Polygon

from zenomission.area import LatLon, WorkArea
from zenomission.errors import PlanningError
from zenomission.geo import FloatArray
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.patterns.common import build_mission

T = TypeVar("T")


def sweep_lines(region: Polygon, heading_rad: float, spacing_m: float) -> list[FloatArray]:
    """Segments (2x2 arrays, Local m) across ``region`` along ``heading_rad``, ``spacing_m`` apart.

    The heading is measured in the Local (a, b) plane from the a axis. Lines are centred
    so that the margins at both sides are equal; a region narrower than one spacing
    gets a single line through its middle.
    """
    return sweep_lines_many(region, (heading_rad,), spacing_m)[0]


def sweep_lines_many(
    region: Polygon, headings_rad: Sequence[float], spacing_m: float
) -> list[list[FloatArray]]:
    """:func:`sweep_lines` for each of ``headings_rad`` (rad), cut out of the region in one
    call to GEOS (the same segments, to the bit, as one heading at a time)."""
    pts = np.asarray(region.exterior.coords)
    ends = []
    for heading_rad in headings_rad:
        d = np.array([math.cos(heading_rad), math.sin(heading_rad)])
        nrm = np.array([-d[1], d[0]])
        off = pts @ nrm
        along = pts @ d
        lo, hi = float(off.min()), float(off.max())
        width = hi - lo
        count = max(1, math.ceil(width / spacing_m - 1e-9))
        first = lo + (width - (count - 1) * spacing_m) / 2
        reach = float(along.max() - along.min()) + 10.0
        base = float(along.min()) - 5.0
        o = first + spacing_m * np.arange(count)
        ends.append(
            np.stack([nrm * o[:, None] + d * base, nrm * o[:, None] + d * (base + reach)], axis=1)
        )
    segs = shapely.intersection(shapely.linestrings(np.concatenate(ends)), region)
    kept = ~shapely.is_empty(segs) & (shapely.length(segs) >= 1e-6)
    simple = kept & (shapely.get_type_id(segs) == shapely.GeometryType.LINESTRING)
    # A line's two ends: its first and last coordinates (a part-line's, the longest part's).
    tips = np.full((len(segs), 2, 2), np.nan)
    tips[simple, 0] = shapely.get_coordinates(shapely.get_point(segs[simple], 0))
    tips[simple, 1] = shapely.get_coordinates(shapely.get_point(segs[simple], -1))
    for k in np.flatnonzero(kept & ~simple):
        coords = np.asarray(max(segs[k].geoms, key=lambda g: g.length).coords)
        tips[k] = coords[0], coords[-1]
    out: list[list[FloatArray]] = []
    k0 = 0
    for e in ends:
        out.append([tips[k].copy() for k in range(k0, k0 + len(e)) if kept[k]])
        k0 += len(e)
    return out


def boustrophedon(lines: list[FloatArray], flip_first: bool) -> list[FloatArray]:
    """Points flying the lines back and forth, the first one reversed if ``flip_first``."""
    pts: list[FloatArray] = []
    for i, seg in enumerate(lines):
        forward = (i % 2 == 0) != flip_first
        a, b = (seg[0], seg[1]) if forward else (seg[1], seg[0])
        pts.extend([a, b])
    return pts


def interleaved(lines: list[T], k: int = 2, backwards: bool = False) -> list[T]:
    """The lines every ``k``-th first, then the next ``k``-th the other way, and so on
    (``backwards``: the passes from the last residue). For k = 2: 0, 2, 4, ... then ...,
    5, 3, 1: the first half of the trip crosses the whole area with lines twice as far
    apart (a patch is met in about half the time a plain lawnmower takes, on average),
    the second fills in between and ends beside the first line."""
    residues = range(k)[::-1] if backwards else range(k)
    out: list[T] = []
    for j, res in enumerate(residues):
        part = lines[res::k]
        out += part[::-1] if j % 2 else part
    return out


def coarse_first(lines: list[T], k: int = 4, first: int = 0) -> list[T]:
    """Every ``k``-th line from line ``first``, then all the others on the way back (for
    k = 4, first = 0: 0, 4, 8, ... then ..., 7, 6, 5, 3, 2, 1). The first pass crosses
    the whole area with lines k times as far apart, so a patch wider than that is met on
    it; the second fills the gaps, neighbour by neighbour, and ends beside the first
    line. Each pass crosses the area once, so its turns cost about as much whatever k
    (least when the first pass ends on the last line: the right ``first``)."""
    if k < 2:
        return list(lines)
    return lines[first::k] + [seg for i, seg in enumerate(lines) if (i - first) % k][::-1]


#: ``plan --pattern transects``: its lines must come within r of this share of the work
#: area; the shortest trip is taken among the directions that do (the best one if none).
MIN_COVERAGE = 0.95


def shortest_sweep(
    region: Polygon,
    start_local_m: FloatArray,
    end_local_m: FloatArray,
    spacing_m: float,
    side_headings_rad: Sequence[float] = (),
    cover: tuple[WorkArea, float, float] | None = None,
    interleave_within: float | None = None,
    coarse_k: int = 4,
) -> list[FloatArray]:
    """The back-and-forth points (Local m) over ``region``, lines ``spacing_m`` apart, whose
    trip start -> lines -> end is shortest: the direction tried every degree and along
    ``side_headings_rad``, the lines in either order, the first flown either way. With
    ``cover`` (the work area, r in m, a share) only the directions whose lines come within
    r of that share of it count (in a long thin area the shortest trip may run the lines
    askew and leave its ends unseen). With ``interleave_within`` (a fraction) the lines
    are flown :func:`coarse_first`, every ``coarse_k``-th first, if that trip (in its
    own shortest direction) is at most that much longer. Empty if no line fits."""
    pts = _shortest_sweep(
        region,
        (float(start_local_m[0]), float(start_local_m[1])),
        (float(end_local_m[0]), float(end_local_m[1])),
        float(spacing_m),
        tuple(float(h) for h in side_headings_rad),
        cover,
        interleave_within,
        coarse_k,
    )
    return [p.copy() for p in pts]


@functools.lru_cache(maxsize=256)
def _shortest_sweep(
    region: Polygon,
    start_local_m: tuple[float, float],
    end_local_m: tuple[float, float],
    spacing_m: float,
    side_headings_rad: tuple[float, ...],
    cover: tuple[WorkArea, float, float] | None,
    interleave_within: float | None,
    coarse_k: int,
) -> tuple[FloatArray, ...]:
    """:func:`shortest_sweep` on hashable arguments, remembered: the search over 180
    directions is the costliest step of starting a mission, and a bench or a sweep starts
    many from the same few places (the same inputs give the same floats)."""
    start, end = np.array(start_local_m), np.array(end_local_m)
    plain = _shortest(region, start, end, _sweeps(region, spacing_m, side_headings_rad), cover)
    if plain is None:
        return ()
    chosen = plain[1]
    if interleave_within is not None:
        other = _shortest(
            region, start, end, _sweeps(region, spacing_m, side_headings_rad, coarse_k), cover
        )
        if other is not None and other[0] <= (1.0 + interleave_within) * plain[0]:
            chosen = other[1]
    for p in chosen:
        p.setflags(write=False)
    return tuple(chosen)


class _Sweep:
    """One way of flying a direction's lines: its points (Local m), their length (m), and
    the shares of work areas within r of it, as they are asked for."""

    def __init__(self, pts: FloatArray, length_m: float) -> None:
        self.pts = pts  # (N, 2), read-only
        self.length_m = length_m
        self._coverage: dict[tuple[WorkArea, float], float] = {}

    @classmethod
    def flying(
        cls, ends: FloatArray, orders: Sequence[Sequence[int]], flips: Sequence[bool]
    ) -> _Variants:
        """The sweeps flying the lines ``ends`` ((n, 2, 2): each line's two ends) in each
        of ``orders`` (indices), back and forth, the first reversed where ``flips``:
        what :func:`boustrophedon` makes of them, in one array operation (the lengths
        the same floats as each row summed alone: numpy sums a row of a C-ordered
        array the same way whether alone or along an axis)."""
        seg = ends[np.asarray(orders, dtype=int)]  # (V, n, 2, 2)
        n = seg.shape[1]
        forward = (np.arange(n) % 2 == 0)[None, :] != np.asarray(flips, dtype=bool)[:, None]
        pts = np.where(forward[:, :, None, None], seg, seg[:, :, ::-1]).reshape(len(seg), 2 * n, 2)
        pts.setflags(write=False)
        steps = np.hypot(pts[:, 1:, 0] - pts[:, :-1, 0], pts[:, 1:, 1] - pts[:, :-1, 1])
        return _Variants(pts, steps.sum(axis=1))

    def coverage(self, area: WorkArea, radius_m: float) -> float:
        """Share (0..1) of ``area`` within ``radius_m`` (m) of the points."""
        key = (area, radius_m)
        if key not in self._coverage:
            self._coverage[key] = area.path_coverage(self.pts, radius_m, quad_segs=4)
        return self._coverage[key]


class _Variants:
    """A direction's sweeps (:meth:`_Sweep.flying`), as arrays: the points (V, N, 2, Local
    m, read-only) and lengths (V, m); each :class:`_Sweep` made when it is first asked
    for, then kept (with the coverages it has worked out)."""

    def __init__(self, pts: FloatArray, lengths_m: FloatArray) -> None:
        self.pts = pts
        self.lengths_m = lengths_m
        self._made: dict[int, _Sweep] = {}

    def __len__(self) -> int:
        return len(self.pts)

    def __getitem__(self, k: int) -> _Sweep:
        sweep = self._made.get(k)
        if sweep is None:
            sweep = self._made[k] = _Sweep(self.pts[k], float(self.lengths_m[k]))
        return sweep

    def __iter__(self) -> Iterator[_Sweep]:
        return (self[k] for k in range(len(self)))

    def trips_m(self, start_local_m: FloatArray, end_local_m: FloatArray) -> list[float]:
        """Each sweep's trip (m): start -> its first point, its length, its last -> end
        (the same floats as worked out sweep by sweep)."""
        first, last = self.pts[:, 0], self.pts[:, -1]
        to_first = np.hypot(first[:, 0] - start_local_m[0], first[:, 1] - start_local_m[1])
        from_last = np.hypot(last[:, 0] - end_local_m[0], last[:, 1] - end_local_m[1])
        trips: list[float] = (to_first + self.lengths_m + from_last).tolist()
        return trips


@functools.lru_cache(maxsize=64)
def _orders(n: int, coarse_k: int) -> tuple[tuple[tuple[int, ...], ...], tuple[bool, ...]]:
    """The orders (indices) and first-line flips :func:`_sweeps` flies ``n`` lines in."""
    orders: list[tuple[int, ...]] = []
    flips: list[bool] = []
    for order in (list(range(n)), list(range(n))[::-1]):
        for first in range(max(1, coarse_k)):
            arranged = tuple(coarse_first(order, coarse_k, first))
            for flip in (False, True):
                orders.append(arranged)
                flips.append(flip)
    return tuple(orders), tuple(flips)


@functools.lru_cache(maxsize=64)
def _sweeps(
    region: Polygon,
    spacing_m: float,
    side_headings_rad: tuple[float, ...],
    coarse_k: int = 1,
) -> tuple[_Variants, ...]:
    """For each direction tried (every degree and along the sides, in heading order, those
    whose lines fit): its lines flown in either order (:func:`coarse_first` with
    ``coarse_k`` > 1, from each of the first k lines), the first either way. What does
    not depend on the launch and recovery points, remembered: missions launched from
    many places over one area share it."""
    headings = {math.radians(deg) for deg in range(180)}
    headings.update(h % math.pi for h in side_headings_rad)
    out = []
    for lines in _lines(region, tuple(sorted(headings)), spacing_m):
        if not lines:
            continue
        orders, flips = _orders(len(lines), coarse_k)
        out.append(_Sweep.flying(np.asarray(lines), orders, flips))
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _lines(
    region: Polygon, headings_rad: tuple[float, ...], spacing_m: float
) -> tuple[list[FloatArray], ...]:
    """:func:`sweep_lines_many`, remembered: the plain and the interleaved sweeps of a
    region draw the same lines in every direction (read-only)."""
    out = sweep_lines_many(region, headings_rad, spacing_m)
    for lines in out:
        for seg in lines:
            seg.setflags(write=False)
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _reach(region: Polygon, area: WorkArea, radius_m: float) -> float:
    """Share (0..1) of ``area`` within ``radius_m`` (m) of ``region``."""
    return float(
        region.buffer(radius_m, quad_segs=4).intersection(area.polygon).area / area.area_m2
    )


def _shortest(
    region: Polygon,
    start_local_m: FloatArray,
    end_local_m: FloatArray,
    sweeps: tuple[_Variants, ...],
    cover: tuple[WorkArea, float, float] | None,
) -> tuple[float, list[FloatArray]] | None:
    """:func:`shortest_sweep`'s (trip length m, points) among ``sweeps``, or None."""
    candidates: list[tuple[float, _Sweep]] = []
    for variants in sweeps:
        # What the vehicle flies: launch -> first line, the lines, last -> recovery.
        trips = variants.trips_m(start_local_m, end_local_m)
        best = 0
        for k in range(1, len(trips)):
            if trips[k] < trips[best] - 1e-9:
                best = k
        candidates.append((trips[best], variants[best]))
    if not candidates:
        return None
    # The first of the shortest (within 1e-9 m), in heading order.
    shortest = min(c[0] for c in candidates)
    ranked = sorted(
        range(len(candidates)),
        key=lambda k: (
            candidates[k][0] > shortest + 1e-9,
            candidates[k][0] if candidates[k][0] > shortest + 1e-9 else 0.0,
            k,
        ),
    )
    if cover is None:
        return _listed(candidates[ranked[0]])
    area, radius, share_needed = cover
    # No better than lines over the whole region can do (a clearance wider than r).
    share_needed = min(share_needed, _reach(region, area, radius) - 0.01)
    best_cover = (-1.0, candidates[ranked[0]])
    for k in ranked:
        share = candidates[k][1].coverage(area, radius)
        if share >= share_needed:
            return _listed(candidates[k])
        if share > best_cover[0]:
            best_cover = (share, candidates[k])
    return _listed(best_cover[1])


def _listed(candidate: tuple[float, _Sweep]) -> tuple[float, list[FloatArray]]:
    """(trip length m, a fresh list of the sweep's points)."""
    return candidate[0], list(candidate[1].pts)


def side_headings_rad(params: Params) -> list[float]:
    """The directions (rad, Local a-b plane) of the work area's four sides."""
    v = params.area.vertices_local_m
    return [math.atan2(*(v[(i + 1) % 4] - v[i])[::-1]) for i in range(4)]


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
    recovery = area.to_local(params.recovery_ll_deg)
    pts = shortest_sweep(
        region,
        area.to_local(start_ll_deg),
        recovery,
        spacing,
        side_headings_rad(params),
        # Lines further apart than 2 r reach r of at most 2 r / spacing of the area.
        cover=(
            area,
            params.radius_m,
            MIN_COVERAGE * min(1.0, 2 * params.radius_m / spacing),
        ),
    )
    if not pts:
        raise PlanningError("no transect fits inside the work area")
    names = [f"T{i + 1:02d}" for i in range(len(pts))]
    if float(np.hypot(*(pts[-1] - recovery))) > 1e-3:
        pts.append(recovery)
        names.append("R")
    return build_mission(
        "transects", params, start_ll_deg, pts, names, exact_ll_deg={"R": params.recovery_ll_deg}
    )
