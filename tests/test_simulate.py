"""The paper's simulation study: observers driven by an integrated plant."""

import numpy as np
import pytest

from rfsea_gen import simulate as sim_mod
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.simulate import CASES, Case, run_observers, simulate
from rfsea_gen.topology import loads

from conftest import derivation

_results = {}


def run(observer, case, plant="rfsea"):
    key = (observer, case, plant)
    if key not in _results:
        d = derivation(observer)
        designs = design(d.topology, numeric_model(d))
        _results[key] = simulate(designs, numeric_model(derivation(plant)), CASES[case])
    return _results[key]


def test_case_2_spring_force_is_wrong_and_observers_track():
    r = run("rfsea", "paper-2")
    assert r.rms["spring"] >= 20.0, r.rms   # the effect the paper is about
    assert r.rms["kf"] <= 2.0, r.rms
    assert r.rms["efo"] <= 4.0, r.rms


def test_case_1_all_small():
    r = run("rfsea", "paper-1")
    assert max(r.rms.values()) <= 4.0, r.rms
    assert r.rms["kf"] <= 2.0 and r.rms["spring"] <= 4.0, r.rms


def test_two_mass_observers_on_the_unlumped_plant_are_worse():
    lumped, unlumped = run("rfsea_twomass", "paper-2"), run("rfsea", "paper-2")
    assert lumped.rms["kf"] > 3 * unlumped.rms["kf"], (lumped.rms, unlumped.rms)
    assert lumped.rms["efo"] > 2 * unlumped.rms["efo"], (lumped.rms, unlumped.rms)


def test_efo_error_is_the_q_filter_lag():
    """With an exact model the EFO estimate is Q(s) F_ext: its error is (1 - Q) F_ext."""
    r = run("rfsea", "paper-1")
    wc, w = 2 * np.pi * 25.0, 2 * np.pi * 1.0
    lag = abs(1 - (wc / (1j * w + wc)) ** 2) * 50.0 / np.sqrt(2)
    assert r.rms["efo"] == pytest.approx(lag, rel=0.05)


def test_quantisation_is_applied():
    r = run("rfsea", "paper-2")
    d = derivation("rfsea")
    steps = [d.topology.observer.sensor_steps[y] for y in d.outputs]
    ratios = r.measurements / np.array(steps)
    np.testing.assert_allclose(ratios, np.round(ratios), atol=1e-6)


def test_plant_integration_matches_exact_discretisation():
    """Case 1 has no torque; with the force as a sinusoid the plant's sampled
    response is checked against the exact discretisation of the plant
    augmented with the force's harmonic generator."""
    from scipy.linalg import expm
    m = numeric_model(derivation("rfsea"))
    n = m.n_dof
    w = 2 * np.pi * CASES["paper-1"].force_hz
    A = np.zeros((2 * n + 2, 2 * n + 2))
    A[: 2 * n, : 2 * n] = m.A[: 2 * n, : 2 * n]
    A[: 2 * n, 2 * n] = 50.0 * m.A[: 2 * n, 2 * n]   # F = 50 * sin
    A[2 * n, 2 * n + 1], A[2 * n + 1, 2 * n] = w, -w  # [sin, cos]' = [w cos, -w sin]
    step = expm(A * 1e-3)
    x = np.zeros(2 * n + 2)
    x[2 * n + 1] = 1.0
    exact = []
    for _ in range(3001):
        exact.append(x[:n].copy())
        x = step @ x
    exact = np.array(exact) @ m.embedding.T
    d = derivation("rfsea")
    designs = design(d.topology, m)
    r = simulate(designs, m, CASES["paper-1"], quantise=False)
    columns = [m.coordinates.index(y) for y in m.outputs]
    for j, c in enumerate(columns):
        scale = np.abs(exact[:, c]).max()
        np.testing.assert_allclose(r.measurements[:, j], exact[:, c], rtol=0, atol=1e-8 * scale)


# --------------------------------------------------------------------------- any topology

# No known input: a mass on a spring, only pushed from outside (estimated F_e).
ONE_MASS = '''
[topology]
name = "onemass"
description = "a mass on a spring, pushed from outside only"

[parameters]
M_1 = { value = 2.0, unit = "kg", description = "mass" }
B_1 = { value = 20.0, unit = "N*s/m", description = "damping" }
K_1 = { value = 5000.0, unit = "N/m", description = "stiffness" }

[coordinates]
x_p = { unit = "m", description = "position" }

[energy]
kinetic = "1/2*M_1*diff(x_p)^2"
potential = "1/2*K_1*x_p^2"
dissipation = "1/2*B_1*diff(x_p)^2"

[inputs]
F_e = { unit = "N", acts_on = "x_p", estimated = true, description = "external force" }

[model]
independent = ["x_p"]
measured = ["x_p"]

[observer]
sample_time = 1e-3

[observer.q_filter]
order = 2
cutoff_hz = 25.0

[observer.sensors.x_p]
range = 0.01
bits = 16

[observer.noise.random_walk]
F_e = 1.0e3
'''

# Two known inputs on a two-mass chain: F_1 pushes the actuator mass, F_2 pulls
# it (acts on -x_a), F_e pushes the load; the independent coordinates are not in
# the measured order.
TWO_INPUTS = '''
[topology]
name = "twoinputs"
description = "two masses and a spring, two actuators on the first mass"

[parameters]
M_a = { value = 400.0, unit = "kg", description = "actuator mass" }
B_a = { value = 3700.0, unit = "N*s/m", description = "actuator damping" }
M_b = { value = 22.0, unit = "kg", description = "load mass" }
B_b = { value = 200.0, unit = "N*s/m", description = "load damping" }
K_s = { value = 141350.0, unit = "N/m", description = "spring stiffness" }

[coordinates]
x_b = { unit = "m", description = "load position" }
x_a = { unit = "m", description = "actuator position" }

[energy]
kinetic = "1/2*M_a*diff(x_a)^2 + 1/2*M_b*diff(x_b)^2"
potential = "1/2*K_s*(x_b - x_a)^2"
dissipation = "1/2*B_a*diff(x_a)^2 + 1/2*B_b*diff(x_b)^2"

[inputs]
F_1 = { unit = "N", acts_on = "x_a", description = "first actuator" }
F_2 = { unit = "N", acts_on = "-x_a", description = "second actuator" }
F_e = { unit = "N", acts_on = "x_b", estimated = true, description = "external force" }

[model]
independent = ["x_b", "x_a"]
measured = ["x_a", "x_b"]

[observer]
sample_time = 1e-3

[observer.q_filter]
order = 2
cutoff_hz = 25.0

[observer.sensors.x_a]
range = 0.01
bits = 16

[observer.sensors.x_b]
range = 0.01
bits = 16

[observer.noise.random_walk]
F_e = 1.0e3

[observer.noise.input]
F_1 = 1.0e-4
F_2 = 1.0e-4
'''


def small(text):
    """``(model, designs)`` of a topology text."""
    top = loads(text)
    m = numeric_model(derive(top))
    return m, design(top, m)


def test_no_known_input_open_loop_study_estimates_the_force():
    m, designs = small(ONE_MASS)
    assert m.inputs == () and designs.kalman.Bd.shape[1] == 0
    for case in CASES.values():
        r = simulate(designs, m, case)
        assert r.rms["kf"] <= 2.0 and r.rms["efo"] <= 4.0, r.rms
        assert r.force_name == "F_e"
        assert r.case.description == "external force 50 N at 1 Hz on F_e (no known input)"


def test_two_known_inputs_the_torque_drives_the_first():
    m, designs = small(TWO_INPUTS)
    assert m.inputs == ("F_1", "F_2") and designs.kalman.Bd.shape[1] == 2
    for case in CASES.values():
        r = simulate(designs, m, case)
        assert r.rms["kf"] <= 2.0 and r.rms["efo"] <= 4.0, r.rms
    assert r.case.description == ("external force 50 N at 1 Hz on F_e and 0.0552 at 8 Hz "
                                  "on F_1")
    # a drive that moves the plant a lot: the KF is told it on F_1, as the plant got it
    # (on F_2, which acts on -x_a, the KF would be wrong by far)
    r = simulate(designs, m, Case("strong", "strong drive", torque_amplitude=2000.0))
    assert r.rms["spring"] > 50.0 and r.rms["kf"] <= 2.0, r.rms


def test_run_observers_takes_one_column_per_known_input():
    m, designs = small(TWO_INPUTS)
    r = simulate(designs, m, CASES["paper-2"])
    torque = CASES["paper-2"].torque(r.t)
    one = run_observers(designs, torque, r.measurements)
    both = run_observers(designs, np.column_stack([torque, np.zeros_like(torque)]),
                         r.measurements)
    for name in one:
        np.testing.assert_array_equal(one[name], both[name])
        np.testing.assert_array_equal(one[name], r.estimates[name])
    moved = run_observers(designs, np.column_stack([np.zeros_like(torque), torque]),
                          r.measurements)
    assert not np.allclose(moved["kf"], one["kf"])
    with pytest.raises(ValueError, match="2 known inputs"):
        run_observers(designs, np.zeros((len(torque), 1)), r.measurements)


def test_missing_plant_coordinate_is_refused_before_integrating(monkeypatch):
    def no_integration(*args, **kwargs):
        raise AssertionError("integrated the plant")
    monkeypatch.setattr(sim_mod, "_plant_samples", no_integration)
    d = derivation("rfsea")
    designs = design(d.topology, numeric_model(d))
    plant, _ = small(ONE_MASS)
    with pytest.raises(ValueError, match="no coordinate theta_m"):
        simulate(designs, plant, CASES["paper-1"])


def test_descriptions_name_the_model_inputs():
    for case in CASES.values():
        assert "motor" not in case.description and "N m" not in case.description
    assert run("rfsea", "paper-1").case.description == (
        "external force 50 N at 1 Hz on F_ext, nothing on tau_m")
    assert run("rfsea", "paper-2").case.description == (
        "external force 50 N at 1 Hz on F_ext and 0.0552 at 8 Hz on tau_m")
    assert run("rfsea", "paper-2").case.torque_amplitude == CASES["paper-2"].torque_amplitude


def test_figure_labels_come_from_the_model():
    import matplotlib.pyplot as plt
    m, designs = small(ONE_MASS)
    fig = sim_mod.figure({"paper-1": simulate(designs, m, CASES["paper-1"])})
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    plt.close(fig)
    assert "true F_e" in labels and "static estimate" in labels
    assert not any("K_s" in text for text in labels)
