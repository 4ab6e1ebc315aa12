"""The numeric model: massless coordinates eliminated by static condensation, or kept as
first-order states when damped."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rfsea_gen.cli import main
from rfsea_gen.errors import DesignError, TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.model import massless_coordinates, numeric_model, parametric_model
from rfsea_gen.observers import design
from rfsea_gen.plant import plant_io, quantise, sample_states, sensor_steps
from rfsea_gen.reduction import fast_modes, full_state_space, observer_state_space
from rfsea_gen.topology import LAPLACE, loads

from harness import kalman_estimate
from topologies import (MASSLESS_GEAR, MASSLESS_GEAR_CONDENSED, damped_gear, massless_gear,
                        small, two_node_gear)

N = 50.0


@pytest.fixture(scope="module")
def condensed():
    """``(topology, derivation, model)`` of the massless gearbox, and the model
    of its condensation by hand."""
    top = loads(MASSLESS_GEAR)
    d = derive(top)
    return top, d, numeric_model(d), numeric_model(derive(loads(MASSLESS_GEAR_CONDENSED)))


def test_massless_coordinate_is_found_and_noted(condensed):
    _, d, model, _ = condensed
    assert massless_coordinates(d) == (1,)
    assert model.condensed == ("theta_g",)
    assert model.states == ("theta_m", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext")
    assert model.state_units == ("rad", "rad", "rad/s", "rad/s", "N*m")
    assert d.A is None and "theta_g" in d.symbolic_note and "static condensation" in d.symbolic_note


@pytest.mark.parametrize("name", ["mass", "damping", "stiffness", "forcing", "A", "B", "C", "D"])
def test_condensation_equals_the_hand_one(condensed, name):
    """The springs K_g = 600 and K_t = 300 N m/rad in series are K_e = 200 N m/rad."""
    _, _, model, by_hand = condensed
    np.testing.assert_allclose(getattr(model, name), getattr(by_hand, name), rtol=1e-12,
                               atol=1e-12 * np.abs(getattr(by_hand, name)).max())


def test_massless_coordinate_follows_its_springs(condensed):
    """theta_g = (K_g theta_m/N + K_t theta_l)/(K_g + K_t) = (2/3) theta_m/N + theta_l/3."""
    _, _, model, _ = condensed
    row = model.embedding[model.coordinates.index("theta_g")]
    np.testing.assert_allclose(row, [2 / (3 * N), 1 / 3], rtol=1e-12)


@pytest.mark.parametrize("hz", [0.3, 5.0, 80.0, 2000.0])
def test_transfer_equals_the_symbolic_one(condensed, hz):
    """The symbolic transfer matrix (det(M s^2 + C s + K) with M singular) is still
    formed, and the condensed model's frequency response equals it."""
    top, d, model, _ = condensed
    s = 2j * np.pi * hz
    numeric = model.transfer(s)[0]
    for i, output in enumerate(d.coordinates):
        for j, input_ in enumerate(d.all_inputs):
            exact = complex(d.transfer(output, input_).xreplace(top.values).subs(LAPLACE, s))
            assert numeric[i, j] == pytest.approx(exact, rel=1e-9)


def test_parametric_model_condenses_too(condensed):
    top, d, model, _ = condensed
    fast = parametric_model(d)(top.values)
    assert fast.states == model.states
    np.testing.assert_allclose(fast.A, model.A, rtol=1e-12)


def test_observers_use_the_condensed_model(condensed):
    top, _, model, _ = condensed
    designs = design(top, model)
    assert designs.efo is not None
    assert designs.kalman.states == model.states


@pytest.mark.parametrize("kwargs, key, words", [
    (dict(gear_damping=" + B_m*diff(theta_m)*diff(theta_g)"), "energy.dissipation",
     "theta_g has no inertia and no damping of its own, but damping couples it to (theta_m)"),
    (dict(ext_on="theta_g"), "inputs.tau_ext.acts_on", "acts on theta_g, which has no inertia"),
    (dict(gear_spring=False), "energy.potential", "(theta_g) has no inertia and no stiffness"),
])
def test_massless_coordinate_that_cannot_be_condensed_is_refused(kwargs, key, words):
    with pytest.raises(TopologyError) as err:
        derive(loads(massless_gear(**kwargs)))
    assert err.value.key == key and words in str(err.value)


def test_refusal_is_one_line_with_exit_2(tmp_path, capsys):
    path = tmp_path / "coupled.toml"
    path.write_text(massless_gear(gear_damping=" + B_m*diff(theta_m)*diff(theta_g)"))
    assert main(["ss", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "energy.dissipation" in err and "Traceback" not in err


def test_a_coordinate_with_inertia_is_not_condensed():
    """A small inertia on the gearbox output makes it a state again (it is
    residualised by the observers instead, at the firmware rate)."""
    model = numeric_model(derive(loads(massless_gear(
        gear_kinetic=" + 1/2*J_m*diff(theta_g)^2"))))
    assert model.condensed == () and "theta_g" in model.states


@pytest.mark.slow
def test_generate_works_for_the_massless_gearbox(tmp_path):
    path = tmp_path / "massless_gear.toml"
    path.write_text(MASSLESS_GEAR)
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "massless_gear" / "massless_gear_observer.h").exists()


@pytest.mark.parametrize("extra, status", [("", 0), (" + 1", 1)])
def test_printed_equation_through_the_massless_coordinate(tmp_path, capsys, extra, status):
    """The link's equation written with the massless gearbox output holds on the
    model's trajectories (theta_g eliminated as the condensation does); with a
    wrong term it does not."""
    path = tmp_path / "massless_ref.toml"
    path.write_text(MASSLESS_GEAR + f'''
[references.link]
kind = "equation"
printed = "tau_ext = J_l*diff(theta_l,2) + B_l*diff(theta_l) + K_t*(theta_l - theta_g){extra}"
''')
    assert main(["check", str(path)]) == status
    assert ("AGREES" if status == 0 else "DISAGREES") in capsys.readouterr().out


# --------------------------------------------------------------------------- first-order states
# A damped massless coordinate: the gearbox output theta_g with a damper B_g across
# the gearbox spring (tests/topologies.py damped_gear, hand model in its docstring).

J_M, B_M, J_L, B_L, K_G, K_T, B_G = 2.0e-5, 1.0e-4, 0.05, 0.2, 600.0, 300.0, 0.5
FORCE = 10.0    # N*m at 1 Hz on the link
FIRST_ORDER_STATES = ("theta_m", "theta_g", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext")
#: a sensor on the damper's torque, which reads theta_g's rate
DAMPER_OUTPUT = '''
[outputs]
tau_g = { value = "B_g*(diff(theta_m)/N - diff(theta_g))", unit = "N*m", description = "gearbox damper torque" }

[observer.sensors.tau_g]
step = 1e-3
'''


def _hand_first_order(ext_on, B_g=B_G):
    """``(A, B)`` of the first-order model by hand, ``x`` as FIRST_ORDER_STATES."""
    A, B = np.zeros((6, 6)), np.zeros((6, 1))
    A[0, 3] = A[2, 4] = 1.0
    A[1, :4] = [K_G / (B_g * N), -(K_G + K_T) / B_g, K_T / B_g, 1 / N]
    A[3, 1:4] = [-K_T / (N * J_M), K_T / (N * J_M), -B_M / J_M]
    A[4, 1:5] = [K_T / J_L, -K_T / J_L, 0.0, -B_L / J_L]
    B[3, 0] = 1 / J_M
    if ext_on == "theta_l":
        A[4, 5] = 1 / J_L
    else:   # a torque on the massless node reaches the motor through the gearbox
        A[1, 5], A[3, 5] = 1 / B_g, 1 / (N * J_M)
    return A, B


def _close(got, expected, rtol=1e-12):
    np.testing.assert_allclose(got, expected, rtol=rtol,
                               atol=rtol * max(np.abs(expected).max(), 1e-300))


@pytest.fixture(scope="module")
def first_order():
    """``(topology, derivation, model)`` of the damped gearbox."""
    top = loads(damped_gear())
    d = derive(top)
    return top, d, numeric_model(d)


def test_damped_massless_coordinate_is_a_first_order_state(first_order):
    _, d, model = first_order
    assert model.first_order == ("theta_g",) and model.condensed == ()
    assert model.states == FIRST_ORDER_STATES
    assert model.state_units == ("rad", "rad", "rad", "rad/s", "rad/s", "N*m")
    assert (model.n_dof, model.n_plant_states) == (3, 5)
    assert d.A is None and "(theta_g) has no inertia but damping: a first-order state" in \
        d.symbolic_note
    # the second-order matrices stay, with theta_g's zero mass row (the EFO reads them)
    assert not np.any(model.mass[1]) and model.damping[1, 1] == pytest.approx(B_G, rel=1e-15)


@pytest.mark.parametrize("ext_on", ["theta_l", "theta_g"])
def test_first_order_model_equals_the_hand_one(ext_on):
    """A, B by hand (the damping coupling theta_m' -> theta_g' substituted; the
    node passes the series spring's torque to the motor), C and D the encoders."""
    model = numeric_model(derive(loads(damped_gear(ext_on=ext_on))))
    A, B = _hand_first_order(ext_on)
    _close(model.A, A)
    _close(model.B, B)
    assert model.A[3, 0] == 0.0          # the cancelled gearbox-spring term is exactly 0
    np.testing.assert_array_equal(model.C, np.eye(6)[[0, 2]])
    np.testing.assert_array_equal(model.D, np.zeros((2, 1)))
    A_p, B_p, C_p = model.plant_state_space()
    _close(A_p, A[:5, :5])
    _close(B_p, np.hstack([B[:5], A[:5, 5:]]))
    assert C_p.shape == (3, 5)


@pytest.mark.parametrize("hz", [0.3, 14.0, 286.0, 5000.0])
def test_first_order_transfer_equals_the_symbolic_one(first_order, hz):
    """Z(s) = M s^2 + C s + K with M singular: the symbolic transfer matrix, the
    second-order solve and the first-order resolvent agree."""
    top, d, model = first_order
    s = 2j * np.pi * hz
    second = model.transfer(s)[0]
    A, B, C = model.plant_state_space()
    first = C @ np.linalg.solve(s * np.eye(len(A)) - A, B)
    for i, output in enumerate(d.coordinates):
        for j, input_ in enumerate(d.all_inputs):
            exact = complex(d.transfer(output, input_).xreplace(top.values).subs(LAPLACE, s))
            assert second[i, j] == pytest.approx(exact, rel=1e-9)
            assert first[i, j] == pytest.approx(exact, rel=1e-9)


def test_parametric_model_keeps_the_first_order_state(first_order):
    top, d, model = first_order
    fast = parametric_model(d)(top.values)
    assert fast.states == model.states and fast.first_order == ("theta_g",)
    _close(fast.A, model.A)


def test_sensor_on_the_first_order_rate(tmp_path):
    """A sensor reading theta_g' reads it through the node's equation: the damper
    torque is K_t (theta_g - theta_l) - K_g (theta_m/N - theta_g), plus, with the
    external torque on the node, minus that torque (a feedthrough of an estimated
    input: its column of C); a plant cannot be read through the feedthrough."""
    text = damped_gear().replace('measured = ["theta_m", "theta_l"]',
                                 'measured = ["theta_m", "theta_l", "tau_g"]') + DAMPER_OUTPUT
    model = numeric_model(derive(loads(text)))
    _close(model.C[2], [-K_G / N, K_G + K_T, -K_T, 0.0, 0.0, 0.0])
    on_node = text.replace('acts_on = "theta_l"', 'acts_on = "theta_g"')
    model = numeric_model(derive(loads(on_node)))
    _close(model.C[2], [-K_G / N, K_G + K_T, -K_T, 0.0, 0.0, -1.0])
    assert model.D[2, 0] == 0.0
    with pytest.raises(DesignError) as err:
        plant_io(model, model)
    assert err.value.key == "outputs.tau_g" and "first-order coordinate (theta_g)" in str(err.value)


def test_singular_damping_block_is_refused(tmp_path, capsys):
    """Two massless nodes with a damper between them only: the sum of their rates
    is undetermined. One line, exit 2."""
    path = tmp_path / "two_nodes.toml"
    path.write_text(two_node_gear())
    assert main(["ss", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "energy.dissipation" in err
    assert "(theta_a, theta_b) has no inertia and its damping block is singular" in err


def _integrated(t, force):
    """The hand first-order model from rest, the motor torque zero, integrated
    numerically (DOP853), sampled at ``t``: states one per row."""
    A, _ = _hand_first_order("theta_l")
    A_p, b_F = A[:5, :5], A[:5, 5]
    got = solve_ivp(lambda s, x: A_p @ x + b_F * force(s), (t[0], t[-1]), np.zeros(5),
                    method="DOP853", rtol=1e-11, atol=1e-15, t_eval=t)
    return got.y.T


def test_kf_on_the_first_order_model_tracks_the_force(first_order):
    """The KF designed on the first-order model, fed the quantised encoders of the
    numerically integrated hand model, tracks the external torque; the exact
    sampled plant the simulations use is that integration."""
    top, _, model = first_order
    designs = design(top, model)
    assert designs.kalman.states == FIRST_ORDER_STATES
    assert designs.efo is None and "theta_g - theta_l" in designs.omitted["efo"]
    T = designs.kalman.sample_time
    t = np.arange(int(round(2.0 / T)) + 1) * T

    def force(s):
        return FORCE * np.sin(2 * np.pi * np.asarray(s))

    states = _integrated(t, force)
    sampled = plant_io(model, designs.model)
    exact = sample_states(sampled, T, np.zeros(len(t)), force)
    _close(exact, states, rtol=1e-7)
    measured = quantise(sampled.measure(states), sensor_steps(designs))
    estimate = kalman_estimate(designs.kalman, np.zeros((len(t), 1)), measured)
    keep = t >= 0.5
    rms = float(np.sqrt(np.mean((estimate[keep] - force(t[keep])) ** 2)))
    # the filter's lag at 1 Hz (2.8 % without quantisation, as for the
    # undamped, condensed gearbox) and the encoders' steps
    assert rms < 0.05 * FORCE


def test_efo_is_the_model_inverse_with_a_singular_mass_matrix(tmp_path):
    """With theta_g measured the link's equation is the inverse:
    tau_ext = J_l theta_l'' + B_l theta_l' + K_t (theta_l - theta_g)."""
    text = damped_gear().replace('measured = ["theta_m", "theta_l"]',
                                 'measured = ["theta_m", "theta_g", "theta_l"]').replace(
        "[observer.sensors.theta_l]",
        "[observer.sensors.theta_g]\nrange = 6.283185307179586\nbits = 14\n\n"
        "[observer.sensors.theta_l]")
    model, designs = small(text)
    assert designs.efo is not None and designs.notes == ()
    _close(designs.efo.operator[:, 0], [[0.0, -K_T, K_T], [0.0, 0.0, B_L], [0.0, 0.0, J_L]])


def test_fast_first_order_mode_is_residualised():
    """A stiff gearbox with a small damper: theta_g relaxes at about
    (K_g + K_t)/B_g = 45000 rad/s (7.2 kHz), beyond a quarter of the 2 kHz rate;
    it is dropped, the other coordinates keep their positions and velocities,
    and the response well below it is kept (to (f / 7.2 kHz) and better)."""
    top = loads(damped_gear(B_g=0.02))
    model = numeric_model(derive(top))
    (mode,) = fast_modes(model, top.observer)
    assert mode.coordinate == "theta_g" and mode.eigenvalue.imag == 0
    assert mode.hz == pytest.approx((K_G + K_T) / 0.02 / (2 * np.pi), rel=1e-2)
    ss = observer_state_space(model, top.observer)
    assert ss.states == ("theta_m", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext")
    assert f"dropped the non-oscillating mode at {mode.hz:.4g} Hz (mostly theta_g)" in ss.notes[0]
    s = 2j * np.pi * 0.5

    def response(x):
        """Every input (known, then estimated) to every output at s."""
        A, B = x.A[:-1, :-1], np.hstack([x.B[:-1], x.A[:-1, -1:]])
        C, D = x.C[:, :-1], np.hstack([x.D, x.C[:, -1:]])
        return D + C @ np.linalg.solve(s * np.eye(len(A)) - A, B)

    _close(response(ss), response(full_state_space(model)), rtol=1e-3)


@pytest.mark.parametrize("extra, status", [("", 0), (" + 1", 1)])
def test_printed_equation_of_the_first_order_node(tmp_path, capsys, extra, status):
    """The node's first-order equation holds on the model's trajectories."""
    path = tmp_path / "node.toml"
    path.write_text(damped_gear() + f'''
[references.node]
kind = "equation"
printed = "K_t*(theta_g - theta_l) = K_g*(theta_m/N - theta_g) + B_g*(diff(theta_m)/N - diff(theta_g)){extra}"
''')
    assert main(["check", str(path)]) == status
    assert ("AGREES" if status == 0 else "DISAGREES") in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("B_g", [0.5, 0.02])
def test_generate_and_simulate_work_for_the_first_order_gear(tmp_path, capsys, B_g):
    path = tmp_path / "damped_gear.toml"
    path.write_text(damped_gear(B_g=B_g))
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "massless_gear" / "massless_gear_observer.h").exists()
    assert main(["simulate", str(path), "--case", "paper-1"]) == 0
    out = capsys.readouterr().out
    assert "KF" in out and "EFO" not in out
