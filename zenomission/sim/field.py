"""The pollutant field: a sum of rotated Gaussian blobs, capped at 100 percent.

Blob value at a point: ``peak * exp(-0.5 * ((u/s1)^2 + (v/s2)^2))`` with (u, v) the
metric offset from the centre along the major axis and its perpendicular. Positions
are NED north, east metres at the work area's origin; every blob drifts with the
scenario's ``drift`` (m/s north, east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from zenomission.geo import FastFrame, FloatArray
from zenomission.sim.scenario import Scenario


@dataclass(frozen=True)
class Field:
    """Blobs in NED metres: centres (K, 2) north/east, peaks (K,), sigmas (K, 2), headings (K,) rad."""

    centres_ne_m: FloatArray
    peaks_pct: FloatArray
    sigmas_m: FloatArray
    headings_rad: FloatArray
    drift_ne_mps: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def from_scenario(cls, scenario: Scenario, frame: FastFrame) -> Field:
        """The scenario's blobs in the NED frame of ``frame``."""
        centres = [frame.ll2ned(*b.center_ll_deg) for b in scenario.patches]
        return cls(
            centres_ne_m=np.array(centres, dtype=float).reshape(-1, 2),
            peaks_pct=np.array([b.peak_pct for b in scenario.patches], dtype=float),
            sigmas_m=np.array([b.sigma_m for b in scenario.patches], dtype=float).reshape(-1, 2),
            headings_rad=np.radians([b.heading_deg for b in scenario.patches]),
            drift_ne_mps=scenario.drift_ne_mps,
        )

    def centres_at(self, t_s: float) -> FloatArray:
        """Blob centres (K, 2) north/east (m) at time ``t_s`` (s)."""
        return self.centres_ne_m + np.array(self.drift_ne_mps) * t_s

    def value(self, n_m: ArrayLike, e_m: ArrayLike, t_s: float = 0.0) -> FloatArray:
        """Concentration (percent, 0..100) at NED points (any shape), at time ``t_s`` (s)."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        total = np.zeros(np.broadcast(n, e).shape)
        for (cn, ce), peak, (s1, s2), h in zip(
            self.centres_at(t_s), self.peaks_pct, self.sigmas_m, self.headings_rad, strict=True
        ):
            dn, de = n - cn, e - ce
            u = dn * math.cos(h) + de * math.sin(h)
            v = -dn * math.sin(h) + de * math.cos(h)
            total += peak * np.exp(-0.5 * ((u / s1) ** 2 + (v / s2) ** 2))
        return np.minimum(total, 100.0)

    def value_at(self, n_m: float, e_m: float, t_s: float = 0.0) -> float:
        """Concentration (percent) at one NED point: the scalar fast path of :meth:`value`."""
        total = 0.0
        dn0, de0 = self.drift_ne_mps[0] * t_s, self.drift_ne_mps[1] * t_s
        for k in range(len(self.peaks_pct)):
            dn = n_m - self.centres_ne_m[k, 0] - dn0
            de = e_m - self.centres_ne_m[k, 1] - de0
            h = self.headings_rad[k]
            ch, sh = math.cos(h), math.sin(h)
            u = (dn * ch + de * sh) / self.sigmas_m[k, 0]
            v = (-dn * sh + de * ch) / self.sigmas_m[k, 1]
            q = u * u + v * v
            if q < 200.0:  # exp(-100) is nothing
                total += self.peaks_pct[k] * math.exp(-0.5 * q)
        return float(min(total, 100.0))

    def value_track(self, n_m: ArrayLike, e_m: ArrayLike, t_s: ArrayLike) -> FloatArray:
        """Concentration (percent) at each (n, e, t) of a track (arrays of one length)."""
        n = np.asarray(n_m, dtype=float)
        e = np.asarray(e_m, dtype=float)
        t = np.asarray(t_s, dtype=float)
        total = np.zeros(n.shape)
        for (cn, ce), peak, (s1, s2), h in zip(
            self.centres_ne_m, self.peaks_pct, self.sigmas_m, self.headings_rad, strict=True
        ):
            dn = n - cn - self.drift_ne_mps[0] * t
            de = e - ce - self.drift_ne_mps[1] * t
            u = dn * math.cos(h) + de * math.sin(h)
            v = -dn * math.sin(h) + de * math.cos(h)
            total += peak * np.exp(-0.5 * ((u / s1) ** 2 + (v / s2) ** 2))
        return np.minimum(total, 100.0)
