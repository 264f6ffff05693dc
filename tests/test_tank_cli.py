"""`mfmlab decay | stats | rao` through mfmlab.cli.main and once through the console script."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mfmlab.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "synthetic"


def _side(name):
    return json.loads((DATA / name).read_text())


def test_decay_json_keys_and_values(capsys):
    """--json has exactly the documented keys; T_n and ζ within 1 % of the synthetic truth."""
    assert main(["decay", str(DATA / "synthetic_decay_02.tsv"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("natural_period_s", "damping_ratio", "log_decrement", "n_peaks", "missing_frames"):
        assert key in d, key
    tr = _side("synthetic_decay_02.json")
    assert abs(d["natural_period_s"] / tr["truth"]["natural_period_s"] - 1) < 0.01
    assert abs(d["damping_ratio"] / tr["truth"]["damping_ratio"] - 1) < 0.01
    assert d["missing_frames"] == len(tr["removed_frames"]) and d["n_peaks"] >= 6


def test_decay_text_output(capsys):
    assert main(["decay", str(DATA / "synthetic_decay_01.tsv"), "--body", "barge"]) == 0
    out = capsys.readouterr().out
    assert "natural period" in out and "damping ratio" in out and "missing frames" in out


def test_stats_json_keys_and_values(capsys):
    """--json keys roll_sig_deg, roll_rate_sig_deg_s, roll_acc_sig_deg_s2 within 2 % of the truth (4√m0)."""
    assert main(["stats", str(DATA / "synthetic_irregular_01_rp10.tsv"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    tr = _side("synthetic_irregular_01_rp10.json")["truth"]
    for key in ("roll_sig_deg", "roll_rate_sig_deg_s", "roll_acc_sig_deg_s2"):
        assert abs(d[key] / tr[key] - 1) < 0.02, key


def test_rao_directory(capsys):
    """`mfmlab rao data/synthetic --json`: 6 runs, RAO within 2 %, the peak at the 0.85 s run."""
    assert main(["rao", str(DATA), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["runs"]) == 6
    for r in d["runs"]:
        tr = _side(r["name"].replace(".tsv", ".json"))["truth"]
        assert abs(r["rao_deg_per_m"] / tr["roll_rao_deg_per_m"] - 1) < 0.02
    assert abs(d["peak"]["period_s"] - 0.85) < 1e-9
    assert main(["rao", str(DATA), "--no-probe"]) == 0
    assert "peak:" in capsys.readouterr().out


def test_errors_name_the_file_and_exit_nonzero(tmp_path, capsys):
    bad = tmp_path / "cut.tsv"
    text = (DATA / "synthetic_decay_01.tsv").read_bytes()
    bad.write_bytes(text[: len(text) - 40])
    assert main(["decay", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "cut.tsv" in err and "truncated" in err and "line" in err
    assert main(["stats", str(DATA / "synthetic_decay_01.tsv"), "--body", "hull"]) == 1
    assert "no body 'hull'" in capsys.readouterr().err
    assert main(["rao", str(tmp_path)]) == 1
    assert "no regular-wave runs" in capsys.readouterr().err
    shutil.copy(DATA / "synthetic_regular_T0800ms.tsv", tmp_path / "r.tsv")
    side = _side("synthetic_regular_T0800ms.json")
    del side["wave"]["amplitude_m"]
    (tmp_path / "r.json").write_text(json.dumps(side))
    assert main(["rao", str(tmp_path)]) == 1
    assert "r.json: field wave.amplitude_m is missing" in capsys.readouterr().err
    (tmp_path / "r.json").write_text("{\n  'kind': broken")
    assert main(["rao", str(tmp_path)]) == 1
    assert "r.json: line 2" in capsys.readouterr().err


def test_console_script():
    """The installed `mfmlab` console script runs `decay --json`."""
    exe = Path(sys.executable).with_name("mfmlab")
    if not exe.exists():
        pytest.skip(f"console script not installed next to {sys.executable}")
    out = subprocess.run([str(exe), "decay", str(DATA / "synthetic_decay_03.tsv"), "--json"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    assert json.loads(out)["n_peaks"] >= 6
