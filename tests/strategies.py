"""Hypothesis strategies: random convex quadrilateral work areas anywhere on Earth."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from zenomission.geo import ned2geodetic


@st.composite
def convex_quads(draw: st.DrawFn) -> tuple[tuple[float, float], ...]:
    """Four (lat, lon) vertices of a convex quadrilateral, in a random order.

    Centre anywhere with |lat| <= 80, longitudes near the antimeridian included; a
    cyclic quadrilateral (radius 20..450 m), stretched and rotated (affine maps keep it
    convex), so every vertex is within 1 km of every other.
    """
    lat0 = draw(st.floats(-80, 80))
    lon0 = draw(st.one_of(st.floats(-180, 180), st.floats(179.99, 180), st.floats(-180, -179.99)))
    radius = draw(st.floats(20, 450))
    stretch = draw(st.floats(0.3, 1.0))
    rot = draw(st.floats(0, 2 * math.pi))
    gaps = [draw(st.floats(0.35, 2.0)) for _ in range(4)]
    total = sum(gaps)
    angles = np.cumsum([0.0, *(g / total * 2 * math.pi for g in gaps[:3])])
    x = radius * np.cos(angles)
    y = radius * stretch * np.sin(angles)
    n = x * math.cos(rot) - y * math.sin(rot)
    e = x * math.sin(rot) + y * math.cos(rot)
    lat, lon, _ = ned2geodetic(n, e, 0.0, lat0, lon0)
    pts = [(float(a), float(b)) for a, b in zip(lat, lon, strict=True)]
    perm = draw(st.permutations(range(4)))
    return tuple(pts[i] for i in perm)
