"""The online planner driving a vehicle over a link (MAVLink or ROS), logged as simulate's run.

What ``fly`` and ``ros`` share: the planner, the run's records (one per reading), the
events, and the optional virtual sensor (a scenario's field sampled at the reported
positions, as the report's sensing team did for the lake trial).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from zenomission.geo import FastFrame
from zenomission.params import Params
from zenomission.planning.planner import Planner, Tracker
from zenomission.planning.sequencer import Link
from zenomission.sim.field import Field
from zenomission.sim.run import RunResult
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import NavStatus


class Session:
    """A planner, its link and its log; feed it :meth:`on_nav` and :meth:`on_reading`.

    ``make_link(log)`` builds the link, given a function that logs a line at the
    planner's current time. ``scenario`` adds a virtual sensor: a reading is then taken
    from its field at each navigation message, at the sensor's frequency.
    """

    def __init__(
        self,
        params: Params,
        tracker: Tracker,
        make_link: Callable[[Callable[[str], None]], Link],
        scenario: Scenario | None = None,
        name: str = "remote",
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
        self._pending: list[str] = []
        self.link = make_link(lambda text: self.log(self.planner.t_s, text))
        self.planner = Planner(params, tracker, self.link, self.log)
        self.result.planner = self.planner
        self.nav: NavStatus | None = None
        self._next_sensor_t = 0.0
        self.link_lost = False

    def log(self, t_s: float, text: str) -> None:
        """An event at ``t_s`` (s): kept in the run and attached to the next record."""
        self._pending.append(text)
        self.result.event_list.append((t_s, text))

    def on_nav(self, nav: NavStatus) -> float | None:
        """A navigation status: to the planner, then the virtual reading if one is due, then
        the planner's tick. Returns the virtual reading taken (percent), if any."""
        self.nav = nav
        self.planner.on_nav(nav)
        reading = None
        if self.sensor is not None and nav.t_s >= self._next_sensor_t:
            self._next_sensor_t = nav.t_s + 1.0 / self.sensor.frequency_hz - 1e-6
            n, e = nav.ned_m or self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
            reading = self.sensor.read_percent(n, e, nav.t_s)
            self.on_reading(nav.t_s, reading)
        self.planner.tick(nav.t_s)
        return reading

    def on_reading(self, t_s: float, c_pct: float) -> None:
        """A reading (percent) taken at the last reported position: to the planner and the log."""
        nav = self.nav
        if nav is None:
            return
        self.planner.on_reading(t_s, c_pct)
        r = self.result
        n, e = nav.ned_m or self.fast.ll2ned(nav.lat_deg, nav.lon_deg)
        r.t.append(t_s)
        r.n.append(n)
        r.e.append(e)
        r.depth.append(nav.depth_m)
        r.yaw.append(nav.yaw_rad)
        r.state.append(self.link.state())
        r.phase.append(self.planner.phase)
        r.c.append(c_pct)
        r.wp.append(nav.wp_index)
        if self._pending:
            r.events[len(r.t) - 1] = list(self._pending)
            self._pending.clear()

    def watch_link(
        self, quiet_s: float, limit_s: float, what: str, say: Callable[[str], None]
    ) -> None:
        """Log the link as lost once the vehicle has been quiet for ``limit_s`` (s of wall
        time; nothing is sent meanwhile, so the plan holds), and as restored when heard again."""
        if quiet_s > limit_s and not self.link_lost:
            self.link_lost = True
            self.log(self.planner.t_s, f"link lost: no {what} for {limit_s:g} s; holding the plan")
            say("link lost, holding")
        elif quiet_s <= limit_s and self.link_lost:
            self.link_lost = False
            self.log(self.planner.t_s, "link restored: resuming")
            say("link restored")

    def finish(self, max_time_s: float) -> RunResult:
        """The run, with the events not yet attached put on its last record; it timed out if
        it is not done and the vehicle's clock reached ``max_time_s`` (s)."""
        r = self.result
        r.timed_out = (
            self.planner.phase != "done" and (self.nav.t_s if self.nav else 0.0) >= max_time_s
        )
        if self._pending and r.t:
            r.events.setdefault(len(r.t) - 1, []).extend(self._pending)
            self._pending.clear()
        return r
