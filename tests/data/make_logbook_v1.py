"""Write ``tests/data/logbook_v1.sqlite``: a logbook in schema v1, for the migration test.

Run from the repository root: ``.venv/bin/python tests/data/make_logbook_v1.py``. The database
is built with the v1 table definitions kept in :func:`mfmlab.logbook.schema.metadata_v1`, with
fixed timestamps, so re-running it gives the same rows. Its raw files are not committed; they are
the deterministic byte strings of :func:`raw_files`, which the test writes into a raw store.

Content (synthetic): 2 sessions; 4 runs: decay LC0 (ok), regular DIR3 LC0 H = 0.05 m T = 1.2 s (ok),
irregular DIR1 LC1 Hs = 0.089 m Tp = 0.962 s (rejected, "wave maker stopped"), decay LC0 repeat 2 (ok).
"""
from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np
from sqlalchemy import create_engine, text

from mfmlab.logbook.migrations import create_schema
from mfmlab.logbook.schema import metadata_v1

OUT = Path(__file__).with_name("logbook_v1.sqlite")
STAMP = "2017-04-20T10:00:00.000000Z"


def raw_files() -> dict[str, bytes]:
    """Original file name -> content of the four v1 runs (CSV with a time column t in s)."""
    out = {}
    for i, (name, f) in enumerate([("decay05.csv", 1.159), ("regular_dir3.csv", 0.83),
                                    ("irregular_dir1.csv", 1.04), ("decay16.csv", 1.183)]):
        t = np.arange(0, 2.0, 0.01)  # s, 100 Hz
        roll = 0.1 * np.exp(-0.3 * t) * np.cos(2 * np.pi * f * t + i)  # rad
        out[name] = ("t,roll\n" + "".join(f"{a:.2f},{b:.6f}\n" for a, b in zip(t, roll))).encode()
    return out


RUNS = [  # name, session, kind, heading, lc, H [m], T [s], repeat, status, reason
    ("decay05.csv", 1, "decay", None, "LC0", None, None, 1, "ok", None),
    ("regular_dir3.csv", 1, "regular", "DIR3", "LC0", 0.05, 1.2, 1, "ok", None),
    ("irregular_dir1.csv", 2, "irregular", "DIR1", "LC1", 0.089, 0.962, 1, "rejected", "wave maker stopped"),
    ("decay16.csv", 2, "decay", None, "LC0", None, None, 2, "ok", None),
]


def populate(conn) -> None:  # noqa: ANN001 (a SQLAlchemy Connection inside a transaction)
    """Create the v1 tables and rows through ``conn`` (SQLite or PostgreSQL)."""
    blobs = raw_files()
    create_schema(conn, version=1, extra_meta={"created_at": STAMP, "created_by": "mfmlab 0.0.1 (schema v1)"})
    md = metadata_v1()
    conn.execute(md.tables["sessions"].insert(), [
        {"id": 1, "date": "2017-04-20", "operator": "Test crew A", "tank": "HVL wave tank", "notes": "decay + RAO", "created_at": STAMP},
        {"id": 2, "date": "2017-04-21", "operator": "Test crew B", "tank": "HVL wave tank", "notes": "", "created_at": STAMP},
    ])
    for rid, (name, sid, kind, heading, lc, h, t, rep, status, reason) in enumerate(RUNS, start=1):
        sha = hashlib.sha256(blobs[name]).hexdigest()
        conn.execute(md.tables["raw_files"].insert(), {"sha256": sha, "size_bytes": len(blobs[name]), "stored_at": STAMP})
        conn.execute(md.tables["runs"].insert(), {
            "id": rid, "session_id": sid, "kind": kind, "heading": heading, "lc": lc, "wave_height_m": h,
            "wave_period_s": t, "repeat": rep, "status": status, "reject_reason": reason, "raw_sha256": sha,
            "sample_rate_hz": 100.0, "original_name": name, "imported_at": STAMP, "notes": ""})
    if conn.dialect.name == "postgresql":  # explicit ids: move the sequences past them
        for table in ("sessions", "runs"):
            conn.execute(text(f"SELECT setval(pg_get_serial_sequence('{table}', 'id'), (SELECT max(id) FROM {table}))"))


def build(path: Path = OUT) -> Path:
    """Create the v1 database at ``path`` (replacing it)."""
    path.unlink(missing_ok=True)
    engine = create_engine(f"sqlite:///{path}")
    with engine.begin() as conn:
        populate(conn)
    with engine.connect() as conn:
        conn.exec_driver_sql("PRAGMA journal_mode=DELETE")
        conn.execute(text("VACUUM"))
    engine.dispose()
    return path


if __name__ == "__main__":
    print(f"wrote {build(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)}")
