"""The patch itself, estimated from the readings taken while going round it.

The vehicle goes round a patch outside its ``soglia`` contour (the robust tracker holds a
lower level, so as not to enter it), weaving a little across the level as it steers. The
estimate moves each point of the track to where the readings say the level is:

1. the track's mean line is a moving mean over ``WINDOW_M`` of path each side; it says
   which way is across, and the patch's side is the one the tracker's region is on;
2. the gradient towards the patch is fitted to the readings in short windows of path
   (the tracker's weave across the level spans them; see :func:`_cross_gradient`);
3. each reading's position moves across the track, towards the patch, by
   ``(level - c) / gradient`` (at most ``MAX_SHIFT_M``), and the moved points are
   smoothed along the path (``SMOOTH_M`` each side).

The moved points, in the order flown, make the contour. A drifting patch is gone round
while it moves: its drift is fitted (a circle whose centre moves at a constant velocity)
and, when it is clear, the points are brought back to the middle of the circumnavigation.

Coordinates are Local metres (a, b) of the work area, time in seconds, readings percent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from zenomission.geo import FloatArray

#: Half-width (m of path) of the moving mean that smooths the track and the readings.
SMOOTH_M = 1.0
#: Positions are averaged over this (s) each side before anything else.
POSITION_HALF_S = 0.5
#: ... and this much longer (s) per metre of noise on the fixes (standard deviation): 2 s
#: for the 0.43 m of a bench navigation family, whose estimates were 10 % small at 0.5 s.
NOISY_FIX_HALF_S_PER_M = 3.5
#: Half-width (m of path) of the moving mean that gives the track's mean line.
WINDOW_M = 5.0
#: The gradient is fitted in windows this long (m of path) each side, every FIT_EVERY_M,
#: shorter where the track bends by more than FIT_BEND_RAD each side (never under
#: FIT_MIN_HALF_M, a weave's length): the fit takes the bend up only to second order, and
#: round a 3 m patch the 3 m windows saw 15 % less gradient (the estimate 7-17 % small).
FIT_HALF_M = 3.0
FIT_MIN_HALF_M = 2.0
FIT_BEND_RAD = 0.35
#: ... and no shorter than FIT_MIN_HALF_M plus this (m) per metre of noise on the fixes
#: (standard deviation): what is left of it across the track flattens a short fit more.
FIT_HALF_PER_NOISE = 3.5
FIT_EVERY_M = 1.0
#: A window whose weave (RMS across the track's bend, m) is below this cannot tell the
#: gradient. A tracker holding a straight level weaves by millimetres, and those windows
#: still tell it: at 0.02 m only the bends were left, and on an elongated patch their
#: gradient (a third of the sides') shifted the sides 1 m too far in.
MIN_WEAVE_M = 0.002
#: The gradient is taken at least this (percent per m): a shift of at most level / it.
MIN_GRADIENT_PCT_M = 2.0
#: Each window's gradient is kept within this factor of their median (wider lets the
#: bends' poor fits through: fewer estimates within 15 % of the area on the bench).
GRADIENT_SPREAD = 2.0
#: No point moves further than this (m).
MAX_SHIFT_M = 4.0
#: A closed track whose end is this near its start (m) is taken round as a loop.
CLOSE_M = 3.0
#: The readings' rate (for a lagging sensor) is fitted over this long (s) each side.
RATE_HALF_S = 0.5
#: A drift is applied when it moves the patch at least this far (m) during the loop and
#: the moving circle fits at least DRIFT_GAIN times better than a fixed one.
DRIFT_MIN_M = 1.5
#: A fit drifting faster than this (m/s) has diverged.
MAX_DRIFT_MPS = 1.0
DRIFT_GAIN = 4.0
#: ... and no drift moves the patch as far as this many of its radii during the loop. The
#: loop closed on its own track, which a patch moving that fast leaves behind: such a fit
#: is a loop of uneven width, not a drift (the small test area's round patch met from
#: beside the line fitted 5.4 m on a 3.5 m radius, and its estimate came out 32 % large;
#: the basin's polygons fitted 2.5-5 radii). The bench's drifts fit 0.2-0.4 radii.
MAX_DRIFT_RADII = 1.0


@dataclass(frozen=True)
class Contour:
    """The estimated level along the track: points (N, 2) Local m in the order flown, the
    unit normal (N, 2) towards the patch, the time (s) of each, and the cross-track gradient
    (percent per m) used."""

    points_m: FloatArray
    inward: FloatArray
    t_s: FloatArray
    gradient_pct_m: float


def _moving_mean(s_m: FloatArray, values: FloatArray, half_m: float) -> FloatArray:
    """Mean of ``values`` (N, k) over the samples within ``half_m`` of path of each."""
    csum = np.vstack([np.zeros((1, values.shape[1])), np.cumsum(values, axis=0)])
    lo = np.searchsorted(s_m, s_m - half_m, side="left")
    hi = np.searchsorted(s_m, s_m + half_m, side="right")
    out: FloatArray = (csum[hi] - csum[lo]) / (hi - lo)[:, None]
    return out


def level_contour(
    readings: FloatArray,
    level_pct: float,
    inside: BaseGeometry,
    fix_noise_m: float = 0.0,
    closed: bool = False,
) -> Contour | None:
    """The ``level_pct`` contour next to a track (see the module docstring).

    ``readings`` is (N, 4): t (s), a, b (Local m, where the water was sensed), c (percent),
    in time order. ``inside`` is a region on the patch's side of the track (the tracker's
    own estimate), to tell which way the patch lies. A ``closed`` track whose end is
    within CLOSE_M of its start is taken round as a loop (every moving mean and window
    wraps over the join). None for fewer than 10 readings or a track shorter than
    2 SMOOTH_M.
    """
    r = np.asarray(readings, dtype=float)
    if len(r) < 10:
        return None
    # Noise on the fixes would lengthen the path (and so every window along it) and flatten
    # the fitted gradient: the positions are first averaged over POSITION_HALF_S, longer
    # for noisy fixes (what is left of their noise after the planner's filter is slow).
    half_s = POSITION_HALF_S + NOISY_FIX_HALF_S_PER_M * fix_noise_m
    pts = _moving_mean(r[:, 0], r[:, 1:3], half_s)
    step = np.hypot(*np.diff(pts, axis=0).T)
    keep = np.concatenate([[True], step > 1e-3])  # standing still adds nothing
    r, pts = r[keep], pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    if len(r) < 10 or s[-1] < 2 * SMOOTH_M:
        return None
    inner = slice(0, len(r))
    if closed and math.dist(pts[0], pts[-1]) <= CLOSE_M:
        # A loop has no ends: near them, one-sided means and windows leaned, and round a
        # 3 m patch saw half the slope across (the estimate 12 % small). Each end gets
        # the other's path before it, then is cut back.
        pad = WINDOW_M + FIT_HALF_M
        head, tail = np.flatnonzero(s <= pad), np.flatnonzero(s >= s[-1] - pad)
        inner = slice(len(tail), len(tail) + len(r))
        r = np.vstack([r[tail], r, r[head]])
        pts = np.vstack([pts[tail], pts, pts[head]])
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    centre = _moving_mean(s, pts, WINDOW_M)
    inward = inward_normals(centre, s, inside)
    if inward is None:
        return None
    shortest = min(FIT_HALF_M, FIT_MIN_HALF_M + FIT_HALF_PER_NOISE * fix_noise_m)
    gradient, pooled = _cross_gradient(s, pts, r[:, 3], inward, shortest)
    shift = np.clip((level_pct - r[:, 3]) / gradient, -MAX_SHIFT_M, MAX_SHIFT_M)
    level = _moving_mean(s, pts + shift[:, None] * inward, SMOOTH_M)
    return Contour(level[inner], inward[inner], r[inner, 0].copy(), pooled)


def _cross_gradient(
    s_m: FloatArray,
    pts_m: FloatArray,
    c_pct: FloatArray,
    inward: FloatArray,
    shortest_m: float = FIT_MIN_HALF_M,
) -> tuple[FloatArray, float]:
    """The gradient towards the patch (percent per m) at each reading, and their median.

    In windows of FIT_HALF_M of path each side (shorter on a bend, see FIT_BEND_RAD, but
    not under ``shortest_m``),
    every FIT_EVERY_M, the readings are fitted with ``c = c0 + g_t t + g_n n + q t^2`` in
    the window's along/across coordinates (t, n):
    the ``t^2`` term takes up the bend of the track (along a bent level the positions
    spread across it while c does not change), so that ``g_n`` comes from the weave alone.
    A window whose weave is too small to tell (MIN_WEAVE_M), or whose slope is under
    MIN_GRADIENT_PCT_M, takes its neighbours' (interpolated along the path); each is kept
    within a factor 2 of their median. A reading takes its nearest window's."""
    centres = np.arange(s_m[0] + FIT_HALF_M, s_m[-1] - FIT_HALF_M + 1e-9, FIT_EVERY_M)
    if len(centres) == 0:
        centres = np.array([0.5 * (s_m[0] + s_m[-1])])
    g = np.full(len(centres), np.nan)
    # The normals' heading along the path (rad), to see how much a window bends.
    heading = np.unwrap(np.arctan2(inward[:, 1], inward[:, 0]))
    for w, s0 in enumerate(centres):
        k = min(int(np.searchsorted(s_m, s0)), len(s_m) - 1)
        ends = np.interp([s0 - FIT_HALF_M, s0 + FIT_HALF_M], s_m, heading)
        bend = 0.5 * abs(float(ends[1] - ends[0])) / FIT_HALF_M  # rad per m
        half = float(np.clip(FIT_BEND_RAD / max(bend, 1e-9), shortest_m, FIT_HALF_M))
        lo, hi = np.searchsorted(s_m, [s0 - half, s0 + half])
        d = pts_m[lo : hi + 1] - pts_m[k]
        if len(d) < 8:
            continue
        n_hat = inward[k]
        t = d @ np.array([n_hat[1], -n_hat[0]])
        n = d @ n_hat
        if float(np.ptp(t)) < half:  # the vehicle turned on the spot: no window
            continue
        if float(np.std(n - np.polyval(np.polyfit(t, n, 2), t))) < MIN_WEAVE_M:
            continue
        design = np.column_stack([np.ones_like(t), t, n, t * t])
        coef, *_ = np.linalg.lstsq(design, c_pct[lo : hi + 1], rcond=None)
        if coef[2] >= MIN_GRADIENT_PCT_M:
            g[w] = coef[2]
    ok = np.isfinite(g)
    median = float(np.median(g[ok])) if ok.any() else MIN_GRADIENT_PCT_M
    if ok.sum() >= 2:  # a window that cannot tell takes its neighbours' along the path
        g = np.interp(centres, centres[ok], g[ok])
    g = np.clip(
        np.where(np.isfinite(g), g, median), median / GRADIENT_SPREAD, median * GRADIENT_SPREAD
    )
    nearest = np.clip(np.round((s_m - centres[0]) / FIT_EVERY_M).astype(int), 0, len(g) - 1)
    out: FloatArray = g[nearest]
    return out, median


def inward_normals(
    line_m: FloatArray, s_m: FloatArray, inside: BaseGeometry, probe_m: float = 1.0
) -> FloatArray | None:
    """Unit normals (N, 2) of a line of points (m, path length ``s_m``) pointing to the
    side where ``inside`` is: the side whose probe ``probe_m`` away lies in it while the
    other side's does not; where neither or both do (a tight bend), the nearest point's
    that could tell. None if no point could."""
    import shapely

    if inside.is_empty:
        return None
    tangent = np.gradient(line_m, s_m, axis=0)
    tangent /= np.maximum(np.hypot(*tangent.T), 1e-9)[:, None]
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    plus = shapely.contains_xy(inside, *(line_m + probe_m * normal).T)
    minus = shapely.contains_xy(inside, *(line_m - probe_m * normal).T)
    sign = np.where(plus & ~minus, 1.0, np.where(minus & ~plus, -1.0, 0.0))
    known = np.flatnonzero(sign != 0)
    if len(known) == 0:
        return None
    # A point that cannot tell takes the side that the nearest one that can (in the plane)
    # points to. The sign of the next one along the track would flip it where the track
    # doubles back: turned back at the border, the normals of the way back are the way
    # out's reversed (the bench's reach vertex_6: the estimate on the wrong side, IoU 0).
    unknown = np.flatnonzero(sign == 0)
    if len(unknown):
        tree = shapely.STRtree(shapely.points(line_m[known]))
        nearest = known[tree.query_nearest(shapely.points(line_m[unknown]), all_matches=False)[1]]
        told = normal[nearest] * sign[nearest][:, None]
        agree = np.einsum("ij,ij->i", normal[unknown], told)
        sign[unknown] = np.where(agree >= 0.0, 1.0, -1.0)
    out: FloatArray = normal * sign[:, None]
    return out


class DriftFit(NamedTuple):
    """A circle whose centre moves at a constant velocity, fitted to a contour."""

    #: The centre's velocity (2,), Local m/s.
    velocity_mps: FloatArray
    #: The RMS residual of the moving circle, and of a fixed one (m).
    rms_m: float
    fixed_rms_m: float
    #: The moving circle's radius (m).
    radius_m: float


def fit_drift(points_m: FloatArray, t_s: FloatArray) -> DriftFit | None:
    """A circle whose centre moves at a constant velocity, fitted to contour points (m)
    at times (s), or None when there are too few points or the fit fails."""
    p = np.asarray(points_m, dtype=float)
    t = np.asarray(t_s, dtype=float) - float(np.mean(t_s))
    if len(p) < 20:
        return None
    centre = p.mean(axis=0)
    radius = float(np.mean(np.hypot(*(p - centre).T)))
    fixed_rms = float(np.sqrt(np.mean((np.hypot(*(p - centre).T) - radius) ** 2)))
    x = np.array([centre[0], centre[1], 0.0, 0.0, radius])
    for _ in range(30):  # Gauss-Newton on |p - (c + v t)| - R
        d = p - (x[:2] + np.outer(t, x[2:4]))
        rho = np.maximum(np.hypot(*d.T), 1e-9)
        u = d / rho[:, None]
        jac = np.column_stack([-u, -u * t[:, None], -np.ones(len(p))])
        step, *_ = np.linalg.lstsq(jac, -(rho - x[4]), rcond=None)
        x = x + step
        if not np.all(np.isfinite(x)) or float(np.hypot(x[2], x[3])) > MAX_DRIFT_MPS:
            return None  # diverged: no circle moving at a patch's pace fits
        if float(np.abs(step).max()) < 1e-6:
            break
    d = p - (x[:2] + np.outer(t, x[2:4]))
    rms = float(np.sqrt(np.mean((np.hypot(*d.T) - x[4]) ** 2)))
    if not np.all(np.isfinite(x)) or x[4] <= 0:
        return None
    return DriftFit(x[2:4].copy(), rms, fixed_rms, float(x[4]))


def enclosed_region(points_m: FloatArray | list[tuple[float, float]]) -> BaseGeometry:
    """The region (m) a closed line of points (at least 3) encloses, all of it: where the
    line crosses itself or goes round more than once, every piece it encloses. (GEOS's
    "structure" repair; the default "linework" one goes by even-odd and leaves out what
    a loop gone round one and a half times encloses twice: a ring, not the patch.)"""
    import shapely

    return shapely.make_valid(Polygon(points_m), method="structure", keep_collapsed=False)


def contour_region(points_m: FloatArray) -> BaseGeometry:
    """The region (Local m) a closed contour's points enclose: the largest valid piece."""
    if len(points_m) < 3:
        return Polygon()
    return contour_region_of(enclosed_region(points_m))


def contour_region_of(region: BaseGeometry, hint: BaseGeometry | None = None) -> BaseGeometry:
    """The largest polygon of a geometry (empty if it has none); with ``hint`` (the
    tracker's own region), the one that overlaps it most, the largest if none does. The
    largest alone could be the ground beside the patch where the vehicle backed off the
    border: a small patch at the border came out there, beside the one the tracker had
    gone round (the bench's reach drift_6, IoU 0)."""
    parts = [g for g in getattr(region, "geoms", [region]) if isinstance(g, Polygon) and g.area > 0]
    if not parts:
        return Polygon()
    if hint is None:
        return max(parts, key=lambda g: g.area)
    return max(parts, key=lambda g: (round(g.intersection(hint).area, 9), g.area))


def drift_applies(fit: DriftFit, span_s: float) -> bool:
    """Whether a drift fitted over a loop of ``span_s`` (s) is clear enough to correct
    for (see DRIFT_MIN_M, DRIFT_GAIN, MAX_DRIFT_RADII)."""
    moved = float(math.hypot(*fit.velocity_mps)) * span_s
    return (
        DRIFT_MIN_M <= moved < MAX_DRIFT_RADII * fit.radius_m
        and fit.fixed_rms_m >= DRIFT_GAIN * max(fit.rms_m, 1e-6)
    )


#: A contour whose polygon holds at least LOOP_AREA_FRACTION of the tracker's region is a
#: loop; otherwise an arc that ends at the work area's border (gone out and back: its
#: polygon holds next to nothing).
LOOP_AREA_FRACTION = 0.3
#: A tracker's hint of more pieces than this keeps its largest: a vehicle that stood
#: turning for minutes leaves a track that encloses thousands of slivers, and buffering
#: them all exhausts the memory.
MAX_HINT_PARTS = 20


def largest_parts(region: BaseGeometry, most: int = MAX_HINT_PARTS) -> BaseGeometry:
    """``region`` (m) as it is, or, if it has more than ``most`` pieces, its ``most``
    largest by area."""
    parts = list(getattr(region, "geoms", [region]))
    if len(parts) <= most:
        return region
    polygons = [g for g in parts if isinstance(g, Polygon)]
    return MultiPolygon(sorted(polygons, key=lambda g: -g.area)[:most])


#: An arc is closed by the border when both its ends are this near it (m).
BORDER_M = 2 * MAX_SHIFT_M
#: An arc's region is opened by this much (m): thinner slivers go.
OPENING_M = 0.5
#: The region's outline is simplified to this tolerance (m).
SIMPLIFY_M = 0.05
#: The region is rasterised at this step (m) before it is traced.
RASTER_STEP_M = 0.25


@dataclass(frozen=True)
class PatchEstimate:
    """A patch gone round, as estimated: its ``soglia`` region (Local m, clipped to the
    work area), when it was gone round (s), whether the loop closed, the highest reading
    (percent), its drift (Local m/s, None when none was clear) and the cross-track
    gradient (percent per m) the estimate used."""

    region_m: BaseGeometry
    t_start_s: float
    t_end_s: float
    completed: bool
    max_reading_pct: float
    drift_local_mps: tuple[float, float] | None
    gradient_pct_m: float


def filled_region(xs: FloatArray, ys: FloatArray, z: FloatArray, level: float) -> BaseGeometry:
    """Where the grid values ``z`` (shape (len(ys), len(xs))) are at or above ``level``, as
    polygons in the grid's coordinates (holes kept)."""
    import contourpy
    from shapely.ops import unary_union

    if not np.any(z >= level):
        return Polygon()
    gen = contourpy.contour_generator(xs, ys, z, fill_type="OuterOffset")
    filled = gen.filled(level, np.inf)
    points: list[Any] = list(filled[0] or [])
    offsets: list[Any] = list(filled[1] or [])
    polys = []
    for pts, offs in zip(points, offsets, strict=True):
        rings = [pts[offs[k] : offs[k + 1]] for k in range(len(offs) - 1)]
        rings = [r for r in rings if len(r) >= 4]
        if rings:
            polys.append(Polygon(rings[0], rings[1:]))
    return unary_union(polys).buffer(0) if polys else Polygon()


def region_from_contour(
    points_m: FloatArray, inward: FloatArray, reach: BaseGeometry
) -> BaseGeometry:
    """The patch side of contour points (Local m) with their unit normals towards the
    patch: every point of ``reach`` whose nearest contour point sees it on its patch side
    (rasterised at RASTER_STEP_M). It works for a closed loop and for an arc that ends at
    the work area's border alike."""
    import shapely

    if reach.is_empty or len(points_m) < 3:
        return Polygon()
    x0, y0, x1, y1 = reach.bounds
    xs = np.arange(x0 - RASTER_STEP_M, x1 + 2 * RASTER_STEP_M, RASTER_STEP_M)
    ys = np.arange(y0 - RASTER_STEP_M, y1 + 2 * RASTER_STEP_M, RASTER_STEP_M)
    gx, gy = np.meshgrid(xs, ys)
    flat = np.column_stack([gx.ravel(), gy.ravel()])
    tree = shapely.STRtree(shapely.points(points_m))
    nearest = tree.query_nearest(shapely.points(flat), all_matches=False)[1]
    side = np.einsum("ij,ij->i", flat - points_m[nearest], inward[nearest])
    side[~shapely.contains_xy(reach, flat[:, 0], flat[:, 1])] = -1.0
    return filled_region(xs, ys, side.reshape(gx.shape), 0.0)


def unlagged(readings: FloatArray, lag_s: float) -> FloatArray:
    """Readings (N, 4: t s, a, b m, c percent) of a first-order sensor of time constant
    ``lag_s`` (s), as the water was at each position: ``c + lag_s dc/dt``, the rate from a
    line fitted over RATE_HALF_S each side (a lag attenuates the weave's swing, and the
    gradient with it, besides delaying it)."""
    r = np.array(readings, dtype=float)
    if lag_s <= 0 or len(r) < 3:
        return r
    t, c = r[:, 0], r[:, 3]
    m = _moving_mean(t, np.column_stack([t, c, t * t, t * c]), RATE_HALF_S)
    var = m[:, 2] - m[:, 0] ** 2
    rate = np.where(var > 1e-9, (m[:, 3] - m[:, 0] * m[:, 1]) / np.maximum(var, 1e-9), 0.0)
    r[:, 3] = c + lag_s * rate
    return r


def _touches_border_twice(points_m: FloatArray, area_polygon: BaseGeometry) -> bool:
    """Whether a line of points (Local m) comes within BORDER_M of the work area's border
    in its first half and again in its second: an arc from border to border, begun at the
    border or midway (then flown to the border, back, and on to the border's other side)."""
    import shapely

    near = shapely.distance(area_polygon.exterior, shapely.points(points_m)) <= BORDER_M
    half = len(points_m) // 2
    return bool(near[:half].any() and near[half:].any())


def estimate_patch(
    readings: FloatArray,
    level_pct: float,
    hint: BaseGeometry,
    area_polygon: BaseGeometry,
    completed: bool,
    lag_s: float = 0.0,
    fix_noise_m: float = 0.0,
    closed: bool | None = None,
) -> PatchEstimate | None:
    """The patch a track went round (see the module docstring): ``readings`` (N, 4) t s,
    a, b Local m (where the vehicle was), c percent, in time order, from a sensor that lags
    ``lag_s`` (s), with positions from fixes ``fix_noise_m`` noisy (m, standard deviation);
    ``hint`` the tracker's own estimate (the region its track encloses); ``closed`` whether
    the track closed a loop (default: ``completed``; a patch at the border is gone round
    from border to border, completed but not closed). None when the readings are too few
    to say."""
    r = np.asarray(readings, dtype=float)
    if len(r) == 0:
        return None
    hint = largest_parts(hint)
    peak = float(r[:, 3].max())
    r = unlagged(r, lag_s)
    closed = completed if closed is None else closed
    contour = level_contour(r, level_pct, hint, fix_noise_m, closed)
    if contour is None:
        return None
    pts, t = contour.points_m, contour.t_s
    drift: tuple[float, float] | None = None
    if closed:
        fit = fit_drift(pts, t)
        if fit is not None and drift_applies(fit, float(t[-1] - t[0])):
            v = fit.velocity_mps
            drift = (float(v[0]), float(v[1]))
            pts = pts - np.outer(t - 0.5 * (t[0] + t[-1]), v)
    loop = contour_region(pts)
    if closed and loop.area >= LOOP_AREA_FRACTION * hint.area:
        region = loop
    elif not _touches_border_twice(pts, area_polygon):
        return None  # neither a loop nor an arc the border closes: too little was gone round
    else:
        reach = hint.buffer(MAX_SHIFT_M).intersection(area_polygon)
        # An opening drops the slivers that the ends of the arc see along the border.
        opened = region_from_contour(pts, contour.inward, reach).buffer(-OPENING_M)
        region = contour_region_of(opened.buffer(OPENING_M), hint)
    region = region.intersection(area_polygon).simplify(SIMPLIFY_M)
    return PatchEstimate(
        region_m=region,
        t_start_s=float(r[0, 0]),
        t_end_s=float(r[-1, 0]),
        completed=completed,
        max_reading_pct=peak,
        drift_local_mps=drift,
        gradient_pct_m=contour.gradient_pct_m,
    )
