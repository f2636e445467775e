"""Block stepping against step-by-step stepping: the same mission, to the bit.

``simulate(stepping="block")`` (the default) takes the planner's quiet ways where nothing
can happen (:meth:`Planner.quiet_tick`) and takes readings into the maps a block at a
time; ``stepping="step"`` runs every check on every step. A whole mission per bench
family on the lake (each family's first seed, as the bench flies it) must give the same
events, phases, records and log lines in both, and block stepping must have been taken
on most steps, going round a patch too (or it would prove nothing).
"""

from __future__ import annotations

from pathlib import Path

import click
import pytest

from zenomission.bench.families import ALL_FAMILIES, write_suite
from zenomission.bench.runner import BASE_TIME_S, TIME_PER_M2_S, told
from zenomission.params import load_params
from zenomission.planning.trackers import make_tracker
from zenomission.record import RunResult
from zenomission.sim.run import STEPPINGS, simulate
from zenomission.sim.scenario import require_scenario


@pytest.fixture(scope="module")
def lake_suite(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    pairs = write_suite(tmp_path_factory.mktemp("suite"), ALL_FAMILIES, seeds=1)
    return {s.stem.rsplit("_", 1)[0]: (p, s) for p, s in pairs if p.name.startswith("lake")}


def _run(
    pair: tuple[Path, Path], tracker: str, stepping: str, autopilot: str = "zeno"
) -> RunResult:
    params = load_params(pair[0]).params
    assert params is not None
    scen, _ = require_scenario(pair[1])
    max_time = BASE_TIME_S + TIME_PER_M2_S * params.area.area_m2
    return simulate(
        told(params, scen, max_time),
        scen,
        make_tracker(tracker),
        max_time_s=max_time,
        stepping=stepping,
        autopilot=autopilot,
    )


def _same(block: RunResult, step: RunResult) -> None:
    assert block.event_list == step.event_list
    assert block.phase == step.phase and block.state == step.state and block.wp == step.wp
    for key in ("t", "n", "e", "depth", "yaw", "c", "nav_n", "nav_e"):
        assert getattr(block, key) == getattr(step, key), key
    assert block.lines() == step.lines()
    assert block.stopped == step.stopped


def _mostly_quiet(block: RunResult) -> bool:
    """Most ticks were quiet ones (or block stepping would prove nothing)."""
    assert block.planner is not None
    return block.planner.quiet_ticks >= 0.8 * len(block.t)


@pytest.mark.parametrize("family", ALL_FAMILIES)
def test_block_and_step_by_step_fly_the_same_mission(
    lake_suite: dict[str, tuple[Path, Path]], family: str
) -> None:
    block = _run(lake_suite[family], "robust", "block")
    step = _run(lake_suite[family], "robust", "step")
    _same(block, step)
    assert step.planner is not None and step.planner.quiet_ticks == 0
    assert _mostly_quiet(block)


@pytest.mark.parametrize("tracker", ["seed", "backup"])
def test_the_other_trackers_fly_the_same_mission_too(
    lake_suite: dict[str, tuple[Path, Path]], tracker: str
) -> None:
    block = _run(lake_suite["two"], tracker, "block")
    _same(block, _run(lake_suite["two"], tracker, "step"))
    assert _mostly_quiet(block)
    # These missions are mostly going round: quiet there too, not only exploring.
    assert block.planner is not None
    assert block.planner.quiet_ticks > sum(1 for p in block.phase if p == "explore")


def test_an_autopilot_without_quiet_steps_is_stepped_in_full(
    lake_suite: dict[str, tuple[Path, Path]],
) -> None:
    block = _run(lake_suite["round"], "robust", "block", autopilot="ardupilot")
    _same(block, _run(lake_suite["round"], "robust", "step", autopilot="ardupilot"))
    assert block.planner is not None and block.planner.quiet_ticks == 0


def test_an_unknown_stepping_is_refused(lake_suite: dict[str, tuple[Path, Path]]) -> None:
    assert STEPPINGS == ("block", "step")
    with pytest.raises(ValueError, match="stepping 'leap'"):
        _run(lake_suite["round"], "robust", "leap")


def test_simulate_offers_the_steppings_the_simulation_knows() -> None:
    # The command lists them itself, so that its module loads without the simulation.
    from zenomission.cli.simulate import command

    option = next(p for p in command.params if p.name == "stepping")
    assert isinstance(option.type, click.Choice)
    assert tuple(option.type.choices) == STEPPINGS
