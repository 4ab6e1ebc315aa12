"""Sensors on expressions: the ``[outputs]`` table, its rows, and a plant read through them."""

import json

import numpy as np
import pytest
import sympy as sp

from rfsea_gen.cli import main
from rfsea_gen.errors import DesignError, TopologyError
from rfsea_gen.lagrange import derive
from rfsea_gen.logs import log_for
from rfsea_gen.model import numeric_model
from rfsea_gen.plant import plant_io, simulate_log
from rfsea_gen.topology import loads

from harness import (LANGUAGES, WARNINGS, compiler, integrated_run, kalman_estimate, read_rows,
                     run, write_rows)
from topologies import (ROTARY, ROTARY_SENSED_STEP, ROTARY_TORQUE_OUTPUT, rotary_sensed,
                        small)

K_T, B_T, N = 300.0, 0.05, 50.0        # the rotary_sensed topology's spring and gear
FORCE, FORCE_HZ = 2.0, 1.0             # N*m on the link
TORQUE, TORQUE_HZ = 0.01, 8.0          # N*m from the motor
DURATION, SETTLE = 2.0, 0.5            # s

#: The spring torque with its damper: a sensor with a velocity term.
DAMPED_OUTPUT = ('tau_d = { value = "K_t*phi + B_t*diff(phi)", unit = "N*m", '
                 'description = "spring and damper torque" }')


def _force(t):
    return FORCE * np.sin(2 * np.pi * FORCE_HZ * np.asarray(t))


def _run(designs, plant):
    """The plant integrated exactly (zero-order-hold torque, cubic force) from rest,
    read and quantised as ``designs`` measure it, and the KF's estimate of the
    external torque: ``(t, states, measured, estimate)``."""
    t, states, measured, torque = integrated_run(
        designs, plant, DURATION, lambda t: TORQUE * np.sin(2 * np.pi * TORQUE_HZ * t), _force)
    return t, states, measured, kalman_estimate(designs.kalman, torque[:, None], measured)


def _rms_error(t, estimate):
    keep = t >= SETTLE
    return float(np.sqrt(np.mean((estimate[keep] - _force(t[keep])) ** 2)))


# --------------------------------------------------------------------------- accepted


def test_torque_sensor_row_is_the_scaled_deflection():
    d = derive(loads(rotary_sensed()))
    K_t, N_ = (next(p.symbol for p in d.topology.parameters if p.name == n) for n in ("K_t", "N"))
    assert d.outputs == ("theta_m", "tau_s")
    assert sp.simplify(d.C.row(1) - sp.Matrix([[K_t / N_, -K_t, 0, 0, 0]])) == sp.zeros(1, 5)
    assert d.D == sp.zeros(2, 1)
    assert d.linear
    m = numeric_model(d)
    np.testing.assert_allclose(m.signal_row("tau_s"), K_T * m.signal_row("phi"), rtol=1e-15)
    assert m.measured_coordinates_matrix is None   # the EFO needs plain coordinates
    assert m.units["tau_s"] == "N*m"


def test_torque_sensor_gives_the_deflection_encoders_estimate():
    """Measuring K_t*phi with a step K_t times the encoder's is the same information:
    the same KF estimate, which tracks the torque on the integrated plant."""
    runs = {}
    for second in ("phi", "tau_s"):
        model, designs = small(rotary_sensed(second))
        runs[second] = _run(designs, model)
    t, states, y_phi, est_phi = runs["phi"]
    _, _, y_tau, est_tau = runs["tau_s"]
    # the torque sensor read from the plant is K_t times its deflection coordinate
    model = small(rotary_sensed())[0]
    phi = states[:, :2] @ model.embedding[model.coordinates.index("phi")]
    sampled = plant_io(model, model).measure(states)
    scale = np.abs(K_T * phi).max()
    np.testing.assert_allclose(sampled[:, 1], K_T * phi, rtol=0, atol=1e-12 * scale)
    # the same counts (a sample on a half step may round the other way)
    assert np.abs(y_tau[:, 1] - K_T * y_phi[:, 1]).max() <= K_T * ROTARY_SENSED_STEP * 1.001
    assert np.abs(est_tau - est_phi).max() < 1e-4 * FORCE
    assert _rms_error(t, est_tau) < 0.05 * FORCE


def test_output_with_a_velocity_term():
    text = rotary_sensed("tau_d", outputs=DAMPED_OUTPUT,
                         sensor=f"step = {K_T * ROTARY_SENSED_STEP!r}")
    model, designs = small(text)
    # phi = theta_m/N - theta_l, so tau_d reads positions and velocities
    np.testing.assert_allclose(model.C[1], [K_T / N, -K_T, B_T / N, -B_T, 0.0], rtol=1e-14)
    t, states, measured, estimate = _run(designs, model)
    velocity = states[:, 2:4] @ [1 / N, -1.0]
    position = states[:, :2] @ [1 / N, -1.0]
    expected = K_T * position + B_T * velocity
    step = K_T * ROTARY_SENSED_STEP
    assert np.abs(measured[:, 1] - expected).max() <= 0.5 * step * (1 + 1e-9)
    assert _rms_error(t, estimate) < 0.05 * FORCE


def test_nonlinear_sensor_in_a_nonlinear_model_is_linearised_about_the_origin():
    text = (rotary_sensed(outputs=ROTARY_TORQUE_OUTPUT.replace(
                '"K_t*(theta_m/N - theta_l)"', '"K_t*sin(phi)"'))
            .replace('potential = "1/2*K_t*phi^2"', 'potential = "K_t*(1 - cos(phi))"'))
    d = derive(loads(text))
    assert not d.linear
    linear = numeric_model(derive(loads(rotary_sensed())))
    np.testing.assert_allclose(numeric_model(d).C, linear.C, rtol=1e-14)
    assert d.measured_expression("tau_s").has(sp.sin)


def test_output_in_scaled_units_is_si_inside():
    """A torque sensor declared in mN*m, its step too: the model and steps are SI."""
    si = loads(rotary_sensed())
    text = rotary_sensed(outputs=ROTARY_TORQUE_OUTPUT.replace('unit = "N*m"', 'unit = "mN*m"'),
                         sensor=f"step = {K_T * ROTARY_SENSED_STEP * 1e3!r}")
    scaled = loads(text)
    out = scaled.output("tau_s")
    assert (out.unit_text, out.given_unit) == ("N*m", "mN*m")
    assert scaled.observer.sensor_steps["tau_s"] == pytest.approx(
        si.observer.sensor_steps["tau_s"], rel=1e-12)
    assert "outputs.tau_s" in {c.name for c in scaled.conversions}
    np.testing.assert_array_equal(numeric_model(derive(scaled)).C,
                                  numeric_model(derive(si)).C)


def test_unmeasured_output_is_read_from_a_plant():
    """The observers measure tau_s; the plant declares it without measuring it."""
    observers = small(rotary_sensed())[1]
    plant_text = rotary_sensed("phi", outputs=ROTARY_TORQUE_OUTPUT)
    plant = numeric_model(derive(loads(plant_text)))
    assert "tau_s" not in plant.outputs
    np.testing.assert_array_equal(plant_io(plant, observers.model).C_y[1],
                                  plant.signal_row("tau_s"))


def test_plant_without_the_output_is_refused_naming_it():
    observers = small(rotary_sensed())[1]
    plant = numeric_model(derive(loads(ROTARY, "plant.toml")))
    with pytest.raises(DesignError, match="no output tau_s to measure") as err:
        plant_io(plant, observers.model)
    assert (err.value.path, err.value.key) == ("plant.toml", "outputs")
    assert "\n" not in str(err.value)


def test_ss_json_shows_the_output_rows(tmp_path, capsys):
    path = tmp_path / "sensed.toml"
    path.write_text(rotary_sensed())
    assert main(["ss", "--json", str(path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["outputs"] == ["theta_m", "tau_s"]
    np.testing.assert_allclose(doc["C"][1], [K_T / N, -K_T, 0, 0, 0], rtol=1e-15)
    assert doc["symbolic"]["C"][1][:2] == ["K_t/N", "-K_t"]
    [definition] = doc["output_definitions"]
    assert definition["name"] == "tau_s" and definition["unit"] == "N*m"
    assert definition["value"] == "K_t*(theta_m/N - theta_l)" and definition["measured"]
    np.testing.assert_allclose(definition["row"], [K_T / N, -K_T, 0, 0], rtol=1e-15)


def test_ss_text_prints_each_output(tmp_path, capsys):
    path = tmp_path / "sensed.toml"
    path.write_text(rotary_sensed())
    assert main(["ss", str(path)]) == 0
    out = capsys.readouterr().out
    assert "y = [theta_m, tau_s]" in out
    assert "tau_s = K_t*(theta_m/N - theta_l)   (N*m)" in out


def test_a_reference_may_print_an_output_by_name(tmp_path, capsys):
    path = tmp_path / "sensed.toml"
    path.write_text(rotary_sensed() + '\n[references.sensor]\nkind = "equation"\n'
                                      'printed = "tau_s = K_t*phi"\n')
    assert main(["check", str(path)]) == 0
    assert "AGREES" in capsys.readouterr().out


def test_logs_carry_outputs_by_name(tmp_path):
    """What a bench records: the output column, readable back in its declared unit."""
    import rfsea_gen

    model, designs = small(rotary_sensed())
    t = np.arange(200) * designs.kalman.sample_time
    torque = TORQUE * np.sin(2 * np.pi * TORQUE_HZ * t)
    log = simulate_log(model, t, {"tau_m": torque}, designs.spec.sensor_steps)
    assert set(log.columns) >= {"tau_m", "theta_m", "tau_s"}
    path = tmp_path / "run.csv"
    lines = ["t,tau_m,theta_m,tau_s", "s,N*m,rad,mN*m"]
    lines += [f"{a:.17g},{b:.17g},{c:.17g},{d * 1e3:.17g}" for a, b, c, d in
              zip(t, torque, log.columns["theta_m"], log.columns["tau_s"])]
    path.write_text("\n".join(lines) + "\n")
    top_path = tmp_path / "sensed.toml"
    top_path.write_text(rotary_sensed())
    read = log_for(rfsea_gen.load(top_path), path)
    np.testing.assert_allclose(read.columns["tau_s"], log.columns["tau_s"], rtol=1e-12)


_C_MAIN = """
#include <stdio.h>
#include "rotary_sensed_observer.h"
int main(int argc, char **argv) {
    FILE *in, *out;
    double row[3];
    rotary_sensed_kf_t kf;
    if (argc != 3) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    rotary_sensed_kf_init(&kf);
    while (fread(row, sizeof row[0], 3, in) == 3) {
        double estimate = (double)rotary_sensed_kf_step(&kf, row[0], row[1], row[2]);
        if (fwrite(&estimate, sizeof estimate, 1, out) != 1) return 4;
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}
"""


@pytest.mark.slow
def test_generated_code_reads_the_torque_sensor(tmp_path, capsys):
    """``generate`` on a torque-sensor topology: both observers exist (the sensor
    reads positions only), and the Python module and the C header (strict
    flags) give the design's KF estimate on the integrated plant."""
    import importlib.util

    path = tmp_path / "rotary_sensed.toml"
    path.write_text(rotary_sensed())
    assert main(["generate", str(path), "--out", str(tmp_path / "gen")]) == 0
    assert "no EFO" not in capsys.readouterr().err   # the sensor reads positions only
    folder = tmp_path / "gen" / "rotary_sensed"
    spec = importlib.util.spec_from_file_location("sensed_observer",
                                                  folder / "rotary_sensed_observer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.MEASURED == ("theta_m", "tau_s")
    assert module.OBSERVERS == ("kf", "efo")
    model, designs = small(rotary_sensed())
    t, _, measured, expected = _run(designs, model)
    torque = TORQUE * np.sin(2 * np.pi * TORQUE_HZ * t)
    kf = module.KalmanFilter()
    python = np.array([kf.step(u, *y) for u, y in zip(torque, measured)])
    assert np.abs(python - expected).max() < 1e-9 * FORCE
    source = tmp_path / "main.c"
    source.write_text(_C_MAIN)
    binary = tmp_path / "main"
    run([compiler("c"), *LANGUAGES["c"], "-O2", *WARNINGS, "-I", folder, source, "-o", binary])
    rows = write_rows(tmp_path / "in.bin", np.column_stack([torque, measured]))
    run([binary, rows, tmp_path / "out.bin"])
    c = read_rows(tmp_path / "out.bin", 1)[:, 0]
    assert np.abs(c - expected).max() < 1e-9 * FORCE


# --------------------------------------------------------------------------- refused

_VALUE = 'value = "K_t*(theta_m/N - theta_l)"'
_SENSOR = f"[observer.sensors.tau_s]\nstep = {K_T * ROTARY_SENSED_STEP!r}\n"

BAD = [
    # (what, old, new, key, words)
    ("unknown symbol", _VALUE, 'value = "K_x*phi"', "outputs.tau_s.value", "unknown name 'K_x'"),
    ("an input in it", _VALUE, 'value = "K_t*phi + tau_m"', "outputs.tau_s.value",
     "depends on the input tau_m"),
    ("an acceleration", _VALUE, 'value = "J_l*diff(theta_l, 2)"', "outputs.tau_s.value",
     "not accelerations"),
    ("no coordinate", _VALUE, 'value = "K_t"', "outputs.tau_s.value", "does not involve"),
    ("not a string", _VALUE, "value = 3.0", "outputs.tau_s.value", "expression string"),
    ("missing value", _VALUE + ", ", "", "outputs.tau_s.value", "missing"),
    ("nonlinear, model linear", _VALUE, 'value = "K_t*sin(phi)"', "outputs.tau_s.value",
     "but the model is linear"),
    ("not zero at the origin", _VALUE, 'value = "K_t*(phi + 1/N)"', "outputs.tau_s.value",
     "at the origin, not 0"),
    ("zero linearisation", _VALUE, 'value = "K_t*phi^2"', "outputs.tau_s.value",
     "zero linearisation"),
    ("wrong unit", 'unit = "N*m", description = "torque sensor', 'unit = "N", description = '
     '"torque sensor', "outputs.tau_s.unit", "dimension"),
    ("unknown unit", 'unit = "N*m", description = "torque sensor', 'unit = "Nm", description = '
     '"torque sensor', "outputs.tau_s.unit", "Nm"),
    ("unknown key", _VALUE, _VALUE + ", step = 1.0", "outputs.tau_s.step", "unknown key"),
    ("not a table", ROTARY_TORQUE_OUTPUT, 'tau_s = "K_t*phi"', "outputs.tau_s", "must be a table"),
    ("hostile description", "torque sensor on the spring", "torque */ sensor",
     "outputs.tau_s.description", "*/"),
    ("clash with a coordinate", "tau_s = { value", "phi = { value", "outputs.phi",
     "already declared as a coordinate"),
    ("clash with a parameter", "tau_s = { value", "K_t = { value", "outputs.K_t",
     "already declared as a parameter"),
    ("clash with an input", "tau_s = { value", "tau_m = { value", "outputs.tau_m",
     "already declared as an input"),
    ("clash in case", "tau_s = { value", "PHI = { value", "outputs.PHI", "only in case"),
    ("reserved name", "tau_s = { value", "int = { value", "outputs.int", "reserved"),
    ("generated name", "tau_s = { value", "rotary_sensed_real = { value",
     "outputs.rotary_sensed_real", "collides"),
    ("measured name unknown", 'measured = ["theta_m", "tau_s"]', 'measured = ["theta_m", "tau_q"]',
     "model.measured", "not a declared coordinate or output"),
    ("sensor missing", _SENSOR, "", "observer.sensors.tau_s", "missing"),
    ("sensor in another dimension", _SENSOR, _SENSOR + 'unit = "rad"\n',
     "observer.sensors.tau_s.unit", "dimension"),
    ("sensor of an unmeasured output", _SENSOR, _SENSOR + "[observer.sensors.tau_x]\nstep = 1.0\n"
     "[outputs.tau_x]\nvalue = \"K_t*phi\"\nunit = \"N*m\"\n",
     "observer.sensors.tau_x", "not a measured coordinate or output"),
]


def _bad(old, new):
    text = rotary_sensed()
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.mark.parametrize("what, old, new, key, words", BAD, ids=[b[0] for b in BAD])
def test_bad_output_is_a_located_error(what, old, new, key, words):
    with pytest.raises(TopologyError) as err:
        derive(loads(_bad(old, new), "bad.toml"))
    assert (err.value.path, err.value.key) == ("bad.toml", key), str(err.value)
    assert words in err.value.message, str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("what, old, new, key, words", BAD, ids=[b[0] for b in BAD])
def test_bad_output_exits_2_with_one_line(tmp_path, capsys, what, old, new, key, words):
    path = tmp_path / "bad.toml"
    path.write_text(_bad(old, new))
    assert main(["ss", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    line = captured.err.strip()
    assert line.startswith(f"rfsea-gen: error: {path}: {key}:"), line
    assert "\n" not in line and "Traceback" not in line


def test_the_casadi_reference_reads_an_output_through_its_expression():
    """``numeric.outputs``: the CasADi measurement function of a topology with an
    ``[outputs]`` torque sensor equals the model's ``C`` at random states."""
    from rfsea_gen.actuator import Actuator
    from rfsea_gen.numeric import outputs

    top = loads(rotary_sensed())
    d = derive(top)
    act = Actuator(top, d)
    h = outputs(d)
    values = [p.value for p in top.parameters]
    rng = np.random.default_rng(3)
    for x in rng.normal(size=(5, len(d.states))):
        np.testing.assert_allclose(np.array(h(x, values)).ravel(), act.model.C @ x,
                                   rtol=1e-12, atol=1e-12)
