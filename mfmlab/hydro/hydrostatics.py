"""Hydrostatics of the box-shaped feed barge in its three loading conditions (thesis eqs 81, 82, 84).

The barge is modelled as a **rectangular box** 50 m × 12 m × 10 m (LOA × beam × depth, thesis
section 9.1.1): vertical sides, flat bottom, no bilge radius, no sheer, camber or appendages. The
real hull (AKVA Group drawings) is not in the thesis, so every number here is a box estimate.

What the thesis prints (full scale): λ = 27, the hull size and the displacements 318 / 596 / 1164 t
of LC0 / LC1 / LC2, and the measured LC0 natural roll period (Table 4, test 16: 4.391 s). It does
**not** print KG or the radius of gyration (Appendix C is not in the text). Our assumptions, each
also stored in ``Barge.sources``:

* **LC0 KG = D/2 = 5.0 m**: the centroid of a uniform thin steel shell of the box (bottom, deck,
  sides and ends of equal plate thickness) is exactly at half depth.
* **LC0 k** is backed out of eq 81 with that KG and T = 4.391 s (Table 4, test 16, "the assumed best").
  It comes out ≈ 9.4 m (0.78 B), larger than the dry hull can give (a uniform shell has 0.52 B, see
  :meth:`MassItem.box_shell`): eq 81 has no added-mass term, so this *effective* k absorbs the
  roll added inertia of the water. ``roll_inertia`` = Δ k² is that effective inertia, which is what a
  one-degree-of-freedom roll model needs to reproduce the measured period.
* **LC1** = LC0 + 278 t of ballast water (ρ = 1025 kg/m³) in pressed-up bottom tanks over the full
  plan (no free-surface effect); **LC2** = LC1 + 568 t of feed as a uniform block over the full plan
  on top of the ballast, bulk density 650 kg/m³ (typical pelleted fish feed). KG and k follow by
  composition (parallel-axis theorem); the LC0 added inertia is carried unchanged.

Sign and axes: x toward the bow from midship, y to port, z up from the keel (``docs/conventions.md``).
Weight placement (Appendix B.1): :func:`place_weights` solves for ballast-weight positions in the
model that give the target KG, even keel and target radii of gyration; :func:`mass_properties`
recomputes those from the returned table.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from mfmlab.hydro.scaling import G, LAMBDA, RHO_FULL, RHO_MODEL, FroudeScaling

__all__ = ["Barge", "MassItem", "LOADING_CONDITIONS", "HULL", "compose", "shell_radii", "place_weights",
           "mass_properties"]

HULL = {"length": 50.0, "beam": 12.0, "depth": 10.0}  # m, thesis section 9.1.1
LOADING_CONDITIONS = {  # full-scale displacement, kg (thesis section 9.1.1)
    "LC0": 318e3,  # light ship
    "LC1": 596e3,  # light ship with ballast
    "LC2": 1164e3,  # full ship
}
LC0_KG = 5.0  # m, assumption: uniform thin shell of the 10 m deep box, KG = D/2
LC0_PERIOD = 4.391  # s, thesis Table 4, test 16 (full scale)
FEED_DENSITY = 650.0  # kg/m^3, assumption: bulk density of pelleted fish feed


@dataclass(frozen=True, kw_only=True)
class MassItem:
    """A rigid mass with its centroid height and its own roll radius of gyration.

    Parameters
    ----------
    name : str
    mass : float, kg
    z : float, m
        Height of its centre of gravity above the keel.
    k_own : float, m
        Roll radius of gyration about its own centroid (axis parallel to x).
    """

    name: str
    mass: float  # kg
    z: float  # m
    k_own: float  # m

    @classmethod
    def slab(cls, name: str, *, mass: float, z_bottom: float, density: float, length: float, beam: float) -> "MassItem":
        """A uniform slab filling the plan ``length × beam`` from ``z_bottom`` up (kg, m, kg/m^3, m, m)."""
        h = mass / (density * length * beam)  # m, slab height
        return cls(name=name, mass=mass, z=z_bottom + h / 2, k_own=math.sqrt((beam**2 + h**2) / 12.0))  # k² = (B² + h²)/12

    @classmethod
    def box_shell(cls, name: str, *, mass: float, length: float, beam: float, depth: float) -> "MassItem":
        """A closed thin shell of uniform areal density on the box: KG = D/2 and its roll k (m).

        Plates: bottom and deck (L×B at z = ∓D/2 from G), sides (L×D at y = ±B/2), ends (B×D).
        """
        return cls(name=name, mass=mass, z=depth / 2, k_own=shell_radii(length=length, beam=beam, depth=depth)[0])


def shell_radii(*, length: float, beam: float, depth: float) -> tuple[float, float]:
    """Roll and pitch radii of gyration (m) about the centroid of a closed thin uniform box shell.

    Parameters
    ----------
    length, beam, depth : float, m

    Bottom and deck (L×B at z = ±D/2), sides (L×D at y = ±B/2), ends (B×D at x = ±L/2); each plate
    contributes its area times the mean of y² + z² (roll) or x² + z² (pitch) over the plate.
    """
    L, B, D = length, beam, depth
    a_bd, a_s, a_e = L * B, L * D, B * D  # m^2 per plate
    area = 2 * (a_bd + a_s + a_e)
    jxx = 2 * a_bd * (B**2 / 12 + D**2 / 4) + 2 * a_s * (B**2 / 4 + D**2 / 12) + 2 * a_e * (B**2 / 12 + D**2 / 12)
    jyy = 2 * a_bd * (L**2 / 12 + D**2 / 4) + 2 * a_s * (L**2 / 12 + D**2 / 12) + 2 * a_e * (L**2 / 4 + D**2 / 12)
    return math.sqrt(jxx / area), math.sqrt(jyy / area)


def compose(items: list[MassItem]) -> tuple[float, float, float]:
    """Total mass (kg), KG (m) and roll radius of gyration about the common G (m) of ``items``.

    I_G = Σ m_i (k_i² + (z_i − KG)²) (parallel-axis theorem), k = √(I_G / Σ m_i).
    """
    m = sum(i.mass for i in items)
    kg = sum(i.mass * i.z for i in items) / m  # KG = Σ m z / Σ m
    inertia = sum(i.mass * (i.k_own**2 + (i.z - kg) ** 2) for i in items)  # parallel axes
    return m, kg, math.sqrt(inertia / m)


@dataclass(frozen=True, kw_only=True)
class Barge:
    """A box-shaped barge floating upright at even keel.

    Parameters
    ----------
    length, beam, depth : float, m
        Box dimensions.
    displacement : float, kg
        Displaced mass Δ (= the barge's mass).
    KG : float, m
        Centre of gravity above the keel.
    k : float, m
        Roll radius of gyration about G used in eq 81 (for the thesis loading conditions: effective,
        including roll added inertia; see the module docstring).
    rho : float, kg/m^3
        Water density.
    g : float, m/s^2
    name : str
        Loading condition name, e.g. ``"LC0"``.
    scale : {"full", "model"}
    sources : dict
        Where each parameter comes from (thesis table/section or the stated assumption).
    """

    length: float  # m
    beam: float  # m
    depth: float  # m
    displacement: float  # kg
    KG: float  # m
    k: float  # m
    rho: float = RHO_FULL  # kg/m^3
    g: float = G  # m/s^2
    name: str = ""
    scale: str = "full"
    sources: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for p in ("length", "beam", "depth", "displacement", "k", "rho", "g"):
            v = getattr(self, p)
            if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise ValueError(f"Barge: {p} must be a positive finite number, got {v!r}")
        if not (math.isfinite(self.KG) and 0 <= self.KG <= self.depth):
            raise ValueError(f"Barge: KG = {self.KG!r} m must lie inside the hull, 0 <= KG <= depth = {self.depth} m")
        if self.scale not in ("full", "model"):
            raise ValueError(f"Barge: scale must be 'full' or 'model', got {self.scale!r}")
        if self.draft >= self.depth:
            raise ValueError(f"Barge: displacement {self.displacement:g} kg gives draft {self.draft:.3f} m >= depth "
                             f"{self.depth} m: the box would sink; reduce the displacement")

    # --- construction ---------------------------------------------------------------------
    @classmethod
    def from_loading_condition(cls, name: str, *, scale: str = "full",
                               lam: float = LAMBDA,  # -, eq 83
                               rho_full: float = RHO_FULL,  # kg/m^3
                               rho_model: float = RHO_MODEL) -> "Barge":  # kg/m^3
        """The thesis barge in loading condition ``"LC0"``, ``"LC1"`` or ``"LC2"`` (section 9.1.1).

        Parameters
        ----------
        name : str
            ``"LC0"`` (light ship, 318 t), ``"LC1"`` (with ballast, 596 t), ``"LC2"`` (full ship, 1164 t).
        scale : {"full", "model"}
            ``"model"`` Froude-scales to the 1:``lam`` tank model (lengths /λ, mass by eq 84, tank water).
        lam : float, -
            Scale factor λ (eq 83).

        Raises
        ------
        ValueError
            Unknown loading condition (the message lists the valid ones) or scale.
        """
        key = str(name).strip().upper()
        if key not in LOADING_CONDITIONS:
            raise ValueError(f"unknown loading condition {name!r}; valid: {', '.join(LOADING_CONDITIONS)}")
        if scale not in ("full", "model"):
            raise ValueError(f"scale must be 'full' or 'model', got {scale!r}")
        L, B, D = HULL["length"], HULL["beam"], HULL["depth"]
        src = {"length": "thesis section 9.1.1 (LOA 50 m)", "beam": "thesis section 9.1.1 (12 m)",
               "depth": "thesis section 9.1.1 (height 10 m)", "rho": "sea water 1025 kg/m^3, docs/conventions.md",
               "displacement": f"thesis section 9.1.1 ({LOADING_CONDITIONS[key] / 1e3:g} t)"}
        lc0 = cls(length=L, beam=B, depth=D, displacement=LOADING_CONDITIONS["LC0"], KG=LC0_KG, k=1.0, rho=rho_full)
        k0 = LC0_PERIOD * math.sqrt(lc0.g * lc0.GM) / (2 * math.pi)  # eq 81 inverted: k = T √(g GM) / 2π
        items = [MassItem(name="LC0 light ship", mass=LOADING_CONDITIONS["LC0"], z=LC0_KG, k_own=k0)]
        src["KG"] = "assumption: LC0 KG = D/2 = 5.0 m (uniform thin steel shell)"
        src["k"] = "eq 81 inverted with LC0 KG and T = 4.391 s (Table 4, test 16): effective, incl. added inertia"
        if key in ("LC1", "LC2"):
            ballast = LOADING_CONDITIONS["LC1"] - LOADING_CONDITIONS["LC0"]
            items.append(MassItem.slab("ballast water", mass=ballast, z_bottom=0.0, density=rho_full, length=L, beam=B))
            src["KG"] += "; + 278 t ballast water, pressed-up full-plan bottom tanks (assumption)"
            src["k"] += "; composed with the ballast by the parallel-axis theorem"
        if key == "LC2":
            cargo = LOADING_CONDITIONS["LC2"] - LOADING_CONDITIONS["LC1"]
            top = items[1].z * 2
            items.append(MassItem.slab("feed", mass=cargo, z_bottom=top, density=FEED_DENSITY, length=L, beam=B))
            src["KG"] += "; + 568 t feed, full-plan block at 650 kg/m^3 on the ballast (assumption)"
            src["k"] += " and the feed block"
        m, kg, k = compose(items)
        barge = cls(length=L, beam=B, depth=D, displacement=m, KG=kg, k=k, rho=rho_full, name=key, sources=src)
        return barge.to_scale("model", lam=lam, rho_model=rho_model) if scale == "model" else barge

    def to_scale(self, scale: str, *, lam: float = LAMBDA,  # -, eq 83
                 rho_model: float = RHO_MODEL,  # kg/m^3
                 rho_full: float = RHO_FULL) -> "Barge":  # kg/m^3
        """The same barge Froude-scaled to ``"model"`` or ``"full"`` (lengths λ, mass eq 84)."""
        if scale not in ("full", "model"):
            raise ValueError(f"scale must be 'full' or 'model', got {scale!r}")
        if scale == self.scale:
            return self
        s = FroudeScaling(scale=lam, rho_full=rho_full, rho_model=rho_model)
        conv = s.to_model if scale == "model" else s.to_full
        return replace(self, length=conv(self.length, "length"), beam=conv(self.beam, "length"),
                       depth=conv(self.depth, "length"), KG=conv(self.KG, "length"), k=conv(self.k, "length"),
                       displacement=conv(self.displacement, "mass"),  # Δ_M = Δ_F ρ_M / (λ³ ρ_F), eq 84
                       rho=rho_model if scale == "model" else rho_full, scale=scale,
                       sources={**self.sources, "scale": f"Froude-scaled to {scale} scale, λ = {lam:g} (eqs 83, 84)"})

    # --- hydrostatics ---------------------------------------------------------------------
    @property
    def volume(self) -> float:
        """Displaced volume ∇ = Δ / ρ, m^3."""
        return self.displacement / self.rho  # ∇ = Δ/ρ

    @property
    def draft(self) -> float:
        """Draft T = ∇ / (L B) of the box, m."""
        return self.volume / (self.length * self.beam)

    @property
    def KB(self) -> float:
        """Centre of buoyancy above the keel, KB = T/2 for a box, m."""
        return self.draft / 2

    @property
    def waterplane_inertia(self) -> float:
        """Transverse second moment of the waterplane I = L B³ / 12, m^4 (eq 82)."""
        return self.length * self.beam**3 / 12.0  # I = L B^3 / 12

    @property
    def BM(self) -> float:
        """Metacentric radius BM = I / ∇, m (eq 82)."""
        return self.waterplane_inertia / self.volume  # BM = I/∇

    @property
    def GM(self) -> float:
        """Metacentric height GM = KB + BM − KG, m (eq 82)."""
        return self.KB + self.BM - self.KG  # GM = KB + I/∇ - KG (eq 82)

    @property
    def roll_inertia(self) -> float:
        """Roll mass moment of inertia about G, Δ k², kg·m²."""
        return self.displacement * self.k**2

    @property
    def roll_stiffness(self) -> float:
        """Small-angle roll restoring stiffness ρ g ∇ GM = Δ g GM, N·m/rad."""
        return self.displacement * self.g * self.GM

    @property
    def natural_roll_period(self) -> float:
        """Natural roll period T = 2π k / √(g GM), s (eq 81).

        Raises
        ------
        ValueError
            If GM <= 0 (the barge is not initially stable, there is no period).
        """
        if self.GM <= 0:
            raise ValueError(f"GM = {self.GM:.4g} m <= 0: {self.name or 'barge'} is not initially stable, eq 81 has no period")
        return 2 * math.pi * self.k / math.sqrt(self.g * self.GM)  # T = 2πk/√(g GM), eq 81

    def summary(self) -> pd.DataFrame:
        """Every hydrostatic number with its unit and source, as a DataFrame indexed by ``quantity``."""
        s = self.sources
        rows = [("length", self.length, "m", s.get("length", "")), ("beam", self.beam, "m", s.get("beam", "")),
                ("depth", self.depth, "m", s.get("depth", "")),
                ("displacement", self.displacement, "kg", s.get("displacement", "")),
                ("rho", self.rho, "kg/m^3", s.get("rho", "") if self.scale == "full" else "tank fresh water"),
                ("volume", self.volume, "m^3", "∇ = Δ/ρ"), ("draft", self.draft, "m", "T = ∇/(L B), box"),
                ("KB", self.KB, "m", "T/2, box"), ("BM", self.BM, "m", "I/∇, I = L B^3/12 (eq 82)"),
                ("KG", self.KG, "m", s.get("KG", "")), ("GM", self.GM, "m", "KB + BM - KG (eq 82)"),
                ("k", self.k, "m", s.get("k", "")), ("roll_inertia", self.roll_inertia, "kg m^2", "Δ k^2"),
                ("natural_roll_period", self.natural_roll_period if self.GM > 0 else float("nan"), "s", "eq 81")]
        df = pd.DataFrame(rows, columns=["quantity", "value", "unit", "source"]).set_index("quantity")
        df.attrs.update(name=self.name, scale=self.scale)
        return df


# --- weight placement (thesis section 9.1.1 and Appendix B.1) -------------------------------------
def mass_properties(weights: pd.DataFrame) -> dict[str, float]:
    """Mass, centre of gravity and radii of gyration of a table of masses (as :func:`place_weights` returns).

    Parameters
    ----------
    weights : DataFrame
        Columns ``mass_kg``, ``x_m``, ``y_m``, ``z_m`` (position, m; x from midship toward the bow,
        y to port, z from the keel) and optionally ``kxx_own_m``, ``kyy_own_m`` (own radii, m).

    Returns
    -------
    dict
        ``mass`` (kg), ``LCG``, ``TCG``, ``KG`` (m), ``kxx``, ``kyy`` (m, about the common G).
    """
    m = weights["mass_kg"].to_numpy(float)
    x, y, z = (weights[c].to_numpy(float) for c in ("x_m", "y_m", "z_m"))
    kx = weights.get("kxx_own_m", pd.Series(0.0, index=weights.index)).to_numpy(float)
    ky = weights.get("kyy_own_m", pd.Series(0.0, index=weights.index)).to_numpy(float)
    M = m.sum()
    lcg, tcg, kg = (m @ x) / M, (m @ y) / M, (m @ z) / M
    ixx = m @ (kx**2 + (y - tcg) ** 2 + (z - kg) ** 2)  # parallel-axis theorem about G
    iyy = m @ (ky**2 + (x - lcg) ** 2 + (z - kg) ** 2)
    return {"mass": float(M), "LCG": float(lcg), "TCG": float(tcg), "KG": float(kg),
            "kxx": math.sqrt(ixx / M), "kyy": math.sqrt(iyy / M)}


def place_weights(barge: Barge, *, hull_mass: float, target_kxx: float, target_kyy: float | None = None,
                  target_KG: float | None = None, n_pairs: int = 3, hull_KG: float | None = None,
                  hull_kxx: float | None = None, hull_kyy: float | None = None, seed: int = 0,
                  n_starts: int = 12, tol: float = 1e-7) -> pd.DataFrame:
    """Positions of ballast weights that give the barge its target KG, even keel and radii of gyration.

    The thesis's Appendix B.1 approach (section 9.1.1): minimise the difference between the desired
    and the current radii of gyration, with the centre of gravity as the constraint, here with
    ``scipy.optimize.minimize`` (SLSQP, multi-start). Weights are point masses in port/starboard
    mirror pairs, so TCG = 0 and the roll/pitch products of inertia vanish; the hull is one mass at
    midship with its own radii. Draft follows from the total mass = ``barge.displacement``.

    Parameters
    ----------
    barge : Barge
        Target loading condition (usually at ``scale="model"``); gives Δ, the hull box (bounds) and
        the default target KG.
    hull_mass : float, kg
        Mass of the bare hull; the rest, Δ − hull_mass, is split into ``2 n_pairs`` equal weights.
    target_kxx : float, m
        Desired roll radius of gyration about G (the *dry* one: weights cannot place water inertia).
    target_kyy : float, m, optional
        Desired pitch radius of gyration about G; if None, pitch is not targeted.
    target_KG : float, m, optional
        Desired KG; defaults to ``barge.KG``.
    n_pairs : int
        Number of mirrored weight pairs.
    hull_KG, hull_kxx, hull_kyy : float, m, optional
        Hull centre of gravity and own radii; default: a uniform thin shell of the box (:func:`shell_radii`).
    seed : int
        Seed of the multi-start points.
    tol : float, -
        Largest accepted relative error on the radii of gyration.

    Returns
    -------
    pandas.DataFrame
        One row per mass (``hull``, ``w1p``, ``w1s`` …) with ``mass_kg, x_m, y_m, z_m, kxx_own_m,
        kyy_own_m``; ``attrs`` holds the ``targets`` and the ``achieved`` :func:`mass_properties`.

    Raises
    ------
    ValueError
        If the hull is heavier than Δ, ``n_pairs`` < 1, a target is not positive, or no placement
        inside the hull reaches the targets (the message gives the best one found).
    """
    L, B, D, M = barge.length, barge.beam, barge.depth, barge.displacement
    if not (0 < hull_mass < M):
        raise ValueError(f"hull_mass = {hull_mass!r} kg must be positive and below the displacement {M:.4g} kg")
    if int(n_pairs) != n_pairs or n_pairs < 1:
        raise ValueError(f"n_pairs must be a positive integer, got {n_pairs!r}")
    n_pairs = int(n_pairs)
    kg_t = barge.KG if target_KG is None else float(target_KG)
    for nm, v in (("target_kxx", target_kxx), ("target_kyy", target_kyy), ("target_KG", kg_t)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError(f"{nm} must be a positive finite length in m, got {v!r}")
    sx, sy = shell_radii(length=L, beam=B, depth=D)
    h_kg = D / 2 if hull_KG is None else hull_KG
    h_kx = sx if hull_kxx is None else hull_kxx
    h_ky = sy if hull_kyy is None else hull_kyy
    w = (M - hull_mass) / (2 * n_pairs)  # kg per weight

    def props(v: np.ndarray) -> tuple[float, float, float, float]:
        x, y, z = v[0::3], v[1::3], v[2::3]
        kg = (hull_mass * h_kg + 2 * w * z.sum()) / M  # KG = Σ m z / M
        lcg = 2 * w * x.sum() / M  # LCG (hull at midship)
        ixx = hull_mass * (h_kx**2 + (h_kg - kg) ** 2) + 2 * w * np.sum(y**2 + (z - kg) ** 2)
        iyy = hull_mass * (h_ky**2 + (h_kg - kg) ** 2 + lcg**2) + 2 * w * np.sum((x - lcg) ** 2 + (z - kg) ** 2)
        return kg, lcg, math.sqrt(ixx / M), math.sqrt(iyy / M)

    def objective(v: np.ndarray) -> float:
        _, _, kx, ky = props(v)
        f = ((kx - target_kxx) / target_kxx) ** 2  # (desired k − current k)², App. B.1
        return f + (((ky - target_kyy) / target_kyy) ** 2 if target_kyy is not None else 0.0)

    cons = [{"type": "eq", "fun": lambda v: (props(v)[0] - kg_t) / D},  # KG = target
            {"type": "eq", "fun": lambda v: props(v)[1] / L}]  # even keel: LCG = LCB = 0 (box)
    bounds = [(-L / 2, L / 2), (0.0, B / 2), (0.0, D)] * n_pairs
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(n_starts):
        res = minimize(objective, rng.uniform(lo, hi), method="SLSQP", bounds=bounds, constraints=cons,
                       options={"ftol": 1e-16, "maxiter": 500})
        v = np.clip(res.x, lo, hi)
        viol = max(abs(c["fun"](v)) for c in cons)
        if viol < 1e-9 and (best is None or objective(v) < objective(best)):
            best = v
    if best is None or math.sqrt(objective(best)) > tol:
        got = props(best) if best is not None else None
        raise ValueError(f"place_weights: no placement inside the hull reaches target_kxx={target_kxx:.4g} m"
                         f"{'' if target_kyy is None else f', target_kyy={target_kyy:.4g} m'} at KG={kg_t:.4g} m; "
                         f"best found (KG, LCG, kxx, kyy) = {got}; change the targets, hull_mass or n_pairs")
    rows = [{"weight": "hull", "mass_kg": hull_mass, "x_m": 0.0, "y_m": 0.0, "z_m": h_kg,
             "kxx_own_m": h_kx, "kyy_own_m": h_ky}]
    for i in range(n_pairs):
        x, y, z = best[3 * i:3 * i + 3]
        for side, sgn in (("p", 1.0), ("s", -1.0)):  # port +y, starboard −y
            rows.append({"weight": f"w{i + 1}{side}", "mass_kg": w, "x_m": x, "y_m": sgn * y, "z_m": z,
                         "kxx_own_m": 0.0, "kyy_own_m": 0.0})
    df = pd.DataFrame(rows).set_index("weight")
    df.attrs["targets"] = {"mass": M, "KG": kg_t, "LCG": 0.0, "TCG": 0.0, "kxx": target_kxx, "kyy": target_kyy,
                           "draft": barge.draft}
    df.attrs["achieved"] = mass_properties(df)
    return df
