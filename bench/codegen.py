"""Benchmark: the generated observers against CasADi and scipy, and `make generate`.

1. C step time of the generated ``<name>_kf_step`` (double) against CasADi's
   own C code generation of the same discrete step (``Functions.kf_step``,
   generated with ``with_header``). Both are compiled into one harness, in one
   translation unit (so both may be inlined), with the same compiler and flags
   (``-std=c99 -O2`` and the warning flags without ``-Werror``, since CasADi's
   code is not ours to keep warning-free). Each runs 10^7 steps over a looped
   table of realistic samples, the estimates are accumulated into a volatile
   sink, time is taken with clock_gettime(CLOCK_MONOTONIC) inside the program,
   best of 5 with the two interleaved. Target: ours/CasADi <= 0.6. (This is
   the step inlined into a loop; ``bench/percall.py`` measures it called once
   per step through a function pointer, as firmware calls it, in float at
   six optimisation levels.)
2. Python batch ``estimate(...)`` throughput on a 10^6-sample log, against
   (a) a per-sample loop with the module's classes (``KalmanFilter.step`` and
   ``ExternalForceObserver.step``; a 10^5-sample loop, scaled) and (b)
   ``scipy.signal.dlsim`` of the same Kalman filter as an LTI system (state
   x[k|k-1], Phi = AD (I - L C), inputs [y; u], output the filtered estimate;
   KF only, so it does half the work of the other two). Target: >= 10^7 samples/s.
3. Wall time of ``rfsea-gen generate --out <tmp> derive/*.toml`` (what
   ``make generate`` runs) as a subprocess, best of 3. Target: < 10 s.

With ``--baseline DIR`` (a copy of an earlier ``generated/``), part 1 also
builds the same harness on the baseline headers and reports our step time
against theirs (best of the runs of each, the two builds run alternately):
how much a template change costs the nominal step.

It is a measurement, not a test: it prints a table and always exits 0.
Usage: ``.venv/bin/python bench/codegen.py [--topology NAME ...] [--steps N] [--baseline DIR]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
FLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
         "-Wdouble-promotion"]
C_TARGET, BATCH_TARGET, GENERATE_TARGET = 0.6, 1e7, 10.0
TABLE = 4096  # samples in the looped input table (a power of two)


def load_module(name):
    path = GENERATED / name / f"{name}_observer.py"
    spec = importlib.util.spec_from_file_location(f"_bench_{name}_observer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def realistic_log(module, n, steps, seed=0):
    """Samples of the module's own discrete model driven by a 50 N / 1 Hz force
    and Case 2's 8 Hz motor torque, quantised like the encoders."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, 2)
    t = np.arange(n) * module.TS
    force = 50 * np.sin(2 * np.pi * t + phase[0]) + 10 * np.sin(2 * np.pi * 3.7 * t)
    torque = 0.0552 * np.sin(2 * np.pi * 8 * t + phase[1])
    u = np.tile(torque[:, None], (1, len(module.INPUTS)))   # every known input (or none)
    est = module._ESTIMATED_STATES[0]
    x = np.zeros(module.AD.shape[0])
    y = np.empty((n, len(module.MEASURED)))
    for k in range(n):
        x[est] = force[k]
        y[k] = module.C @ x
        x = module.AD @ x + module.BD @ u[k]
    q = np.array([steps[name] for name in module.MEASURED])
    return np.column_stack([u, np.round(y / q) * q])


def long_log(module, n):
    """A 10^6-sample log for the batch path: sinusoids of realistic amplitude."""
    t = np.arange(n) * module.TS
    cols = [0.0552 * np.sin(2 * np.pi * 8 * t) for _ in module.INPUTS]
    for j, name in enumerate(module.MEASURED):
        a = 45.0 if name == "theta_m" else 7e-4
        cols.append(a * (0.9 * np.sin(2 * np.pi * t + j) + 0.1 * np.sin(2 * np.pi * 8 * t)))
    return np.column_stack(cols)


# --------------------------------------------------------------------------- 1. C

def c_harness(name, module, casadi_file, sz_iw, sz_w, table, steps):
    p, P = name, name.upper()
    n_in, n_cols = len(module.INPUTS), table.shape[1]
    args = ", ".join(f"r[{i}]" for i in range(n_cols))
    rows = ",\n".join("    {" + ", ".join(repr(float(v)) for v in row) + "}" for row in table)
    return f"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "{p}_observer.h"
#include "{casadi_file}"

#define NT {len(table)}
#define NCOL {n_cols}
#define NSTEPS {steps}L
static const double table_[NT][NCOL] = {{
{rows}
}};
static volatile double sink_;

static double now_(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}

static double ours_(double *total)
{{
    {p}_kf_t kf;
    double acc = 0.0, t0;
    long k;
    {p}_kf_init(&kf);
    t0 = now_();
    for (k = 0; k < NSTEPS; ++k) {{
        const double *r = table_[k & (NT - 1)];
        acc += {p}_kf_step(&kf, {args});
    }}
    t0 = now_() - t0;
    sink_ = acc;
    *total = acc;
    return t0;
}}

static double casadi_(double *total)
{{
    static casadi_int iw[{max(sz_iw, 1)}];
    static casadi_real w[{max(sz_w, 1)}];
    double x[2][{P}_N_STATES] = {{{{0.0}}}};
    double est = 0.0, acc = 0.0, t0;
    const casadi_real *arg[3];
    casadi_real *res[2];
    int cur = 0;
    long k;
    t0 = now_();
    for (k = 0; k < NSTEPS; ++k) {{
        const double *r = table_[k & (NT - 1)];
        arg[0] = x[cur];
        arg[1] = r;
        arg[2] = r + {n_in};
        res[0] = x[1 - cur];
        res[1] = &est;
        kf_step(arg, res, iw, w, 0);
        cur = 1 - cur;
        acc += est;
    }}
    t0 = now_() - t0;
    sink_ = acc;
    *total = acc;
    return t0;
}}

int main(void)
{{
    double best_ours = 1e300, best_casadi = 1e300, sum_ours = 0.0, sum_casadi = 0.0;
    int rep;
    for (rep = 0; rep < 15; ++rep) {{
        double t = ours_(&sum_ours);
        if (t < best_ours) best_ours = t;
        t = casadi_(&sum_casadi);
        if (t < best_casadi) best_casadi = t;
    }}
    printf("%.6f %.6f %.17g %.17g\\n", 1e9 * best_ours / (double)NSTEPS,
           1e9 * best_casadi / (double)NSTEPS, sum_ours, sum_casadi);
    return 0;
}}
"""


def _build(compiler, src, include, binary, workdir):
    cmd = [compiler, *FLAGS, "-I", str(include), "-I", str(workdir), str(src), "-o", str(binary),
           "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(proc.stderr)
    return proc.stderr


def _timings(binary):
    return list(map(float, subprocess.run([str(binary)], capture_output=True, text=True,
                                          check=True).stdout.split()))


def bench_c(name, steps, workdir, baseline=None):
    from rfsea_gen.lagrange import derive
    from rfsea_gen.model import numeric_model
    from rfsea_gen.numeric import build_functions
    from rfsea_gen.observers import design
    from rfsea_gen.topology import load

    module = load_module(name)
    d = derive(load(ROOT / "derive" / f"{name}.toml"))
    designs = design(d.topology, numeric_model(d))
    f = build_functions(d, designs).kf_step
    here = os.getcwd()
    try:
        os.chdir(workdir)
        casadi_file = f.generate(f"{name}_kf_casadi.c", {"with_header": True})
    finally:
        os.chdir(here)
    table = realistic_log(module, TABLE, designs.spec.sensor_steps)
    src = workdir / f"bench_{name}.c"
    src.write_text(c_harness(name, module, casadi_file, f.sz_iw(), f.sz_w(), table, steps))
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    binary = workdir / f"bench_{name}"
    stderr = _build(compiler, src, GENERATED / name, binary, workdir)
    ours_warnings = [ln for ln in stderr.splitlines() if f"{name}_observer.h" in ln]
    old_binary = None
    if baseline is not None:
        old_binary = workdir / f"bench_{name}_baseline"
        _build(compiler, src, Path(baseline) / name, old_binary, workdir)
    # the machine is shared: the fastest of several runs estimates each side's
    # cost; the baseline build runs between ours, so both see the same load
    runs, old_runs = [], []
    for _ in range(3 if old_binary is None else 5):
        runs.append(_timings(binary))
        if old_binary is not None:
            old_runs.append(_timings(old_binary))
    ours, theirs = min(r[0] for r in runs), min(r[1] for r in runs)
    old = min(r[0] for r in old_runs) if old_runs else None
    s_ours, s_casadi = runs[0][2], runs[0][3]
    agree = abs(s_ours - s_casadi) / max(abs(s_casadi), 1e-300)
    return ours, theirs, agree, len(ours_warnings), Path(compiler).name, old


# --------------------------------------------------------------------------- 2. Python

def best_of(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_python(name, n_batch=1_000_000, n_loop=100_000):
    from scipy.signal import dlsim

    module = load_module(name)
    log = long_log(module, n_batch)
    columns = log.T
    module.estimate(*columns[:, :1000])  # impulse responses are computed once per module
    t_batch = best_of(lambda: module.estimate(*columns), 3)
    kf_batch, _ = module.estimate(*columns)

    rows = log[:n_loop].tolist()
    n_in = len(module.INPUTS)

    def loop():
        kf, efo = module.KalmanFilter(), module.ExternalForceObserver()
        for row in rows:
            kf.step(*row)
            efo.step(*row[n_in:])
    t_loop = best_of(loop, 1) * n_batch / n_loop

    AD, BD, C, L = module.AD, module.BD, module.C, module.L
    est = module._ESTIMATED_STATES
    I = np.eye(AD.shape[0])
    Phi = AD @ (I - L @ C)
    Gamma = np.hstack([AD @ L, BD])
    out_C = (I - L @ C)[est]
    out_D = np.hstack([L[est], np.zeros((len(est), BD.shape[1]))])
    v = np.hstack([log[:, n_in:], log[:, :n_in]])  # [y; u]
    result = {}

    def lti():
        result["y"] = dlsim((Phi, Gamma, out_C, out_D, module.TS), v)[1]
    t_dlsim = best_of(lti, 1)
    agree = float(np.max(np.abs(result["y"][:, 0] - kf_batch)) / np.max(np.abs(kf_batch)))
    return n_batch / t_batch, n_batch / t_loop, n_batch / t_dlsim, agree


# --------------------------------------------------------------------------- 3. generate

def bench_generate():
    exe = ROOT / ".venv" / "bin" / "rfsea-gen"
    if not exe.exists():
        exe = Path(shutil.which("rfsea-gen") or "rfsea-gen")
    topologies = sorted(str(p) for p in (ROOT / "derive").glob("*.toml"))
    best = float("inf")
    for _ in range(3):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run([str(exe), "generate", "--out", out, *topologies], check=True,
                           capture_output=True, cwd=ROOT)
            best = min(best, time.perf_counter() - t0)
    return best, len(topologies)


def verdict(ok):
    return "target met" if ok else "missed"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", action="append",
                        help="topologies for the C and Python parts (default: all shipped)")
    parser.add_argument("--steps", type=int, default=10_000_000, help="C steps per timing")
    parser.add_argument("--baseline", type=Path,
                        help="an earlier generated/ to time the C step against")
    args = parser.parse_args(argv)
    names = args.topology or sorted(p.stem for p in (ROOT / "derive").glob("*.toml"))

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            r = bench_c(name, args.steps, Path(tmp), args.baseline)
            if r is None:
                rows.append((f"C kf_step {name}", "no C compiler", "", "", "skipped"))
                continue
            ours, theirs, agree, warnings, cc, old = r
            ratio = ours / theirs
            rows.append((f"C kf_step {name} ({cc} -O2)", f"{ours:.2f} ns/step",
                         f"CasADi {theirs:.2f} ns/step", f"ratio {ratio:.2f} (<= {C_TARGET})",
                         verdict(ratio <= C_TARGET)))
            rows.append((f"  check {name}", f"sum of estimates agree to {agree:.1e}",
                         f"header warnings: {warnings}", "", ""))
            if old is not None:
                rows.append((f"  baseline {name}", f"{old:.2f} ns/step",
                             f"ours/baseline {ours / old:.3f}", "", ""))
    for name in names:
        batch, loop, lti, agree = bench_python(name)
        rows.append((f"Python estimate() {name}", f"{batch / 1e6:.1f} M samples/s",
                     f"x{batch / loop:.0f} loop ({loop / 1e3:.1f} k/s)",
                     f"x{batch / lti:.0f} dlsim ({lti / 1e3:.0f} k/s)",
                     verdict(batch >= BATCH_TARGET)))
        rows.append((f"  check {name}", f"dlsim KF agrees to {agree:.1e}", "", "", ""))
    wall, n = bench_generate()
    rows.append((f"rfsea-gen generate ({n} topologies)", f"{wall:.2f} s best of 3",
                 f"target < {GENERATE_TARGET:g} s", "", verdict(wall < GENERATE_TARGET)))

    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    print(f"bench/codegen.py  (python {sys.version.split()[0]}, C flags: {' '.join(FLAGS)})")
    for r in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
