"""The numerical test of thesis section 10.1 (Figs 24–25) with three right-hand sides, side by side.

``run_thesis_case(model=...)`` integrates the barge's ω with classical RK4 and its attitude with
eq 104 (R ← R exp(Δt ω̂) with the mid-step ω, corrected eq 105), for prescribed gyros
φ^(2) = A_g sin(2πt/T_g) (eq 108), φ^(4) = −φ^(2), ψ̇^(3) = −ψ̇^(5) = ψ̇ (docs/conventions.md):

* ``"multibody"``: rows 4–6 of the full eq 80 of :func:`gyro_barge_tree` (``CompiledEOM.barge_response``);
* ``"corrected"``: the corrected eqs 100–102 (:func:`mfmlab.multibody.reduced.omega_dot_reduced`);
* ``"printed"``: eqs 100–102 as printed (:func:`mfmlab.errata.omega_dot_printed`).

This is a teaching comparison for notebook 03; the course simulator (with hydrostatics, waves and
control) is :mod:`mfmlab.gyrobarge`.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mfmlab.errata import omega_dot_printed, thesis_inertias
from mfmlab.frames import euler_zyx, rotation_update
from mfmlab.multibody.compiled import CompiledEOM, compile_tree
from mfmlab.multibody.gyro import gyro_barge_tree
from mfmlab.multibody.reduced import omega_dot_reduced

__all__ = ["run_thesis_case"]


def run_thesis_case(*, model: str = "corrected", t_end: float = 3.0,  # s
                    dt: float = 1e-3,  # s
                    amplitude: float = 0.3,  # rad, A_g (eq 108)
                    period: float = 1.0,  # s, T_g (eq 108)
                    rotor_speed: float = 1100.0,  # rad/s, ψ̇
                    omega0=(0.0, 0.0, 0.0),  # rad/s, initial barge ω (barge axes)
                    moment=(0.0, 0.0, 0.0),  # N·m, constant wave moment M^(w) (barge axes)
                    eom: CompiledEOM | None = None) -> pd.DataFrame:
    """Simulate the thesis's numerical test (section 10.1) with one of three right-hand sides.

    Parameters
    ----------
    model : {"multibody", "corrected", "printed"}
    t_end : float, s
    dt : float, s
        RK4 step.
    amplitude : float, rad
    period : float, s
    rotor_speed : float, rad/s
    omega0 : 3 floats, rad/s
    moment : 3 floats, N·m
    eom : CompiledEOM, optional
        Reuse a compiled gyro barge (``model="multibody"``); built with the thesis defaults otherwise.

    Returns
    -------
    pandas.DataFrame indexed by ``t`` (s): omega1..3 (rad/s), roll_deg, pitch_deg, yaw_deg.
    """
    if model not in ("multibody", "corrected", "printed"):
        raise ValueError(f"model must be 'multibody', 'corrected' or 'printed', got {model!r}")
    if not (dt > 0 and t_end > 0):
        raise ValueError(f"dt and t_end must be positive (s), got dt={dt}, t_end={t_end}")
    J = thesis_inertias("corrected")
    kw = dict(J_barge=J["J_barge"], J_gimbal=J["J_gimbal"], J_rotor=J["J_rotor"], moment=moment)
    wg = 2.0 * math.pi / period
    if model == "multibody" and eom is None:
        eom = compile_tree(gyro_barge_tree())

    def gyro(t):
        phi = amplitude * math.sin(wg * t)  # φ^(2), eq 108
        return phi, amplitude * wg * math.cos(wg * t), -amplitude * wg * wg * math.sin(wg * t)

    def f(t, w, R):
        p, pd_, pdd = gyro(t)
        if model == "multibody":
            return eom.barge_response(R, w, (p, -p, 0.0, 0.0), (pd_, -pd_, rotor_speed, -rotor_speed),
                                      (pdd, -pdd, 0.0, 0.0), moment=moment)["omega_dot"]
        # eqs 100–102 are written in gyro 2's variables: φ^(4) = −φ^(2), ψ̇^(5) = −ψ̇
        if model == "corrected":
            return omega_dot_reduced(w, -p, -pd_, -rotor_speed, **kw)
        return omega_dot_printed(w, -p, -pd_, -rotor_speed, **kw)

    n = int(round(t_end / dt))
    w = np.asarray(omega0, dtype=float).copy()
    R = np.eye(3)
    rows = np.empty((n + 1, 6))
    for i in range(n + 1):
        t = i * dt
        rows[i, :3] = w
        rows[i, 3:] = np.degrees(euler_zyx(R))
        if i == n:
            break
        k1 = f(t, w, R)
        k2 = f(t + dt / 2, w + dt / 2 * k1, R)
        k3 = f(t + dt / 2, w + dt / 2 * k2, R)
        k4 = f(t + dt, w + dt * k3, R)
        w_new = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)  # RK4
        R = rotation_update(R, 0.5 * (w + w_new), dt)  # eq 104, mid-step ω
        w = w_new
    idx = pd.Index(np.arange(n + 1) * dt, name="t")
    return pd.DataFrame(rows, index=idx, columns=["omega1", "omega2", "omega3", "roll_deg", "pitch_deg", "yaw_deg"])
