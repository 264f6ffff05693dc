"""Speed of the gyro-barge simulator, printed as ratios against baselines measured in the same run.

    .venv/bin/python benchmarks/bench_simulate.py

1. 60 s simulated of the full floating model (LC0 model scale, regular beam waves, roll-rate feedback,
   ψ̇ = 22000 rad/s) with mfmlab's numba RK4 + exp map (dt = 1 ms), against real time (target ≥ 1000×).
2. The same model derived independently with Kane's method (sympy.physics.mechanics: ZYX angles,
   prescribed gimbal angle and rotor spin), (a) through ``sympy.lambdify`` + ``scipy.integrate.solve_ivp``
   and (b) through pydy's generated code (``pydy.codegen.ode_function_generators``, Cython backend, the
   lambdify backend if Cython cannot compile) + ``solve_ivp``; target ≥ 5× faster than both.
   The baselines use an open-loop gimbal (the sinusoid of eq 108) because a feedback servo state has no
   place in the prescribed-motion Kane model; mfmlab is timed on that case too.
3. A slider update (simulate 10 s + redraw to PNG, ``mfmlab.widgets.update``): median of 7 (target < 100 ms).

No asserts: the numbers are printed. Agreement of the three integrations is printed too (max |Δroll|).
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np

from mfmlab import control, widgets
from mfmlab.gyro.reference import kane_system
from mfmlab.gyrobarge import GyroBarge
from mfmlab.seakeeping import RegularWaves

T_SIM = 60.0  # s simulated
DT = 1e-3  # s, mfmlab RK4 step
RTOL, ATOL = 1e-9, 1e-12  # solve_ivp tolerances of the baselines


def _barge(law) -> GyroBarge:
    return GyroBarge.floating("LC0", "model", waves=RegularWaves(amplitude=0.002, period=0.86),
                              rotor_speed=22000.0, law=law)


def _time(fn, repeat: int = 3) -> tuple[float, float, object]:
    """Best wall time and best CPU time of this process (s) over ``repeat`` calls, and the last result.

    CPU time (``time.process_time``) is printed beside wall time because the machine may be shared:
    under contention the wall time includes waiting for a core, the CPU time does not.
    """
    best, best_cpu, out = float("inf"), float("inf"), None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def lambdify_baseline(sysd, y0, t_eval):
    import sympy as sp
    from scipy.integrate import solve_ivp

    args = [sysd["t"], *sysd["q"], *sysd["u"], *sysd["spec"], *sysd["consts"]]
    Mfun = sp.lambdify(args, sysd["M"], "numpy")
    Ffun = sp.lambdify(args, sysd["F"], "numpy")
    gimbal = sysd["gimbal"]

    def rhs(tt, y):
        a = (tt, *y, *gimbal(tt), *sysd["values"])
        return np.linalg.solve(np.asarray(Mfun(*a), float), np.asarray(Ffun(*a), float).ravel())

    return solve_ivp(rhs, (0.0, t_eval[-1]), y0, method="DOP853", t_eval=t_eval, rtol=RTOL, atol=ATOL)


def pydy_baseline(sysd):
    """Generate pydy's ODE function; returns (solve(y0, t_eval), (backend, generation time s))."""
    from pydy.codegen.ode_function_generators import generate_ode_function
    from scipy.integrate import solve_ivp

    gimbal = sysd["gimbal"]
    spec = sysd["spec"]
    kinds = []
    for gen in ("cython", "lambdify"):
        try:
            t0 = time.perf_counter()
            f = generate_ode_function(sysd["F"], list(sysd["q"]), list(sysd["u"]), sysd["consts"],
                                      mass_matrix=sysd["M"], specifieds=spec, generator=gen,
                                      constants_arg_type="array", specifieds_arg_type="array")
            kinds.append((gen, time.perf_counter() - t0))
            break
        except Exception as exc:  # noqa: BLE001 - report and fall back
            print(f"  pydy {gen} backend failed ({type(exc).__name__}: {exc}); trying the next one")
    else:  # pragma: no cover
        raise RuntimeError("no pydy backend worked")

    def rhs(tt, y):
        return f(y, tt, gimbal(tt), sysd["values"])

    def solve(y0, t_eval):
        return solve_ivp(rhs, (0.0, t_eval[-1]), y0, method="DOP853", t_eval=t_eval, rtol=RTOL, atol=ATOL)

    return solve, kinds[-1]


def main() -> None:
    print(f"bench_simulate: {T_SIM:g} s simulated, full floating model (LC0 model scale, beam waves)")
    fb = _barge(control.RollRateFeedback(gain=2.0))
    fb.simulate(t_end=1.0, dt=DT)  # JIT warm-up
    t_fb, c_fb, run_fb = _time(lambda: fb.simulate(t_end=T_SIM, dt=DT, out_dt=0.01))
    print(f"  mfmlab RK4 + exp map, feedback law, dt = {DT:g} s: wall {t_fb * 1e3:7.1f} ms -> {T_SIM / t_fb:6.0f}x real time; "
          f"CPU {c_fb * 1e3:7.1f} ms -> {T_SIM / c_fb:6.0f}x (target >= 1000x)")

    law = control.Sinusoid(amplitude=0.3, period=1.0)
    ol = _barge(law)
    t_ol, c_ol, run_ol = _time(lambda: ol.simulate(t_end=T_SIM, dt=DT, out_dt=0.01))
    print(f"  mfmlab RK4 + exp map, open loop (eq 108):        wall {t_ol * 1e3:7.1f} ms -> {T_SIM / t_ol:6.0f}x real time; "
          f"CPU {c_ol * 1e3:7.1f} ms -> {T_SIM / c_ol:6.0f}x")

    t0 = time.perf_counter()
    sysd = kane_system(ol, law)
    print(f"  Kane derivation (sympy.physics.mechanics): {time.perf_counter() - t0:.1f} s (not timed below)")
    t_eval = run_ol.df.index.to_numpy()
    y0 = np.zeros(6)

    t_lam, c_lam, sol_l = _time(lambda: lambdify_baseline(sysd, y0, t_eval), repeat=1)
    print(f"  sympy lambdify + solve_ivp DOP853 (rtol {RTOL:g}): wall {t_lam * 1e3:8.1f} ms, CPU {c_lam * 1e3:8.1f} ms "
          f"-> mfmlab (open loop) is {t_lam / t_ol:6.1f}x faster wall, {c_lam / c_ol:6.1f}x CPU (target >= 5x)")

    f_pydy, (gen, t_gen) = pydy_baseline(sysd)
    print(f"  pydy {gen} code generation: {t_gen:.1f} s (not counted)")
    t_pydy, c_pydy, sol_p = _time(lambda: f_pydy(y0, t_eval), repeat=2)
    print(f"  pydy {gen} + solve_ivp DOP853 (rtol {RTOL:g}):  wall {t_pydy * 1e3:8.1f} ms, CPU {c_pydy * 1e3:8.1f} ms "
          f"-> mfmlab (open loop) is {t_pydy / t_ol:6.1f}x faster wall, {c_pydy / c_ol:6.1f}x CPU (target >= 5x)")

    roll = run_ol.df["roll"].to_numpy()
    print(f"  agreement: max |roll_mfmlab - roll_lambdify| = {np.abs(roll - sol_l.y[0]).max():.2e} rad, "
          f"max |roll_mfmlab - roll_pydy| = {np.abs(roll - sol_p.y[0]).max():.2e} rad "
          f"(roll amplitude {np.abs(roll).max():.2e} rad)")

    fig = widgets.update()  # the widget's persistent figure (warm-up)
    widgets.figure_png(fig)
    times, cpus = [], []
    for _ in range(7):
        t0, c0 = time.perf_counter(), time.process_time()
        widgets.figure_png(widgets.update({"rotor_speed": 1100.0 + 100.0 * len(times)}, fig=fig))
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    print(f"  slider update (simulate 10 s + redraw the figure in place + PNG): median wall "
          f"{statistics.median(times) * 1e3:.1f} ms, CPU {statistics.median(cpus) * 1e3:.1f} ms of 7 (target < 100 ms)")
    try:
        import os
        print(f"  load average during the run: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    except OSError:  # pragma: no cover
        pass
    print(f"  feedback run peak |phi| = {np.abs(run_fb.df['phi']).max():.3f} rad")


if __name__ == "__main__":
    main()
