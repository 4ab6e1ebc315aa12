"""Observer design: discretisation, Kalman gain and EFO against references."""

import dataclasses

import control
import numpy as np
import pytest
import scipy.signal as signal

from rfsea_gen.errors import TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design, tustin, van_loan
from rfsea_gen.topology import loads

from harness import DERIVE
from topologies import TWO_INPUTS


@pytest.fixture
def designs(shipped):
    """Each shipped topology's observers, designed once per session."""
    return shipped.observers


def test_zoh_matches_scipy(designs):
    m, kf = designs.model, designs.kalman
    Ad, Bd, *_ = signal.cont2discrete((m.A, m.B, m.C, m.D), kf.sample_time, method="zoh")
    np.testing.assert_allclose(kf.Ad, Ad, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(kf.Bd, Bd, rtol=1e-10, atol=1e-15)


def test_van_loan_matches_the_integral():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3)) - 2 * np.eye(3)
    G = rng.normal(size=(3, 2))
    W = G @ G.T
    T = 0.05
    taus = np.linspace(0, T, 4001)
    from scipy.linalg import expm
    integrand = np.array([expm(A * t) @ W @ expm(A * t).T for t in taus])
    reference = np.trapezoid(integrand, taus, axis=0)
    np.testing.assert_allclose(van_loan(A, W, T), reference, rtol=1e-6)


def test_kalman_gain_matches_python_control(designs):
    kf = designs.kalman
    n = kf.Ad.shape[0]
    L, P, _ = control.dlqe(kf.Ad, np.eye(n), kf.C, kf.Qd, kf.R)
    # control.dlqe returns the predictor gain: Ad times our filtered gain
    np.testing.assert_allclose(kf.predictor_gain, L, rtol=1e-8, atol=1e-8 * np.abs(L).max())
    np.testing.assert_allclose(kf.P, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())


def test_kalman_filter_is_stable_with_margin(designs):
    assert np.max(np.abs(designs.kalman.poles)) < 0.95
    assert np.max(np.abs(designs.efo.poles)) < 1


def test_measurement_noise_is_the_quantisation_noise(designs):
    steps = [designs.spec.sensor_steps[y] for y in designs.model.outputs]
    np.testing.assert_allclose(np.diag(designs.kalman.R), np.square(steps) / 12)


def test_rfsea_sensor_steps(rfsea):
    spec = rfsea.topology.observer
    assert spec.sensor_steps["theta_m"] == pytest.approx(2 * np.pi / 20000)
    assert spec.sensor_steps["x_s"] == pytest.approx(0.01 / 2**13)


def test_efo_is_the_papers_inverse_model(shipped_actuator):
    act = shipped_actuator("rfsea")
    e = act.observers.efo
    p = {q.name: q.value for q in act.topology.parameters}
    N, Ml, Bl, Ms, Bs, Ks = (p[k] for k in ("N_m", "M_l", "B_l", "M_s", "B_s", "K_s"))
    # F = P_l^-1 x_l + P_s^-1 x_s with x_l = x_s + theta_m/N_m
    np.testing.assert_allclose(e.operator[:, 0, 0], [0, Bl / N, Ml / N], rtol=1e-12)
    np.testing.assert_allclose(e.operator[:, 0, 1], [Ks, Bl + Bs, Ml + Ms], rtol=1e-12)


@pytest.mark.parametrize("hz", [0.3, 1.0, 5.0, 20.0, 60.0])
def test_discrete_efo_frequency_response(designs, hz):
    """Tustin EFO against Q(jw) P^-1(jw), allowing for the bilinear frequency warping."""
    e = designs.efo
    T = e.sample_time
    w = 2 * np.pi * hz
    z = np.exp(1j * w * T)
    warped = 2 / T * np.tan(w * T / 2)  # Tustin maps this analogue frequency to w
    s = 1j * warped
    wc = 2 * np.pi * e.cutoff_hz
    Q = (wc / (s + wc)) ** e.order
    continuous = Q * (e.operator[0] + e.operator[1] * s + e.operator[2] * s**2)
    resolvent = np.linalg.solve(z * np.eye(e.order) - e.Af, e.bf)
    discrete = e.G @ resolvent + e.H
    np.testing.assert_allclose(discrete, continuous, rtol=1e-9, atol=1e-9 * abs(continuous).max())


def test_discrete_efo_dc_gain(designs):
    e = designs.efo
    dc = (e.G @ np.linalg.solve(np.eye(e.order) - e.Af, e.bf)) + e.H
    np.testing.assert_allclose(dc, e.dc_gain, rtol=1e-10, atol=1e-10 * abs(e.dc_gain).max())


def test_tustin_matches_scipy_bilinear_transfer():
    A, B = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [4.0]])
    C, D = np.array([[1.0, 0.0]]), np.zeros((1, 1))
    T = 0.01
    ours = tustin(A, B, C, D, T)
    theirs = signal.cont2discrete((A, B, C, D), T, method="bilinear")
    for z in np.exp(1j * np.array([0.01, 0.3, 1.2])):
        g1 = ours[2] @ np.linalg.solve(z * np.eye(2) - ours[0], ours[1]) + ours[3]
        g2 = theirs[2] @ np.linalg.solve(z * np.eye(2) - theirs[0], theirs[1]) + theirs[3]
        np.testing.assert_allclose(g1, g2, rtol=1e-12)


# --------------------------------------------------------------------------- impossible designs

RFSEA = (DERIVE / "rfsea.toml").read_text()


def _design_error(text):
    with pytest.raises(TopologyError) as info:
        top = loads(text, "bad.toml")
        design(top, numeric_model(derive(top)))
    return info.value


def _mutated(old, new, text=RFSEA):
    assert old in text, old
    return text.replace(old, new, 1)


IMPOSSIBLE = [
    ("sample_time = 1e-3", "sample_time = 0.0", "observer.sample_time", "positive"),
    ("sample_time = 1e-3", "sample_time = 0.03", "observer.sample_time", "too slow"),
    ("order = 2", "order = 1", "observer.q_filter.order", "improper"),
    ("cutoff_hz = 25.0", "cutoff_hz = 600.0", "observer.q_filter.cutoff_hz", "Nyquist"),
    ('measured    = ["theta_m", "x_s"]', 'measured    = ["x_s"]', "model.measured",
     "not detectable"),
    ("F_ext = 1.0e3", "F_ext = -1.0", "observer.noise.random_walk.F_ext", "negative"),
    ("F_ext = 1.0e3", "F_ext = 0.0", "observer.noise", "Riccati"),
    ("[observer.noise.input]", "[observer.noise.inputs]", "observer.noise.inputs", "unknown key"),
    ("counts = 20000", "counts = 0", "observer.sensors.theta_m.counts", "positive integer"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nmeasurement = [[1.0, 0.0], [0.0, -1.0]]\n[observer.noise.input]",
     "observer.noise.measurement", "positive definite"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nmeasurement = [[1.0, 2.0], [0.0, 1.0]]\n[observer.noise.input]",
     "observer.noise.measurement", "symmetric"),
    ("\n[observer.noise.input]", "\n[observer.noise]\nprocess = [[1.0]]\n[observer.noise.input]",
     "observer.noise.process", "5x5"),
]


@pytest.mark.parametrize("old, new, key, words", IMPOSSIBLE, ids=[i[3] for i in IMPOSSIBLE])
def test_impossible_design_is_located(old, new, key, words):
    text = _mutated(old, new)
    if key == "model.measured":  # an unmeasured coordinate has no sensor either
        text = _mutated("[observer.sensors.theta_m]", "", text)
        text = _mutated("range = 6.283185307179586\ncounts = 20000\n", "", text)
    if words == "too slow":
        text = _mutated("cutoff_hz = 25.0", "cutoff_hz = 10.0", text)
    err = _design_error(text)
    assert err.key == key, str(err)
    assert words in err.message, str(err)


def _two_estimated(second_on):
    """TWO_INPUTS with both actuators' forces estimated, the second acting on
    ``second_on``: the Kalman filter cannot tell them apart."""
    text = TWO_INPUTS.replace('acts_on = "x_a", description', 'acts_on = "x_a", estimated = true, '
                              'description')
    text = text.replace('acts_on = "-x_a", description', f'acts_on = "{second_on}", '
                        'estimated = true, description')
    text = text.replace("[observer.noise.input]\nF_1 = 1.0e-4\nF_2 = 1.0e-4\n", "")
    return text.replace("F_e = 1.0e3\n", "F_e = 1.0e3\nF_1 = 1.0e3\nF_2 = 1.0e3\n")


@pytest.mark.parametrize("second_on, direction", [("-x_a", "F_1 + F_2"), ("x_a", "F_1 - F_2")])
def test_an_undetectable_design_names_the_invisible_combination(second_on, direction):
    """Two estimated forces on one mass: the mode at z = 1 is repeated (three
    random walks and the rigid body), and the direction named is the one the
    sensors miss, in the file's names, not an arbitrary eigenvector."""
    err = _design_error(_two_estimated(second_on))
    assert err.key == "model.measured", str(err)
    assert f"in the direction {direction}, is invisible" in err.message, str(err)
    assert "\n" not in str(err)


def test_observer_section_is_needed_for_design():
    text = RFSEA[: RFSEA.index("# ---------------------------------------------------------------------------\n# Observer")]
    top = loads(text, "bare.toml")
    with pytest.raises(TopologyError, match="observer: missing section"):
        design(top, numeric_model(derive(top)))


def test_explicit_covariances_override(shipped):
    designs = shipped.observers
    n = designs.kalman.Ad.shape[0]
    process = np.diag([1e-8, 1e-12, 1e-2, 1e-6, 1e3][:n])
    spec = dataclasses.replace(designs.spec, process=tuple(tuple(r) for r in process),
                               measurement=((1e-8, 0.0), (0.0, 1e-12)))
    top = dataclasses.replace(shipped.topology, observer=spec)
    other = design(top, designs.model)
    np.testing.assert_array_equal(other.kalman.R, [[1e-8, 0], [0, 1e-12]])
    assert not np.allclose(other.kalman.M, designs.kalman.M)


def test_q_filter_too_slow_for_the_sample_time():
    err = _design_error(_mutated("cutoff_hz = 25.0", "cutoff_hz = 0.01"))
    assert err.key == "observer.q_filter.cutoff_hz" and "raise the cut-off" in err.message
