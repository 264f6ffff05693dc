"""Turn a :class:`~mfmlab.multibody.derive.SymbolicEOM` into numba-compiled functions, cached on disk.

The expressions of M* (eq 93), N*Ẋ* − F* (eqs 94–95) and B (eq 51) go through ``sympy.cse`` and are
written as straight-line scalar Python in a module decorated with ``numba.njit(cache=True)``. The module
lives in the cache directory (``$MFMLAB_CACHE`` or ``~/.cache/mfmlab``) under ``eom/``, named by a hash
of the tree's structure (:meth:`BodyTree.key`) and of this package's derivation code, so

* a second process finds the module and numba's own cache of its machine code (no sympy at all);
* editing the derivation or code generator changes the name, so a stale file is never used;
* a corrupt or truncated file (it fails to import or its header does not match) is rebuilt.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from mfmlab.multibody.tree import BodyTree

__all__ = ["cache_dir", "code_version", "generate_source", "load_module"]

_HERE = Path(__file__).resolve().parent
_SOURCES = ("derive.py", "codegen.py", "tree.py")
_END = "# end of generated module"


def cache_dir() -> Path:
    """Directory of the compiled-EOM cache: ``$MFMLAB_CACHE/eom`` or ``~/.cache/mfmlab/eom``."""
    base = os.environ.get("MFMLAB_CACHE") or Path.home() / ".cache" / "mfmlab"
    return Path(base) / "eom"


def code_version() -> str:
    """Hash of the derivation and code-generation sources (part of the cache key)."""
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update((_HERE / name).read_bytes())
    return h.hexdigest()[:12]


class _Printer(PythonCodePrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})


def _function(name: str, args: list[tuple[str, list]], outputs: list[tuple[str, tuple, list]]) -> str:
    """Source of one njit function: unpack array arguments into scalars, cse, fill the outputs."""
    printer = _Printer()
    exprs = [e for _, _, items in outputs for _, e in items]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c_"), optimizations="basic")
    used = set()
    for e in [r for _, r in reps] + reduced:
        used |= {s.name for s in e.free_symbols}
    lines = ["@numba.njit(cache=True)", f"def {name}({', '.join(a for a, _ in args)}):"]
    for arg, syms in args:
        for i, s in enumerate(syms):
            if s.name in used:
                lines.append(f"    {s.name} = {arg}[{i}]")
    for s, e in reps:
        lines.append(f"    {s.name} = {printer.doprint(e)}")
    k = 0
    for out, shape, items in outputs:
        lines.append(f"    {out} = np.zeros({shape})")
        for idx, _ in items:
            e = reduced[k]
            k += 1
            if e != 0:
                lines.append(f"    {out}[{', '.join(map(str, idx))}] = {printer.doprint(e)}")
    lines.append(f"    return {', '.join(o for o, _, _ in outputs)}")
    return "\n".join(lines) + "\n"


def generate_source(sym, header: str) -> str:
    """Python source of the compiled module for a SymbolicEOM ``sym``.

    Functions (all arrays float64, 1-D unless stated):
    ``mass_matrix(q, p) -> (n, n)`` M* (eq 93); ``bias(q, u, force, moment, tau, p) -> (n,)``
    N*Ẋ* − F* (eqs 94–95); ``b_matrix(q, p) -> (6·nb, n)`` B (eq 51).
    """
    n = len(sym.u)
    Ms = sym.M_star
    tri = [((i, j), Ms[i, j]) for i in range(n) for j in range(i, n)]
    bias = sym.bias()
    B = sym.B
    parts = [header, "import math\nimport numpy as np\nimport numba\n\n"]
    src_m = _function("mass_matrix_upper", [("q", sym.q), ("p", sym.p)], [("out", (n, n), tri)])
    parts.append(src_m)
    parts.append(
        "\n@numba.njit(cache=True)\ndef mass_matrix(q, p):\n"
        "    out = mass_matrix_upper(q, p)\n"
        f"    for i in range({n}):\n        for j in range(i):\n            out[i, j] = out[j, i]\n"
        "    return out\n\n")
    parts.append(_function("bias", [("q", sym.q), ("u", sym.u), ("force", sym.force), ("moment", sym.moment),
                                    ("tau", sym.tau), ("p", sym.p)],
                           [("out", (n,), [((i,), bias[i]) for i in range(n)])]))
    parts.append("\n")
    parts.append(_function("b_matrix", [("q", sym.q), ("p", sym.p)],
                           [("out", B.shape, [((i, j), B[i, j]) for i in range(B.shape[0]) for j in range(n)])]))
    return "".join(parts)


def _header(tree: BodyTree) -> str:
    return f"# mfmlab compiled EOM; tree {tree.key()}; code {code_version()}; n {tree.n_dof}\n"


def module_path(tree: BodyTree) -> Path:
    return cache_dir() / f"eom_{tree.key()}_{code_version()}.py"


def _import(path: Path) -> ModuleType:
    name = f"mfmlab_eom_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.modules[name] = mod
    return mod


def load_module(tree: BodyTree, *, rebuild: bool = False) -> tuple[ModuleType, object | None]:
    """Return (compiled module, SymbolicEOM or None if it came from the cache).

    Parameters
    ----------
    tree : BodyTree
    rebuild : bool
        Ignore the cache and derive again.
    """
    from mfmlab.multibody.derive import derive

    path = module_path(tree)
    header = _header(tree)
    if not rebuild and path.exists():
        try:
            text = path.read_text()
            if text.startswith(header) and text.rstrip().endswith(_END):
                mod = _import(path)
                if all(hasattr(mod, f) for f in ("mass_matrix", "bias", "b_matrix")):
                    return mod, None
        except Exception:  # corrupt cache: fall through and rebuild
            pass
    sym = derive(tree)
    src = generate_source(sym, header) + f"\n{_END}\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    except OSError:  # cache directory not writable (e.g. a sandbox): use a private temporary one
        path = Path(tempfile.mkdtemp(prefix="mfmlab-eom-")) / path.name
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(src)
    os.replace(tmp, path)  # atomic: parallel test workers never see half a file
    return _import(path), sym
