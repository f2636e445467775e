"""The in-process link: the planner commands the vehicle stub by direct calls."""

from __future__ import annotations

from collections.abc import Sequence

from zenomission.mission import Waypoint
from zenomission.sim.vehicle import Vehicle


class InProcessLink:
    """Mission-manager commands straight to a :class:`Vehicle`; refusals raise CommandRefused."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle

    def state(self) -> str:
        """The mission manager's state name."""
        return self.vehicle.state_name

    def upload(self, waypoints: Sequence[Waypoint]) -> None:
        """Upload a waypoint list (IDLE -> READY)."""
        self.vehicle.upload(waypoints)

    def start(self) -> None:
        """Start or resume (READY/PAUSED -> RUNNING)."""
        self.vehicle.start()

    def pause(self) -> None:
        """Pause (RUNNING -> PAUSED)."""
        self.vehicle.pause()

    def delete(self) -> None:
        """Delete the mission (PAUSED/COMPLETED -> IDLE)."""
        self.vehicle.delete()
