"""The pollutant field at one point, in plain floats: what the simulated sensor reads at
every step (compiled, see ``zenomission/native.py``).

:class:`PointField` holds the same patches as :class:`zenomission.sim.field.Field`, taken
apart into floats when it is made (``Field.point``), and gives ``Field.value`` to within
rounding, 1e-9 percent. Positions are NED north, east metres at the work area's origin;
times are seconds; values are percent.
"""

from __future__ import annotations

import itertools
import math

#: A polygon's edges for :func:`signed_distance_m`: (north, east) of each edge's start
#: (m), its vector to the next vertex (m), and its squared length (m2, at least 1e-12).
Edges = tuple[tuple[float, float, float, float, float], ...]
#: A blob for :class:`PointField`: centre north, east (m), cosine and sine of its
#: heading, sigmas along and across it (m), peak (percent).
Blob = tuple[float, float, float, float, float, float, float]


def signed_distance_m(edges: Edges, n_m: float, e_m: float) -> float:
    """Distance (m) from NED (n, e) to a polygon's boundary, negative inside (even-odd rule).

    Plain floats over the edges: for a patch's tens of edges this costs less than numpy's
    per-call overhead or shapely's per-point objects."""
    best = math.inf
    inside = False
    for a0, a1, d0, d1, seg2 in edges:
        rel_n = n_m - a0
        rel_e = e_m - a1
        u = (rel_n * d0 + rel_e * d1) / seg2
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
        x = rel_n - u * d0
        y = rel_e - u * d1
        q = x * x + y * y
        if q < best:
            best = q
        # Edges crossing the line n = n_m to the east of the point.
        if (a0 > n_m) != (a0 + d0 > n_m) and a1 + (n_m - a0) / d0 * d1 > e_m:
            inside = not inside
    dist = math.sqrt(best)
    return -dist if inside else dist


def polygon_edges(ring_ne_m: list[tuple[float, float]]) -> Edges:
    """A closed ring's edges (first vertex repeated last; NED north, east m) as
    :func:`signed_distance_m` takes them."""
    out = []
    for (a0, a1), (b0, b1) in itertools.pairwise(ring_ne_m):
        d0 = b0 - a0
        d1 = b1 - a1
        out.append((a0, a1, d0, d1, max(d0 * d0 + d1 * d1, 1e-12)))
    return tuple(out)


class PointField:
    """Blobs and polygon patches as floats, drifting at ``drift_ne_mps`` (m/s north, east).

    ``polygons`` are (edges, peak percent, falloff m) each."""

    def __init__(
        self,
        blobs: list[Blob],
        polygons: list[tuple[Edges, float, float]],
        drift_ne_mps: tuple[float, float],
    ) -> None:
        self.blobs = blobs
        self.polygons = polygons
        self.drift_n_mps = drift_ne_mps[0]
        self.drift_e_mps = drift_ne_mps[1]

    def value_at(self, n_m: float, e_m: float, t_s: float) -> float:
        """Concentration (percent, 0..100) at NED (n, e) m, at time ``t_s`` (s)."""
        total = 0.0
        dn0 = self.drift_n_mps * t_s
        de0 = self.drift_e_mps * t_s
        for cn, ce, ch, sh, s1, s2, peak in self.blobs:
            dn = n_m - cn - dn0
            de = e_m - ce - de0
            u = (dn * ch + de * sh) / s1
            v = (-dn * sh + de * ch) / s2
            q = u * u + v * v
            if q < 200.0:  # exp(-100) is nothing
                total += peak * math.exp(-0.5 * q)
        for edges, peak, falloff in self.polygons:
            d = signed_distance_m(edges, n_m - dn0, e_m - de0)
            total += peak / (1.0 + math.exp(max(-50.0, min(50.0, d / falloff))))
        return min(total, 100.0)
