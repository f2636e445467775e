"""bench: one whole mission per family on the lake (robust tracker), and determinism."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import run_cli
from zenomission.bench.families import FAMILIES, write_suite
from zenomission.bench.runner import run_mission


@pytest.fixture(scope="module")
def lake_suite(tmp_path_factory: pytest.TempPathFactory) -> list[tuple[Path, Path]]:
    pairs = write_suite(tmp_path_factory.mktemp("suite"), FAMILIES, seeds=1)
    return [(p, s) for p, s in pairs if p.name.startswith("lake")]


@pytest.mark.parametrize("family", FAMILIES)
def test_a_whole_mission_per_family(lake_suite: list[tuple[Path, Path]], family: str) -> None:
    (params, scen), *_ = [(p, s) for p, s in lake_suite if s.stem.startswith(family + "_")]
    row = run_mission(str(params), str(scen), "robust")
    assert row["completed"], row
    assert row["return_reached"] and row["time_outside_area_s"] == 0
    if family != "none":
        assert row["coverage"] >= 0.95 and row["mean_distance_m"] <= 2.0


def test_suite_generation_is_deterministic(tmp_path: Path) -> None:
    a = write_suite(tmp_path / "a", ("round", "two"), seeds=2)
    b = write_suite(tmp_path / "b", ("round", "two"), seeds=2)
    assert [s.read_text() for _, s in a] == [s.read_text() for _, s in b]
    assert len({p.name for p, _ in a}) == 3  # three work areas


def test_bench_is_deterministic_whatever_the_workers(tmp_path: Path) -> None:
    outs = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        proc = run_cli(
            "bench",
            "--families",
            "round,none",
            "--seeds",
            "1",
            "--trackers",
            "robust,seed",
            "--workers",
            workers,
            "--no-examples",
            "-o",
            str(out),
        )
        assert proc.returncode == 0, proc.stderr
        outs.append((out / "missions.csv").read_text())
        report = (out / "report.md").read_text()
        assert "| round | robust |" in report and "completion >= 95 %" in report
    assert outs[0] == outs[1]
    assert outs[0].count("\n") == 1 + 2 * 3 * 2  # header + families x areas x trackers
