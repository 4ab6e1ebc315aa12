"""Shared test helpers (not a test module: nothing here is collected).

* the paths: ``ROOT``, ``DERIVE`` (the shipped topology files), ``SHIPPED``
  (their names), ``GENERATED`` (the committed generated code), and
  :func:`generated_module`, which imports a generated Python module by path;
* :func:`same`: symbolic equality of a sympy expression and a text;
* the toolchain: :func:`tool`, :func:`compiler`, :func:`run`;
* the C harness that drives a generated observer header (:class:`Harness`,
  :func:`compile_harness`, :func:`run_binary`, :func:`read_rows`) and the
  signals it is fed (:func:`case2_columns`, :func:`synthetic_columns`), with
  the Python module's reference run (:func:`python_run`) and the error
  measure (:func:`relative_error`).

A missing toolchain skips the test with the reason, unless
``RFSEA_REQUIRE_TOOLCHAINS=1`` (set by CI), which turns the skip into a failure.

The C harnesses are written from the generated module's ``INPUTS`` and
``MEASURED`` tuples, so the argument lists follow the topology's declaration
order: ``_kf_step(kf, inputs..., measured...)``, ``_kf_update(kf,
measured...)``, ``_kf_predict(kf, inputs...)``, ``_efo_step(efo,
measured...)``. They read rows of doubles (inputs then measured columns) from
a binary file and write rows of doubles.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

__all__ = ["ROOT", "DERIVE", "GENERATED", "SHIPPED", "NONLINEAR", "WARNINGS", "LANGUAGES", "SYNTHETIC_STEPS",
           "generated_module", "same", "tool", "compiler", "run", "Harness", "compile_harness",
           "run_binary", "read_rows", "write_rows", "relative_error", "python_run",
           "case2_columns", "synthetic_columns", "integer_harness", "integer_efo_harness"]

ROOT = Path(__file__).resolve().parent.parent
DERIVE = ROOT / "derive"
#: topologies written fresh for the tests, each with hand-derived references
FRESH = ROOT / "tests" / "data" / "topologies"
GENERATED = ROOT / "generated"
SHIPPED = sorted(p.stem for p in DERIVE.glob("*.toml"))
#: the shipped topologies of Park, Paine & Oh's paper (the RFSEA and its FSEA
#: variant): tests of the paper's facts (its coordinates x_s, x_l, its cases
#: with the rfsea as plant) run on these; every other test runs on SHIPPED
PAPER = ("fsea", "rfsea", "rfsea_twomass")
#: the shipped topologies whose model is nonlinear (as their committed context
#: JSON says: read without deriving, at collection)
NONLINEAR = [n for n in SHIPPED if '"linear": false' in
             (GENERATED / n / f"{n}_context.json").read_text()]

# host builds of a header: zero warnings, as C99 and as C++11
WARNINGS = ["-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wshadow", "-Wconversion",
            "-Wdouble-promotion"]
LANGUAGES = {"c": ["-std=c99"], "c++": ["-x", "c++", "-std=c++11"]}
SYNTHETIC_STEPS = 100_000


def generated_module(name, kind="observer"):
    """Import generated/<name>/<name>_<kind>.py by path (no sys.path changes)."""
    path = GENERATED / name / f"{name}_{kind}.py"
    spec = importlib.util.spec_from_file_location(f"generated_{name}_{kind}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- symbolic


def same(expr, text):
    """``expr`` (a sympy expression or matrix) equals the expression ``text``,
    read in ``expr``'s own symbols (so their assumptions do not matter)."""
    symbols = {s.name: s for s in expr.free_symbols}
    other = sp.sympify(text, locals=symbols)
    if isinstance(expr, sp.MatrixBase):
        other = sp.Matrix(other)
        return expr.shape == other.shape and sp.simplify(expr - other).is_zero_matrix is True
    return sp.simplify(expr - other) == 0


# --------------------------------------------------------------------------- toolchain


def _missing(message):
    if os.environ.get("RFSEA_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(message + "; RFSEA_REQUIRE_TOOLCHAINS=1 requires it")
    pytest.skip(message)


def tool(name):
    """The path of a program, or skip (fail under RFSEA_REQUIRE_TOOLCHAINS=1)."""
    path = shutil.which(name)
    if path is None:
        _missing(f"{name} not found (Debian: see .ci/run for the packages)")
    return path


def compiler(language="c"):
    """The host C (``cc``, ``gcc``, ``clang``) or C++ (``c++``, ``g++``, ``clang++``)
    compiler; $CC / $CXX win."""
    env, names = (("CC", ("cc", "gcc", "clang")) if language == "c"
                  else ("CXX", ("c++", "g++", "clang++")))
    for name in (os.environ.get(env), *names):
        if name and shutil.which(name):
            return shutil.which(name)
    _missing(f"no {language} compiler found ({', '.join(names)})")


def run(cmd, **kw):
    """Run ``cmd``; assert it succeeds, with its output in the message."""
    cmd = [str(c) for c in cmd]
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert proc.returncode == 0, (f"{' '.join(cmd)} exited {proc.returncode}\n"
                                  f"{proc.stdout}\n{proc.stderr}")
    return proc


# --------------------------------------------------------------------------- C harness


class Harness:
    """C sources for one topology, written from the module's argument names."""

    def __init__(self, name, module):
        self.p, self.P = name, name.upper()
        self.inputs, self.measured = list(module.INPUTS), list(module.MEASURED)
        self.columns = self.inputs + self.measured

    def _locals(self, row="row", indent="        "):
        """``const p_real v_<name> = (p_real)row[i];`` for every column."""
        return "".join(f"{indent}const {self.p}_real v_{n} = ({self.p}_real){row}[{i}];\n"
                       for i, n in enumerate(self.columns))

    def _args(self, names):
        return "".join(f", v_{n}" for n in names)

    def _head(self):
        return (f'#include <stdio.h>\n#include "{self.p}_observer.h"\n'
                f"#define N_COL {len(self.columns)}\n")

    def _one_run(self, declarations, per_row, after=""):
        """``main`` over one input and one output file: fused and split KF
        (``kf``, ``split``) and EFO (``efo``) initialised, then ``per_row`` for
        every row (its columns as locals ``v_<name>``), then ``after``."""
        p = self.p
        return self._head() + f"""
int main(int argc, char **argv)
{{
    FILE *in, *out;
{declarations}    {p}_kf_t kf, split;
    {p}_efo_t efo;
    if (argc != 3) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {p}_kf_init(&kf);
    {p}_kf_init(&split);
    {p}_efo_init(&efo);
    while (fread(row, sizeof row[0], N_COL, in) == N_COL) {{
{self._locals()}{per_row}    }}
{after}    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""

    def _steps(self, tag="", indent="        "):
        """One row of main(): fused KF step, EFO step, split update-then-predict
        KF, on the instances ``kf<tag>``, ``efo<tag>``, ``split<tag>``, written
        to ``out<tag>``."""
        p, ins, ys = self.p, self.inputs, self.measured
        lines = [f"res[0] = (double){p}_kf_step(&kf{tag}{self._args(ins + ys)});",
                 f"res[1] = (double){p}_efo_step(&efo{tag}{self._args(ys)});",
                 f"res[2] = (double){p}_kf_update(&split{tag}{self._args(ys)});",
                 f"{p}_kf_predict(&split{tag}{self._args(ins)});",
                 f"if (fwrite(res, sizeof res[0], 3, out{tag}) != 3) return 4;"]
        return "".join(f"{indent}{line}\n" for line in lines)

    def main(self):
        """Per sample: fused KF step, EFO step, split update-then-predict KF."""
        return self._one_run("    double row[N_COL], res[3];\n", self._steps())

    def nonfinite(self):
        """Per sample: estimates and status of fused KF, split KF and EFO, and
        the split filter's state after update; then, after init, the three
        status words and the sum of |state|."""
        p, P, ins, ys = self.p, self.P, self.inputs, self.measured
        return self._one_run(f"    double row[N_COL], res[6 + {P}_N_STATES], tail[4];\n"
                             "    int i;\n", f"""\
        res[0] = (double){p}_kf_step(&kf{self._args(ins + ys)});
        res[1] = (double)kf.status;
        res[2] = (double){p}_kf_update(&split{self._args(ys)});
        res[3] = (double)split.status;
        for (i = 0; i < {P}_N_STATES; ++i) res[6 + i] = (double)split.x[i];
        {p}_kf_predict(&split{self._args(ins)});
        res[4] = (double){p}_efo_step(&efo{self._args(ys)});
        res[5] = (double)efo.status;
        if (fwrite(res, sizeof res[0], 6 + {P}_N_STATES, out) != 6 + {P}_N_STATES) return 4;
""", f"""\
    {p}_kf_init(&kf);
    {p}_kf_init(&split);
    {p}_efo_init(&efo);
    tail[0] = (double)kf.status;
    tail[1] = (double)split.status;
    tail[2] = (double)efo.status;
    tail[3] = 0.0;
    for (i = 0; i < {P}_N_STATES; ++i) tail[3] += (double)kf.x[i] * (double)kf.x[i];
    for (i = 0; i < {len(ys)}; ++i) {{
        int j;
        for (j = 0; j < (int)(sizeof efo.xi[0] / sizeof efo.xi[0][0]); ++j)
            tail[3] += (double)efo.xi[i][j] * (double)efo.xi[i][j];
    }}
    if (fwrite(tail, sizeof tail[0], 4, out) != 4) return 4;
""")

    def interleaved(self):
        """Instances A (file 1) and B (file 2), called alternately; rows as in main()."""
        p = self.p

        def one(tag, row):
            return self._locals(row, " " * 12) + self._steps(tag, " " * 12)

        return self._head() + f"""
int main(int argc, char **argv)
{{
    FILE *inA, *inB, *outA, *outB;
    double rowA[N_COL], rowB[N_COL], res[3];
    {p}_kf_t kfA, kfB, splitA, splitB;
    {p}_efo_t efoA, efoB;
    if (argc != 5) return 2;
    inA = fopen(argv[1], "rb");
    inB = fopen(argv[2], "rb");
    outA = fopen(argv[3], "wb");
    outB = fopen(argv[4], "wb");
    if (!inA || !inB || !outA || !outB) return 3;
    {p}_kf_init(&kfA);
    {p}_kf_init(&kfB);
    {p}_kf_init(&splitA);
    {p}_kf_init(&splitB);
    {p}_efo_init(&efoA);
    {p}_efo_init(&efoB);
    for (;;) {{
        const int gotA = fread(rowA, sizeof rowA[0], N_COL, inA) == N_COL;
        const int gotB = fread(rowB, sizeof rowB[0], N_COL, inB) == N_COL;
        if (!gotA && !gotB) break;
        if (gotA) {{
{one("A", "rowA")}        }}
        if (gotB) {{
{one("B", "rowB")}        }}
    }}
    fclose(inA);
    fclose(inB);
    fclose(outA);
    return fclose(outB) == 0 ? 0 : 5;
}}
"""


def compile_harness(source, workdir, stem, name, language="c", real="double", cc=None,
                    flags=("-O2",)):
    """Compile a harness for topology ``name`` with :data:`WARNINGS` (and ``flags``,
    by default ``-O2``) into ``workdir``; ``cc`` replaces the host compiler (a
    cross compiler). Returns (binary, compiler stderr)."""
    cc = cc or compiler(language)
    src = workdir / f"{stem}.c"
    src.write_text(source)
    binary = workdir / f"{stem}_{language.replace('+', 'x')}_{real}"
    defines = [] if real == "double" else [f"-D{name.upper()}_REAL={real}"]
    proc = run([cc, *LANGUAGES[language], *flags, *WARNINGS, *defines, "-I", GENERATED / name,
                src, "-o", binary])
    return binary, proc.stderr


def run_binary(binary, *files, runner=(), timeout=60, **kw):
    """Run a harness on its files (``runner``: an emulator such as qemu-arm)."""
    run([*runner, binary, *files], timeout=timeout, **kw)


def write_rows(path, columns):
    """Rows of doubles, as the harnesses read them; returns ``path``."""
    np.ascontiguousarray(columns, dtype=np.float64).tofile(path)
    return path


def read_rows(path, width):
    return np.fromfile(path, dtype=np.float64).reshape(-1, width)


# --------------------------------------------------------------------------- signals


def relative_error(a, b):
    """``max|a - b| / max|b|`` over a whole run."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def python_run(module, columns, record=False):
    """The module's classes sample by sample; columns = [inputs..., measured...].

    Returns (kf estimates, efo estimates) and, with record, the KF state
    x[k|k-1] and EFO filter state before each step.
    """
    n_in = len(module.INPUTS)
    kf, efo = module.KalmanFilter(), module.ExternalForceObserver()
    n = columns.shape[0]
    out = np.empty((n, 2))
    xs = np.empty((n, kf.x.size)) if record else None
    xis = np.empty((n,) + efo.xi.shape) if record else None
    rows = columns.tolist()
    for k, row in enumerate(rows):
        if record:
            xs[k], xis[k] = kf.x, efo.xi
        out[k, 0] = kf.step(*row)
        out[k, 1] = efo.step(*row[n_in:])
    return out[:, 0], out[:, 1], xs, xis


def case2_columns(actuator):
    """Columns [inputs..., measured...] of the paper's Case 2 (3001 quantised
    samples) on the actuator's own model; every input column is Case 2's
    motor torque."""
    from rfsea_gen.simulate import CASES, simulate

    case = CASES["paper-2"]
    result = simulate(actuator.observers, actuator.model, case)
    torque = case.torque(result.t)
    return np.column_stack([torque] * len(actuator.model.inputs) + [result.measurements])


def synthetic_columns(module, steps, n=SYNTHETIC_STEPS, seed=0, with_force=False):
    """A long realistic run: the module's own discrete model (exact for a
    force held over each sample) driven by a force of sinusoids (50 N at
    1 Hz, 10 N at 3.7 Hz) and a motor torque like Case 2's (0.0552 N m at
    8 Hz), sampled with the encoders' quantisation ``steps`` (name -> step).
    It is a code-equivalence signal, so the plant being the observer's own
    model is no concern. (A slow torque component would make the free motor
    angle wander to hundreds of rad, and the float error grows with
    |theta_m|; see test_codegen.float_error_bound.)"""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, 3)
    t = np.arange(n) * module.TS
    force = 50 * np.sin(2 * np.pi * t + phase[0]) + 10 * np.sin(2 * np.pi * 3.7 * t + phase[1])
    torque = 0.0552 * np.sin(2 * np.pi * 8 * t + phase[2])
    u = np.tile(torque[:, None], (1, len(module.INPUTS)))
    est = module._ESTIMATED_STATES[0]
    x = np.zeros(module.AD.shape[0])
    y = np.empty((n, len(module.MEASURED)))
    for k in range(n):
        x[est] = force[k]
        y[k] = module.C @ x
        x = module.AD @ x + module.BD @ u[k]
    q = np.array([steps[name] for name in module.MEASURED])
    columns = np.column_stack([u, np.round(y / q) * q])
    return (columns, force) if with_force else columns


def math_blocks(report):
    """How many formulas the report has."""
    return sum(kind == "math" for s in report.sections for kind, _ in s.blocks)


@contextlib.contextmanager
def time_limit(seconds):
    """Fail (with TimeoutError) work that runs far beyond any real input: a hang
    guard, not a timing assertion (SIGALRM, so the main thread only)."""
    def fire(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


# --------------------------------------------------------------------------- integer header


def integer_harness(name, inputs, measured, n_states):
    """C source driving ``<name>_observer_q.h``: ``prog in out mode`` reads rows
    of int32 (inputs..., measured counts...), with mode ``init`` starts with
    ``<name>_kfq_init_from`` at the first row's counts (``zero``: ``_kfq_init``),
    steps every row and writes per row the estimate, the status and the state
    (int32 each)."""
    columns = list(inputs) + list(measured)
    args = "".join(f", row[{i}]" for i in range(len(columns)))
    counts = "".join(f", row[{len(inputs) + i}]" for i in range(len(measured)))
    width = 2 + n_states
    return f"""#include <stdio.h>
#include <string.h>
#include "{name}_observer_q.h"

int main(int argc, char **argv)
{{
    FILE *in, *out;
    int32_t row[{len(columns)}], res[{width}];
    {name}_kfq_t kf;
    int first = 1, i;
    if (argc != 4) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {name}_kfq_init(&kf);
    while (fread(row, sizeof row[0], {len(columns)}, in) == {len(columns)}) {{
        if (first && strcmp(argv[3], "init") == 0) {{
            {name}_kfq_init_from(&kf{counts});
        }}
        first = 0;
        res[0] = {name}_kfq_step(&kf{args});
        res[1] = (int32_t)kf.status;
        for (i = 0; i < {n_states}; i++) res[2 + i] = kf.x[i];
        if (fwrite(res, sizeof res[0], {width}, out) != {width}) return 4;
    }}
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""


def integer_efo_harness(name, measured, n_states):
    """C source driving ``<name>_efoq_step`` as :func:`integer_harness` drives the
    Kalman filter: rows of int32 measured counts, mode ``init`` or ``zero``; per
    row the estimate, the status and the Q filter states (int32 each)."""
    args = "".join(f", row[{i}]" for i in range(len(measured)))
    width = 2 + n_states
    return f"""#include <stdio.h>
#include <string.h>
#include "{name}_observer_q.h"

int main(int argc, char **argv)
{{
    FILE *in, *out;
    int32_t row[{len(measured)}], res[{width}];
    {name}_efoq_t efo;
    int first = 1, i;
    if (argc != 4) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out) return 3;
    {name}_efoq_init(&efo);
    while (fread(row, sizeof row[0], {len(measured)}, in) == {len(measured)}) {{
        if (first && strcmp(argv[3], "init") == 0) {{
            {name}_efoq_init_from(&efo{args});
        }}
        first = 0;
        res[0] = {name}_efoq_step(&efo{args});
        res[1] = (int32_t)efo.status;
        for (i = 0; i < {n_states}; i++) res[2 + i] = efo.xi[i];
        if (fwrite(res, sizeof res[0], {width}, out) != {width}) return 4;
    }}
    fclose(in);
    return fclose(out) == 0 ? 0 : 5;
}}
"""


def kalman_estimate(kalman, known, measured, n_estimated=1):
    """The Kalman filter's estimate of the first of its ``n_estimated`` estimated
    inputs (the last states) in ``x[k|k]``, from samples: ``known`` (n, n_known)
    and ``measured`` (n, n_y), run from a zero state. Independent of the EFO and
    of :mod:`rfsea_gen.simulate`."""
    n_x = kalman.Ad.shape[0]
    first = n_x - n_estimated
    I_MC = np.eye(n_x) - kalman.M @ kalman.C
    x = np.zeros(n_x)
    out = np.empty(len(measured))
    for k, (u, y) in enumerate(zip(np.asarray(known, float), np.asarray(measured, float))):
        filtered = I_MC @ x + kalman.M @ y
        out[k] = filtered[first]
        x = kalman.Ad @ filtered + kalman.Bd @ u
    return out


__all__ += ["kalman_estimate"]


def integrated_run(designs, plant, duration, torque, force):
    """The plant integrated exactly (zero-order-hold torque, cubic force) from
    rest, read and quantised as ``designs`` measure it, at the observers' rate:
    ``(t, states, measured, torque samples)``; ``torque(t)`` and ``force(t)``
    are functions of time."""
    from rfsea_gen.plant import plant_io, quantise, sample_states, sensor_steps

    sampled = plant_io(plant, designs.model)
    T = designs.kalman.sample_time
    t = np.arange(int(round(duration / T)) + 1) * T
    u = torque(t)
    states = sample_states(sampled, T, u, force)
    measured = quantise(sampled.measure(states), sensor_steps(designs))
    return t, states, measured, u


__all__ += ["integrated_run"]

__all__ += ["FRESH"]

__all__ += ["PAPER"]
