"""The ground side over MAVLink: the planner's link (``fly``) and plan upload (``upload``).

Every request is retried on time-out; an upload answers MISSION_REQUEST and
MISSION_REQUEST_INT alike with MISSION_ITEM_INT, as ArduPilot vehicles expect.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from zenomission.errors import ZenoError
from zenomission.link.mav import (
    FENCE,
    MISSION,
    RALLY,
    STATE_OF_MODE,
    TYPE_NAMES,
    Item,
    connect,
    item_from_msg,
    mavlink,
    mission_items,
    send_item,
)
from zenomission.mission import Mission, Waypoint


class LinkError(ZenoError):
    """The vehicle did not answer, or refused."""


def _item_matcher(seq: int) -> Callable[[Any], bool]:
    def match(m: Any) -> bool:
        return bool(m.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM") and m.seq == seq)

    return match


class GroundLink:
    """A MAVLink connection to one vehicle, with the mission protocol as a ground station.

    ``on_message`` receives every message read while waiting for an answer, so that
    telemetry is not lost during an upload.
    """

    def __init__(
        self,
        url: str,
        on_message: Callable[[Any], None] | None = None,
        timeout_s: float = 1.0,
        tries: int = 5,
    ) -> None:
        self.conn = connect(url, 255, 190)
        self.on_message = on_message or (lambda msg: None)
        self.timeout_s = timeout_s
        self.tries = tries
        self.target = (1, 1)
        self.state_name = "IDLE"
        self.last_heartbeat = 0.0

    def recv(self, timeout_s: float = 0.0) -> Any:
        """One message (or None), book-keeping the heartbeat and state."""
        msg = self.conn.recv_match(
            blocking=timeout_s > 0, timeout=timeout_s if timeout_s > 0 else None
        )
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        if msg.get_type() == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
            self.target = (msg.get_srcSystem(), msg.get_srcComponent())
            self.state_name = STATE_OF_MODE.get(msg.custom_mode, self.state_name)
            self.last_heartbeat = time.monotonic()
        self.on_message(msg)
        return msg

    def wait_heartbeat(self, timeout_s: float) -> None:
        """Wait for the vehicle's first HEARTBEAT (the udpin side learns our address from it)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.conn.mav.heartbeat_send(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                msg = self.recv(0.1)
                if (
                    msg is not None
                    and msg.get_type() == "HEARTBEAT"
                    and msg.type != mavlink.MAV_TYPE_GCS
                ):
                    return
        raise LinkError(f"no HEARTBEAT from a vehicle within {timeout_s:g} s")

    def _wait(self, accept: Callable[[Any], bool], timeout_s: float) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(min(0.05, max(0.001, deadline - time.monotonic())))
            if msg is not None and accept(msg):
                return msg
        return None

    # --- the mission protocol ----------------------------------------------------------------
    def upload_items(self, items: Sequence[Item], mission_type: int = MISSION) -> None:
        """Upload items of one type; raises LinkError with the vehicle's reason if refused."""
        ts, tc = self.target
        name = TYPE_NAMES[mission_type]
        for _ in range(self.tries):
            self.conn.mav.mission_count_send(ts, tc, len(items), mission_type)
            sent_any = False
            while True:
                msg = self._wait(
                    lambda m: (
                        m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK")
                        and getattr(m, "mission_type", MISSION) == mission_type
                    ),
                    self.timeout_s * (2 if not sent_any else 1),
                )
                if msg is None:
                    break  # time-out: start again with MISSION_COUNT (or the vehicle re-requests)
                if msg.get_type() == "MISSION_ACK":
                    if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                        return
                    result = mavlink.enums["MAV_MISSION_RESULT"][msg.type].name
                    raise LinkError(f"the vehicle refused the {name} upload: {result}")
                if 0 <= msg.seq < len(items):
                    send_item(self.conn, ts, tc, items[msg.seq]._replace(mission_type=mission_type))
                    sent_any = True
            if not items:
                continue
        raise LinkError(f"{name} upload: no answer after {self.tries} tries")

    def download_items(self, mission_type: int = MISSION) -> list[Item]:
        """Read the vehicle's items of one type back."""
        ts, tc = self.target
        for _ in range(self.tries):
            self.conn.mav.mission_request_list_send(ts, tc, mission_type)
            msg = self._wait(
                lambda m: (
                    m.get_type() == "MISSION_COUNT"
                    and getattr(m, "mission_type", MISSION) == mission_type
                ),
                self.timeout_s,
            )
            if msg is None:
                continue
            items: dict[int, Item] = {}
            count = msg.count
            misses = 0
            while len(items) < count and misses < self.tries * count + self.tries:
                seq = min(set(range(count)) - set(items))
                self.conn.mav.mission_request_int_send(ts, tc, seq, mission_type)
                got = self._wait(_item_matcher(seq), self.timeout_s / 2)
                if got is None:
                    misses += 1
                    continue
                items[seq] = item_from_msg(got)._replace(mission_type=mission_type)
            if len(items) == count:
                self.conn.mav.mission_ack_send(ts, tc, mavlink.MAV_MISSION_ACCEPTED, mission_type)
                return [items[k] for k in range(count)]
        raise LinkError(f"{TYPE_NAMES[mission_type]} download: no answer after {self.tries} tries")

    def clear(self, mission_type: int = MISSION) -> None:
        """MISSION_CLEAR_ALL, until acknowledged."""
        ts, tc = self.target
        for _ in range(self.tries):
            self.conn.mav.mission_clear_all_send(ts, tc, mission_type)
            msg = self._wait(
                lambda m: (
                    m.get_type() == "MISSION_ACK"
                    and getattr(m, "mission_type", MISSION) == mission_type
                ),
                self.timeout_s,
            )
            if msg is not None:
                if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    raise LinkError(f"the vehicle refused to clear the {TYPE_NAMES[mission_type]}")
                return
        raise LinkError("clear: no answer")

    def command(self, command: int, *params: float) -> None:
        """COMMAND_LONG until COMMAND_ACK; raises LinkError if not accepted."""
        ts, tc = self.target
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        for attempt in range(self.tries):
            self.conn.mav.command_long_send(ts, tc, command, attempt, *p)
            msg = self._wait(
                lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, self.timeout_s
            )
            if msg is not None:
                if msg.result != mavlink.MAV_RESULT_ACCEPTED:
                    raise LinkError(
                        f"{mavlink.enums['MAV_CMD'][command].name} refused ({mavlink.enums['MAV_RESULT'][msg.result].name})"
                    )
                return
        raise LinkError(f"{mavlink.enums['MAV_CMD'][command].name}: no answer")


class PlannerLink:
    """The planner's Link over MAVLink: the mission manager's commands as protocol steps.

    The state comes from the vehicle's HEARTBEAT; a command the vehicle refuses is
    logged, never fatal (the planner's sequencer tries again).
    """

    def __init__(
        self,
        ground: GroundLink,
        home: Callable[[], tuple[float, float]],
        log: Callable[[str], None],
    ) -> None:
        self.ground = ground
        self.home = home
        self.log = log

    def state(self) -> str:
        """The mission manager's state as last heard."""
        return self.ground.state_name

    def _do(self, what: str, fn: Callable[[], None], *expect: str) -> None:
        try:
            fn()
        except LinkError as exc:
            self.log(f"refused: {what}: {exc}")
            return
        self._expect(*expect)

    def upload(self, waypoints: Sequence[Waypoint]) -> None:
        """Upload a waypoint list as a MISSION."""
        mission = Mission("fly", tuple(waypoints), self.home(), waypoints[-1].ll, ())
        self._do("upload", lambda: self.ground.upload_items(mission_items(mission)), "READY")

    def start(self) -> None:
        """MAV_CMD_MISSION_START (or continue from PAUSED)."""
        if self.ground.state_name == "PAUSED":
            self._do(
                "start",
                lambda: self.ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 1),
                "RUNNING",
                "COMPLETED",
            )
        else:
            self._do(
                "start",
                lambda: self.ground.command(mavlink.MAV_CMD_MISSION_START, 0, 0),
                "RUNNING",
                "COMPLETED",
            )

    def pause(self) -> None:
        """MAV_CMD_DO_PAUSE_CONTINUE 0."""
        self._do(
            "pause", lambda: self.ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0), "PAUSED"
        )

    def delete(self) -> None:
        """MISSION_CLEAR_ALL."""
        self._do("delete", lambda: self.ground.clear(MISSION), "IDLE")

    def _expect(self, *states: str) -> None:
        # The stub sends a HEARTBEAT on every change: wait briefly for it, unless it came
        # already (with the acknowledgement).
        if self.ground.state_name in states:
            return
        self.ground._wait(
            lambda m: m.get_type() == "HEARTBEAT" and STATE_OF_MODE.get(m.custom_mode) in states,
            0.5,
        )


def plan_items(mission: Mission, fence: bool = True) -> dict[int, list[Item]]:
    """What ``upload`` sends for a plan: MISSION, and FENCE and RALLY when it has them."""
    from zenomission.link.mav import fence_items, rally_items

    out = {MISSION: mission_items(mission)}
    if fence and mission.fence_ll_deg:
        out[FENCE] = fence_items(mission.fence_ll_deg)
        out[RALLY] = rally_items([mission.recovery_ll_deg])
    return out


def same_items(a: Sequence[Item], b: Sequence[Item]) -> str | None:
    """None if the read-back matches what was sent (1e-7 deg, 1 cm), else what differs."""
    if len(a) != len(b):
        return f"{len(b)} items read back, {len(a)} sent"
    for x, y in zip(a, b, strict=True):
        if (
            (x.command, x.frame) != (y.command, y.frame)
            or abs(x.x - y.x) > 1
            or abs(x.y - y.y) > 1
            or abs(x.z - y.z) > 0.01
        ):
            return f"item {x.seq} differs (sent {x.command} at {x.x},{x.y},{x.z}; read {y.command} at {y.x},{y.y},{y.z})"
    return None
