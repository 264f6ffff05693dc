"""Write a course notebook from a percent-format script (authoring aid; the .ipynb is what is committed).

Usage: python tools/mknb.py SOURCE.py OUT.ipynb

SOURCE uses ``# %%`` to start a code cell, ``# %% [markdown]`` for a Markdown cell (each line
prefixed by ``# ``), and ``# %% tags=["tests"]`` / ``tags=["hidden-tests"]`` for tagged cells.
Output has no outputs, no execution counts, deterministic cell ids and the ``mfmlab`` kernel,
so rebuilding an unchanged source gives a byte-identical file.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import nbformat

HEADER = re.compile(r"^# %%(?P<md> \[markdown\])?(?:\s+tags=(?P<tags>\[.*\]))?\s*$")

METADATA = {
    "kernelspec": {"display_name": "Python (mfmlab)", "language": "python", "name": "mfmlab"},
    "language_info": {"name": "python"},
}


def parse(text: str) -> list[dict]:
    cells: list[dict] = []
    cur: dict | None = None
    for line in text.splitlines():
        m = HEADER.match(line)
        if m:
            cur = {"md": bool(m.group("md")), "tags": json.loads(m.group("tags")) if m.group("tags") else [], "lines": []}
            cells.append(cur)
            continue
        if cur is None:
            if line.strip():
                raise SystemExit(f"mknb: text before the first '# %%' header: {line!r}")
            continue
        cur["lines"].append(line)
    return cells


def build(cells: list[dict], stem: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook(metadata=METADATA)
    for i, c in enumerate(cells):
        lines = c["lines"]
        while lines and not lines[-1].strip():
            lines.pop()
        while lines and not lines[0].strip():
            lines.pop(0)
        if c["md"]:
            src = "\n".join(l[2:] if l.startswith("# ") else l.lstrip("#") for l in lines)
            cell = nbformat.v4.new_markdown_cell(src)
        else:
            cell = nbformat.v4.new_code_cell("\n".join(lines))
        cell["id"] = f"{stem[:56]}-{i:03d}"
        if c["tags"]:
            cell["metadata"]["tags"] = c["tags"]
        nb.cells.append(cell)
    return nb


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__)
        return 2
    src, out = Path(argv[1]), Path(argv[2])
    nb = build(parse(src.read_text()), re.sub(r"[^A-Za-z0-9_-]", "-", out.stem))
    nbformat.validate(nb)
    out.write_text(nbformat.writes(nb) + "\n")
    print(f"mknb: wrote {out} ({len(nb.cells)} cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
