"""Bilge keels: Tables 25-27, the reconstructed regression of Fig. 31 / Table 28 and the heteroscedasticity tests."""
from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from scipy import stats

from mfmlab.hydro import bilge


def test_tables_25_to_27_long_form():
    """Tables 25-27: 3 quantities x 2 headings x 3 LCs = 18 printed reductions, e.g. Table 26, 90 deg, LC2 = 4 %."""
    r = bilge.bilge_reductions()
    assert len(r) == 18
    s = r.set_index(["quantity", "heading_deg", "loading_condition"])["reduction_pct"]
    assert s[("roll_velocity", 90, "LC2")] == 4 and s[("roll", 30, "LC1")] == 1 and s[("roll_acceleration", 90, "LC0")] == 7


def test_linear_fit_against_scipy_linregress():
    """OLS slope, intercept and R^2 vs scipy.stats.linregress; SSE vs the residual sum (rel 1e-12), seeded data."""
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, 20)
    y = 0.2 + 0.5 * x + rng.normal(0, 0.05, 20)
    f, ref = bilge.linear_fit(x, y), stats.linregress(x, y)
    assert f["slope"] == pytest.approx(ref.slope, rel=1e-12) and f["intercept"] == pytest.approx(ref.intercept, rel=1e-12)
    assert f["r2"] == pytest.approx(ref.rvalue**2, rel=1e-12)
    assert f["sse"] == pytest.approx(np.sum((y - ref.intercept - ref.slope * x) ** 2), rel=1e-12)


def test_reconstructed_points_exactly_as_documented():
    """Default points: 90 deg, MOSES roll velocity (Tables 7, 8, 13, 14, 19) x (1 - r) in rad/s, y = Table 26 fraction."""
    p = bilge.bilge_points()
    assert list(p["table"]) == [7, 8, 13, 14, 19]
    np.testing.assert_allclose(p["x"], np.radians(np.array([15.04, 15.19, 13.53, 13.77, 2.56]) *
                                                  (1 - np.array([.08, .08, .07, .07, .04]))), rtol=1e-12)
    np.testing.assert_allclose(p["y"], [.08, .08, .07, .07, .04], rtol=1e-12)
    q = bilge.bilge_points(headings=(90, 30), with_keels=False, y="absolute", x_unit="deg/s")
    assert len(q) == 9 and 30 in set(q["heading_deg"]) and not ((q["heading_deg"] == 30) & (q["loading_condition"] == "LC2")).any()
    np.testing.assert_allclose(q["y"], q["x"] * q["reduction"], rtol=1e-12)


def test_default_reconstruction_pins_sse_and_r2_vs_table28():
    """Table 28 prints SSE 6.19e-05, R^2 0.9538; the default (closest) reconstruction gives SSE 3.689e-05 (rel 1e-3)
    and R^2 0.96584 (abs 1e-5): SSE 0.60x printed, R^2 +0.012. The rounding of Table 26 to whole % prevents more."""
    p = bilge.bilge_points()
    f = bilge.linear_fit(p["x"], p["y"])
    assert f["sse"] == pytest.approx(3.689e-05, rel=1e-3)
    assert f["r2"] == pytest.approx(0.96584, abs=1e-5)
    assert abs(f["r2"] - bilge.PRINTED_R2) < 0.02 and 0.5 < f["sse"] / bilge.PRINTED_SSE < 0.7


def test_default_is_the_closest_reconstruction():
    r = bilge.reconstructions()
    top = r.iloc[0]
    assert {k: (tuple(top[k]) if isinstance(top[k], tuple) else top[k]) for k in bilge.DEFAULT} == bilge.DEFAULT
    assert r["closeness"].is_monotonic_increasing and len(r) > 20
    # the literal reading "MOSES x, both headings, fraction" is far from Table 28 (R^2 about 0.56)
    lit = r[(r["x_source"] == "moses") & (r["headings"] == (90, 30)) & (r["y"] == "fraction") & ~r["with_keels"]
            & (r["return_periods"] == (10, 50))]
    assert lit["r2"].iloc[0] == pytest.approx(0.5583, abs=1e-3)


def test_breusch_pagan_size_and_power_monte_carlo():
    """Koenker BP LM ~ chi2(1) under H0: 5 % rejections in 2000 seeded homoscedastic samples within [3.5, 6.5] %;
    with sd proportional to x the power exceeds 90 % (n = 60)."""
    rng = np.random.default_rng(11)
    n, reps = 60, 2000
    rej0 = rej1 = 0
    for _ in range(reps):
        x = rng.uniform(1, 10, n)
        y0 = 1 + 0.3 * x + rng.normal(0, 1, n)
        y1 = 1 + 0.3 * x + rng.normal(0, 1, n) * x
        rej0 += bilge.breusch_pagan(x, bilge.linear_fit(x, y0)["residuals"])["p_value"] < 0.05
        rej1 += bilge.breusch_pagan(x, bilge.linear_fit(x, y1)["residuals"])["p_value"] < 0.05
    assert 0.035 <= rej0 / reps <= 0.065 and rej1 / reps > 0.9


def test_breusch_pagan_and_white_by_hand():
    """LM statistics against hand-built auxiliary regressions (n R^2 and ESS/2), rel 1e-10."""
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 2, 30)
    e = rng.normal(0, 1, 30) * (1 + x)
    e2 = e**2
    r = stats.linregress(x, e2)
    assert bilge.breusch_pagan(x, e)["lm"] == pytest.approx(30 * r.rvalue**2, rel=1e-10)
    g = e2 / e2.mean()
    rg = stats.linregress(x, g)
    ess = np.sum((rg.intercept + rg.slope * x - g.mean()) ** 2)
    assert bilge.breusch_pagan(x, e, studentized=False)["lm"] == pytest.approx(ess / 2, rel=1e-10)
    A = np.column_stack([np.ones(30), x, x**2])
    c, *_ = np.linalg.lstsq(A, e2, rcond=None)
    r2w = 1 - np.sum((e2 - A @ c) ** 2) / np.sum((e2 - e2.mean()) ** 2)
    w = bilge.white_test(x, e)
    assert w["lm"] == pytest.approx(30 * r2w, rel=1e-10) and w["p_value"] == pytest.approx(stats.chi2.sf(30 * r2w, 2))


def test_heteroscedasticity_of_the_reconstruction_pinned():
    """Reconstructed Fig. 32 residuals: Koenker BP LM = 3.554 (abs 1e-3), p = 0.059: with 5 points the thesis's
    'heteroscedastic' reading is not significant at 5 %."""
    p = bilge.bilge_points()
    bp = bilge.breusch_pagan(p["x"], bilge.linear_fit(p["x"], p["y"])["residuals"])
    assert bp["lm"] == pytest.approx(3.554, abs=1e-3) and bp["p_value"] == pytest.approx(0.0594, abs=1e-3)


def test_bad_input():
    with pytest.raises(ValueError, match="x_source"):
        bilge.bilge_points(x_source="MOSES")
    with pytest.raises(ValueError, match="headings"):
        bilge.bilge_points(headings=(0,))
    with pytest.raises(ValueError, match="return_periods"):
        bilge.bilge_points(return_periods=(100,))
    with pytest.raises(ValueError, match="length >= 3"):
        bilge.linear_fit([1, 2], [1, 2])
    with pytest.raises(ValueError, match="all x are equal"):
        bilge.linear_fit([1, 1, 1], [1, 2, 3])
    with pytest.raises(ValueError, match="equal length"):
        bilge.breusch_pagan([1, 2, 3], [1, 2])


def test_plots_return_figures():
    from mfmlab.plotting.hydro import plot_bilge_fit, plot_bilge_residuals

    p = bilge.bilge_points()
    f = bilge.linear_fit(p["x"], p["y"])
    fig = plot_bilge_fit(p, f, printed=(bilge.PRINTED_SSE, bilge.PRINTED_R2))
    assert isinstance(fig, Figure) and "Table 28" in fig.axes[0].get_legend().get_texts()[-1].get_text()
    assert isinstance(plot_bilge_residuals(p, f), Figure)
    assert math.isfinite(f["r2"])
