"""Debian's Chromium driven by Playwright: find it, say exactly why not, launch it with the right flags."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"  # Debian package `chromium` (tools/system-deps.sh installs it)

# Flags: as root Chromium refuses to start without --no-sandbox; the rest stop it from phoning home, which on
# a machine without internet turns into long timeouts (QUIC probes, component updates, sync, first-run UI).
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--headless=new",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
]


def chromium_path() -> str | None:
    """Path of Debian's Chromium (``$MFMLAB_CHROMIUM`` overrides), or None when it is not installed."""
    path = os.environ.get("MFMLAB_CHROMIUM", CHROMIUM)
    return path if Path(path).is_file() and os.access(path, os.X_OK) else None


def why_unavailable() -> str | None:
    """The exact reason the browser tests cannot run here, or None when they can."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError as exc:
        return (f"the playwright Python package is not importable ({exc}); "
                "install environment.txt into .venv (it pins playwright)")
    if chromium_path() is None:
        where = os.environ.get("MFMLAB_CHROMIUM", CHROMIUM)
        how = "apt-get is available" if shutil.which("apt-get") else "apt-get is not available on this machine"
        return (f"Debian's Chromium is not installed at {where} (tools/system-deps.sh installs the `chromium` "
                f"package when it can: {how}; see /tmp/mfmlab-apt.log); the browser tests never download a browser")
    return None


def launch(playwright, user_data_dir: Path, *, viewport: tuple[int, int] = (1400, 1000)):  # px
    """Launch Chromium with a fresh profile in ``user_data_dir``; return the persistent browser context."""
    return playwright.chromium.launch_persistent_context(
        str(user_data_dir),
        executable_path=chromium_path() or CHROMIUM,
        args=CHROMIUM_ARGS,
        headless=True,
        viewport={"width": viewport[0], "height": viewport[1]},
        accept_downloads=False,
    )
