"""Residualisation of the fast modes (rfsea_gen.reduction.observer_state_space)."""

import dataclasses
import re

import numpy as np
import pytest

from rfsea_gen.cli import main
from rfsea_gen.errors import DesignError, TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.plant import plant_io, quantise, sample_states, sensor_steps
from rfsea_gen.reduction import (AUTO_FRACTION, fast_modes, full_state_space,
                                 observer_state_space)
from rfsea_gen.topology import loads

from topologies import FLANGE, damped_gear, measured_only, screw, two_mass

# (m_1, m_2, k_s, c_s): a heavy first mass and a light second one on a stiff
# spring, as a motor and a flange; the fast mode lies at 0.5 to 5 kHz
CHAINS = [(1.0, 0.01, 1.0e5, 1.0), (0.5, 0.002, 3.0e5, 0.1), (2.0, 0.05, 2.0e6, 20.0)]
# and one whose relative mode is overdamped: a real fast eigenvalue is dropped,
# its slow partner kept, so the slow subspace has odd dimension (x_1, x_2, x_1_dot)
OVERDAMPED = (1.0, 0.01, 1.0e5, 1.0e4)


def _load(text):
    top = loads(text)
    return top, numeric_model(derive(top))


def _plant_part(ss, n):
    """``(A, [B_known, B_estimated], C, [D_known, D_estimated])`` of the first ``n`` states."""
    return (ss.A[:n, :n], np.hstack([ss.B[:n], ss.A[:n, n:]]), ss.C[:, :n],
            np.hstack([ss.D, ss.C[:, n:]]))


def _dc_gain(A, B, C, D):
    return D - C @ np.linalg.solve(A, B) if len(A) else D


def _transfer(A, B, C, D, s):
    return D + C @ np.linalg.solve(s * np.eye(len(A)) - A, B)


@pytest.mark.parametrize("m_1, m_2, k_s, c_s", CHAINS)
def test_dropped_frequency_is_the_analytic_one(m_1, m_2, k_s, c_s):
    """Free-free, the fast mode's eigenvalue has modulus sqrt(k_s (1/m_1 + 1/m_2))
    whatever the damping (below critical): it is the one dropped, named after
    the light mass, and the note says so."""
    top, model = _load(two_mass(m_1, m_2, k_s, c_s))
    expected = np.sqrt(k_s * (1 / m_1 + 1 / m_2)) / (2 * np.pi)
    (mode,) = fast_modes(model, top.observer)
    assert mode.hz == pytest.approx(expected, rel=1e-9)
    assert mode.coordinate == "x_2"
    ss = observer_state_space(model, top.observer)
    assert ss.states == ("x_1", "x_1_dot", "F_e")
    assert f"dropped the mode at {expected:.4g} Hz (mostly x_2" in ss.notes[0]
    assert "a quarter of the 1000 Hz sample rate" in ss.notes[0]


@pytest.mark.parametrize("m_1, m_2, k_s, c_s", CHAINS + [OVERDAMPED])
@pytest.mark.parametrize("ground", [1.0e3, 4.0e4])
def test_dc_gain_is_kept_exactly(m_1, m_2, k_s, c_s, ground):
    """Grounded, every input (known and estimated) to every output keeps its DC gain."""
    top, model = _load(two_mass(m_1, m_2, k_s, c_s, ground=ground))
    ss = observer_state_space(model, top.observer)
    assert len(ss.states) < len(model.states)
    full = _dc_gain(*_plant_part(full_state_space(model), 2 * model.n_dof))
    reduced = _dc_gain(*_plant_part(ss, ss.n_states - len(ss.estimated)))
    np.testing.assert_allclose(reduced, full, rtol=1e-9, atol=1e-12 * np.abs(full).max())


@pytest.mark.parametrize("m_1, m_2, k_s, c_s", CHAINS)
def test_low_frequencies_are_kept(m_1, m_2, k_s, c_s):
    """Well below the dropped mode the reduced frequency response is the full one,
    to the order of (f / f_fast)^2."""
    top, model = _load(two_mass(m_1, m_2, k_s, c_s, ground=1.0e3))
    ss = observer_state_space(model, top.observer)
    (mode,) = fast_modes(model, top.observer)
    n_r = ss.n_states - len(ss.estimated)
    for hz in (1.0, 20.0, mode.hz / 20):
        s = 2j * np.pi * hz
        full = _transfer(*_plant_part(full_state_space(model), 2 * model.n_dof), s)
        reduced = _transfer(*_plant_part(ss, n_r), s)
        assert np.abs(reduced - full).max() <= 10 * (hz / mode.hz) ** 2 * np.abs(full).max()


@pytest.mark.parametrize("m_1, m_2, k_s, c_s", CHAINS + [OVERDAMPED])
def test_basis_spans_the_slow_subspace(m_1, m_2, k_s, c_s):
    """``A_full basis = basis A_reduced`` (the slow subspace is invariant), the
    masters' rows of ``basis`` are the identity, and the estimated input stays a
    constant state exactly."""
    top, model = _load(two_mass(m_1, m_2, k_s, c_s, ground=1.0e3))
    ss = observer_state_space(model, top.observer)
    n, n_r = 2 * model.n_dof, ss.n_states - 1
    basis = ss.basis[:n, :n_r]
    left, right = model.A[:n, :n] @ basis, basis @ ss.A[:n_r, :n_r]
    np.testing.assert_allclose(left, right, atol=1e-9 * np.abs(left).max())
    rows = [model.states.index(name) for name in ss.states]
    np.testing.assert_array_equal(ss.basis[rows], np.eye(ss.n_states))
    assert not np.any(ss.A[-1]) and not np.any(ss.B[-1])


@pytest.mark.parametrize("sample_time, extra", [(1e-4, ""), (1e-3, "reduce_above_hz = 4000.0")])
def test_nothing_to_drop_is_the_full_model(sample_time, extra):
    top, model = _load(two_mass(sample_time=sample_time, extra=extra))
    ss = observer_state_space(model, top.observer)
    assert ss.states == model.states and ss.notes == ()
    np.testing.assert_array_equal(ss.A, model.A)
    np.testing.assert_array_equal(ss.basis, np.eye(len(model.states)))


def test_explicit_cutoff_drops_below_the_automatic_one():
    """At 10 kHz nothing is automatically dropped (2.5 kHz); the key drops the mode
    at 506 Hz and says why."""
    top, model = _load(two_mass(sample_time=1e-4, extra="reduce_above_hz = 100.0"))
    ss = observer_state_space(model, top.observer)
    assert ss.states == ("x_1", "x_1_dot", "F_e")
    assert "cut-off 100 Hz (observer.reduce_above_hz)" in ss.notes[0]


def test_cutoff_above_the_rate_is_refused():
    """A cut-off that keeps a mode the sample rate cannot resolve is refused at
    that key, with the largest cut-off that would do."""
    top, model = _load(two_mass(extra="reduce_above_hz = 1000.0"))
    with pytest.raises(DesignError) as err:
        design(top, model)
    assert err.value.key == "observer.reduce_above_hz"
    assert f"at most {AUTO_FRACTION * 1000:.4g} Hz" in str(err.value)


@pytest.mark.parametrize("value", ["0.0", "-5.0", '"fast"', "true"])
def test_cutoff_must_be_a_positive_frequency(value):
    with pytest.raises(TopologyError) as err:
        loads(two_mass(extra=f"reduce_above_hz = {value}"))
    assert err.value.key == "observer.reduce_above_hz"


def test_overdamped_mode_is_dropped_alone():
    top, model = _load(two_mass(*OVERDAMPED))
    ss = observer_state_space(model, top.observer)
    assert ss.states == ("x_1", "x_2", "x_1_dot", "F_e")
    assert ss.notes[0].startswith("dropped the non-oscillating mode")


def test_every_mode_fast_leaves_a_static_model():
    """A cut-off below every mode leaves only the estimated input: the outputs
    are the static compliances (the DC gains) times it."""
    top, model = _load(two_mass(ground=1.0e3, extra="reduce_above_hz = 0.001"))
    ss = observer_state_space(model, top.observer)
    assert ss.states == ("F_e",)
    full = _dc_gain(*_plant_part(full_state_space(model), 4))
    np.testing.assert_allclose(np.hstack([ss.D, ss.C]), full, rtol=1e-9)


def test_flange_joint_at_1_khz_is_designed_on_the_reduced_model():
    """The flange's mode (2270 Hz, on the stiff bar) is dropped at 1 kHz; the Kalman
    filter is designed on the rest."""
    top, model = _load(FLANGE)
    designs = design(top, model)
    (note, *_) = [n for n in designs.kalman.notes if n.startswith("dropped")]
    hz = float(re.search(r"at ([0-9.]+) Hz", note).group(1))
    assert hz == pytest.approx(2270, rel=1e-3)
    assert "mostly theta_f" in note
    assert "theta_f" not in designs.kalman.states
    assert designs.kalman.states[-1] == "tau_ext"


def _kf_rms(designs, model, plant, T, seconds=3.0, settle=1.0):
    """RMS error of the Kalman filter's estimate of the external torque on the full
    plant sampled at ``T`` (the first known input a 8 Hz torque, the external
    torque 5 N m at 1 Hz), the encoders quantised; the feedthrough ``D`` of the
    known inputs is taken from the input held since the previous sample."""
    spec = designs.spec
    ss = observer_state_space(model, spec)
    kf = designs.kalman
    n = round(seconds / T)
    t = np.arange(n) * T
    torque = 0.05 * np.sin(2 * np.pi * 8 * t)
    force = lambda time: 5.0 * np.sin(2 * np.pi * time)  # noqa: E731
    sampled = plant_io(plant, model)
    x = sample_states(sampled, T, torque, force)
    y = quantise(x @ sampled.C_y.T, sensor_steps(designs))
    D = ss.D if ss.states == kf.states else np.zeros_like(ss.D)
    held = np.concatenate([[0.0], torque[:-1]])
    estimate, state = np.empty(n), np.zeros(len(kf.Ad))
    for k in range(n):
        state = state + kf.M @ (y[k] - kf.C @ state - D[:, 0] * held[k])
        estimate[k] = state[-1]
        state = kf.Ad @ state + kf.Bd[:, 0] * torque[k]
    after = t >= settle
    return float(np.sqrt(np.mean((estimate[after] - force(t[after])) ** 2)))


@pytest.mark.slow
def test_reduced_kalman_filter_tracks_the_full_plant():
    """The KF on the reduced model at 1 kHz, run on the full plant (flange mode and
    all), tracks the external torque nearly as well as a KF on the full model
    sampled ten times faster."""
    top, model = _load(FLANGE)
    reduced = _kf_rms(design(top, model), model, model, 1e-3)
    fast_top, fast_model = _load(FLANGE.replace("sample_time = 1e-3", "sample_time = 1e-4"))
    fast = design(fast_top, fast_model)
    assert fast.kalman.states == fast_model.states      # nothing dropped at 10 kHz
    full = _kf_rms(fast, fast_model, fast_model, 1e-4)
    assert reduced < 0.05 * 5.0
    assert reduced < 3 * full


@pytest.mark.slow
def test_generate_works_for_the_flange_joint_at_1_khz(tmp_path, capsys):
    path = tmp_path / "flange_joint.toml"
    path.write_text(FLANGE)
    assert main(["generate", str(path), "--out", str(tmp_path / "out")]) == 0
    assert "dropped the mode at 2270 Hz (mostly theta_f" in capsys.readouterr().err
    assert (tmp_path / "out" / "flange_joint" / "flange_joint_observer.h").exists()


# --------------------------------------------------------------------------- process noise

#: Observer models that reduce: residualised fast modes (two-mass chain, the
#: flange joint, the damped massless gearbox's fast relaxation) and a left-out
#: rigid-body mode (a torque sensor alone on the ball-screw SEA).
REDUCED = {"two-mass": two_mass(ground=1.0e3), "flange": FLANGE,
           "damped-gear": damped_gear(B_g=0.02),
           "torque-only": measured_only(screw(), ["x_s"], ["theta_m"])}


def _full_default_noise(model, spec):
    """The full model's default process intensity: random walks on the estimated
    inputs, ``q B B'`` for each known input's noise."""
    n_x, n_e = model.A.shape[0], len(model.estimated)
    W = np.zeros((n_x, n_x))
    for k, name in enumerate(model.estimated):
        W[n_x - n_e + k, n_x - n_e + k] = spec.random_walk[name]
    for j, name in enumerate(model.inputs):
        W += spec.input_noise.get(name, 0.0) * np.outer(model.B[:, j], model.B[:, j])
    return W


@pytest.mark.parametrize("m_1, m_2, k_s, c_s", CHAINS + [OVERDAMPED])
def test_projection_is_the_reductions_own_map(m_1, m_2, k_s, c_s):
    """``x_r = Pi x_full`` along the fast subspace: a left inverse of the basis,
    and an exact aggregation of the slow dynamics (``Pi A = A_r Pi``, ``Pi B = B_r``)."""
    top, model = _load(two_mass(m_1, m_2, k_s, c_s, ground=1.0e3))
    ss = observer_state_space(model, top.observer)
    full = full_state_space(model)
    Pi = ss.left_inverse()
    np.testing.assert_allclose(Pi @ ss.basis, np.eye(ss.n_states), atol=1e-9)
    scale = np.abs(Pi).max() * np.abs(full.A).max()
    np.testing.assert_allclose(Pi @ full.A, ss.A @ Pi, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(Pi @ full.B, ss.B, rtol=0,
                               atol=1e-9 * np.abs(Pi).max() * np.abs(full.B).max())


@pytest.mark.parametrize("name", list(REDUCED))
def test_full_size_process_noise_is_carried_as_the_inputs_are(name):
    """``[observer.noise] process`` written for the full model's states: the full
    model's own default intensity gives the reduced model's default filter."""
    top = loads(REDUCED[name])
    model = numeric_model(derive(top))
    default = design(top, model)
    assert len(default.kalman.states) < len(model.states)
    W = _full_default_noise(model, top.observer)
    spec = dataclasses.replace(top.observer, process=tuple(tuple(r) for r in W))
    given = design(dataclasses.replace(top, observer=spec), model)
    scale = np.abs(default.kalman.W).max()
    np.testing.assert_allclose(given.kalman.W, default.kalman.W, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(given.kalman.M, default.kalman.M, rtol=1e-6,
                               atol=1e-9 * np.abs(default.kalman.M).max())


def test_process_noise_of_the_wrong_size_is_refused():
    """Neither the reduced nor the full model's size: one line, naming the states."""
    top = loads(two_mass())
    spec = dataclasses.replace(top.observer, process=((1.0, 0.0), (0.0, 1.0)))
    with pytest.raises(DesignError) as err:
        design(dataclasses.replace(top, observer=spec), numeric_model(derive(top)))
    assert err.value.key == "observer.noise.process" and "3x3 (the states x_1, x_1_dot, F_e)" \
        in str(err.value)
