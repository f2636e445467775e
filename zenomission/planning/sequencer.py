"""Replacing the vehicle's mission the way Zeno's mission manager allows: pause -> delete -> upload -> start.

One command at a time, each only once per state (the report's repeated-upload bug
stretched a mission to 1 h 40 min): the next command is sent only when the state the
previous one should have produced is seen, or after ``retry_s`` without a change.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

from zenomission.mission import Waypoint


class Link(Protocol):
    """What the planner needs from a vehicle link."""

    def state(self) -> str: ...
    def upload(self, waypoints: Sequence[Waypoint]) -> None: ...
    def start(self) -> None: ...
    def pause(self) -> None: ...
    def delete(self) -> None: ...


class Sequencer:
    """Drives the link from whatever state it is in to RUNNING a new waypoint list."""

    def __init__(self, link: Link, log: Callable[[str], None], retry_s: float = 3.0) -> None:
        self.link = link
        self.log = log
        self.retry_s = retry_s
        self.pending: tuple[Waypoint, ...] | None = None
        self.uploaded = False
        self.started = False
        self.last: tuple[str, str, float] | None = None  # (command, state when sent, time)

    @property
    def busy(self) -> bool:
        """True while a new mission is on its way."""
        return self.pending is not None

    def replace(self, waypoints: Sequence[Waypoint]) -> None:
        """Ask for ``waypoints`` to become the running mission."""
        self.pending = tuple(waypoints)
        self.uploaded = False
        self.started = False
        self.last = None

    def step(self, t_s: float) -> None:
        """Send the commands that are due; several in a row when the link answers at once."""
        for _ in range(5):
            before = self.link.state()
            if not self._step_once(t_s) or self.link.state() == before:
                return

    def _step_once(self, t_s: float) -> bool:
        """Send at most one command; True if one was sent."""
        if self.pending is None:
            return False
        state = self.link.state()
        # Done once our mission runs; a short one may already be COMPLETED when next seen.
        if self.started and state in ("RUNNING", "COMPLETED"):
            self.pending = None
            self.last = None
            return False
        if state == "RUNNING":
            command = "pause"
        elif state in ("PAUSED", "COMPLETED"):
            command = "delete"
        elif state == "IDLE":
            command = "upload"
        elif state == "READY":
            # A READY mission that is not ours cannot be deleted (the state machine has no
            # READY -delete->): start it, and it is paused and deleted at the next steps.
            command = "start"
        else:
            return False
        if (
            self.last is not None
            and self.last[:2] == (command, state)
            and t_s - self.last[2] < self.retry_s
        ):
            return False
        self.last = (command, state, t_s)
        if command == "upload":
            self.link.upload(self.pending)
            self.uploaded = True
            self.log(f"upload {len(self.pending)} waypoints")
        else:
            getattr(self.link, command)()
            self.log(command)
            if command == "start" and self.uploaded:
                self.started = True
        return True
