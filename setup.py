"""Build: the simulation's inner loop compiled with mypyc, the rest of the package as it is.

Everything about the package is in pyproject.toml; this file only adds the compiled
modules. They are the modules a simulated step runs through (the vehicle, the sensor,
the link, the planner and its trackers, the position filter, the maps, the fast frame:
``zenomission.native.COMPILED``).
mypyc compiles them from the same typed source: same floats, same logs, byte for byte.
The simulation runs about 1.4 x faster, a whole run with its scoring 1.2-1.4 x
(benchmarks/bench_simulate.py measures both builds).

``ZENOMISSION_PURE=1 pip install ...`` installs plain Python (to step through the
inner loop in a debugger, or to compare). A build that finds no C compiler falls back
to plain Python too (each extension is optional).

mypyc checks the types it compiles against at run time. pip builds in an environment of
its own, where numpy, pyproj and the rest are not installed: to mypyc their values are
then ``Any`` (``--ignore-missing-imports``), so no library's stubs can make a compiled
function refuse what the library really returns. The modules not compiled are read for
their types only (``--follow-imports=silent``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_py import build_py

# The list lives in the package (zenomission/native.py imports only the standard library).
sys.path.insert(0, str(Path(__file__).resolve().parent))
from zenomission.native import source_paths

ROOT = Path(__file__).resolve().parent


def _remove_compiled() -> None:
    """Delete the compiled modules an earlier editable build left in the source tree:
    Python would import them before the source, whatever this build makes (plain Python,
    or fewer modules)."""
    for path in [*(ROOT / "zenomission").rglob("*.so"), *(ROOT / "zenomission").rglob("*.pyd")]:
        path.unlink()
    for path in ROOT.glob("zenomission_native__mypyc*"):
        path.unlink()


def _extensions() -> list[Extension]:
    _remove_compiled()
    if os.environ.get("ZENOMISSION_PURE", "") not in ("", "0"):
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:  # built without build isolation, in an environment without mypy
        print("zenomission: mypy (mypyc) not installed: plain Python", file=sys.stderr)
        return []

    flags = ["--ignore-missing-imports", "--follow-imports=silent", "--no-warn-unused-ignores"]
    extensions = mypycify([*flags, *source_paths()], opt_level="3", group_name="zenomission_native")
    for ext in extensions:
        ext.optional = True  # no compiler: plain Python
    return extensions


class BuildPy(build_py):
    """build_py that also copies the project's templates/ into the package, as
    zenomission/templates/: what ``init`` and ``bench --families`` read where the package
    was installed from a wheel (see zenomission/bundled.py). An editable install reads
    the source tree's."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        source = ROOT / "templates"
        for path in sorted(source.rglob("*")):
            if path.is_file():
                target = (
                    Path(self.build_lib) / "zenomission" / "templates" / path.relative_to(source)
                )
                self.mkpath(str(target.parent))
                self.copy_file(str(path), str(target))


setup(ext_modules=_extensions(), cmdclass={"build_py": BuildPy})
