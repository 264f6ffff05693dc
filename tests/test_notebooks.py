"""Notebook hygiene and headless execution of every course and solution notebook."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from notebook_runner import assert_ran_cleanly, execute_notebook

ROOT = Path(__file__).resolve().parents[1]
COURSE = sorted((ROOT / "notebooks").glob("*.ipynb"))
SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
EXERCISES = sorted((ROOT / "exercises").glob("*.ipynb"))
ALL = COURSE + SOLUTIONS + EXERCISES


def _ids(paths):
    return [str(p.relative_to(ROOT)) for p in paths]


@pytest.mark.parametrize("path", ALL, ids=_ids(ALL))
def test_notebook_committed_without_outputs(path: Path):
    nb = json.loads(path.read_text())
    dirty = [i for i, c in enumerate(nb["cells"])
             if c["cell_type"] == "code" and (c.get("outputs") or c.get("execution_count") is not None)]
    assert not dirty, f"{path.name}: cells {dirty} have outputs or execution counts; clear them before committing"


@pytest.mark.parametrize("path", ALL, ids=_ids(ALL))
def test_notebook_uses_no_sys_path_tricks(path: Path):
    src = "\n".join("".join(c["source"]) for c in json.loads(path.read_text())["cells"])
    assert "sys.path" not in src, f"{path.name} edits sys.path; mfmlab is installed editable, import it directly"


def test_course_has_the_notebook_map():
    numbers = sorted(p.name[:2] for p in COURSE)
    assert numbers[:1] == ["00"], f"notebook 00 is missing: {numbers}"


@pytest.mark.notebook
@pytest.mark.parametrize("path", COURSE + SOLUTIONS, ids=_ids(COURSE + SOLUTIONS))
def test_notebook_executes_headless(path: Path):
    """Top to bottom in a fresh kernel (nbclient, Agg, MFMLAB_SHORT=1): every cell runs, none errors."""
    assert_ran_cleanly(execute_notebook(path), path)
