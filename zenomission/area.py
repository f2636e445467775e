"""The work area: canonical vertex order, the circumscribed grid rectangle, containment.

The canonical order is counter-clockwise seen from above with WP0 the easternmost
vertex (ties: the northernmost of the easternmost). Everything downstream uses the
canonical order; :func:`canonical_order` tells how a file's order differs from it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from zenomission.geo import FloatArray, LocalFrame, geodetic2ned, remember_converted

LatLon = tuple[float, float]

#: The Local origin sits this far (m) outside the circumscribed rectangle's corner, so that
#: every point of the area has Local coordinates >= 0 despite floating-point rounding.
ORIGIN_PAD_M = 1e-6


def _ned_at(vertices_ll_deg: tuple[LatLon, ...], origin: LatLon) -> FloatArray:
    """(N, 2) array of north, east (m) of the vertices in the NED frame at ``origin``."""
    lat = np.array([v[0] for v in vertices_ll_deg])
    lon = np.array([v[1] for v in vertices_ll_deg])
    n, e, _ = geodetic2ned(lat, lon, 0.0, *origin)
    return np.column_stack([n, e])


def canonical_order(vertices_ll_deg: tuple[LatLon, ...]) -> tuple[int, ...]:
    """Indices into ``vertices_ll_deg`` giving the canonical order.

    Counter-clockwise seen from above (angles about the centroid increase from east
    towards north), starting at the easternmost vertex in metres (not degrees, so that
    the antimeridian is no special case); of two as far east (a rectangle drawn along a
    meridian), the northern one. The metres are taken in the frame at the least vertex
    (by latitude, then longitude), whatever the order given: the order of the order
    is the order itself (two vertices on one meridian are not as far east in the frame
    of a third one, and which is the farther depended on the vertex typed first).
    """
    ne = _ned_at(vertices_ll_deg, min(vertices_ll_deg))
    centre = ne.mean(axis=0)
    angles = np.arctan2(ne[:, 0] - centre[0], ne[:, 1] - centre[1])
    ccw = sorted(range(len(vertices_ll_deg)), key=lambda i: float(angles[i]))
    east = ne[:, 1]
    first = max(
        range(len(ccw)), key=lambda k: (round(float(east[ccw[k]]), 6), float(ne[ccw[k], 0]))
    )
    return tuple(ccw[first:] + ccw[:first])


def turn_sines(points_ne_m: FloatArray) -> FloatArray:
    """Sine of the turn at each vertex of a closed polygon given as (north, east) rows.

    Positive for a counter-clockwise turn seen from above. All positive (and not tiny)
    means a strictly convex polygon in counter-clockwise order.
    """
    pts = np.asarray(points_ne_m, dtype=float)
    prev = pts - np.roll(pts, 1, axis=0)
    nxt = np.roll(pts, -1, axis=0) - pts
    # In (east, north) coordinates the z of prev x nxt is positive for a CCW turn.
    cross = prev[:, 1] * nxt[:, 0] - prev[:, 0] * nxt[:, 1]
    norms = np.linalg.norm(prev, axis=1) * np.linalg.norm(nxt, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norms > 0, cross / norms, 0.0)


#: How many :meth:`WorkArea.to_local` answers an area remembers (then it starts again).
_LOCAL_OF_SIZE = 8192


@dataclass(frozen=True)
class WorkArea:
    """A convex quadrilateral work area in canonical order, with its Local grid frame.

    ``vertices_ll_deg`` are (lat, lon) in canonical order; the NED origin is WP0. The
    Local frame is aligned with the minimum-area rectangle that circumscribes the area,
    with its origin at that rectangle's corner, so every point of the area has Local
    coordinates ``a, b >= 0`` (the report's lake trial had negative ones).
    """

    vertices_ll_deg: tuple[LatLon, ...]
    frame: LocalFrame
    extent_m: tuple[float, float]
    cell_m: tuple[float, float] = (1.0, 1.0)
    _cache: dict[str, object] = field(default_factory=dict, compare=False, repr=False)
    #: :meth:`to_local`'s answers (pyproj's cost per call is most of it): the planner's
    #: guard converts the same waypoints back again and again.
    _local_of: dict[tuple[float, float], tuple[float, float]] = field(
        default_factory=dict, compare=False, repr=False
    )

    @classmethod
    def from_vertices(
        cls,
        vertices_ll_deg: tuple[LatLon, ...] | list[LatLon],
        cell_m: tuple[float, float] = (1.0, 1.0),
    ) -> WorkArea:
        """Build the area from vertices in any order (lat, lon deg); cells in metres (a, b)."""
        typed = tuple((float(v[0]), float(v[1])) for v in vertices_ll_deg)
        order = canonical_order(typed)
        verts = tuple(typed[i] for i in order)
        origin = verts[0]
        ne = _ned_at(verts, origin)
        rect = Polygon([(e, n) for n, e in ne]).minimum_rotated_rectangle
        corners = np.array(rect.exterior.coords[:4])  # (east, north)
        edge = corners[1] - corners[0]
        # alpha: bearing of one rectangle side, folded into [0, 90) deg so it is unique.
        alpha = math.atan2(edge[0], edge[1]) % (math.pi / 2)
        c, s = math.cos(alpha), math.sin(alpha)
        a = c * ne[:, 0] + s * ne[:, 1]
        b = -s * ne[:, 0] + c * ne[:, 1]
        offset = (float(a.min()) - ORIGIN_PAD_M, float(b.min()) - ORIGIN_PAD_M)
        extent = (
            float(a.max() - a.min()) + 2 * ORIGIN_PAD_M,
            float(b.max() - b.min()) + 2 * ORIGIN_PAD_M,
        )
        frame = LocalFrame(origin_ll_deg=origin, alpha_rad=alpha, offset_local_m=offset)
        return cls(vertices_ll_deg=verts, frame=frame, extent_m=extent, cell_m=cell_m)

    # --- geometry in Local metres -------------------------------------------------
    @cached_property
    def vertices_local_m(self) -> FloatArray:
        """(4, 2) array of the canonical vertices' Local (a, b) in metres."""
        lat = np.array([v[0] for v in self.vertices_ll_deg])
        lon = np.array([v[1] for v in self.vertices_ll_deg])
        a, b = self.frame.geodetic2local(lat, lon)
        return np.column_stack([a, b])

    @cached_property
    def polygon(self) -> Polygon:
        """The area as a shapely polygon in Local (a, b) metres."""
        return Polygon(self.vertices_local_m)

    @property
    def area_m2(self) -> float:
        """Area (m2), in the Local plane."""
        return float(self.polygon.area)

    @property
    def perimeter_m(self) -> float:
        """Perimeter (m)."""
        return float(self.polygon.length)

    @property
    def side_lengths_m(self) -> tuple[float, ...]:
        """Lengths (m) of the sides WP0-WP1, WP1-WP2, WP2-WP3, WP3-WP0."""
        v = self.vertices_local_m
        return tuple(float(np.hypot(*(v[(i + 1) % 4] - v[i]))) for i in range(4))

    @property
    def grid_shape(self) -> tuple[int, int]:
        """(rows, columns) of the circumscribed grid of ``cell_m`` cells."""
        rows = max(1, math.ceil(self.extent_m[0] / self.cell_m[0]))
        cols = max(1, math.ceil(self.extent_m[1] / self.cell_m[1]))
        return rows, cols

    def midpoint_local_m(self, i: int, j: int) -> FloatArray:
        """Midpoint (Local m) of the side between canonical vertices i and j."""
        v = self.vertices_local_m
        return np.asarray(0.5 * (v[i] + v[j]))

    def contains_local(self, a_m: float, b_m: float, tolerance_m: float = 1e-3) -> bool:
        """True if Local (a, b) (m) is inside the area or within ``tolerance_m`` of it."""
        return bool(self.polygon.distance(Point(a_m, b_m)) <= tolerance_m)

    def distance_to_border_m(self, a_m: float, b_m: float) -> float:
        """Signed distance (m) to the border: positive inside, negative outside."""
        p = Point(a_m, b_m)
        d = float(self.polygon.exterior.distance(p))
        return d if self.polygon.covers(p) else -d

    def inner(self, clearance_m: float) -> Polygon:
        """The area shrunk by ``clearance_m`` (m) (mitred corners), possibly empty.
        Remembered: the guard asks for the same few insets on every list it checks."""
        if clearance_m <= 0:
            return self.polygon
        return _inner(self, float(clearance_m))

    def cell_of(self, a_m: float, b_m: float) -> tuple[int, int]:
        """Grid cell [row, column] of Local (a, b) (m), as the report's [int(a), int(b)]."""
        return math.floor(a_m / self.cell_m[0]), math.floor(b_m / self.cell_m[1])

    def to_local(self, point_ll_deg: LatLon) -> FloatArray:
        """Geodetic (lat, lon) deg -> Local (a, b) m."""
        key = (float(point_ll_deg[0]), float(point_ll_deg[1]))
        local = self._local_of.get(key)
        if local is None:
            a, b = self.frame.geodetic2local(key[0], key[1])
            local = (float(a), float(b))
            if len(self._local_of) >= _LOCAL_OF_SIZE:
                self._local_of.clear()
            self._local_of[key] = local
        return np.array(local)

    def to_local_many(self, points_ll_deg: Sequence[LatLon]) -> list[tuple[float, float]]:
        """:meth:`to_local` of each (lat, lon) deg, as (a, b) m tuples: those not yet
        remembered converted in one call to pyproj (the same floats as one by one)."""
        keys = [(float(p[0]), float(p[1])) for p in points_ll_deg]
        remember_converted(self._local_of, keys, self.frame.geodetic2local, _LOCAL_OF_SIZE)
        return [self._local_of[k] for k in keys]

    def inner_edges(self, clearance_m: float) -> tuple[tuple[float, float, float], ...]:
        """The lines bounding :meth:`inner` (``clearance_m`` m) as (n_a, n_b, c): unit
        inward normal and offset, so that n . p - c (m) is a point's distance inside that
        side's line. Remembered, as :meth:`inner`. Empty where the inner area is."""
        return _inner_edges(self, float(clearance_m))

    def to_geodetic(self, point_local_m: FloatArray | tuple[float, float]) -> LatLon:
        """Local (a, b) m -> geodetic (lat, lon) deg."""
        lat, lon = self.frame.local2geodetic(point_local_m[0], point_local_m[1])
        return float(lat), float(lon)

    def path_coverage(
        self, path_local_m: FloatArray, radius_m: float, quad_segs: int = 16
    ) -> float:
        """Fraction (0..1) of the area within ``radius_m`` (m) of the polyline given in Local
        m (its round ends and corners drawn with ``quad_segs`` segments a quarter circle)."""
        if len(path_local_m) == 0:
            return 0.0
        geom = Point(path_local_m[0]) if len(path_local_m) == 1 else LineString(path_local_m)
        reach = geom.buffer(radius_m, quad_segs=quad_segs)
        if not reach.is_valid:
            # GEOS can draw a path that runs back along itself (a lawnmower's turns flown
            # again on the way back) as a self-intersecting polygon. The union of its
            # segments' buffers is the same region (round joins), and valid.
            pts = np.asarray(path_local_m, dtype=float)
            segments = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
            reach = shapely.union_all(shapely.buffer(segments, radius_m, quad_segs=quad_segs))
        covered = shapely.intersection(reach, self.polygon)
        return float(covered.area / self.polygon.area)


@lru_cache(maxsize=256)
def _inner(area: WorkArea, clearance_m: float) -> Polygon:
    """:meth:`WorkArea.inner` of a positive clearance (m)."""
    return area.polygon.buffer(-clearance_m, join_style="mitre")


@lru_cache(maxsize=256)
def _inner_edges(area: WorkArea, clearance_m: float) -> tuple[tuple[float, float, float], ...]:
    """:meth:`WorkArea.inner_edges`: the inner polygon's own sides (a convex area's inner
    area is convex), those shorter than a micrometre skipped."""
    zone = area.inner(clearance_m)
    if zone.is_empty or not isinstance(zone, Polygon):
        return ()
    pts = np.asarray(zone.exterior.coords, dtype=float)
    # Counter-clockwise in (a, b): the inward normal of side p -> q is (q - p) turned left.
    sign = 1.0 if zone.exterior.is_ccw else -1.0
    out = []
    for (pa, pb), (qa, qb) in zip(pts[:-1].tolist(), pts[1:].tolist(), strict=True):
        length = math.hypot(qa - pa, qb - pb)
        if length < 1e-6:
            continue
        na, nb = -sign * (qb - pb) / length, sign * (qa - pa) / length
        out.append((na, nb, na * pa + nb * pb))
    return tuple(out)
