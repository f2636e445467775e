"""Vehicle time with no patch: the online exploration against a lawnmower plan.

    python benchmarks/bench_exploration.py [--seeds N]

On each of the bench's three work areas (the sample lake, a larger rotated basin, a long
thin reach), with the bench's no-patch scenarios (launch points drawn per seed), it
runs ``simulate`` with each exploration and prints the mission time against the
estimated duration of ``plan --pattern transects`` (lines 2 r apart) from the same
launch point, and the share of the area within r of the true path. The issue's
targets: at most 1.10 x, at least 95 %.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from zenomission.bench.families import write_suite
from zenomission.params import load_params
from zenomission.planning.planner import EXPLORATIONS
from zenomission.planning.trackers import make_tracker
from zenomission.sim.run import simulate
from zenomission.sim.scenario import require_scenario
from zenomission.sim.score import summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1, help="no-patch scenarios per area")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        pairs = write_suite(Path(tmp), ("none",), seeds=args.seeds)
        print(
            f"{'area':8} {'scenario':9} {'exploration':16} {'mission':>9} {'lawnmower':>10} "
            f"{'ratio':>6} {'coverage':>9}"
        )
        worst = {name: (0.0, 1.0) for name in EXPLORATIONS}
        for params_path, scen_path in pairs:
            params = load_params(params_path).params
            assert params is not None
            scen, _ = require_scenario(scen_path)
            for name in EXPLORATIONS:
                doc = summary(
                    simulate(params, scen, make_tracker("robust", name), max_time_s=4 * 3600)
                )
                lawn = doc["exploration"]["lawnmower_estimate_s"]
                ratio = doc["duration_s"] / lawn
                cover = doc["exploration"]["area_coverage"]
                worst[name] = (max(worst[name][0], ratio), min(worst[name][1], cover))
                print(
                    f"{params_path.name.removesuffix('.params.yaml'):8} {scen_path.stem:9} "
                    f"{name:16} {doc['duration_s']:8.0f}s {lawn:9.0f}s {ratio:6.3f} "
                    f"{100 * cover:8.1f}%"
                )
        for name, (ratio, cover) in worst.items():
            print(f"{name}: worst {ratio:.3f} x the lawnmower, least coverage {100 * cover:.1f} %")


if __name__ == "__main__":
    main()
