"""Labelling the grasps of a partition: :class:`GraspLabeller`, one results row per grasp.

A labeller keeps what is costly to make and shared by many grasps: each hand, loaded once
(by its name or path and its hand options; at most :data:`MAX_HANDS` kept), and each
template's reference grasp and carried contacts, built once. One labeller serves one thread:
the single-process run makes one, and a Dask worker one per thread
(:mod:`prehensile.outputs.datasets.cluster`).

A grasp that cannot be read, built or analysed gives a row whose ``error`` says where (the
dataset file and line, or the table and row) and why; the others are unaffected. Every
``Exception`` is caught that way, so one grasp never stops a run of millions.
"""

from __future__ import annotations

import json
import time
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InvalidInputError, PrehensileError, SpecError
from ...hands.carried import CarriedContacts, carry_contacts
from ...hands.loading import load_hand
from ...model.contact import Contact
from ...model.grasp import Grasp
from ...model.stiffness import Stiffness
from ...numerics.validation import summary
from ..analysis import analyse
from ..grasp_builder import build_grasp
from ..grasp_file import GraspSpec, parse_spec
from ..load_spec import load_options
from .rows import error_row, report_row
from .sources import MAX_LINE_BYTES, ConfigRows, Partition, SpecLines, Template
from .writer import encode

#: Most hands a labeller keeps loaded (the least recently used is dropped beyond).
MAX_HANDS = 32


@dataclass(frozen=True)
class LabelledPartition:
    """A partition's rows, encoded as its results file.

    Attributes:
        index: The partition's number.
        grasps: Its rows (one per grasp).
        errors: Its rows with an error.
        data: The file's bytes (:func:`~.writer.encode`).
    """

    index: int
    grasps: int
    errors: int
    data: bytes


@dataclass(frozen=True)
class LabelOptions:
    """What each grasp's analysis computes (the keywords of :func:`~prehensile.analyse`).

    Attributes:
        quality: The Section 4 quality index.
        free_motion: The free-motion cone (Algorithm 1).
        metrics: The classic, kinematics-blind metrics.
    """

    quality: bool = True
    free_motion: bool = True
    metrics: bool = True

    def __post_init__(self) -> None:
        for name, value in self.to_dict().items():
            if not isinstance(value, bool):
                raise InvalidInputError(
                    f"LabelOptions.{name} must be True or False, got {summary(value)}"
                )

    def to_dict(self) -> dict[str, bool]:
        """The options by name (they are part of a results folder's manifest)."""
        return {"quality": self.quality, "free_motion": self.free_motion, "metrics": self.metrics}


@dataclass
class _TemplateState:
    """What a template's rows share: its hand, reference grasp and carried contacts."""

    spec: GraspSpec
    hand: Any
    reference: Grasp
    carried: CarriedContacts
    stiffness: Stiffness | None
    keywords: dict[str, Any]


class GraspLabeller:
    """Turns partitions of a dataset into results rows, reusing hands and templates.

    Attributes:
        options: What each analysis computes.
        hands_loaded: How many times a hand was loaded (a hand is loaded once while kept).
    """

    def __init__(self, options: LabelOptions | None = None) -> None:
        self.options = LabelOptions() if options is None else options
        self.hands_loaded = 0
        self._hands: OrderedDict[str, Any] = OrderedDict()
        self._templates: dict[str, _TemplateState] = {}

    def label(self, part: Partition) -> list[dict[str, Any]]:
        """The results rows of a partition's grasps, in order (one per grasp, never fewer).

        Raises:
            TypeError: if ``part`` is not a partition.
        """
        if isinstance(part, SpecLines):
            return [self._line_row(part, i) for i in range(len(part))]
        if isinstance(part, ConfigRows):
            return self._config_rows(part)
        raise TypeError(f"not a dataset partition: {type(part).__name__}")

    def encoded(self, part: Partition, file_format: str) -> LabelledPartition:
        """The partition's rows as its results file (``"parquet"`` or ``"jsonl"``)."""
        rows = self.label(part)
        errors = sum(r["error"] is not None for r in rows)
        return LabelledPartition(part.index, len(rows), errors, encode(rows, file_format))

    def hand(self, spec: GraspSpec) -> Any:
        """The grasp file's hand, loaded once; None when it does not load (an error to report).

        The key is the hand's name or path and its hand options.
        """
        kw = spec.hand_options.keywords()
        key = repr((spec.hand, sorted(kw.items())))
        if key in self._hands:
            self._hands.move_to_end(key)
            return self._hands[key]
        try:
            hand = load_hand(spec.hand, **kw)
        except (PrehensileError, OSError):
            hand = None  # build_grasp loads it again and names the field of the error
        self.hands_loaded += 1
        self._hands[key] = hand
        if len(self._hands) > MAX_HANDS:
            self._hands.popitem(last=False)
        return hand

    def _keywords(self, spec: GraspSpec, grasp: Grasp) -> dict[str, Any]:
        """The keywords of :func:`~prehensile.analyse`: options, the file's quality and load."""
        return {**self.options.to_dict(), **spec.quality, **load_options(spec.loads, grasp)}

    # ------------------------------------------------------------------ grasp files
    def _line_row(self, part: SpecLines, i: int) -> dict[str, Any]:
        number, raw = part.lines[i]
        label = f"{part.source}:{number}"
        grasp_id = part.first + i
        name: str | None = None
        hand_name: str | None = None
        q = None
        try:
            data = _json_line(raw)
            if isinstance(data, Mapping) and isinstance(data.get("name"), str):
                name = data["name"]
            spec = parse_spec(data, source=Path(label))
            hand = self.hand(spec)
            grasp = build_grasp(spec, hand=hand)
            hand_name, q = grasp.hand.name, grasp.q
            report = analyse(grasp, **self._keywords(spec, grasp))
            return report_row(grasp_id, name, report)
        except Exception as exc:  # reported in its row: one grasp never stops the run
            text = str(exc)
            where = "" if text.startswith(label) else f"{label}: "
            return error_row(grasp_id, name, exc, where, hand=hand_name, q=q)

    # ------------------------------------------------------------------ template rows
    def _config_rows(self, part: ConfigRows) -> list[dict[str, Any]]:
        state = self._template(part.template)
        spec = state.spec
        rows = []
        for i in range(len(part)):
            grasp_id = part.first + i
            where = f"{part.table}, {part.place} {part.lines[i]}: "
            q = part.values[i]
            problem = part.problems[i]
            if problem is not None:
                error = SpecError(problem)
                rows.append(error_row(grasp_id, spec.name, error, where, state.hand.name, q))
                continue
            try:
                grasp = self._carried_grasp(state, q)
                report = analyse(grasp, **state.keywords)
                rows.append(report_row(grasp_id, spec.name, report))
            except Exception as exc:  # reported in its row: one grasp never stops the run
                rows.append(error_row(grasp_id, spec.name, exc, where, state.hand.name, q))
        return rows

    def _template(self, template: Template) -> _TemplateState:
        state = self._templates.get(template.key)
        if state is None:
            spec = template.spec
            hand = self.hand(spec)
            reference = build_grasp(spec, hand=hand)
            assert reference.q is not None  # a grasp file's grasp has its hand's q
            carried = carry_contacts(
                reference.hand, reference.q, reference.contacts, check_limits=False
            )
            stiffness = None if spec.stiffness is None else Stiffness(**spec.stiffness)
            keywords = self._keywords(spec, reference)  # the same hand and d at every row
            state = _TemplateState(spec, reference.hand, reference, carried, stiffness, keywords)
            self._templates[template.key] = state
        return state

    def _carried_grasp(self, state: _TemplateState, q: np.ndarray) -> Grasp:
        """The template's grasp at q, its contacts carried with their links."""
        contacts = state.carried.at(q, check_limits=False)  # the limits: hand.grasp's
        grasp: Grasp = state.hand.grasp(
            q,
            contacts,
            object_origin=state.reference.object_origin,
            stiffness=state.stiffness,
            check_limits=state.spec.check_limits,
        )
        return grasp


def warm_up() -> float:
    """Run one small analysis so that the compiled kernels are loaded; returns its seconds.

    numba caches the compiled kernels beside the modules: a process loads them from there on
    first use (or compiles them, once, on a fresh install). A worker calls this when it
    starts, so that its first partition does not pay it.
    """
    t0 = time.perf_counter()
    corners = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]])
    contacts = [Contact(p, -p, friction=0.5) for p in corners / np.sqrt(3.0)]
    analyse(Grasp.from_matrices(contacts)).check()
    return time.perf_counter() - t0


def _json_line(raw: bytes) -> Any:
    """One JSONL line as Python data: strict JSON (no NaN, no repeated key), UTF-8.

    Raises:
        SpecError: for a line that is too long, not UTF-8 or not JSON.
    """
    if not raw:
        raise SpecError(f"the line is longer than {MAX_LINE_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(f"not UTF-8 text (byte {exc.start})") from None
    try:
        return json.loads(text, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise SpecError(f"not JSON ({exc.msg} at column {exc.colno})") from None
    except RecursionError:
        raise SpecError("not a grasp file: nested too deeply") from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise SpecError(f"key {key!r} given twice in one mapping")
        out[key] = value
    return out


def _no_constant(name: str) -> Any:
    raise SpecError(f"{name} is not a JSON number")
