"""The sequencer (Zeno's mission manager as a commander): it acts on the state the vehicle
reports, re-syncs after a refusal or an unexpected COMPLETED, reports a stalled vehicle,
and gives up, quoting it, on a vehicle that follows no command. Driven through the
simulator's own link, with its round trip, on a simulated clock."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from zenomission.errors import CommandRefused
from zenomission.mission import Waypoint
from zenomission.planning.sequencer import Sequencer
from zenomission.sim.link import LinkModel, SimLink
from zenomission.sim.vehicle import State, Vehicle


def _flat(lat: float, lon: float) -> tuple[float, float]:
    return lat, lon  # 1 degree = 1 m: a toy frame for the stub


class Rig:
    """A vehicle, the simulator's link to it and a sequencer, on one clock (0.1 s steps)."""

    def __init__(
        self,
        rtt_s: float = 0.2,
        loss: float = 0.0,
        vehicle: Vehicle | None = None,
        protocol: str = "ros",
    ):
        self.t = 0.0
        self.vehicle = vehicle or Vehicle(_flat, 0.0, 0.0)
        self.events: list[str] = []
        self.link = SimLink(
            self.vehicle,
            LinkModel(rtt_s, loss, protocol),
            np.random.default_rng(1),
            lambda: self.t,
            self.events.append,
        )
        self.seq = Sequencer(self.link, self.events.append)

    def run(self, seconds: float, until: object = None) -> None:
        end = self.t + seconds
        while self.t < end - 1e-9:
            self.t = round(self.t + 0.1, 6)
            self.vehicle.advance(0.1)
            self.link.deliver(self.t)
            self.seq.step(self.t)
            if callable(until) and until():
                return


def waypoints(*points: tuple[float, float]) -> list[Waypoint]:
    return [Waypoint(n, e, speed_mps=0.5) for n, e in points]


def test_a_replacement_goes_pause_delete_upload_start_a_round_trip_each() -> None:
    rig = Rig(rtt_s=0.4)
    rig.seq.replace(waypoints((0.0, 20.0)))
    rig.run(5.0, until=lambda: not rig.seq.busy)
    assert rig.vehicle.state is State.RUNNING and not rig.seq.busy
    # Only the commands the state called for: upload then start (IDLE -> READY -> RUNNING).
    assert [e for e in rig.events if not e.startswith("refused")] == ["upload 1 waypoints", "start"]
    # Each answer comes a round trip later: two commands take at least 0.8 s.
    assert rig.seq.stats.replacements[0][1] >= 0.8 - 1e-9
    rig.events.clear()
    rig.seq.replace(waypoints((5.0, 5.0), (6.0, 6.0)))
    rig.run(5.0, until=lambda: not rig.seq.busy)
    assert rig.events == ["pause", "delete", "upload 2 waypoints", "start"]
    assert rig.seq.replace_cost_s() > 1.2  # four round trips of 0.4 s, measured


def test_a_mavlink_upload_costs_a_round_trip_per_item_and_is_not_sent_twice() -> None:
    points = [(float(k), 30.0) for k in range(12)]
    ros, mav = Rig(rtt_s=1.0), Rig(rtt_s=1.0, protocol="mavlink")
    for rig in (ros, mav):
        rig.seq.replace(waypoints(*points))
        rig.run(60.0, until=lambda rig=rig: not rig.seq.busy)
        assert rig.vehicle.state is State.RUNNING
    # ROS: upload and start, a round trip each. MAVLink: the vehicle asks for each of the
    # 12 items in turn, a round trip each, before it is READY.
    assert 2.0 - 1e-9 <= ros.seq.stats.replacements[0][1] < 3.5
    assert 13.5 - 1e-9 <= mav.seq.stats.replacements[0][1] < 16.0
    # The ground station waits for the transfer: one upload, not one per retry time.
    assert mav.seq.stats.uploads == 1
    assert mav.seq.replace_cost_s() > 4 * ros.seq.replace_cost_s()


def test_lost_mavlink_items_are_asked_for_again_at_the_vehicles_retry_time() -> None:
    clean, lossy = (Rig(1.0, loss, protocol="mavlink") for loss in (0.0, 0.3))
    for rig in (clean, lossy):
        rig.seq.replace(waypoints(*[(float(k), 30.0) for k in range(20)]))
        rig.run(200.0, until=lambda rig=rig: not rig.seq.busy)
        assert rig.vehicle.state is State.RUNNING and rig.seq.failure is None
    # About half the 20 exchanges lose their request or item; each costs 1.5 s or more.
    extra_s = lossy.seq.stats.replacements[0][1] - clean.seq.stats.replacements[0][1]
    assert extra_s > 8.0


def test_a_refused_pause_on_a_completed_list_is_acted_on_not_fought() -> None:
    rig = Rig(rtt_s=1.0)
    rig.seq.replace(waypoints((0.0, 0.6)))  # reached at once (1 m acceptance)
    rig.run(3.0, until=lambda: not rig.seq.busy)
    # The planner asks for a new list while it still thinks the old one runs.
    rig.run(0.5)
    assert rig.vehicle.state is State.COMPLETED
    rig.seq.replace(waypoints((0.0, 10.0)))
    rig.run(10.0, until=lambda: not rig.seq.busy and rig.vehicle.state is State.RUNNING)
    assert not rig.seq.busy and rig.vehicle.state is State.RUNNING
    assert rig.vehicle.mission[0][2].lon_deg == 10.0  # ours, not the old one
    assert not any("pause" in e and "refused" not in e for e in rig.events[-3:])


class _Scripted:
    """A link whose vehicle answers start with COMPLETED straight away (its RUNNING report
    was lost): what a short list over a lossy link looks like."""

    def __init__(self) -> None:
        self.now = "IDLE"
        self.sent: list[str] = []

    def state(self) -> str:
        return self.now

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        self.sent.append("upload")
        self.now = "READY"

    def start(self) -> None:
        self.sent.append("start")
        self.now = "COMPLETED"

    def pause(self) -> None:
        self.sent.append("pause")

    def delete(self) -> None:
        self.sent.append("delete")
        self.now = "IDLE"


def test_a_short_list_completed_before_running_was_heard_counts_as_flown() -> None:
    link = _Scripted()
    seq = Sequencer(link, lambda text: None)
    seq.replace(waypoints((0.0, 0.5)))
    for k in range(10):
        seq.step(0.1 * k)
    # COMPLETED right after our start: our list was flown, not an old one to delete.
    assert link.sent == ["upload", "start"]
    assert not seq.busy and seq.completed


def test_lost_commands_are_sent_again_after_a_few_round_trips() -> None:
    rig = Rig(rtt_s=0.2, loss=0.4)
    for k in range(5):
        rig.seq.replace(waypoints((float(k), 30.0)))
        rig.run(60.0, until=lambda: not rig.seq.busy)
        assert not rig.seq.busy and rig.vehicle.state is State.RUNNING
    assert rig.seq.stats.commands > 4 * 5  # some were lost and sent again
    assert rig.seq.failure is None


class _Locked(Vehicle):
    """A vehicle whose operator locked it: every command refused."""

    def _go(self, command: str) -> None:
        raise CommandRefused(command, self.state)

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        raise CommandRefused("upload", self.state)


def test_a_vehicle_that_follows_no_command_is_given_up_quoting_it() -> None:
    rig = Rig(vehicle=_Locked(_flat, 0.0, 0.0))
    rig.link.last_said = "vehicle locked by its operator"
    rig.seq.replace(waypoints((0.0, 10.0)))
    rig.run(120.0, until=lambda: rig.seq.failure is not None)
    assert rig.seq.failure is not None
    assert "followed no command" in rig.seq.failure
    assert "vehicle locked by its operator" in rig.seq.failure
    assert 45.0 <= rig.t <= 75.0  # not for ever, and not at the first refusal
    assert any("re-reading its state" in e for e in rig.events)


def test_a_vehicle_that_stops_flying_our_list_is_reported_stalled() -> None:
    rig = Rig()
    rig.seq.replace(waypoints((0.0, 50.0)))
    rig.run(5.0, until=lambda: not rig.seq.busy)
    rig.vehicle.pause()  # someone else: the stuck-PAUSED incident of the lake trial
    rig.run(5.0)
    assert not rig.seq.stalled
    rig.run(10.0)
    assert rig.seq.stalled
    rig.seq.replace(waypoints((0.0, 40.0)))
    assert not rig.seq.stalled


def test_an_idle_step_is_taken_only_when_a_step_would_do_nothing() -> None:
    rig = Rig()
    assert not rig.seq.idle_step(0.1)  # IDLE: nothing flown yet
    rig.seq.replace(waypoints((0.0, 20.0), (0.0, 40.0)))
    assert not rig.seq.idle_step(0.1)  # a list on its way
    rig.run(5.0, until=lambda: rig.seq.pending is None)
    assert rig.seq.pending is None and rig.link.state() == "RUNNING"
    commands = rig.seq.stats.commands
    assert rig.seq.idle_step(rig.t + 0.1) and rig.seq.t_s == rig.t + 0.1
    assert rig.seq.stats.commands == commands and not rig.seq.stalled
    rig.vehicle.pause()  # someone else pauses it: an answer to take in
    rig.t += 0.3
    rig.link.deliver(rig.t)
    assert rig.link.state() == "PAUSED" and not rig.seq.idle_step(rig.t)
    rig.seq.step(rig.t)  # the full step sees it
    assert not rig.seq.idle_step(rig.t + 0.1)  # standing: the stall clock runs
