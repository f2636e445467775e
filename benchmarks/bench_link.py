"""What a slow, lossy link costs a mission: a sweep of round trips and losses.

Each row is one mission on the sample lake (round and border patches) with the
scenario's link model set to ``rtt_s`` and ``loss`` (``simulate``'s model of a link to
Zeno's mission manager, see ``zenomission/sim/link.py``): whether the circumnavigation
completed, its duration and the uploads it took, the fraction of the mission the vehicle
stood, the deepest intrusion, and the mission time against the same mission at the
default link (0.2 s, no loss) measured in the same run.

With ``--fly`` the same missions are also flown by ``zenomission fly`` against
``zenomission sitl --latency L --loss P`` (L = rtt / 2) as whole processes, at
``--speedup`` (default 10): the figures the README quotes for a radio link.

    python benchmarks/bench_link.py [--rtt 0.2,0.6,1.0,2.0] [--loss 0,0.1] [--protocol ros|mavlink] [--fly]
    python benchmarks/bench_link.py --rtt 0.6,1.0,2.0 --loss 0.1 --seeds 8   # the retry sweep
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAKE = ROOT / "templates" / "laghetti_campo.yaml"
SCENARIOS = ("round", "border")


def simulated(
    scenario: str, rtt_s: float, loss: float, protocol: str = "ros", seed: int | None = None
) -> dict:
    """One simulated mission's figures with the link model (rtt_s, loss), with ``seed``
    (default the scenario's)."""
    from zenomission.params import load_params
    from zenomission.planning.trackers import TRACKERS
    from zenomission.sim.link import LinkModel
    from zenomission.sim.run import simulate
    from zenomission.sim.scenario import require_scenario
    from zenomission.sim.score import summary

    params = load_params(LAKE).params
    assert params is not None
    scen, _ = require_scenario(ROOT / "templates" / "scenarios" / f"{scenario}.yaml")
    scen = dataclasses.replace(scen, link=LinkModel(rtt_s, loss, protocol))
    return _figures(summary(simulate(params, scen, TRACKERS["robust"](), seed=seed)))


def _figures(doc: dict) -> dict:
    cmd = doc["commands"]
    return {
        "completed": doc["circumnavigation"]["completed"],
        "mission_s": doc["duration_s"],
        "tracking_s": cmd["tracking_s"],
        "s_per_upload": cmd["tracking_s_per_upload"],
        "standstill": cmd["standstill_fraction"],
        "intrusion_m": doc["score"]["max_intrusion_m"],
        "end_m": doc["score"].get("final_distance_to_recovery_m"),
    }


def flown(scenario: str, rtt_s: float, loss: float, speedup: float) -> dict:
    """One mission flown by ``fly`` against the stub behind an impaired link."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    scen = str(ROOT / "templates" / "scenarios" / f"{scenario}.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        stub = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "zenomission",
                "sitl",
                str(LAKE),
                "--scenario",
                scen,
                "--listen",
                f"udpin:127.0.0.1:{port}",
                "--speedup",
                str(speedup),
                "--latency",
                str(rtt_s / 2),
                "--loss",
                str(loss),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            summ = Path(tmp) / "fly.json"
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "zenomission",
                    "fly",
                    str(LAKE),
                    "--connect",
                    f"udpout:127.0.0.1:{port}",
                    "--scenario",
                    scen,
                    "--log",
                    str(Path(tmp) / "fly.jsonl"),
                    "--summary",
                    str(summ),
                    "--max-time",
                    "7200",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                timeout=7200 / speedup + 120,
                check=False,
            )
            return _figures(json.loads(summ.read_text()))
        finally:
            stub.terminate()
            stub.wait(timeout=10)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--rtt", default="0.2,0.6,1.0,2.0", help="round trips (s), comma-separated")
    ap.add_argument("--loss", default="0,0.1", help="losses (fraction), comma-separated")
    ap.add_argument("--fly", action="store_true", help="also fly them over MAVLink (slow)")
    ap.add_argument("--speedup", type=float, default=10.0, help="sitl speed-up for --fly")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--protocol",
        choices=("ros", "mavlink"),
        default="ros",
        help="how simulate's uploads travel: one message, or one round trip per item",
    )
    ap.add_argument(
        "--seeds",
        type=int,
        default=1,
        help="with N > 1, each row over seeds 100..100+N-1: completed, tracking time "
        "(median, mean), missions more than 1 m into the patch, the deepest",
    )
    args = ap.parse_args()
    if args.seeds > 1:
        _sweep(args)
        return
    rtts = [float(x) for x in args.rtt.split(",")]
    losses = [float(x) for x in args.loss.split(",")]
    grid = [(s, r, p) for s in SCENARIOS for r in rtts for p in losses]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        base = {s: pool.submit(simulated, s, 0.2, 0.0) for s in SCENARIOS}
        rows = {key: pool.submit(simulated, *key, args.protocol) for key in grid}
        base_rows = {s: f.result() for s, f in base.items()}
        print(
            f"{'scenario':9} {'rtt s':>5} {'loss':>5} | {'done':>5} {'mission':>8} {'x base':>6} "
            f"{'round s':>7} {'s/upload':>8} {'standing':>8} {'intr m':>6}"
        )
        for key in grid:
            r = rows[key].result()
            ratio = r["mission_s"] / base_rows[key[0]]["mission_s"]
            print(
                f"{key[0]:9} {key[1]:5.2f} {key[2]:5.2f} | {r['completed']!s:>5} {r['mission_s']:8.0f} "
                f"{ratio:6.2f} {r['tracking_s']:7.0f} {r['s_per_upload'] or 0:8.1f} "
                f"{100 * r['standstill']:7.1f}% {r['intrusion_m']:6.2f}"
            )
    if args.fly:
        print(f"\nfly against sitl --latency rtt/2 --loss P at {args.speedup:g}x:")
        for key in grid:
            r = flown(*key, args.speedup)
            print(
                f"{key[0]:9} {key[1]:5.2f} {key[2]:5.2f} | {r['completed']!s:>5} {r['mission_s']:8.0f} "
                f"{r['mission_s'] / base_rows[key[0]]['mission_s']:6.2f} {r['tracking_s']:7.0f} "
                f"{r['s_per_upload'] or 0:8.1f} {100 * r['standstill']:7.1f}% {r['intrusion_m']:6.2f}"
            )
    print(f"\n{time.perf_counter() - start:.0f} s")


def _sweep(args: argparse.Namespace) -> None:
    """Each (scenario, round trip, loss) over ``args.seeds`` seeds: the aggregates."""
    import statistics

    grid = [
        (s, float(r), float(p))
        for s in SCENARIOS
        for r in args.rtt.split(",")
        for p in args.loss.split(",")
    ]
    seeds = range(100, 100 + args.seeds)
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        futures = {
            (key, seed): pool.submit(simulated, *key, args.protocol, seed)
            for key in grid
            for seed in seeds
        }
        print(
            f"{'scenario':9} {'rtt s':>5} {'loss':>5} | {'done':>5} {'track s median':>14} "
            f"{'mean':>6} {'> 1 m in':>8} {'deepest m':>9}"
        )
        everything = []
        for key in grid:
            rs = [futures[key, seed].result() for seed in seeds]
            everything += rs
            track = [r["tracking_s"] for r in rs]
            deep = [r["intrusion_m"] or 0.0 for r in rs]
            print(
                f"{key[0]:9} {key[1]:5.2f} {key[2]:5.2f} | "
                f"{sum(r['completed'] for r in rs):2d}/{len(rs):<2d} "
                f"{statistics.median(track):14.0f} {statistics.mean(track):6.0f} "
                f"{sum(d > 1.0 for d in deep):8d} {max(deep):9.2f}"
            )
        print(
            f"all: tracking {statistics.mean(r['tracking_s'] for r in everything):.0f} s mean, "
            f"{sum((r['intrusion_m'] or 0.0) > 1.0 for r in everything)} of {len(everything)} "
            "more than 1 m in"
        )
    print(f"\n{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
