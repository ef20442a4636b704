"""Hostile grasp files: the real CLI refuses each with exit 2 and one line naming file and field.

The cases: the "billion laughs" YAML, a 50 MB file, nesting 3,000 to 100,000 deep, 401-digit
integers, magnitudes that overflow the analysis, repeated keys, and the other grasp-file
failures of issue 19. Each runs the command line's entry point exactly as
``python -m prehensile analyse FILE`` does (``runpy`` on the package's ``__main__``) in a
process of its own whose address space is capped at what importing the command line needs
(``import prehensile.outputs.cli``: every library an analysis uses) plus 256 MB, with a 20 s
wall-time bound. That import takes about 2 s of CPU, so the processes are forked from one
interpreter that has made it (its ``VmPeak`` is the baseline), and three of the cases also
run as a fresh ``python -m prehensile`` under the same cap. In-process tests below cover the
loader's other refusals and the YAML 1.2 reading of numbers.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

import prehensile as ph
from prehensile.outputs.document_loader import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_ITEMS,
    MAX_SCALAR_CHARS,
    read_document,
)
from prehensile.outputs.grasp_builder import build_grasp
from prehensile.outputs.grasp_file import load_spec

#: Address space a run may use above the baseline of ``import prehensile.outputs.cli``.
HEADROOM = 256 * 2**20
#: Wall-time bound of one run.
TIMEOUT = 20.0
#: The forking runner: imports the command line, reports its VmPeak and VmHWM, then for each line
#: of stdin (JSON: file, stdout path, stderr path) forks a child that caps its address space
#: and runs ``python -m prehensile analyse FILE`` as runpy does, and answers with JSON (exit
#: code, seconds, peak RSS in bytes).
RUNNER = f"""
import json, os, resource, runpy, signal, sys, time
import prehensile.outputs.cli
status = dict(line.split(":", 1) for line in open("/proc/self/status"))
peak, rss = (int(status[k].split()[0]) * 1024 for k in ("VmPeak", "VmHWM"))
print(json.dumps([peak, rss]), flush=True)
limit = peak + {HEADROOM}
for line in sys.stdin:
    grasp, out, err = json.loads(line)
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        for fd, name in ((1, out), (2, err)):
            os.dup2(os.open(name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
        sys.argv = ["prehensile", "analyse", grasp]
        code = 1
        try:
            runpy.run_module("prehensile", run_name="__main__", alter_sys=True)
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except BaseException:
            import traceback
            traceback.print_exc()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        if time.perf_counter() - t0 > {TIMEOUT}:
            os.kill(pid, signal.SIGKILL)
        time.sleep(0.005)
    print(json.dumps([os.waitstatus_to_exitcode(status), time.perf_counter() - t0,
                      usage.ru_maxrss * 1024]), flush=True)
"""

HEAD = "hand: star_gripper\nq: [0.511324865]\nfriction: 1.0\n"
CONTACTS = (
    "contacts:\n"
    "  - {link: finger_1_tip, position: [0.0, 0.288675135, 0.0], normal: [0, -1, 0]}\n"
    "  - {link: finger_2_tip, position: [-0.25, -0.144337567, 0.0],"
    " normal: [0.866025404, 0.5, 0.0]}\n"
    "  - {link: finger_3_tip, position: [0.25, -0.144337567, 0.0],"
    " normal: [-0.866025404, 0.5, 0.0]}\n"
)
GOOD = HEAD + CONTACTS


def billion_laughs(use: str) -> str:
    """The classic: nine levels of nine aliases each, 10^9 strings once expanded."""
    lines = ['a0: &a0 ["lol"]']
    for k in range(1, 10):
        refs = ", ".join([f"*a{k - 1}"] * 9)
        lines.append(f"a{k}: &a{k} [{refs}]")
    return "unused:\n" + "".join(f"  {line}\n" for line in lines) + HEAD + CONTACTS + use


def json_of(text: str, contact: int | None = None, position: list[float] | None = None) -> str:
    """The YAML text as JSON, with one contact's position replaced."""
    data = yaml.safe_load(text)
    if contact is not None:
        data["contacts"][contact]["position"] = position
    return json.dumps(data)


def nested(depth: int) -> str:
    return HEAD.replace("q: [0.511324865]", "q: " + "[" * depth + "]" * depth) + CONTACTS


def replace_contact(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


@dataclass(frozen=True)
class Case:
    name: str
    suffix: str
    text: str | None  # None: written by a generator (big files)
    field: str  # what the one line names after the file ("" if only the file)


CASES = [
    Case("billion_laughs_check_limits", ".yaml", billion_laughs("check_limits: *a9\n"), "unused"),
    Case("billion_laughs_model", ".yaml", billion_laughs("model: *a9\n"), "unused"),
    Case("fifty_megabytes", ".yaml", None, ""),
    Case("million_numbers_in_q", ".yaml", None, "q"),
    Case("nesting_3000_yaml", ".yaml", nested(3_000), "q[0]: lists and mappings nested"),
    Case("nesting_100000_yaml", ".yaml", nested(100_000), "q[0]: lists and mappings nested"),
    Case("nesting_100000_json", ".json", None, "q[0][0][0]"),
    Case("digits_401_in_q", ".yaml", GOOD.replace("0.511324865", "9" * 401), "q[0]"),
    Case("digits_401_in_friction", ".yaml", GOOD.replace("friction: 1.0", "friction: " + "7" * 401),
         "friction"),
    Case("non_string_top_level_key", ".yaml", GOOD + "1: one\n", "top-level keys"),
    Case("stiffness_joint_wrong_length", ".yaml", GOOD + "stiffness: {joint: [1.0, 2.0, 3.0]}\n",
         "stiffness.joint"),
    Case("friction_1e308", ".yaml", GOOD.replace("friction: 1.0", "friction: 1e308"), "friction"),
    Case("stiffness_1e308", ".yaml", GOOD + "stiffness: {normal: 1e308}\n", "stiffness.normal"),
    Case("kappa_1e308", ".yaml", GOOD + "quality: {kappa: 1e308}\n", "quality.kappa"),
    Case("position_plus_1e200", ".yaml", replace_contact("[0.0, 0.288675135, 0.0]",
         "[1e200, 0.288675135, 0.0]"), "contacts[0].position[0]"),
    Case("position_minus_1e200", ".json", json_of(GOOD, 2, [0.25, -1e200, 0.0]),
         "contacts[2].position[1]"),
    Case("normal_1e200", ".yaml", replace_contact("normal: [0, -1, 0]", "normal: [1e200, 0, 0]"),
         "contacts[0].normal[0]"),
    Case("quality_f_min_above_default_f_max", ".yaml", GOOD + "quality: {f_min: 200}\n",
         "quality.f_min"),
    Case("object_origin_of_two_numbers", ".yaml", GOOD + "object_origin: [0, 0]\n",
         "object_origin"),
    Case("duplicate_key_yaml", ".yaml",
         GOOD.replace("friction: 1.0", "friction: -1\nfriction: 0.6"), "friction"),
    Case("duplicate_key_json", ".json",
         json_of(GOOD).replace('"friction": 1.0', '"friction": -1, "friction": 0.6'), "friction"),
]  # fmt: skip


def write_case(case: Case, folder: Path) -> Path:
    path = folder / f"{case.name}{case.suffix}"
    if case.text is not None:
        path.write_text(case.text)
    elif case.name == "fifty_megabytes":  # the issue's 4.7-million-number q
        with path.open("w") as f:
            f.write(GOOD.replace("q: [0.511324865]", "q:\n"))
            chunk = "- 0.511324865\n" * 10_000
            for _ in range(50 * 2**20 // len(chunk) + 1):
                f.write(chunk)
    elif case.name == "million_numbers_in_q":  # under the size limit, over the list limit
        path.write_text(GOOD.replace("0.511324865", ",".join(["0"] * (MAX_FILE_BYTES // 2 - 500))))
    elif case.name == "nesting_100000_json":
        path.write_text('{"q": ' + "[" * 100_000 + "]" * 100_000 + "}")
    return path


@dataclass(frozen=True)
class Run:
    returncode: int
    stdout: str
    stderr: str
    seconds: float
    max_rss: int  # bytes


@dataclass(frozen=True)
class Runs:
    baseline: tuple[int, int]  # VmPeak and VmHWM of ``import prehensile.outputs.cli``, bytes
    forked: dict[str, tuple[Path, Run]]
    fresh: dict[str, tuple[Path, Run]]


#: The cases also run as a fresh ``python -m prehensile analyse`` (about 2 s each).
FRESH = ("billion_laughs_check_limits", "fifty_megabytes", "nesting_100000_json")


#: A fresh interpreter that caps its address space, runs ``prehensile analyse PATH`` and writes
#: its own peak resident memory (VmHWM, this process image only) to HWM_FILE when it exits.
#: The child's ``ru_maxrss`` would not do: Linux carries the forking parent's resident size
#: into it, and the parent here is the whole test session.
FRESH_RUNNER = """
import resource, runpy, sys
limit, path, hwm_file = int(sys.argv[1]), sys.argv[2], sys.argv[3]
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
sys.argv = ["prehensile", "analyse", path]
try:
    runpy.run_module("prehensile", run_name="__main__", alter_sys=True)
finally:
    with open("/proc/self/status") as status:
        hwm = next(line for line in status if line.startswith("VmHWM:"))
    with open(hwm_file, "w") as out:
        out.write(str(int(hwm.split()[1]) * 1024))
"""


def run_fresh(path: Path, limit: int) -> Run:
    """``prehensile analyse path`` in a fresh interpreter under an address-space limit."""
    out, err = path.with_suffix(".fresh.out"), path.with_suffix(".fresh.err")
    hwm = path.with_suffix(".fresh.hwm")
    t0 = time.perf_counter()
    with out.open("w") as fo, err.open("w") as fe:
        args = [sys.executable, "-c", FRESH_RUNNER, str(limit), str(path), str(hwm)]
        proc = subprocess.Popen(args, stdout=fo, stderr=fe)
        try:
            code = proc.wait(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            code = proc.wait()
    seconds = time.perf_counter() - t0
    peak = int(hwm.read_text()) if hwm.is_file() else 2**62
    return Run(code, out.read_text(), err.read_text(), seconds, peak)


def warm_numba_cache(paths: list[Path]) -> None:
    """Run each file once in a fresh interpreter first, so that numba's cache holds its kernels.

    On a fresh install the first analysis that reaches a kernel compiles it (several hundred
    MiB of LLVM memory, once per install); that is the install's cost, not the input's, and
    the measured runs must not be charged with it.
    """
    for path in paths:
        args = [sys.executable, "-m", "prehensile", "analyse", str(path), "--quiet"]
        subprocess.run(args, capture_output=True, timeout=600)


@pytest.fixture(scope="module")
def hostile(tmp_path_factory) -> Runs:
    folder = tmp_path_factory.mktemp("hostile")
    paths = {case.name: write_case(case, folder) for case in CASES}
    warm_numba_cache([paths[name] for name in FRESH])
    runner = subprocess.Popen(
        [sys.executable, "-c", RUNNER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    assert runner.stdin is not None and runner.stdout is not None
    peak, rss = json.loads(runner.stdout.readline())
    fresh_runs: dict[str, tuple[Path, Run]] = {}

    def fresh() -> None:  # beside the forked runs: two cores
        for name in FRESH:
            fresh_runs[name] = (paths[name], run_fresh(paths[name], peak + HEADROOM))

    side = threading.Thread(target=fresh)
    side.start()
    forked = {}
    for name, path in paths.items():
        out, err = path.with_suffix(".out"), path.with_suffix(".err")
        runner.stdin.write(json.dumps([str(path), str(out), str(err)]) + "\n")
        runner.stdin.flush()
        code, seconds, max_rss = json.loads(runner.stdout.readline())
        forked[name] = (path, Run(code, out.read_text(), err.read_text(), seconds, max_rss))
    runner.stdin.close()
    runner.wait()
    side.join()
    return Runs((peak, rss), forked, fresh_runs)


def assert_refused(path: Path, run: Run, field: str) -> None:
    """Exit 2, one line on stderr naming the file and the field, nothing else."""
    assert run.returncode == 2, run.stderr[-2000:]
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr[-2000:]
    assert "Traceback" not in run.stderr and run.stdout == ""
    assert lines[0].startswith(f"prehensile: {path}: {field}"), lines[0]
    assert len(lines[0]) < len(str(path)) + 400


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_file_is_refused_in_one_line(hostile, case):
    path, run = hostile.forked[case.name]
    assert_refused(path, run, case.field)


@pytest.mark.parametrize("name", FRESH)
def test_hostile_file_is_refused_by_a_fresh_interpreter(hostile, name):
    path, run = hostile.fresh[name]
    assert_refused(path, run, next(c.field for c in CASES if c.name == name))


def test_hostile_runs_stay_within_memory_and_time(hostile):
    peak, rss = hostile.baseline
    print(
        f"\nbaseline (import prehensile.outputs.cli): VmPeak {peak / 2**20:.0f} MiB, "
        f"RSS {rss / 2**20:.0f} MiB"
    )
    runs = [(name, "forked", run) for name, (_, run) in hostile.forked.items()]
    runs += [(name, "fresh", run) for name, (_, run) in hostile.fresh.items()]
    for name, how, run in runs:
        print(f"{name:36s} {how:6s} {run.seconds:6.3f} s  peak RSS {run.max_rss / 2**20:6.1f} MiB")
        assert run.seconds < TIMEOUT
        assert run.max_rss < rss + HEADROOM


# ---------------------------------------------------------------------- in process
def write(tmp_path: Path, text: str | bytes, name: str = "grasp.yaml") -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def test_numbers_read_as_yaml_1_2_and_json_do(tmp_path):
    text = (
        "a: 1e6\nb: 1.0e-5\nc: -2E3\nd: +.5\ne: 0x1F\nf: 0o17\ng: 12\nh: .inf\ni: '1e6'\n"
        "j: yes\nk: on\nl: 2024-01-01\nm: 1_000\nn: ~\no: TRUE\np: !!float 3\nq: !!str 1e6\n"
        "r: 0755\n"
    )
    data = read_document(write(tmp_path, text))
    assert data == {
        "a": 1e6, "b": 1e-5, "c": -2000.0, "d": 0.5, "e": 31, "f": 15, "g": 12,
        "h": float("inf"), "i": "1e6", "j": "yes", "k": "on", "l": "2024-01-01", "m": "1_000",
        "n": None, "o": True, "p": 3.0, "q": "1e6", "r": 755,
    }  # fmt: skip
    assert type(data["a"]) is float and type(data["g"]) is int and type(data["p"]) is float


def test_the_issues_numbers_make_a_grasp(tmp_path):
    text = GOOD + "object_origin: [0, 1.0e-6, 0]\nquality: {kappa: 1e-5, f_max: 1E2}\n"
    spec = load_spec(write(tmp_path, text))
    assert spec.object_origin == (0.0, 1e-6, 0.0)
    assert spec.quality == {"kappa": 1e-5, "f_max": 100.0}
    build_grasp(spec)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (GOOD + "friction: 0.6\n", r"friction: given twice \(lines 3 and 8\)"),
        (GOOD.replace("normal: [0, -1, 0]}", "normal: [0, -1, 0], link: x}"),
         r"contacts\[0\]\.link: given twice"),
        (GOOD + "stiffness:\n  joint: 1\n  joint: 2\n", "stiffness.joint: given twice"),
        ("a: &x 1\n", "a: YAML anchor &x is not allowed"),
        (GOOD + "name: !!python/object/apply:os.system ['true']\n", "name: YAML tag"),
        (GOOD + "name: !!binary aGVsbG8=\n", "name: YAML tag tag:yaml.org,2002:binary"),
        (GOOD + "object: !!set {a: null}\n", "object: YAML tag"),
        (GOOD + "name: !!int x\n", 'name: !!int the string "x" is not a int'),
        (GOOD + "---\nhand: x\n", "more than one YAML document"),
        (GOOD + "? [a, b]\n: 1\n", r"top-level keys \(field names\) must be strings, got a list"),
        ("contacts: [{true: 1}]\n", r"contacts\[0\]: keys must be strings, got the boolean"),
        ("q: 1e400\n", "q: 1e400 overflows a double"),
        ("q: " + "1" * 1001 + "\n", "q: an integer of 1001 digits is out of range"),
        ("name: " + "x" * (MAX_SCALAR_CHARS + 1) + "\n", "name: a scalar of 4097 characters"),
        ("q: [" + "0," * MAX_ITEMS + "0]\n", f"q: more than {MAX_ITEMS} entries"),
        ("a: [" * (MAX_DEPTH + 1), f"nested deeper than {MAX_DEPTH} levels"),
        ("hand: [unclosed", "not valid YAML: line 2, column 1"),
        ("\tq: 1\n", "not valid YAML"),
    ],
)  # fmt: skip
def test_yaml_refusals_name_the_field(tmp_path, text, message):
    f = write(tmp_path, text)
    with pytest.raises(ph.SpecError, match=message) as info:
        load_spec(f)
    assert str(info.value).startswith(f"{f}: ") and "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"friction": 1, "friction": 2}', "friction: given twice"),
        ('{"contacts": [{}, {"link": "a", "link": "b"}]}', r"contacts\[1\]\.link: given twice"),
        ('{"q": [1e400]}', r"q\[0\]: 1e400 overflows a double"),
        ('{"q": ' + "1" * 1001 + "}", "q: an integer of 1001 digits"),
        ('{"q": [' + "0," * MAX_ITEMS + "0]}", f"q: more than {MAX_ITEMS} entries"),
        ("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "nested deeper than"),
        ('{"q": [1, 2', "not valid JSON: line 1, column 12"),
    ],
)
def test_json_refusals_name_the_field(tmp_path, text, message):
    f = write(tmp_path, text, "grasp.json")
    with pytest.raises(ph.SpecError, match=message) as info:
        read_document(f)
    assert str(info.value).startswith(f"{f}: ")


def test_brackets_inside_json_strings_do_not_count_as_nesting(tmp_path):
    deep = "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)
    text = '{"name": "' + "[{" * 100 + r'\\", "q": ' + deep + "}"
    assert read_document(write(tmp_path, text, "grasp.json"))["name"] == "[{" * 100 + "\\"


def test_files_that_are_not_grasp_files(tmp_path):
    with pytest.raises(ph.SpecError, match="not a regular file"):
        load_spec(tmp_path)
    with pytest.raises(ph.SpecError, match="not a regular file"):
        load_spec("/dev/zero")
    with pytest.raises(ph.SpecError, match=r"not UTF-8 text \(byte 6"):
        load_spec(write(tmp_path, b"hand: \xff\xfe\n"))
    with pytest.raises(ph.SpecError, match="larger than"):
        load_spec(write(tmp_path, "#" * (MAX_FILE_BYTES + 1)))
    # a byte-order mark is allowed, in YAML and JSON
    assert read_document(write(tmp_path, "\ufeffa: 1\n")) == {"a": 1}
    assert read_document(write(tmp_path, '\ufeff{"a": 1}', "g.json")) == {"a": 1}


def test_messages_summarise_values(tmp_path):
    long_name = "n" * 4000
    cases = [
        GOOD + f"model: {long_name}\n",
        GOOD.replace("star_gripper", long_name),
        GOOD + "check_limits: [" + "1, " * 5000 + "1]\n",
        GOOD.replace("q: [0.511324865]", "q: {" + long_name + ": 0.1}"),
        GOOD.replace("finger_1_tip", long_name),
        GOOD + f'name: "a\\nb\\u2028c{long_name}"\n',
    ]
    for text in cases:
        f = write(tmp_path, text)
        with pytest.raises(ph.PrehensileError) as info:
            build_grasp(load_spec(f))
        message = str(info.value)
        assert len(message) < len(str(f)) + 600 and "\n" not in message, message
        assert len(message.splitlines()) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (GOOD + "stiffness: {normal: 1e12, joint: 1e-6}\n",
         r"stiffness.normal: 1e\+12 against 1e-06 \(stiffness.joint\): .*MAX_STIFFNESS_RATIO"),
        (GOOD + "stiffness: {joint: 1e-13}\n", r"stiffness.joint: 1e-13 is out of range"),
        (GOOD + "stiffness: {joint: []}\n", "stiffness.joint: expected a number or one per"),
        (GOOD + "stiffness: {}\nname: 3\n", "name: expected a non-empty string"),
        (GOOD + "stiffness: {tangential: 0.5, normal: 1e12}\n",
         r"stiffness.normal: 1e\+12 against 0.5 \(stiffness.tangential\)"),
        (GOOD.replace("friction: 1.0", "friction: 1e-13"), r"friction: 1e-13 is out of range"),
        (GOOD + "torsional_friction: 2e9\n", r"torsional_friction: 2e\+09 is out of range"),
        (GOOD + "model: soft_finger\n", r"contacts\[0\].torsional_friction: a soft finger"),
        (GOOD.replace("friction: 1.0", "friction: 0\nmodel: soft_finger\ntorsional_friction: 1"),
         r"contacts\[0\].friction: a soft finger needs friction > 0"),
        (GOOD.replace("[0.25, -0.144337567, 0.0], normal: [-0.866025404, 0.5, 0.0]",
                      "[0.25, -0.144337567], normal: [-0.866025404, 0.5]"),
         r"contacts\[2\].position: 2 numbers, but contacts\[0\] has 3"),
        (GOOD + "quality: {f_max: 0.05}\n", r"quality.f_max: must exceed f_min = 0.1 \(the def"),
        (GOOD + "quality: {f_min: 1e-13}\n", r"quality.f_min: 1e-13 is out of range"),
        (GOOD.replace("0.511324865", "1e10"), r"q\[0\]: 1e\+10 is out of range"),
        (GOOD + "name: \"\\e[31mred\"\n", r'name: the string "\\x1b\[31mred" holds a control'),
        (GOOD.replace("finger_1_tip", "\"tip\\e[2J\""),
         r'contacts\[0\].link: the string "tip\\x1b\[2J" holds'),
    ],
)  # fmt: skip
def test_bounds_and_consistency_name_the_field(tmp_path, text, message):
    f = write(tmp_path, text)
    with pytest.raises(ph.SpecError, match=message) as info:
        build_grasp(load_spec(f))
    assert str(info.value).isprintable()


def test_object_origin_of_contacts_found_on_the_object(tmp_path):
    text = (Path(__file__).parents[1] / "examples" / "grasps" / "allegro_sphere.yaml").read_text()
    f = write(tmp_path, text + "object_origin: [0.088, 0.0]\n")
    with pytest.raises(ph.SpecError, match="object_origin: expected 3 numbers like the cont"):
        build_grasp(load_spec(f))
