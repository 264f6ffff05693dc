"""Figures for notebooks 01–03: frame triads in 3D, a B-matrix column check, printed vs corrected runs.

Every function returns its matplotlib Figure.
"""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

__all__ = ["plot_frames", "plot_b_column", "plot_runs"]

_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")  # e1, e2, e3


def plot_frames(poses: dict, *, scale: float = 1.0,  # m, length of each drawn basis vector
                title: str = "Frames (e1 red, e2 green, e3 blue)") -> Figure:
    """Draw each frame's basis e^(α) = e^I R^(α) (eq 3) at its origin x^(α) (eq 1).

    Parameters
    ----------
    poses : dict name -> (R, x) or name -> E
        R (3, 3) body-to-inertial rotation and x (3,) origin in m, or a 4×4 frame connection matrix (eq 6).
    scale : float, m
    title : str
    """
    fig = plt.figure(figsize=(5.5, 5))
    ax = fig.add_subplot(projection="3d")
    pts = []
    for i, (name, pose) in enumerate(poses.items()):
        if isinstance(pose, np.ndarray) and pose.shape == (4, 4):
            R, x = pose[:3, :3], pose[:3, 3]
        else:
            R, x = (np.asarray(a, dtype=float) for a in pose)
        for k in range(3):
            ax.quiver(*x, *(scale * R[:, k]), color=_AXIS_COLOURS[k], linewidth=2)
        ax.text(*(x + scale * np.array([0.08, 0.08, -0.25 * (i % 3)])), name, fontsize=8)
        pts += [x] + [x + scale * R[:, k] for k in range(3)]
    allp = np.array(pts)
    lo, hi = allp.min(axis=0) - 0.2 * scale, allp.max(axis=0) + 0.2 * scale
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
           xlabel="x1 (m)", ylabel="x2 (m)", zlabel="x3 (m)", title=title)
    ax.set_box_aspect(hi - lo)  # equal scale on the three axes: right angles look right
    return fig


def plot_b_column(b_column, fd_column, labels, *, title: str = "B-matrix column vs finite difference") -> Figure:
    """Bar chart of one column of B (eq 51) next to a finite difference of the forward kinematics.

    Parameters
    ----------
    b_column, fd_column : array_like (6·n_bodies,)
        ẋ_C (m/s) and ω (rad/s) entries of every body per unit essential velocity.
    labels : list of str
        One label per entry.
    """
    b, fd = np.asarray(b_column, dtype=float), np.asarray(fd_column, dtype=float)
    fig, ax = plt.subplots(figsize=(9, 3.2))
    i = np.arange(b.size)
    ax.bar(i - 0.2, b, width=0.4, label="B column (symbolic, eq 51)")
    ax.bar(i + 0.2, fd, width=0.4, label="finite difference")
    ax.set_xticks(i, labels, rotation=90, fontsize=7)
    ax.set(ylabel="velocity per unit rate", title=title)
    ax.legend()
    fig.tight_layout()
    return fig


def plot_runs(runs: dict[str, pd.DataFrame], columns=("omega1", "omega2", "pitch_deg"), *,
              title: str = "Thesis case (section 10.1)") -> Figure:
    """One panel per column, one line per run (e.g. multibody / corrected / printed).

    Parameters
    ----------
    runs : dict label -> DataFrame indexed by t (s)
    columns : column names to plot (their units are in the names: omega in rad/s, *_deg in degrees)
    """
    fig, axes = plt.subplots(len(columns), 1, figsize=(8, 2.3 * len(columns)), sharex=True)
    axes = np.atleast_1d(axes)
    styles = ["-", "--", ":", "-."]
    for ax, col in zip(axes, columns):
        for k, (label, df) in enumerate(runs.items()):
            ax.plot(df.index, df[col], styles[k % 4], label=label, linewidth=1.6)
        unit = "deg" if col.endswith("_deg") else "rad/s"
        ax.set_ylabel(f"{col} ({unit})" if not col.endswith("_deg") else col)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return fig
