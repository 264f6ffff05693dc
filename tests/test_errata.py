"""One test per erratum of ERRATA.md: the printed form (mfmlab.errata) fails an independent truth,
the corrected form passes it."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mfmlab import errata
from mfmlab.frames import exp_so3, frame, inverse, rot_y, rot_z, rotation_update, skew, euler_zyx
from mfmlab.multibody import compile_tree, gyro_barge_tree
from mfmlab.multibody.reduced import omega_dot_reduced

SEED = 105
J = errata.thesis_inertias("corrected")


@pytest.fixture(scope="module")
def barge():
    return compile_tree(gyro_barge_tree())


def test_table_lists_every_erratum_once():
    """table() has the four columns and one row per equation of ERRATA."""
    t = errata.table()
    assert list(t.columns) == ["equation", "printed", "correct", "how_found"]
    assert len(t) == len(errata.ERRATA) and t["equation"].is_unique


def test_eq105_printed_exponential_is_not_a_rotation():
    """Eq 105 as printed is symmetric, so not orthogonal and ≠ scipy's rotation (error > 0.1);
    the corrected Rodrigues form equals scipy to 1e-12."""
    w = np.array([0.4, -0.7, 0.2])
    truth = Rotation.from_rotvec(w).as_matrix()
    P = errata.exp_so3_printed(w)
    assert np.abs(P.T @ P - np.eye(3)).max() > 0.1 and np.abs(P - truth).max() > 0.1
    assert np.abs(exp_so3(w) - truth).max() < 1e-12


def truth_rows(eom, omega, omega_dot, phi, phid, psid, moment):
    """Rows 4–6 of the full eq 80 (M* u̇ + N*u − F*) of the compiled gyro barge for mirrored gyros,
    barge not translating (eq 91), constant gimbal and rotor rates."""
    q, u = eom.make_state(angles=(-phi, phi, 0.3, -1.1), omega=omega, rates=(-phid, phid, -psid, psid))
    ud = np.zeros(eom.n)
    ud[3:6] = omega_dot
    return (eom.mass_matrix(q) @ ud + eom.rhs_terms(q, u, moment=moment))[3:6]


@pytest.mark.parametrize("name", errata.REDUCED_ERRATA)
def test_eqs_100_to_102_each_printed_slip_breaks_agreement(barge, name):
    """With every other erratum of eqs 100–102 corrected, keeping the printed form of ``name`` makes
    the rows differ from the full eq 80 by > 1e-6 N·m at a generic state; correcting it too gives
    agreement to 1e-12 N·m (thesis parameters, eqs 106–107 corrected)."""
    rng = np.random.default_rng(SEED)
    w, wd, M = rng.normal(size=3) * 0.3, rng.normal(size=3), rng.normal(size=3) * 0.05
    phi, phid, psid = 0.37, 2.3, 1100.0
    want = truth_rows(barge, w, wd, phi, phid, psid, M)
    others = set(errata.REDUCED_ERRATA) - {name}
    kw = dict(J_barge=J["J_barge"], J_gimbal=J["J_gimbal"], J_rotor=J["J_rotor"], moment=M)
    printed = errata.reduced_rows_printed(w, wd, phi, phid, psid, fix=others, **kw)
    fixed = errata.reduced_rows_printed(w, wd, phi, phid, psid, fix=errata.REDUCED_ERRATA, **kw)
    assert np.abs(printed - want).max() > 1e-6, f"the printed {name} should disagree"
    assert np.abs(fixed - want).max() < 1e-12


def _peak_roll(J_, t_end=2.0, dt=1e-3):
    """RK4 of the corrected eqs 100–102 from rest, φ = A_g sin(2πt/T_g) (eq 108), A_g = 0.3 rad,
    T_g = 1 s, ψ̇ = 1100 rad/s; attitude by eq 104. Returns (max |ω1| rad/s, max |roll| deg)."""
    A, T, psid = 0.3, 1.0, 1100.0
    w, R = np.zeros(3), np.eye(3)
    f = lambda t, w: omega_dot_reduced(w, A * math.sin(2 * math.pi * t / T), A * 2 * math.pi / T * math.cos(2 * math.pi * t / T),
                                       psid, J_barge=J_["J_barge"], J_gimbal=J_["J_gimbal"], J_rotor=J_["J_rotor"])
    wmax = rmax = 0.0
    for i in range(int(round(t_end / dt))):
        t = i * dt
        k1 = f(t, w)
        k2 = f(t + dt / 2, w + dt / 2 * k1)
        k3 = f(t + dt / 2, w + dt / 2 * k2)
        k4 = f(t + dt, w + dt * k3)
        w_new = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        R = rotation_update(R, 0.5 * (w + w_new), dt)  # eq 104 with the mid-step ω
        w = w_new
        wmax, rmax = max(wmax, abs(w[0])), max(rmax, abs(math.degrees(euler_zyx(R)[0])))
    return wmax, rmax


def test_eqs_106_107_units_reproduce_section_10_3_only_when_barge_is_kg_m2():
    """Section 10.3: 'angular velocities up to 0.08 rad/s and roll angles up to 1.6 degrees'. With the
    gimbal/rotor in kg·mm² and the barge in kg·m², RK4 of eqs 100–102 gives peak ω1 within 0.08 ± 0.01
    rad/s and peak roll within 1.6 ± 0.2°, and the roll first integral 2J_rψ̇ sin A_g / J1,total agrees
    with the simulated peak to 1 %. Reading all of eqs 106–107 in kg·mm² gives a peak ω1 > 100 rad/s."""
    wmax, rmax = _peak_roll(J)
    assert abs(wmax - 0.08) < 0.01 and abs(rmax - 1.6) < 0.2, (wmax, rmax)
    J1tot = J["J_barge"][0] + 2 * J["J_gimbal"] + J["J_rotor"] * (1 + math.sin(0.3) ** 2)
    assert abs(2 * J["J_rotor"] * 1100 * math.sin(0.3) / J1tot - wmax) < 0.01 * wmax
    P = errata.thesis_inertias("printed")
    J1p = P["J_barge"][0] + 2 * P["J_gimbal"] + P["J_rotor"] * (1 + math.sin(0.3) ** 2)
    assert 2 * P["J_rotor"] * 1100 * math.sin(0.3) / J1p > 100.0


def test_eqs_32_46_47_printed_identities_fail():
    """Rᵀ ω̂ R = (Rᵀω)^ holds to 1e-14; the printed right sides ω̂ (eqs 46–47) and Rᵀω̂ (eq 32) are off by > 0.1."""
    rng = np.random.default_rng(SEED)
    R = Rotation.random(random_state=rng).as_matrix()
    w = rng.normal(size=3)
    lhs = R.T @ skew(w) @ R
    assert np.abs(lhs - skew(R.T @ w)).max() < 1e-14
    assert np.abs(lhs - errata.eq46_printed(R, w)).max() > 0.1
    assert np.abs(lhs - errata.eq47_printed(R, w)).max() > 0.1
    assert np.abs(lhs - errata.eq32_printed(R, w)).max() > 0.1


def test_eq40_printed_composition_fails(barge):
    """E^(Σ) from the compiled forward kinematics equals E^(β)E^(Σ/β) (1e-14) but not the printed E^(Σ)E^(Σ/β)."""
    q, _ = barge.make_state(R=Rotation.from_rotvec([0.2, 0.1, -0.3]).as_matrix(), x=(1, 2, 3), angles=(0.4, -0.4, 0.9, 0.1))
    P = barge.poses(q)
    E_rel = frame(rot_z(0.9), (0, 0, 0))
    E_gim, E_rot = frame(*P["gimbal2"]), frame(*P["rotor3"])
    assert np.abs(E_gim @ E_rel - E_rot).max() < 1e-14
    assert np.abs(errata.eq40_printed(E_rot, E_rel) - E_rot).max() > 0.1


def test_eqs_41_42_printed_drop_the_gimbal_offset():
    """With a gimbal offset s^(β/1) ≠ 0 (eq 19), the printed E^(Σ)⁻¹ (eq 41) and Ė^(Σ) (eq 42) differ from
    numpy's inverse and a central difference (h = 1e-6 s) by > 1e-3; the corrected forms agree to 1e-8."""
    rng = np.random.default_rng(SEED)
    R1 = Rotation.random(random_state=rng).as_matrix()
    x1, s, xd, w = rng.normal(size=(4, 3))
    phi, phid, psi, psid = 0.3, 0.7, 1.2, 5.0

    def E_sigma(t):
        R1t = R1 @ exp_so3(t * w)
        return frame(R1t @ rot_y(phi + t * phid) @ rot_z(psi + t * psid), x1 + t * xd + R1t @ s)

    E = E_sigma(0.0)
    printed_inv = errata.eq41_printed(R1, rot_y(phi), rot_z(psi), x1)
    assert np.abs(printed_inv - np.linalg.inv(E)).max() > 1e-3
    assert np.abs(inverse(E) - np.linalg.inv(E)).max() < 1e-12
    h = 1e-6
    Ed = (E_sigma(h) - E_sigma(-h)) / (2 * h)
    R1d = R1 @ skew(w)
    Rgd = rot_y(phi) @ skew([0, phid, 0])
    Rrd = rot_z(psi) @ skew([0, 0, psid])
    printed_d = errata.eq42_printed(R1d, rot_y(phi), rot_z(psi), R1, Rgd, Rrd, xd)
    assert np.abs(printed_d - Ed).max() > 1e-3
    corrected = printed_d.copy()
    corrected[:3, 3] = xd + R1d @ s
    assert np.abs(corrected - Ed).max() < 1e-8


def test_eq34_printed_gimbal_velocity_drops_the_offset():
    """With a gimbal offset s^(2/1) ≠ 0, B·u of the compiled tree gives the gimbal CG velocity
    ẋ^(1) + R^(1)(ω^(1) × s) (eq 30, to 1e-14); the printed eq 34 (ẋ^(1) alone) is off by > 0.01 m/s."""
    s = np.array([0.3, -0.1, 0.2])
    eom = compile_tree(gyro_barge_tree(gimbal_offset=tuple(s)))
    R = Rotation.from_rotvec([0.2, -0.3, 0.1]).as_matrix()
    xd, w = np.array([0.5, 0.1, -0.2]), np.array([0.1, 0.4, -0.3])
    q, u = eom.make_state(R=R, xdot=xd, omega=w, angles=(0.3, -0.3, 0.0, 0.0))
    v_gimbal = eom.body_velocities(q, u)[1, :3]
    assert np.abs(v_gimbal - (xd + R @ np.cross(w, s))).max() < 1e-14
    assert np.abs(v_gimbal - errata.eq34_printed(xd, R, w, s)).max() > 0.01


def test_eq56_printed_momentum_misses_a_spinning_rotor(barge):
    """A barge at rest with its rotors spinning at ±1100 rad/s, gimbals at 0: each rotor has angular
    momentum J3 ψ̇ (eq 56 with ω) ≠ 0, the printed J ẋ_C is 0. Truth: CompiledEOM.angular_momentum
    of a single spinning rotor (rotor 5 held still) is J3·1100 kg·m²/s to 1e-12."""
    q, u = barge.make_state(rates=(0, 0, 1100.0, 0.0))
    H = barge.angular_momentum(q, u)
    Jr = np.diag([37.22e-6, 37.22e-6, 74.44e-6])
    w_rotor = np.array([0, 0, 1100.0])
    assert np.abs(H - Jr @ w_rotor).max() < 1e-12
    assert np.abs(errata.eq56_printed(Jr, np.zeros(3)) - H).max() > 0.05


def test_eqs_89_90_equal_gyros_would_yaw_the_barge(barge):
    """Fig 24 shows ω3 = 0. With the gyros mirrored (φ4 = −φ2, ψ̇5 = −ψ̇3) the full eq 80 gives
    ω̇3 = 0 (to 1e-15 rad/s²) for a barge at rest; with the printed equal rates ω̇3 ≠ 0 (> 1e-3)."""
    phi, phid, psid = 0.2, 1.5, 1100.0
    pr = errata.gyro_motion_printed(phi, phid, psid)
    bad = barge.barge_response(np.eye(3), (0, 0, 0), pr["angles"], pr["rates"], np.zeros(4))["omega_dot"]
    good = barge.barge_response(np.eye(3), (0, 0, 0), (phi, -phi, 0, 0), (phid, -phid, psid, -psid),
                                np.zeros(4))["omega_dot"]
    assert abs(bad[2]) > 1e-3
    assert abs(good[2]) < 1e-15 and abs(good[0]) > 0.1


def test_eq96_printed_rate_names_the_wrong_coordinate():
    """Eq 50's 10th essential velocity belongs to body 5, a rotor spinning about e3 (a ψ); the printed
    eq 96 multiplies N*_{4,10} by φ̇^(5), a precession symbol (about e2)."""
    tree = gyro_barge_tree()
    axes = [tree.body(n).joint.axis for n in tree.joints()]
    kind = {"phi": 2, "psi": 3}

    def consistent(names):
        return [kind[n[:3]] for n in names] == axes

    assert not consistent(errata.eq96_printed_names())
    assert consistent(["phidot2", "phidot4", "psidot3", "psidot5"])


def test_eq18_printed_velocity_is_a_position():
    """ṙ_c = e^I ẋ_c: a central difference of r(t) = x0 + t v equals v (1e-9), not x (printed eq 18)."""
    x0, v = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.2])
    r = lambda t: x0 + t * v
    rd = (r(1e-6) - r(-1e-6)) / 2e-6
    assert np.abs(rd - v).max() < 1e-9
    assert np.abs(rd - r(0.0)).max() > 0.1


# --- Tables and prose (ERRATA.md, last section): checked against the thesis's own tables ------

def test_tables_table1_dir1_wavelength():
    """Table 1 DIR1 prints L = 30 m for Tp = 5 s; deep water gTp²/2π = 39.0 m (abs 0.1 m), while every
    other printed L of Tables 1–2 agrees with gTp²/2π within 1 m."""
    from mfmlab.io.tables import load

    g = 9.81  # m/s^2
    for n in (1, 2):
        for _, r in load(n).iterrows():
            deep = g * r["tp_full_s"] ** 2 / (2 * math.pi)
            if n == 1 and r["direction"] == "DIR1":
                assert r["l_full_m"] == 30 and abs(deep - 39.0) < 0.1
            else:
                assert abs(r["l_full_m"] - deep) < 1.0, (n, r["direction"], r["l_full_m"], deep)


def test_tables_roll_deviation_claim():
    """§10.2.3 says all roll deviations are below 33 %: true for DIR1 (Tables 7, 8, 13, 14, 19), false for
    DIR2, where Table 15 prints 179 %."""
    from mfmlab.io.tables import load

    roll = lambda n: load(n).query("quantity == 'Roll'")["deviation_pct"].max()  # noqa: E731
    assert max(roll(n) for n in (7, 8, 13, 14, 19)) <= 33
    assert roll(15) == 179 and max(roll(n) for n in (9, 10, 15, 16)) > 33


def test_tables_bilge_headings():
    """Tables 25–27 give headings 90° and 30°, but §9.1.2 says the bilge-keel analyses were in DIR1 (90°) and
    DIR3 (0°): the printed 30° is DIR2's heading."""
    from mfmlab.io.tables import load

    for n in (25, 26, 27):
        assert sorted(load(n)["heading_deg"]) == [30, 90]
    assert load(9)["heading_deg"].iloc[0] == 30 and load(11)["heading_deg"].iloc[0] == 0
