"""Frames: geodetic (WGS84 lat/lon) <-> NED at a geodetic origin <-> Local.

Conventions, stated once for the whole package:

* geodetic positions are ``(lat_deg, lon_deg)`` in that order (GeoJSON, which is
  lon/lat, is handled only in :mod:`zenomission.export.geojson`);
* NED is north, east, down in metres from a geodetic origin on the WGS84 ellipsoid,
  computed with pyproj (ECEF then a topocentric rotation: exact, not flat-earth);
* Local is the grid frame of the report: a NED frame rotated about the down axis by
  ``alpha_rad`` and shifted so that its origin is a corner of the rectangle that
  circumscribes the work area. ``a`` runs along the grid rows' index, ``b`` along the
  columns' index, both in metres, ``b`` 90 deg clockwise from ``a`` seen from above.

The report's flat-earth :func:`ll2ne` is kept for comparison only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Final, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pyproj import Geod, Transformer
from pyproj.enums import TransformDirection

WGS84_A_M: Final = 6378137.0
WGS84_F: Final = 1 / 298.257223563
GEOD: Final = Geod(ellps="WGS84")

#: An explicit alias: to a build without numpy (see setup.py) it is Any, not an error.
FloatArray: TypeAlias = NDArray[np.float64]


@lru_cache(maxsize=64)
def _topocentric(lat0_deg: float, lon0_deg: float, h0_m: float) -> Transformer:
    """The pyproj pipeline geodetic (lat, lon, h) -> ENU at the given origin."""
    pipeline = (
        "+proj=pipeline "
        "+step +proj=axisswap +order=2,1 "
        "+step +proj=unitconvert +xy_in=deg +xy_out=rad "
        "+step +proj=cart +ellps=WGS84 "
        f"+step +proj=topocentric +ellps=WGS84 +lat_0={lat0_deg!r} +lon_0={lon0_deg!r} "
        f"+h_0={h0_m!r}"
    )
    return Transformer.from_pipeline(pipeline)


def geodetic2ned(
    lat_deg: ArrayLike,
    lon_deg: ArrayLike,
    h_m: ArrayLike,
    lat0_deg: float,
    lon0_deg: float,
    h0_m: float = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic (deg, deg, m above the ellipsoid) -> NED (m) at the origin (deg, deg, m).

    Exact on the WGS84 ellipsoid (pyproj). Accepts scalars or arrays; returns arrays.
    """
    lat, lon, h = np.broadcast_arrays(
        np.asarray(lat_deg, dtype=float),
        np.asarray(lon_deg, dtype=float),
        np.asarray(h_m, dtype=float),
    )
    east, north, up = _topocentric(float(lat0_deg), float(lon0_deg), float(h0_m)).transform(
        np.array(lat), np.array(lon), np.array(h)
    )
    return np.asarray(north), np.asarray(east), -np.asarray(up)


def ned2geodetic(
    n_m: ArrayLike,
    e_m: ArrayLike,
    d_m: ArrayLike,
    lat0_deg: float,
    lon0_deg: float,
    h0_m: float = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """NED (m) at the origin (deg, deg, m) -> geodetic (lat deg, lon deg in [-180, 180], h m)."""
    e, n, u = np.broadcast_arrays(
        np.asarray(e_m, dtype=float), np.asarray(n_m, dtype=float), -np.asarray(d_m, dtype=float)
    )
    lat, lon, h = _topocentric(float(lat0_deg), float(lon0_deg), float(h0_m)).transform(
        np.array(e), np.array(n), np.array(u), direction=TransformDirection.INVERSE
    )
    lon = (np.asarray(lon) + 180.0) % 360.0 - 180.0
    return np.asarray(lat), lon, np.asarray(h)


def ll2ne(origin_ll_deg: tuple[float, float], point_ll_deg: tuple[float, float]) -> list[float]:
    """The report's flat-earth lat/lon (deg) -> [north, east] (m) (its Listing 2.1), kept verbatim.

    It uses the WGS84 meridian and prime-vertical radii at the origin's latitude.
    Compared with :func:`geodetic2ned` it is off by 8.6 cm at 1 km from the origin at
    the sample lake's latitude (43.7 deg), under 1 mm at the equator, 16 cm at 60 deg
    and 51 cm at 80 deg (worst bearing; tests/test_geo.py measures it), which is why
    zenomission does not use it.
    """
    lat0 = math.radians(origin_ll_deg[0])
    lon0 = math.radians(origin_ll_deg[1])
    lat = math.radians(point_ll_deg[0])
    lon = math.radians(point_ll_deg[1])
    dlat = lat - lat0
    dlon = lon - lon0
    e2 = 2 * WGS84_F - WGS84_F * WGS84_F
    rn = WGS84_A_M / math.sqrt(1 - e2 * math.sin(lat0) * math.sin(lat0))
    rm = rn * (1 - e2) / (1 - e2 * math.sin(lat0) * math.sin(lat0))
    n = dlat / math.atan2(1, rm)
    e = dlon / math.atan2(1, rn * math.cos(lat0))
    return [n, e]


def rotation_ned2local(alpha_rad: float) -> FloatArray:
    """The report's 2x2 rotation C_ne2lo (Listing 2.2): [a, b] = C @ [n, e]."""
    c, s = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array([[c, s], [-s, c]])


@dataclass(frozen=True)
class LocalFrame:
    """A Local grid frame: NED at ``origin_ll_deg`` rotated by ``alpha_rad``, then shifted.

    ``offset_local_m`` is subtracted after the rotation, so that ``(a, b) =
    C_ne2lo(alpha) @ (n, e) - offset``. :func:`zenomission.area.WorkArea` builds one in
    which every point of the work area has ``a, b >= 0``.
    """

    origin_ll_deg: tuple[float, float]
    alpha_rad: float
    offset_local_m: tuple[float, float]

    def ned2local(self, n_m: ArrayLike, e_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """NED north, east (m) -> Local a, b (m)."""
        c, s = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        return c * n + s * e - self.offset_local_m[0], -s * n + c * e - self.offset_local_m[1]

    def local2ned(self, a_m: ArrayLike, b_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Local a, b (m) -> NED north, east (m)."""
        c, s = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        a = np.asarray(a_m, dtype=float) + self.offset_local_m[0]
        b = np.asarray(b_m, dtype=float) + self.offset_local_m[1]
        return c * a - s * b, s * a + c * b

    def geodetic2local(
        self, lat_deg: ArrayLike, lon_deg: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Geodetic lat, lon (deg, on the ellipsoid) -> Local a, b (m)."""
        few = _few_points(lat_deg, lon_deg)
        if few is not None:
            shape, lats, lons = few
            out = [self._geodetic2local_point(la, lo) for la, lo in zip(lats, lons, strict=True)]
            return _columns(out, shape)
        n, e, _ = geodetic2ned(lat_deg, lon_deg, 0.0, *self.origin_ll_deg)
        return self.ned2local(n, e)

    def _geodetic2local_point(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """:meth:`geodetic2local` of one point (deg -> m), in floats: the same operations
        in the same order, so the same bits."""
        east, north, _ = _topocentric(*self.origin_ll_deg, 0.0).transform(lat_deg, lon_deg, 0.0)
        c, s = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        off_a, off_b = self.offset_local_m
        return c * north + s * east - off_a, -s * north + c * east - off_b

    def local2geodetic(self, a_m: ArrayLike, b_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Local a, b (m) -> geodetic lat, lon (deg), on the ellipsoid surface.

        The horizontal position is the one whose NED (n, e) is (a, b) mapped back, with
        the point kept on the local tangent plane's vertical through it; the round trip
        geodetic -> Local -> geodetic is exact to well under 1 mm within 1 km.
        """
        few = _few_points(a_m, b_m)
        if few is not None:
            shape, aa, bb = few
            out = [self._local2geodetic_point(a, b) for a, b in zip(aa, bb, strict=True)]
            return _columns(out, shape)
        n, e = self.local2ned(a_m, b_m)
        # A point on the ellipsoid at (n, e) sits slightly below the tangent plane: find
        # its down coordinate so that the inverse lands on h = 0 (one fixed-point step
        # is enough at the scale of a work area, two make it exact to float precision).
        d = np.zeros_like(np.asarray(n, dtype=float))
        for _ in range(2):
            lat, lon, h = ned2geodetic(n, e, d, *self.origin_ll_deg)
            d = d + h
        lat, lon, _ = ned2geodetic(n, e, d, *self.origin_ll_deg)
        return lat, lon

    def _local2geodetic_point(self, a_m: float, b_m: float) -> tuple[float, float]:
        """:meth:`local2geodetic` of one point (m -> deg), in floats: the same operations
        in the same order as the array functions, so the same bits."""
        c, s = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        a = a_m + self.offset_local_m[0]
        b = b_m + self.offset_local_m[1]
        n, e = c * a - s * b, s * a + c * b
        transformer = _topocentric(*self.origin_ll_deg, 0.0)
        inverse = TransformDirection.INVERSE
        d = 0.0
        for _ in range(2):
            _, _, h = transformer.transform(e, n, -d, direction=inverse)
            d = d + h
        lat, lon, _ = transformer.transform(e, n, -d, direction=inverse)
        return lat, (lon + 180.0) % 360.0 - 180.0


#: Up to this many points the frame conversions go point by point, through pyproj's
#: scalar path (about 2.5 us a call, against about 28 us for a call on arrays, most of it
#: the wrapper's): the same floats, for the planner's few waypoints at a time.
POINTWISE_MAX: Final = 8


def _few_points(
    x: ArrayLike, y: ArrayLike
) -> tuple[tuple[int, ...], list[float], list[float]] | None:
    """(shape, x values, y values) as floats for two inputs of one shape with at most
    POINTWISE_MAX elements, else None (for the array functions)."""
    xa = np.asarray(x, dtype=float)
    ya = np.asarray(y, dtype=float)
    if xa.shape != ya.shape or xa.size > POINTWISE_MAX:
        return None
    return xa.shape, xa.ravel().tolist(), ya.ravel().tolist()


def _columns(
    pairs: list[tuple[float, float]], shape: tuple[int, ...]
) -> tuple[FloatArray, FloatArray]:
    """Pairs of floats -> two arrays of ``shape`` (0-d for one point given as scalars)."""
    first = np.array([p[0] for p in pairs], dtype=float).reshape(shape)
    second = np.array([p[1] for p in pairs], dtype=float).reshape(shape)
    return first, second


def remember_converted(
    known: dict[tuple[float, float], tuple[float, float]],
    keys: Sequence[tuple[float, float]],
    convert: Callable[[list[float], list[float]], tuple[FloatArray, FloatArray]],
    limit: int,
) -> None:
    """Put into ``known`` each of ``keys`` (pairs of floats) it lacks, converted by
    ``convert`` (the first coordinates and the second ones -> two arrays) in one call:
    elementwise, the same floats as one by one, at one call's cost. Where that would
    grow ``known`` past ``limit`` entries it is emptied and all of ``keys`` converted,
    so that every one of them is in it afterwards."""
    missing = [k for k in keys if k not in known]
    if not missing:
        return
    if len(known) + len(missing) > limit:
        known.clear()
        missing = list(dict.fromkeys(keys))
    first, second = convert([k[0] for k in missing], [k[1] for k in missing])
    for k, x, y in zip(missing, first.tolist(), second.tolist(), strict=True):
        known[k] = (x, y)


def distance_m(a_ll_deg: tuple[float, float], b_ll_deg: tuple[float, float]) -> float:
    """Geodesic distance (m) on WGS84 between two (lat, lon) points in degrees."""
    _, _, dist = GEOD.inv(a_ll_deg[1], a_ll_deg[0], b_ll_deg[1], b_ll_deg[0])
    return float(dist)


def bearing_deg(a_ll_deg: tuple[float, float], b_ll_deg: tuple[float, float]) -> float:
    """Initial geodesic bearing (deg clockwise from north, in [0, 360)) from a to b."""
    az, _, _ = GEOD.inv(a_ll_deg[1], a_ll_deg[0], b_ll_deg[1], b_ll_deg[0])
    return float(az) % 360.0


#: The central differences' step (m) of :meth:`FastFrame.ned2ll_flat`'s coefficients.
FLAT_STEP_M: Final = 100.0
#: :meth:`FastFrame.ned2ll_flat` is within FLAT_ERROR_M (m) of pyproj within FLAT_RADIUS_M.
FLAT_RADIUS_M: Final = 2000.0
FLAT_ERROR_M: Final = 0.001

#: Mean Earth radius (m), only used to put a surface point back on the ellipsoid in
#: :meth:`FastFrame.ned2ll` (the sag below the tangent plane, d = r^2 / 2R).
_MEAN_RADIUS_M: Final = 6371008.8


class FastFrame:
    """Scalar float conversions for the simulation's inner loop (pyproj, no numpy arrays).

    Same frames as :class:`LocalFrame`, about ten times faster per point than the
    array functions; used for one position at a time at 10 Hz. Everything it needs is
    worked out when it is made (no cached properties: a class compiled by mypyc has no
    instance dictionary to cache them in, see setup.py).
    """

    def __init__(self, frame: LocalFrame) -> None:
        self.frame = frame
        #: The pipeline geodetic -> ENU at the frame's origin, looked up once.
        self._transformer: Transformer = _topocentric(*frame.origin_ll_deg, 0.0)
        off = frame.offset_local_m
        #: cos, sin of the Local axes' angle and the Local offset (m).
        self._rotation: tuple[float, float, float, float] = (
            math.cos(frame.alpha_rad),
            math.sin(frame.alpha_rad),
            off[0],
            off[1],
        )
        self._flat = self._flat_coefficients()

    def ll2ned(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """Geodetic (deg) -> NED north, east (m) on the ellipsoid surface."""
        e, n, _ = self._transformer.transform(lat_deg, lon_deg, 0.0)
        return n, e

    def ned2ll(self, n_m: float, e_m: float) -> tuple[float, float]:
        """NED north, east (m) of a surface point -> geodetic lat, lon (deg)."""
        up = -(n_m * n_m + e_m * e_m) / (2 * _MEAN_RADIUS_M)
        # The enum, not its name: pyproj parses a string direction on every call.
        lat, lon, _ = self._transformer.transform(
            e_m, n_m, up, direction=TransformDirection.INVERSE
        )
        return lat, (lon + 180.0) % 360.0 - 180.0

    def _flat_coefficients(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Second-order Taylor coefficients of :meth:`ned2ll` at the origin, from pyproj
        (central differences over FLAT_STEP_M): (lat0, d/dn, d/de, d2/dn2, d2/dnde,
        d2/de2) for latitude and the same for longitude, deg and deg per metre powers."""
        h = FLAT_STEP_M
        out = []
        grid = {(i, j): self.ned2ll(i * h, j * h) for i in (-1, 0, 1) for j in (-1, 0, 1)}
        lon0 = grid[0, 0][1]
        for k in (0, 1):
            # Longitudes unwrapped about the origin's: a frame on the antimeridian.
            f = {
                key: ll[0] if k == 0 else lon0 + ((ll[1] - lon0 + 180.0) % 360.0 - 180.0)
                for key, ll in grid.items()
            }
            out.append(
                (
                    f[0, 0],
                    (f[1, 0] - f[-1, 0]) / (2 * h),
                    (f[0, 1] - f[0, -1]) / (2 * h),
                    (f[1, 0] - 2 * f[0, 0] + f[-1, 0]) / (2 * h * h),
                    (f[1, 1] - f[1, -1] - f[-1, 1] + f[-1, -1]) / (4 * h * h),
                    (f[0, 1] - 2 * f[0, 0] + f[0, -1]) / (2 * h * h),
                )
            )
        return out[0], out[1]

    def ned2ll_flat(self, n_m: float, e_m: float) -> tuple[float, float]:
        """NED north, east (m) -> lat, lon (deg): :meth:`ned2ll` as a quadratic in (n, e)
        fitted at the origin, for the simulation's inner loop (pure floats, no pyproj call).

        Off pyproj by under FLAT_ERROR_M (1 mm) within FLAT_RADIUS_M (2 km) of the origin
        at any latitude to 80 deg: the third-order terms, about r^3 / R^2 (0.013 mm at
        1 km on the sample lake, where the report's flat-earth formula is 8.6 cm off;
        both tested)."""
        nn, ne, ee = n_m * n_m, n_m * e_m, e_m * e_m
        (a0, a1, a2, a3, a4, a5), (b0, b1, b2, b3, b4, b5) = self._flat
        lat = a0 + a1 * n_m + a2 * e_m + a3 * nn + a4 * ne + a5 * ee
        lon = b0 + b1 * n_m + b2 * e_m + b3 * nn + b4 * ne + b5 * ee
        return lat, (lon + 180.0) % 360.0 - 180.0

    def ned2local(self, n_m: float, e_m: float) -> tuple[float, float]:
        """NED (m) -> Local (m), floats."""
        c, s, off_a, off_b = self._rotation
        return c * n_m + s * e_m - off_a, -s * n_m + c * e_m - off_b

    def local2ned(self, a_m: float, b_m: float) -> tuple[float, float]:
        """Local (m) -> NED (m), floats."""
        c, s, off_a, off_b = self._rotation
        a = a_m + off_a
        b = b_m + off_b
        return c * a - s * b, s * a + c * b
