"""The thesis's published tables (Tables 1–28) and prose constants, read from ``data/thesis/``.

Each ``data/thesis/tableNN.csv`` starts with ``# key: value`` comment lines (``table``, ``caption``,
``units``, ``source`` and table-specific keys such as ``direction``), followed by a plain CSV with
snake_case column names. Values are exactly as printed in Teigland et al. (2017); anything we
recompute lives in code (``mfmlab.hydro.moses``, ``mfmlab.hydro.scaling``), never in the files.

Examples
--------
>>> from mfmlab.io.tables import load
>>> t7 = load(7)                      # also "table07", "7", "Table 7"
>>> t7.attrs["caption"]
'Table 7: 1/3rd significant response values, DIR1, LC0, r.p. 10.'

The data folder is found as ``$MFMLAB_DATA`` when set (the folder that holds ``thesis/``), else
``data/`` at the repository root beside the (editable-installed) package.
"""
from __future__ import annotations

import functools
import io
import os
import re
from pathlib import Path

import pandas as pd

__all__ = ["data_dir", "thesis_dir", "load", "load_constants", "constant", "list_tables", "table_names",
           "printed_resolution", "TableNotFoundError", "DataDirNotFoundError"]

N_TABLES = 28


class TableNotFoundError(ValueError):
    """An unknown table name was asked for."""


class DataDirNotFoundError(FileNotFoundError):
    """The ``data/thesis`` folder (or one of its files) is missing."""


def data_dir() -> Path:
    """The repository's ``data/`` folder (or ``$MFMLAB_DATA`` when that is set).

    Raises
    ------
    DataDirNotFoundError
        If the folder does not exist; the message names the path tried and how to fix it.
    """
    env = os.environ.get("MFMLAB_DATA")
    if env:
        path = Path(env).expanduser()
        if not path.is_dir():
            raise DataDirNotFoundError(
                f"MFMLAB_DATA={env!r} is not a folder; point it at the folder that holds thesis/ "
                f"(the repository's data/), or unset it")
        return path
    path = Path(__file__).resolve().parents[2] / "data"
    if not path.is_dir():
        raise DataDirNotFoundError(
            f"data folder not found at {path}; mfmlab reads the thesis tables from the repository's data/ "
            f"folder (install mfmlab editable from a checkout) or set MFMLAB_DATA to a copy of it")
    return path


def thesis_dir() -> Path:
    """``data/thesis`` (see :func:`data_dir`); raises :class:`DataDirNotFoundError` if missing."""
    path = data_dir() / "thesis"
    if not path.is_dir():
        raise DataDirNotFoundError(f"thesis table folder not found at {path}; expected table01.csv … table28.csv there")
    return path


def table_names() -> list[str]:
    """The valid table names, ``["table01", …, "table28"]``."""
    return [f"table{n:02d}" for n in range(1, N_TABLES + 1)]


def _normalise(name: int | str) -> str:
    if isinstance(name, bool):
        raise TableNotFoundError(f"table name {name!r} is not a table; valid names: {', '.join(table_names())}")
    if isinstance(name, int):
        n = name
    else:
        m = re.fullmatch(r"\s*(?:table)?\s*0*(\d+)\s*(?:\.csv)?\s*", str(name), flags=re.IGNORECASE)
        if not m:
            raise TableNotFoundError(
                f"unknown table {name!r}; valid names: {', '.join(table_names())} (or 1..{N_TABLES}, '7', 'Table 7')")
        n = int(m.group(1))
    if not 1 <= n <= N_TABLES:
        raise TableNotFoundError(
            f"unknown table {name!r}: the thesis has Tables 1..{N_TABLES}; valid names: {', '.join(table_names())}")
    return f"table{n:02d}"


def _read_commented_csv(path: Path, *, as_text: bool = False) -> pd.DataFrame:
    """Read a CSV whose leading ``# key: value`` lines become ``df.attrs`` (all cells as str if ``as_text``).

    Parsed files are cached by (path, modification time, size); each call returns a fresh copy.
    """
    if not path.is_file():
        raise DataDirNotFoundError(f"table file missing: {path}")
    st = path.stat()
    df = _parse_cached(str(path), st.st_mtime_ns, st.st_size, as_text)
    out = df.copy()
    out.attrs = dict(df.attrs)
    return out


@functools.lru_cache(maxsize=256)
def _parse_cached(path_str: str, mtime_ns: int, size: int, as_text: bool) -> pd.DataFrame:
    path = Path(path_str)
    text = path.read_text(encoding="utf-8")
    attrs: dict[str, str] = {}
    body: list[str] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if line.startswith("#") and not body:
            key, sep, value = line[1:].partition(":")
            if not sep:
                raise ValueError(f"{path}, line {lineno}: header comment must be '# key: value', got {line!r}")
            attrs[key.strip().replace(" ", "_")] = value.strip()
        else:
            body.append(line)
    if not body:
        raise ValueError(f"{path}: no CSV header row after the '#' comment lines")
    df = pd.read_csv(io.StringIO("\n".join(body)), dtype=str if as_text else None, keep_default_na=not as_text)
    df.attrs.update(attrs)
    df.attrs["path"] = str(path)
    return df


def load(name: int | str, *, as_text: bool = False) -> pd.DataFrame:
    """One thesis table as a DataFrame, values exactly as printed.

    Parameters
    ----------
    name : int or str
        ``7``, ``"7"``, ``"table07"``, ``"table7"`` or ``"Table 7"``.
    as_text : bool
        If True, every cell is the printed string (``"0.100"``), so the number of printed decimals
        (the rounding of the published value) can be read; see :func:`printed_resolution`.

    Returns
    -------
    pandas.DataFrame
        The table; ``df.attrs`` holds ``table`` (number), ``caption`` (as printed), ``units``,
        ``source`` (thesis table and page) and table-specific keys (``direction``,
        ``loading_condition``, ``return_period`` …).

    Raises
    ------
    TableNotFoundError
        (a ``ValueError``) for an unknown name; the message lists the valid names.
    DataDirNotFoundError
        If the data folder or the file is missing; the message names the path.
    """
    key = _normalise(name)
    df = _read_commented_csv(thesis_dir() / f"{key}.csv", as_text=as_text)
    df.attrs["name"] = key
    return df


def printed_resolution(text: str) -> float:
    """Half a unit in the last printed digit: the rounding half-width of a printed number.

    ``"0.100"`` → 0.0005, ``"51"`` → 0.5, ``"6.19e-05"`` → 5e-08.
    """
    t = str(text).strip()
    m = re.fullmatch(r"[-+]?(\d*)(?:\.(\d*))?(?:[eE]([-+]?\d+))?", t)
    if not m or not (m.group(1) or m.group(2)):
        raise ValueError(f"printed_resolution: {text!r} is not a printed number")
    decimals = len(m.group(2) or "")
    exponent = int(m.group(3) or 0)
    return 0.5 * 10.0 ** (exponent - decimals)


def load_constants() -> pd.DataFrame:
    """The scalar constants the thesis states in prose (``data/thesis/constants.csv``), indexed by ``name``.

    Columns: ``value`` (as printed), ``unit`` (as printed), ``symbol``, ``kind`` (``printed`` or
    ``assumed``), ``description``, ``where`` (equation/section/page).
    """
    df = _read_commented_csv(thesis_dir() / "constants.csv")
    attrs = dict(df.attrs)
    df = df.set_index("name")
    df.attrs.update(attrs)
    return df


def constant(name: str) -> float:
    """The value of one constant from :func:`load_constants`, in its printed unit.

    Raises
    ------
    ValueError
        If ``name`` is not in ``constants.csv``; the message lists the valid names.
    """
    c = load_constants()
    if name not in c.index:
        raise ValueError(f"unknown constant {name!r}; valid names: {', '.join(c.index)}")
    return float(c.loc[name, "value"])


def list_tables() -> pd.DataFrame:
    """All 28 tables: ``name``, ``table``, ``caption``, ``rows``, ``columns``, ``source``."""
    rows = []
    for key in table_names():
        df = load(key)
        rows.append({"name": key, "table": int(df.attrs["table"]), "caption": df.attrs["caption"],
                     "rows": len(df), "columns": len(df.columns), "source": df.attrs["source"]})
    return pd.DataFrame(rows)
