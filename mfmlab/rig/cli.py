"""``mfmlab rig``: build and flash the firmware, and talk to a rig from the shell.

    mfmlab rig build [--dry-run]                 make -C <package>/rig/firmware all
    mfmlab rig flash --port PORT [--dry-run]     avrdude -p m328p -c arduino -b 115200 -P PORT -U flash:w:...hex:i
    mfmlab rig ping URL                          handshake, print INFO
    mfmlab rig run URL --program 1|2 [--duration S] [--period S] [--csv FILE]
    mfmlab rig monitor URL [--duration S] [--period S]

URL is ``mfmrig://``, ``simavr://`` or a serial device such as ``/dev/ttyACM0``.
"""
from __future__ import annotations

import argparse
import shlex
import subprocess
import sys

from mfmlab.rig import simavr

__all__ = ["register", "flash_command"]


def flash_command(port: str, hexfile: str | None = None) -> list[str]:
    """The avrdude command line that flashes the firmware through the Arduino bootloader."""
    if not port:
        raise ValueError("--port: give the board's serial device, e.g. /dev/ttyACM0")
    hexfile = hexfile or str(simavr.BUILD_DIR / "mfmrig.hex")
    return ["avrdude", "-p", "m328p", "-c", "arduino", "-b", "115200", "-P", port, "-U", f"flash:w:{hexfile}:i"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``mfmlab rig ...`` to the top-level parser."""
    p = subparsers.add_parser("rig", help="the Arduino gyro rig: build, flash, ping, run, monitor",
                              description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="rig_command", metavar="ACTION")
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])

    b = sub.add_parser("build", help="build the firmware (.elf/.hex) and the simavr harness")
    b.add_argument("--dry-run", action="store_true", help="print the command, do not run it")
    b.set_defaults(func=_build)

    f = sub.add_parser("flash", help="flash the firmware to an Arduino Uno with avrdude")
    f.add_argument("--port", required=True, help="serial device of the board, e.g. /dev/ttyACM0")
    f.add_argument("--hex", default=None, help="hex file (default: the package's build)")
    f.add_argument("--dry-run", action="store_true", help="print the avrdude command, do not run it")
    f.set_defaults(func=_flash)

    g = sub.add_parser("ping", help="handshake with a rig and print its firmware INFO")
    g.add_argument("url")
    g.set_defaults(func=_ping)

    r = sub.add_parser("run", help="run precession program 1 or 2 and print the recording")
    r.add_argument("url")
    r.add_argument("--program", type=int, choices=(1, 2), required=True)
    r.add_argument("--duration", type=float, default=None, help="s (default: 2 s for program 1, 4.8 s for 2)")
    r.add_argument("--period", type=float, default=0.05, help="s between samples (default 0.05)")
    r.add_argument("--csv", default=None, help="also write the recording to this CSV file")
    r.set_defaults(func=_run)

    m = sub.add_parser("monitor", help="print status and rpm lines until Ctrl-C or --duration")
    m.add_argument("url")
    m.add_argument("--duration", type=float, default=None, help="s (default: until Ctrl-C)")
    m.add_argument("--period", type=float, default=0.25, help="s between lines (default 0.25)")
    m.set_defaults(func=_monitor)


def _build(args: argparse.Namespace) -> int:
    cmd = simavr.build(dry_run=True)
    print(shlex.join(cmd))
    if args.dry_run:
        return 0
    return subprocess.run(cmd).returncode


def _flash(args: argparse.Namespace) -> int:
    try:
        cmd = flash_command(args.port, args.hex)
    except ValueError as e:
        print(f"mfmlab rig flash: {e}", file=sys.stderr)
        return 2
    print(shlex.join(cmd))
    if args.dry_run:
        return 0
    return subprocess.run(cmd).returncode


def _open(url: str):
    from mfmlab.rig.client import Rig

    return Rig.open(url)


def _ping(args: argparse.Namespace) -> int:
    from mfmlab.rig.client import RigError

    try:
        with _open(args.url) as rig:
            info = rig.info()
    except (RigError, ValueError, OSError) as e:
        print(f"mfmlab rig ping: {args.url}: {e}", file=sys.stderr)
        return 1
    print(f"PONG from {args.url}: " + " ".join(f"{k}={v}" for k, v in info.items()))
    return 0


def _run(args: argparse.Namespace) -> int:
    from mfmlab.rig.client import RigError

    duration = args.duration if args.duration is not None else (2.0 if args.program == 1 else 4.8)
    try:
        with _open(args.url) as rig:
            rig.run(args.program)
            data = rig.record(duration, args.period)
    except (RigError, ValueError, OSError) as e:
        print(f"mfmlab rig run: {args.url}: {e}", file=sys.stderr)
        return 1
    if args.csv:
        data.to_csv(args.csv)
    print(data.to_string(float_format=lambda v: f"{v:.3f}"))
    return 0


def _monitor(args: argparse.Namespace) -> int:
    from mfmlab.rig.client import RigError

    try:
        with _open(args.url) as rig:
            n = None if args.duration is None else int(round(args.duration / args.period)) + 1
            i = 0
            while n is None or i < n:
                s, r = rig.status(), rig.rpm()
                print(f"t={s['board_t']:8.3f} s  state={s['state']:5s}  servo={s['servo_angle']:+.3f} rad  "
                      f"pulse={s['pulse_us']} us  rpm={r:.1f}  watchdog={int(s['watchdog'])}  reset={s['reset']}",
                      flush=True)
                rig.sleep(args.period)
                i += 1
    except KeyboardInterrupt:
        return 0
    except (RigError, ValueError, OSError) as e:
        print(f"mfmlab rig monitor: {args.url}: {e}", file=sys.stderr)
        return 1
    return 0
