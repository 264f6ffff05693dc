"""The logbook's exceptions: each message says what went wrong and what to do."""
from __future__ import annotations

__all__ = ["LogbookError", "LogbookValidationError", "DuplicateRunError", "LogbookBusy", "UnknownRunError"]


class LogbookError(Exception):
    """Base class of every logbook error."""


class LogbookValidationError(LogbookError, ValueError):
    """Run metadata or a raw file failed validation; the message names the field or file."""


class UnknownRunError(LogbookError, KeyError):
    """No run, session or configuration with that id."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class DuplicateRunError(LogbookError, ValueError):
    """The raw file is already in the logbook (same SHA-256); ``run_id`` is the existing run."""

    def __init__(self, message: str, run_id: int) -> None:
        super().__init__(message)
        self.run_id = run_id


class LogbookBusy(LogbookError):
    """Another process holds the logbook's write lock longer than the busy timeout."""
