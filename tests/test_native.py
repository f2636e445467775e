"""The compiled inner loop (setup.py, zenomission/native.py) against plain Python.

mypyc compiles the same source, but it checks types at run time and may turn an int
into a float where a float is declared: a mission flown both ways must write the same
log and summary, byte for byte. Where this install is plain Python the comparison is
skipped, unless ZENOMISSION_REQUIRE_COMPILED is set (as .ci/run sets it where it can
compile): a build that silently fell back to plain Python would lose the speed unseen.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, SMALL, SMALL_BORDER, SMALL_ROUND
from zenomission.native import (
    COMPILED,
    compiled_modules,
    plain_copy,
    source_paths,
    stale_modules,
)


def test_every_module_named_for_compiling_exists() -> None:
    for path in source_paths():
        assert (ROOT / path).is_file(), path
    assert len(set(COMPILED)) == len(COMPILED)


def test_no_compiled_module_defines_an_exception_or_a_cached_property() -> None:
    # A mypyc-compiled subclass of our (plain Python) ZenoError crashed the garbage
    # collector the first time an instance was collected: errors live in errors.py. A
    # compiled class has no instance dictionary: a cached property is never cached.
    for name in COMPILED:
        module = importlib.import_module(name)
        for value in vars(module).values():
            if isinstance(value, type) and value.__module__ == name:
                assert not issubclass(value, BaseException), f"{name}.{value.__name__}"
                for attr, member in vars(value).items():
                    assert not isinstance(member, functools.cached_property), (
                        f"{name}.{value.__name__}.{attr}"
                    )


def test_no_compiled_dataclass_leaves_a_field_out_of_init_or_names_a_type_only_imported() -> None:
    # Compiled, a dataclass field with init=False is never given its default (reading it
    # raises AttributeError), and the dataclass is made at import from its annotations'
    # names: one imported only under TYPE_CHECKING fails the import (KeyError).
    for name, path in zip(COMPILED, source_paths(), strict=True):
        assert "TYPE_CHECKING" not in (ROOT / path).read_text(encoding="utf-8"), name
        module = importlib.import_module(name)
        for value in vars(module).values():
            if (
                isinstance(value, type)
                and dataclasses.is_dataclass(value)
                and value.__module__ == name
            ):
                for f in dataclasses.fields(value):
                    assert f.init, f"{name}.{value.__name__}.{f.name}: init=False"


def test_no_compiled_module_is_older_than_its_source() -> None:
    stale = stale_modules()
    assert not stale, f"edited since compiled (run pip install -e . again): {', '.join(stale)}"


def _require_compiled() -> None:
    if compiled_modules():
        return
    if os.environ.get("ZENOMISSION_REQUIRE_COMPILED"):
        pytest.fail("ZENOMISSION_REQUIRE_COMPILED is set but this install is plain Python")
    pytest.skip("this install is plain Python (ZENOMISSION_PURE=1, or no C compiler)")


@pytest.fixture(scope="module")
def plain(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The environment that runs this very source as plain Python."""
    _require_compiled()
    env = dict(os.environ, PYTHONPATH=str(plain_copy(tmp_path_factory.mktemp("plain"))))
    env.pop("ZENOMISSION_DEBUG", None)
    return env


def _simulate(cwd: Path, env: dict[str, str], params: str, scenario: str, *opts: str) -> bytes:
    log, summ = cwd / "run.jsonl", cwd / "run.json"
    args = ["simulate", str(ROOT / params), "--scenario", str(ROOT / scenario)]
    args += ["--log", str(log), "--summary", str(summ), "--force", *opts]
    proc = subprocess.run(
        [sys.executable, "-m", "zenomission", *args],
        cwd=cwd,  # not the project root: its zenomission/ would come first on the path
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return log.read_bytes() + summ.read_bytes()


def test_the_plain_copy_is_plain_python(plain: dict[str, str], tmp_path: Path) -> None:
    code = "from zenomission import native; print(native.__file__, native.compiled_modules())"
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=plain,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    where, modules = proc.stdout.split(" ", 1)
    assert modules.strip() == "[]" and not Path(where).is_relative_to(ROOT)


@pytest.mark.parametrize(
    ("params", "scenario", "opts"),
    [
        (SMALL, SMALL_ROUND, ("--tracker", "robust")),
        (SMALL, SMALL_BORDER, ("--tracker", "seed")),
        (SMALL, SMALL_ROUND, ("--tracker", "backup", "--autopilot", "ardupilot")),
        (SMALL, "tests/data/small/biased.yaml", ()),
        ("templates/laghetti_campo.yaml", "templates/scenarios/lake_trial.yaml", ()),
    ],
)
def test_compiled_and_plain_python_fly_the_same_mission(
    plain: dict[str, str], tmp_path: Path, params: str, scenario: str, opts: tuple[str, ...]
) -> None:
    compiled_env = dict(os.environ)
    compiled_env.pop("ZENOMISSION_DEBUG", None)
    (tmp_path / "c").mkdir()
    (tmp_path / "p").mkdir()
    fast = _simulate(tmp_path / "c", compiled_env, params, scenario, *opts)
    slow = _simulate(tmp_path / "p", plain, params, scenario, *opts)
    assert fast == slow


def _coretype_seen(env: dict[str, str], numpy_first: bool) -> str:
    """OPENBLAS_CORETYPE as a fresh process has it once zenomission (and numpy) loaded."""
    imports = "import numpy, zenomission" if numpy_first else "import zenomission, numpy"
    code = f"import os; {imports}; print(os.environ.get('OPENBLAS_CORETYPE'))"
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return proc.stdout.strip()


def test_the_blas_kernels_are_pinned_before_numpy_loads() -> None:
    """The same inputs give the same log on any x86-64 machine with AVX2: zenomission
    pins OpenBLAS's kernels (numpy reads the choice once, when it loads); a choice made
    in the environment stands, and numpy loaded first keeps its own."""
    from zenomission import BLAS_CORETYPE

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    try:
        flags = next(
            line.split()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("flags")
        )
    except (OSError, StopIteration):
        flags = []
    pinned = BLAS_CORETYPE if "avx2" in flags and "fma" in flags else "None"
    assert _coretype_seen(env, numpy_first=False) == pinned
    assert _coretype_seen(env, numpy_first=True) == "None"
    assert _coretype_seen({**env, "OPENBLAS_CORETYPE": "Zen"}, numpy_first=False) == "Zen"
