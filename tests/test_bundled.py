"""The bundled templates are found in the source tree and in a package installed from a
wheel (``pip install .``, the README's first command), where ``init`` and
``bench --families`` read them."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT
from zenomission.bundled import SOURCE, template_path
from zenomission.errors import InputError

SQUARE = (
    '{"type": "Polygon", "coordinates": [[[10.4750, 43.7060], [10.4760, 43.7060], '
    "[10.4760, 43.7066], [10.4750, 43.7066], [10.4750, 43.7060]]]}"
)


def test_the_source_trees_templates_are_found() -> None:
    assert template_path("params_template.yaml") == SOURCE / "params_template.yaml"
    assert template_path("scenarios", "round.yaml").is_file()
    with pytest.raises(InputError, match=r"no_such\.yaml"):
        template_path("no_such.yaml")


def test_a_package_installed_from_a_wheel_writes_a_parameter_file_and_a_suite(
    tmp_path: Path,
) -> None:
    """The wheel (built as plain Python: the compiled build is the same files plus the
    compiled modules) holds every template; installed elsewhere, away from the source
    tree, ``init`` and the bench's families work from it."""
    project = tmp_path / "project"  # a copy: building in the tree would remove its compiled modules
    project.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, project / name)
    shutil.copytree(ROOT / "templates", project / "templates")
    shutil.copytree(
        ROOT / "zenomission",
        project / "zenomission",
        ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyd", "templates"),
    )
    env = dict(os.environ, ZENOMISSION_PURE="1")
    wheels = tmp_path / "wheels"
    build = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels)]
    subprocess.run([*build, str(project)], check=True, env=env, timeout=300, capture_output=True)
    (wheel,) = wheels.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for path in (ROOT / "templates").rglob("*"):
        if path.is_file():
            assert f"zenomission/templates/{path.relative_to(ROOT / 'templates')}" in names
    site = tmp_path / "site"
    install = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site)]
    subprocess.run([*install, str(wheel)], check=True, timeout=300, capture_output=True)
    work = tmp_path / "work"
    work.mkdir()
    (work / "area.geojson").write_text(SQUARE)
    user = dict(os.environ, PYTHONPATH=str(site))
    done = subprocess.run(
        [sys.executable, "-m", "zenomission", "init", "--from", "area.geojson", "-o", "a.yaml"],
        cwd=work,
        env=user,
        timeout=120,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "soglia" in (work / "a.yaml").read_text()
    suite = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, zenomission.bench.families as f; from pathlib import Path;"
            "print(f.__file__); print(len(f.write_suite(Path('suite'), ('round',), seeds=1)))",
        ],
        cwd=work,
        env=user,
        timeout=120,
        capture_output=True,
        text=True,
        check=True,
    )
    where, count = suite.stdout.split()
    assert Path(where).is_relative_to(site) and int(count) == 3
