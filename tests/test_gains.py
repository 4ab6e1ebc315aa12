"""The runtime form of the Kalman filter (``<name>_kfg_*`` with a ``<name>_kf_gains_t``)
and ``rfsea-gen gains``.

The gains are the literal step's design (the same matrices, rest map, limits
and bounds), the default gains step as the literal step does, to rounding,
faults included; the struct ``rfsea-gen gains`` prints for other parameters
or another sample time compiles against the header and gives the filter
rfsea_gen designs for the topology with those values written in the file.
Shipped topologies and topologies written for the test (no known input, two
known inputs) alike; headers are rendered into a temporary directory, not
read from generated/.
"""

from __future__ import annotations

import importlib.util
import json
import re

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen.cli import main
from rfsea_gen.context import kalman_rest, state_bounds
from rfsea_gen.errors import UsageError
from rfsea_gen.gains import (at_sample_time, c_initializer, check_symbol, gains_for,
                             json_text, kalman_gains, parse_sample_time)

from harness import (DERIVE, LANGUAGES, SHIPPED, WARNINGS, compiler, read_rows,
                     relative_error, run, synthetic_columns, write_rows)
from topologies import ONE_MASS, TWO_INPUTS

#: Topologies written for these tests: no known input, and two.
WRITTEN = {"onemass": ONE_MASS, "twoinputs": TWO_INPUTS}
#: A parameter of each topology that the --param tests change.
CHANGED = {"rfsea": "K_s", "fsea": "K_s", "rfsea_twomass": "K_s", "onemass": "K_1",
           "twoinputs": "K_s"}
NAMES = SHIPPED + sorted(WRITTEN)
DOUBLE_EXACT = 1e-9   # relative: the dense loops add in another order than the literal sums


def _topology_file(directory, name):
    """The topology file of ``name``: shipped, or written for the test into ``directory``."""
    if name in WRITTEN:
        path = directory / f"{name}.toml"
        path.write_text(WRITTEN[name])
        return path
    return DERIVE / f"{name}.toml"


@pytest.fixture(scope="module")
def topology(tmp_path_factory):
    """``get(name)``: ``(topology file, actuator)``, loaded once."""
    directory = tmp_path_factory.mktemp("gains_topologies")
    loaded = {}

    def get(name):
        if name not in loaded:
            path = _topology_file(directory, name)
            loaded[name] = (path, rfsea_gen.load(path))
        return loaded[name]
    return get


def _modified_text(path, name, factor, sample_time):
    """The topology file's text with the changed parameter scaled and the sample time set."""
    text = path.read_text()
    parameter = CHANGED[name]
    act = rfsea_gen.load(path)
    value = next(p.value for p in act.topology.parameters if p.name == parameter)
    text, count = re.subn(rf"^(\s*{parameter}\s*=\s*\{{\s*value\s*=\s*)[^,}}]+",
                          lambda m: f"{m[1]}{value * factor!r}", text, count=1, flags=re.M)
    assert count == 1, f"{parameter} not found as an inline table in {path}"
    text, count = re.subn(r"^sample_time\s*=.*$", f"sample_time = {sample_time!r}", text,
                          count=1, flags=re.M)
    assert count == 1, f"no observer.sample_time line in {path}"
    return text, value * factor


# --------------------------------------------------------------------------- the numbers


@pytest.mark.parametrize("name", NAMES)
def test_the_gains_are_the_literal_steps_design(name, topology):
    _, act = topology(name)
    designs = act.observers
    kf = designs.kalman
    gains = kalman_gains(designs, act.topology).members
    np.testing.assert_array_equal(gains["Ad"], kf.Ad)
    np.testing.assert_array_equal(gains["AM"], kf.Ad @ kf.M)
    np.testing.assert_array_equal(gains["C"], kf.C)
    np.testing.assert_array_equal(gains["M"], kf.M)
    steps = np.array([designs.spec.sensor_steps[y] for y in designs.model.outputs])
    np.testing.assert_array_equal(gains["rest"], kalman_rest(kf, steps))
    np.testing.assert_array_equal(gains["bound_square"], state_bounds(designs)[0] ** 2)
    assert ("Bd" in gains) == bool(designs.model.inputs)
    # and the context prints what the literal step prints
    ctx = act.context()
    printed = {m["name"]: m["values"] for m in ctx["kf_gains"]["members"]}
    for member in ("Ad", "C", "M", "AM"):
        assert [[v["double"] for v in row] for row in printed[member]] == ctx["kf"][member]
    assert printed["bound_square"] == ctx["kf"]["bound_square"]
    assert printed["limit"] == [y["limit"] for y in ctx["outputs"]]


@pytest.mark.parametrize("name", ["twoinputs", "onemass", "rfsea"])
def test_gains_for_other_values_are_the_design_of_that_file(name, topology, tmp_path):
    path, act = topology(name)
    text, value = _modified_text(path, name, 1.25, 5e-4)
    (tmp_path / path.name).write_text(text)
    expected = rfsea_gen.load(tmp_path / path.name).observers.kalman
    gains = gains_for(rfsea_gen.load(path, **{CHANGED[name]: value}), sample_time=5e-4)
    assert gains.sample_time == 5e-4 and gains.parameters[CHANGED[name]] == value
    for member, matrix in (("Ad", expected.Ad), ("M", expected.M), ("C", expected.C),
                           ("AM", expected.Ad @ expected.M)):
        np.testing.assert_allclose(gains.members[member], matrix, rtol=1e-12, atol=0)
    # and they differ from the file's design
    assert not np.allclose(gains.members["M"], act.observers.kalman.M, rtol=1e-6)


@pytest.mark.parametrize("name", ["rfsea", "onemass"])
def test_json_is_strict_and_holds_the_c_numbers(name, topology):
    _, act = topology(name)
    gains = gains_for(act)

    def refuse(constant):
        raise AssertionError(f"not strict JSON: {constant}")
    document = json.loads(json_text(gains), parse_constant=refuse)
    assert document["topology"] == name and document["sample_time"] == gains.sample_time
    assert list(document["gains"]) == list(gains.members)
    c_text = c_initializer(gains)
    for member, value in gains.members.items():
        np.testing.assert_array_equal(np.array(document["gains"][member]), value)
    # every number of the C initializer, in the struct's order, is the JSON's
    doubles = [float(d) for d in re.findall(r"_LIT\(([^,]+),", c_text)]
    flat = [v for m in document["gains"].values() for v in np.ravel(m)]
    assert doubles == flat


def test_the_c_initializer_declares_the_symbol(topology):
    _, act = topology("twoinputs")
    text = c_initializer(gains_for(act), "my_gains")
    assert "const twoinputs_kf_gains_t my_gains = {" in text
    assert "const twoinputs_kf_gains_t twoinputs_kf_gains = {" in c_initializer(gains_for(act))


@pytest.mark.parametrize("symbol", ["1abc", "a-b", "", "_reserved", "int", "class", "a b"])
def test_bad_symbols_are_refused(symbol):
    with pytest.raises(UsageError, match="--symbol"):
        check_symbol(symbol)


@pytest.mark.parametrize("text", ["abc", "0", "-1e-3", "nan", "inf", "1e-8", "20", ""])
def test_bad_sample_times_are_refused(text):
    with pytest.raises(UsageError, match="^--sample-time: "):
        parse_sample_time(text)


def test_a_sample_time_beyond_the_q_filters_nyquist_is_refused(topology):
    _, act = topology("onemass")   # cut-off 25 Hz
    with pytest.raises(UsageError, match="Nyquist"):
        at_sample_time(act.topology, 0.05)


# --------------------------------------------------------------------------- the command


def _gains_json(capsys, argv):
    assert main(["gains", *argv, "--format", "json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_gains_command_follows_param_and_sample_time(capsys, topology):
    path, act = topology("twoinputs")
    default = _gains_json(capsys, [str(path)])
    assert default["sample_time"] == act.observers.kalman.sample_time
    np.testing.assert_array_equal(default["gains"]["M"], act.observers.kalman.M)
    changed = _gains_json(capsys, [str(path), "--param", "K_s=120000", "--sample-time", "5e-4"])
    assert changed["sample_time"] == 5e-4 and changed["parameters"]["K_s"] == 120000.0
    expected = gains_for(rfsea_gen.load(path, K_s=120000.0), 5e-4).members
    for member, value in expected.items():
        np.testing.assert_array_equal(changed["gains"][member], value)


def test_gains_command_writes_out(capsys, topology, tmp_path):
    path, _ = topology("onemass")
    out = tmp_path / "gains.c"
    assert main(["gains", str(path), "--out", str(out), "--symbol", "g1"]) == 0
    assert "const onemass_kf_gains_t g1 = {" in out.read_text()
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize("argv, where", [
    (["--sample-time", "abc"], "--sample-time: abc:"),
    (["--sample-time", "0"], "--sample-time: 0:"),
    (["--sample-time", "20"], "--sample-time: 20:"),
    (["--sample-time", "0.05"], "--sample-time: 0.05:"),      # Nyquist below the Q filter
    (["--sample-time", "0.0195", "twoinputs"], "these gains do not fit its struct"),
    (["--param", "K_1=abc"], "--param: K_1=abc:"),
    (["--param", "K_q=1"], "parameters.K_q: no such parameter"),
    (["--format", "xml"], "--format: xml:"),
    (["--symbol", "9lives"], "--symbol: 9lives:"),
    (["--out", "{tmp}"], "{tmp}"),                              # a directory
])
def test_bad_arguments_give_one_line_and_exit_2(argv, where, capsys, topology, tmp_path):
    *argv, name = argv if argv[-1] in WRITTEN else [*argv, "onemass"]
    path, _ = topology(name)
    argv = [a.format(tmp=tmp_path) for a in argv]
    before = sorted(tmp_path.iterdir())
    assert main(["gains", str(path), *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and captured.err.startswith("rfsea-gen: error: ")
    assert where.format(tmp=tmp_path) in captured.err
    assert sorted(tmp_path.iterdir()) == before   # nothing half-written


# --------------------------------------------------------------------------- compiled

def _module(directory, name):
    spec = importlib.util.spec_from_file_location(f"gains_{name}_observer",
                                                  directory / f"{name}_observer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _program(name, inputs, measured, n_states):
    """``prog in out mode`` over rows [inputs..., measured..., corrupt]: per row, the
    literal and the runtime filter (with ``&GAINS``, from gains.inc), fused and in
    two calls; a finite ``corrupt`` is written into every filter's estimated state
    before the step. Mode ``init``: init_from at the first row's samples. Writes
    per row: the four estimates, their four status words, the fused filters'
    states (literal, then runtime)."""
    p = name
    width = len(inputs) + len(measured) + 1
    args = lambda names, offset=0: "".join(f", ({p}_real)row[{offset + i}]"  # noqa: E731
                                           for i in range(len(names)))
    u, y = args(inputs), args(measured, len(inputs))
    out = 8 + 2 * n_states
    return f"""#include <stdio.h>
#include <string.h>
#include "{name}_observer.h"
#include "gains.inc"

int main(int argc, char **argv)
{{
    FILE *in, *out;
    double row[{width}], res[{out}];
    {p}_kf_t lit, run, lit2, run2;
    int first = 1, i;
    if (argc != 4) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {p}_kf_init(&lit);
    {p}_kf_init(&lit2);
    {p}_kfg_init(&run);
    {p}_kfg_init(&run2);
    while (fread(row, sizeof row[0], {width}, in) == {width}) {{
        const double corrupt = row[{width - 1}];
        if (first && strcmp(argv[3], "init") == 0) {{
            {p}_kf_init_from(&lit{y});
            {p}_kf_init_from(&lit2{y});
            {p}_kfg_init_from(&run, &GAINS{y});
            {p}_kfg_init_from(&run2, &GAINS{y});
        }}
        first = 0;
        if (corrupt == corrupt) {{
            lit.x[{n_states - 1}] = lit2.x[{n_states - 1}] = ({p}_real)corrupt;
            run.x[{n_states - 1}] = run2.x[{n_states - 1}] = ({p}_real)corrupt;
        }}
        res[0] = (double){p}_kf_step(&lit{u}{y});
        res[1] = (double){p}_kfg_step(&run, &GAINS{u}{y});
        res[2] = (double){p}_kf_update(&lit2{y});
        {p}_kf_predict(&lit2{u});
        res[3] = (double){p}_kfg_update(&run2, &GAINS{y});
        {p}_kfg_predict(&run2, &GAINS{u});
        res[4] = (double)lit.status;
        res[5] = (double)run.status;
        res[6] = (double)lit2.status;
        res[7] = (double)run2.status;
        for (i = 0; i < {n_states}; ++i) {{
            res[8 + i] = (double)lit.x[i];
            res[8 + {n_states} + i] = (double)run.x[i];
        }}
        if (fwrite(res, sizeof res[0], {out}, out) != {out}) return 4;
    }}
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""


class Build:
    """One topology's header rendered into a directory, its module, and the program
    compiled for a gains.inc (default gains, or what ``rfsea-gen gains`` prints)."""

    def __init__(self, act, directory):
        act.write(directory)
        self.name, self.act = act.name, act
        self.dir = directory / act.name
        self.module = _module(self.dir, act.name)
        self.inputs, self.measured = list(self.module.INPUTS), list(self.module.MEASURED)
        self.n = len(self.module.STATES)

    def compile(self, gains_inc, tag, language="c", real="double"):
        (self.dir / "gains.inc").write_text(gains_inc)
        source = self.dir / f"{tag}.c"
        source.write_text(_program(self.name, self.inputs, self.measured, self.n))
        binary = self.dir / f"{tag}_{language.replace('+', 'x')}_{real}"
        defines = [] if real == "double" else [f"-D{self.name.upper()}_REAL={real}"]
        proc = run([compiler(language), *LANGUAGES[language], "-O2", *WARNINGS, *defines,
                    "-I", self.dir, source, "-o", binary])
        assert proc.stderr.strip() == "", proc.stderr
        return binary

    def default_inc(self):
        return f"#define GAINS {self.name}_kf_default_gains\n"

    def run(self, binary, columns, corrupt=None, mode="zero"):
        """The program's rows for ``columns`` (``corrupt``: per row, NaN for none)."""
        corrupt = np.full(len(columns), np.nan) if corrupt is None else corrupt
        rows = np.column_stack([columns, corrupt])
        src, out = write_rows(self.dir / "in.bin", rows), self.dir / "out.bin"
        run([binary, src, out, mode], timeout=60)
        return read_rows(out, 8 + 2 * self.n)


@pytest.fixture(scope="module")
def build(tmp_path_factory, topology):
    """``get(name)``: the :class:`Build` of a topology, made once."""
    built = {}

    def get(name):
        if name not in built:
            built[name] = Build(topology(name)[1], tmp_path_factory.mktemp(f"gains_{name}"))
        return built[name]
    return get


def _realistic(b, n=6000):
    return synthetic_columns(b.module, b.act.observers.spec.sensor_steps, n=n)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("mode", ["zero", "init"])
def test_default_gains_step_as_the_literal_step(name, mode, build):
    b = build(name)
    columns = _realistic(b)
    double = b.run(b.compile(b.default_inc(), "default"), columns, mode=mode)
    single = b.run(b.compile(b.default_inc(), "default", real="float"), columns, mode=mode)
    assert np.isfinite(double).all() and np.isfinite(single).all()
    assert not double[:, 4:8].any() and not single[:, 4:8].any(), "no fault on a clean run"
    literal, runtime, literal_split, runtime_split = double[:, :4].T
    assert relative_error(runtime, literal) <= DOUBLE_EXACT
    assert relative_error(runtime_split, literal_split) <= DOUBLE_EXACT
    assert relative_error(literal_split, literal) <= DOUBLE_EXACT
    # float: the runtime form within the literal float form's own rounding error
    # (a factor 2 for adding in another order), against the double filter
    scale = float(np.max(np.abs(literal)))
    literal_error = float(np.max(np.abs(single[:, 0] - literal)))
    for column in (1, 3):
        error = float(np.max(np.abs(single[:, column] - literal)))
        assert error <= 2 * literal_error + 1e-6 * scale, (column, error, literal_error)


@pytest.mark.slow
def test_the_default_command_output_is_the_default_gains(build):
    """``rfsea-gen gains`` without options prints the header's default gains, bit for bit."""
    b = build("rfsea")
    text = c_initializer(gains_for(b.act), "printed")
    source = b.dir / "same.c"
    source.write_text(f'#include <string.h>\n#include "{b.name}_observer.h"\n{text}\n'
                      f"int main(void)\n{{\n    return memcmp(&printed, &{b.name}_kf_default_gains,"
                      " sizeof printed) == 0 ? 0 : 1;\n}\n")
    for language in LANGUAGES:
        for real in ("double", "float"):
            binary = b.dir / f"same_{language.replace('+', 'x')}_{real}"
            defines = [] if real == "double" else [f"-D{b.name.upper()}_REAL={real}"]
            run([compiler(language), *LANGUAGES[language], "-O2", *WARNINGS, *defines,
                 "-I", b.dir, source, "-o", binary])
            run([binary])


def _reference_run(kf, columns, n_inputs):
    """The Kalman filter of a design, step by step in numpy (double): the estimates."""
    n = kf.Ad.shape[0]
    est = n - 1
    AM = kf.Ad @ kf.M
    x = np.zeros(n)
    out = np.empty(len(columns))
    for k, row in enumerate(columns):
        u, y = row[:n_inputs], row[n_inputs:]
        e = y - kf.C @ x
        out[k] = x[est] + kf.M[est] @ e
        x = kf.Ad @ x + AM @ e + kf.Bd @ u
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["twoinputs", "onemass", "rfsea", "fsea"])
def test_printed_gains_for_other_values_match_that_design(name, build, topology, tmp_path,
                                                          capsys):
    """``gains --param --sample-time``, compiled with the header, gives on random
    samples the filter rfsea_gen designs for the file with those values."""
    b = build(name)
    path, _ = topology(name)
    text, value = _modified_text(path, name, 1.2, 5e-4)
    (tmp_path / path.name).write_text(text)
    expected = rfsea_gen.load(tmp_path / path.name).observers
    inc = tmp_path / "gains.inc"
    assert main(["gains", str(path), "--param", f"{CHANGED[name]}={value!r}", "--sample-time",
                 "5e-4", "--symbol", "other_gains", "--out", str(inc)]) == 0
    capsys.readouterr()
    rng = np.random.default_rng(7)
    steps = np.array([expected.spec.sensor_steps[y] for y in b.measured])
    samples = rng.uniform(-1000, 1000, (4000, len(b.measured))) * steps
    columns = np.column_stack([rng.normal(0, 0.01, (4000, len(b.inputs))), samples])
    reference = _reference_run(expected.kalman, columns, len(b.inputs))
    gains_inc = inc.read_text() + "#define GAINS other_gains\n"
    for language in ("c", "c++"):
        out = b.run(b.compile(gains_inc, "other", language=language), columns)
        assert not out[:, 5].any() and not out[:, 7].any()
        assert relative_error(out[:, 1], reference) <= DOUBLE_EXACT
        assert relative_error(out[:, 3], reference) <= DOUBLE_EXACT
        # and it is not the file's design
        assert relative_error(out[:, 0], reference) > 1e-6
    single = b.run(b.compile(gains_inc, "other", real="float"), columns)
    assert np.isfinite(single).all()


def _flag(b, which):
    return getattr(b.module, f"STATUS_{which}")


def _faulty(b, columns, limit):
    """The run with a fault every 150 samples: a NaN sample, a sample beyond its limit,
    a NaN input (when there is an input), a corrupted state. Returns the columns,
    the corruption column and {row: expected flag}."""
    columns = columns.copy()
    corrupt = np.full(len(columns), np.nan)
    n_in = len(b.inputs)
    faults = {150: "MEASUREMENT", 300: "RANGE", 600: "STATE"}
    columns[150, n_in] = np.nan
    columns[300, n_in + len(b.measured) - 1] = 2 * limit[-1]
    if n_in:
        faults[450] = "INPUT"
        columns[450, 0] = np.nan
    corrupt[600] = 1e30
    return columns, corrupt, faults


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("real", ["double", "float"])
def test_runtime_faults_as_the_literal_form(name, real, build):
    b = build(name)
    columns = _realistic(b, n=1200)
    limit = gains_for(b.act).members["limit"]
    bad, corrupt, faults = _faulty(b, columns, limit)
    out = b.run(b.compile(b.default_inc(), "faults", real=real), bad, corrupt)
    clean = b.run(b.compile(b.default_inc(), "faults", real=real), columns)
    assert np.isfinite(out).all(), "outputs stay finite whatever the arguments"
    literal, runtime, literal_split, runtime_split = out[:, :4].T
    status = out[:, 4:8]
    # the same flags, at the same samples, in all four filters
    assert (status == status[:, :1]).all()
    expected, flags = np.zeros(len(columns)), 0
    for row in range(len(columns)):
        if row in faults:
            flags |= _flag(b, faults[row])
        expected[row] = flags
    np.testing.assert_array_equal(status[:, 1], expected)
    scale = float(np.max(np.abs(clean[:, 0])))
    # float: the two forms add in different orders, each rounding to float (the
    # literal form's float error is bounded at 0.5 % of the range, test_codegen)
    tolerance = DOUBLE_EXACT if real == "double" else 1e-3
    assert np.max(np.abs(runtime - literal)) <= tolerance * scale
    assert np.max(np.abs(runtime_split - literal_split)) <= tolerance * scale
    # states after a fault: the runtime form restarts where the literal one does
    lit_x, run_x = out[:, 8:8 + b.n], out[:, 8 + b.n:]
    np.testing.assert_allclose(run_x[600], lit_x[600], rtol=tolerance,
                               atol=tolerance * float(np.max(np.abs(lit_x[600]))))
    # a sample rejected: the estimate is the prediction, the literal form's
    assert runtime[150] == pytest.approx(literal[150], rel=tolerance, abs=tolerance * scale)
    # and back to the clean run's estimates some samples after the last fault
    assert np.max(np.abs(runtime[-100:] - clean[-100:, 1])) <= 1e-2 * scale + 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rfsea", "onemass"])
def test_runtime_init_from_refuses_bad_samples(name, build):
    b = build(name)
    columns = _realistic(b, n=50)
    for value, flag in ((np.nan, "MEASUREMENT"), (1e30, "RANGE")):
        bad = columns.copy()
        bad[0, len(b.inputs)] = value
        out = b.run(b.compile(b.default_inc(), "init"), bad, mode="init")
        # init_from refused the samples (zero state, the flag), then the step rejected them
        assert out[0, 4] == out[0, 5] == _flag(b, flag)
        np.testing.assert_array_equal(out[0, 8:8 + b.n], out[0, 8 + b.n:])
