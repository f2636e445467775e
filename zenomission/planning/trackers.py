"""The tracker registry: ``--tracker`` choices come from here."""

from __future__ import annotations

from collections.abc import Callable

from zenomission.planning.backup_tracker import BackupTracker
from zenomission.planning.planner import Tracker
from zenomission.planning.robust import RobustTracker
from zenomission.planning.seed import SeedTracker

#: CLI name -> factory of a fresh tracker for one run.
TRACKERS: dict[str, Callable[[], Tracker]] = {
    "robust": RobustTracker,
    "backup": BackupTracker,
    "seed": SeedTracker,
}
DEFAULT_TRACKER = "robust"
