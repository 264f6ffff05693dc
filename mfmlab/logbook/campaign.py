"""Import a whole tank campaign described by a table (one row per run) into a logbook.

The table has the columns :func:`mfmlab.synthetic.write_campaign` returns: ``file``, ``kind``,
``lc``, ``direction`` (DIR1–DIR3), ``wave_height_m`` and ``period_s`` (regular runs, H in m and T
in s), ``hs_m`` and ``tp_s`` (irregular runs), and optionally ``return_period_yr`` and
``sidecar`` (a JSON file whose ``wave.return_period_yr`` is used when the column is missing).
Repeat numbers count runs of the same kind, condition, heading and wave, in table order.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

if TYPE_CHECKING:  # pragma: no cover
    from mfmlab.logbook.store import Logbook

__all__ = ["import_campaign"]


def _num(row: pd.Series, col: str) -> float | None:
    v = row.get(col)
    return None if v is None or pd.isna(v) else float(v)


def _return_period(row: pd.Series, folder: Path) -> float | None:
    rp = _num(row, "return_period_yr")
    if rp is None and isinstance(row.get("sidecar"), str):
        side = json.loads((folder / row["sidecar"]).read_text())
        rp = (side.get("wave") or {}).get("return_period_yr")
    return None if rp is None else float(rp)


def import_campaign(lb: "Logbook", table: pd.DataFrame, folder: str | os.PathLike, *, session: int | None = None,
                    on_duplicate: str = "error", progress: bool = False) -> pd.Series:
    """Import every row of ``table`` (files in ``folder``); return the run ids, indexed like ``table``."""
    from tqdm.auto import tqdm

    folder = Path(folder)
    seen: dict[tuple, int] = {}
    ids = {}
    for idx, row in tqdm(list(table.iterrows()), desc="import", unit="run", disable=not progress):
        kind = row["kind"]
        h, t = {"regular": ("wave_height_m", "period_s"), "irregular": ("hs_m", "tp_s")}.get(kind, (None, None))
        meta = {"kind": kind, "lc": row.get("lc"), "heading": None if kind == "decay" else row.get("direction"),
                "wave_height": _num(row, h) if h else None, "wave_period": _num(row, t) if t else None,
                "return_period": _return_period(row, folder) if kind == "irregular" else None}
        key = tuple(meta.values())
        seen[key] = seen.get(key, 0) + 1
        ids[idx] = lb.import_run(folder / row["file"], session=session, repeat=seen[key], on_duplicate=on_duplicate,
                                 **meta)
    return pd.Series(ids, name="run_id")
