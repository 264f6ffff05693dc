"""Slider front ends for notebooks 04 and 05. The callbacks only call package functions.

Each explorer is three pieces, so the model part is testable without a display:

* a model function ``run_gyro(values)`` / ``run_stabiliser(values)`` → results;
* an update function ``update(values)`` / ``update_stabiliser(values)`` → one matplotlib Figure;
* the widget ``gyro_explorer()`` / ``stabiliser_explorer()``: ipywidgets ``FloatSlider``\\ s
  (``continuous_update=False``) whose callback renders the Figure with Agg to PNG and sets the
  ``value`` of one ``ipywidgets.Image`` (works headless and in any browser, no ipympl needed).

Stable hooks for the browser tests: slider ``description``\\ s "Rotor speed [rad/s]",
"Precession amplitude [rad]", "Precession period [s]", "Gain K"; the image has CSS class
``mfmlab-figure`` and the slider box ``mfmlab-controls``.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from mfmlab import control
from mfmlab.gyrobarge import GyroBarge, Run
from mfmlab.seakeeping import RegularWaves

__all__ = ["DEFAULTS", "STABILISER_DEFAULTS", "run_gyro", "update", "run_stabiliser", "update_stabiliser",
           "figure_png", "gyro_explorer", "stabiliser_explorer", "DESCRIPTIONS"]

#: slider key → description (the browser tests find sliders by these exact strings)
DESCRIPTIONS = {"rotor_speed": "Rotor speed [rad/s]", "amplitude": "Precession amplitude [rad]",
                "period": "Precession period [s]", "gain": "Gain K"}
DEFAULTS = {"rotor_speed": 1100.0, "amplitude": 0.3, "period": 1.0, "t_end": 10.0}  # rad/s, rad, s, s
STABILISER_DEFAULTS = {"rotor_speed": 22000.0, "amplitude": 0.3, "period": 1.0, "gain": 2.0,  # rad/s, rad, s, -
                       "t_end": 20.0, "wave_amplitude": 0.002, "wave_period": 0.86}  # s, m, s
_RANGES = {  # (min, max, step) of each slider
    "rotor_speed": (0.0, 30000.0, 100.0),  # rad/s
    "amplitude": (0.0, 1.0, 0.01),  # rad
    "period": (0.2, 5.0, 0.01),  # s
    "gain": (-5.0, 20.0, 0.1),  # -
}


def _values(values: Mapping | None, defaults: Mapping) -> dict:
    out = dict(defaults)
    for k, v in (values or {}).items():
        if k not in defaults:
            raise ValueError(f"unknown slider value {k!r}; expected one of {sorted(defaults)}")
        out[k] = float(v)
    return out


# --- notebook 04: the thesis barge ---------------------------------------------------------
def run_gyro(values: Mapping | None = None) -> Run:
    """Simulate the thesis barge (reduced model) for slider values {rotor_speed, amplitude, period, t_end}."""
    v = _values(values, DEFAULTS)
    barge = GyroBarge.from_thesis(rotor_speed=v["rotor_speed"], amplitude=v["amplitude"], period=v["period"])
    dt = min(1e-3, v["period"] / 50.0)  # s
    n_out = int(round(v["t_end"] / 0.01))
    t_end = n_out * 0.01
    every = max(1, int(round(0.01 / dt)))
    return barge.simulate(t_end=t_end, dt=0.01 / every, out_dt=0.01)


def _refresh(ax, lines, x, ys) -> None:
    for ln, y in zip(lines, ys):
        ln.set_data(x, y)
    ax.relim()
    ax.autoscale_view()


def update(values: Mapping | None = None, *, fig: Figure | None = None) -> Figure:
    """One Figure (roll rate and roll) for the slider values; what the notebook-04 widget shows.

    With ``fig`` (a Figure this function made before) the lines are updated in place, which is what
    the widget does on every slider change (no new artists: about 5× faster than a new figure).
    """
    v = _values(values, DEFAULTS)
    run = run_gyro(v)
    title1 = (f"ψ̇ = {v['rotor_speed']:.0f} rad/s, A_g = {v['amplitude']:.2f} rad, "
              f"T_g = {v['period']:.2f} s: peak |ω1| = {run.peak_roll_rate():.4f} rad/s")
    title2 = f"roll range {np.ptp(np.degrees(run.df['roll'])):.3f}°"
    df = run.df
    if fig is not None and hasattr(fig, "_mfmlab_gyro"):
        ax1, ax2 = fig._mfmlab_gyro
        _refresh(ax1, ax1.lines, df.index, [df[c] for c in ("omega1", "omega2", "omega3")])
        _refresh(ax2, ax2.lines, df.index, [np.degrees(df[c]) for c in ("roll", "pitch", "yaw")])
        ax1.set_title(title1)
        ax2.set_title(title2)
        return fig
    fig = Figure(figsize=(7.5, 4.2))  # fixed margins: constrained layout triples the redraw time
    fig.subplots_adjust(left=0.09, right=0.98, top=0.93, bottom=0.11, hspace=0.38)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    run.plot_rates(ax=ax1, title=title1)
    run.plot_angles(ax=ax2, title=title2)
    ax1.set_xlabel("")
    fig._mfmlab_gyro = (ax1, ax2)
    return fig


# --- notebook 05: the floating barge in beam seas ------------------------------------------
def run_stabiliser(values: Mapping | None = None) -> dict[str, Run]:
    """Floating LC0 model barge in regular beam waves: gyros locked / open loop (eq 108) / feedback (gain K).

    Values: rotor_speed (rad/s), amplitude (rad), period (s) of the open-loop sinusoid, gain (-),
    t_end (s), wave_amplitude (m), wave_period (s).
    """
    v = _values(values, STABILISER_DEFAULTS)
    waves = RegularWaves(amplitude=v["wave_amplitude"], period=v["wave_period"], heading_deg=90.0)
    laws = {"gyros locked": control.Hold(),
            "open loop (eq 108)": control.Sinusoid(amplitude=v["amplitude"], period=v["period"]),
            f"feedback K = {v['gain']:g}": control.RollRateFeedback(gain=v["gain"])}
    n_out = int(round(v["t_end"] / 0.01))
    runs = {}
    for name, law in laws.items():
        barge = GyroBarge.floating("LC0", "model", waves=waves, rotor_speed=v["rotor_speed"], law=law)
        runs[name] = barge.simulate(t_end=n_out * 0.01, dt=2e-3, out_dt=0.01)
    return runs


def update_stabiliser(values: Mapping | None = None, *, fig: Figure | None = None) -> Figure:
    """One Figure: roll of the three cases for the slider values (notebook-05 widget); ``fig`` as in ``update``."""
    from mfmlab.plotting.gyrobarge import plot_roll_comparison

    runs = run_stabiliser(values)
    amp = {k: 0.5 * np.ptp(np.degrees(r.df["roll"].iloc[len(r.df) // 2:])) for k, r in runs.items()}
    title = "steady roll amplitude (beam seas, LC0 model)\n" + ", ".join(f"{k}: {a:.2f}°" for k, a in amp.items())
    if fig is not None and hasattr(fig, "_mfmlab_stab"):
        ax = fig._mfmlab_stab
        dfs = list(runs.values())
        _refresh(ax, ax.lines, dfs[0].df.index, [np.degrees(r.df["roll"]) for r in dfs])
        for txt, name in zip(ax.get_legend().get_texts(), runs):
            txt.set_text(name)
        ax.set_title(title)
        return fig
    fig = Figure(figsize=(7.5, 3.8))
    fig.subplots_adjust(left=0.09, right=0.98, top=0.86, bottom=0.13)
    ax = fig.add_subplot()
    plot_roll_comparison({k: r.df for k, r in runs.items()}, ax=ax, title=title)
    fig._mfmlab_stab = ax
    return fig


# --- widgets --------------------------------------------------------------------------------
def figure_png(fig: Figure, *, dpi: int = 72) -> bytes:
    """Render a Figure with the Agg backend to PNG bytes (dpi: dots per inch)."""
    from mfmlab.plotting import figure_to_png

    return figure_to_png(fig, dpi=dpi)


def _explorer(keys, defaults, draw):
    import ipywidgets as w

    sliders = {}
    for k in keys:
        lo, hi, step = _RANGES[k]
        sliders[k] = w.FloatSlider(value=defaults[k], min=lo, max=hi, step=step, description=DESCRIPTIONS[k],
                                   continuous_update=False, style={"description_width": "initial"},
                                   layout=w.Layout(width="480px"))
    state = {"fig": draw({k: s.value for k, s in sliders.items()}, None)}
    image = w.Image(format="png", value=figure_png(state["fig"]))
    image.add_class("mfmlab-figure")
    status = w.HTML("")

    def redraw(_change=None):
        try:
            state["fig"] = draw({k: s.value for k, s in sliders.items()}, state["fig"])
            image.value = figure_png(state["fig"])
            status.value = ""
        except ValueError as exc:  # e.g. a period the integrator refuses: say so, keep the last figure
            status.value = f"<b>cannot simulate:</b> {exc}"

    for s in sliders.values():
        s.observe(redraw, names="value")
    controls = w.VBox(list(sliders.values()) + [status])
    controls.add_class("mfmlab-controls")
    box = w.VBox([controls, image])
    box.sliders, box.image, box.redraw = sliders, image, redraw  # handles for tests and notebooks
    return box


def gyro_explorer(*, t_end: float = 10.0):  # s
    """Sliders for rotor speed, precession amplitude and period; the thesis barge re-simulated on change."""
    defaults = {**DEFAULTS, "t_end": float(t_end)}
    return _explorer(("rotor_speed", "amplitude", "period"), defaults,
                     lambda v, fig: update({**v, "t_end": defaults["t_end"]}, fig=fig))


def stabiliser_explorer(*, t_end: float = 20.0):  # s
    """Sliders for rotor speed, open-loop amplitude and period, and gain K; the floating barge in beam seas."""
    defaults = {**STABILISER_DEFAULTS, "t_end": float(t_end)}
    return _explorer(("rotor_speed", "amplitude", "period", "gain"), defaults,
                     lambda v, fig: update_stabiliser({**v, "t_end": defaults["t_end"]}, fig=fig))
