"""A synthetic wave-tank campaign: QTM 6DOF TSV files with known truth, for the course and the tests.

**Everything written here is synthetic** (file names start with ``synthetic_``, sidecars say
``"synthetic": true``). In beam seas (DIR1) the "true" barge is a linear roll oscillator
(:class:`RollModel`) with the natural period and damping of Table 3, test 16 (T_d = 0.845 s,
σ = −0.724 1/s → ζ = 0.097, model scale) excited by the wave slope; heave follows the wave, pitch
and yaw carry small motions, and the mooring adds a slow drift. In head seas (DIR3) the pitch is a
linear oscillator too (:class:`PitchModel`), tuned so that its RAO peaks at Table 5's printed test
values (4.5 s, 2.6 deg/m full scale); roll carries a small motion. Measurement effects added on
top: white noise, slow drift of the zero, isolated spikes (on the run's main motion: roll in DIR1,
pitch in DIR3), and runs of lost frames (written as QTM writes them).

Each run is ``<name>.tsv`` (QTM 6D export, body ``barge``), ``<name>_wave.tsv`` for wave runs (the
wave probe: columns ``t`` in s and ``eta_m`` in m, tab separated) and ``<name>.json`` (the
sidecar: generator, version, seed, kind, heading, loading condition, wave parameters, all true
values, noise levels, the frames removed and the spikes added). Beam-sea (DIR1) runs are written
to the output folder itself, head-sea (DIR3) runs to its sub-folder ``dir3/`` (so that a folder
holds one heading, as ``mfmlab rao DIR`` expects).

The package: :mod:`mfmlab.synthetic.models` (the true oscillators), :mod:`mfmlab.synthetic.runs` (one
run each); this module writes the campaign. Regenerate the committed campaign with::

    python -m mfmlab.synthetic data/synthetic --seed 2017
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from mfmlab.hydro.scaling import LAMBDA
from mfmlab.io.qtm import write_qtm
from mfmlab.synthetic.models import TABLE5_PEAK_PERIOD_S, PitchModel, RollModel, WaveSlopeOscillator
from mfmlab.synthetic.runs import FS, HEADING_DEG, NOISE, decay_run, irregular_run, regular_run

__all__ = ["WaveSlopeOscillator", "RollModel", "PitchModel", "write_campaign", "decay_run", "regular_run",
           "irregular_run", "GENERATOR", "VERSION", "DEFAULT_SEED", "CAMPAIGN", "HEADING_DEG", "NOISE", "FS"]

GENERATOR = "mfmlab.synthetic"
VERSION = "1.0"
DEFAULT_SEED = 2017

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
    # head seas (DIR3), pitch: the middle period is Table 5's 4.5 s full scale (4.5/√27 = √3/2 s)
    *[("regular", {"period_s": T, "wave_height_m": 0.02, "duration_s": 12.0, "direction": "DIR3"})
      for T in (0.70, 0.78, TABLE5_PEAK_PERIOD_S, 0.96, 1.10)],
]


def _to_full(df: pd.DataFrame, lam: float) -> pd.DataFrame:
    out = df.copy()
    out.index = pd.Index(np.asarray(df.index) * math.sqrt(lam), name="t")  # T_F = T_M √λ (eq 87)
    for c in ("x", "y", "z", "residual", "eta_m"):
        if c in out.columns:
            out[c] = out[c] * lam  # lengths × λ (eq 83)
    return out


def write_campaign(out_dir: str | Path, *, seed: int = DEFAULT_SEED, scale: str = "model",
                   model: RollModel = RollModel(), pitch_model: PitchModel = PitchModel(),
                   runs: list[tuple[str, dict]] | None = None) -> pd.DataFrame:
    """Write the synthetic campaign (QTM TSV + wave probe + JSON sidecar per run) to ``out_dir``.

    Beam-sea (DIR1) runs go to ``out_dir``, head-sea (DIR3) regular runs to ``out_dir/dir3/``.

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
        The true roll system (beam seas).
    pitch_model : PitchModel
        The true pitch system (head seas).
    runs : list, optional
        (kind, parameters) per run; default :data:`CAMPAIGN`. A regular run's parameters may hold
        ``"direction": "DIR3"`` (head seas); every other run is DIR1.

    Returns
    -------
    pandas.DataFrame
        One row per run: file, wave_file, sidecar (paths relative to ``out_dir``), kind, heading_deg,
        direction, lc, seed, the wave parameters (period_s, wave_height_m; hs_m, tp_s,
        return_period_yr) and the main true values (natural_period_s, damping_ratio,
        roll_rao_deg_per_m, pitch_rao_deg_per_m, roll_sig_deg), n_removed_frames.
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
        direction = par.get("direction", "DIR1") if kind == "regular" else "DIR1"
        folder = out if direction == "DIR1" else out / direction.lower()
        folder.mkdir(exist_ok=True)
        if kind == "decay":
            df, side = decay_run(seed=s, model=model, **par)
            name = f"synthetic_decay_{counters[kind]:02d}"
        elif kind == "regular":
            df, wave, side = regular_run(seed=s, model=model, pitch_model=pitch_model, **par)
            tag = "" if direction == "DIR1" else f"{direction}_"
            name = f"synthetic_regular_{tag}T{int(round(par['period_s'] * 1000)):04d}ms"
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
        path = write_qtm(folder / f"{name}.tsv", df, frequency=fs, body_names=["barge"],
                         time_stamp=f"2017-04-20, {9 + i // 6:02d}:{(i * 10) % 60:02d}:00\t{1000.0 + 100 * i:.3f}",
                         extra_header={"DESCRIPTION_SYNTHETIC": f"{GENERATOR} {VERSION} seed {s}"})
        wave_path = None
        if wave is not None:
            wave_path = folder / f"{name}_wave.tsv"
            wave.to_csv(wave_path, sep="\t", float_format="%.6f", lineterminator="\n")
        side = {"synthetic": True, "generator": GENERATOR, "version": VERSION, "seed": s, "campaign_seed": seed,
                "scale": scale, "lambda": lam, "frequency_hz": fs, "heading_deg": HEADING_DEG[direction],
                "direction": direction,
                "loading_condition": "LC0", "body": "barge", "file": path.name,
                "wave_file": wave_path.name if wave_path else None,
                "true_model": dataclasses.asdict(model), "noise": NOISE,
                "regenerate": f"python -m mfmlab.synthetic <dir> --seed {seed}" + (" --scale full" if scale == "full" else ""),
                **side}
        side = _rounded(side)
        (folder / f"{name}.json").write_text(json.dumps(side, indent=1, sort_keys=True) + "\n")
        w = side.get("wave") or {}
        tr = side["truth"]
        rel = "" if folder == out else f"{folder.name}/"
        rows.append({"file": rel + path.name, "wave_file": rel + wave_path.name if wave_path else None,
                     "sidecar": f"{rel}{name}.json", "kind": kind,
                     "heading_deg": HEADING_DEG[direction], "direction": direction, "lc": "LC0", "seed": s,
                     "period_s": w.get("period_s"), "wave_height_m": w.get("wave_height_m"),
                     "hs_m": w.get("hs_m"), "tp_s": w.get("tp_s"), "return_period_yr": w.get("return_period_yr"),
                     "natural_period_s": tr.get("natural_period_s"), "damping_ratio": tr.get("damping_ratio"),
                     "roll_rao_deg_per_m": tr.get("roll_rao_deg_per_m"),
                     "pitch_rao_deg_per_m": tr.get("pitch_rao_deg_per_m"), "roll_sig_deg": tr.get("roll_sig_deg"),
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
    for k in ("natural_period_s", "damped_period_s", "t_release_s", "ramp_s", "tp_s", "pitch_natural_period_s",
              "pitch_rao_peak_period_s"):
        if k in side["truth"]:
            side["truth"][k] *= r
    if "sigma_per_s" in side["truth"]:
        side["truth"]["sigma_per_s"] /= r
    for k in ("roll_rate_sig_deg_s",):
        if k in side["truth"]:
            side["truth"][k] /= r
    if "roll_acc_sig_deg_s2" in side["truth"]:
        side["truth"]["roll_acc_sig_deg_s2"] /= lam
    for k in ("roll_rao_deg_per_m", "pitch_rao_deg_per_m", "pitch_rao_peak_deg_per_m"):
        if k in side["truth"]:
            side["truth"][k] /= lam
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


