"""Exercises and grading: ``test``/``check`` for notebooks, ``assign`` and ``grade`` for instructors."""
from mfmlab.grading.registry import check, test

__all__ = ["check", "test"]
