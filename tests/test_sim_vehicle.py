"""The vehicle stub: every legal and illegal mission-manager transition, and its motion."""

from __future__ import annotations

import itertools
import math

import pytest

from zenomission.mission import Waypoint
from zenomission.sim.vehicle import TRANSITIONS, CommandRefused, State, Vehicle


def _flat(lat: float, lon: float) -> tuple[float, float]:
    # A toy conversion for the stub's tests: 1 degree = 1 m.
    return lat, lon


def vehicle_in(state: State) -> Vehicle:
    v = Vehicle(_flat, 0.0, 0.0)
    wps = [Waypoint(10.0, 0.0), Waypoint(20.0, 0.0)]
    if state is State.IDLE:
        return v
    v.upload(wps)
    if state is State.READY:
        return v
    v.start()
    if state is State.RUNNING:
        return v
    if state is State.PAUSED:
        v.pause()
        return v
    v.mission = v.mission[:1]
    v.n = 10.0
    v.advance(0.1)
    assert v.state is State.COMPLETED
    return v


EXPECTED = {
    ("upload", State.IDLE): State.READY,
    ("start", State.READY): State.RUNNING,
    ("start", State.PAUSED): State.RUNNING,
    ("pause", State.RUNNING): State.PAUSED,
    ("delete", State.PAUSED): State.IDLE,
    ("delete", State.COMPLETED): State.IDLE,
}


@pytest.mark.parametrize(("command", "state"), list(itertools.product(TRANSITIONS, State)))
def test_every_command_in_every_state(command: str, state: State) -> None:
    v = vehicle_in(state)
    call = (lambda: v.upload([Waypoint(5.0, 5.0)])) if command == "upload" else getattr(v, command)
    if (command, state) in EXPECTED:
        call()
        assert v.state is EXPECTED[(command, state)]
    else:
        with pytest.raises(CommandRefused) as info:
            call()
        assert info.value.state is state and command in str(info.value)
        assert v.state is state  # nothing changed


def test_the_table_is_the_reports() -> None:
    legal = {(c, s) for c, table in TRANSITIONS.items() for s in table}
    assert legal == set(EXPECTED)


def test_empty_upload_is_refused() -> None:
    v = vehicle_in(State.IDLE)
    with pytest.raises(CommandRefused):
        v.upload([])


def test_flies_to_the_waypoints_and_completes() -> None:
    v = Vehicle(_flat, 0.0, 0.0, yaw_rad=math.pi)  # facing away: turns on the spot first
    reached: list[int] = []
    v.on_reached = reached.append
    v.upload([Waypoint(20.0, 0.0, speed_mps=0.5), Waypoint(20.0, 20.0, speed_mps=0.5)])
    v.start()
    t = 0.0
    max_turn = 0.0
    while v.state is State.RUNNING and t < 300:
        yaw0 = v.yaw
        v.advance(0.1)
        max_turn = max(max_turn, abs((v.yaw - yaw0 + math.pi) % (2 * math.pi) - math.pi) / 0.1)
        assert v.speed <= 0.5 + 1e-9
        t += 0.1
    assert v.state is State.COMPLETED and reached == [0, 1]
    assert math.hypot(v.n - 20, v.e - 20) <= 1.0
    assert math.degrees(max_turn) <= 20.0 + 1e-6
    # 40 m at 0.5 m/s is 80 s; turning on the spot and accelerating cost a little more.
    assert 80 < t < 110


def test_paused_holds_and_resumes() -> None:
    v = vehicle_in(State.RUNNING)
    for _ in range(100):
        v.advance(0.1)
    v.pause()
    for _ in range(50):
        v.advance(0.1)
    n_held = v.n
    for _ in range(50):
        v.advance(0.1)
    assert v.speed == 0.0 and v.n == n_held
    index = v.index
    v.start()
    assert v.state is State.RUNNING and v.index == index
