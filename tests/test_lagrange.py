"""The derivation against hand-derived systems and an independent integration.

The reference integration does not use rfsea-gen's equations at all: it
forms the constrained Lagrangian system with sympy.physics.mechanics'
LagrangesMethod (all coordinates and the multipliers, with the constraints
differentiated twice, i.e. an index-reduced DAE) and integrates it with
scipy's solve_ivp. The state space is compared with that system linearised
at the operating point (for a linear model, the system itself), so every
topology is checked exactly rather than a nonlinear one at an amplitude
small enough to hide its linearisation error; a nonlinear model's full
equations are compared with the full system, at a swing where the
linearisation is far off.
"""

from typing import NamedTuple

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp

from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.topology import loads

from harness import NONLINEAR, same

# --------------------------------------------------------------------------- hand-derived systems

MSD = """
[topology]
name = "msd"
[parameters]
m = { value = 2.0, unit = "kg" }
b = { value = 3.0, unit = "N*s/m" }
c = { value = 50.0, unit = "N/m" }
[coordinates]
z = { unit = "m" }
[energy]
kinetic = "1/2*m*diff(z)^2"
potential = "1/2*c*z^2"
dissipation = "1/2*b*diff(z)^2"
[inputs]
f = { unit = "N", acts_on = "z" }
w = { unit = "N", acts_on = "z", estimated = true }
[model]
independent = ["z"]
measured = ["z"]
"""

LINKED = """
[topology]
name = "linked"
[parameters]
m1 = { value = 1.0, unit = "kg" }
m2 = { value = 3.0, unit = "kg" }
r = { value = 0.1, unit = "m" }
c = { value = 10.0, unit = "N/m" }
[coordinates]
phi = { unit = "rad" }
z = { unit = "m" }
[energy]
kinetic = "1/2*m1*r^2*diff(phi)^2 + 1/2*m2*diff(z)^2"
potential = "1/2*c*z^2"
[constraints]
rack = "z - r*phi"
[inputs]
torque = { unit = "N*m", acts_on = "phi" }
[model]
independent = ["phi"]
measured = ["z"]
"""


def test_mass_spring_damper_is_exact():
    d = derive(loads(MSD))
    assert same(d.mass, "[[m]]")
    assert same(d.damping, "[[b]]")
    assert same(d.stiffness, "[[c]]")
    assert same(d.forcing, "[[1, 1]]")
    assert d.states == ("z", "z_dot", "w")
    assert same(d.A, "[[0, 1, 0], [-c/m, -b/m, 1/m], [0, 0, 0]]")
    assert same(d.B, "[[0], [1/m], [0]]")
    assert same(d.C, "[[1, 0, 0]]")
    assert same(d.transfer("z", "f"), "1/(m*s**2 + b*s + c)")


def test_rack_and_pinion_eliminates_the_multiplier():
    d = derive(loads(LINKED))
    # reduced to phi: (m1 r^2 + m2 r^2) phi'' + c r^2 phi = torque
    assert same(d.mass, "[[(m1 + m2)*r**2]]")
    assert same(d.stiffness, "[[c*r**2]]")
    assert same(d.C, "[[r, 0]]")  # z = r phi is measured
    (lam,) = d.multiplier_symbols
    # the multiplier is the rack force: lambda = m2 z'' + c z, with z = r phi
    assert same(d.multipliers[lam], "m2*r*phi_ddot + c*r*phi")
    assert not any(e.has(lam) for e in d.reduced)


def test_rfsea_matches_the_derivation_by_hand(rfsea):
    alpha = "(M_l*M_s + J_m*M_l*N_m**2 + J_m*M_s*N_m**2)"
    assert same(rfsea.A[2, 1], f"K_s*M_l*N_m/{alpha}")
    assert same(rfsea.A[2, 4], f"N_m*M_s/{alpha}")     # printed a4 differs
    assert same(rfsea.A[3, 4], f"J_m*N_m**2/{alpha}")  # printed a8 differs
    assert rfsea.states == ("theta_m", "x_s", "theta_m_dot", "x_s_dot", "F_ext")
    assert rfsea.inputs == ("tau_m",) and rfsea.outputs == ("theta_m", "x_s")
    assert rfsea.A[4, :].is_zero_matrix


# --------------------------------------------------------------------------- independent DAE


class _Mechanics(NamedTuple):
    """The constrained Lagrangian system ``M(y) z = F(y, u)`` of LagrangesMethod,
    ``y = [q; q']`` of all coordinates, ``z = [q'; q''; multipliers]``, as
    numpy functions of ``(y, u, p)``, with the Jacobians that linearise it."""

    M: object
    F: object
    dF_dy: object
    dF_du: object
    dMz_dy: object   # of (y, u, p, z): the Jacobian of M(y) z at a fixed z
    values: list
    n_all: int

    def accelerations(self, y, u):
        """``[q'; q'']`` of all coordinates (the multipliers dropped)."""
        z = np.linalg.solve(self.M(y, u, self.values),
                            np.asarray(self.F(y, u, self.values), float).ravel())
        return z[: 2 * self.n_all]

    def linearised(self, y0, u0):
        """``(A, B, z0)``: ``[dq'; dq''] = A dy + B du`` about ``(y0, u0)``, from
        ``M0 dz + d(M z0)/dy dy = dF/dy dy + dF/du du``, and the full ``z0`` there."""
        args = (y0, u0, self.values)
        M0 = self.M(*args)
        z0 = np.linalg.solve(M0, np.asarray(self.F(*args), float).ravel())
        A = np.linalg.solve(M0, np.asarray(self.dF_dy(*args), float)
                            - np.asarray(self.dMz_dy(*args, z0), float))
        B = np.linalg.solve(M0, np.asarray(self.dF_du(*args), float))
        return A[: 2 * self.n_all], B[: 2 * self.n_all], z0


def _mechanics_system(topology):
    """The full constrained system, by LagrangesMethod: the energies, the inputs,
    the dissipation and the ``[forces]`` (each a generalised force on its own
    coordinate), the constraints as holonomic constraint equations."""
    t = me.dynamicsymbols._t
    qs = [me.dynamicsymbols(c.name) for c in topology.coordinates]
    to_time = {}
    for c, q in zip(topology.coordinates, qs):
        to_time.update({c.symbol: q, c.velocity: q.diff(t)})
    N = me.ReferenceFrame("N")
    forces = []
    for c, q in zip(topology.coordinates, qs):
        point = me.Point(f"P_{c.name}")
        point.set_vel(N, q.diff(t) * N.x)
        generalised = sum((u.symbol * sp.diff(u.acts_on, c.symbol) for u in topology.inputs),
                          sp.S.Zero)
        dissipative = -sp.diff(topology.dissipation, c.velocity)
        applied = sum((f.expression for f in topology.forces if f.acts_on == c.name), sp.S.Zero)
        forces.append((point, (generalised + dissipative + applied).xreplace(to_time) * N.x))
    lagrangian = (topology.kinetic - topology.potential).xreplace(to_time)
    constraints = [c.xreplace(to_time) for _, c in topology.constraints]
    lm = me.LagrangesMethod(lagrangian, qs, forcelist=forces, frame=N,
                            hol_coneqs=constraints or None)
    lm.form_lagranges_equations()
    qd = [q.diff(t) for q in qs]
    plain_q = sp.symbols(f"q0:{len(qs)}")
    plain_qd = sp.symbols(f"qd0:{len(qs)}")
    back = {**dict(zip(qd, plain_qd)), **dict(zip(qs, plain_q))}
    params = [p.symbol for p in topology.parameters]
    inputs = [u.symbol for u in topology.inputs]
    y = list(plain_q) + list(plain_qd)
    args = (y, inputs, params)
    M, F = lm.mass_matrix_full.xreplace(back), lm.forcing_full.xreplace(back)
    z = list(sp.symbols(f"z0:{M.shape[1]}"))
    numpy = lambda *a: sp.lambdify(*a, "numpy")  # noqa: E731
    return _Mechanics(numpy(args, M), numpy(args, F), numpy(args, F.jacobian(y)),
                      numpy(args, F.jacobian(inputs)),
                      numpy((*args, z), (M * sp.Matrix(z)).jacobian(y)),
                      [p.value for p in topology.parameters], len(qs))


def _signals(names, rng, gain=1.0):
    """Random smooth input signals: a few sinusoids each, physically scaled."""
    scale = {"tau_m": 0.05, "F_ext": 50.0}
    spec = {n: (gain * scale.get(n, 1.0) * rng.uniform(0.3, 1.0, 3),
                rng.uniform(1, 40, 3) * 2 * np.pi, rng.uniform(0, 2 * np.pi, 3)) for n in names}

    def u(t):
        return np.array([np.sum(a * np.sin(w * t + p)) for a, w, p in spec.values()])
    return u


def _rest(derivation):
    """``(y0, u0)``: every coordinate at the operating point at rest (0 where the
    file names none), the holding inputs on the known inputs (0 on the others)."""
    top = derivation.topology
    point = {str(k): float(v) for k, v in derivation.operating_point.items()}
    q0 = [point.get(c.name, 0.0) for c in top.coordinates]
    at_point = {c.symbol: q for c, q in zip(top.coordinates, q0)} | top.values
    assert all(abs(float(c.xreplace(at_point))) <= 1e-12 for _, c in top.constraints), \
        "a dependent coordinate off 0 at the operating point: give it its value here"
    held = {k: float(v.xreplace(top.values) if hasattr(v, "xreplace") else v)
            for k, v in derivation.holding.items()}
    return (np.concatenate([q0, np.zeros(len(q0))]),
            np.array([held.get(u.name, 0.0) for u in top.inputs]))


SPAN, T_EVAL = (0.0, 0.4), np.linspace(0, 0.4, 401)
TIGHT = dict(method="DOP853", rtol=1e-12, atol=1e-18, t_eval=T_EVAL)


@pytest.mark.parametrize("seed", [0, 1])
def test_state_space_reproduces_the_constrained_lagrangian_system(shipped, seed):
    """The state space is the constrained Lagrangian system linearised at the
    operating point: both integrated under the same inputs (deviations from
    the holding ones) agree to 1e-8. For a linear model the linearisation is
    the system itself (a nonlinear one's full equations are compared below)."""
    top, model = shipped.topology, shipped.model
    mech = _mechanics_system(top)
    u = _signals([i.name for i in top.inputs], np.random.default_rng(seed))
    n = model.n_dof
    y0, u0 = _rest(shipped.derivation)
    A_ref, B_ref, z0 = mech.linearised(y0, u0)
    # the operating point at rest, held by the holding inputs, is an equilibrium
    assert np.abs(z0[: 2 * mech.n_all]).max() <= 1e-9 * max(1.0, np.abs(z0).max())

    known = [j for j, i in enumerate(top.inputs) if not i.estimated]
    estimated = [j for j, i in enumerate(top.inputs) if i.estimated]

    def reduced(t, x):
        ut = u(t)
        A, B = model.A[: 2 * n], model.B[: 2 * n]
        return A[:, : 2 * n] @ x + A[:, 2 * n:] @ ut[estimated] + B @ ut[known]

    ref = solve_ivp(lambda t, y: A_ref @ y + B_ref @ u(t), SPAN, np.zeros(2 * mech.n_all),
                    **TIGHT)
    got = solve_ivp(reduced, SPAN, np.zeros(2 * n), **TIGHT)
    assert ref.success and got.success
    coordinates = model.embedding @ got.y[:n]
    for i, c in enumerate(top.coordinates):
        scale = np.max(np.abs(ref.y[i]))
        assert scale > 0
        error = np.max(np.abs(coordinates[i] - ref.y[i])) / scale
        assert error < 1e-8, f"{top.name}: {c.name} relative error {error:.2e}"


NONLINEAR_GAIN = 10.0   # on the signals: a swing the linearisation gets wrong by > 1 %


@pytest.mark.parametrize("name", NONLINEAR)
def test_full_equations_reproduce_the_constrained_lagrangian_system(shipped_actuator, name,
                                                                    seed=0):
    """A nonlinear model's full equations (rfsea_gen.numeric.dynamics, which the
    nonlinear plant and the EKF integrate) against the constrained Lagrangian
    system, from the operating point at rest under large inputs added to the
    holding ones: equal to 1e-8, where the linearisation is off by > 1 %."""
    from rfsea_gen.numeric import dynamics

    d = shipped_actuator(name).derivation
    assert not d.linear
    top = d.topology
    mech = _mechanics_system(top)
    u = _signals([i.name for i in top.inputs], np.random.default_rng(seed), NONLINEAR_GAIN)
    y0, u0 = _rest(d)
    f = dynamics(d)
    values = [p.value for p in top.parameters]
    order = [i.name for i in top.inputs]
    known = [order.index(name) for name in d.inputs]
    estimated = [order.index(name) for name in d.estimated]
    independent = [[c.name for c in top.coordinates].index(c.name)
                   for c in d.independent_coordinates]
    n, n_all = len(independent), mech.n_all
    x0 = np.concatenate([y0[independent], y0[[n_all + i for i in independent]]])

    def full(t, x):
        ut = u0 + u(t)
        xdot = f(np.concatenate([x, ut[estimated]]), ut[known], values)
        return np.asarray(xdot).ravel()[: 2 * n]

    A_lin, B_lin, _ = mech.linearised(y0, u0)
    ref = solve_ivp(lambda t, y: mech.accelerations(y, u0 + u(t)), SPAN, y0, **TIGHT)
    got = solve_ivp(full, SPAN, x0, **TIGHT)
    lin = solve_ivp(lambda t, y: A_lin @ y + B_lin @ u(t), SPAN, np.zeros(2 * n_all), **TIGHT)
    assert ref.success and got.success and lin.success
    for k, i in enumerate(independent):
        name = top.coordinates[i].name
        scale = np.max(np.abs(ref.y[i] - y0[i]))
        error = np.max(np.abs(got.y[k] - ref.y[i])) / scale
        print(f"{top.name}: {name} full equations vs Lagrange {error:.2e}")
        assert error < 1e-8, f"{top.name}: {name} relative error {error:.2e}"
    swing = ref.y[:n_all] - y0[:n_all, None]
    linearisation = max(np.max(np.abs(lin.y[i] - swing[i])) / np.max(np.abs(swing[i]))
                        for i in independent)
    print(f"{top.name}: the linearisation is off by {linearisation:.2e} of the swing")
    assert linearisation > 1e-2, (f"{top.name}: a swing the linearisation holds "
                                  f"({linearisation:.2e})")


# --------------------------------------------------------------------------- transfer matrix


def test_transfer_matrix_equals_state_space_resolvent(shipped):
    d, model = shipped.derivation, shipped.model
    s = sp.Symbol("s")
    n = model.n_dof
    estimated = [j for j, i in enumerate(d.topology.inputs) if i.estimated]
    known = [j for j, i in enumerate(d.topology.inputs) if not i.estimated]
    inputs = np.zeros((2 * n, len(d.all_inputs)))
    inputs[:, known] = model.B[: 2 * n]
    inputs[:, estimated] = model.A[: 2 * n, 2 * n:]
    outputs = np.hstack([model.embedding, np.zeros_like(model.embedding)])
    entries = sp.lambdify(s, (d.numerators / d.denominator).xreplace(d.topology.values), "numpy")
    # beyond a few hundred Hz the dense resolvent itself loses digits (A spans
    # 1e-4 to 1e6), so the comparison stops at 200 Hz
    for f in np.logspace(-1, 2.3, 60):
        sv = 2j * np.pi * f
        independent = np.linalg.solve(sv * np.eye(2 * n) - model.A[: 2 * n, : 2 * n], inputs)
        resolvent = outputs @ independent
        # a dependent coordinate (x_l = x_s + theta_m/N_m) can be a difference
        # of nearly equal terms; measure errors against the terms' size
        scale = np.abs(outputs) @ np.abs(independent)
        for got in (np.asarray(entries(sv), complex), model.transfer(sv)[0]):
            assert np.all(np.abs(got - resolvent) <= 1e-8 * scale), f"{f:.3g} Hz"


def test_symbolic_and_numeric_elimination_agree(shipped):
    model = shipped.model
    n = model.n_dof
    solved = np.linalg.solve(model.mass, np.hstack([-model.stiffness, -model.damping]))
    np.testing.assert_allclose(model.A[n:2 * n, :2 * n], solved, rtol=1e-12,
                               atol=1e-12 * np.abs(solved).max())


# --------------------------------------------------------------------------- properties

positive = st.floats(min_value=0.05, max_value=20.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(positive, min_size=8, max_size=8), st.integers(0, 2**31 - 1))
def test_random_parameters_passive_system_dissipates(rfsea, factors, seed):
    d = rfsea
    values = {p.symbol: p.value * f for p, f in zip(d.topology.parameters, factors)}
    model = numeric_model(d, values)
    n = model.n_dof
    rng = np.random.default_rng(seed)
    q, qd = rng.normal(size=n), rng.normal(size=n)
    qdd = model.second_order_rhs(q, qd, np.zeros(len(d.all_inputs)))
    # d/dt (T + V) = -qd' C qd <= 0 along the unforced motion
    power = qd @ model.mass @ qdd + qd @ model.stiffness @ q
    np.testing.assert_allclose(power, -qd @ model.damping @ qd,
                               rtol=1e-7, atol=1e-9 * abs(qd @ model.damping @ qd))
    assert power <= 1e-9 * abs(qd @ model.damping @ qd)
    # the symbolic state space at these values equals numeric elimination
    x = np.concatenate([q, qd, [0.0]])
    np.testing.assert_allclose(model.A @ x, np.concatenate([qd, qdd, [0.0]]), rtol=1e-8,
                               atol=1e-8 * np.abs(qdd).max())


def test_two_mass_file_is_the_unlumped_limit(rfsea, twomass):
    limit = {p.symbol: 0 for p in rfsea.topology.parameters if p.name in ("M_s", "B_s")}
    assert len(limit) == 2
    for name in ("A", "B", "C", "D"):
        lumped, unlumped = getattr(twomass, name), getattr(rfsea, name).xreplace(limit)
        assert (lumped - unlumped).applyfunc(sp.cancel) == sp.zeros(*lumped.shape), name
    assert sp.cancel(twomass.denominator / rfsea.denominator.xreplace(limit)).is_number


# --------------------------------------------------------------------------- symbolic budget

a, b, c = sp.symbols("a b c", positive=True)


@pytest.mark.parametrize("matrix, bound", [
    (sp.diag(a, b, c), 1),
    (sp.Matrix([[a, b], [b, c]]), 2),
    (sp.Matrix([[a + b, c], [c, a + b + c]]), 7),
    (sp.zeros(3, 3), 0),
    (sp.Matrix([[a, 0, 0], [0, b + c, 0], [0, 0, a + b + c]]), 6),
])
def test_expansion_bound_is_the_permanent_of_the_term_counts(matrix, bound):
    from rfsea_gen.lagrange import expansion_bound

    assert expansion_bound(matrix) == bound
    determinant = sp.expand(matrix.det())
    terms = len(sp.Add.make_args(determinant)) if determinant != 0 else 0
    assert terms <= bound


def test_shipped_topologies_stay_symbolic(shipped):
    d = shipped.derivation
    assert d.symbolic_note is None
    assert d.A is not None and d.numerators is not None


def test_over_the_budget_the_derivation_is_numeric_with_a_note(monkeypatch, shipped):
    """The same file, symbolic and over a budget of zero: the note, no symbolic state
    space or transfer matrix, and the numeric model the same."""
    from rfsea_gen import lagrange

    monkeypatch.setattr(lagrange, "SYMBOLIC_BUDGET", 0)
    d = derive(shipped.topology)
    assert d.A is None and d.B is None and d.numerators is None and d.denominator is None
    assert "budget 0" in d.symbolic_note and "numerically" in d.symbolic_note
    numeric, symbolic = numeric_model(d), shipped.model
    for name in ("A", "B", "C", "D"):
        expected = getattr(symbolic, name)
        np.testing.assert_allclose(getattr(numeric, name), expected, rtol=1e-10,
                                   atol=1e-10 * np.abs(expected).max(initial=1.0))


@pytest.mark.parametrize("coordinates, terms", [(4, 2), (3, 5)])
def test_dense_models_skip_the_symbolic_inverse(coordinates, terms):
    """Fully coupled files of a few kilobytes whose symbolic inverse took minutes."""
    from harness import time_limit
    from topologies import dense

    with time_limit(120):
        d = derive(loads(dense(coordinates, terms)))
        model = numeric_model(d)
    assert d.A is None and d.numerators is None and "budget" in d.symbolic_note
    n = model.n_dof
    solved = np.linalg.solve(model.mass, np.hstack([-model.stiffness, -model.damping]))
    np.testing.assert_allclose(model.A[n:2 * n, :2 * n], solved)


# --------------------------------------------------------------------------- outputs' responses

MSD_OUTPUTS = MSD + """
[outputs]
spring = { value = "c*z", unit = "N" }
force = { value = "c*z + b*diff(z)", unit = "N" }
rate = { value = "diff(z)", unit = "m/s" }
"""


@pytest.mark.parametrize("output, expected", [
    ("spring", "c/(m*s**2 + b*s + c)"),
    ("force", "(b*s + c)/(m*s**2 + b*s + c)"),          # a velocity term: s times it
    ("rate", "s/(m*s**2 + b*s + c)"),
])
def test_transfer_of_an_output_expression(output, expected):
    d = derive(loads(MSD_OUTPUTS))
    assert same(d.transfer(output, "f"), expected)
    assert same(d.transfer(output, "w"), expected)


@pytest.mark.parametrize("output, input", [("nothing", "f"), ("z", "nothing")])
def test_transfer_of_an_unknown_signal_names_what_exists(output, input):
    d = derive(loads(MSD_OUTPUTS))
    with pytest.raises(ValueError, match=r"outputs spring, force, rate"):
        d.transfer(output, input)
