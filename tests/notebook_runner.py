"""Execute a notebook headless with nbclient (Agg backend, short-run flag) and return it."""
from __future__ import annotations

import os
from pathlib import Path

import nbclient
import nbformat

CELL_TIMEOUT_S = 120  # s, per cell


def execute_notebook(path: Path, *, allow_errors: bool = False, timeout: int = CELL_TIMEOUT_S) -> nbformat.NotebookNode:
    """Run every cell of ``path`` top to bottom in a fresh kernel; raise on the first error cell."""
    nb = nbformat.read(path, as_version=4)
    os.environ["MPLBACKEND"] = "Agg"
    os.environ["MFMLAB_SHORT"] = "1"
    client = nbclient.NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",  # the interpreter running the tests (.venv)
        allow_errors=allow_errors,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    return nb


def error_outputs(nb: nbformat.NotebookNode) -> list[str]:
    """Error messages of every cell whose output is an error."""
    errs = []
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                errs.append(f"cell {i}: {out.get('ename')}: {out.get('evalue')}")
    return errs


def assert_ran_cleanly(nb: nbformat.NotebookNode, path: Path) -> None:
    """Every code cell of an executed notebook ran (has an execution count) and none produced an error."""
    skipped = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and c.source.strip() and c.get("execution_count") is None]
    assert not skipped, f"{path.name}: code cells {skipped} never ran"
    errors = error_outputs(nb)
    assert not errors, f"{path.name}: error outputs: {errors}"
