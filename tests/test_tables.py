"""The thesis tables in data/thesis load with the printed shapes and values (Teigland et al. 2017, Tables 1-28)."""
from __future__ import annotations

import pandas as pd
import pytest

from mfmlab.io import tables
from mfmlab.io.tables import DataDirNotFoundError, TableNotFoundError, constant, list_tables, load, load_constants

# (rows, columns) of every CSV: rows = the printed body rows of each thesis table.
SHAPES = {1: (3, 9), 2: (3, 9), 3: (5, 5), 4: (5, 2), 5: (2, 6), 6: (2, 6),
          7: (3, 11), 8: (3, 11), 9: (9, 11), 10: (9, 11), 11: (6, 11), 12: (6, 11),
          13: (3, 11), 14: (3, 11), 15: (9, 11), 16: (9, 11), 17: (6, 11), 18: (6, 11),
          19: (3, 11), 20: (6, 11), 21: (6, 11), 22: (3, 6), 23: (3, 6), 24: (2, 4),
          25: (2, 4), 26: (2, 4), 27: (2, 4), 28: (2, 2)}


@pytest.mark.parametrize("n", range(1, 29))
def test_every_table_loads_with_printed_shape_and_metadata(n):
    """Tables 1-28: rows/columns match the printed table; caption, units, source present."""
    df = load(n)
    assert df.shape == SHAPES[n], f"table {n}: shape {df.shape}"
    assert df.attrs["caption"].startswith(f"Table {n}: ")
    assert f"Table {n}," in df.attrs["source"] and "Teigland et al. 2017" in df.attrs["source"]
    assert df.attrs["units"]
    assert not df.isna().any().any(), f"table {n} has empty cells"


def test_name_forms_are_equivalent():
    """load(7) == load('7') == load('table07') == load('Table 7') == load('table7')."""
    ref = load(7)
    for name in ("7", "table07", "Table 7", "table7", "TABLE07.csv"):
        pd.testing.assert_frame_equal(load(name), ref)


@pytest.mark.parametrize("bad", [0, 29, "table99", "moses", "", True])
def test_unknown_table_raises_listing_valid_names(bad):
    with pytest.raises(TableNotFoundError, match="table01.*table28"):
        load(bad)
    assert issubclass(TableNotFoundError, ValueError)


def test_spot_values_exactly_as_printed():
    """Spot values against the printed Tables 1, 3, 4, 6, 9, 18, 21, 24, 26, 28 (exact)."""
    t1 = load(1).set_index("direction")
    assert t1.loc["DIR3", "l_model_m"] == 11.815 and t1.loc["DIR1", "tp_model_s"] == 0.962
    t3 = load(3).set_index("test_no")
    assert t3.loc[16, "natural_period_s"] == 0.845 and t3.loc[5, "damping_coefficient"] == -0.821
    assert load(4).set_index("test_no").loc[16, "natural_period_s"] == 4.391
    t6 = load(6).set_index("key")
    assert (t6.loc["roll_rao_deg_per_m", "test"], t6.loc["roll_rao_deg_per_m", "deviation_pct"]) == (14.3, 71)
    t9 = load(9).set_index("key")
    assert t9.loc["heave_velocity_m_s", "deviation_pct"] == 100 and t9.loc["pitch_deg", "moses"] == 4.90
    t18 = load(18)
    assert t18.attrs["direction"] == "DIR3" and t18.attrs["loading_condition"] == "LC1"
    assert t18.set_index("key").loc["heave_m", "deviation_pct"] == 164
    t21 = load(21).set_index("key")
    assert t21.loc["heave_m", "deviation_pct"] == 170
    assert load(24).set_index("loading_condition").loc["LC2", "roll_reduction_pct"] == 87
    assert load(26).set_index("heading_deg").loc[30, "lc1_pct"] == 2
    t28 = load(28).set_index("statistic")["value"]
    assert t28["SSE"] == pytest.approx(6.19e-05, rel=0, abs=1e-12) and t28["R-square"] == 0.9538


def test_conditions_of_tables_7_to_21_match_captions():
    """Tables 7-21: direction/LC/return period columns agree with the caption of each table."""
    for n in range(7, 22):
        df = load(n)
        cap = df.attrs["caption"]
        assert set(df["direction"]) == {df.attrs["direction"]} and df.attrs["direction"] in cap
        assert set(df["loading_condition"]) == {df.attrs["loading_condition"]} and df.attrs["loading_condition"] in cap
        assert f"r.p. {df['return_period_yr'].iloc[0]}." in cap


def test_list_tables():
    lt = list_tables()
    assert list(lt["table"]) == list(range(1, 29))
    assert dict(zip(lt["table"], zip(lt["rows"], lt["columns"]))) == SHAPES


def test_constants_as_printed():
    """Prose constants: lambda (eq 83), hull, displacements, eq 85, eq 106-107, section 9.2.2, 10.2.1."""
    c = load_constants()
    assert constant("scale_factor") == 27
    assert [constant(f"displacement_lc{i}_full") for i in range(3)] == [318, 596, 1164]
    assert constant("rubber_band_stiffness") == 33.2 and c.loc["rubber_band_stiffness", "unit"] == "N/m"
    assert constant("gimbal_inertia_j2_4") == 100.32 and c.loc["gimbal_inertia_j2_4", "unit"] == "kg*mm^2"
    assert constant("outer_body_inertia_j3_1") == 3.3592
    assert (constant("servo_speed"), constant("precession_rate")) == (6.43, 2.87)
    assert constant("decay_frequency_std") == 0.008394137
    assert set(c["kind"]) == {"printed", "assumed"} and c["where"].notna().all()
    with pytest.raises(ValueError, match="valid names"):
        constant("no_such_constant")


def test_missing_data_folder_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("MFMLAB_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(DataDirNotFoundError, match="nowhere"):
        load(1)
    monkeypatch.setenv("MFMLAB_DATA", str(tmp_path))
    with pytest.raises(DataDirNotFoundError, match="thesis"):
        load(1)


def test_mfmlab_data_override_reads_a_copy(tmp_path, monkeypatch):
    (tmp_path / "thesis").mkdir()
    src = tables.thesis_dir() / "table04.csv"
    (tmp_path / "thesis" / "table04.csv").write_text(src.read_text().replace("4.391", "9.999"))
    monkeypatch.setenv("MFMLAB_DATA", str(tmp_path))
    assert load(4).set_index("test_no").loc[16, "natural_period_s"] == 9.999
    with pytest.raises(DataDirNotFoundError, match="table05.csv"):
        load(5)


def test_malformed_header_names_file_and_line(tmp_path, monkeypatch):
    (tmp_path / "thesis").mkdir()
    (tmp_path / "thesis" / "table04.csv").write_text("# table: 4\n# no colon here\ntest_no,x\n1,2\n")
    monkeypatch.setenv("MFMLAB_DATA", str(tmp_path))
    with pytest.raises(ValueError, match=r"table04.csv, line 2"):
        load(4)
