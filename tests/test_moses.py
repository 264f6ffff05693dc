"""MOSES comparison (Tables 7-21) and loading-condition reductions (Tables 22-24) recomputed from the printed data."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from mfmlab.hydro import moses
from mfmlab.io.tables import load


def test_comparison_has_every_row_of_tables_7_to_21():
    """Tables 7-21: 3+3+9+9+6+6+3+3+9+9+6+6+3+6+6 = 87 printed rows, all present once."""
    c = moses.comparison()
    assert len(c) == 87 and sorted(c["table"].unique()) == list(range(7, 22))
    assert c.attrs["formula"].startswith("deviation_pct = |moses - test_avg| / test_avg")


def test_recomputed_deviation_formula_by_hand():
    """Deviation = |MOSES - test| / test (section 10.2.3): Table 7 roll (11.05 vs 15.39) = 28.20 % (abs 0.01)."""
    c = moses.comparison().set_index(["table", "key"])
    assert c.loc[(7, "roll_deg"), "deviation_pct_recomputed"] == pytest.approx(100 * 4.34 / 15.39, abs=1e-9)
    assert c.loc[(15, "roll_deg"), "deviation_pct_recomputed"] == pytest.approx(100 * (4.58 - 1.64) / 1.64, abs=1e-9)
    assert moses.deviation_pct(2.0, 3.0) == 50.0 and moses.deviation_pct(3.0, 2.0) == pytest.approx(100 / 3)
    np.testing.assert_allclose(moses.deviation_pct([1.0, 4.0], [2.0, 3.0]), [100.0, 25.0])


def test_all_printed_deviations_within_rounding():
    """Every printed deviation of Tables 7-21 lies in the range |m-t|/t can take with t, m within +-0.005
    (their printed rounding), widened by +-0.5 % (the integer rounding of the deviation)."""
    c = moses.comparison()
    assert not c["beyond_rounding"].any(), c.loc[c["beyond_rounding"], ["table", "key"]]
    # the exact-digit mismatches are few and all small: |printed - recomputed| < 2.2 %
    mism = c[~c["rounds_to_printed"]]
    assert 0 < len(mism) <= 25 and (mism["deviation_pct"] - mism["deviation_pct_recomputed"]).abs().max() < 2.2


def test_other_formula_is_rejected_by_the_data():
    """Second derivation: the alternative |m-t|/m is beyond rounding for most rows, so the thesis used /test."""
    c = moses.comparison()
    alt = (c["moses"] - c["test_avg"]).abs() / c["moses"] * 100
    assert ((alt - c["deviation_pct"]).abs() > 3).sum() > 40


def test_reductions_tables_22_and_24():
    """Tables 22, 24: (LC0-LCn)/LC0 reproduces every printed reduction to the integer % (abs 0.5)."""
    r = moses.reductions()
    assert len(r) == 9 and r["rounds_to_printed"].all() and not r["beyond_rounding"].any()
    r24 = r[r["table"] == 24].set_index(["loading_condition", "key"])
    assert r24.loc[("LC2", "roll_velocity_deg_s"), "recomputed"] == pytest.approx(100 * (21.35 - 2.23) / 21.35)
    assert moses.reduction_pct(10.0, 7.5) == 25.0


def test_discrepancies_table_contents():
    """No printed value of Tables 7-24 is beyond rounding; the cross-table copies (22<-7,13; 23<-8,14,19) are exact."""
    d = moses.discrepancies()
    assert list(d.columns) == ["table", "row", "column", "printed", "recomputed", "difference", "beyond_rounding", "note"]
    assert d.empty
    d2 = moses.discrepancies(include_rounding=True)
    assert len(d2) == (~moses.comparison()["rounds_to_printed"]).sum() and set(d2["table"]) <= set(range(7, 22))


def test_discrepancy_is_detected_when_a_printed_value_is_wrong(tmp_path, monkeypatch):
    """A corrupted copy (Table 7 roll deviation 28 -> 35, Table 22 lc0 15.39 -> 15.93) must be flagged."""
    from mfmlab.io import tables

    (tmp_path / "thesis").mkdir()
    for f in tables.thesis_dir().glob("*.csv"):
        (tmp_path / "thesis" / f.name).write_text(f.read_text())
    p7 = tmp_path / "thesis" / "table07.csv"
    p7.write_text(p7.read_text().replace("15.39,11.05,28", "15.39,11.05,35"))
    p22 = tmp_path / "thesis" / "table22.csv"
    p22.write_text(p22.read_text().replace("15.39,11.52", "15.93,11.52"))
    monkeypatch.setenv("MFMLAB_DATA", str(tmp_path))
    d = moses.discrepancies()
    assert ((d["table"] == 7) & (d["row"] == "roll_deg") & (d["printed"] == 35)).any()
    assert ((d["table"] == 22) & (d["column"] == "lc0")).any()


def test_bad_input():
    with pytest.raises(ValueError, match="test values must be positive"):
        moses.deviation_pct(0.0, 1.0)
    with pytest.raises(ValueError, match="reference"):
        moses.reduction_pct(0.0, 1.0)


def test_plots_return_figures():
    from mfmlab.plotting.hydro import plot_deviation_check, plot_reductions, plot_test_vs_moses

    for fig in (plot_test_vs_moses(9), plot_deviation_check(moses.comparison()), plot_reductions(moses.reductions())):
        assert isinstance(fig, Figure) and fig.axes
    assert len(plot_test_vs_moses(15).axes[0].patches) == 2 * len(load(15))
