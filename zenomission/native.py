"""Which modules of this install run compiled, and a plain-Python copy to compare with.

``setup.py`` compiles :data:`COMPILED` with mypyc: the modules a simulated step runs
through. They are compiled from the same source, so a compiled and a plain install give
the same logs byte for byte (``tests/test_native.py`` runs both and compares); the
compiled one runs a bench mission, scoring included, about 1.8 x faster (a whole
``simulate`` process, start-up and log included, about 1.2 x). This module imports
nothing but the standard library: ``setup.py`` reads the list from it before anything
is built.

What a compiled module must not do (``tests/test_native.py`` checks the first four):

* define an exception class: a compiled subclass of our plain-Python ``ZenoError``
  crashed the garbage collector (they live in ``errors.py``);
* keep a ``functools.cached_property``: a compiled class has no instance dictionary to
  cache it in, so it is worked out again on every read (``FastFrame`` computes its
  coefficients when it is made);
* give a dataclass a field with ``init=False``: compiled, it never gets its default
  (``RunResult`` sets its cache in ``__post_init__``);
* import names only under ``TYPE_CHECKING``: a compiled dataclass is made at import from
  its annotations, and a name that is not there fails the import;
* have its methods replaced on an instance, or be given attributes its class does not
  declare: subclass it instead (the classes meant for it are marked
  ``@mypyc_attr(allow_interpreted_subclasses=True)``).
"""

from __future__ import annotations

import importlib.util
import shutil
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

#: The package's modules compiled by setup.py (dotted names).
COMPILED = (
    "zenomission.estimate",
    "zenomission.geo",
    "zenomission.nav",
    "zenomission.perception.maps",
    "zenomission.perception.position",
    "zenomission.planning.backup_tracker",
    "zenomission.planning.command",
    "zenomission.planning.guard",
    "zenomission.planning.launch",
    "zenomission.planning.planner",
    "zenomission.planning.robust",
    "zenomission.planning.seed",
    "zenomission.planning.sequencer",
    "zenomission.planning.steering",
    "zenomission.record",
    "zenomission.sim.link",
    "zenomission.sim.pointfield",
    "zenomission.sim.run",
    "zenomission.sim.sensor",
    "zenomission.sim.vehicle",
)

PACKAGE_DIR = Path(__file__).resolve().parent


def source_paths() -> list[str]:
    """The source files of :data:`COMPILED`, relative to the project root (as setup.py
    passes them to mypyc)."""
    return [name.replace(".", "/") + ".py" for name in COMPILED]


def _compiled_origins() -> dict[str, Path]:
    """The modules of :data:`COMPILED` this install imports as compiled extensions, each
    with the extension's path."""
    out = {}
    for name in COMPILED:
        spec = importlib.util.find_spec(name)
        origin = spec.origin if spec is not None else None
        if origin and origin.endswith(tuple(EXTENSION_SUFFIXES)):
            out[name] = Path(origin)
    return out


def compiled_modules() -> list[str]:
    """The modules of :data:`COMPILED` that this install imports as compiled extensions
    (none for a plain-Python install: ``ZENOMISSION_PURE=1``, or no C compiler)."""
    return list(_compiled_origins())


def stale_modules(origins: dict[str, Path] | None = None) -> list[str]:
    """The compiled modules of a source checkout whose source has changed since they were
    compiled (an editable install after an edit: Python imports the compiled module, not
    the edited source, until ``pip install -e .`` runs again). ``origins``: what
    :func:`_compiled_origins` returns, if already looked up."""
    if not (PACKAGE_DIR.parent / "setup.py").is_file():
        return []  # installed from a wheel: no source to have been edited
    out = []
    for name, built in (_compiled_origins() if origins is None else origins).items():
        source = PACKAGE_DIR.parent / (name.replace(".", "/") + ".py")
        if source.is_file() and source.stat().st_mtime > built.stat().st_mtime:
            out.append(name)
    return out


def describe() -> str:
    """One line for ``--version`` and the benchmarks: what of the inner loop is compiled."""
    origins = _compiled_origins()
    done = list(origins)
    if not done:
        return "plain Python"
    if len(done) == len(COMPILED):
        line = f"inner loop compiled with mypyc: {len(done)} modules"
    else:
        line = f"inner loop partly compiled with mypyc: {len(done)} of {len(COMPILED)} modules"
    stale = stale_modules(origins)
    if stale:
        line += f"; edited since compiled, rebuild with pip install -e .: {', '.join(stale)}"
    return line


def plain_copy(dest: Path) -> Path:
    """Copy the package's Python sources (no compiled extensions, no bytecode) into
    ``dest``/zenomission and return ``dest``: put it first on ``PYTHONPATH`` to run the
    same version as plain Python."""
    shutil.copytree(
        PACKAGE_DIR,
        dest / "zenomission",
        ignore=shutil.ignore_patterns("*.so", "*.pyd", "__pycache__"),
    )
    return dest
