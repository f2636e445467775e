"""The seed tracker's geometry (O1 on the isosceles construction, theta in range) and loop."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from zenomission.params import Params
from zenomission.perception.maps import Maps
from zenomission.planning.seed import (
    THETAS_DEG,
    Window,
    could_reach,
    heading_change_rad,
    o1_point,
    o2_candidate,
)


@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(1.0, 3.0), st.floats(-math.pi, math.pi))
@settings(max_examples=100, deadline=None)
def test_o1_is_the_apex_of_an_isosceles_triangle(
    x: float, y: float, d: float, alpha: float
) -> None:
    o0 = (x, y)
    o2 = (x + d * math.cos(alpha), y + d * math.sin(alpha))
    win = Window(np.full((7, 7), 0.3), (3, 3), (0, 0), False)
    o1, theta, elbow = o1_point(o0, o2, win, 0.5, (1.0, 1.0))
    assert theta in THETAS_DEG and 120 <= theta <= 150
    a, b = math.dist(o0, o1), math.dist(o1, o2)
    assert math.isclose(a, b, rel_tol=1e-9)
    assert math.isclose(a, d / (2 * math.sin(math.radians(theta) / 2)), rel_tol=1e-9)
    # The apex angle at O1 is theta.
    v1 = np.subtract(o0, o1)
    v2 = np.subtract(o2, o1)
    cos_apex = float(v1 @ v2 / (np.linalg.norm(v1) * np.linalg.norm(v2)))
    assert math.isclose(math.degrees(math.acos(max(-1.0, min(1.0, cos_apex)))), theta, abs_tol=1e-6)
    assert elbow in ("up", "down")


def test_o1_prefers_the_highest_cell_not_above_o2() -> None:
    values = np.zeros((7, 7))
    values[5, 4] = 0.45  # below O2's 0.5: acceptable
    values[1, 4] = 0.9  # above O2: refused
    win = Window(values, (3, 3), (0, 0), False)
    o0, o2 = (3.0, 3.0), (3.0, 6.0)
    o1, _, elbow = o1_point(o0, o2, win, 0.5, (1.0, 1.0))
    assert (
        elbow == "down"
        or values[math.floor(o1[0] - 3 + 0.5) + 3, math.floor(o1[1] - 3 + 0.5) + 3] <= 0.5
    )


def test_o2_is_the_farthest_cell_on_the_band() -> None:
    values = np.zeros((4, 7))
    values[1, 3] = 0.62
    values[3, 6] = 0.61
    values[0, 3] = 0.5
    win = Window(values, (0, 3), (0, 0), False)
    (di, dj), value, on_band = o2_candidate(win, 0.6, 0.4, (1.0, 1.0))  # type: ignore[misc]
    assert (di, dj) == (3, 3) and value == 0.61 and on_band


def test_o2_falls_back_to_the_approach_band_maximum() -> None:
    values = np.zeros((4, 7))
    values[2, 2] = 0.45
    values[3, 3] = 0.45
    values[1, 1] = 0.41
    win = Window(values, (0, 3), (0, 0), False)
    cand = o2_candidate(win, 0.6, 0.4, (1.0, 1.0))
    assert cand is not None
    (di, dj), value, on_band = cand
    assert value == 0.45 and not on_band and (di, dj) == (3, 0)


def test_nothing_above_the_approach_level_is_no_candidate() -> None:
    win = Window(np.full((4, 7), 0.2), (0, 3), (0, 0), False)
    assert o2_candidate(win, 0.6, 0.4, (1.0, 1.0)) is None


def test_heading_change_sums_wrapped_turns() -> None:
    yaws = [math.radians(d) for d in range(0, 721, 30)]
    assert math.isclose(math.degrees(heading_change_rad(yaws)), 720.0, abs_tol=1e-9)
    assert math.isclose(heading_change_rad([3.0, -3.0]), 2 * math.pi - 6.0, abs_tol=1e-12)


@given(
    st.lists(
        st.tuples(st.floats(0, 70), st.floats(0, 95), st.floats(0, 100)), min_size=1, max_size=60
    ),
    st.floats(0.05, 0.95),
)
@settings(max_examples=60, deadline=None)
def test_no_product_cell_reaches_the_approach_level_unless_a_reading_could(
    lake: Params, readings: list[tuple[float, float, float]], approach: float
) -> None:
    """The seed skips its window while no reading could make a product cell reach
    sogliaAvvicinamento: that must never skip a window holding one."""
    maps = Maps(lake.area, lake.radius_m)
    for a, b, c in readings:
        maps.update(a, b, c)
    product = maps.product_window(0, maps.rows, 0, maps.cols)
    if not could_reach(maps.max_reading_pct, approach):
        assert product.max() < approach
    assert product.max() <= maps.max_reading_pct / 100.0 * (1 + 1e-12) + 1e-300
