"""What the vehicle reports against where it is: the navigation error of a run.

Reported position = true position + ``bias_m`` (a constant offset north, east: the lake
trial's GPS offset) + a random walk (each step ``walk_m_per_sqrt_s * sqrt(dt)`` per axis:
dead reckoning under water) + white noise (``noise_std_m`` per axis, fresh on each fix).
Drawn from the run's own generator, so the same seed gives the same errors.

The vehicle steers by its own estimate, as an autopilot does: it is wrong by the bias
and the walk (:attr:`NavErrorModel.steering_ne_m`), so a GPS offset moves the vehicle's
whole track against the plan. The white noise is on the fixes it reports only (an
autopilot's estimate is smoother than its fixes).
"""

from __future__ import annotations

import math

import numpy as np

from zenomission.sim.scenario import NavError

#: Normal draws are made this many at a time.
_BLOCK = 4096


class NavErrorModel:
    """The error (m north, east) of each navigation fix, in time order."""

    def __init__(self, error: NavError, rng: np.random.Generator) -> None:
        self.error = error
        self.rng = rng
        self._walk_n = 0.0
        self._walk_e = 0.0
        self._t_s: float | None = None
        self._normals: list[float] = []
        #: The slow part of the error (m north, east: the bias and the walk) as of the
        #: last fix: the error of the position the vehicle steers by.
        self.steering_ne_m = (error.bias_ne_m[0], error.bias_ne_m[1])

    def _normal(self) -> float:
        """One standard normal draw (drawn in blocks: the same stream for the same seed)."""
        if not self._normals:
            self._normals = self.rng.standard_normal(_BLOCK).tolist()[::-1]
        return self._normals.pop()

    def offset_ne_m(self, t_s: float) -> tuple[float, float]:
        """The error (m north, east) of the fix at ``t_s`` (s; call in time order)."""
        err = self.error
        if err.walk_m_per_sqrt_s > 0:
            dt = 0.0 if self._t_s is None else max(0.0, t_s - self._t_s)
            if dt > 0:
                step = err.walk_m_per_sqrt_s * math.sqrt(dt)
                self._walk_n += self._normal() * step
                self._walk_e += self._normal() * step
        self._t_s = t_s
        dn = err.bias_ne_m[0] + self._walk_n
        de = err.bias_ne_m[1] + self._walk_e
        self.steering_ne_m = (dn, de)
        if err.noise_std_m > 0:
            dn += self._normal() * err.noise_std_m
            de += self._normal() * err.noise_std_m
        return dn, de
