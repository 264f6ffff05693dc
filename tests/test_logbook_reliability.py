"""Reliability of the SQLite logbook: imports are atomic under SIGKILL, and two writing processes
neither corrupt the store nor lose runs (the second waits, or gets a LogbookBusy naming the holder)."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_logbook_helpers import write_qtm_fixture

from mfmlab.logbook import Logbook, LogbookBusy

IMPORTER = r"""
import sys, time
from mfmlab.logbook import Logbook
db, busy, *files = sys.argv[1:]
with Logbook.open(db, busy_timeout=float(busy)) as lb:
    print("ready", flush=True)
    t0 = time.perf_counter()
    for f in files:
        print("committed", lb.import_run(f, kind="decay", lc="LC0", on_duplicate="skip"), flush=True)
    print("done", time.perf_counter() - t0, flush=True)
"""

HOLDER = r"""
import sys, time
from mfmlab.logbook import Logbook
lb = Logbook.open(sys.argv[1])
with lb._db.write("holding the lock for the test"):
    print("locked", flush=True)
    sys.stdin.readline()  # hold until the test says so
print("released", flush=True)
"""

REQUIRED = ["session_id", "kind", "lc", "status", "raw_sha256", "sample_rate_hz", "n_frames", "original_name", "imported_at"]


def _spawn(script: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", script, *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_line(proc: subprocess.Popen, word: str) -> str:
    line = proc.stdout.readline()
    assert line.startswith(word), f"child said {line!r}; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
    return line


def _check_consistent(db: Path):
    with Logbook.open(db) as lb:
        v = lb.verify()
        runs = lb.runs()
    assert not v["problem"].any(), v[v["problem"]].to_string()
    assert set(v["state"]) <= {"ok", "orphan", "unfinished"}
    assert runs[REQUIRED].notna().all().all(), "a half-written run row"
    assert runs["raw_sha256"].is_unique
    return runs


@pytest.fixture
def campaign(tmp_path):
    db = tmp_path / "lb"
    with Logbook.init(db) as lb:
        lb.new_session(operator="kill test", tank="HVL wave tank")
    files = [write_qtm_fixture(tmp_path / f"decay{i:02d}.tsv", n_frames=60, seed=1000 + i) for i in range(50)]
    return db, [str(f) for f in files]


def test_sigkill_during_import_loses_nothing(campaign):
    """An importer of 50 files is SIGKILLed 6 times at random moments (seeded RNG: after a random
    number of new runs, plus a random fraction of the time one import takes, so the kill falls
    anywhere inside an import); after every kill the logbook reopens, verify reports no problem
    (orphan/unfinished raw files only), no run row is incomplete, every run the importer reported as
    returned (and every run seen before) is still there; finishing the import then gives exactly the
    50 files, each once."""
    db, files = campaign
    rng = np.random.default_rng(2017)
    known: set[int] = set()
    mid = 0
    for _ in range(6):
        left = len(files) - len(known)
        target = int(rng.integers(1, max(2, left // 4)))  # new runs to let through before the kill
        p = _spawn(IMPORTER, str(db), "10", *files)
        _wait_line(p, "ready")
        said, stamps = set(), []
        while len(said - known) < target:
            line = p.stdout.readline()
            if not line.startswith("committed"):
                break  # "done": everything was imported
            said.add(int(line.split()[1]))
            stamps.append(time.perf_counter())
        dt = stamps[-1] - stamps[-2] if len(stamps) > 1 else 0.01  # s, one import
        time.sleep(rng.uniform(0.0, 1.0) * dt)
        p.send_signal(signal.SIGKILL)
        said |= {int(line.split()[1]) for line in p.communicate(timeout=30)[0].splitlines() if line.startswith("committed")}
        runs = _check_consistent(db)
        assert known <= set(runs.index), "a committed run disappeared after SIGKILL"
        assert said <= set(runs.index), f"runs {sorted(said - set(runs.index))} were reported committed but are gone"
        mid += len(runs) < len(files)
        known = set(runs.index)
    p = _spawn(IMPORTER, str(db), "10", *files)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0 and out.splitlines()[-1].startswith("done"), err
    runs = _check_consistent(db)
    assert sorted(runs["original_name"]) == sorted(Path(f).name for f in files)
    print(f"{mid} of 6 kills landed mid-import; {len(known)} runs were in before the final import")


def test_two_importers_at_once(campaign, tmp_path):
    """Two processes import overlapping file lists at the same time (10 files in both): all 50
    distinct files end up exactly once, SQLite's integrity check passes and every raw file verifies."""
    db, files = campaign
    a = _spawn(IMPORTER, str(db), "30", *files[:30])
    b = _spawn(IMPORTER, str(db), "30", *files[20:][::-1])
    for p in (a, b):
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    runs = _check_consistent(db)
    assert len(runs) == 50 and set(runs["original_name"]) == {Path(f).name for f in files}


def test_second_writer_gets_logbook_busy_naming_the_holder(campaign):
    """While another process holds the write lock, a writer with a 0.3 s busy timeout gets
    LogbookBusy naming the holder's pid and what it is doing; a writer with a 60 s timeout waits
    (it is still blocked while the lock is held) and succeeds once the holder releases. Readers are
    not blocked meanwhile (WAL)."""
    import threading

    db, files = campaign
    holder = _spawn(HOLDER, str(db))
    _wait_line(holder, "locked")
    try:
        with Logbook.open(db, busy_timeout=0.3) as lb:
            assert lb.runs().empty  # a reader does not wait
            with pytest.raises(LogbookBusy) as err:
                lb.import_run(files[0], kind="decay", lc="LC0")
        msg = str(err.value)
        assert f"pid {holder.pid}" in msg and "holding the lock for the test" in msg and "still running" in msg
        result: dict = {}

        def patient() -> None:
            try:
                with Logbook.open(db, busy_timeout=60.0) as lb2:
                    result["id"] = lb2.import_run(files[0], kind="decay", lc="LC0")
            except Exception as exc:  # noqa: BLE001 (asserted below)
                result["error"] = repr(exc)

        waiter = threading.Thread(target=patient)
        waiter.start()
        waiter.join(timeout=1.0)
        assert waiter.is_alive() and not result, f"the second writer did not wait for the lock: {result}"
        holder.stdin.write("release\n")
        holder.stdin.flush()
        waiter.join(timeout=60)
        assert result.get("id") == 1, result
        _wait_line(holder, "released")
    finally:
        if holder.poll() is None:
            holder.stdin.close()
        holder.wait(timeout=30)
    assert list(_check_consistent(db).index) == [1]
