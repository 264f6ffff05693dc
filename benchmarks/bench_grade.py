"""Speed of ``mfmlab grade``: N submissions of one notebook with ``--jobs 2`` against executing the same
notebooks one after another with ``jupyter nbconvert --execute`` (no sandbox, no tests).

Usage: ``.venv/bin/python benchmarks/bench_grade.py [--notebook solutions/06-scaling-hydrostatics.ipynb]
[--n 30] [--jobs 2]``

Both sides run with ``MFMLAB_SHORT=1`` and the Agg backend. The grader's time includes the worker
start-up, one sandboxed kernel per submission, the remote test calls and the gradebook; nbconvert's
includes one kernel per notebook. No thresholds are asserted; the numbers are printed.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--notebook", type=Path, default=ROOT / "solutions" / "06-scaling-hydrostatics.ipynb")
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    os.environ.update(MFMLAB_SHORT="1", MPLBACKEND="Agg")
    bindir = Path(sys.executable).parent
    from mfmlab.grading.sandbox import isolation_available

    with tempfile.TemporaryDirectory(prefix="bench-grade-") as tmp:
        tmp = Path(tmp)
        tests, subs, plain = tmp / "tests", tmp / "subs", tmp / "plain"
        subprocess.run([str(bindir / "mfmlab"), "assign", str(args.notebook), "--out", str(tmp / "ex"),
                        "--tests-out", str(tests)], check=True, capture_output=True)
        plain.mkdir()
        for k in range(args.n):
            (subs / f"student{k:02d}").mkdir(parents=True)
            shutil.copyfile(args.notebook, subs / f"student{k:02d}" / args.notebook.name)
            shutil.copyfile(args.notebook, plain / f"{args.notebook.stem}-{k:02d}.ipynb")

        t0 = time.perf_counter()
        subprocess.run([str(bindir / "mfmlab"), "grade", str(subs), "--tests", str(tests), "--out",
                        str(tmp / "gb.csv"), "--jobs", str(args.jobs), "--no-progress"], check=True)
        t_grade = time.perf_counter() - t0
        graded = (tmp / "gb.csv").read_text().splitlines()[1:]
        ok = sum(1 for line in graded if ",ok," in line)

        t0 = time.perf_counter()
        subprocess.run([str(bindir / "jupyter"), "nbconvert", "--to", "notebook", "--execute",
                        "--output-dir", str(tmp / "out"), *sorted(str(p) for p in plain.glob("*.ipynb"))],
                       check=True, capture_output=True)
        t_nbc = time.perf_counter() - t0

    print(f"notebook        : {args.notebook.relative_to(ROOT) if args.notebook.is_relative_to(ROOT) else args.notebook}")
    print(f"submissions     : {args.n} ({ok} graded ok), isolation: "
          f"{'uid + mount + network namespace' if isolation_available() else 'limits only (not root)'}")
    print(f"mfmlab grade    : {t_grade:7.1f} s total, {t_grade / args.n:6.2f} s per submission (--jobs {args.jobs})")
    print(f"nbconvert serial: {t_nbc:7.1f} s total, {t_nbc / args.n:6.2f} s per notebook")
    print(f"ratio grade / nbconvert (wall clock): {t_grade / t_nbc:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
