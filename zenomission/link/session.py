"""The online planner driving a vehicle over a link (MAVLink or ROS), logged as simulate's run.

What ``fly`` and ``ros`` share: the planner and its commander, the run's records (one
per reading, written as the run goes), the events, mission time, the time limit, link
silence, and the optional virtual sensor (a scenario's field sampled at the reported
positions, as the report's sensing team did for the lake trial).

Mission time is the vehicle's clock since the first navigation message the session
hears, never the vehicle's boot clock: an autopilot that booted three hours ago starts
its mission at t = 0 like any other.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from zenomission.geo import FastFrame
from zenomission.nav import NavStatus
from zenomission.params import Params
from zenomission.planning.command import Commander
from zenomission.planning.planner import Planner, Tracker
from zenomission.record import LogWriter, RunResult
from zenomission.sim.field import Field
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor

#: While the vehicle is silent, it is reported at this period (s of wall time).
SILENT_REPORT_S = 60.0
#: A simulator's truth (SIMSTATE) this near (m) the position reported is taken as no error.
TRUTH_MIN_M = 0.5


class Session:
    """A planner, its commander and its log; feed it :meth:`on_nav` and :meth:`on_reading`.

    ``make_commander(log)`` builds the commander, given a function that logs a line at
    the planner's current time. ``scenario`` adds a virtual sensor: a reading is then
    taken from its field at each navigation message, at the sensor's frequency.
    """

    def __init__(
        self,
        params: Params,
        tracker: Tracker,
        make_commander: Callable[[Callable[[str], None]], Commander],
        scenario: Scenario | None = None,
        name: str = "remote",
        writer: LogWriter | None = None,
    ) -> None:
        self.params = params
        self.fast = FastFrame(params.area.frame)
        world = scenario or Scenario(source="", name=name, seed=0, patches=())
        self.result = RunResult(
            params=params, scenario=world, tracker=tracker.name, seed=world.seed
        )
        self.sensor: Sensor | None = None
        if scenario is not None:
            self.result.field_ = Field.from_scenario(scenario, self.fast)
            self.sensor = Sensor.for_scenario(
                self.result.field_, scenario, params, np.random.default_rng(scenario.seed)
            )
        self.writer = writer
        self._pending: list[str] = []
        self.commander = make_commander(lambda text: self.log(self.planner.t_s, text))
        self.planner = Planner(params, tracker, self.commander, self.log)
        self.result.planner = self.planner
        self.nav: NavStatus | None = None
        #: Where a simulator says the vehicle really is (SIMSTATE), less where it reports
        #: being (NED m), else None: the log keeps the truth as lat, lon (what the planner
        #: saw as nav_lat, nav_lon), and the virtual sensor samples the water there. An
        #: offset, not a position: the truth may come less often than the reports, and
        #: the error it measures changes slowly.
        self.truth_offset_m: tuple[float, float] | None = None
        self.t0_s: float | None = None
        self._next_sensor_t = 0.0
        self.link_lost = False
        self._lost_wall: float | None = None
        self._next_silent_report = 0.0

    # --- time ------------------------------------------------------------------------------------
    def mission_time(self, vehicle_t_s: float) -> float:
        """Mission time (s) of a vehicle clock reading (s): 0 at the first navigation heard."""
        if self.t0_s is None:
            self.t0_s = vehicle_t_s
        return vehicle_t_s - self.t0_s

    def elapsed_s(self) -> float:
        """Mission time now (s): the planner's, plus the wall time since the vehicle was last
        heard while it is silent (a silent vehicle's clock cannot be read)."""
        extra = time.monotonic() - self._lost_wall if self._lost_wall is not None else 0.0
        return self.planner.t_s + extra

    # --- inputs --------------------------------------------------------------------------------------
    def log(self, t_s: float, text: str) -> None:
        """An event at ``t_s`` (s): kept in the run and attached to the next record."""
        self._pending.append(text)
        self.result.event_list.append((t_s, text))

    def on_nav(self, nav: NavStatus) -> float | None:
        """A navigation status (``t_s`` on the vehicle's clock): to the planner, then the
        virtual reading if one is due, then the planner's tick. Returns the virtual reading
        taken (percent), if any."""
        nav = nav._replace(t_s=self.mission_time(nav.t_s))
        self.nav = nav
        self.planner.on_nav(nav)
        reading = None
        if self.sensor is not None and nav.t_s >= self._next_sensor_t:
            self._next_sensor_t = nav.t_s + 1.0 / self.sensor.frequency_hz - 1e-6
            n, e = self._truth(nav) or nav.ned_m or self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
            reading = self.sensor.read_percent(n, e, nav.t_s)
            self._reading(nav.t_s, reading)
        self.planner.tick(nav.t_s)
        return reading

    def on_truth(self, lat_deg: float, lon_deg: float) -> None:
        """The vehicle's true position (deg), from a simulator (see ``truth_offset_m``)."""
        if self.nav is None:
            return
        n, e = self.fast.ll2ned(lat_deg, lon_deg)
        rn, re_ = self.nav.ned_m or self.fast.ll2ned(self.nav.lat_deg, self.nav.lon_deg)
        offset = (n - rn, e - re_)
        # An autopilot's estimate against its own simulator is centimetres off, and SIMSTATE
        # is not sent at the instant of the position report it is paired with here: an
        # offset that small is taken as none.
        self.truth_offset_m = offset if math.hypot(*offset) >= TRUTH_MIN_M else None

    def _truth(self, nav: NavStatus) -> tuple[float, float] | None:
        """Where the vehicle really is (NED m) at this report, None if no simulator says."""
        if self.truth_offset_m is None:
            return None
        n, e = nav.ned_m or self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
        return n + self.truth_offset_m[0], e + self.truth_offset_m[1]

    def on_reading(self, vehicle_t_s: float, c_pct: float) -> None:
        """A reading (percent, ``vehicle_t_s`` on the vehicle's clock) taken at the last
        reported position: to the planner and the log."""
        if self.nav is None:
            return
        t_s = self.mission_time(vehicle_t_s)
        if t_s < 0:
            return  # taken before the mission started
        self._reading(t_s, c_pct)

    def _reading(self, t_s: float, c_pct: float) -> None:
        nav = self.nav
        assert nav is not None
        self.planner.on_reading(t_s, c_pct)
        n, e = nav.ned_m or self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
        truth = self._truth(nav)
        k = self.result.add(
            t_s,
            truth or (n, e),
            nav.depth_m,
            nav.yaw_rad,
            nav.state,
            self.planner.phase,
            c_pct,
            nav.wp_index,
            nav_ne_m=(n, e) if truth is not None and truth != (n, e) else None,
        )
        if self._pending:
            self.result.attach(k, self._pending)
            self._pending.clear()
        if self.writer is not None:
            self.writer.update(self.result)

    # --- the link's health -------------------------------------------------------------------------
    def watch_link(
        self, quiet_s: float, limit_s: float, what: str, say: Callable[[str], None]
    ) -> None:
        """Log the link as lost once the vehicle has been quiet for ``limit_s`` (s of wall
        time; nothing is sent meanwhile, so the plan holds), say so once a minute while it
        stays silent, and log it as restored when heard again."""
        now = time.monotonic()
        if quiet_s > limit_s and not self.link_lost:
            self.link_lost = True
            self._lost_wall = now - quiet_s
            self._next_silent_report = now + SILENT_REPORT_S
            self.log(self.planner.t_s, f"link lost: no {what} for {limit_s:g} s; holding the plan")
            say("link lost, holding the plan and waiting for the vehicle")
        elif quiet_s > limit_s and now >= self._next_silent_report:
            self._next_silent_report = now + SILENT_REPORT_S
            self.log(self.planner.t_s, f"link still lost: no {what} for {quiet_s:.0f} s")
            say(f"link still lost: nothing heard for {quiet_s:.0f} s")
        elif quiet_s <= limit_s and self.link_lost:
            self.link_lost = False
            self._lost_wall = None
            self.log(self.planner.t_s, "link restored: resuming")
            say("link restored")

    def send_home(self, why: str, say: Callable[[str], None], wait_wall_s: float = 20.0) -> None:
        """The time limit (``why``): send the vehicle home (the planner's return, clear of
        the patches), waiting at most ``wait_wall_s`` (s of wall time) for the commands to
        go out, and mark the run timed out."""
        planner = self.planner
        commander = self.commander
        say(f"{why}: sending the vehicle home")
        planner.time_up(f"{why}: sending the vehicle home")
        deadline = time.monotonic() + wait_wall_s
        while (
            commander.busy
            and not self.link_lost
            and commander.failure is None
            and time.monotonic() < deadline
        ):
            commander.step(planner.t_s)
            if commander.busy:
                time.sleep(0.02)
        if commander.busy:
            self.log(planner.t_s, "the return could not be sent: the vehicle keeps its last list")
        self.result.timed_out = True
        self.result.stopped = f"{why} before the mission ended; the vehicle was sent home"

    def flush(self) -> None:
        """Write what the log has (the writer flushes once a second by itself)."""
        if self.writer is not None:
            self.writer.update(self.result)

    def finish(self, max_time_s: float) -> RunResult:
        """The run, with the events not yet attached put on its last record; it timed out if
        it is not done and its mission time reached ``max_time_s`` (s)."""
        r = self.result
        r.timed_out = r.timed_out or (
            self.planner.phase != "done" and self.elapsed_s() >= max_time_s
        )
        if self._pending and r.t:
            r.attach(len(r.t) - 1, self._pending)
            self._pending.clear()
        if r.stopped is None and self.planner.cut_short is not None:
            r.stopped = f"cut short by the {self.planner.cut_short}"
        return r
