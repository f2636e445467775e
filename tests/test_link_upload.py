"""The ground station's mission upload when the vehicle's last acceptance is lost: a fake
vehicle in a thread on 127.0.0.1 that keeps the list but never sends its first
MISSION_ACK, and answers the repeat of the last item as Zeno's stub (silence) or
ArduPilot (MAV_MISSION_ERROR) does. Every thread started here is stopped here."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

from conftest import free_port
from zenomission.link.gcs import GroundLink, LinkError
from zenomission.link.mav import MISSION, Item, connect, item_from_msg, mavlink, send_item


def _items(n: int) -> list[Item]:
    return [
        Item(
            k,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            mavlink.MAV_CMD_NAV_WAYPOINT,
            0,
            1,
            0.0,
            0.0,
            0.0,
            0.0,
            437060000 + 10 * k,
            104752900 + 10 * k,
            -1.0,
        )
        for k in range(n)
    ]


class FakeVehicle:
    """A mission server that drops its first final MISSION_ACK; ``repeat`` is how it
    answers an item outside an upload ("silence" or "error"); with ``corrupt`` the list
    it keeps is not the one sent (its last item moved)."""

    def __init__(self, port: int, repeat: str, corrupt: bool = False) -> None:
        self.conn = connect(f"udpin:127.0.0.1:{port}", 1, 1)
        self.repeat = repeat
        self.corrupt = corrupt
        self.stored: list[Item] = []
        self.receiving: list[Item] | None = None
        self.count = 0
        self.acks_dropped = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def _ack(self, result: int) -> None:
        self.conn.mav.mission_ack_send(255, 190, result, MISSION)

    def handle(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            self.receiving, self.count = [], msg.count
            self.conn.mav.mission_request_int_send(255, 190, 0, MISSION)
        elif kind == "MISSION_ITEM_INT":
            if self.receiving is None:
                if self.repeat == "error":
                    self._ack(mavlink.MAV_MISSION_ERROR)
                return
            if msg.seq != len(self.receiving):
                return
            self.receiving.append(item_from_msg(msg))
            if len(self.receiving) < self.count:
                self.conn.mav.mission_request_int_send(255, 190, len(self.receiving), MISSION)
                return
            self.stored, self.receiving = self.receiving, None
            if self.corrupt:
                self.stored[-1] = self.stored[-1]._replace(x=self.stored[-1].x + 1000)
            if self.acks_dropped == 0:
                self.acks_dropped += 1  # lost on its way to the ground station
            else:
                self._ack(mavlink.MAV_MISSION_ACCEPTED)
        elif kind == "MISSION_REQUEST_LIST":
            self.conn.mav.mission_count_send(255, 190, len(self.stored), MISSION)
        elif kind == "MISSION_REQUEST_INT" and msg.seq < len(self.stored):
            send_item(self.conn, 255, 190, self.stored[msg.seq])

    def run(self) -> None:
        next_hb = 0.0
        while not self.stop.is_set():
            msg = self.conn.recv_match(blocking=True, timeout=0.02)
            if time.monotonic() >= next_hb:  # unsent until a ground station is heard
                self.conn.mav.heartbeat_send(
                    mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC, 0, 0, 0
                )
                next_hb = time.monotonic() + 0.2
            if msg is not None:
                self.handle(msg)


@contextmanager
def vehicle(repeat: str, corrupt: bool = False) -> Iterator[tuple[FakeVehicle, GroundLink]]:
    port = free_port()
    fake = FakeVehicle(port, repeat, corrupt)
    fake.thread.start()
    ground = GroundLink(f"udpout:127.0.0.1:{port}", timeout_s=0.3)
    try:
        ground.wait_heartbeat(10)
        yield fake, ground
    finally:
        fake.stop.set()
        fake.thread.join(5)
        ground.conn.close()
        fake.conn.close()


@pytest.mark.parametrize("repeat", ["silence", "error"])
def test_an_upload_whose_acceptance_was_lost_stands_once_read_back(repeat: str) -> None:
    items = _items(6)
    with vehicle(repeat) as (fake, ground):
        ground.upload_items(items)
        assert fake.acks_dropped == 1
        assert fake.stored == items


def test_an_upload_read_back_different_is_not_taken_for_done() -> None:
    with (
        vehicle("silence", corrupt=True) as (_, ground),
        pytest.raises(LinkError, match="no answer after"),
    ):
        ground.upload_items(_items(4))
