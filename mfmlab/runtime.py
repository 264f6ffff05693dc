"""Run-time switches shared by notebooks, tests and the CLI.

``short_run()`` is the course's fast-mode flag (after ``underactuated.jupyter.running_as_notebook``):
the test suite sets ``MFMLAB_SHORT=1`` so notebooks shorten long simulations and studies,
while a student running the notebook by hand gets the full-length run.
"""
from __future__ import annotations

import os

__all__ = ["short_run"]


def short_run() -> bool:
    """True when long computations should be shortened (``MFMLAB_SHORT`` is set to 1/true/yes).

    Notebooks use it as ``t_end = 2.0 if short_run() else 60.0  # s``.
    """
    return os.environ.get("MFMLAB_SHORT", "").strip().lower() in {"1", "true", "yes", "on"}
