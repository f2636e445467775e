"""Reading YAML input files for validation: safe parsing, line numbers, typed access.

Shared by parameter files (:mod:`zenomission.params`) and scenario files
(:mod:`zenomission.sim.scenario`): every problem becomes a :class:`Problem` naming the
file, the line, the key, what is wrong and what is expected. Only PyPI's safe loader is
used; tags such as ``!!python/object`` are reported, never constructed.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from zenomission.errors import InputError
from zenomission.fileio import read_text

LatLon = tuple[float, float]

_NUMBER_RE = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


@dataclass(frozen=True)
class Problem:
    """One finding about an input file. ``line`` is 1-based, 0 when not known."""

    file: str
    line: int
    key: str
    message: str
    expected: str = ""
    severity: str = "error"  # "error" or "warning"
    code: str = ""
    fix: str = ""  # text ready to paste, when there is one

    def format(self, as_warning: bool | None = None) -> str:
        """The one-line form ``FILE:LINE: KEY: what is wrong (what is expected)``.

        Warnings (or any problem with ``as_warning``) read ``FILE:LINE: KEY: warning: ...``.
        """
        where = f"{self.file}:{self.line}" if self.line else self.file
        warning = self.severity == "warning" if as_warning is None else as_warning
        text = f"{where}: {self.key}: {'warning: ' if warning else ''}{self.message}"
        if self.expected:
            text += f" ({self.expected})"
        return text

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        d: dict[str, Any] = {
            "file": self.file,
            "line": self.line,
            "key": self.key,
            "message": self.message,
            "expected": self.expected,
            "severity": self.severity,
        }
        if self.code:
            d["code"] = self.code
        if self.fix:
            d["fix"] = self.fix
        return d


class Collector:
    def __init__(self, file: str) -> None:
        self.file = file
        self.problems: list[Problem] = []

    def error(self, line: int, key: str, message: str, expected: str = "", **kw: str) -> None:
        self.problems.append(Problem(self.file, line, key, message, expected, "error", **kw))

    def warn(self, line: int, key: str, message: str, expected: str = "", **kw: str) -> None:
        self.problems.append(Problem(self.file, line, key, message, expected, "warning", **kw))


def describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"the text {shown!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return f"{type(value).__name__} {value!r}"


def as_number(value: Any) -> float | None:
    """A finite-or-not float from a YAML scalar, or None if it is not a number.

    Text such as ``3e-3`` counts: YAML 1.1 (PyYAML) reads a float without a dot as text,
    a surprise nobody typing a parameter file expects.
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str) and _NUMBER_RE.match(value.strip()):
        return float(value.strip())
    return None


class Reader:
    """Typed access to the raw mapping, reporting every problem with its line."""

    def __init__(self, raw: dict[str, Any], lines: dict[str, int], out: Collector) -> None:
        self.raw = raw
        self.lines = lines
        self.out = out

    def line(self, key: str) -> int:
        return self.lines.get(key, 0)

    def has(self, key: str) -> bool:
        return key in self.raw

    def number(self, key: str, expected: str, default: float | None = None) -> float | None:
        if key not in self.raw:
            if default is None:
                self.out.error(0, key, "missing", expected)
            return default
        value = as_number(self.raw[key])
        if value is None:
            self.out.error(self.line(key), key, f"is {describe(self.raw[key])}", expected)
            return None
        if not math.isfinite(value):
            self.out.error(self.line(key), key, f"is {value} (not finite)", expected)
            return None
        return value

    def numbers(
        self, key: str, count: int, expected: str, default: Any = None
    ) -> tuple[float, ...] | None:
        if key not in self.raw:
            if default is None:
                self.out.error(0, key, "missing", expected)
            return None
        value = self.raw[key]
        if not isinstance(value, list) or len(value) != count:
            self.out.error(self.line(key), key, f"is {describe(value)}", expected)
            return None
        out = []
        for i, item in enumerate(value):
            num = as_number(item)
            if num is None or not math.isfinite(num):
                self.out.error(self.line(key), key, f"item {i + 1} is {describe(item)}", expected)
                return None
            out.append(num)
        return tuple(out)


def compose_mapping(text: str, out: Collector) -> tuple[dict[str, Any], dict[str, int]] | None:
    """Parse YAML safely into a mapping plus the 1-based line of each top-level key."""
    loader = yaml.SafeLoader(text)
    try:
        try:
            root = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark else 0
            what = exc.problem or "is not valid YAML"
            if exc.context and exc.context_mark and exc.context_mark.line + 1 != line:
                what += f", {exc.context} that starts on line {exc.context_mark.line + 1}"
            out.error(line, "(file)", f"YAML syntax error: {what}", "valid YAML, see templates/")
            return None
        except yaml.YAMLError as exc:
            out.error(0, "(file)", f"YAML error: {exc}", "valid YAML, see templates/")
            return None
        if root is None:
            out.error(
                1,
                "(file)",
                "is empty",
                "a mapping of parameters, see templates/laghetti_campo.yaml",
            )
            return None
        if not isinstance(root, yaml.MappingNode):
            kind = "a list" if isinstance(root, yaml.SequenceNode) else "a single value"
            out.error(
                root.start_mark.line + 1,
                "(file)",
                f"holds {kind}",
                "a mapping of 'key: value' lines",
            )
            return None
        raw: dict[str, Any] = {}
        lines: dict[str, int] = {}
        for key_node, value_node in root.value:
            line = key_node.start_mark.line + 1
            try:
                key = loader.construct_object(key_node, deep=True)
            except yaml.YAMLError as exc:
                out.error(
                    line, "(key)", f"cannot be read: {getattr(exc, 'problem', exc)}", "a plain name"
                )
                continue
            if not isinstance(key, str):
                key = str(key)
            if key in raw:
                out.error(line, key, f"appears twice (first on line {lines[key]})", "each key once")
                continue
            try:
                raw[key] = loader.construct_object(value_node, deep=True)
            except yaml.constructor.ConstructorError as exc:
                found = re.search(r"tag '([^']+)'", str(exc.problem))
                tag = (found.group(1) if found else str(value_node.tag)).replace(
                    "tag:yaml.org,2002:", "!!"
                )
                mark = exc.problem_mark
                eline = mark.line + 1 if mark else line
                message = f"tag {tag} is not allowed"
                out.error(eline, key, message, "plain YAML values: numbers, text, lists")
                raw[key] = REFUSED
            except (yaml.YAMLError, ValueError, RecursionError, OverflowError) as exc:
                out.error(line, key, f"cannot be read: {exc}", "plain YAML values")
                raw[key] = REFUSED
            lines[key] = line
        return raw, lines
    finally:
        loader.dispose()


REFUSED = object()


def read_latlon(rd: Reader, key: str) -> LatLon | None:
    pair = rd.numbers(key, 2, "[lat, lon] in degrees")
    if pair is None:
        return None
    lat, lon = pair
    ok = True
    if not -90 <= lat <= 90:
        rd.out.error(
            rd.line(key),
            key,
            f"latitude {lat:g} is out of range",
            "[-90, 90] degrees; the order is [lat, lon]",
        )
        ok = False
    if not -180 <= lon <= 180:
        rd.out.error(
            rd.line(key),
            key,
            f"longitude {lon:g} is out of range",
            "[-180, 180] degrees; the order is [lat, lon]",
        )
        ok = False
    return (lat, lon) if ok else None


def read_mapping(
    path: str | Path, out: Collector
) -> tuple[dict[str, Any], dict[str, int], set[str]] | None:
    """Read and parse a YAML mapping file; problems go to ``out``.

    Returns (values, line of each key, keys whose value was refused), or None when the
    file cannot be used at all.
    """
    try:
        text = read_text(path)
    except InputError as exc:
        out.error(0, "(file)", str(exc).split(": ", 1)[-1], "a YAML file")
        return None
    parsed = compose_mapping(text, out)
    if parsed is None:
        return None
    raw, lines = parsed
    refused = {k for k, v in raw.items() if v is REFUSED}
    for k in refused:
        del raw[k]
    return raw, lines, refused
