"""The content-addressed, read-only store of raw files beside the logbook database.

A file with SHA-256 ``abcdef…`` lives at ``ROOT/ab/cdef…`` with mode 0444. Files are written
atomically: copied (and hashed in the same pass) into ``ROOT/.incoming/``, fsynced, made
read-only, then renamed into place, and the directory is fsynced. A process killed at any
moment leaves either no file or a complete one; an unfinished temporary file in
``.incoming/`` or a stored file no database row points to is an *orphan*: harmless, reported by
``verify``, never deleted by the logbook (raw data is never deleted).
"""
from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["RawStore", "sha256_file", "CHUNK"]

CHUNK = 1 << 20  # bytes read per step when hashing or copying
READ_ONLY = 0o444


def sha256_file(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(CHUNK):
            h.update(block)
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class RawStore:
    """Raw files addressed by their SHA-256, under one root directory.

    Parameters
    ----------
    root : path
        The store directory (``DIR/raw`` for a SQLite logbook; for PostgreSQL the shared
        directory given with the URL).
    """

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)
        self.incoming = self.root / ".incoming"

    def create(self) -> None:
        """Make the store's directories (idempotent)."""
        self.incoming.mkdir(parents=True, exist_ok=True)

    def path(self, sha256: str) -> Path:
        """Where the file with this hash lives (whether or not it exists)."""
        if len(sha256) != 64 or any(c not in "0123456789abcdef" for c in sha256):
            raise ValueError(f"sha256: {sha256!r} is not a 64-character lower-case hex digest")
        return self.root / sha256[:2] / sha256[2:]

    def put(self, source: str | os.PathLike) -> tuple[str, int]:
        """Copy ``source`` into the store atomically; return ``(sha256, size in bytes)``.

        If a file with the same content is already stored, nothing is written.
        """
        if not self.incoming.is_dir():
            raise FileNotFoundError(f"raw store {self.root}: directory missing; run `mfmlab log init` first")
        fd, tmp = tempfile.mkstemp(prefix="import-", dir=self.incoming)
        h, size = hashlib.sha256(), 0
        try:
            with open(source, "rb") as src, os.fdopen(fd, "wb") as dst:
                while block := src.read(CHUNK):
                    h.update(block)
                    dst.write(block)
                    size += len(block)
                dst.flush()
                os.fsync(dst.fileno())
            digest = h.hexdigest()
            final = self.path(digest)
            if final.exists():
                os.unlink(tmp)
                return digest, size
            os.chmod(tmp, READ_ONLY)
            final.parent.mkdir(exist_ok=True)
            os.replace(tmp, final)  # atomic on one file system
            _fsync_dir(final.parent)
            return digest, size
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def put_bytes(self, data: bytes, name_hint: str = "data") -> tuple[str, int]:
        """Store ``data`` (e.g. a CSV rendered in memory); return ``(sha256, size in bytes)``."""
        fd, tmp = tempfile.mkstemp(prefix=f"bytes-{name_hint}-", dir=self.incoming)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        try:
            return self.put(tmp)
        finally:
            os.unlink(tmp)

    def check(self, sha256: str) -> str:
        """``"ok"``, ``"missing"``, ``"modified"`` (content no longer hashes to its name) or ``"writable"``."""
        p = self.path(sha256)
        if not p.is_file():
            return "missing"
        if sha256_file(p) != sha256:
            return "modified"
        if p.stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH):
            return "writable"
        return "ok"

    def stored(self) -> Iterator[str]:
        """Hashes of every file in the store (by name, not re-hashed)."""
        if not self.root.is_dir():
            return
        for sub in sorted(self.root.iterdir()):
            if len(sub.name) == 2 and sub.is_dir():
                for f in sorted(sub.iterdir()):
                    yield sub.name + f.name

    def unfinished(self) -> list[Path]:
        """Temporary files left in ``.incoming/`` by an interrupted import."""
        return sorted(self.incoming.glob("*")) if self.incoming.is_dir() else []
