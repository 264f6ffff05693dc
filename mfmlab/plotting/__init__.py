"""Plot and animation helpers: the package draws, the notebooks call one function per figure.

Figures are built as :class:`matplotlib.figure.Figure` objects (no pyplot state), so they are shown in a
notebook only if IPython knows how to render them. Importing this package registers a PNG formatter for
``Figure`` in a running IPython kernel, so ``run.plot_rates()`` as the last line of a cell displays the
figure whatever the matplotlib backend (also under ``MPLBACKEND=Agg`` in the test suite).
"""
from __future__ import annotations

import io

from matplotlib.figure import Figure

__all__ = ["figure_to_png", "register_ipython_display"]


def figure_to_png(fig: Figure, *, dpi: float | None = None) -> bytes:
    """PNG bytes of a Figure rendered with Agg (dpi: dots per inch, default the figure's)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def register_ipython_display() -> bool:
    """Register the PNG formatter for Figure in the running IPython shell; False outside IPython."""
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython is installed with jupyterlab
        return False
    shell = get_ipython()
    if shell is None:
        return False
    shell.display_formatter.formatters["image/png"].for_type(Figure, figure_to_png)
    return True


register_ipython_display()
