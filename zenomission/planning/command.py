"""How the planner's waypoint lists reach a vehicle: the command model.

The planner decides *what* to fly: a list of waypoints, either a mission flown to its
end (exploration, sweeps, the return, a backup rectangle) or a steered stretch (approach,
circumnavigation), replaced as the tracker learns more. A :class:`Commander` decides
*how*: on Zeno's mission manager every replacement is pause -> delete -> upload ->
start (:class:`~zenomission.planning.sequencer.Sequencer`); on ArduPilot a mission is
flown in AUTO and a stretch is steered in GUIDED without stopping
(:mod:`zenomission.link.ardupilot`).

What a replacement costs (``replace_cost_s``: vehicle seconds between asking and flying
the new list) is measured by the commander, so that a tracker can plan stretches long
enough for the link it is on.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from zenomission.mission import Waypoint


@dataclass
class CommandStats:
    """What the commands cost, for the summary: counts, and replacement latencies (s)."""

    uploads: int = 0
    commands: int = 0
    refusals: int = 0
    #: (vehicle time asked, vehicle time the new list was flying) of each replacement.
    replacements: list[tuple[float, float]] = field(default_factory=list)
    #: Vehicle time (s) of each upload, and whether it carried a steered stretch.
    upload_times: list[tuple[float, bool]] = field(default_factory=list)

    def mean_latency_s(self, default: float) -> float:
        """Mean time (s) from asking for a list to flying it, over the last replacements."""
        recent = self.replacements[-8:]
        if not recent:
            return default
        return sum(b - a for a, b in recent) / len(recent)


class Commander(Protocol):
    """What the planner needs from a vehicle: fly this list, and say how it goes."""

    @property
    def stats(self) -> CommandStats:
        """What the commands cost so far."""

    @property
    def failure(self) -> str | None:
        """Why the commander gave up (the vehicle refuses everything, ...); None while it
        works."""

    @property
    def busy(self) -> bool:
        """True while a new list is on its way to the vehicle."""

    @property
    def completed(self) -> bool:
        """True when the vehicle has flown the current list to its end (and nothing is on
        its way)."""

    @property
    def stalled(self) -> bool:
        """True when the vehicle stopped flying the list by itself (someone paused or deleted
        it) and stands: the planner re-plans from where it is. False from a commander
        that cannot tell."""

    def state_name(self) -> str:
        """The vehicle's state for the log (the mission manager's, or the autopilot's mode)."""

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Make ``waypoints`` the list the vehicle flies; ``steer`` marks a stretch the
        tracker will replace before its end (flown without stopping where the vehicle can)."""

    def step(self, t_s: float) -> None:
        """Send what is due at vehicle time ``t_s`` (s)."""

    def replace_cost_s(self) -> float:
        """Vehicle seconds (s) a replacement is expected to take, measured."""

    def lead_m(self, speed_mps: float) -> float:
        """How far (m) ahead of the vehicle a steered stretch must still reach for the
        vehicle to keep its speed (a GUIDED target is set that far ahead)."""

    def notice_s(self) -> float:
        """Vehicle seconds (s) before a stretch runs out that its replacement must be asked
        for: what asking earlier saves (nothing, where every replacement stops the vehicle)."""


class Wrapped:
    """A commander in front of another (``inner``): everything is the inner one's but what
    a subclass changes (the guard clamps each list, the launch offset shifts it)."""

    def __init__(self, inner: Commander) -> None:
        self.inner = inner

    def replace(self, waypoints: Sequence[Waypoint], steer: bool = False) -> None:
        """Pass ``waypoints`` on to the inner commander."""
        self.inner.replace(waypoints, steer)

    @property
    def stats(self) -> CommandStats:
        """The wrapped commander's command statistics."""
        return self.inner.stats

    @property
    def failure(self) -> str | None:
        """Why the wrapped commander gave up (None while it works)."""
        return self.inner.failure

    @property
    def busy(self) -> bool:
        """True while a new list is on its way to the vehicle."""
        return self.inner.busy

    @property
    def completed(self) -> bool:
        """True when the vehicle has flown the current list to its end."""
        return self.inner.completed

    @property
    def stalled(self) -> bool:
        """True when the vehicle stopped flying the list by itself (see the inner commander)."""
        return self.inner.stalled

    def state_name(self) -> str:
        """The vehicle's state for the log."""
        return self.inner.state_name()

    def step(self, t_s: float) -> None:
        """Send what is due at vehicle time ``t_s`` (s)."""
        self.inner.step(t_s)

    def idle_stepper(self) -> Callable[[float], bool] | None:
        """The innermost commander's ``idle_step`` (a step when nothing can be due, see
        :meth:`Sequencer.idle_step`), looked up once: None for one that has none, or when
        a wrapper's own :meth:`step` does more than pass the step on."""
        if type(self).step is not Wrapped.step:
            return None
        if isinstance(self.inner, Wrapped):
            return self.inner.idle_stepper()
        idle = getattr(self.inner, "idle_step", None)
        return idle if callable(idle) else None

    def replace_cost_s(self) -> float:
        """Vehicle seconds (s) a replacement is expected to take, measured."""
        return self.inner.replace_cost_s()

    def lead_m(self, speed_mps: float) -> float:
        """How far ahead (m) a steered stretch must reach."""
        return self.inner.lead_m(speed_mps)

    def notice_s(self) -> float:
        """Vehicle seconds (s) ahead of a stretch's end to ask for its replacement."""
        return self.inner.notice_s()

    def __getattr__(self, name: str) -> Any:
        # What only one kind of commander has (the ArduPilot commander's ``vehicle``, ...).
        return getattr(self.inner, name)
