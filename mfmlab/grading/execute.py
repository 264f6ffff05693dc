"""Executing one submission in its sandboxed kernel with nbclient, whatever the notebook does.

``NotebookRun`` runs the code cells top to bottom like "Run All" with errors allowed, so a broken
cell costs only what depends on it. A cell over its time limit is interrupted; a kernel that
dies (``os._exit``, a signal, the CPU limit) or ignores the interrupt is replaced by a fresh one
that re-runs the cells that had worked, skipping the bad cell (also after a MemoryError), so the answers defined elsewhere
are still graded. Captured output is capped. Afterwards the kernel stays up for the tests.
"""
from __future__ import annotations

import asyncio
import dataclasses
import os
import subprocess
import time
from typing import Any

import nbformat
import zmq
import zmq.asyncio
from jupyter_client import AsyncKernelManager, BlockingKernelClient
from jupyter_core.utils import run_sync
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError

from mfmlab.grading.sandbox import Sandbox

__all__ = ["Event", "NotebookRun", "close_client", "STATUS_ORDER", "MAX_MESSAGE_BYTES"]

MAX_MESSAGE_BYTES = 64 * 2**20  # one kernel message; a bigger one is dropped by zmq
MAX_RESTARTS = 3
#: Submission statuses, worst first (the worst event of a run names its status).
STATUS_ORDER = ("memory", "killed", "timeout", "error", "ok")
_KIND_STATUS = {"stuck": "timeout", "flood": "error"}  # internal event kinds -> statuses
SKIP_ON_REPLAY = ("killed", "stuck", "memory", "flood", "timeout")  # cells not re-run in a fresh kernel


@dataclasses.dataclass
class Event:
    """Something that went wrong in one cell: ``kind`` is memory / killed / timeout / error."""

    cell: int
    kind: str
    message: str

    def __str__(self) -> str:
        return f"cell {self.cell}: {self.kind}: {self.message}"


FLOOD_FACTOR = 8  # output beyond FLOOD_FACTOR x the kept cap stops the cell


def _context(kind: type) -> Any:
    """A private zmq context: messages over ``MAX_MESSAGE_BYTES`` refused, sockets never linger."""
    ctx = kind()
    ctx.setsockopt(zmq.MAXMSGSIZE, MAX_MESSAGE_BYTES)
    ctx.setsockopt(zmq.LINGER, 0)
    return ctx


def close_client(kc: BlockingKernelClient) -> None:
    """Stop a client's channels and destroy its context (a context left to the garbage collector
    can block the process for ever in ``zmq_ctx_term``)."""
    try:
        kc.stop_channels()
    finally:
        kc.context.destroy(linger=0)


class CappedClient(NotebookClient):
    """An nbclient that keeps at most ``output_cap`` bytes of output and discards the rest.

    A cell that goes on printing past ``FLOOD_FACTOR`` times the cap is interrupted at once and
    ``flooded`` is set (the runner then restarts the kernel without it, which also drops the
    backlog of messages still queued in the kernel).
    """

    def __init__(self, nb: nbformat.NotebookNode, *, output_cap: int, **kw: Any):
        super().__init__(nb, **kw)
        self.output_cap, self.output_bytes, self.truncated = output_cap, 0, False
        self.flooded = False
        self.timed_out = False  # set when the current cell hit its time limit (and was interrupted)

    async def _async_handle_timeout(self, timeout, cell=None):  # noqa: ANN001 - nbclient's signature
        self.timed_out = True
        return await super()._async_handle_timeout(timeout, cell)

    def output(self, outs, msg, display_id, cell_index):  # noqa: ANN001 - nbclient's signature
        content = msg.get("content", {})
        size = len(content.get("text", "")) + sum(len(str(v)) for v in content.get("data", {}).values()) \
            + sum(len(s) for s in content.get("traceback", []))
        self.output_bytes += size
        if self.output_bytes > FLOOD_FACTOR * max(self.output_cap, 2**20) and not self.flooded:
            self.flooded = True
            asyncio.ensure_future(self.km.interrupt_kernel())
        if self.output_bytes > self.output_cap and msg.get("msg_type") != "error":  # errors carry the status: kept
            if not self.truncated:
                self.truncated = True
                outs.append(nbformat.v4.new_output("stream", name="stderr",
                                                   text="[mfmlab grade: output over the limit was discarded]\n"))
            return None
        return super().output(outs, msg, display_id, cell_index)


class NotebookRun:
    """Execute ``nb`` in ``sandbox``'s kernel; keep the kernel for remote test calls.

    Parameters
    ----------
    nb : NotebookNode
        The submission (already copied into the sandbox).
    sandbox : Sandbox
        Where and how the kernel runs.
    """

    def __init__(self, nb: nbformat.NotebookNode, sandbox: Sandbox):
        self.nb, self.sandbox, self.limits = nb, sandbox, sandbox.limits
        self.events: dict[int, Event] = {}
        self.km: AsyncKernelManager | None = None
        self.client: CappedClient | None = None
        self.restarts = 0
        self._ctx: zmq.Context | None = None
        self.output_bytes = 0
        self.truncated = False
        self.deadline = 0.0

    # -- kernel life cycle
    def _start(self) -> None:
        ctx = self._ctx = _context(zmq.asyncio.Context)
        conn = self.sandbox.dir / "kernel.json"
        ipc = {"ip": self.sandbox.ipc_prefix} if self.sandbox.transport == "ipc" else {}
        self.km = AsyncKernelManager(kernel_name="mfmlab-sandbox", context=ctx, connection_file=str(conn),
                                     transport=self.sandbox.transport, **ipc,
                                     kernel_spec_manager=self.sandbox.kernel_spec_manager(conn))
        remaining = lambda cell: int(max(1, min(self.limits.cell_timeout_s, self.deadline - time.monotonic())))  # noqa: E731
        self.client = CappedClient(
            self.nb, km=self.km, output_cap=int(self.limits.output_mb * 2**20) - self.output_bytes,
            timeout_func=remaining, interrupt_on_timeout=True, allow_errors=True, startup_timeout=60,
            error_on_timeout={"ename": "TimeoutError", "evalue": "cell time limit reached", "traceback": []},
            iopub_timeout=5, shutdown_kernel="immediate")
        quiet = {} if os.environ.get("MFMLAB_GRADE_DEBUG") else {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.client.start_new_kernel(cwd=str(self.sandbox.dir), **quiet)  # kernel's own fds: never captured
        self.client.start_new_kernel_client()

    def _stop(self) -> None:
        if self.client is not None:
            self.output_bytes += self.client.output_bytes
            self.truncated |= self.client.truncated
            try:
                self.client._cleanup_kernel()  # nbclient's own shutdown + channel cleanup
            except Exception:  # noqa: BLE001 - the kernel may already be gone
                pass
        self.sandbox.kill_all()
        if self._ctx is not None:  # never leave a context to the garbage collector: its term() can block
            self._ctx.destroy(linger=0)
            self._ctx = None
        self.client = None

    def alive(self) -> bool:
        return self.km is not None and bool(run_sync(self.km.is_alive)())

    def _idle_within(self, seconds: float) -> bool:
        """True when the kernel answers a trivial request within ``seconds`` (after an interrupt)."""
        kc = self.blocking_client()
        try:
            msg_id = kc.execute("", silent=True, store_history=False)
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    msg = kc.get_shell_msg(timeout=max(0.05, end - time.monotonic()))
                except Exception:  # noqa: BLE001 - queue.Empty
                    return False
                if msg.get("parent_header", {}).get("msg_id") == msg_id:
                    return True
            return False
        finally:
            close_client(kc)

    def blocking_client(self) -> BlockingKernelClient:
        """A new blocking client on the running kernel (messages capped at ``MAX_MESSAGE_BYTES``);
        close it with ``close_client``."""
        assert self.km is not None
        kc = BlockingKernelClient(context=_context(zmq.Context))
        kc.load_connection_info(self.km.get_connection_info())
        kc.start_channels()
        return kc

    # -- execution
    def run(self) -> None:
        """Execute every code cell (see the module docstring); never raises for the notebook's sake."""
        self.deadline = time.monotonic() + self.limits.timeout_s
        while True:
            self._start()
            broken_at = self._run_cells()
            if broken_at is None:
                return
            if self.restarts >= MAX_RESTARTS or time.monotonic() >= self.deadline:
                if not self.alive():  # an empty kernel, so tests say "not defined" instead of failing to connect
                    self._stop()
                    self._start()
                return
            self._stop()
            self.restarts += 1

    def _run_cells(self) -> int | None:
        """Run the cells not yet known to be bad; the index of a cell that broke the kernel, or None."""
        assert self.client is not None
        for i, cell in enumerate(self.nb.cells):
            if cell.cell_type != "code" or i in self.events and self.events[i].kind in SKIP_ON_REPLAY:
                continue
            if time.monotonic() >= self.deadline:
                self._record(Event(i, "timeout", f"not run: the notebook's {self.limits.timeout_s:g} s budget is used up"))
                return None
            self.client.timed_out = self.client.flooded = False
            printed_before = self.client.output_bytes
            try:
                self.client.execute_cell(cell, i)
            except DeadKernelError:
                self._record(Event(i, "killed", "the kernel died while running this cell"), force=True)
                return i
            except CellTimeoutError:
                self._record(Event(i, "timeout", "time limit reached"))
                self.events[i].kind = "stuck"
                return i
            err = next((o for o in cell.get("outputs", []) if o.get("output_type") == "error"), None)
            if self.client.flooded or self.client.timed_out and \
                    self.client.output_bytes - printed_before > self.client.output_cap:
                cap = FLOOD_FACTOR * max(self.limits.output_mb, 1.0)
                self._record(Event(i, "flood", f"printed more than {cap:g} MB, so it was stopped and the kernel "
                                               "was restarted without it"))
                return i
            if self.client.timed_out:
                self._record(Event(i, "timeout", f"interrupted after the {self.limits.cell_timeout_s:g} s cell limit"))
                if not self._idle_within(5.0):
                    self.events[i].message += "; it ignored the interrupt, so the kernel was restarted"
                    self.events[i].kind = "stuck"
                    return i
            elif err is None:
                continue
            elif err.get("ename") == "MemoryError":  # the kernel may be left without memory: start afresh
                self._record(Event(i, "memory", f"MemoryError (limit {self.limits.memory_mb} MB); "
                                                "the kernel was restarted without this cell"))
                return i
            else:
                self._record(Event(i, "error", f"{err.get('ename')}: {str(err.get('evalue'))[:300]}"))
        return None

    def _record(self, event: Event, *, force: bool = False) -> None:
        if force or event.cell not in self.events:
            self.events[event.cell] = event

    # -- summary
    def status(self) -> str:
        kinds = {_KIND_STATUS.get(e.kind, e.kind) for e in self.events.values()}
        return next((s for s in STATUS_ORDER if s in kinds), "ok")

    def notes(self) -> list[str]:
        out = [str(Event(e.cell, _KIND_STATUS.get(e.kind, e.kind), e.message))
               for _, e in sorted(self.events.items())]
        if self.truncated or (self.client is not None and self.client.truncated):
            out.append(f"output over {self.limits.output_mb:g} MB was discarded")
        return out

    def close(self) -> None:
        """Shut the kernel down and kill everything the submission started."""
        self._stop()
