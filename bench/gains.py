"""Benchmark: the runtime-gains Kalman step against the literal one, on the host.

``<name>_kfg_step(&kf, &gains, ...)`` reads its matrices from a
``<name>_kf_gains_t`` in dense loops; ``<name>_kf_step`` has them unrolled
into literal constants, zeros skipped. Both are compiled into one harness
(``cc -std=c99 -O2`` and the header's warning flags, without ``-Werror``: a
measurement, not a check), rendered fresh from the topology file into a
temporary directory (generated/ is not read). The gains
are copied at run time from ``<name>_kf_default_gains`` through a volatile
pointer, as firmware that loads them would, so the compiler cannot fold them
into constants. Each step runs over a looped table of realistic samples (the
module's own discrete model, quantised), the estimates summed into a volatile
sink; time from clock_gettime(CLOCK_MONOTONIC) inside the program, best of
15 with the two interleaved. It prints ns/step of each and their ratio, in
float and in double, from one run.

It is a measurement, not a test: it prints a table and always exits 0.
Usage: ``.venv/bin/python bench/gains.py [--topology NAME ...] [--steps N]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import rfsea_gen  # noqa: E402

FLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow",
         "-Wconversion", "-Wdouble-promotion"]
TABLE = 4096  # samples in the looped input table (a power of two)


def load_module(directory, name):
    path = directory / f"{name}_observer.py"
    spec = importlib.util.spec_from_file_location(f"_bench_gains_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def realistic_table(module, steps, n=TABLE, seed=0):
    """bench/codegen.py's realistic samples (the module's own discrete model driven
    by a 50 N / 1 Hz force and an 8 Hz input, quantised): [inputs..., measured...]."""
    spec = importlib.util.spec_from_file_location("_bench_codegen",
                                                  Path(__file__).resolve().parent / "codegen.py")
    codegen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(codegen)
    return codegen.realistic_log(module, n, steps, seed)


def harness(name, table, steps, real):
    p, P = name, name.upper()
    args = "".join(f", ({p}_real)r[{i}]" for i in range(table.shape[1]))
    rows = ",\n".join("    {" + ", ".join(repr(float(v)) for v in row) + "}" for row in table)
    return f"""#define _POSIX_C_SOURCE 199309L
#define {P}_REAL {real}
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "{p}_observer.h"

#define NT {len(table)}
#define NCOL {table.shape[1]}
#define NSTEPS {steps}L
static const double table_[NT][NCOL] = {{
{rows}
}};
static volatile double sink_;
static {p}_kf_gains_t gains_;
static const {p}_kf_gains_t *volatile source_ = &{p}_kf_default_gains;

static double now_(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}

static double literal_(double *total)
{{
    {p}_kf_t kf;
    double acc = 0.0, t0;
    long k;
    {p}_kf_init(&kf);
    t0 = now_();
    for (k = 0; k < NSTEPS; ++k) {{
        const double *r = table_[k & (NT - 1)];
        acc += (double){p}_kf_step(&kf{args});
    }}
    t0 = now_() - t0;
    sink_ = acc;
    *total = acc;
    return t0;
}}

static double runtime_(double *total)
{{
    {p}_kf_t kf;
    double acc = 0.0, t0;
    long k;
    {p}_kfg_init(&kf);
    t0 = now_();
    for (k = 0; k < NSTEPS; ++k) {{
        const double *r = table_[k & (NT - 1)];
        acc += (double){p}_kfg_step(&kf, &gains_{args});
    }}
    t0 = now_() - t0;
    sink_ = acc;
    *total = acc;
    return t0;
}}

int main(void)
{{
    double best_literal = 1e300, best_runtime = 1e300, sum_literal = 0.0, sum_runtime = 0.0;
    int rep;
    memcpy(&gains_, source_, sizeof gains_);   /* loaded at run time, as firmware would */
    for (rep = 0; rep < 15; ++rep) {{
        double t = literal_(&sum_literal);
        if (t < best_literal) best_literal = t;
        t = runtime_(&sum_runtime);
        if (t < best_runtime) best_runtime = t;
    }}
    printf("%.6f %.6f %.17g %.17g\\n", 1e9 * best_literal / (double)NSTEPS,
           1e9 * best_runtime / (double)NSTEPS, sum_literal, sum_runtime);
    return 0;
}}
"""


def bench(name, steps, workdir, compiler):
    act = rfsea_gen.load(ROOT / "derive" / f"{name}.toml")
    act.write(workdir)
    directory = workdir / name
    table = realistic_table(load_module(directory, name), act.observers.spec.sensor_steps)
    results = {}
    for real in ("float", "double"):
        src = directory / f"bench_{real}.c"
        src.write_text(harness(name, table, steps, real))
        binary = directory / f"bench_{real}"
        built = subprocess.run([compiler, *FLAGS, "-I", str(directory), str(src), "-o",
                                str(binary)], capture_output=True, text=True)
        if built.returncode:
            raise RuntimeError(built.stderr)
        out = subprocess.run([str(binary)], check=True, capture_output=True, text=True)
        literal, runtime, s_literal, s_runtime = map(float, out.stdout.split())
        agree = abs(s_literal - s_runtime) / max(abs(s_literal), 1e-300)
        results[real] = literal, runtime, agree
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", action="append", help="shipped topology (default all)")
    parser.add_argument("--steps", type=int, default=2_000_000, help="steps per timed run")
    args = parser.parse_args(argv)
    names = args.topology or sorted(p.stem for p in (ROOT / "derive").glob("*.toml"))
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        print("no C compiler: nothing measured")
        return 0
    print(f"host {Path(compiler).name} -O2, {args.steps} steps per run, best of 15, "
          "runtime gains loaded at run time")
    print(f"{'topology':15s} {'real':6s} {'literal ns':>10s} {'runtime ns':>10s} "
          f"{'ratio':>6s} {'sums agree':>10s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            for real, (literal, runtime, agree) in bench(name, args.steps, Path(tmp),
                                                         compiler).items():
                print(f"{name:15s} {real:6s} {literal:10.2f} {runtime:10.2f} "
                      f"{runtime / literal:6.2f} {agree:10.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
