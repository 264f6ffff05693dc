"""One submission's sandbox: a private copy, its own uid, resource limits, and a jailed kernel.

``Sandbox`` owns everything a submission can touch and everything it can start:

* a folder ``WORKROOT/s<uid>-<random>`` (mode 0700, owned by the submission's uid) holding the
  copy of the notebook the kernel runs;
* the kernel, launched through ``python -m mfmlab.grading.jail`` (private mount namespace,
  limits from ``Limits``, an unprivileged uid leased from a pool (``UidLease``) when the grader is root,
  because root ignores RLIMIT_NPROC and could read and write everything);
* cleanup: ``kill_all`` signals every process of that uid (so double-forked or re-parented
  children die too), then the folder is removed.
"""
from __future__ import annotations

import dataclasses
import json
import os
import pwd
import secrets
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["Limits", "Sandbox", "UidLease", "UID_BASE", "UID_COUNT", "kill_uid", "uid_processes",
           "isolation_available"]

UID_BASE = 61000  # first uid used for sandboxed kernels (uids that belong to an account are skipped)
UID_COUNT = 1000  # size of the uid pool
IPC_DIR = Path("/run/mfmlab-grade")  # short symlinks to sandboxes: unix socket paths must stay < 108 bytes
LEASE_DIR = Path("/run/mfmlab-grade-uids")  # one lock file per uid; fixed, so every grader on the machine shares it
KERNEL_NAME = "mfmlab-sandbox"


@dataclasses.dataclass(frozen=True)
class Limits:
    """Resource limits of one submission (all enforced per submission).

    Parameters
    ----------
    timeout_s : float, s
        Wall-clock budget for executing the whole notebook.
    cell_timeout_s : float, s
        Wall-clock limit of one cell (a cell over it is interrupted; the rest still run).
    call_timeout_s : float, s
        Wall-clock limit of one call of a student's function by a test.
    memory_mb : int, MB
        Address-space limit of every kernel process (RLIMIT_AS).
    cpu_s : int, s
        CPU-time limit of every kernel process (RLIMIT_CPU); default: ``timeout_s``.
    nproc : int
        Processes and threads of the submission's uid (RLIMIT_NPROC).
    fsize_mb : int, MB
        Largest file the kernel may write (RLIMIT_FSIZE).
    output_mb : float, MB
        Notebook output kept by the grader; the rest is discarded.
    scratch_mb : int, MB
        Size of each private tmpfs (``/tmp`` etc.) inside the sandbox.
    """

    timeout_s: float = 300.0  # s
    cell_timeout_s: float = 60.0  # s
    call_timeout_s: float = 30.0  # s
    memory_mb: int = 4096  # MB
    cpu_s: int | None = None  # s
    nproc: int = 64  # processes
    fsize_mb: int = 64  # MB
    output_mb: float = 2.0  # MB
    scratch_mb: int = 64  # MB

    def __post_init__(self) -> None:
        for field in ("timeout_s", "cell_timeout_s", "call_timeout_s", "memory_mb", "nproc", "fsize_mb",
                      "output_mb", "scratch_mb"):
            if getattr(self, field) <= 0:
                raise ValueError(f"Limits.{field} must be > 0, got {getattr(self, field)}")

    def rlimits(self) -> dict[str, int]:
        mb = 2**20
        return {"as": int(self.memory_mb * mb), "cpu": int(self.cpu_s or self.timeout_s),
                "nproc": int(self.nproc), "fsize": int(self.fsize_mb * mb), "nofile": 256, "core": 0}


def isolation_available() -> bool:
    """True when kernels can run as a separate uid in a private mount namespace (root on Linux)."""
    return sys.platform.startswith("linux") and os.geteuid() == 0


def uid_processes(uid: int) -> list[int]:
    """Live (non-zombie) process ids owned by real uid ``uid``."""
    pids = []
    for entry in os.scandir("/proc"):
        if not entry.name.isdigit():
            continue
        try:
            status = Path(entry.path, "status").read_text()
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
        if fields.get("State", "").strip().startswith("Z"):
            continue
        if int(fields.get("Uid", "-1").split()[0]) == uid:
            pids.append(int(entry.name))
    return pids


def kill_uid(uid: int, *, attempts: int = 50) -> bool:
    """SIGKILL every process of ``uid`` (as that uid: ``kill(-1)``), repeated until none is left.

    Needs root. Returns True when no process of ``uid`` remains.
    """
    for _ in range(attempts):
        if not uid_processes(uid):
            _reap()
            return True
        pid = os.fork()
        if pid == 0:  # child: become the uid, kill everything it owns, leave
            try:
                os.setgid(uid)
                os.setuid(uid)
                os.kill(-1, signal.SIGKILL)
            finally:
                os._exit(0)
        os.waitpid(pid, 0)
        _reap()
        time.sleep(0.02)
    return not uid_processes(uid)


def _reap() -> None:
    """Collect exited children re-parented to us (the worker is a child subreaper)."""
    try:
        while os.waitpid(-1, os.WNOHANG)[0] > 0:
            pass
    except ChildProcessError:
        pass


def _is_account(uid: int) -> bool:
    try:
        pwd.getpwuid(uid)
    except KeyError:
        return False
    return True


class UidLease:
    """An exclusive claim on one sandbox uid from the pool, safe between concurrent graders.

    Each uid has a lock file in a root-only folder; the lease holds an ``flock`` on it, so two
    grading runs on one machine never share a uid (sharing would let ``kill_uid`` of one run kill
    the other's kernels, and let two submissions touch each other's files).
    """

    def __init__(self, base: int = UID_BASE, count: int = UID_COUNT):
        import fcntl

        folder = LEASE_DIR
        folder.mkdir(mode=0o700, exist_ok=True)
        for uid in range(base, base + count):
            if _is_account(uid):
                continue
            fd = os.open(folder / f"{uid}.lock", os.O_CREAT | os.O_RDWR, 0o600)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            self.uid, self._fd = uid, fd
            kill_uid(uid)  # leftovers of an earlier, interrupted run
            return
        raise RuntimeError(f"no free sandbox uid in {base}..{base + count - 1}")

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class Sandbox:
    """The private copy, uid and kernel spec of one submission (see the module docstring).

    Parameters
    ----------
    workroot : Path
        The grader's private work folder (root-owned, mode 0711).
    uid : int or None
        The submission's uid (held through a ``UidLease``); None when not running as root.
    limits : Limits
        Resource limits of the kernel.
    hide : list of Path
        Paths the kernel must not see (covered by empty tmpfs in its mount namespace).
    """

    def __init__(self, workroot: Path, uid: int | None, limits: Limits, *, hide: list[Path] = ()):
        self.limits = limits
        self.root_mode = isolation_available() and uid is not None
        self.uid = uid if self.root_mode else None
        self.dir = workroot / f"s{uid or 0}-{secrets.token_hex(4)}"
        self.dir.mkdir(mode=0o700)
        self.spec_dir = workroot / f".spec-{self.dir.name}"
        self.spec_dir.mkdir(mode=0o700)
        if self.uid is not None:
            os.chown(self.dir, self.uid, self.uid)
        self.hide = [str(Path(p).resolve()) for p in hide] + [str(workroot.resolve())]
        if self.root_mode:
            self.hide.append(str(Path.home()))
        self.isolation = "uid+mount+network-namespace" if self.root_mode else "limits-only"
        self.transport = "ipc" if self.root_mode else "tcp"  # no network inside the sandbox: unix sockets
        self.ipc_link: Path | None = None
        if self.root_mode:
            IPC_DIR.mkdir(mode=0o711, exist_ok=True)
            self.ipc_link = IPC_DIR / self.dir.name
            self.ipc_link.symlink_to(self.dir)

    @property
    def ipc_prefix(self) -> str:
        """Path prefix of the kernel's unix sockets (through the short link), or "" for tcp."""
        return str(self.ipc_link / "k") if self.ipc_link is not None else ""

    # -- files
    def copy_in(self, notebook: Path) -> Path:
        """Copy ``notebook`` into the sandbox (owned by the sandbox uid); return the copy's path."""
        dest = self.dir / notebook.name
        shutil.copyfile(notebook, dest)
        if self.uid is not None:
            os.chown(dest, self.uid, self.uid)
        return dest

    # -- kernel
    def env(self) -> dict[str, str]:
        """The kernel's whole environment (nothing of the grader's leaks in)."""
        home = str(self.dir)
        env = {
            "PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": home, "TMPDIR": home,
            "LANG": "C.UTF-8", "MPLBACKEND": "Agg", "MPLCONFIGDIR": f"{home}/.mpl",
            "IPYTHONDIR": f"{home}/.ipython", "JUPYTER_RUNTIME_DIR": f"{home}/.jupyter",
            "JUPYTER_DATA_DIR": f"{home}/.jupyter", "JUPYTER_CONFIG_DIR": f"{home}/.jupyter",
            "NUMBA_CACHE_DIR": f"{home}/.numba", "PYTHONDONTWRITEBYTECODE": "1", "PYDEVD_DISABLE_FILE_VALIDATION": "1",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
        }
        if os.environ.get("MFMLAB_SHORT"):
            env["MFMLAB_SHORT"] = os.environ["MFMLAB_SHORT"]
        return env

    def kernel_spec_manager(self, connection_file: Path) -> Any:
        """A KernelSpecManager knowing only the jailed kernel for this sandbox."""
        from jupyter_client.kernelspec import KernelSpecManager

        cfg = {"sandbox": str(self.dir), "uid": self.uid, "gid": self.uid, "hide": self.hide,
               "limits": self.limits.rlimits(), "env": self.env(), "chown": [str(connection_file)],
               "isolate": self.root_mode, "scratch_mb": self.limits.scratch_mb, "expose": self.expose(),
               "network": not self.root_mode}
        argv = [sys.executable, "-m", "mfmlab.grading.jail", json.dumps(cfg), "--",
                sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
        spec = {"argv": argv, "display_name": "mfmlab sandbox", "language": "python",
                "interrupt_mode": "signal", "metadata": {"debugger": False}}
        kdir = self.spec_dir / KERNEL_NAME
        kdir.mkdir(exist_ok=True, mode=0o700)
        (kdir / "kernel.json").write_text(json.dumps(spec))
        return KernelSpecManager(kernel_dirs=[str(self.spec_dir)])

    @staticmethod
    def expose() -> list[str]:
        """Folders the kernel must be able to read: the Python installation, the venv, mfmlab."""
        import mfmlab

        paths = {os.path.realpath(sys.base_prefix), os.path.realpath(sys.prefix), os.path.realpath(sys.exec_prefix),
                 os.path.realpath(Path(mfmlab.__file__).parents[1])}
        return sorted(paths)

    def kill_all(self) -> None:
        """Kill every process the submission started (needs the separate uid)."""
        if self.uid is not None:
            kill_uid(self.uid)

    def cleanup(self) -> None:
        """Kill everything, then remove the copy and the kernel spec."""
        self.kill_all()
        if self.ipc_link is not None:
            self.ipc_link.unlink(missing_ok=True)
        shutil.rmtree(self.dir, ignore_errors=True)
        shutil.rmtree(self.spec_dir, ignore_errors=True)
