"""Compiled equations of motion of the barge with two gyroscopes (corrected thesis eqs 100–102).

Derivation (angular-momentum balance about the barge CG G, all bodies' CGs fixed in the barge,
translation frozen, thesis eqs 89–91):

* gimbal β (bodies 2, 4) turns by φ_β about the barge e2 axis, R^(β/1) = R_y(φ_β) (eq 21);
* rotor Σ (bodies 3, 5) spins at ψ̇_Σ about the gimbal e3 axis (eq 36); its spin axis in barge
  axes is n_β = R_y(φ_β) e3 = (sin φ_β, 0, cos φ_β);
* gimbal angular velocity ω + φ̇ e2 (eq 33), rotor ω + φ̇ e2 + ψ̇ n (eq 48), all in barge axes.

With J_g = diag(g1, g2, g3) (gimbal) and J_r = diag(a, a, c) (axisymmetric rotor; thin disk a = c/2,
eq 89) the total angular momentum about G in barge axes is

    H = J_t(φ) ω + h,     J_t = J_0 + Σ_β R_y(φ_β) (J_g + J_r) R_y(φ_β)ᵀ,
                          h   = Σ_β [(g2 + a) φ̇_β e2 + c ψ̇_Σ n_β],

and Euler's law in the moving frame, Ḣ + ω × H = M (the motor couples of eq 72 are internal and
cancel), gives

    J_t ω̇ = M − J̇_t ω − ḣ − ω × (J_t ω + h),
    J̇_t ω = Σ_β φ̇_β [e2 × (I_β ω) − I_β (e2 × ω)],     I_β = R_y(φ_β)(J_g + J_r)R_y(φ_β)ᵀ,
    ḣ     = Σ_β [(g2 + a) φ̈_β e2 + c ψ̈_Σ n_β + c ψ̇_Σ φ̇_β (e2 × n_β)].

For the thesis's mirrored pair (φ4 = −φ2, ψ̇5 = −ψ̇3) and a spherical gimbal this is eqs 100–102
with the misprints removed (see ERRATA.md); J_0 is the barge inertia plus anything constant
(parallel-axis terms of offset gyros, roll added inertia of the floating model).

External moment M (barge axes) of the floating model (``mfmlab.seakeeping``): metacentric righting
moment M = −Δ g (GM_T R₃₂, −GM_L R₃₁, 0) (R₃ⱼ = entries of the bottom row of R, so
R₃₂ = cos θ sin φ_roll), linear + quadratic damping, and wave moments Σ Aᵢ cos(ωᵢ t + εᵢ).

Everything here is numba-compiled; the integrator is RK4 on ω with the Lie-group (RKMK)
rotation update R(t+Δt) = R(t) exp(θ̂), θ ≈ ∫ω dt to 4th order (eq 104 generalised; ``rot_mode=1``
gives eq 104 literally, ω(t+Δt/2) ≈ (ω_n + ω_{n+1})/2, which is 2nd order).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from mfmlab.frames import exp_so3_jit

__all__ = [
    "LAW_SINE", "LAW_PIECEWISE", "LAW_FEEDBACK", "LAW_RAMP",
    "GP_SIZE", "HP_SIZE",
    "omega_dot_general", "gimbal_law", "rhs", "integrate", "rhs_ivp", "external_moment",
]

LAW_SINE = 0       # φ = A sin(2πt/T + ε)                     (eq 108)
LAW_PIECEWISE = 1  # piecewise-constant precession rate, optionally periodic (rig programs, sec 9.2.2)
LAW_FEEDBACK = 2   # φ̇_cmd = K ω1 − k_c φ through a first-order servo, with rate and angle limits
LAW_RAMP = 3       # φ = φ0 + φ̇0 (t − t0): held or linearly ramped (rig emulator stepper)

# gyro parameter vector gp: [g1, g2, g3, a, c, psidot, sign2, psiddot]
GP_SIZE = 8
# hydro parameter vector hp: [kT, kL, b1_roll, b2_roll, b1_pitch, b1_yaw]
#   kT = Δ g GM_T (N·m/rad), kL = Δ g GM_L, b1 in N·m·s/rad, b2 in N·m·s²/rad²
HP_SIZE = 6


@numba.njit(cache=True)
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@numba.njit(cache=True)
def _gyro_terms(w0, w2, d1, d2, d3, c, s, co, dph, ddph, dps, ddps):
    """One gyro's I_β entries (xx, xz, zz), momentum h (x, y, z) and J̇_β ω + ḣ_β (x, y, z); s, co = sin, cos φ_β."""
    ixx = co * co * d1 + s * s * d3  # I_β = R_y diag(d1, d2, d3) R_yᵀ
    ixz = co * s * (d3 - d1)
    izz = s * s * d1 + co * co * d3
    # J̇_β ω = φ̇ [e2 × (I_β ω) − I_β (e2 × ω)],  e2 × v = (v_z, 0, −v_x)
    iwx = ixx * w0 + ixz * w2
    iwz = ixz * w0 + izz * w2
    jd0 = dph * (iwz - (ixx * w2 - ixz * w0))
    jd2 = dph * (-iwx - (ixz * w2 - izz * w0))
    # ḣ_β = (g2 + a) φ̈ e2 + c ψ̈ n + c ψ̇ φ̇ (e2 × n),  n = (sin φ, 0, cos φ), e2 × n = (cos φ, 0, −sin φ)
    hd0 = c * ddps * s + c * dps * dph * co
    hd1 = d2 * ddph
    hd2 = c * ddps * co - c * dps * dph * s
    return ixx, ixz, izz, c * dps * s, d2 * dph, c * dps * co, jd0 + hd0, hd1, jd2 + hd2


@numba.njit(cache=True)
def _wdot(w0, w1, w2, J0, g0, g1, g2, a, c, sn, cs, dph, ddph, dps, ddps, M0, M1, M2):
    """Scalar kernel of :func:`omega_dot_general` (no allocation); sn, cs = sin, cos of the two gimbal
    angles, dph..ddps their rates/accelerations and the rotors' (length-2 tuples).

    The two gyros' contributions are formed separately and then added, so that the mirrored
    pair's cancelling terms cancel exactly (ω2 = ω3 = 0 stays exactly 0 from rest).
    """
    d1 = g0 + a
    d2 = g1 + a
    d3 = g2 + c
    A = _gyro_terms(w0, w2, d1, d2, d3, c, sn[0], cs[0], dph[0], ddph[0], dps[0], ddps[0])
    B = _gyro_terms(w0, w2, d1, d2, d3, c, sn[1], cs[1], dph[1], ddph[1], dps[1], ddps[1])
    # J_t = J0 + Σ I_β; h = Σ [(g2 + a) φ̇ e2 + c ψ̇ n]; r = M − Σ (J̇_β ω + ḣ_β)
    jxx = J0[0, 0] + (A[0] + B[0])
    jxy = J0[0, 1]
    jxz = J0[0, 2] + (A[1] + B[1])
    jyy = J0[1, 1] + 2.0 * d2
    jyz = J0[1, 2]
    jzz = J0[2, 2] + (A[2] + B[2])
    hx = A[3] + B[3]
    hy = A[4] + B[4]
    hz = A[5] + B[5]
    r0 = M0 - (A[6] + B[6])
    r1 = M1 - (A[7] + B[7])
    r2 = M2 - (A[8] + B[8])
    # H = J_t ω + h;  r −= ω × H
    Hx = jxx * w0 + jxy * w1 + jxz * w2 + hx
    Hy = jxy * w0 + jyy * w1 + jyz * w2 + hy
    Hz = jxz * w0 + jyz * w1 + jzz * w2 + hz
    r0 -= w1 * Hz - w2 * Hy
    r1 -= w2 * Hx - w0 * Hz
    r2 -= w0 * Hy - w1 * Hx
    # solve J_t ω̇ = r (symmetric 3×3, cofactors)
    c00 = jyy * jzz - jyz * jyz
    c01 = jxz * jyz - jxy * jzz
    c02 = jxy * jyz - jxz * jyy
    c11 = jxx * jzz - jxz * jxz
    c12 = jxy * jxz - jxx * jyz
    c22 = jxx * jyy - jxy * jxy
    det = jxx * c00 + jxy * c01 + jxz * c02
    return ((c00 * r0 + c01 * r1 + c02 * r2) / det,
            (c01 * r0 + c11 * r1 + c12 * r2) / det,
            (c02 * r0 + c12 * r1 + c22 * r2) / det)


@numba.njit(cache=True)
def omega_dot_general(w, phis, dphis, ddphis, dpsis, ddpsis, J0, g, a, c, M):
    """Barge angular acceleration ω̇ (rad/s², barge axes) for arbitrary gimbal/rotor motion.

    Solves J_t ω̇ = M − J̇_t ω − ḣ − ω × (J_t ω + h) (module docstring).

    Parameters
    ----------
    w : ndarray (3,), rad/s — barge angular velocity, barge axes.
    phis, dphis, ddphis : ndarray (2,) — gimbal 2 and 4 angles (rad), rates (rad/s), accels (rad/s²).
    dpsis, ddpsis : ndarray (2,) — rotor 3 and 5 spin rates (rad/s) and accelerations (rad/s²).
    J0 : ndarray (3, 3), kg·m² — constant inertia (barge + parallel-axis + added inertia).
    g : ndarray (3,), kg·m² — gimbal principal inertias; a, c : float, kg·m² — rotor transverse/axial.
    M : ndarray (3,), N·m — external moment about G in barge axes.
    """
    x, y, z = _wdot(w[0], w[1], w[2], J0, g[0], g[1], g[2], a, c,
                    (math.sin(phis[0]), math.sin(phis[1])), (math.cos(phis[0]), math.cos(phis[1])),
                    (dphis[0], dphis[1]), (ddphis[0], ddphis[1]),
                    (dpsis[0], dpsis[1]), (ddpsis[0], ddpsis[1]), M[0], M[1], M[2])
    out = np.empty(3)
    out[0] = x
    out[1] = y
    out[2] = z
    return out


@numba.njit(cache=True)
def gimbal_law(kind, lp, t, phi_s, dphi_s, w1):
    """Gimbal-2 angle φ (rad), rate φ̇ (rad/s) and acceleration φ̈ (rad/s²) at time t (s).

    ``kind``/``lp`` come from ``mfmlab.control`` (``law.packed()``). For ``LAW_FEEDBACK`` the
    angle and rate are the integrated states (phi_s, dphi_s) and φ̈ is the servo's response.
    """
    if kind == LAW_SINE:
        A = lp[0]
        om = 2.0 * math.pi / lp[1]
        arg = om * t + lp[2]
        return A * math.sin(arg), A * om * math.cos(arg), -A * om * om * math.sin(arg)  # eq 108
    if kind == LAW_PIECEWISE:
        period = lp[0]
        n = int(lp[1])
        tau = t
        if period > 0.0:
            tau = t - period * math.floor(t / period)
        k = 0
        for i in range(n):
            if lp[2 + i] <= tau:
                k = i
        t0 = lp[2 + k]
        rate = lp[2 + n + k]
        phi0 = lp[2 + 2 * n + k]
        return phi0 + rate * (tau - t0), rate, 0.0
    if kind == LAW_FEEDBACK:
        K = lp[0]
        kc = lp[1]
        rate_max = lp[2]
        phi_max = lp[3]
        tau_s = lp[4]
        cmd = K * w1 - kc * phi_s  # φ̇_cmd = K ω1 − k_c φ
        if cmd > rate_max:
            cmd = rate_max
        elif cmd < -rate_max:
            cmd = -rate_max
        if (phi_s >= phi_max and cmd > 0.0) or (phi_s <= -phi_max and cmd < 0.0):
            cmd = 0.0
        return phi_s, dphi_s, (cmd - dphi_s) / tau_s  # servo: φ̈ = (φ̇_cmd − φ̇)/τ
    # LAW_RAMP
    return lp[0] + lp[1] * (t - lp[2]), lp[1], 0.0


@numba.njit(cache=True)
def _moment(t, w0, w1, w2, r20, r21, hp, waves):
    # righting −Δg(GM_T R₃₂, −GM_L R₃₁, 0) + damping + waves, barge axes, N·m
    m0 = -hp[0] * r21 - hp[2] * w0 - hp[3] * w0 * abs(w0)  # −ΔgGM_T cosθ sinφ − B1 ω1 − B2 ω1|ω1|
    m1 = hp[1] * r20 - hp[4] * w1  # −ΔgGM_L sinθ − B1θ ω2
    m2 = -hp[5] * w2
    for i in range(waves.shape[0]):
        cth = math.cos(waves[i, 2] * t + waves[i, 3])
        m0 += waves[i, 0] * cth  # wave roll moment Σ A_i cos(ω_i t + ε_i)
        m1 += waves[i, 1] * cth
    return m0, m1, m2


@numba.njit(cache=True)
def external_moment(t, w, R, hp, waves):
    """Hydro moment about G in barge axes (N·m): righting + damping + waves (``mfmlab.seakeeping``)."""
    m0, m1, m2 = _moment(t, w[0], w[1], w[2], R[2, 0], R[2, 1], hp, waves)
    return np.array([m0, m1, m2])


@numba.njit(cache=True)
def _rhs(t, w0, w1, w2, r20, r21, phi_s, dphi_s, kind, lp, J0, gp, hp, waves):
    phi, dphi, ddphi = gimbal_law(kind, lp, t, phi_s, dphi_s, w0)
    sg = gp[6]  # −1: φ4 = −φ2 and ψ̇5 = −ψ̇3 (mirrored pair)
    m0, m1, m2 = _moment(t, w0, w1, w2, r20, r21, hp, waves)
    s = math.sin(phi)
    co = math.cos(phi)  # sin(sg φ) = sg sin φ, cos(sg φ) = cos φ for sg = ±1
    a0, a1, a2 = _wdot(w0, w1, w2, J0, gp[0], gp[1], gp[2], gp[3], gp[4],
                       (s, sg * s), (co, co), (dphi, sg * dphi), (ddphi, sg * ddphi),
                       (gp[5], sg * gp[5]), (gp[7], sg * gp[7]), m0, m1, m2)
    return a0, a1, a2, dphi, ddphi


@numba.njit(cache=True)
def rhs(t, w, R, phi_s, dphi_s, kind, lp, J0, gp, hp, waves):
    """(ω̇, φ̇, φ̈) for the mirrored (gp[6] = −1) or parallel (+1) gyro pair at time t (s)."""
    a0, a1, a2, dphi, ddphi = _rhs(t, w[0], w[1], w[2], R[2, 0], R[2, 1], phi_s, dphi_s, kind, lp,
                                   J0, gp, hp, waves)
    return np.array([a0, a1, a2]), dphi, ddphi


@numba.njit(cache=True)
def _row_times_exp(r0, r1, r2, t0, t1, t2):
    # rᵀ exp(θ̂) = (exp(−θ̂) r)ᵀ = r − a θ×r + b θ×(θ×r)  (Rodrigues, eq 105 corrected)
    th2 = t0 * t0 + t1 * t1 + t2 * t2
    if th2 < 1e-6:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    c0 = t1 * r2 - t2 * r1
    c1 = t2 * r0 - t0 * r2
    c2 = t0 * r1 - t1 * r0
    d0 = t1 * c2 - t2 * c1
    d1 = t2 * c0 - t0 * c2
    return r0 - a * c0 + b * d0, r1 - a * c1 + b * d1


@numba.njit(cache=True)
def _right_multiply_exp(R, t0, t1, t2):
    """R ← R·exp(θ̂) in place, with the same Rodrigues coefficients as ``frames.exp_so3_jit`` (eq 105
    corrected); fused so the hot loop allocates nothing (tests check it equals R @ exp_so3_jit(θ))."""
    th2 = t0 * t0 + t1 * t1 + t2 * t2
    if th2 < 1e-6:  # θ < 1e-3 rad: Taylor series, as frames.exp_so3
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    # E = I + a Θ + b Θ², Θ = hat(θ); Θ² = θθᵀ − |θ|² I
    e00 = 1.0 + b * (t0 * t0 - th2)
    e11 = 1.0 + b * (t1 * t1 - th2)
    e22 = 1.0 + b * (t2 * t2 - th2)
    e01 = -a * t2 + b * t0 * t1
    e10 = a * t2 + b * t0 * t1
    e02 = a * t1 + b * t0 * t2
    e20 = -a * t1 + b * t0 * t2
    e12 = -a * t0 + b * t1 * t2
    e21 = a * t0 + b * t1 * t2
    for i in range(3):
        r0 = R[i, 0]
        r1 = R[i, 1]
        r2 = R[i, 2]
        R[i, 0] = r0 * e00 + r1 * e10 + r2 * e20
        R[i, 1] = r0 * e01 + r1 * e11 + r2 * e21
        R[i, 2] = r0 * e02 + r1 * e12 + r2 * e22


@numba.njit(cache=True)
def _dexpinv(th0, th1, th2, w0, w1, w2):
    # R = R_n exp(θ̂), Ṙ = R ω̂ (body-frame ω, right trivialisation) ⇒ θ̇ = dexp⁻¹_{−θ}(ω)
    #   ≈ ω + ½ θ×ω + (1/12) θ×(θ×ω), enough for 4th order (Munthe-Kaas 1998)
    c0 = th1 * w2 - th2 * w1
    c1 = th2 * w0 - th0 * w2
    c2 = th0 * w1 - th1 * w0
    d0 = th1 * c2 - th2 * c1
    d1 = th2 * c0 - th0 * c2
    d2 = th0 * c1 - th1 * c0
    return w0 + 0.5 * c0 + d0 / 12.0, w1 + 0.5 * c1 + d1 / 12.0, w2 + 0.5 * c2 + d2 / 12.0


@numba.njit(cache=True)
def _status(w0, w1, w2, phi, dphi, wmax):
    # 0 = fine; 1..3 = ω component out of range / not finite; 4 = φ; 5 = φ̇
    if not (abs(w0) <= wmax):
        return 1
    if not (abs(w1) <= wmax):
        return 2
    if not (abs(w2) <= wmax):
        return 3
    if not math.isfinite(phi):
        return 4
    if not math.isfinite(dphi):
        return 5
    return 0


@numba.njit(cache=True)
def integrate(w0, R0, phi0, dphi0, t0, dt, n_steps, every, kind, lp, J0, gp, hp, waves, rot_mode, wmax):
    """Fixed-step RK4 + exp-map integration; returns (t, ω, R, φ, φ̇, status, fail_time).

    RK4 on (ω, φ, φ̇) and on the rotation vector θ of the step (RKMK4: θ̇ = dexp⁻¹_{−θ} ω, θ(t_n) = 0),
    then R_{n+1} = R_n exp(θ̂) (eq 104 generalised; exp by the corrected eq 105, frames.exp_so3_jit).
    ``rot_mode = 1``: eq 104 as printed, θ = Δt (ω_n + ω_{n+1})/2. Output every ``every`` steps
    (first row = initial state). ``status`` 0 = ok, 1–3 = |ω_i| > wmax or not finite, 4/5 =
    φ/φ̇ not finite; rows after the failure are not returned.
    """
    n_out = n_steps // every + 1
    T = np.empty(n_out)
    W = np.empty((n_out, 3))
    RR = np.empty((n_out, 3, 3))
    P = np.empty(n_out)
    PD = np.empty(n_out)
    x0 = w0[0]
    x1 = w0[1]
    x2 = w0[2]
    R = R0.copy()
    ps = phi0
    pd = dphi0
    feedback = kind == LAW_FEEDBACK
    if not feedback:
        ps, pd, _ = gimbal_law(kind, lp, t0, ps, pd, x0)
    T[0] = t0
    W[0, 0] = x0
    W[0, 1] = x1
    W[0, 2] = x2
    RR[0] = R
    P[0] = ps
    PD[0] = pd
    j = 1
    h2 = 0.5 * dt
    th = np.empty(3)
    # a piecewise law's rate switch on a step boundary belongs to the next step: evaluate the last
    # stage just before it (left limit), so steps aligned with the switches stay 4th-order accurate
    eps4 = 1e-9 * dt if kind == LAW_PIECEWISE else 0.0
    for i in range(n_steps):
        t = t0 + i * dt
        t4 = t + dt - eps4
        b0 = R[2, 0]
        b1 = R[2, 1]
        b2 = R[2, 2]
        # stage 1 (θ = 0)
        k1a, k1b, k1c, k1p, k1d = _rhs(t, x0, x1, x2, b0, b1, ps, pd, kind, lp, J0, gp, hp, waves)
        q1a, q1b, q1c = x0, x1, x2
        # stage 2
        ya, yb, yc = x0 + h2 * k1a, x1 + h2 * k1b, x2 + h2 * k1c
        ta, tb, tc = h2 * q1a, h2 * q1b, h2 * q1c
        s20, s21 = _row_times_exp(b0, b1, b2, ta, tb, tc)
        k2a, k2b, k2c, k2p, k2d = _rhs(t + h2, ya, yb, yc, s20, s21, ps + h2 * k1p, pd + h2 * k1d,
                                       kind, lp, J0, gp, hp, waves)
        q2a, q2b, q2c = _dexpinv(ta, tb, tc, ya, yb, yc)
        # stage 3
        ya, yb, yc = x0 + h2 * k2a, x1 + h2 * k2b, x2 + h2 * k2c
        ta, tb, tc = h2 * q2a, h2 * q2b, h2 * q2c
        s20, s21 = _row_times_exp(b0, b1, b2, ta, tb, tc)
        k3a, k3b, k3c, k3p, k3d = _rhs(t + h2, ya, yb, yc, s20, s21, ps + h2 * k2p, pd + h2 * k2d,
                                       kind, lp, J0, gp, hp, waves)
        q3a, q3b, q3c = _dexpinv(ta, tb, tc, ya, yb, yc)
        # stage 4
        ya, yb, yc = x0 + dt * k3a, x1 + dt * k3b, x2 + dt * k3c
        ta, tb, tc = dt * q3a, dt * q3b, dt * q3c
        s20, s21 = _row_times_exp(b0, b1, b2, ta, tb, tc)
        k4a, k4b, k4c, k4p, k4d = _rhs(t4, ya, yb, yc, s20, s21, ps + dt * k3p, pd + dt * k3d,
                                       kind, lp, J0, gp, hp, waves)
        q4a, q4b, q4c = _dexpinv(ta, tb, tc, ya, yb, yc)
        f = dt / 6.0
        n0 = x0 + f * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)  # RK4 on ω
        n1 = x1 + f * (k1b + 2.0 * k2b + 2.0 * k3b + k4b)
        n2 = x2 + f * (k1c + 2.0 * k2c + 2.0 * k3c + k4c)
        if rot_mode == 1:
            th[0] = dt * 0.5 * (x0 + n0)  # eq 104 as printed: Δt ω(t + Δt/2)
            th[1] = dt * 0.5 * (x1 + n1)
            th[2] = dt * 0.5 * (x2 + n2)
            R = R @ exp_so3_jit(th)  # R(t+Δt) = R(t) exp(Δt ω̂(t+Δt/2)) (eq 104)
        else:
            # θ = ∫ω dt (RKMK4); R(t+Δt) = R(t) exp(θ̂) (eq 104 generalised), in place
            _right_multiply_exp(R, f * (q1a + 2.0 * q2a + 2.0 * q3a + q4a), f * (q1b + 2.0 * q2b + 2.0 * q3b + q4b),
                                f * (q1c + 2.0 * q2c + 2.0 * q3c + q4c))
        x0, x1, x2 = n0, n1, n2
        if feedback:
            ps += f * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
            pd += f * (k1d + 2.0 * k2d + 2.0 * k3d + k4d)
        else:
            ps, pd, _ = gimbal_law(kind, lp, t + dt, ps, pd, x0)
        bad = _status(x0, x1, x2, ps, pd, wmax)
        if bad:
            return T[:j], W[:j], RR[:j], P[:j], PD[:j], bad, t + dt
        if (i + 1) % every == 0:
            T[j] = t0 + (i + 1) * dt
            W[j, 0] = x0
            W[j, 1] = x1
            W[j, 2] = x2
            RR[j] = R
            P[j] = ps
            PD[j] = pd
            j += 1
    return T[:j], W[:j], RR[:j], P[:j], PD[:j], 0, t0 + n_steps * dt


@numba.njit(cache=True)
def rhs_ivp(t, y, kind, lp, J0, gp, hp, waves):
    """First-order RHS for ``solve_ivp``: y = (ω(3), R row-major(9), φ, φ̇); Ṙ = R ω̂ (eq 103)."""
    w = y[0:3].copy()
    R = y[3:12].copy().reshape((3, 3))
    wd, dphi, ddphi = rhs(t, w, R, y[12], y[13], kind, lp, J0, gp, hp, waves)
    W = np.zeros((3, 3))
    W[0, 1] = -w[2]
    W[0, 2] = w[1]
    W[1, 0] = w[2]
    W[1, 2] = -w[0]
    W[2, 0] = -w[1]
    W[2, 1] = w[0]
    Rd = R @ W  # Ṙ = R ω̂ (eq 103)
    out = np.empty(14)
    out[0:3] = wd
    out[3:12] = Rd.reshape(9)
    if kind == LAW_FEEDBACK:
        out[12] = dphi
        out[13] = ddphi
    else:
        out[12] = 0.0  # open-loop laws are evaluated directly, not integrated
        out[13] = 0.0
    return out
