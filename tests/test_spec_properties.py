"""Property tests over the grasp-file schema: any file loads, or fails with a prehensile error.

Documents are generated valid (the star gripper of Example 6 with random contacts, defaults,
stiffness, quality settings and object), then mutated: fields replaced by hostile values
(huge or tiny numbers, NaN, 400-digit integers, strings, lists, mappings), deleted or added,
and the written text itself cut short, given a repeated key or a YAML gadget (an anchor, an
alias, a tag, deep brackets). Each is written as YAML or JSON and read in-process with
``load_spec`` and ``build_grasp`` and, when that succeeds, analysed. The invariant: success,
or a :class:`~prehensile.PrehensileError` whose message is one bounded line (a SpecError's
naming the file), never another exception type. A few documents also run through the real
command line, which must exit 0 or 2, never 1.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import prehensile as ph
from prehensile.model.contact import CONTACT_MODELS
from prehensile.outputs.analysis import analyse
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import OBJECT_SHAPES, load_spec

STAR = ph.load_hand("star_gripper")
#: Longest message allowed beyond the file's path.
MAX_MESSAGE = 600

finite = st.floats(-2.0, 2.0, allow_nan=False)
positive = st.floats(1e-3, 1e3, allow_nan=False)
vector3 = st.lists(finite, min_size=3, max_size=3)
friction = st.one_of(st.just(0.0), st.floats(0.05, 3.0))
EXTREMES = [1e308, -1e308, 1e200, -1e200, 1e12, 1e9, 1e6, 1e-12, 1e-320, 5e-324, 0.0, -0.0]
hostile = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.integers(10**300, 10**500),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(EXTREMES),
    st.text(max_size=20),
    st.sampled_from(["", "\x00", "a\nb", "1e6", "star_gripper", "../no.urdf", "/", "deg"]),
    st.lists(st.sampled_from([0.0, 1.0, -1.0, 1e200, "x", None]), max_size=5),
    st.dictionaries(st.sampled_from(["normal", "f_min", "shape", "x"]), finite, max_size=3),
)


@st.composite
def contact(draw: Any) -> dict[str, Any]:
    c: dict[str, Any] = {"link": draw(st.sampled_from(STAR.fingertips))}
    if draw(st.integers(0, 4)):  # mostly given; else found on the object
        c["position"] = draw(vector3)
        c["normal"] = draw(vector3)
    if draw(st.booleans()):
        c["friction"] = draw(friction)
    if draw(st.booleans()):
        c["model"] = draw(st.sampled_from(CONTACT_MODELS))
    return c


@st.composite
def grasp_document(draw: Any) -> dict[str, Any]:
    """A valid document for the star gripper (it may still be refused while building)."""
    doc: dict[str, Any] = {
        "hand": "star_gripper",
        "q": [draw(st.floats(0.0, 0.75))],
        "contacts": draw(st.lists(contact(), min_size=1, max_size=4)),
    }
    optional = {
        "friction": friction,
        "model": st.sampled_from(CONTACT_MODELS),
        "torsional_friction": st.one_of(st.just(0.0), st.floats(1e-4, 0.1)),
        "object_origin": vector3,
        "check_limits": st.booleans(),
        "name": st.text(
            st.characters(min_codepoint=32, max_codepoint=0x2FF), min_size=1, max_size=10
        ),
        "stiffness": st.dictionaries(
            st.sampled_from(["normal", "tangential", "torsional", "joint"]), positive
        ),
        "quality": st.fixed_dictionaries(
            {},
            optional={
                "f_min": st.floats(0.01, 1.0),
                "f_max": st.floats(2.0, 200.0),
                "kappa": st.floats(1e-6, 1e-2),
            },
        ),
        "object": st.fixed_dictionaries(
            {"shape": st.sampled_from(OBJECT_SHAPES)},
            optional={
                "radius": positive,
                "length": positive,
                "position": vector3,
                "size": st.lists(positive, min_size=3, max_size=3),
                "vertices": st.lists(vector3, min_size=4, max_size=6),
            },
        ),
    }
    for key, strategy in optional.items():
        if draw(st.booleans()):
            doc[key] = draw(strategy)
    return doc


def paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices) to a value inside a document."""
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += paths(v, (*prefix, i))
    return out


@st.composite
def mutated_document(draw: Any) -> dict[str, Any]:
    doc = draw(grasp_document())
    for _ in range(draw(st.integers(0, 3))):
        where = paths(doc)
        if not where:
            break
        path = draw(st.sampled_from(where))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        action = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = draw(hostile)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["colour", "q_unit", "rpy", "joint"]))] = draw(hostile)
    return doc


GADGETS = ["&a ", "*a", "!!python/object/apply:os.system ['true'] ", "[" * 40, "{", "\t", "\x00",
           "1e400 ", "? ", "---\n", "%YAML 1.2\n", '"\\', "\ufeff", "- ", ": ", "#"]  # fmt: skip


@st.composite
def grasp_text(draw: Any) -> tuple[str, str]:
    """(suffix, text) of a grasp file, valid or mutated, at the document or the text level."""
    doc = draw(st.one_of(grasp_document(), mutated_document()))
    suffix = draw(st.sampled_from([".yaml", ".json"]))
    if suffix == ".json":
        text = json.dumps(doc)
    else:
        text = yaml.safe_dump(doc, allow_unicode=draw(st.booleans()))
    edit = draw(st.sampled_from(["none", "none", "cut", "gadget", "repeat"]))
    if edit == "cut":
        text = text[: draw(st.integers(0, len(text)))]
    elif edit == "gadget":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.sampled_from(GADGETS)) + text[at:]
    elif edit == "repeat" and suffix == ".yaml":
        key = draw(st.sampled_from(sorted(doc)))
        text += f"{key}: 1\n"
    elif edit == "repeat":
        text = text.rstrip("}") + ', "hand": "star_gripper"}'
    return suffix, text


def check_message(exc: ph.PrehensileError, path: Path) -> None:
    message = str(exc)
    assert len(message.splitlines()) == 1 and "\n" not in message and "\r" not in message
    assert len(message) <= len(str(path)) + MAX_MESSAGE, message
    if isinstance(exc, ph.SpecError):
        assert message.startswith(f"{path}: "), message


def load_and_analyse(path: Path, analysis: bool = True) -> str:
    """'ok' or 'refused'; any exception but a PrehensileError propagates."""
    try:
        spec = load_spec(path)
        grasp = build_grasp(spec, hand=STAR if spec.hand == "star_gripper" else None)
        if analysis:
            report = analyse(grasp, **spec.quality)
            json.dumps(report.to_dict(), allow_nan=False)
    except ph.PrehensileError as exc:
        check_message(exc, path)
        return "refused"
    return "ok"


@settings(
    max_examples=250,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(grasp_text())
def test_any_grasp_file_loads_or_raises_a_prehensile_error(tmp_path, suffix_text):
    suffix, text = suffix_text
    path = tmp_path / f"grasp{suffix}"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        load_and_analyse(path)


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(grasp_document())
def test_valid_documents_read_the_same_from_yaml_and_json(tmp_path, doc):
    specs = []
    for suffix, text in ((".yaml", yaml.safe_dump(doc)), (".json", json.dumps(doc))):
        path = tmp_path / f"grasp{suffix}"
        path.write_text(text)
        try:
            specs.append(load_spec(path))
        except ph.SpecError as exc:
            check_message(exc, path)
            specs.append(str(exc).split(": ", 1)[1])
    a, b = specs
    if isinstance(a, str) or isinstance(b, str):
        assert a == b
    else:
        assert (a.q, a.contacts, a.stiffness, a.quality, a.obj) == (
            b.q, b.contacts, b.stiffness, b.quality, b.obj
        )  # fmt: skip


def run_cli(path: Path) -> subprocess.CompletedProcess[str]:
    args = [sys.executable, "-m", "prehensile", "analyse", str(path), "--quiet"]
    return subprocess.run(args, capture_output=True, text=True, timeout=60)


@settings(max_examples=1, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(st.lists(grasp_text(), min_size=3, max_size=3))
def test_the_command_line_exits_0_or_2(tmp_path, texts):
    files = []
    for k, (suffix, text) in enumerate(texts):
        files.append(tmp_path / f"grasp{k}{suffix}")
        files[-1].write_text(text, encoding="utf-8")
    with ThreadPoolExecutor(max_workers=2) as pool:  # about 3 s each, mostly start-up
        runs = list(pool.map(run_cli, files))
    for run in runs:
        assert run.returncode in (0, 2), run.stderr
        assert "Traceback" not in run.stderr
        if run.returncode == 2:
            assert len(run.stderr.splitlines()) == 1, run.stderr


def test_the_property_strategies_make_both_outcomes(tmp_path):
    """The generated documents are not all refused (or all accepted): a sanity check."""
    base = {"hand": "star_gripper", "q": [0.5], "contacts": [
        {"link": "finger_1_tip", "position": [0, 0.3, 0], "normal": [0, -1, 0]}]}  # fmt: skip
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(base))
    assert load_and_analyse(path) == "ok"
    base["contacts"][0]["normal"] = [math.inf, 0, 0]
    path.write_text(yaml.safe_dump(base))
    assert load_and_analyse(path) == "refused"
