"""Instructions, not seconds: one bench mission counted by valgrind's callgrind.

    python benchmarks/bench_instructions.py [--mission AREA/SCENARIO] [--tracker NAME]
                                            [--baseline GIT_REF]

On a machine whose speed changes by half within the hour (this project's 2-core VM: the
same missions took 30 s, then 51 s), a wall time says little, and a gain of a few per
cent cannot be told from the drift. callgrind counts the instructions a process runs:
the same count for the same build and inputs, whatever else the machine does.

The mission is run as ``bench`` runs it (``zenomission.bench.runner.run_mission``: the
simulation and its scoring; default the slowest, the basin's polygon_0, robust tracker),
in a fresh process under ``valgrind --tool=callgrind``, start-up and imports included.
With ``--baseline REF`` the same mission is counted for that commit too (built from a
``git worktree`` into a temporary ``--target`` directory, compiled like this install
where a C compiler is), both at once, and the ratio printed. Both have their bytecode
compiled beforehand (pip does it for the baseline). A run takes about 50 x as
long as the mission (2-4 minutes for the default); the baseline's build adds 2-3.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from zenomission.bench.families import write_suite

ROOT = Path(__file__).resolve().parent.parent
RUN = """
import sys
from zenomission.bench.runner import run_mission
run_mission(sys.argv[1], sys.argv[2], sys.argv[3])
"""


def callgrind(
    params: Path, scen: Path, tracker: str, out: Path, cwd: Path, pythonpath: str | None
) -> subprocess.Popen[bytes]:
    """Start one counted run (``python -c RUN`` under callgrind, writing ``out``)."""
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = pythonpath
    # The interpreter itself (sys.executable may be a shim that execs it: valgrind would
    # count the shim).
    python = os.path.realpath(sys.executable)
    return subprocess.Popen(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            python,
            "-c",
            RUN,
            str(params),
            str(scen),
            tracker,
        ],
        cwd=cwd,  # not the project root: its zenomission/ would come first
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def total(out: Path) -> int:
    """The instructions a callgrind output file counted."""
    match = re.search(r"^summary: (\d+)$", out.read_text(errors="replace"), re.M)
    if match is None:
        raise SystemExit(f"{out}: no callgrind summary (did the run fail?)")
    return int(match.group(1))


def build(ref: str, tmp: Path) -> Path:
    """Commit ``ref`` installed into ``tmp``/site (no dependencies): its directory."""
    tree, site = tmp / "tree", tmp / "site"
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tree), ref],
        check=True,
        capture_output=True,
    )
    try:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "install",
                "-q",
                "--no-deps",
                "--target",
                str(site),
                str(tree),
            ],
            check=True,
        )
    finally:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
            check=False,
            capture_output=True,
        )
    return site


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", default="basin/polygon_0", help="AREA/FAMILY_SEED")
    parser.add_argument("--tracker", default="robust")
    parser.add_argument("--baseline", default=None, help="a git commit to count as well")
    args = parser.parse_args()
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind not found (Debian: apt install valgrind)")
    area, stem = args.mission.split("/")
    family, seed = stem.rsplit("_", 1)
    # The package's bytecode, as an installed package has it (see bench_simulate.py): a
    # module compiled on import would be counted too.
    package = Path(__import__("zenomission").__file__).parent
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(package)], check=True)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        pairs = write_suite(tmp / "suite", (family,), seeds=int(seed) + 1)
        params, scen = next((p, s) for p, s in pairs if s.parent.name == area and s.stem == stem)
        site = build(args.baseline, tmp / "baseline") if args.baseline else None
        runs = {"this install": callgrind(params, scen, args.tracker, tmp / "cg.this", tmp, None)}
        if site is not None:
            runs[args.baseline] = callgrind(
                params, scen, args.tracker, tmp / "cg.base", tmp, str(site)
            )
        for name, proc in runs.items():
            if proc.wait() != 0:
                raise SystemExit(f"{name}: the counted run failed (exit {proc.returncode})")
        this = total(tmp / "cg.this")
        print(
            f"{args.mission}, tracker {args.tracker}: {this / 1e9:.3f} G instructions (this install)"
        )
        if site is not None:
            base = total(tmp / "cg.base")
            print(
                f"{args.baseline}: {base / 1e9:.3f} G instructions; this install / it = "
                f"{this / base:.4f}"
            )


if __name__ == "__main__":
    main()
