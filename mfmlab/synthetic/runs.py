"""Single synthetic runs (model scale, 100 Hz): decay, regular (beam or head seas) and irregular.

Each function returns the 6DOF frame (SI, NaN rows = lost frames), the wave probe where there are
waves, and the sidecar fields (kind, wave, truth, spike and removed frame numbers, 1-based as QTM
counts frames). :func:`mfmlab.synthetic.write_campaign` writes them to disk. All synthetic.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from mfmlab.hydro.waves import jonswap, synthesize
from mfmlab.synthetic.models import PitchModel, RollModel

__all__ = ["FS", "NOISE", "HEADING_DEG", "decay_run", "regular_run", "irregular_run"]

FS = 100.0  # Hz, QTM capture frequency of the campaign (model scale)
HEADING_DEG = {"DIR1": 90, "DIR3": 0}  # deg, wave direction from the bow (docs/conventions.md)
NOISE = {"roll_deg": 0.05, "pitch_deg": 0.03, "yaw_deg": 0.03, "position_mm": 0.2, "wave_probe_mm": 0.3}


def _noise_and_defects(rng, t, roll, *, n_spikes, n_gaps, spike_deg=3.0, drift_deg=0.3, noise_deg=NOISE["roll_deg"]):
    n = len(t)
    roll = roll + np.radians(drift_deg) * (t / t[-1])  # slow drift of the zero (linear)
    roll = roll + rng.normal(0.0, np.radians(noise_deg), n)
    spikes = np.sort(rng.choice(np.arange(50, n - 50, 7), size=n_spikes, replace=False))  # isolated, ≥ 7 frames apart
    roll[spikes] += np.radians(spike_deg) * rng.choice([-1.0, 1.0], n_spikes)
    lost = []
    starts = np.sort(rng.choice(np.arange(100, n - 100), size=n_gaps, replace=False))
    for s in starts:
        lost.extend(range(int(s), int(s) + int(rng.integers(2, 12))))
    lost = sorted(set(lost) - set(spikes.tolist()))
    return roll, spikes, np.array(lost, dtype=int)


def _frame(rng, t, roll, heave, pitch, lost) -> pd.DataFrame:
    n = len(t)
    pos = NOISE["position_mm"] * 1e-3
    df = pd.DataFrame({
        "x": 0.005 * np.sin(2 * np.pi * t / 40.0) + rng.normal(0, pos, n),  # slow mooring surge, m
        "y": 0.003 * (t / t[-1]) + rng.normal(0, pos, n),  # slow sway drift, m
        "z": heave + rng.normal(0, pos, n),
        "roll": roll,
        "pitch": pitch + rng.normal(0, np.radians(NOISE["pitch_deg"]), n),
        "yaw": np.radians(0.5) * np.sin(2 * np.pi * t / 30.0) + rng.normal(0, np.radians(NOISE["yaw_deg"]), n),
        "residual": 0.6e-3 + 0.1e-3 * rng.random(n),
    }, index=pd.Index(t, name="t"))
    df.iloc[lost] = np.nan
    return df


def decay_run(*, seed: int, phi0_deg: float, duration_s: float, model: RollModel = RollModel(),
              t_release_s: float = 1.0,  # s
              ) -> tuple[pd.DataFrame, dict]:
    """A roll decay run (model scale): held at φ0 for ``t_release_s``, then released from rest.

    Parameters
    ----------
    seed : int
        Seed of the noise, spikes and lost frames.
    phi0_deg : float, deg
        Initial heel angle.
    duration_s : float, s
        Record length at 100 Hz.
    model : RollModel
        The true roll system.
    t_release_s : float, s
        Time of release.

    Returns
    -------
    (pandas.DataFrame, dict)
        The 6DOF frame (SI, NaN rows = lost frames) and the sidecar fields (kind, truth, spike and
        removed frame numbers, 1-based as QTM counts frames).
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * FS))) / FS
    tau = np.clip(t - t_release_s, 0, None)
    roll = np.where(t < t_release_s, np.radians(phi0_deg), model.decay(tau, phi0=np.radians(phi0_deg)))
    roll, spikes, lost = _noise_and_defects(rng, t, roll, n_spikes=4, n_gaps=3)
    df = _frame(rng, t, roll, heave=np.zeros_like(t), pitch=np.zeros_like(t), lost=lost)
    truth = {"natural_period_s": model.tn, "damped_period_s": model.damped_period, "damping_ratio": model.zeta,
             "sigma_per_s": -model.zeta * model.omega_n, "phi0_deg": phi0_deg, "t_release_s": t_release_s}
    return df, {"kind": "decay", "truth": truth, "spike_frames": (spikes + 1).tolist(),
                "removed_frames": (lost + 1).tolist()}


def regular_run(*, seed: int, period_s: float, wave_height_m: float, duration_s: float,
                model: RollModel = RollModel(), ramp_s: float = 2.0,  # s
                direction: str = "DIR1", pitch_model: PitchModel = PitchModel(),
                ) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """A regular-wave run (model scale): motions, wave probe and sidecar.

    Parameters
    ----------
    seed : int
    period_s : float, s
        Wave period T.
    wave_height_m : float, m
        Wave height H = 2a.
    duration_s : float, s
    model : RollModel
        The true roll (beam seas).
    ramp_s : float, s
        Length of the cosine ramp-up of the wave maker.
    direction : {"DIR1", "DIR3"}
        Beam seas (roll responds, :class:`RollModel`) or head seas (pitch responds, ``pitch_model``).
    pitch_model : PitchModel
        The true pitch (head seas).
    """
    if direction not in ("DIR1", "DIR3"):
        raise ValueError(f"regular_run: direction must be 'DIR1' (beam) or 'DIR3' (head seas), got {direction!r}")
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * FS))) / FS
    a = wave_height_m / 2.0
    f = 1.0 / period_s
    ramp = np.where(t < ramp_s, 0.5 * (1 - np.cos(np.pi * t / ramp_s)), 1.0)
    eta = ramp * a * np.cos(2 * np.pi * f * t)  # η = a cos ωt at the probe
    if direction == "DIR3":
        return _head_sea_run(rng, t, eta, ramp, a=a, f=f, period_s=period_s, wave_height_m=wave_height_m,
                             ramp_s=ramp_s, model=pitch_model)
    H = complex(model.rao(f))
    roll = ramp * abs(H) * a * np.cos(2 * np.pi * f * t + np.angle(H))  # Re{H a e^{iωt}}
    heave = ramp * 0.9 * a * np.cos(2 * np.pi * f * t - 0.2)
    pitch = ramp * 0.1 * abs(H) * a * np.cos(2 * np.pi * f * t + 1.0)
    roll, spikes, lost = _noise_and_defects(rng, t, roll, n_spikes=3, n_gaps=2, spike_deg=2.0, drift_deg=0.2)
    df = _frame(rng, t, roll, heave, pitch, lost)
    wave = pd.DataFrame({"eta_m": eta + rng.normal(0, NOISE["wave_probe_mm"] * 1e-3, len(t))},
                        index=pd.Index(t, name="t"))
    truth = {"roll_rao_deg_per_m": math.degrees(abs(H)), "roll_phase_deg": math.degrees(np.angle(H)),
             "roll_amplitude_deg": math.degrees(abs(H) * a), "ramp_s": ramp_s}
    return df, wave, {"kind": "regular", "wave": {"period_s": period_s, "wave_height_m": wave_height_m,
                                                  "amplitude_m": a, "phase_ref": "eta = a cos(2 pi t / T) at the probe"},
                      "truth": truth, "spike_frames": (spikes + 1).tolist(), "removed_frames": (lost + 1).tolist()}


def _head_sea_run(rng: np.random.Generator, t: np.ndarray, eta: np.ndarray, ramp: np.ndarray, *, a: float,
                  f: float, period_s: float, wave_height_m: float, ramp_s: float, model: PitchModel,
                  ) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """DIR3 part of :func:`regular_run`: pitch = Re{H_θ a e^{iωt}}, defects on the pitch channel.

    ``t`` (s), ``eta`` (m) and ``ramp`` (-) are the run's clock, probe elevation and wave-maker ramp;
    ``a`` (m) the wave amplitude, ``f`` (Hz) its frequency; the rest as :func:`regular_run`.
    """
    w = 2 * np.pi * f
    H = complex(model.rao(f))
    pitch = ramp * abs(H) * a * np.cos(w * t + np.angle(H))  # Re{H a e^{iωt}}
    heave = ramp * 0.9 * a * np.cos(w * t - 0.2)
    roll = ramp * 0.05 * abs(H) * a * np.cos(w * t + 0.5) + rng.normal(0, np.radians(NOISE["roll_deg"]), len(t))
    pitch, spikes, lost = _noise_and_defects(rng, t, pitch, n_spikes=3, n_gaps=2, spike_deg=2.0, drift_deg=0.2,
                                             noise_deg=0.0)  # _frame adds the pitch noise
    df = _frame(rng, t, roll, heave, pitch, lost)
    wave = pd.DataFrame({"eta_m": eta + rng.normal(0, NOISE["wave_probe_mm"] * 1e-3, len(t))},
                        index=pd.Index(t, name="t"))
    truth = {"pitch_rao_deg_per_m": math.degrees(abs(H)), "pitch_phase_deg": math.degrees(np.angle(H)),
             "pitch_amplitude_deg": math.degrees(abs(H) * a), "ramp_s": ramp_s,
             "pitch_natural_period_s": model.tn, "pitch_damping_ratio": model.zeta,
             "pitch_rao_peak_period_s": model.peak_period, "pitch_rao_peak_deg_per_m": math.degrees(model.peak_rao)}
    return df, wave, {"kind": "regular", "wave": {"period_s": period_s, "wave_height_m": wave_height_m,
                                                  "amplitude_m": a, "phase_ref": "eta = a cos(2 pi t / T) at the probe"},
                      "truth": truth, "defects_on": "pitch", "true_pitch_model": dataclasses.asdict(model),
                      "spike_frames": (spikes + 1).tolist(), "removed_frames": (lost + 1).tolist()}


def irregular_run(*, seed: int, hs_m: float, tp_s: float, duration_s: float, model: RollModel = RollModel(),
                  gamma: float = 3.3,  # -, JONSWAP peak enhancement
                  return_period_yr: int | None = None,  # years, recorded only
                  f_max_hz: float = 4.0,  # Hz, highest component
                  ) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """An irregular (JONSWAP) run in beam seas; the record is one repeat period (Δf = 1/duration).

    Parameters
    ----------
    seed : int
        Seed of the random phases (and of the noise and defects).
    hs_m : float, m
        Significant wave height.
    tp_s : float, s
        Peak period.
    duration_s : float, s
        Record length = repeat period of the synthesis.
    model : RollModel
    gamma : float
    return_period_yr : int, years, optional
    f_max_hz : float, Hz
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * FS))) / FS
    df_ = 1.0 / duration_s
    f = np.arange(1, int(f_max_hz / df_) + 1) * df_
    s = jonswap(f, hs=hs_m, tp=tp_s, gamma=gamma)
    eta = synthesize(t, f, s, seed=seed)  # deterministic amplitudes, random phases
    phase = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, len(f))  # the same phases as synthesize
    amp = np.sqrt(2.0 * s * np.gradient(f))
    H = model.rao(f)
    w = 2 * np.pi * f
    arg = np.outer(t, w) + phase + np.angle(H)
    roll = (np.abs(H) * amp * np.cos(arg)).sum(axis=1)
    heave = (0.9 * amp * np.cos(np.outer(t, w) + phase - 0.2)).sum(axis=1)
    pitch = 0.1 * (np.abs(H) * amp * np.cos(arg + 1.0)).sum(axis=1)
    clean_roll = roll.copy()
    roll, spikes, lost = _noise_and_defects(rng, t, roll, n_spikes=5, n_gaps=4, spike_deg=3.0, drift_deg=0.2)
    dfm = _frame(rng, t, roll, heave, pitch, lost)
    wave = pd.DataFrame({"eta_m": eta + rng.normal(0, NOISE["wave_probe_mm"] * 1e-3, len(t))},
                        index=pd.Index(t, name="t"))
    m0_r = float(np.sum((np.abs(H) * amp) ** 2) / 2)  # m0 of the roll record (rad²)
    m2_r = float(np.sum((w * np.abs(H) * amp) ** 2) / 2)
    m4_r = float(np.sum((w**2 * np.abs(H) * amp) ** 2) / 2)
    truth = {"hs_m": 4 * math.sqrt(float(np.sum(amp**2) / 2)), "tp_s": tp_s, "gamma": gamma,
             "roll_sig_deg": math.degrees(4 * math.sqrt(m0_r)),  # 4√m0, eq 88
             "roll_rate_sig_deg_s": math.degrees(4 * math.sqrt(m2_r)),
             "roll_acc_sig_deg_s2": math.degrees(4 * math.sqrt(m4_r)),
             "roll_std_clean_deg": math.degrees(float(np.std(clean_roll)))}
    side = {"kind": "irregular", "wave": {"spectrum": "JONSWAP", "hs_m": hs_m, "tp_s": tp_s, "gamma": gamma,
                                          "return_period_yr": return_period_yr, "df_hz": df_, "f_max_hz": f_max_hz,
                                          "synthesis": "deterministic amplitudes sqrt(2 S df), random phases"},
            "truth": truth, "spike_frames": (spikes + 1).tolist(), "removed_frames": (lost + 1).tolist()}
    return dfm, wave, side
