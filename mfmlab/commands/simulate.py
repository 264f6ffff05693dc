"""``mfmlab simulate``: run the gyro barge (thesis section 10.1 by default) and write a CSV.

    mfmlab simulate                                   # thesis case, prints a short summary
    mfmlab simulate --csv run.csv                     # t,omega1,omega2,omega3,roll,pitch,yaw
    mfmlab simulate --csv - --t-end 2                 # the CSV on stdout
    mfmlab simulate --model full --rotor-speed 3000   # floating barge, LC0 model scale, calm water

Defaults: barge at rest and upright, no external moment, translation frozen, reduced model,
rotor 1100 rad/s, φ = 0.3 sin(2πt/1 s) (eq 108), t_end = 10 s, one output row every 0.01 s.
Internally RK4 + exp map with 10 steps per output row (dt = out/10 = 1 ms by default), which is
within 1e-12 rad/s of DOP853 at rtol 1e-12 for the thesis case (1e-11 for ``--model full``;
tests/test_simulate_cli.py checks the 1e-6 rad/s promise). Columns are rad/s and rad (ZYX angles).
Without ``--csv`` a short summary (peak roll rate, roll range) is printed instead of the series.
"""
from __future__ import annotations

import argparse
import math
import sys

__all__ = ["register", "run"]

STEPS_PER_ROW = 10  # internal RK4 steps per output row


def _float(name: str):
    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return v
    return conv


def _omega0(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"--omega0 takes three comma-separated rad/s values W1,W2,W3, got {text!r}")
    return tuple(_float("--omega0")(p) for p in parts)  # type: ignore[return-value]


def register(subparsers) -> None:
    """Add ``simulate`` to the ``mfmlab`` sub-commands."""
    p = subparsers.add_parser("simulate", help="simulate the gyro barge and write t,omega1..3,roll,pitch,yaw",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rotor-speed", type=_float("--rotor-speed"), default=1100.0, metavar="RAD_S",
                   help="rotor spin ψ̇3 in rad/s (default 1100)")
    p.add_argument("--amplitude", type=_float("--amplitude"), default=0.3, metavar="RAD",
                   help="gimbal amplitude A_g in rad (default 0.3, eq 108)")
    p.add_argument("--period", type=_float("--period"), default=1.0, metavar="S",
                   help="gimbal period T_g in s (default 1, eq 108)")
    p.add_argument("--omega0", type=_omega0, default=(0.0, 0.0, 0.0), metavar="W1,W2,W3",
                   help="initial barge angular velocity, rad/s, barge axes (default 0,0,0)")
    p.add_argument("--t-end", type=_float("--t-end"), default=10.0, metavar="S", help="duration in s (default 10)")
    p.add_argument("--dt", type=_float("--dt"), default=0.01, metavar="S",
                   help=f"output step in s (default 0.01; integration step dt/{STEPS_PER_ROW})")
    p.add_argument("--model", choices=("reduced", "full"), default="reduced",
                   help="reduced (thesis, default) or full (floating, LC0 model scale, calm water)")
    p.add_argument("--csv", metavar="PATH", default=None,
                   help="write the CSV here ('-' = stdout); without it a short summary is printed")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the simulation described by the parsed arguments; returns the exit code."""
    from mfmlab.gyrobarge import GyroBarge, SimulationDiverged

    try:
        barge = GyroBarge.from_thesis(rotor_speed=args.rotor_speed, amplitude=args.amplitude, period=args.period)
        if args.model == "full":
            barge = GyroBarge.floating("LC0", "model", rotor_speed=args.rotor_speed, law=barge.law)
        if args.dt <= 0:
            raise ValueError(f"--dt must be > 0 s, got {args.dt}")
        result = barge.simulate(t_end=args.t_end, dt=args.dt / STEPS_PER_ROW, out_dt=args.dt,
                                omega0=args.omega0, model=args.model)
    except (ValueError, SimulationDiverged) as exc:
        print(f"mfmlab simulate: error: {exc}", file=sys.stderr)
        return 2
    if args.csv is None:
        s = result.summary()
        print(f"mfmlab simulate ({args.model} model, {len(result.df)} rows, t = 0..{args.t_end:g} s)")
        print(f"  peak roll rate |omega1|: {s['peak_roll_rate_rad_s']:.5f} rad/s")
        print(f"  roll range: {s['roll_min_deg']:+.4f} .. {s['roll_max_deg']:+.4f} deg")
        print(f"  peak |omega2|, |omega3|: {s['peak_abs_omega2_rad_s']:.3g}, {s['peak_abs_omega3_rad_s']:.3g} rad/s")
        print("  (add --csv PATH for the time series)")
        return 0
    frame = result.to_csv_frame()
    try:
        if args.csv == "-":
            frame.to_csv(sys.stdout, float_format="%.12g")
        else:
            frame.to_csv(args.csv, float_format="%.12g")
    except OSError as exc:
        print(f"mfmlab simulate: error: cannot write --csv {args.csv}: {exc}", file=sys.stderr)
        return 2
    return 0
