"""The thesis instance: a barge with two gyroscopic roll stabilisers as a BodyTree (Fig 1, eqs 19–52, 106–107).

Bodies (eq 50 order): 1 barge (Free), 2 gimbal of gyro 1 (Revolute about e2 of the barge, eq 21),
3 rotor of gyro 1 (Revolute about e3 of gimbal 2, eq 36), 4 gimbal of gyro 2, 5 rotor of gyro 2.
Essential velocities: (ẋ_c^(1), ω^(1), φ̇2, φ̇4, ψ̇3, ψ̇5), eq 50.

Inertias (eqs 106–107, read as ``ERRATA.md`` explains): gimbal J = 100.32 kg·mm² about all three axes
(eq 90: symmetric gimbal), rotor a thin disk with J3 = 74.44 kg·mm² and J1 = J2 = J3/2 (eq 89), barge
(0.5564, 2.9217, 3.3592) kg·m². The barge mass is the LC0 model displacement
Δ_M = 318 t · 1000 / (27³ · 1025) = 15.78 kg (eq 84). Gimbal and rotor masses are not printed in the
thesis; the defaults (0.25 kg, 0.15 kg) are assumptions that only matter when translation or a gimbal
offset is involved.
"""
from __future__ import annotations

import numpy as np

from mfmlab.multibody.tree import BodyTree, Free, Revolute

__all__ = ["gyro_barge_tree", "THESIS_GYRO_PARAMETERS"]

THESIS_GYRO_PARAMETERS = {
    "barge_mass": 318e3 * 1000.0 / (27.0**3 * 1025.0),  # kg, LC0 model displacement (eq 84)
    "barge_inertia": (0.5564, 2.9217, 3.3592),  # kg·m² (eq 107, printed kg·mm², see ERRATA.md)
    "gimbal_mass": 0.25,  # kg (assumed, not printed)
    "gimbal_inertia": 100.32e-6,  # kg·m² = 100.32 kg·mm² (eq 106), all three axes (eq 90)
    "rotor_mass": 0.15,  # kg (assumed, not printed)
    "rotor_inertia": 74.44e-6,  # kg·m² = 74.44 kg·mm² about the spin axis (eq 106); J1 = J2 = J3/2 (eq 89)
}


def gyro_barge_tree(*, barge_mass: float = THESIS_GYRO_PARAMETERS["barge_mass"],  # kg
                    barge_inertia=THESIS_GYRO_PARAMETERS["barge_inertia"],  # kg·m², (3,) or (3, 3)
                    gimbal_mass: float = THESIS_GYRO_PARAMETERS["gimbal_mass"],  # kg
                    gimbal_inertia=THESIS_GYRO_PARAMETERS["gimbal_inertia"],  # kg·m², scalar, (3,) or (3, 3)
                    rotor_mass: float = THESIS_GYRO_PARAMETERS["rotor_mass"],  # kg
                    rotor_inertia=THESIS_GYRO_PARAMETERS["rotor_inertia"],  # kg·m², J3 scalar (thin disk) or (3,)
                    gimbal_offset=(0.0, 0.0, 0.0),  # m, s^(2/1) = s^(4/1) in barge axes (eq 19)
                    gimbal_offset_2=None,  # m, s^(4/1) if different from gimbal_offset
                    g: float = 9.81,  # m/s^2
                    ) -> BodyTree:
    """Build the gyro barge of the thesis as a :class:`BodyTree` (defaults: eqs 84, 89–90, 106–107).

    Parameters
    ----------
    barge_mass : float, kg
    barge_inertia : array_like, kg·m²
        Principal values (J1, J2, J3) about the barge CG, or a full 3×3 tensor.
    gimbal_mass : float, kg
    gimbal_inertia : float or array_like, kg·m²
        A scalar means a symmetric gimbal (eq 90).
    rotor_mass : float, kg
    rotor_inertia : float or array_like, kg·m²
        A scalar is the spin-axis value J3 of a thin disk, J1 = J2 = J3/2 (eq 89).
    gimbal_offset : tuple of 3 float, m
        Position of gimbal 2 (and, unless ``gimbal_offset_2`` is given, gimbal 4) relative to the
        barge CG, barge axes (eq 19). The thesis sets it to 0 (text before eq 52).
    gimbal_offset_2 : tuple of 3 float, m, optional
    g : float, m/s²
    """
    def iso(J):
        J = np.asarray(J, dtype=float)
        return np.full(3, float(J)) if J.ndim == 0 else J

    def disk(J):
        J = np.asarray(J, dtype=float)
        return np.array([J / 2, J / 2, J], dtype=float) if J.ndim == 0 else J  # eq 89

    off2 = tuple(gimbal_offset_2) if gimbal_offset_2 is not None else tuple(gimbal_offset)
    tree = BodyTree(g=g)
    tree.add("barge", mass=barge_mass, inertia=barge_inertia, joint=Free())
    tree.add("gimbal2", parent="barge", mass=gimbal_mass, inertia=iso(gimbal_inertia),
             joint=Revolute(axis=2, offset=tuple(gimbal_offset)))  # eq 21
    tree.add("rotor3", parent="gimbal2", mass=rotor_mass, inertia=disk(rotor_inertia), joint=Revolute(axis=3))  # eq 36
    tree.add("gimbal4", parent="barge", mass=gimbal_mass, inertia=iso(gimbal_inertia),
             joint=Revolute(axis=2, offset=off2))
    tree.add("rotor5", parent="gimbal4", mass=rotor_mass, inertia=disk(rotor_inertia), joint=Revolute(axis=3))
    return tree
