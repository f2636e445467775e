"""The online planner: explore, detect, go round, come home, driving the vehicle only
through mission-manager commands.

Phases: ``explore`` (clessidra-rombo from the nearest vertex, uploaded once),
``approach`` (the map's product reached sogliaAvvicinamento), ``circumnavigate``,
``reverse``, ``return``, ``done``. What happens inside approach/circumnavigate/reverse
is the tracker's (one strategy per module: :mod:`zenomission.planning.seed` ...).

A planner that hears no navigation for ``silence_s`` (2 s) logs it and holds its plan
(sends nothing) until navigation returns, then resumes: the report's stuck-PAUSED
incident came from position messages that had stopped.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from zenomission.geo import FastFrame, FloatArray
from zenomission.mission import Waypoint
from zenomission.params import Params
from zenomission.patterns import plan_exploration
from zenomission.planning.sequencer import Link, Sequencer
from zenomission.sim.mapping import Maps
from zenomission.sim.vehicle import NavStatus

PHASES = ("explore", "approach", "circumnavigate", "reverse", "return", "done")


@dataclass(frozen=True)
class Fly:
    """Fly these Local points (m) in this phase."""

    points_local_m: tuple[tuple[float, float], ...]
    phase: str
    note: str = ""


@dataclass(frozen=True)
class Finished:
    """The circumnavigation is over (``completed`` says whether it closed the loop)."""

    completed: bool
    note: str = ""


@dataclass(frozen=True)
class Lost:
    """The tracker lost the patch: resume exploring."""

    note: str = ""


Step = Fly | Finished | Lost


class Tracker(Protocol):
    """A circumnavigation strategy."""

    name: str

    def detect(self, planner: Planner) -> Fly | None:
        """During exploration, after each reading: the first tracking leg, or None."""

    def next(self, planner: Planner) -> Step:
        """The tracking mission just completed: what next."""


@dataclass
class Outcome:
    """What a run achieved, for the summary."""

    detection_t_s: float | None = None
    circumnavigation_start_t_s: float | None = None
    circumnavigation_end_t_s: float | None = None
    circumnavigation_completed: bool = False
    patch_found: bool = False
    finished: bool = False
    notes: list[str] = field(default_factory=list)


class Planner:
    """The online planner for one vehicle. Feed it :meth:`on_nav`, :meth:`on_reading`, :meth:`tick`."""

    def __init__(
        self,
        params: Params,
        tracker: Tracker,
        link: Link,
        log: Callable[[float, str], None],
        silence_s: float = 2.0,
    ) -> None:
        self.params = params
        self.area = params.area
        self.fast = FastFrame(params.area.frame)
        self.tracker = tracker
        self.link = link
        self._log = log
        self.silence_s = silence_s
        self.maps = Maps(params.area, params.radius_m)
        self.phase = "explore"
        self.t_s = 0.0
        self.nav: NavStatus | None = None
        self.pos_local = (0.0, 0.0)
        self.last_nav_t: float | None = None
        self.silent = False
        self.sequencer = Sequencer(link, lambda text: self.event(text))
        self.exploration: tuple[Waypoint, ...] = ()
        self.outcome = Outcome()
        self.flying: Fly | None = None
        #: While exploring, the map is inspected at this period (s), as the report's
        #: planner did on each map message, not on every reading.
        self.inspect_period_s = 0.5
        self.next_inspection_t = 0.0

    # --- helpers for trackers --------------------------------------------------------
    def event(self, text: str) -> None:
        """Log an event at the current time."""
        self._log(self.t_s, text)

    @property
    def yaw_local_rad(self) -> float:
        """Vehicle heading in the Local frame (rad from the a axis towards b)."""
        yaw = self.nav.yaw_rad if self.nav else 0.0
        return yaw - self.area.frame.alpha_rad

    def waypoints(
        self, points_local_m: Sequence[tuple[float, float]] | FloatArray
    ) -> tuple[Waypoint, ...]:
        """Local points (m) -> waypoints with the parameter file's speed, depth and mode."""
        p = self.params
        pts = np.asarray(points_local_m, dtype=float).reshape(-1, 2)
        lat, lon = self.area.frame.local2geodetic(pts[:, 0], pts[:, 1])
        return tuple(
            Waypoint(
                float(la), float(lo), p.depth_m, p.speed_mps, p.control_mode, p.altitude_m, f"P{i}"
            )
            for i, (la, lo) in enumerate(zip(np.atleast_1d(lat), np.atleast_1d(lon), strict=True))
        )

    def set_phase(self, phase: str, note: str = "") -> None:
        """Change phase, logging it."""
        if phase != self.phase:
            self.event(f"phase {self.phase} -> {phase}" + (f": {note}" if note else ""))
            self.phase = phase

    def fly(self, leg: Fly) -> None:
        """Replace the mission with the leg's points and enter its phase."""
        if leg.phase in ("circumnavigate",) and self.outcome.circumnavigation_start_t_s is None:
            self.outcome.circumnavigation_start_t_s = self.t_s
        self.set_phase(leg.phase, leg.note)
        self.flying = leg
        self.sequencer.replace(self.waypoints(leg.points_local_m))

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
        self.last_nav_t = nav.t_s
        n, e = nav.ned_m if nav.ned_m is not None else self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
        self.pos_local = self.fast.ned2local(n, e)

    def on_reading(self, t_s: float, c_pct: float) -> None:
        """A sensor reading (percent) taken at the last reported position."""
        self.t_s = max(self.t_s, t_s)
        if self.nav is None:
            return
        self.maps.update(self.pos_local[0], self.pos_local[1], c_pct)
        if (
            self.phase == "explore"
            and not self.silent
            and not self.sequencer.busy
            and self.exploration
            and self.t_s >= self.next_inspection_t
        ):
            self.next_inspection_t = self.t_s + self.inspect_period_s
            leg = self.tracker.detect(self)
            if leg is not None:
                self.outcome.patch_found = True
                if self.outcome.detection_t_s is None:
                    self.outcome.detection_t_s = self.t_s
                self.event("patch detected")
                self.fly(leg)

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
        if self.silent or self.nav is None or self.phase == "done":
            return
        if not self.exploration:
            start = self.fast.ned2ll(*self.fast.local2ned(*self.pos_local))
            self.exploration = plan_exploration("clessidra-rombo", self.params, start).waypoints
            self.sequencer.replace(self.exploration)
            self.event(f"exploration: clessidra-rombo from {self.exploration[0].name}")
        self.sequencer.step(t_s)
        if self.sequencer.busy or self.link.state() != "COMPLETED":
            return
        self._mission_completed()

    def _mission_completed(self) -> None:
        if self.phase == "explore":
            self.event("no patch found")
            self.outcome.notes.append("no patch found")
            self.go_home()
        elif self.phase == "return":
            self.outcome.finished = True
            self.set_phase("done", "at the recovery point")
        elif self.phase in ("approach", "circumnavigate", "reverse"):
            step = self.tracker.next(self)
            if isinstance(step, Fly):
                self.fly(step)
            elif isinstance(step, Finished):
                self.outcome.circumnavigation_end_t_s = self.t_s
                self.outcome.circumnavigation_completed = step.completed
                if step.note:
                    self.outcome.notes.append(step.note)
                self.event(
                    "circumnavigation "
                    + ("completed" if step.completed else "ended")
                    + (f": {step.note}" if step.note else "")
                )
                self.go_home()
            else:
                self.event(f"patch lost: {step.note}; resuming exploration")
                self.resume_exploration()

    def resume_exploration(self) -> None:
        """Upload the exploration again from its waypoint nearest the vehicle."""
        pts = np.array([self.area.to_local(w.ll) for w in self.exploration])
        k = int(np.argmin(np.hypot(*(pts - np.array(self.pos_local)).T)))
        self.set_phase("explore")
        self.flying = None
        self.sequencer.replace(self.exploration[k:])

    def go_home(self) -> None:
        """The seed's return: to the nearest vertex, then along the perimeter to WP0, then recovery."""
        v = self.area.vertices_local_m
        k = int(np.argmin(np.hypot(*(v - np.array(self.pos_local)).T)))
        order = {0: [0], 1: [1, 0], 2: [2, 3, 0], 3: [3, 0]}[k]
        pts = [tuple(v[i]) for i in order]
        rec = self.area.to_local(self.params.recovery_ll_deg)
        if math.hypot(rec[0] - pts[-1][0], rec[1] - pts[-1][1]) > 0.01:
            pts.append((float(rec[0]), float(rec[1])))
        self.set_phase("return")
        self.flying = None
        self.sequencer.replace(self.waypoints(pts))
