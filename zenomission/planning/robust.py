"""The default tracker: a sliding-mode level-set follower turned into short waypoint lists.

The law (Matveev, Teimoori and Savkin, Automatica 2012) needs no gradient, only the
reading ``c`` and its rate ``c_dot`` along the path, both from a linear fit of the last
``window_s`` seconds of readings::

    s = c_dot + chi(c - level),  chi(z) = gamma * clip(z, -delta, delta)
    omega = -direction * omega_max * clip(s / eps, -1, 1)

(``direction`` +1 keeps the patch on the vehicle's right; a positive omega turns right,
clockwise seen from above.) The vehicle is driven only through waypoint lists, as Zeno
is: every ``replan_s`` seconds the planner uploads two waypoints on the arc the law
commands (1.5 m and 3 m ahead). The tracked level is ``level_fraction`` x soglia, so
that the path runs outside the soglia contour by a standoff that absorbs sensor noise
and the vehicle's turning radius (v / omega_max = 1.4 m for Zeno).

Going round, the stretches follow a local model of the field (see ``_field_model``);
where the readings climb past the level as if the vehicle were heading into the patch (a
concave corner of the level the model did not foresee), the law's turn away replaces
the stretch at once.

Two guards keep the vehicle out of the patch where the law alone reacts late: when the
law turns away as hard as it can, the waypoints lie on an arc twice as tight (the
vehicle slows down as it turns, and goes less deep); and a reading at or above soglia
sends the vehicle straight down the gradient of the last readings (a plane fitted to
them, when their positions span the plane), since turning alone can circle inside.

At the work-area border (the nearest waypoint would leave the area shrunk by half the
border_clearance) with readings still below 0.95 x soglia, the vehicle first squeezes:
it tracks 0.95 x soglia, its waypoints kept inside the clearance, for up to 8 m, so that
it passes between the border and a patch that does not touch it (a patch near a vertex
leaves a gap narrower than clearance + standoff). Otherwise it turns back along its own
track, follows the contour the other way, and at the border's second touch backs off it
and finishes: the report's open case of a patch at the border.
The loop is closed when the vehicle has turned through a full circle and is back
within ``close_m`` of where it started tracking, the readings near the level along most
of the way; a full turn with the readings far below it (a spin past a filament's tip) is
not counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final

import numpy as np
import shapely
from mypy_extensions import mypyc_attr
from shapely.geometry import LineString, MultiPoint, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points, split, unary_union
from shapely.validation import make_valid

from zenomission.perception.patch import enclosed_region
from zenomission.planning.planner import Finished, Fly, Lost, Planner, Step
from zenomission.route import into

#: Zeno's turning radius (m): 0.5 m/s at 20 deg/s. The law's gains were tuned on it.
ZENO_TURN_RADIUS_M: Final = 0.5 / math.radians(20.0)
#: A loop round a patch is at least this long (m) per full turn: less is a vehicle turning
#: on the spot (or nearly), not going round anything.
LOOP_MIN_M: Final = 10.0
#: The law's arcs are never tighter than this fraction of the acceptance radius (m), so
#: that their waypoints lie outside it (at Zeno's 0.5 m/s the escape arc's radius is
#: 0.72 m, its points 1.2 m away: unchanged; at 0.3 m/s it was 0.43 m, its points 0.85 m
#: and 0.29 m away).
MIN_ARC_RADIUS_FRACTION: Final = 0.7
#: A squeeze whose waypoints (clamped into the clearance) lie all nearer than this (m) to
#: the vehicle makes no progress: it is over.
SQUEEZE_PROGRESS_M: Final = 1.5


def fit_rate(t_s: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Least-squares line through (t, c): (value at the last t, slope per second)."""
    if len(t_s) < 3:
        return (float(c[-1]) if len(c) else 0.0), 0.0
    tt = t_s - t_s[-1]
    # np.polyfit(tt, c, 1)'s own steps (its columns scaled, the same lstsq), without its
    # checks: the same bits at a quarter less cost, at every evaluation of the tracker.
    lhs = np.empty((len(tt), 2))
    lhs[:, 0] = tt
    lhs[:, 1] = 1.0
    scale = np.sqrt((lhs * lhs).sum(axis=0))
    lhs /= scale
    coef = np.linalg.lstsq(lhs, c, len(tt) * _EPS)[0] / scale
    return float(coef[1]), float(coef[0])


_EPS: Final = float(np.finfo(float).eps)


def fit_circle(points_m: np.ndarray) -> tuple[float, float, float] | None:
    """Least-squares circle through points (Kasa's algebraic fit): (centre a, centre b,
    radius), all m; None for fewer than 3 points or points on a line."""
    pts = np.asarray(points_m, dtype=float)
    if len(pts) < 3:
        return None
    mean = pts.mean(axis=0)
    x, y = (pts - mean).T
    design = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    (ca, cb, k), _, rank, _ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    if rank < 3:
        return None
    r2 = k + ca * ca + cb * cb
    if not np.isfinite(r2) or r2 <= 0:
        return None
    return float(ca + mean[0]), float(cb + mean[1]), float(math.sqrt(r2))


def sliding_turn_rate(
    c: float,
    c_dot: float,
    level: float,
    direction: int,
    omega_max: float,
    gamma: float,
    delta: float,
    eps: float,
) -> float:
    """Commanded turn rate (rad/s, positive clockwise) of the saturated sliding-mode law."""
    z = max(-delta, min(delta, c - level))
    s = c_dot + gamma * z
    return -direction * omega_max * max(-1.0, min(1.0, s / eps))


def plane_gradient(
    samples: np.ndarray, min_spread_m: float = 0.2
) -> tuple[tuple[float, float], float] | None:
    """The unit vector (a, b) up the plane fitted to ``samples`` (rows of Local a, b in m
    and a reading in percent) and its slope (percent per metre); None with fewer than 10
    samples, or ones whose positions lie within ``min_spread_m`` (rms) of a line."""
    if len(samples) < 10:
        return None
    xy = samples[:, :2] - samples[:, :2].mean(axis=0)
    if np.linalg.svd(xy, compute_uv=False)[-1] / math.sqrt(len(xy)) < min_spread_m:
        return None
    design = np.column_stack([np.ones(len(xy)), xy])
    (_, ga, gb), *_ = np.linalg.lstsq(design, samples[:, 2], rcond=None)
    norm = math.hypot(ga, gb)
    return ((ga / norm, gb / norm), norm) if norm > 1e-9 else None


def arc_points(
    a: float, b: float, heading_rad: float, omega: float, speed: float, distances: tuple[float, ...]
) -> list[tuple[float, float]]:
    """Points at the given arc lengths (m) along a constant-turn arc from (a, b) (Local m).

    ``heading_rad`` is from the a axis towards b; ``omega`` (rad/s) at ``speed`` (m/s).
    """
    kappa = omega / speed if speed > 0 else 0.0
    out = []
    for d in distances:
        if abs(kappa) < 1e-6:  # straight: the arc formula loses precision as kappa -> 0
            out.append((a + d * math.cos(heading_rad), b + d * math.sin(heading_rad)))
        else:
            h1 = heading_rad + kappa * d
            out.append(
                (
                    a + (math.sin(h1) - math.sin(heading_rad)) / kappa,
                    b - (math.cos(h1) - math.cos(heading_rad)) / kappa,
                )
            )
    return out


#: Approaching, the vehicle is on the level (and goes round) within this fraction of it.
APPROACH_BAND: Final = 0.15
#: ... and below it, climbs the gradient of the readings of its last APPROACH_FIT_M (m).
APPROACH_FIT_M: Final = 8.0
#: A vehicle inside the patch slower than this fraction of the tracking speed (standing
#: through replacements) heads for a place below the level at least BACK_OUT_MIN_M (m)
#: and at most BACK_OUT_MAX_M away.
BACK_OUT_BELOW_SPEED: Final = 0.5
BACK_OUT_MIN_M: Final = 0.5
BACK_OUT_MAX_M: Final = 5.0
#: Turned back at the border with no track to retrace and no recent reading below the
#: level, the vehicle heads 2 m towards that place, kept inside the area, if that leaves it
#: at least this far (m) to go.
BACK_OUT_STEP_M: Final = 1.0


# A tracker is what a user extends: subclasses written in plain Python (see setup.py).
@mypyc_attr(allow_interpreted_subclasses=True)
@dataclass
class RobustTracker:
    """Sliding-mode contour following with border turn-back (see the module docstring)."""

    name: str = "robust"
    return_mode: str = "safe"
    resume_after: bool = True
    sweep_unvisited: bool = True
    exploration: str = "transects"
    exploration_inset_m: float = 1.0
    look_beside: bool = True
    level_fraction: float = 0.85
    window_s: float = 2.0
    omega_max_rps: float = math.radians(20.0)
    gamma: float = 0.2
    delta_pct: float = 5.0
    eps_pct_s: float = 1.0
    replan_s: float = 0.5
    lookahead_m: tuple[float, ...] = (1.5, 3.0)
    #: A stretch's waypoints are this far apart (m), over at least this long (s) of travel.
    spacing_m: float = 1.5
    stretch_s: float = 10.0
    max_stretch_m: float = 40.0
    #: A drift-triggered replacement waits this many replacement costs (at least min_gap_s).
    cost_factor: float = 6.0
    min_gap_s: float = 1.0
    #: The law and the stretch disagree when their turn rates differ by this (rad/s).
    drift_fraction: float = 0.35
    #: Going round, a stretch joins the predicted level from where the vehicle is over lead_m.
    lead_m: float = 3.0
    #: Gradient of the field across the level (percent per metre), estimated.
    gradient_pct_m: float = 8.0
    #: A replacement is due when the reading strays this fraction of the level from it,
    #: or the heading strays this much (rad) from the contour.
    level_band: float = 0.12
    heading_band_rad: float = math.radians(15.0)
    #: A model stretch gives way to the law's turn away at once when the reading is this
    #: fraction of the way from the level to soglia and rises at least this fraction of
    #: the rate of heading straight into the patch (0.5: heading in at 30 deg or more).
    rising_fraction: float = 0.25
    rising_rate_fraction: float = 0.5
    #: A stretch's waypoints keep within this (m) of the predicted level.
    simplify_m: float = 0.15
    #: (points flown now, Local m, from where the vehicle was; turn rate; escape)
    plan_pts: np.ndarray | None = None
    plan_omega: float = 0.0
    #: The segment of plan_pts the vehicle was last nearest.
    plan_k: int = 0
    #: When the vehicle began flying the stretch (the first reading after the commander
    #: delivered it): what the link's cost took is not time spent flying it.
    flying_t: float | None = None
    plan_escape: bool = False
    #: The next stretch is the law's turn away, not the model's (see _replace_due).
    law_next: bool = False
    plan_model: bool = False
    #: The stretch flown climbs the gradient to the level (approaching, see _uphill).
    plan_uphill: bool = False
    omegas: list[float] = field(default_factory=list)
    escape_speed_fraction: float = 0.5
    escape_window_s: float = 4.0
    border_fraction: float = 0.5
    near_border_fraction: float = 0.95
    squeeze_m: float = 8.0
    squeeze_limit: float = 0.95
    squeezing_at: float | None = None
    close_m: float = 2.5
    lost_s: float = 20.0
    #: Going round, readings below this fraction of the level replace the stretch at once.
    lost_fraction: float = 0.6
    max_circumnavigation_s: float = 1800.0
    direction: int = 1
    start: tuple[float, float] | None = None
    start_t: float = 0.0
    turned_rad: float = 0.0
    travelled_m: float = 0.0
    last_yaw: float | None = None
    last_t: float | None = None
    next_eval_t: float = 0.0
    low_since: float | None = None
    border_hits: int = 0
    border_at_m: float = 0.0
    border_at_index: int = 0
    turning_back: bool = False
    #: The turn-back was reached and no evaluation has run since (see _border).
    just_turned_back: bool = False
    history: list[tuple[float, float]] = field(default_factory=list)
    #: (position, turned so far rad, travelled so far m) while circumnavigating.
    loop: list[tuple[tuple[float, float], float, float]] = field(default_factory=list)
    #: The estimated reading (percent) at each point of ``loop``.
    loop_c: list[float] = field(default_factory=list)
    #: ``loop`` as columns (a m, b m, turned rad, travelled m, open) in its first len(loop)
    #: rows, grown with it (see _loop_record): _loop_closed reads the whole loop at every
    #: evaluation, and converting lists each time grew with the square of its length.
    #: ``open`` is 1.0 where the point may close the loop, 0.0 where it lies on a spin
    #: or on track flown again (see _loop_closed).
    #: (Out of equality and repr: an array has no truth value, and it repeats ``loop``.)
    loop_cols: np.ndarray = field(
        default_factory=lambda: np.empty((0, 5)), compare=False, repr=False
    )
    #: A sub-loop whose readings were at least this fraction of the level for less than
    #: on_level_share of its length went round nothing (a spin, see _loop_closed).
    spin_fraction: float = 0.6
    on_level_share: float = 0.5
    #: (a m, b m, filtered reading percent, travelled m) at each evaluation, for the
    #: local model of the field.
    samples: list[tuple[float, float, float, float]] = field(default_factory=list)
    #: The field model is fitted to the samples of the last model_m of track (longer for a
    #: noisy sensor, see _field_model).
    model_m: float = 12.0

    def _level(self, planner: Planner) -> float:
        """The level tracked (percent): level_fraction x soglia (near_border_fraction while
        squeezing past the border)."""
        fraction = (
            self.near_border_fraction if self.squeezing_at is not None else self.level_fraction
        )
        return 100.0 * planner.params.soglia * fraction

    def _window_s(self, planner: Planner) -> float:
        """Seconds (s) of readings the estimate of the reading and its rate is fitted to:
        longer for a noisier sensor."""
        return max(self.window_s, 2.0 + 0.4 * planner.noise_pct)

    def _estimate(self, planner: Planner) -> tuple[float, float]:
        window = self._window_s(planner)
        recent = planner.recent_since(planner.t_s - window)
        if not recent:
            return 0.0, 0.0
        arr = np.asarray(recent)
        c, c_dot = fit_rate(arr[:, 0], arr[:, 1])
        # A first-order sensor of time constant tau reads y with x = y + tau dy/dt: the
        # water now, not the water of tau ago.
        return c + planner.params.sensor_lag_s * c_dot, c_dot

    def reset(self) -> None:
        """Forget the patch just finished (the planner may resume exploring)."""
        self.direction = 1
        self.start = None
        self.turned_rad = 0.0
        self.travelled_m = 0.0
        self.last_yaw = None
        self.last_t = None
        self.low_since = None
        self.border_hits = 0
        self.border_at_index = 0
        self.squeezing_at = None
        self.turning_back = False
        self.just_turned_back = False
        self.history = []
        self.loop = []
        self.loop_c = []
        self.loop_cols = np.empty((0, 5))
        self.plan_pts = None
        self.plan_k = 0
        self.law_next = False
        self.omegas = []
        self.gradient_pct_m = 8.0
        self.samples = []

    def detect(self, planner: Planner) -> Fly | None:
        """Start as soon as the readings of the last second average sogliaAvvicinamento."""
        recent = [r[1] for r in planner.recent_since(planner.t_s - 1.0)]
        if not recent or sum(recent) / len(recent) < 100.0 * planner.params.soglia_avvicinamento:
            return None
        self.reset()
        self._fit_envelope(planner)
        self._seed_samples(planner)
        leg = self._leg(planner, "approach")
        return leg if isinstance(leg, Fly) else None

    def _fit_envelope(self, planner: Planner) -> None:
        """Scale the law to the vehicle: its turn rate bounds omega, and a vehicle whose
        turning radius is wider than Zeno's (speed / turn rate) looks as much further ahead."""
        p = planner.params
        self.omega_max_rps = math.radians(p.turn_rate_deg_s)
        scale = max(1.0, p.contour_speed_mps / self.omega_max_rps / ZENO_TURN_RADIUS_M)
        base = type(self)()
        self.lookahead_m = tuple(d * scale for d in base.lookahead_m)

    def _seed_samples(self, planner: Planner) -> None:
        """Start the field model from the readings that led to the patch (the last seconds
        of exploration, averaged every half second), so that the first stretch round it is
        already a predicted one: over a slow link the law's short legs would leave the
        vehicle standing more than going."""
        recent = list(planner.recent)
        if len(recent) < 10:
            return
        arr = np.asarray(recent)
        run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(arr[:, 2:4], axis=0).T))])
        run -= run[-1]  # metres before the detection: negative
        bins = np.floor((arr[:, 0] - arr[-1, 0]) / self.replan_s)
        for b in np.unique(bins):
            sel = bins == b
            a, bb = arr[sel, 2].mean(), arr[sel, 3].mean()
            self.samples.append(
                (float(a), float(bb), float(arr[sel, 1].mean()), float(run[sel].mean()))
            )

    def _law(
        self, planner: Planner, estimate: tuple[float, float] | None = None
    ) -> tuple[float, float, float]:
        """The reading now, its rate (percent, percent/s) and the law's turn rate (rad/s);
        ``estimate``: what :meth:`_estimate` gives now, where the caller has it already."""
        c, c_dot = self._estimate(planner) if estimate is None else estimate
        omega = sliding_turn_rate(
            c,
            c_dot,
            self._level(planner),
            self.direction,
            self.omega_max_rps,
            self.gamma,
            self.delta_pct,
            self.eps_pct_s,
        )
        return c, c_dot, omega

    def _stretch_m(self, planner: Planner) -> tuple[float, ...]:
        """Distances (m) of a stretch's waypoints: long enough for the link's cost."""
        speed = planner.params.contour_speed_mps
        length = speed * max(self.stretch_s, 2 * self._gap_s(planner))
        length = max(2 * self.spacing_m, min(self.max_stretch_m, length))
        length += planner.commander.lead_m(speed)
        n = max(2, round(length / self.spacing_m))
        return tuple(self.spacing_m * (k + 1) for k in range(n))

    def _gap_s(self, planner: Planner) -> float:
        """Seconds (s) a drift-triggered replacement waits after the last one."""
        return max(self.min_gap_s, self.cost_factor * planner.commander.replace_cost_s())

    def _leg(
        self, planner: Planner, phase: str, law: tuple[float, float, float] | None = None
    ) -> Fly | Step:
        law = law if law is not None else self._law(planner)
        c, c_dot, omega = law
        speed = planner.params.contour_speed_mps
        a, b = planner.pos_local
        if (
            self.squeezing_at is not None
            and c >= self.squeeze_limit * 100.0 * planner.params.soglia
        ):
            # No gap between the patch and the border here: the squeeze is over, and the
            # border counts as reached (turn back along the track).
            self.squeezing_at = -math.inf
            return self._border(planner, [])
        inner = self._inner(planner)
        if c >= 100.0 * planner.params.soglia:
            # Inside the soglia region: straight down the gradient of the recent readings,
            # when they span enough of the plane to show it (turning alone can circle inside).
            down = self._downhill(planner)
            back = None
            if down is None and planner.speed_mps < BACK_OUT_BELOW_SPEED * speed:
                back = self._back_out(planner)
                down = back[:2] if back is not None else None
            if down is not None:
                pts = [(a + d * down[0], b + d * down[1]) for d in self.lookahead_m]
                if all(inner.covers(Point(p)) for p in pts):
                    if back is not None:
                        # The track flown since is flown again the other way: no loop
                        # round the patch closes on it.
                        for k, (_, _, run) in enumerate(self.loop):
                            if run >= back[2]:
                                self.loop_cols[k, 4] = 0.0
                    return self._planned(planner, pts, 0.0, True, phase)
        if self.start is None:
            up = self._uphill(planner, c, inner)
            if up is not None:
                return self._planned(planner, up, 0.0, False, phase, uphill=True)
        escape = omega * self.direction <= -self.omega_max_rps * 0.999
        heading = planner.yaw_local_rad
        law_next, self.law_next = self.law_next, False
        # Past the level, halfway to soglia or more, and going deeper: the field model's
        # level leads in, its quadratic does not hold here (a polygon's straight edge, a
        # filament). The law turns away.
        level = self._level(planner)
        deeper = c >= 0.5 * (level + 100.0 * planner.params.soglia) and c_dot > 0.0
        if self.start is not None and self.squeezing_at is None and not law_next and not deeper:
            # Going round: the predicted contour, a stretch long enough for the link.
            escape = False
            distances = self._stretch_m(planner)
            predicted = self._predicted_contour(planner, distances)
            if predicted is not None:
                pts = predicted
                keep = next((k for k, q in enumerate(pts) if not inner.covers(Point(q))), len(pts))
                if keep == 0:
                    return self._border(planner, pts)
                self.plan_model = True
                return self._planned(
                    planner, self._simplified(planner, pts[:keep]), 0.0, False, phase
                )
            # No model yet (or none that holds here): the law's short legs.
            self.plan_model = False
            distances = self.lookahead_m
            escape = omega * self.direction <= -self.omega_max_rps * 0.999
            if escape:
                speed *= self.escape_speed_fraction
        elif escape:
            # Turning away as hard as the law allows: a short stretch on an arc twice as
            # tight, so that the vehicle slows down while it turns and goes less deep.
            speed *= self.escape_speed_fraction
            distances = self.lookahead_m
        else:
            distances = self.lookahead_m
        # An arc tighter than the waypoints can say: points within the acceptance radius are
        # reached as soon as sent, and the vehicle, never thrusting, drifts with the water
        # (a 0.3 m/s vehicle escaping on a 0.43 m radius was set 8.9 m into the patch).
        tightest_m = MIN_ARC_RADIUS_FRACTION * planner.model.accept_radius_m
        speed = max(speed, abs(omega) * tightest_m)
        pts = arc_points(a, b, heading, omega, speed, distances)
        # The border is reached when the nearest lookahead point leaves the area (shrunk);
        # farther ones extrapolate the turn of the moment and would stop the arc early.
        keep = next((k for k, p in enumerate(pts) if not inner.covers(Point(p))), len(pts))
        if keep == 0:
            return self._border(planner, pts)
        pts = pts[:keep]
        if self.squeezing_at is not None and self.travelled_m - self.squeezing_at > self.squeeze_m:
            self.squeezing_at = None  # past the gap: back to the usual level
        return self._planned(planner, pts, omega, escape, phase)

    def _field_model(self, planner: Planner) -> tuple[np.ndarray, float, float] | None:
        """A local model of the field: log c as a quadratic in Local (a, b), fitted to the
        filtered readings of the last ``model_m`` of track (recent ones weigh more; times the
        readings' noise in percent when it is above 1 %: a noisy sensor's model needs a
        longer stretch of the contour to pin its curvature down), as
        (coefficients of 1, x, y, x^2, xy, y^2 in metres about the origin returned, a0, b0).
        A Gaussian blob's log is exactly quadratic, so its level sets (ellipses) are
        predicted whole from a part; any other patch is predicted locally. None when the
        samples do not pin it down or it does not explain them."""
        if len(self.samples) < 12:
            return None
        run_now = self.samples[-1][3]
        span = self.model_m * max(1.0, planner.noise_pct)
        pts = np.asarray([q for q in self.samples if run_now - q[3] <= span and q[2] >= 5.0])
        if len(pts) < 12 or run_now - pts[0, 3] < 3.0:
            return None
        a0, b0 = float(pts[-1, 0]), float(pts[-1, 1])
        x, y = pts[:, 0] - a0, pts[:, 1] - b0
        z = np.log(pts[:, 2])
        design = np.column_stack([np.ones_like(x), x, y, x * x, x * y, y * y])
        weight = np.exp(-(run_now - pts[:, 3]) / (0.5 * span))
        wd = design * weight[:, None]
        ridge = np.diag([0.0, 0.0, 0.0, 1e-3, 1e-3, 1e-3]) * weight.sum()
        try:
            coef = np.linalg.solve(design.T @ wd + ridge, wd.T @ z)
        except np.linalg.LinAlgError:
            return None
        recent = pts[:, 3] >= run_now - 2.0
        resid = z[recent] - design[recent] @ coef
        if not len(resid) or float(np.sqrt(np.mean(resid * resid))) > 0.06:
            return None
        return coef, a0, b0

    def _predicted_contour(
        self, planner: Planner, distances: tuple[float, ...]
    ) -> list[tuple[float, float]] | None:
        """Points at ``distances`` (m) along the predicted level ahead of the vehicle (the
        patch on the side ``direction`` says), joining it from where the vehicle is over
        ``lead_m``: marched along the field model's level set. None without a usable model."""
        model = self._field_model(planner)
        if model is None:
            return None
        coef, a0, b0 = model
        k, u, v, qa, qb, qc = coef

        def value(x: float, y: float) -> float:
            return k + u * x + v * y + qa * x * x + qb * x * y + qc * y * y

        def grad(x: float, y: float) -> tuple[float, float]:
            return u + 2 * qa * x + qb * y, v + qb * x + 2 * qc * y

        target = math.log(self._level(planner))
        x, y = planner.pos_local[0] - a0, planner.pos_local[1] - b0
        start = value(x, y)
        # Inside the level, out again sooner: half the lead-in.
        lead = self.lead_m * (0.5 if start > target else 1.0)
        gx, gy = grad(x, y)
        if math.hypot(gx, gy) < 0.01:  # under 1 % per metre: no contour to follow here
            return None
        step = 0.5
        out: list[tuple[float, float]] = []
        wanted = iter(distances)
        next_d: float | None = next(wanted)
        travelled = 0.0
        while True:
            gx, gy = grad(x, y)
            norm = math.hypot(gx, gy)
            if norm < 1e-3:
                return None
            # Patch on the right (direction +1): the heading is the gradient turned left.
            x += step * self.direction * gy / norm
            y -= step * self.direction * gx / norm
            travelled += step
            goal = start + (target - start) * min(1.0, travelled / lead)
            for _ in range(3):  # back onto the level set (Newton along the gradient)
                gx, gy = grad(x, y)
                g2 = gx * gx + gy * gy
                if g2 < 1e-8:
                    return None
                dz = (goal - value(x, y)) / g2
                if abs(dz) * math.sqrt(g2) > 1.5:
                    return None  # the model's level is not near: it does not hold here
                x += dz * gx
                y += dz * gy
            if next_d is not None and travelled + 1e-9 >= next_d:
                out.append((x + a0, y + b0))
                next_d = next(wanted, None)
                if next_d is None:
                    break
        return out if len(out) >= 2 else None

    def _learn_gradient(self, planner: Planner) -> None:
        """The field's gradient across the level (percent per metre), from the readings of
        the approach: their rise against the distance flown (a lower bound of the
        gradient's size), kept within 2..40."""
        pts = planner.recent_since(planner.t_s - 8.0)
        if len(pts) < 10:
            return
        arr = np.asarray(pts)
        run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(arr[:, 2:4], axis=0).T))])
        if run[-1] < 1.0:
            return
        slope = float(np.polyfit(run, arr[:, 1], 1)[0])
        self.gradient_pct_m = max(2.0, min(40.0, abs(slope)))

    def _planned(
        self,
        planner: Planner,
        pts: list[tuple[float, float]],
        omega: float,
        escape: bool,
        phase: str,
        note: str = "",
        uphill: bool = False,
    ) -> Fly:
        """Remember the stretch about to be flown (to tell when it runs out, or the law
        disagrees with it) and return it."""
        self.plan_pts = np.array([planner.pos_local, *pts], dtype=float)
        self.plan_k = 0
        self.plan_omega = omega
        self.flying_t = None
        self.plan_escape = escape
        self.plan_uphill = uphill
        return Fly(tuple(pts), phase, note, planner.params.contour_speed_mps)

    def _simplified(
        self, planner: Planner, pts: list[tuple[float, float]]
    ) -> list[tuple[float, float]]:
        """The stretch with as few waypoints as keep it within ``simplify_m`` (m) of the
        predicted level: each waypoint is a round trip to upload over a slow link."""
        line = LineString([planner.pos_local, *pts]).simplify(
            self.simplify_m, preserve_topology=False
        )
        out = [(float(x), float(y)) for x, y in line.coords[1:]]
        return out if len(out) >= 2 else pts

    def _remaining_m(self, pos: tuple[float, float]) -> float:
        """Length (m) of the stretch left from the point nearest ``pos`` among the next
        few segments (a stretch longer than the contour goes round more than once: the
        vehicle's progress along it only moves forwards)."""
        pts = self.plan_pts
        if pts is None or len(pts) < 2:
            return 0.0
        a, b = pts[:-1], pts[1:]
        d = b - a
        seg = np.hypot(d[:, 0], d[:, 1])
        rel = np.asarray(pos) - a
        u = np.clip((rel * d).sum(axis=1) / np.maximum(seg * seg, 1e-12), 0.0, 1.0)
        off = np.hypot(*(rel - u[:, None] * d).T)
        window = slice(self.plan_k, min(len(seg), self.plan_k + 3))
        k = self.plan_k + int(np.argmin(off[window]))
        self.plan_k = k
        return float((1 - u[k]) * seg[k] + seg[k + 1 :].sum())

    def _replace_due(self, planner: Planner, law: tuple[float, float, float]) -> bool:
        """True if the stretch flown should be replaced now: it runs out, the vehicle is in
        the patch or heading for it, or (not sooner than the link's cost allows) the
        readings have strayed from the level."""
        if self.plan_pts is None:
            return True
        c, c_dot, omega = law
        if self.flying_t is None:
            self.flying_t = planner.t_s
        since = planner.t_s - self.flying_t
        soglia = 100.0 * planner.params.soglia
        level = self._level(planner)
        if c >= soglia:
            # In the patch: out at once, then let a way out (down the gradient) be flown
            # rather than replaced every second, which would only stop the vehicle there.
            # A way that is taking it out (readings falling) is kept for as long as the
            # readings take to tell (the estimate's window: longer for a noisy sensor):
            # where every replacement stops the vehicle, replacing it each second would
            # keep the vehicle crawling in the patch.
            if self.plan_escape:
                return since >= self._gap_s(planner)
            return since >= (self._window_s(planner) if c_dot < 0.0 else 1.0)
        speed = planner.params.contour_speed_mps
        notice = planner.commander.notice_s()
        reserve = max(1.0, speed * (notice + 1.0)) + planner.commander.lead_m(speed)
        if self._remaining_m(planner.pos_local) < reserve:
            return True
        if self.plan_uphill:
            return self.start is not None  # climbed to the level: the law takes over
        if self.start is None or self.squeezing_at is not None or not self.plan_model:
            # Approaching, squeezing, or no model yet: the law's short legs, replaced when it turns away
            # or disagrees with the leg.
            escape = omega * self.direction <= -self.omega_max_rps * 0.999
            if escape and not self.plan_escape:
                return since >= 1.0
            recent = self.omegas[-3:]
            drift = abs(sum(recent) / len(recent) - self.plan_omega) if recent else 0.0
            return drift > self.drift_fraction * self.omega_max_rps and since >= self._gap_s(
                planner
            )
        escape = omega * self.direction <= -self.omega_max_rps * 0.999
        if (
            escape
            and c > level + self.rising_fraction * (soglia - level)
            and c_dot > self.rising_rate_fraction * speed * self.gradient_pct_m
            and since >= 1.0
        ):
            # Past the level and rising as if heading into the patch (a concave corner of
            # the level, where a filament joins the body, which the model cannot see
            # coming): the law's hard turn away now, not another model stretch later.
            self.law_next = True
            return True
        # A new stretch rejoins the level over lead_m: judge it by the reading's trend
        # until it had time to, since every replacement stops Zeno for a round trip or more.
        settled = since >= max(2.0, self.lead_m / speed)
        if c > level + 0.5 * (soglia - level) and since >= 2.0 and (c_dot > 0 or settled):
            return True  # halfway from the level to soglia: turn away now
        if c < self.lost_fraction * level and since >= 2.0 and (c_dot < 0 or settled):
            return True  # well below the level, on the way to losing the patch: turn back now
        strayed = abs(c - level) > self.level_band * level or abs(
            c_dot
        ) > speed * self.gradient_pct_m * math.sin(self.heading_band_rad)
        return strayed and since >= self._gap_s(planner)

    def _uphill(
        self, planner: Planner, c: float, inner: BaseGeometry
    ) -> list[tuple[float, float]] | None:
        """Approaching, well below the level (``c`` percent): a straight stretch up the
        gradient of the plane fitted to the readings of the last APPROACH_FIT_M of track, as
        far as the level is by that plane (at least the law's look-ahead, at most
        ``max_stretch_m``); None where the readings lie along a line (they show no
        gradient: the law's legs) or the stretch would leave ``inner``.

        The law alone keeps the reading's rise at ``gamma * delta_pct`` per second, which
        it can only judge while moving: on a link where every replacement stops the
        vehicle, each restart read as no rise, and the law turned it round and round below
        the level (the lake's round patch over the MAVLink protocol at a 0.2 s round trip:
        960 s approaching at 25-41 % of a 51 % level)."""
        level = self._level(planner)
        if c >= (1.0 - APPROACH_BAND) * level:
            return None
        run_now = self.samples[-1][3] if self.samples else 0.0
        fit = plane_gradient(
            np.asarray([q[:3] for q in self.samples if run_now - q[3] <= APPROACH_FIT_M])
        )
        if fit is None:
            return None
        (ga, gb), norm = fit
        reach = (level - c) / norm if norm > 1e-9 else self.max_stretch_m
        reach = max(self.lookahead_m[-1], min(self.max_stretch_m, reach))
        n = max(2, math.ceil(reach / self.spacing_m))
        a, b = planner.pos_local
        pts = [(a + ga * reach * k / n, b + gb * reach * k / n) for k in range(1, n + 1)]
        if not all(inner.covers(Point(p)) for p in pts):
            return None
        return self._simplified(planner, pts)

    def _downhill(self, planner: Planner) -> tuple[float, float] | None:
        """Unit Local vector (a, b) down the plane fitted to the last ``escape_window_s`` of
        readings, or None if their positions lie too near a line to show a gradient."""
        fit = self._gradient(planner)
        return None if fit is None else (-fit[0][0], -fit[0][1])

    def _gradient(self, planner: Planner) -> tuple[tuple[float, float], float] | None:
        """The unit Local vector (a, b) up the plane fitted to the last ``escape_window_s``
        of readings and its slope (percent per metre), or None if their positions lie too
        near a line to show a gradient."""
        recent = planner.recent_since(planner.t_s - self.escape_window_s)
        return plane_gradient(np.asarray([(r[2], r[3], r[1]) for r in recent]))

    def _back_out(self, planner: Planner) -> tuple[float, float, float] | None:
        """Unit Local vector (a, b) towards the last place (at least BACK_OUT_MIN_M, at most
        BACK_OUT_MAX_M away) where the readings were below the level tracked, and how far
        (m) the vehicle had travelled round the patch there; None if none is remembered:
        the way out for a vehicle inside the patch that moves too little for the readings
        to show a gradient (one standing through replacements, turning on the spot)."""
        level = self._level(planner)
        a, b = planner.pos_local
        for pa, pb, c, run in reversed(self.samples):
            d = math.hypot(pa - a, pb - b)
            if d > BACK_OUT_MAX_M:
                break
            if c < level and d >= BACK_OUT_MIN_M:
                return ((pa - a) / d, (pb - b) / d, run)
        return None

    @staticmethod
    def _corners_m(planner: Planner) -> float:
        """The margin (m) the exploration's corners at the cruise speed need, if the
        vehicle goes round patches at that speed too; 0 if it goes round slower."""
        p = planner.params
        return planner.corner_margin_m if p.contour_speed_mps >= p.speed_mps else 0.0

    def _inner(self, planner: Planner) -> BaseGeometry:
        """The part of the area (Local m) the vehicle keeps to following the contour: it
        may use half the border clearance (a patch near a vertex leaves a gap narrower
        than clearance + standoff)."""
        p = planner.params
        return planner.area.inner(
            self.border_fraction * p.border_clearance_m
            + p.nav_uncertainty_m
            + self._corners_m(planner)
        )

    def _kept(self, planner: Planner) -> BaseGeometry:
        """The part of the area (Local m) the vehicle keeps to at the border, squeezing
        past a patch or turning back: the full clearance (see :meth:`_corners_m`)."""
        return planner.area.inner(planner.params.clearance_m + self._corners_m(planner))

    def _border(self, planner: Planner, ahead: list[tuple[float, float]]) -> Step:
        c, _ = self._estimate(planner)
        if self.start is not None and c < self.squeeze_limit * 100.0 * planner.params.soglia:
            if self.squeezing_at is None:
                # Below soglia yet: try a level closer to it, whose contour runs nearer the
                # patch and may pass between the patch and the border (a patch near a
                # vertex); meanwhile keep to the border.
                self.squeezing_at = self.travelled_m
                planner.event("border reached below soglia: squeezing between patch and border")
            if self.travelled_m - self.squeezing_at < self.squeeze_m:
                inner = self._kept(planner)
                near = [into(inner, np.asarray(p)) for p in ahead]
                pts = [(float(q[0]), float(q[1])) for q in near]
                reach = max((math.dist(p, planner.pos_local) for p in pts), default=0.0)
                if reach >= SQUEEZE_PROGRESS_M:
                    pts = [p for p in pts if math.dist(p, planner.pos_local) > 0.5] or pts[-1:]
                    return self._planned(planner, pts, 0.0, False, "circumnavigate")
                # The border blocks the way along the contour (the points clamped into the
                # clearance are where the vehicle already is): no gap here, the border counts
                # as reached. Squeezing on would only re-send a waypoint reached at once.
                self.squeezing_at = -math.inf
        if self.border_hits >= 1 and (
            self.travelled_m - self.border_at_m > 5.0 or self.just_turned_back
        ):
            # The arc is covered (or, blocked again as soon as the vehicle turned back, it
            # is all there is: a patch in a pocket of the border); back off the border along
            # the track before finishing, so that whatever comes next does not start with a
            # turn towards the border.
            self.border_hits = 2
        elif self.border_hits == 0:
            self.border_hits = 1
            self.border_at_m = self.travelled_m
            self.border_at_index = len(self.loop)
            self.direction = -self.direction
            planner.event(
                "work-area border reached: turning back to follow the contour the other way"
            )
        # Turn back along the track just flown (it is outside the patch): a straight line to
        # where the vehicle was would cut the curve, into the patch.
        back = [self.history[-k] for k in (6, 12, 18, 24, 30) if len(self.history) >= k]
        here = planner.pos_local
        if not back or math.dist(back[-1], here) < 1.5:
            # Too little tracking so far: back along the last readings below the level
            # (the exploration leg that led here).
            level = self._level(planner)
            back = []
            inner = self._kept(planner)
            for _, c, pa, pb in reversed(planner.recent):
                if (
                    c < level
                    and math.dist((pa, pb), here) >= 1.5 * (len(back) + 1)
                    and inner.covers(Point(pa, pb))
                ):
                    back.append((pa, pb))
                    if len(back) == 2:
                        break
        if not back:
            # None of those (a vehicle that has stood at the border, the readings near the
            # level, for longer than the recent readings go back): towards where they were
            # last below it, as far as the area allows.
            out = self._back_out(planner)
            if out is not None:
                q = into(
                    self._kept(planner), np.array([here[0] + 2 * out[0], here[1] + 2 * out[1]])
                )
                if math.dist((q[0], q[1]), here) >= BACK_OUT_STEP_M:
                    back = [(float(q[0]), float(q[1]))]
        if not back:
            # Last, towards the inside of the area: no way out when the patch lies between
            # the vehicle and it (a patch in a corner, the bench's lake vertex_0: 1.5 m in).
            inner = self._kept(planner)
            centre = inner.representative_point()
            d = math.dist((centre.x, centre.y), here)
            back = [
                (here[0] + 2.0 * (centre.x - here[0]) / d, here[1] + 2.0 * (centre.y - here[1]) / d)
            ]
        self.turning_back = True
        if self.border_hits == 2:
            return self._planned(
                planner, back[:2], 0.0, False, "reverse", "arc covered: backing off the border"
            )
        return self._planned(planner, back, 0.0, False, "reverse", "turn back at the border")

    def update(self, planner: Planner) -> Step | None:
        """After each reading: book-keeping, termination checks, re-planning when due."""
        if planner.t_s < self.next_eval_t or self.turning_back:
            return None
        self.next_eval_t = planner.t_s + self.replan_s
        self.just_turned_back = False
        pos = planner.pos_local
        yaw = planner.yaw_local_rad
        if self.last_yaw is not None and self.last_t is not None:
            self.turned_rad += (yaw - self.last_yaw + math.pi) % (2 * math.pi) - math.pi
            # The speed, not the steps between fixes: with a noisy position those add up
            # to metres while the vehicle turns on the spot (a loop "closed" round nothing).
            self.travelled_m += planner.speed_mps * (planner.t_s - self.last_t)
        self.last_yaw, self.last_t = yaw, planner.t_s
        self.history.append(pos)
        estimate = self._estimate(planner)
        c = estimate[0]
        level = self._level(planner)
        slow = 0.3 * planner.params.contour_speed_mps
        moving = planner.nav is not None and planner.nav.speed_mps > slow
        if moving:  # a vehicle standing through a replacement adds nothing but weight
            self.samples.append((pos[0], pos[1], c, self.travelled_m))
        if len(self.samples) > 400:
            del self.samples[:100]
        if self.start is None:
            if abs(c - level) < APPROACH_BAND * level:
                self._learn_gradient(planner)
                self.start, self.start_t = pos, planner.t_s
                self.turned_rad = 0.0
                self.travelled_m = 0.0
                planner.set_phase("circumnavigate", f"on the {level:.0f} % level")
                planner.outcome.circumnavigation_start_t_s = (
                    planner.outcome.circumnavigation_start_t_s or planner.t_s
                )
        else:
            if self._loop_closed(pos, level, planner):
                return Finished(True)
            self._loop_record(pos, c)
            if abs(self.turned_rad) >= 3 * math.pi and self.travelled_m > 1.5 * LOOP_MIN_M:
                return Finished(True, "closed by heading: the patch moved while going round")
            if planner.t_s - self.start_t > self.max_circumnavigation_s:
                return Finished(False, f"gave up after {self.max_circumnavigation_s:.0f} s")
        if c < 0.5 * level:
            self.low_since = self.low_since if self.low_since is not None else planner.t_s
            if planner.t_s - self.low_since > self.lost_s:
                return Lost(f"readings below {0.5 * level:.0f} % for {self.lost_s:.0f} s")
        else:
            self.low_since = None
        law = self._law(planner, estimate)  # nothing the estimate reads has changed since
        self.omegas = [*self.omegas[-3:], law[2]]
        if not self._replace_due(planner, law):
            return None
        return self._leg(planner, "circumnavigate" if self.start is not None else "approach", law)

    def _loop_record(self, pos: tuple[float, float], c: float) -> None:
        """Add ``pos`` (Local m), with the turn and the run so far and the estimated reading
        ``c`` (percent), to the loop round the patch."""
        n = len(self.loop)
        if n >= len(self.loop_cols):
            grown = np.empty((max(64, 2 * n), 5))
            grown[:n] = self.loop_cols[:n]
            self.loop_cols = grown
        self.loop_cols[n] = (pos[0], pos[1], self.turned_rad, self.travelled_m, 1.0)
        self.loop.append((pos, self.turned_rad, self.travelled_m))
        self.loop_c.append(c)

    def _loop_closed(self, pos: tuple[float, float], level: float, planner: Planner) -> bool:
        """True if ``pos`` is back within close_m of the track flown at least a full turn
        (340 deg) and 10 m earlier, along a loop whose readings stayed near the level: the
        loop round the patch is closed.

        A loop whose readings were mostly far below the level went round nothing: the
        vehicle overshot the tip of a filament (or lost the level) and circled back. Its
        full turn is a spin, not progress round the patch: it is taken off the turn
        counted, and its points close no later loop (else an out-and-back round a
        filament, spin included, "closes" at the filament's root, the body not gone round).
        """
        n = len(self.loop)
        if n < 3:
            return False
        cols = self.loop_cols[:n]
        turned, run = cols[:, 2], cols[:, 3]
        near = np.hypot(cols[:, 0] - pos[0], cols[:, 1] - pos[1]) <= self.close_m
        full = np.abs(self.turned_rad - turned) >= math.radians(340)
        far = self.travelled_m - run > LOOP_MIN_M
        # Turned back at the border, the vehicle retraces its track the other way round:
        # coming back past where it began closes nothing (the bench's held-out reach
        # vertex_9 "closed" there, the patch on the other side never gone round, and its
        # estimate fell on the wrong side of the track). Only a loop flown since counts.
        since = np.arange(n) >= (self.border_at_index if self.border_hits else 0)
        matches = np.flatnonzero(near & full & far & since & (cols[:, 4] > 0.0))
        if not len(matches):
            return False
        j = int(matches[-1])  # the tightest loop
        readings = np.array(self.loop_c[j:])
        if np.mean(readings >= self.spin_fraction * level) >= self.on_level_share:
            return True
        self.turned_rad -= math.copysign(2 * math.pi, self.turned_rad - turned[j])
        self.loop_cols[j:n, 4] = 0.0
        planner.event("a spin off the level: its turn is not counted round the patch")
        return False

    def patch_estimate(self, planner: Planner) -> BaseGeometry:
        """The region the track flown round the patch encloses (Local m): the patch lies in it.

        A closed loop encloses it by itself. An arc from border to border (a patch at the
        border) encloses it together with the border, within the arc's reach (see
        :meth:`_arc_side`).
        """
        pts = [p for p, _, _ in self.loop]
        if self.border_hits:
            # From the first touch of the border to the second: the track before the first
            # touch is flown again, the other way, after it.
            pts = pts[self.border_at_index :]
        if len(pts) < 3:
            return Polygon()
        if self.border_hits == 0:
            poly = enclosed_region(pts)
            return poly if poly.area > 0 else Polygon()
        return self._arc_side(planner, pts)

    def _arc_side(self, planner: Planner, pts: list[tuple[float, float]]) -> BaseGeometry:
        """The patch side of a border-to-border arc, bounded: the piece of the area on the
        arc's patch side, cut down to the arc's convex hull and the circle fitted to the arc.
        (The whole piece would be far too large when the arc closes off a corner: a
        vehicle in the pocket between a patch and a vertex would then find no way out.)"""
        arr = np.asarray(pts)
        side = self._patch_side(planner, arr)
        if side is None:
            poly = enclosed_region(pts)
            return poly if poly.area > 0 else Polygon()
        # The arc ends a lookahead short of the border: the hull takes in the strip
        # between its ends and the border, where the patch goes on.
        ring = planner.area.polygon.exterior
        feet = [nearest_points(ring, Point(p))[0] for p in (arr[0], arr[-1])]
        bound = [MultiPoint([*map(tuple, arr), *((f.x, f.y) for f in feet)]).convex_hull]
        circle = fit_circle(arr)
        span = float(np.max(np.hypot(*(arr - arr[0]).T)))
        if circle is not None and circle[2] <= 2.0 * span and side.covers(Point(circle[:2])):
            bound.append(Point(circle[:2]).buffer(circle[2]))
        else:
            # A nearly straight arc (a vehicle in the pocket between a patch and a corner
            # sees only a flat stretch of the contour): a disk as wide as the arc is long,
            # on the patch's side of it.
            chord = arr[-1] - arr[0]
            normal = np.array([-chord[1], chord[0]]) / max(float(np.hypot(*chord)), 1e-9)
            mid = (arr[0] + arr[-1]) / 2
            if not side.covers(Point(mid + 0.5 * normal)):
                normal = -normal
            bound.append(Point(mid + span * normal).buffer(span))
        estimate = make_valid(side.intersection(unary_union(bound)))
        return estimate if estimate.area > 0 else side

    def _patch_side(self, planner: Planner, arr: np.ndarray) -> BaseGeometry | None:
        """Of the pieces the arc (both ends extended across the border) cuts the area into,
        the one whose map readings are highest; None if the arc does not cut the area."""
        reach = max(planner.area.extent_m)

        def extend(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            d = a - b
            norm = float(np.hypot(*d))
            return a + d / norm * reach if norm > 1e-9 else a

        line = LineString(
            np.vstack(
                [
                    extend(arr[0], arr[min(5, len(arr) - 1)]),
                    arr,
                    extend(arr[-1], arr[max(-6, -len(arr))]),
                ]
            )
        )
        pieces = [g for g in getattr(split(planner.area.polygon, line), "geoms", []) if g.area > 0]
        if len(pieces) < 2:
            return None
        maps = planner.maps
        virtual = maps.virtual
        cells = np.argwhere(virtual >= 0)
        centres = (cells + 0.5) * np.array([maps.cell_a, maps.cell_b])
        best, best_score = pieces[0], -1.0
        for piece in pieces:
            inside = shapely.contains_xy(piece, centres[:, 0], centres[:, 1])
            score = (
                float(virtual[cells[inside, 0], cells[inside, 1]].mean()) if inside.any() else 0.0
            )
            if score > best_score:
                best, best_score = piece, score
        return best

    def next(self, planner: Planner) -> Step:
        """The short list ran out (or the turn-back was reached): plan again."""
        self.just_turned_back = self.turning_back
        self.turning_back = False
        if self.border_hits == 2:
            return Finished(
                True,
                "patch at the work-area border: the reachable arc was covered from border to border",
                arc=True,
            )
        return self._leg(planner, "circumnavigate" if self.start is not None else "approach")
