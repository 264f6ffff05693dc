"""Bodies, joints and the body tree of an open multibody chain (thesis eqs 1–53).

A :class:`BodyTree` holds rigid bodies, each attached to a parent by a joint:

* :class:`Free` — the root only: 6 DOF, position x_C (inertial, m) and attitude R (eq 9);
* :class:`Revolute` — a rotation about axis e_k (k = 1, 2, 3) of the parent-fixed frame through the
  child's centre of mass, which sits at the offset s^(child/parent) = e^(parent) (h1, h2, h3) from the
  parent's centre of mass (eq 19). The child's relative attitude is the elementary rotation about
  e_k (eq 21 for k = 2, eq 36 for k = 3).

Ordering (eq 50): bodies keep the order in which they were added (the generalized velocities X̊);
the essential generalized velocities are (ẋ_C^(root) [3, inertial], ω^(root) [3, root axes],
joint rates in breadth-first order: all depth-1 joints in insertion order, then depth 2, ...).
For the gyro barge that is (ẋ, ω, φ̇2, φ̇4, ψ̇3, ψ̇5), as eq 50.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Free", "Revolute", "Body", "BodyTree", "TreeError"]


class TreeError(ValueError):
    """A body tree that cannot be built (cycle, missing parent, duplicate name, bad joint or inertia)."""


@dataclass(frozen=True)
class Free:
    """A 6-DOF joint to the inertial frame (the root body: position x_C, m, and attitude R, eq 9)."""


@dataclass(frozen=True, kw_only=True)
class Revolute:
    """A revolute joint about axis e_axis of the parent frame (eqs 19–21, 35–36).

    Parameters
    ----------
    axis : int
        1, 2 or 3: the parent-fixed axis e_axis of the rotation (e2 for the gimbals, e3 for the rotors).
    offset : tuple of 3 float, m
        s^(child/parent): the child's centre of mass relative to the parent's, in parent axes (eq 19).
    """

    axis: int = 3
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m

    def __post_init__(self):
        if self.axis not in (1, 2, 3):
            raise TreeError(f"Revolute(axis={self.axis!r}): axis must be 1, 2 or 3 (e1, e2 or e3 of the parent)")
        off = tuple(float(v) for v in self.offset)
        if len(off) != 3 or not all(np.isfinite(off)):
            raise TreeError(f"Revolute(offset={self.offset!r}): offset must be 3 finite numbers in m")
        object.__setattr__(self, "offset", off)


@dataclass
class Body:
    """One rigid body of the tree.

    Parameters
    ----------
    name : str
        Unique name (used in symbols and error messages).
    mass : float, kg
    inertia : numpy.ndarray, shape (3, 3), kg·m²
        Inertia about the centre of mass in body axes (J_C of eq 56), symmetric positive definite.
    parent : str or None
        Parent body name; None for the root.
    joint : Free or Revolute
    """

    name: str
    mass: float
    inertia: np.ndarray
    parent: str | None
    joint: Free | Revolute
    children: list[str] = field(default_factory=list)


def _check_inertia(name: str, inertia) -> np.ndarray:
    J = np.asarray(inertia, dtype=float)
    if J.shape == (3,):
        J = np.diag(J)
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        raise TreeError(f"body {name!r}: inertia must be a finite 3×3 matrix or 3 principal values in kg·m², "
                        f"got shape {J.shape}")
    if np.abs(J - J.T).max() > 1e-12 * max(1.0, np.abs(J).max()):
        raise TreeError(f"body {name!r}: inertia is not symmetric (J[i,j] != J[j,i]); a body's inertia "
                        "tensor J_C (eq 56) must be symmetric")
    ev = np.linalg.eigvalsh(J)
    if ev.min() <= 0.0:
        raise TreeError(f"body {name!r}: inertia is not positive definite (eigenvalues {ev} kg·m²); "
                        "check signs and units")
    return J


class BodyTree:
    """An open chain (tree) of rigid bodies: the input of the MFM derivation (eqs 50–80).

    Examples
    --------
    >>> tree = BodyTree()
    >>> tree.add("barge", mass=15.8, inertia=[0.56, 2.92, 3.36], joint=Free())
    >>> tree.add("gimbal", parent="barge", mass=0.2, inertia=[1e-4] * 3, joint=Revolute(axis=2))
    >>> tree.essential_names()
    ['xdot1', 'xdot2', 'xdot3', 'omega1', 'omega2', 'omega3', 'gimbal']
    """

    def __init__(self, *, g: float = 9.81):  # m/s^2
        self.g = float(g)
        self._bodies: dict[str, Body] = {}

    def __repr__(self) -> str:
        parts = [f"{b.name}<-{b.parent}:{type(b.joint).__name__}{getattr(b.joint, 'axis', '')}"
                 for b in self._bodies.values()]
        return f"BodyTree({', '.join(parts)}; g={self.g} m/s^2)"

    # -- building -------------------------------------------------------------------------------------
    def add(self, name: str, *, mass: float, inertia, joint: Free | Revolute,
            parent: str | None = None) -> "BodyTree":
        """Add a body; returns the tree (chainable).

        Parameters
        ----------
        name : str
        mass : float, kg
        inertia : array_like, (3, 3) or (3,), kg·m²
            Inertia about the centre of mass in body axes, or its three principal values.
        joint : Free or Revolute
        parent : str, optional
            Required for a Revolute joint; must be None for Free.
        """
        if not isinstance(name, str) or not name.isidentifier():
            raise TreeError(f"body name {name!r} must be a Python identifier (it becomes part of symbol names)")
        if name in self._bodies:
            raise TreeError(f"body {name!r} is already in the tree; body names must be unique")
        if not np.isfinite(mass) or mass <= 0:
            raise TreeError(f"body {name!r}: mass must be a positive number in kg, got {mass!r}")
        if isinstance(joint, Free):
            if parent is not None:
                raise TreeError(f"body {name!r}: a Free joint connects to the inertial frame; drop parent={parent!r}")
        elif isinstance(joint, Revolute):
            if parent is None:
                raise TreeError(f"body {name!r}: a Revolute joint needs parent=<name of the parent body>")
        else:
            raise TreeError(f"body {name!r}: joint must be Free() or Revolute(...), got {joint!r}")
        self._bodies[name] = Body(name, float(mass), _check_inertia(name, inertia), parent, joint)
        return self

    # -- structure --------------------------------------------------------------------------------------
    def validate(self) -> None:
        """Check the tree: exactly one Free root, every parent exists, no cycles (ValueError naming the body)."""
        roots = [b.name for b in self._bodies.values() if isinstance(b.joint, Free)]
        if len(roots) != 1:
            raise TreeError(f"the tree needs exactly one body with a Free() joint (the root), found {roots or 'none'}")
        for b in self._bodies.values():
            if b.parent is not None and b.parent not in self._bodies:
                raise TreeError(f"body {b.name!r}: parent {b.parent!r} is not in the tree; add it first or fix the name")
        for b in self._bodies.values():
            seen, cur = [b.name], b
            while cur.parent is not None:
                if cur.parent in seen:
                    raise TreeError(f"body {b.name!r} is on a cycle: {' -> '.join(seen + [cur.parent])}; "
                                    "a body tree must be an open chain")
                seen.append(cur.parent)
                cur = self._bodies[cur.parent]

    @property
    def root(self) -> str:
        self.validate()
        return next(b.name for b in self._bodies.values() if isinstance(b.joint, Free))

    @property
    def bodies(self) -> list[Body]:
        """Bodies in insertion order (the order of the generalized velocities X̊, eq 50)."""
        self.validate()
        return list(self._bodies.values())

    def body(self, name: str) -> Body:
        if name not in self._bodies:
            raise TreeError(f"no body named {name!r}; bodies are {list(self._bodies)}")
        return self._bodies[name]

    def depth(self, name: str) -> int:
        d, cur = 0, self._bodies[name]
        while cur.parent is not None:
            d, cur = d + 1, self._bodies[cur.parent]
        return d

    def joints(self) -> list[str]:
        """Names of the bodies with a revolute joint, in essential-velocity order (breadth first, eq 50)."""
        names = [b.name for b in self.bodies if isinstance(b.joint, Revolute)]
        return sorted(names, key=lambda n: (self.depth(n), list(self._bodies).index(n)))

    def essential_names(self) -> list[str]:
        """Names of the essential generalized velocities (eq 50)."""
        return ["xdot1", "xdot2", "xdot3", "omega1", "omega2", "omega3"] + self.joints()

    @property
    def n_dof(self) -> int:
        return 6 + len(self.joints())

    def table(self):
        """The bodies as a DataFrame: parent, joint, axis, offset (m), mass (kg), principal inertias (kg·m²)."""
        import pandas as pd

        rows = []
        for b in self.bodies:
            jt = b.joint
            rows.append({"body": b.name, "parent": b.parent or "(inertial)", "joint": type(jt).__name__,
                         "axis": f"e{jt.axis}" if isinstance(jt, Revolute) else "6 DOF",
                         "offset_m": getattr(jt, "offset", None), "mass_kg": b.mass,
                         "J1_kgm2": b.inertia[0, 0], "J2_kgm2": b.inertia[1, 1], "J3_kgm2": b.inertia[2, 2]})
        return pd.DataFrame(rows).set_index("body")

    # -- parameters -------------------------------------------------------------------------------------
    def structure(self) -> dict:
        """Everything the symbolic derivation depends on (topology, axes, which entries are zero).

        Numeric values are *not* part of it: masses, non-zero inertia entries, non-zero offsets and g
        are parameters of the compiled functions, so changing them needs no re-derivation.
        """
        out = []
        for b in self.bodies:
            jz = [bool(b.inertia[i, j] != 0.0) for i, j in _TRI]
            off = [bool(v != 0.0) for v in getattr(b.joint, "offset", (0.0, 0.0, 0.0))]
            out.append({"name": b.name, "parent": b.parent, "joint": type(b.joint).__name__,
                        "axis": getattr(b.joint, "axis", 0), "inertia_nonzero": jz, "offset_nonzero": off})
        return {"bodies": out}

    def key(self) -> str:
        """A short hash of :meth:`structure` (part of the disk-cache key)."""
        return hashlib.sha256(json.dumps(self.structure(), sort_keys=True).encode()).hexdigest()[:16]

    def parameter_names(self) -> list[str]:
        """Names of the numeric parameters, in the order of :meth:`parameters`."""
        names = []
        for b in self.bodies:
            names += [f"m_{b.name}"] + [f"J_{b.name}_{i + 1}{j + 1}" for i, j in _TRI]
            names += [f"h_{b.name}_{k}" for k in (1, 2, 3)]
        return names + ["g"]

    def parameters(self) -> np.ndarray:
        """Numeric parameter vector p: per body m (kg), J11 J12 J13 J22 J23 J33 (kg·m²), h1 h2 h3 (m); then g (m/s²)."""
        p = []
        for b in self.bodies:
            p += [b.mass] + [b.inertia[i, j] for i, j in _TRI] + list(getattr(b.joint, "offset", (0.0, 0.0, 0.0)))
        return np.array(p + [self.g], dtype=float)


_TRI = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
