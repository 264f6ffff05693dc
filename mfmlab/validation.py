"""Argument checks shared by the physics modules: every error names the argument and says what to fix."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["finite", "finite_array"]


def finite(name: str, value, *, positive: bool = False, nonneg: bool = False) -> float:
    """``value`` as a finite float; ValueError naming ``name`` if it is not a number, NaN/inf, or out of sign."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and v <= 0:
        raise ValueError(f"{name} must be > 0, got {v}")
    if nonneg and v < 0:
        raise ValueError(f"{name} must be >= 0, got {v}")
    return v


def finite_array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a float array of exactly ``shape`` with no NaN/inf; ValueError naming ``name`` otherwise."""
    a = np.asarray(value, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (no NaN/inf), got {a.tolist()}")
    return a
