"""Observers designed on the reduced model of a joint whose flange sits on a stiff bar.

The flange's 2.3 kHz mode is residualised at 1 kHz. The Kalman filter carries
a known input that the reduction feeds through to the outputs as a held-input
state (here a torque acting on the flange itself, which the flange angle then
reads quasi-statically: ``y = C x + D u``); the EFO's inverse holds the flange
quasi-static too, so motor and flange encoders suffice for it. Each is checked
against the full model, integrated exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen import observers
from rfsea_gen.simulate import CASES, simulate

from harness import integrated_run, kalman_estimate
from topologies import FLANGE

#: the flange joint with its torque on the flange (a direct drive on the flange)
ON_FLANGE = FLANGE.replace('acts_on = "theta_m", description = "motor torque"',
                           'acts_on = "theta_f", description = "torque on the flange"')
#: the flange joint sensed by a torque sensor on its series spring alone
TORQUE_ONLY = (FLANGE.replace('measured = ["theta_m", "theta_f"]', 'measured = ["tau_s"]')
               .replace("[observer.sensors.theta_m]\nrange = 6.283185307179586\ncounts = 4096\n\n"
                        "[observer.sensors.theta_f]\nrange = 6.283185307179586\nbits = 16\n",
                        "[observer.sensors.tau_s]\nstep = 0.003\n")
               .replace("[model]", '[outputs]\ntau_s = { value = "K_t*(theta_m/N - theta_f)", '
                        'unit = "N*m", description = "spring torque sensor" }\n\n[model]'))
FORCE, FORCE_HZ = 5.0, 1.0        # N*m on the link
TORQUE, TORQUE_HZ = 20.0, 30.0    # N*m on the flange: its quasi-static deflection is ~10 steps
DURATION, SETTLE = 1.5, 0.5


@pytest.fixture(scope="module")
def joints(tmp_path_factory):
    directory = tmp_path_factory.mktemp("feedthrough")
    out = {}
    for name, text in (("motor", FLANGE), ("flange", ON_FLANGE), ("torque", TORQUE_ONLY)):
        path = directory / f"{name}.toml"
        path.write_text(text)
        out[name] = rfsea_gen.load(path)
    return out


def _force(t):
    return FORCE * np.sin(2 * np.pi * FORCE_HZ * np.asarray(t))


def _rms(designs, plant) -> float:
    t, _, measured, torque = integrated_run(
        designs, plant, DURATION, lambda t: TORQUE * np.sin(2 * np.pi * TORQUE_HZ * t), _force)
    estimate = kalman_estimate(designs.kalman, torque[:, None], measured)
    keep = t >= SETTLE
    return float(np.sqrt(np.mean((estimate[keep] - _force(t[keep])) ** 2)))


def test_a_torque_on_the_residualised_inertia_is_held_as_a_state(joints):
    kf = joints["flange"].observers.kalman
    assert kf.states[-2:] == ("tau_m_held", "tau_ext")
    held = kf.states.index("tau_m_held")
    # h[k+1] = u[k]: nothing else feeds it, it feeds nothing but the outputs
    np.testing.assert_array_equal(kf.Ad[held], 0.0)
    np.testing.assert_array_equal(kf.Ad[:, held], 0.0)
    assert kf.Bd[held, 0] == 1.0
    # the flange angle reads the torque through the torsion bar, about 1/K_b
    assert 0.5 / 2.0e4 < kf.C[1, held] < 2.0 / 2.0e4
    assert any("tau_m_held" in note for note in kf.notes)


def test_a_negligible_feedthrough_is_left_out_with_a_note(joints):
    kf = joints["motor"].observers.kalman
    assert "tau_m_held" not in kf.states
    assert any("leaves out the feedthrough of tau_m" in note for note in kf.notes)


def test_the_held_state_removes_the_feedthrough_error_on_the_full_plant(joints, monkeypatch):
    act = joints["flange"]
    with_held = _rms(act.observers, act.model)
    monkeypatch.setattr(observers, "FEEDTHROUGH_FRACTION", np.inf)
    without = _rms(observers.design(act.topology, act.model), act.model)
    assert with_held < 0.05 * FORCE
    assert with_held < 0.5 * without


def test_the_efo_holds_the_residualised_coordinate_quasi_static(joints):
    """Motor and flange encoders do not determine the link angle, but with the
    flange quasi-static (its 2.3 kHz mode residualised, as the Kalman filter
    holds it) they determine the inverse model: the spring torque
    ``K_t (theta_f - theta_m/N)`` is the static estimate, and the EFO tracks the
    torque on the full model."""
    d = joints["motor"].observers
    assert d.observers == ("kf", "efo")
    assert "EFO: designed with (theta_f) quasi-static, as the Kalman filter's reduction " \
           "holds it" in d.notes
    K_t, N = 300.0, 50.0
    np.testing.assert_allclose(d.static_row, [-K_t / N, K_t], rtol=1e-12)
    r = simulate(d, joints["motor"].model, CASES["paper-2"])
    assert r.rms.efo < 0.08 * CASES["paper-2"].force_amplitude, r.rms
    assert r.rms.kf < r.rms.efo < r.rms.static


def test_a_torque_sensor_behind_a_fast_mode_keeps_its_names_and_static_estimate(joints):
    """The flange residualised and the motor angle left out (a torque sensor
    alone): the velocities keep their names (no rounding makes them
    "relative"), the link angle is counted relative to the motor, and the
    static estimate (the sensed torque, with the flange quasi-static) exists
    although the EFO does not."""
    d = joints["torque"].observers
    assert d.kalman.states == ("theta_l_rel", "theta_m_dot", "theta_l_dot", "tau_ext")
    assert d.efo is None
    np.testing.assert_allclose(d.static_row, [-1.0], rtol=1e-9)
