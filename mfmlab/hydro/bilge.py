"""Bilge keels: Tables 25–27 and the regression of Fig. 31 / Table 28, with its residuals (Fig. 32).

The thesis (section 10.2.4) fits the reduction in 1/3rd significant angular roll velocity, caused by
adding bilge keels in MOSES, linearly against the angular roll velocity, and reports SSE = 6.19e-05
and R² = 0.9538 (Table 28). It does **not** print the data points. We rebuild them from the tables:

* **y** — the Table 26 reduction r for the point's heading (90° / 30°) and loading condition, either
  as a fraction (``y="fraction"``), in % (``"percent"``) or as the absolute reduction of the angular
  velocity, r·x, in the unit of x (``"absolute"``);
* **x** — the 1/3rd significant angular roll velocity of the same heading / loading condition /
  return period from Tables 7–21 (roll-velocity row): the MOSES result without bilge keels
  (``x_source="moses"``) or the test average (``"test_avg"``), optionally reduced to the with-keel
  value x·(1 − r) (``with_keels=True``), in rad/s or deg/s.
  Heading 90° (DIR1) uses Tables 7, 8 (LC0), 13, 14 (LC1), 19 (LC2, only r.p. 50 exists);
  heading 30° (DIR2) uses Tables 9, 10 (LC0), 15, 16 (LC1). There is no DIR2/LC2 table, so the
  30°/LC2 entry of Table 26 (4 %) has no x and is not used.

:func:`reconstructions` fits every combination and ranks them by closeness to Table 28;
:data:`DEFAULT` is the closest (see :func:`reconstructions` for the metric): heading 90° only, x = the
MOSES angular roll velocity *with* bilge keels, x·(1 − r), from Tables 7, 8, 13, 14, 19, in rad/s,
y = the Table 26 reduction as a fraction (5 points): SSE = 3.69e-05 (0.60 × printed), R² = 0.9658.
Heading 90° only agrees with section 9.1.2 ("analyses were performed in DIR1 and DIR3": DIR3, head
seas, has no roll). The printed reductions are whole percents, so no reconstruction can reproduce
the printed SSE exactly; the thesis presumably fitted unrounded MOSES reductions.

Heteroscedasticity: :func:`breusch_pagan` (Koenker's studentized n·R² form and the original
Breusch–Pagan ESS/2 form) and :func:`white_test`, written out with numpy/scipy.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
from scipy import stats

from mfmlab.io.tables import load

__all__ = ["bilge_reductions", "bilge_points", "linear_fit", "breusch_pagan", "white_test", "reconstructions",
           "DEFAULT", "PRINTED_SSE", "PRINTED_R2"]

PRINTED_SSE = 6.19e-05  # Table 28
PRINTED_R2 = 0.9538  # Table 28
HEADING_TABLES = {  # (heading_deg, loading condition, return period yr) -> thesis table
    (90, "LC0", 10): 7, (90, "LC0", 50): 8, (90, "LC1", 10): 13, (90, "LC1", 50): 14, (90, "LC2", 50): 19,
    (30, "LC0", 10): 9, (30, "LC0", 50): 10, (30, "LC1", 10): 15, (30, "LC1", 50): 16,
}
DEFAULT = {"x_source": "moses", "return_periods": (10, 50), "headings": (90,), "y": "fraction",
           "x_unit": "rad/s", "with_keels": True}  # the top of reconstructions(); tests pin that it stays there


def bilge_reductions() -> pd.DataFrame:
    """Tables 25–27 in long form: ``quantity, heading_deg, loading_condition, reduction_pct, table``."""
    rows = []
    for n, q in ((25, "roll"), (26, "roll_velocity"), (27, "roll_acceleration")):
        t = load(n)
        for _, r in t.iterrows():
            for lc in ("LC0", "LC1", "LC2"):
                rows.append({"quantity": q, "heading_deg": int(r["heading_deg"]), "loading_condition": lc,
                             "reduction_pct": float(r[f"{lc.lower()}_pct"]), "table": n})
    return pd.DataFrame(rows)


def bilge_points(*, x_source: str = DEFAULT["x_source"], return_periods: tuple[int, ...] = DEFAULT["return_periods"],
                 headings: tuple[int, ...] = DEFAULT["headings"], y: str = DEFAULT["y"],
                 x_unit: str = DEFAULT["x_unit"], with_keels: bool = DEFAULT["with_keels"]) -> pd.DataFrame:
    """The reconstructed data points of Fig. 31 (see the module docstring for every option).

    Parameters
    ----------
    x_source : {"moses", "test_avg"}
    return_periods : tuple of int, years
        Any of 10, 50.
    headings : tuple of int, deg
        Any of 90 (DIR1), 30 (DIR2).
    y : {"fraction", "percent", "absolute"}
    x_unit : {"rad/s", "deg/s"}
    with_keels : bool
        Use the with-keel velocity x·(1 − r) as x.

    Returns
    -------
    pandas.DataFrame
        ``heading_deg, loading_condition, return_period_yr, table, x, y, reduction`` (reduction as a
        fraction); ``attrs`` records the options and units.
    """
    if x_source not in ("moses", "test_avg"):
        raise ValueError(f"x_source must be 'moses' or 'test_avg', got {x_source!r}")
    if y not in ("fraction", "percent", "absolute"):
        raise ValueError(f"y must be 'fraction', 'percent' or 'absolute', got {y!r}")
    if x_unit not in ("rad/s", "deg/s"):
        raise ValueError(f"x_unit must be 'rad/s' or 'deg/s', got {x_unit!r}")
    if not return_periods or set(return_periods) - {10, 50}:
        raise ValueError(f"return_periods must be a non-empty subset of (10, 50), got {return_periods!r}")
    if not headings or set(headings) - {90, 30}:
        raise ValueError(f"headings must be a non-empty subset of (90, 30), got {headings!r}")
    return _points_from(_base_points(), x_source=x_source, return_periods=return_periods, headings=headings, y=y,
                        x_unit=x_unit, with_keels=with_keels)


def _base_points() -> pd.DataFrame:
    """All 9 heading/LC/return-period combinations with both x sources (deg/s) and the Table 26 reduction."""
    red = load(26).set_index("heading_deg")
    rows = []
    for (h, lc, rp), n in HEADING_TABLES.items():
        t = load(n).set_index("key").loc["roll_velocity_deg_s"]
        rows.append({"heading_deg": h, "loading_condition": lc, "return_period_yr": rp, "table": n,
                     "moses": float(t["moses"]), "test_avg": float(t["test_avg"]),
                     "reduction": float(red.loc[h, f"{lc.lower()}_pct"]) / 100.0})
    return pd.DataFrame(rows)


def _points_from(base: pd.DataFrame, *, x_source: str, return_periods: tuple[int, ...], headings: tuple[int, ...],
                 y: str, x_unit: str, with_keels: bool) -> pd.DataFrame:
    rows = []
    for _, b in base.iterrows():
        h, lc, rp = b["heading_deg"], b["loading_condition"], b["return_period_yr"]
        if h not in headings or (rp not in return_periods and not (lc == "LC2" and 50 not in return_periods)):
            continue  # LC2/DIR1 exists only at r.p. 50 (Table 19): it is used whatever the return periods
        r = b["reduction"]
        x = b[x_source] * (1 - r) if with_keels else b[x_source]  # deg/s
        x = math.radians(x) if x_unit == "rad/s" else x
        yv = {"fraction": r, "percent": 100 * r, "absolute": r * x / (1 - r) if with_keels else r * x}[y]
        rows.append({"heading_deg": int(h), "loading_condition": lc, "return_period_yr": int(rp),
                     "table": int(b["table"]), "x": float(x), "y": float(yv), "reduction": float(r)})
    df = pd.DataFrame(rows)
    df.attrs.update(x_source=x_source, return_periods=tuple(return_periods), headings=tuple(headings), y=y,
                    x_unit=x_unit, with_keels=with_keels,
                    y_unit={"fraction": "-", "percent": "%", "absolute": x_unit}[y])
    return df


def linear_fit(x, y) -> dict:
    """Ordinary least squares y = a + b x with SSE and R² (Table 28).

    Parameters
    ----------
    x, y : array-like, same length >= 3

    Returns
    -------
    dict
        ``intercept``, ``slope``, ``sse`` = Σ e², ``r2`` = 1 − SSE/SST, ``fitted``, ``residuals``, ``n``.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape or x.ndim != 1 or len(x) < 3:
        raise ValueError(f"linear_fit: x and y must be 1-D of equal length >= 3, got shapes {x.shape}, {y.shape}")
    if np.ptp(x) == 0:
        raise ValueError("linear_fit: all x are equal, the slope is undefined")
    xm, ym = x.mean(), y.mean()
    slope = np.sum((x - xm) * (y - ym)) / np.sum((x - xm) ** 2)  # b = Sxy / Sxx
    intercept = ym - slope * xm  # a = ȳ − b x̄
    fitted = intercept + slope * x
    e = y - fitted
    sse = float(e @ e)  # SSE = Σ e²
    sst = float((y - ym) @ (y - ym))
    return {"intercept": float(intercept), "slope": float(slope), "sse": sse,
            "r2": 1.0 - sse / sst if sst > 0 else float("nan"),  # R² = 1 − SSE/SST
            "fitted": fitted, "residuals": e, "n": len(x)}


def _aux_r2(z: np.ndarray, X: np.ndarray) -> tuple[float, float]:
    """R² and explained sum of squares of the regression of z on [1, X]."""
    A = np.column_stack([np.ones(len(z)), X])
    coef, *_ = np.linalg.lstsq(A, z, rcond=None)
    zhat = A @ coef
    ess = float((zhat - z.mean()) @ (zhat - z.mean()))
    tss = float((z - z.mean()) @ (z - z.mean()))
    return (ess / tss if tss > 0 else 0.0), ess


def breusch_pagan(x, residuals, *, studentized: bool = True) -> dict:
    """Breusch–Pagan test of residual variance linear in x.

    Koenker's studentized form (default): regress e² on [1, x]; LM = n R²_aux ~ χ²(1).
    Original form (``studentized=False``): regress g = e² / (SSE/n) on [1, x]; LM = ESS/2 ~ χ²(1)
    (assumes normal errors).

    Returns
    -------
    dict
        ``lm`` (statistic), ``df`` (1), ``p_value``.
    """
    x, e = np.asarray(x, float), np.asarray(residuals, float)
    if x.shape != e.shape or len(x) < 3:
        raise ValueError(f"breusch_pagan: x and residuals must have equal length >= 3, got {x.shape}, {e.shape}")
    n = len(e)
    e2 = e**2
    if studentized:
        r2, _ = _aux_r2(e2, x[:, None])
        lm = n * r2  # LM = n R²
    else:
        _, ess = _aux_r2(e2 / (e2.sum() / n), x[:, None])
        lm = ess / 2  # LM = ESS / 2
    return {"lm": float(lm), "df": 1, "p_value": float(stats.chi2.sf(lm, 1))}


def white_test(x, residuals) -> dict:
    """White's test for one regressor: regress e² on [1, x, x²]; LM = n R²_aux ~ χ²(2)."""
    x, e = np.asarray(x, float), np.asarray(residuals, float)
    if x.shape != e.shape or len(x) < 4:
        raise ValueError(f"white_test: x and residuals must have equal length >= 4, got {x.shape}, {e.shape}")
    r2, _ = _aux_r2(e**2, np.column_stack([x, x**2]))
    lm = len(e) * r2  # LM = n R²
    return {"lm": float(lm), "df": 2, "p_value": float(stats.chi2.sf(lm, 2))}


def reconstructions() -> pd.DataFrame:
    """Fit every reconstruction of the Fig. 31 points and rank by closeness to Table 28.

    Closeness = |R² − 0.9538| / (1 − 0.9538) + |ln(SSE / 6.19e-05)|: an R² miss measured in units
    of the printed unexplained fraction plus the SSE miss as a log ratio (SSE depends on the y unit).
    Reconstructions that give the same points are listed once.

    Returns
    -------
    pandas.DataFrame
        The options of :func:`bilge_points`, ``n``, ``slope``, ``intercept``, ``sse``, ``r2``,
        ``sse_ratio`` (SSE / printed), ``r2_difference`` and ``closeness`` (smaller is closer), sorted.
    """
    rows, seen = [], set()
    base = _base_points()
    for src, rps, hds, yk, xu, wk in itertools.product(("moses", "test_avg"), ((10,), (50,), (10, 50)),
                                                         ((90,), (90, 30)), ("fraction", "percent", "absolute"),
                                                         ("rad/s", "deg/s"), (False, True)):
        opts = {"x_source": src, "return_periods": rps, "headings": hds, "y": yk, "x_unit": xu, "with_keels": wk}
        p = _points_from(base, **opts)
        sig = (tuple(np.round(p["y"], 15)), round(float(np.corrcoef(p["x"], p["y"])[0, 1]), 12))
        if sig in seen or len(p) < 3:
            continue  # x-unit changes that leave y and the fit unchanged
        seen.add(sig)
        f = linear_fit(p["x"], p["y"])
        close = abs(f["r2"] - PRINTED_R2) / (1 - PRINTED_R2) + abs(math.log(f["sse"] / PRINTED_SSE))
        rows.append({**opts, "n": f["n"], "slope": f["slope"], "intercept": f["intercept"], "sse": f["sse"],
                     "r2": f["r2"], "sse_ratio": f["sse"] / PRINTED_SSE, "r2_difference": f["r2"] - PRINTED_R2,
                     "closeness": close})
    return pd.DataFrame(rows).sort_values("closeness", ignore_index=True)
