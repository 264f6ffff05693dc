"""Small notebooks, written by the test itself, that prove the browser checks work before the course uses them.

``widget``    a FloatSlider "Rotor speed [rad/s]" (``continuous_update=False``) in an ``mfmlab-controls`` box that
              redraws an ``ipywidgets.Image`` of class ``mfmlab-figure`` (320 x 240 px: 4 x 3 in at 80 dpi).
              Its second cell shows a 3D ``FuncAnimation.to_jshtml()`` of 8 frames (180 x 180 px: 3 x 3 in at 60 dpi).
``broken``    a widget whose front-end module does not exist, a widget view without a model, a Figure that
              reaches the page only as text, then a cell that raises: every detector must fire.
``dying``     a cell that ends the kernel process: the wait must stop with the "kernel died" dialog.
"""
from __future__ import annotations

from pathlib import Path

import nbformat

KERNELSPEC = {"display_name": "Python (mfmlab)", "language": "python", "name": "mfmlab"}  # as tools/mknb.py

WIDGET_PX = (320, 240)     # px, figsize (4, 3) in x 80 dpi
ANIMATION_PX = (180, 180)  # px, figsize (3, 3) in x 60 dpi
ANIMATION_FRAMES = 8

WIDGET = '''\
import io
import numpy as np
import ipywidgets as widgets
from matplotlib.figure import Figure
from IPython.display import display


def render(omega):
    fig = Figure(figsize=(4, 3), dpi=80)
    ax = fig.add_subplot()
    t = np.linspace(0.0, 10.0, 400)
    ax.plot(t, np.sin(omega * t / 10.0))
    ax.set_title(f"rotor speed {omega:.0f} rad/s")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


slider = widgets.FloatSlider(value=10.0, min=0.0, max=100.0, step=1.0, description="Rotor speed [rad/s]",
                             continuous_update=False, style={"description_width": "initial"})
image = widgets.Image(value=render(slider.value), format="png")
image.add_class("mfmlab-figure")
controls = widgets.VBox([slider])
controls.add_class("mfmlab-controls")
slider.observe(lambda change: setattr(image, "value", render(change["new"])), names="value")
display(widgets.VBox([controls, image]))
'''

ANIMATION = f'''\
import numpy as np
import matplotlib.pyplot as plt
from matplotlib.animation import FuncAnimation
from IPython.display import HTML

fig = plt.figure(figsize=(3, 3), dpi=60)
ax = fig.add_subplot(projection="3d")
line, = ax.plot([0, 1], [0, 0], [0, 0])


def step(k):
    a = 0.6 * k
    line.set_data_3d([0, np.cos(a)], [0, np.sin(a)], [0, 0.5])
    return (line,)


anim = FuncAnimation(fig, step, frames={ANIMATION_FRAMES}, interval=100)
plt.close(fig)
HTML(anim.to_jshtml())
'''

BROKEN_WIDGET = '''\
import ipywidgets as widgets
from traitlets import Unicode


class Missing(widgets.DOMWidget):
    """A widget whose JavaScript side is not installed: JupyterLab cannot draw it."""
    _model_module = Unicode("mfmlab-no-such-extension").tag(sync=True)
    _model_module_version = Unicode("0.0.1").tag(sync=True)
    _model_name = Unicode("NoSuchModel").tag(sync=True)
    _view_module = Unicode("mfmlab-no-such-extension").tag(sync=True)
    _view_module_version = Unicode("0.0.1").tag(sync=True)
    _view_name = Unicode("NoSuchView").tag(sync=True)


Missing()
'''

ORPHAN_VIEW = '''\
from IPython.display import display

# A widget view whose model the kernel never created:
# "Loading widget...", then "Error displaying widget: model not found".
display({"application/vnd.jupyter.widget-view+json": {"model_id": "0" * 32, "version_major": 2, "version_minor": 0},
         "text/plain": "orphan widget view"}, raw=True)
'''

FIGURE_AS_TEXT = '''\
from matplotlib.figure import Figure

fig = Figure(figsize=(4, 3), dpi=80)  # no pyplot, no PNG formatter registered: the page gets only the text repr
fig.add_subplot().plot([0, 1], [1, 0])
fig
'''

BROKEN_CELL = 'raise ValueError("probe: this cell fails on purpose")\n'

DYING = 'import os\nos._exit(1)  # the kernel process ends: JupyterLab says it died and restarts it\n'

PROBES: dict[str, list[str]] = {
    "widget": [WIDGET, ANIMATION],
    "broken": [BROKEN_WIDGET, ORPHAN_VIEW, FIGURE_AS_TEXT, BROKEN_CELL],
    "dying": [DYING],
}


def write_probes(root: Path) -> dict[str, str]:
    """Write every probe notebook under ``root/probe/``; return {name: path relative to root}."""
    folder = root / "probe"
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, sources in PROBES.items():
        nb = nbformat.v4.new_notebook(metadata={"kernelspec": KERNELSPEC, "language_info": {"name": "python"}})
        nb.cells = [nbformat.v4.new_code_cell(src) for src in sources]
        nbformat.write(nb, folder / f"{name}.ipynb")
        paths[name] = f"probe/{name}.ipynb"
    return paths
