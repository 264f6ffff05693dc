"""Thesis tables regenerated from a logbook (Tables 3, 5, 6, 7) on the synthetic campaign, whose true
values are known: the logbook → tank pipeline must recover them, honour rejections and use its cache."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mfmlab.logbook import Logbook
from mfmlab.logbook.campaign import import_campaign
from mfmlab.logbook.reports import decay_table, rao_points, rao_table, significant_table

synthetic = pytest.importorskip("mfmlab.synthetic", reason="mfmlab.synthetic (the campaign generator) is not installed")
LAMBDA = 27.0  # thesis eq 83


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tank")
    table = synthetic.write_campaign(folder, seed=2017)
    truth = {Path(row.file).name: json.loads((folder / row.sidecar).read_text())["truth"] for row in table.itertuples()}
    return folder, table, truth


@pytest.fixture
def lb(campaign, tmp_path):
    folder, table, _ = campaign
    book = Logbook.init(tmp_path / "lb")
    book.new_session(operator="Group 3", tank="HVL wave tank (synthetic)", date="2017-04-20")
    import_campaign(book, table, folder)
    yield book
    book.close()


def _truth_by_run(lb, truth, key):
    return {rid: truth[name][key] for rid, name in lb.runs()["original_name"].items() if key in truth[name]}


def test_import_campaign_metadata(lb, campaign):
    """Every campaign row becomes one run with its kind, heading and wave (regular H and T; irregular
    Hs, Tp and the sidecar's return period); repeats count identical conditions (two DIR1 r.p. 10 runs)."""
    _, table, _ = campaign
    runs = lb.runs()
    assert len(runs) == len(table) and list(runs["original_name"]) == [Path(f).name for f in table["file"]]
    assert list(runs["heading"].fillna("-")) == [d if k != "decay" else "-" for k, d in zip(table.kind, table.direction)]
    irr = runs[runs["kind"] == "irregular"]
    assert list(irr["return_period_yr"]) == [10.0, 50.0, 10.0] and list(irr["repeat"]) == [1, 1, 2]
    reg = runs[(runs["kind"] == "regular") & (runs["heading"] == "DIR1")]
    assert (reg["wave_height_m"] == 0.02).all() and sorted(reg["wave_period_s"]) == [0.7, 0.8, 0.85, 0.9, 1.0, 1.2]
    head = runs[runs["heading"] == "DIR3"]
    assert (head["kind"] == "regular").all() and len(head) == 5
    assert runs.loc[runs["kind"] == "decay", "heading"].isna().all()
    # lost QTM frames are counted (read_qtm.missing_frames), equal to the frames the generator removed
    assert list(runs["missing_frames"]) == list(table["n_removed_frames"])
    assert (runs["missing_frames"] > 0).any()


def test_decay_table_recovers_true_period_and_damping(lb, campaign):
    """Table 3 from the logbook: the damped period of every synthetic decay run equals the generator's
    T_d = 0.845 s (Table 3 test 16) within 0.2 %, σ = -0.724 1/s within 3 %, f = 1/T_d exactly."""
    _, _, truth = campaign
    t3 = decay_table(lb)
    td = _truth_by_run(lb, truth, "damped_period_s")
    assert sorted(t3.index) == sorted(td)
    for rid, row in t3.iterrows():
        assert row["natural_period_s"] == pytest.approx(td[rid], rel=2e-3)
        assert row["damping_coefficient"] == pytest.approx(-0.724, rel=0.03)
        assert row["natural_frequency_hz"] == pytest.approx(1 / row["natural_period_s"], rel=1e-12)


def test_rejected_runs_leave_the_tables_and_cache_is_used(lb, monkeypatch):
    """A rejected decay run is not in Table 3; a second Table 3 is served from the cache (the fit is
    not called again: it is replaced by one that raises)."""
    first = decay_table(lb)
    lb.reject(int(first.index[0]), reason="model touched after release")
    from mfmlab.hydro import decay

    monkeypatch.setattr(decay.DecayTest, "analyse", lambda self, **kw: (_ for _ in ()).throw(AssertionError("recomputed")))
    second = decay_table(lb)
    assert list(second.index) == list(first.index[1:])
    pd.testing.assert_frame_equal(second, first.iloc[1:])


def test_rao_points_recover_true_rao(lb, campaign):
    """RAO points from the logbook's regular runs equal the generator's roll RAO (model deg/m ÷ λ, full
    scale, Froude eq 87) within 1 %, at periods T × √λ; the peak (Table 6 layout) is the 0.85 s run."""
    _, _, truth = campaign
    pts = rao_points(lb)
    want = _truth_by_run(lb, truth, "roll_rao_deg_per_m")
    for rid, row in pts.iterrows():
        assert row["rao_deg_per_m"] == pytest.approx(want[rid] / LAMBDA, rel=0.01)
    t6 = rao_table(lb)
    assert t6.loc["peak_period_s", "test"] == pytest.approx(0.85 * math.sqrt(LAMBDA), rel=1e-9)
    assert t6.loc["roll_rao_deg_per_m", "moses"] == 4.2  # Table 6, MOSES
    assert list(t6["thesis_test"]) == [5.4, 14.3]  # Table 6, test (printed)
    dev = abs(4.2 - t6.loc["roll_rao_deg_per_m", "test"]) / t6.loc["roll_rao_deg_per_m", "test"] * 100
    assert t6.loc["roll_rao_deg_per_m", "deviation_pct"] == pytest.approx(dev, rel=1e-12)


def test_table5_pitch_rao_recovers_true_values(lb, campaign):
    """Table 5 from the logbook (DIR3, LC0, pitch; the five head-sea runs): each RAO point equals the
    generator's pitch RAO (model deg/m ÷ λ, full scale, eq 87) within 2 %, at periods T × √λ; the peak is
    the run at the generator's true peak period (4.5 s full scale, 1e-9) with the true peak RAO
    (2.6 deg/m, the value the generator was tuned to) within 2 %; MOSES and printed test columns = Table 5."""
    _, _, truth = campaign
    pts = rao_points(lb, heading="DIR3", lc="LC0", motion="pitch")
    want = _truth_by_run(lb, truth, "pitch_rao_deg_per_m")
    assert sorted(pts.index) == sorted(want) and len(pts) == 5
    for rid, row in pts.iterrows():
        assert row["rao_deg_per_m"] == pytest.approx(want[rid] / LAMBDA, rel=0.02)
    t5 = rao_table(lb, heading="DIR3", lc="LC0", motion="pitch", table="table05")
    assert list(t5.index) == ["peak_period_s", "pitch_rao_deg_per_m"]
    tp = next(iter(_truth_by_run(lb, truth, "pitch_rao_peak_period_s").values()))
    hp = next(iter(_truth_by_run(lb, truth, "pitch_rao_peak_deg_per_m").values()))
    assert t5.loc["peak_period_s", "test"] == pytest.approx(tp * math.sqrt(LAMBDA), rel=1e-9)
    assert t5.loc["pitch_rao_deg_per_m", "test"] == pytest.approx(hp / LAMBDA, rel=0.02)
    assert list(t5["moses"]) == [5.6, 4.2] and list(t5["thesis_test"]) == [4.5, 2.6]  # Table 5 as printed
    dev = abs(4.2 - t5.loc["pitch_rao_deg_per_m", "test"]) / t5.loc["pitch_rao_deg_per_m", "test"] * 100
    assert t5.loc["pitch_rao_deg_per_m", "deviation_pct"] == pytest.approx(dev, rel=1e-12)
    with pytest.raises(ValueError, match="no accepted regular runs"):
        rao_points(lb, heading="DIR2", motion="pitch")


def test_significant_table_recovers_true_values(lb, campaign):
    """Table 7 from the logbook (DIR1, LC0, r.p. 10: two runs): per run, the 1/3-significant roll
    equals the generator's 4√m0 within 1 %, roll rate within 1 % and acceleration within 2 % after
    Froude scaling (rate × λ^-1/2, acceleration × λ^-1); MOSES column = Table 7; test_avg = run mean."""
    _, _, truth = campaign
    t7 = significant_table(lb, heading="DIR1", lc="LC0", return_period=10)
    runs = [c for c in t7.columns if c.startswith("run ")]
    assert len(runs) == 2
    for c in runs:
        tr = truth[lb.run(int(c.split()[1]))["original_name"]]
        assert t7.loc["roll_deg", c] == pytest.approx(tr["roll_sig_deg"], rel=0.01)
        assert t7.loc["roll_velocity_deg_s", c] == pytest.approx(tr["roll_rate_sig_deg_s"] / math.sqrt(LAMBDA), rel=0.01)
        assert t7.loc["roll_acceleration_deg_s2", c] == pytest.approx(tr["roll_acc_sig_deg_s2"] / LAMBDA, rel=0.02)
    np.testing.assert_allclose(t7["test_avg"], t7[runs].mean(axis=1), rtol=1e-12)
    assert list(t7["moses"]) == [11.05, 15.04, 21.31]
    assert list(t7["thesis_test_avg"]) == [15.39, 19.62, 25.49]  # Table 7, test average (printed)
    with pytest.raises(ValueError, match="no accepted irregular runs"):
        significant_table(lb, heading="DIR3")
