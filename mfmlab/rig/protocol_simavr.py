"""pyserial URL handler for ``simavr://``: the real firmware in simavr, behind a pty.

``serial.serial_for_url("simavr:///path/fw.elf?rpm=3000")`` starts the harness
(:class:`mfmlab.rig.simavr.SimavrHarness`, also ``port.bench``), opens its pty as an ordinary
POSIX serial port and stops the harness when the port is closed.
"""
from __future__ import annotations

import serial

from mfmlab.rig.simavr import SimavrHarness, parse_simavr_url

__all__ = ["Serial"]


class Serial(serial.Serial):
    """A POSIX serial port on the pty of a freshly started simavr harness."""

    def open(self) -> None:
        if getattr(self, "harness", None) is None:
            self.url = self._port
            opts = parse_simavr_url(self._port)
            self.harness = SimavrHarness(opts["elf"], rpm=opts["rpm"], speed=opts["speed"])
            self.bench = self.harness
            self._port = self.harness.pty
            self.portstr = self.harness.pty
        try:
            super().open()
        except Exception:
            self._stop_harness()
            raise

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of simulated time."""
        self.harness.sleep(seconds)

    def close(self) -> None:
        super().close()
        self._stop_harness()

    def _stop_harness(self) -> None:
        h = getattr(self, "harness", None)
        if h is not None:
            self.harness = None
            h.close()
