"""One closed-loop run: vehicle stub, sensor, planner, on a simulated clock (no wall time).

Events are processed in time order: navigation at ``NAV_HZ`` (10 Hz) and sensor samples
at the sensor's frequency, each at exact multiples of its period. The vehicle is
integrated between events. One log record per sensor sample.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from zenomission.geo import FastFrame, ned2geodetic
from zenomission.link.inprocess import InProcessLink
from zenomission.mission import Mission
from zenomission.params import Params
from zenomission.planning.planner import Planner, Tracker
from zenomission.sim.field import Field
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import CommandRefused, NavStatus, State, Vehicle, VehicleModel

NAV_HZ = 10.0
#: The vehicle is integrated in steps no longer than this (s).
MAX_STEP_S = 0.1


@dataclass
class RunResult:
    """A finished run: columns of the log, the events, the planner's outcome, the world."""

    params: Params
    scenario: Scenario
    tracker: str
    seed: int
    t: list[float] = field(default_factory=list)
    n: list[float] = field(default_factory=list)
    e: list[float] = field(default_factory=list)
    depth: list[float] = field(default_factory=list)
    yaw: list[float] = field(default_factory=list)
    state: list[str] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    c: list[float] = field(default_factory=list)
    wp: list[int] = field(default_factory=list)
    events: dict[int, list[str]] = field(default_factory=dict)
    event_list: list[tuple[float, str]] = field(default_factory=list)
    planner: Planner | None = None
    field_: Field | None = None
    timed_out: bool = False
    interrupted: bool = False

    def latlon(self) -> tuple[np.ndarray, np.ndarray]:
        """Geodetic lat, lon (deg) of every record, converted in one vectorised call."""
        n = np.asarray(self.n)
        e = np.asarray(self.e)
        d = (n * n + e * e) / (2 * 6371008.8)  # back onto the ellipsoid surface
        lat, lon, _ = ned2geodetic(n, e, d, *self.params.area.frame.origin_ll_deg)
        return np.atleast_1d(lat), np.atleast_1d(lon)

    def log_lines(self) -> list[str]:
        """The JSON Lines log, one record per sensor sample, formatted deterministically.

        Fixed decimals (t 0.001 s, lat/lon 1e-9 deg, depth 1 mm, yaw 0.01 deg, c 1e-4 %)
        so that the same run gives the same bytes on every machine.
        """
        lat, lon = self.latlon()
        out = []
        yaw_deg = np.degrees(np.asarray(self.yaw)) if self.yaw else np.zeros(0)
        for k in range(len(self.t)):
            line = (
                f'{{"t":{self.t[k]:.3f},"lat":{lat[k]:.9f},"lon":{lon[k]:.9f},'
                f'"depth":{self.depth[k]:.3f},"yaw_deg":{yaw_deg[k]:.2f},"state":"{self.state[k]}",'
                f'"phase":"{self.phase[k]}","c":{self.c[k]:.4f},"wp":{self.wp[k]}'
            )
            if k in self.events:
                line += ',"event":' + json.dumps("; ".join(self.events[k]))
            out.append(line + "}")
        return out


def simulate(
    params: Params,
    scenario: Scenario,
    tracker: Tracker,
    seed: int | None = None,
    max_time_s: float = 7200.0,
    progress: Callable[[float], None] | None = None,
    replay: Mission | None = None,
) -> RunResult:
    """Run one mission in closed loop until the planner is done or ``max_time_s`` (s).

    ``seed`` overrides the scenario's; it seeds every random draw (sensor noise). With
    ``replay`` the planner flies that mission, from its home, instead of exploring.
    """
    run_seed = scenario.seed if seed is None else seed
    rng = np.random.default_rng(run_seed)
    fast = FastFrame(params.area.frame)
    start_ll = replay.home_ll_deg if replay else (scenario.start_ll_deg or params.recovery_ll_deg)
    n0, e0 = fast.ll2ned(*start_ll)
    yaw0 = 0.0
    if replay:  # at rest facing the first waypoint, as the estimate assumes
        n1, e1 = fast.ll2ned(*replay.waypoints[0].ll)
        yaw0 = math.atan2(e1 - e0, n1 - n0)
    vehicle = Vehicle(fast.ll2ned, n0, e0, yaw_rad=yaw0, model=VehicleModel())
    world = Field.from_scenario(scenario, fast)
    sensor = Sensor.for_scenario(world, scenario, params, rng)
    result = RunResult(
        params=params, scenario=scenario, tracker=tracker.name, seed=run_seed, field_=world
    )
    pending: list[str] = []

    def log(t_s: float, text: str) -> None:
        pending.append(text)
        result.event_list.append((t_s, text))

    link = _LoggingLink(InProcessLink(vehicle), log, lambda: planner.t_s)
    planner = Planner(params, tracker, link, log, replay=replay.waypoints if replay else None)
    result.planner = planner
    vehicle.on_reached = lambda i: log(planner.t_s, f"reached waypoint {i}")
    silence = sorted(scenario.nav_silence)

    nav_k = 0
    sen_k = 0
    sensor_period = 1.0 / sensor.frequency_hz
    t = 0.0
    next_progress = 0.0
    ned2ll = fast.ned2ll
    rec_t, rec_n, rec_e, rec_d = result.t, result.n, result.e, result.depth
    rec_yaw, rec_state, rec_phase, rec_c, rec_wp = (
        result.yaw,
        result.state,
        result.phase,
        result.c,
        result.wp,
    )
    while True:
        t_nav = nav_k / NAV_HZ
        t_sen = sen_k * sensor_period
        t_next = t_nav if t_nav < t_sen else t_sen
        if t_next > max_time_s:
            result.timed_out = True
            break
        while t < t_next - 1e-12:
            dt = t_next - t if t_next - t < MAX_STEP_S else MAX_STEP_S
            vehicle.advance(dt)
            t += dt
        t = t_next
        if planner.t_s < t:
            planner.t_s = t
        if t_nav <= t_sen:  # navigation first when both are due: the reading uses it
            nav_k += 1
            if not silence or not any(s <= t < s + d for s, d in silence):
                lat, lon = ned2ll(vehicle.n, vehicle.e)
                nav = NavStatus(
                    t,
                    lat,
                    lon,
                    vehicle.depth,
                    vehicle.yaw,
                    vehicle.speed,
                    vehicle.state_name,
                    vehicle.index,
                    (vehicle.n, vehicle.e),
                )
                planner.on_nav(nav)
            planner.tick(t)
        if t_sen <= t_nav:
            sen_k += 1
            c = sensor.read_percent(vehicle.n, vehicle.e, t)
            planner.on_reading(t, c)
            rec_t.append(t)
            rec_n.append(vehicle.n)
            rec_e.append(vehicle.e)
            rec_d.append(vehicle.depth)
            rec_yaw.append(vehicle.yaw)
            rec_state.append(vehicle.state_name)
            rec_phase.append(planner.phase)
            rec_c.append(c)
            rec_wp.append(vehicle.index)
            if pending:
                result.events[len(rec_t) - 1] = list(pending)
                pending.clear()
            if progress is not None and t >= next_progress:
                progress(t)
                next_progress = t + 10.0
        if planner.phase == "done" and vehicle.state is State.COMPLETED:
            break
    if pending and result.t:
        result.events.setdefault(len(result.t) - 1, []).extend(pending)
    return result


class _LoggingLink:
    """Wraps a link: every command and refusal goes to the log; refusals are not fatal."""

    def __init__(
        self, inner: InProcessLink, log: Callable[[float, str], None], now: Callable[[], float]
    ) -> None:
        self.inner = inner
        self.log = log
        self.now = now

    def state(self) -> str:
        return self.inner.vehicle.state_name

    def _do(self, name: str, *args: Any) -> None:
        try:
            getattr(self.inner, name)(*args)
        except CommandRefused as exc:
            self.log(self.now(), f"refused: {exc}")

    def upload(self, waypoints: Any) -> None:
        self._do("upload", waypoints)

    def start(self) -> None:
        self._do("start")

    def pause(self) -> None:
        self._do("pause")

    def delete(self) -> None:
        self._do("delete")
