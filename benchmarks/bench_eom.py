"""Speed of the MFM core: derivation + compilation of the gyro-barge EOM (eq 80), cold and cached, and
evaluation of the compiled M* and N*u − F* against plain ``sympy.lambdify`` of the same expressions.

Usage: ``.venv/bin/python benchmarks/bench_eom.py [--states 2000] [--offset]``

* cold: a fresh process with an empty cache directory (``MFMLAB_CACHE`` set to a temporary folder):
  sympy derivation, cse, code generation, numba compilation and the first call;
* cached: a second fresh process with the same cache directory (module and numba machine code on disk);
* evaluation: the same random states through ``CompiledEOM.mass_matrix`` + ``rhs_terms`` (with their
  input checks), through the raw numba functions of the generated module, and through
  ``sympy.lambdify`` (numpy backend) of ``SymbolicEOM.M_star`` and ``SymbolicEOM.bias()`` with the
  numeric parameters substituted; results are compared (max relative difference is printed).
No thresholds are asserted; the numbers are printed.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

CHILD = """
import time, sys
t0 = time.perf_counter()
from mfmlab.multibody import compile_tree, gyro_barge_tree
tree = gyro_barge_tree(gimbal_offset={off!r})
eom = compile_tree(tree)
q, u = eom.make_state(omega=(0.01, 0.0, 0.0), rates=(0.3, -0.3, 1100.0, -1100.0))
eom.mass_matrix(q); eom.rhs_terms(q, u)
print(time.perf_counter() - t0, eom.symbolic is None)
"""


def timed_child(cache: str, offset) -> tuple[float, bool]:
    env = dict(os.environ, MFMLAB_CACHE=cache)
    out = subprocess.run([sys.executable, "-c", CHILD.format(off=offset)], env=env, capture_output=True,
                         text=True, check=True)
    t, cached = out.stdout.split()
    return float(t), cached == "True"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=2000, help="number of random states to evaluate")
    ap.add_argument("--offset", action="store_true", help="gyros offset from the barge CG (bigger expressions)")
    args = ap.parse_args(argv)
    offset = (0.12, 0.05, 0.08) if args.offset else (0.0, 0.0, 0.0)

    with tempfile.TemporaryDirectory() as cache:
        t_cold, c1 = timed_child(cache, offset)
        t_warm, c2 = timed_child(cache, offset)
    print(f"derive + compile + first call, cold   : {t_cold:7.2f} s (from cache: {c1})")
    print(f"load + first call, cached             : {t_warm:7.2f} s (from cache: {c2})")
    print(f"cold / cached                         : {t_cold / t_warm:7.1f} x")

    import sympy as sp

    from mfmlab.multibody import compile_tree, derive, gyro_barge_tree
    from mfmlab.frames import exp_so3

    tree = gyro_barge_tree(gimbal_offset=offset)
    eom = compile_tree(tree)
    sym = derive(tree)
    pvals = dict(zip(sym.p, tree.parameters()))
    t0 = time.perf_counter()
    Ms = sym.M_star.xreplace(pvals)
    bias = sym.bias().xreplace(pvals)
    lam_m = sp.lambdify([sym.q], Ms, "numpy")
    lam_b = sp.lambdify([sym.q, sym.u, sym.force, sym.moment, sym.tau], bias, "numpy")
    print(f"sympy.lambdify of the same expressions: {time.perf_counter() - t0:7.2f} s to build")

    rng = np.random.default_rng(2017)
    states = []
    for _ in range(args.states):
        q, u = eom.make_state(R=exp_so3(rng.normal(size=3)), angles=rng.uniform(-3, 3, 4),
                              xdot=rng.normal(size=3), omega=rng.normal(size=3),
                              rates=rng.normal(size=4) * [1, 1, 1000, 1000])
        states.append((q, u, rng.normal(size=3), rng.normal(size=3), rng.normal(size=4)))

    def run_compiled():
        return [(eom.mass_matrix(q), eom.rhs_terms(q, u, force=F, moment=M, tau=tau)) for q, u, F, M, tau in states]

    def run_lambdify():
        return [(np.asarray(lam_m(q), dtype=float), np.asarray(lam_b(q, u, F, M, tau), dtype=float).reshape(-1))
                for q, u, F, M, tau in states]

    run_compiled()  # warm up (numba dispatch)
    t0 = time.perf_counter()
    a = run_compiled()
    t_c = time.perf_counter() - t0
    t0 = time.perf_counter()
    b = run_lambdify()
    t_l = time.perf_counter() - t0
    mod, p = eom.module, eom.params
    t0 = time.perf_counter()
    for q, u, F, M, tau in states:
        mod.mass_matrix(q, p)
        mod.bias(q, u, F, M, tau, p)
    t_raw = time.perf_counter() - t0
    err = max(max(np.abs(x[0] - y[0]).max() / np.abs(y[0]).max(), np.abs(x[1] - y[1]).max() / np.abs(y[1]).max())
              for x, y in zip(a, b))
    n = args.states
    print(f"evaluate M* + (N*u - F*), compiled     : {1e6 * t_c / n:9.1f} us per state")
    print(f"evaluate M* + (N*u - F*), lambdify     : {1e6 * t_l / n:9.1f} us per state")
    print(f"evaluate, raw numba functions (no checks): {1e6 * t_raw / n:7.1f} us per state")
    print(f"speed ratio lambdify / compiled        : {t_l / t_c:9.1f} x   (max rel. difference {err:.1e})")
    print(f"speed ratio lambdify / raw numba       : {t_l / t_raw:9.1f} x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
