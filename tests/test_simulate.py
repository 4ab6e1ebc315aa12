"""The paper's simulation study: observers driven by an integrated plant."""

import numpy as np
import pytest

from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.simulate import CASES, simulate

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
