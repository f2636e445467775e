"""Simulation speed: simulated seconds per wall second, whole process, default tracker.

    python benchmarks/bench_simulate.py

Runs ``zenomission simulate`` (a fresh Python process each time: start-up, imports,
the mission, the log, the summary) on each bundled lake scenario and prints the
simulated mission time, the wall time and their ratio, and the total. The baseline
measured in the same run is the bare start-up (``zenomission --version``), which
every command pays.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def wall(args: list[str]) -> float:
    """Wall time (s) of one ``python -m zenomission ARGS`` run."""
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "zenomission", *args], check=True, capture_output=True, cwd=ROOT
    )
    return time.perf_counter() - t0


def main() -> None:
    """Print one line per scenario and the totals."""
    startup = min(wall(["--version"]) for _ in range(3))
    print(f"start-up baseline (zenomission --version): {startup:.2f} s")
    total_sim = total_wall = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for scen in sorted((ROOT / "templates" / "scenarios").glob("*.yaml")):
            log = Path(tmp) / "run.jsonl"
            summ = Path(tmp) / "run.json"
            args = [
                "simulate",
                "templates/laghetti_campo.yaml",
                "--scenario",
                str(scen),
                "--log",
                str(log),
                "--summary",
                str(summ),
                "--force",
            ]
            w = min(wall(args) for _ in range(2))
            sim = json.loads(summ.read_text())["duration_s"]
            total_sim += sim
            total_wall += w
            print(
                f"{scen.stem:12s} {sim:8.1f} s simulated in {w:5.2f} s wall: {sim / w:7.0f} x real time ({(w - startup) / w:.0%} of it after start-up)"
            )
    print(
        f"all scenarios: {total_sim:.0f} s simulated in {total_wall:.1f} s: {total_sim / total_wall:.0f} x real time"
    )


if __name__ == "__main__":
    main()
