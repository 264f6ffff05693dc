"""Qualisys Track Manager (QTM) 6DOF TSV exports: ``read_qtm``, ``write_qtm``, ``fill_gaps``.

The format (QTM "6D" TSV export, the ``*_6D.tsv`` files of the thesis's tank tests, checked against
the QTM manual's TSV chapter and public QTM 6D exports):

* a header block of ``KEY<TAB>value[<TAB>value…]`` lines: ``NO_OF_FRAMES``, ``NO_OF_CAMERAS``,
  ``NO_OF_BODIES``, ``FREQUENCY``, ``NO_OF_ANALOG``, ``ANALOG_FREQUENCY``, ``DESCRIPTION``,
  ``TIME_STAMP`` (date and time, then the seconds since the PC started), ``DATA_INCLUDED`` (``6D``),
  ``BODY_NAMES`` (one name per body), optionally ``FILE_VERSION`` and ``EVENT`` lines;
* a column-header line ``Frame  Time  <body> X  Y  Z  Roll  Pitch  Yaw  Residual  Rot[0] … Rot[8]``
  (16 columns per body; the body name prefixes the first column of its block, some QTM versions
  prefix every column);
* one line per frame, tab separated, CRLF or LF, usually with a trailing tab.

QTM writes positions in **mm**, angles in **degrees** and the residual (mean marker fit error) in
**mm**; ``Rot[0..8]`` is the rotation matrix stored column by column (Rot[k] = R[k % 3, k // 3]).
:func:`read_qtm` converts to SI (m, rad, m) and keeps the angles as written (QTM's Euler convention
is a project setting; the synthetic files of :mod:`mfmlab.synthetic` use the ZYX convention of
``docs/conventions.md``).

A frame where a body was not tracked is written by QTM in one of several ways, depending on the
version and export settings: empty fields, ``NaN`` (or ``-nan(ind)``), or zeros for every field
with a residual of 0 or -1. All of these become NaN in every field of that body for that frame and
are counted in :attr:`QTMRecord.missing_frames`; nothing is dropped. :func:`fill_gaps` (defined in :mod:`mfmlab.hydro.filters`, re-exported
here) is the explicit, separate step that interpolates short gaps.

Bad input raises :class:`QTMFormatError` (a ``ValueError``) naming the file and line: a malformed
header, a row with the wrong number of fields or a non-numeric value, a truncated file, a header
whose ``NO_OF_FRAMES``/``FREQUENCY``/``NO_OF_BODIES`` disagrees with the data, frame numbers that
skip or time that does not increase, an unknown body name. A **decimal comma** (a QTM export made
on a computer with a comma locale) is detected and converted; the conversion is reported in
:attr:`QTMRecord.corrections` and as a :class:`QTMCorrectionWarning`, never done silently.
"""
from __future__ import annotations

import dataclasses
import io
import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from mfmlab.hydro.filters import QTMGapError, fill_gaps  # the explicit gap-filling step, re-exported here

__all__ = [
    "QTMRecord", "QTMFormatError", "QTMGapError", "QTMCorrectionWarning",
    "read_qtm", "write_qtm", "fill_gaps", "FIELDS", "rotation_zyx",
]

#: Per-body fields of :attr:`QTMRecord.data`, in SI: x, y, z in m; roll, pitch, yaw in rad; residual in m.
FIELDS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw", "residual")
_QTM_BLOCK = ("X", "Y", "Z", "Roll", "Pitch", "Yaw", "Residual") + tuple(f"Rot[{i}]" for i in range(9))
_PER_BODY = len(_QTM_BLOCK)  # 16 columns per body
_SCALE = np.array([1e-3, 1e-3, 1e-3, np.pi / 180, np.pi / 180, np.pi / 180, 1e-3])  # mm→m, deg→rad, mm→m
_NA = ["NAN", "-nan(ind)", "nan(ind)", "-NAN"]  # on top of pandas' defaults ("", NaN, nan, -nan, 1.#QNAN, …)
_HEAD_BYTES = 65536  # bytes read for the header and for the last line
_COMMA_NUM = re.compile(rb"(?:^|\t)-?\d+,\d+(?:\t|$)")


class QTMFormatError(ValueError):
    """A QTM TSV file that cannot be read as it is; the message names the file, line and field."""


class QTMCorrectionWarning(UserWarning):
    """An explicit correction applied while reading (e.g. decimal comma → decimal point)."""


@dataclasses.dataclass
class QTMRecord:
    """One QTM 6DOF export, in SI units.

    Attributes
    ----------
    data : pandas.DataFrame
        Indexed by time ``t`` in s; columns a MultiIndex ``(body, field)`` with fields
        :data:`FIELDS` (x, y, z in m; roll, pitch, yaw in rad; residual in m). Frames where a
        body was not tracked are NaN in every field of that body.
    frequency : float, Hz
        Capture frequency from the header (checked against the time column).
    n_frames : int
        Number of frames (checked against ``NO_OF_FRAMES``).
    body_names : list of str
        From ``BODY_NAMES``.
    time_stamp : str
        ``TIME_STAMP`` as written (date, time and PC-seconds), '' if absent.
    path : pathlib.Path or None
        The file read (None for a record built in memory).
    missing_frames : dict of str to int
        Number of frames without 6DOF data, per body.
    meta : dict of str to str
        Every header field as written (multi-value fields joined by a tab).
    frames : numpy.ndarray of int
        QTM frame numbers.
    corrections : list of str
        Corrections applied while reading (empty for a clean file).
    """

    data: pd.DataFrame
    frequency: float
    body_names: list[str]
    time_stamp: str = ""
    path: Path | None = None
    missing_frames: dict[str, int] = dataclasses.field(default_factory=dict)
    meta: dict[str, str] = dataclasses.field(default_factory=dict)
    frames: np.ndarray | None = None
    corrections: list[str] = dataclasses.field(default_factory=list)

    @property
    def n_frames(self) -> int:
        """Number of frames in the record."""
        return len(self.data)

    def body(self, name: str | None = None) -> pd.DataFrame:
        """The columns of one body (x, y, z, roll, pitch, yaw, residual), indexed by ``t`` in s.

        ``name=None`` is allowed only for a single-body record. An unknown name raises
        ``KeyError`` listing the bodies in the file.
        """
        if name is None:
            if len(self.body_names) != 1:
                raise KeyError(f"{self._src()}: the file has {len(self.body_names)} bodies "
                               f"{self.body_names}; pass body=NAME")
            name = self.body_names[0]
        if name not in self.body_names:
            raise KeyError(f"{self._src()}: no body {name!r}; BODY_NAMES lists {self.body_names}")
        out = self.data[name].copy()
        out.columns.name = None
        return out

    def missing_mask(self, name: str | None = None) -> pd.Series:
        """Boolean Series (index ``t``): True where the body has no 6DOF data."""
        return self.body(name)["x"].isna()

    def _src(self) -> str:
        return str(self.path) if self.path is not None else "<QTMRecord>"


# ----------------------------------------------------------------------------------------- reading
def read_qtm(path: str | Path, *, body: str | None = None, strict: bool = True) -> QTMRecord:
    """Read a QTM 6DOF TSV export into a :class:`QTMRecord` (SI units, NaN for lost frames).

    Parameters
    ----------
    path : str or Path
        The ``.tsv`` file.
    body : str, optional
        Keep only this body; it must be one of ``BODY_NAMES`` (QTMFormatError otherwise).
    strict : bool
        If True (default) a header whose ``NO_OF_FRAMES`` disagrees with the data raises; if
        False the data win and the disagreement is recorded in ``corrections``.

    Returns
    -------
    QTMRecord

    Raises
    ------
    QTMFormatError
        Malformed header or row, truncated file, header/data disagreement, non-monotonic time,
        unknown body; the message names the file, line number and field.
    """
    path = Path(path)
    src = str(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD_BYTES)
            size = fh.seek(0, 2)
            fh.seek(max(0, size - _HEAD_BYTES))
            tail = fh.read()
    except OSError as exc:
        raise QTMFormatError(f"{path}: cannot read the file ({exc.strerror})") from exc
    if len(head) < size and b"\nFrame\t" not in head[: head.rfind(b"\n")]:
        head = path.read_bytes()  # a very long header: read it all
    meta, header_cols, first = _parse_header(head, src)
    corrections: list[str] = []

    if "BODY_NAMES" not in meta:
        raise QTMFormatError(f"{src}: header has no BODY_NAMES line; a QTM 6D export lists its bodies there")
    bodies = [b.strip() for b in meta["BODY_NAMES"].split("\t")]
    if not all(bodies):
        raise QTMFormatError(f"{src}: header field BODY_NAMES has an empty body name ({meta['BODY_NAMES']!r}); "
                             "name every rigid body in QTM and export again")
    if len(set(bodies)) != len(bodies):
        raise QTMFormatError(f"{src}: header field BODY_NAMES lists a body twice: {bodies}")
    n_bodies_hdr = _int_field(meta, "NO_OF_BODIES", src)
    if n_bodies_hdr is not None and n_bodies_hdr != len(bodies):
        raise QTMFormatError(f"{src}: header NO_OF_BODIES is {n_bodies_hdr} but BODY_NAMES lists "
                             f"{len(bodies)} names {bodies}")
    n_cols = 2 + _PER_BODY * len(bodies)
    _check_column_header(header_cols, bodies, src, first)
    freq = _float_field(meta, "FREQUENCY", src)
    if body is not None and body not in bodies:
        raise QTMFormatError(f"{src}: no body {body!r}; BODY_NAMES (header) lists {bodies}")

    probe = head[first.offset:first.offset + 8192]
    line1 = probe.split(b"\n", 1)[0].rstrip(b"\r")
    if not line1.strip():
        raise QTMFormatError(f"{src}: no data lines after the column header (line {first.line}); "
                             "the file is truncated")
    if _fields(line1) != n_cols:
        raise QTMFormatError(f"{src}: line {first.line + 1}: {_fields(line1)} fields, expected {n_cols} "
                             "(Frame, Time and 16 per body)")
    decimal = "."
    if b"." not in line1 and _COMMA_NUM.search(line1):
        decimal = ","
        note = "decimal comma: numbers were written with ',' as decimal separator and read as decimal point"
        corrections.append(note)
        warnings.warn(f"{src}: {note}", QTMCorrectionWarning, stacklevel=2)
    try:
        # pandas' C parser with type inference (faster than forcing float64); a line with more
        # fields than the first one raises ParserError; a non-number makes its column non-numeric.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pd.errors.DtypeWarning)
            arr = pd.read_csv(path, sep="\t", header=None, skiprows=first.line, na_values=_NA,
                              decimal=decimal, engine="c")
    except pd.errors.ParserError as exc:
        m = re.search(r"Expected \d+ fields in line (\d+), saw \d+", str(exc))
        if m:  # pandas counts lines from the top of the file
            ln = int(m.group(1))
            text = path.read_bytes().split(b"\n")[ln - 1]
            raise QTMFormatError(f"{src}: line {ln}: {_fields(text)} fields, expected {n_cols} "
                                 "(Frame, Time and 16 per body)") from None
        raise QTMFormatError(f"{src}: the data could not be parsed: {exc}") from exc
    except ValueError as exc:
        _locate_bad_value(path.read_bytes()[first.offset:], n_cols, src, first.line, decimal, exc)
        raise  # pragma: no cover - _locate_bad_value always raises
    if arr.shape[1] > n_cols and arr[arr.columns[n_cols]].notna().any():  # pragma: no cover - ParserError first
        raise QTMFormatError(f"{src}: data lines hold more than {n_cols} fields")
    for i in range(n_cols):
        if arr[i].dtype.kind not in "fiu":
            _locate_bad_value(path.read_bytes()[first.offset:], n_cols, src, first.line, decimal,
                              ValueError(f"column {i + 1} is not numeric"))
    columns = [arr[i].to_numpy(dtype=np.float64) for i in range(n_cols)]  # one array per column
    last = tail.rstrip(b"\r\n").rsplit(b"\n", 1)[-1].rstrip(b"\r")
    if _fields(last) < n_cols:
        raise QTMFormatError(f"{src}: line {first.line + len(arr)} (the last line) has {_fields(last)} of "
                             f"{n_cols} fields: the file is truncated; re-export it from QTM or cut the partial line")
    # A short line reads as NaN-padded: rows whose last field is NaN while the first body's X is
    # not are checked line by line (rare: a multi-body file with the last body lost, or an error).
    suspicious = np.flatnonzero(np.isnan(columns[n_cols - 1]) & ~np.isnan(columns[2]))
    if len(suspicious):
        _check_rows(path.read_bytes()[first.offset:], suspicious, n_cols, src, first.line)

    frames, t = columns[0], columns[1]
    _check_time(frames, t, freq, src, first.line)
    n_hdr = _int_field(meta, "NO_OF_FRAMES", src)
    if n_hdr is not None and n_hdr != len(t):
        msg = (f"{src}: header NO_OF_FRAMES is {n_hdr} but the file holds {len(t)} frames "
               f"(last frame {int(frames[-1])} on line {first.line + len(t)})")
        if strict:
            raise QTMFormatError(msg + "; the file is truncated or the header is wrong "
                                 "(read_qtm(..., strict=False) accepts the data)")
        corrections.append(msg + "; kept the data")

    keep = bodies if body is None else [body]
    nf = len(FIELDS)
    values = np.empty((len(t), nf * len(keep)), order="F")  # column-major: one contiguous column per field
    missing = {}
    for b, name in enumerate(keep):
        j = 2 + _PER_BODY * bodies.index(name)
        lost = _lost_rows(columns[j:j + _PER_BODY])
        missing[name] = int(lost.sum())
        for i in range(nf):
            col = values[:, nf * b + i]
            np.multiply(columns[j + i], _SCALE[i], out=col)
            if missing[name]:
                col[lost] = np.nan
    cols = pd.MultiIndex.from_product([keep, list(FIELDS)], names=["body", "field"])
    data = pd.DataFrame(values, index=pd.Index(t, name="t"), columns=cols, copy=False)
    return QTMRecord(data=data, frequency=freq, body_names=list(keep),
                     time_stamp=meta.get("TIME_STAMP", ""), path=path, missing_frames=missing,
                     meta=meta, frames=frames.astype(np.int64), corrections=corrections)


@dataclasses.dataclass(frozen=True)
class _Start:
    offset: int  # byte offset of the first data line
    line: int  # 1-based line number of the column-header line


def _parse_header(raw: bytes, src: str) -> tuple[dict[str, str], list[str], _Start]:
    meta: dict[str, str] = {}
    pos, line_no = 0, 0
    n = len(raw)
    while pos < n:
        end = raw.find(b"\n", pos)
        end = n if end < 0 else end
        line_no += 1
        text = raw[pos:end].rstrip(b"\r").decode("utf-8", errors="replace")
        pos = end + 1
        if not text.strip():
            continue
        parts = text.rstrip("\t").split("\t")
        if parts[0] == "Frame":
            if len(parts) < 2 or parts[1] != "Time":
                raise QTMFormatError(f"{src}: line {line_no}: column header must start 'Frame<TAB>Time', got {text[:40]!r}")
            return meta, parts, _Start(pos, line_no)
        key = parts[0]
        if not re.fullmatch(r"[A-Z][A-Z0-9_]*", key):
            raise QTMFormatError(f"{src}: line {line_no}: expected a header line 'KEY<TAB>value' or the "
                                 f"column header 'Frame<TAB>Time…', got {text[:60]!r}")
        val = "\t".join(parts[1:])
        meta[key] = meta[key] + "\n" + val if key == "EVENT" and key in meta else val
    raise QTMFormatError(f"{src}: no column-header line 'Frame<TAB>Time…' found in {line_no} lines; "
                         "not a QTM 6D TSV export, or the file is truncated inside its header")


def _fields(line: bytes) -> int:
    """Number of tab-separated fields in one data line (a trailing tab does not count)."""
    line = line.rstrip(b"\r")
    return line.count(b"\t") + 1 - line.endswith(b"\t") if line else 0


def _int_field(meta: dict[str, str], key: str, src: str) -> int | None:
    if key not in meta:
        return None
    try:
        return int(meta[key].split("\t")[0])
    except ValueError:
        raise QTMFormatError(f"{src}: header field {key} must be an integer, got {meta[key]!r}") from None


def _float_field(meta: dict[str, str], key: str, src: str) -> float:
    if key not in meta:
        raise QTMFormatError(f"{src}: header has no {key} line")
    try:
        val = float(meta[key].split("\t")[0].replace(",", "."))
    except ValueError:
        raise QTMFormatError(f"{src}: header field {key} must be a number in Hz, got {meta[key]!r} "
                             "(an external-timebase 'EXT' export needs re-exporting at a fixed rate)") from None
    if not val > 0:
        raise QTMFormatError(f"{src}: header field {key} must be > 0 Hz, got {val}")
    return val


def _check_column_header(cols: list[str], bodies: list[str], src: str, first: _Start) -> None:
    n_cols = 2 + _PER_BODY * len(bodies)
    if len(cols) != n_cols:
        raise QTMFormatError(f"{src}: line {first.line}: column header has {len(cols)} columns, expected "
                             f"{n_cols} (Frame, Time and 16 per body for {len(bodies)} bodies {bodies})")
    for k, name in enumerate(bodies):
        blk = cols[2 + _PER_BODY * k: 2 + _PER_BODY * (k + 1)]
        for i, (got, want) in enumerate(zip(blk, _QTM_BLOCK)):
            ok = got in (want, f"{name} {want}") if i else got == f"{name} {want}"
            if not ok:
                raise QTMFormatError(f"{src}: line {first.line}: column {3 + _PER_BODY * k + i} is {got!r}, "
                                     f"expected {name + ' ' + want if i == 0 else want!r} (body {name!r} "
                                     "from BODY_NAMES)")


def _check_rows(body: bytes, rows: np.ndarray, n_cols: int, src: str, header_line: int) -> None:
    """Exact field count of the given data rows (0-based; only suspicious rows are checked)."""
    lines = body.split(b"\n")
    for k in rows[:1000]:
        n = _fields(lines[int(k)]) if k < len(lines) else 0
        if n != n_cols:
            raise QTMFormatError(f"{src}: line {header_line + 1 + int(k)}: {n} fields, expected {n_cols} "
                                 "(Frame, Time and 16 per body)")


def _locate_bad_value(body: bytes, n_cols: int, src: str, header_line: int, decimal: str, exc: Exception) -> None:
    """Slow path, only after pandas failed: find the first field that is not a number."""
    na = set(_NA) | {"", "NaN", "nan", "-nan", "-NaN", "1.#QNAN", "-1.#QNAN", "-1.#IND", "1.#IND", "NA", "N/A", "null"}
    for k, line in enumerate(body.decode("utf-8", errors="replace").splitlines()):
        for i, f in enumerate(line.rstrip("\r").split("\t")[:n_cols]):
            if f in na:
                continue
            try:
                float(f.replace(",", ".") if decimal == "," else f)
            except ValueError:
                raise QTMFormatError(f"{src}: line {header_line + 1 + k}, column {i + 1}: {f!r} is not a number") from None
    raise QTMFormatError(f"{src}: the data could not be parsed: {exc}") from exc


def _check_time(frames: np.ndarray, t: np.ndarray, freq: float, src: str, header_line: int) -> None:
    for name, col in (("Frame", frames), ("Time", t)):
        nan = np.flatnonzero(np.isnan(col))
        if len(nan):
            raise QTMFormatError(f"{src}: line {header_line + 1 + int(nan[0])}: the {name} field is empty")
    if len(t) < 2:
        return
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if len(bad):
        k = int(bad[0]) + 1
        raise QTMFormatError(f"{src}: line {header_line + 1 + k}: Time {t[k]:.5f} s does not increase "
                             f"(previous line {t[k - 1]:.5f} s); time must be strictly increasing")
    skip = np.flatnonzero(np.diff(frames) != 1)
    if len(skip):
        k = int(skip[0]) + 1
        raise QTMFormatError(f"{src}: line {header_line + 1 + k}: Frame {int(frames[k])} follows "
                             f"{int(frames[k - 1])}; rows are missing from the file (QTM writes every frame)")
    step = 1.0 / freq
    off = np.flatnonzero(np.abs(dt - step) > max(0.02 * step, 1.5e-5))
    if len(off):
        k = int(off[0]) + 1
        raise QTMFormatError(f"{src}: line {header_line + 1 + k}: time step {dt[k - 1]:.6f} s disagrees with "
                             f"header FREQUENCY {freq:g} Hz (step {step:.6f} s)")


def _lost_rows(block: Sequence[np.ndarray]) -> np.ndarray:
    """Rows of one body's 16 raw columns that carry no 6DOF data.

    NaN or empty in a used field (x … residual) or in Rot[8], a negative residual (QTM's -1), or QTM's zero encoding (position
    and angles exactly 0 with residual 0).
    """
    nan = np.isnan(block[0] + block[1] + block[2] + block[3] + block[4] + block[5] + block[6] + block[-1])
    zero = (block[0] == 0.0) & (block[1] == 0.0) & (block[2] == 0.0) & (block[3] == 0.0) \
        & (block[4] == 0.0) & (block[5] == 0.0)
    res = block[6]
    return nan | (zero & (res <= 0.0)) | (res < 0.0)


# ----------------------------------------------------------------------------------------- writing
def rotation_zyx(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotation matrices R = Rz(yaw)·Ry(pitch)·Rx(roll) (docs/conventions.md), shape (n, 3, 3).

    Parameters
    ----------
    roll, pitch, yaw : array_like, rad
    """
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    R = np.empty(np.shape(roll) + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def write_qtm(path: str | Path, record_or_df: QTMRecord | pd.DataFrame, *, frequency: float | None = None,
              body_names: Sequence[str] | None = None, time_stamp: str = "2017-04-20, 10:00:00\t0.000",
              no_of_cameras: int = 8, missing: str = "nan", decimals: int = 5, line_ending: str = "\n",
              decimal: str = ".", extra_header: dict[str, str] | None = None) -> Path:
    """Write a QTM 6D TSV export (the format :func:`read_qtm` reads).

    Parameters
    ----------
    path : str or Path
        Output file.
    record_or_df : QTMRecord or pandas.DataFrame
        A record, or a DataFrame indexed by ``t`` (s) with either MultiIndex ``(body, field)``
        columns or, for one body, plain :data:`FIELDS` columns (x, y, z in m; roll, pitch, yaw in
        rad; residual in m, optional: 1 mm if absent). NaN rows are written as lost frames.
    frequency : float, Hz, optional
        Default: the record's, or 1/median(diff(t)).
    body_names : sequence of str, optional
        Needed for a single-body DataFrame with plain columns (default ``["barge"]``).
    time_stamp : str
        ``TIME_STAMP`` value (date, time, tab, PC-seconds).
    no_of_cameras : int
        ``NO_OF_CAMERAS`` value.
    missing : {"nan", "zero", "empty"}
        How a lost frame is written: ``NaN`` fields, QTM's zeros with residual -1, or empty fields.
    decimals : int
        Digits after the decimal separator (QTM writes 5; angles in degrees, positions in mm).
    line_ending : {"\\n", "\\r\\n"}
    decimal : {".", ","}
        Decimal separator (',' imitates a comma-locale export).
    extra_header : dict, optional
        More ``KEY: value`` header lines, written after ``BODY_NAMES``.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(path)
    if isinstance(record_or_df, QTMRecord):
        df, freq = record_or_df.data, frequency or record_or_df.frequency
        ts = record_or_df.time_stamp or time_stamp
    else:
        df, freq, ts = record_or_df, frequency, time_stamp
        if not isinstance(df.columns, pd.MultiIndex):
            names = list(body_names or ["barge"])
            if len(names) != 1:
                raise ValueError("write_qtm: plain columns describe one body; pass one name in body_names")
            df = pd.concat({names[0]: df}, axis=1)
    bodies = list(dict.fromkeys(df.columns.get_level_values(0)))
    t = np.asarray(df.index, dtype=float)
    if freq is None:
        if len(t) < 2:
            raise ValueError("write_qtm: pass frequency= for a record of fewer than 2 frames")
        freq = float(1.0 / np.median(np.diff(t)))
    if missing not in ("nan", "zero", "empty"):
        raise ValueError(f"write_qtm: missing must be 'nan', 'zero' or 'empty', got {missing!r}")
    n = len(t)
    cols = [np.arange(1, n + 1, dtype=float), t]
    for b in bodies:
        sub = df[b]
        for f in FIELDS[:6]:
            if f not in sub.columns:
                raise ValueError(f"write_qtm: body {b!r} has no column {f!r}; need {FIELDS[:6]}")
        v = sub[list(FIELDS[:6])].to_numpy(dtype=float)
        res = sub["residual"].to_numpy(dtype=float) if "residual" in sub.columns else np.full(n, 1e-3)
        lost = np.isnan(v).any(axis=1) | np.isnan(res)
        R = rotation_zyx(np.nan_to_num(v[:, 3]), np.nan_to_num(v[:, 4]), np.nan_to_num(v[:, 5]))
        rot = R.transpose(0, 2, 1).reshape(n, 9)  # column-major: Rot[k] = R[k % 3, k // 3]
        blk = np.column_stack([v[:, :3] * 1e3, np.degrees(v[:, 3:6]), res * 1e3, rot])
        if missing == "zero":
            blk[lost] = 0.0
            blk[lost, 6] = -1.0
        else:
            blk[lost] = np.nan
        cols.extend(blk.T)
    table = np.column_stack(cols)
    header = [
        ("NO_OF_FRAMES", str(n)), ("NO_OF_CAMERAS", str(no_of_cameras)), ("NO_OF_BODIES", str(len(bodies))),
        ("FREQUENCY", f"{freq:g}"), ("NO_OF_ANALOG", "0"), ("ANALOG_FREQUENCY", "0"), ("DESCRIPTION", "--"),
        ("TIME_STAMP", ts), ("DATA_INCLUDED", "6D"), ("BODY_NAMES", "\t".join(bodies)),
    ] + list((extra_header or {}).items())
    colhdr = ["Frame", "Time"]
    for b in bodies:
        colhdr += [f"{b} {_QTM_BLOCK[0]}"] + list(_QTM_BLOCK[1:])
    buf = io.StringIO()
    for k, v in header:
        buf.write(f"{k}\t{v}{line_ending}")
    buf.write("\t".join(colhdr) + "\t" + line_ending)
    na_rep = "" if missing == "empty" else "NaN"
    body_df = pd.DataFrame(table)
    body_df[0] = body_df[0].astype(np.int64)
    text = body_df.to_csv(sep="\t", header=False, index=False, float_format=f"%.{decimals}f",
                          na_rep=na_rep, lineterminator="\t" + line_ending)
    if decimal == ",":
        text = text.replace(".", ",")
    buf.write(text)
    path.write_text(buf.getvalue(), encoding="utf-8", newline="")
    return path
