"""What the browser check costs over a headless run: each course notebook in JupyterLab + Chromium against the same
notebook executed by nbclient, measured in the same run.

Usage: ``.venv/bin/python benchmarks/bench_browser.py [-k 00 -k 04 ...]``

* browser: ``tests/test_browser.py`` run by pytest in a child process (one JupyterLab server, one Chromium page);
  its per-test wall times are read back from ``artifacts/browser/timing.txt``. For 04/05 they include the slider
  moves and the animation check; for the others Run All, the render checks and a whole-notebook screenshot.
* baseline: the same notebooks executed top to bottom by ``nbclient`` (kernel ``mfmlab``, ``MFMLAB_SHORT=1``),
  one fresh kernel each, as ``tests/test_notebooks.py`` does.
Prints seconds and the ratio browser / nbclient per notebook, and the totals. No thresholds are asserted.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMING = ROOT / "artifacts" / "browser" / "timing.txt"


def nbclient_seconds(path: Path) -> float:
    """Wall time (s) of executing ``path`` top to bottom in a fresh ``mfmlab`` kernel."""
    import nbclient
    import nbformat

    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    nbclient.NotebookClient(nb, timeout=300, kernel_name="mfmlab",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    return time.perf_counter() - t0


def browser_seconds(selected: list[str]) -> dict[str, float]:
    """Per-notebook wall times (s) of the browser tests, keyed by the notebook's two-digit number."""
    args = [sys.executable, "-m", "pytest", "tests/test_browser.py", "-q", "-p", "no:cacheprovider"]
    if selected:
        args += ["-k", " or ".join(f"notebook_{nn} or [{nn}-" for nn in selected)]
    env = dict(os.environ, MPLBACKEND="Agg", MFMLAB_SHORT="1")
    subprocess.run(args, cwd=ROOT, env=env, check=False, stdout=subprocess.DEVNULL)
    times: dict[str, float] = {}
    for line in TIMING.read_text().splitlines():
        m = re.match(r"test_notebook_(?:(\d\d)_\S+|renders_and_runs_cleanly\[(\d\d)-\S+\])\s+([\d.]+) s$", line)
        if m:
            times[m.group(1) or m.group(2)] = float(m.group(3))
    return times


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", action="append", default=[], metavar="NN", help="only notebook NN (repeatable)")
    opts = ap.parse_args(argv)
    course = {p.name[:2]: p for p in sorted((ROOT / "notebooks").glob("*.ipynb"))}
    selected = [nn for nn in course if not opts.k or nn in opts.k]
    os.environ["MFMLAB_SHORT"] = "1"
    os.environ.pop("MPLBACKEND", None)  # as in the browser: the kernel picks the inline backend
    base = {nn: nbclient_seconds(course[nn]) for nn in selected}
    browser = browser_seconds(selected if opts.k else [])
    print(f"{'notebook':<34s} {'nbclient s':>10s} {'browser s':>10s} {'ratio':>7s}")
    tot_b = tot_n = 0.0
    for nn in selected:
        b = browser.get(nn)
        if b is None:
            print(f"{course[nn].stem:<34s} {base[nn]:10.1f} {'skipped':>10s}")
            continue
        tot_b, tot_n = tot_b + b, tot_n + base[nn]
        print(f"{course[nn].stem:<34s} {base[nn]:10.1f} {b:10.1f} {b / base[nn]:7.2f}")
    if tot_n:
        print(f"{'total':<34s} {tot_n:10.1f} {tot_b:10.1f} {tot_b / tot_n:7.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
