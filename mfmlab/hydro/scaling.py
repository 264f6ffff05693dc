"""Froude scaling between the 1:27 tank model and the full-size barge (thesis eqs 83, 84, 87).

Froude similarity keeps ``V / sqrt(g L)`` equal at both scales with the same g. With the
length ratio λ = LOA_F / LOA_M (eq 83) and the density ratio ρ_F / ρ_M (sea water around the
barge, fresh water in the tank, eq 84), every mechanical quantity scales as a power of λ times,
for anything that carries mass, the density ratio:

=====================  ==========================  ==================
quantity               full / model                thesis
=====================  ==========================  ==================
length, wave height    λ                           eq 83
area                   λ²
volume                 λ³
time, period           √λ                          eq 87
frequency              1/√λ
velocity               √λ
acceleration           1                           (same g)
angle                  1
angular velocity       1/√λ
angular acceleration   1/λ
mass, displacement     λ³ ρ_F/ρ_M                  eq 84
force                  λ³ ρ_F/ρ_M
moment                 λ⁴ ρ_F/ρ_M
mass moment of inertia λ⁵ ρ_F/ρ_M
linear stiffness (N/m) λ² ρ_F/ρ_M
pressure               λ ρ_F/ρ_M
power                  λ^3.5 ρ_F/ρ_M
RAO, rotation (deg/m)  1/λ
RAO, translation (m/m) 1
=====================  ==========================  ==================

Angles, accelerations and translation RAOs are unchanged. See ``docs/conventions.md`` (units).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = ["FroudeScaling", "QUANTITIES", "to_full", "to_model", "check_wave_tables", "check_decay_periods",
           "deep_water_wavelength"]

LAMBDA = 27.0  # -, thesis eq 83
RHO_FULL = 1025.0  # kg/m^3, sea water (docs/conventions.md; not printed in the thesis)
RHO_MODEL = 1000.0  # kg/m^3, tank fresh water (docs/conventions.md; not printed in the thesis)
G = 9.81  # m/s^2

# quantity -> (power of lambda, carries the density ratio?)
QUANTITIES: dict[str, tuple[float, bool]] = {
    "length": (1.0, False),
    "area": (2.0, False),
    "volume": (3.0, False),
    "time": (0.5, False),
    "period": (0.5, False),
    "frequency": (-0.5, False),
    "velocity": (0.5, False),
    "acceleration": (0.0, False),
    "angle": (0.0, False),
    "angular_velocity": (-0.5, False),
    "angular_acceleration": (-1.0, False),
    "mass": (3.0, True),
    "force": (3.0, True),
    "moment": (4.0, True),
    "inertia": (5.0, True),
    "stiffness": (2.0, True),
    "pressure": (1.0, True),
    "power": (3.5, True),
    "rotation_rao": (-1.0, False),
    "translation_rao": (0.0, False),
}


@dataclass(frozen=True, kw_only=True)
class FroudeScaling:
    """Froude scaling law between model and full scale.

    Parameters
    ----------
    scale : float, -
        λ = LOA_F / LOA_M (eq 83); the thesis uses 27.
    rho_full : float, kg/m^3
        Density of the water around the full-size barge (ρ_F, eq 84).
    rho_model : float, kg/m^3
        Density of the tank water around the model (ρ_M, eq 84).

    Examples
    --------
    >>> s = FroudeScaling()
    >>> round(s.to_model(5.0, "period"), 3)      # Table 1, DIR1: Tp 5 s full scale
    0.962
    """

    scale: float = LAMBDA  # -
    rho_full: float = RHO_FULL  # kg/m^3
    rho_model: float = RHO_MODEL  # kg/m^3

    def __post_init__(self) -> None:
        for name in ("scale", "rho_full", "rho_model"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise ValueError(f"FroudeScaling: {name} must be a positive finite number, got {v!r}")

    def factor(self, quantity: str) -> float:
        """Full-scale value / model-scale value for ``quantity`` (one of :data:`QUANTITIES`)."""
        try:
            power, dense = QUANTITIES[quantity]
        except KeyError:
            raise ValueError(
                f"unknown quantity {quantity!r}; valid quantities: {', '.join(QUANTITIES)}") from None
        f = self.scale ** power  # lengths λ (eq 83), times √λ (eq 87), ...
        if dense:
            f *= self.rho_full / self.rho_model  # Δ_F = Δ_M λ³ ρ_F/ρ_M (eq 84, inverted)
        return f

    def to_full(self, value, quantity: str) -> float | np.ndarray:
        """Model-scale ``value`` (float or array, SI unit of ``quantity``) → full scale, same unit."""
        return np.asarray(value, dtype=float) * self.factor(quantity) if np.ndim(value) else float(value) * self.factor(quantity)

    def to_model(self, value, quantity: str) -> float | np.ndarray:
        """Full-scale ``value`` → model scale, e.g. T_P,M = T_P,F / √λ (eq 87), Δ_M = Δ_F ρ_M/(λ³ ρ_F) (eq 84)."""
        return np.asarray(value, dtype=float) / self.factor(quantity) if np.ndim(value) else float(value) / self.factor(quantity)

    def table(self) -> pd.DataFrame:
        """All factors as a DataFrame: ``quantity``, ``lambda_power``, ``density_ratio``, ``full_over_model``."""
        return pd.DataFrame([{"quantity": q, "lambda_power": p, "density_ratio": d, "full_over_model": self.factor(q)}
                             for q, (p, d) in QUANTITIES.items()])


def to_full(value, quantity: str, *, scale: float = LAMBDA,  # -
            rho_full: float = RHO_FULL,  # kg/m^3
            rho_model: float = RHO_MODEL) -> float | np.ndarray:  # kg/m^3
    """Model-scale ``value`` of ``quantity`` → full scale (eqs 83, 84, 87).

    Parameters
    ----------
    value : float or array-like, SI unit of ``quantity`` (m, s, kg, rad/s, ...)
    quantity : str
        One of :data:`QUANTITIES` (``"length"``, ``"period"``, ``"mass"``, ``"angular_velocity"``, ...).
    scale : float, -
        λ (eq 83).
    rho_full, rho_model : float, kg/m^3
        Water densities at full and model scale (eq 84).
    """
    return FroudeScaling(scale=scale, rho_full=rho_full, rho_model=rho_model).to_full(value, quantity)


def to_model(value, quantity: str, *, scale: float = LAMBDA,  # -
             rho_full: float = RHO_FULL,  # kg/m^3
             rho_model: float = RHO_MODEL) -> float | np.ndarray:  # kg/m^3
    """Full-scale ``value`` of ``quantity`` → model scale (eqs 83, 84, 87); parameters as :func:`to_full`."""
    return FroudeScaling(scale=scale, rho_full=rho_full, rho_model=rho_model).to_model(value, quantity)


def deep_water_wavelength(period, *, g: float = G) -> float | np.ndarray:  # m/s^2
    """Deep-water wave length L = g T² / (2π) (linear dispersion, kh → ∞).

    Parameters
    ----------
    period : float or array, s
        Wave period (the thesis lists L beside the peak period Tp in Tables 1–2).
    """
    return g * np.asarray(period, dtype=float) ** 2 / (2.0 * np.pi)  # L = g T^2 / 2π


def _flag(printed: str, recomputed: float, input_halfwidth: float) -> dict:
    from mfmlab.io.tables import printed_resolution

    p = float(printed)
    half = printed_resolution(printed)
    diff = p - recomputed
    return {"printed": p, "recomputed": recomputed, "difference": diff,
            "rounds_to_printed": abs(diff) <= half * (1 + 1e-9),
            "beyond_rounding": abs(diff) > half + input_halfwidth + 1e-12}


def check_wave_tables(*, scaling: FroudeScaling | None = None) -> pd.DataFrame:
    """Recompute the model-scale columns of Tables 1 and 2 from their full-scale columns.

    Hs and L scale with λ (eq 83), Tp with √λ (eq 87). Each printed model value is compared with
    the recomputed one: ``rounds_to_printed`` says whether rounding the recomputed value to the
    printed decimals gives the printed value; ``beyond_rounding`` is True only if the difference
    exceeds the printed rounding (half a unit in the last digit) plus the rounding of the
    full-scale input carried through the scaling. Also compares the printed full-scale L with the
    deep-water wave length gTp²/(2π) (column ``kind == "wavelength"``): the thesis does not say
    how L was obtained, so that row is information, not an error of scaling.

    Returns
    -------
    pandas.DataFrame
        Columns ``table, direction, column, printed, recomputed, difference, rounds_to_printed,
        beyond_rounding, kind``.
    """
    from mfmlab.io.tables import load, printed_resolution

    s = scaling or FroudeScaling()
    rows = []
    for n in (1, 2):
        t = load(n, as_text=True)
        for _, r in t.iterrows():
            for full, model, q in (("hs_full_m", "hs_model_m", "length"), ("tp_full_s", "tp_model_s", "period"),
                                   ("l_full_m", "l_model_m", "length")):
                rec = s.to_model(float(r[full]), q)
                rows.append({"table": n, "direction": r["direction"], "column": model, "kind": "scaling",
                             **_flag(r[model], rec, printed_resolution(r[full]) / s.factor(q))})
            tp = float(r["tp_full_s"])
            rec_l = float(deep_water_wavelength(tp))
            dl = 2 * rec_l / tp * printed_resolution(r["tp_full_s"])  # dL = 2 L/T dT
            rows.append({"table": n, "direction": r["direction"], "column": "l_full_m", "kind": "wavelength",
                         **_flag(r["l_full_m"], rec_l, dl)})
    return pd.DataFrame(rows)[["table", "direction", "column", "kind", "printed", "recomputed", "difference",
                               "rounds_to_printed", "beyond_rounding"]]


def check_decay_periods(*, scaling: FroudeScaling | None = None) -> pd.DataFrame:
    """Recompute Table 4 (full-scale natural periods) from Table 3 (model scale): T_F = T_M √λ (eq 87).

    Returns
    -------
    pandas.DataFrame
        Columns ``test_no, printed, recomputed, difference, rounds_to_printed, beyond_rounding``,
        with the same meaning as in :func:`check_wave_tables`.
    """
    from mfmlab.io.tables import load, printed_resolution

    s = scaling or FroudeScaling()
    t3 = load(3, as_text=True).set_index("test_no")
    t4 = load(4, as_text=True).set_index("test_no")
    rows = []
    for test_no, r in t4.iterrows():
        tm = t3.loc[test_no, "natural_period_s"]
        rec = s.to_full(float(tm), "period")
        rows.append({"test_no": int(test_no),
                     **_flag(r["natural_period_s"], rec, printed_resolution(tm) * s.factor("period"))})
    return pd.DataFrame(rows)
