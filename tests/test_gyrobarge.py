"""The gyro-barge simulator against independent truths (thesis eqs 80, 89–108, section 10.3)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mfmlab import control
from mfmlab.frames import euler_zyx, exp_so3, log_so3
from mfmlab.gyro import dynamics as dyn
from mfmlab.gyrobarge import GyroBarge, SimulationDiverged
from mfmlab.seakeeping import RegularWaves

THESIS = GyroBarge.from_thesis()


# --- the reduced model against the general multibody model (eq 80) -------------------------
@pytest.fixture(scope="module")
def general_tree():
    """The MFM-core helper's general EOM of eq 80 for a gyro barge with offset, anisotropic gyros."""
    compiled = pytest.importorskip("mfmlab.multibody.compiled")
    gyro = pytest.importorskip("mfmlab.multibody.gyro")
    offs = ((0.05, 0.1, 0.2), (-0.03, -0.1, 0.15))
    tree = gyro.gyro_barge_tree(gimbal_inertia=(1.0e-4, 1.2e-4, 0.9e-4), rotor_inertia=(4.0e-5, 4.0e-5, 7.4e-5),
                                gimbal_mass=0.25, rotor_mass=0.15, gimbal_offset=offs[0], gimbal_offset_2=offs[1],
                                g=0.0)  # no gravity: the weight of offset gyros is part of GM in our model
    return compiled.compile_tree(tree), offs


def test_reduced_model_matches_general_multibody_eom_at_random_states(general_tree):
    """ω̇ of mfmlab.gyro.dynamics equals rows 4–6 of eq 80 (multibody.barge_response) at 25 random
    states: barge R, ω, gimbal angles/rates/accelerations, rotor speeds and accelerations, external
    moment, offset gyros (parallel-axis terms), translation frozen. Tolerance 1e-10 relative."""
    eom, offs = general_tree
    J0 = np.diag([0.5564, 2.9217, 3.3592])
    for s in offs:
        s = np.asarray(s)
        J0 = J0 + 0.4 * (s @ s * np.eye(3) - np.outer(s, s))  # gimbal 0.25 kg + rotor 0.15 kg per gyro
    g = np.array([1.0e-4, 1.2e-4, 0.9e-4])
    rng = np.random.default_rng(20170601)
    for _ in range(25):
        R = exp_so3(rng.normal(size=3))
        w = rng.normal(scale=0.5, size=3)
        ang = rng.uniform(-1.5, 1.5, size=4)
        rates = np.concatenate([rng.normal(scale=3.0, size=2), rng.normal(scale=1500.0, size=2)])
        acc = rng.normal(scale=20.0, size=4)
        M = rng.normal(size=3)
        want = eom.barge_response(R, w, ang, rates, acc, moment=M)["omega_dot"]
        got = dyn.omega_dot_general(w, ang[:2].copy(), rates[:2].copy(), acc[:2].copy(), rates[2:].copy(),
                                    acc[2:].copy(), J0, g, 4.0e-5, 7.4e-5, M)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())


def test_mirrored_pair_matches_printed_corrected_eqs_100_to_102():
    """For the thesis's mirrored pair the compiled RHS equals the corrected eqs 100–102 as typed out by
    mfmlab.multibody.reduced (a second, hand-written form); 50 random states, tolerance 1e-12."""
    reduced = pytest.importorskip("mfmlab.multibody.reduced")
    P = THESIS.pack("reduced")
    rng = np.random.default_rng(7)
    for _ in range(50):
        w = rng.normal(size=3)
        phi, phid = rng.uniform(-1.2, 1.2), rng.normal(scale=2.0)
        M = rng.normal(size=3)
        # gyro 1 (φ2 = φ, ψ̇3 = +ψ̇); the multibody form is written in gyro 2's (φ4, ψ̇5) = (−φ, −ψ̇)
        got = dyn.omega_dot_general(w, np.array([phi, -phi]), np.array([phid, -phid]), np.zeros(2),
                                    np.array([1100.0, -1100.0]), np.zeros(2), P["J0"], P["gp"][:3],
                                    P["gp"][3], P["gp"][4], M)
        want = reduced.omega_dot_reduced(w, -phi, -phid, -1100.0, J_barge=(0.5564, 2.9217, 3.3592),
                                         J_gimbal=100.32e-6, J_rotor=74.44e-6, moment=M)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)


# --- the thesis case (section 10.1, Figs 24–25) -------------------------------------------
@pytest.fixture(scope="module")
def thesis_run():
    return THESIS.simulate(t_end=10.0, dt=1e-3, out_dt=0.01)


def test_thesis_case_pitch_and_yaw_rates_are_exactly_zero(thesis_run):
    """From rest, mirrored gyros cancel: ω2 = ω3 = 0 exactly (section 10.1, Fig. 24: "ω3 ... is equal to 0")."""
    assert (thesis_run.df["omega2"] == 0.0).all() and (thesis_run.df["omega3"] == 0.0).all()
    assert (thesis_run.df["pitch"] == 0.0).all() and (thesis_run.df["yaw"] == 0.0).all()


def test_thesis_case_obeys_roll_first_integral(thesis_run):
    """H1 = (J1 + 2J_g + J_r(1 + sin²φ)) ω1 + 2 J_r ψ̇ sin φ stays 0 (eq 100 with ω2 = ω3 = 0, M1 = 0),
    so ω1(t) = −2 J_r ψ̇ sin φ(t) / J11(φ(t)). Tolerances (RK4 at dt = 1 ms): |H1| ≤ 1e-10 of the gyro
    momentum 2J_rψ̇ (≈ 0.16 N·m·s), ω1 within 1e-10 rad/s."""
    df = thesis_run.df
    H1 = THESIS.roll_first_integral(df["phi"], df["omega1"])
    assert np.abs(H1).max() < 1e-10 * 2 * 74.44e-6 * 1100.0
    np.testing.assert_allclose(df["omega1"], THESIS.roll_rate_from_rest(df["phi"]), atol=1e-10)
    # and the generic momentum routine agrees with the closed form
    np.testing.assert_allclose(thesis_run.roll_momentum(), H1, atol=1e-16)


def test_thesis_case_reproduces_section_10_3_numbers(thesis_run):
    """Section 10.3: "angular velocities up to 0.08 rad/s and roll angles up to 1.6 degrees".
    Closed form: peak |ω1| = 2J_rψ̇ sin A_g / J11(A_g) = 0.08694 rad/s; the roll range is |∫ω1 dt| over a
    half period, checked against scipy.integrate.quad of the closed form (tolerance 1e-9 rad)."""
    from scipy.integrate import quad

    peak = float(-THESIS.roll_rate_from_rest(0.3))
    assert abs(thesis_run.peak_roll_rate() - peak) < 1e-6
    assert 0.08 <= peak < 0.09  # "up to 0.08 rad/s"
    law = control.Sinusoid(amplitude=0.3, period=1.0)
    roll_half, _ = quad(lambda t: THESIS.roll_rate_from_rest(law.phi(t)), 0.0, 0.5, epsabs=1e-14)
    assert abs(thesis_run.df["roll"].loc[0.5] - roll_half) < 1e-9
    lo, hi = thesis_run.roll_range_deg()
    assert abs((hi - lo) - 1.6) < 0.05  # "roll angles up to 1.6 degrees"


def test_euler_columns_agree_with_frames_euler_zyx(thesis_run):
    """roll/pitch/yaw columns are frames.euler_zyx of the stored R (ZYX, docs/conventions.md), 1e-14 rad."""
    run = GyroBarge.from_thesis().replace(mirror=False).simulate(t_end=1.0, dt=1e-3, out_dt=0.1,
                                                                omega0=(0.1, -0.2, 0.3))
    for i in range(0, len(run.df), 3):
        want = euler_zyx(run.R[i])
        np.testing.assert_allclose(run.df[["roll", "pitch", "yaw"]].iloc[i], want, atol=1e-14)


# --- numerical method ---------------------------------------------------------------------
def _errors(barge, dts, t_end, omega0, **kw):
    ref = barge.simulate(t_end=t_end, dt=0.04, method="dop853", omega0=omega0, rtol=1e-13, atol=1e-15, **kw)
    out = []
    for dt in dts:
        run = barge.simulate(t_end=t_end, dt=dt, out_dt=0.04, omega0=omega0, **kw)
        ew = np.abs(run.df[["omega1", "omega2", "omega3"]].to_numpy() - ref.df[["omega1", "omega2", "omega3"]].to_numpy()).max()
        er = max(np.linalg.norm(log_so3(a.T @ b)) for a, b in zip(run.R, ref.R))
        out.append(max(ew, er))
    return np.array(out)


@pytest.mark.parametrize("model", ["reduced", "full"])
def test_rk4_exp_map_converges_at_fourth_order_to_dop853(model):
    """RK4 + exp map (RKMK4) error against DOP853 (rtol 1e-13) falls as dt⁴: the fitted log-log slope over
    dt = 0.04 … 0.005 s lies in [3.7, 4.3]. A tumbling, non-mirrored case (ω, R fully 3D); the full
    model adds the attitude-dependent righting moment (eq 103–104 coupling)."""
    barge = GyroBarge.from_thesis(rotor_speed=3000.0).replace(mirror=False)
    if model == "full":
        barge = GyroBarge.floating("LC0", "model", rotor_speed=3000.0).replace(mirror=False)
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    err = _errors(barge, dts, 2.0, (0.5, -0.8, 1.2), attitude0=(0.1, -0.05, 0.2))
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert 3.7 <= slope <= 4.3, f"errors {err} give slope {slope:.2f}"


def test_literal_eq_104_midpoint_update_is_only_second_order():
    """eq 104 as printed (R exp(Δt ω̂(t+Δt/2)), ω(t+Δt/2) ≈ mean) is a 2nd-order rotation update:
    slope in [1.7, 2.3] on the same tumbling case; the RKMK update is the one we use."""
    barge = GyroBarge.from_thesis(rotor_speed=3000.0).replace(mirror=False)
    dts = np.array([0.04, 0.02, 0.01, 0.005])
    err = _errors(barge, dts, 2.0, (0.5, -0.8, 1.2), rotation="midpoint")
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert 1.7 <= slope <= 2.3, f"errors {err} give slope {slope:.2f}"


@pytest.mark.parametrize("rotor_speed", [0.0, 1100.0])
def test_locked_gimbals_conserve_momentum_and_energy(rotor_speed):
    """Gimbals locked at φ = 0.4 rad, no external moment: the barge is a gyrostat, so the inertial
    angular momentum R(J_tω + h) is constant (vector, 1e-10 relative) and so is ½ωᵀJ_tω (the kinetic
    energy for ψ̇ = 0; the gyrostat energy integral otherwise), 1e-10 relative, over 20 s."""
    barge = GyroBarge.from_thesis(rotor_speed=rotor_speed, law=control.Hold(phi=0.4)).replace(mirror=False)
    run = barge.simulate(t_end=20.0, dt=1e-3, out_dt=0.1, omega0=(0.6, -0.4, 0.9))
    Hb = barge.angular_momentum(run.df)
    HI = np.einsum("nij,nj->ni", run.R, Hb)
    np.testing.assert_allclose(HI, np.broadcast_to(HI[0], HI.shape), rtol=0, atol=1e-10 * np.linalg.norm(HI[0]))
    P = barge.pack()
    phi = 0.4
    h = np.array([2 * P["gp"][4] * rotor_speed * math.sin(phi), 0.0, 2 * P["gp"][4] * rotor_speed * math.cos(phi)])
    w = run.df[["omega1", "omega2", "omega3"]].to_numpy()
    from mfmlab.frames import rot_y
    D = np.diag(P["gp"][:3] + np.array([P["gp"][3], P["gp"][3], P["gp"][4]]))  # gimbal + rotor, gimbal axes
    Jt = P["J0"] + 2 * rot_y(phi) @ D @ rot_y(phi).T  # both gyros at φ = 0.4 (not mirrored)
    np.testing.assert_allclose(Hb, w @ Jt.T + h, rtol=1e-12)  # H = J_t ω + h
    E = 0.5 * np.einsum("ni,ij,nj->n", w, Jt, w)
    np.testing.assert_allclose(E, E[0], rtol=1e-10)


# --- the floating model ---------------------------------------------------------------------
def test_floating_free_decay_period_and_damping():
    """LC0 model scale, gyros locked and not spinning, 2° initial roll: zero-crossing period equals
    2π√(I/ΔgGM)/√(1 − ζ²) within 0.2 % (eq 81) and successive peaks decay by exp(−2πζ/√(1−ζ²))
    within 1 % (ζ from Table 3 test 16, our reading)."""
    barge = GyroBarge.floating("LC0", "model", rotor_speed=0.0, law=control.Hold())
    sk = barge.seakeeping
    run = barge.simulate(t_end=6.0, dt=1e-3, attitude0=(math.radians(2.0), 0.0, 0.0))
    r = run.df["roll"].to_numpy()
    t = run.df.index.to_numpy()
    z = np.where(np.diff(np.sign(r)) > 0)[0]
    tz = t[z] - r[z] * (t[z + 1] - t[z]) / (r[z + 1] - r[z])
    Td = np.diff(tz).mean()
    zeta = sk.damping_ratio
    want = barge.natural_roll_period() / math.sqrt(1 - zeta**2)
    assert abs(Td / want - 1) < 2e-3
    peaks = [r[(t >= a) & (t < b)].max() for a, b in zip(tz[:-1], tz[1:])]
    ratio = np.array(peaks[1:]) / np.array(peaks[:-1])
    np.testing.assert_allclose(ratio, math.exp(-2 * math.pi * zeta / math.sqrt(1 - zeta**2)), rtol=1e-2)
    assert abs(sk.natural_period - 0.845) < 1e-3  # LC0 model period, Table 3 test 16


def test_floating_regular_beam_waves_steady_amplitude_matches_linear_theory():
    """Small regular beam waves (1 mm, T = 1.2 s), gyros off: the steady roll amplitude equals the
    linear single-dof response |M|/√((k − Iω²)² + (Bω)²) within 1 %."""
    barge = GyroBarge.floating("LC0", "model", waves=RegularWaves(amplitude=0.001, period=1.2),
                               rotor_speed=0.0, law=control.Hold())
    run = barge.simulate(t_end=40.0, dt=2e-3, out_dt=0.01)
    P = barge.pack("full")
    kT, B1 = P["hp"][0], P["hp"][2]
    I = P["J0"][0, 0] + 2 * (P["gp"][0] + P["gp"][3])
    M = P["waves"][0, 0]
    om = 2 * math.pi / 1.2
    want = M / math.hypot(kT - I * om**2, B1 * om)
    steady = run.df["roll"].loc[30.0:]
    got = 0.5 * (steady.max() - steady.min())
    assert abs(got / want - 1) < 1e-2


def test_stepper_reproduces_simulate_for_program1():
    """BargeStepper driven chunk by chunk with program 1's (φ, φ̇) equals simulate(law=program1) to
    1e-12 (chunks of 0.01 s, rate switch at 0.8 s on a chunk boundary), reduced and floating."""
    for barge in (GyroBarge.from_thesis(law=control.program1()),
                  GyroBarge.floating("LC0", "model", law=control.program1())):
        run = barge.simulate(t_end=1.5, dt=1e-3, out_dt=0.01)
        st = barge.stepper(dt=1e-3)
        law = control.program1()
        rolls, rates = [], []
        for k in range(150):
            t0 = k * 0.01
            st.advance(0.01, law.phi(t0), law.phi_dot(t0 + 1e-12))
            rolls.append(st.roll)
            rates.append(st.roll_rate)
        np.testing.assert_allclose(rates, run.df["omega1"].iloc[1:], atol=1e-12)
        np.testing.assert_allclose(rolls, run.df["roll"].iloc[1:], atol=1e-12)
        assert abs(st.t - 1.5) < 1e-12 and st.omega.shape == (3,)
        s = st.state
        s["omega"][0] = 99.0
        assert st.omega[0] != 99.0  # state is a copy


# --- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, word", [
    ({"t_end": -1.0}, "t_end"), ({"t_end": float("nan")}, "t_end"), ({"dt": 0.0}, "dt"),
    ({"dt": 1.0}, "period"), ({"dt": 2e-3, "out_dt": 3e-3}, "out_dt"), ({"omega0": (0.0, float("nan"), 0.0)}, "omega0"),
    ({"method": "euler"}, "method"), ({"model": "nope"}, "model"),
])
def test_simulate_bad_input_names_the_argument(kwargs, word):
    """Bad simulate() arguments raise ValueError whose message names the argument."""
    with pytest.raises(ValueError, match=word):
        THESIS.simulate(**{"t_end": 1.0, **kwargs})


@pytest.mark.parametrize("kwargs, word", [
    ({"period": -1.0}, "period"), ({"period": 0.0}, "period"), ({"rotor_speed": float("nan")}, "rotor_speed"),
    ({"amplitude": float("inf")}, "amplitude"),
])
def test_from_thesis_bad_parameters(kwargs, word):
    """Negative/zero period and NaN/inf parameters raise ValueError naming the argument."""
    with pytest.raises(ValueError, match=word):
        GyroBarge.from_thesis(**kwargs)


def test_bad_inertia_and_loading_condition():
    """A non-positive-definite inertia, NaN inertia or unknown loading condition is refused by name."""
    with pytest.raises(ValueError, match="barge_inertia"):
        THESIS.replace(barge_inertia=np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="gimbal_inertia"):
        THESIS.replace(gimbal_inertia=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="lc"):
        GyroBarge.floating("LC9")


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_diverging_simulation_stops_with_time_and_state(method):
    """A blow-up stops with SimulationDiverged naming the time and the state, never a page of NaNs.
    Here a negative quadratic roll damping makes I ω̇1 = +|B2| ω1² (finite-time blow-up at ≈ I/(|B2| ω0))."""
    import dataclasses

    barge = GyroBarge.floating("LC0", "model", rotor_speed=0.0, law=control.Hold())
    barge = barge.replace(seakeeping=dataclasses.replace(barge.seakeeping, quadratic_damping=-50.0))
    with pytest.raises(SimulationDiverged, match=r"t = .* s: \|omega1\|"):
        barge.simulate(t_end=1.0, dt=1e-3, omega0=(1.0, 0.0, 0.0), max_rate=50.0, method=method)


def test_fused_rotation_update_equals_frames_exp_so3():
    """The in-place R·exp(θ̂) of the integrator equals R @ frames.exp_so3_jit(θ) (eq 104–105) to 1e-15,
    for small (series branch) and large rotation vectors."""
    from mfmlab.frames import exp_so3_jit

    rng = np.random.default_rng(11)
    for scale in (1e-5, 1e-3, 0.3, 2.5):
        R = exp_so3(rng.normal(size=3))
        th = rng.normal(scale=scale, size=3)
        want = R @ exp_so3_jit(th)
        got = np.ascontiguousarray(R.copy())
        from mfmlab.gyro.integrator import _right_multiply_exp

        _right_multiply_exp(got, th[0], th[1], th[2])
        np.testing.assert_allclose(got, want, atol=1e-15)


def test_full_scale_is_the_froude_scaled_model():
    """GyroBarge.floating at "full" scale is the "model" barge Froude-scaled (eqs 83–87): with waves × λ in
    amplitude and × √λ in period, the roll at t√λ equals the model roll at t (angles are scale-free) to 1e-6
    of the roll amplitude; open-loop gyros (period × √λ, rotor speed ÷ √λ) included."""
    lam = 27.0
    model = GyroBarge.floating("LC0", "model", waves=RegularWaves(amplitude=0.004, period=0.9),
                               law=control.Sinusoid(amplitude=0.3, period=1.0), rotor_speed=20000.0)
    full = GyroBarge.floating("LC0", "full", waves=RegularWaves(amplitude=0.004 * lam, period=0.9 * math.sqrt(lam)),
                              rotor_speed=20000.0 / math.sqrt(lam))
    rm = model.simulate(t_end=4.0, dt=1e-3, out_dt=0.01).df["roll"].to_numpy()
    sq = math.sqrt(lam)
    rf = full.simulate(t_end=4.0 * sq, dt=1e-3 * sq, out_dt=0.01 * sq).df["roll"].to_numpy()
    np.testing.assert_allclose(rf, rm, atol=1e-6 * np.abs(rm).max())


def test_plots_return_figures_and_animation_is_browser_html():
    """Every plot helper returns a Figure; animate() gives self-contained JS/HTML (FuncAnimation.to_jshtml)
    with one frame per 1/fps s."""
    from matplotlib.figure import Figure

    from mfmlab.gyro.study import convergence_study
    from mfmlab.plotting.gyrobarge import plot_convergence

    run = THESIS.simulate(t_end=0.5, dt=1e-3, out_dt=0.01)
    assert isinstance(run.plot_rates(), Figure) and isinstance(run.plot_angles(), Figure)
    table = convergence_study(THESIS.replace(mirror=False), dts=(0.02, 0.01), t_end=0.4)
    assert isinstance(plot_convergence(table), Figure)
    html = run.animate(fps=10)
    assert html.count("<script") >= 1
    assert html.count("data:image/png;base64") == 6  # frames at 0.0, 0.1, …, 0.5 s


def test_stepper_bad_input_and_rotor_speed_change():
    """The stepper refuses a negative duration or NaN angle by name; set_rotor_speed changes the gyro
    moment (from rest, ω1 after a ramp scales with ψ̇, first integral: ω1 ∝ ψ̇ sin φ / J11)."""
    st = THESIS.stepper(dt=1e-3)
    with pytest.raises(ValueError, match="duration"):
        st.advance(-0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match="phi"):
        st.advance(0.1, float("nan"), 0.0)
    st.advance(0.1, 0.0, 1.0)
    w_a = st.roll_rate
    st2 = THESIS.stepper(dt=1e-3)
    st2.set_rotor_speed(2200.0)
    st2.advance(0.1, 0.0, 1.0)
    assert st2.roll_rate == pytest.approx(2 * w_a, rel=1e-9)
    assert w_a == pytest.approx(float(THESIS.roll_rate_from_rest(0.1)), rel=1e-9)


def test_full_model_matches_an_independent_kane_derivation():
    """The full floating model (righting moment, damping, added inertia, gyro offsets, wave moment) against
    Kane's method with ZYX angles (mfmlab.gyro.reference, sympy.physics.mechanics) at 10 random states and
    times: ω̇ equal to 1e-9 relative."""
    from mfmlab.frames import from_euler_zyx
    from mfmlab.gyro.reference import kane_omega_dot, kane_system

    law = control.Sinusoid(amplitude=0.3, period=1.0)
    barge = GyroBarge.floating("LC0", "model", waves=RegularWaves(amplitude=0.004, period=0.9), law=law,
                               rotor_speed=5000.0, quadratic_damping=0.3)
    sysd = kane_system(barge, law)
    P = barge.pack("full")
    kind, lp = law.packed()
    rng = np.random.default_rng(12)
    for _ in range(10):
        t = float(rng.uniform(0, 5))
        ang = rng.uniform(-0.6, 0.6, 3)
        w = rng.normal(scale=0.5, size=3)
        R = np.ascontiguousarray(from_euler_zyx(*ang))
        got = dyn.rhs(t, w, R, 0.0, 0.0, kind, lp, P["J0"], P["gp"], P["hp"], P["waves"])[0]
        want = kane_omega_dot(sysd, t, ang, w, sysd["gimbal"](t))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
