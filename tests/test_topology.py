"""Topology files: what is accepted, and a located one-line error for the rest."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from rfsea_gen.cli import main
from rfsea_gen.errors import TopologyError
from rfsea_gen.lagrange import derive, zero_root_multiplicity
from rfsea_gen.topology import LAPLACE, identifier_problem, load, loads

from harness import DERIVE, PAPER, SHIPPED
from topologies import ONE_MASS, ROTARY, screw, small

RFSEA = (DERIVE / "rfsea.toml").read_text()


def _replace(old, new, text=RFSEA):
    assert old in text, old
    return text.replace(old, new, 1)


def _error(text):
    with pytest.raises(TopologyError) as info:
        derive(loads(text, "bad.toml"))
    return info.value


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_files_load(name):
    """Every shipped file loads under its own name, with an estimated input and
    a model on its own coordinates."""
    top = load(DERIVE / f"{name}.toml")
    assert top.name == name
    coordinates = {c.name for c in top.coordinates}
    assert {str(u.acts_on) for u in top.inputs} <= coordinates
    assert [u.name for u in top.inputs if u.estimated]
    assert set(top.independent) | set(top.measured) <= coordinates


def test_the_paper_topologies_are_shipped():
    """The paper's tests run on PAPER: a rename in derive/ must not empty them."""
    assert set(PAPER) <= set(SHIPPED)


@pytest.mark.parametrize("name", PAPER)
def test_paper_files_have_the_papers_coordinates(name):
    top = load(DERIVE / f"{name}.toml")
    assert {c.name for c in top.coordinates} == {"theta_m", "x_s", "x_l"}
    assert [u.name for u in top.inputs] == ["tau_m", "F_ext"]
    assert [u.name for u in top.inputs if u.estimated] == ["F_ext"]


def test_parameters_carry_value_unit_and_description():
    top = load(DERIVE / "rfsea.toml")
    values = {p.name: p.value for p in top.parameters}
    assert values == {"J_m": 0.64e-5, "B_m": 0.6e-4, "M_l": 22.0, "B_l": 200.0, "M_s": 10.0,
                      "B_s": 100.0, "K_s": 141350.0, "N_m": 7854.0}
    assert all(p.description for p in top.parameters)


BAD = [
    # (what, mutation, expected key, expected words)
    ("toml syntax", ("[model]", "[model"), "toml", "syntax error"),
    ("undeclared symbol", ("1/2*K_s*x_s^2", "1/2*K_x*x_s^2"), "energy.potential", "unknown name 'K_x'"),
    ("sympy name trap", ("1/2*K_s*x_s^2", "1/2*K_s*x_s^2 + E"), "energy.potential", "unknown name 'E'"),
    ("xor trap becomes power", ("1/2*K_s*x_s^2", "1/2*K_s*x_s^3"), "energy.potential", "dimension"),
    ("missing value", ('M_l = { value = 22.0,    unit = "kg",', 'M_l = { unit = "kg",'),
     "parameters.M_l.value", "missing"),
    ("nan value", ("value = 22.0,", "value = nan,"), "parameters.M_l.value", "finite"),
    ("inf value", ("value = 22.0,", "value = inf,"), "parameters.M_l.value", "finite"),
    ("string value", ("value = 22.0,", 'value = "22",'), "parameters.M_l.value", "number"),
    ("negative mass", ("value = 22.0,", "value = -22.0,"), "parameters.M_l.value", "positive"),
    ("zero stiffness", ("value = 141350.0,", "value = 0.0,"), "parameters.K_s.value", "positive"),
    ("nonlinear constraint", ('screw = "x_s - x_l + theta_m/N_m"', 'screw = "x_s - x_l^2*N_m + theta_m/N_m"'),
     "constraints", "nonlinearly"),
    ("constraint without dependent", ('screw = "x_s - x_l + theta_m/N_m"', 'screw = "x_s + theta_m/N_m"'),
     "constraints", "singular"),
    ("inconsistent constraint units", ('screw = "x_s - x_l + theta_m/N_m"', 'screw = "x_s - x_l + theta_m"'),
     "constraints.screw", "inconsistent units"),
    ("singular mass matrix", ("1/2*M_l*diff(x_l)^2 + 1/2*M_s*diff(x_s)^2 + 1/2*J_m*diff(theta_m)^2",
                              "1/2*M_l*diff(x_l)^2"), "energy.kinetic", "singular"),
    ("kinetic energy units", ("1/2*M_l*diff(x_l)^2 +", "1/2*M_l*x_l^2 +"), "energy.kinetic", "dimension"),
    ("estimated input acts on nothing", ('acts_on = "x_l", estimated', 'acts_on = "0*x_l", estimated'),
     "inputs.F_ext.acts_on", "coordinate"),
    ("work has wrong units", ('acts_on = "x_l", estimated', 'acts_on = "theta_m", estimated'),
     "inputs.F_ext.acts_on", "dimension"),
    ("code injection", ("1/2*K_s*x_s^2", "__import__('os').system('touch /tmp/pwned')"),
     "energy.potential", ""),
    ("attribute access", ("1/2*K_s*x_s^2", "K_s.__class__"), "energy.potential", ""),
    ("unknown key", ("[model]", "[model]\nindependant = []"), "model.independant", "unknown key"),
    ("unknown section", ("[model]", "[modle]\n[model]"), "modle", "unknown key"),
    ("reserved name", ("theta_m = { unit", "int = { unit = \"rad\" }\ntheta_m = { unit"),
     "coordinates.int", "reserved"),
    ("bad identifier", ("theta_m = { unit", "\"x; system(1)\" = { unit = \"rad\" }\ntheta_m = { unit"),
     "coordinates.x; system(1)", "identifier"),
    ("duplicate name", ("theta_m = { unit", "K_s = { unit = \"rad\" }\ntheta_m = { unit"),
     "coordinates.K_s", "already declared"),
    ("undeclared independent", ('independent = ["theta_m", "x_s"]', 'independent = ["theta_m", "x_q"]'),
     "model.independent", "not a declared"),
    ("wrong count of independent", ('independent = ["theta_m", "x_s"]', 'independent = ["theta_m"]'),
     "model.independent", "independent"),
    ("origin not an equilibrium", ("1/2*K_s*x_s^2", "1/2*K_s*x_s^2 + K_s*x_s/N_m"), "energy.potential",
     "equilibrium"),
]


@pytest.mark.parametrize("what, mutation, key, words", BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_located(what, mutation, key, words):
    err = _error(_replace(*mutation))
    assert err.path == "bad.toml"
    assert err.key == key, str(err)
    assert words in err.message, str(err)
    assert "\n" not in str(err)


@pytest.mark.parametrize("what, mutation, key, words", BAD[:6], ids=[b[0] for b in BAD[:6]])
def test_cli_reports_bad_input_with_status_2(tmp_path, capsys, what, mutation, key, words):
    path = tmp_path / "bad.toml"
    path.write_text(_replace(*mutation))
    assert main(["ss", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    line = captured.err.strip()
    assert line.startswith(f"rfsea-gen: error: {path}: {key}:")
    assert "\n" not in line and "Traceback" not in line


@pytest.mark.slow
def test_injection_runs_nothing(tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "evil.toml"
    path.write_text(_replace("1/2*K_s*x_s^2", f"__import__('os').system('touch {marker}')"))
    proc = subprocess.run([sys.executable, "-m", "rfsea_gen.cli", "ss", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert not marker.exists()


def test_missing_file_is_an_error(tmp_path, capsys):
    assert main(["ss", str(tmp_path / "nope.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_sympy_namespace_names_are_plain_symbols_when_declared():
    text = _replace('B_s = { value = 100.0,', 'Q = { value = 1.0, unit = "1" }\nB_s = { value = 100.0,')
    text = _replace("1/2*K_s*x_s^2", "1/2*K_s*Q*x_s^2", text)
    top = loads(text)
    q = next(p.symbol for p in top.parameters if p.name == "Q")
    assert isinstance(q, sp.Symbol) and top.potential.has(q)


@pytest.mark.parametrize("name, ok", [
    ("theta_m", True), ("x1", True), ("for", False), ("static", False), ("lambda", False),
    ("_x", False), ("x_dot", False), ("lambda_screw", False), ("1x", False), ("x-y", False),
    ("s", False), ("a" * 40, False), ("x\n", False), ("x'", False), ("x/*", False),
])
def test_identifiers(name, ok):
    assert (identifier_problem(name) is None) is ok


def test_overridden_values_are_validated():
    top = load(DERIVE / "rfsea.toml")
    values = {s.name: v for s, v in top.with_values({"M_l": 30.0}).values.items()}
    assert values["M_l"] == 30.0 and values["M_s"] == 10.0
    with pytest.raises(TopologyError, match="parameters.M_l.value: must be positive"):
        top.with_values({"M_l": -1.0})
    with pytest.raises(TopologyError, match="parameters.M_q: no such parameter"):
        top.with_values({"M_q": 1.0})


@pytest.mark.parametrize("old, new, key", [
    ("1/2*M_s*diff(x_s)^2", "1/2*M_s*diff(x_s)^2 + M_s*x_s*diff(x_s,2)", "energy.kinetic"),
    ('"1/2*K_s*x_s^2"', '"1/2*K_s*x_s^2 + 1/2*M_s*diff(x_s)^2"', "energy.potential"),
    ("1/2*B_s*diff(x_s)^2", "1/2*B_s*diff(x_s)^2 + B_s*x_s*diff(x_s,2)", "energy.dissipation"),
])
def test_energies_depend_only_on_coordinates_and_velocities(old, new, key):
    err = _error(_replace(old, new))
    assert err.key == key and "cannot depend on" in err.message


@pytest.mark.parametrize("old, new, key", [
    ("sample_time = 1e-3", "sample_time = 1e-300", "observer.sample_time"),
    ("cutoff_hz = 25.0", "cutoff_hz = 1e-300", "observer.q_filter.cutoff_hz"),
    ("range = 0.01\nbits = 13", "range = 1e300\nbits = 1", "observer.sensors.x_s"),
])
def test_extreme_observer_settings_are_refused(old, new, key):
    err = _error(_replace(old, new))
    assert err.key == key, str(err)


@pytest.mark.parametrize("kind, extra, printed, bad", [
    ("denominator", 'matrix = "A"\nrows = [3]\n', "J_m*theta_m", "theta_m"),
    ("entry", 'matrix = "B"\nrow = 3\ncol = 1\n', "theta_m*K_s/J_m", "theta_m"),
    ("entry", 'matrix = "B"\nrow = 3\ncol = 1\n', "tau_m*K_s", "tau_m"),
    ("equation", "", "tau_m = s*J_m", "s"),
])
def test_reference_symbols_must_suit_the_kind(kind, extra, printed, bad):
    """A matrix entry is a function of the parameters; only transfer functions have s."""
    text = (DERIVE / "rfsea.toml").read_text() + (
        f'\n[references.bad]\nkind = "{kind}"\n{extra}printed = "{printed}"\n')
    with pytest.raises(TopologyError, match=rf"references\.bad\.printed: uses {bad}: "):
        loads(text)


def test_transfer_reference_may_not_hold_coordinates():
    text = (DERIVE / "rfsea.toml").read_text() + (
        '\n[references.bad]\nkind = "transfer"\n[references.bad.printed]\n'
        '"x_s/tau_m" = "theta_m/s"\n')
    with pytest.raises(TopologyError, match="uses theta_m: a transfer reference may hold "
                                            "only parameters and s"):
        loads(text)


def test_overrides_rewrite_the_source_text():
    """Text, sha256 and values of an overridden topology agree, so what is generated
    or written back from it is the model that was used."""
    import hashlib

    top = load(DERIVE / "rfsea.toml").with_values({"M_l": 30.5, "K_s": 1.23456789e5})
    again = loads(top.source_text)
    assert {p.name: p.value for p in again.parameters} == {p.name: p.value
                                                          for p in top.parameters}
    assert top.source_sha256 == hashlib.sha256(top.source_text.encode()).hexdigest()
    assert "K_s = { value = 123456.789," in top.source_text


# -- units other than SI: converted at load, everything downstream SI

SCALED_PARAMETERS = [
    # (parameter, as in rfsea.toml, in another unit)
    ("M_l", 'value = 22.0,    unit = "kg"', 'value = 22000.0, unit = "g"'),
    ("K_s", 'value = 141350.0, unit = "N/m"', 'value = 141.35, unit = "kN/m"'),
    ("B_l", 'value = 200.0,   unit = "N*s/m"', 'value = 0.2, unit = "N*s/mm"'),
    ("J_m", 'value = 0.64e-5, unit = "kg*m^2"', 'value = 6400.0, unit = "g*mm^2"'),
    ("N_m", 'value = 7854.0,  unit = "rad/m"', 'value = 7.854, unit = "rad/mm"'),
]


@pytest.mark.parametrize("name, si, scaled", SCALED_PARAMETERS,
                         ids=[p[0] for p in SCALED_PARAMETERS])
def test_a_parameter_in_another_unit_gives_the_si_derivation(name, si, scaled):
    reference, top = load(DERIVE / "rfsea.toml"), loads(_replace(si, scaled))
    assert top.values == reference.values   # the very doubles: 22000 g is 22 kg
    derived, expected = derive(top), derive(reference)
    assert (derived.A, derived.B, derived.denominator) == (expected.A, expected.B,
                                                           expected.denominator)
    parameter = next(p for p in top.parameters if p.name == name)
    assert parameter.unit_text == reference.unit_text(name)
    assert (parameter.given_value, parameter.given_unit) == (
        float(scaled.split(",")[0].split("=")[1]), scaled.split('"')[1])
    assert [c.name for c in top.conversions] == [f"parameters.{name}"]


@pytest.mark.parametrize("unit, value, si, si_unit", [
    ("mm", 5.0, 0.005, "m"), ("deg", 30.0, math.pi / 6, "rad"), ("kN/m", 2.0, 2000.0, "N/m"),
    ("rpm", 60.0, 2 * math.pi, "rad/s"), ("g", 22000.0, 22.0, "kg"), ("min", 2.0, 120.0, "s"),
])
def test_scaled_parameters_are_converted_to_si(unit, value, si, si_unit):
    # a parameter no expression uses is still read, converted and listed
    top = loads(_replace("[coordinates]", f'w_0 = {{ value = {value}, unit = "{unit}" }}\n\n'
                                          "[coordinates]"))
    parameter = next(p for p in top.parameters if p.name == "w_0")
    assert parameter.value == pytest.approx(si, rel=1e-15)
    assert (parameter.unit_text, parameter.given_value, parameter.given_unit) == (
        si_unit, value, unit)
    assert parameter.in_given_unit(parameter.value) == pytest.approx(value, rel=1e-15)
    (conversion,) = top.conversions
    assert (conversion.name, conversion.given_unit, conversion.si_unit) == (
        "parameters.w_0", unit, si_unit)
    assert conversion.si_value == parameter.value


WRONG_DIMENSION = [
    # (what, mutation, key, words)
    ("a mass in N", ('M_l = { value = 22.0,    unit = "kg"', 'M_l = { value = 22.0, unit = "N"'),
     "energy.kinetic", "dimension"),
    ("a mass in kN", ('M_l = { value = 22.0,    unit = "kg"', 'M_l = { value = 0.02, unit = "kN"'),
     "energy.kinetic", "dimension"),
    ("an angle in mm", ('theta_m = { unit = "rad"', 'theta_m = { unit = "mm"'),
     "inputs.tau_m.acts_on", "dimension"),
    ("a force in mN*m", ('F_ext = { unit = "N"', 'F_ext = { unit = "mN*m"'),
     "inputs.F_ext.acts_on", "dimension"),
    ("a sensor in deg on metres", ("range = 0.01\nbits = 13", 'unit = "deg"\nrange = 0.01\nbits = 13'),
     "observer.sensors.x_s.unit", "dimension 1, but x_s is in m"),
    ("an offset unit", ('M_l = { value = 22.0,    unit = "kg"', 'M_l = { value = 22.0, unit = "degC"'),
     "parameters.M_l.unit", "offset"),
    ("a constant as a unit", ('M_l = { value = 22.0,    unit = "kg"', 'M_l = { value = 22.0, unit = "c"'),
     "parameters.M_l.unit", "not accepted"),
]


@pytest.mark.parametrize("what, mutation, key, words", WRONG_DIMENSION,
                         ids=[w[0] for w in WRONG_DIMENSION])
def test_a_unit_wrong_for_its_role_is_one_line_and_status_2(tmp_path, capsys, what, mutation,
                                                             key, words):
    path = tmp_path / "bad.toml"
    path.write_text(_replace(*mutation))
    assert main(["ss", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    line = captured.err.strip()
    assert line.startswith(f"rfsea-gen: error: {path}: {key}:"), line
    assert words in line
    assert "\n" not in line and "Traceback" not in line


def _ss_json(tmp_path, capsys, text):
    path = tmp_path / "t.toml"
    path.write_text(text)
    assert main(["ss", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_ss_json_lists_the_conversions(tmp_path, capsys):
    si = _ss_json(tmp_path, capsys, screw())
    scaled = _ss_json(tmp_path, capsys, screw("scaled"))
    assert si["conversions"] == []
    assert (scaled["A"], scaled["B"], scaled["parameters"]) == (si["A"], si["B"],
                                                                si["parameters"])
    listed = {c["name"]: c for c in scaled["conversions"]}
    assert listed["parameters.M_l"] == {"name": "parameters.M_l", "given_value": 22000.0,
                                        "given_unit": "g", "si_value": 22.0, "si_unit": "kg",
                                        "factor": 0.001}
    assert listed["coordinates.x_s"] == {"name": "coordinates.x_s", "given_value": None,
                                         "given_unit": "mm", "si_value": None, "si_unit": "m",
                                         "factor": 0.001}
    assert listed["observer.noise.random_walk.F_ext"]["si_unit"] == "N^2/s"
    assert {"parameters.K_s", "coordinates.theta_m", "inputs.tau_m",
            "observer.sensors.theta_m.range", "observer.sensors.x_s.limit"} <= set(listed)


def test_a_file_in_mm_and_deg_gives_the_si_observers():
    (m_si, d_si), (m_scaled, d_scaled) = small(screw()), small(screw("scaled"))
    assert m_scaled.states == m_si.states and m_scaled.units == m_si.units
    assert d_scaled.spec == d_si.spec   # steps, limits and noise, in SI
    for design, names in (("kalman", ("Ad", "Bd", "C", "Qd", "R", "P", "M")),
                          ("efo", ("operator", "Af", "bf", "G", "H", "dc_gain"))):
        for name in names:
            expected = getattr(getattr(d_si, design), name)
            np.testing.assert_allclose(getattr(getattr(d_scaled, design), name), expected,
                                       rtol=1e-12, atol=1e-12 * np.abs(expected).max(),
                                       err_msg=f"{design}.{name}")


def test_overrides_are_si_and_written_in_the_files_unit():
    top = loads(screw("scaled")).with_values({"M_l": 30.0, "K_s": 1.5e5})
    assert {p.name: p.value for p in top.parameters if p.name in ("M_l", "K_s")} == {
        "M_l": 30.0, "K_s": 1.5e5}
    assert 'M_l = { value = 30000.0, unit = "g"' in top.source_text
    assert 'K_s = { value = 150.0, unit = "kN/m"' in top.source_text
    assert top.in_file_units({"B_l": 200.0, "B_s": 20.0}) == {"B_l": 0.2, "B_s": 20.0}


@pytest.mark.parametrize("key, written, field, si", [
    ("observer.fixed.estimate", "estimate = 0.5", "fixed_estimate", 500.0),    # kN
    ("observer.fixed.inputs.tau_m", "inputs = { tau_m = 400.0 }", "fixed_inputs",
     {"tau_m": 0.4}),                                                           # mN*m
])
def test_fixed_point_full_scales_are_converted(key, written, field, si):
    top = loads(screw("scaled") + f"[observer.fixed]\n{written}\n")
    assert getattr(top.observer, field) == si
    assert key in {c.name for c in top.conversions}


@pytest.mark.parametrize("text, rigid", [(ROTARY, 1), (ONE_MASS, 0)], ids=["rotary", "grounded"])
def test_tf_prints_the_rigid_body_pole_as_exactly_zero(tmp_path, capsys, text, rigid):
    path = tmp_path / "t.toml"
    path.write_text(text)
    assert zero_root_multiplicity(derive(loads(text)).denominator) == rigid
    assert main(["tf", str(path)]) == 0
    poles = capsys.readouterr().out.split("numeric poles (rad/s):\n")[1].splitlines()
    assert poles.count("  0   (exact: s divides Delta(s))") == rigid
    assert not any("e-1" in p for p in poles), poles   # no 1e-14 passes for a pole
    assert main(["tf", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["poles"].count([0.0, 0.0]) == rigid
    assert (out["denominator"]["coefficients"][-1] == 0.0) == bool(rigid)


@pytest.mark.parametrize("polynomial, count", [
    ("s**3 + 2*s**2", 2), ("s + 1", 0), ("K_s*s - K_s*s + 1", 0), ("0", 0),
    ("(K_s - K_t)*s**2 + s", 1),
])
def test_zero_root_multiplicity(polynomial, count):
    assert zero_root_multiplicity(sp.sympify(polynomial, locals={"s": LAPLACE})) == count


def test_a_sensor_step_is_converted():
    text = screw("scaled").replace("range = 10.0\nbits = 13", "step = 0.001", 1)   # mm
    assert loads(text).observer.sensor_steps == {"theta_m": 2 * math.pi / 20000, "x_s": 1e-6}


def test_a_covariance_is_converted_entry_by_entry():
    text = screw("scaled").replace(
        "[observer.noise.random_walk]", "[observer.noise]\n"
        "measurement = [[9.0, 0.5], [0.5, 0.25]]   # deg^2, deg*mm, mm^2\n\n"
        "[observer.noise.random_walk]", 1)
    degree, mm = math.pi / 180, 1e-3
    np.testing.assert_allclose(loads(text).observer.measurement,
                               [[9.0 * degree**2, 0.5 * degree * mm], [0.5 * degree * mm, 0.25 * mm**2]],
                               rtol=1e-15)
