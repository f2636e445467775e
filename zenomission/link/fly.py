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

from zenomission.link.gcs import GroundLink, LinkError, PlannerLink
from zenomission.link.mav import mavlink
from zenomission.link.session import Session
from zenomission.params import Params
from zenomission.planning.planner import Tracker
from zenomission.sim.run import RunResult
from zenomission.sim.scenario import Scenario
from zenomission.sim.vehicle import NavStatus

LINK_LOSS_S = 3.0


@dataclass
class _State:
    yaw: float = 0.0
    wp: int = 0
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
    queue: deque[Any] = deque()
    ground = GroundLink(url, on_message=queue.append)
    ground.wait_heartbeat(connect_timeout_s)
    say(f"fly: vehicle {ground.target[0]} heard on {url}, state {ground.state_name}")
    home: list[tuple[float, float]] = []
    session = Session(
        params,
        tracker,
        lambda log: PlannerLink(ground, lambda: home[0] if home else params.recovery_ll_deg, log),
        scenario,
        name="mavlink",
    )
    planner = session.planner
    state = _State()

    def handle(msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            state.yaw = msg.yaw
        elif kind == "MISSION_CURRENT":
            state.wp = max(0, msg.seq - 2)
        elif kind == "MISSION_ITEM_REACHED":
            session.log(planner.t_s, f"reached waypoint {msg.seq - 2}")
        elif kind == "STATUSTEXT":
            session.log(planner.t_s, f"vehicle says: {msg.text}")
        elif kind == "GLOBAL_POSITION_INT":
            t = msg.time_boot_ms / 1000.0
            state.t = t
            lat, lon = msg.lat / 1e7, msg.lon / 1e7
            if not home:
                home.append((lat, lon))
            speed = math.hypot(msg.vx, msg.vy) / 100.0
            depth = max(0.0, -msg.relative_alt / 1000.0)
            session.on_nav(
                NavStatus(t, lat, lon, depth, state.yaw, speed, ground.state_name, state.wp)
            )
        elif (
            kind == "NAMED_VALUE_FLOAT"
            and session.sensor is None
            and msg.name.rstrip("\x00") == "POLLUT"
        ):
            session.on_reading(msg.time_boot_ms / 1000.0, float(msg.value))

    try:
        _loop(ground, queue, handle, session, state, max_time_s, stop, say)
    except KeyboardInterrupt:
        # Ctrl-C: hold the vehicle where it is, keep what was logged.
        session.log(planner.t_s, "interrupted by the operator: pausing the vehicle")
        say("fly: interrupted: pausing the vehicle")
        try:
            ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0)
        except LinkError as exc:
            say(f"fly: could not pause the vehicle: {exc}")
        session.result.interrupted = True
    return session.finish(max_time_s)


def _loop(
    ground: GroundLink,
    queue: deque[Any],
    handle: Callable[[Any], None],
    session: Session,
    state: _State,
    max_time_s: float,
    stop: Callable[[], bool],
    say: Callable[[str], None],
) -> None:
    while session.planner.phase != "done" and state.t < max_time_s and not stop():
        ground.recv(0.05)
        while queue:
            handle(queue.popleft())
        quiet_s = time.monotonic() - ground.last_heartbeat
        session.watch_link(quiet_s, LINK_LOSS_S, "heartbeat", lambda text: say(f"fly: {text}"))
