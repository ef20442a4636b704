"""Examples 1-5 (examples/example_[1-5]_*.py) run and reproduce the paper's conclusions."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("example_[1-5]_*.py"))


def test_the_five_section2_examples_exist():
    assert [p.name.split("_")[1] for p in EXAMPLES] == ["1", "2", "3", "4", "5"]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_reproduces_the_paper(path, capsys):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main() == 0
    out = capsys.readouterr().out
    assert "MISMATCH" not in out and "reproduced." in out
