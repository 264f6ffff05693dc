"""The thesis's printed slips, kept as executable functions so tests can show they fail (see ``ERRATA.md``).

Each ``*_printed`` function evaluates an equation exactly as printed; the corrected form lives in the
package proper (:mod:`mfmlab.frames`, :mod:`mfmlab.multibody`) or, for one-line identities, next to it
here. :func:`table` lists every erratum (equation, printed, correct, how found) as a DataFrame.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mfmlab.frames import skew

__all__ = ["ERRATA", "table", "exp_so3_printed", "reduced_rows_printed", "omega_dot_printed",
           "thesis_inertias", "eq32_printed", "eq46_printed", "eq47_printed", "eq40_printed",
           "eq41_printed", "eq42_printed", "eq34_printed", "eq56_printed", "gyro_motion_printed", "eq96_printed_names",
           "REDUCED_ERRATA"]

# (equation, printed, correct, how found)
ERRATA: list[tuple[str, str, str, str]] = [
    ("105", "exp{tω̂0} = I3 + (ω̂0/‖ω0‖)² (1 − cos(t‖ω0‖))",
     "exp{tω̂0} = I3 + sin(t‖ω0‖) ω̂0/‖ω0‖ + (1 − cos(t‖ω0‖)) (ω̂0/‖ω0‖)² (Rodrigues)",
     "the printed matrix is symmetric, so not orthogonal for t‖ω0‖ ∉ 2πℤ; compared with scipy Rotation.from_rotvec and expm"),
    ("100", "ω2ω3 (J3 − J2 + J_r cos²φ φ̇)", "ω2ω3 (J3 − J2 + J_r cos²φ)",
     "rows 4–6 of eq 80 derived by BodyTree and by Kane, reduced under eqs 89–91, compared term by term"),
    ("101 (term)", "+ 2J_r sin²φ ψ̇ ω3", "+ 2J_r sin φ ψ̇ ω3", "as eq 100"),
    ("101 (moment)", "− M1^(w)", "− M2^(w)", "as eq 100: row 5 is the e2 (pitch) equation"),
    ("102", "− J_r sin φ (ψ̇ ω2 − cos φ φ̇ ω3)", "− 2J_r sin φ (ψ̇ ω2 + cos φ φ̇ ω3)",
     "as eq 100 (both gyros contribute: factor 2; sign of the φ̇ω3 term)"),
    ("106–107 (units)", "all inertias in kg·mm²",
     "gimbal and rotor in kg·mm² (1.0032e-4, 7.444e-5 kg·m²), barge in kg·m² (0.5564, 2.9217, 3.3592)",
     "only this reading gives the roll rate 'up to 0.08 rad/s' and roll 'up to 1.6 degrees' of section 10.3 "
     "(roll first integral: ω1,max = 2J_rψ̇ sin A_g / J1,total ≈ 0.087 rad/s); the printed one gives ≈ 171 rad/s"),
    ("32, 46, 47", "Rᵀ ω̂ R = ω̂ (or = Rᵀ ω̂)", "Rᵀ ω̂ R = (Rᵀω)^ (the hat of the rotated vector)",
     "the printed forms fail for random R and ω; the vector forms eqs 33 and 48 that follow are right"),
    ("40", "E^(Σ) = E^(Σ) E^(Σ/β)", "E^(Σ) = E^(β) E^(Σ/β)", "the printed relation implies E^(Σ/β) = I"),
    ("41–42", "E^(Σ)⁻¹ upper right −R^(Σ)ᵀ x_c^(1); Ė^(Σ) upper right ẋ_c^(1)",
     "−R^(Σ)ᵀ (x_c^(1) + R^(1) s^(β/1)); ẋ_c^(1) + Ṙ^(1) s^(β/1)",
     "the printed forms drop the gimbal offset of eq 19 (they hold only once s^(β/1) = 0 is assumed before eq 52)"),
    ("34", "ṙ_C^(β) = e^I ẋ_C^(1)", "ṙ_C^(β) = e^I (ẋ_C^(1) + R^(1) ω̂^(1) s^(β/1))",
     "the second column of eq 30 carries ω̂^(1) s^(β/1); the printed form holds only for s^(β/1) = 0 (assumed later, before eq 52)"),
    ("56", "H_C^(α) = J_C^(α) ẋ_C^(α)", "H_C^(α) = J_C^(α) ω^(α)", "dimensional check; angular momentum of a spinning rotor at rest"),
    ("89–90", "ψ̇^(3) = ψ̇^(5), ψ^(3) = ψ^(5); φ̇^(3) = φ̇^(5), φ^(3) = φ^(5)",
     "ψ̇^(3) = −ψ̇^(5); φ^(2) = −φ^(4) (gimbals are bodies 2 and 4; 'opposite prescribed' in the text)",
     "with equal rates the yaw moments add and ω3 ≠ 0, contradicting Fig 24 (ω3 = 0); bodies 3 and 5 are rotors"),
    ("96–99", "N*_{4,10} φ̇^(5)", "N*_{4,10} ψ̇^(5)", "eq 50: the 10th essential velocity is the rotor rate ψ̇^(5)"),
    ("18", "ṙ_c^(1) = e^I x_c^(1)", "ṙ_c^(1) = e^I ẋ_c^(1)", "missing dot: a velocity equals a position"),
]

REDUCED_ERRATA = ("100", "101 (term)", "101 (moment)", "102")


def table() -> pd.DataFrame:
    """All errata as a DataFrame with columns equation, printed, correct, how_found."""
    return pd.DataFrame(ERRATA, columns=["equation", "printed", "correct", "how_found"])


def exp_so3_printed(w) -> np.ndarray:
    """Eq 105 as printed: I3 + (ŵ/|w|)² (1 − cos|w|), w = t ω0 in rad (the linear term is missing)."""
    w = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(w))
    if th == 0.0:
        return np.eye(3)
    N = skew(w / th)
    return np.eye(3) + (N @ N) * (1.0 - math.cos(th))  # eq 105 as printed


def reduced_rows_printed(omega, omega_dot, phi: float, phidot: float, psidot: float, *, J_barge,
                         J_gimbal: float, J_rotor: float, moment=(0.0, 0.0, 0.0), fix=()) -> np.ndarray:
    """Left sides of eqs 100–102 as printed (N·m); ``fix`` names errata (``REDUCED_ERRATA``) to correct.

    Symbols as :func:`mfmlab.multibody.reduced.omega_dot_reduced` (φ = φ^(4), ψ̇ = ψ̇^(5), SI units).
    With ``fix=REDUCED_ERRATA`` the result equals the corrected rows.
    """
    fix = set(fix)
    unknown = fix - set(REDUCED_ERRATA)
    if unknown:
        raise ValueError(f"fix: unknown erratum {sorted(unknown)}; choose from {REDUCED_ERRATA}")
    w1, w2, w3 = (float(v) for v in omega)
    a1, a2, a3 = (float(v) for v in omega_dot)
    J1, J2, J3 = (float(v) for v in J_barge)
    Jg, Jr = float(J_gimbal), float(J_rotor)
    M1, M2, M3 = (float(v) for v in moment)
    s, c = math.sin(phi), math.cos(phi)
    stray = 1.0 if "100" in fix else phidot
    r4 = a1 * (J1 + 2 * Jg + Jr * (1 + s * s)) + w2 * w3 * (J3 - J2 + Jr * c * c * stray) \
        + Jr * phidot * (math.sin(2 * phi) * w1 + 2 * c * psidot) - M1  # eq 100 as printed
    s_term = s if "101 (term)" in fix else s * s
    m5 = M2 if "101 (moment)" in fix else M1
    r5 = a2 * (J2 + 2 * Jg + Jr) + w1 * w3 * (J1 - J3 - Jr + 2 * Jr * s * s) \
        + 2 * Jr * s_term * psidot * w3 - m5  # eq 101 as printed
    if "102" in fix:
        last = -2 * Jr * s * (psidot * w2 + c * phidot * w3)
    else:
        last = -Jr * s * (psidot * w2 - c * phidot * w3)
    r6 = a3 * (J3 + 2 * Jg + Jr * (2 - s * s)) + w1 * w2 * (J2 - J1 - Jr + Jr * c * c) + last - M3  # eq 102 as printed
    return np.array([r4, r5, r6])


def omega_dot_printed(omega, phi: float, phidot: float, psidot: float, *, J_barge, J_gimbal: float,
                      J_rotor: float, moment=(0.0, 0.0, 0.0), fix=()) -> np.ndarray:
    """ω̇ (rad/s²) solved from the printed eqs 100–102 (each row is linear in its own ω̇_k)."""
    kw = dict(J_barge=J_barge, J_gimbal=J_gimbal, J_rotor=J_rotor, moment=moment, fix=fix)
    r0 = reduced_rows_printed(omega, (0.0, 0.0, 0.0), phi, phidot, psidot, **kw)
    r1 = reduced_rows_printed(omega, (1.0, 1.0, 1.0), phi, phidot, psidot, **kw)
    return -r0 / (r1 - r0)


def thesis_inertias(reading: str = "corrected") -> dict[str, object]:
    """Inertias of eqs 106–107 in kg·m² under a reading of their units.

    Parameters
    ----------
    reading : {"corrected", "printed"}
        ``"printed"``: every value in kg·mm² as printed; ``"corrected"``: gimbal and rotor in kg·mm²,
        barge in kg·m² (docs/conventions.md).

    Returns
    -------
    dict with ``J_barge`` (3,) , ``J_gimbal``, ``J_rotor`` (kg·m²).
    """
    if reading not in ("corrected", "printed"):
        raise ValueError(f"reading must be 'corrected' or 'printed', got {reading!r}")
    barge = np.array([0.5564, 2.9217, 3.3592])  # eq 107, printed in kg·mm²
    return {"J_barge": barge * (1.0 if reading == "corrected" else 1e-6),
            "J_gimbal": 100.32e-6,  # eq 106: 100.32 kg·mm²
            "J_rotor": 74.44e-6}  # eq 106: 74.44 kg·mm²


def eq32_printed(R, w) -> np.ndarray:
    """Right side of eq 32 as printed, Rᵀ ω̂ (claimed equal to Rᵀ ω̂ R). Correct: (Rᵀw)^ = Rᵀ ω̂ R."""
    return np.asarray(R, dtype=float).T @ skew(w)


def eq46_printed(R, w) -> np.ndarray:
    """Right side of eq 46 as printed, ω̂ (claimed equal to Rᵀ ω̂ R). Correct: skew(Rᵀ w)."""
    return skew(w)


eq47_printed = eq46_printed  # eq 47 has the same printed form for ω^(β/1)


def eq40_printed(E_sigma, E_rel) -> np.ndarray:
    """Eq 40 as printed: E^(Σ) E^(Σ/β) (claimed equal to E^(Σ)). Correct: E^(β) E^(Σ/β)."""
    return np.asarray(E_sigma, dtype=float) @ np.asarray(E_rel, dtype=float)


def eq41_printed(R1, R_gimbal_rel, R_rotor_rel, x1) -> np.ndarray:
    """E^(Σ)⁻¹ as printed in eq 41 (no gimbal offset). Correct: :func:`mfmlab.frames.inverse` of E^(Σ).

    Parameters
    ----------
    R1, R_gimbal_rel, R_rotor_rel : (3, 3) rotations R^(1), R^(β/1), R^(Σ/β).  x1 : 3 floats, m (barge CG).
    """
    Rt = (np.asarray(R1) @ np.asarray(R_gimbal_rel) @ np.asarray(R_rotor_rel)).T
    Ei = np.eye(4)
    Ei[:3, :3] = Rt
    Ei[:3, 3] = -Rt @ np.asarray(x1, dtype=float)  # eq 41 as printed
    return Ei


def eq42_printed(R1_dot, R_gimbal_rel, R_rotor_rel, R1, Rg_dot, Rr_dot, x1_dot) -> np.ndarray:
    """Ė^(Σ) as printed in eq 42 (upper right ẋ_c^(1), no offset term).

    Parameters
    ----------
    R1_dot, Rg_dot, Rr_dot : (3, 3) time derivatives of R^(1), R^(β/1), R^(Σ/β), 1/s.
    R_gimbal_rel, R_rotor_rel, R1 : (3, 3) rotations.  x1_dot : 3 floats, m/s.
    """
    R1, Rg, Rr = (np.asarray(a, dtype=float) for a in (R1, R_gimbal_rel, R_rotor_rel))
    Ed = np.zeros((4, 4))
    Ed[:3, :3] = np.asarray(R1_dot) @ Rg @ Rr + R1 @ np.asarray(Rg_dot) @ Rr + R1 @ Rg @ np.asarray(Rr_dot)
    Ed[:3, 3] = np.asarray(x1_dot, dtype=float)  # eq 42 as printed
    return Ed


def eq34_printed(x1_dot, R1, omega1, s) -> np.ndarray:
    """Eq 34 as printed: the gimbal CG velocity ẋ_C^(β) = ẋ_C^(1) (m/s, inertial), whatever the offset.

    Parameters
    ----------
    x1_dot : 3 floats, m/s (barge CG velocity, inertial).  R1 : (3, 3) barge attitude.
    omega1 : 3 floats, rad/s (barge axes).  s : 3 floats, m (offset s^(β/1), barge axes, eq 19).
    Correct: ẋ_C^(1) + R^(1) (ω^(1) × s^(β/1)) (eq 30).
    """
    return np.asarray(x1_dot, dtype=float).copy()  # eq 34 as printed


def eq56_printed(J, xdot) -> np.ndarray:
    """Eq 56 as printed: H = J ẋ_C (kg·m³/s, not an angular momentum). Correct: H = J ω."""
    return np.asarray(J, dtype=float) @ np.asarray(xdot, dtype=float)


def gyro_motion_printed(phi: float, phidot: float, psidot: float) -> dict[str, np.ndarray]:
    """Joint angles and rates (φ2, φ4, ψ3, ψ5 order, eq 50) under the literal eqs 89–90: the two gyros equal.

    Correct (the mirrored gyros of the text and Fig 24): φ4 = −φ2, ψ̇5 = −ψ̇3; see
    ``docs/conventions.md``.
    """
    return {"angles": np.array([phi, phi, 0.0, 0.0]), "rates": np.array([phidot, phidot, psidot, psidot])}


def eq96_printed_names() -> list[str]:
    """The essential velocities that multiply N*_{4,7..10} in eq 96 as printed."""
    return ["phidot2", "phidot4", "psidot3", "phidot5"]
