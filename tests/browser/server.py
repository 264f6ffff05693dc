"""A throw-away JupyterLab server for browser tests.

The server runs from the interpreter that runs the tests (``sys.executable -m jupyter lab``, i.e. ``.venv``), so
it sees the ``mfmlab`` kernel registered in ``.venv/share/jupyter/kernels`` and the ipywidgets / ipympl front-end
extensions installed there. Everything it writes (settings, workspaces, runtime files, checkpoints, the
executed notebooks themselves) goes into a temporary folder: the repository's notebooks stay without outputs.
"""
from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

# JupyterLab user settings for a test run (plugin id -> settings). Each one removes a source of flakiness.
LAB_SETTINGS: dict[str, dict] = {
    # Render every cell: with windowing, cells far below the viewport are not in the DOM and cannot be checked.
    "@jupyterlab/notebook-extension:tracker": {"windowingMode": "none"},
    # No "would you like news?" toast and no update check: the test machine has no internet.
    "@jupyterlab/apputils-extension:notification": {"checkForUpdates": False, "fetchNews": "false"},
    # We save explicitly before leaving a notebook; no autosave racing the checks.
    "@jupyterlab/docmanager-extension:plugin": {"autosave": False},
}

# What the course notebooks read besides themselves (copied next to them, as in the repository).
COURSE_FOLDERS = ("notebooks", "data")


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Linux: deliver SIGTERM to the server when the test process dies, even by SIGKILL (no orphaned servers)."""
    import ctypes
    import signal

    PR_SET_PDEATHSIG = 1
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port on ``host`` that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def copy_course(repo: Path, dest: Path) -> Path:
    """Copy the course folders of ``repo`` into ``dest`` (the server's root) and return ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in COURSE_FOLDERS:
        src = repo / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    return dest


def write_lab_settings(settings_dir: Path, settings: dict[str, dict] = LAB_SETTINGS) -> None:
    """Write JupyterLab user settings files (``<pkg>/<plugin>.jupyterlab-settings``) under ``settings_dir``."""
    for plugin_id, values in settings.items():
        package, plugin = plugin_id.split(":")
        path = settings_dir / package / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values, indent=1))


class JupyterLabServer:
    """``jupyter lab`` on a free localhost port, with a token, in temporary folders.

    Parameters
    ----------
    root_dir : Path
        Folder the server serves (a temporary copy of the course, never the repository).
    state_dir : Path
        Temporary folder for settings, workspaces, runtime/config/data dirs and the server log.
    python : str
        Interpreter to run ``-m jupyter lab`` with; the test interpreter (``.venv``) by default.
    startup_timeout : float, s
        How long to wait for the server to answer ``/api/status``.
    """

    def __init__(self, root_dir: Path, state_dir: Path, *, python: str = sys.executable,
                 startup_timeout: float = 90.0) -> None:  # s
        self.root_dir = Path(root_dir)
        self.state_dir = Path(state_dir)
        self.python = python
        self.startup_timeout = startup_timeout
        self.token = secrets.token_hex(16)
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log_path = self.state_dir / "jupyterlab.log"
        self.proc: subprocess.Popen | None = None

    # -- environment -------------------------------------------------------------------------------------------
    def env(self) -> dict[str, str]:
        """The server's environment: the test environment minus anything that would leak in or out."""
        env = dict(os.environ)
        # Kernels inherit this: a student's kernel uses the inline backend, not the test suite's Agg.
        env.pop("MPLBACKEND", None)
        env.pop("JUPYTER_PATH", None)
        for var, sub in (("JUPYTER_RUNTIME_DIR", "runtime"), ("JUPYTER_CONFIG_DIR", "config"),
                         ("JUPYTER_DATA_DIR", "data"), ("IPYTHONDIR", "ipython")):
            env[var] = str(self.state_dir / sub)
            (self.state_dir / sub).mkdir(parents=True, exist_ok=True)
        env["MFMLAB_SHORT"] = "1"  # long studies take their short path, as under nbclient
        env["PYTHONUNBUFFERED"] = "1"
        return env

    def argv(self) -> list[str]:
        return [
            self.python, "-m", "jupyter", "lab",
            "--no-browser",
            "--ServerApp.ip=127.0.0.1",
            f"--ServerApp.port={self.port}",
            "--ServerApp.port_retries=0",
            f"--IdentityProvider.token={self.token}",
            f"--ServerApp.root_dir={self.root_dir}",
            "--ServerApp.terminals_enabled=False",
            f"--LabApp.user_settings_dir={self.state_dir / 'settings'}",
            f"--LabApp.workspaces_dir={self.state_dir / 'workspaces'}",
            # window.jupyterapp: lets the driver read cell models and kernel state (as JupyterLab's own Galata does).
            "--LabApp.expose_app_in_browser=True",
            "--LabApp.news_url=",
        ] + (["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else [])  # CI runs as root

    # -- life cycle -------------------------------------------------------------------------------------------
    def start(self) -> "JupyterLabServer":
        write_lab_settings(self.state_dir / "settings")
        (self.state_dir / "workspaces").mkdir(parents=True, exist_ok=True)
        log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(self.argv(), cwd=self.root_dir, env=self.env(), stdout=log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
        log.close()  # the child holds its own descriptor
        self.wait_ready()
        return self

    def wait_ready(self) -> None:
        """Poll ``/api/status`` until the server answers; raise with the log tail if it dies or times out."""
        deadline = time.monotonic() + self.startup_timeout
        while time.monotonic() < deadline:
            if self.proc is not None and self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with code {self.proc.returncode}:\n{self.log_tail()}")
            try:
                self.api("GET", "/api/status", timeout=2.0)
                return
            except (urllib.error.URLError, ConnectionError, TimeoutError, OSError):
                time.sleep(0.3)
        raise RuntimeError(f"jupyter lab did not answer on {self.url} within {self.startup_timeout:.0f} s:\n"
                           f"{self.log_tail()}")

    def api(self, method: str, path: str, *, timeout: float = 10.0):  # s
        """Call the server's REST API with the token; return the decoded JSON (or None)."""
        req = urllib.request.Request(self.url + path, method=method,
                                     headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(req, timeout=timeout) as r:
            body = r.read()
        return json.loads(body) if body else None

    def lab_url(self, path: str = "") -> str:
        """URL of JupyterLab opening ``path`` (relative to the root dir), with the token."""
        tree = f"/tree/{path}" if path else ""
        return f"{self.url}/lab{tree}?reset&token={self.token}"

    def shutdown_kernels(self) -> None:
        for k in self.api("GET", "/api/kernels") or []:
            try:
                self.api("DELETE", f"/api/kernels/{k['id']}")
            except urllib.error.URLError:
                pass

    def stop(self) -> None:
        if self.proc is None or self.proc.poll() is not None:
            return
        try:
            self.shutdown_kernels()
        except (urllib.error.URLError, OSError):
            pass
        self.proc.terminate()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)

    def log_tail(self, n: int = 40) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return "(no log)"

    def __enter__(self) -> "JupyterLabServer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
