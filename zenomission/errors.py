"""The small error hierarchy of zenomission.

Every error a user can cause derives from :class:`ZenoError`; the CLI turns it into a
message and exit status 1. Anything else escaping is a bug.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from zenomission.sim.vehicle import State


class ZenoError(Exception):
    """Base of every error zenomission raises on purpose (bad input, refused action)."""


class InputError(ZenoError):
    """A file or value given by the user cannot be used; the message says why."""


class OutputExistsError(ZenoError):
    """An output file exists and overwriting it was not allowed (no ``--force``)."""


class PlanningError(ZenoError):
    """No mission can be built from the given inputs; the message says why."""


class CommandRefused(ZenoError):
    """A mission-manager command that is not legal in the vehicle's current state.

    Here, not in ``sim/vehicle.py`` where it is raised: no exception class is defined in a
    module compiled by mypyc (see ``zenomission/native.py``)."""

    def __init__(self, command: str, state: State) -> None:
        super().__init__(f"{command} refused in state {state.value}")
        self.command = command
        self.state = state


class Terminated(KeyboardInterrupt):
    """SIGTERM, turned into an interruption (see ``cli.options.sigterm_as_interrupt``) so
    that a run ends the way Ctrl-C ends it: the vehicle held, the log kept."""


def interruption(exc: BaseException) -> str:
    """ "SIGTERM" for :class:`Terminated`, "SIGINT" for any other KeyboardInterrupt."""
    return "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
