"""mfmlab: the Moving Frame Method course and wave-tank lab package.

The package computes; the notebooks in ``notebooks/`` teach. Conventions (frames, rotation
order, roll sign, time convention, RAO and spectrum units) are on one page:
``docs/conventions.md``.
"""
from mfmlab.runtime import short_run

__version__ = "0.1.0"
__all__ = ["short_run", "__version__"]
