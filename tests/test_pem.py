"""Prediction-error identification from time-domain logs (rfsea_gen.pem).

Every log is made here: the plant integrated exactly over each sample
(zero-order hold on a torque chirp), white torque noise the log does not
record, encoders quantised to the topology's steps; the fit starts from
values off by 20-50 %.
"""

import dataclasses
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import chirp

from rfsea_gen.cli import main
from rfsea_gen.errors import DataError, DesignError
from rfsea_gen.lagrange import derive
from rfsea_gen.logs import parse_log
from rfsea_gen.model import numeric_model
from rfsea_gen.pem import Predictor, identify_log, lti_response
from rfsea_gen.plant import simulate_log
from rfsea_gen.topology import load, loads

from harness import DERIVE
from topologies import PRODUCT, ROTARY

MASSES = ("J_m", "M_l", "M_s", "J_l")
#: the start: each free parameter off by this factor, in the file's order
FACTORS = (1.3, 0.6, 1.4, 0.7, 0.75, 1.5)


def chirp_log(model, spec, seconds=20.0, amplitude=0.05, seed=7, f1=50.0, extra=None,
              noise=True):
    """A torque chirp (1 to ``f1`` Hz, logarithmic) on ``model`` at the file's sample time."""
    T = spec.sample_time
    t = np.arange(int(round(seconds / T))) * T
    inputs = {model.inputs[0]: amplitude * chirp(t, 1.0, t[-1], f1, method="logarithmic")}
    inputs.update(extra(t) if extra else {})
    return simulate_log(model, t, inputs, spec.sensor_steps,
                        spec.input_noise if noise else None, seed=seed)


def csv_text(log, drop=()):
    """The log as the CSV text a bench would write."""
    names = [n for n in log.columns if n not in drop]
    rows = np.column_stack([log.t] + [log.columns[n] for n in names])
    return "t," + ",".join(names) + "\n" + "".join(
        ",".join(f"{v:.17g}" for v in row) + "\n" for row in rows)


def perturbed(top, factors=FACTORS):
    free = [p for p in top.parameters if not p.fixed]
    return top.with_values({p.name: p.value * f for p, f in zip(free, factors)})


def assert_recovered(result, truth):
    for name, value in result.parameters.items():
        tolerance = 0.02 if name in MASSES else 0.05
        assert value == pytest.approx(truth[name], rel=tolerance), name
        assert abs(value - truth[name]) < 6 * result.stderr[name] + 1e-3 * truth[name], name


@pytest.fixture(scope="module")
def twomass_log(shipped_actuator):
    act = shipped_actuator("rfsea_twomass")
    return parse_log(csv_text(chirp_log(act.model, act.topology.observer)), "chirp.csv")


@pytest.fixture(scope="module")
def twomass_start(shipped_actuator):
    return derive(perturbed(shipped_actuator("rfsea_twomass").topology))


def _truth(act):
    return {p.name: p.value for p in act.topology.parameters}


# --------------------------------------------------------------------------- the recursion


def test_lti_response_is_the_recursion():
    rng = np.random.default_rng(3)
    F = rng.standard_normal((4, 4))
    F *= 0.98 / np.max(np.abs(np.linalg.eigvals(F)))
    G, H, J = rng.standard_normal((4, 3)), rng.standard_normal((2, 4)), rng.standard_normal((2, 3))
    for n in (1, 5, 64, 200):
        w, x0 = rng.standard_normal((n, 3)), rng.standard_normal(4)
        z, O = lti_response(F, G, H, J, w, free=True)
        x, expected = x0.copy(), []
        for k in range(n):
            expected.append(H @ x + J @ w[k])
            x = F @ x + G @ w[k]
        np.testing.assert_allclose(z + O @ x0, expected, atol=1e-12)
        np.testing.assert_allclose(lti_response(F, G, H, J, w), z)


def test_simulated_log_is_the_integrated_plant(shipped_actuator):
    """The test logs' exact discretisation against solve_ivp with the torque held."""
    act = shipped_actuator("rfsea")
    spec = act.topology.observer
    log = chirp_log(act.model, spec, seconds=0.2, noise=False)
    A, B, C = act.model.plant_state_space()
    b = B[:, act.model.all_inputs.index("tau_m")]
    rows = [act.model.coordinates.index(n) for n in act.model.outputs]
    x, T = np.zeros(len(A)), spec.sample_time
    for k, torque in enumerate(log.columns["tau_m"]):
        for j, name in enumerate(act.model.outputs):
            assert abs(log.columns[name][k] - C[rows[j]] @ x) <= spec.sensor_steps[name] / 2 * 1.001
        x = solve_ivp(lambda t, x: A @ x + b * torque, (0, T), x, rtol=1e-11,
                      atol=1e-16).y[:, -1]


# --------------------------------------------------------------------------- recovery


def test_recovers_twomass_from_a_chirp(twomass_log, twomass_start, shipped_actuator):
    truth = _truth(shipped_actuator("rfsea_twomass"))
    calls = []
    result = identify_log(twomass_start, twomass_log, progress=lambda *a: calls.append(a))
    assert set(result.parameters) == {"J_m", "B_m", "M_l", "B_l"}
    assert_recovered(result, truth)
    assert 0.8 < result.residual < 1.2  # whitened innovations: the file's noise fits
    assert [c[0] for c in calls] == list(range(1, result.nfev + 1))


def test_a_constant_external_force_does_not_bias(shipped_actuator):
    """An unlogged constant force (a hand, gravity) is fitted with the initial state."""
    act = shipped_actuator("rfsea_twomass")
    log = chirp_log(act.model, act.topology.observer, seconds=10.0, seed=3,
                    extra=lambda t: {"F_ext": 8.0 + 0 * t})
    del log.columns["F_ext"]
    result = identify_log(derive(perturbed(act.topology)), log)
    assert_recovered(result, _truth(act))


def test_a_logged_load_cell_is_a_known_input(shipped_actuator):
    """A load-cell column named after the estimated input drives the model."""
    act = shipped_actuator("rfsea_twomass")
    rng = np.random.default_rng(5)
    steps = np.repeat(rng.choice([-20.0, 20.0], 100), 100)   # a PRBS of 0.1 s steps
    log = chirp_log(act.model, act.topology.observer, seconds=10.0, seed=4,
                    extra=lambda t: {"F_ext": steps[:t.size]})
    predictor = Predictor(derive(act.topology), log)
    assert predictor.logged == ("F_ext",) and predictor.constant == ()
    result = identify_log(derive(perturbed(act.topology)), log)
    assert_recovered(result, _truth(act))
    # without the column the force is unexplained and the fit is worse
    del log.columns["F_ext"]
    values = np.array([p.value for p in act.topology.parameters])
    assert Predictor(derive(act.topology), log).rms(values) > 3 * result.residual


@pytest.mark.parametrize("name", ["rfsea", "fsea"])
def test_recovers_the_shipped_models(shipped_actuator, name):
    """Six parameters of the unlumped RFSEA, five of the FSEA, from a 20 s chirp: the
    issue's FRF route missed B_s and B_m by 20-60 %."""
    act = shipped_actuator(name)
    log = chirp_log(act.model, act.topology.observer, seed=11)
    result = identify_log(derive(perturbed(act.topology)), log)
    assert len(result.parameters) == (6 if name == "rfsea" else 5)
    assert_recovered(result, _truth(act))


def test_rotary_joint_in_newton_metres_per_radian():
    text = ROTARY + "\n[observer.noise.input]\ntau_m = 1.0e-9\n"
    top = loads(text, "rotary.toml")
    model = numeric_model(derive(top))
    log = chirp_log(model, top.observer, seconds=10.0, amplitude=0.02, f1=40.0)
    start = derive(perturbed(top, (0.7, 1.3, 1.2, 0.8, 1.0)))
    result = identify_log(start, log, fit=["J_m", "B_m", "J_l", "B_l"])
    assert_recovered(result, {p.name: p.value for p in top.parameters})


# --------------------------------------------------------------------------- refusals


def test_constant_torque_is_refused(shipped_actuator, twomass_start):
    act = shipped_actuator("rfsea_twomass")
    log = chirp_log(act.model, act.topology.observer, seconds=5.0, amplitude=0.0,
                    extra=lambda t: {"tau_m": 0.05 + 0 * t})
    with pytest.raises(DataError, match="column tau_m: is constant: the log carries no "
                                        "excitation"):
        identify_log(twomass_start, log)


def test_singular_jacobian_is_refused():
    """m and r enter only as m*r: the fit says the data do not determine them."""
    text = PRODUCT + """
[observer]
sensors.z = { range = 0.01, bits = 16 }
noise.input.f = 1.0e-6
"""
    top = loads(text, "product.toml")
    log = chirp_log(numeric_model(derive(top)), top.observer, seconds=5.0, amplitude=5.0)
    with pytest.raises(DataError, match="the Jacobian is singular: the data do not determine"):
        identify_log(derive(top.with_values({"m": 2.4})), log)


def test_bad_logs_are_refused(twomass_log, twomass_start):
    text = csv_text(twomass_log)
    lines = text.splitlines(True)
    gap = lines[:50] + [lines[50].replace(lines[50].split(",")[2], "")] + lines[51:]
    with pytest.raises(DataError, match=r"column theta_m: sample 50 .* is missing"):
        Predictor(twomass_start, parse_log("".join(gap), "gap.csv"))
    uneven = lines[:1] + lines[1:500] + lines[501:]   # one sample dropped
    with pytest.raises(DataError, match="not evenly spaced"):
        Predictor(twomass_start, parse_log("".join(uneven), "uneven.csv"))
    with pytest.raises(DataError, match="no column x_s"):
        Predictor(twomass_start, parse_log(csv_text(twomass_log, drop=("x_s",)), "n.csv"))


def test_no_input_noise_is_refused():
    """Without torque noise the plant's filter is a simulation: refused, with the key."""
    top = loads(ROTARY, "rotary.toml")
    log = chirp_log(numeric_model(derive(top)), top.observer, seconds=1.0, noise=False)
    with pytest.raises(DesignError, match=r"observer.noise.input: .* \(tau_m\)"):
        Predictor(derive(top), log)


def test_no_observer_section_is_refused(twomass_log):
    top = load(DERIVE / "rfsea_twomass.toml")
    bare = dataclasses.replace(top, observer=None)
    with pytest.raises(DesignError, match="observer: missing section"):
        Predictor(derive(bare), twomass_log)


# --------------------------------------------------------------------------- CLI


@pytest.fixture
def start_toml(tmp_path, shipped_actuator):
    top = shipped_actuator("rfsea_twomass").topology
    text = (DERIVE / "rfsea_twomass.toml").read_text()
    for p, f in zip([p for p in top.parameters if not p.fixed], FACTORS):
        old = f"{p.name} = {{ value = "
        line = next(l for l in text.splitlines() if l.startswith(old))
        value = line[len(old):].split(",")[0]
        text = text.replace(line, line.replace(f"value = {value},",
                                               f"value = {float(value) * f!r},"))
    path = tmp_path / "start.toml"
    path.write_text(text)
    return path


@pytest.fixture
def log_csv(tmp_path, twomass_log):
    path = tmp_path / "chirp.csv"
    path.write_text(csv_text(twomass_log))
    return path


def test_cli_json_write_and_plot(tmp_path, capsys, start_toml, log_csv, shipped_actuator):
    out, plot = tmp_path / "fitted.toml", tmp_path / "fit.png"
    assert main(["identify", str(start_toml), "--log", str(log_csv), "--json",
                 "--write", str(out), "--plot", str(plot)]) == 0
    result = json.loads(capsys.readouterr().out)
    truth = _truth(shipped_actuator("rfsea_twomass"))
    assert set(result["parameters"]) == {"J_m", "B_m", "M_l", "B_l"}
    for name, entry in result["parameters"].items():
        assert {"value", "stderr"} <= set(entry)
        assert entry["value"] == pytest.approx(truth[name], rel=0.05)
    assert 0.8 < result["residual"] < 1.2 and result["converged"] is True
    written = {p.name: p.value for p in load(out).parameters}
    for name, entry in result["parameters"].items():
        assert written[name] == pytest.approx(entry["value"], rel=1e-6)
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:4] == b"\x89PNG"


def test_cli_text_output(capsys, start_toml, log_csv):
    assert main(["identify", str(start_toml), "--log", str(log_csv), "--fit", "M_l",
                 "B_l"]) == 0
    out = capsys.readouterr().out
    assert "prediction-error fit" in out and "M_l" in out and "J_m " not in out


def test_cli_constant_torque_exits_2(tmp_path, capsys, shipped_actuator):
    act = shipped_actuator("rfsea_twomass")
    log = chirp_log(act.model, act.topology.observer, seconds=2.0, amplitude=0.0,
                    extra=lambda t: {"tau_m": 0.05 + 0 * t})
    path, out = tmp_path / "constant.csv", tmp_path / "out.toml"
    path.write_text(csv_text(log))
    assert main(["identify", str(DERIVE / "rfsea_twomass.toml"), "--log", str(path),
                 "--write", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and captured.out == ""
    assert captured.err.startswith(f"rfsea-gen: error: {path}: column tau_m: is constant")
    assert not out.exists()


def test_cli_needs_exactly_one_source(capsys, log_csv):
    for extra in ([], ["--log", str(log_csv), "--frf", str(log_csv)]):
        with pytest.raises(SystemExit) as stop:
            main(["identify", str(DERIVE / "rfsea_twomass.toml"), *extra])
        assert stop.value.code == 2
        assert "--frf" in capsys.readouterr().err


# --------------------------------------------------------------------------- reduced filters

FRESH_DIR = DERIVE.parent / "tests" / "data" / "topologies"


@pytest.mark.parametrize("name, fewer", [("torque_sensor", "an unobservable rigid body"),
                                         ("flange_bar", "a residualised flange mode")])
def test_a_reduced_filter_is_fitted_on_its_own_states(name, fewer):
    """The plant's filter has fewer states than the plant (``fewer``): the initial
    state and the constant force are solved on the filter's states, the
    innovations are white at the truth and a fit recovers the motor's J_m, B_m."""
    import rfsea_gen
    act = rfsea_gen.load(FRESH_DIR / f"{name}.toml")
    log = chirp_log(act.model, act.topology.observer, seconds=10.0, seed=3)
    log.columns.pop(act.model.estimated[0], None)       # not logged: a constant
    predictor = Predictor(act.derivation, log)
    truth = np.array([p.value for p in act.topology.parameters])
    kf = predictor._filter(act.model, None)[0]
    assert kf.Ad.shape[0] < act.model.n_plant_states, fewer
    assert predictor.rms(truth) == pytest.approx(1.0, abs=0.1)
    start = derive(act.topology.with_values({"J_m": 1.2 * _value(act, "J_m"),
                                             "B_m": 0.8 * _value(act, "B_m")}))
    result = identify_log(start, log, fit=["J_m", "B_m"])
    for p in ("J_m", "B_m"):
        assert result.parameters[p] == pytest.approx(_value(act, p), rel=0.01), p
        assert abs(result.parameters[p] - _value(act, p)) < 6 * result.stderr[p], p


def _value(act, name):
    return next(p.value for p in act.topology.parameters if p.name == name)
