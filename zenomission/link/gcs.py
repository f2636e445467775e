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
from zenomission.mission import Mission


class LinkError(ZenoError):
    """The vehicle did not answer, or refused."""


def _item_matcher(seq: int) -> Callable[[Any], bool]:
    def match(m: Any) -> bool:
        return bool(m.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM") and m.seq == seq)

    return match


class Uplink:
    """Bytes sent to the vehicle, against a budget (bytes per second of vehicle time, as a
    shared telemetry radio carries them), and per minute for the log.

    Required messages always go (the budget may go into debt); optional ones (a steering
    target that a later one replaces) ask :meth:`room` first.
    """

    def __init__(self, budget_bps: float | None) -> None:
        self.budget_bps = budget_bps
        self.total = 0
        self.tokens = 0.0 if budget_bps is None else budget_bps  # one second's worth
        self._t: float | None = None
        self.minute: list[int] = []  # bytes in each whole minute of vehicle time so far
        self._minute_start: float | None = None
        self._minute_bytes = 0

    def refill(self, vehicle_t_s: float) -> None:
        """Add what the budget allows since the last call (vehicle time, s)."""
        if self._t is not None and self.budget_bps is not None and vehicle_t_s > self._t:
            self.tokens = min(
                self.budget_bps, self.tokens + (vehicle_t_s - self._t) * self.budget_bps
            )
        self._t = vehicle_t_s
        if self._minute_start is None:
            self._minute_start = vehicle_t_s
        while vehicle_t_s - self._minute_start >= 60.0:
            self.minute.append(self._minute_bytes)
            self._minute_bytes = 0
            self._minute_start += 60.0

    def spend(self, n: int) -> None:
        """Count ``n`` bytes sent."""
        self.total += n
        self._minute_bytes += n
        self.tokens -= n

    def room(self, n: int) -> bool:
        """True if ``n`` more bytes fit in the budget now."""
        return self.budget_bps is None or self.tokens >= n


class _Metered:
    """Stands in for a pymavlink connection's writer and counts every byte sent."""

    def __init__(self, conn: Any, uplink: Uplink) -> None:
        self.conn = conn
        self.uplink = uplink

    def write(self, buf: bytes) -> Any:
        self.uplink.spend(len(buf))
        return self.conn.write(buf)


class GroundLink:
    """A MAVLink connection to one vehicle, with the mission protocol as a ground station.

    ``on_message`` receives every message read while waiting for an answer, so that
    telemetry is not lost during an upload. Time-outs are set in the vehicle's seconds
    (``timeout_s``) and follow the round trip the link shows: a vehicle's clock is read
    from its messages (``time_boot_ms``), so that a rehearsal at ``sitl --speedup 50``
    waits for an answer as long, in the vehicle's time, as a real vehicle would need.
    """

    def __init__(
        self,
        url: str,
        on_message: Callable[[Any], None] | None = None,
        timeout_s: float = 1.0,
        tries: int = 5,
        budget_bps: float | None = None,
    ) -> None:
        self.conn = connect(url, 255, 190)
        self.uplink = Uplink(budget_bps)
        self.conn.mav.file = _Metered(self.conn, self.uplink)
        self.on_message = on_message or (lambda msg: None)
        self.timeout_s = timeout_s
        self.tries = tries
        self.target = (1, 1)
        self.heartbeat: Any = None
        self.state_name = "IDLE"
        self.last_heartbeat = 0.0
        self.last_heard = 0.0
        #: The vehicle's clock (s, from time_boot_ms) and the wall time it was read.
        self.vehicle_t_s: float | None = None
        self._vehicle_wall = 0.0
        self._rate_ref: tuple[float, float] | None = None
        #: Vehicle seconds per wall second (1 for a real vehicle, K for sitl --speedup K).
        self.rate = 1.0
        self.srtt_wall_s = 0.0
        #: The vehicle's last STATUSTEXT.
        self.last_said: str | None = None
        self._next_gcs_heartbeat = 0.0

    # --- time -------------------------------------------------------------------------------------
    def vehicle_now(self) -> float:
        """The vehicle's clock now (s), extrapolated from its last message at its rate."""
        if self.vehicle_t_s is None:
            return 0.0
        return self.vehicle_t_s + (time.monotonic() - self._vehicle_wall) * self.rate

    def wall_timeout(self, vehicle_s: float | None = None) -> float:
        """Wall seconds to wait for an answer: ``vehicle_s`` (default ``timeout_s``) of the
        vehicle's time, and at least three round trips of the link."""
        base = (self.timeout_s if vehicle_s is None else vehicle_s) / self.rate
        return max(base, 3.0 * self.srtt_wall_s, 0.01)

    def _clock(self, msg: Any) -> None:
        t_ms = getattr(msg, "time_boot_ms", None)
        if t_ms is None or msg.get_srcSystem() != self.target[0]:
            return
        now = time.monotonic()
        t = t_ms / 1000.0
        if self._rate_ref is None or t < self._rate_ref[0]:
            self._rate_ref = (t, now)  # first reading, or the vehicle rebooted
        elif now - self._rate_ref[1] >= 1.0:
            sample = (t - self._rate_ref[0]) / (now - self._rate_ref[1])
            self.rate = max(0.05, 0.5 * self.rate + 0.5 * sample) if sample > 0 else self.rate
            self._rate_ref = (t, now)
        self.vehicle_t_s = t
        self._vehicle_wall = now
        self.uplink.refill(t)

    def gcs_heartbeat(self, force: bool = False) -> None:
        """Our HEARTBEAT, once a second of the vehicle's time (a vehicle counts a ground
        station's heartbeats on its own clock: ArduSub's GCS failsafe does)."""
        now = time.monotonic()
        if force or now >= self._next_gcs_heartbeat:
            self._next_gcs_heartbeat = now + 1.0 / max(self.rate, 1.0)
            self.conn.mav.heartbeat_send(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )

    def recv(self, timeout_s: float = 0.0) -> Any:
        """One message (or None), book-keeping the heartbeat, state, clock and STATUSTEXT."""
        self.gcs_heartbeat()
        msg = self.conn.recv_match(
            blocking=timeout_s > 0, timeout=timeout_s if timeout_s > 0 else None
        )
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
            self.target = (msg.get_srcSystem(), msg.get_srcComponent())
            self.heartbeat = msg
            self.state_name = STATE_OF_MODE.get(msg.custom_mode, self.state_name)
            self.last_heartbeat = time.monotonic()
        if msg.get_srcSystem() == self.target[0]:
            self.last_heard = time.monotonic()
        if kind == "STATUSTEXT":
            self.last_said = str(msg.text).rstrip("\x00")
        self._clock(msg)
        self.on_message(msg)
        return msg

    def wait_heartbeat(self, timeout_s: float) -> None:
        """Wait for the vehicle's first HEARTBEAT (the udpin side learns our address from it)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.gcs_heartbeat(force=True)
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
        """Upload items of one type; raises LinkError with the vehicle's reason if refused.

        The vehicle drives the transfer (it requests each item and asks again when one is
        lost); on a silence the last item asked for is sent again, and MISSION_COUNT while
        nothing was asked yet. ``tries`` silences in a row end it.

        The last item's acceptance can be lost on its way back: the vehicle has the list
        and, no longer receiving, answers the repeat with silence (Zeno) or MAV_MISSION_ERROR
        (ArduPilot). Then the list is read back, and the upload stands if it is the one sent
        (a 10 %-lossy radio otherwise turned one upload in ten into five time-outs and a
        refusal, the vehicle standing meanwhile).
        """
        ts, tc = self.target
        name = TYPE_NAMES[mission_type]
        self.conn.mav.mission_count_send(ts, tc, len(items), mission_type)
        asked: int | None = None
        misses = 0
        last_sent = False
        while misses < self.tries:
            msg = self._wait(
                lambda m: (
                    m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK")
                    and getattr(m, "mission_type", MISSION) == mission_type
                ),
                self.wall_timeout(self.timeout_s * (2 if asked is None else 1)),
            )
            if msg is None:
                misses += 1
                if last_sent and misses >= 2 and self._holds(items, mission_type):
                    return
                if asked is None:
                    self.conn.mav.mission_count_send(ts, tc, len(items), mission_type)
                else:
                    send_item(self.conn, ts, tc, items[asked]._replace(mission_type=mission_type))
                continue
            if msg.get_type() == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_ACCEPTED:
                    if not items or asked == len(items) - 1:
                        return
                    continue  # a late answer to an earlier clear or upload, not to this one
                if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    continue  # ArduPilot: an item it did not ask for (a repeat); it asks again
                if last_sent and misses and self._holds(items, mission_type):
                    return  # the repeat of the last item reached a vehicle no longer receiving
                result = mavlink.enums["MAV_MISSION_RESULT"][msg.type].name
                said = f" ({self.last_said})" if self.last_said else ""
                raise LinkError(f"the vehicle refused the {name} upload: {result}{said}")
            if 0 <= msg.seq < len(items):
                misses = 0
                asked = msg.seq
                last_sent = asked == len(items) - 1
                send_item(self.conn, ts, tc, items[msg.seq]._replace(mission_type=mission_type))
        raise LinkError(f"{name} upload: no answer after {self.tries} tries")

    def _holds(self, items: Sequence[Item], mission_type: int) -> bool:
        """Whether the vehicle's list of ``mission_type`` is ``items`` (read back; item 0,
        the home, is the vehicle's own on ArduPilot and is not compared)."""
        try:
            back = self.download_items(mission_type, tries=2)
        except LinkError:
            return False
        return len(back) == len(items) and same_items(items[1:], back[1:]) is None

    def download_items(self, mission_type: int = MISSION, tries: int | None = None) -> list[Item]:
        """Read the vehicle's items of one type back (asking for the count ``tries`` times,
        default ``self.tries``)."""
        ts, tc = self.target
        for _ in range(tries or self.tries):
            self.conn.mav.mission_request_list_send(ts, tc, mission_type)
            msg = self._wait(
                lambda m: (
                    m.get_type() == "MISSION_COUNT"
                    and getattr(m, "mission_type", MISSION) == mission_type
                ),
                self.wall_timeout(),
            )
            if msg is None:
                continue
            items: dict[int, Item] = {}
            count = msg.count
            misses = 0
            while len(items) < count and misses < self.tries * count + self.tries:
                seq = min(set(range(count)) - set(items))
                self.conn.mav.mission_request_int_send(ts, tc, seq, mission_type)
                got = self._wait(_item_matcher(seq), self.wall_timeout(self.timeout_s / 2))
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
                self.wall_timeout(),
            )
            if msg is not None:
                if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    raise LinkError(f"the vehicle refused to clear the {TYPE_NAMES[mission_type]}")
                return
        raise LinkError("clear: no answer")

    def command(self, command: int, *params: float, tries: int | None = None) -> None:
        """COMMAND_LONG until COMMAND_ACK (``confirmation`` counts the repeats, so that a
        vehicle can tell a repeat from a new command); raises LinkError if not accepted,
        quoting the vehicle's last STATUSTEXT."""
        ts, tc = self.target
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        name = mavlink.enums["MAV_CMD"][command].name
        for attempt in range(tries or self.tries):
            sent = time.monotonic()
            self.last_said = None
            self.conn.mav.command_long_send(ts, tc, command, attempt, *p)
            msg = self._wait(
                lambda m: m.get_type() == "COMMAND_ACK" and m.command == command,
                self.wall_timeout(),
            )
            if msg is not None:
                self.srtt_wall_s = 0.8 * self.srtt_wall_s + 0.2 * (time.monotonic() - sent)
                if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
                    continue
                if msg.result != mavlink.MAV_RESULT_ACCEPTED:
                    # The reason usually follows as a STATUSTEXT: give it a moment to arrive.
                    self._wait(lambda m: m.get_type() == "STATUSTEXT", self.wall_timeout(0.5))
                    said = f": {self.last_said}" if self.last_said else ""
                    raise LinkError(
                        f"{name} refused ({mavlink.enums['MAV_RESULT'][msg.result].name}){said}"
                    )
                return
        raise LinkError(f"{name}: no answer after {tries or self.tries} tries")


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
