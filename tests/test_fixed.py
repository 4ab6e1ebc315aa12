"""The integer-only Kalman filter (rfsea_gen.fixed, templates/observer_q.h.j2).

The design (formats, bounds, the no-overflow proof) and the Python bit-exact
reference run quickly; the compiled header (strict flags, sanitizers,
bit-exactness against the reference, the Cortex-M0 build) is slow.
"""

import re
from pathlib import Path

import numpy as np
import pytest

import rfsea_gen
from rfsea_gen import render
from rfsea_gen.context import context, kalman_rest
from rfsea_gen.errors import TopologyError
from rfsea_gen.fixed import (COEFF_BITS, STATE_BITS, STATUS, TARGET_COUNT_BITS,
                             FixedEFOReference, FixedKalman, check_bounds, check_efo_bounds,
                             counts, fixed_context, fixed_design, fixed_efo_design)
from rfsea_gen.simulate import CASES, run_observers, simulate
from rfsea_gen.topology import loads

from harness import (LANGUAGES, SHIPPED, WARNINGS, compiler, integer_efo_harness,
                     integer_harness, run, tool)
from topologies import ONE_MASS, ROTARY, TWO_INPUTS

#: fresh topologies whose step coefficients need coarser state formats (a fine
#: innovation moves the estimate by more than 2**15 of its LSBs per LSB)
FRESH = ["belt_linear", "cable_sea"]
DATA = Path(__file__).resolve().parent / "data" / "topologies"
TOPOLOGIES = SHIPPED + ["rotary_joint"] + FRESH
#: the accuracy against the double filter (and at rest) is asserted in the estimate's unit
#: on these (the paper's force scale); the fresh ones relative to the filter's error
ABSOLUTE = SHIPPED + ["rotary_joint"]
#: the compiled tests also take a topology without a known input and one with two
COMPILED = TOPOLOGIES + ["onemass", "twoinputs"]
TEMPLATE = "observer_q.h.j2"
INT32_MIN, INT32_MAX = -2**31, 2**31 - 1


@pytest.fixture(scope="module")
def actuator(shipped_actuator, tmp_path_factory):
    """``get(name)``: a shipped topology, or one of tests/topologies.py, loaded once."""
    texts = {"rotary_joint": ROTARY, "onemass": ONE_MASS, "twoinputs": TWO_INPUTS}
    folder = tmp_path_factory.mktemp("topologies")

    def get(name):
        if name in FRESH:
            return rfsea_gen.load(DATA / f"{name}.toml")
        if name not in texts:
            return shipped_actuator(name)
        path = folder / f"{name}.toml"
        path.write_text(texts[name])
        return rfsea_gen.load(path)
    cache = {}
    return lambda name: cache.setdefault(name, get(name))


def render_q(act):
    """The integer header's text, rendered as render.render() would (preamble first)."""
    ctx = {**context(act.observers, act.derivation),
           "q": fixed_context(act.observers, act.derivation)}
    name = ctx["name"]
    module = render._environment().get_template(TEMPLATE).make_module({"ctx": ctx})
    return render._preamble(TEMPLATE, f"{name}/{name}_observer_q.h", ctx, module) + str(module)


def paper2_counts(act, design):
    """The paper's Case 2: (columns [input counts..., measured counts...], the
    double KF's estimates on the same quantised samples)."""
    case = CASES["paper-2"]
    result = simulate(act.observers, act.model, case)
    torque = case.torque(result.t)
    inputs = np.column_stack([torque] * len(act.model.inputs))
    reference = run_observers(act.observers, torque, result.measurements).kf
    columns = np.column_stack([counts(inputs, design.u_lsb),
                               counts(result.measurements, design.y_lsb)])
    return columns, reference


# --------------------------------------------------------------------------- design


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_design_is_proved_free_of_overflow(actuator, name):
    d = fixed_design(actuator(name).observers)
    assert check_bounds(d) == ""
    assert all(0 < v <= 2**STATE_BITS for v in d.x_max)
    assert all(0 < v < 2**31 for v in (*d.u_max, *d.y_max, *d.e_max))
    # every LSB of a state or input is a power of two: Q formats of the SI unit
    for lsb in (*d.x_lsb, *d.u_lsb):
        assert np.log2(lsb) == int(np.log2(lsb))


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_count_ranges_reach_the_target(actuator, name):
    act = actuator(name)
    d = fixed_design(act.observers)
    spec = act.observers.spec
    for y, limit in zip(act.model.outputs, d.y_max):
        sensor = spec.sensor_limits[y] / spec.sensor_steps[y]
        assert limit >= min(2**TARGET_COUNT_BITS, np.floor(sensor * (1 + 1e-12)))


def test_a_broken_bound_is_reported(actuator):
    from dataclasses import replace
    d = fixed_design(actuator("rfsea").observers)
    assert "32 bits" in check_bounds(replace(d, x_max=(2**31,) + d.x_max[1:]))
    row = d.fused[0]
    big = replace(row, terms=((row.terms[0][0], row.terms[0][1], 2**40, 0),))
    assert "bits" in check_bounds(replace(d, fused=(big,) + d.fused[1:]))
    # an int32 accumulator whose terms could reach 2**31
    narrow = replace(row, bound=2**30)
    assert "accumulator" in check_bounds(replace(d, fused=(narrow,) + d.fused[1:]))


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_step_rows_use_int32_where_proved_and_short_coefficients(actuator, name):
    """Every step coefficient is a 16-bit magnitude with its own shift, so every
    product is one 32-bit multiply; an accumulator is int32 exactly where its
    bound allows."""
    d = fixed_design(actuator(name).observers)
    for row in (*d.innovation, *d.fused, d.correct):
        assert all(0 < abs(c) < 2**COEFF_BITS and k >= 0 for *_, c, k in row.terms)
        assert row.wide == (row.bound >= 2**31)


# --------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("name", ABSOLUTE)
def test_reference_follows_the_double_kalman_filter(actuator, name):
    act = actuator(name)
    d = fixed_design(act.observers)
    columns, reference = paper2_counts(act, d)
    kf = FixedKalman(d)
    estimate = kf.run(columns) * d.est_lsb
    rms = float(np.sqrt(np.mean((estimate - reference) ** 2)))
    assert kf.status == 0, f"status {kf.status}"
    assert rms <= 0.05, f"{name}: RMS {rms:.4g} {act.model.units[act.model.estimated[0]]}"


@pytest.mark.parametrize("name", FRESH)
def test_coarsened_formats_follow_the_double_kalman_filter(actuator, name):
    """Where a step coefficient needed a coarser state LSB, the integer filter
    still follows the double one to well within the filter's own error."""
    act = actuator(name)
    d = fixed_design(act.observers)
    columns, reference = paper2_counts(act, d)
    kf = FixedKalman(d)
    rms = float(np.sqrt(np.mean((kf.run(columns) * d.est_lsb - reference) ** 2)))
    sigma = float(np.sqrt(act.observers.kalman.P[d.estimate_state, d.estimate_state]))
    assert kf.status == 0, f"status {kf.status}"
    assert rms <= 0.25 * sigma, f"{name}: RMS {rms:.4g}, the filter's own error {sigma:.4g}"


@pytest.mark.parametrize("name", FRESH)
def test_large_step_coefficients_coarsen_the_state(actuator, name):
    """A correction of more than 2**15 estimate LSBs per innovation LSB (which no
    16-bit step coefficient with a shift >= 1 holds) coarsens the estimate's LSB
    instead of dropping the header; the coefficients are then short."""
    from rfsea_gen.fixed import _power_of_two_lsb
    d = fixed_design(actuator(name).observers)
    assert d.est_lsb > _power_of_two_lsb(d.estimate_full_scale)
    for row in (*d.innovation, *d.fused, d.correct):
        assert all(0 < abs(c) < 2**COEFF_BITS and k >= 0 for *_, c, k in row.terms)


@pytest.mark.parametrize("name", ABSOLUTE)
def test_init_from_is_at_rest(actuator, name):
    """Started at rest at constant counts, with no input, the estimate stays at
    the double filter's rest (the float header's init_from), within the
    rounding of the rest and the small limit cycle of the rounded recursion."""
    act = actuator(name)
    d = fixed_design(act.observers)
    kf = FixedKalman(d)
    y = np.array([1234, -56, 789][:len(d.y_max)])
    rest = kalman_rest(act.observers.kalman, np.array(d.y_lsb)) @ (y * np.array(d.y_lsb))
    kf.init_from(*y)
    estimates = np.array([kf.step(*([0] * len(d.u_max)), *y) for _ in range(300)]) * d.est_lsb
    assert np.max(np.abs(estimates - rest[d.estimate_state])) <= 0.05
    assert kf.status == 0


@pytest.mark.parametrize("counts_in, flag", [((INT32_MAX, 0), "RANGE"), ((0, INT32_MIN), "RANGE")])
def test_out_of_range_counts_skip_the_correction(actuator, counts_in, flag):
    d = fixed_design(actuator("rfsea").observers)
    kf = FixedKalman(d)
    kf.step(0, 100, 10)
    prior = int(kf.x[d.estimate_state])
    out = kf.step(0, *counts_in)
    assert kf.status == STATUS[flag]
    assert out == prior   # a random walk's prediction is itself


def test_inputs_saturate_with_the_input_flag(actuator):
    d = fixed_design(actuator("rfsea").observers)
    kf = FixedKalman(d)
    kf.step(INT32_MAX, 0, 0)
    assert kf.status & STATUS["INPUT"]


# --------------------------------------------------------------------------- EFO


def paper2_efo_counts(act, design):
    """The paper's Case 2 for the EFO: (measured counts, the double EFO's estimates)."""
    case = CASES["paper-2"]
    result = simulate(act.observers, act.model, case)
    reference = run_observers(act.observers, case.torque(result.t), result.measurements).efo
    return counts(result.measurements, design.y_lsb), reference


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_efo_design_is_proved_free_of_overflow(actuator, name):
    d = fixed_efo_design(actuator(name).observers)
    assert check_efo_bounds(d) == ""
    assert all(0 < v <= 2**STATE_BITS for v in d.xi_max)
    assert all(0 < v < 2**31 for v in d.d_max)
    for row in (*d.filter, d.estimate):
        assert all(0 < abs(c) < 2**COEFF_BITS and k >= 0 for *_, c, k in row.terms)


def test_a_broken_efo_bound_is_reported(actuator):
    from dataclasses import replace
    d = fixed_efo_design(actuator("rfsea").observers)
    assert "32 bits" in check_efo_bounds(replace(d, d_max=(2**31,) + d.d_max[1:]))
    assert "STATE_BITS" in check_efo_bounds(replace(d, xi_max=(2**31 - 1,) + d.xi_max[1:]))


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_efo_reference_follows_the_double_efo(actuator, name):
    act = actuator(name)
    d = fixed_efo_design(act.observers)
    columns, reference = paper2_efo_counts(act, d)
    efo = FixedEFOReference(d)
    estimate = efo.run(columns) * d.est_lsb
    rms = float(np.sqrt(np.mean((estimate - reference) ** 2)))
    assert efo.status == 0, f"status {efo.status}"
    assert rms <= 0.05, f"{name}: RMS {rms:.4g} {act.model.units[act.model.estimated[0]]}"


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_efo_init_from_is_at_rest(actuator, name):
    """At rest at constant counts the estimate is the static one and stays there."""
    act = actuator(name)
    d = fixed_efo_design(act.observers)
    efo = FixedEFOReference(d)
    y = np.array([1234, -56, 789][:len(d.y_max)])
    static = act.observers.efo.static_row @ (y * np.array(d.y_lsb))
    efo.init_from(*y)
    estimates = np.array([efo.step(*y) for _ in range(50)]) * d.est_lsb
    assert np.max(np.abs(estimates - static)) <= 0.05
    assert efo.status == 0 and np.all(efo.xi[1::d.order] == 0)


def test_efo_out_of_range_counts_hold_the_filters(actuator):
    d = fixed_efo_design(actuator("rfsea").observers)
    efo = FixedEFOReference(d)
    last = efo.step(100, 10)
    xi = efo.xi.copy()
    assert efo.step(INT32_MAX, 0) == last and efo.status == STATUS["RANGE"]
    np.testing.assert_array_equal(efo.xi, xi)


# --------------------------------------------------------------------------- topology


FIXED = '\n[observer.fixed]\ninputs = { tau_m = 0.5 }\nestimate = 2000.0\n'


def test_fixed_table_sets_the_full_scales(actuator):
    act = actuator("rfsea")
    text = act.derivation.topology.source_text + FIXED
    spec = loads(text, "x.toml").observer
    assert spec.fixed_inputs == {"tau_m": 0.5} and spec.fixed_estimate == 2000.0
    from dataclasses import replace
    d = fixed_design(replace(act.observers, spec=spec))
    assert d.input_full_scale == (0.5,)
    assert d.est_max * d.est_lsb == pytest.approx(2000.0, rel=1e-6)
    assert d.est_lsb < fixed_design(act.observers).est_lsb
    assert check_bounds(d) == ""


@pytest.mark.parametrize("table, key", [
    ("inputs = { F_ext = 1.0 }", "observer.fixed.inputs.F_ext"),
    ("inputs = { tau_m = -1.0 }", "observer.fixed.inputs.tau_m"),
    ("estimate = 'big'", "observer.fixed.estimate"),
    ("estimate = 0.0", "observer.fixed.estimate"),
    ("range = 3", "observer.fixed.range"),
    ("inputs = 3", "observer.fixed.inputs"),
])
def test_fixed_table_errors_name_the_key(actuator, table, key):
    text = actuator("rfsea").derivation.topology.source_text + f"\n[observer.fixed]\n{table}\n"
    with pytest.raises(TopologyError) as err:
        loads(text, "x.toml")
    assert err.value.key == key


# --------------------------------------------------------------------------- context and text


def test_context_is_plain_and_sorted(actuator):
    q = fixed_context(actuator("rfsea").observers, actuator("rfsea").derivation)

    def check(value):
        if isinstance(value, dict):
            assert list(value) == sorted(value)
            for v in value.values():
                check(v)
        elif isinstance(value, list):
            for v in value:
                check(v)
        else:
            assert isinstance(value, (str, int, bool)), type(value)
    check(q)


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_header_code_has_no_floating_point(actuator, name):
    text = render_q(actuator(name))
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    code = "\n".join(line for line in code.splitlines() if "_LSB_" not in line
                     and "_EST_LSB" not in line)
    assert not re.search(r"\b(float|double)\b|\d\.\d|\de[-+]?\d", code)
    P = name.upper()
    assert f"#define {P}_Q_EST_LSB " in text and f"{name}_kfq_init_from(" in text
    assert f"{name}_efoq_init_from(" in text and f"int32_t {name}_efoq_step(" in text


# --------------------------------------------------------------------------- compiled (slow)


def _header_dir(tmp_path, act):
    name = act.derivation.topology.name
    (tmp_path / f"{name}_observer_q.h").write_text(render_q(act))
    return name


def _build(tmp_path, act, flags, language="c", stem="h"):
    name = _header_dir(tmp_path, act)
    d = fixed_design(act.observers)
    src = tmp_path / f"{stem}.c"
    src.write_text(integer_harness(name, act.model.inputs, act.model.outputs, d.n_states))
    binary = tmp_path / f"{stem}_{language.replace('+', 'x')}"
    run([compiler(language), *LANGUAGES[language], *flags, *WARNINGS, "-I", tmp_path, src,
         "-o", binary])
    return binary, d


def _drive(binary, tmp_path, columns, mode, n_states):
    infile, outfile = tmp_path / "in.bin", tmp_path / "out.bin"
    np.ascontiguousarray(columns, dtype=np.int32).tofile(infile)
    run([binary, infile, outfile, mode], timeout=120)
    return np.fromfile(outfile, dtype=np.int32).reshape(-1, 2 + n_states)


def _reference(design, columns, mode):
    kf = FixedKalman(design)
    n_u = len(design.u_max)
    out = []
    for k, row in enumerate(np.asarray(columns, dtype=np.int64)):
        if k == 0 and mode == "init":
            kf.init_from(*row[n_u:])
        est = kf.step(*row)
        out.append([est, kf.status, *kf.x])
    return np.array(out, dtype=np.int64)


def _random_columns(design, n, seed):
    """Counts and inputs within their limits, random walks and jumps."""
    rng = np.random.default_rng(seed)
    cols = []
    for limit in (*design.u_max, *design.y_max):
        walk = np.cumsum(rng.normal(0, limit / 2000, n))
        jumps = rng.integers(-limit, limit + 1, n) * (rng.random(n) < 0.01)
        cols.append(np.clip(np.round(walk) + jumps, -limit, limit))
    return np.column_stack(cols).astype(np.int64)


def _adversarial_columns(design, n_per=400, seed=1):
    """INT32_MIN/MAX, values at and just beyond the limits, alternating signs,
    long runs at the limits."""
    rng = np.random.default_rng(seed)
    limits = np.array([*design.u_max, *design.y_max], dtype=np.int64)
    width = limits.size
    blocks = [np.full((n_per, width), INT32_MAX), np.full((n_per, width), INT32_MIN),
              np.tile(limits, (n_per, 1)), -np.tile(limits, (n_per, 1)),
              np.tile(limits + 1, (n_per, 1)),
              np.where(np.arange(n_per)[:, None] % 2, limits, -limits),
              np.where(np.arange(n_per)[:, None] % 2, np.full(width, INT32_MAX),
                       np.full(width, INT32_MIN)),
              np.where(rng.random((n_per, width)) < 0.5, limits, -limits),
              rng.integers(INT32_MIN, INT32_MAX, (n_per, width), endpoint=True)]
    return np.vstack(blocks)


def _wide(name, wide):
    """The flag that picks the split (0) or the 32 x 32 -> 64 (1) products."""
    return [f"-D{name.upper()}_Q_WIDE_MULTIPLY={wide}"]


@pytest.mark.slow
@pytest.mark.parametrize("wide", [0, 1])
@pytest.mark.parametrize("language", sorted(LANGUAGES))
@pytest.mark.parametrize("name", COMPILED)
def test_compiled_step_is_bit_exact(actuator, tmp_path, name, language, wide):
    binary, d = _build(tmp_path, actuator(name), ["-O2", *_wide(name, wide)], language)
    for mode, seed in (("init", 3), ("zero", 4)):
        columns = _random_columns(d, 5000, seed)
        got = _drive(binary, tmp_path, columns, mode, d.n_states)
        np.testing.assert_array_equal(got, _reference(d, columns, mode))


@pytest.mark.slow
@pytest.mark.parametrize("wide", [0, 1])
@pytest.mark.parametrize("name", COMPILED)
def test_sanitizers_find_nothing_on_adversarial_inputs(actuator, tmp_path, name, wide):
    flags = ["-O1", "-g", "-fsanitize=undefined,address", "-fno-sanitize-recover=all",
             "-ftrapv", *_wide(name, wide)]
    binary, d = _build(tmp_path, actuator(name), flags)
    columns = _adversarial_columns(d)
    for mode in ("init", "zero"):
        got = _drive(binary, tmp_path, columns, mode, d.n_states)
        np.testing.assert_array_equal(got, _reference(d, columns, mode))
        assert np.all(np.abs(got[:, 0]) <= d.est_max)          # saturated, documented
        assert np.all(np.abs(got[:, 2:]) <= np.array(d.x_max))
        flags_seen = np.bitwise_or.reduce(got[:, 1])
        expected = STATUS["RANGE"] | STATUS["STATE"] | (STATUS["INPUT"] if d.u_max else 0)
        assert flags_seen == expected


def _build_efo(tmp_path, act, flags, language="c"):
    name = _header_dir(tmp_path, act)
    d = fixed_efo_design(act.observers)
    src = tmp_path / "efo.c"
    src.write_text(integer_efo_harness(name, act.model.outputs, len(d.xi_max)))
    binary = tmp_path / f"efo_{language.replace('+', 'x')}"
    run([compiler(language), *LANGUAGES[language], *flags, *WARNINGS, "-I", tmp_path, src,
         "-o", binary])
    return binary, d


def _efo_reference(design, columns, mode):
    efo = FixedEFOReference(design)
    out = []
    for k, row in enumerate(np.asarray(columns, dtype=np.int64)):
        if k == 0 and mode == "init":
            efo.init_from(*row)
        est = efo.step(*row)
        out.append([est, efo.status, *efo.xi])
    return np.array(out, dtype=np.int64)


def _measured_only(design, columns):
    """The measured columns of :func:`_random_columns` / :func:`_adversarial_columns`."""
    return np.asarray(columns)[:, -len(design.y_max):]


@pytest.mark.slow
@pytest.mark.parametrize("wide", [0, 1])
@pytest.mark.parametrize("language", sorted(LANGUAGES))
@pytest.mark.parametrize("name", COMPILED)
def test_compiled_efo_step_is_bit_exact(actuator, tmp_path, name, language, wide):
    act = actuator(name)
    binary, d = _build_efo(tmp_path, act, ["-O2", *_wide(name, wide)], language)
    kalman = fixed_design(act.observers)
    for mode, seed in (("init", 5), ("zero", 6)):
        columns = _measured_only(d, _random_columns(kalman, 5000, seed))
        got = _drive(binary, tmp_path, columns, mode, len(d.xi_max))
        np.testing.assert_array_equal(got, _efo_reference(d, columns, mode))


@pytest.mark.slow
@pytest.mark.parametrize("wide", [0, 1])
@pytest.mark.parametrize("name", COMPILED)
def test_efo_sanitizers_find_nothing_on_adversarial_inputs(actuator, tmp_path, name, wide):
    flags = ["-O1", "-g", "-fsanitize=undefined,address", "-fno-sanitize-recover=all",
             "-ftrapv", *_wide(name, wide)]
    act = actuator(name)
    binary, d = _build_efo(tmp_path, act, flags)
    columns = _measured_only(d, _adversarial_columns(fixed_design(act.observers)))
    for mode in ("init", "zero"):
        got = _drive(binary, tmp_path, columns, mode, len(d.xi_max))
        np.testing.assert_array_equal(got, _efo_reference(d, columns, mode))
        assert np.all(np.abs(got[:, 0]) <= d.est_max)
        assert np.all(np.abs(got[:, 2:]) <= np.array(d.xi_max))
        assert np.bitwise_or.reduce(got[:, 1]) == STATUS["RANGE"] | STATUS["STATE"]


@pytest.mark.slow
@pytest.mark.parametrize("language", sorted(LANGUAGES))
def test_both_headers_in_one_translation_unit(actuator, tmp_path, language):
    from harness import GENERATED
    act = actuator("rfsea")
    name = _header_dir(tmp_path, act)
    src = tmp_path / "both.c"
    src.write_text(f'#include "{name}_observer.h"\n#include "{name}_observer_q.h"\n'
                   f'#include "{name}_observer_q.h"\n'
                   f"int main(void) {{ {name}_kf_t a; {name}_kfq_t b; {name}_kf_init(&a);"
                   f" {name}_kfq_init(&b); return (int){name}_kfq_step(&b, 0, 0, 0)"
                   f" + (int){name}_kf_step(&a, 0, 0, 0) + (int)b.status; }}\n")
    run([compiler(language), *LANGUAGES[language], "-O2", *WARNINGS, "-I", tmp_path,
         "-I", GENERATED / name, src, "-o", tmp_path / "both"])
    run([tmp_path / "both"])


@pytest.mark.slow
def test_c90_compiler_uses_the_inline_fallback(actuator, tmp_path):
    act = actuator("rfsea")
    name = _header_dir(tmp_path, act)
    src = tmp_path / "c90.c"
    src.write_text(f'#include "{name}_observer_q.h"\n'
                   f"int main(void) {{ {name}_kfq_t b; {name}_kfq_init(&b);"
                   f" return (int){name}_kfq_step(&b, 0, 0, 0); }}\n")
    # gnu89: no C99 inline keyword semantics, but stdint.h and __inline
    run([compiler("c"), "-std=gnu89", "-O2", "-Wall", "-Wextra", "-Werror", "-I", tmp_path, src,
         "-o", tmp_path / "c90"])


@pytest.mark.slow
@pytest.mark.parametrize("cpu", ["cortex-m0", "cortex-m3"])
@pytest.mark.parametrize("name", TOPOLOGIES)
def test_cortex_m_build_has_no_floating_point(actuator, tmp_path, name, cpu):
    cc = tool("arm-none-eabi-gcc")
    nm = tool("arm-none-eabi-nm")
    act = actuator(name)
    _header_dir(tmp_path, act)
    n_in, n_y = len(act.model.inputs), len(act.model.outputs)
    params = ", ".join(f"int32_t a{i}" for i in range(n_in + n_y))
    args = "".join(f", a{i}" for i in range(n_in + n_y))
    efo_params = ", ".join(f"int32_t a{i}" for i in range(n_y))
    efo_args = "".join(f", a{i}" for i in range(n_y))
    src = tmp_path / "m0.c"
    src.write_text(f'#include "{name}_observer_q.h"\n'
                   f"int32_t step_({name}_kfq_t *kf, {params});\n"
                   f"int32_t step_({name}_kfq_t *kf, {params}) "
                   f"{{ return {name}_kfq_step(kf{args}); }}\n"
                   f"int32_t efo_step_({name}_efoq_t *efo, {efo_params});\n"
                   f"int32_t efo_step_({name}_efoq_t *efo, {efo_params}) "
                   f"{{ return {name}_efoq_step(efo{efo_args}); }}\n")
    obj = tmp_path / "m0.o"
    run([cc, f"-mcpu={cpu}", "-mthumb", "-Os", "-std=c99", *WARNINGS, "-I", tmp_path, "-c",
         src, "-o", obj])
    symbols = run([nm, "-u", obj]).stdout
    # no soft-float calls (__aeabi_f*, __aeabi_d*) and no 64-bit multiply call in the
    # step: the M0 takes the split products, the M3 SMULL/SMLAL
    assert not re.search(r"__aeabi_[fd]|__aeabi_lmul|__muldi3", symbols), symbols


def test_an_input_full_scale_no_format_holds_is_a_design_error(actuator):
    from dataclasses import replace
    from rfsea_gen.errors import DesignError
    act = actuator("rfsea")
    text = act.derivation.topology.source_text + "\n[observer.fixed]\ninputs = { tau_m = 1e12 }\n"
    spec = loads(text, "x.toml").observer
    with pytest.raises(DesignError) as err:
        fixed_design(replace(act.observers, spec=spec), "x.toml")
    assert err.value.key == "observer.fixed" and "full scales" in err.value.message


@pytest.mark.parametrize("name, state, innovation", [("belt_linear", "F_ext", "x_s"),
                                                     ("cable_sea", "tau_ext", "theta_l")])
def test_a_coefficient_no_format_holds_says_what_to_change(actuator, monkeypatch, tmp_path,
                                                           name, state, innovation):
    """With no coarsening left, the error names the row, the term and the setting
    (and its direction); following it gives a design."""
    from rfsea_gen import fixed
    from rfsea_gen.errors import DesignError
    monkeypatch.setattr(fixed, "_coarsened", lambda kf, est, x_lsb, signals: x_lsb)
    monkeypatch.setattr(fixed, "_efo_estimate_excess", lambda *args: 0)
    act = actuator(name)
    with pytest.raises(DesignError) as err:
        fixed_design(act.observers, "x.toml")
    message = err.value.message
    assert err.value.key == "observer.fixed"
    assert f"state {state}" in message and f"the {innovation} innovation" in message
    found = re.search(r"\[observer\.fixed\] estimate, the estimate's full scale \(now "
                      r"([0-9.e+-]+) [^)]*\), at least (\d+)x larger", message)
    assert found, message
    larger = float(found[1]) * int(found[2])
    path = tmp_path / f"{name}.toml"
    path.write_text((DATA / f"{name}.toml").read_text()
                    + f"\n[observer.fixed]\nestimate = {larger!r}\n")
    d = fixed_design(rfsea_gen.load(path).observers, "x.toml")
    assert d.estimate_full_scale == pytest.approx(larger)
