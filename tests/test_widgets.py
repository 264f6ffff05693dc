"""Slider front ends (notebooks 04–05): model functions without a display, widget wiring headless."""
from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from mfmlab import widgets
from mfmlab.gyrobarge import GyroBarge


def test_update_returns_figure_of_the_requested_run():
    """update(values) simulates through the package: its run's peak roll rate equals the closed form
    −2J3ψ̇ sin A/J11(A) for the slider values (1e-6 rad/s), and it returns one Figure."""
    vals = {"rotor_speed": 2500.0, "amplitude": 0.45, "period": 2.0, "t_end": 4.0}  # peak at t = 0.5 s, on an output row
    run = widgets.run_gyro(vals)
    want = float(-GyroBarge.from_thesis(rotor_speed=2500.0).roll_rate_from_rest(0.45))
    assert run.peak_roll_rate() == pytest.approx(want, abs=1e-6)
    fig = widgets.update(vals)
    assert isinstance(fig, Figure) and len(fig.axes) == 2


def test_bad_slider_key_is_refused():
    """An unknown key in values raises ValueError naming it."""
    with pytest.raises(ValueError, match="rotor_sped"):
        widgets.update({"rotor_sped": 1.0})


def test_stabiliser_feedback_beats_locked_gyros():
    """Notebook-05 model: with K = 2 the steady roll is smaller than with the gyros locked."""
    runs = widgets.run_stabiliser({"t_end": 16.0})
    amp = {k: np.ptp(r.df["roll"].loc[10.0:]) for k, r in runs.items()}
    assert amp["feedback K = 2"] < amp["gyros locked"]
    assert isinstance(widgets.update_stabiliser({"t_end": 2.0}), Figure)


def test_gyro_explorer_wiring_changes_the_image():
    """The explorer has the three sliders with the exact descriptions, continuous_update=False, the CSS
    classes the browser tests use, and moving a slider replaces the PNG in the Image widget."""
    pytest.importorskip("ipywidgets")
    box = widgets.gyro_explorer(t_end=2.0)
    descs = {s.description for s in box.sliders.values()}
    assert descs == {"Rotor speed [rad/s]", "Precession amplitude [rad]", "Precession period [s]"}
    assert all(s.continuous_update is False for s in box.sliders.values())
    assert "mfmlab-figure" in box.image._dom_classes
    assert "mfmlab-controls" in box.children[0]._dom_classes
    before = box.image.value
    assert before[:8] == b"\x89PNG\r\n\x1a\n"
    box.sliders["rotor_speed"].value = 5000.0
    assert box.image.value != before and box.image.value[:4] == b"\x89PNG"


def test_stabiliser_explorer_has_gain_slider():
    """Notebook 05's explorer adds the "Gain K" slider."""
    pytest.importorskip("ipywidgets")
    box = widgets.stabiliser_explorer(t_end=2.0)
    assert {s.description for s in box.sliders.values()} >= {"Gain K", "Rotor speed [rad/s]"}
    before = box.image.value
    box.sliders["gain"].value = 8.0
    assert box.image.value != before


def test_update_in_place_matches_a_fresh_figure():
    """update(values, fig=previous) redraws the same Figure in place with the same data a fresh call draws."""
    fig = widgets.update({"t_end": 2.0})
    again = widgets.update({"rotor_speed": 3000.0, "t_end": 2.0}, fig=fig)
    fresh = widgets.update({"rotor_speed": 3000.0, "t_end": 2.0})
    assert again is fig
    for a, b in zip(again.axes, fresh.axes):
        for la, lb in zip(a.lines, b.lines):
            np.testing.assert_array_equal(la.get_ydata(), lb.get_ydata())
        assert a.get_title() == b.get_title()
