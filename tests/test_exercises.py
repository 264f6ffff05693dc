"""The exercise convention, proven for every solution notebook (docs/exercises.md).

* Static: every question has an answer cell with markers, >= 1 visible and >= 1 hidden test, a
  `check("qN")` cell and points > 0; every notebook has >= 2 questions; the generated exercise has
  no hidden tests and no solution markers.
* `test_committed_exercises_are_assign_output`: `exercises/` is byte-identical to what
  `mfmlab assign solutions/ --out exercises/` writes (and holds nothing else).
* Full marks / zero: each solution notebook and its generated exercise are graded by the real
  grading path (`mfmlab.grading.grade.grade_notebook`: the batch worker's code run in-process, so
  sandboxed kernel, remote calls and tests in the grader's process, without a worker start-up);
  the solution must earn exactly the notebook's total points and the exercise exactly 0 (points
  are sums of the declared numbers: exact comparison). The batch wrapper itself is exercised by
  tests/test_grading_hostile.py and tests/test_grading_cli.py.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from mfmlab.grading.assign import assign, exercise_text
from mfmlab.grading.grade import grade_notebook
from mfmlab.grading.layout import BEGIN, END, HIDDEN_TAG, cell_tags, questions, read_notebook
from mfmlab.grading.sandbox import Limits

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = sorted((ROOT / "solutions").glob("*.ipynb"))
IDS = [p.stem for p in SOLUTIONS]
LIMITS = Limits(timeout_s=240, cell_timeout_s=120, call_timeout_s=60)  # the course rule is < 60 s per notebook


@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_every_question_has_answer_cells_and_visible_and_hidden_tests(path: Path):
    """Each question qN: >= 1 answer cell with BEGIN/END markers, >= 1 visible and >= 1 hidden
    test, a check("qN") cell, points > 0; and the notebook has at least two questions."""
    qs = questions(read_notebook(path), path.name)
    assert len(qs) >= 2, f"{path.name}: {len(qs)} question(s) {sorted(qs)}; the convention asks for at least two"
    problems = []
    for q, info in sorted(qs.items()):
        if not info.answer_cells:
            problems.append(f"{q}: no answer cell with '{BEGIN}' before its tests cell")
        if not info.visible:
            problems.append(f"{q}: no visible test (a cell tagged 'tests')")
        if not info.hidden:
            problems.append(f"{q}: no hidden test (a cell tagged 'hidden-tests')")
        if not info.check_cells:
            problems.append(f"{q}: no check({q!r}) cell")
        if info.points <= 0:
            problems.append(f"{q}: its tests are worth {info.points} points")
    assert not problems, f"{path.name}:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_exercise_hides_solutions_and_hidden_tests(path: Path):
    """The generated exercise keeps every visible tests cell, has no hidden-tests cell, no marker
    and none of the solution code lines, and keeps the cell ids of the solution."""
    import nbformat

    sol = read_notebook(path)
    ex = nbformat.reads(exercise_text(path), as_version=4)
    assert not [c for c in ex.cells if HIDDEN_TAG in cell_tags(c)]
    text = "\n".join(c.source for c in ex.cells)
    assert BEGIN not in text and END not in text
    hidden_names = [t.name for q in questions(sol, path.name).values() for t in q.hidden]
    leaked = [n for n in hidden_names if n in text]
    assert not leaked, f"{path.name}: hidden test names appear in the exercise: {leaked}"
    kept = [c.id for c in sol.cells if HIDDEN_TAG not in cell_tags(c)]
    assert [c.id for c in ex.cells] == kept


def test_committed_exercises_are_assign_output(tmp_path: Path):
    """exercises/ == `mfmlab assign solutions/ --out exercises/`, byte for byte, and nothing else."""
    assign(ROOT / "solutions", tmp_path)
    want = {p.name: p.read_bytes() for p in tmp_path.glob("*.ipynb")}
    have = {p.name: p.read_bytes() for p in (ROOT / "exercises").glob("*.ipynb")}
    assert sorted(have) == sorted(want), ("exercises/ and solutions/ hold different notebooks; run "
                                          "`.venv/bin/mfmlab assign solutions/ --out exercises/`")
    stale = [n for n in want if have[n] != want[n]]
    assert not stale, f"out of date: {stale}; run `.venv/bin/mfmlab assign solutions/ --out exercises/`"


@pytest.mark.notebook
@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_solution_earns_full_marks_and_exercise_zero(path: Path, tmp_path: Path):
    """Through the real grader: solution = total points of the notebook, exercise = 0 (exact)."""
    tests_dir = tmp_path / "tests"
    assign(path, tmp_path / "ex", tests_out=tests_dir)
    bundle = tests_dir / f"{path.stem}.py"
    total = sum(q.points for q in questions(read_notebook(path), path.name).values())
    rows = {student: grade_notebook(src, bundle, limits=LIMITS, student=student)
            for student, src in (("solution", path), ("exercise", tmp_path / "ex" / path.name))}

    def report(r):
        bad = [f"{o['question']}/{o['name']}: {o['status']}: {o['message'][:300]}" for o in r["outcomes"]
               if (o["status"] != "pass") == (r["student"] == "solution")]
        return f"status {r['status']}; notes {r['notes']}; " + "; ".join(bad)

    sol, ex = rows["solution"], rows["exercise"]
    assert sum(o["points"] for o in sol["outcomes"]) == total, f"{path.name}: the grader found other tests than the notebook"
    assert sum(o["earned"] for o in sol["outcomes"]) == total, f"{path.name} solution: {report(sol)}"
    assert sol["status"] == "ok", f"{path.name} solution: {report(sol)}"
    assert sum(o["earned"] for o in ex["outcomes"]) == 0.0, f"{path.name} exercise earns points: {report(ex)}"
