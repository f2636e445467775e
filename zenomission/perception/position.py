"""The planner's estimate of where the vehicle is, from the positions it reports.

A reported position is wrong by a bias (which nothing here can see), a random walk (the
same), and white noise on each fix, which a filter can take out: a constant-velocity
Kalman filter per axis (north, east), its process noise a white acceleration of
``ACCEL_STD_MPS2``, its measurement noise estimated from the fixes themselves (the mean
square of the innovations less what the filter expects of them). Fixes whose estimated noise
is under ``MIN_NOISE_M`` are returned as they are; with 0.5 m of
noise on each fix at 10 Hz it keeps about a third of it.

:class:`CurrentEstimate` tells the water's velocity from the same track: over ground
against through the water (the heading times the cruise speed while the vehicle runs
straight, nothing while it stands without thrust).
"""

from __future__ import annotations

import math
from typing import Final

#: The white acceleration (m/s2, standard deviation) the vehicle's motion is allowed.
ACCEL_STD_MPS2: Final = 0.3
#: The innovations' mean square is an exponential mean over about 1 / this many fixes.
NOISE_RATE: Final = 0.02
#: Fixes noisier than this (m) are filtered; cleaner ones (an autopilot's own estimate,
#: GPS steps at a lower rate than the messages) are passed on as they are.
MIN_NOISE_M: Final = 0.15
#: A fix this long (s) after the last starts the filter afresh.
RESTART_S: Final = 2.0


class PositionFilter:
    """Filters reported (north, east) positions (m) taken at increasing times (s).

    Both axes see the same times and noises, so they share one covariance; plain floats,
    as it runs on every fix."""

    def __init__(self) -> None:
        self.t_s: float | None = None
        self.n, self.e, self.vn, self.ve = 0.0, 0.0, 0.0, 0.0
        self.p00, self.p01, self.p11 = 0.0, 0.0, 0.0  # m2, m2/s, m2/s2
        #: The fixes' noise variance (m2), as estimated.
        self.noise_var_m2 = 0.0
        self._innov_ms = 0.0

    def update(self, t_s: float, n_m: float, e_m: float) -> tuple[float, float]:
        """Take a fix and return the filtered (north, east) position (m)."""
        last = self.t_s
        if last is None or t_s - last > RESTART_S or t_s <= last:
            if last is None or t_s - last > RESTART_S:
                self.n, self.e, self.vn, self.ve = n_m, e_m, 0.0, 0.0
                self.p00, self.p01, self.p11 = max(self.noise_var_m2, 1e-6), 0.0, 1.0
                self.t_s = t_s
            return self.n, self.e
        dt = t_s - last
        self.t_s = t_s
        q = ACCEL_STD_MPS2 * ACCEL_STD_MPS2
        # Predict: x = F x, P = F P F' + Q, F = [[1, dt], [0, 1]].
        n, e = self.n + dt * self.vn, self.e + dt * self.ve
        p00 = self.p00 + 2 * dt * self.p01 + dt * dt * self.p11 + q * dt**3 / 3
        p01 = self.p01 + dt * self.p11 + q * dt * dt / 2
        p11 = self.p11 + q * dt
        dn, de = n_m - n, e_m - e
        self._innov_ms += NOISE_RATE * (0.5 * (dn * dn + de * de) - self._innov_ms)
        self.noise_var_m2 = max(0.0, self._innov_ms - p00)
        s = p00 + max(self.noise_var_m2, 1e-8)
        k0, k1 = p00 / s, p01 / s
        self.n, self.e = n + k0 * dn, e + k0 * de
        self.vn, self.ve = self.vn + k1 * dn, self.ve + k1 * de
        self.p00, self.p01, self.p11 = (1 - k0) * p00, (1 - k0) * p01, p11 - k1 * p01
        if self.noise_var_m2 < MIN_NOISE_M**2:
            return n_m, e_m  # fixes as good as an autopilot's filtered ones: as they are
        return self.n, self.e

    @property
    def velocity_ne_mps(self) -> tuple[float, float]:
        """The filtered velocity over ground (north, east m/s)."""
        return self.vn, self.ve

    @property
    def noise_std_m(self) -> float:
        """The fixes' noise (m, standard deviation), as estimated."""
        return math.sqrt(self.noise_var_m2)


#: The current estimate is an exponential mean over this long (s) of samples.
CURRENT_TIME_S: Final = 30.0
#: A vehicle without thrust is sampled after it has stood this long (s).
STAND_S: Final = 4.0
#: A sample is taken only while the heading turns slower than this (rad/s).
STRAIGHT_RAD_S: Final = 0.05


class CurrentEstimate:
    """The water's velocity (north, east m/s), from the filtered track: while the vehicle
    stands without thrust, its velocity over ground; while it runs straight, its velocity
    over ground less ``cruise_mps`` along its heading. ``trust_s`` says how many seconds
    of samples it holds (0: none yet)."""

    def __init__(self, cruise_mps: float) -> None:
        self.cruise_mps = cruise_mps
        self.ne_mps = (0.0, 0.0)
        self.trust_s = 0.0
        self._last: tuple[float, float] | None = None  # t s, yaw rad
        self._standing_since: float | None = None

    def update(
        self, t_s: float, ground_ne_mps: tuple[float, float], yaw_rad: float, thrust: bool
    ) -> None:
        """One navigation fix: time (s), velocity over ground (north, east m/s), heading
        (rad clockwise from north), whether the vehicle is driving itself through the water."""
        last, self._last = self._last, (t_s, yaw_rad)
        if last is None or t_s <= last[0] or t_s - last[0] > 1.0:
            return
        dt = t_s - last[0]
        turn = abs((yaw_rad - last[1] + math.pi) % (2 * math.pi) - math.pi) / dt
        if thrust and turn > STRAIGHT_RAD_S:
            self._standing_since = None
            return
        if not thrust:
            # Stopping takes seconds: only a vehicle that has stood a while drifts freely.
            if self._standing_since is None:
                self._standing_since = t_s
            if t_s - self._standing_since < STAND_S:
                return
        else:
            self._standing_since = None
        if thrust:
            if math.hypot(*ground_ne_mps) < 0.3 * self.cruise_mps:
                return  # starting or stopping: not at cruise
            sample = (
                ground_ne_mps[0] - self.cruise_mps * math.cos(yaw_rad),
                ground_ne_mps[1] - self.cruise_mps * math.sin(yaw_rad),
            )
        else:
            sample = ground_ne_mps
        self.trust_s += dt
        w = dt / min(CURRENT_TIME_S, self.trust_s)
        self.ne_mps = (
            self.ne_mps[0] + w * (sample[0] - self.ne_mps[0]),
            self.ne_mps[1] + w * (sample[1] - self.ne_mps[1]),
        )
