"""The record of an online run (``simulate``, ``fly``, ``ros``) and its JSON Lines log.

One record per sensor reading: ``t`` (s since the mission started), ``lat``, ``lon``
(deg: the vehicle's true position where the world is simulated, else what it reported),
``depth`` (m), ``yaw_deg``, ``state`` (the mission manager's, or the autopilot's mode),
``phase``, ``c`` (percent), ``wp`` (active waypoint index), then ``nav_lat``, ``nav_lon``
(what the planner was told) wherever that differs from the true position, and ``event``
where something happened. Numbers have fixed decimals, so the same run gives the same
bytes on every machine.

:class:`LogWriter` writes the log as the run goes: to ``FILE.part`` next to the log,
flushed at least once a second (of wall time), renamed to ``FILE`` when the run ends,
however it ends. A process killed outright leaves ``FILE.part`` with every record up to
the last second.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, TextIO

import numpy as np

from zenomission.errors import InputError, OutputExistsError
from zenomission.fileio import move_into_place
from zenomission.geo import ned2geodetic
from zenomission.params import Params
from zenomission.planning.planner import Planner
from zenomission.sim.field import Field
from zenomission.sim.scenario import Scenario

#: Earth's mean radius (m), to put a NED point back on the ellipsoid's surface.
_MEAN_RADIUS_M: Final = 6371008.8


@dataclass
class RunResult:
    """A run: columns of the log, the events, the planner's outcome, the world."""

    params: Params
    scenario: Scenario
    tracker: str
    seed: int
    t: list[float] = field(default_factory=list)
    n: list[float] = field(default_factory=list)
    e: list[float] = field(default_factory=list)
    depth: list[float] = field(default_factory=list)
    yaw: list[float] = field(default_factory=list)
    state: list[str] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    c: list[float] = field(default_factory=list)
    wp: list[int] = field(default_factory=list)
    #: What the planner was told, NED (m), for each record; empty when it was the truth.
    nav_n: list[float] = field(default_factory=list)
    nav_e: list[float] = field(default_factory=list)
    events: dict[int, list[str]] = field(default_factory=dict)
    event_list: list[tuple[float, str]] = field(default_factory=list)
    planner: Planner | None = None
    field_: Field | None = None
    timed_out: bool = False
    #: "SIGINT" (Ctrl-C) or "SIGTERM" if the run was interrupted, else None.
    interrupted: str | None = None
    #: Why the run ended before its mission did (a time limit, a refusing vehicle, a
    #: pilot taking over...); None for a mission flown to its end.
    stopped: str | None = None

    def __post_init__(self) -> None:
        # Not a dataclass field: compiled, a field with init=False would not get its default.
        self._arrays: tuple[int, np.ndarray, np.ndarray, np.ndarray] | None = None

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The records' ``t`` (s), ``n`` and ``e`` (NED m) as read-only numpy arrays, made
        once for as many records as there are (the scorer reads them many times)."""
        if self._arrays is None or self._arrays[0] != len(self.t):
            t, n, e = (np.array(c, dtype=float) for c in (self.t, self.n, self.e))
            for c in (t, n, e):
                c.setflags(write=False)
            self._arrays = (len(self.t), t, n, e)
        _, t, n, e = self._arrays
        return t, n, e

    def add(
        self,
        t_s: float,
        ne_m: tuple[float, float],
        depth_m: float,
        yaw_rad: float,
        state: str,
        phase: str,
        c_pct: float,
        wp: int,
        nav_ne_m: tuple[float, float] | None = None,
    ) -> int:
        """Append one record (NED north, east in m); returns its index."""
        self.t.append(t_s)
        self.n.append(ne_m[0])
        self.e.append(ne_m[1])
        self.depth.append(depth_m)
        self.yaw.append(yaw_rad)
        self.state.append(state)
        self.phase.append(phase)
        self.c.append(c_pct)
        self.wp.append(wp)
        if nav_ne_m is not None or self.nav_n:
            if not self.nav_n and len(self.t) > 1:  # the first record that differs
                self.nav_n.extend(self.n[:-1])
                self.nav_e.extend(self.e[:-1])
            nn, ne = nav_ne_m if nav_ne_m is not None else ne_m
            self.nav_n.append(nn)
            self.nav_e.append(ne)
        return len(self.t) - 1

    def attach(self, index: int, texts: list[str]) -> None:
        """Attach events to record ``index``."""
        if texts:
            self.events.setdefault(index, []).extend(texts)

    def latlon(self, lo: int = 0, hi: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Geodetic lat, lon (deg) of records ``lo``..``hi``, converted in one vectorised call."""
        return self._ll(self.n[lo:hi], self.e[lo:hi])

    def _ll(self, n_m: list[float], e_m: list[float]) -> tuple[np.ndarray, np.ndarray]:
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        d = (n * n + e * e) / (2 * _MEAN_RADIUS_M)  # back onto the ellipsoid surface
        lat, lon, _ = ned2geodetic(n, e, d, *self.params.area.frame.origin_ll_deg)
        return np.atleast_1d(lat), np.atleast_1d(lon)

    def lines(self, lo: int = 0, hi: int | None = None) -> list[str]:
        """Log lines of records ``lo``..``hi`` (see the module docstring)."""
        hi = len(self.t) if hi is None else hi
        if hi <= lo:
            return []
        lat, lon = self.latlon(lo, hi)
        has_nav = bool(self.nav_n)
        if has_nav:
            nav_lat, nav_lon = self._ll(self.nav_n[lo:hi], self.nav_e[lo:hi])
        yaw_deg = np.degrees(np.asarray(self.yaw[lo:hi]))
        out = []
        for i, k in enumerate(range(lo, hi)):
            line = (
                f'{{"t":{self.t[k]:.3f},"lat":{lat[i]:.9f},"lon":{lon[i]:.9f},'
                f'"depth":{self.depth[k]:.3f},"yaw_deg":{yaw_deg[i]:.2f},"state":"{self.state[k]}",'
                f'"phase":"{self.phase[k]}","c":{self.c[k]:.4f},"wp":{self.wp[k]}'
            )
            if has_nav and (self.nav_n[k] != self.n[k] or self.nav_e[k] != self.e[k]):
                line += f',"nav_lat":{nav_lat[i]:.9f},"nav_lon":{nav_lon[i]:.9f}'
            if k in self.events:
                line += ',"event":' + json.dumps("; ".join(self.events[k]))
            out.append(line + "}")
        return out

    def log_lines(self) -> list[str]:
        """The whole JSON Lines log, one record per sensor sample."""
        return self.lines()


class LogWriter:
    """Writes a run's log as it grows: ``path.part`` flushed at least every ``flush_s``
    seconds of wall time, renamed to ``path`` by :meth:`close` (an existing ``path`` is
    kept unless ``force``: :class:`~zenomission.errors.OutputExistsError`).

    The newest record is held back until the next one arrives (or :meth:`close`): events
    logged after it still go on it.
    """

    def __init__(self, path: str | os.PathLike[str], force: bool = False, flush_s: float = 1.0):
        self.path = Path(path)
        self.force = force
        self.flush_s = flush_s
        if self.path.exists() and not force:
            raise OutputExistsError(f"{self.path}: exists (use --force to overwrite it)")
        self.part = self.path.with_name(self.path.name + ".part")
        if self.part.exists() and not force:
            raise OutputExistsError(
                f"{self.part}: the log of an earlier run that did not end cleanly; "
                "move it away (or use --force to overwrite it)"
            )
        try:
            self._file: TextIO | None = open(self.part, "w", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise InputError(f"{self.part}: cannot be written ({exc.strerror})") from None
        self.written = 0
        self._next_flush = time.monotonic() + flush_s

    def update(self, result: RunResult, final: bool = False) -> None:
        """Write the records of ``result`` not yet written (all but the newest unless
        ``final``), and flush if a second has passed."""
        if self._file is None:
            return
        hi = len(result.t) if final else len(result.t) - 1
        now = time.monotonic()
        if hi > self.written and (final or now >= self._next_flush or hi - self.written >= 4096):
            self._file.write("".join(line + "\n" for line in result.lines(self.written, hi)))
            self.written = hi
        if final or now >= self._next_flush:
            self._file.flush()
            self._next_flush = now + self.flush_s

    def close(self, result: RunResult) -> Path:
        """Write the rest, fsync, and rename ``path.part`` to ``path``; returns ``path``."""
        if self._file is None:
            return self.path
        self.update(result, final=True)
        os.fsync(self._file.fileno())
        self._file.close()
        self._file = None
        move_into_place(self.part, self.path, self.force)
        return self.path

    def abandon(self) -> None:
        """Close without renaming (nothing worth keeping was written): the part is removed
        if it is empty."""
        if self._file is None:
            return
        self._file.close()
        self._file = None
        if self.written == 0:
            self.part.unlink(missing_ok=True)


def read_log(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records of a JSON Lines log (for tests and tools)."""
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
