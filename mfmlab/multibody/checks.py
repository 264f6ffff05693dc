"""Numerical checks of the MFM kinematics used by notebook 02 and the tests: B (eq 51) by finite differences.

A column j of B holds every body's ẋ_C and ω for a unit j-th essential velocity (eq 51). Moving the
state for ±h seconds at that unit velocity and differencing the forward kinematics gives the same
column without any symbolic algebra: ẋ_C = dx_C/dt and ω = unskew(RᵀṘ) (eq 15).
"""
from __future__ import annotations

import numpy as np

from mfmlab.frames import exp_so3, unskew
from mfmlab.multibody.compiled import CompiledEOM

__all__ = ["velocity_labels", "b_column_finite_difference", "moved_state"]


def velocity_labels(eom: CompiledEOM) -> list[str]:
    """Row labels of B: ``xdot1_<body>`` … ``omega3_<body>`` for each body (eq 50 order)."""
    return [f"{v}{k}_{b.name}" for b in eom.tree.bodies for v in ("xdot", "omega") for k in (1, 2, 3)]


def moved_state(q, u, t: float) -> np.ndarray:
    """q after moving for time t (s) at constant essential velocities u: x + t ẋ, R exp(t ω̂), θ + t θ̇."""
    q = np.asarray(q, dtype=float)
    u = np.asarray(u, dtype=float)
    q2 = q.copy()
    q2[:3] += t * u[:3]
    q2[3:12] = (q[3:12].reshape(3, 3) @ exp_so3(t * u[3:6])).reshape(-1)  # Ṙ = R ω̂, ω constant
    q2[12:] += t * u[6:]
    return q2


def b_column_finite_difference(eom: CompiledEOM, q, j: int, *, h: float = 1e-6) -> np.ndarray:  # h in s
    """Column j of B (eq 51) from a central difference of the forward kinematics.

    Parameters
    ----------
    eom : CompiledEOM
    q : array (12 + n_joints,)
        Configuration (layout in :mod:`mfmlab.multibody.compiled`).
    j : int
        Index of the essential velocity (``eom.names[j]``).
    h : float, s
        Time step of the central difference (truncation error O(h²), round-off O(1e-16/h)).

    Returns
    -------
    numpy.ndarray (6·n_bodies,): ẋ_C (m/s per unit rate) and ω (rad/s per unit rate) of every body.
    """
    if not 0 <= j < eom.n:
        raise ValueError(f"j must be in 0..{eom.n - 1} (an index into {eom.names}), got {j}")
    u = np.zeros(eom.n)
    u[j] = 1.0
    Pp, Pm, P0 = eom.poses(moved_state(q, u, h)), eom.poses(moved_state(q, u, -h)), eom.poses(q)
    col = []
    for b in eom.tree.bodies:
        xd = (Pp[b.name][1] - Pm[b.name][1]) / (2 * h)
        W = P0[b.name][0].T @ (Pp[b.name][0] - Pm[b.name][0]) / (2 * h)  # ω̂ = RᵀṘ (eq 15)
        col += list(xd) + list(unskew(0.5 * (W - W.T)))
    return np.array(col)
