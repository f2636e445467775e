"""The GUIDED steering geometry shared by fly and the simulator's ArduPilot."""

from __future__ import annotations

import numpy as np
import pytest

from zenomission.planning.steering import point_ahead


def test_the_point_ahead_goes_along_the_stretch_and_on_past_its_end() -> None:
    stretch = np.array([[0.0, 0.0], [0.0, 4.0], [4.0, 4.0]])
    target, unit = point_ahead(stretch, np.array([0.5, 1.0]), 1.0)
    assert target == pytest.approx([0.0, 2.0]) and unit == pytest.approx([0.0, 1.0])
    target, unit = point_ahead(stretch, np.array([0.0, 3.5]), 1.5)
    assert target == pytest.approx([1.0, 4.0]) and unit == pytest.approx([1.0, 0.0])
    target, unit = point_ahead(stretch, np.array([4.0, 4.0]), 2.0)
    assert target == pytest.approx([6.0, 4.0]) and unit == pytest.approx([1.0, 0.0])


def test_a_leg_of_no_length_gives_no_target_that_holds_the_vehicle() -> None:
    """A stretch that starts where the vehicle stands, at its own first point: the nearest
    leg had no direction, so the target was that point with no velocity, and a vehicle
    holding its position there stood for the rest of the loop (1800 s on the ArduPilot
    stub, now that it follows a position as ArduSub does)."""
    here = np.array([1.0, 1.0])
    stretch = np.array([here, here, [1.0, 5.0]])
    target, unit = point_ahead(stretch, here, 0.0)
    assert unit == pytest.approx([0.0, 1.0]) and target == pytest.approx(here)
    target, unit = point_ahead(np.array([here, here]), here, 1.0)
    assert target == pytest.approx(here) and unit == pytest.approx([0.0, 0.0])


def test_past_the_end_the_target_is_abreast_of_the_vehicle_not_behind_it() -> None:
    """A vehicle 1 m past a stretch's end was given the end as its position target with
    the velocity on: ArduSub's position controller pulled it back against that velocity,
    and it crept 1 m past the end, never within reach of it, for the rest of the loop."""
    stretch = np.array([[0.0, 0.0], [0.0, 4.0]])
    target, unit = point_ahead(stretch, np.array([0.2, 5.0]), 0.0)
    assert target == pytest.approx([0.0, 5.0]) and unit == pytest.approx([0.0, 1.0])


def test_a_vehicle_past_a_sharp_corner_is_sent_on_along_the_next_leg() -> None:
    """A V-shaped stretch overshot at its corner: the nearest point was the corner, with the
    first leg's direction, and the stub's ArduSub stood 1 m past it for 1800 s."""
    stretch = np.array([[-8.6, -20.62], [-8.19, -19.45], [-7.38, -20.39]])
    target, unit = point_ahead(stretch, np.array([-7.85, -18.5]), 0.0)
    leg = stretch[2] - stretch[1]
    assert target == pytest.approx(stretch[1]) and unit == pytest.approx(leg / np.hypot(*leg))
