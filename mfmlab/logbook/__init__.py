"""The lab logbook: tank sessions, model configurations and runs, with read-only raw files.

An embedded SQLite store by default (a directory ``DIR`` holding ``logbook.sqlite`` and
``raw/``), or a shared PostgreSQL server given by URL; both through one SQLAlchemy Core code path.
See :class:`Logbook` for the Python API and ``mfmlab log --help`` for the command line.
"""
from mfmlab.logbook.active import current
from mfmlab.logbook.errors import (
    DuplicateRunError,
    LogbookBusy,
    LogbookError,
    LogbookValidationError,
    UnknownRunError,
)
from mfmlab.logbook.schema import HEADINGS, KINDS, LOADING_CONDITIONS, SCHEMA_VERSION
from mfmlab.logbook.store import Logbook

__all__ = [
    "Logbook", "current", "LogbookError", "LogbookValidationError", "DuplicateRunError", "LogbookBusy",
    "UnknownRunError", "SCHEMA_VERSION", "KINDS", "LOADING_CONDITIONS", "HEADINGS",
]
