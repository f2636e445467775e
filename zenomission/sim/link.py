"""The simulator's own link to Zeno's mission manager: commands that cost a round trip.

A command the planner sends reaches the vehicle ``rtt_s / 2`` later (simulated seconds)
and takes effect there, or is refused; what the vehicle then says (its new state, or the
refusal) reaches the planner another ``rtt_s / 2`` later. A change the vehicle makes by
itself (RUNNING -> COMPLETED) is reported the same way, and the state is also reported
once a second, as the manager's ``mission_status`` is. Each command, and each report,
is lost with probability ``loss``, drawn from the run's own generator. So ``simulate``
charges a chatty planner what a real link charges it.

An upload is one message on ROS (a WaypointList). On MAVLink (``protocol: mavlink``)
the vehicle drives the mission protocol: it asks for each item in turn, so a list of N
waypoints reaches it ``rtt_s / 2 + N x rtt_s`` after MISSION_COUNT is sent, and each
exchange (request and item) that is lost costs the vehicle's re-request time, as the
``sitl`` stub and ArduPilot do: ``max(1.5 s, 1.5 rtt_s)`` the first time, then
``max(0.5 s, 1.5 rtt_s)``.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from zenomission.errors import CommandRefused
from zenomission.mission import Waypoint
from zenomission.sim.vehicle import Vehicle

#: The state is reported at this period (s) besides every change.
REPORT_PERIOD_S: Final = 1.0
#: The vehicle re-requests a lost mission item after this long (s), then RETRY_S, and
#: never sooner than 1.5 round trips (the ``sitl`` stub's values).
FIRST_RETRY_S: Final = 1.5
RETRY_S: Final = 0.5
#: How an upload travels: one message (ROS) or the MAVLink mission protocol.
PROTOCOLS: Final = ("ros", "mavlink")


def mission_transfer_s(count: int, rtt_s: float, lost: Callable[[], bool]) -> float:
    """Seconds (s) from MISSION_COUNT sent to the last of ``count`` items at the vehicle
    over the MAVLink mission protocol, at a round trip of ``rtt_s`` (s), ``lost()`` saying
    whether each message is lost: the vehicle asks for each item in turn and asks again
    after its re-request time when the request or the item is lost."""
    t_s = rtt_s / 2
    if lost():  # MISSION_COUNT: sent again after the same wait
        t_s += max(FIRST_RETRY_S, 1.5 * rtt_s)
    for _ in range(count):
        retry = max(FIRST_RETRY_S, 1.5 * rtt_s)
        while lost() or lost():  # the request or the item
            t_s += retry
            retry = max(RETRY_S, 1.5 * rtt_s)
        t_s += rtt_s
    return t_s


@dataclass(frozen=True)
class LinkModel:
    """A link's round trip (s, simulated), the probability that a message is lost, and
    how an upload travels (``ros``: one message; ``mavlink``: one exchange per item)."""

    rtt_s: float = 0.2
    loss: float = 0.0
    protocol: str = "ros"

    def __post_init__(self) -> None:
        if not (self.rtt_s >= 0 and self.rtt_s <= 60):
            raise ValueError(f"rtt_s is {self.rtt_s!r}: expected 0..60 s")
        if not (0 <= self.loss < 1):
            raise ValueError(f"loss is {self.loss!r}: expected 0 <= loss < 1")
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol is {self.protocol!r}: expected one of {PROTOCOLS}")


class SimLink:
    """Mission-manager commands to a :class:`Vehicle` through a :class:`LinkModel`.

    Call :meth:`deliver` at :meth:`next_due` (the run loop does). ``now()`` gives the
    simulated time (s); ``log(text)`` records what the planner hears (refusals).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        model: LinkModel,
        rng: np.random.Generator,
        now: Callable[[], float],
        log: Callable[[str], None],
    ) -> None:
        self.vehicle = vehicle
        self.model = model
        self.rng = rng
        self.now = now
        self.log = log
        self._seen = vehicle.state_name
        self._queue: list[tuple[float, int, str, Any]] = []
        self._seq = 0
        self._next_report = 0.0
        self._busy_until = -float("inf")
        #: The vehicle's last words (a GCS link's STATUSTEXT, which the sequencer quotes
        #: when it gives up on the vehicle); the simulated vehicle says none of its own.
        self.last_said: str | None = None
        previous = vehicle.on_state

        def changed(old: Any, new: Any) -> None:
            if previous is not None:
                previous(old, new)
            self._answer(self.now(), None)

        vehicle.on_state = changed

    # --- what the planner sees and sends -------------------------------------------------
    def state(self) -> str:
        """The mission manager's state as last heard (a round trip late)."""
        return self._seen

    def busy(self) -> bool:
        """True while a MAVLink upload is in progress: a ground station waits for its
        acknowledgement before it sends anything else."""
        return self.now() < self._busy_until

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        """Send a waypoint list (IDLE -> READY at the vehicle); ``steered``: a stretch the
        vehicle flies through (see :class:`~zenomission.sim.vehicle.Vehicle.upload`)."""
        self._send("upload", tuple(waypoints), steered)

    def start(self) -> None:
        """Send start (READY/PAUSED -> RUNNING)."""
        self._send("start")

    def pause(self) -> None:
        """Send pause (RUNNING -> PAUSED)."""
        self._send("pause")

    def delete(self) -> None:
        """Send delete (PAUSED/COMPLETED -> IDLE)."""
        self._send("delete")

    # --- the link's clock --------------------------------------------------------------------
    def next_due(self) -> float:
        """Simulated time (s) of the next delivery (inf if none is on its way)."""
        return self._queue[0][0] if self._queue else float("inf")

    def deliver(self, t_s: float) -> None:
        """Deliver everything due at or before ``t_s``; report the state if a period passed."""
        while self._queue and self._queue[0][0] <= t_s + 1e-12:
            t_due, _, kind, payload = heapq.heappop(self._queue)
            if kind == "command":
                self._apply(t_due, *payload)
            else:
                state, refusal = payload
                self._seen = state
                if refusal:
                    self.log(f"refused: {refusal}")
        if t_s >= self._next_report:
            self._next_report = t_s + REPORT_PERIOD_S
            self._answer(t_s, None)

    def _push(self, t_s: float, kind: str, payload: Any) -> None:
        self._seq += 1
        heapq.heappush(self._queue, (t_s, self._seq, kind, payload))

    def _lost(self) -> bool:
        return self.model.loss > 0 and bool(self.rng.random() < self.model.loss)

    def _send(self, command: str, *args: Any) -> None:
        if command == "upload" and self.model.protocol == "mavlink":
            t_s = self.now() + self._transfer_s(len(args[0]))
            self._busy_until = t_s + self.model.rtt_s / 2
            self._push(t_s, "command", (command, args))
        elif not self._lost():
            self._push(self.now() + self.model.rtt_s / 2, "command", (command, args))

    def _transfer_s(self, count: int) -> float:
        """Seconds from MISSION_COUNT sent to the last of ``count`` items at the vehicle."""
        return mission_transfer_s(count, self.model.rtt_s, self._lost)

    def _apply(self, t_s: float, command: str, args: tuple[Any, ...]) -> None:
        try:
            getattr(self.vehicle, command)(*args)
        except CommandRefused as exc:
            self._answer(t_s, str(exc))

    def _answer(self, t_s: float, refusal: str | None) -> None:
        if not self._lost():
            self._push(t_s + self.model.rtt_s / 2, "answer", (self.vehicle.state_name, refusal))
