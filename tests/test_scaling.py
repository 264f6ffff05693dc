"""Froude scaling (thesis eqs 83, 84, 87) against round trips, dimensional analysis and Tables 1-4."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mfmlab.hydro.scaling import (QUANTITIES, FroudeScaling, check_decay_periods, check_wave_tables,
                                  deep_water_wavelength, to_full, to_model)

# SI dimensions (M, L, T) of each quantity: the independent truth for the exponents.
DIMS = {"length": (0, 1, 0), "area": (0, 2, 0), "volume": (0, 3, 0), "time": (0, 0, 1), "period": (0, 0, 1),
        "frequency": (0, 0, -1), "velocity": (0, 1, -1), "acceleration": (0, 1, -2), "angle": (0, 0, 0),
        "angular_velocity": (0, 0, -1), "angular_acceleration": (0, 0, -2), "mass": (1, 0, 0),
        "force": (1, 1, -2), "moment": (1, 2, -2), "inertia": (1, 2, 0), "stiffness": (1, 0, -2),
        "pressure": (1, -1, -2), "power": (1, 2, -3), "rotation_rao": (0, -1, 0), "translation_rao": (0, 0, 0)}


@pytest.mark.parametrize("quantity", sorted(QUANTITIES))
def test_factor_follows_from_froude_dimensions(quantity):
    """Froude: L ~ λ, T ~ √λ, M ~ λ³ ρ_F/ρ_M, so a quantity M^a L^b T^c scales λ^(3a+b+c/2)(ρ_F/ρ_M)^a (rel 1e-12)."""
    s = FroudeScaling(scale=27.0, rho_full=1025.0, rho_model=1000.0)
    a, b, c = DIMS[quantity]
    expected = 27.0 ** (3 * a + b + c / 2) * (1025.0 / 1000.0) ** a
    assert s.factor(quantity) == pytest.approx(expected, rel=1e-12)


def test_round_trip_every_quantity():
    """to_model(to_full(x)) == x for every quantity, scalars and arrays (rel 1e-12)."""
    rng = np.random.default_rng(7)
    x = rng.uniform(0.1, 100.0, size=5)
    s = FroudeScaling(scale=31.5, rho_full=1020.0, rho_model=998.0)
    for q in QUANTITIES:
        np.testing.assert_allclose(s.to_model(s.to_full(x, q), q), x, rtol=1e-12)
        assert to_full(to_model(3.7, q), q) == pytest.approx(3.7, rel=1e-12)


def test_displacements_eq84():
    """Eq 84: Δ_M = Δ_F ρ_M / (λ³ ρ_F); LC0 318 t → 15.76 kg (abs 0.005 kg)."""
    assert to_model(318e3, "mass") == pytest.approx(318e3 * 1000 / (27**3 * 1025), rel=1e-12)
    assert to_model(318e3, "mass") == pytest.approx(15.76, abs=0.005)


def test_table1_and_2_model_columns_agree_with_scaling():
    """Tables 1-2: every printed model Hs, Tp, L equals the full-scale value / λ or / √λ, rounded as printed."""
    c = check_wave_tables()
    sc = c[c["kind"] == "scaling"]
    assert len(sc) == 18
    assert sc["rounds_to_printed"].all(), sc[~sc["rounds_to_printed"]]
    assert not sc["beyond_rounding"].any()


def test_table1_dir1_wavelength_flagged_against_dispersion():
    """Table 1 DIR1 prints L = 30 m for Tp = 5 s; deep water gTp²/2π = 39.0 m: the only flagged L (abs 0.05 m)."""
    c = check_wave_tables()
    wl = c[c["kind"] == "wavelength"]
    flagged = wl[wl["beyond_rounding"]]
    assert list(zip(flagged["table"], flagged["direction"])) == [(1, "DIR1")]
    assert flagged["recomputed"].iloc[0] == pytest.approx(9.81 * 25 / (2 * math.pi), abs=1e-9)
    assert float(deep_water_wavelength(14.3)) == pytest.approx(319.3, abs=0.05)  # Table 1-2 DIR3 L = 319 m


def test_table4_is_table3_times_sqrt_lambda():
    """Table 3 → 4 (eq 87): T_F = T_M √27; all within rounding; test 8 prints 4.350 where 0.837√27 = 4.349."""
    c = check_decay_periods().set_index("test_no")
    assert not c["beyond_rounding"].any()
    assert c.loc[16, "recomputed"] == pytest.approx(4.3907, abs=5e-5)
    assert list(c.index[~c["rounds_to_printed"]]) == [8]


def test_angles_unchanged_angular_velocity_and_rao():
    s = FroudeScaling()
    assert s.to_full(0.3, "angle") == 0.3
    assert s.to_full(1.0, "angular_velocity") == pytest.approx(1 / math.sqrt(27), rel=1e-12)
    assert s.to_full(14.3, "rotation_rao") == pytest.approx(14.3 / 27, rel=1e-12)
    assert len(s.table()) == len(QUANTITIES)


@pytest.mark.parametrize("kw", [{"scale": 0}, {"scale": -27}, {"rho_full": 0.0}, {"rho_model": float("nan")}])
def test_bad_parameters_named(kw):
    name = next(iter(kw))
    with pytest.raises(ValueError, match=name):
        FroudeScaling(**kw)


def test_unknown_quantity_lists_valid():
    with pytest.raises(ValueError, match="valid quantities: length"):
        to_full(1.0, "lenght")
