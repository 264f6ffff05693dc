"""The synthetic campaign (mfmlab.synthetic, data/synthetic/): reproducible, and the pipeline recovers its truth."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mfmlab.hydro.decay import DecayTest
from mfmlab.hydro.rao import peak, rao_from_directory, rao_to_full
from mfmlab.hydro.waves import fit_jonswap, motion_statistics, record_spectrum, significant_value
from mfmlab.io.qtm import read_qtm
from mfmlab.synthetic import DEFAULT_SEED, PitchModel, RollModel, regular_run, write_campaign

DATA = Path(__file__).resolve().parents[1] / "data" / "synthetic"


def _side(name: str) -> dict:
    return json.loads((DATA / name).read_text())


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and p.name != "README.md")


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    table = write_campaign(out, seed=DEFAULT_SEED)
    table.to_csv(out / "campaign.csv", index=False, float_format="%.6g", lineterminator="\n")
    return out, table


def test_committed_files_are_exactly_what_the_generator_writes(regenerated):
    """Regenerating with the recorded seed reproduces every committed file byte for byte."""
    out, table = regenerated
    made = _files(out)
    assert made == _files(DATA)
    for name in made:
        assert (out / name).read_bytes() == (DATA / name).read_bytes(), f"data/synthetic/{name} differs"
    assert len(table) == 17 and set(table.kind) == {"decay", "regular", "irregular"}
    assert table.direction.value_counts().to_dict() == {"DIR1": 12, "DIR3": 5}
    assert (table.loc[table.direction == "DIR3", "kind"] == "regular").all()
    assert sum(p.stat().st_size for p in DATA.rglob("*")) < 6e6  # keep the committed campaign small


def test_sidecars_record_generator_seed_and_truth():
    sides = sorted(DATA.rglob("*.json"))
    assert len(sides) == 17
    for side in sides:
        d = json.loads(side.read_text())
        assert d["synthetic"] is True and d["generator"] == "mfmlab.synthetic" and "seed" in d
        assert "synthetic" in d["file"] and d["truth"] and isinstance(d["removed_frames"], list)
        assert d["heading_deg"] == {"DIR1": 90, "DIR3": 0}[d["direction"]]
        assert (side.parent.name == "dir3") == (d["direction"] == "DIR3"), side
        rec = read_qtm(side.parent / d["file"])
        assert rec.missing_frames["barge"] == len(d["removed_frames"]), side.name
        lost = rec.frames[rec.missing_mask().to_numpy()]
        assert sorted(lost.tolist()) == d["removed_frames"], f"{side.name}: NaN frames ≠ removed_frames"


@pytest.mark.parametrize("k", [1, 2, 3])
def test_decay_runs_recover_tn_and_zeta_within_1pct(k):
    """Decay runs (noise, drift, spikes, lost frames): T_n and ζ within 1 % of the sidecar truth."""
    name = f"synthetic_decay_{k:02d}"
    tr = _side(f"{name}.json")["truth"]
    r = DecayTest.from_qtm(DATA / f"{name}.tsv").analyse()
    assert abs(r.natural_period_s / tr["natural_period_s"] - 1) < 0.01
    assert abs(r.damping_ratio / tr["damping_ratio"] - 1) < 0.01
    assert r.spikes_removed == len(_side(f"{name}.json")["spike_frames"])


def test_regular_runs_recover_rao_within_2pct():
    """RAO from the 6 regular runs (probe record): |H| within 2 %, phase within 2° of the sidecar truth."""
    df = rao_from_directory(DATA)
    assert len(df) == 6
    for _, r in df.iterrows():
        tr = _side(r["name"].replace(".tsv", ".json"))["truth"]
        assert abs(r.rao_deg_per_m / tr["roll_rao_deg_per_m"] - 1) < 0.02, r["name"]
        assert abs(r.phase_deg - tr["roll_phase_deg"]) < 2.0, r["name"]


def test_head_sea_runs_recover_pitch_rao_within_2pct():
    """DIR3 runs (data/synthetic/dir3, defects on pitch): the pitch RAO (first harmonic, eq 86) of each
    run within 2 % and its phase within 2° of the sidecar truth; full scale (eq 87) the measured peak is
    the 4.5 s run with 2.6 deg/m within 2 %, Table 5's printed test values."""
    from mfmlab.io.tables import load

    df = rao_from_directory(DATA / "dir3", channel="pitch")
    assert len(df) == 5
    for _, r in df.iterrows():
        tr = _side(f"dir3/{r['name'].replace('.tsv', '.json')}")["truth"]
        assert abs(r.rao_deg_per_m / tr["pitch_rao_deg_per_m"] - 1) < 0.02, r["name"]
        assert abs(r.phase_deg - tr["pitch_phase_deg"]) < 2.0, r["name"]
    t5 = load("table05").set_index("key")["test"]
    pk = peak(rao_to_full(df))
    assert abs(pk["period_s"] / t5["peak_period_s"] - 1) < 1e-9
    assert abs(pk["value"] / t5["pitch_rao_deg_per_m"] - 1) < 0.02


def test_pitch_model_peak_is_table5():
    """PitchModel: the closed-form peak T_p = T_n √(1 − 2ζ²), |H|max = κ(ω_n²/g)/(2ζ√(1 − ζ²)) equals a
    brute-force maximum of |rao| on a fine grid (1e-6), and full scale (× √27, ÷ 27) is Table 5's test
    row, 4.5 s and 2.6 deg/m (1e-9)."""
    from mfmlab.io.tables import load

    m = PitchModel()
    T = np.linspace(0.5, 1.5, 200001)
    h = np.abs(m.rao(1 / T))
    assert abs(T[h.argmax()] / m.peak_period - 1) < 1e-5 and abs(h.max() / m.peak_rao - 1) < 1e-6
    t5 = load("table05").set_index("key")["test"]
    assert abs(m.peak_period * math.sqrt(27) / t5["peak_period_s"] - 1) < 1e-9
    assert abs(math.degrees(m.peak_rao) / 27 / t5["pitch_rao_deg_per_m"] - 1) < 1e-9
    r = RollModel()  # the same closed form holds for roll: check it too
    h = np.abs(r.rao(1 / T))
    assert abs(h.max() / r.peak_rao - 1) < 1e-6
    with pytest.raises(ValueError, match="direction must be"):
        regular_run(seed=1, period_s=0.9, wave_height_m=0.02, duration_s=5.0, direction="DIR2")


def test_full_scale_head_sea_run(tmp_path):
    """scale='full', a DIR3 run: written to dir3/, period × √27, pitch RAO (deg/m) ÷ 27 in the sidecar,
    and the analysis of the full-scale file recovers it within 2 %."""
    table = write_campaign(tmp_path, seed=9, scale="full",
                           runs=[("regular", {"period_s": 0.866, "wave_height_m": 0.02, "duration_s": 12.0,
                                              "direction": "DIR3"})])
    assert table.file[0].startswith("dir3/") and table.direction[0] == "DIR3" and table.heading_deg[0] == 0
    side = json.loads((tmp_path / table.sidecar[0]).read_text())
    truth = abs(complex(PitchModel().rao(1 / 0.866)))
    assert abs(side["truth"]["pitch_rao_deg_per_m"] / (math.degrees(truth) / 27) - 1) < 1e-9
    assert abs(side["wave"]["period_s"] / (0.866 * math.sqrt(27)) - 1) < 1e-9
    df = rao_from_directory(tmp_path / "dir3", channel="pitch")
    assert abs(df.rao_deg_per_m[0] / side["truth"]["pitch_rao_deg_per_m"] - 1) < 0.02


@pytest.mark.parametrize("k,rp", [(1, 10), (2, 50), (3, 10)])
def test_irregular_runs_recover_hs_tp_and_roll_stats(k, rp):
    """Irregular runs: Hs, Tp within 1 % and 4√m0 of roll, rate, acceleration within 2 %.

    Statistical tolerance: the synthesis uses deterministic amplitudes over exactly one repeat period
    (Δf = 1/T), so the record's m0 has no sampling variability; what is left is probe noise, the
    truncated tail and filtering. (With Rayleigh amplitudes Hs would scatter by 1/(2√N_eff), ≈ 7 % here.)
    """
    name = f"synthetic_irregular_{k:02d}_rp{rp}"
    side = _side(f"{name}.json")
    eta = pd.read_csv(DATA / f"{name}_wave.tsv", sep="\t", index_col=0)["eta_m"]
    hs = significant_value(eta)
    f, s = record_spectrum(eta)
    tp = fit_jonswap(f[f > 0.2], s[f > 0.2])["tp"]
    assert abs(hs / side["wave"]["hs_m"] - 1) < 0.01
    assert abs(tp / side["wave"]["tp_s"] - 1) < 0.01
    st = motion_statistics(read_qtm(DATA / f"{name}.tsv").body()["roll"])
    tr = side["truth"]
    assert abs(math.degrees(st["value_sig"]) / tr["roll_sig_deg"] - 1) < 0.02
    assert abs(math.degrees(st["rate_sig"]) / tr["roll_rate_sig_deg_s"] - 1) < 0.02
    assert abs(math.degrees(st["acc_sig"]) / tr["roll_acc_sig_deg_s2"] - 1) < 0.02


def test_full_scale_campaign_is_froude_scaled(tmp_path):
    """scale='full': times × √27, lengths × 27; the decay analysis gives T_n × √27 and the same ζ (1 %)."""
    table = write_campaign(tmp_path, seed=5, scale="full", runs=[("decay", {"phi0_deg": 10.0, "duration_s": 10.0})])
    rec = read_qtm(tmp_path / table.file[0])
    assert abs(rec.frequency - 100 / math.sqrt(27)) < 1e-3
    r = DecayTest(rec.body()["roll"]).analyse()
    m = RollModel()
    assert abs(r.natural_period_s / (m.tn * math.sqrt(27)) - 1) < 0.01
    assert abs(r.damping_ratio / m.zeta - 1) < 0.01
    assert abs(table.natural_period_s[0] / (m.tn * math.sqrt(27)) - 1) < 1e-9  # sidecars keep 12 digits
    with pytest.raises(ValueError, match="scale must be"):
        write_campaign(tmp_path, seed=1, scale="half")


def test_roll_model_closed_forms():
    """RollModel: RAO at resonance = κ(ω_n²/g)/(2ζ) (1e-12) with phase −90°; decay(0) = φ0, φ̇(0) = 0."""
    m = RollModel()
    H = complex(m.rao(1 / m.tn))
    assert abs(abs(H) - m.kappa * m.omega_n**2 / 9.81 / (2 * m.zeta)) < 1e-12 * abs(H)
    assert abs(math.degrees(np.angle(H)) + 90) < 1e-9
    t = np.array([0.0, 1e-6])
    y = m.decay(t, phi0=0.1)
    assert abs(y[0] - 0.1) < 1e-15 and abs((y[1] - y[0]) / 1e-6) < 1e-4


def test_campaign_table_has_the_columns_the_logbook_reads(regenerated):
    """write_campaign's table: one row per run with file, kind, lc, direction, wave and truth columns;
    every file it names exists."""
    out, table = regenerated
    need = {"file", "wave_file", "sidecar", "kind", "heading_deg", "direction", "lc", "seed", "period_s",
            "wave_height_m", "hs_m", "tp_s", "return_period_yr", "natural_period_s", "damping_ratio",
            "roll_rao_deg_per_m", "pitch_rao_deg_per_m", "roll_sig_deg"}
    assert need <= set(table.columns)
    for _, r in table.iterrows():
        assert (out / r.file).exists() and (out / r.sidecar).exists()
        assert (out / r.wave_file).exists() if isinstance(r.wave_file, str) else r.kind == "decay"
    assert table.loc[table.kind == "irregular", "return_period_yr"].tolist() == [10, 50, 10]
    dir3 = table[table.direction == "DIR3"]
    assert dir3.file.str.startswith("dir3/").all() and dir3.pitch_rao_deg_per_m.notna().all()
    assert dir3.roll_rao_deg_per_m.isna().all() and table.pitch_rao_deg_per_m.notna().sum() == 5


def test_decay_reproduces_table3_test16():
    """The synthetic barge is built on Table 3, test 16: the analysis of its decay runs gives the printed
    period 0.845 s as the damped period (±0.5 %) and the printed coefficient −0.724 as σ in 1/s (±1 %)."""
    from mfmlab.io.tables import load

    t16 = load("table03").set_index("test_no").loc[16]
    for k in (1, 2, 3):
        r = DecayTest.from_qtm(DATA / f"synthetic_decay_{k:02d}.tsv").analyse()
        assert abs(r.damped_period_s / t16.natural_period_s - 1) < 0.005
        assert abs(r.sigma_per_s / t16.damping_coefficient - 1) < 0.01
