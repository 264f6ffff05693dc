"""The host side of the gyro rig: :class:`Rig`, one object for a board, simavr or the emulator.

>>> with Rig.open("mfmrig://") as rig:          # the emulator; "simavr://" or "/dev/ttyACM0" alike
...     rig.run(2)
...     data = rig.record(5.0, period_s=0.05)

The port is opened with ``serial.serial_for_url``; ``mfmrig://`` and ``simavr://`` are pyserial
URL handlers of this package (:mod:`mfmlab.rig.protocol_mfmrig`, :mod:`mfmlab.rig.protocol_simavr`).
The client handshakes (PING -> PONG, retrying while a board boots), sends one request at a time
and waits for its reply, checks every reply's checksum and sequence number, and on a timeout
or a garbled reply resynchronises (newline, drain, PING) and retries.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np
import pandas as pd
import serial

from mfmlab.rig import programs
from mfmlab.rig.protocol import ErrorCode, ProtocolError, Reply, encode_request, parse_reply

__all__ = ["Rig", "RigError", "RigTimeout", "RigCommandError", "register_url_handlers"]

BAUDRATE = 115200  # baud


class RigError(RuntimeError):
    """The rig did not do what was asked."""


class RigTimeout(RigError):
    """No valid reply after every retry."""


class RigCommandError(RigError):
    """The rig answered ``ERR`` to a well-formed request (``code``: :class:`ErrorCode`)."""

    def __init__(self, reply: Reply, request: str):
        self.code = reply.code
        self.reply = reply
        super().__init__(f"rig refused {request!r}: {reply.code.name if reply.code else '?'} {reply.text}")


def register_url_handlers() -> None:
    """Let pyserial find ``mfmrig://`` and ``simavr://`` (idempotent)."""
    if "mfmlab.rig" not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append("mfmlab.rig")


class Rig:
    """A connected gyro rig.

    Parameters
    ----------
    port : serial.SerialBase
        An open port (use :meth:`open`).
    url : str
        What was opened (logged with every run).
    retries : int
        Attempts per request before :class:`RigTimeout`.
    """

    def __init__(self, port: serial.SerialBase, *, url: str, retries: int = 3) -> None:
        self.port = port
        self.url = url
        self.retries = int(retries)
        self._seq = 0
        self._program: int | None = None
        self._program_t0: float | None = None   # board time (s) at RUN
        self._servo_cmd = 0.0                   # rad
        self.firmware = ""

    # --- opening and closing -----------------------------------------------------------
    @classmethod
    def open(cls, url: str, *, timeout: float = 0.5, retries: int = 3,  # s
             boot_timeout: float = 3.0) -> "Rig":  # s
        """Open ``url`` (``mfmrig://...``, ``simavr://...`` or a serial device) and handshake.

        Parameters
        ----------
        timeout : float, s
            Per-reply read timeout.
        boot_timeout : float, s
            How long to keep PINGing for the first PONG (a board resets when the port opens).
        """
        if not isinstance(url, str) or not url:
            raise ValueError(f"url must be a non-empty string such as 'mfmrig://', got {url!r}")
        register_url_handlers()
        port = serial.serial_for_url(url, baudrate=BAUDRATE, timeout=timeout, write_timeout=timeout)
        rig = cls(port, url=url, retries=retries)
        try:
            rig.handshake(boot_timeout=boot_timeout)
        except BaseException:
            port.close()
            raise
        return rig

    def handshake(self, *, boot_timeout: float = 3.0) -> None:  # s
        """Resynchronise and PING until PONG (at most ``boot_timeout`` s); read INFO."""
        deadline = time.monotonic() + boot_timeout
        while True:
            try:
                self._resync()
                self.ping()
                break
            except RigError:
                if time.monotonic() > deadline:
                    raise RigTimeout(f"{self.url}: no PONG within {boot_timeout} s; is the firmware flashed?") from None
        self.firmware = self.info().get("BUILD", "")

    def close(self) -> None:
        """Close the port (the rig's host watchdog then brings the servo to neutral)."""
        if self.port.is_open:
            self.port.close()

    def __enter__(self) -> "Rig":
        return self

    def __exit__(self, *exc: Any) -> None:
        try:
            if self.port.is_open:
                self.stop()
        except RigError:
            pass
        finally:
            self.close()

    @property
    def bench(self):
        """The simulated bench behind the port (emulator or simavr harness), or None for a board."""
        return getattr(self.port, "bench", None)

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` (s) of rig time pass: instant on the virtual-clock emulator, else real."""
        getattr(self.port, "sleep", time.sleep)(seconds)

    # --- one exchange --------------------------------------------------------------------
    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) % 65536
        return self._seq

    def _resync(self) -> None:
        """Newline (ends any partial line at the rig), short pause, drop whatever arrived."""
        self.port.write(b"\n")
        self.port.flush()
        self.sleep(0.02)
        self.port.reset_input_buffer()

    def _recover(self) -> None:
        """After a failed exchange: resync, then one PING whose reply (if any) is read and dropped."""
        self._resync()
        self.port.write(encode_request("PING", self._next_seq()))
        self.port.readline()
        self.port.reset_input_buffer()

    def request(self, command: str, *args: int) -> Reply:
        """Send one request and return its ``OK`` reply.

        Raises
        ------
        RigCommandError
            The rig answered ``ERR`` with the request's own sequence number (e.g. out of range).
        RigTimeout
            No valid reply after ``retries`` attempts (after each failure: newline, drain, PING,
            then the request again with a new seq).  A request whose reply was lost may thus run
            twice; RUN then restarts its program.
        """
        last = "no reply"
        for _ in range(self.retries):
            seq = self._next_seq()
            line = encode_request(command, seq, *args)
            self.port.write(line)
            raw = self.port.readline()
            if not raw.endswith(b"\n"):
                last = f"timeout after {raw!r}"
                self._recover()
                continue
            try:
                reply = parse_reply(raw)
            except ProtocolError as e:
                last = f"garbled reply {raw!r} ({e})"
                self._recover()
                continue
            if reply.seq != seq:
                last = f"reply {raw!r} does not answer seq {seq}"
                self._recover()
                continue
            if not reply.ok:
                raise RigCommandError(reply, line.decode().strip())
            return reply
        raise RigTimeout(f"{self.url}: {command} failed {self.retries} times; last: {last}")

    # --- commands ------------------------------------------------------------------------
    def ping(self) -> bool:
        """PING -> True on PONG."""
        return self.request("PING").words == ("PONG",)

    def info(self) -> dict[str, str]:
        """Firmware name-version (``FW``), build hash (``BUILD``), ``MCU``, ``F_CPU``."""
        return dict(self.request("INFO").fields)

    def run(self, program: int) -> None:
        """Start precession program 1 or 2 (thesis 9.2.2) on the rig."""
        if program not in (1, 2):
            raise ValueError(f"program={program!r}: the rig has programs 1 and 2")
        reply = self.request("RUN", program)
        self._program = program
        self._program_t0 = int(reply.fields["T"]) / 1000.0
        self._servo_cmd = float(programs.program_angle(program, 0.0))

    def servo(self, angle_rad: float) -> float:
        """Hold the servo at ``angle_rad`` (rad, |angle| <= 2.7); return the pulse width (us)."""
        if not np.isfinite(angle_rad) or abs(angle_rad) > programs.SERVO_LIMIT:
            raise ValueError(f"angle_rad={angle_rad!r} must be within +-{programs.SERVO_LIMIT} rad")
        mrad = int(round(angle_rad * 1000))
        reply = self.request("SERVO", mrad)
        self._program, self._program_t0, self._servo_cmd = None, None, mrad / 1000
        return float(reply.fields["P"])

    def rpm(self) -> float:
        """Rotor speed (rpm) from the Hall sensor, latched every 0.5 s."""
        return float(self.request("RPM").fields["RPM"])

    def status(self) -> dict[str, Any]:
        """State, servo angle (rad), pulse (us), board time (s), host-watchdog flag, reset cause."""
        f = self.request("STATUS").fields
        return {"state": f["ST"], "servo_angle": int(f["A"]) / 1000.0, "pulse_us": int(f["P"]),
                "board_t": int(f["T"]) / 1000.0, "watchdog": f["W"] == "1", "reset": f["R"]}

    def stop(self) -> None:
        """Servo to neutral, programs stopped."""
        self.request("STOP")
        self._program, self._program_t0, self._servo_cmd = None, None, 0.0

    def hang(self) -> None:
        """Test hook: the firmware stops petting the AVR watchdog and is reset ~0.5 s later."""
        self.request("HANG")

    # --- recording -----------------------------------------------------------------------
    def commanded_angle(self, board_t: float) -> float:
        """The servo angle (rad) the host asked for at board time ``board_t`` (s)."""
        if self._program is not None and self._program_t0 is not None:
            return float(programs.program_angle(self._program, board_t - self._program_t0))
        return self._servo_cmd

    def record(self, duration_s: float, period_s: float = 0.05, *, notes: str = "") -> pd.DataFrame:
        """Poll STATUS and RPM every ``period_s`` (s) for ``duration_s`` (s).

        Returns a DataFrame indexed by ``t`` (s), the scheduled sample times 0, period_s, ...
        (since RUN when a program runs, else since the recording started), with ``board_t`` (s,
        the rig's clock when it answered STATUS, relative to the same origin),
        ``commanded_angle`` (rad, what the host asked for at ``board_t``), ``servo_angle`` (rad,
        what the rig reports), ``pulse_us``, ``rpm``, ``state`` and ``watchdog``.  Every request
        also feeds the rig's host watchdog.  The run is logged to the current logbook
        (``mfmlab.logbook.current()``) when one is open.
        """
        if not np.isfinite(duration_s) or duration_s <= 0:
            raise ValueError(f"duration_s={duration_s!r} must be > 0 s")
        if not np.isfinite(period_s) or not 0 < period_s <= 0.4:
            raise ValueError(f"period_s={period_s!r} must be in (0, 0.4] s (the rig's watchdog is 0.5 s)")
        rows = []
        origin = None
        n = int(round(duration_s / period_s)) + 1
        for k in range(n):
            s = self.status()
            r = self.rpm()
            if origin is None:
                origin = self._program_t0 if self._program_t0 is not None else s["board_t"]
                start = s["board_t"] - origin
            rows.append({"t": start + k * period_s, "board_t": s["board_t"] - origin,
                         "commanded_angle": self.commanded_angle(s["board_t"]),
                         "servo_angle": s["servo_angle"], "pulse_us": s["pulse_us"], "rpm": r,
                         "state": s["state"], "watchdog": s["watchdog"]})
            if k + 1 < n:   # wait for the next scheduled sample (rig time)
                self.sleep(max(0.0, start + (k + 1) * period_s - (s["board_t"] - origin) - 0.002))
        data = pd.DataFrame(rows).set_index("t")
        self._log(data, notes)
        return data

    def _log(self, data: pd.DataFrame, notes: str) -> int | None:
        try:
            from mfmlab.logbook import current
        except ImportError:
            return None
        lb = current()
        if lb is None or not hasattr(lb, "record_rig_run"):
            return None
        return lb.record_rig_run(data, program=self._program, url=self.url, firmware=self.firmware, notes=notes)
