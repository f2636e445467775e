"""The slowest bench mission's speed: simulated seconds per wall second, whole process.

    python benchmarks/bench_slowest.py [--runs N] [--mission AREA/SCENARIO]

The bench suite's slowest mission, run as ``bench`` runs it
(``zenomission.bench.runner.run_mission``: the simulation and its scoring, robust
tracker), in a fresh Python process each time, start-up and imports included. The
issue asks for at least 4000 x. Prints each run, the least and the median.

The default is the slowest in wall time of ``bench --families all --seeds 7``: the
basin's polygon_0 (90 minutes simulated, a polygon patch: each reading is a distance to
its boundary) since the exploration flies every 4th line first and looks beside its
lines; it was the basin's polygon_4 before (97 minutes then, 69 now). The longest in
simulated time, the basin's current_3 (91 minutes), runs faster: blobs are cheaper.
``sort -t, -k14 -g missions.csv`` lists a bench's missions by mission time.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from zenomission.bench.families import write_suite

RUN = """
import json, sys
from zenomission.bench.runner import run_mission
row = run_mission(sys.argv[1], sys.argv[2], "robust")
print(json.dumps(row["mission_time_s"]))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="fresh processes to time")
    parser.add_argument(
        "--mission", default="basin/polygon_0", help="the bench mission, AREA/FAMILY_SEED"
    )
    args = parser.parse_args()
    area, stem = args.mission.split("/")
    family, seed = stem.rsplit("_", 1)
    # The package's bytecode, as an installed package has it (see bench_simulate.py).
    package = Path(__import__("zenomission").__file__).parent
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(package)], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        pairs = write_suite(Path(tmp) / "suite", (family,), seeds=int(seed) + 1)
        params, scen = next((p, s) for p, s in pairs if s.parent.name == area and s.stem == stem)
        walls = []
        simulated = 0.0
        for k in range(args.runs):
            t0 = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-c", RUN, str(params), str(scen)],
                check=True,
                capture_output=True,
                text=True,
                cwd=tmp,  # not the project root: its zenomission/ would come first
            )
            walls.append(time.perf_counter() - t0)
            simulated = float(json.loads(out.stdout))
            print(
                f"run {k + 1}: {simulated:.1f} s simulated in {walls[-1]:.2f} s: {simulated / walls[-1]:.0f} x"
            )
    least, median = min(walls), statistics.median(walls)
    print(
        f"least {least:.2f} s ({simulated / least:.0f} x), "
        f"median {median:.2f} s ({simulated / median:.0f} x); the issue asks >= 4000 x"
    )


if __name__ == "__main__":
    main()
