"""A synthetic wave-tank campaign: QTM 6DOF TSV files with known truth, for the course and the tests.

**Everything written here is synthetic** (file names start with ``synthetic_``, sidecars say
``"synthetic": true``). The "true" barge is a linear roll oscillator (:class:`RollModel`) with the
natural period and damping of Table 3, test 16 (T_d = 0.845 s, σ = −0.724 1/s → ζ = 0.097, model
scale) excited by the wave slope; heave follows the wave, pitch and yaw carry small motions, and the
mooring adds a slow drift. Measurement effects added on top: white noise, slow drift of the roll
zero, isolated spikes, and runs of lost frames (written as QTM writes them).

Each run is ``<name>.tsv`` (QTM 6D export, body ``barge``), ``<name>_wave.tsv`` for wave runs (the
wave probe: columns ``t`` in s and ``eta_m`` in m, tab separated) and ``<name>.json`` (the
sidecar: generator, version, seed, kind, heading, loading condition, wave parameters, all true
values, noise levels, the frames removed and the spikes added).

Regenerate the committed campaign with::

    python -m mfmlab.synthetic data/synthetic --seed 2017
"""
from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from mfmlab.hydro.scaling import G, LAMBDA
from mfmlab.hydro.waves import jonswap, synthesize
from mfmlab.io.qtm import write_qtm

__all__ = ["RollModel", "write_campaign", "decay_run", "regular_run", "irregular_run", "GENERATOR",
           "VERSION", "DEFAULT_SEED", "CAMPAIGN"]

GENERATOR = "mfmlab.synthetic"
VERSION = "1.0"
DEFAULT_SEED = 2017
FS = 100.0  # Hz, QTM capture frequency of the campaign (model scale)


@dataclasses.dataclass(frozen=True, kw_only=True)
class RollModel:
    """The synthetic barge's linear roll: φ̈ + 2ζω_n φ̇ + ω_n² φ = ω_n² κ (ω²/g) η (model scale).

    Parameters
    ----------
    tn : float, s
        Undamped natural period T_n = 2π/ω_n.
    zeta : float
        Damping ratio ζ.
    kappa : float
        Effective wave-slope coefficient κ (roll excitation per unit wave slope kη, k = ω²/g).
    """

    tn: float = 2 * math.pi / math.hypot(2 * math.pi / 0.845, 0.724)  # s, from Table 3 test 16
    zeta: float = 0.724 / math.hypot(2 * math.pi / 0.845, 0.724)  # -, σ = −0.724 1/s (Table 3 test 16)
    kappa: float = 0.23  # -, gives ≈ 14 deg/m peak RAO at full scale (Table 6 "Test")

    @property
    def omega_n(self) -> float:
        """ω_n in rad/s."""
        return 2 * math.pi / self.tn

    @property
    def damped_period(self) -> float:
        """T_d = T_n / √(1 − ζ²) in s."""
        return self.tn / math.sqrt(1 - self.zeta**2)

    def rao(self, f) -> np.ndarray:
        """Complex roll RAO in rad/m at frequency f (Hz), time convention e^{+iωt} (phase re wave)."""
        w = 2 * np.pi * np.asarray(f, dtype=float)
        wn = self.omega_n
        return self.kappa * (w**2 / G) * wn**2 / (wn**2 - w**2 + 2j * self.zeta * wn * w)  # κk ω_n²/(ω_n²−ω²+2iζω_nω)

    def decay(self, t, *, phi0: float) -> np.ndarray:
        """Free decay from rest at φ(0) = φ0 (rad): exact solution of the linear oscillator."""
        t = np.asarray(t, dtype=float)
        wn, z = self.omega_n, self.zeta
        wd = wn * math.sqrt(1 - z**2)
        return phi0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t))


#: The committed campaign: (kind, parameters). Periods and heights at model scale.
CAMPAIGN: list[tuple[str, dict]] = [
    ("decay", {"phi0_deg": 8.0, "duration_s": 10.0}),
    ("decay", {"phi0_deg": 10.0, "duration_s": 10.0}),
    ("decay", {"phi0_deg": 12.0, "duration_s": 10.0}),
    *[("regular", {"period_s": T, "wave_height_m": 0.02, "duration_s": 12.0})
      for T in (0.70, 0.80, 0.85, 0.90, 1.00, 1.20)],
    ("irregular", {"hs_m": 0.089, "tp_s": 0.962, "return_period_yr": 10, "duration_s": 40.0}),
    ("irregular", {"hs_m": 0.093, "tp_s": 0.981, "return_period_yr": 50, "duration_s": 40.0}),
    ("irregular", {"hs_m": 0.089, "tp_s": 0.962, "return_period_yr": 10, "duration_s": 40.0}),
]

NOISE = {"roll_deg": 0.05, "pitch_deg": 0.03, "yaw_deg": 0.03, "position_mm": 0.2, "wave_probe_mm": 0.3}


def _noise_and_defects(rng, t, roll, *, n_spikes, n_gaps, spike_deg=3.0, drift_deg=0.3):
    n = len(t)
    roll = roll + np.radians(drift_deg) * (t / t[-1])  # slow drift of the roll zero (linear)
    roll = roll + rng.normal(0.0, np.radians(NOISE["roll_deg"]), n)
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
                ) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """A regular-wave run in beam seas (model scale): motions, wave probe and sidecar.

    Parameters
    ----------
    seed : int
    period_s : float, s
        Wave period T.
    wave_height_m : float, m
        Wave height H = 2a.
    duration_s : float, s
    model : RollModel
    ramp_s : float, s
        Length of the cosine ramp-up of the wave maker.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * FS))) / FS
    a = wave_height_m / 2.0
    f = 1.0 / period_s
    ramp = np.where(t < ramp_s, 0.5 * (1 - np.cos(np.pi * t / ramp_s)), 1.0)
    eta = ramp * a * np.cos(2 * np.pi * f * t)  # η = a cos ωt at the probe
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


def _to_full(df: pd.DataFrame, lam: float) -> pd.DataFrame:
    out = df.copy()
    out.index = pd.Index(np.asarray(df.index) * math.sqrt(lam), name="t")  # T_F = T_M √λ (eq 87)
    for c in ("x", "y", "z", "residual", "eta_m"):
        if c in out.columns:
            out[c] = out[c] * lam  # lengths × λ (eq 83)
    return out


def write_campaign(out_dir: str | Path, *, seed: int = DEFAULT_SEED, scale: str = "model",
                   model: RollModel = RollModel(), runs: list[tuple[str, dict]] | None = None) -> pd.DataFrame:
    """Write the synthetic campaign (QTM TSV + wave probe + JSON sidecar per run) to ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Folder to write (created if needed).
    seed : int
        Master seed; run i uses seed + i.
    scale : {"model", "full"}
        "model" (as a tank records, 100 Hz) or "full" (Froude-scaled with λ = 27: times × √λ,
        lengths × λ, angles unchanged; the capture frequency becomes 100/√λ Hz).
    model : RollModel
        The true roll system.
    runs : list, optional
        (kind, parameters) per run; default :data:`CAMPAIGN`.

    Returns
    -------
    pandas.DataFrame
        One row per run: file, wave_file, sidecar, kind, heading_deg, direction, lc, seed, the wave
        parameters (period_s, wave_height_m; hs_m, tp_s, return_period_yr) and the main true values
        (natural_period_s, damping_ratio, roll_rao_deg_per_m, roll_sig_deg), n_removed_frames.
    """
    if scale not in ("model", "full"):
        raise ValueError(f"write_campaign: scale must be 'model' or 'full', got {scale!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lam = LAMBDA
    rows = []
    counters: dict[str, int] = {}
    for i, (kind, par) in enumerate(runs or CAMPAIGN):
        s = seed + i
        counters[kind] = counters.get(kind, 0) + 1
        wave = None
        if kind == "decay":
            df, side = decay_run(seed=s, model=model, **par)
            name = f"synthetic_decay_{counters[kind]:02d}"
        elif kind == "regular":
            df, wave, side = regular_run(seed=s, model=model, **par)
            name = f"synthetic_regular_T{int(round(par['period_s'] * 1000)):04d}ms"
        elif kind == "irregular":
            df, wave, side = irregular_run(seed=s, model=model, **par)
            name = f"synthetic_irregular_{counters[kind]:02d}_rp{par.get('return_period_yr', 0)}"
        else:
            raise ValueError(f"write_campaign: unknown run kind {kind!r} (decay, regular, irregular)")
        fs = FS
        if scale == "full":
            df = _to_full(df, lam)
            wave = _to_full(wave, lam) if wave is not None else None
            fs = FS / math.sqrt(lam)
            side = _side_to_full(side, lam)
        path = write_qtm(out / f"{name}.tsv", df, frequency=fs, body_names=["barge"],
                         time_stamp=f"2017-04-20, {9 + i // 6:02d}:{(i * 10) % 60:02d}:00\t{1000.0 + 100 * i:.3f}",
                         extra_header={"DESCRIPTION_SYNTHETIC": f"{GENERATOR} {VERSION} seed {s}"})
        wave_path = None
        if wave is not None:
            wave_path = out / f"{name}_wave.tsv"
            wave.to_csv(wave_path, sep="\t", float_format="%.6f", lineterminator="\n")
        side = {"synthetic": True, "generator": GENERATOR, "version": VERSION, "seed": s, "campaign_seed": seed,
                "scale": scale, "lambda": lam, "frequency_hz": fs, "heading_deg": 90, "direction": "DIR1",
                "loading_condition": "LC0", "body": "barge", "file": path.name,
                "wave_file": wave_path.name if wave_path else None,
                "true_model": dataclasses.asdict(model), "noise": NOISE,
                "regenerate": f"python -m mfmlab.synthetic <dir> --seed {seed}" + (" --scale full" if scale == "full" else ""),
                **side}
        side = _rounded(side)
        (out / f"{name}.json").write_text(json.dumps(side, indent=1, sort_keys=True) + "\n")
        w = side.get("wave") or {}
        tr = side["truth"]
        rows.append({"file": path.name, "wave_file": side["wave_file"], "sidecar": f"{name}.json", "kind": kind,
                     "heading_deg": 90, "direction": "DIR1", "lc": "LC0", "seed": s,
                     "period_s": w.get("period_s"), "wave_height_m": w.get("wave_height_m"),
                     "hs_m": w.get("hs_m"), "tp_s": w.get("tp_s"), "return_period_yr": w.get("return_period_yr"),
                     "natural_period_s": tr.get("natural_period_s"), "damping_ratio": tr.get("damping_ratio"),
                     "roll_rao_deg_per_m": tr.get("roll_rao_deg_per_m"), "roll_sig_deg": tr.get("roll_sig_deg"),
                     "n_removed_frames": len(side["removed_frames"])})
    table = pd.DataFrame(rows)
    return table


def _rounded(obj):
    """Floats to 12 significant digits, so that a last-bit difference of a maths library (e.g. SIMD
    cos on another CPU) cannot change the committed sidecars."""
    if isinstance(obj, float):
        return float(f"{obj:.12g}")
    if isinstance(obj, dict):
        return {k: _rounded(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_rounded(v) for v in obj]
    return obj


def _side_to_full(side: dict, lam: float) -> dict:
    side = json.loads(json.dumps(side))
    r = math.sqrt(lam)
    for k in ("natural_period_s", "damped_period_s", "t_release_s", "ramp_s", "tp_s"):
        if k in side["truth"]:
            side["truth"][k] *= r
    if "sigma_per_s" in side["truth"]:
        side["truth"]["sigma_per_s"] /= r
    for k in ("roll_rate_sig_deg_s",):
        if k in side["truth"]:
            side["truth"][k] /= r
    if "roll_acc_sig_deg_s2" in side["truth"]:
        side["truth"]["roll_acc_sig_deg_s2"] /= lam
    if "roll_rao_deg_per_m" in side["truth"]:
        side["truth"]["roll_rao_deg_per_m"] /= lam
    if "hs_m" in side["truth"]:
        side["truth"]["hs_m"] *= lam
    w = side.get("wave") or {}
    for k in ("period_s", "tp_s"):
        if k in w:
            w[k] *= r
    for k in ("wave_height_m", "amplitude_m", "hs_m"):
        if k in w:
            w[k] *= lam
    if "df_hz" in w:
        w["df_hz"] /= r
        w["f_max_hz"] /= r
    return side


def main(argv: list[str] | None = None) -> int:
    """``python -m mfmlab.synthetic OUT_DIR [--seed N] [--scale model|full]``: write the campaign."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m mfmlab.synthetic", description=main.__doc__)
    p.add_argument("out_dir")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--scale", choices=["model", "full"], default="model")
    a = p.parse_args(argv)
    table = write_campaign(a.out_dir, seed=a.seed, scale=a.scale)
    table.to_csv(Path(a.out_dir) / "campaign.csv", index=False, float_format="%.6g", lineterminator="\n")
    print(f"wrote {len(table)} synthetic runs to {a.out_dir}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
