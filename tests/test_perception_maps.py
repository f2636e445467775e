"""Maps: only cells within r change, reliability is monotone, the weighted mean, the layout."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from zenomission.params import Params
from zenomission.perception.maps import Maps


def _centres(maps: Maps) -> tuple[np.ndarray, np.ndarray]:
    a = (np.arange(maps.rows) + 0.5) * maps.cell_a
    b = (np.arange(maps.cols) + 0.5) * maps.cell_b
    return np.meshgrid(a, b, indexing="ij")


@given(
    st.lists(
        st.tuples(st.floats(-5, 75), st.floats(-5, 100), st.floats(0, 100)), min_size=1, max_size=30
    )
)
@example(readings=[(0.0, 1.875, 2.225073858507e-311)])  # a subnormal reading
@settings(max_examples=60, deadline=None)
def test_only_cells_within_r_change_and_reliability_is_monotone(lake: Params, readings) -> None:  # type: ignore[no-untyped-def]
    maps = Maps(lake.area, lake.radius_m)
    aa, bb = _centres(maps)
    for a, b, c in readings:
        before_v = maps.virtual.copy()
        before_r = maps.reliable.copy()
        maps.update(a, b, c)
        after_v, after_r = maps.virtual, maps.reliable
        changed = (after_v != before_v) | (after_r != before_r)
        near = np.hypot(aa - a, bb - b) <= lake.radius_m + 0.05 * 1.5  # rounding of the stencil
        own = np.zeros_like(near)
        i, j = int(np.floor(a)), int(np.floor(b))
        if 0 <= i < maps.rows and 0 <= j < maps.cols:
            own[i, j] = True
        assert not np.any(changed & ~(near | own))
        assert np.all(after_r >= before_r)
        assert np.all((after_r >= 0) & (after_r <= 100))
        measured = after_v >= 0
        assert np.all(after_v[measured] <= 100)
        # No cell's weighted mean is above the highest reading (what the seed's skip uses;
        # give or take rounding, which a subnormal reading makes absolute, not relative).
        assert maps.max_reading_pct == max(r[2] for r in readings[: maps.readings])
        assert np.all(after_v <= maps.max_reading_pct * (1 + 1e-12) + 1e-300)


def test_weighted_mean_and_own_cell(lake: Params) -> None:
    maps = Maps(lake.area, lake.radius_m)
    maps.update(30.5, 40.5, 80.0)
    maps.update(30.5, 40.5, 40.0)
    assert maps.virtual[30, 40] == 60.0
    assert maps.reliable[30, 40] == 100.0 and maps.flag[30, 40] == 100
    assert maps.virtual[30, 45] == -1  # 4.5 m away: untouched
    assert 0 < maps.reliable[30, 42] < 100
    near, far = maps.reliable[30, 41], maps.reliable[30, 42]
    assert near > far  # closer cells get more weight


def test_flag_marks_outside_cells(lake: Params) -> None:
    maps = Maps(lake.area, lake.radius_m)
    assert maps.flag[0, 0] == -1  # a rectangle corner outside the quadrilateral
    assert (maps.flag == 0).sum() > 4000


def test_occupancy_grid_layout(lake: Params) -> None:
    maps = Maps(lake.area, lake.radius_m)
    maps.update(30.5, 40.5, 55.4)
    data = maps.occupancy_grid("virtual")
    assert len(data) == maps.rows * maps.cols
    assert data[30 * maps.cols + 40] == 55 and data[0] == -1
    assert all(-128 <= x <= 127 for x in maps.occupancy_grid("reliable"))
    assert maps.occupancy_grid("flag")[30 * maps.cols + 40] == 100


def test_update_cost_does_not_touch_the_whole_grid(lake: Params) -> None:
    """Structural check: a reading changes a bounded number of cells, whatever the grid."""
    maps = Maps(lake.area, lake.radius_m)
    maps.update(30.2, 40.7, 50.0)
    assert (maps.weight > 0).sum() <= (2 * lake.radius_m + 2) ** 2


def test_the_mapping_teams_grids_replace_the_maps(lake: Params) -> None:
    """Grids in OccupancyGrid values come back out as they went in."""
    ours = Maps(lake.area, lake.radius_m)
    for k in range(30):
        ours.update(20.0 + 0.5 * k, 30.0, 40.0 + k)
    virtual = np.array(ours.occupancy_grid("virtual"), dtype=float).reshape(ours.rows, ours.cols)
    reliable = np.array(ours.occupancy_grid("reliable"), dtype=float).reshape(ours.rows, ours.cols)
    flag = np.array(ours.occupancy_grid("flag"), dtype=float).reshape(ours.rows, ours.cols)
    theirs = Maps(lake.area, lake.radius_m)
    theirs.load_grids(virtual, reliable, flag)
    assert theirs.occupancy_grid("virtual") == ours.occupancy_grid("virtual")
    assert theirs.occupancy_grid("flag") == ours.occupancy_grid("flag")
    got = np.array(theirs.occupancy_grid("reliable"))
    assert np.abs(got - np.array(ours.occupancy_grid("reliable"))).max() <= 1
    assert theirs.max_reading_pct == float(virtual.max()) >= theirs.virtual.max()


@given(
    st.lists(
        st.tuples(st.floats(-5, 75), st.floats(-5, 100), st.floats(0, 100)),
        min_size=1,
        max_size=120,
    )
)
@settings(max_examples=40, deadline=None)
def test_a_block_of_readings_goes_in_as_one_by_one(lake: Params, readings) -> None:  # type: ignore[no-untyped-def]
    small, large = Maps(lake.area, lake.radius_m), Maps(lake.area, lake.radius_m)
    small._take_in_one_by_one([x for reading in readings for x in reading])
    large._take_in_vectorised(np.array(readings, dtype=float).reshape(-1, 3))
    # The two ways of taking a block in: the same arithmetic, the same order, the same bits.
    assert np.array_equal(small.weight, large.weight)
    assert np.array_equal(small.wsum, large.wsum)
    # Read after each reading, the maps hold the same sums (added in another order).
    each = Maps(lake.area, lake.radius_m)
    block = Maps(lake.area, lake.radius_m)
    for a, b, c in readings:
        each.update(a, b, c)
        each.flush()
        block.update(a, b, c)
    assert np.allclose(each.weight, block.weight, rtol=1e-12, atol=1e-12)
    assert np.allclose(each.virtual, block.virtual, rtol=1e-12, atol=1e-9)
    assert np.array_equal(each.flag, block.flag) and np.array_equal(each.visited, block.visited)
    assert block.readings == len(readings)
