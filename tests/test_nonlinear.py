"""Nonlinear models: smooth and non-smooth functions, generalised forces, the
operating point.

The derivation of a nonlinear model is checked against the file's own
expressions: a refusal where ``abs`` or ``sign`` would be differentiated at a
kink, exact linearisations by hand, and the derived accelerations against a
finite-difference evaluation of the Lagrange equations at random states.
"""

import numpy as np
import pytest
import sympy as sp

from rfsea_gen import numeric
from rfsea_gen.cli import main
from rfsea_gen.errors import TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.topology import loads

# A mass on a spring, with room for extra potential, dissipation and text.
MASS = """
[topology]
name = "mass"
[parameters]
m = {{ value = 2.0, unit = "kg" }}
c = {{ value = 50.0, unit = "N/m" }}
F_c = {{ value = 1.5, unit = "N" }}
v_c = {{ value = 0.01, unit = "m/s" }}
z_0 = {{ value = 0.2, unit = "m" }}
z_c = {{ value = 0.05, unit = "m" }}
K_3 = {{ value = 4.0e6, unit = "N/m^3" }}
[coordinates]
z = {{ unit = "m" }}
[energy]
kinetic = "1/2*m*diff(z)^2"
potential = "{potential}"
dissipation = "{dissipation}"
[inputs]
f = {{ unit = "N", acts_on = "z" }}
{extra}
[model]
independent = ["z"]
measured = ["z"]
{model}
"""


def mass(potential="1/2*c*z^2", dissipation="0", extra="", model=""):
    return MASS.format(potential=potential, dissipation=dissipation, extra=extra, model=model)


def symbol(top, name):
    return next(s for s in top.units if str(s) == name)


# --------------------------------------------------------------------------- abs, sign, tanh

@pytest.mark.parametrize("text, key, smoothing", [
    (mass(dissipation="F_c*abs(diff(z))"), "energy.dissipation", "sqrt(diff(z)^2 + e^2)"),
    (mass(potential="1/2*c*z^2 + F_c*abs(z)"), "energy.potential", "sqrt(z^2 + e^2)"),
    (mass(potential="1/2*c*z^2 + F_c*abs(z)*z/z_c"), "energy.potential", "sqrt(z^2 + e^2)"),
    (mass(potential="1/2*c*z^2 + F_c*z*sign(z)"), "energy.potential", "tanh(z/v_c)"),
    (mass(potential="1/2*c*z^2 + F_c*z_0*sign(z - z_0)"), "energy.potential",
     "tanh((z - z_0)/v_c)"),
])
def test_a_kink_the_derivation_differentiates_is_refused(text, key, smoothing):
    with pytest.raises(TopologyError) as err:
        derive(loads(text))
    message = str(err.value)
    assert f": {key}: " in message and smoothing in message and "\n" not in message


def test_the_refusal_is_one_line_with_exit_status_2(tmp_path, capsys):
    path = tmp_path / "kink.toml"
    path.write_text(mass(dissipation="F_c*abs(diff(z))"))
    assert main(["ss", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "energy.dissipation" in lines[0] and "abs(diff(z))" in lines[0]


def test_abs_away_from_its_kink_is_differentiated_exactly():
    # 1/2*c*(|z + z_0| - z_0)^2 is 1/2*c*z^2 for z > -z_0: the spring c, exactly
    top = loads(mass(potential="1/2*c*(abs(z + z_0) - z_0)^2"))
    d = derive(top)
    assert sp.simplify(d.stiffness[0, 0] - symbol(top, "c")) == 0
    assert not d.linear


def test_tanh_spring_linearises_to_its_slope():
    # c*z_c^2/2*tanh(z/z_c)^2 has the curvature c at z = 0
    top = loads(mass(potential="1/2*c*z^2 + 1/2*c*z_c^2*tanh(z/z_c)^2"))
    d = derive(top)
    assert sp.simplify(d.stiffness[0, 0] - 2 * symbol(top, "c")) == 0
    assert not d.linear


@pytest.mark.parametrize("potential, force", [
    ("1/2*c*z^2 + 1/2*c*z_c^2*tanh(z/z_c)^2",
     lambda z, p: -p["c"] * z - p["c"] * p["z_c"] * np.tanh(z / p["z_c"])
     / np.cosh(z / p["z_c"]) ** 2),
    ("1/2*c*(abs(z + z_0) - z_0)^2",
     lambda z, p: -p["c"] * (abs(z + p["z_0"]) - p["z_0"]) * np.sign(z + p["z_0"])),
])
def test_casadi_dynamics_of_the_new_functions(potential, force):
    top = loads(mass(potential=potential))
    d = derive(top)
    f = numeric.dynamics(d)
    values = {p.name: p.value for p in top.parameters}
    rng = np.random.default_rng(3)
    for z, v, u in rng.uniform(-0.3, 0.3, size=(5, 3)):
        xdot = np.array(f([z, v], [u], [p.value for p in top.parameters])).ravel()
        assert xdot[0] == pytest.approx(v)
        assert xdot[1] == pytest.approx((force(z, values) + u) / values["m"], rel=1e-12)


# --------------------------------------------------------------------------- [forces]

COULOMB = 'coulomb = { acts_on = "z", unit = "N", value = "-F_c*tanh(diff(z)/v_c)" }'


def test_coulomb_friction_linearises_to_its_viscous_slope():
    top = loads(mass(extra="[forces]\n" + COULOMB))
    d = derive(top)
    F_c, v_c = symbol(top, "F_c"), symbol(top, "v_c")
    assert sp.simplify(d.damping[0, 0] - F_c / v_c) == 0
    assert sp.simplify(d.stiffness[0, 0] - symbol(top, "c")) == 0
    assert not d.linear


def test_a_force_enters_its_coordinates_equation_as_a_generalised_force():
    top = loads(mass(extra="[forces]\n" + COULOMB))
    z = top.coordinate("z")
    equation = derive(top).equations[0]
    expected = (symbol(top, "m") * z.acceleration + symbol(top, "c") * z.symbol
                + symbol(top, "F_c") * sp.tanh(z.velocity / symbol(top, "v_c"))
                - symbol(top, "f"))
    assert sp.simplify(equation - expected) == 0


# phi drives the dependent z = r*phi; a damper written as a force on z
LINKED = """
[topology]
name = "linked"
[parameters]
J = { value = 0.01, unit = "kg*m^2" }
m = { value = 3.0, unit = "kg" }
r = { value = 0.1, unit = "m" }
c = { value = 10.0, unit = "N/m" }
b = { value = 4.0, unit = "N*s/m" }
[coordinates]
phi = { unit = "rad" }
z = { unit = "m" }
[energy]
kinetic = "1/2*J*diff(phi)^2 + 1/2*m*diff(z)^2"
potential = "1/2*c*z^2"
[constraints]
rack = "z - r*phi"
[inputs]
torque = { unit = "N*m", acts_on = "phi" }
[forces]
damper = { acts_on = "z", unit = "N", value = "-b*diff(z)" }
[model]
independent = ["phi"]
measured = ["z"]
"""


def test_a_kink_in_a_constraint_is_refused():
    with pytest.raises(TopologyError, match=r": constraints\.rack: abs\(phi\) is not "
                                            r"differentiable"):
        derive(loads(LINKED.replace('rack = "z - r*phi"', 'rack = "z - r*abs(phi)"')))


def test_a_force_on_a_dependent_coordinate_is_projected_like_an_input():
    top = loads(LINKED)
    d = derive(top)
    b, r = symbol(top, "b"), symbol(top, "r")
    assert sp.simplify(d.damping[0, 0] - b * r**2) == 0
    assert d.linear


@pytest.mark.parametrize("entry, key, words", [
    ('f = { acts_on = "z", unit = "N", value = "-F_c*z/z_c" }', "forces.f", "already declared"),
    ('c_f = { acts_on = "y", unit = "N", value = "-F_c*z/z_c" }', "forces.c_f.acts_on",
     "not a coordinate"),
    ('c_f = { acts_on = "z", unit = "N*m", value = "-F_c*z/z_c" }', "forces.c_f.unit",
     "generalised force on z"),
    ('c_f = { acts_on = "z", unit = "N", value = "-c*z/z_c" }', "forces.c_f.value",
     "generalised force on z"),
    ('c_f = { acts_on = "z", unit = "N", value = "-f*z/z_c" }', "forces.c_f.value",
     "unknown name 'f'"),
    ('c_f = { acts_on = "z", unit = "N", value = "-m*diff(z, 2)" }', "forces.c_f.value",
     "not accelerations"),
    ('c_f = { acts_on = "z", unit = "N", value = "-F_c*tanh(diff(z)/v_c" }',
     "forces.c_f.value", "expected ')'"),
    ('c_f = { acts_on = "z", unit = "N" }', "forces.c_f.value", "missing"),
    ('c_f = { acts_on = "z", unit = "N", value = "-F_c*z/z_c", gain = 2 }', "forces.c_f.gain",
     "unknown key"),
    ('c_f = "-F_c*z/z_c"', "forces.c_f", "must be a table"),
    ('c_f = { acts_on = "z", unit = "N", value = "-F_c*sign(diff(z))" }', "forces.c_f.value",
     "tanh(diff(z)/v_c)"),
])
def test_bad_force_entries_are_refused_in_one_line_with_the_key(entry, key, words):
    with pytest.raises(TopologyError) as err:
        derive(loads(mass(extra="[forces]\n" + entry)))
    message = str(err.value)
    assert f": {key}: " in message and words in message and "\n" not in message


# --------------------------------------------------------------------------- the derivation

# A rotary SEA whose link hangs (gravity), through a stiffening spring, with
# Coulomb friction on the motor and an inertia coupling that varies with the
# link's angle: nonlinear, with its equilibrium at the origin.
ARM = """
[topology]
name = "arm"
[parameters]
J_m = {{ value = 0.02, unit = "kg*m^2" }}
J_l = {{ value = 0.05, unit = "kg*m^2" }}
J_c = {{ value = 0.005, unit = "kg*m^2" }}
m = {{ value = 1.2, unit = "kg" }}
l = {{ value = 0.3, unit = "m" }}
g = {{ value = 9.81, unit = "m/s^2" }}
K_1 = {{ value = 300.0, unit = "N*m" }}
K_3 = {{ value = 2.0e3, unit = "N*m" }}
B_m = {{ value = 0.01, unit = "N*m*s" }}
F_c = {{ value = 0.4, unit = "N*m" }}
v_c = {{ value = 0.05, unit = "1/s" }}
[coordinates]
theta_m = {{ unit = "rad" }}
theta_l = {{ unit = "rad" }}
[energy]
kinetic = "1/2*J_m*diff(theta_m)^2 + 1/2*(J_l + m*l^2)*diff(theta_l)^2 + J_c*cos(theta_l)*diff(theta_m)*diff(theta_l)"
potential = "{potential}"
dissipation = "1/2*B_m*diff(theta_m)^2"
[inputs]
tau_m = {{ unit = "N*m", acts_on = "theta_m" }}
tau_e = {{ unit = "N*m", acts_on = "theta_l", estimated = true }}
[forces]
coulomb = {{ acts_on = "theta_m", unit = "N*m", value = "-F_c*tanh(diff(theta_m)/v_c)", description = "motor Coulomb friction, smoothed" }}
[model]
independent = ["theta_m", "theta_l"]
measured = ["theta_m", "theta_l"]
{model}
"""
HANGING = ("1/2*K_1*(theta_m - theta_l)^2 + 1/4*K_3*(theta_m - theta_l)^4"
           " - m*g*l*cos(theta_l)")


def arm(potential=HANGING, model=""):
    return ARM.format(potential=potential, model=model)


def _numeric(top, expression, symbols):
    return sp.lambdify(symbols, expression.xreplace(top.values), modules="numpy")


def _finite_difference_accelerations(top, q, v, u, h=1e-4):
    """Accelerations from the Lagrange equations evaluated by central differences
    of the file's own energies and forces (none of the derivation's algebra):
    ``M qdd = Q + dT/dq - dV/dq - (d2T/dqd dq) qd - dD/dqd``, ``M = d2T/dqd2``."""
    coordinates = top.coordinates
    qs = [c.symbol for c in coordinates]
    vs = [c.velocity for c in coordinates]
    T = _numeric(top, top.kinetic, qs + vs)
    V = _numeric(top, top.potential, qs + vs)
    D = _numeric(top, top.dissipation, qs + vs)
    work = sum((i.symbol * i.acts_on for i in top.inputs), sp.S.Zero)
    W = _numeric(top, work, qs + [i.symbol for i in top.inputs])
    forces = [_numeric(top, sum((f.expression for f in top.forces if f.acts_on == c.name),
                                sp.S.Zero), qs + vs) for c in coordinates]
    n = len(qs)
    state = np.concatenate([q, v])

    def d(f, i, x=state):
        e = np.zeros(2 * n)
        e[i] = h
        return (f(*(x + e)) - f(*(x - e))) / (2 * h)

    def dd(f, i, j):
        e = np.zeros(2 * n)
        e[j] = h
        return (d(f, i, state + e) - d(f, i, state - e)) / (2 * h)

    def dq_work(i):
        e = np.zeros(n)
        e[i] = h
        return (W(*(q + e), *u) - W(*(q - e), *u)) / (2 * h)

    # T and V apart: the roundoff of a stiff V would swamp the second differences of T
    M = np.array([[dd(T, n + i, n + j) for j in range(n)] for i in range(n)])
    rhs = np.array([dq_work(i) + forces[i](*state) + d(T, i) - d(V, i)
                    - sum(dd(T, n + i, j) * v[j] for j in range(n)) - d(D, n + i)
                    for i in range(n)])
    return np.linalg.solve(M, rhs)


def test_derived_accelerations_match_the_lagrange_equations_by_finite_differences():
    top = loads(arm())
    d = derive(top)
    assert not d.linear
    coordinates = top.coordinates
    inputs = [i.symbol for i in top.inputs]
    symbols = [c.symbol for c in coordinates] + [c.velocity for c in coordinates] + inputs
    accelerations = [_numeric(top, d.accelerations[c.acceleration], symbols)
                     for c in coordinates]
    rng = np.random.default_rng(13)
    for _ in range(8):
        q, v, u = rng.uniform(-0.3, 0.3, 2) + [0, 1.0], rng.uniform(-2, 2, 2), rng.normal(0, 3, 2)
        derived = [a(*q, *v, *u) for a in accelerations]
        expected = _finite_difference_accelerations(top, q, v, u)
        np.testing.assert_allclose(derived, expected, rtol=1e-6)


# --------------------------------------------------------------------------- the operating point

# A link driven directly, its angle from the horizontal: gravity m*g*l*sin(theta)
# pulls it down everywhere but at the vertical, so the origin is no equilibrium.
PENDULUM = """
[topology]
name = "pendulum"
[parameters]
J = {{ value = 0.05, unit = "kg*m^2" }}
m = {{ value = 1.2, unit = "kg" }}
l = {{ value = 0.3, unit = "m" }}
g = {{ value = 9.81, unit = "m/s^2" }}
b_v = {{ value = 0.02, unit = "N*m*s" }}
[coordinates]
theta = {{ unit = "{unit}" }}
[energy]
kinetic = "1/2*(J + m*l^2)*diff(theta)^2"
potential = "m*g*l*sin(theta)"
dissipation = "1/2*b_v*diff(theta)^2"
[inputs]
tau_a = {{ unit = "N*m", acts_on = "theta" }}
tau_e = {{ unit = "N*m", acts_on = "theta", estimated = true }}
[model]
independent = ["theta"]
measured = ["theta"]
{model}
"""


def pendulum(model="", unit="rad"):
    return PENDULUM.format(model=model, unit=unit)


def test_a_point_off_equilibrium_is_refused_without_an_operating_point():
    with pytest.raises(TopologyError, match=r"energy\.potential: the origin is not an "
                                            r"equilibrium .*\[model\] operating_point"):
        derive(loads(pendulum()))


@pytest.mark.parametrize("model, angle", [
    ("operating_point = { theta = 0.5 }", sp.Rational(1, 2)),
    ("operating_point = { theta = 30 }", sp.pi / 6),
])
def test_the_holding_torque_and_the_stiffness_are_the_hand_values(model, angle):
    unit = "deg" if "30" in model else "rad"
    top = loads(pendulum(model, unit))
    d = derive(top)
    m, g, l = (symbol(top, n) for n in "mgl")
    theta = top.coordinate("theta").symbol
    V = m * g * l * sp.sin(theta)
    held = sp.diff(V, theta).subs(theta, angle)             # m*g*l*cos(angle)
    if angle == sp.Rational(1, 2):   # exact: the file's decimal is a rational
        assert sp.simplify(d.holding["tau_a"] - held) == 0
        assert sp.simplify(d.stiffness[0, 0] - sp.diff(V, theta, 2).subs(theta, angle)) == 0
    else:            # deg to rad is a float factor: equal in value
        assert float(d.holding["tau_a"].xreplace(top.values)) == pytest.approx(
            float(held.xreplace(top.values)), rel=1e-12)
    assert "nonlinear, linearised about the operating point theta = 0.5" in d.linearisation \
        or unit == "deg"
    assert "held by tau_a = " in d.linearisation


def test_the_state_space_is_the_jacobian_of_the_nonlinear_dynamics_there():
    top = loads(pendulum("operating_point = { theta = 0.5 }"))
    d = derive(top)
    f = numeric.dynamics(d)
    p = [q.value for q in top.parameters]
    x0 = np.array([0.5, 0.0, 0.0])
    u0 = np.array([float(d.holding["tau_a"].xreplace(top.values))])
    assert np.abs(np.array(f(x0, u0, p)).ravel()).max() < 1e-12   # held: at rest
    h = 1e-6
    jacobian = np.column_stack([(np.array(f(x0 + e, u0, p)) - np.array(f(x0 - e, u0, p)))
                                .ravel() / (2 * h) for e in np.eye(3) * h])
    A = np.array(d.A.xreplace(top.values), dtype=float)
    np.testing.assert_allclose(A, jacobian, rtol=1e-7, atol=1e-7)


def test_a_stiffening_spring_about_its_deflection():
    top = loads(mass(potential="1/2*c*z^2 + 1/4*K_3*z^4",
                     model="operating_point = { z = 0.01 }"))
    d = derive(top)
    c, K_3 = symbol(top, "c"), symbol(top, "K_3")
    x = sp.Rational(1, 100)
    assert sp.simplify(d.holding["f"] - (c * x + K_3 * x**3)) == 0
    assert sp.simplify(d.stiffness[0, 0] - (c + 3 * K_3 * x**2)) == 0


def test_an_sea_link_the_spring_does_not_hold_is_refused_naming_the_force():
    with pytest.raises(TopologyError) as err:
        derive(loads(arm(potential="1/2*K_1*(theta_m - theta_l)^2 + m*g*l*sin(theta_l)",
                         model="operating_point = { theta_l = 0.5 }")))
    message = str(err.value)
    assert ": model.operating_point: the known inputs (tau_m) cannot hold" in message
    assert "on theta_l is left over" in message and "\n" not in message


def test_an_sea_link_held_through_its_deflected_spring():
    # theta_m chosen so that the spring holds the link: K_1*(theta_m - theta_l) = m*g*l*cos
    K_1, mgl = 300.0, 1.2 * 9.81 * 0.3
    theta_m = 0.5 + mgl * np.cos(0.5) / K_1
    top = loads(arm(potential="1/2*K_1*(theta_m - theta_l)^2 + m*g*l*sin(theta_l)",
                    model=f"operating_point = {{ theta_m = {float(theta_m)!r}, theta_l = 0.5 }}"))
    d = derive(top)
    assert float(d.holding["tau_m"].xreplace(top.values)) == pytest.approx(mgl * np.cos(0.5),
                                                                           rel=1e-12)
    K, g_l = symbol(top, "K_1"), (symbol(top, "m") * symbol(top, "g") * symbol(top, "l"))
    assert sp.simplify(d.stiffness[1, 1] - (K - g_l * sp.sin(sp.Rational(1, 2)))) == 0
    assert sp.simplify(d.damping[0, 0] - symbol(top, "B_m")
                       - symbol(top, "F_c") / symbol(top, "v_c")) == 0


@pytest.mark.parametrize("model, key, words", [
    ("operating_point = { theta_q = 0.5 }", "model.operating_point.theta_q", "not a coordinate"),
    ('operating_point = { theta = "half" }', "model.operating_point.theta", "must be a number"),
    ("operating_point = 0.5", "model.operating_point", "must be a table"),
    ("operating_point = { theta = 1e300 }", "model.operating_point.theta", "out of range"),
    ("operating_point = { theta = nan }", "model.operating_point.theta", "must be finite"),
])
def test_bad_operating_points_are_refused_with_the_key(model, key, words):
    with pytest.raises(TopologyError) as err:
        loads(pendulum(model))
    assert f": {key}: " in str(err.value) and words in str(err.value)


def test_a_nonlinear_model_about_the_origin_says_so(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text(arm())
    assert main(["ss", str(path)]) == 0
    captured = capsys.readouterr()
    assert "nonlinear, linearised about the origin" in captured.out
    assert ("rfsea-gen: note: " + str(path) + ": nonlinear model linearised about the origin; "
            "give [model] operating_point to choose the point") in captured.err


def test_ss_json_reports_the_point_and_its_holding_inputs(tmp_path, capsys):
    import json

    path = tmp_path / "pendulum.toml"
    path.write_text(pendulum("operating_point = { theta = 0.5 }"))
    assert main(["ss", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["linear"] is False and out["operating_point"] == {"theta": 0.5}
    assert out["holding_inputs"]["tau_a"] == pytest.approx(1.2 * 9.81 * 0.3 * np.cos(0.5))
    assert out["linearisation"].startswith("nonlinear, linearised about the operating point")
    assert "note" not in captured.err


def test_a_linear_model_is_reported_linear():
    top = loads(mass())
    assert derive(top).linearisation == "linear" and derive(top).linearisation_note is None


OBSERVER = """
[observer]
sample_time = 1e-3
[observer.sensors.theta]
range = 6.283185307179586
counts = 4096
[observer.noise.random_walk]
tau_e = 10.0
[observer.noise.input]
tau_a = 1.0e-6
"""


def test_the_header_and_the_context_say_where_the_model_was_linearised(tmp_path, capsys):
    import json

    path = tmp_path / "pendulum.toml"
    path.write_text(pendulum("operating_point = { theta = 0.5 }") + OBSERVER)
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    folder = tmp_path / "out" / "pendulum"
    header = (folder / "pendulum_observer.h").read_text()
    said = ("nonlinear, linearised about the operating point theta = 0.5 rad (held by tau_a = "
            f"{1.2 * 9.81 * 0.3 * np.cos(0.5):.6g} N*m); states, inputs and measurements are "
            "deviations from that point")
    # the comment wraps the sentence: compare its words
    comment = " ".join(header.split(" * Model: ", 1)[1].split("\n *\n", 1)[0].replace(
        "\n * ", " ").split())
    assert comment.startswith(f"{said}; sample time")
    context = json.loads((folder / "pendulum_context.json").read_text())["context"]
    assert context["linearisation"] == said and context["linear"] is False


@pytest.mark.parametrize("argv, said", [
    (["check"], "pendulum: model nonlinear, linearised about the operating point theta = 0.5 rad"),
    (["check", "--json"], '"linearisation": "nonlinear, linearised about the operating point'),
])
def test_check_says_where_the_model_was_linearised(tmp_path, capsys, argv, said):
    path = tmp_path / "pendulum.toml"
    path.write_text(pendulum("operating_point = { theta = 0.5 }"))
    assert main([argv[0], str(path), *argv[1:]]) == 0
    assert said in capsys.readouterr().out
