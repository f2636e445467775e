"""Simulation speed: simulated seconds per wall second, whole process, default tracker.

    python benchmarks/bench_simulate.py

Runs ``zenomission simulate`` (a fresh Python process each time: start-up, imports,
the mission, the log, the summary) on each bundled lake scenario and prints the
simulated mission time, the wall time and their ratio, and the total. Two baselines
are measured in the same run: the bare start-up (``zenomission --version``), which every
command pays, and ``--stepping step`` (every check of the planner on every step, the
reference that block stepping must equal byte for byte: checked here too).

The package's bytecode is compiled first (``compileall``), as an installed package or
any Python that may write its cache has it: where ``PYTHONDONTWRITEBYTECODE`` is set
every process would otherwise compile each module it imports (about 0.07 s).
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
    subprocess.run(
        [sys.executable, "-m", "compileall", "-q", str(ROOT / "zenomission")],
        check=True,
        capture_output=True,
    )
    startup = min(wall(["--version"]) for _ in range(3))
    print(f"start-up baseline (zenomission --version): {startup:.2f} s")
    total_sim = total_wall = total_step = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for scen in sorted((ROOT / "templates" / "scenarios").glob("*.yaml")):
            log = Path(tmp) / "run.jsonl"
            summ = Path(tmp) / "run.json"
            step_log = Path(tmp) / "step.jsonl"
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
            step_args = [*args, "--stepping", "step"]
            step_args[step_args.index(str(log))] = str(step_log)
            ws = min(wall(step_args) for _ in range(2))
            same = "same log" if log.read_bytes() == step_log.read_bytes() else "LOGS DIFFER"
            sim = json.loads(summ.read_text())["duration_s"]
            total_sim += sim
            total_wall += w
            total_step += ws
            print(
                f"{scen.stem:12s} {sim:8.1f} s simulated in {w:5.2f} s wall: {sim / w:7.0f} x real "
                f"time ({(w - startup) / w:.0%} of it after start-up); step by step {ws:5.2f} s "
                f"({ws / w:.2f} x the wall time, {same})"
            )
    print(
        f"all scenarios: {total_sim:.0f} s simulated in {total_wall:.1f} s: "
        f"{total_sim / total_wall:.0f} x real time; step by step {total_step:.1f} s: "
        f"{total_sim / total_step:.0f} x ({total_step / total_wall:.2f} x the wall time)"
    )


if __name__ == "__main__":
    main()
