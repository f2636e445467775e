"""The online planner: explore, detect, go round, come home, driving the vehicle only
through mission-manager commands.

Phases: ``explore`` (the tracker's exploration, see :data:`EXPLORATIONS`, uploaded once),
``approach`` (the map's product reached sogliaAvvicinamento), ``circumnavigate``,
``reverse``, ``return``, ``done``. What happens inside approach/circumnavigate/reverse
is the tracker's (one strategy per module: :mod:`zenomission.planning.seed` ...).

A planner that hears no navigation for ``silence_s`` (2 s) logs it and holds its plan
(sends nothing) until navigation returns, then resumes: the report's stuck-PAUSED
incident came from position messages that had stopped. A vehicle that stops flying the
list by itself is re-planned from where it is. The lists reach the vehicle through a
:class:`~zenomission.planning.command.Commander` (Zeno's mission manager, or ArduPilot).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Final, Protocol

import numpy as np
import shapely
import shapely.affinity
from mypy_extensions import mypyc_attr
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from zenomission.estimate import excursion_leg_m, vehicle_model
from zenomission.geo import FastFrame, FloatArray, remember_converted
from zenomission.mission import Waypoint
from zenomission.nav import NavStatus
from zenomission.params import Params
from zenomission.patterns.clessidra import clessidra_rombo
from zenomission.patterns.transects import shortest_sweep, side_headings_rad, sweep_lines
from zenomission.perception.maps import Maps
from zenomission.perception.patch import (
    DRIFT_MIN_M,
    MAX_DRIFT_MPS,
    PatchEstimate,
    estimate_patch,
)
from zenomission.perception.position import CurrentEstimate, PositionFilter
from zenomission.planning.command import Commander
from zenomission.planning.guard import Guard
from zenomission.planning.launch import LaunchOffset, Shifted
from zenomission.route import Router, into, out_or_outward

#: The online explorations (``--explore``): a lawnmower over the area, lines 2 r apart
#: in the direction that makes the trip from the launch to the recovery point shortest;
#: or the report's hourglass-then-rhombus, whose gaps are swept after it.
EXPLORATIONS: Final = ("transects", "clessidra-rombo")
#: How many Local points' geodetic positions :meth:`Planner.waypoints` remembers.
LL_OF_KEPT: Final = 4096
#: The planner keeps this many last readings (8 s at 10 Hz: :attr:`Planner.recent`).
RECENT_KEPT: Final = 80
#: What the exploration missed is swept only if it is at least this share of the area.
SWEEP_MIN_FRACTION: Final = 0.02
#: The online lawnmower flies every COARSE_K-th line first and the others on the way
#: back (``transects.coarse_first``) when that trip is at most this much longer than the
#: plain lawnmower's (or shorter: it ends beside its first line).
INTERLEAVE_WITHIN: Final = 0.08
#: Lines 2 r x COARSE_K apart on the first pass: on the bench suite's patches the median
#: distance flown to a reading at sogliaAvvicinamento falls from 553 m (plain) to 224 m
#: (``benchmarks/bench_detection_orders.py``; 360 m every other line first).
COARSE_K: Final = 4
#: The online lawnmower's lines come within r of this share of the area (the vehicle's
#: true path, which rounds the corners, a little less: the bench asks for 95 %).
EXPLORE_COVERAGE: Final = 0.97
PHASES: Final = ("explore", "approach", "circumnavigate", "reverse", "return", "done")
#: Phases whose lists are steered stretches, replaced before their end.
STEERED: Final = ("approach", "circumnavigate", "reverse")
#: A patch gone round is remembered as the map's soglia cells grown by this much (m).
KNOWN_PATCH_GROWTH_M: Final = 6.0
#: The safe return keeps this far (m) from every map cell at or above soglia.
RETURN_MARGIN_M: Final = 2.5
#: Readings this fraction of soglia, this far (m) outside a patch gone round, mean it moved.
MOVED_FRACTION: Final = 0.8
MOVED_DISTANCE_M: Final = 2.0
#: Gone round again, a patch whose area changed by less than this ratio and that moved is
#: taken to drift at the pace its centroid moved (see drift_since).
DRIFT_AREA_RATIO: Final = 1.5
#: An exploration leg that crosses a patch gone round is flown up to this far (m) outside
#: the margin routes keep from it, then round it.
HUG_OFFSET_M: Final = 0.5
#: A moved patch is gone round again at most this many times at MOVED_FRACTION x soglia
#: (after that, only where the readings reach soglia: never across it).
MAX_REVISITS: Final = 3
#: A vehicle within the border clearance first goes this far (m) inside it.
BACK_INSIDE_M: Final = 1.5
#: ... to a point beside the patches gone round: points WAY_IN_STEP_M (m) apart on that
#: edge are tried, at most WAY_IN_TRIES of them, nearest first.
WAY_IN_STEP_M: Final = 0.5
WAY_IN_TRIES: Final = 400
#: ... or, if no straight leg gets there, back along the arc just flown (ended within
#: WAY_BACK_FROM_M, m, of the vehicle), through its points WAY_BACK_STEP_M (m) apart.
WAY_BACK_FROM_M: Final = 5.0
WAY_BACK_STEP_M: Final = 2.0
#: The safe return ends HOLD_INSIDE_FRACTION of the border clearance inside the border,
#: and at least HOLD_INSIDE_M (m; never more than the clearance): an operator who sets a
#: wide clearance for a vehicle that overshoots (a boat) gets its hold point further in.
HOLD_INSIDE_M: Final = 0.3
HOLD_INSIDE_FRACTION: Final = 0.3
#: ... and this fraction of ``nav_uncertainty_m`` inside (the vehicle's own error); the
#: guard's model flights keep the same (no more: the hold point must stay reachable).
HOLD_INSIDE_NAV_FRACTION: Final = 0.5
#: Heading home on a time budget: the way home is taken as RETURN_DETOUR x the straight
#: distance (routes round patches and along the clearance), plus RETURN_RESERVE_S (s).
RETURN_DETOUR: Final = 1.4
RETURN_RESERVE_S: Final = 30.0
#: Within RETURN_ROUTED_FROM x that of the budget's end, the way home is routed every
#: RETURN_ROUTE_EVERY_S (s), and reckoned by the longer of the two.
RETURN_ROUTED_FROM: Final = 4.0
RETURN_ROUTE_EVERY_S: Final = 30.0
#: ... at the cruise speed less the current, and never less than this fraction of it.
RETURN_SLOWEST_FRACTION: Final = 0.25
#: Exploration patterns are flown by the stub's model before they are sent: an excursion
#: outside the area beyond this (m) insets them that much more, at most this many times.
KEEP_INSIDE_TOLERANCE_M: Final = 0.2
KEEP_INSIDE_TRIES: Final = 4
#: The way home, and each exploration list, ends slowly enough for the vehicle to coast
#: this far (m) at most past it (or to turn tightly onto what follows);
ARRIVAL_COAST_M: Final = 0.5
#: ... from a waypoint added where braking starts, unless one is already this near (m).
BRAKE_POINT_NEAR_M: Final = 0.5
#: The mission manager's states (Zeno): the current is estimated only on them.
ZENO_STATES: Final = ("IDLE", "READY", "RUNNING", "PAUSED", "COMPLETED")
#: A vehicle that heads for a waypoint while the water sets it sideways at k x its speed
#: bows off the leg by about CURVE_FACTOR x k x the leg's length (a pursuit curve): legs
#: are cut so that the bow stays under CURVE_DEVIATION_M, never shorter than MIN_LEG_M,
#: once the current reaches CURRENT_RATIO of the speed, after CURRENT_TRUST_S of samples.
CURVE_FACTOR: Final = 0.37
CURVE_DEVIATION_M: Final = 0.3
MIN_LEG_M: Final = 3.0
CURRENT_RATIO: Final = 0.05
CURRENT_TRUST_S: Final = 60.0
#: Until then, the exploration's first stretch is cut as for a current this fraction of
#: the speed (the bench's current family goes up to 0.3).
UNKNOWN_CURRENT_RATIO: Final = 0.3
#: That stretch is what the vehicle flies in this many times CURRENT_TRUST_S. The samples
#: on the turns at the cut legs' waypoints do not count, so in a cross-current the estimate
#: can come later (131 s on the bench's lake current_2 at 0.3 m/s): a vehicle that reaches
#: the end of the stretch without it has the next stretch cut too.
UNKNOWN_STRETCH_TRUSTS: Final = 1.5
#: A vehicle that goes round patches slower than it cruises slows down to that speed when
#: the readings' trend (over WARY_FIT_S) would reach sogliaAvvicinamento within its braking
#: time plus WARY_LEAD_S, so that it meets a patch slow enough to turn along it; it speeds
#: up again when the readings of the last WARY_CLEAR_S average under WARY_CLEAR_FRACTION
#: of sogliaAvvicinamento.
WARY_FIT_S: Final = 1.0
WARY_LEAD_S: Final = 2.0
WARY_CLEAR_S: Final = 5.0
WARY_CLEAR_FRACTION: Final = 0.25
#: A vehicle that needs more than WARY_RISE_BRAKING_M to brake to the contour speed also
#: slows down at the first sign of a patch, a trend too faint to extrapolate through the
#: noise: the last WARY_FIT_S of readings WARY_RISE_SIGMAS standard errors (and at least
#: WARY_RISE_MIN_PCT) above those of the seconds before, the water it came through. At
#: 1.5 m/s it brakes over 4 m, more than a small patch's edge from 2 % to the level.
WARY_RISE_BRAKING_M: Final = 2.0
WARY_RISE_SIGMAS: Final = 3.0
WARY_RISE_MIN_PCT: Final = 1.5
#: Exploring with a tracker that has ``look_beside``: readings whose 1 s mean rose past
#: LOOK_FRACTION of sogliaAvvicinamento and fell back without reaching it passed a patch
#: beside the line. The vehicle goes back to where they peaked and looks 2 r to the side
#: (each side the map has not covered, inside the area), then goes on along the line: the
#: next line would meet the patch only after the rest of this one and the turn.
LOOK_FRACTION: Final = 0.25


@dataclass(frozen=True)
class Fly:
    """Fly these Local points (m) in this phase."""

    points_local_m: tuple[tuple[float, float], ...]
    phase: str
    note: str = ""
    #: The speed to fly them at (m/s); None: the cruise speed.
    speed_mps: float | None = None


@dataclass(frozen=True)
class Finished:
    """The circumnavigation is over: ``completed`` says whether it went all the way round
    (``arc``: the part of a patch at the border that the area lets it reach, from border
    to border, rather than a closed loop)."""

    completed: bool
    note: str = ""
    arc: bool = False


@dataclass(frozen=True)
class Lost:
    """The tracker lost the patch: resume exploring."""

    note: str = ""


Step = Fly | Finished | Lost


class Tracker(Protocol):
    """A circumnavigation strategy.

    ``return_mode`` is "perimeter" (the report's return along the border) or "safe" (a
    shortest path that keeps clear of every patch found); ``resume_after`` says whether
    exploration resumes after a patch (several patches); ``sweep_unvisited`` whether the
    part of the area the exploration missed is swept before giving up; ``exploration`` the
    pattern explored with (a name in :data:`EXPLORATIONS`); ``look_beside`` whether the
    vehicle looks beside its line where the readings rose and fell short of
    sogliaAvvicinamento (see LOOK_FRACTION).
    """

    name: str
    return_mode: str
    resume_after: bool
    sweep_unvisited: bool
    exploration: str
    exploration_inset_m: float
    look_beside: bool

    def detect(self, planner: Planner) -> Fly | None:
        """During exploration, at each map inspection: the first tracking leg, or None."""

    def patch_estimate(self, planner: Planner) -> BaseGeometry:
        """The tracker's own estimate of the patch just finished (Local m), may be empty."""

    def update(self, planner: Planner) -> Step | None:
        """While tracking, after each reading: a new step, or None to keep flying."""

    def next(self, planner: Planner) -> Step:
        """The tracking mission just completed: what next."""


@dataclass
class Outcome:
    """What a run achieved, for the summary."""

    detection_t_s: float | None = None
    circumnavigation_start_t_s: float | None = None
    circumnavigation_end_t_s: float | None = None
    circumnavigation_completed: bool = False
    patches_done: int = 0
    patch_found: bool = False
    finished: bool = False
    notes: list[str] = field(default_factory=list)


# Tests stand in for a part of it (the way home, the patches' drift) in a subclass.
@mypyc_attr(allow_interpreted_subclasses=True)
class Planner:
    """The online planner for one vehicle. Feed it :meth:`on_nav`, :meth:`on_reading`, :meth:`tick`."""

    def __init__(
        self,
        params: Params,
        tracker: Tracker,
        commander: Commander,
        log: Callable[[float, str], None],
        silence_s: float = 2.0,
        replay: Sequence[Waypoint] | None = None,
    ) -> None:
        self.params = params
        #: The mission's time budget (s): the planner heads home in time to arrive by then.
        #: ``budget_label`` says where it comes from (the parameter, or a run's --max-time).
        self.budget_s: float | None = params.max_mission_s
        self.budget_label = (
            f"max_mission_s {params.max_mission_s:g} s" if params.max_mission_s else ""
        )
        #: Why the mission was cut short (the budget), None while it was not.
        self.cut_short: str | None = None
        #: The way home as last routed near the budget's end (s), and when to route it again.
        self._routed_home_s = 0.0
        self._route_due_t = 0.0
        rec = params.area.to_local(params.recovery_ll_deg)
        self._recovery_local = (float(rec[0]), float(rec[1]))
        #: :meth:`waypoints`' geodetic (lat, lon deg) of each Local point (m) converted.
        self._ll_of: dict[tuple[float, float], tuple[float, float]] = {}
        #: How much more than the clearance (m) the patterns had to keep from the border for
        #: the vehicle's corners at its speed (see _kept_inside): trackers keep it too.
        self.corner_margin_m = 0.0
        self.area = params.area
        #: The vehicle's motion limits (from the parameter file's envelope), planned with.
        self.model = vehicle_model(params)
        self.fast = FastFrame(params.area.frame)
        self.tracker = tracker
        #: The navigation's offset measured at the launch point, taken off every position
        #: and added back to every waypoint (see planning/launch.py).
        self.launch = LaunchOffset(
            self.fast.ll2ned(*params.launch_ll_deg),
            params.nav_uncertainty_m if params.correct_launch_offset else 0.0,
        )
        #: Every list goes through the guard: no waypoint outside the work area.
        self.guard = Guard(
            Shifted(commander, self.launch, self.fast),
            params.area,
            lambda text: log(self.t_s, text),
            state=self._vehicle_state,
            model=self.model,
            nav_m=HOLD_INSIDE_NAV_FRACTION * params.nav_uncertainty_m,
            unknown_current_mps=self._unknown_current_mps,
        )
        self.commander: Commander = self.guard
        #: The commander's step when nothing can be due (see :meth:`quiet_tick`), or None.
        self._idle_step = self.guard.idle_stepper()
        self._log = log
        self.silence_s = silence_s
        self.maps = Maps(params.area, params.radius_m)
        self.phase = "explore"
        self.t_s = 0.0
        self.nav: NavStatus | None = None
        #: Where the vehicle is (Local m): the reported position, its noise filtered.
        self.pos_local = (0.0, 0.0)
        self.position_filter = PositionFilter()
        #: The water's velocity, estimated from the track (Zeno's mission manager only: an
        #: autopilot holds its line against the current itself).
        self.current = CurrentEstimate(params.speed_mps)
        #: Exploring at the contour speed (readings rising, see WARY_LEAD_S).
        self.wary = False
        self._wary_t = 0.0
        #: The 1 s mean of the readings at its highest since it passed LOOK_FRACTION of
        #: sogliaAvvicinamento: (percent, Local a, b m where, heading rad of the track).
        self._look_peak: tuple[float, float, float, float] | None = None
        #: Where the vehicle has looked beside its line (Local m).
        self._looked: list[tuple[float, float]] = []
        #: The look being flown: its detour (Local m) and the exploration waypoint the
        #: vehicle was flying to when it left the line. Off the line, the nearest leg may
        #: be the next line's, far ahead in the list: while within 2 r of the detour, the
        #: vehicle is still flying to that waypoint.
        self._look_resume: tuple[LineString, int] | None = None
        #: The exploration list last uploaded, and where the vehicle was then (Local m).
        self._sent: tuple[Waypoint, ...] = ()
        self._sent_from = (0.0, 0.0)
        #: No current samples before this time (s): the vehicle is changing speed.
        self._settled_t = 0.0
        #: The current (m/s) the exploration's legs were last cut for (see densify).
        self._legs_cut_for_mps = 0.0
        #: Where the exploration's stretch cut for a current not yet known ends (Local m).
        self._unknown_cut_end: tuple[float, float] | None = None
        self._course_rad: float | None = None
        self.last_nav_t: float | None = None
        #: Whether the vehicle has ever reported a speed (some report none: 0 always).
        self.speed_reported = False
        self.silent = False
        self.exploration: tuple[Waypoint, ...] = ()
        #: The exploration waypoint to resume from (see remaining_exploration).
        self.explore_k = 0
        self.outcome = Outcome()
        self.flying: Fly | None = None
        #: While exploring, the map is inspected at this period (s), as the report's
        #: planner did on each map message, not on every reading.
        self.inspect_period_s = 0.5
        self.next_inspection_t = 0.0
        self.known_patches: BaseGeometry = Polygon()
        #: Their bounding box (Local m: a min, b min, a max, b max), None while there are none.
        self.known_bounds: tuple[float, float, float, float] | None = None
        #: A fixed mission to fly instead of exploring (``simulate --mission``): no detection.
        self.replay = tuple(replay) if replay else None
        #: Every patch gone round, as routes keep clear of it (Local m).
        self.patches: BaseGeometry = Polygon()
        #: Every patch gone round, as estimated from its readings: the run's deliverable.
        self.patch_estimates: list[PatchEstimate] = []
        #: The patch being gone round is one gone round before, moved (or larger).
        self._going_round_again = False
        #: (t s, a m, b m, c percent) of the readings going round the patch being tracked.
        self.patch_readings: list[tuple[float, float, float, float]] = []
        #: The last readings: (t s, c percent, a m, b m), newest last.
        self.recent: deque[tuple[float, float, float, float]] = deque(maxlen=RECENT_KEPT)
        #: Readings still to come before :attr:`recent` holds none that came out of time
        #: order (0: its times never go down, see :meth:`recent_since`).
        self._recent_unordered = 0
        #: (t s, a m, b m) of the last navigation fixes, to place lagged readings.
        self._track: deque[tuple[float, float, float]] = deque(
            maxlen=int(20 * (params.sensor_lag_s + 2.0))
        )
        self.swept = False
        self.revisits = 0
        #: The hull of the track round the last patch (Local m), see estimate_patch.
        self._gone_round: BaseGeometry = Polygon()
        #: The last arc flown round a patch: Local a, b (m) and the reading (percent).
        self._arc_track: FloatArray = np.empty((0, 3))
        #: Variance of the readings' noise (percent^2), estimated as they come.
        self.noise_var = (100.0 * params.std_perc) ** 2
        #: False while a link catches up on messages older than the newest it holds: the
        #: maps and records take them in, but decisions wait for the newest position.
        self.deciding = True
        #: Ticks taken the quiet way (see :meth:`quiet_tick`).
        self.quiet_ticks = 0

    # --- helpers for trackers --------------------------------------------------------
    @property
    def noise_pct(self) -> float:
        """The readings' noise (standard deviation, percent of full scale), as measured."""
        return math.sqrt(self.noise_var)

    def event(self, text: str) -> None:
        """Log an event at the current time."""
        self._log(self.t_s, text)

    @property
    def nav_residual_m(self) -> float:
        """How wrong (m) the position may still be: ``nav_uncertainty_m`` less the offset
        measured at the launch (see planning/launch.py)."""
        return max(0.0, self.params.nav_uncertainty_m - self.launch.m)

    @property
    def speed_mps(self) -> float:
        """The vehicle's speed over ground (m/s): as it reports it, or from the filtered track
        for a vehicle that reports none."""
        if self.nav is not None and self.speed_reported:
            return self.nav.speed_mps
        return math.hypot(*self.position_filter.velocity_ne_mps)

    @property
    def yaw_local_rad(self) -> float:
        """The direction the vehicle moves in, in the Local frame (rad from the a axis
        towards b): its course over ground when it is known and the vehicle is moving
        (above 0.1 m/s), else the last such course, else its yaw."""
        if self._course_rad is not None:
            return self._course_rad - self.area.frame.alpha_rad
        yaw = self.nav.yaw_rad if self.nav else 0.0
        return yaw - self.area.frame.alpha_rad

    def waypoints(
        self,
        points_local_m: Sequence[tuple[float, float]] | FloatArray,
        speed_mps: float | None = None,
    ) -> tuple[Waypoint, ...]:
        """Local points (m) -> waypoints at ``speed_mps`` (m/s; default the parameter
        file's speed), with its depth and mode."""
        p = self.params
        speed = p.speed_mps if speed_mps is None else speed_mps
        pts = np.asarray(points_local_m, dtype=float).reshape(-1, 2).tolist()
        known = self._ll_of
        keys = [(q[0], q[1]) for q in pts]
        # The exploration's points are sent again at every restart: remembered.
        remember_converted(known, keys, self.area.frame.local2geodetic, LL_OF_KEPT)
        out = []
        for i, k in enumerate(keys):
            la, lo = known[k]
            out.append(Waypoint(la, lo, p.depth_m, speed, p.control_mode, p.altitude_m, f"P{i}"))
        return tuple(out)

    def _vehicle_state(
        self,
    ) -> tuple[tuple[float, float], float, float, tuple[float, float]] | None:
        """Where the vehicle is (Local m), its heading (rad, Local), speed (m/s) and the
        current (Local m/s, once estimated well enough to matter), for the guard's model;
        None before the first navigation status."""
        if self.nav is None:
            return None
        current = self.current_local_mps() if self.leg_step_m() else (0.0, 0.0)
        return self.pos_local, self.yaw_local_rad, max(0.0, self.nav.speed_mps), current

    def _unknown_current_mps(self) -> float:
        """The strongest current (m/s, ``max_current``) for the guard to allow for while the
        current is not measured: 0 once it is, or for a vehicle whose autopilot holds its
        line against it (see :attr:`current`)."""
        if (
            self.params.waypoint_stop
            or self.nav is None
            or self.nav.state not in ZENO_STATES
            or self.current.trust_s >= CURRENT_TRUST_S
        ):
            return 0.0
        return self.params.max_current_mps

    def current_local_mps(self) -> tuple[float, float]:
        """The estimated current in Local axes (m/s)."""
        cn, ce = self.current.ne_mps
        a0, b0 = self.fast.ned2local(0.0, 0.0)
        a1, b1 = self.fast.ned2local(cn, ce)
        return a1 - a0, b1 - b0

    def leg_step_m(self) -> float | None:
        """How long (m) legs may be against the estimated current, None while it is too weak
        (or not yet known) to matter, or for a vehicle that holds its track over ground
        (``waypoint_stop``: an autopilot's AUTO, where every cut would be a stop)."""
        if self.params.waypoint_stop or self.current.trust_s < CURRENT_TRUST_S:
            return None
        k = math.hypot(*self.current.ne_mps) / self.params.speed_mps
        if k < CURRENT_RATIO:
            return None
        return max(MIN_LEG_M, CURVE_DEVIATION_M / (CURVE_FACTOR * k))

    def _cut_while_current_unknown(
        self, points_local_m: Sequence[tuple[float, float]]
    ) -> list[tuple[float, float]]:
        """On Zeno's mission manager, for a vehicle that does not stop at waypoints, the
        first stretch of the exploration (what is flown before the current can be
        estimated) with its legs cut as for a current of
        UNKNOWN_CURRENT_RATIO x the speed: a lawnmower's first line runs along the border,
        and a current across it would set the vehicle out before it is measured."""
        pts = [(float(p[0]), float(p[1])) for p in points_local_m]
        if self.nav is None or self.nav.state not in ZENO_STATES or self.params.waypoint_stop:
            return pts
        step = max(MIN_LEG_M, CURVE_DEVIATION_M / (CURVE_FACTOR * UNKNOWN_CURRENT_RATIO))
        reach = UNKNOWN_STRETCH_TRUSTS * CURRENT_TRUST_S * self.params.speed_mps
        reach -= math.dist(self.pos_local, pts[0]) if pts else 0.0
        # Where the cut stretch ends: the end of the last leg that starts within reach.
        flown, self._unknown_cut_end = 0.0, None
        for a, b in itertools.pairwise(pts):
            if flown >= reach:
                self._unknown_cut_end = a
                break
            flown += math.dist(a, b)
        return _cut_legs(pts, step, reach)

    def _recut_while_current_unknown(self) -> None:
        """Exploring, at the end of the stretch cut for an unknown current with the current
        not yet trusted: the rest of the exploration re-sent with its next stretch cut."""
        end = self._unknown_cut_end
        if (
            end is None
            or self.phase != "explore"
            or not self.patches.is_empty
            or self.replay
            or self.commander.busy
            or math.dist(end, self.pos_local) > MIN_LEG_M
        ):
            return
        self._unknown_cut_end = None
        rest = self.remaining_exploration()
        if not rest:
            return
        pts = [self.pos_local, *(tuple(self.area.to_local(w.ll)) for w in rest)]
        cut = self._cut_while_current_unknown(pts)[1:]
        self.event("current not known yet: the next stretch of the exploration cut as well")
        self._send_exploration(self.waypoints(cut, self.exploring_speed_mps()))

    def densify(self, points_local_m: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
        """The points with legs cut to :meth:`leg_step_m` against the current (as they are
        without one)."""
        pts = [(float(p[0]), float(p[1])) for p in points_local_m]
        step = self.leg_step_m()
        return pts if step is None else _cut_legs(pts, step)

    def _check_current(self) -> None:
        """Exploring, re-send the rest of the exploration with legs cut for the current when
        it first matters, or has grown by half since the legs were last cut."""
        if self.current.trust_s < CURRENT_TRUST_S:  # leg_step_m() is None: cheapest first
            if self._unknown_cut_end is not None:
                self._recut_while_current_unknown()
            return
        if self._current_settled():
            return
        speed = math.hypot(*self.current.ne_mps)
        self._legs_cut_for_mps = speed
        cn, ce = self.current.ne_mps
        towards = math.degrees(math.atan2(ce, cn)) % 360
        self.event(
            f"current estimated {speed:.2f} m/s towards {towards:.0f} deg: exploration legs "
            f"re-sent with a waypoint every {self.leg_step_m():.1f} m"
        )
        self.resume_exploration()

    def _current_settled(self) -> bool:
        """True when :meth:`_check_current` has nothing to do: the current not yet trusted
        (and no stretch cut for it to re-cut), or not exploring on a list, or the legs
        already cut for it (or it too weak to cut them for)."""
        if self.current.trust_s < CURRENT_TRUST_S:
            return self._unknown_cut_end is None
        if self.phase != "explore" or self.replay or not self.exploration or self.commander.busy:
            return True
        speed = math.hypot(*self.current.ne_mps)
        return self.leg_step_m() is None or speed < 1.5 * self._legs_cut_for_mps

    def recent_since(self, t0_s: float) -> list[tuple[float, float, float, float]]:
        """The readings of :attr:`recent` taken at or after ``t0_s`` (s), oldest first:
        ``[r for r in self.recent if r[0] >= t0_s]``, found from the newest back while their
        times never go down (asked several times a second, for a second or two of 8)."""
        recent = self.recent
        if self._recent_unordered:
            return [r for r in recent if r[0] >= t0_s]
        n = len(recent)
        k = n
        while k > 0 and recent[k - 1][0] >= t0_s:
            k -= 1
        return [recent[i] for i in range(k, n)]

    def _mean_reading(self, window_s: float) -> float | None:
        """Mean of the readings (percent) of the last ``window_s`` seconds, None if none."""
        recent = [r[1] for r in self.recent_since(self.t_s - window_s)]
        return sum(recent) / len(recent) if recent else None

    def _rising_to(self) -> float | None:
        """The reading (percent) the vehicle would meet if it went on braking to the
        contour speed: the last WARY_FIT_S seconds' linear trend carried over the braking
        time plus WARY_LEAD_S, less two standard deviations of that prediction (the
        readings' noise); None with too few readings."""
        recent = [(r[0], r[1]) for r in self.recent_since(self.t_s - WARY_FIT_S)]
        if len(recent) < 5:
            return None
        t, c = np.asarray(recent).T
        t = t - t[-1]
        slope, now = np.polyfit(t, c, 1)
        ahead = (
            self.params.speed_mps - self.params.contour_speed_mps
        ) / self.params.accel_mps2 + WARY_LEAD_S
        sd = math.sqrt(self.noise_var / len(t) * (1.0 + ahead * ahead / max(t.var(), 1e-6)))
        return float(now + max(0.0, slope) * ahead - 2.0 * sd)

    def _braking_m(self) -> float:
        """How far (m) the vehicle goes braking from its cruise to the contour speed."""
        v0, v1 = self.params.speed_mps, self.params.contour_speed_mps
        return max(0.0, v0 * v0 - v1 * v1) / (2.0 * self.params.accel_mps2)

    def _rising_from_background(self) -> bool:
        """Whether the last WARY_FIT_S of readings stand above those before them (of the
        last 80 kept: 8 s at 10 Hz) by WARY_RISE_SIGMAS standard errors and
        WARY_RISE_MIN_PCT, for a vehicle that brakes over more than WARY_RISE_BRAKING_M;
        the spread is the earlier readings' own (clipped at 0 %, they are not Gaussian)."""
        if self._braking_m() <= WARY_RISE_BRAKING_M:
            return False
        now = [r[1] for r in self.recent_since(self.t_s - WARY_FIT_S)]
        before = [r[1] for r in self.recent if r[0] < self.t_s - 1.5 * WARY_FIT_S]
        if len(now) < 5 or len(before) < 10:
            return False
        sd = float(np.std(before))
        rise = sum(now) / len(now) - sum(before) / len(before)
        return rise >= max(
            WARY_RISE_MIN_PCT, WARY_RISE_SIGMAS * sd * math.sqrt(1 / len(now) + 1 / len(before))
        )

    def _check_wary(self) -> None:
        """Exploring, slow down to the contour speed where the readings are rising towards
        sogliaAvvicinamento, and speed up again where they have fallen (see WARY_LEAD_S);
        no-op for a vehicle that goes round patches at its cruise speed."""
        slow = self.params.contour_speed_mps
        if slow >= self.params.speed_mps or self.replay:
            return
        level = 100.0 * self.params.soglia_avvicinamento
        if not self.wary:
            ahead = self._rising_to()
            if (ahead is None or ahead < level) and not self._rising_from_background():
                return
            self.wary, self._wary_t = True, self.t_s
            self.event(f"readings rising ({self.recent[-1][1]:.0f} %): exploring at {slow:g} m/s")
        else:
            lately = self._mean_reading(WARY_CLEAR_S)
            if (
                self.t_s - self._wary_t < WARY_CLEAR_S
                or lately is None
                or lately >= WARY_CLEAR_FRACTION * level
            ):
                return
            self.wary = False
            self.event(f"readings low again: exploring at {self.params.speed_mps:g} m/s")
        self._settled_t = self.t_s + (
            (self.params.speed_mps - slow) / self.params.accel_mps2 + WARY_LEAD_S
        )
        self._respeed()

    def _send_exploration(self, waypoints: tuple[Waypoint, ...]) -> None:
        """Upload an exploration list (and remember it, see :meth:`_respeed`), its end flown
        slowly: the vehicle turns there onto whatever comes next (the way home, the sweep of
        what is not yet covered), a turn no corner margin was planned for. At 1.5 m/s the
        way home from the last line's end, 3.6 m from the border, took the bench's basin
        noise5_5 0.98 m out on the turn."""
        waypoints = self.ending_slowly(waypoints)
        self._sent, self._sent_from = waypoints, self.pos_local
        self.commander.replace(waypoints)

    def _respeed(self) -> None:
        """Re-send the exploration list being flown, from the waypoint the vehicle is flying
        to, at :meth:`exploring_speed_mps`."""
        if not self._sent:
            return
        # The leg from where the list was sent counts: on its way to the list's first
        # waypoint (routed round a patch), the vehicle may be nearer a later leg.
        pts = np.array([self._sent_from] + [self.area.to_local(w.ll) for w in self._sent])
        k = max(0, self._leg_ahead(pts, 0) - 1)
        speed = self.exploring_speed_mps() or self.params.speed_mps
        self._send_exploration(
            tuple(dataclasses.replace(w, speed_mps=speed) for w in self._sent[k:])
        )

    def exploring_speed_mps(self) -> float | None:
        """The speed (m/s) exploration legs are flown at: None for the cruise speed."""
        return self.params.contour_speed_mps if self.wary else None

    def set_phase(self, phase: str, note: str = "") -> None:
        """Change phase, logging it."""
        if phase != self.phase:
            # The stretch cut for an unknown current is no longer what is flown: an
            # exploration resumed later is routed round the patches, and re-cut from there
            # only by the current once estimated.
            self._unknown_cut_end = None
            if self.phase == "explore" and self.exploration:
                self.explore_k = self._exploration_ahead()
            self.event(f"phase {self.phase} -> {phase}" + (f": {note}" if note else ""))
            self.phase = phase

    def fly(self, leg: Fly) -> None:
        """Replace the mission with the leg's points and enter its phase."""
        if leg.phase in ("circumnavigate",) and self.outcome.circumnavigation_start_t_s is None:
            self.outcome.circumnavigation_start_t_s = self.t_s
        self.set_phase(leg.phase, leg.note)
        self.flying = leg
        self.commander.replace(
            self.waypoints(leg.points_local_m, leg.speed_mps), steer=leg.phase in STEERED
        )

    # --- inputs ------------------------------------------------------------------------
    def on_nav(self, nav: NavStatus) -> None:
        """A navigation status arrived."""
        self.t_s = max(self.t_s, nav.t_s)
        if self.silent:
            self.event(
                f"navigation restored after {nav.t_s - (self.last_nav_t or 0.0):.1f} s: resuming"
            )
            self.silent = False
        self.nav = nav
        n, e = nav.ned_m if nav.ned_m is not None else self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
        if self.launch.measuring:
            note = self.launch.add_fix(nav.t_s, n, e)
            if note:
                self.event(note)
                self.guard.nav_m = HOLD_INSIDE_NAV_FRACTION * self.nav_residual_m
                self.position_filter = PositionFilter()
        n, e = self.launch.correct(n, e)
        # White noise on the fixes is filtered out (a bias only at a launch, see above).
        n, e = self.position_filter.update(nav.t_s, n, e)
        self.pos_local = self.fast.ned2local(n, e)
        if (
            nav.state in ZENO_STATES
            and self.phase in ("explore", "return")
            and not self.wary
            and nav.t_s >= self._settled_t
        ):
            # Long legs only: round a patch the vehicle stops and starts too often to say.
            self.current.update(
                nav.t_s,
                self.position_filter.velocity_ne_mps,
                nav.yaw_rad,
                thrust=nav.state == "RUNNING",
            )
        if self.params.sensor_lag_s > 0:
            self._track.append((nav.t_s, *self.pos_local))
        if nav.speed_mps > 0:
            self.speed_reported = True
        if nav.course_rad is not None and nav.speed_mps > 0.1:
            self._course_rad = nav.course_rad
        self.last_nav_t = nav.t_s

    def sensed_at(self, t_s: float) -> tuple[float, float]:
        """Where (Local m) the water of a reading taken at ``t_s`` was: ``sensor_lag_s``
        earlier along the reported track (interpolated), the last position without a lag."""
        lag = self.params.sensor_lag_s
        if lag <= 0 or not self._track:
            return self.pos_local
        when = t_s - lag
        track = self._track
        if when <= track[0][0]:
            return track[0][1], track[0][2]
        for k in range(len(track) - 1, 0, -1):
            t0, a0, b0 = track[k - 1]
            t1, a1, b1 = track[k]
            if t0 <= when <= t1:
                u = (when - t0) / (t1 - t0) if t1 > t0 else 1.0
                return a0 + u * (a1 - a0), b0 + u * (b1 - b0)
        return self.pos_local

    def on_reading(self, t_s: float, c_pct: float) -> None:
        """A sensor reading (percent) taken at the last reported position."""
        self.t_s = max(self.t_s, t_s)
        if self.nav is None:
            return
        a, b = self.sensed_at(t_s)
        self.maps.update(a, b, c_pct)
        if self.recent:
            # The readings' noise, from consecutive differences (the field barely changes
            # in a tenth of a second): an exponential mean of their half-square.
            d = c_pct - self.recent[-1][1]
            self.noise_var = 0.995 * self.noise_var + 0.005 * min(0.5 * d * d, 400.0)
        if self._recent_unordered:
            self._recent_unordered -= 1
        if self.recent and t_s < self.recent[-1][0]:
            self._recent_unordered = RECENT_KEPT  # until that pair has left the deque
        self.recent.append((t_s, c_pct, a, b))
        if self.phase in ("circumnavigate", "reverse"):
            # Where the vehicle is: the estimate undoes the sensor's lag itself.
            self.patch_readings.append((t_s, *self.pos_local, c_pct))
        if not self.deciding:
            return
        if (
            self.phase == "explore"
            and self.t_s >= self.next_inspection_t  # the cheapest test that is mostly false
            and not self.silent
            and not self.commander.busy
            and self.exploration
            and not self.replay
        ):
            self.next_inspection_t = self.t_s + self.inspect_period_s
            self._check_wary()
            moved = False
            if self.in_known_patch():
                moved = self.known_patch_moved()
                if not moved:
                    return
            leg = self.tracker.detect(self)
            if leg is not None:
                self.wary = False
                self._look_peak = None
                self._going_round_again = moved
                if moved:
                    self.revisits += 1
                    self.event("a patch gone round has moved (or was larger): going round again")
                self.outcome.patch_found = True
                if self.outcome.detection_t_s is None:
                    self.outcome.detection_t_s = self.t_s
                self.event("patch detected")
                self.fly(leg)
            elif self.tracker.look_beside:
                self._check_look()
        elif (
            self.phase in ("approach", "circumnavigate", "reverse")
            and not self.silent
            and not self.commander.busy
        ):
            step = self.tracker.update(self)
            if step is not None:
                self._apply(step)

    def _check_look(self) -> None:
        """Exploring, at a map inspection: follow the readings' 1 s mean past LOOK_FRACTION
        of sogliaAvvicinamento, and when it falls back under it, look beside the line
        where it peaked (:meth:`_look`)."""
        if (
            self._look_resume is not None
            and self._look_resume[0].distance(Point(self.pos_local)) > 2.0 * self.params.radius_m
        ):
            self._look_resume = None  # the look flown: back on the line, and on along it
        window = self.recent_since(self.t_s - 1.0)
        if len(window) < 5:
            return
        mean = sum(r[1] for r in window) / len(window)
        if mean >= LOOK_FRACTION * 100.0 * self.params.soglia_avvicinamento:
            if self._look_peak is None or mean > self._look_peak[0]:
                a = sum(r[2] for r in window) / len(window)
                b = sum(r[3] for r in window) / len(window)
                heading = math.atan2(window[-1][3] - window[0][3], window[-1][2] - window[0][2])
                self._look_peak = (mean, a, b, heading)
            return
        peak, self._look_peak = self._look_peak, None
        if peak is not None:
            self._look(*peak)

    def _look(self, c_pct: float, a_m: float, b_m: float, heading_rad: float) -> None:
        """Go back to Local (a, b) m, where the readings peaked at ``c_pct`` on a track
        along ``heading_rad``, look 2 r to each side of it the map has not covered and
        that is inside the area, and go on with the exploration. Not where it has looked
        already, nor beside a patch gone round (its own fringe)."""
        here = (a_m, b_m)
        side_m = 2.0 * self.params.radius_m
        if any(math.dist(here, p) < 2.0 * side_m for p in self._looked):
            return
        if not self.patches.is_empty and self.patches.distance(Point(here)) < 2.0 * side_m:
            return
        self._looked.append(here)
        free = self.area.inner(self.keep_m)
        covered = self.maps.covered
        ca, cb = self.maps.cell_a, self.maps.cell_b
        sides: list[tuple[float, float]] = []
        for sign in (1.0, -1.0):
            p = (
                a_m - sign * side_m * math.sin(heading_rad),
                b_m + sign * side_m * math.cos(heading_rad),
            )
            i, j = int(p[0] // ca), int(p[1] // cb)
            seen = 0 <= i < covered.shape[0] and 0 <= j < covered.shape[1] and covered[i, j]
            if not seen and free.covers(Point(p)):
                sides.append(p)
        if not sides:
            return
        rest = [tuple(self.area.to_local(w.ll)) for w in self.remaining_exploration()]
        detour: list[tuple[float, float]] = []
        for p in sides:
            detour += [p, here]
        self._look_resume = (LineString([self.pos_local, *detour]), self.explore_k)
        self.event(
            f"readings up to {c_pct:.0f} % beside the line: looking {side_m:g} m to "
            + ("either side" if len(sides) == 2 else "the side not yet covered")
        )
        self.explore_through(detour + rest)

    def tick(self, t_s: float) -> None:
        """Advance the planner's own logic at time ``t_s`` (s)."""
        self.t_s = max(self.t_s, t_s)
        if (
            self.last_nav_t is not None
            and not self.silent
            and t_s - self.last_nav_t > self.silence_s
        ):
            self.silent = True
            self.event(f"link silence: no navigation for {self.silence_s:g} s, holding the plan")
        if self.silent or self.nav is None or self.phase == "done" or not self.deciding:
            return
        if self.launch.measuring:
            return  # standing at the launch: nothing is sent until the offset is measured
        if not self.exploration and self.replay:
            self.exploration = self.replay
            self.commander.replace(self.exploration)
            self.event(f"replaying a plan of {len(self.replay)} waypoints")
        if not self.exploration:
            self._start_exploration()
        self._check_budget()
        self._check_current()
        self.commander.step(t_s)
        if self.commander.stalled:
            self._resync()
            return
        if not self.commander.completed:
            return
        self._mission_completed()

    def quiet_tick(self, t_s: float) -> bool:
        """:meth:`tick` at ``t_s`` (s) when it can only let time pass: on the list the
        vehicle is flying, nothing due (the time budget far, the legs cut for the current
        as they are, no answer from the vehicle to take in). True if it was so;
        False, with nothing changed but the clock, when :meth:`tick` must run instead.

        The simulation's loop takes this way first (see ``simulate(stepping=...)``): a
        tick costs what its checks cost, on every step of a mission."""
        self.t_s = max(self.t_s, t_s)
        if (
            self.phase == "done"
            or self.silent
            or self.nav is None
            or not self.deciding
            or self.launch.measuring
            or not self.exploration
            or (self.last_nav_t is not None and t_s - self.last_nav_t > self.silence_s)
        ):
            return False
        idle = self._idle_step
        if idle is not None and self._budget_far() and self._current_settled() and idle(t_s):
            self.quiet_ticks += 1
            return True
        return False

    def _start_exploration(self) -> None:
        """Build the tracker's exploration pattern from where the vehicle is, kept inside
        at its speed (see :meth:`_kept_inside`), and upload it."""
        kind = self.tracker.exploration
        if kind not in EXPLORATIONS:
            raise ValueError(f"unknown exploration {kind!r}; choose from {', '.join(EXPLORATIONS)}")
        start = self.fast.ned2ll(*self.fast.local2ned(*self.pos_local))
        # A tracker that keeps off the border keeps the border clearance too.
        inset = self.tracker.exploration_inset_m
        if inset > 0:
            inset = max(inset, self.params.clearance_m)
        if kind == "transects":
            here = np.array(self.pos_local)
            home = np.array(self._recovery_local)
            sides = side_headings_rad(self.params)

            def pattern(extra_m: float) -> list[tuple[float, float]]:
                region = self.area.inner(inset + extra_m)
                if region.is_empty:
                    return []
                pts = shortest_sweep(
                    region,
                    here,
                    home,
                    2 * self.params.radius_m,
                    sides,
                    cover=(self.area, self.params.radius_m, EXPLORE_COVERAGE),
                    interleave_within=INTERLEAVE_WITHIN,
                    coarse_k=COARSE_K,
                )
                return [(float(p[0]), float(p[1])) for p in pts]

            pts = self._kept_inside(pattern)
            if pts:
                self.exploration = self.waypoints(self._cut_while_current_unknown(pts))
                self.event(
                    f"exploration: {len(pts) // 2} transects {2 * self.params.radius_m:g} m apart"
                )
                self._send_exploration(self.exploration)
                return
            self.event("no transect fits inside the area kept clear of its border: clessidra-rombo")
        if inset > 0:

            def pattern(extra_m: float) -> list[tuple[float, float]]:
                plan = clessidra_rombo(self.params, start, inset_m=inset + extra_m)
                local = [self.area.to_local(w.ll) for w in plan.waypoints]
                return [(float(p[0]), float(p[1])) for p in local]

            self.exploration = self.waypoints(self._kept_inside(pattern))
            self.event(f"exploration: clessidra-rombo from {self.exploration[0].name}")
        else:  # the report's own pattern, on the vertices, as it is
            self.exploration = clessidra_rombo(self.params, start, inset_m=inset).waypoints
            self.event(f"exploration: clessidra-rombo from {self.exploration[0].name}")
        self._send_exploration(self.exploration)

    def set_budget(self, limit_s: float, label: str) -> None:
        """A run's own time limit (s): the budget becomes the tighter of it and the
        parameter file's ``max_mission_s``."""
        if self.budget_s is None or limit_s < self.budget_s:
            self.budget_s = limit_s
            self.budget_label = label

    def unexplored_fraction(self) -> float:
        """Fraction (0..1) of the work area's cells that no reading has covered yet."""
        inside = self.maps.inside
        total = int(inside.sum())
        return float((~self.maps.covered & inside).sum() / total) if total else 0.0

    def _check_budget(self) -> None:
        """Head home when the time left is what the way home takes (see RETURN_DETOUR)."""
        if self._budget_far():
            return
        assert self.budget_s is not None  # a budget that is not far is one that is set
        homeward = self._homeward_mps()
        home_s = self._crude_home_s(homeward)
        # Near the budget the way home is routed (round the patches, along the clearance),
        # every RETURN_ROUTE_EVERY_S: round a patch spanning the bench's thin reach it was
        # 4 x the straight line (nav_1 at 0.3 m/s), and the vehicle was still on its way
        # at --max-time.
        if self.t_s >= self._route_due_t:
            self._route_due_t = self.t_s + RETURN_ROUTE_EVERY_S
            way = np.asarray([self.pos_local, *self.home_points(quiet=True)], dtype=float)
            length = float(np.hypot(*np.diff(way, axis=0).T).sum())
            self._routed_home_s = length / homeward + RETURN_RESERVE_S + RETURN_ROUTE_EVERY_S
        home_s = max(home_s, self._routed_home_s)
        if self.t_s + home_s < self.budget_s:
            return
        self.cut_short = (
            f"time budget ({self.budget_label}): headed home at {self.t_s:.0f} s, about "
            f"{home_s:.0f} s from the recovery point, {100 * self.unexplored_fraction():.0f} % "
            f"of the area unexplored, in phase {self.phase}"
        )
        self.event(self.cut_short)
        self.outcome.notes.append(self.cut_short)
        self.go_home()

    def _crude_home_s(self, homeward_mps: float) -> float:
        """The way home (s) reckoned as RETURN_DETOUR x the straight line at ``homeward_mps``."""
        return (
            RETURN_DETOUR * math.dist(self.pos_local, self._recovery_local) / homeward_mps
            + RETURN_RESERVE_S
        )

    def _budget_far(self) -> bool:
        """True while the time budget cannot matter yet (see :meth:`_check_budget`): no
        budget, already cut short or going home, or more than RETURN_ROUTED_FROM x the crude
        way home left."""
        if self.budget_s is None or self.cut_short is not None or self.phase in ("return", "done"):
            return True
        home_s = self._crude_home_s(self._homeward_mps())
        return self.t_s + RETURN_ROUTED_FROM * home_s < self.budget_s

    def _homeward_mps(self) -> float:
        """The speed over ground (m/s) the way home is reckoned at: the cruise speed less the
        strongest current, ``max_current`` or the one measured (the way home may run
        straight into it), never under RETURN_SLOWEST_FRACTION of the cruise speed. A
        0.3 m/s vehicle in a 0.11 m/s current reckoned its way home at 0.3 m/s and was
        still 9 m from it at ``--max-time`` (the bench's reach current_3 at 0.3 m/s)."""
        speed = self.params.speed_mps
        measured = (
            math.hypot(*self.current.ne_mps) if self.current.trust_s >= CURRENT_TRUST_S else 0.0
        )
        against = max(self.params.max_current_mps, measured)
        return max(RETURN_SLOWEST_FRACTION * speed, speed - against)

    def _resync(self) -> None:
        """The vehicle stopped flying the list by itself: fly on from where it is."""
        self.event(
            f"the vehicle stopped flying the list ({self.commander.state_name()}): re-planning from where it is"
        )
        if self.phase == "explore":
            self.resume_exploration()
        elif self.phase == "return":
            self.go_home()
        elif self.phase in STEERED:
            self._apply(self.tracker.next(self))

    def time_up(self, why: str) -> None:
        """The run's time is over: send the vehicle home now (unless it is on its way or
        there), and log why."""
        self.event(f"time limit: {why}")
        self.outcome.notes.append(f"time limit: {why}")
        if self.phase in STEERED:
            self.estimate_patch(completed=False)
        if self.phase not in ("return", "done"):
            self.go_home()

    def _mission_completed(self) -> None:
        if self.phase == "explore" and self.replay:
            self.outcome.finished = True
            self.set_phase("done", "plan replayed")
        elif self.phase == "explore":
            if self.tracker.sweep_unvisited and not self.swept:
                self.swept = True
                sweep = self._kept_inside(self.unvisited_sweep)
                if sweep:
                    self.event(f"exploring the part not yet covered: {len(sweep) // 2} transects")
                    self.exploration = self.waypoints(sweep)
                    self.explore_k = 0
                    self.explore_through(sweep)
                    return
            if not self.outcome.patch_found:
                self.event("no patch found")
                self.outcome.notes.append("no patch found")
            self.go_home()
        elif self.phase == "return":
            self.outcome.finished = True
            self.set_phase("done", "at the recovery point")
        elif self.phase in ("approach", "circumnavigate", "reverse"):
            self._apply(self.tracker.next(self))

    def _apply(self, step: Step) -> None:
        if isinstance(step, Fly):
            self.fly(step)
        elif isinstance(step, Finished):
            if self.outcome.circumnavigation_end_t_s is None or self.outcome.patches_done == 0:
                self.outcome.circumnavigation_end_t_s = self.t_s
            self.outcome.circumnavigation_completed = (
                self.outcome.circumnavigation_completed or step.completed
            )
            self.outcome.patches_done += 1
            if step.note:
                self.outcome.notes.append(step.note)
            self.event(
                "circumnavigation "
                + ("completed" if step.completed else "ended")
                + (f": {step.note}" if step.note else "")
            )
            self.estimate_patch(step.completed, step.arc)
            self.remember_patch()
            if self.tracker.resume_after and self.remaining_exploration():
                self.event("resuming exploration for further patches")
                self.resume_exploration()
            else:
                self.go_home()
        else:
            self.event(f"patch lost: {step.note}; resuming exploration")
            self.patch_readings.clear()
            self.resume_exploration()

    def _exploration_ahead(self) -> int:
        """Index of the exploration waypoint the vehicle is flying to (see :meth:`_leg_ahead`).
        Taken when exploration is left, on the leg itself: after going round a patch, the
        vehicle may be as near a leg already flown as the one it left."""
        if self._look_resume is not None:
            detour, k = self._look_resume
            self._look_resume = None
            if detour.distance(Point(self.pos_local)) <= 2.0 * self.params.radius_m:
                return k
        return self._leg_ahead(
            np.array([self.area.to_local(w.ll) for w in self.exploration]), self.explore_k
        )

    def _leg_ahead(self, pts: FloatArray, k: int) -> int:
        """Index in ``pts`` (Local m) of the waypoint the vehicle is flying to, having been
        flying to the ``k``-th: the end of the leg nearest it, among the legs not already
        left behind (the start of the first if it is before it)."""
        first = max(0, k - 1)
        if len(pts) - first < 2:
            return len(pts) - 1
        here = np.array(self.pos_local)
        a, d = pts[first:-1], np.diff(pts[first:], axis=0)
        u = np.clip(((here - a) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-12), 0, 1)
        leg = int(np.argmin(np.hypot(*(a + u[:, None] * d - here).T)))
        return first + (leg if leg == 0 and u[0] == 0.0 else leg + 1)

    def remaining_exploration(self) -> tuple[Waypoint, ...]:
        """The exploration waypoints still to fly, from the one the vehicle was flying to
        when it left the exploration (empty if at the end)."""
        if not self.exploration:
            return ()
        if self.phase == "explore":
            self.explore_k = self._exploration_ahead()
        rest = self.exploration[self.explore_k :]
        last = self.area.to_local(self.exploration[-1].ll)
        if len(rest) == 1 and math.dist(tuple(last), self.pos_local) < 2.0:
            return ()
        return rest

    def resume_exploration(self) -> None:
        """Upload the exploration again from its waypoint nearest the vehicle, routed round
        the patches already gone round."""
        # From the waypoint it was flying to when it left the exploration: taken before the
        # phase changes back, or it would be taken again from where the vehicle is now.
        rest = self.remaining_exploration() or self.exploration[-1:]
        self.set_phase("explore")
        self.flying = None
        self.explore_through([tuple(self.area.to_local(w.ll)) for w in rest])

    def explore_through(
        self, points_local_m: Sequence[tuple[float, float]] | Sequence[FloatArray]
    ) -> None:
        """Fly these exploration points, each leg routed so that it keeps RETURN_MARGIN_M from
        every patch already gone round; points that cannot be reached that way are skipped
        (e.g. behind a patch that touches the border). Goes home if none is left."""
        if self.patches.is_empty:
            pts = [(float(p[0]), float(p[1])) for p in points_local_m]
            if not self.area.inner(self.keep_m - KEEP_INSIDE_TOLERANCE_M).covers(
                Point(self.pos_local)
            ):
                # Set out of the margin (by a current not yet measured): back in first, not
                # along a leg that closes on the line only at its far end.
                pts = self._route_start(self.keep_m)[1] + pts
            self._send_exploration(
                self.waypoints(self.densify([self.pos_local, *pts])[1:], self.exploring_speed_mps())
            )
            return
        free = self.area.inner(self.keep_m)
        router = Router(free, self.patches, RETURN_MARGIN_M)
        here, routed = self._route_start(self.keep_m)
        skipped = 0
        # A point in a patch's margin is flown to as near as the margin allows, so that the
        # leg towards it is flown up to the patch rather than dropped.
        outside = free.difference(self.patches.buffer(RETURN_MARGIN_M + 0.1))
        for p in self._hugging(here, points_local_m):
            target = into(free, np.asarray(p, dtype=float))
            leg = router.route(here, target)
            if leg is None and not outside.is_empty:
                target = into(outside, target)
                leg = router.route(here, target)
            if leg is None:
                skipped += 1
                continue
            routed += [(float(q[0]), float(q[1])) for q in leg[1:]]
            here = target
        if skipped:
            self.event(
                f"skipping {skipped} exploration waypoint(s) that cannot be reached without crossing a patch"
            )
        if not routed:
            self.go_home()
            return
        self._send_exploration(
            self.waypoints(self.densify([self.pos_local, *routed])[1:], self.exploring_speed_mps())
        )

    def _hugging(
        self,
        start_local_m: FloatArray,
        points_local_m: Sequence[tuple[float, float]] | Sequence[FloatArray],
    ) -> list[FloatArray]:
        """The points, with the two points where each leg meets the margin routes keep from
        a patch gone round added: routed one by one, the vehicle keeps to the leg up to
        the margin and round it, instead of a route from the leg's far ends that cuts a
        wedge off the ground either side of the patch (left for a sweep later)."""
        zone = self.patches.buffer(RETURN_MARGIN_M + HUG_OFFSET_M)
        out: list[FloatArray] = []
        a = np.asarray(start_local_m, dtype=float)
        for p in points_local_m:
            b = np.asarray(p, dtype=float)
            leg = LineString([a, b])
            crossed = leg.intersection(zone) if leg.length > 0 else Polygon()
            if not crossed.is_empty:
                along = [leg.project(Point(q)) for q in shapely.get_coordinates(crossed)]
                first, last = min(along) - HUG_OFFSET_M, max(along) + HUG_OFFSET_M
                for d in (first, last):
                    if 0.0 < d < leg.length:
                        q = leg.interpolate(d)
                        out.append(np.array([q.x, q.y]))
            out.append(b)
            a = b
        return out

    def _route_start(
        self, clearance_m: float, obstacle: BaseGeometry | None = None
    ) -> tuple[FloatArray, list[tuple[float, float]]]:
        """Where a route inside the area shrunk by ``clearance_m`` begins, and the points to
        fly first: the vehicle's position and none; or, if the vehicle is within the
        clearance (it ended a leg at the border), a point BACK_INSIDE_M inside it, flown
        first (nearer, it would count as reached at once and leave the vehicle heading out).
        That point is the nearest one reached without going deeper into ``obstacle`` (the
        patches gone round by default), if there is one (:meth:`_way_in`), else the way
        the vehicle came (:meth:`_way_back`): a vehicle that ended its arc between a patch
        and the border goes in beside the patch, not across it."""
        pos = np.array(self.pos_local)
        if self.area.inner(clearance_m).covers(Point(pos)):
            return pos, []
        region = self.area.inner(clearance_m + BACK_INSIDE_M)
        start = into(region, pos)
        obstacle = self.patches if obstacle is None else obstacle
        if not obstacle.is_empty and not out_or_outward(obstacle, pos, start):
            way = self._way_in(pos, region, obstacle)
            if way is None:
                way = self._way_back(region)
            if way:
                return way[-1], [(float(p[0]), float(p[1])) for p in way]
        return start, [(float(start[0]), float(start[1]))]

    def _way_in(
        self, pos: FloatArray, region: BaseGeometry, obstacle: BaseGeometry
    ) -> list[FloatArray] | None:
        """``[q]``: the point of ``region``'s edge (Local m) nearest ``pos`` whose straight
        leg from ``pos`` stays in the area and goes no deeper into ``obstacle`` (see
        :func:`~zenomission.route.out_or_outward`), preferring points RETURN_MARGIN_M clear
        of it (a route starts there without stepping out first); None if there is none."""
        edges = [p.exterior for p in getattr(region, "geoms", [region]) if not p.is_empty]
        if not edges:
            return None
        cand = np.concatenate(
            [
                shapely.get_coordinates(
                    shapely.line_interpolate_point(e, np.arange(0.0, e.length, WAY_IN_STEP_M))
                )
                for e in edges
            ]
        )
        if not len(cand):
            return None
        # The area, as far out as the vehicle already is (it may stand on the border).
        inside = self.area.polygon.buffer(self.area.polygon.distance(Point(pos)) + 0.05)
        gap = shapely.distance(shapely.points(cand), obstacle)
        order = np.lexsort((np.hypot(*(cand - pos).T), gap < RETURN_MARGIN_M))
        for k in order[:WAY_IN_TRIES]:
            if gap[k] <= 0.0:
                continue
            b = cand[k]
            if inside.covers(LineString([pos, b])) and out_or_outward(obstacle, pos, b):
                return [np.asarray(b, dtype=float)]
        return None

    def _way_back(self, region: BaseGeometry) -> list[FloatArray] | None:
        """Back along the arc just flown round a patch (Local m, points WAY_BACK_STEP_M
        apart, where its readings were below soglia) to its last point in ``region``: the
        way the vehicle came into a pocket between a patch and the border, which an
        estimate that reaches the border leaves no straight way out of. (The arc, on the
        level, may lie in an estimate grown from the map's cells: a route starts from
        there outwards, see :meth:`Router.route`.) None if the arc has no point in
        ``region``."""
        track = self._arc_track
        if not len(track) or math.dist(track[-1, :2], self.pos_local) > WAY_BACK_FROM_M:
            return None  # no arc, or not one the vehicle has just ended
        clean = track[track[:, 2] < 100.0 * self.params.soglia, :2][::-1]
        way: list[FloatArray] = []
        for q in clean:
            if way and math.dist(q, way[-1]) < WAY_BACK_STEP_M:
                continue
            way.append(q)
            pt = Point(q)
            if region.covers(pt):
                return way
        return None

    @property
    def keep_m(self) -> float:
        """What the planner keeps from the border (m): the clearance, the navigation
        uncertainty, and the margin the vehicle's corners need at its speed."""
        return self.params.clearance_m + self.corner_margin_m

    def _kept_inside(
        self, pattern: Callable[[float], list[tuple[float, float]]]
    ) -> list[tuple[float, float]]:
        """``pattern(extra_m)`` (Local points, m) inset by as much more than the clearance as
        keeps the vehicle inside the area at its speed: the stub's model flies it from here,
        and any excursion outside (a corner taken fast) is added to the inset and tried
        again. The vehicle's envelope, not a rule of thumb, sets the margin."""
        model = self.model
        extra = 0.0
        pts = pattern(extra)
        for _ in range(KEEP_INSIDE_TRIES):
            out, _ = excursion_leg_m(
                self.densify([self.pos_local, *pts])[1:],
                self.pos_local,
                self.yaw_local_rad,
                self.area,
                self.params.speed_mps,
                model,
                current_mps=self.current_local_mps() if self.leg_step_m() else (0.0, 0.0),
                start_speed_mps=self.nav.speed_mps if self.nav is not None else 0.0,
                # The vehicle flies the pattern where it believes it is: its own error
                # must fit inside the area too.
                inset_m=self.params.nav_uncertainty_m,
            )
            if out <= KEEP_INSIDE_TOLERANCE_M:
                break
            extra += out + KEEP_INSIDE_TOLERANCE_M
            pts = pattern(extra)
        self.corner_margin_m = max(self.corner_margin_m, extra)
        if extra > 0:
            self.event(
                f"corners at {self.params.speed_mps:g} m/s: the pattern is inset {extra:.1f} m more "
                "than the clearance to keep the vehicle inside"
            )
        return pts

    def unvisited_sweep(self, extra_m: float = 0.0) -> list[tuple[float, float]]:
        """Transects (spacing 2 r) over the part of the area no reading covered, as Local
        points, kept ``extra_m`` (m) more than the clearance from the border."""
        free = self.area.inner(self.params.clearance_m + extra_m)
        seen = self.maps.covered
        ca, cb = self.maps.cell_a, self.maps.cell_b
        cells = np.argwhere(~seen & self.maps.inside)
        if len(cells) == 0:
            return []
        # Opened by r / 2: strips narrower than r are where two lines 2 r apart each reach
        # just under r (cell centres r + half a cell away), or slivers along the border, not
        # ground a transect would cover better; nor is a piece smaller than 2 r x 2 r.
        opening = 0.5 * self.params.radius_m
        gap = (
            cells_region(cells, ca, cb)
            .buffer(-opening)
            .buffer(opening)
            .intersection(free)
            # Inside a patch gone round, and the margin routes keep from it: known ground.
            .difference(self.patches.buffer(RETURN_MARGIN_M + self.params.radius_m))
        )
        gap = unary_union(
            [g for g in getattr(gap, "geoms", [gap]) if g.area >= 4 * self.params.radius_m**2]
        )
        # A corner or two is not worth the trip there and back.
        if gap.is_empty or gap.area < SWEEP_MIN_FRACTION * self.area.area_m2:
            return []
        v = self.area.vertices_local_m
        e = v[1] - v[0]
        heading = math.atan2(e[1], e[0])
        pts: list[tuple[float, float]] = []
        forward = True
        reach = gap.buffer(self.params.radius_m)
        for seg in sweep_lines(free, heading, 2 * self.params.radius_m):
            line = LineString(seg)
            piece = line.intersection(reach)
            if piece.is_empty or piece.length < 2.0:
                continue
            # From the first piece of the line to its last: what lies between is flown anyway.
            along = [line.project(Point(q)) for q in shapely.get_coordinates(piece)]
            ends = line.interpolate(min(along)), line.interpolate(max(along))
            coords = np.array([[ends[0].x, ends[0].y], [ends[1].x, ends[1].y]])
            a, b = (coords[0], coords[-1]) if forward else (coords[-1], coords[0])
            pts += [(float(a[0]), float(a[1])), (float(b[0]), float(b[1]))]
            forward = not forward
        if pts and math.dist(pts[0], self.pos_local) > math.dist(pts[-1], self.pos_local):
            pts.reverse()
        return pts

    # --- known patches ------------------------------------------------------------------
    def patch_region(self, level_pct: float | None = None) -> BaseGeometry:
        """Cells measured at or above ``level_pct`` (default soglia), as Local polygons (m), merged."""
        virtual = self.maps.virtual
        level = 100.0 * self.params.soglia if level_pct is None else level_pct
        cells = np.argwhere(virtual >= level)
        if len(cells) == 0:
            return Polygon()
        ca, cb = self.maps.cell_a, self.maps.cell_b
        return cells_region(cells, ca, cb)

    def remember_patch(self) -> None:
        """Keep the patch just finished. Routes keep clear of the tracker's estimate and the
        map's cells at soglia (:attr:`patches`); detection ignores readings within
        KNOWN_PATCH_GROWTH_M of those and of the cells at sogliaAvvicinamento
        (:attr:`known_patches`)."""
        estimate = self.tracker.patch_estimate(self)
        core = unary_union([estimate, self.patch_region()])
        if core.is_empty and self._gone_round.area > 0:
            # No estimate (an arc against the border the map never read at soglia): what
            # the track went round, so that the exploration does not cross it afterwards.
            core = self._gone_round
            self.event(
                f"no estimate of the patch: its track's hull ({core.area:.0f} m2) is kept clear of"
            )
        halo = self.patch_region(100.0 * self.params.soglia_avvicinamento)
        if not core.is_empty:
            self.patches = unary_union([self.patches, core])
        if not core.is_empty or not halo.is_empty:
            self.known_patches = unary_union(
                [self.known_patches, unary_union([core, halo]).buffer(KNOWN_PATCH_GROWTH_M)]
            )
            shapely.prepare(self.known_patches)  # asked every half second from now on
            a0, b0, a1, b1 = self.known_patches.bounds
            self.known_bounds = (float(a0), float(b0), float(a1), float(b1))

    def estimate_patch(self, completed: bool, arc: bool = False) -> None:
        """Estimate the patch just gone round (all the way: ``completed``; from border to
        border: ``arc``) from its readings (see :mod:`zenomission.perception.patch`), keep
        it, and start afresh for the next."""
        readings = np.asarray(self.patch_readings, dtype=float).reshape(-1, 4)
        found = estimate_patch(
            readings,
            100.0 * self.params.soglia,
            self.tracker.patch_estimate(self),
            self.area.polygon,
            completed,
            self.params.sensor_lag_s,
            self.position_filter.noise_std_m,
            closed=completed and not arc,
        )
        # Where the vehicle went round it (Local m): what a patch with no estimate is
        # remembered as (see remember_patch).
        # shapely.multipoints, not MultiPoint: that makes a Point of each reading first.
        self._gone_round = shapely.multipoints(readings[:, 1:3]).convex_hull.intersection(
            self.area.polygon
        )
        self._arc_track = readings[:, 1:]
        self.patch_readings.clear()
        if found is not None and not found.region_m.is_empty:
            self.event(self.keep_estimate(found))
        self._going_round_again = False

    def keep_estimate(self, found: PatchEstimate) -> str:
        """Add ``found`` to :attr:`patch_estimates`, or let it replace the estimate of the
        same patch gone round before (see :meth:`_same_patch`, :meth:`_better`); returns
        the event to log."""
        k = self._same_patch(found)
        if k is not None:
            found = drift_since(self.patch_estimates[k], found)
        text = f"patch estimated: {found.region_m.area:.0f} m2" + (
            ", drifting" if found.drift_local_mps else ""
        )
        if k is None:
            self.patch_estimates.append(found)
        elif self._better(found, self.patch_estimates[k]):
            # Gone round again (it moved, or was larger): the newer estimate is the patch.
            self.patch_estimates[k] = found
            text += f", replacing patch {k}'s estimate (the same patch gone round again)"
        else:
            text += f"; patch {k}'s estimate kept (the same patch, better gone round then)"
        return text

    def _same_patch(self, found: PatchEstimate) -> int | None:
        """The index of the earlier estimate that ``found`` is the same patch as, or None:
        the nearest one when the planner went round again a patch that had moved (or was
        larger), else one within MOVED_DISTANCE_M of it."""
        if not self.patch_estimates:
            return None
        gaps = [est.region_m.distance(found.region_m) for est in self.patch_estimates]
        k = int(np.argmin(gaps))
        return k if self._going_round_again or gaps[k] <= MOVED_DISTANCE_M else None

    @staticmethod
    def _better(new: PatchEstimate, old: PatchEstimate) -> bool:
        """Whether ``new`` replaces ``old`` (the same patch): a closed loop beats an open
        one; otherwise the newer, unless it is under half the older's area (a loop
        "closed" round part of it)."""
        if new.completed != old.completed:
            return new.completed
        return new.region_m.area >= 0.5 * old.region_m.area

    def drifted_patches(self, ahead_s: float = 0.0) -> BaseGeometry:
        """Where the patches estimated as drifting have drifted since they were gone round
        (Local m, clipped to the area): each estimate moved on by its drift (Local m/s) to
        now and to ``ahead_s`` (s) from now, and the ground between. The map and the
        estimates say where a patch was; a way home planned round those alone crossed a
        patch that had drifted 14 m since (the bench's held-out basin drift_8, 4.3 m deep)."""
        moved = []
        for est in self.patch_estimates:
            if est.drift_local_mps is None or est.region_m.is_empty:
                continue
            va, vb = est.drift_local_mps
            now_s = max(0.0, self.t_s - est.t_end_s)
            spots = [
                shapely.affinity.translate(est.region_m, va * dt, vb * dt)
                for dt in (now_s, now_s + max(0.0, ahead_s))
            ]
            moved.append(unary_union(spots).convex_hull)
        if not moved:
            return Polygon()
        return unary_union(moved).intersection(self.area.polygon)

    def in_known_patch(self) -> bool:
        """True if the vehicle is within a patch already gone round (grown by a margin)."""
        bounds = self.known_bounds
        if bounds is None:
            return False
        a, b = self.pos_local
        # Outside their bounding box no patch holds the vehicle: GEOS is not asked (most of
        # the mission, and a call into shapely costs more than the test).
        if a < bounds[0] or a > bounds[2] or b < bounds[1] or b > bounds[3]:
            return False
        # A point intersects a region exactly when the region covers it.
        return bool(shapely.intersects_xy(self.known_patches, a, b))

    def known_patch_moved(self) -> bool:
        """True if the last second's readings reach MOVED_FRACTION x soglia although the vehicle
        is MOVED_DISTANCE_M outside every patch gone round: a patch has drifted (or was
        underestimated), and may be gone round again: MAX_REVISITS times, and after that only
        once the readings reach soglia itself (the vehicle is in the patch: going on along
        the exploration would take it across)."""
        if self.patches.is_empty:
            return False
        recent = [r[1] for r in self.recent_since(self.t_s - 1.0)]
        mean = sum(recent) / len(recent) if recent else 0.0
        if mean < 100.0 * self.params.soglia * MOVED_FRACTION:
            return False
        if self.revisits >= MAX_REVISITS and mean < 100.0 * self.params.soglia:
            return False
        return Point(self.pos_local).distance(self.patches) >= MOVED_DISTANCE_M

    # --- going home -----------------------------------------------------------------------
    def go_home(self) -> None:
        """Return to the recovery point: the report's way or a safe path (tracker's choice)."""
        pts = self.home_points()
        self.set_phase("return")
        self.flying = None
        self.commander.replace(self.arriving(self.densify([self.pos_local, *pts])[1:]))

    def home_points(self, quiet: bool = False) -> list[tuple[float, float]]:
        """The way home from here (Local points, m): the report's or the safe one (the
        tracker's choice; ``quiet``: nothing logged)."""
        if self.tracker.return_mode == "safe":
            return self.safe_return(quiet)
        return self.perimeter_return()

    def arriving(self, points_local_m: Sequence[tuple[float, float]]) -> tuple[Waypoint, ...]:
        """Waypoints home (Local points, m, the last the recovery point) whose last stretch is
        flown slowly enough to stop within ARRIVAL_COAST_M (m) past the last waypoint (see
        :meth:`ending_slowly`)."""
        return self.ending_slowly(self.waypoints([(float(a), float(b)) for a, b in points_local_m]))

    def ending_slowly(self, waypoints: tuple[Waypoint, ...]) -> tuple[Waypoint, ...]:
        """``waypoints`` with the last stretch flown slowly enough to stop within
        ARRIVAL_COAST_M (m) past the last one: the mission manager ends the list there, and
        the vehicle coasts to a stop (speed^2 / 2 accel_mps2: 4.5 m from 1.5 m/s at
        0.25 m/s2), or turns onto whatever is sent next. The stretch starts where braking
        from the list's speed must (plus the waypoint's acceptance radius), a waypoint
        added there unless one is within BRAKE_POINT_NEAR_M (a list re-sent is not cut
        again); at Zeno's 0.5 m/s nothing changes."""
        p = self.params
        slow = math.sqrt(2.0 * p.accel_mps2 * ARRIVAL_COAST_M)
        fast = max((w.speed_mps for w in waypoints), default=0.0)
        if fast <= slow:
            return waypoints
        brake_m = (fast**2 - slow**2) / (2.0 * p.accel_mps2)
        brake_m += self.model.accept_radius_m
        path: list[tuple[float, float]] = [self.pos_local]
        path += [(float(q[0]), float(q[1])) for q in (self.area.to_local(w.ll) for w in waypoints)]
        out = list(waypoints)
        # Back from the end along the path to where braking starts: a waypoint there.
        left = brake_m
        k = len(path) - 1
        while k > 0 and math.dist(path[k - 1], path[k]) < left:
            left -= math.dist(path[k - 1], path[k])
            k -= 1
        if k > 0 and left <= BRAKE_POINT_NEAR_M:
            k += 1  # a waypoint where braking starts already (a list re-sent): from there
        elif k > 0 and math.dist(path[k - 1], path[k]) - left > BRAKE_POINT_NEAR_M:
            (a0, b0), (a1, b1) = path[k - 1], path[k]
            u = 1.0 - left / math.dist(path[k - 1], path[k])
            lat, lon = self.area.to_geodetic((a0 + u * (a1 - a0), b0 + u * (b1 - b0)))
            brake = dataclasses.replace(out[k - 1], lat_deg=float(lat), lon_deg=float(lon))
            out.insert(k - 1, brake)
            k += 1
        # Waypoints out[i] = path[i + 1]; those from path index k on are flown (towards) slowly.
        return tuple(
            dataclasses.replace(w, speed_mps=min(w.speed_mps, slow)) if i + 1 >= k else w
            for i, w in enumerate(out)
        )

    def perimeter_return(self) -> list[tuple[float, float]]:
        """The seed's return: to the nearest vertex, then along the perimeter to WP0, then recovery."""
        v = self.area.vertices_local_m
        k = int(np.argmin(np.hypot(*(v - np.array(self.pos_local)).T)))
        order = {0: [0], 1: [1, 0], 2: [2, 3, 0], 3: [3, 0]}[k]
        pts = [(float(v[i][0]), float(v[i][1])) for i in order]
        rec = self.area.to_local(self.params.recovery_ll_deg)
        if math.hypot(rec[0] - pts[-1][0], rec[1] - pts[-1][1]) > 0.01:
            pts.append((float(rec[0]), float(rec[1])))
        return pts

    def safe_return(self, quiet: bool = False) -> list[tuple[float, float]]:
        """Shortest path to the recovery point that keeps RETURN_MARGIN_M from every cell the
        map holds at or above soglia, inside the area shrunk by border_clearance (``quiet``:
        nothing logged, for the time budget's reckoning)."""
        rec = self.area.to_local(self.params.recovery_ll_deg)
        # As the time budget reckons it: against the current, a slow way home.
        on_the_way_s = RETURN_DETOUR * math.dist(self.pos_local, rec) / self._homeward_mps()
        obstacle = unary_union(
            [self.patches, self.patch_region(), self.drifted_patches(on_the_way_s)]
        )
        path = None
        # Tighter and tighter: the full margin inside the clearance first; a vehicle in a
        # pocket between a patch and the border may need to hug both to get out.
        clearance = self.keep_m
        for margin, clear in (
            (RETURN_MARGIN_M, clearance),
            (1.0, clearance),
            (0.3, clearance),
            (0.3, min(0.2, clearance)),
        ):
            free = self.area.inner(clear)
            here, first = self._route_start(clear, obstacle)
            path = Router(free, obstacle, margin).route(here, into(free, rec))
            if path is not None:
                if margin < RETURN_MARGIN_M and not quiet:
                    self.event(
                        f"return keeps only {margin:g} m from the patch ({clear:g} m from the border): no wider way"
                    )
                break
        if path is None:
            if not quiet:
                self.event("no return path keeps clear of the patch: going straight")
            here, first = self._route_start(clearance, obstacle)
            path = [here, into(self.area.inner(clearance), rec)]
        pts = first + [(float(p[0]), float(p[1])) for p in path[1:]]
        # A recovery point on the border (WP0 by default, a vertex) is held just inside it:
        # a vehicle holding position there would wander outside by its own jitter.
        # A vehicle steering by a wrong position holds where it believes the point is: half
        # the navigation uncertainty further in keeps it inside but for the worst errors.
        # The margin of the cruise speed's corners is not: the last stretch is flown slowly.
        nav_m = HOLD_INSIDE_NAV_FRACTION * self.nav_residual_m
        base = self.params.clearance_m
        wide = HOLD_INSIDE_FRACTION * self.params.border_clearance_m
        inside = min(base, max(HOLD_INSIDE_M, wide, nav_m))
        hold = into(self.area.inner(inside), np.asarray(rec, dtype=float))
        hold_pt = (float(hold[0]), float(hold[1]))
        if math.dist(pts[-1], hold_pt) > 0.01:
            pts.append(hold_pt)
        return pts


def cells_region(cells: np.ndarray, cell_a_m: float, cell_b_m: float) -> BaseGeometry:
    """The grid cells ``cells`` (rows of (i, j) indices, cells ``cell_a_m`` x ``cell_b_m``)
    as Local polygons (m), merged (the boxes made in one call rather than one at a time:
    the same union)."""
    i, j = cells[:, 0], cells[:, 1]
    return shapely.union_all(
        shapely.box(i * cell_a_m, j * cell_b_m, (i + 1) * cell_a_m, (j + 1) * cell_b_m)
    )


def drift_since(old: PatchEstimate, new: PatchEstimate) -> PatchEstimate:
    """``new``, the same patch as ``old`` gone round again, with the drift (Local m/s) its
    centroid shows since ``old`` was gone round, when the loop alone showed none: the
    patch moved at least DRIFT_MIN_M, its area changed by less than DRIFT_AREA_RATIO, and
    the pace is a patch's (under MAX_DRIFT_MPS). A slow drift can hide within one loop
    (the bench's held-out basin drift_8, gone round three times: the third loop's fit
    missed it by a hair, and the way home crossed the patch 4.8 m deep)."""
    if new.drift_local_mps is not None or old.region_m.is_empty or new.region_m.is_empty:
        return new
    dt = new.t_end_s - old.t_end_s
    ratio = new.region_m.area / max(old.region_m.area, 1e-9)
    if dt <= 0 or not 1.0 / DRIFT_AREA_RATIO <= ratio <= DRIFT_AREA_RATIO:
        return new
    a0, b0 = old.region_m.centroid.coords[0]
    a1, b1 = new.region_m.centroid.coords[0]
    moved = math.hypot(a1 - a0, b1 - b0)
    if moved < DRIFT_MIN_M or moved / dt > MAX_DRIFT_MPS:
        return new
    return dataclasses.replace(new, drift_local_mps=((a1 - a0) / dt, (b1 - b0) / dt))


def _cut_legs(
    points_local_m: list[tuple[float, float]], step_m: float, reach_m: float = math.inf
) -> list[tuple[float, float]]:
    """The points with every leg that starts within ``reach_m`` (m, along the path) of the
    first point cut into equal legs of at most ``step_m`` (m)."""
    if len(points_local_m) < 2:
        return list(points_local_m)
    out, flown = [points_local_m[0]], 0.0
    for a, b in itertools.pairwise(points_local_m):
        leg = math.dist(a, b)
        n = math.ceil(leg / step_m) if flown < reach_m else 1
        out += [
            (a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(1, n + 1)
        ]
        flown += leg
    return out
