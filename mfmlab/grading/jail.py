"""The first process of a sandboxed kernel: isolate, limit, drop privileges, then ``exec`` the kernel.

Run as ``python -m mfmlab.grading.jail CONFIG_JSON -- KERNEL_ARGV...`` (``sandbox.Sandbox`` writes
that command into the kernel spec). As root it

1. enters a private network namespace (no network at all; the kernel talks to the grader over
   unix sockets in its own folder) and a private mount namespace: fresh tmpfs over ``/tmp``, ``/var/tmp``, ``/dev/shm`` and
   ``/run/lock`` (the only world-writable places), the submission's copy bind-mounted at
   ``/tmp/sandbox``, and every ``hide`` path (the tests, the other submissions, the solutions,
   the grader's work folder, root's home) covered by an empty, unreadable tmpfs;
2. sets the resource limits (address space, CPU time, processes, file size, open files, no core);
3. switches to the submission's own unprivileged uid/gid (no supplementary groups,
   ``no_new_privs``, killed if the grader dies) and a clean environment.

Without root it can only set the limits (RLIMIT_NPROC is skipped: it would count the grader's
own processes); ``Sandbox.isolation`` reports which level was used.
"""
from __future__ import annotations

import ctypes
import json
import os
import resource
import signal
import sys

CLONE_NEWNS, CLONE_NEWNET = 0x00020000, 0x40000000
MS_NOSUID, MS_NODEV, MS_BIND, MS_REC, MS_PRIVATE = 2, 4, 4096, 16384, 1 << 18
PR_SET_PDEATHSIG, PR_SET_NO_NEW_PRIVS = 1, 38
INSIDE = "/tmp/sandbox"
SCRATCH = ("/tmp", "/var/tmp", "/dev/shm", "/run/lock")

_libc = ctypes.CDLL(None, use_errno=True)


def _check(rc: int, what: str) -> None:
    if rc != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"jail: {what}: {os.strerror(err)}")


def _mount(src: str | None, target: str, fstype: str | None, flags: int, data: str | None) -> None:
    enc = (lambda s: s.encode() if s is not None else None)
    _check(_libc.mount(enc(src), enc(target), enc(fstype), flags, enc(data)), f"mount {target}")


def _under(path: str, folder: str) -> bool:
    return path == folder or path.startswith(folder.rstrip("/") + "/")


def isolate_files(sandbox: str, hide: list[str], scratch_mb: int, expose: list[str]) -> str:
    """Private mount namespace as described above; returns the sandbox path inside it.

    ``expose`` lists folders the kernel needs (the Python installation, the venv, the checkout)
    that may lie under a hidden folder (e.g. a pyenv Python in root's home) or under a scratch
    folder (a checkout in /tmp): they are bind-mounted back into the empty tmpfs that covers them,
    and nothing else of it is visible (hidden folders inside them are covered afterwards).
    """
    _check(_libc.unshare(CLONE_NEWNS), "unshare(CLONE_NEWNS)")
    _mount(None, "/", None, MS_REC | MS_PRIVATE, None)
    fd = os.open(sandbox, os.O_PATH | os.O_DIRECTORY)
    keep = {p: os.open(p, os.O_PATH | os.O_DIRECTORY) for p in expose if os.path.isdir(p)}
    for d in SCRATCH:
        if os.path.isdir(d) and not os.path.islink(d):
            _mount("tmpfs", d, "tmpfs", MS_NOSUID | MS_NODEV, f"size={scratch_mb}m,mode=1777")
    os.mkdir(INSIDE, 0o700)
    _mount(f"/proc/self/fd/{fd}", INSIDE, None, MS_BIND, None)
    if not os.path.isdir(sandbox):  # also at its real path: the kernel's ipc sockets are named by it
        os.makedirs(sandbox, mode=0o755)
        _mount(f"/proc/self/fd/{fd}", sandbox, None, MS_BIND, None)
    os.close(fd)
    for e in sorted(keep, key=len):  # needed folders under a scratch dir (e.g. a checkout in /tmp): put back
        if any(_under(e, d) for d in SCRATCH) and not os.path.isdir(e):
            os.makedirs(e, mode=0o755)
            _mount(f"/proc/self/fd/{keep[e]}", e, None, MS_BIND | MS_REC, None)
    for p in hide:
        if _under(sandbox, p):  # an ancestor of the copy (the work folder): its other entries are 0700 anyway
            continue
        if os.path.isdir(p) and not os.path.islink(p):
            inner = [e for e in keep if _under(e, p)]
            _mount("tmpfs", p, "tmpfs", MS_NOSUID | MS_NODEV, f"size=64k,mode={'711' if inner else '000'}")
            for e in inner:
                os.makedirs(e, mode=0o755, exist_ok=True)
                _mount(f"/proc/self/fd/{keep[e]}", e, None, MS_BIND | MS_REC, None)
        elif os.path.isfile(p):
            _mount("/dev/null", p, None, MS_BIND, None)
    for k in keep.values():
        os.close(k)
    return INSIDE


def set_limits(limits: dict[str, int], *, nproc: bool) -> None:
    """Soft = hard limits, so the kernel cannot raise them again."""
    table = {"as": resource.RLIMIT_AS, "fsize": resource.RLIMIT_FSIZE, "nofile": resource.RLIMIT_NOFILE,
             "core": resource.RLIMIT_CORE}
    for key, res in table.items():
        if limits.get(key) is not None:
            resource.setrlimit(res, (limits[key], limits[key]))
    if limits.get("cpu") is not None:  # soft: SIGXCPU; hard a little later: SIGKILL
        resource.setrlimit(resource.RLIMIT_CPU, (limits["cpu"], limits["cpu"] + 2))
    if nproc and limits.get("nproc") is not None:
        resource.setrlimit(resource.RLIMIT_NPROC, (limits["nproc"], limits["nproc"]))


def main(argv: list[str]) -> None:
    if len(argv) < 4 or argv[2] != "--":
        sys.exit("usage: python -m mfmlab.grading.jail CONFIG_JSON -- KERNEL_ARGV...")
    cfg, cmd = json.loads(argv[1]), argv[3:]
    sandbox, uid, gid = cfg["sandbox"], cfg.get("uid"), cfg.get("gid")
    root = os.geteuid() == 0
    inside = sandbox
    if root:
        for f in cfg.get("chown", []):
            os.chown(f, uid, gid)
            os.chmod(f, 0o600)
        if cfg.get("network") is False:  # a private network namespace: no interfaces but a down loopback
            _check(_libc.unshare(CLONE_NEWNET), "unshare(CLONE_NEWNET)")
        if cfg.get("isolate", True):
            inside = isolate_files(sandbox, cfg.get("hide", []), int(cfg.get("scratch_mb", 64)),
                                   cfg.get("expose", []))
    cmd = [a.replace(sandbox, inside) for a in cmd]
    env = {k: v.replace(sandbox, inside) for k, v in cfg["env"].items()}
    os.chdir(inside)
    set_limits(cfg.get("limits", {}), nproc=root and uid is not None)
    if root and uid is not None:
        os.setgroups([])
        os.setgid(gid)
        os.setuid(uid)
    _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
    _libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    os.umask(0o077)
    os.execve(cmd[0], cmd, env)


if __name__ == "__main__":
    main(sys.argv)
