"""``mfmlab grade`` over a class: find submissions, run workers in parallel, write the gradebook.

Layout: ``SUBMISSIONS/<student>/<notebook>.ipynb`` (or a ``.zip`` of that, optionally wrapped in one
top folder), and ``TESTS/<notebook>.py`` from ``mfmlab assign --tests-out``. Each submission is
graded by a long-lived worker process (``mfmlab.grading.grade``); ``--jobs N`` workers run at once,
each with its own sandbox uid. A worker that overruns its hard limit or dies is killed together
with everything of its uid and replaced; that submission gets status ``timeout`` or ``ungraded``
and the batch goes on.
"""
from __future__ import annotations

import csv
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

from mfmlab.grading.layout import tests_in_cell
from mfmlab.grading.sandbox import UID_BASE, Limits, UidLease, isolation_available, kill_uid

__all__ = ["STATUSES", "find_submissions", "extract_zip", "grade_batch", "write_gradebook", "write_feedback"]

#: Every status a gradebook row can have.
STATUSES = ("ok", "error", "timeout", "memory", "killed", "missing", "ungraded")
STUDENT_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._@+-]{0,99}$")
MAX_ZIP_BYTES = 2 * 2**30      # total uncompressed size accepted from a zip
MAX_NOTEBOOK_BYTES = 50 * 2**20  # one submitted notebook


def extract_zip(archive: Path, dest: Path) -> Path:
    """Safely extract ``archive`` into ``dest``: no absolute or ``..`` paths, no links, size-capped."""
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as exc:
        raise ValueError(f"{archive}: not a readable zip file ({exc})") from exc
    with zf:
        total = 0
        for info in zf.infolist():
            name = info.filename
            if name.startswith("/") or ".." in Path(name).parts or "\\" in name:
                raise ValueError(f"{archive}: member {name!r} has an unsafe path; re-zip the submissions folder")
            if (info.external_attr >> 16) & 0o170000 == 0o120000:
                raise ValueError(f"{archive}: member {name!r} is a symbolic link; links are not accepted")
            total += info.file_size
            if total > MAX_ZIP_BYTES:
                raise ValueError(f"{archive}: more than {MAX_ZIP_BYTES // 2**30} GB uncompressed")
        zf.extractall(dest)
    entries = [p for p in dest.iterdir() if not p.name.startswith((".", "__MACOSX"))]
    if len(entries) == 1 and entries[0].is_dir() and not any(entries[0].glob("*.ipynb")):
        return entries[0]  # the zip wraps everything in one top folder
    return dest


def find_submissions(root: Path, notebooks: list[str]) -> list[dict[str, Any]]:
    """One entry per (student, notebook): ``path`` is None when the student did not hand it in."""
    if not root.is_dir():
        raise ValueError(f"grade: submissions folder {root} does not exist")
    found = []
    for sdir in sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith((".", "__MACOSX"))):
        if len(sdir.name) > 200 or any(ord(ch) < 32 for ch in sdir.name):
            raise ValueError(f"grade: student folder {sdir.name!r} in {root}: rename it to the student's login "
                             "(at most 200 characters, no control characters)")
        for nb in notebooks:
            path = sdir / f"{nb}.ipynb"
            found.append({"student": sdir.name, "notebook": nb, "path": str(path) if path.is_file() else None})
    if not found:
        raise ValueError(f"grade: {root} holds no student folders; expected {root}/<student>/<notebook>.ipynb")
    return found


def _natural(q: str) -> list[Any]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", q)]


def _fmt(x: float) -> str:
    return f"{x:g}"


def _cell(text: str) -> str:
    """Text safe for a spreadsheet: a leading = + - @ would start a formula, so it is quoted."""
    return "'" + text if text[:1] in ("=", "+", "-", "@") else text


class _Worker:
    """One worker process and its leased sandbox uid; restarted after a crash or an overrun."""

    def __init__(self, uid_base: int):
        self.lease = UidLease(uid_base) if isolation_available() else None
        self.uid = self.lease.uid if self.lease else None
        self.proc: subprocess.Popen | None = None
        self.lines: queue.Queue[str | None] = queue.Queue()

    def _spawn(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "mfmlab.grading.grade"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True,
                                     stderr=None if os.environ.get("MFMLAB_GRADE_DEBUG") else subprocess.DEVNULL,
                                     start_new_session=True)
        self.lines = queue.Queue()
        threading.Thread(target=self._pump, args=(self.proc, self.lines), daemon=True).start()

    @staticmethod
    def _pump(proc: subprocess.Popen, lines: queue.Queue) -> None:
        for line in proc.stdout:
            lines.put(line)
        lines.put(None)

    def run(self, task: dict[str, Any], hard_limit_s: float) -> dict[str, Any]:
        if self.proc is None or self.proc.poll() is not None:
            self._spawn()
        t0 = time.monotonic()
        err: object = "it sent no result"
        try:
            self.proc.stdin.write(json.dumps(task) + "\n")
            self.proc.stdin.flush()
            line = self.lines.get(timeout=hard_limit_s)
        except queue.Empty:
            self.kill()
            return _row(task, "timeout", [f"grading took longer than the hard limit of {hard_limit_s:g} s"], t0)
        except OSError as exc:
            line, err = None, exc
        if line is None:
            self.kill()
            return _row(task, "ungraded", [f"the grader worker died ({err})"], t0)
        return json.loads(line)

    def kill(self) -> None:
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
            self.proc = None
        if self.uid is not None:
            kill_uid(self.uid)

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
        self.kill()
        if self.lease is not None:
            self.lease.release()


def _row(task: dict[str, Any], status: str, notes: list[str], t0: float) -> dict[str, Any]:
    return {"student": task["student"], "notebook": task["notebook"], "status": status, "outcomes": [],
            "notes": notes, "seconds": round(time.monotonic() - t0, 2), "isolation": "", "uid": task.get("uid")}


def _zero_row(task: dict[str, Any], status: str, note: str, t0: float) -> dict[str, Any]:
    """A row without running anything: every test of the bundle (found by parsing it) earns 0."""
    path = Path(task["tests"])
    specs = tests_in_cell(path.read_text(), hidden=False, cell=0, where=str(path))
    row = _row(task, status, [note], t0)
    row["outcomes"] = [{"question": t.question, "name": t.name, "points": t.points, "earned": 0.0,
                        "status": "error", "message": note, "hint": ""} for t in specs]
    return row


def grade_batch(submissions: Path, tests: Path, *, jobs: int = 2, limits: Limits = Limits(),
                progress: bool = True, hide: list[Path] = (), uid_base: int = UID_BASE) -> list[dict[str, Any]]:
    """Grade every submission; one result dict per (student, notebook), in name order.

    Parameters
    ----------
    submissions : Path
        Folder (or ``.zip``) laid out as ``<student>/<notebook>.ipynb``.
    tests : Path
        Folder of test bundles ``<notebook>.py``.
    jobs : int
        Submissions graded at the same time.
    limits : Limits
        Per-submission resource limits.
    hide : list of Path
        Extra paths the kernels must not see.
    """
    from tqdm import tqdm

    if jobs < 1:
        raise ValueError(f"grade: --jobs must be >= 1, got {jobs}")
    bundles = sorted(tests.glob("*.py")) if tests.is_dir() else []
    if not bundles:
        raise ValueError(f"grade: {tests} holds no test bundles; write them with "
                         "`mfmlab assign solutions/ --out exercises/ --tests-out {tests}`")
    scratch = Path(tempfile.mkdtemp(prefix="mfmlab-grade-"))
    try:
        os.chmod(scratch, 0o711)  # sandbox uids may traverse to their own 0700 folder, never list
        root = submissions
        if submissions.suffix == ".zip":
            unz = scratch / ".submissions"
            unz.mkdir(mode=0o700)
            root = extract_zip(submissions, unz)
        entries = find_submissions(root, [b.stem for b in bundles])
        hidden = [tests.resolve(), root.resolve(), submissions.resolve(), *(Path(h).resolve() for h in hide)]
        repo = Path(__file__).resolve().parents[2]
        hidden += [repo / d for d in ("solutions", "build", "tests") if (repo / d).is_dir()]
        tasks = [{**e, "tests": str(tests / f"{e['notebook']}.py"), "workroot": str(scratch),
                  "hide": [str(h) for h in hidden], "limits": asdict(limits), "uid_base": uid_base} for e in entries]
        return _run_all(tasks, jobs, limits, progress, uid_base, tqdm)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _run_all(tasks, jobs, limits, progress, uid_base, tqdm) -> list[dict[str, Any]]:  # noqa: ANN001
    todo: queue.Queue[dict[str, Any]] = queue.Queue()
    for t in tasks:
        if t["path"] is not None and os.path.getsize(t["path"]) > MAX_NOTEBOOK_BYTES:
            t["too_big"] = True
        todo.put(t)
    results: list[dict[str, Any]] = []
    lock = threading.Lock()
    bar = tqdm(total=len(tasks), desc="grading", unit="nb", disable=not progress, file=sys.stderr)

    def loop() -> None:
        worker = _Worker(uid_base)
        try:
            while True:
                try:
                    task = todo.get_nowait()
                except queue.Empty:
                    return
                t0 = time.monotonic()
                if task["path"] is None:
                    res = _zero_row(task, "missing", "no notebook handed in", t0)
                elif task.get("too_big"):
                    res = _zero_row(task, "error", f"the notebook is larger than {MAX_NOTEBOOK_BYTES // 2**20} MB", t0)
                else:
                    n_tests = Path(task["tests"]).read_text().count("@test(")
                    hard = limits.timeout_s + n_tests * (limits.call_timeout_s + 15) + 120
                    res = worker.run({**task, "uid": worker.uid}, hard)
                with lock:
                    results.append(res)
                    bar.update(1)
        finally:
            worker.close()

    threads = [threading.Thread(target=loop) for _ in range(min(jobs, len(tasks)) or 1)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    bar.close()
    return sorted(results, key=lambda r: (r["student"], r["notebook"]))


def write_gradebook(results: list[dict[str, Any]], path: Path) -> list[str]:
    """The CSV gradebook: one row per (student, notebook); returns the column names."""
    questions = sorted({o["question"] for r in results for o in r["outcomes"]}, key=_natural)
    cols = ["student", "notebook", "status", *questions, "total", "possible", "seconds", "notes"]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in results:
            per = {q: sum(o["earned"] for o in r["outcomes"] if o["question"] == q) for q in questions}
            asked = {o["question"] for o in r["outcomes"]}
            w.writerow([_cell(r["student"]), r["notebook"], r["status"],
                        *(_fmt(per[q]) if q in asked else "" for q in questions),
                        _fmt(sum(o["earned"] for o in r["outcomes"])), _fmt(sum(o["points"] for o in r["outcomes"])),
                        f"{r['seconds']:.1f}", _cell("; ".join(r["notes"]))])
    return cols


def write_feedback(results: list[dict[str, Any]], folder: Path) -> list[Path]:
    """One text file per student (``<student>.txt``) with points, run notes and failing tests' messages."""
    folder.mkdir(parents=True, exist_ok=True)
    by_student: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        by_student.setdefault(r["student"], []).append(r)
    written = []
    for student, rows in by_student.items():
        name = student if STUDENT_NAME.match(student) else re.sub(r"[^A-Za-z0-9._@+-]", "_", student)[:100]
        lines = [f"Feedback for {student}", ""]
        for r in rows:
            earned = sum(o["earned"] for o in r["outcomes"])
            possible = sum(o["points"] for o in r["outcomes"])
            lines.append(f"== {r['notebook']}: {_fmt(earned)}/{_fmt(possible)} points (status: {r['status']})")
            lines += [f"   note: {n}" for n in r["notes"]]
            for q in sorted({o["question"] for o in r["outcomes"]}, key=_natural):
                outs = [o for o in r["outcomes"] if o["question"] == q]
                lines.append(f"   {q}: {_fmt(sum(o['earned'] for o in outs))}/{_fmt(sum(o['points'] for o in outs))}")
                for o in outs:
                    if o["status"] != "pass":
                        msg = o["message"].strip().replace("\n", "\n            ")
                        lines.append(f"      [{o['status'].upper()}] {o['name']}: {msg}")
                        if o.get("hint"):
                            lines.append(f"            hint: {o['hint']}")
            lines.append("")
        out = folder / f"{name}.txt"
        out.write_text("\n".join(lines))
        written.append(out)
    return written
