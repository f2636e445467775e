"""``zenomission fly``: the online planner of ``simulate`` driving a MAVLink vehicle.

Readings come from NAMED_VALUE_FLOAT "POLLUT", or, with a scenario, from a virtual
sensor sampled at the reported positions. Messages that arrive while a command is in
progress are queued and handled after it, so the planner never re-enters itself. No
HEARTBEAT for ``LINK_LOSS_S`` seconds is logged; the planner holds, and resumes when the
vehicle is heard again. The log has the same records as ``simulate``'s.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from zenomission.geo import FastFrame
from zenomission.link.gcs import GroundLink, LinkError, PlannerLink
from zenomission.link.mav import mavlink
from zenomission.params import Params
from zenomission.planning.planner import Planner, Tracker
from zenomission.sim.field import Field
from zenomission.sim.run import RunResult
from zenomission.sim.scenario import Scenario
from zenomission.sim.sensor import Sensor
from zenomission.sim.vehicle import NavStatus

LINK_LOSS_S = 3.0


@dataclass
class _State:
    yaw: float = 0.0
    wp: int = 0
    nav: NavStatus | None = None
    next_sensor: float = 0.0
    lost: bool = False
    t: float = 0.0


def fly(
    params: Params,
    url: str,
    tracker: Tracker,
    scenario: Scenario | None = None,
    max_time_s: float = 7200.0,
    connect_timeout_s: float = 30.0,
    say: Callable[[str], None] = print,
    stop: Callable[[], bool] = lambda: False,
) -> RunResult:
    """Fly one mission on the vehicle at ``url``; returns the run (records as simulate's)."""
    fast = FastFrame(params.area.frame)
    queue: deque[Any] = deque()
    ground = GroundLink(url, on_message=queue.append)
    ground.wait_heartbeat(connect_timeout_s)
    say(f"fly: vehicle {ground.target[0]} heard on {url}, state {ground.state_name}")
    world = scenario or Scenario(source="", name="mavlink", seed=0, patches=())
    result = RunResult(params=params, scenario=world, tracker=tracker.name, seed=world.seed)
    sensor = None
    if scenario is not None:
        result.field_ = Field.from_scenario(scenario, fast)
        freq = scenario.frequency_hz or params.frequency_hz
        sensor = Sensor(
            result.field_,
            scenario.std_perc if scenario.std_perc is not None else params.std_perc,
            freq,
            np.random.default_rng(scenario.seed),
        )
    pending: list[str] = []

    def log(t_s: float, text: str) -> None:
        pending.append(text)
        result.event_list.append((t_s, text))

    home: list[tuple[float, float]] = []
    link = PlannerLink(
        ground,
        lambda: home[0] if home else params.recovery_ll_deg,
        lambda text: log(planner.t_s, text),
    )
    planner = Planner(params, tracker, link, log)
    result.planner = planner
    state = _State()

    def record(t: float, c: float) -> None:
        nav = state.nav
        if nav is None:
            return
        planner.on_reading(t, c)
        n, e = fast.ll2ned(nav.lat_deg, nav.lon_deg)
        result.t.append(t)
        result.n.append(n)
        result.e.append(e)
        result.depth.append(nav.depth_m)
        result.yaw.append(nav.yaw_rad)
        result.state.append(ground.state_name)
        result.phase.append(planner.phase)
        result.c.append(c)
        result.wp.append(state.wp)
        if pending:
            result.events[len(result.t) - 1] = list(pending)
            pending.clear()

    def handle(msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            state.yaw = msg.yaw
        elif kind == "MISSION_CURRENT":
            state.wp = max(0, msg.seq - 2)
        elif kind == "MISSION_ITEM_REACHED":
            log(planner.t_s, f"reached waypoint {msg.seq - 2}")
        elif kind == "STATUSTEXT":
            log(planner.t_s, f"vehicle says: {msg.text}")
        elif kind == "GLOBAL_POSITION_INT":
            t = msg.time_boot_ms / 1000.0
            state.t = t
            lat, lon = msg.lat / 1e7, msg.lon / 1e7
            if not home:
                home.append((lat, lon))
            speed = math.hypot(msg.vx, msg.vy) / 100.0
            nav = NavStatus(
                t,
                lat,
                lon,
                max(0.0, -msg.relative_alt / 1000.0),
                state.yaw,
                speed,
                ground.state_name,
                state.wp,
            )
            state.nav = nav
            planner.on_nav(nav)
            if sensor is not None and t >= state.next_sensor:
                state.next_sensor = t + 1.0 / sensor.frequency_hz - 1e-6
                n, e = fast.ll2ned(lat, lon)
                record(t, sensor.read_percent(n, e, t))
            planner.tick(t)
        elif kind == "NAMED_VALUE_FLOAT" and sensor is None and msg.name.rstrip("\x00") == "POLLUT":
            record(msg.time_boot_ms / 1000.0, float(msg.value))

    try:
        _loop(ground, queue, handle, planner, state, max_time_s, stop, log, say)
    except KeyboardInterrupt:
        # Ctrl-C: hold the vehicle where it is, keep what was logged.
        log(planner.t_s, "interrupted by the operator: pausing the vehicle")
        say("fly: interrupted: pausing the vehicle")
        try:
            ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0)
        except LinkError as exc:
            say(f"fly: could not pause the vehicle: {exc}")
        result.interrupted = True
    result.timed_out = planner.phase != "done" and state.t >= max_time_s
    if pending and result.t:
        result.events.setdefault(len(result.t) - 1, []).extend(pending)
    return result


def _loop(
    ground: GroundLink,
    queue: deque[Any],
    handle: Callable[[Any], None],
    planner: Planner,
    state: _State,
    max_time_s: float,
    stop: Callable[[], bool],
    log: Callable[[float, str], None],
    say: Callable[[str], None],
) -> None:
    while planner.phase != "done" and state.t < max_time_s and not stop():
        ground.recv(0.05)
        while queue:
            handle(queue.popleft())
        silent = time.monotonic() - ground.last_heartbeat > LINK_LOSS_S
        if silent and not state.lost:
            state.lost = True
            log(planner.t_s, f"link lost: no heartbeat for {LINK_LOSS_S:g} s; holding the plan")
            say("fly: link lost, holding")
        elif not silent and state.lost:
            state.lost = False
            log(planner.t_s, "link restored: resuming")
            say("fly: link restored")
