"""Simulation speed: simulated seconds per wall second, whole process, default tracker.

    python benchmarks/bench_simulate.py

Runs ``zenomission simulate`` (a fresh Python process each time: start-up, imports,
the mission, the log, the summary) on each bundled lake scenario and prints the
simulated mission time, the wall time and their ratio, and the total. Baselines are
measured in the same run: the bare start-up (``zenomission --version``), which every
command pays; ``--stepping step`` (every check of the planner on every step, the
reference that block stepping must equal byte for byte: checked here too); and, where
this install runs its inner loop compiled (see setup.py), the same source as plain
Python (a copy without the compiled modules), whose logs must be the same bytes too.

The package's bytecode is compiled first (``compileall``), as an installed package or
any Python that may write its cache has it: where ``PYTHONDONTWRITEBYTECODE`` is set
every process would otherwise compile each module it imports (about 0.07 s).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from zenomission.native import compiled_modules, describe, plain_copy

ROOT = Path(__file__).resolve().parent.parent


def wall(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> float:
    """Wall time (s) of one ``python -m zenomission ARGS`` run in ``cwd``."""
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "zenomission", *args],
        check=True,
        capture_output=True,
        cwd=cwd,
        env=env,
    )
    return time.perf_counter() - t0


def _compileall(package: Path) -> None:
    subprocess.run(
        [sys.executable, "-m", "compileall", "-q", str(package)], check=True, capture_output=True
    )


def main() -> None:
    """Print one line per scenario and the totals."""
    _compileall(ROOT / "zenomission")
    print(f"this install: {describe()}")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        plain_env = None
        if compiled_modules():
            plain_env = dict(os.environ, PYTHONPATH=str(plain_copy(tmp / "plain")))
            _compileall(tmp / "plain" / "zenomission")
        # Not in the project root: its zenomission/ would come first on the path.
        cwd = tmp / "work"
        cwd.mkdir()
        startup = min(wall(["--version"], cwd) for _ in range(3))
        print(f"start-up baseline (zenomission --version): {startup:.2f} s")
        totals = {"block": 0.0, "step": 0.0, "plain": 0.0}
        total_sim = 0.0
        summ = cwd / "run.json"
        for scen in sorted((ROOT / "templates" / "scenarios").glob("*.yaml")):
            logs = {kind: cwd / f"{kind}.jsonl" for kind in totals}

            def args(kind: str, scen: Path = scen, logs: dict[str, Path] = logs) -> list[str]:
                out = ["simulate", str(ROOT / "templates" / "laghetti_campo.yaml")]
                out += ["--scenario", str(scen), "--log", str(logs[kind])]
                out += ["--summary", str(summ), "--force"]
                return [*out, "--stepping", "step"] if kind == "step" else out

            w = {
                "block": min(wall(args("block"), cwd) for _ in range(2)),
                "step": min(wall(args("step"), cwd) for _ in range(2)),
            }
            sim = json.loads(summ.read_text())["duration_s"]
            same = logs["block"].read_bytes() == logs["step"].read_bytes()
            line = (
                f"{scen.stem:12s} {sim:8.1f} s simulated in {w['block']:5.2f} s wall: "
                f"{sim / w['block']:7.0f} x real time ({(w['block'] - startup) / w['block']:.0%} "
                f"of it after start-up); step by step {w['step']:5.2f} s "
                f"({'same log' if same else 'LOGS DIFFER'})"
            )
            if plain_env is not None:
                w["plain"] = min(wall(args("plain"), cwd, plain_env) for _ in range(2))
                same = logs["block"].read_bytes() == logs["plain"].read_bytes()
                line += (
                    f"; plain Python {w['plain']:5.2f} s ({w['plain'] / w['block']:.2f} x, "
                    f"{'same log' if same else 'LOGS DIFFER'})"
                )
            print(line)
            total_sim += sim
            for kind, value in w.items():
                totals[kind] += value
    line = (
        f"all scenarios: {total_sim:.0f} s simulated in {totals['block']:.1f} s: "
        f"{total_sim / totals['block']:.0f} x real time; step by step {totals['step']:.1f} s "
        f"({total_sim / totals['step']:.0f} x)"
    )
    if plain_env is not None:
        line += (
            f"; plain Python {totals['plain']:.1f} s ({total_sim / totals['plain']:.0f} x: "
            f"compiled {totals['plain'] / totals['block']:.2f} x faster)"
        )
    print(line)


if __name__ == "__main__":
    main()
