"""The planner's own position and the water's velocity, from what the vehicle reports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zenomission.perception.position import CurrentEstimate, PositionFilter


def circle(t: float) -> tuple[float, float]:
    """A vehicle going round a 10 m circle at 0.5 m/s (north, east m)."""
    return 10 * math.cos(0.05 * t), 10 * math.sin(0.05 * t)


def test_clean_fixes_pass_through_the_filter_unchanged() -> None:
    f = PositionFilter()
    for k in range(3000):
        n, e = circle(0.1 * k)
        assert f.update(0.1 * k, n, e) == pytest.approx((n, e), abs=1e-6)
    assert f.noise_std_m < 1e-3


def test_noisy_fixes_lose_most_of_their_noise_and_it_is_measured() -> None:
    rng = np.random.default_rng(4)
    f = PositionFilter()
    raw, filtered = [], []
    for k in range(6000):
        t = 0.1 * k
        n, e = circle(t)
        zn, ze = n + rng.normal(0, 0.5), e + rng.normal(0, 0.5)
        fn, fe = f.update(t, zn, ze)
        if k > 600:
            raw.append(math.hypot(zn - n, ze - e))
            filtered.append(math.hypot(fn - n, fe - e))
    assert np.sqrt(np.mean(np.square(filtered))) < 0.45 * np.sqrt(np.mean(np.square(raw)))
    assert f.noise_std_m == pytest.approx(0.5, rel=0.15)


def test_a_silence_restarts_the_filter_at_the_next_fix() -> None:
    f = PositionFilter()
    f.update(0.0, 0.0, 0.0)
    f.update(0.1, 0.05, 0.0)
    assert f.update(10.0, 30.0, 4.0) == (30.0, 4.0)


def test_the_current_is_told_from_a_straight_run_and_from_a_drifting_stop() -> None:
    current = (0.06, -0.08)
    est = CurrentEstimate(cruise_mps=0.5)
    yaw = math.radians(30)
    for k in range(1200):  # two minutes straight: ground = heading x cruise + current
        g = (0.5 * math.cos(yaw) + current[0], 0.5 * math.sin(yaw) + current[1])
        est.update(0.1 * k, g, yaw, thrust=True)
    assert est.ne_mps == pytest.approx(current, abs=1e-6) and est.trust_s > 100
    other = CurrentEstimate(cruise_mps=0.5)
    for k in range(600):  # standing without thrust: the ground velocity is the water's
        other.update(0.1 * k, current, 0.0, thrust=False)
    assert other.ne_mps == pytest.approx(current, abs=1e-6)
    assert other.trust_s == pytest.approx(60.0 - 4.0, abs=0.2)  # after it has stood 4 s


def test_turning_gives_no_sample() -> None:
    est = CurrentEstimate(cruise_mps=0.5)
    for k in range(600):
        yaw = 0.2 * 0.1 * k  # 0.2 rad/s
        est.update(0.1 * k, (0.5 * math.cos(yaw), 0.5 * math.sin(yaw)), yaw, thrust=True)
    assert est.trust_s == 0.0
