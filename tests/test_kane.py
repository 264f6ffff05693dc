"""MFM (eq 80 from mfmlab.multibody) against an independent Kane derivation (mfmlab.kane,
sympy.physics.mechanics.KanesMethod): mass matrix M* (eq 93) and forcing −(N*u − F*) (eqs 94–95)."""
from __future__ import annotations

import numpy as np
import pytest

from mfmlab.frames import from_euler_zyx
from mfmlab.kane import kane_model
from mfmlab.multibody import BodyTree, Free, Revolute, compile_tree, gyro_barge_tree

SEED = 1917


def small_chain() -> BodyTree:
    """A 3-body chain with full inertias, all three joint axes and non-zero offsets."""
    t = BodyTree(g=9.81)
    t.add("base", mass=4.0, inertia=[[2.0, 0.1, -0.2], [0.1, 3.0, 0.3], [-0.2, 0.3, 4.0]], joint=Free())
    t.add("arm", parent="base", mass=1.5, inertia=[[0.4, 0.05, 0], [0.05, 0.5, 0.02], [0, 0.02, 0.3]],
          joint=Revolute(axis=1, offset=(0.2, -0.1, 0.3)))
    t.add("hand", parent="arm", mass=0.7, inertia=[0.1, 0.2, 0.15], joint=Revolute(axis=3, offset=(0.0, 0.4, -0.1)))
    return t


CASES = {
    "gyro-barge-offset": lambda: gyro_barge_tree(gimbal_offset=(0.12, 0.05, 0.08), gimbal_offset_2=(-0.1, -0.04, 0.09)),
    "chain-3": small_chain,
}


@pytest.fixture(scope="module", params=list(CASES))
def pair(request):
    tree = CASES[request.param]()
    return compile_tree(tree), kane_model(tree), request.param


def test_mfm_equals_kane_at_100_random_states(pair):
    """At 100 random states (random attitude, joint angles, velocities, external force and moment on
    the root and joint torques), M*_MFM = M_Kane and −(N*u − F*)_MFM = f_Kane to 1e-10 relative
    (max abs difference / max abs entry)."""
    eom, kane, _ = pair
    rng = np.random.default_rng(SEED)
    nj = len(eom.joints)
    worst_m = worst_f = 0.0
    for _ in range(100):
        ang = rng.uniform(-1.4, 1.4, 3) * [np.pi / 1.4, 1.0, np.pi / 1.4]
        th = rng.uniform(-np.pi, np.pi, nj)
        u = rng.normal(size=eom.n) * np.r_[np.ones(6), np.full(nj, 5.0)]
        F, M, tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=nj)
        q, _ = eom.make_state(x=rng.normal(size=3), R=from_euler_zyx(*ang), angles=th)
        Mm, Mk = eom.mass_matrix(q), kane.mass_matrix(ang, th)
        fm = -eom.rhs_terms(q, u, tau=tau, force=F, moment=M)
        fk = kane.forcing(ang, th, u, F, M, tau)
        worst_m = max(worst_m, np.abs(Mm - Mk).max() / np.abs(Mk).max())
        worst_f = max(worst_f, np.abs(fm - fk).max() / np.abs(fk).max())
    assert worst_m < 1e-10, f"mass matrices differ by {worst_m:.2e} (relative)"
    assert worst_f < 1e-10, f"forcing differs by {worst_f:.2e} (relative)"


def test_kane_would_catch_a_wrong_inertia(pair):
    """The cross-check is sensitive: changing one rotor/arm inertia entry by 1 % makes M* differ
    from Kane's by far more than the 1e-10 tolerance."""
    _, kane, name = pair
    tree = CASES[name]()  # a fresh copy: the fixture's tree stays untouched
    b = tree.bodies[-1]
    b.inertia = b.inertia + np.diag([0.01 * b.inertia[0, 0], 0.0, 0.0])
    wrong = compile_tree(tree)
    q, _ = wrong.make_state(R=from_euler_zyx(0.1, 0.2, 0.3), angles=np.full(len(wrong.joints), 0.4))
    Mk = kane.mass_matrix((0.1, 0.2, 0.3), np.full(len(wrong.joints), 0.4))
    assert np.abs(wrong.mass_matrix(q) - Mk).max() / np.abs(Mk).max() > 1e-8
