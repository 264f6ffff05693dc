"""Tank pipeline speed: parse + filter + statistics of a 30-minute, 100 Hz, 6DOF QTM export.

Writes a synthetic file (one body, 180 000 frames, lost frames and spikes included) to a temporary
folder, then prints
* the parser's speed relative to ``pandas.read_csv`` on the same file (target ≥ 0.8×), and
* the time of the whole pipeline: ``read_qtm`` → despike → fill gaps → zero-phase Butterworth
  → 1/3-significant roll, rate and acceleration (target < 1 s).
Best of several interleaved repetitions (the machine is shared); no assertions.
"""
from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from mfmlab.hydro.waves import jonswap, motion_statistics, synthesize
from mfmlab.io.qtm import read_qtm, write_qtm

N_REPEAT = 7


def make_file(folder: Path) -> Path:
    fs, duration = 100.0, 1800.0  # Hz, s
    t = np.arange(int(fs * duration)) / fs
    f = np.arange(1, 301) / 100.0  # Hz: 300 components (the record repeats every 100 s; enough for timing)
    roll = synthesize(t, f, jonswap(f, hs=math.radians(20), tp=0.9), seed=1)  # rad: a roll record with roll_1/3 = 20 deg
    rng = np.random.default_rng(2)
    df = pd.DataFrame({"x": 0.002 * np.sin(0.1 * t), "y": rng.normal(0, 2e-4, len(t)), "z": 0.3 * roll,
                       "roll": roll + rng.normal(0, 1e-3, len(t)), "pitch": 0.1 * roll, "yaw": 0.0 * t,
                       "residual": 6e-4}, index=pd.Index(t, name="t"))
    for s in rng.choice(np.arange(100, len(t) - 100, 50), 200, replace=False):
        df.iloc[s:s + int(rng.integers(2, 10))] = np.nan
    return write_qtm(folder / "bench_30min_6dof.tsv", df, frequency=fs)


def pipeline(path: Path) -> dict:
    rec = read_qtm(path)
    return motion_statistics(rec.body()["roll"])


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = make_file(Path(tmp))
        print(f"wrote {path.name}: {path.stat().st_size / 1e6:.1f} MB in {time.perf_counter() - t0:.1f} s")
        header_lines = 10
        pd_times, our_times, pipe_times = [], [], []
        for _ in range(N_REPEAT):
            t0 = time.perf_counter()
            pd.read_csv(path, sep="\t", skiprows=header_lines)
            pd_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            read_qtm(path)
            our_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            stats = pipeline(path)
            pipe_times.append(time.perf_counter() - t0)
        a, b, c = min(pd_times), min(our_times), min(pipe_times)
        print(f"pandas.read_csv          {a * 1e3:7.1f} ms")
        print(f"read_qtm (parse + SI)    {b * 1e3:7.1f} ms   speed ratio to pandas.read_csv: {a / b:.2f}x (target >= 0.8x)")
        print(f"full pipeline            {c * 1e3:7.1f} ms   (target < 1000 ms): read, despike, fill gaps, "
              f"Butterworth, 4*sqrt(m0) of roll/rate/acc")
        print(f"  roll_1/3 = {math.degrees(stats['value_sig']):.2f} deg, {stats['missing_frames']} missing frames filled")


if __name__ == "__main__":
    main()
