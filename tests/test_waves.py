"""Wave spectra and statistics (mfmlab.hydro.waves) against wavespectra, closed forms and round trips."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from mfmlab.hydro import waves as W


def test_jonswap_matches_wavespectra():
    """Same shape as wavespectra.construct.frequency.jonswap (an independent implementation) to 1e-4
    of the peak on a fine grid, and both give Hs = 0.089 m (Table 1 DIR1 model scale) to 0.1 %."""
    from wavespectra.construct.frequency import jonswap as ws_jonswap

    f = np.linspace(0.02, 8.0, 4000)
    ours = W.jonswap(f, hs=0.089, tp=0.962, gamma=3.3)
    theirs = ws_jonswap(f, fp=1 / 0.962, gamma=3.3, hs=0.089)
    assert np.max(np.abs(ours - theirs.values)) < 1e-4 * ours.max()
    assert abs(float(theirs.spec.hs()) - 0.089) < 1e-4
    assert abs(W.hs_from_spectrum(f, ours) / 0.089 - 1) < 1e-3


def test_pierson_moskowitz_closed_form_moments():
    """PM: m0 = Hs²/16 exactly (numerically to 1e-4) and Tz = Tp·(π/5)^¼·… closed form Tz/Tp = 0.7104."""
    f = np.geomspace(0.05, 50, 20000)
    s = W.pierson_moskowitz(f, hs=2.4, tp=5.0)
    assert abs(W.spectral_moment(f, s) / (2.4**2 / 16) - 1) < 1e-4
    # m2/m0 = fp² √(5/4) Γ(1/2)·… → Tz = Tp / (√(5/4)^½ · Γ(1/2)^½) = Tp · (4/5)^(1/4) / π^(1/4)
    tz_closed = 5.0 * (4 / 5) ** 0.25 / math.pi**0.25
    assert abs(W.tz_from_spectrum(f, s) / tz_closed - 1) < 1e-3
    assert abs(W.tp_from_spectrum(f, s) / 5.0 - 1) < 1e-3


def test_moments_on_non_uniform_grid():
    """Hs from a 150-point logarithmic grid equals the fine-grid value to 0.5 % (df weighting, wavespectra#174);
    the wrong 'uniform df' sum is off by far more, so the test can fail."""
    fine = np.linspace(0.01, 10, 20000)
    log = np.geomspace(0.2, 10, 150)
    hs_fine = W.hs_from_spectrum(fine, W.jonswap(fine, hs=6.1, tp=14.3 / math.sqrt(27)))
    s_log = W.jonswap(log, hs=6.1, tp=14.3 / math.sqrt(27))
    assert abs(W.hs_from_spectrum(log, s_log) / hs_fine - 1) < 5e-3
    naive = 4 * math.sqrt(np.sum(s_log) * np.mean(np.diff(log)))
    assert abs(naive / hs_fine - 1) > 0.05


def test_synthesis_round_trip_deterministic_amplitudes():
    """Random phases, deterministic amplitudes on the record's own grid (Δf = 1/T): Hs in → Hs out to 0.5 %
    (only the truncated tail beyond 4 Hz is missing) and Tp from a JONSWAP fit to 1 %, for 3 seeds."""
    T, fs = 64.0, 50.0
    f = np.arange(1, int(4.0 * T) + 1) / T
    t = np.arange(int(T * fs)) / fs
    for seed in (0, 1, 2):
        eta = W.synthesize(t, f, W.jonswap(f, hs=0.1, tp=1.097), seed=seed)
        assert abs(W.significant_value(eta, fs=fs) / 0.1 - 1) < 5e-3
        ff, ss = W.record_spectrum(eta, fs=fs)
        assert abs(W.fit_jonswap(ff, ss)["tp"] / 1.097 - 1) < 0.01


def test_synthesis_random_amplitudes_scatter_as_predicted():
    """Random (Rayleigh) amplitudes: over 200 seeds the relative scatter of Hs is 1/(2√N_eff),
    N_eff = (Σ S_kΔf)² / Σ (S_kΔf)² (= N for a flat spectrum), within ±25 % (the sampling error of a
    standard deviation from 200 draws is ≈ 5 %); deterministic amplitudes give no scatter (1e-9)."""
    f = np.arange(1, 101) / 50.0  # N = 100 components
    s = W.jonswap(f, hs=1.0, tp=1.0)
    t = np.arange(0, 50.0, 0.05)
    hs = [W.significant_value(W.synthesize(t, f, s, seed=k, random_amplitudes=True), fs=20.0) for k in range(200)]
    rel = np.std(hs) / np.mean(hs)
    w = s * (f[1] - f[0])
    n_eff = w.sum() ** 2 / (w**2).sum()
    assert abs(rel / (1 / (2 * math.sqrt(n_eff))) - 1) < 0.25, (rel, n_eff)
    det = [W.significant_value(W.synthesize(t, f, s, seed=k), fs=20.0) for k in range(5)]
    assert np.ptp(det) < 1e-9


def test_response_spectrum_and_significant_values():
    """For a single harmonic of amplitude a: 4√m0 = 2√2·a (eq 88) and the highest-third mean height = 2a."""
    fs, a = 100.0, 0.3
    t = np.arange(0, 60, 1 / fs)
    x = a * np.cos(2 * np.pi * 0.5 * t)
    assert abs(W.significant_value(x, fs=fs) / (2 * math.sqrt(2) * a) - 1) < 1e-3
    assert abs(W.highest_third_mean(x, fs=fs) / (2 * a) - 1) < 1e-3
    f = np.linspace(0.1, 3, 200)
    s = W.jonswap(f, hs=1.0, tp=2.0)
    assert np.allclose(W.response_spectrum(f, s, lambda ff: 2.0 + 0 * ff), 4 * s)
    w, sw = W.to_omega_spectrum(f, s)
    assert abs(np.trapezoid(sw, w) / np.trapezoid(s, f) - 1) < 1e-12


def test_gaussian_record_both_definitions_agree():
    """A narrow-band Gaussian sea (γ = 7): mean of the highest third of heights ≈ 4√m0 within 8 %
    (Rayleigh theory gives 4.00√m0 for narrow band; finite bandwidth lowers it a few %)."""
    T, fs = 600.0, 20.0
    f = np.arange(1, int(3 * T)) / T
    t = np.arange(int(T * fs)) / fs
    eta = W.synthesize(t, f, W.jonswap(f, hs=1.0, tp=1.0, gamma=7.0), seed=11)
    h3, s4 = W.highest_third_mean(eta, fs=fs), W.significant_value(eta, fs=fs)
    assert abs(h3 / s4 - 1) < 0.08


def test_motion_statistics_rate_and_acceleration():
    """A sum of two harmonics with known amplitudes: 4√m0 of value, rate, acceleration to 1 %."""
    fs = 100.0
    t = np.arange(0, 60, 1 / fs)
    comps = [(0.10, 0.8), (0.05, 1.3)]
    x = sum(a * np.cos(2 * np.pi * f * t + k) for k, (a, f) in enumerate(comps))
    st = W.motion_statistics(pd.Series(x, index=pd.Index(t, name="t")))
    m0 = sum(a**2 / 2 for a, _ in comps)
    m2 = sum((2 * np.pi * f * a) ** 2 / 2 for a, f in comps)
    m4 = sum((2 * np.pi * f) ** 4 * a**2 / 2 for a, f in comps)
    assert abs(st["value_sig"] / (4 * math.sqrt(m0)) - 1) < 0.01
    assert abs(st["rate_sig"] / (4 * math.sqrt(m2)) - 1) < 0.01
    assert abs(st["acc_sig"] / (4 * math.sqrt(m4)) - 1) < 0.01


def test_bad_input():
    with pytest.raises(ValueError, match="hs must be a positive"):
        W.jonswap([0.5, 1.0], hs=-1, tp=2)
    with pytest.raises(ValueError, match="strictly increasing"):
        W.spectral_moment([1.0, 0.5], [1.0, 1.0])
    with pytest.raises(ValueError, match="NaN samples"):
        W.significant_value(np.array([1.0, np.nan] * 10), fs=10.0)
    with pytest.raises(ValueError, match="fewer than min_waves"):
        W.highest_third_mean(np.sin(np.arange(100) / 10), fs=10.0)
    short = pd.Series(np.sin(np.arange(200) / 20), index=pd.Index(np.arange(200) / 100, name="t"))
    with pytest.raises(ValueError, match="record too short for 1/3-significant"):
        W.motion_statistics(short)


def test_periodogram_matches_scipy_and_parseval():
    """Our rfft periodogram equals scipy.signal.periodogram (detrend='constant') to 1e-12 relative, for
    even and odd lengths, and Σ S Δf equals the variance (Parseval) to 1e-12."""
    from scipy import signal

    rng = np.random.default_rng(0)
    for n in (1000, 1001):
        x = rng.normal(size=n) + 3.0
        f, s = W.periodogram(x, fs=20.0)
        f2, s2 = signal.periodogram(x, fs=20.0, detrend="constant")
        assert np.allclose(f, f2) and np.allclose(s, s2, rtol=1e-12, atol=1e-15 * s2.max())
        assert abs(np.sum(s) * (f[1] - f[0]) / np.var(x) - 1) < 1e-12
