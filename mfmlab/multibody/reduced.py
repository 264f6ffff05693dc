"""The reduced roll equations: rows 4–6 of eq 80 under the assumptions of eqs 89–91 (corrected eqs 100–102).

Assumptions (thesis section 10.1): gyros at the barge CG (before eq 52); thin identical rotors,
J1 = J2 = J3/2 (eq 89); identical symmetric gimbals (eq 90); the two gyros mirror each other:
φ^(2) = −φ^(4), ψ̇^(3) = −ψ̇^(5) (the text's "opposite prescribed" rates; docs/conventions.md), constant
rotor speed; the barge does not translate (eq 91). Writing φ = φ^(4), ψ̇ = ψ̇^(5) as the thesis does,
J_g = J_2^(4), J_r = J_3^(5) and J1, J2, J3 the barge's principal inertias, rows 4–6 become

    (J1 + 2J_g + J_r(1 + sin²φ)) ω̇1 + (J3 − J2 + J_r cos²φ) ω2ω3
        + J_r φ̇ (sin 2φ ω1 + 2 cos φ ψ̇) − M1 = 0                                   (100, corrected)
    (J2 + 2J_g + J_r) ω̇2 + (J1 − J3 − J_r + 2J_r sin²φ) ω1ω3 + 2J_r sin φ ψ̇ ω3 − M2 = 0   (101, corrected)
    (J3 + 2J_g + J_r(2 − sin²φ)) ω̇3 + (J2 − J1 − J_r sin²φ) ω1ω2
        − 2J_r sin φ ψ̇ ω2 − J_r sin 2φ φ̇ ω3 − M3 = 0                              (102, corrected)

The gimbal accelerations φ̈ cancel between the mirrored gyros, and the rotor angles ψ drop out
(axisymmetric rotors). Both facts, and the three equations, are derived here from the general
:func:`~mfmlab.multibody.derive.derive` rather than typed in; ``tests/test_multibody.py`` and notebook 03
show it. The printed forms and their differences are in :mod:`mfmlab.errata` and ``ERRATA.md``.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from mfmlab.multibody.derive import SymbolicEOM, derive
from mfmlab.multibody.gyro import gyro_barge_tree

__all__ = ["REDUCED_SYMBOLS", "reduce_rows_4_to_6", "corrected_rows", "omega_dot_reduced"]

_names = "phi phidot phiddot psidot J_g J_r J1 J2 J3 M1 M2 M3 omega1 omega2 omega3 omega1_dot omega2_dot omega3_dot"
REDUCED_SYMBOLS = dict(zip(_names.split(), sp.symbols(_names, real=True)))


def corrected_rows() -> list[sp.Expr]:
    """The corrected eqs 100–102 (left sides, = 0) in the symbols of ``REDUCED_SYMBOLS``."""
    S = REDUCED_SYMBOLS
    phi, phid, psid, Jg, Jr = S["phi"], S["phidot"], S["psidot"], S["J_g"], S["J_r"]
    J1, J2, J3 = S["J1"], S["J2"], S["J3"]
    w1, w2, w3 = S["omega1"], S["omega2"], S["omega3"]
    a1, a2, a3 = S["omega1_dot"], S["omega2_dot"], S["omega3_dot"]
    s, c = sp.sin(phi), sp.cos(phi)
    r4 = a1 * (J1 + 2 * Jg + Jr * (1 + s**2)) + w2 * w3 * (J3 - J2 + Jr * c**2) \
        + Jr * phid * (sp.sin(2 * phi) * w1 + 2 * c * psid) - S["M1"]  # eq 100 (corrected)
    r5 = a2 * (J2 + 2 * Jg + Jr) + w1 * w3 * (J1 - J3 - Jr + 2 * Jr * s**2) \
        + 2 * Jr * s * psid * w3 - S["M2"]  # eq 101 (corrected)
    r6 = a3 * (J3 + 2 * Jg + Jr * (2 - s**2)) + w1 * w2 * (J2 - J1 - Jr * s**2) \
        - 2 * Jr * s * psid * w2 - Jr * sp.sin(2 * phi) * phid * w3 - S["M3"]  # eq 102 (corrected)
    return [r4, r5, r6]


def _substitutions(sym: SymbolicEOM) -> dict:
    """The assumptions of eqs 89–91 as a substitution for the symbols of the gyro-barge derivation."""
    S = REDUCED_SYMBOLS
    by = {s.name: s for s in list(sym.q) + list(sym.u) + list(sym.udot) + list(sym.p) + list(sym.moment)}
    sub = {by[n]: 0 for n in ("xdot1", "xdot2", "xdot3", "xdot1_dot", "xdot2_dot", "xdot3_dot",
                              "thetadot_rotor3_dot", "thetadot_rotor5_dot")}  # eq 91, constant rotor speed
    for b in ("gimbal2", "gimbal4"):
        sub.update({by[f"J_{b}_{k}"]: S["J_g"] for k in ("11", "22", "33")})  # eq 90
    for b in ("rotor3", "rotor5"):
        sub.update({by[f"J_{b}_11"]: S["J_r"] / 2, by[f"J_{b}_22"]: S["J_r"] / 2, by[f"J_{b}_33"]: S["J_r"]})  # eq 89
    sub.update({by["J_barge_11"]: S["J1"], by["J_barge_22"]: S["J2"], by["J_barge_33"]: S["J3"]})
    sub.update({by["theta_gimbal2"]: -S["phi"], by["theta_gimbal4"]: S["phi"],
                by["thetadot_gimbal2"]: -S["phidot"], by["thetadot_gimbal4"]: S["phidot"],
                by["thetadot_gimbal2_dot"]: -S["phiddot"], by["thetadot_gimbal4_dot"]: S["phiddot"],
                by["thetadot_rotor3"]: -S["psidot"], by["thetadot_rotor5"]: S["psidot"]})  # mirrored gyros
    sub.update({by[f"omega{k}"]: S[f"omega{k}"] for k in (1, 2, 3)})
    sub.update({by[f"omega{k}_dot"]: S[f"omega{k}_dot"] for k in (1, 2, 3)})
    sub.update({by[f"Mw{k}"]: S[f"M{k}"] for k in (1, 2, 3)})
    return sub


def _trig_polynomial(expr: sp.Expr, angles: list[sp.Symbol]) -> sp.Expr:
    """Write expr as a polynomial in (cos a, sin a) of each angle, reduced by sin² = 1 − cos²."""
    expr = sp.expand_trig(expr)
    cs = {}
    for a in angles:
        c, s = sp.Symbol(f"c_{a.name}", real=True), sp.Symbol(f"s_{a.name}", real=True)
        cs[a] = (c, s)
        expr = expr.xreplace({sp.cos(a): c, sp.sin(a): s})
    expr = sp.expand(expr)
    for c, s in cs.values():
        expr = sp.expand(expr.subs(s**2, 1 - c**2))  # sin² a + cos² a = 1
    return expr, cs


def reduce_rows_4_to_6(sym: SymbolicEOM | None = None) -> dict:
    """Reduce rows 4–6 of eq 80 of the general gyro-barge derivation under eqs 89–91.

    Returns
    -------
    dict with
        ``rows``: the three reduced left sides (sympy, in ``REDUCED_SYMBOLS`` plus sin/cos of φ),
        ``difference``: rows − corrected_rows(), each reduced to a trig polynomial (all 0 when the
        corrected eqs 100–102 are right),
        ``rotor_angles_drop_out`` and ``gimbal_acceleration_drops_out``: bools.
    """
    if sym is None:
        sym = derive(gyro_barge_tree())
    S = REDUCED_SYMBOLS
    by = {s.name: s for s in sym.q}
    psi3, psi5 = by["theta_rotor3"], by["theta_rotor5"]
    eom = sym.eom()
    rows = [eom[3 + k].xreplace(_substitutions(sym)) for k in range(3)]
    out_rows, diffs = [], []
    angles = [S["phi"], psi3, psi5]
    for r, want in zip(rows, corrected_rows()):
        poly, cs = _trig_polynomial(r, angles)
        d, _ = _trig_polynomial(r - want, angles)
        diffs.append(sp.simplify(d))
        c, s = cs[S["phi"]]
        out_rows.append(sp.collect(poly.xreplace({c: sp.cos(S["phi"]), s: sp.sin(S["phi"])}),
                                   [S["omega1_dot"], S["omega2_dot"], S["omega3_dot"]]))
    free = set().union(*[r.free_symbols for r in out_rows])
    rotor_syms = {v for a in (psi3, psi5) for v in (sp.Symbol(f"c_{a.name}", real=True),
                                                    sp.Symbol(f"s_{a.name}", real=True))}
    return {"rows": out_rows, "difference": diffs,
            "rotor_angles_drop_out": not (free & rotor_syms),
            "gimbal_acceleration_drops_out": S["phiddot"] not in free}


def omega_dot_reduced(omega, phi: float, phidot: float, psidot: float, *, J_barge, J_gimbal: float,
                      J_rotor: float, moment=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Barge angular acceleration ω̇ (rad/s², barge axes) from the corrected eqs 100–102.

    Parameters
    ----------
    omega : 3 floats, rad/s
        Barge angular velocity ω^(1), barge axes.
    phi : float, rad
        Gimbal angle φ = φ^(4) (gyro 2; gyro 1 has φ^(2) = −φ). The equations are unchanged by
        (φ, φ̇, ψ̇) → (−φ, −φ̇, −ψ̇), so gyro 1's (φ^(2), φ̇^(2), ψ̇^(3)) may be passed as well.
    phidot : float, rad/s
    psidot : float, rad/s
        Rotor spin ψ̇ = ψ̇^(5).
    J_barge : 3 floats, kg·m²
        Barge principal inertias (J1, J2, J3) (eq 107, read in kg·m²).
    J_gimbal : float, kg·m²
        J_2^(4) (eq 106: 100.32 kg·mm² = 1.0032e-4 kg·m²).
    J_rotor : float, kg·m²
        J_3^(5) (eq 106: 74.44 kg·mm² = 7.444e-5 kg·m²).
    moment : 3 floats, N·m
        Wave moment M^(w), barge axes.
    """
    w1, w2, w3 = (float(v) for v in omega)
    J1, J2, J3 = (float(v) for v in J_barge)
    Jg, Jr = float(J_gimbal), float(J_rotor)
    M1, M2, M3 = (float(v) for v in moment)
    s, c = math.sin(phi), math.cos(phi)
    s2 = math.sin(2.0 * phi)
    a1 = (M1 - w2 * w3 * (J3 - J2 + Jr * c * c) - Jr * phidot * (s2 * w1 + 2.0 * c * psidot)) \
        / (J1 + 2.0 * Jg + Jr * (1.0 + s * s))  # eq 100 (corrected)
    a2 = (M2 - w1 * w3 * (J1 - J3 - Jr + 2.0 * Jr * s * s) - 2.0 * Jr * s * psidot * w3) \
        / (J2 + 2.0 * Jg + Jr)  # eq 101 (corrected)
    a3 = (M3 - w1 * w2 * (J2 - J1 - Jr * s * s) + 2.0 * Jr * s * psidot * w2 + Jr * s2 * phidot * w3) \
        / (J3 + 2.0 * Jg + Jr * (2.0 - s * s))  # eq 102 (corrected)
    return np.array([a1, a2, a3])
