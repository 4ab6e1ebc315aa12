"""The generated observers: C header against Python module against CasADi.

For every shipped topology (``derive/*.toml``) the shipped
``generated/<name>/<name>_observer.h`` and ``_observer.py`` are exercised:

* the header compiles with zero warnings as C99 and as C++11, in double and
  in float (``-D<PREFIX>_REAL=float``), under
  ``-O2 -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wdouble-promotion``;
* the Python module equals the CasADi reference (``rfsea_gen.numeric``) on the
  paper's Case 2 run, to 1e-12 relative;
* the C double build equals the Python module sample by sample on Case 2
  (3001 quantised samples) and on a synthetic 10^5-sample run, to 1e-12
  relative, and the split ``_kf_update``/``_kf_predict`` path equals the
  fused ``_kf_step`` to the same bound;
* the C float build stays within a rounding-error bound derived from the
  module's own matrices (see ``float_error_bound``);
* a non-finite measurement sets the status flag, skips the correction and
  leaves the filters finite; ``init`` clears the status (C and Python);
* two interleaved instances give bitwise the results of two separate runs;
* adversarial sequences (huge, tiny and denormal values, samples at and beyond
  their limits, sign alternating at the limit, NaN bursts, infinities, a huge
  reference, corrupted states) through the compiled headers, float and double,
  and the Python modules: finite outputs, exactly the expected status flags,
  and the estimates back near the clean run RECOVERY_STEPS after the fault;
* ``init_from`` starts at the filters' fixed point: no spurious force at boot.

Relative errors are ``max|a - b| / max|b|`` over a whole run.

The C harnesses (``harness.Harness``) are written from the module's
``INPUTS`` and ``MEASURED`` tuples; everything that compiles or runs C is
marked slow.
"""

from __future__ import annotations

import re
from functools import cached_property

import numpy as np
import pytest

from rfsea_gen.numeric import build_functions

from harness import (GENERATED, SHIPPED, SYNTHETIC_STEPS, Harness, compile_harness,
                     generated_module, python_run, read_rows, relative_error, run_binary,
                     synthetic_columns, write_rows)

EXACT = 1e-12                 # relative error allowed between double implementations
U_SINGLE = 2.0 ** -24         # unit round-off of IEEE single precision
FLOAT_SAFETY = 2.0            # safety factor on the first-order float bound (see float_error_bound)


# --------------------------------------------------------------------------- float bound

def _gamma(n):
    """Higham's gamma_n = n u / (1 - n u) for single precision."""
    return n * U_SINGLE / (1 - n * U_SINGLE)


def _impulse_sum(Phi, c, sources):
    """sum_{j>=0} |c Phi^j| @ w + |c Phi^j G| @ v for each (G, w) pair in sources,
    where G maps a source into the state (None: the identity)."""
    r, total = np.array(c, float), 0.0
    for j in range(200_000):
        term = sum(float(np.abs(r if G is None else r @ G) @ w) for G, w in sources)
        total += term
        if j > 20 and term < 1e-12 * total:
            return total
        r = r @ Phi
    raise AssertionError("impulse response did not decay: the filter is not stable")


def float_error_bound(module, columns, xs, xis):
    """First-order bound on |float estimate - double estimate| for the KF and the EFO.

    Model of the float build (IEEE single, round to nearest, u = 2^-24):
    the constants are the nearest floats to the doubles (the header's
    single literals are numpy's shortest round-trip strings of float32), so
    each carries a relative error <= u; the harness rounds every sample to
    float (relative error <= u). A row ``sum_i c_i v_i`` of n terms computed
    in float with rounded constants has an error <= gamma_{n+2} sum_i |c_i v_i|
    (gamma_n = n u / (1 - n u): one u for the constant, one for the product,
    n - 1 for the additions, and one for a rounded input in that row).

    Each step therefore adds, to first order, a local error delta_k to the
    next state, an equivalent measurement error eta_k (the float samples and
    the innovation e = y - C x) and an output error omega_k. With exact
    arithmetic the filter is x[k+1] = Phi x[k] + Gamma y[k] + ...,
    estimate[k] = c x[k] + D y[k], so the estimate error is

        err[k] = sum_{j>=1} c Phi^(j-1) (delta[k-j] + Gamma eta[k-j]) + D eta[k] + omega[k]

    and |err| <= sum_j |c Phi^j| Delta + (sum_j |c Phi^j Gamma| + |D|) H + Omega,
    with Delta, H, Omega the componentwise maxima of |delta|, |eta|, |omega|
    over the run (the sums of |terms| are evaluated on the double
    trajectory). KF: x = x[k|k-1], Phi = AD (I - L C), Gamma = AD L,
    c = row of (I - L C), D = row of L. EFO: x = the Q-filter states,
    Phi = blockdiag(EFO_AF), Gamma = blockdiag(EFO_BF), c = EFO_G, D = EFO_H.

    The bound is linear in u and rigorous to first order: the neglected
    terms are O(u^2) relative, and the |terms| are taken on the double
    trajectory, which differs from the float one by the error itself (below
    1e-4 relative). A safety factor FLOAT_SAFETY = 2 covers both with a wide
    margin; a larger one would only blunt the test. It is a worst case (every
    rounding aligned, over the whole impulse response), so the observed error
    is 15-40 times lower.

    What it says: the bound is 0.07-0.16 N on forces of 50-60 N (0.1-0.3 %),
    the observed float error 2-6 mN; it is not below 0.1 N in every case,
    and that is the float format, not the code: it is dominated by the motor
    angle, which is tens of rad, so float holds it only to u |theta_m| ~ 3e-6
    rad (1 % of an encoder count) in the sample and in the state, and the
    KF's gain from that angle to the force is large. Both the bound and the
    observed error grow linearly with |theta_m| (a run wandering to 190 rad
    gave 0.02 N observed); firmware should keep the angle wrapped or offset.
    The test asserts the observed error is within the bound and the bound
    within 0.5 % of the run's force range.
    """
    AD, BD, C, L = module.AD, module.BD, module.C, module.L
    n_in = len(module.INPUTS)
    u, y = columns[:, :n_in], columns[:, n_in:]
    est = module._ESTIMATED_STATES[0]
    nz = lambda m: np.count_nonzero(m, axis=-1)  # noqa: E731

    # ---- Kalman filter, fused step: x+ = AD x + (AD L) e + BD u, e = y - C x
    F = AD @ L
    innovation = y - xs @ C.T
    eta = U_SINGLE * np.abs(y) + _gamma(nz(C) + 2) * (np.abs(y) + np.abs(xs) @ np.abs(C).T)
    S = np.abs(xs) @ np.abs(AD).T + np.abs(innovation) @ np.abs(F).T + np.abs(u) @ np.abs(BD).T
    delta = _gamma(nz(AD) + nz(F) + nz(BD) + 2) * S
    omega = _gamma(nz(L[est]) + 3) * (np.abs(xs[:, est]) + np.abs(innovation) @ np.abs(L[est]))
    I = np.eye(AD.shape[0])
    c = (I - L @ C)[est]
    kf = (_impulse_sum(AD @ (I - L @ C), c, [(None, delta.max(0)), (F, eta.max(0))])
          + np.abs(L[est]) @ eta.max(0) + omega.max())

    # ---- EFO: xi_j+ = AF xi_j + bf y_j, estimate = sum_j G_j xi_j + H_j y_j
    Af, bf, G, H = module.EFO_AF, module.EFO_BF, module.EFO_G[0], module.EFO_H[0]
    n_y = len(module.MEASURED)
    eta_y = U_SINGLE * np.abs(y)
    S_f = np.abs(xis) @ np.abs(Af).T + np.abs(y)[:, :, None] * np.abs(bf)  # (n, n_y, order)
    delta_f = (_gamma(nz(Af) + 1 + 2) * S_f).reshape(len(y), -1)
    terms = np.count_nonzero(G) + np.count_nonzero(H)
    omega_f = _gamma(terms + 2) * (np.abs(xis).reshape(len(y), -1) @ np.abs(G).ravel()
                                   + np.abs(y) @ np.abs(H))
    Psi = np.kron(np.eye(n_y), Af)
    Gamma = np.kron(np.eye(n_y), bf[:, None])
    efo = (_impulse_sum(Psi, G.ravel(), [(None, delta_f.max(0)), (Gamma, eta_y.max(0))])
           + np.abs(H) @ eta_y.max(0) + omega_f.max())
    return FLOAT_SAFETY * kf, FLOAT_SAFETY * efo


class Topology:
    """Everything one topology's tests need, computed lazily and once."""

    def __init__(self, actuator, case2, workdir):
        self.actuator, self.name, self.workdir = actuator, actuator.name, workdir
        self.module = generated_module(self.name)
        self.harness = Harness(self.name, self.module)
        self.case2 = case2  # columns [inputs..., measured...] of the paper's Case 2
        self.steps = actuator.observers.spec.sensor_steps
        self._binaries = {}

    @cached_property
    def ctl_module(self):
        """The generated controller module, None for a topology without a controller."""
        if self.actuator.controller is None:
            return None
        return generated_module(self.name, "control")

    @cached_property
    def parts(self):
        """The filters of a fault run (see ``_parts``)."""
        return _parts(self.ctl_module)

    @cached_property
    def functions(self):
        return build_functions(self.actuator.derivation, self.actuator.observers)

    @cached_property
    def synthetic(self):
        return synthetic_columns(self.module, self.steps)

    def run(self, which):
        return {"case2": self.case2, "synthetic": self.synthetic}[which]

    def file(self, stem, columns):
        return write_rows(self.workdir / f"{stem}.bin", columns)

    def binary(self, kind, language="c", real="double"):
        key = (kind, language, real)
        if key not in self._binaries:
            source = getattr(self.harness, kind)()
            self._binaries[key] = compile_harness(source, self.workdir, f"{kind}", self.name,
                                                  language, real)
        return self._binaries[key]

    def c_run(self, which, language="c", real="double"):
        """(kf step, efo, split kf) from the main harness, cached per build and run."""
        key = ("c_run", which, language, real)
        if key not in self._binaries:
            binary, _ = self.binary("main", language, real)
            out = self.workdir / f"out_{which}_{language.replace('+', 'x')}_{real}.bin"
            run_binary(binary, self.file(which, self.run(which)), out)
            self._binaries[key] = read_rows(out, 3)
        return self._binaries[key]

    def py_run(self, which):
        key = ("py_run", which)
        if key not in self._binaries:
            self._binaries[key] = python_run(self.module, self.run(which), record=True)
        return self._binaries[key]


@pytest.fixture(scope="module", params=SHIPPED)
def topo(request, tmp_path_factory, shipped_actuator, case2):
    name = request.param
    for suffix in ("_observer.h", "_observer.py"):
        assert (GENERATED / name / f"{name}{suffix}").is_file(), f"generated/{name} missing"
    act = shipped_actuator(name)
    # a controller's files exactly when the topology has one
    assert (GENERATED / name / f"{name}_control.py").is_file() == (act.controller is not None)
    topology = Topology(act, case2(name), tmp_path_factory.mktemp(f"codegen_{name}"))
    assert list(act.model.outputs) == list(topology.module.MEASURED)
    assert list(act.model.inputs) == list(topology.module.INPUTS)
    return topology


# --------------------------------------------------------------------------- compilation

@pytest.mark.slow
@pytest.mark.parametrize("language,real", [("c", "double"), ("c", "float"),
                                           ("c++", "double"), ("c++", "float")])
@pytest.mark.parametrize("kind", ["main", "nonfinite", "interleaved"])
def test_header_compiles_without_warnings(topo, kind, language, real):
    _, stderr = topo.binary(kind, language, real)
    assert stderr.strip() == "", stderr


# --------------------------------------------------------------------------- equivalence

def test_python_matches_casadi_on_case2(topo):
    f = topo.functions
    columns = topo.case2
    n_in = len(topo.module.INPUTS)
    n = columns.shape[0]
    U, Y = columns[:, :n_in].T, columns[:, n_in:].T
    _, kf_ref = f.kf_step.mapaccum("kf_run", n)(np.zeros(f.kf_step.size1_in(0)), U, Y)
    _, efo_ref = f.efo_step.mapaccum("efo_run", n)(np.zeros(f.efo_step.size1_in(0)), Y)
    kf_ref, efo_ref = np.asarray(kf_ref).ravel(), np.asarray(efo_ref).ravel()
    kf_py, efo_py, _, _ = topo.py_run("case2")
    assert relative_error(kf_py, kf_ref) <= EXACT
    assert relative_error(efo_py, efo_ref) <= EXACT
    # and the module's batch estimate() is the same filter
    kf_b, efo_b = topo.module.estimate(*columns.T)
    assert relative_error(kf_b, kf_ref) <= 1e-9
    assert relative_error(efo_b, efo_ref) <= 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("language", ["c", "c++"])
@pytest.mark.parametrize("which", ["case2", "synthetic"])
def test_c_double_matches_python(topo, which, language):
    out = topo.c_run(which, language)
    kf_py, efo_py, _, _ = topo.py_run(which)
    errors = {"kf_step": relative_error(out[:, 0], kf_py),
              "efo_step": relative_error(out[:, 1], efo_py),
              "update+predict vs step": relative_error(out[:, 2], out[:, 0])}
    assert all(np.isfinite(out).ravel())
    assert max(errors.values()) <= EXACT, errors


@pytest.mark.slow
@pytest.mark.parametrize("which", ["case2", "synthetic"])
def test_c_float_within_rounding_bound(topo, which):
    double, single = topo.c_run(which), topo.c_run(which, real="float")
    _, _, xs, xis = topo.py_run(which)
    bound_kf, bound_efo = float_error_bound(topo.module, topo.run(which), xs, xis)
    err_kf = float(np.max(np.abs(single[:, 0] - double[:, 0])))
    err_efo = float(np.max(np.abs(single[:, 1] - double[:, 1])))
    err_split = float(np.max(np.abs(single[:, 2] - double[:, 0])))
    scale = float(np.max(np.abs(double[:, :2])))
    report = (f"{topo.name} {which}: |F| <= {scale:.3g} N; float error KF {err_kf:.3g} N "
              f"(split {err_split:.3g}) <= bound {bound_kf:.3g} N; EFO {err_efo:.3g} N "
              f"<= bound {bound_efo:.3g} N")
    print(report)
    assert err_kf <= bound_kf and err_efo <= bound_efo, report
    # The split path rounds differently (L, then AD), so it only gets the bound
    # with a factor 2 for its own extra rounding; it must be as good in practice.
    assert err_split <= 2 * bound_kf, report
    # the bound is meaningful: within 0.5 % of the force range (see float_error_bound)
    assert max(bound_kf, bound_efo) <= 5e-3 * scale, report


# --------------------------------------------------------------------------- non-finite

def _with_nan(columns, step, column):
    bad = columns.copy()
    bad[step, column] = np.nan
    return bad


@pytest.mark.slow
@pytest.mark.parametrize("measured_index", [0, 1])
def test_nonfinite_measurement_c(topo, measured_index):
    module, n_in = topo.module, len(topo.module.INPUTS)
    if measured_index >= len(module.MEASURED):
        pytest.skip("topology has fewer measured signals")
    columns = topo.case2[:600]
    step = 400
    bad = _with_nan(columns, step, n_in + measured_index)
    binary, _ = topo.binary("nonfinite")
    out_path = topo.workdir / f"nonfinite_{measured_index}.bin"
    run_binary(binary, topo.file(f"nan_{measured_index}", bad), out_path)
    raw = np.fromfile(out_path, dtype=np.float64)
    width = 6 + len(module.STATES)
    rows, tail = raw[:-4].reshape(-1, width), raw[-4:]
    kf, kf_status, split, split_status, efo, efo_status = rows[:, :6].T
    flag = module.STATUS_MEASUREMENT
    est = module._ESTIMATED_STATES[0]
    for status in (kf_status, split_status, efo_status):
        assert np.all(status[:step] == 0) and np.all(status[step:] == flag)
    # correction skipped: the KF estimate is the prediction x[k|k-1], which for a
    # random-walk force state is the previous estimate; the EFO holds its last one
    assert np.array_equal(module.AD[est], np.eye(len(module.STATES))[est])
    assert kf[step] == kf[step - 1] and split[step] == split[step - 1]
    assert efo[step] == efo[step - 1]
    assert np.isfinite(rows).all(), "filters must stay finite after a NaN sample"
    # and afterwards they are the filters that skipped that sample (Python does the same)
    kf_py, efo_py = _python_nonfinite(module, bad)[:2]
    assert relative_error(kf, kf_py) <= EXACT and relative_error(efo, efo_py) <= EXACT
    assert relative_error(split, kf) <= EXACT
    # init clears the status and the state
    assert np.array_equal(tail, [0.0, 0.0, 0.0, 0.0])


def _python_nonfinite(module, columns):
    n_in = len(module.INPUTS)
    kf, efo = module.KalmanFilter(), module.ExternalForceObserver()
    out = np.empty((len(columns), 4))
    for k, row in enumerate(columns.tolist()):
        out[k] = kf.step(*row), kf.status, efo.step(*row[n_in:]), efo.status
    return out[:, 0], out[:, 2], out[:, 1], out[:, 3], kf, efo


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_nonfinite_measurement_python(topo, value):
    module, n_in = topo.module, len(topo.module.INPUTS)
    columns = topo.case2[:600].copy()
    step = 400
    columns[step, n_in] = value
    kf, efo, kf_status, efo_status, kf_obj, efo_obj = _python_nonfinite(module, columns)
    flag = module.STATUS_MEASUREMENT
    for status in (kf_status, efo_status):
        assert np.all(status[:step] == 0) and np.all(status[step:] == flag)
    assert kf[step] == kf[step - 1] and efo[step] == efo[step - 1]
    assert np.isfinite(kf).all() and np.isfinite(efo).all()
    assert np.isfinite(kf_obj.x).all() and np.isfinite(efo_obj.xi).all()
    # update alone reports the same and leaves the state untouched
    probe = module.KalmanFilter()
    probe.x = kf_obj.x.copy()
    before = probe.x.copy()
    assert probe.update(*([value] * len(module.MEASURED))) == before[module._ESTIMATED_STATES[0]]
    assert np.array_equal(probe.x, before) and probe.status == flag
    kf_obj.reset()
    efo_obj.reset()
    assert kf_obj.status == 0 and efo_obj.status == 0
    assert not kf_obj.x.any() and not efo_obj.xi.any()


# --------------------------------------------------------------------------- instances

@pytest.mark.slow
def test_interleaved_instances_are_independent(topo):
    """Instance A on signal 1 and B on signal 2, called alternately, equal
    bitwise each run alone: the header keeps no hidden state. The signals have
    different lengths so that B runs on alone at the end."""
    one = topo.synthetic[:20_000]
    two = synthetic_columns(topo.module, topo.steps, n=15_000, seed=7)
    binary, _ = topo.binary("interleaved")
    main, _ = topo.binary("main")
    files = [topo.file("sig1", one), topo.file("sig2", two)]
    outs = [topo.workdir / f"inter_{tag}.bin" for tag in "AB"]
    run_binary(binary, *files, *outs)
    for f, inter in zip(files, outs):
        alone = topo.workdir / f"alone_{f.stem}.bin"
        run_binary(main, f, alone)
        a, b = read_rows(inter, 3), read_rows(alone, 3)
        assert a.shape == b.shape
        assert a.tobytes() == b.tobytes(), f"{f.stem}: interleaved run differs"


# --------------------------------------------------------------------------- hours of float

LONG_STEPS = 10_000_000        # about 2.8 hours at 1 kHz
LONG_WINDOW = 1_000_000


def _double_renames(p):
    """``#define`` lines that give every lower-case name the header declares
    (types, functions, constants) a ``_d`` suffix, so the double build can
    follow the float one in the same translation unit."""
    header = (GENERATED / p / f"{p}_observer.h").read_text()
    names = sorted(set(re.findall(rf"\b{p}_[a-z0-9_]*[a-z0-9_]\b", header)))
    return "".join(f"#define {n} {n}_d\n" for n in names)


def _undefine_macros(p):
    """``#undef`` lines for every macro the header defines (its guard, the real
    type, the precision's libm functions ...), so that it can be included again
    in another precision."""
    header = (GENERATED / p / f"{p}_observer.h").read_text()
    names = sorted(set(re.findall(rf"^[ \t]*#[ \t]*define[ \t]+({p.upper()}_\w+)", header,
                                  re.M)))
    return "".join(f"#undef {n}\n" for n in names)


def _long_run_source(harness):
    """Float and double observers side by side for LONG_STEPS steps, cycling over
    a periodic log; per window: max float-double difference (KF, EFO) and the
    sum of squared errors against the true force (double KF, float KF)."""
    p, ins, ys = harness.p, harness.inputs, harness.measured
    cols = len(harness.columns)
    renames = _double_renames(p)
    args = lambda r, names: "".join(f", ({r})row[{harness.columns.index(n)}]" for n in names)  # noqa: E731
    return f"""#include <stdio.h>
#include <stdlib.h>
#define {harness.P}_REAL float
#include "{p}_observer.h"
static float f_kf(void *kf, const double *row) {{ return {p}_kf_step(({p}_kf_t *)kf{args("float", ins + ys)}); }}
static float f_efo(void *efo, const double *row) {{ return {p}_efo_step(({p}_efo_t *)efo{args("float", ys)}); }}
static void f_init(void *kf, void *efo) {{ {p}_kf_init(({p}_kf_t *)kf); {p}_efo_init(({p}_efo_t *)efo); }}
static size_t f_sizes[2] = {{ sizeof({p}_kf_t), sizeof({p}_efo_t) }};
{_undefine_macros(p)}#define {harness.P}_REAL double
{renames}#include "{p}_observer.h"
int main(int argc, char **argv)
{{
    FILE *in, *out;
    long n_rows, k;
    double *rows;
    void *fkf = malloc(f_sizes[0]), *fefo = malloc(f_sizes[1]);
    {p}_kf_t dkf;
    {p}_efo_t defo;
    double stats[6] = {{0, 0, 0, 0, 0, 0}};
    if (argc != 4 || !fkf || !fefo) return 2;
    n_rows = atol(argv[3]);
    rows = (double *)malloc(sizeof(double) * (size_t)n_rows * {cols + 1});
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!rows || !in || !out) return 3;
    if (fread(rows, sizeof(double) * {cols + 1}, (size_t)n_rows, in) != (size_t)n_rows) return 4;
    f_init(fkf, fefo);
    {p}_kf_init(&dkf);
    {p}_efo_init(&defo);
    for (k = 0; k < {LONG_STEPS}L; ++k) {{
        const double *row = rows + (k % n_rows) * {cols + 1};
        const double force = row[{cols}];
        const double kf_f = (double)f_kf(fkf, row), efo_f = (double)f_efo(fefo, row);
        const double kf_d = {p}_kf_step(&dkf{args("double", ins + ys)});
        const double efo_d = {p}_efo_step(&defo{args("double", ys)});
        const double e_kf = kf_f > kf_d ? kf_f - kf_d : kf_d - kf_f;
        const double e_efo = efo_f > efo_d ? efo_f - efo_d : efo_d - efo_f;
        if (e_kf > stats[0]) stats[0] = e_kf;
        if (e_efo > stats[1]) stats[1] = e_efo;
        stats[2] += (kf_d - force) * (kf_d - force);
        stats[3] += (kf_f - force) * (kf_f - force);
        stats[4] += (efo_d - force) * (efo_d - force);
        stats[5] += (efo_f - force) * (efo_f - force);
        if ((k + 1) % {LONG_WINDOW} == 0) {{
            if (fwrite(stats, sizeof stats, 1, out) != 1) return 5;
            stats[0] = stats[1] = stats[2] = stats[3] = stats[4] = stats[5] = 0;
        }}
    }}
    free(rows); free(fkf); free(fefo);
    fclose(in);
    return fclose(out) == 0 ? 0 : 6;
}}
"""


@pytest.mark.slow
def test_float_over_hours_stays_within_the_bound(topo):
    """10^7 steps (2.8 h at 1 kHz) of a periodic realistic run in float and double.

    The log is one 100 s period of the synthetic run after its transient, so
    the double filters settle into a periodic steady state; the float
    error bound computed on one period (from zero state, transient included)
    then covers every later period. Asserted: the float-double difference
    stays within the bound in every window of 10^6 steps, does not grow,
    and the RMS errors against the true force are the same in the last
    window as in the second (no drift)."""
    module, steps = topo.module, topo.steps
    period = SYNTHETIC_STEPS
    full, force = synthetic_columns(module, steps, n=period + 20_000, with_force=True)
    columns, force = full[-period:], force[-period:]
    _, _, xs, xis = python_run(module, columns, record=True)
    bound_kf, bound_efo = float_error_bound(module, columns, xs, xis)
    binary, _ = compile_harness(_long_run_source(topo.harness), topo.workdir, "long",
                                topo.name, real="double")
    data = write_rows(topo.workdir / "long_in.bin", np.column_stack([columns, force]))
    out = topo.workdir / "long_out.bin"
    run_binary(binary, data, out, period, timeout=600)
    stats = np.fromfile(out, dtype=np.float64).reshape(-1, 6)
    assert stats.shape[0] == LONG_STEPS // LONG_WINDOW
    rms = np.sqrt(stats[:, 2:] / LONG_WINDOW)  # KF double, KF float, EFO double, EFO float
    report = (f"{topo.name}: 10^7 float steps, max |float - double| KF {stats[:, 0].max():.3g} N "
              f"(bound {bound_kf:.3g}), EFO {stats[:, 1].max():.3g} N (bound {bound_efo:.3g}); "
              f"RMS error vs true force, window 2 -> 10: KF {rms[1, 1]:.4f} -> {rms[-1, 1]:.4f} N, "
              f"EFO {rms[1, 3]:.4f} -> {rms[-1, 3]:.4f} N")
    print(report)
    assert np.all(stats[:, 0] <= bound_kf) and np.all(stats[:, 1] <= bound_efo), report
    assert stats[-1, 0] <= 1.5 * stats[1, 0] + 1e-9, report   # no growth
    assert stats[-1, 1] <= 1.5 * stats[1, 1] + 1e-9, report
    np.testing.assert_allclose(rms[-1, [0, 2]], rms[1, [0, 2]], rtol=1e-6)  # double: periodic
    np.testing.assert_allclose(rms[-1, [1, 3]], rms[1, [1, 3]], rtol=1e-2)  # float: no drift


# --------------------------------------------------------------------------- faults
#
# Adversarial sequences through the compiled headers (float and double) and the
# Python modules: the KF (fused and split), the EFO and the controller on the
# same rows. Each sequence is the paper's Case 2 with a window of bad values;
# after it every output must be finite, the status words must carry exactly
# the expected flags, and the estimates must be back near the clean run.

FAULT_ROWS = 600             # Case 2 samples per sequence
FAULT_AT, FAULT_LEN = 300, 20
RECOVERY_STEPS = 200         # after the window, estimates within RECOVERY_TOL of the clean run
RECOVERY_TOL = 0.5           # N (the clean estimates swing by about 50 N)

# the largest and smallest values each precision holds
EXTREMES = {"double": {"huge": np.finfo(np.float64).max, "tiny": 1e-300,
                       "denormal": float(np.nextafter(0.0, 1.0))},
            "float": {"huge": 3e38, "tiny": 1e-38, "denormal": 1e-45}}


def _parts(ctl_module):
    """How many filters a fault run steps: the KF, the split KF, the EFO and,
    when the topology has one, the controller."""
    return 3 if ctl_module is None else 4


def _fault_harness(harness, ctl_module):
    """Per row [inputs..., measured..., ref, poke]: init (init_from with the first
    row when argv[3] is "from"), then fused KF, split KF, EFO and controller
    steps (``ctl_module`` None: a topology without a controller, whose rows
    leave ``ref`` unread); ``poke`` != 0 first overwrites one state of the
    fused KF, the EFO and the controller with it (a corrupted state). Writes
    per row the outputs, the status words (one of each per filter) and every
    state."""
    p, P, ins, ys = harness.p, harness.P, harness.inputs, harness.measured
    n_col = len(harness.columns) + 2
    parts = _parts(ctl_module)
    n_ctl = 0 if ctl_module is None else len(ctl_module.IMP_A) + len(ctl_module.LOOP_A)
    width = f"({2 * parts} + 2 * {P}_N_STATES + {len(ys)} * EFO_ORDER + {n_ctl})"
    locals_ = "".join(f"        const {p}_real v_{n} = ({p}_real)row[{i}];\n"
                      for i, n in enumerate(harness.columns))
    args = lambda names: "".join(f", v_{n}" for n in names)  # noqa: E731
    ctl = ctl_module is not None
    pick = lambda text: text if ctl else ""  # noqa: E731
    ctl_states = "" if not ctl else (
        f"        for (i = 0; i < {len(ctl_module.IMP_A)}; ++i) res[k++] = (double)ctl.zi[i];\n"
        f"        for (i = 0; i < {len(ctl_module.LOOP_A)}; ++i) res[k++] = (double)ctl.zc[i];")
    return f"""#include <stdio.h>
#include <string.h>
#include "{p}_observer.h"
{pick(f'#include "{p}_control.h"')}
#define N_COL {n_col}
#define EFO_ORDER ((int)(sizeof(((({p}_efo_t *)0)->xi[0])) / sizeof({p}_real)))
int main(int argc, char **argv)
{{
    FILE *in, *out;
    double row[N_COL], res[{width}];
    {p}_kf_t kf, split;
    {p}_efo_t efo;
{pick(f"    {p}_ctl_t ctl;")}
    int first = 1;
    if (argc != 4) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {p}_kf_init(&kf);
    {p}_kf_init(&split);
    {p}_efo_init(&efo);
{pick(f"    {p}_ctl_init(&ctl, {P}_CTL_IMPEDANCE, {P}_CTL_LOW_M_G, {P}_CTL_LOW_B_G, {P}_CTL_LOW_K_G);")}
    while (fread(row, sizeof row[0], N_COL, in) == N_COL) {{
{locals_}{pick(f"        const {p}_real ref = ({p}_real)row[N_COL - 2];")}
        const {p}_real poke = ({p}_real)row[N_COL - 1];
        int i, j, k = {2 * parts};
        if (first && strcmp(argv[3], "from") == 0) {{
            {p}_kf_init_from(&kf{args(ys)});
            {p}_kf_init_from(&split{args(ys)});
            {p}_efo_init_from(&efo{args(ys)});
{pick(f"            {p}_ctl_rest_from(&ctl{args(ys)});")}
        }}
        first = 0;
        if (poke != ({p}_real)0) {{
            kf.x[0] = poke;
            efo.xi[0][0] = poke;
{pick("            ctl.zc[0] = poke;")}
        }}
        res[0] = (double){p}_kf_step(&kf{args(ins + ys)});
        res[1] = (double){p}_kf_update(&split{args(ys)});
        {p}_kf_predict(&split{args(ins)});
        res[2] = (double){p}_efo_step(&efo{args(ys)});
{pick(f"        res[3] = (double){p}_ctl_step(&ctl, ref{args(ys)});")}
        res[{parts}] = (double)kf.status;
        res[{parts + 1}] = (double)split.status;
        res[{parts + 2}] = (double)efo.status;
{pick("        res[7] = (double)ctl.status;")}
        for (i = 0; i < {P}_N_STATES; ++i) res[k++] = (double)kf.x[i];
        for (i = 0; i < {P}_N_STATES; ++i) res[k++] = (double)split.x[i];
        for (i = 0; i < {len(ys)}; ++i)
            for (j = 0; j < EFO_ORDER; ++j) res[k++] = (double)efo.xi[i][j];
{ctl_states}
        if (fwrite(res, sizeof res[0], (size_t)k, out) != (size_t)k) return 4;
    }}
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""


def _python_faults(module, ctl_module, rows, start):
    """The Python twins on the same rows as the fault harness; same columns out
    (the states after each row)."""
    n_in, n_y = len(module.INPUTS), len(module.MEASURED)
    kf, split = module.KalmanFilter(), module.KalmanFilter()
    efo = module.ExternalForceObserver()
    ctl = None if ctl_module is None else ctl_module.Controller(
        "impedance", *ctl_module.IMPEDANCES["low"])
    filters = (kf, split, efo)
    if start == "from":
        for filt in filters:
            filt.init_from(*rows[0, n_in:n_in + n_y])
        if ctl is not None:
            ctl.rest_from(*rows[0, n_in:n_in + n_y])
    out = []
    for row in rows.tolist():
        u, y, ref, poke = row[:n_in], row[n_in:n_in + n_y], row[-2], row[-1]
        if poke != 0:
            kf.x[0] = efo.xi[0, 0] = poke
            if ctl is not None:
                ctl.zc[0] = poke
        res = [kf.step(*u, *y), split.update(*y)]
        split.predict(*u)
        res.append(efo.step(*y))
        if ctl is not None:
            res.append(ctl.step(ref, *y))
        res += [f.status for f in filters] + ([] if ctl is None else [ctl.status])
        states = [kf.x, split.x, efo.xi.ravel()] + ([] if ctl is None else [ctl.zi, ctl.zc])
        out.append(np.concatenate([res, *states]))
    return np.array(out)


def _sequence(topo, kind, real):
    """(rows, expected flags (KF, split KF, EFO and the controller when the
    topology has one)) for one adversarial sequence; the window is rows
    FAULT_AT.. FAULT_AT+FAULT_LEN."""
    rows, expected = _sequence_of_four(topo, kind, real)
    return rows, expected[:topo.parts]


def _sequence_of_four(topo, kind, real):
    """``_sequence`` with the controller's flags always last."""
    m = topo.module
    n_in, n_y = len(m.INPUTS), len(m.MEASURED)
    ext = EXTREMES[real]
    rows = np.column_stack([topo.case2[:FAULT_ROWS], np.zeros(FAULT_ROWS), np.zeros(FAULT_ROWS)])
    w = slice(FAULT_AT, FAULT_AT + FAULT_LEN)
    y0, u0, ref, poke = n_in, 0, n_in + n_y, n_in + n_y + 1
    M, I, R, S = m.STATUS_MEASUREMENT, m.STATUS_INPUT, m.STATUS_RANGE, m.STATUS_STATE
    Ci, Cr, Cs = 1, 4, 8   # controller: invalid, range, state
    alternate = np.where(np.arange(FAULT_LEN) % 2 == 0, 1.0, -1.0)[:, None]
    if kind == "huge measurement":
        rows[w, y0] = ext["huge"]
        return rows, (R, R, R, Cr)
    if kind == "huge negative measurement":
        rows[w, n_in:n_in + n_y] = -ext["huge"]
        return rows, (R, R, R, Cr)
    if kind == "just beyond the limit":
        rows[w, y0] = m.LIMITS[0] * (1 + 1e-6)
        return rows, (R, R, R, Cr)
    if kind == "alternating at the limit":   # accepted: within the limits is valid
        rows[w, n_in:n_in + n_y] = alternate * m.LIMITS
        return rows, (0, 0, 0, 0)
    if kind in ("tiny", "denormal"):          # valid, if wrong, samples and inputs
        rows[w, :n_in + n_y] = ext[kind]
        return rows, (0, 0, 0, 0)
    if kind == "huge input":                  # the prediction overflows or leaves its bounds
        rows[w, u0] = ext["huge"]
        return rows, (S, S, 0, 0)
    if kind == "huge alternating input":
        rows[w, u0] = alternate[:, 0] * ext["huge"]
        return rows, (S, S, 0, 0)
    if kind == "NaN burst":
        rows[w, y0] = np.nan
        rows[w, u0] = np.nan
        return rows, (M | I, M | I, M, Ci)
    if kind == "inf":
        rows[w, y0 + n_y - 1] = np.inf
        rows[w, u0] = -np.inf
        rows[w, ref] = np.inf
        return rows, (M | I, M | I, M, Ci)
    if kind == "huge reference":
        rows[w, ref] = ext["huge"]
        return rows, (0, 0, 0, Cr)
    if kind in ("corrupted state NaN", "corrupted state huge"):
        rows[FAULT_AT, poke] = np.nan if kind.endswith("NaN") else ext["huge"]
        return rows, (S, 0, S, Cs)
    raise ValueError(kind)


FAULT_KINDS = ["huge measurement", "huge negative measurement", "just beyond the limit",
               "alternating at the limit", "tiny", "denormal", "huge input",
               "huge alternating input", "NaN burst", "inf", "huge reference",
               "corrupted state NaN", "corrupted state huge"]


def _fault_run(topo, rows, real, start, tag):
    ctl_module = topo.ctl_module
    key = ("faults", real)
    if key not in topo._binaries:
        topo._binaries[key] = compile_harness(_fault_harness(topo.harness, ctl_module),
                                              topo.workdir, f"faults_{real}", topo.name,
                                              real=real)
    binary, stderr = topo._binaries[key]
    assert stderr.strip() == "", stderr
    out = topo.workdir / f"faults_{tag}.bin"
    run_binary(binary, topo.file(f"faults_in_{tag}", rows), out, start)
    n_ctl = 0 if ctl_module is None else len(ctl_module.IMP_A) + len(ctl_module.LOOP_A)
    width = 2 * topo.parts + 2 * len(topo.module.STATES) + topo.module.EFO_BOUND.size + n_ctl
    # a state corrupted behind the module's back may warn on its way to the restart
    corrupted = "ignore" if rows[:, -1].any() else "warn"
    with np.errstate(over=corrupted, invalid=corrupted):
        python = _python_faults(topo.module, ctl_module, rows, start)
    return read_rows(out, width), python


def _check_faults(c, expected, clean, what):
    """Finite outputs and states, exactly the expected flags from the window on,
    and the estimates back near the clean run RECOVERY_STEPS after it (one
    flag per filter: its outputs, then its status words, lead the rows)."""
    assert np.isfinite(c).all(), f"{what}: non-finite output or state"
    status = _status(c, len(expected))
    assert not status[:FAULT_AT].any(), f"{what}: flags before the fault"
    for j, flag in enumerate(expected):
        assert set(status[FAULT_AT:, j]) == {float(flag)}, (what, j, set(status[FAULT_AT:, j]))
    after = FAULT_AT + FAULT_LEN + RECOVERY_STEPS
    gap = np.abs(c[after:, :3] - clean[after:, :3]).max(axis=0)
    assert (gap <= RECOVERY_TOL).all(), f"{what}: KF, split, EFO {gap} N off the clean run"


def _status(rows, parts):
    """The status words of a fault run's rows (``parts`` filters)."""
    return rows[:, parts:2 * parts]


def _python_clean(topo, ctl_module):
    key = ("python faults", "clean")
    if key not in topo._binaries:
        rows = np.column_stack([topo.case2[:FAULT_ROWS], np.zeros((FAULT_ROWS, 2))])
        topo._binaries[key] = _python_faults(topo.module, ctl_module, rows, "zero")
    return topo._binaries[key]


@pytest.mark.slow
@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_adversarial_sequences(topo, kind, real):
    rows, expected = _sequence(topo, kind, real)
    clean_rows = np.column_stack([topo.case2[:FAULT_ROWS], np.zeros((FAULT_ROWS, 2))])
    tag = f"{real}_{FAULT_KINDS.index(kind)}"
    c, py = _fault_run(topo, rows, real, "zero", tag)
    clean, _ = _fault_run(topo, clean_rows, real, "zero", f"{real}_clean")
    _check_faults(c, expected, clean, f"{topo.name} C {real} {kind}")
    if real == "double":
        # the Python twin does the same, flag for flag and to rounding
        py_clean = _python_clean(topo, topo.ctl_module)
        _check_faults(py, expected, py_clean, f"{topo.name} Python {kind}")
        assert relative_error(py[:, :topo.parts], c[:, :topo.parts]) <= 1e-9


@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_adversarial_sequences_python(topo, kind):
    """The Python modules alone (quick): finite, flagged, recovered."""
    rows, expected = _sequence(topo, kind, "double")
    ctl_module = topo.ctl_module
    clean = _python_clean(topo, ctl_module)
    # no warnings: every overflow an argument causes is the module's to catch
    # (underflow is harmless and silent; a state corrupted behind the module's
    # back may warn on its way to the restart)
    strict = "ignore" if kind.startswith("corrupted") else "raise"
    with np.errstate(over=strict, invalid=strict, divide=strict):
        py = _python_faults(topo.module, ctl_module, rows, "zero")
    _check_faults(py, expected, clean, f"{topo.name} Python {kind}")


# --------------------------------------------------------------------------- init_from

BOOT_ANGLE = 3.0             # rad of the first measured coordinate at boot


def _constant_rows(module, y, n=400):
    """n rows of zero input and constant samples y (ref 0, no poke)."""
    return np.tile(np.concatenate([np.zeros(len(module.INPUTS)), y, [0.0, 0.0]]), (n, 1))


def _boot_sample(module, deflection=0.0):
    """The samples at boot: BOOT_ANGLE on the first coordinate, ``deflection``
    on the second."""
    y = np.zeros(len(module.MEASURED))
    y[0] = BOOT_ANGLE
    if len(y) > 1:
        y[1] = deflection
    return y


def _rest(topo):
    """``(samples, force)`` of the model at rest under zero input with BOOT_ANGLE
    on the first measured coordinate: a state ``x`` with ``A x = 0`` (no
    external force when the model has such a rest: the paper's relaxed spring;
    else the force that holds it, as for an arm whose motor is free to turn
    only with its spring relaxed, so its weight must be held)."""
    model, module = topo.actuator.model, topo.module
    _, sv, vt = np.linalg.svd(model.A)
    rest = vt[np.sum(sv > 1e-9 * sv.max()):].T
    est = module._ESTIMATED_STATES[0]
    _, fv, ft = np.linalg.svd(rest[est:est + 1])
    unforced = rest @ ft[np.sum(fv > 1e-9):].T
    for basis in (unforced, rest):
        first = module.C[0] @ basis
        if basis.size and np.abs(first).max() > 1e-9:
            j = int(np.argmax(np.abs(first)))
            x = basis[:, j] * BOOT_ANGLE / first[j]
            return module.C @ x, float(x[est])
    raise AssertionError(f"{topo.name}: no rest state moves the first measured coordinate")


def _assert_a_boot_transient(topo, spurious):
    """Started from zero, the KF is off the rest by at least 4 times the study's
    force amplitude and the EFO by 0.4 times (the paper's RFSEA: 200 N, 20 N):
    the spurious force init_from avoids."""
    from rfsea_gen.simulate import default_cases
    control = topo.actuator.topology.control
    named = control is not None and control.stage is not None
    scale = default_cases(topo.actuator.observers, named)["paper-2"].force_amplitude
    assert spurious[0] > 4 * scale and spurious[2] > 0.4 * scale, (spurious, scale)


@pytest.mark.parametrize("start", ["from", "zero"])
def test_init_from_gives_no_spurious_force_python(topo, start):
    """Booted at rest at 3 rad with zero input, init_from gives no spurious force
    at all (the rest's own force, none for the paper's relaxed spring); init
    (zero state) gives many times the study's force (the KF's gain from the
    angle)."""
    ctl_module = topo.ctl_module
    y, force = _rest(topo)
    rows = _constant_rows(topo.module, y)
    out = _python_faults(topo.module, ctl_module, rows, start)
    spurious = np.abs(out[:, :3] - force).max(axis=0)   # KF, split KF, EFO
    print(f"{topo.name} Python, {start}: spurious force at {BOOT_ANGLE} rad: KF {spurious[0]:.3g} N, "
          f"EFO {spurious[2]:.3g} N")
    if start == "from":
        assert spurious.max() <= 1e-9, spurious
        assert not _status(out, topo.parts).any()
    else:
        _assert_a_boot_transient(topo, spurious)


def test_init_from_is_the_fixed_point_python(topo):
    """For constant samples and zero input, init_from is where the filters stay;
    the KF's estimate there is the static force to within 1 %, the EFO's is it."""
    m = topo.module
    step = topo.steps[m.MEASURED[-1]]
    y = _boot_sample(m, deflection=100 * step)   # a loaded spring, 100 counts
    kf, efo = m.KalmanFilter(), m.ExternalForceObserver()
    kf.init_from(*y)
    efo.init_from(*y)
    x0, xi0 = kf.x.copy(), efo.xi.copy()
    estimates = np.array([(kf.step(*np.zeros(len(m.INPUTS)), *y), efo.step(*y))
                          for _ in range(200)])
    scale = np.abs(x0) + 1e-300
    assert np.all(np.abs(kf.x - x0) <= 1e-9 * scale + 1e-12), (kf.x, x0)
    assert np.allclose(efo.xi, xi0, rtol=1e-12, atol=1e-12 * np.abs(y).max())
    static = float(topo.actuator.observers.efo.static_row @ y)
    assert static != 0
    assert np.allclose(estimates[:, 1], static, rtol=1e-9)
    assert np.allclose(estimates[:, 0], estimates[0, 0], rtol=1e-9)
    assert abs(estimates[0, 0] - static) <= 0.01 * abs(static), (estimates[0, 0], static)


@pytest.mark.parametrize("bad", [np.nan, np.inf, "beyond"])
def test_init_from_refuses_bad_samples_python(topo, bad):
    m = topo.module
    y = _boot_sample(m)
    y[0] = m.LIMITS[0] * 2 if bad == "beyond" else bad
    flag = m.STATUS_RANGE if bad == "beyond" else m.STATUS_MEASUREMENT
    for filt in (m.KalmanFilter(), m.ExternalForceObserver()):
        filt.init_from(*y)
        assert filt.status == flag
        state = filt.x if hasattr(filt, "x") else filt.xi
        assert not state.any()


@pytest.mark.slow
@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("start", ["from", "zero"])
def test_init_from_gives_no_spurious_force_c(topo, start, real):
    y, force = _rest(topo)
    c, py = _fault_run(topo, _constant_rows(topo.module, y), real, start, f"boot_{start}_{real}")
    spurious = np.abs(c[:, :3] - force).max(axis=0)
    print(f"{topo.name} C {real}, {start}: spurious force at {BOOT_ANGLE} rad: KF "
          f"{spurious[0]:.3g} N, EFO {spurious[2]:.3g} N")
    if start == "from":
        assert spurious.max() <= (1e-9 if real == "double" else 1e-3), spurious
        assert not _status(c, topo.parts).any()
        # the loaded spring too: C at rest where Python is
        y = _boot_sample(topo.module, deflection=100 * topo.steps[topo.module.MEASURED[-1]])
        loaded, py_loaded = _fault_run(topo, _constant_rows(topo.module, y), real, start,
                                       f"boot_loaded_{real}")
        # float: the KF's large gains on the rounded angle make it jitter by ~1e-4 N
        tol = 1e-12 if real == "double" else 1e-4
        assert relative_error(loaded[:, :3], py_loaded[:, :3]) <= tol
    else:
        _assert_a_boot_transient(topo, spurious)
        assert relative_error(c[:, :3], py[:, :3]) <= (1e-12 if real == "double" else 1e-5)
