"""Tests of mfmlab.frames (thesis eqs 1–49, 103–105) against scipy, closed forms and round trips."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from mfmlab import frames as F

RNG_SEED = 20170614


def _rotvecs(n: int, max_angle: float = math.pi, seed: int = RNG_SEED) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    angles = rng.uniform(0.0, max_angle, size=n)
    angles[:5] = [0.0, 1e-9, 1e-5, 9.99e-4, 1.001e-3]  # the small-angle series and its switch-over
    return axes * angles[:, None]


def test_skew_cross_product_and_unskew():
    """ŵ a = w × a (eq 15) and unskew(skew(w)) = w, to 1e-15 absolute."""
    rng = np.random.default_rng(RNG_SEED)
    for w, a in rng.normal(size=(20, 2, 3)):
        assert np.allclose(F.skew(w) @ a, np.cross(w, a), atol=1e-15, rtol=0)
        assert np.array_equal(F.unskew(F.skew(w)), w)


def test_elementary_rotations_match_scipy_and_eqs_21_36():
    """rot_y is eq 21, rot_z is eq 36 (printed matrices); all three match scipy to 1e-15."""
    a = 0.7
    eq21 = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    eq36 = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    assert np.allclose(F.rot_y(a), eq21, atol=1e-15)
    assert np.allclose(F.rot_z(a), eq36, atol=1e-15)
    for fn, ax in ((F.rot_x, "x"), (F.rot_y, "y"), (F.rot_z, "z")):
        assert np.allclose(fn(a), Rotation.from_euler(ax, a).as_matrix(), atol=1e-15)


@pytest.mark.parametrize("exp", [F.exp_so3, F.exp_so3_jit], ids=["python", "numba"])
def test_exp_so3_orthogonal_and_matches_scipy(exp):
    """exp_so3 (Rodrigues, corrected eq 105): RᵀR = I and det R = 1 to 1e-12; equals scipy's
    Rotation.from_rotvec and scipy.linalg.expm(ŵ) to 1e-12, for 200 random vectors incl. tiny angles."""
    for w in _rotvecs(200, max_angle=3 * math.pi):
        R = exp(np.ascontiguousarray(w))
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12
        assert abs(np.linalg.det(R) - 1.0) < 1e-12
        assert np.abs(R - Rotation.from_rotvec(w).as_matrix()).max() < 1e-12, w
        assert np.abs(R - expm(F.skew(w))).max() < 1e-12, w


def test_log_exp_round_trip_so3():
    """log_so3(exp_so3(w)) = w for |w| < π to 1e-12 (incl. |w| within 1e-6 of π), and
    exp_so3(log_so3(R)) = R to 1e-12 for random R from scipy."""
    for w in _rotvecs(200, max_angle=math.pi - 1e-6):
        assert np.abs(F.log_so3(F.exp_so3(w)) - w).max() < 1e-12 * max(1.0, np.linalg.norm(w)), w
    for R in Rotation.random(100, random_state=RNG_SEED).as_matrix():
        assert np.abs(F.exp_so3(F.log_so3(R)) - R).max() < 1e-12
    w_pi = np.array([0.0, math.pi, 0.0])
    assert np.allclose(np.abs(F.log_so3(F.exp_so3(w_pi))), np.abs(w_pi), atol=1e-12)


def test_exp_se3_matches_expm_and_log_round_trip():
    """exp_se3(ξ) with ξ = (v, w) equals the matrix exponential of ξ̂ = [[ŵ, v], [0, 0]] to 1e-12,
    and log_se3 inverts it to 1e-12."""
    rng = np.random.default_rng(RNG_SEED)
    ws = _rotvecs(100, max_angle=math.pi - 1e-3)
    for w in ws:
        v = rng.normal(size=3)
        xi_hat = np.zeros((4, 4))
        xi_hat[:3, :3] = F.skew(w)
        xi_hat[:3, 3] = v
        E = F.exp_se3(np.concatenate([v, w]))
        assert np.abs(E - expm(xi_hat)).max() < 1e-12
        assert np.abs(F.log_se3(E) - np.concatenate([v, w])).max() < 1e-11


def test_frame_inverse_and_composition():
    """E·E⁻¹ = E⁻¹·E = I to 1e-12 with the closed form of eq 10; inverse equals numpy.linalg.inv."""
    rng = np.random.default_rng(RNG_SEED)
    for R in Rotation.random(50, random_state=RNG_SEED).as_matrix():
        E = F.frame(R, rng.normal(size=3) * 10)
        Ei = F.inverse(E)
        assert np.abs(E @ Ei - np.eye(4)).max() < 1e-12
        assert np.abs(Ei @ E - np.eye(4)).max() < 1e-12
        assert np.abs(Ei - np.linalg.inv(E)).max() < 1e-12


def test_omega_from_finite_difference_of_a_moving_frame():
    """Ω = E⁻¹Ė (eq 13) of E(t) = [[R0 exp(t ŵ), x0 + t u], ...] is [[ŵ, Rᵀu], [0, 0]] (eq 14);
    Ė by a central difference (h = 1e-6 s), tolerance 1e-8."""
    rng = np.random.default_rng(RNG_SEED)
    w, u, x0 = rng.normal(size=(3, 3))
    R0 = Rotation.random(random_state=RNG_SEED).as_matrix()
    E_of = lambda t: F.frame(R0 @ F.exp_so3(t * w), x0 + t * u)
    t, h = 0.3, 1e-6
    Ed = (E_of(t + h) - E_of(t - h)) / (2 * h)
    Om = F.omega(E_of(t), Ed)
    R = E_of(t)[:3, :3]
    assert np.abs(Om[:3, :3] - F.skew(w)).max() < 1e-8
    assert np.abs(Om[:3, 3] - R.T @ u).max() < 1e-8
    assert np.abs(Om[3]).max() < 1e-12


@pytest.mark.parametrize("update", [F.rotation_update, F.rotation_update_jit], ids=["python", "numba"])
def test_rotation_update_is_exact_for_constant_omega(update):
    """Eq 104 with the corrected eq 105: N steps of R ← R exp(Δt ŵ) at constant ω equal
    exp(NΔt ŵ) to 1e-12 and stay orthonormal to 1e-12 after 1000 steps."""
    w = np.array([0.3, -1.1, 0.7])
    R = np.eye(3)
    for _ in range(1000):
        R = update(R, w, 0.01)
    assert np.abs(R - Rotation.from_rotvec(10.0 * w).as_matrix()).max() < 1e-12
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12


def test_euler_zyx_round_trip_and_scipy():
    """euler_zyx inverts R = Rz(yaw)Ry(pitch)Rx(roll) (conventions.md) and matches scipy's
    intrinsic 'ZYX' angles, to 1e-12; the numba twin agrees to 1e-15."""
    rng = np.random.default_rng(RNG_SEED)
    for roll, pitch, yaw in zip(rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)):
        R = F.from_euler_zyx(roll, pitch, yaw)
        got = F.euler_zyx(R)
        assert np.allclose(got, (roll, pitch, yaw), atol=1e-12, rtol=0)
        assert np.allclose(got[::-1], Rotation.from_matrix(R).as_euler("ZYX"), atol=1e-12)
        assert np.allclose(F.euler_zyx_jit(R), got, atol=1e-15, rtol=0)
    # gimbal lock: the angles still reproduce R
    R = F.from_euler_zyx(0.4, math.pi / 2, 1.0)
    assert np.abs(F.from_euler_zyx(*F.euler_zyx(R)) - R).max() < 1e-12


def test_positive_roll_lifts_port_side():
    """conventions.md: positive roll about e1 (bow) lifts the port side (+e2) and puts starboard down."""
    port = F.from_euler_zyx(0.1, 0.0, 0.0) @ np.array([0.0, 1.0, 0.0])
    assert port[2] > 0.0


@pytest.mark.parametrize("bad, words", [
    (np.diag([1.0, 1.0, 1.01]), "R is not orthonormal"),
    (np.diag([1.0, 1.0, -1.0]), "determinant"),
    (np.eye(2), "shape"),
    (np.full((3, 3), np.nan), "NaN"),
])
def test_check_rotation_names_the_argument(bad, words):
    """Non-orthonormal, reflected, mis-shaped or NaN matrices raise ValueError naming the argument."""
    with pytest.raises(ValueError, match=words):
        F.check_rotation(bad, "R")
    with pytest.raises(ValueError, match="R_barge"):
        F.check_rotation(bad, "R_barge")


def test_frame_rejects_bad_input():
    """frame/inverse/skew name the offending argument."""
    with pytest.raises(ValueError, match="x must be a 3-vector"):
        F.frame(np.eye(3), [1.0, 2.0])
    with pytest.raises(ValueError, match="R is not orthonormal"):
        F.frame(2 * np.eye(3), [0, 0, 0])
    E = np.eye(4)
    E[3, 0] = 1.0
    with pytest.raises(ValueError, match="last row"):
        F.inverse(E)
    with pytest.raises(ValueError, match="S is not skew-symmetric"):
        F.unskew(np.eye(3))
    for exp in (F.exp_so3, F.exp_so3_jit):
        with pytest.raises(ValueError, match="w must be a 3-vector"):
            exp(np.zeros(4))
    with pytest.raises(ValueError, match="xi must be a finite 6-vector"):
        F.exp_se3(np.zeros(3))
