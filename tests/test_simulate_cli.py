"""``mfmlab simulate``: CSV round trip, accuracy against DOP853, bad input (thesis section 10.1)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mfmlab.cli import main
from mfmlab.gyrobarge import GyroBarge

COLUMNS = ["t", "omega1", "omega2", "omega3", "roll", "pitch", "yaw"]


def test_csv_round_trip_matches_api(tmp_path: Path):
    """The CSV has exactly the columns t,omega1..3,roll,pitch,yaw, one row per 0.01 s, and equals the API
    run (reduced model, RK4 at dt = 1 ms) to the 12 printed digits (1e-12 absolute)."""
    out = tmp_path / "run.csv"
    assert main(["simulate", "--t-end", "3", "--csv", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == COLUMNS
    assert len(df) == 301 and np.allclose(np.diff(df["t"]), 0.01)
    api = GyroBarge.from_thesis().simulate(t_end=3.0, dt=1e-3, out_dt=0.01).to_csv_frame()
    np.testing.assert_allclose(df[COLUMNS[1:]].to_numpy(), api.to_numpy(), atol=1e-12)


def test_default_csv_is_within_1e6_of_dop853(tmp_path: Path):
    """Default output (10 s, thesis case) agrees with DOP853 at rtol 1e-12 to 1e-6 rad/s and 1e-6 rad."""
    out = tmp_path / "run.csv"
    assert main(["simulate", "--csv", str(out)]) == 0
    df = pd.read_csv(out, index_col="t")
    ref = GyroBarge.from_thesis().simulate(t_end=10.0, dt=0.01, method="dop853", rtol=1e-12, atol=1e-14)
    err = np.abs(df.to_numpy() - ref.to_csv_frame().to_numpy()).max()
    assert err < 1e-6, f"max deviation {err:.3g}"


def test_options_change_the_run(tmp_path: Path):
    """--rotor-speed, --amplitude, --period, --omega0, --model full reach the simulation: the peak roll
    rate follows the closed form −2J3ψ̇ sin A/J11(A) (1e-6), and omega0 makes ω2, ω3 non-zero."""
    out = tmp_path / "a.csv"
    assert main(["simulate", "--rotor-speed", "2000", "--amplitude", "0.2", "--period", "2", "--t-end", "2",
                 "--csv", str(out)]) == 0
    df = pd.read_csv(out)
    b = GyroBarge.from_thesis(rotor_speed=2000.0)
    assert df["omega1"].abs().max() == pytest.approx(float(-b.roll_rate_from_rest(0.2)), abs=1e-6)
    assert main(["simulate", "--omega0", "0.1,0.2,-0.1", "--t-end", "1", "--csv", str(out)]) == 0
    df = pd.read_csv(out)
    assert df["omega2"].abs().max() > 0.05 and df.loc[0, "omega3"] == pytest.approx(-0.1)
    assert main(["simulate", "--model", "full", "--t-end", "1", "--csv", str(out)]) == 0


def test_summary_without_csv(capsys):
    """Without --csv a short summary with the peak roll rate is printed."""
    assert main(["simulate", "--t-end", "1"]) == 0
    text = capsys.readouterr().out
    assert "peak roll rate" in text and "0.08694" in text


@pytest.mark.parametrize("argv, word", [
    (["--period", "-1"], "period"), (["--t-end", "-2"], "t_end"), (["--dt", "0"], "dt"),
    (["--rotor-speed", "nan"], "--rotor-speed"), (["--omega0", "1,2"], "--omega0"),
])
def test_bad_input_exits_nonzero_with_message(argv, word, capsys):
    """Bad options exit with status 2 and a message naming the option."""
    try:
        code = main(["simulate", *argv])
    except SystemExit as exc:  # argparse type errors
        code = exc.code
    assert code == 2
    assert word in capsys.readouterr().err


def test_console_script_writes_csv_to_stdout():
    """The installed console script: ``mfmlab simulate --csv - --t-end 0.05`` prints the CSV."""
    exe = Path(sys.executable).with_name("mfmlab")
    if not exe.exists():
        pytest.skip(f"console script {exe} is not installed (pip install -e .)")
    res = subprocess.run([str(exe), "simulate", "--csv", "-", "--t-end", "0.05"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0] == ",".join(COLUMNS) and len(lines) == 7
