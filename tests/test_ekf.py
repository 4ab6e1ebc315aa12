"""The extended Kalman filter's design (rfsea_gen.ekf), in Python.

* On a linear model the EKF's covariance recursion converges to the linear
  Kalman filter's steady state: the same a-priori covariance and filtered
  gain, but for RK4 in place of the exact zero-order hold.
* On nonlinear models (derive/arm_sea.toml, and a pendulum SEA held away
  from the origin) it gives the estimates of an EKF written here
  independently: the Lagrange equations by hand in sympy, exact Jacobians
  carried through RK4, the process noise discretised by quadrature, a batch
  update with the matrix inverse in Joseph form.
* The dynamics it integrates are those of sympy.physics.mechanics'
  LagrangesMethod on the file's energies and forces.
* Where it is left out (a massless coordinate, a mode too fast for the sample
  rate, a linear model), the designs, the CLI and the generated files say so.
"""

import importlib.util
import math

import numpy as np
import pytest
import scipy.linalg as la
import sympy as sp
from scipy.integrate import quad_vec, solve_ivp

import rfsea_gen
from rfsea_gen import numeric
from rfsea_gen.cli import main
from rfsea_gen.ekf import MAX_SUBSTEPS, design_ekf, pack, unpack
from rfsea_gen.observers import _failer

from harness import DERIVE
from topologies import ROTARY, pendulum_sea

#: the pendulum SEA of these tests: held at 0.5 rad, a motor inertia small
#: enough that its fast mode (about 276 Hz) needs RK4 sub-steps at 1 kHz
PENDULUM_ANGLE, PENDULUM_J_M = 0.5, 1.0e-4


@pytest.fixture(scope="module")
def arm(shipped_actuator):
    return shipped_actuator("arm_sea")


def _load(tmp_path_factory, stem, text):
    path = tmp_path_factory.mktemp(stem) / f"{stem}.toml"
    path.write_text(text)
    return rfsea_gen.load(path)


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    return _load(tmp_path_factory, "pendulum_sea",
                 pendulum_sea(theta_l=PENDULUM_ANGLE, J_m=PENDULUM_J_M))


@pytest.fixture(scope="module")
def linear(tmp_path_factory):
    """(actuator, EKF) of the linear rotary SEA: an EKF forced on a linear model."""
    act = _load(tmp_path_factory, "rotary_joint", ROTARY)
    assert act.derivation.linear and act.observers.ekf is None
    ekf = design_ekf(act.derivation, act.model, act.topology.observer, _failer(act.topology))
    return act, ekf


# --------------------------------------------------------------------------- linear model


def _steady(ekf, start, steps=1000):
    """The EKF's a-priori covariance after ``steps`` update-predict cycles from
    ``start``, and its filtered gain there (read off the update as the response
    to unit residuals: exact for a linear model)."""
    p = pack(start)
    y0 = np.zeros(len(ekf.outputs))
    for _ in range(steps):
        xf, pf = ekf.update(ekf.x0, p, y0)
        _, p = ekf.predict(xf, pf, ekf.u0)
    base = np.asarray(ekf.update(ekf.x0, p, y0)[0]).ravel()
    gain = np.column_stack([np.asarray(ekf.update(ekf.x0, p, e)[0]).ravel() - base
                            for e in np.eye(len(y0))])
    return unpack(np.asarray(p).ravel(), ekf.n), gain


def _correlation_error(P, reference):
    """``max |P - P_ref|_ij / sqrt(P_ref_ii P_ref_jj)``: every entry on the scale of
    its two states' spreads."""
    d = np.sqrt(np.diag(reference))
    return float(np.max(np.abs(P - reference) / np.outer(d, d)))


def _column_error(M, reference):
    """The largest error of each column (one measurement) on that column's scale."""
    return np.max(np.abs(M - reference), axis=0) / np.max(np.abs(reference), axis=0)


@pytest.mark.parametrize("start", ["100 P0", "Qd"])
def test_on_a_linear_model_the_ekf_reaches_the_kalman_filters_steady_state(linear, start):
    act, ekf = linear
    kf = act.observers.kalman
    assert ekf.states == kf.states          # no reduction: the same states
    P, gain = _steady(ekf, 100 * ekf.P0 if start == "100 P0" else ekf.Qd)
    # the recursion has converged to the Riccati solution of the RK4 map ...
    P_rk4 = la.solve_discrete_are(ekf.F0.T, ekf.H0.T, ekf.Qd, ekf.R)
    assert _correlation_error(P, P_rk4) < 1e-9
    # ... with the KF's own noise: only the map differs from the KF's
    np.testing.assert_allclose(ekf.Qd, kf.Qd, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ekf.R, kf.R, rtol=1e-15, atol=0)
    np.testing.assert_allclose(ekf.H0, kf.C, rtol=0, atol=1e-15)
    # on a linear model RK4 is the Taylor polynomial of e^{Ah} to fourth order
    # (per sub-step), where the KF's zero-order hold is e^{Ah} itself
    h = ekf.sample_time / ekf.substeps
    taylor = sum(np.linalg.matrix_power(act.model.A * h, k) / math.factorial(k)
                 for k in range(5))
    rk4 = np.linalg.matrix_power(taylor, ekf.substeps)
    assert np.max(np.abs(ekf.F0 - rk4)) < 1e-14 * np.abs(rk4).max()
    np.testing.assert_allclose(kf.Ad, la.expm(act.model.A * ekf.sample_time), rtol=1e-12,
                               atol=1e-15)
    # RK4 (one sub-step, h |lambda| = 0.055 for the 17 Hz mode) against the exact
    # zero-order hold: measured 6.1e-7 for P and (2.9e-6, 7e-8) for the gain's
    # columns. The map's error is the Taylor remainder, of order h^5: on an
    # entry whose leading term is of order h^k, a relative (h lambda)^(5-k)
    # or so, up to 1e-3 for the external torque reaching the motor angle
    # through four integrations (an h^4 entry, 1.6e-8); the steady covariance
    # weighs those by the states' spreads, over the filter's memory.
    assert _correlation_error(P, kf.P) < 1e-5
    assert np.all(_column_error(gain, kf.M) < 1e-5)
    # and the difference is RK4's: not zero, so this is not the KF's own Ad
    assert _correlation_error(P, kf.P) > 1e-9
    assert np.max(np.abs(ekf.F0 - kf.Ad)) > 0


def test_the_start_is_the_steady_state_of_the_linearisation(linear):
    act, ekf = linear
    P, gain = _steady(ekf, ekf.P0, steps=50)
    # a fixed point of the recursion up to the Riccati solver's accuracy (5e-11)
    assert _correlation_error(P, ekf.P0) < 1e-9
    np.testing.assert_allclose(gain, ekf.gain0, rtol=1e-9, atol=1e-12 * np.abs(gain).max())


# --------------------------------------------------------------------------- nonlinear models


def _values(act):
    return {p.name: p.value for p in act.topology.parameters}


def _arm_sea_dynamics(v):
    """arm_sea's equations written from its file by hand: ``(x, u, x')`` in sympy
    (x = theta_m, theta_l, their rates, tau_ext; u = tau_m)."""
    th_m, th_l, w_m, w_l, tau_e, tau_m = sp.symbols("th_m th_l w_m w_l tau_e tau_m")
    J_a = v["J_l"] + v["m_a"] * v["l_a"] ** 2
    spring = v["K_s"] * (th_m / v["N"] - th_l)
    friction = v["F_c"] * sp.tanh(w_m / v["v_c"])
    acc_m = (tau_m - v["B_m"] * w_m - spring / v["N"] - friction) / v["J_m"]
    acc_l = (tau_e - v["B_l"] * w_l + spring - v["m_a"] * v["g"] * v["l_a"] * sp.sin(th_l)) / J_a
    return [th_m, th_l, w_m, w_l, tau_e], [tau_m], [w_m, w_l, acc_m, acc_l, 0]


def _pendulum_dynamics(v):
    """The pendulum SEA's equations by hand (tests/topologies.pendulum_sea)."""
    th_m, th_l, w_m, w_l, tau_e, tau_m = sp.symbols("th_m th_l w_m w_l tau_e tau_m")
    J_a = v["J_l"] + v["m"] * v["l"] ** 2
    spring = v["K_s"] * (th_m - th_l)
    acc_m = (tau_m - v["B_m"] * w_m - spring) / v["J_m"]
    acc_l = (tau_e - v["B_l"] * w_l + spring - v["m"] * v["g"] * v["l"] * sp.sin(th_l)) / J_a
    return [th_m, th_l, w_m, w_l, tau_e], [tau_m], [w_m, w_l, acc_m, acc_l, 0]


HAND = {"arm_sea": _arm_sea_dynamics, "pendulum_sea": _pendulum_dynamics}


class ReferenceEKF:
    """A textbook EKF, independent of rfsea_gen.ekf: continuous dynamics and
    their Jacobian from sympy, the discrete map by RK4 (the design's sub-steps)
    with its Jacobian carried exactly through the stages, the process noise
    discretised by quadrature of ``e^{As} W e^{A's}``, a batch update with the
    matrix inverse in Joseph form. Measurements are the coordinates."""

    def __init__(self, act, substeps):
        x, u, f = HAND[act.name](_values(act))
        X, U, f = sp.Matrix(x), sp.Matrix(u), sp.Matrix(f)
        self.f = sp.lambdify((X, U), f, modules="numpy")
        self.A = sp.lambdify((X, U), f.jacobian(X), modules="numpy")
        B = sp.lambdify((X, U), f.jacobian(U), modules="numpy")
        spec = act.topology.observer
        self.T, self.substeps, n = spec.sample_time, substeps, len(x)
        self.H = np.eye(len(spec.sensor_steps), n)            # theta_m, theta_l
        self.R = np.diag([spec.sensor_steps[name] ** 2 / 12 for name in ("theta_m", "theta_l")])
        # the operating point and the torque that holds it, by hand
        self.x0 = np.zeros(n)
        point = {str(k): float(v) for k, v in act.derivation.operating_point.items()}
        self.x0[:2] = [point.get(c.name, 0.0) for c in act.derivation.independent_coordinates]
        accel = self._f(self.x0, [0.0])
        self.u0 = np.array([-accel[2] / B(self.x0, [0.0])[2, 0]])
        A0, b = self.A(self.x0, self.u0).astype(float), B(self.x0, self.u0).astype(float)
        W = np.zeros((n, n))
        W[-1, -1] = next(iter(spec.random_walk.values()))
        W += next(iter(spec.input_noise.values())) * (b @ b.T)
        self.Qd = quad_vec(lambda s: la.expm(A0 * s) @ W @ la.expm(A0 * s).T, 0.0, self.T,
                           epsabs=0, epsrel=1e-13)[0]
        self.F0 = self.discrete(self.x0, self.u0)[1]
        self.P0 = la.solve_discrete_are(self.F0.T, self.H.T, self.Qd, self.R)

    def _f(self, x, u):
        return np.asarray(self.f(x, u), dtype=float).ravel()

    def discrete(self, x, u):
        """``(phi(x, u), d phi / d x)`` of RK4 over one sample."""
        h, F = self.T / self.substeps, np.eye(len(x))
        for _ in range(self.substeps):
            stages, jacobians = [], []
            for c, prev in ((0.0, None), (0.5, 0), (0.5, 1), (1.0, 2)):
                xs = x if prev is None else x + c * h * stages[prev]
                dxs = F if prev is None else F + c * h * jacobians[prev]
                stages.append(self._f(xs, u))
                jacobians.append(np.asarray(self.A(xs, u), dtype=float) @ dxs)
            x = x + h / 6 * (stages[0] + 2 * stages[1] + 2 * stages[2] + stages[3])
            F = F + h / 6 * (jacobians[0] + 2 * jacobians[1] + 2 * jacobians[2] + jacobians[3])
        return x, F

    def update(self, x, P, y):
        S = self.H @ P @ self.H.T + self.R
        K = P @ self.H.T @ np.linalg.inv(S)
        I_KH = np.eye(len(x)) - K @ self.H
        return x + K @ (y - self.H @ x), I_KH @ P @ I_KH.T + K @ self.R @ K.T

    def predict(self, x, P, u):
        x_next, F = self.discrete(x, u)
        return x_next, F @ P @ F.T + self.Qd


def swing(ref, duration, force, torque=0.0, seed=0):
    """A run of the hand equations from the operating point under ``force``
    (N*m amplitude of a 0.7 Hz sinusoid) and the holding torque plus ``torque``
    (amplitude at 3 Hz), sampled and quantised: ``(u, y, true force)``."""
    steps = np.sqrt(12 * np.diag(ref.R))
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, 2)

    def tau_e(t):
        return force * np.sin(2 * np.pi * 0.7 * t + phase[0])

    def tau_m(t):
        return ref.u0[0] + torque * np.sin(2 * np.pi * 3 * t + phase[1])

    t = np.arange(int(round(duration / ref.T))) * ref.T

    def rhs(time, q):
        return ref._f(np.append(q, tau_e(time)), [tau_m(time)])[:4]

    # the filter holds the samples of the (smooth) torque: a small model error
    sol = solve_ivp(rhs, (0, t[-1]), ref.x0[:4], t_eval=t, method="DOP853", rtol=1e-9,
                    atol=1e-12)
    y = np.round(sol.y[:2].T / steps) * steps
    return tau_m(t)[:, None], y, tau_e(t)


@pytest.fixture(scope="module", params=["arm_sea", "pendulum_sea"])
def nonlinear(request, arm, pendulum):
    act = {"arm_sea": arm, "pendulum_sea": pendulum}[request.param]
    ekf = act.observers.ekf
    return act, ekf, ReferenceEKF(act, ekf.substeps)


def test_the_start_is_the_operating_point_held_at_rest(nonlinear):
    act, ekf, ref = nonlinear
    np.testing.assert_allclose(ekf.x0, ref.x0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ekf.u0, ref.u0, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ekf.F0, ref.F0, rtol=1e-12, atol=1e-14 * np.abs(ref.F0).max())
    np.testing.assert_allclose(ekf.H0, ref.H, rtol=0, atol=0)
    np.testing.assert_allclose(ekf.R, ref.R, rtol=1e-14, atol=0)
    # Van Loan's exponential against quadrature of the same integral (3e-15)
    assert _correlation_error(ekf.Qd, ref.Qd) < 1e-12
    assert _correlation_error(ekf.P0, ref.P0) < 1e-10       # measured 1e-12
    if act.name == "pendulum_sea":
        assert ekf.x0[1] == PENDULUM_ANGLE and ekf.u0[0] > 1.0 and ekf.substeps == 4


#: the swings: (force amplitude in N*m, motor torque amplitude in N*m), large
#: enough that sin(theta_l) and tanh leave their linear range: the link swings
#: by 1.4 rad (arm_sea, the motor at up to 36 rad/s against v_c = 2 rad/s) and
#: by 1.0 rad (the pendulum, from 0.5 rad to about 0 and 1)
SWINGS = {"arm_sea": (2.0, 0.1), "pendulum_sea": (0.5, 0.02)}


@pytest.mark.slow
def test_the_ekf_gives_the_estimates_of_an_independent_ekf(nonlinear):
    act, ekf, ref = nonlinear
    force, torque = SWINGS[act.name]
    u, y, true_force = swing(ref, 2.0, force, torque)
    assert np.ptp(y[:, 1]) > 0.9                 # rad: well into the nonlinearity
    x, p = ekf.x0, pack(ekf.P0)
    xr, Pr = ref.x0, ref.P0
    worst = {"estimate": 0.0, "state": 0.0, "P": 0.0}
    estimates = np.empty(len(y))
    for k in range(len(y)):
        x, p = ekf.update(x, p, y[k])
        xr, Pr = ref.update(xr, Pr, y[k])
        x = np.asarray(x).ravel()
        estimates[k] = x[-1]
        spread = np.sqrt(np.diag(Pr))
        worst["estimate"] = max(worst["estimate"], abs(x[-1] - xr[-1]) / force)
        worst["state"] = max(worst["state"], float(np.max(np.abs(x - xr) / spread)))
        worst["P"] = max(worst["P"], _correlation_error(unpack(np.asarray(p).ravel(), ekf.n), Pr))
        x, p = ekf.predict(x, p, u[k])
        xr, Pr = ref.predict(xr, Pr, u[k])
    # both are exact for the same discrete map (the Jacobians too), so what is
    # left is rounding, amplified by the filter, and the start's P0 (two
    # Riccati solves, 1e-12 apart): measured at most 1e-11 (estimate, of the
    # force amplitude), 3e-10 (states, of their spreads), 2e-12 (covariance)
    assert worst["estimate"] < 1e-9, worst
    assert worst["state"] < 1e-8, worst
    assert worst["P"] < 1e-9, worst
    # and it estimates the force (a check that this is a working filter: beyond
    # the first half second the estimate follows the force, its error mostly the
    # quantisation's noise, 0.1 N*m RMS on the pendulum)
    settled = slice(len(y) // 4, None)
    assert np.corrcoef(estimates[settled], true_force[settled])[0, 1] > 0.9
    np.testing.assert_allclose(ekf.run(u, y)[:, 0], estimates, rtol=0, atol=1e-12 * force)


def test_the_dynamics_are_those_of_lagranges_method_on_arm_sea(arm):
    """sympy.physics.mechanics' LagrangesMethod on arm_sea's energies, its
    dissipation and Coulomb friction as generalised forces, against the CasADi
    dynamics the EKF integrates (and the hand equations of ReferenceEKF)."""
    from sympy.physics.mechanics import LagrangesMethod, Point, ReferenceFrame, dynamicsymbols

    v = _values(arm)
    th_m, th_l = dynamicsymbols("theta_m theta_l")
    tau_m, tau_e = sp.symbols("tau_m tau_e")
    w_m, w_l = th_m.diff(), th_l.diff()
    kinetic = sp.Rational(1, 2) * v["J_m"] * w_m ** 2 \
        + sp.Rational(1, 2) * (v["J_l"] + v["m_a"] * v["l_a"] ** 2) * w_l ** 2
    potential = sp.Rational(1, 2) * v["K_s"] * (th_m / v["N"] - th_l) ** 2 \
        + v["m_a"] * v["g"] * v["l_a"] * (1 - sp.cos(th_l))
    dissipation = sp.Rational(1, 2) * v["B_m"] * w_m ** 2 + sp.Rational(1, 2) * v["B_l"] * w_l ** 2
    coulomb = -v["F_c"] * sp.tanh(w_m / v["v_c"])
    frame = ReferenceFrame("N")
    motor, link = Point("motor"), Point("link")
    motor.set_vel(frame, w_m * frame.x)        # generalised force on theta_m per unit
    link.set_vel(frame, w_l * frame.y)
    forces = [(motor, (tau_m - dissipation.diff(w_m) + coulomb) * frame.x),
              (link, (tau_e - dissipation.diff(w_l)) * frame.y)]
    method = LagrangesMethod(kinetic - potential, [th_m, th_l], forcelist=forces, frame=frame)
    method.form_lagranges_equations()
    accelerations = method.mass_matrix.LUsolve(method.forcing)
    plain = sp.symbols("q_m q_l v_m v_l")
    accelerations = accelerations.subs({w_m: plain[2], w_l: plain[3]}).subs(
        {th_m: plain[0], th_l: plain[1]})
    expected = sp.lambdify([*plain, tau_m, tau_e], accelerations, modules="numpy")
    dynamics = numeric.dynamics(arm.derivation)
    values = [p.value for p in arm.topology.parameters]
    ref = ReferenceEKF(arm, 1)
    rng = np.random.default_rng(13)
    for _ in range(8):
        q, rate = rng.uniform(-2, 2, 2), rng.uniform(-30, 30, 2)   # rad, rad/s: tanh saturated
        torque, force = rng.normal(0, 2, 2)
        x = np.concatenate([q, rate, [force]])
        want = np.asarray(expected(*q, *rate, torque, force), dtype=float).ravel()
        got = np.asarray(dynamics(x, [torque], values)).ravel()
        np.testing.assert_allclose(got[2:4], want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
        np.testing.assert_allclose(got[:2], rate, rtol=0, atol=0)
        assert got[4] == 0.0
        np.testing.assert_allclose(ref._f(x, [torque])[2:4], want, rtol=1e-10)


# --------------------------------------------------------------------------- left out


def _generated_module(path):
    spec = importlib.util.spec_from_file_location(f"ekf_case_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
@pytest.mark.parametrize("kind, text, said", [
    ("massless", pendulum_sea(massless=True, name="massless_pendulum"), "(q_h) has no inertia"),
    ("fast", pendulum_sea(J_m=1.0e-7, name="fast_pendulum"),
     f"Runge-Kutta sub-steps per sample of 0.001 s (at most {MAX_SUBSTEPS})"),
])
def test_a_nonlinear_model_without_an_ekf_says_why(tmp_path, capsys, kind, text, said):
    name = text.split('name = "')[1].split('"')[0]
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    designs = rfsea_gen.load(path).observers
    assert designs.ekf is None and "ekf" not in designs.observers
    assert said in designs.omitted["ekf"]
    assert f"no EKF: {designs.omitted['ekf']}" in designs.notes
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    notes = capsys.readouterr().err.splitlines()
    assert f"rfsea-gen: note: {path}: no EKF: {designs.omitted['ekf']}" in notes
    header = (tmp_path / "out" / name / f"{name}_observer.h").read_text()
    flat = " ".join(line.lstrip(" *") for line in header.splitlines())
    assert "no extended Kalman filter (EKF) for this nonlinear model:" in header
    assert said in " ".join(flat.split())
    assert f"{name}_ekf_" not in header
    module = _generated_module(tmp_path / "out" / name / f"{name}_observer.py")
    assert module.OMITTED["ekf"] == designs.omitted["ekf"]
    assert "ekf" not in module.OBSERVERS and not hasattr(module, "ExtendedKalmanFilter")
    assert "There is no extended Kalman filter for this nonlinear model" in module.__doc__


@pytest.mark.slow
def test_a_linear_model_has_no_ekf_and_omits_none(tmp_path):
    path = tmp_path / "rotary_joint.toml"
    path.write_text(ROTARY)
    act = rfsea_gen.load(path)
    assert act.observers.ekf is None and "ekf" not in act.observers.omitted
    act.write(tmp_path)
    header = (tmp_path / "rotary_joint" / "rotary_joint_observer.h").read_text()
    assert "_ekf_" not in header and "extended Kalman" not in header
    module = _generated_module(tmp_path / "rotary_joint" / "rotary_joint_observer.py")
    assert "ekf" not in module.OMITTED and "ekf" not in module.OBSERVERS
    assert not hasattr(module, "ExtendedKalmanFilter") and "extended" not in module.__doc__


def test_a_nonlinear_model_without_a_known_input_gets_an_importable_ekf(tmp_path):
    """A passive joint (the pendulum without its motor torque): the EKF's predict
    takes no input, in C and in Python."""
    text = pendulum_sea(theta_l=0.0).replace(
        'tau_m = { unit = "N*m", acts_on = "theta_m", description = "motor torque" }\n', "")
    text = text.replace("[observer.noise.input]\ntau_m = 1.0e-6\n", "")
    path = tmp_path / "passive_pendulum.toml"
    path.write_text(text.replace('name = "pendulum_sea"', 'name = "passive_pendulum"'))
    act = rfsea_gen.load(path)
    assert act.model.inputs == () and act.observers.ekf is not None
    act.write(tmp_path / "out")
    module = _generated_module(tmp_path / "out" / "passive_pendulum"
                               / "passive_pendulum_observer.py")
    ekf = module.ExtendedKalmanFilter()
    estimate = ekf.step(*module.Y0)
    assert np.isfinite(estimate) and ekf.status == 0


def test_a_constant_beyond_float_leaves_the_ekf_out_with_a_note():
    """The float build cannot hold a constant beyond single precision: no EKF,
    a note naming it, never a traceback from the printing."""
    act = rfsea_gen.load(DERIVE / "arm_sea.toml", F_c=1e39, v_c=1e39, J_m=1e-3)
    assert act.observers.ekf is None
    assert "overflows single precision" in act.observers.omitted["ekf"]
    assert act.context()["ekf"] is None
