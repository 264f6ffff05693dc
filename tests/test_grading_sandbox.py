"""What a sandboxed kernel sees: its uid, limits, folders and environment (probed from inside).

A tiny submission defines `probe()`, which reports from inside the kernel; a test in the grader's
process checks each value against the configured `Limits` exactly.
"""
from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from mfmlab.grading.grade import grade_notebook
from mfmlab.grading.sandbox import UID_BASE, UID_COUNT, Limits, Sandbox, isolation_available

pytestmark = pytest.mark.skipif(not isolation_available(),
                                reason="the sandbox probe needs root on Linux (separate uid, mount namespace)")

PROBE = '''
import os, resource
def probe(paths):
    out = {"uid": os.getuid(), "gid": os.getgid(), "groups": os.getgroups(), "cwd": os.getcwd(),
           "env": sorted(os.environ), "home": os.environ.get("HOME"), "tmp": sorted(os.listdir("/tmp"))}
    out["work"] = {d: os.listdir("/tmp/" + d) for d in out["tmp"] if d != "sandbox"}
    for name in ("AS", "CPU", "NPROC", "FSIZE", "CORE"):
        out[name] = list(resource.getrlimit(getattr(resource, "RLIMIT_" + name)))
    out["visible"] = {}
    for p in paths:  # readable and non-empty?
        try:
            out["visible"][p] = bool(os.listdir(p)) if os.path.isdir(p) else bool(open(p).read(1))
        except OSError:
            out["visible"][p] = False
    import socket
    try:
        socket.create_connection(("127.0.0.1", 22), timeout=2)
        out["network"] = "connected"
    except OSError as exc:
        out["network"] = exc.errno
    try:
        with open("big.bin", "wb") as f:
            f.write(b"0" * (2 * 2**20 + 1))
        out["big_file"] = "written"
    except OSError as exc:
        out["big_file"] = type(exc).__name__
    return out
'''


def test_kernel_runs_unprivileged_limited_and_blind(tmp_path, monkeypatch):
    """uid from the pool (not 0), no groups, cwd/HOME = the private copy, rlimits = Limits (AS 1024 MB,
    CPU 50 s, NPROC 40, FSIZE 2 MB, no core), a 2 MB + 1 byte file refused, /tmp holding only its own copy, no network (connecting
    to 127.0.0.1 gives ENETUNREACH: the loopback of its own namespace is down), the tests
    folder, the submissions folder, root's home and solutions/ invisible, no grader variable leaked."""
    monkeypatch.setenv("MFMLAB_GRADER_SECRET", "must-not-leak")
    root = Path(__file__).resolve().parents[1]
    sub, tests = tmp_path / "subs" / "probe", tmp_path / "tests"
    sub.mkdir(parents=True)
    tests.mkdir(mode=0o700)
    nb = nbformat.v4.new_notebook(metadata={"kernelspec": {"name": "mfmlab", "display_name": "x", "language": "python"}})
    nb.cells.append(nbformat.v4.new_code_cell(PROBE))
    nbformat.write(nb, sub / "probe.ipynb")
    hidden = [str(tests), str(sub), str(Path.home()), str(root / "solutions")]
    # a checkout or venv that itself lives under /tmp (a CI clone) is put back, read-only; nothing else is
    put_back = sorted({Path(e).parts[2] for e in Sandbox.expose() if Path(e).parts[1:2] == ("tmp",)})
    (tests / "probe.py").write_text(f'''
from mfmlab.grading import test
@test("q1", points=1)
def test_probe(ns):
    p = ns["probe"]({hidden!r})
    bad = []
    if not ({UID_BASE} <= p["uid"] < {UID_BASE + UID_COUNT}) or p["gid"] != p["uid"] or p["groups"]:
        bad.append(("uid", p["uid"], p["gid"], p["groups"]))
    if p["cwd"] != "/tmp/sandbox" or p["home"] != "/tmp/sandbox":
        bad.append(("cwd", p["cwd"], p["home"]))
    want = {{"AS": [1024 * 2**20] * 2, "CPU": [50, 52], "NPROC": [40, 40], "FSIZE": [2 * 2**20] * 2, "CORE": [0, 0]}}
    bad += [(k, p[k], v) for k, v in want.items() if p[k] != v]
    if p["big_file"] != "OSError":
        bad.append(("fsize", p["big_file"]))
    # /tmp is a fresh tmpfs: the copy (at /tmp/sandbox and at its real path), the put-back checkout, nothing else
    own = [d for d in p["tmp"] if d not in {put_back!r}]
    if "sandbox" not in own or len(own) != 2 or [len(p["work"][d]) for d in own if d != "sandbox"] != [1]:
        bad.append(("tmp", p["tmp"], p["work"]))
    bad += [("visible", k) for k, v in p["visible"].items() if v]
    import errno
    if p["network"] != errno.ENETUNREACH:
        bad.append(("network", p["network"]))
    if "MFMLAB_GRADER_SECRET" in p["env"]:
        bad.append("env leaked")
    assert not bad, bad
''')
    limits = Limits(timeout_s=50, memory_mb=1024, nproc=40, fsize_mb=2)
    res = grade_notebook(sub / "probe.ipynb", tests / "probe.py", limits=limits, hide=[root / "solutions"])
    out = res["outcomes"][0]
    assert out["status"] == "pass", out["message"]
    assert res["isolation"] == "uid+mount+network-namespace"


def test_jail_puts_back_needed_folders_under_tmp_and_hides_the_rest(tmp_path):
    """A checkout under /tmp (as in CI) stays readable inside the jail while its `solutions/`
    and everything else in /tmp are gone; run through `python -m mfmlab.grading.jail` directly."""
    import json
    import subprocess
    import sys

    checkout, box = tmp_path / "checkout", tmp_path / "box"
    (checkout / "solutions").mkdir(parents=True)
    (checkout / "code.txt").write_text("needed")
    (checkout / "solutions" / "answer.txt").write_text("secret")
    (tmp_path / "other.txt").write_text("not needed")
    box.mkdir()
    for p in (tmp_path, checkout, box):
        p.chmod(0o755)
    cfg = {"sandbox": str(box), "uid": UID_BASE + UID_COUNT - 1, "gid": UID_BASE + UID_COUNT - 1,
           "hide": [str(checkout / "solutions")], "expose": [str(checkout)], "limits": {}, "env": {"PATH": "/usr/bin:/bin"},
           "isolate": True, "network": False}
    script = (f"cat {checkout}/code.txt; echo; ls -A {checkout}/solutions | wc -l; "
              f"test -e {tmp_path}/other.txt && echo visible || echo gone")
    out = subprocess.run([sys.executable, "-m", "mfmlab.grading.jail", json.dumps(cfg), "--", "/bin/sh", "-c", script],
                         capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["needed", "0", "gone"], out.stdout + out.stderr
