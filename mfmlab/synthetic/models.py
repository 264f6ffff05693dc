"""The synthetic barge's true motions: linear oscillators driven by the wave slope (model scale).

:class:`RollModel` (beam seas, DIR1) carries Table 3 test 16's natural period and damping;
:class:`PitchModel` (head seas, DIR3) is tuned so that its RAO peaks at Table 5's printed test
values. Both are **synthetic** truth for :mod:`mfmlab.synthetic`, not a model of the thesis barge.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from mfmlab.hydro.scaling import G, LAMBDA

__all__ = ["WaveSlopeOscillator", "RollModel", "PitchModel", "TABLE5_PEAK_PERIOD_S"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class WaveSlopeOscillator:
    """A linear one-degree-of-freedom motion driven by the wave slope (model scale):
    x'' + 2ζω_n x' + ω_n² x = ω_n² κ (ω²/g) η, x an angle in rad.

    Parameters
    ----------
    tn : float, s
        Undamped natural period T_n = 2π/ω_n.
    zeta : float
        Damping ratio ζ.
    kappa : float
        Effective wave-slope coefficient κ (excitation per unit wave slope kη, k = ω²/g).
    """

    tn: float = 1.0  # s
    zeta: float = 0.1  # -
    kappa: float = 0.2  # -

    @property
    def omega_n(self) -> float:
        """ω_n in rad/s."""
        return 2 * math.pi / self.tn

    @property
    def damped_period(self) -> float:
        """T_d = T_n / √(1 − ζ²) in s."""
        return self.tn / math.sqrt(1 - self.zeta**2)

    def rao(self, f) -> np.ndarray:
        """Complex RAO in rad/m at frequency f (Hz), time convention e^{+iωt} (phase re wave)."""
        w = 2 * np.pi * np.asarray(f, dtype=float)
        wn = self.omega_n
        return self.kappa * (w**2 / G) * wn**2 / (wn**2 - w**2 + 2j * self.zeta * wn * w)  # κk ω_n²/(ω_n²−ω²+2iζω_nω)

    def decay(self, t, *, phi0: float) -> np.ndarray:
        """Free decay from rest at φ(0) = φ0 (rad): exact solution of the linear oscillator."""
        t = np.asarray(t, dtype=float)
        wn, z = self.omega_n, self.zeta
        wd = wn * math.sqrt(1 - z**2)
        return phi0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t))

    @property
    def peak_period(self) -> float:
        """Period (s) of the largest |RAO|: T_p = T_n √(1 − 2ζ²) (d|H|/dω = 0 of :meth:`rao`)."""
        return self.tn * math.sqrt(1 - 2 * self.zeta**2)

    @property
    def peak_rao(self) -> float:
        """Largest |RAO| in rad/m: κ (ω_n²/g) / (2ζ √(1 − ζ²)), at :attr:`peak_period`."""
        return self.kappa * self.omega_n**2 / G / (2 * self.zeta * math.sqrt(1 - self.zeta**2))


@dataclasses.dataclass(frozen=True, kw_only=True)
class RollModel(WaveSlopeOscillator):
    """The synthetic barge's linear roll in beam seas (DIR1), model scale; T_n and ζ from Table 3, test 16.

    Parameters
    ----------
    tn : float, s
        Undamped natural period T_n = 2π/ω_n.
    zeta : float
        Damping ratio ζ.
    kappa : float
        Effective wave-slope coefficient κ (roll excitation per unit wave slope kη, k = ω²/g).
    """

    tn: float = 2 * math.pi / math.hypot(2 * math.pi / 0.845, 0.724)  # s, from Table 3 test 16
    zeta: float = 0.724 / math.hypot(2 * math.pi / 0.845, 0.724)  # -, σ = −0.724 1/s (Table 3 test 16)
    kappa: float = 0.23  # -, gives ≈ 14 deg/m peak RAO at full scale (Table 6 "Test")


_PITCH_ZETA = 0.20  # -, pitch is far more damped than roll (a synthetic choice, not in the thesis)
TABLE5_PEAK_PERIOD_S = _PITCH_TP = 4.5 / math.sqrt(LAMBDA)  # s, model scale: Table 5's test peak period 4.5 s full scale (eq 87)
_PITCH_PEAK = math.radians(2.6) * LAMBDA  # rad/m, model scale: Table 5's test peak 2.6 deg/m full scale (÷ λ)
_PITCH_TN = _PITCH_TP / math.sqrt(1 - 2 * _PITCH_ZETA**2)  # s, T_p = T_n √(1 − 2ζ²)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PitchModel(WaveSlopeOscillator):
    """The synthetic barge's linear pitch in head seas (DIR3), model scale, tuned to Table 5.

    With ζ = 0.2, T_n and κ are chosen so that the RAO peaks at T_p = 4.5 s / √27 with
    |H| = 2.6 deg/m × 27 (Table 5's "Test" row, full scale 4.5 s and 2.6 deg/m). κ ≈ 0.1 is an
    effective value: it lumps the cancellation of the excitation along a hull in short waves.

    Parameters
    ----------
    tn : float, s
        Undamped natural pitch period T_n.
    zeta : float
        Pitch damping ratio ζ.
    kappa : float
        Effective wave-slope coefficient κ.
    """

    tn: float = _PITCH_TN  # s, ≈ 0.903 s (4.69 s full scale)
    zeta: float = _PITCH_ZETA  # -
    kappa: float = _PITCH_PEAK * 2 * _PITCH_ZETA * math.sqrt(1 - _PITCH_ZETA**2) * G / (2 * math.pi / _PITCH_TN) ** 2  # -
