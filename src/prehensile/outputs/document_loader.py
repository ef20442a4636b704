"""Reading a grasp file into plain Python data, safe against hostile files: :func:`read_document`.

A grasp file is a small, shallow document written by a person or a script. The loader reads
it as such and refuses, with a :class:`~prehensile.SpecError` naming the file and the field,
anything that could make a small file cost a lot of memory or time, or be read ambiguously:

- a file larger than :data:`MAX_FILE_BYTES` (checked before reading; at most that many bytes
  are ever read), or that is not a regular file (a FIFO, a device, a directory);
- collections nested deeper than :data:`MAX_DEPTH`, a list or mapping of more than
  :data:`MAX_ITEMS` entries, a scalar longer than :data:`MAX_SCALAR_CHARS` characters;
- YAML anchors and aliases (``&a`` / ``*a``: the "billion laughs" expansion), and tags other
  than the core ones (``!!str``, ``!!int``, ``!!float``, ``!!bool``, ``!!null``, ``!!seq``,
  ``!!map``);
- a key given twice in one mapping (YAML and JSON alike: no "last one wins"), and mapping keys
  that are not strings;
- more than one YAML document, and numbers that overflow a double (``1e400``).

YAML is parsed event by event (libyaml when PyYAML has it) and the document is built with an
explicit stack, never by recursion. Plain scalars are resolved by the YAML 1.2 core schema,
which reads numbers as JSON does: ``1e6``, ``1.0e-5`` and ``-2E3`` are numbers, ``yes``,
``on`` and ``2024-01-01`` are strings. JSON goes through :mod:`json` after a linear scan bounds
its nesting, with hooks that catch repeated keys, huge integers and overflowing numbers.
"""

from __future__ import annotations

import json
import math
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from ..errors import SpecError
from .spec_validator import SpecValidator, describe, join_path, key_problem

#: Largest grasp file read (2 MiB). The bundled ones are about 1 kB; a convex hull of 20,000
#: vertices written out in full is under 1 MiB. Parsing this much takes well under a second.
MAX_FILE_BYTES = 2 * 1024 * 1024
#: Deepest nesting of lists and mappings. The schema needs 3 (``object.vertices[i][j]``).
MAX_DEPTH = 32
#: Most entries in one list or mapping (a hull's vertices, a hand's DoF, the contacts).
MAX_ITEMS = 100_000
#: Longest scalar (a path, a name, a number written out); PATH_MAX on Linux is 4096.
MAX_SCALAR_CHARS = 4096

_CORE = "tag:yaml.org,2002:"
_NULL = re.compile(r"~|null|Null|NULL|")
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_INT = re.compile(r"[-+]?[0-9]+")
_INT_OCT = re.compile(r"0o[0-7]+")
_INT_HEX = re.compile(r"0x[0-9a-fA-F]+")
_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?")
_INF = re.compile(r"[-+]?\.(?:inf|Inf|INF)")
_NAN = re.compile(r"\.(?:nan|NaN|NAN)")
#: A JSON string (escapes included) or a bracket: what the nesting scan of a JSON file sees.
_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]', re.DOTALL)
#: The same with commas, and object keys (a string followed by a colon) marked.
_JSON_PATH_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"(?P<key>\s*:)?|[\[\]{},]', re.DOTALL)


class _Refused(Exception):
    """A problem found while building the document: the field path and what is wrong."""

    def __init__(self, path: str, problem: str) -> None:
        super().__init__(problem)
        self.path = path
        self.problem = problem


def read_document(path: str | Path) -> Any:
    """Read a grasp file (``.json`` as JSON, anything else as YAML) within the limits above.

    Args:
        path: The grasp file.

    Returns:
        The document: dicts with string keys, lists, strings, ints, floats, booleans, None.

    Raises:
        SpecError: naming the file (and the field, where there is one) if the file is missing,
            unreadable, too large, not UTF-8, not valid YAML/JSON, or breaks a limit above.
    """
    p = Path(path)
    v = SpecValidator(p)
    text = _read_text(p)
    try:
        if p.suffix.lower() == ".json":
            return _load_json(text)
        return _load_yaml(text)
    except _Refused as exc:
        raise v.error(exc.path, exc.problem) from None


def _read_text(p: Path) -> str:
    try:
        info = p.stat()
    except FileNotFoundError:
        raise SpecError(f"{p}: no such grasp file") from None
    except (OSError, ValueError) as exc:
        raise SpecError(f"{p}: cannot read the grasp file ({_reason(exc)})") from None
    if not stat.S_ISREG(info.st_mode):
        raise SpecError(f"{p}: not a regular file; a grasp file is a .yaml or .json file")
    if info.st_size > MAX_FILE_BYTES:
        raise SpecError(f"{p}: {info.st_size} bytes, larger than {MAX_FILE_BYTES} (MAX_FILE_BYTES)")
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"{p}: cannot read the grasp file ({_reason(exc)})") from None
    if len(raw) > MAX_FILE_BYTES:  # grew since stat
        raise SpecError(f"{p}: larger than {MAX_FILE_BYTES} bytes (MAX_FILE_BYTES)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SpecError(f"{p}: not UTF-8 text (byte {exc.start} cannot be decoded)") from None


def _reason(exc: Exception) -> str:
    return getattr(exc, "strerror", None) or type(exc).__name__


# ------------------------------------------------------------------------------- YAML
def _load_yaml(text: str) -> Any:
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    builder = _Builder()
    try:
        for event in yaml.parse(text, Loader=loader):
            builder.feed(event)
    except yaml.MarkedYAMLError as exc:  # named after the field being read when it failed
        if "maximum nesting depth" in str(exc.problem):  # libyaml's own bound, at 1000
            raise _Refused(builder.where(), _too_deep()) from None
        raise _Refused(builder.where(), f"not valid YAML: {_yaml_problem(exc)}") from None
    except yaml.YAMLError as exc:
        raise _Refused(builder.where(), f"not valid YAML: {_one_line(str(exc))}") from None
    return builder.root


def _yaml_problem(exc: yaml.MarkedYAMLError) -> str:
    mark = exc.problem_mark or exc.context_mark
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    words = " ".join(w for w in (exc.context, exc.problem) if w)
    return _one_line(f"{where}{words or 'cannot be parsed'}")


def _too_deep() -> str:
    return f"lists and mappings nested deeper than {MAX_DEPTH} levels (MAX_DEPTH)"


def _one_line(text: str, limit: int = 200) -> str:
    flat = " ".join(text.split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


class _Frame:
    """An open list or mapping: its value, field path, and (mappings) the key awaiting a value."""

    __slots__ = ("key", "lines", "path", "value")

    def __init__(self, value: Any, path: str) -> None:
        self.value = value
        self.path = path
        self.key: str | None = None
        self.lines: dict[str, int] = {}

    def child_path(self) -> str:
        if isinstance(self.value, list):
            return f"{self.path}[{len(self.value)}]"
        return self.path if self.key is None else join_path(self.path, self.key)


class _Builder:
    """Builds one YAML document from parser events with an explicit stack."""

    def __init__(self) -> None:
        self.root: Any = None
        self.stack: list[_Frame] = []
        self.documents = 0

    def where(self) -> str:
        return self.stack[-1].child_path() if self.stack else ""

    def feed(self, event: yaml.Event) -> None:
        if isinstance(event, yaml.DocumentStartEvent):
            self.documents += 1
            if self.documents > 1:
                raise _Refused("", "holds more than one YAML document (a second ---)")
            return
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(
                self.where(), f"YAML alias *{_one_line(str(event.anchor), 40)} is not allowed "
                "in grasp files (no anchors or aliases); write the value out")  # fmt: skip
        if isinstance(event, yaml.CollectionEndEvent):
            self.stack.pop()
            return
        if not isinstance(event, yaml.NodeEvent):
            return  # stream start and end, document end
        if event.anchor is not None:
            raise _Refused(
                self.where(), f"YAML anchor &{_one_line(str(event.anchor), 40)} is not allowed "
                "in grasp files (no anchors or aliases); write the value out")  # fmt: skip
        if isinstance(event, yaml.ScalarEvent):
            self.add(self.scalar(event), event)
        elif isinstance(event, yaml.SequenceStartEvent):
            self.open([], event, "seq")
        elif isinstance(event, yaml.MappingStartEvent):
            self.open({}, event, "map")

    def open(self, value: Any, event: yaml.CollectionStartEvent, kind: str) -> None:
        if event.tag not in (None, "!", _CORE + kind):
            raise _Refused(self.where(), f"YAML tag {_one_line(event.tag, 60)} is not allowed")
        if len(self.stack) >= MAX_DEPTH:
            raise _Refused(self.where(), _too_deep())
        path = self.add(value, event)
        self.stack.append(_Frame(value, path))

    def add(self, value: Any, event: yaml.NodeEvent) -> str:
        """Put a value where the document expects the next node; returns its field path."""
        if not self.stack:
            self.root = value
            return ""
        top = self.stack[-1]
        if len(top.value) >= MAX_ITEMS and (isinstance(top.value, list) or top.key is None):
            raise _Refused(top.path, f"more than {MAX_ITEMS} entries (MAX_ITEMS)")
        if isinstance(top.value, list):
            path = top.child_path()
            top.value.append(value)
            return path
        line = event.start_mark.line + 1 if event.start_mark is not None else 0
        if top.key is None:
            if not isinstance(value, str):
                raise _Refused(top.path, f"{key_problem(top.path)}, got {describe(value)}")
            if value in top.lines:
                raise _Refused(
                    join_path(top.path, value),
                    f"given twice (lines {top.lines[value]} and {line}); keep one",
                )
            top.lines[value] = line
            top.key = value
            return top.path
        path = join_path(top.path, top.key)
        top.value[top.key] = value
        top.key = None
        return path

    def scalar(self, event: yaml.ScalarEvent) -> Any:
        text = event.value
        if len(text) > MAX_SCALAR_CHARS:
            raise _Refused(
                self.where(),
                f"a scalar of {len(text)} characters, longer than {MAX_SCALAR_CHARS} "
                "(MAX_SCALAR_CHARS)",
            )
        tag = event.tag
        if tag is None and event.implicit[0]:
            return self.plain(text)
        if tag in (None, "!", _CORE + "str"):
            return text
        kind = tag[len(_CORE) :] if tag.startswith(_CORE) else None
        if kind in ("int", "float", "bool", "null"):
            value = self.plain(text)
            ok = {
                "int": isinstance(value, int) and not isinstance(value, bool),
                "float": isinstance(value, (int, float)) and not isinstance(value, bool),
                "bool": isinstance(value, bool),
                "null": value is None,
            }[kind]
            if ok:
                return float(value) if kind == "float" else value
            raise _Refused(self.where(), f"!!{kind} {describe(text)} is not a {kind}")
        raise _Refused(self.where(), f"YAML tag {_one_line(tag, 60)} is not allowed")

    def plain(self, text: str) -> Any:
        """A plain scalar by the YAML 1.2 core schema (numbers as JSON reads them)."""
        if _NULL.fullmatch(text):
            return None
        if text in _BOOL:
            return _BOOL[text]
        if _INT.fullmatch(text):
            return _integer(text, self.where())
        if _INT_OCT.fullmatch(text):
            return _integer(text[2:], self.where(), 8)
        if _INT_HEX.fullmatch(text):
            return _integer(text[2:], self.where(), 16)
        if _FLOAT.fullmatch(text):
            return _real(text, self.where())
        if _INF.fullmatch(text):
            return -math.inf if text.startswith("-") else math.inf
        if _NAN.fullmatch(text):
            return math.nan
        return text


def _integer(text: str, where: str, base: int = 10) -> int:
    digits = len(text.lstrip("+-"))
    if digits > 1000:  # int() refuses past 4300 digits; nothing in a grasp needs 20
        raise _Refused(where, f"an integer of {digits} digits is out of range")
    return int(text, base)


def _real(text: str, where: str) -> float:
    x = float(text)
    if math.isinf(x):
        raise _Refused(where, f"{_one_line(text, 40)} overflows a double (the largest is 1.8e308)")
    return x


# ------------------------------------------------------------------------------- JSON
class _Marker:
    """What a JSON hook could not accept, reported with its field path by the final walk."""

    __slots__ = ("key", "problem")

    def __init__(self, problem: str, key: str | None = None) -> None:
        self.problem = problem
        self.key = key


def _json_object(pairs: list[tuple[str, Any]]) -> Any:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            return _Marker("given twice; keep one", key)
        out[key] = value
    return out


def _json_int(text: str) -> Any:
    digits = len(text.lstrip("-"))
    return _Marker(f"an integer of {digits} digits is out of range") if digits > 1000 else int(text)


def _json_float(text: str) -> Any:
    x = float(text)
    return _Marker(f"{_one_line(text, 40)} overflows a double") if math.isinf(x) else x


def _load_json(text: str) -> Any:
    depth = 0
    for token in _JSON_TOKEN.finditer(text):
        c = token.group()
        if c in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise _Refused(_json_path_at(text, token.start()), _too_deep())
        elif c in "]}":
            depth -= 1
    try:
        data = json.loads(
            text, object_pairs_hook=_json_object, parse_int=_json_int, parse_float=_json_float
        )
    except json.JSONDecodeError as exc:
        raise _Refused(
            "", f"not valid JSON: line {exc.lineno}, column {exc.colno}: {_one_line(exc.msg)}"
        ) from None
    except (ValueError, RecursionError) as exc:
        raise _Refused("", f"not valid JSON: {_one_line(str(exc))}") from None
    _check_json(data)
    return data


def _json_path_at(text: str, end: int) -> str:
    """The field path of the JSON value that starts at offset ``end`` (for a message)."""
    frames: list[list[Any]] = []  # [key or None] for objects, [index] for arrays
    for token in _JSON_PATH_TOKEN.finditer(text, 0, end):
        c = token.group()
        if c in "[{":
            frames.append([0] if c == "[" else [None])
        elif c in "]}":
            del frames[-1:]
        elif c == ",":
            if frames and isinstance(frames[-1][0], int):
                frames[-1][0] += 1
        elif frames and not isinstance(frames[-1][0], int) and token.group("key"):
            frames[-1][0] = json.loads(c[: c.rindex('"') + 1])
    path = ""
    for (part,) in frames[1:] if frames and frames[0][0] is None else frames:
        path = f"{path}[{part}]" if isinstance(part, int) else join_path(path, str(part))
    return path


def _check_json(data: Any) -> None:
    """Report the first marker (in document order) and any collection over MAX_ITEMS."""
    todo: list[tuple[Any, str]] = [(data, "")]
    while todo:
        value, path = todo.pop()
        if isinstance(value, _Marker):
            raise _Refused(join_path(path, value.key) if value.key else path, value.problem)
        if isinstance(value, (list, dict)) and len(value) > MAX_ITEMS:
            raise _Refused(path, f"more than {MAX_ITEMS} entries (MAX_ITEMS)")
        if isinstance(value, list):
            todo.extend((x, f"{path}[{i}]") for i, x in reversed(list(enumerate(value))))
        elif isinstance(value, dict):
            todo.extend((x, join_path(path, k)) for k, x in reversed(list(value.items())))
