"""The templates zenomission ships (``templates/`` of the project): where they are.

Installed from a wheel (``pip install .``), the package holds a copy of them,
``zenomission/templates/`` (setup.py copies it at build time); run from the source tree
or an editable install, they are the project's own ``templates/`` beside the package.
"""

from __future__ import annotations

from pathlib import Path

from zenomission.errors import InputError

#: The copy inside an installed package.
PACKAGED = Path(__file__).resolve().parent / "templates"
#: The project's own, beside the package in the source tree.
SOURCE = Path(__file__).resolve().parent.parent / "templates"


def template_path(*parts: str) -> Path:
    """The bundled template ``templates/<parts...>`` (e.g. ``"params_template.yaml"``):
    the installed copy, else the source tree's; InputError naming both places if neither
    holds it (an install that lost its data)."""
    for root in (PACKAGED, SOURCE):
        path = root.joinpath(*parts)
        if path.is_file():
            return path
    name = "/".join(parts)
    raise InputError(
        f"the bundled template {name} is in neither {PACKAGED} nor {SOURCE}: "
        "reinstall zenomission (pip install .)"
    )
