"""RAO from regular waves (mfmlab.hydro.rao): first harmonic (eq 86), phases, Tables 5–6."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from mfmlab.hydro.rao import (RAOError, first_harmonic, peak, rao_from_runs, rao_point, rao_to_full,
                              thesis_rao_table, wave_frequency)
from mfmlab.synthetic import RollModel


def _series(y, fs=100.0):
    return pd.Series(y, index=pd.Index(np.arange(len(y)) / fs, name="t"))


def test_first_harmonic_amplitude_and_phase_convention():
    """x = 0.2 cos(ωt + 0.7) + offset + drift: |X| = 0.2 and arg X = +0.7 (e^{+iωt}, lead positive), 1e-9."""
    t = np.arange(0, 20, 0.01)
    w = 2 * np.pi * 0.9
    x = _series(0.2 * np.cos(w * t + 0.7) + 0.05 + 0.001 * t)
    X = first_harmonic(x, frequency_hz=0.9)
    assert abs(abs(X) - 0.2) < 1e-9 and abs(np.angle(X) - 0.7) < 1e-9
    # eq 86: response = √(a1² + b1²) with a1, b1 the cos/sin coefficients
    a1, b1 = 0.2 * math.cos(0.7), -0.2 * math.sin(0.7)
    assert abs(abs(X) - math.hypot(a1, b1)) < 1e-9


def test_rao_point_against_transfer_function_with_noise_and_gaps():
    """Motion = Re{H a e^{iωt}} + noise + gaps, probe = a cos ωt + noise: |H| within 1 %, phase within 1°,
    and the wave frequency measured from the probe to 1e-4 relative."""
    rng = np.random.default_rng(7)
    m = RollModel()
    for T in (0.7, 0.85, 1.2):
        f = 1 / T
        t = np.arange(0, 15, 0.01)
        H = complex(m.rao(f))
        a = 0.01
        eta = _series(a * np.cos(2 * np.pi * f * t) + rng.normal(0, 3e-4, len(t)))
        roll = abs(H) * a * np.cos(2 * np.pi * f * t + np.angle(H)) + rng.normal(0, 1e-3, len(t))
        roll[500:507] = np.nan
        p = rao_point(_series(roll), wave=eta)
        assert abs(p["rao_abs"] / abs(H) - 1) < 0.01
        assert abs(p["phase_deg"] - math.degrees(np.angle(H))) < 1.0
        assert abs(p["frequency_hz"] / f - 1) < 1e-4
        q = rao_point(_series(roll), period_s=T, wave_amplitude_m=a)
        assert abs(q["rao_abs"] / abs(H) - 1) < 0.01


def test_rao_from_runs_peak_near_resonance():
    """Points at 9 periods of the synthetic RollModel: the parabola peak lies within 2 % of the period of
    max |H| (found on a fine grid) and the table is sorted by period with units in the column names."""
    m = RollModel()
    runs = []
    for T in np.linspace(0.6, 1.2, 9)[::-1]:
        t = np.arange(0, 12, 0.01)
        H = complex(m.rao(1 / T))
        runs.append({"motion": _series(abs(H) * 0.01 * np.cos(2 * np.pi * t / T + np.angle(H))),
                     "period_s": T, "wave_amplitude_m": 0.01, "name": f"T{T:.3f}"})
    df = rao_from_runs(runs)
    assert list(df.period_s) == sorted(df.period_s)
    assert {"rao_deg_per_m", "rao_rad_per_m", "phase_deg"} <= set(df.columns)
    Tf = np.linspace(0.6, 1.2, 6001)
    T_star = Tf[np.argmax(np.abs(m.rao(1 / Tf)))]
    pk = peak(df)
    assert abs(pk["period_fit_s"] / T_star - 1) < 0.02
    full = rao_to_full(df)
    assert np.allclose(full.period_s, df.period_s * math.sqrt(27))
    assert np.allclose(full.rao_deg_per_m, df.rao_deg_per_m / 27)


def test_thesis_tables_5_6():
    """Tables 5–6: the recomputed deviation |MOSES − test|/test rounds to the printed % (±0.5)."""
    t = thesis_rao_table()
    assert len(t) == 4 and set(t.table) == {5, 6}
    assert np.all(np.abs(t.deviation_pct_recomputed - t.deviation_pct_printed) <= 0.5)
    r6 = t[(t.table == 6) & (t.unit == "deg/m")].iloc[0]
    assert r6.test == 14.3 and r6.moses == 4.2


def test_bad_input():
    x = _series(np.cos(np.arange(100) / 10))
    with pytest.raises(RAOError, match="wave-probe record"):
        rao_point(x)
    with pytest.raises(RAOError, match="fewer than 2 periods"):
        first_harmonic(x.iloc[:20], frequency_hz=0.5)
    with pytest.raises(RAOError, match="no runs"):
        rao_from_runs([])
    assert abs(wave_frequency(_series(np.cos(2 * np.pi * 1.234 * np.arange(0, 10, 0.01)))) - 1.234) < 1e-5
