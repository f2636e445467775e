"""plans/ holds exactly what ``python -m zenomission.refplans`` writes."""

from __future__ import annotations

from pathlib import Path

from conftest import ROOT, run_cli
from zenomission.refplans import reference_plans


def test_reference_plans_are_up_to_date(tmp_path: Path) -> None:
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "zenomission.refplans", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    made = {p.name: p.read_text() for p in tmp_path.iterdir()}
    shipped = {
        p.name: p.read_text()
        for p in (ROOT / "plans").iterdir()
        if p.is_file() and p.name != "README.md"
    }
    assert made == shipped, "plans/ is stale: run python -m zenomission.refplans"
    assert len(made) == 16 == len(reference_plans())


def test_plan_command_writes_the_same_as_the_reference(tmp_path: Path) -> None:
    out = tmp_path / "v1.waypoints"
    v1 = "43.706683743126035,10.475253099163552"
    proc = run_cli("plan", "templates/laghetti_campo.yaml", "--start", v1, "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    assert out.read_text() == (ROOT / "plans" / "laghetti_campo_from_V1.waypoints").read_text()
