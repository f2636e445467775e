"""The vehicle stub: every legal and illegal mission-manager transition, and its motion."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from zenomission.errors import CommandRefused
from zenomission.mission import Waypoint
from zenomission.sim.vehicle import (
    GUIDED_ACCEL_FACTOR,
    STOP_RADIUS_M,
    TRANSITIONS,
    State,
    Vehicle,
    VehicleModel,
)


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


@pytest.mark.parametrize("stops", [False, True])
def test_the_vehicle_steers_by_its_own_estimate_of_where_it_is(stops: bool) -> None:
    """An autopilot flies its waypoints by its own navigation: one that believes itself
    2 m north and 1 m west of where it is ends that far south and east of the waypoint."""
    model = VehicleModel(stop_at_waypoints=stops)
    v = Vehicle(_flat, 0.0, 0.0, model=model)
    v.nav_dn_m, v.nav_de_m = 2.0, -1.0
    v.upload([Waypoint(20.0, 10.0, speed_mps=0.5)])
    v.start()
    for _ in range(3000):
        if v.state is not State.RUNNING:
            break
        v.advance(0.1)
    assert v.state is State.COMPLETED
    accept = STOP_RADIUS_M if stops else model.accept_radius_m
    assert math.hypot(v.n + 2.0 - 20.0, v.e - 1.0 - 10.0) <= accept + 1e-9
    assert math.hypot(v.n - 18.0, v.e - 11.0) <= accept + 1e-9


def _fly(v: Vehicle, limit_s: float = 600.0) -> tuple[float, list[float]]:
    """Seconds until the list is done, and the vehicle's speed (m/s) at each waypoint."""
    at: list[float] = []
    v.on_reached = lambda i: at.append(v.speed)
    v.start()
    t = 0.0
    while v.state is State.RUNNING and t < limit_s:
        v.advance(0.1)
        t += 0.1
    assert v.state is State.COMPLETED
    return t, at


STRAIGHT = [Waypoint(10.0 * k, 0.0, speed_mps=0.5) for k in range(1, 5)]


def test_a_vehicle_that_stops_at_waypoints_reaches_each_at_rest() -> None:
    """ArduSub's AUTO: every waypoint is reached at rest, even along a straight line (each
    stop costs about speed / acceleration: 2 s at 0.5 m/s and 0.25 m/s2); a steered
    stretch is flown through."""
    zeno = Vehicle(_flat, 0.0, 0.0)
    zeno.upload(STRAIGHT)
    t_zeno, at_zeno = _fly(zeno)
    stops = Vehicle(_flat, 0.0, 0.0, model=VehicleModel(stop_at_waypoints=True))
    stops.upload(STRAIGHT)
    t_stops, at_stops = _fly(stops)
    assert min(at_zeno[:-1]) == pytest.approx(0.5)
    assert max(at_stops) <= 0.15  # from 0.5 m/s: at rest but for the last 0.1 s step
    assert math.hypot(stops.n - 40.0, stops.e) <= 0.3
    assert 3 * 1.5 < t_stops - t_zeno < 3 * 2.5
    steered = Vehicle(_flat, 0.0, 0.0, model=VehicleModel(stop_at_waypoints=True))
    steered.upload(STRAIGHT, steered=True)
    assert _fly(steered)[0] == pytest.approx(t_zeno)
    # A list that begins where the vehicle stands.
    here = Vehicle(_flat, 0.0, 0.0, model=VehicleModel(stop_at_waypoints=True))
    here.upload([Waypoint(0.0, 0.0), *STRAIGHT[:1]])
    assert _fly(here)[1][0] == 0.0


def test_a_vehicle_that_stops_at_waypoints_holds_its_track_in_a_current() -> None:
    """Its autopilot heads into the current so that it goes over ground for the waypoint,
    and reaches each at rest even where the current is stronger than its creep (a vehicle
    steering for the waypoint itself was set past it and never reached it)."""
    v = Vehicle(_flat, 0.0, 0.0, model=VehicleModel(stop_at_waypoints=True))
    v.current_ne_mps = (0.0, 0.15)  # across the line
    v.upload(STRAIGHT)
    at: list[float] = []
    worst = 0.0
    v.on_reached = lambda i: at.append(v.speed)
    v.start()
    t = 0.0
    while v.state is State.RUNNING and t < 400:
        v.advance(0.1)
        worst = max(worst, abs(v.e))
        t += 0.1
    assert v.state is State.COMPLETED and len(at) == 4
    assert worst < 0.5 and t < 130  # 40 m at 0.5 m/s is 80 s; 4 stops, the crab angle


@pytest.mark.parametrize("holds", [True, False])
def test_an_autopilot_holds_its_track_in_a_current_and_zeno_is_set_off_it(holds: bool) -> None:
    """An autopilot's position controller (``holds_track``: ArduPilot in the simulator and
    the sitl stub) crabs into a cross current and flies through its waypoints without
    stopping; Zeno heads through the water for each and is set off the line."""
    v = Vehicle(_flat, 0.0, 0.0)
    v.holds_track = holds
    v.current_ne_mps = (0.0, 0.15)  # across the line
    v.upload(STRAIGHT)
    v.start()
    worst, t = 0.0, 0.0
    while v.state is State.RUNNING and t < 400:
        v.advance(0.1)
        worst = max(worst, abs(v.e))
        t += 0.1
    assert v.state is State.COMPLETED
    assert (worst < 0.5) == holds, worst


def test_a_slow_turner_stopping_at_a_corner_does_not_orbit_it() -> None:
    """At 10 deg/s a 90 degree corner onto a 3 m leg leaves the next waypoint inside the
    turning circle of a vehicle setting off at once: it circled the waypoint for 36 s
    (a whole turn) at every corner of a lawnmower's first minute."""
    model = VehicleModel(max_turn_rate_dps=10.0, stop_at_waypoints=True)
    corners = [
        Waypoint(10.0, 0.0, speed_mps=0.5),
        Waypoint(10.0, 3.0, speed_mps=0.5),
        Waypoint(13.0, 3.0, speed_mps=0.5),
        Waypoint(13.0, 6.0, speed_mps=0.5),
    ]
    v = Vehicle(_flat, 0.0, 0.0, model=model)
    v.upload(corners)
    t, at = _fly(v)
    # 19 m at 0.5 m/s is 38 s; three 90 degree turns on the spot at 10 deg/s, 27 s more.
    assert len(at) == 4 and t < 38 + 27 + 20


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


def test_a_guided_sub_closes_on_its_moving_target_sideways_in_a_current() -> None:
    """A GUIDED position and velocity (ArduSub's vectored frame): the vehicle, 1 m off the
    target's line and facing away from where it goes, is drawn onto the line at
    GUIDED_POS_P while it goes the target's way at its speed, across a current; turned
    at no more than the guided acceleration limit."""
    v = Vehicle(_flat, 0.0, -1.0, yaw_rad=math.pi)
    v.current_ne_mps = (0.0, 0.1)
    v.guide(0.0, 0.0, 0.5, 0.0, 2.0)
    assert v.state is State.RUNNING and not v.mission
    off, speeds, t = [], [], 0.0
    gn, ge = v.ground_velocity_ne_mps()
    steps = []
    while t < 20.0:
        v.advance(0.1)
        t += 0.1
        n, e = v.ground_velocity_ne_mps()
        steps.append(math.hypot(n - gn, e - ge) / 0.1)
        gn, ge = n, e
        off.append(abs(v.e))
        speeds.append(n)
    a = GUIDED_ACCEL_FACTOR * v.model.max_accel_mps2
    assert max(steps) <= a + 1e-9
    assert off[-1] < 0.05 and abs(speeds[-1] - 0.5) < 0.02
    assert abs(v.n - 0.5 * t) < 0.5  # with the target, not behind it
    assert v.depth == pytest.approx(2.0)
    # Told nothing more, it follows until halted (the autopilot's time-out), then stands.
    v.halt()
    assert v.guided is None
    for _ in range(100):
        v.advance(0.1)
    assert v.speed == 0.0


def test_a_straight_stretch_flown_at_once_is_where_the_steps_take_it() -> None:
    def vehicle() -> Vehicle:
        v = Vehicle(_flat, 0.0, 0.0, yaw_rad=0.4)
        v.upload([Waypoint(150.0, 20.0, speed_mps=0.5), Waypoint(150.0, 90.0, speed_mps=0.5)])
        v.start()
        return v

    steps, fast = vehicle(), vehicle()
    assert fast.straight_steps(0.1) == 0  # turning onto the leg, then speeding up
    t = 0
    while fast.straight_steps(0.1) < 2:
        fast.advance(0.1)
        steps.advance(0.1)
        t += 1
    assert t < 400
    k = fast.straight_steps(0.1)
    # The leg's end within two steps' travel of its acceptance radius is flown step by step.
    left = math.hypot(150.0 - fast.n, 20.0 - fast.e) - fast.model.accept_radius_m
    assert 0 <= left - k * 0.05 < 3 * 0.05
    n, e = fast.cruise(k, 0.1)
    for i in range(k):
        steps.advance(0.1)
        assert math.hypot(steps.n - n[i], steps.e - e[i]) < 1e-8
    assert (fast.n, fast.e) == (n[-1], e[-1]) and fast.index == steps.index == 0
    assert fast.straight_steps(0.1) == 0  # the waypoint is reached step by step
    while fast.index == 0:
        fast.advance(0.1)
        steps.advance(0.1)
    assert steps.index == 1 and math.hypot(steps.n - fast.n, steps.e - fast.e) < 1e-8


def test_nothing_is_flown_at_once_in_a_current_or_stopping_at_waypoints() -> None:
    for current, stops in (((0.05, 0.0), False), ((0.0, 0.0), True)):
        v = Vehicle(_flat, 0.0, 0.0, model=VehicleModel(stop_at_waypoints=stops))
        v.current_ne_mps = current
        v.upload([Waypoint(300.0, 0.0, speed_mps=0.5)])
        v.start()
        for _ in range(600):
            v.advance(0.1)
            assert v.straight_steps(0.1) == 0


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.booleans(),
    st.booleans(),
)
def test_a_flight_in_still_water_strays_no_farther_than_the_wander_bound(
    seed: int, stops: bool, steered: bool
) -> None:
    """The planner skips the model flight of a list whose line keeps this bound inside the
    area (estimate.excursion_leg_m): any start (heading, speed up to 1.5 x the list's),
    any model, legs of any length and angle."""
    rng = np.random.default_rng(seed)
    model = VehicleModel(
        max_turn_rate_dps=float(rng.uniform(8, 45)),
        max_accel_mps2=float(rng.uniform(0.08, 0.6)),
        accept_radius_m=float(rng.uniform(0.2, 2.5)),
        stop_at_waypoints=stops,
    )
    cruise = float(rng.uniform(0.2, 2.0))
    count = int(rng.integers(1, 7))
    pts = rng.uniform(-1.0, 1.0, (count, 2)) * float(rng.uniform(0.5, 80.0))
    speeds = rng.uniform(0.3, 1.0, count) * cruise
    v = Vehicle(_flat, 0.0, 0.0, yaw_rad=float(rng.uniform(-math.pi, math.pi)), model=model)
    v.speed = float(rng.uniform(0.0, 1.5 * cruise))
    fastest = max(v.speed, float(speeds.max()))
    v.steer(
        [Waypoint(a, b, speed_mps=s) for (a, b), s in zip(pts, speeds, strict=True)],
        steered=steered,
    )
    track = []
    for _ in range(60000):
        if v.state is not State.RUNNING:
            break
        v.advance(0.1)
        track.append((v.n, v.e))
    line = shapely.LineString([(0.0, 0.0), *map(tuple, pts)])
    strayed = float(shapely.distance(line, shapely.points(np.array(track))).max())
    assert strayed <= model.wander_bound_m(fastest, 0.1) / 1.25
