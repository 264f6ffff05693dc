"""Numerical checks of the MFM kinematics used by notebook 02 and the tests: B (eq 51) by finite differences.

A column j of B holds every body's ẋ_C and ω for a unit j-th essential velocity (eq 51). Moving the
state for ±h seconds at that unit velocity and differencing the forward kinematics gives the same
column without any symbolic algebra: ẋ_C = dx_C/dt and ω = unskew(RᵀṘ) (eq 15).
"""
from __future__ import annotations

import numpy as np

from mfmlab.frames import exp_so3, unskew
from mfmlab.multibody.compiled import CompiledEOM

__all__ = ["velocity_labels", "b_column_finite_difference", "moved_state", "conservation_run"]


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


def conservation_run(eom: CompiledEOM, q0, u0, *, t_end: float = 60.0,  # s
                     n_out: int = 7, locked=(), rtol: float = 1e-12, atol: float = 1e-12):
    """Integrate eq 80 without external loads or motor torques and record the invariants.

    Integrator: scipy ``solve_ivp`` DOP853 at ``rtol``/``atol`` (the attitude is integrated as 9 states).
    Joints named in ``locked`` are held by workless constraints.

    Parameters
    ----------
    eom : CompiledEOM
    q0, u0 : arrays, initial state (layout in :mod:`mfmlab.multibody.compiled`)
    t_end : float, s
    n_out : int
        Number of output times.
    locked : joint names
    rtol, atol : float
        Solver tolerances (dimensionless / state units).

    Returns
    -------
    pandas.DataFrame indexed by ``t`` (s): ``energy_J`` (K + U, eqs 57, 60), ``H1..H3`` (angular momentum
    about the system CG, inertial, kg·m²/s), ``orthonormality`` (max |RᵀR − I| of the root) and
    ``angle_<joint>`` (rad) for every joint.
    """
    import pandas as pd
    from scipy.integrate import solve_ivp

    q0, u0 = np.asarray(q0, dtype=float), np.asarray(u0, dtype=float)
    k = q0.size
    sol = solve_ivp(lambda t, y: eom.derivative(t, y, locked=locked), (0.0, t_end), np.concatenate([q0, u0]),
                    method="DOP853", rtol=rtol, atol=atol, t_eval=np.linspace(0.0, t_end, n_out))
    if not sol.success:
        raise RuntimeError(f"conservation_run: the integrator failed: {sol.message}")
    rows = []
    for y in sol.y.T:
        q, u = y[:k], y[k:]
        H = eom.angular_momentum(q, u)
        R = q[3:12].reshape(3, 3)
        row = {"energy_J": eom.kinetic_energy(q, u) + eom.potential_energy(q),
               "H1": H[0], "H2": H[1], "H3": H[2], "orthonormality": np.abs(R.T @ R - np.eye(3)).max()}
        rows.append(row | {f"angle_{n}": a for n, a in zip(eom.joints, q[12:])})
    return pd.DataFrame(rows, index=pd.Index(sol.t, name="t"))
