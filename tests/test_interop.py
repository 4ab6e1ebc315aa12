"""The context JSON as an interop user reads it: numbers, and gains that others recompute.

Everything is recomputed from the exported matrices alone, with python-control's
``dlqe``, scipy's DARE and ``expm``, as a MATLAB or Python user would.
"""

import json
import numbers

import control
import numpy as np
import pytest
import scipy.linalg as la
from scipy.integrate import quad_vec

from rfsea_gen.actuator import Actuator
from rfsea_gen.interop import FORMAT
from rfsea_gen.lagrange import derive
from rfsea_gen.topology import loads

from harness import GENERATED, SHIPPED
from topologies import ONE_MASS, ROTARY, TWO_INPUTS

WRITTEN = {"onemass": ONE_MASS, "twoinputs": TWO_INPUTS, "rotary_joint": ROTARY}


def _written(name):
    top = loads(WRITTEN[name])
    return Actuator(top, derive(top))


@pytest.fixture(params=[f"shipped:{n}" for n in SHIPPED] + [f"written:{n}" for n in WRITTEN])
def exported(request, shipped_actuator):
    """``(actuator, document)``: a shipped topology's committed JSON (the golden file,
    as a user finds it), or the freshly rendered JSON of a topology written here."""
    kind, name = request.param.split(":")
    if kind == "shipped":
        act = shipped_actuator(name)
        text = (GENERATED / name / f"{name}_context.json").read_text()
    else:
        act = _written(name)
        text = act.render()[f"{name}/{name}_context.json"]
    return act, json.loads(text)


def _arrays(doc, section, *names):
    return [np.array(doc[section][n], dtype=float) for n in names]


def _leaves(value, where=""):
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, f"{where}.{k}")
    elif isinstance(value, list):
        for k, v in enumerate(value):
            yield from _leaves(v, f"{where}[{k}]")
    else:
        yield where, value


NOT_NUMBERS = {"fixed", "format", "generator", "notes", "states", "state_units", "inputs", "estimated",
               "outputs", "unit", "units", "name", "description", "source", "source_sha256",
               "load", "command", "force"}


def test_numbers_are_json_numbers(exported):
    act, doc = exported
    assert doc["format"] == FORMAT
    assert doc["topology"]["name"] == act.name
    assert doc["topology"]["source_sha256"] == act.topology.source_sha256
    count = 0
    for where, value in _leaves({k: v for k, v in doc.items() if k != "context"}):
        if set(where.replace("[", ".").split(".")) & NOT_NUMBERS:
            continue
        if value is None:  # "control": null without a controller, "ekf" for a linear model
            assert (where == ".control" and act.controller is None) or (
                where == ".ekf" and act.observers.ekf is None), where
            continue
        assert isinstance(value, numbers.Real) and not isinstance(value, bool), where
        count += 1
    assert count > 50
    # the template context itself stays as it was: printed strings, under "context"
    assert doc["context"]["kf"]["Ad"][0][0] == act.context()["kf"]["Ad"][0][0]
    assert isinstance(doc["context"]["sample_time"], str)
    assert "interop" not in doc["context"]


def test_numbers_are_exact(exported):
    """Every number reads back as the design's double, bit for bit."""
    act, doc = exported
    m, kf, efo = act.model, act.observers.kalman, act.observers.efo
    A, B, C, D = _arrays(doc, "model", "A", "B", "C", "D")
    for got, want in [(A, m.A), (B, m.B), (C, m.C), (D, m.D)]:
        assert got.shape == want.shape and np.array_equal(got, want)
    for name, want in [("Ad", kf.Ad), ("Bd", kf.Bd), ("C", kf.C), ("W", kf.W), ("Qd", kf.Qd),
                       ("Rd", kf.R), ("P", kf.P), ("M", kf.M), ("L", kf.predictor_gain)]:
        got = np.array(doc["kalman"][name], dtype=float)
        assert got.shape == want.shape and np.array_equal(got, want), name
    assert doc["kalman"]["sample_time"] == kf.sample_time
    assert doc["model"]["states"] == list(m.states)
    assert doc["model"]["outputs"] == list(m.outputs)
    for name, want in [("Af", efo.Af), ("bf", efo.bf), ("G", efo.G), ("H", efo.H),
                       ("operator", efo.operator)]:
        assert np.array_equal(np.array(doc["efo"][name], dtype=float), want), name
    if act.controller is None:
        assert doc["control"] is None
    else:
        ctl = act.controller
        assert doc["control"]["gains"]["kp"] == ctl.gains.kp
        assert np.array_equal(np.array(doc["control"]["loop"]["A"]), ctl.loop.A)


def test_gains_recomputed_with_python_control_and_scipy(exported):
    _, doc = exported
    Ad, C, Qd, Rd, P, M, L, Z = _arrays(doc, "kalman", *"Ad C Qd Rd P M L Z".split())
    n = len(Ad)
    # python-control's dlqe returns the predictor gain and the a-priori covariance
    L_ctl, P_ctl, _ = control.dlqe(Ad, np.eye(n), C, Qd, Rd)
    np.testing.assert_allclose(L_ctl, L, rtol=1e-6, atol=1e-9 * np.abs(L).max())
    np.testing.assert_allclose(P_ctl, P, rtol=1e-6, atol=1e-9 * np.abs(P).max())
    # scipy's DARE, independently
    P_dare = la.solve_discrete_are(Ad.T, C.T, Qd, Rd)
    np.testing.assert_allclose(P_dare, P, rtol=1e-8, atol=1e-12 * np.abs(P).max())
    # the filtered gain from P, the predictor gain from it, the a-posteriori covariance
    S = C @ P @ C.T + Rd
    np.testing.assert_allclose(M, P @ C.T @ np.linalg.inv(S), rtol=1e-10,
                               atol=1e-13 * np.abs(M).max())
    np.testing.assert_allclose(L, Ad @ M, rtol=1e-12, atol=1e-14 * np.abs(L).max())
    np.testing.assert_allclose(Z, (np.eye(n) - M @ C) @ P, rtol=1e-12,
                               atol=1e-14 * np.abs(Z).max())
    # the filter it describes is stable: x[k+1|k] = (Ad - L C) x[k|k-1] + ...
    radius = np.max(np.abs(np.linalg.eigvals(Ad - L @ C)))
    assert radius == pytest.approx(doc["kalman"]["spectral_radius"], rel=1e-9)
    assert radius < 1


def test_discretisation_recomputed_from_the_continuous_model(exported):
    _, doc = exported
    A, B = _arrays(doc, "model", "A", "B")
    Ad, Bd, W, Qd, Rd = _arrays(doc, "kalman", "Ad", "Bd", "W", "Qd", "Rd")
    T = doc["kalman"]["sample_time"]
    n, m = B.shape
    # zero-order hold
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = la.expm(block * T)
    np.testing.assert_allclose(Ad, E[:n, :n], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Bd, E[:n, n:], rtol=1e-10, atol=1e-15 * np.abs(Bd).max(initial=1))
    # Van Loan: Qd = int_0^T expm(A t) W expm(A' t) dt, from its block exponential ...
    vl = la.expm(np.block([[-A, W], [np.zeros((n, n)), A.T]]) * T)
    Qd_vl = vl[n:, n:].T @ vl[:n, n:]
    scale = np.abs(Qd).max()
    np.testing.assert_allclose(Qd, (Qd_vl + Qd_vl.T) / 2, rtol=1e-9, atol=1e-12 * scale)
    # ... and by quadrature of the integral itself
    Qd_int, _ = quad_vec(lambda t: la.expm(A * t) @ W @ la.expm(A.T * t), 0.0, T,
                         epsabs=1e-14 * scale, epsrel=1e-11)
    np.testing.assert_allclose(Qd, Qd_int, rtol=1e-7, atol=1e-10 * scale)
    # Rd is the discrete covariance already: the quantisers' q^2/12 per sample
    steps = [float(s) for s in (o["step"] for o in doc["context"]["outputs"])]
    np.testing.assert_allclose(Rd, np.diag(np.square(steps) / 12), rtol=1e-15)


def test_committed_json_is_the_rendered_document(shipped_actuator):
    act = shipped_actuator("rfsea")
    text = act.render()["rfsea/rfsea_context.json"]
    assert json.loads(text) == json.loads((GENERATED / "rfsea/rfsea_context.json").read_text())
    doc = json.loads(text)
    assert doc["kalman"]["notes"] and doc["efo"]["notes"]
    assert any("kalmd" in note and "Rd*Ts" in note for note in doc["kalman"]["notes"])
