"""The patch estimate, on known fields: a track flown outside the level, weaving as the
tracker does, and the readings it would take."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon, box

from zenomission.perception.patch import DriftFit, drift_applies, estimate_patch

LEVEL = 60.0


def gaussian(x: np.ndarray, y: np.ndarray, sigma_x: float, sigma_y: float) -> np.ndarray:
    return 100.0 * np.exp(-0.5 * ((x / sigma_x) ** 2 + (y / sigma_y) ** 2))


def track_round(
    sigma_x: float, sigma_y: float, level: float, weave_m: float, drift: tuple[float, float]
) -> np.ndarray:
    """(t, a, b, c) of a loop on the ``level`` of an elliptic Gaussian patch, weaving across
    it by ``weave_m`` every 6 m, at 0.5 m/s and 10 Hz, the patch drifting (m/s)."""
    k = math.sqrt(2 * math.log(100.0 / level))
    theta = np.linspace(0, 2 * math.pi, 4000, endpoint=False)
    x, y = k * sigma_x * np.cos(theta), k * sigma_y * np.sin(theta)
    s = np.concatenate([[0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    normal = np.column_stack([np.cos(theta) / sigma_x, np.sin(theta) / sigma_y])
    normal /= np.hypot(*normal.T)[:, None]
    off = weave_m * np.sin(2 * math.pi * s / 6.0)
    x, y = x + off * normal[:, 0], y + off * normal[:, 1]
    t = s / 0.5
    # resample at 10 Hz
    tt = np.arange(0, t[-1], 0.1)
    xs, ys = np.interp(tt, t, x), np.interp(tt, t, y)
    xs, ys = xs + drift[0] * tt, ys + drift[1] * tt
    c = gaussian(xs - drift[0] * tt, ys - drift[1] * tt, sigma_x, sigma_y)
    c += np.random.default_rng(1).normal(0, 0.26, len(c))
    return np.column_stack([tt, xs + 50, ys + 50, c])


def truth(sigma_x: float, sigma_y: float) -> Polygon:
    k = math.sqrt(2 * math.log(100.0 / LEVEL))
    circle = Point(50, 50).buffer(1.0, quad_segs=64)
    return shapely.affinity.scale(circle, k * sigma_x, k * sigma_y, origin=(50, 50))


def iou(a: Polygon, b: Polygon) -> float:
    return float(a.intersection(b).area / a.union(b).area)


AREA = box(0, 0, 100, 100)


@pytest.mark.parametrize(("sx", "sy"), [(8.0, 8.0), (14.0, 5.0)])
def test_a_loop_outside_the_level_gives_the_level(sx: float, sy: float) -> None:
    """The track holds 51 %, 0.85 x soglia, as the robust tracker does; the estimate is the
    60 % contour, well inside the track."""
    r = track_round(sx, sy, 51.0, 0.4, (0.0, 0.0))
    hint = Polygon(r[:, 1:3])
    est = estimate_patch(r, LEVEL, hint, AREA, completed=True)
    assert est is not None and est.completed and est.drift_local_mps is None
    true = truth(sx, sy)
    assert iou(hint, true) < 0.8  # the track itself is no estimate
    assert iou(est.region_m, true) >= 0.9
    assert shapely.hausdorff_distance(est.region_m, true) <= 1.0
    assert est.max_reading_pct == pytest.approx(r[:, 3].max())


def test_a_loop_gone_round_one_and_a_half_times_still_encloses_the_patch() -> None:
    """A loop closed late goes on over its start, 0.6 m further out: what it goes round
    twice is still inside it (an even-odd repair of its polygon leaves a ring there, and
    the contour then lay on the wrong side of the track, outside it)."""
    from shapely.validation import make_valid

    from zenomission.perception.patch import enclosed_region

    r = track_round(8.0, 8.0, 51.0, 0.4, (0.0, 0.0))
    extra = r[: len(r) // 2].copy()
    out = extra[:, 1:3] - 50.0
    extra[:, 1:3] = 50.0 + out * (1.0 + 0.6 / np.hypot(*out.T))[:, None]
    extra[:, 0] += r[-1, 0] + 0.1
    extra[:, 3] = gaussian(extra[:, 1] - 50, extra[:, 2] - 50, 8.0, 8.0)
    track = np.vstack([r, extra])
    hint = enclosed_region(track[:, 1:3])
    assert make_valid(Polygon(track[:, 1:3])).area < 0.6 * hint.area  # half a ring
    est = estimate_patch(track, LEVEL, hint, AREA, completed=True)
    assert est is not None and iou(est.region_m, truth(8.0, 8.0)) >= 0.95


@pytest.mark.parametrize(("sx", "sy"), [(8.0, 8.0), (14.0, 5.0)])
def test_a_steady_track_that_barely_weaves_still_gives_the_level(sx: float, sy: float) -> None:
    """A tracker holding a straight level weaves by a centimetre: those windows still tell
    the gradient (on the elongated patch the bends' alone gave a third of the sides')."""
    r = track_round(sx, sy, 51.0, 0.01, (0.0, 0.0))
    est = estimate_patch(r, LEVEL, Polygon(r[:, 1:3]), AREA, completed=True)
    assert est is not None
    true = truth(sx, sy)
    assert abs(est.region_m.area / true.area - 1.0) <= 0.15
    assert iou(est.region_m, true) >= 0.85


@pytest.mark.parametrize(
    ("sigma", "radius_m", "speed", "within"), [(3.0, 3.75, 0.3, 0.03), (2.5, 2.9, 0.5, 0.08)]
)
def test_a_small_patch_comes_out_its_size(
    sigma: float, radius_m: float, speed: float, within: float
) -> None:
    """Round a 3 m patch the windows near the track's ends lean (its mean line is one-sided
    there) and saw half the slope: the estimate came out 12 % small. The 3 m windows of
    path also bend through 90 degrees there, more than the fit's square term takes up: they
    saw 15 % less gradient (the estimate 7 % small; 18 % round a 2.5 m patch)."""
    t = np.arange(0.0, 2 * math.pi * radius_m / speed, 0.1)
    rho = radius_m + 0.1 * np.sin(2 * math.pi * t / 4.0)  # weaving 0.1 m every 4 s
    a, b = rho * np.cos(speed * t / radius_m), rho * np.sin(speed * t / radius_m)
    r = np.column_stack([t, a + 50, b + 50, gaussian(a, b, sigma, sigma)])
    est = estimate_patch(r, LEVEL, Polygon(r[:, 1:3]), AREA, completed=True)
    assert est is not None
    assert abs(est.region_m.area / truth(sigma, sigma).area - 1.0) <= within


def test_a_drifting_patch_is_brought_back_to_mid_loop_and_its_drift_measured() -> None:
    r = track_round(8.0, 8.0, 51.0, 0.4, (0.03, -0.02))
    est = estimate_patch(r, LEVEL, Polygon(r[:, 1:3]), AREA, completed=True)
    assert est is not None and est.drift_local_mps is not None
    assert est.drift_local_mps == pytest.approx((0.03, -0.02), abs=0.006)
    mid = 0.5 * (r[0, 0] + r[-1, 0])
    true = shapely.affinity.translate(truth(8.0, 8.0), 0.03 * mid, -0.02 * mid)
    assert iou(est.region_m, true) >= 0.9


def test_a_drift_moves_the_patch_less_than_its_radius_during_the_loop() -> None:
    """The fit of a loop of uneven width round a still patch (the small test area's round
    patch, 3.5 m radius: 4 x better moving 5.4 m in 60 s) is no drift; the same fit
    round a patch of 9 m radius is, and one moving under DRIFT_MIN_M is not worth it."""
    fit = DriftFit(np.array([0.076, -0.047]), rms_m=0.11, fixed_rms_m=0.47, radius_m=3.5)
    assert not drift_applies(fit, 60.0)
    assert drift_applies(fit._replace(radius_m=9.0), 60.0)
    assert not drift_applies(fit._replace(radius_m=9.0), 15.0)
    assert not drift_applies(fit._replace(radius_m=9.0, fixed_rms_m=0.3), 60.0)


def test_an_arc_from_border_to_border_is_closed_by_the_border() -> None:
    """A patch cut by the area's border at x = 50: the vehicle goes round the part inside,
    to the border, and back along its own track."""
    r = track_round(8.0, 8.0, 51.0, 0.4, (0.0, 0.0))
    area = box(0, 0, 50, 100)
    # From the top touch round the west side to the bottom touch, then back.
    out = r[r[:, 1] < 49.0]
    back = out[::-1].copy()
    back[:, 0] = out[-1, 0] + (out[-1, 0] - out[::-1, 0])
    r2 = np.vstack([out, back[1:]])
    hint = Polygon(out[:, 1:3]).intersection(area)
    est = estimate_patch(r2, LEVEL, hint, area, completed=True)
    assert est is not None
    true = truth(8.0, 8.0).intersection(area)
    assert iou(est.region_m, true) >= 0.85


@pytest.mark.parametrize("sigma", [8.0, 12.0])
def test_an_arc_begun_midway_and_turned_back_at_the_border_is_no_loop(sigma: float) -> None:
    """As the robust tracker flies a patch at the border: from where it met the level to the
    border, back along its track, on round to the border's other side. Completed, but no
    loop: the region is closed by the border, not by the chord from the far end back to
    where it began (which cut off half of a bench border patch). Where it began may be
    far from the border (12 m for the wider patch: it used to be taken for too little
    gone round, as its first point was not near the border)."""
    r = track_round(sigma, sigma, 51.0, 0.4, (0.0, 0.0))
    area = box(0, 0, 50, 100)
    inside = r[r[:, 1] < 49.0]
    # The loop runs round counter-clockwise from the east: its part inside the area goes
    # from the top touch round the west to the bottom touch. Begin at the west.
    mid = int(np.argmin(inside[:, 1]))
    to_top = inside[mid::-1].copy()  # from the west back up to the top touch
    onward = inside[1:].copy()  # down from the top touch past the west to the bottom touch
    track = np.vstack([inside[mid : mid + 1], to_top[1:], onward])
    track[:, 0] = 0.1 * np.arange(len(track))
    hint = Polygon(inside[:, 1:3]).intersection(area)
    est = estimate_patch(track, LEVEL, hint, area, completed=True, closed=False)
    assert est is not None and est.completed
    true = truth(sigma, sigma).intersection(area)
    assert iou(est.region_m, true) >= 0.85
    assert abs(est.region_m.area / true.area - 1.0) <= 0.15


def test_the_normals_of_a_track_that_doubles_back_all_point_to_the_patch() -> None:
    """A track down to the border at y = 0 and back up beside itself, the patch's side
    (x > 0) known only higher up: near the border neither probe tells, and the points
    there take the side of the nearest that can. Going by that point's sign alone, those
    on the way down took it from the way back, whose normals are reversed, and pointed
    away from the patch (the bench's reach vertex_6: the estimate on the wrong side of
    the track, IoU 0)."""
    from zenomission.perception.patch import inward_normals

    down = np.column_stack([np.zeros(80), np.linspace(8.0, 0.2, 80)])
    back = np.column_stack([np.full(80, 0.15), np.linspace(0.2, 8.0, 80)])
    line = np.vstack([down, back])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    inward = inward_normals(line, s, box(0.3, 3.0, 8.0, 6.0))
    assert inward is not None
    assert (inward[:, 0] > 0.5).all(), np.round(inward[inward[:, 0] <= 0.5], 2)


def test_an_arc_keeps_the_piece_the_tracker_went_round_not_the_largest() -> None:
    """An arc's patch side may come in pieces: the one the tracker's region overlaps is
    the patch, however small (the largest was the ground where the vehicle backed off the
    border beside a small patch: the bench's reach drift_6, IoU 0); with no overlap at
    all, the largest."""
    from shapely.geometry import MultiPolygon

    from zenomission.perception.patch import contour_region_of

    small, large = box(0, 0, 2, 2), box(5, 0, 10, 5)
    hint = box(-1, -1, 1.5, 1.5)
    assert contour_region_of(MultiPolygon([small, large]), hint).equals(small)
    assert contour_region_of(MultiPolygon([small, large]), box(20, 20, 21, 21)).equals(large)
    assert contour_region_of(Polygon(), hint).is_empty


def test_too_few_readings_give_no_estimate() -> None:
    r = track_round(8.0, 8.0, 51.0, 0.4, (0.0, 0.0))[:5]
    assert estimate_patch(r, LEVEL, Polygon(), AREA, completed=True) is None


def test_a_lagging_sensor_is_undone_before_the_contour_is_taken() -> None:
    """A first-order sensor of 1.5 s: the weave's swing shrinks and the level seems
    further in; undoing the lag gives the level back."""
    r = track_round(8.0, 8.0, 51.0, 0.4, (0.0, 0.0))
    lagged = r.copy()
    for k in range(1, len(r)):  # y' = (x - y) / tau, at 10 Hz
        lagged[k, 3] = lagged[k - 1, 3] + (r[k, 3] - lagged[k - 1, 3]) * (0.1 / 1.5)
    hint = Polygon(r[:, 1:3])
    raw = estimate_patch(lagged, LEVEL, hint, AREA, completed=True)
    fixed = estimate_patch(lagged, LEVEL, hint, AREA, completed=True, lag_s=1.5)
    assert raw is not None and fixed is not None
    true = truth(8.0, 8.0)
    assert iou(fixed.region_m, true) >= 0.9 > iou(raw.region_m, true) + 0.03


def test_a_hint_of_thousands_of_slivers_keeps_its_largest() -> None:
    """A vehicle that stood turning for minutes leaves a track enclosing thousands of
    slivers: the estimate keeps the largest few (buffering them all exhausts the memory)."""
    from shapely.geometry import MultiPolygon

    from zenomission.perception.patch import MAX_HINT_PARTS, largest_parts

    slivers = MultiPolygon([box(k, 0.0, k + 0.01 * (1 + k % 7), 0.1) for k in range(3000)])
    kept = largest_parts(slivers)
    assert len(kept.geoms) == MAX_HINT_PARTS
    assert min(g.area for g in kept.geoms) == max(g.area for g in slivers.geoms)
    one = box(0.0, 0.0, 1.0, 1.0)
    assert largest_parts(one) is one
