"""The tracker registry: ``--tracker`` choices come from here."""

from __future__ import annotations

from collections.abc import Callable

from zenomission.planning.backup_tracker import BackupTracker
from zenomission.planning.planner import EXPLORATIONS, Tracker
from zenomission.planning.robust import RobustTracker
from zenomission.planning.seed import SeedTracker

#: CLI name -> factory of a fresh tracker for one run.
TRACKERS: dict[str, Callable[[], Tracker]] = {
    "robust": RobustTracker,
    "backup": BackupTracker,
    "seed": SeedTracker,
}
DEFAULT_TRACKER = "robust"


def make_tracker(name: str, exploration: str | None = None) -> Tracker:
    """A fresh tracker ``name`` for one run, exploring with ``exploration`` (a name in
    :data:`EXPLORATIONS`) instead of its own default when given."""
    tracker = TRACKERS[name]()
    if exploration is not None:
        if exploration not in EXPLORATIONS:
            raise ValueError(f"unknown exploration {exploration!r}")
        tracker.exploration = exploration
    return tracker
