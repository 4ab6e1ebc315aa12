"""The generated extended Kalman filter: the C of observer.h and the Python
module's ExtendedKalmanFilter, for derive/arm_sea.toml and a pendulum SEA held
away from the origin (four RK4 sub-steps, a holding torque).

* double C equals CasADi's ``EKFDesign.step`` (estimate, state, covariance)
  over thousands of samples; the Python module equals the double C;
* float builds with zero warnings as C99, C++11 and C90, stays close to double,
  and over 10^7 samples keeps its covariance positive definite with no restart;
* the faults are handled as the Kalman filter's, with the same statuses in C
  (double and float) and in Python;
* for Cortex-M4F in float, the step calls only float libm functions.

The headers are rendered into a temporary directory (``Actuator.write``), not
read from generated/.
"""

import importlib.util

import casadi as ca
import numpy as np
import pytest

import rfsea_gen
from rfsea_gen import numeric
from rfsea_gen.ekf import pack, rk4, unpack

from harness import WARNINGS, compiler, run, tool
from topologies import pendulum_sea

pytestmark = pytest.mark.slow

NAMES = ("arm_sea", "pendulum_sea")
#: per topology: (force amplitude, motor torque amplitude) in N*m, as in
#: test_ekf: the link swings by about 1.4 and 1.0 rad
AMPLITUDES = {"arm_sea": (2.0, 0.1), "pendulum_sea": (0.5, 0.02)}
STEPS = 3000
#: the C builds: name -> (language flags, real)
BUILDS = {
    "c99_double": (["-std=c99"], "double"),
    "c99_float": (["-std=c99"], "float"),
    "cxx11_float": (["-x", "c++", "-std=c++11"], "float"),
    "c90_float": (["-std=c90", "-pedantic-errors", "-Wdeclaration-after-statement"], "float"),
}
#: harness row: mode (1 init, 2 write x[slot], 4 write P[slot], before the
#: step), slot, value, then the inputs and the samples
INIT, WRITE_X, WRITE_P = 1, 2, 4


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, shipped_actuator):
    """name -> (actuator, directory of its generated files, its Python module)."""
    out = {}
    root = tmp_path_factory.mktemp("ekf_codegen")
    for name in NAMES:
        if name == "arm_sea":
            act = shipped_actuator("arm_sea")
        else:
            path = root / "pendulum_sea.toml"
            path.write_text(pendulum_sea(theta_l=0.5, J_m=1.0e-4))
            act = rfsea_gen.load(path)
        act.write(root / "out")
        directory = root / "out" / name
        spec = importlib.util.spec_from_file_location(f"ekf_codegen_{name}",
                                                      directory / f"{name}_observer.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        out[name] = (act, directory, module)
    return out


# --------------------------------------------------------------------------- signals


def plant_run(act, n, seed=0, period=None):
    """Inputs and samples ``(u, y)`` (absolute, one row per sample) of the model
    driven from its operating point by a force and a motor torque about the
    holding one (sinusoids at 0.7 and 3 Hz; plus random parts unless given a
    ``period``: then the sinusoids repeat after ``period`` samples), integrated
    by the filter's own RK4 with four times its sub-steps, sampled with noise
    of a few sensor steps (none with a ``period``) and quantised."""
    ekf = act.observers.ekf
    force_amplitude, torque_amplitude = AMPLITUDES[act.name]
    rng = np.random.default_rng(seed)
    d, values = act.derivation, [p.value for p in act.topology.parameters]
    T = ekf.sample_time
    t = np.arange(n) * T
    if period:        # whole cycles in a period
        f_force, f_torque = (round(f * period * T) / (period * T) for f in (0.7, 3.0))
    else:
        f_force, f_torque = 0.7, 3.0
    force = force_amplitude * np.sin(2 * np.pi * f_force * t)
    torque = ekf.u0[0] + torque_amplitude * np.sin(2 * np.pi * f_torque * t)
    if not period:
        force = force + 0.1 * force_amplitude * rng.standard_normal(n)
        torque = torque + 0.2 * torque_amplitude * rng.standard_normal(n)
    x_sym, u_sym = ca.SX.sym("x", ekf.n), ca.SX.sym("u", len(ekf.inputs))
    dynamics = ca.Function("f", [x_sym, u_sym], [numeric.dynamics(d)(x_sym, u_sym, values)])
    plant = ca.Function("plant", [x_sym, u_sym],
                        [rk4(dynamics, x_sym, u_sym, T, 4 * ekf.substeps)])
    measure = numeric.outputs(d)
    steps = np.array([act.topology.observer.sensor_steps[name] for name in ekf.outputs])
    x = np.array(ekf.x0, dtype=float)
    y = np.empty((n, len(ekf.outputs)))
    for k in range(n):
        x[-1] = force[k]
        y[k] = np.asarray(measure(x, values)).ravel()
        x = np.asarray(plant(x, [torque[k]])).ravel()
    if not period:
        y = y + 3 * steps * rng.standard_normal(y.shape)
    return torque[:, None], np.round(y / steps) * steps


def rows_of(u, y, mode=None, slot=None, value=None):
    n = len(y)
    head = np.zeros((n, 3))
    if mode is not None:
        head[:, 0], head[:, 1], head[:, 2] = mode, slot, value
    return np.column_stack([head, u, y])


@pytest.fixture(scope="module")
def signals(rendered):
    """name -> harness rows of a run of STEPS samples (no faults)."""
    out = {}
    for name, (act, _, _) in rendered.items():
        u, y = plant_run(act, STEPS)
        rows = rows_of(u, y)
        rows[0, 0] = INIT
        out[name] = rows
    return out


# --------------------------------------------------------------------------- C


def _harness(name, n_inputs, n_measured):
    """C (C90, and C++ too) driving ``<name>_ekf_step`` over rows of doubles
    (mode, slot, value, inputs..., samples...); per row it writes the
    estimate, the status, x[k+1|k] and the packed P."""
    p, P = name, name.upper()
    args = "".join(f", ({p}_real)row[{3 + k}]" for k in range(n_inputs + n_measured))
    return f"""#include <stdio.h>
#include "{p}_observer.h"
#define N_COL {3 + n_inputs + n_measured}
#define N_RES (2 + {P}_EKF_N_STATES + {P}_EKF_N_COVARIANCE)

int main(int argc, char **argv)
{{
    FILE *in, *out;
    double row[N_COL], res[N_RES];
    {p}_ekf_t ekf;
    int i;
    if (argc != 3) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {p}_ekf_init(&ekf);
    while (fread(row, sizeof row[0], N_COL, in) == N_COL) {{
        const int mode = (int)row[0];
        const int slot = (int)row[1];
        if (mode & {INIT}) {p}_ekf_init(&ekf);
        if (mode & {WRITE_X}) ekf.x[slot] = ({p}_real)row[2];
        if (mode & {WRITE_P}) ekf.P[slot] = ({p}_real)row[2];
        res[0] = (double){p}_ekf_step(&ekf{args});
        res[1] = (double)ekf.status;
        for (i = 0; i < {P}_EKF_N_STATES; ++i) res[2 + i] = (double)ekf.x[i];
        for (i = 0; i < {P}_EKF_N_COVARIANCE; ++i) res[2 + {P}_EKF_N_STATES + i] = (double)ekf.P[i];
        if (fwrite(res, sizeof res[0], N_RES, out) != N_RES) return 4;
    }}
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""


def _build(directory, name, source, stem, language, real, extra=(), sources=()):
    """Compile (and link, with -lm) ``source`` against ``directory``'s header
    with WARNINGS at -O2; returns (binary, compiler stderr)."""
    cc = compiler("c++" if "c++" in language else "c")
    src = directory / f"{stem}.c"
    src.write_text(source)
    binary = directory / stem
    defines = [] if real == "double" else [f"-D{name.upper()}_REAL={real}"]
    proc = run([cc, *language, "-O2", *WARNINGS, *extra, *defines, "-I", directory, src,
                *sources, "-o", binary, "-lm"])
    return binary, proc.stderr


@pytest.fixture(scope="module")
def binaries(rendered):
    """(name, build) -> (binary, compiler stderr): each build compiled once."""
    out = {}
    for name, (_, directory, module) in rendered.items():
        source = _harness(name, len(module.INPUTS), len(module.MEASURED))
        for build, (language, real) in BUILDS.items():
            out[name, build] = _build(directory, name, source, f"ekf_{build}", language, real)
    return out


def c_run(binary, rows):
    """The harness's rows: (estimate, status, x, P packed)."""
    src = binary.parent / f"{binary.name}_in.bin"
    dst = binary.parent / f"{binary.name}_out.bin"
    np.ascontiguousarray(rows, dtype=np.float64).tofile(src)
    run([binary, src, dst], timeout=120)
    return np.fromfile(dst, dtype=np.float64).reshape(len(rows), -1)


def python_run(module, rows):
    """The Python module's ExtendedKalmanFilter over the harness's rows."""
    ekf = module.ExtendedKalmanFilter()
    n_in = len(module.INPUTS)
    out = []
    for row in rows.tolist():
        mode, slot, value = int(row[0]), int(row[1]), row[2]
        if mode & INIT:
            ekf.reset()
        if mode & WRITE_X:
            ekf.x[slot] = value
        if mode & WRITE_P:
            ekf._P[slot] = value       # the packed storage, as the C struct's P
        estimate = ekf.step(*row[3:3 + n_in], *row[3 + n_in:])
        out.append([estimate, ekf.status, *ekf.x, *ekf._P])
    return np.array(out, dtype=float)


def casadi_run(act, rows):
    """EKFDesign.step from the start over the rows (no faults)."""
    ekf = act.observers.ekf
    n_in = len(ekf.inputs)
    x, p = ekf.x0, pack(ekf.P0)
    out = np.empty((len(rows), 2 + ekf.n + len(pack(ekf.P0))))
    for k, row in enumerate(rows):
        x, p, estimate = ekf.step(x, p, row[3:3 + n_in], row[3 + n_in:])
        out[k] = [float(estimate), 0.0, *np.asarray(x).ravel(), *np.asarray(p).ravel()]
    return out


def _relative(a, b):
    """Per column ``max |a - b| / max |b|``, the largest."""
    scale = np.maximum(np.max(np.abs(b), axis=0), 1e-300)
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


# --------------------------------------------------------------------------- double


@pytest.mark.parametrize("name", NAMES)
def test_double_c_equals_casadis_step(rendered, binaries, signals, name):
    act = rendered[name][0]
    c = c_run(binaries[name, "c99_double"][0], signals[name])
    reference = casadi_run(act, signals[name])
    assert np.all(c[:, 1] == 0)          # no fault: the reference has no fault handling
    for part, columns in (("estimate", [0]), ("x", slice(2, 2 + act.observers.ekf.n)),
                          ("P", slice(2 + act.observers.ekf.n, None))):
        error = _relative(c[:, columns], reference[:, columns])
        assert error <= 1e-9, f"{part}: {error:.3g}"    # measured: 0.0, the same instructions
    # the run swings the link well away from the start
    assert np.ptp(c[:, 2 + 1]) > 0.9


@pytest.mark.parametrize("name", NAMES)
def test_the_python_module_equals_the_double_c(rendered, binaries, signals, name):
    c = c_run(binaries[name, "c99_double"][0], signals[name])
    py = python_run(rendered[name][2], signals[name])
    assert py.shape == c.shape
    assert _relative(py, c) <= 1e-12        # measured: 0.0 (bit for bit)


# --------------------------------------------------------------------------- float


@pytest.mark.parametrize("build", [b for b in BUILDS if b.endswith("float")])
@pytest.mark.parametrize("name", NAMES)
def test_float_builds_without_warnings_and_stays_close_to_double(rendered, binaries, signals,
                                                                 name, build):
    binary, stderr = binaries[name, build]
    assert stderr == ""
    single = c_run(binary, signals[name])
    double = c_run(binaries[name, "c99_double"][0], signals[name])
    assert np.all(single[:, 1] == 0)
    force = AMPLITUDES[name][0]
    # measured, of the force amplitude: 9.5e-4 (arm_sea; 1.1e-3 in C90, whose
    # float build calls the double libm), 5.1e-3 (pendulum: 2.6e-3 N*m, where
    # its estimate's own noise from the quantised samples is 0.1 N*m RMS);
    # a float carries an angle near 1 rad to 1.2e-7 rad, 1/800 of a count
    assert np.max(np.abs(single[:, 0] - double[:, 0])) / force < 1e-2


def _long_run_sources(name, n_inputs, n_measured, period, every):
    """Two wrapper units (float and double builds of the header) and a main that
    loops over one period of samples, stepping both filters, and writes the
    float filter's statuses and covariance every ``every`` samples, then the
    largest |float - double| estimate difference and the largest |double|."""
    p, P = name, name.upper()

    def unit(tag, real):
        u = "".join(f", ({p}_real)u[{k}]" for k in range(n_inputs))
        y = "".join(f", ({p}_real)y[{k}]" for k in range(n_measured))
        return f"""#define {P}_REAL {real}
#include "{p}_observer.h"
void {tag}_init(void);
double {tag}_step(const double *u, const double *y);
unsigned {tag}_status(void);
void {tag}_covariance(double *P);
static {p}_ekf_t ekf_;
void {tag}_init(void) {{ {p}_ekf_init(&ekf_); }}
double {tag}_step(const double *u, const double *y) {{ return (double){p}_ekf_step(&ekf_{u}{y}); }}
unsigned {tag}_status(void) {{ return (unsigned)ekf_.status; }}
void {tag}_covariance(double *P)
{{
    int i;
    for (i = 0; i < {P}_EKF_N_COVARIANCE; ++i) P[i] = (double)ekf_.P[i];
}}
"""

    declarations = "".join(f"void {t}_init(void);\n"
                           f"double {t}_step(const double *u, const double *y);\n"
                           f"unsigned {t}_status(void);\nvoid {t}_covariance(double *P);\n"
                           for t in ("f", "d"))
    width = n_inputs + n_measured
    main = f"""#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include "{p}_observer.h"
{declarations}
static double rows[{period}][{width}];

int main(int argc, char **argv)
{{
    FILE *in, *out;
    double head[3], covariance[{P}_EKF_N_COVARIANCE], tail[2] = {{0.0, 0.0}};
    long k, total;
    if (argc != 4) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    total = atol(argv[3]);
    if (!in || !out || total <= 0) return 3;
    if (fread(rows, sizeof rows[0][0], {period * width}, in) != {period * width}) return 4;
    f_init();
    d_init();
    for (k = 0; k < total; ++k) {{
        const double *row = rows[k % {period}];
        const double single = f_step(row, row + {n_inputs});
        const double twice = d_step(row, row + {n_inputs});
        if (!(fabs(single - twice) <= tail[0])) tail[0] = fabs(single - twice);
        if (fabs(twice) > tail[1]) tail[1] = fabs(twice);
        if ((k + 1) % {every} == 0) {{
            head[0] = (double)(k + 1);
            head[1] = (double)f_status();
            head[2] = (double)d_status();
            f_covariance(covariance);
            if (fwrite(head, sizeof head[0], 3, out) != 3) return 5;
            if (fwrite(covariance, sizeof covariance[0], {P}_EKF_N_COVARIANCE, out)
                != {P}_EKF_N_COVARIANCE) return 5;
        }}
    }}
    if (fwrite(tail, sizeof tail[0], 2, out) != 2) return 5;
    fclose(in);
    return fclose(out) == 0 ? 0 : 6;
}}
"""
    return unit("f", "float"), unit("d", "double"), main


#: the shipped topology runs the issue's 10^7 steps; the pendulum, whose four
#: sub-steps make each step four times longer, 10^6 (a few seconds, not 34 s)
LONG_STEPS = {"arm_sea": 10_000_000, "pendulum_sea": 1_000_000}
LONG_PERIOD = 10_000          # 10 s of samples, looped
LONG_EVERY = 100_000


@pytest.mark.parametrize("name", NAMES)
def test_millions_of_float_steps_keep_the_covariance_positive_definite(rendered, name):
    act, directory, module = rendered[name]
    n_in, n_y = len(module.INPUTS), len(module.MEASURED)
    single, double, main = _long_run_sources(name, n_in, n_y, LONG_PERIOD, LONG_EVERY)
    cc = compiler("c")
    objects = []
    for stem, text in (("long_f", single), ("long_d", double)):
        (directory / f"{stem}.c").write_text(text)
        proc = run([cc, "-std=c99", "-O2", *WARNINGS, "-I", directory, "-c",
                    directory / f"{stem}.c", "-o", directory / f"{stem}.o"])
        assert proc.stderr == ""
        objects.append(directory / f"{stem}.o")
    binary, stderr = _build(directory, name, main, "long_main", ["-std=c99"], "double",
                            sources=objects)
    assert stderr == ""
    # one settled period: three periods from the start, the last one kept
    u, y = plant_run(act, 3 * LONG_PERIOD, period=LONG_PERIOD)
    np.ascontiguousarray(np.column_stack([u, y])[-LONG_PERIOD:], dtype=np.float64).tofile(
        directory / "long_in.bin")
    steps = LONG_STEPS[name]
    run([binary, directory / "long_in.bin", directory / "long_out.bin", steps], timeout=600)
    data = np.fromfile(directory / "long_out.bin", dtype=np.float64)
    n_p = len(pack(act.observers.ekf.P0))
    checkpoints = data[:-2].reshape(-1, 3 + n_p)
    worst, scale = data[-2:]
    assert len(checkpoints) == steps // LONG_EVERY
    assert checkpoints[-1, 0] == steps
    # no restart (nor any other fault) in either filter
    assert np.all(checkpoints[:, 1:3] == 0)
    for packed in checkpoints[:, 3:]:
        P = unpack(packed, act.observers.ekf.n)
        eigenvalues = np.linalg.eigvalsh(P)
        assert eigenvalues.min() > 0, eigenvalues
    force = AMPLITUDES[name][0]
    assert scale > 0.5 * force            # the estimate follows the force
    # measured over the 10^7 steps, of the force amplitude: 2.2e-3 (arm_sea,
    # 4.4e-3 N*m of 2 N*m), 5.8e-3 (pendulum, 2.9e-3 N*m of 0.5 N*m): no drift
    # beyond the 3000-step runs' 9.5e-4 and 5.1e-3. (C at -O2, both filters:
    # about 12 s for arm_sea, 36 s for the pendulum's four sub-steps.)
    assert worst / force < 1e-2, f"float - double estimate {worst:.3g} N*m of {force} N*m"


# --------------------------------------------------------------------------- faults

#: fault scenarios: label -> (what is corrupted: a sample "y", an input "u", the
#: state "x" or the packed covariance "P"; its index ("last variance": the
#: estimated input's, "estimate": its state); the value; the expected status)
FAULTS = {
    "nan sample": ("y", 0, np.nan, "STATUS_MEASUREMENT"),
    "inf sample": ("y", 1, np.inf, "STATUS_MEASUREMENT"),
    "-inf sample": ("y", 0, -np.inf, "STATUS_MEASUREMENT"),
    "beyond the limit": ("y", 1, "-2 limit", "STATUS_RANGE"),
    "nan input": ("u", 0, np.nan, "STATUS_INPUT"),
    "inf input": ("u", 0, np.inf, "STATUS_INPUT"),
    "holding input": ("u", 0, "holding", None),
    "nan state": ("x", 1, np.nan, "STATUS_STATE"),
    "huge state": ("x", "estimate", 1e30, "STATUS_STATE"),
    "nan variance": ("P", 0, np.nan, "STATUS_STATE"),
    "huge variance": ("P", "last variance", 1e30, "STATUS_STATE"),
    "huge measured variance": ("P", 0, 1e30, "STATUS_STATE"),
    "huge covariance": ("P", 1, 1e30, "STATUS_STATE"),
    "nan covariance": ("P", 2, np.nan, "STATUS_STATE"),
    # |P_ij| far beyond sqrt(P_ii P_jj): finite, but no covariance
    "indefinite covariance": ("P", "last covariance", 1e10, "STATUS_STATE"),
}

def _slot(where, slot, ekf):
    if slot == "estimate":
        return ekf.estimate_index
    if slot == "last variance":
        return len(pack(np.eye(ekf.n))) - 1
    if slot == "last covariance":     # the last two states': the estimated input's
        return len(pack(np.eye(ekf.n))) - 2
    return slot


def _fault_rows(act, module):
    """Every scenario from init: three normal samples, the faulty row, a normal
    one. Returns (rows, {label: index of its faulty row})."""
    ekf = act.observers.ekf
    u, y = plant_run(act, 5, seed=3)
    n_in = len(ekf.inputs)
    rows, faulty = [], {}
    for label, (where, slot, value, _) in FAULTS.items():
        slot = _slot(where, slot, ekf)
        if value == "-2 limit":
            value = -2 * float(module.LIMITS[slot])
        elif value == "holding":
            value = float(module.EKF_U0[slot])
        block = rows_of(u, y)
        block[0, 0] = INIT
        if where == "y":
            block[3, 3 + n_in + slot] = value
        elif where == "u":
            block[3, 3 + slot] = value
        else:
            block[3, :3] = [WRITE_X if where == "x" else WRITE_P, slot, value]
        faulty[label] = len(rows) + 3
        rows.extend(block)
    return np.array(rows), faulty


@pytest.fixture(scope="module")
def fault_runs(rendered, binaries):
    """name -> (rows, faulty rows, {"python" or build: output rows})."""
    out = {}
    for name, (act, _, module) in rendered.items():
        rows, faulty = _fault_rows(act, module)
        runs = {"python": python_run(module, rows)}
        for build in BUILDS:
            runs[build] = c_run(binaries[name, build][0], rows)
        out[name] = rows, faulty, runs
    return out


def _scenarios():
    for name in NAMES:
        for label in FAULTS:
            yield pytest.param(name, label, id=f"{name}-{label}")


def _fresh_step(build, binaries, name, module, row):
    """The output of one step of a filter fresh from init on ``row`` (its faults
    cleared): what a restart before the update gives."""
    fresh = row.copy()[None, :]
    fresh[0, :3] = [INIT, 0, 0]
    if build == "python":
        return python_run(module, fresh)[0]
    return c_run(binaries[name, build][0], fresh)[0]


@pytest.mark.parametrize("name, label", list(_scenarios()))
def test_a_fault_gives_the_kalman_filters_status_in_c_and_python(rendered, fault_runs, binaries,
                                                                 name, label):
    act, _, module = rendered[name]
    rows, faulty, runs = fault_runs[name]
    ekf = act.observers.ekf
    k, est = faulty[label], ekf.estimate_index
    status = getattr(module, FAULTS[label][3]) if FAULTS[label][3] else 0
    start = {"double": np.concatenate([module.EKF_X0, pack(module.EKF_P0)])}
    start["float"] = start["double"].astype(np.float32).astype(float)
    for build, out in runs.items():
        real = BUILDS[build][1] if build in BUILDS else "double"
        assert np.all(np.isfinite(out[k - 3:k + 2])), build       # outputs always finite
        assert np.all(out[k - 3:k, 1] == 0), build                 # no flag before it
        assert out[k, 1] == status, f"{build}: status {out[k, 1]:g}, not {status}"
        assert out[k + 1, 1] == status, f"{build}: the flag stays until init"
        if status in (module.STATUS_MEASUREMENT, module.STATUS_RANGE):
            # the update is skipped: the estimate is the prediction's
            assert out[k, 0] == out[k - 1, 2 + est], build
        if status == module.STATUS_INPUT:
            # replaced by the holding input (a zero deviation, as the KF's 0): the
            # same step as with the holding input itself
            np.testing.assert_array_equal(out[k, 2:], out[faulty["holding input"], 2:],
                                          err_msg=build)
        if status == module.STATUS_STATE:
            # a state or covariance corrupted between calls: the update restarts at
            # init first, then corrects with the row's samples and predicts
            fresh = _fresh_step(build, binaries, name, module, rows[k])
            np.testing.assert_array_equal(out[k, 2:], fresh[2:], err_msg=build)
            np.testing.assert_array_equal(out[k, 0], fresh[0], err_msg=build)
            assert not np.array_equal(out[k, 2:], start[real]), build
    # the Python module gives the double C's numbers
    assert _relative(runs["python"][k - 3:k + 2], runs["c99_double"][k - 3:k + 2]) <= 1e-12



# --------------------------------------------------------------------------- Cortex-M4F


M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-O2",
       "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion"]
#: double-precision libm functions the filter's expressions could call
DOUBLE_LIBM = {"sin", "cos", "tan", "tanh", "sinh", "cosh", "exp", "log", "sqrt", "pow",
               "atan", "atan2", "asin", "acos", "fabs", "fmod", "erf", "log1p", "expm1"}


@pytest.mark.parametrize("name", NAMES)
def test_the_m4f_float_step_calls_only_float_libm(rendered, name):
    gcc, nm = tool("arm-none-eabi-gcc"), tool("arm-none-eabi-nm")
    act, directory, module = rendered[name]
    p, P = name, name.upper()
    params = "".join(f", float {v}" for v in (*module.INPUTS, *module.MEASURED))
    args = "".join(f", {v}" for v in (*module.INPUTS, *module.MEASURED))
    src = directory / "m4f.c"
    src.write_text(f"""#define {P}_REAL float
#include "{p}_observer.h"
float fw_ekf_step({p}_ekf_t *ekf{params});
float fw_ekf_step({p}_ekf_t *ekf{params}) {{ return {p}_ekf_step(ekf{args}); }}
""")
    run([gcc, *M4F, "-I", directory, "-c", src, "-o", directory / "m4f.o"])
    undefined = set(run([nm, "-u", directory / "m4f.o"]).stdout.split()) - {"U"}
    assert not {s for s in undefined if s.startswith("__aeabi_d")}, undefined
    assert not undefined & DOUBLE_LIBM, undefined
    header = (directory / f"{name}_observer.h").read_text()
    used = {f for f in DOUBLE_LIBM if f"#define {P}_{f.upper()}_(a) {f}f(a)" in header}
    assert used >= ({"sin", "cos", "tanh"} if name == "arm_sea" else {"sin", "cos"})
    assert undefined == {f"{f}f" for f in used}
