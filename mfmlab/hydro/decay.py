"""Roll decay tests (thesis section 10.2.1, Tables 3–4, Fig 26): natural period and damping.

A decay test inclines the model, releases it and records the free roll. For a linear oscillator
φ̈ + 2ζω_n φ̇ + ω_n² φ = 0 the record is

    φ(t) = A e^{σt} cos(ω_d t + φ0),   σ = −ζ ω_n,   ω_d = ω_n √(1 − ζ²).

:class:`DecayTest` finds the release, cleans the record (despike, fill short gaps, zero-phase
Butterworth low-pass), and estimates

* from the **fit** of A e^{σt} cos(ω_d t + φ0) + c0 + c1 t (the curve fit of the thesis,
  Appendix B.5; c0 + c1 t absorbs offset and slow drift): ω_d, σ, hence
  T_n = 2π/ω_n with ω_n = √(ω_d² + σ²), and ζ = −σ/ω_n, with 95 % confidence intervals;
* from the **peaks** (successive extrema, half peak-to-trough amplitudes, so an offset cancels):
  the logarithmic decrement δ = ln(A_k / A_{k+1}) per full cycle (δ = 2πζ/√(1 − ζ²) for
  linear damping), and the amplitude dependence of damping: δ(A) = 2πζ₁ + (8/3) p₂ A, the
  equivalent linearisation of φ̈ + 2ζ₁ω_n φ̇ + p₂|φ̇|φ̇ + ω_n²φ = 0 (b_eq = (8/3π) p₂ ω A).

**Table 3's "coefficient of dampening"** (−0.597 … −0.821) is read as the exponent σ of the fitted
A e^{σt} cos(ωt + φ), in 1/s: with ω ≈ 2π/0.845 s = 7.44 rad/s it gives ζ = −σ/ω_n ≈ 0.097, a
plausible roll damping ratio for a barge with square bilges (:func:`interpret_table3`). The
printed "natural period" is the period of the fitted cosine, i.e. the *damped* period T_d;
this module reports both T_d and the undamped T_n (they differ by √(1 − ζ²), 0.5 % here).
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, stats

from mfmlab.hydro.filters import default_max_gap, despike, dominant_frequency, lowpass, sampling_frequency
from mfmlab.io.qtm import fill_gaps, read_qtm

__all__ = ["DecayTest", "DecayResult", "DecayError", "interpret_table3", "zeta_from_log_decrement",
           "log_decrement_from_zeta"]


class DecayError(ValueError):
    """A decay record that cannot give the requested estimate (too short, too few peaks, no release)."""


def zeta_from_log_decrement(delta: float) -> float:
    """Damping ratio ζ = δ / √(4π² + δ²) from the logarithmic decrement δ per full cycle (exact, linear)."""
    return delta / math.sqrt(4 * math.pi**2 + delta**2)  # ζ = δ/√(4π² + δ²)


def log_decrement_from_zeta(zeta: float) -> float:
    """Logarithmic decrement δ = 2πζ/√(1 − ζ²) per full cycle (exact, linear damping)."""
    return 2 * math.pi * zeta / math.sqrt(1 - zeta**2)  # δ = 2πζ/√(1−ζ²)


@dataclasses.dataclass
class DecayResult:
    """Result of :meth:`DecayTest.analyse` (model or full scale as the record; SI units).

    Attributes
    ----------
    natural_period_s : float, s
        Undamped natural period T_n = 2π/ω_n.
    damped_period_s : float, s
        Period of the decaying oscillation T_d = 2π/ω_d (Table 3's "natural period").
    sigma_per_s : float, 1/s
        Exponent σ of A e^{σt} (negative; Table 3's "coefficient of dampening").
    damping_ratio : float
        ζ = −σ/ω_n.
    log_decrement : float
        δ per full cycle from the peaks.
    n_peaks : int
        Number of extrema used.
    p1, p2 : float
        Linear damping ratio ζ₁ and quadratic coefficient p₂ (1/rad) of δ(A) = 2πζ₁ + (8/3)p₂A.
    ci : dict of str to (float, float)
        95 % confidence intervals of natural_period_s, damping_ratio, sigma_per_s, p1, p2.
    missing_frames : int
        Frames without data in the source record (filled if short, see ``gaps_filled``).
    spikes_removed : int
        Samples replaced by :func:`mfmlab.hydro.filters.despike`.
    t_release_s : float, s
        Time of the first extremum used (the release).
    fit : dict
        Parameters of the fitted curve (A, sigma, omega_d, phase, c0, c1) for plotting.
    peaks : pandas.DataFrame
        The extrema used: t, value, half-cycle amplitude.
    """

    natural_period_s: float
    damped_period_s: float
    sigma_per_s: float
    damping_ratio: float
    log_decrement: float
    n_peaks: int
    p1: float
    p2: float
    ci: dict[str, tuple[float, float]]
    missing_frames: int
    spikes_removed: int
    t_release_s: float
    fit: dict[str, float]
    peaks: pd.DataFrame = dataclasses.field(repr=False)

    @property
    def natural_frequency_hz(self) -> float:
        """1/T_n in Hz."""
        return 1.0 / self.natural_period_s

    def to_dict(self) -> dict:
        """Plain-data summary; the keys are those of ``mfmlab decay --json``."""
        return {"natural_period_s": self.natural_period_s, "damping_ratio": self.damping_ratio,
                "log_decrement": self.log_decrement, "n_peaks": self.n_peaks,
                "missing_frames": self.missing_frames, "damped_period_s": self.damped_period_s,
                "natural_frequency_hz": self.natural_frequency_hz, "sigma_per_s": self.sigma_per_s,
                "p1": self.p1, "p2_per_rad": self.p2, "spikes_removed": self.spikes_removed,
                "t_release_s": self.t_release_s, "ci95": {k: list(v) for k, v in self.ci.items()}}

    def to_frame(self) -> pd.DataFrame:
        """One row per quantity: value, unit and 95 % confidence interval."""
        rows = [("natural period T_n", self.natural_period_s, "s", "natural_period_s"),
                ("damped period T_d", self.damped_period_s, "s", None),
                ("exponent σ", self.sigma_per_s, "1/s", "sigma_per_s"),
                ("damping ratio ζ", self.damping_ratio, "-", "damping_ratio"),
                ("log decrement δ", self.log_decrement, "-", None),
                ("linear damping ζ₁ (p1)", self.p1, "-", "p1"),
                ("quadratic damping p2", self.p2, "1/rad", "p2"),
                ("extrema used", float(self.n_peaks), "-", None)]
        out = [{"quantity": q, "value": v, "unit": u,
                "ci95_low": self.ci[k][0] if k else np.nan, "ci95_high": self.ci[k][1] if k else np.nan}
               for q, v, u, k in rows]
        return pd.DataFrame(out).set_index("quantity")


class DecayTest:
    """A roll (or pitch, heave) decay record and its analysis.

    Parameters
    ----------
    series : pandas.Series
        The motion indexed by ``t`` in s (rad for angles). NaN marks frames without data.
    name : str, optional
        Label for plots and messages (default: the Series name).
    missing_frames : int, optional
        Frames lost in the source file (default: NaN count of ``series``).
    """

    def __init__(self, series: pd.Series, *, name: str | None = None, missing_frames: int | None = None):
        if not isinstance(series, pd.Series):
            raise TypeError("DecayTest(series): pass a pandas Series indexed by t in s "
                            "(e.g. read_qtm(path).body()['roll'])")
        self.series = series
        self.name = name or str(series.name or "record")
        self.missing_frames = int(series.isna().sum()) if missing_frames is None else int(missing_frames)

    @classmethod
    def from_qtm(cls, path: str | Path, body: str | None = None, *, channel: str = "roll") -> DecayTest:
        """Read a QTM 6DOF export (:func:`mfmlab.io.qtm.read_qtm`) and take one channel of one body."""
        rec = read_qtm(path, body=body)
        b = rec.body(body)
        if channel not in b.columns:
            raise ValueError(f"{path}: channel {channel!r} is not one of {list(b.columns)}")
        name = Path(path).stem
        return cls(b[channel].rename(channel), name=name, missing_frames=rec.missing_frames[rec.body_names[0]])

    # ------------------------------------------------------------------------------------ analysis
    def clean(self, *, cutoff_hz: float | None = None, max_gap_s: float | None = None) -> pd.Series:  # Hz, s
        """Despiked, gap-filled (cubic), zero-phase low-passed record.

        Defaults: cutoff 4 × the dominant frequency, longest gap 0.2 of the dominant period.
        """
        x = self.series.astype(float)
        if len(x) < 16:
            raise DecayError(f"{self.name}: record too short for a decay analysis ({len(x)} samples)")
        x, self._spikes = despike(x)
        x = fill_gaps(x.to_frame(), max_gap_s=default_max_gap(x) if max_gap_s is None else max_gap_s).iloc[:, 0]
        fs = sampling_frequency(x)
        if cutoff_hz is None:
            cutoff_hz = min(4.0 * dominant_frequency(x), 0.4 * fs)
        return lowpass(x, cutoff_hz=cutoff_hz)

    def analyse(self, *, cutoff_hz: float | None = None,  # Hz
                min_amplitude: float | None = None,  # unit of the record (rad)
                max_gap_s: float | None = None,  # s
                min_peaks: int = 6) -> DecayResult:
        """Estimate T_n, ζ, δ and the linear/quadratic damping of the free decay.

        Parameters
        ----------
        cutoff_hz : float, Hz, optional
            Low-pass cutoff (default 4 × the record's dominant frequency).
        min_amplitude : float, optional
            Smallest half-cycle amplitude used, in the record's unit (default: 10 × the noise level
            estimated from the high-passed residual, at least 2 % of the largest amplitude).
        max_gap_s : float, s, optional
            Longest gap of missing frames that is interpolated (longer gaps raise); default 0.2 of
            the dominant period.
        min_peaks : int
            Minimum number of extrema (after the release) needed.
        """
        raw = self.series.astype(float)
        x = self.clean(cutoff_hz=cutoff_hz, max_gap_s=max_gap_s)
        t = np.asarray(x.index, dtype=float)
        y = x.to_numpy()
        fs = sampling_frequency(x)
        ext = _extrema(t, y, fs)
        if len(ext) < min_peaks:
            raise DecayError(f"{self.name}: only {len(ext)} extrema found; a decay analysis needs at least "
                             f"{min_peaks} (record too short or no oscillation)")
        # release: the largest |half-cycle amplitude|; keep alternating extrema from there
        amp = np.abs(np.diff(ext[:, 1])) / 2.0
        k0 = int(np.argmax(amp))
        floor = min_amplitude if min_amplitude is not None else max(10 * _noise_level(raw), 0.02 * amp[k0])
        keep = [k0]
        for k in range(k0 + 1, len(amp)):
            if amp[k] < floor or amp[k] > amp[keep[-1]] * 1.05:
                break
            keep.append(k)
        n_ext = len(keep) + 1
        if n_ext < min_peaks:
            raise DecayError(f"{self.name}: only {n_ext} extrema above the amplitude floor {floor:.3g} after the "
                             f"release at t = {ext[k0, 0]:.2f} s; need {min_peaks} (lower min_amplitude?)")
        used = ext[k0:k0 + n_ext]
        a_half = np.abs(np.diff(used[:, 1])) / 2.0  # A_k = |x_k − x_{k+1}| / 2, offset cancels
        t_half = 0.5 * (used[:-1, 0] + used[1:, 0])
        # period from extremum times: t_k = t0 + k T_d/2 (least squares)
        slope, _ = np.polyfit(np.arange(n_ext), used[:, 0], 1)
        td_peaks = 2.0 * slope
        # log decrement: ln A vs t → slope σ_p; δ = −σ_p T_d
        lin = stats.linregress(t_half, np.log(a_half))
        delta = -lin.slope * td_peaks
        # amplitude dependence: half-cycle decrement vs mean amplitude
        d_half = np.log(a_half[:-1] / a_half[1:])  # per half cycle
        a_mid = np.sqrt(a_half[:-1] * a_half[1:])
        p1, p2, ci_p = _damping_law(2.0 * d_half, a_mid)
        # curve fit over the used window
        t0, t1 = used[0, 0], used[-1, 0] + 0.25 * td_peaks
        win = (t >= t0) & (t <= t1)
        fitp, cov = _fit_decay(t[win] - t0, y[win], a0=a_half[0], sigma0=lin.slope, omega0=2 * np.pi / td_peaks,
                               phase0=0.0 if used[0, 1] > used[1, 1] else np.pi)
        A, sig, wd, ph, c0, c1 = fitp
        wn = math.hypot(wd, sig)  # ω_n = √(ω_d² + σ²)
        tn = 2 * math.pi / wn
        zeta = -sig / wn  # ζ = −σ/ω_n
        ci = _ci_from_cov(fitp, cov, dof=int(win.sum()) - 6)
        ci.update(ci_p)
        return DecayResult(natural_period_s=tn, damped_period_s=2 * math.pi / wd, sigma_per_s=sig,
                           damping_ratio=zeta, log_decrement=float(delta), n_peaks=int(n_ext), p1=p1, p2=p2,
                           ci=ci, missing_frames=self.missing_frames, spikes_removed=len(self._spikes),
                           t_release_s=float(t0),
                           fit={"A": A, "sigma": sig, "omega_d": wd, "phase": ph, "c0": c0, "c1": c1, "t0": t0},
                           peaks=pd.DataFrame({"t": used[:, 0], "value": used[:, 1]}))

    def plot(self, result: DecayResult | None = None, *, title: str | None = None, degrees: bool = True):
        """Fig 26 analogue: the record, the fitted A e^{σt} cos(ω_d t + φ) and the peaks; returns the Figure."""
        from mfmlab.plotting.tank import plot_decay

        return plot_decay(self, result or self.analyse(), title=title or self.name, degrees=degrees)


# ---------------------------------------------------------------------------------------- helpers
def _noise_level(x: pd.Series) -> float:
    """Robust noise estimate: MAD of second differences / √6 (white noise σ; smooth motion cancels)."""
    d2 = np.diff(x.dropna().to_numpy(), 2)
    if len(d2) == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))


def _extrema(t: np.ndarray, y: np.ndarray, fs: float) -> np.ndarray:
    """Alternating local maxima/minima with sub-sample (parabolic) refinement; rows (t, value)."""
    dy = np.diff(y)
    idx = np.flatnonzero((dy[:-1] > 0) & (dy[1:] <= 0) | (dy[:-1] < 0) & (dy[1:] >= 0)) + 1
    out = []
    for i in idx:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        out.append((t[i] + d / fs, y1 - 0.25 * (y0 - y2) * d))
    if not out:
        return np.empty((0, 2))
    ext = np.array(out)
    # keep alternation: of consecutive same-type extrema keep the more extreme one
    keep = [0]
    for k in range(1, len(ext)):
        j = keep[-1]
        is_max_j = (idx[j] > 0) and y[idx[j]] >= y[idx[j] - 1]
        is_max_k = y[idx[k]] >= y[idx[k] - 1]
        if is_max_k == is_max_j:
            if (is_max_k and ext[k, 1] > ext[j, 1]) or (not is_max_k and ext[k, 1] < ext[j, 1]):
                keep[-1] = k
        else:
            keep.append(k)
    return ext[keep]


def _damping_law(delta_full: np.ndarray, amp: np.ndarray):
    """Fit δ(A) = 2πζ₁ + (8/3)p₂A; return ζ₁, p₂ and their 95 % intervals."""
    if len(amp) < 3:
        return float("nan"), float("nan"), {"p1": (np.nan, np.nan), "p2": (np.nan, np.nan)}
    r = stats.linregress(amp, delta_full)
    tq = stats.t.ppf(0.975, len(amp) - 2)
    p1 = r.intercept / (2 * np.pi)  # intercept = 2πζ₁
    p2 = r.slope * 3.0 / 8.0  # slope = (8/3) p₂
    return (float(p1), float(p2),
            {"p1": (p1 - tq * r.intercept_stderr / (2 * np.pi), p1 + tq * r.intercept_stderr / (2 * np.pi)),
             "p2": (p2 - tq * r.stderr * 3 / 8, p2 + tq * r.stderr * 3 / 8)})


def _decay_model(t, A, sigma, omega, phase, c0, c1):
    return A * np.exp(sigma * t) * np.cos(omega * t + phase) + c0 + c1 * t  # A e^{σt} cos(ω_d t + φ) + c0 + c1 t


def _fit_decay(t, y, *, a0, sigma0, omega0, phase0):
    p0 = [a0, sigma0, omega0, phase0, float(np.mean(y[-max(len(y) // 5, 1):])), 0.0]
    try:
        p, cov = optimize.curve_fit(_decay_model, t, y, p0=p0, maxfev=20000)
    except RuntimeError as exc:
        raise DecayError(f"the decay curve fit did not converge: {exc}") from exc
    if p[0] < 0:  # same curve, positive amplitude
        p[0], p[3] = -p[0], p[3] + np.pi
    p[3] = (p[3] + np.pi) % (2 * np.pi) - np.pi
    return p, cov


def _ci_from_cov(p, cov, dof):
    A, sig, wd = p[0], p[1], p[2]
    tq = stats.t.ppf(0.975, max(dof, 1))
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    wn = math.hypot(wd, sig)
    # delta method for T_n = 2π/√(ω² + σ²) and ζ = −σ/√(ω² + σ²)
    J_tn = np.array([-2 * np.pi * sig / wn**3, -2 * np.pi * wd / wn**3])
    J_z = np.array([-wd**2 / wn**3, sig * wd / wn**3])
    C = cov[1:3, 1:3]
    se_tn = float(np.sqrt(J_tn @ C @ J_tn))
    se_z = float(np.sqrt(J_z @ C @ J_z))
    tn, z = 2 * np.pi / wn, -sig / wn
    return {"natural_period_s": (tn - tq * se_tn, tn + tq * se_tn),
            "damping_ratio": (z - tq * se_z, z + tq * se_z),
            "sigma_per_s": (sig - tq * se[1], sig + tq * se[1])}


def interpret_table3(*, scale: float | None = None) -> pd.DataFrame:
    """Tables 3–4 recomputed: frequency ↔ period, σ → ζ, and the full-scale periods (eq 87).

    Reads ``table03`` and ``table04`` (:func:`mfmlab.io.tables.load`). For each test: the printed
    period T (read as the damped period of the fitted cosine), 1/T against the printed frequency,
    σ = the printed coefficient (1/s), ω_n = √((2π/T)² + σ²), ζ = −σ/ω_n, δ = 2πζ/√(1−ζ²),
    the alternative reading "coefficient = −δ per cycle" (ζ_alt), and T·√λ against Table 4.

    Parameters
    ----------
    scale : float, optional
        λ (default :data:`mfmlab.hydro.scaling.LAMBDA` = 27, eq 83).
    """
    from mfmlab.hydro.scaling import LAMBDA
    from mfmlab.io.tables import load

    lam = LAMBDA if scale is None else scale
    t3, t4 = load("table03"), load("table04")
    df = t3.merge(t4.rename(columns={"natural_period_s": "table4_full_period_s"}), on="test_no")
    wd = 2 * np.pi / df["natural_period_s"]
    sig = df["damping_coefficient"]
    wn = np.hypot(wd, sig)
    out = pd.DataFrame({
        "test_no": df["test_no"],
        "period_s": df["natural_period_s"],
        "frequency_printed_hz": df["natural_frequency_hz"],
        "frequency_recomputed_hz": 1.0 / df["natural_period_s"],  # f = 1/T
        "sigma_per_s": sig,
        "damping_ratio": -sig / wn,  # ζ = −σ/ω_n
        "natural_period_undamped_s": 2 * np.pi / wn,
        "log_decrement": [log_decrement_from_zeta(z) for z in (-sig / wn)],
        "damping_ratio_if_coefficient_is_delta": [zeta_from_log_decrement(-s) for s in sig],
        "full_period_recomputed_s": df["natural_period_s"] * np.sqrt(lam),  # T_F = T_M √λ, eq 87
        "full_period_table4_s": df["table4_full_period_s"],
    })
    return out.set_index("test_no")
