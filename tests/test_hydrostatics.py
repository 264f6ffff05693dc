"""Box-barge hydrostatics (thesis eqs 81, 82, 84; section 9.1.1; Tables 3-4) and weight placement (App. B.1)."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from mfmlab.hydro.hydrostatics import Barge, MassItem, compose, mass_properties, place_weights, shell_radii


def _gz_wall_sided_numeric(b: Barge, phi: float) -> float:
    """Righting arm GZ of the heeled box section from the centroid of the clipped polygon (no formula for GM)."""
    B, T = b.beam, b.draft
    # rectangle section, heeled by phi: the waterline through (0, T) keeps the immersed area (wall-sided)
    poly = [(-B / 2, 0.0), (B / 2, 0.0), (B / 2, b.depth), (-B / 2, b.depth)]
    n = np.array([-math.sin(phi), math.cos(phi)])  # upward normal of the heeled waterline

    def below(p):
        return (np.asarray(p) - (0.0, T)) @ n

    out = []
    for i in range(4):
        p, q = np.array(poly[i]), np.array(poly[(i + 1) % 4])
        dp, dq = below(p), below(q)
        if dp <= 0:
            out.append(p)
        if dp * dq < 0:
            out.append(p + (q - p) * dp / (dp - dq))
    x, z = np.array(out).T
    cross = x * np.roll(z, -1) - np.roll(x, -1) * z
    area = cross.sum() / 2
    cb = np.array([((x + np.roll(x, -1)) * cross).sum(), ((z + np.roll(z, -1)) * cross).sum()]) / (6 * area)
    assert area == pytest.approx(B * T, rel=1e-9)  # displacement kept
    g = np.array([0.0, b.KG])
    d = cb - g
    return d[0] * math.cos(phi) + d[1] * math.sin(phi)  # horizontal lever in the earth frame


@pytest.mark.parametrize("lc", ["LC0", "LC1", "LC2"])
def test_gm_eq82_matches_numerical_righting_arm(lc):
    """GM = KB + I/∇ − KG (eq 82) vs GZ(φ)/sin φ of the clipped heeled section at φ = 1e-4 rad (rel 1e-6)
    and vs the wall-sided GZ formula at a larger angle (rel 1e-9)."""
    b = Barge.from_loading_condition(lc)
    phi = 1e-4
    assert _gz_wall_sided_numeric(b, phi) / math.sin(phi) == pytest.approx(b.GM, rel=1e-6)
    # and, before the bilge emerges, the wall-sided formula GZ = sinφ (GM + BM tan²φ / 2) (rel 1e-9)
    phi = 0.8 * math.atan(b.draft / (b.beam / 2))
    assert _gz_wall_sided_numeric(b, phi) == pytest.approx(math.sin(phi) * (b.GM + b.BM * math.tan(phi) ** 2 / 2), rel=1e-9)


def test_displacements_and_drafts_section_911():
    """Section 9.1.1: Δ = 318/596/1164 t; box draft T = Δ/(ρ L B) (rel 1e-12)."""
    for lc, t in (("LC0", 318e3), ("LC1", 596e3), ("LC2", 1164e3)):
        b = Barge.from_loading_condition(lc)
        assert b.displacement == pytest.approx(t, rel=1e-12)
        assert b.draft == pytest.approx(t / (1025 * 50 * 12), rel=1e-12)
        assert b.KB == pytest.approx(b.draft / 2) and b.BM == pytest.approx(12**2 / (12 * b.draft), rel=1e-12)


def test_lc0_period_table4_and_model_scale_table3():
    """LC0 reproduces Table 4 test 16 (4.391 s, by construction: k is backed out of eq 81, abs 1e-9 s);
    at model scale it must give Table 3 test 16, 0.845 s (abs 5e-4 s, the printed rounding)."""
    full = Barge.from_loading_condition("LC0")
    model = Barge.from_loading_condition("LC0", scale="model")
    assert full.natural_roll_period == pytest.approx(4.391, abs=1e-9)
    assert model.natural_roll_period == pytest.approx(0.845, abs=5e-4)
    assert model.displacement == pytest.approx(318e3 * 1000 / (27**3 * 1025), rel=1e-12)  # eq 84
    assert model.rho == 1000.0 and model.scale == "model"


@pytest.mark.parametrize("lc", ["LC0", "LC1", "LC2"])
def test_model_full_froude_consistency(lc):
    """Model vs full: draft, GM, k scale with λ, the period with √λ, the roll inertia with λ⁵ ρ_F/ρ_M (rel 1e-12)."""
    f, m = Barge.from_loading_condition(lc), Barge.from_loading_condition(lc, scale="model")
    for attr in ("draft", "GM", "KG", "k", "BM"):
        assert getattr(f, attr) == pytest.approx(27 * getattr(m, attr), rel=1e-12), attr
    assert f.natural_roll_period == pytest.approx(math.sqrt(27) * m.natural_roll_period, rel=1e-12)
    assert f.roll_inertia == pytest.approx(27**5 * 1.025 * m.roll_inertia, rel=1e-12)
    assert m.to_scale("full").GM == pytest.approx(f.GM, rel=1e-12)


def test_loading_conditions_compose_by_parallel_axes():
    """LC1 = LC0 + 278 t bottom ballast; LC2 adds 568 t feed: KG and k from Σ m z and Σ m(k² + (z−KG)²)."""
    lc0, lc1, lc2 = (Barge.from_loading_condition(x) for x in ("LC0", "LC1", "LC2"))
    h = 278e3 / (1025 * 600)  # m, ballast layer
    kg1 = (318e3 * 5.0 + 278e3 * h / 2) / 596e3
    assert lc1.KG == pytest.approx(kg1, rel=1e-12)
    i1 = 318e3 * (lc0.k**2 + (5.0 - kg1) ** 2) + 278e3 * ((12**2 + h**2) / 12 + (h / 2 - kg1) ** 2)
    assert lc1.roll_inertia == pytest.approx(i1, rel=1e-12)
    assert lc2.KG < lc1.KG < lc0.KG and lc0.GM > lc1.GM > lc2.GM > 0


def test_slab_and_shell_radii_against_numerical_integration():
    """Own radii of gyration of a slab ((B²+h²)/12) and of the box shell vs midpoint-rule integration (rel 1e-4)."""
    B, h = 12.0, 0.45
    n = 400
    y = (np.arange(n) + 0.5) / n * B - B / 2
    z = (np.arange(n) + 0.5) / n * h - h / 2
    Y, Z = np.meshgrid(y, z)
    s = MassItem.slab("s", mass=1.0, z_bottom=0.0, density=1.0 / (50 * B * h), length=50.0, beam=B)
    assert s.k_own == pytest.approx(math.sqrt(np.mean(Y**2 + Z**2)), rel=1e-4) and s.z == pytest.approx(h / 2)
    L, Bb, D = 50.0, 12.0, 10.0
    u = (np.arange(n) + 0.5) / n - 0.5
    pts, wts = [], []
    for (a, b_), fixed in (((L, Bb), ("z", D / 2)), ((L, D), ("y", Bb / 2)), ((Bb, D), ("x", L / 2))):
        U, V = np.meshgrid(u * a, u * b_)
        for sign in (1, -1):
            if fixed[0] == "z":
                p = (U, V, np.full_like(U, sign * fixed[1]))
            elif fixed[0] == "y":
                p = (U, np.full_like(U, sign * fixed[1]), V)
            else:
                p = (np.full_like(U, sign * fixed[1]), U, V)
            pts.append(p)
            wts.append(a * b_ / U.size)
    jxx = sum(w * np.sum(p[1] ** 2 + p[2] ** 2) for p, w in zip(pts, wts))
    jyy = sum(w * np.sum(p[0] ** 2 + p[2] ** 2) for p, w in zip(pts, wts))
    area = 2 * (L * Bb + L * D + Bb * D)
    kxx, kyy = shell_radii(length=L, beam=Bb, depth=D)
    assert kxx == pytest.approx(math.sqrt(jxx / area), rel=1e-4)
    assert kyy == pytest.approx(math.sqrt(jyy / area), rel=1e-4)


def test_compose_two_point_masses():
    """Two equal point masses 2 m apart: KG midway, k = 1 m (exact)."""
    m, kg, k = compose([MassItem(name="a", mass=1.0, z=0.0, k_own=0.0), MassItem(name="b", mass=1.0, z=2.0, k_own=0.0)])
    assert (m, kg, k) == (2.0, 1.0, 1.0)


def test_summary_has_sources_and_units():
    s = Barge.from_loading_condition("LC2").summary()
    assert {"GM", "KG", "k", "natural_roll_period", "draft"} <= set(s.index)
    assert "assumption" in s.loc["KG", "source"] and s.loc["GM", "unit"] == "m"


@pytest.mark.parametrize("bad", ["LC3", "lc 0", "", "light"])
def test_unknown_loading_condition(bad):
    with pytest.raises(ValueError, match="valid: LC0, LC1, LC2"):
        Barge.from_loading_condition(bad)


def test_bad_inputs_named():
    with pytest.raises(ValueError, match="scale"):
        Barge.from_loading_condition("LC0", scale="tank")
    with pytest.raises(ValueError, match="displacement"):
        Barge(length=50, beam=12, depth=10, displacement=-318e3, KG=5.0, k=9.0)
    with pytest.raises(ValueError, match="sink"):
        Barge(length=50, beam=12, depth=10, displacement=7e6, KG=5.0, k=9.0)
    with pytest.raises(ValueError, match="KG"):
        Barge(length=50, beam=12, depth=10, displacement=318e3, KG=11.0, k=9.0)
    with pytest.raises(ValueError, match="not initially stable"):
        _ = Barge(length=50, beam=12, depth=10, displacement=5.5e6, KG=9.9, k=4.0).natural_roll_period
    with pytest.raises(TypeError):
        Barge(50, 12, 10, 318e3, 5.0, 9.0)  # physical parameters are keyword-only
    with pytest.raises(ValueError, match="lam|scale"):
        Barge.from_loading_condition("LC0", scale="model", lam=0)


@pytest.mark.parametrize("lc,kxx_frac,kyy_frac", [("LC0", 0.40, 0.25), ("LC1", 0.35, 0.26)])
def test_weight_placement_meets_targets(lc, kxx_frac, kyy_frac):
    """App. B.1: mass = Δ (so the draft), KG and LCG = LCB = 0 within 1e-9 m, kxx and kyy within rel 1e-6,
    every weight inside the model hull; properties recomputed independently with numpy."""
    b = Barge.from_loading_condition(lc, scale="model")
    tx, ty = kxx_frac * b.beam, kyy_frac * b.length
    df = place_weights(b, hull_mass=8.0, target_kxx=tx, target_kyy=ty, n_pairs=3, seed=1)
    m = df["mass_kg"].to_numpy()
    assert m.sum() == pytest.approx(b.displacement, rel=1e-12)
    kg = m @ df["z_m"].to_numpy() / m.sum()
    assert abs(kg - b.KG) < 1e-9 and abs(m @ df["x_m"].to_numpy() / m.sum()) < 1e-9
    assert abs(m @ df["y_m"].to_numpy()) < 1e-12
    ixx = m @ (df["kxx_own_m"] ** 2 + df["y_m"] ** 2 + (df["z_m"] - kg) ** 2)
    assert math.sqrt(ixx / m.sum()) == pytest.approx(tx, rel=1e-6)
    p = mass_properties(df)
    assert p["kyy"] == pytest.approx(ty, rel=1e-6) and df.attrs["achieved"] == p
    w = df.drop(index="hull")
    assert (w["x_m"].abs() <= b.length / 2 + 1e-12).all() and (w["y_m"].abs() <= b.beam / 2 + 1e-12).all()
    assert ((w["z_m"] >= -1e-12) & (w["z_m"] <= b.depth + 1e-12)).all()
    # the floating barge with these weights has the draft of the loading condition
    assert Barge(length=b.length, beam=b.beam, depth=b.depth, displacement=p["mass"], KG=p["KG"], k=b.k, rho=b.rho).draft == pytest.approx(b.draft, rel=1e-12)


def test_weight_placement_unreachable_and_bad_input():
    b = Barge.from_loading_condition("LC0", scale="model")
    with pytest.raises(ValueError, match="no placement inside the hull reaches target_kxx"):
        place_weights(b, hull_mass=8.0, target_kxx=b.k)  # the effective k (incl. added inertia) is out of reach
    with pytest.raises(ValueError, match="hull_mass"):
        place_weights(b, hull_mass=20.0, target_kxx=0.18)
    with pytest.raises(ValueError, match="n_pairs"):
        place_weights(b, hull_mass=8.0, target_kxx=0.18, n_pairs=0)
    with pytest.raises(ValueError, match="target_kxx"):
        place_weights(b, hull_mass=8.0, target_kxx=-1.0)
    assert isinstance(mass_properties(pd.DataFrame({"mass_kg": [1.0], "x_m": [0], "y_m": [0], "z_m": [1]})), dict)


def test_numpy_scalars_accepted_and_plots_return_figures():
    from matplotlib.figure import Figure

    from mfmlab.plotting.hydro import plot_loading_conditions, plot_weights

    b = Barge(length=np.float64(50), beam=np.int64(12), depth=10, displacement=np.float32(318e3), KG=5.0, k=9.0)
    assert b.draft == pytest.approx(318e3 / (1025 * 600), rel=1e-6)
    m = Barge.from_loading_condition("LC0", scale="model")
    w = place_weights(m, hull_mass=8.0, target_kxx=0.4 * m.beam, n_pairs=2)
    assert isinstance(plot_weights(w, length=m.length, beam=m.beam, depth=m.depth), Figure)
    table = pd.DataFrame({lc: Barge.from_loading_condition(lc).summary()["value"] for lc in ("LC0", "LC1", "LC2")}).T
    assert isinstance(plot_loading_conditions(table), Figure)
