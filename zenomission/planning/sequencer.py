"""Replacing the vehicle's list the way Zeno's mission manager allows: pause -> delete ->
upload -> start.

One command at a time, chosen from the state last heard, each sent once per state (the
report's repeated-upload bug stretched a mission to 1 h 40 min) and sent again only
after a retry time without the state changing. The retry time follows the round trip
the link shows (two round trips, at least ``min_retry_s``).

Whatever happens, the next command comes from the state the vehicle reports, so a
refusal or an unexpected state (a short list already COMPLETED when the pause arrives)
is acted on, not fought: a COMPLETED list is deleted, a READY one started. A command
that does not change the state after ``max_tries`` sends is reported, and the planner
re-plans from where the vehicle is (:attr:`Sequencer.stalled`); a vehicle that follows
no command for ``give_up_s`` makes the sequencer give up (:attr:`Sequencer.failure`),
quoting what the vehicle last said.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Final, Protocol

from zenomission.mission import Waypoint
from zenomission.planning.command import CommandStats

#: States in which the vehicle is not flying a list.
STANDING: Final = ("IDLE", "READY", "PAUSED")


class Link(Protocol):
    """Zeno's mission manager as a planner reaches it (in process, MAVLink or ROS)."""

    def state(self) -> str: ...
    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None: ...
    def start(self) -> None: ...
    def pause(self) -> None: ...
    def delete(self) -> None: ...


class Sequencer:
    """The :class:`~zenomission.planning.command.Commander` of Zeno's mission manager."""

    def __init__(
        self,
        link: Link,
        log: Callable[[str], None],
        min_retry_s: float = 1.0,
        max_tries: int = 5,
        give_up_s: float = 45.0,
        stall_s: float = 10.0,
        clock: Callable[[], float] | None = None,
    ) -> None:
        self.link = link
        #: The vehicle's time now (s): a ground station that blocks on a command must not
        #: measure its cost on a clock that stood still meanwhile.
        self.clock = clock
        self.log = log
        self.min_retry_s = min_retry_s
        self.max_tries = max_tries
        self.give_up_s = give_up_s
        self.stall_s = stall_s
        self.stats = CommandStats()
        self.failure: str | None = None
        self.pending: tuple[Waypoint, ...] | None = None
        self.steer = False
        self.current: tuple[Waypoint, ...] = ()
        self.uploaded = False
        self.started = False
        self.asked_t = 0.0
        #: (command, state when sent, time sent, tries in that state)
        self.last: tuple[str, str, float, int] | None = None
        self.srtt_s = 0.5
        self._state_seen = link.state()
        self._trouble_since: float | None = None
        self._standing_since: float | None = None
        self.t_s = 0.0

    # --- the Commander interface ------------------------------------------------------------
    @property
    def busy(self) -> bool:
        """True while a new list is on its way."""
        return self.pending is not None

    @property
    def completed(self) -> bool:
        """The vehicle flew the current list to its end."""
        return self.pending is None and self.link.state() == "COMPLETED"

    @property
    def stalled(self) -> bool:
        """The vehicle stopped flying our list by itself (someone paused or deleted it) and
        has stood for ``stall_s``: the planner should re-plan from where it is."""
        return (
            self.pending is None
            and self._standing_since is not None
            and self.t_s - self._standing_since > self.stall_s
        )

    def state_name(self) -> str:
        """The mission manager's state as last heard."""
        return self.link.state()

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Ask for ``waypoints`` to become the running list."""
        self.pending = tuple(waypoints)
        self.steer = steer
        self.uploaded = False
        self.started = False
        self.last = None
        self.asked_t = self.t_s
        self._standing_since = None

    def replace_cost_s(self) -> float:
        """Mean vehicle seconds (s) from asking for a list to flying it."""
        return self.stats.mean_latency_s(4 * self.srtt_s)

    def notice_s(self) -> float:
        """A round trip (s): Zeno stands from the pause to the start whenever the new list is
        asked for, so asking sooner only throws away the end of the list flown."""
        return self.srtt_s

    def lead_m(self, speed_mps: float) -> float:
        """Zeno flies its list to the last waypoint: no lead needed (m)."""
        return 0.0

    def step(self, t_s: float) -> None:
        """Send the command that is due (several in a row when the link answers at once)."""
        self.t_s = max(self.t_s, t_s)
        self._watch_state()
        for _ in range(5):
            before = self.link.state()
            if not self._step_once() or self.link.state() == before:
                return
            self._watch_state()

    def idle_step(self, t_s: float) -> bool:
        """:meth:`step` at ``t_s`` (s) when nothing can be due: no list on its way, nothing
        standing, the vehicle heard RUNNING as before (no answer to take in). True if so,
        and the step taken; False, with nothing changed, when :meth:`step` must run."""
        if self.pending is not None or self._standing_since is not None:
            return False
        state = self.link.state()
        if state != "RUNNING" or state != self._state_seen:
            return False
        self.t_s = max(self.t_s, t_s)
        return True

    # --- inside ---------------------------------------------------------------------------------
    def _watch_state(self) -> None:
        state = self.link.state()
        if state != self._state_seen:
            if self.last is not None and self.last[1] == self._state_seen:
                # The answer to the last command: a round-trip sample.
                sample = self.t_s - self.last[2]
                self.srtt_s = 0.8 * self.srtt_s + 0.2 * max(sample, 0.0)
            self._state_seen = state
            self._trouble_since = None
        if self.pending is None and self.started and state in STANDING:
            if self._standing_since is None:
                self._standing_since = self.t_s
        elif self.pending is None:
            self._standing_since = None

    def _step_once(self) -> bool:
        """Send at most one command; True if one was sent."""
        if self.pending is None:
            return False
        busy = getattr(self.link, "busy", None)
        if busy is not None and busy():
            # The ground station waits for an upload in progress; retries count from its end.
            if self.last is not None:
                self.last = (self.last[0], self.last[1], self.t_s, self.last[3])
            return False
        state = self.link.state()
        # Done once our list runs; a short one may already be COMPLETED when next heard.
        if self.started and state in ("RUNNING", "COMPLETED"):
            now = max(self.t_s, self.clock()) if self.clock is not None else self.t_s
            self.stats.replacements.append((self.asked_t, now))
            self.current = self.pending
            self.pending = None
            self.last = None
            return False
        command = {
            "RUNNING": "pause",
            "PAUSED": "delete",
            "COMPLETED": "delete",
            "IDLE": "upload",
            # A READY list that is not ours cannot be deleted (the state machine has no
            # READY -delete->): start it, and it is paused and deleted at the next steps.
            "READY": "start",
        }.get(state)
        if command is None:
            return False  # a state we do not know yet (no status heard): wait
        tries = 0
        if self.last is not None and self.last[:2] == (command, state):
            if self.t_s - self.last[2] < self._retry_s():
                return False
            tries = self.last[3]
            if tries >= self.max_tries:
                self._trouble(command, state, tries)
                if self.failure is not None:
                    return False
                tries = 0
        if self._trouble_since is None and tries > 0:
            self._trouble_since = self.last[2] if self.last else self.t_s
        self.last = (command, state, self.t_s, tries + 1)
        self.stats.commands += 1
        if command == "upload":
            self.link.upload(self.pending, steered=self.steer)
            self.uploaded = True
            self.stats.uploads += 1
            self.stats.upload_times.append((self.t_s, self.steer))
            self.log(f"upload {len(self.pending)} waypoints")
        else:
            getattr(self.link, command)()
            self.log(command)
            if command == "start" and self.uploaded:
                self.started = True
        return True

    def _retry_s(self) -> float:
        # Two round trips: over 48 lossy missions (10 % lost, 0.6-2 s round trips) three
        # took the vehicle more than 1 m into the patch 7 times, two 2 times, 1.5 4 times.
        return max(self.min_retry_s, 2.0 * self.srtt_s)

    def _trouble(self, command: str, state: str, tries: int) -> None:
        """``tries`` sends of ``command`` left the vehicle in ``state``: say so, and give up
        once the vehicle has followed no command for ``give_up_s``."""
        said = getattr(self.link, "last_said", None)
        since = self._trouble_since if self._trouble_since is not None else self.t_s
        if self.t_s - since >= self.give_up_s:
            self.failure = (
                f"the vehicle has followed no command for {self.t_s - since:.0f} s "
                f"({command} sent {tries} times in state {state})"
                + (f"; it said: {said}" if said else "")
            )
            self.log(f"giving up: {self.failure}")
            return
        self.log(
            f"{command} sent {tries} times and the vehicle stays {state}: re-reading its state"
            + (f" (it said: {said})" if said else "")
        )
        refresh = getattr(self.link, "refresh", None)
        if refresh is not None:
            refresh()
