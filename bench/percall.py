"""Benchmark: the generated float steps called once per step, as firmware calls them.

Firmware calls the observer step once per sample period from its control
loop, so the step is not inlined into a benchmark loop that the compiler can
software-pipeline or vectorise across steps. This script measures that call:

* ``bench_ours_kf`` holds the header's ``<name>_kf_step`` inlined (what a
  firmware function that calls it looks like), in a translation unit of its
  own; ``bench_casadi_kf`` is the same thin wrapper around CasADi's
  ``Function.generate`` of the same discrete step (``casadi_real`` float,
  CasADi's file included in the wrapper's translation unit, so its step may
  be inlined the same way). Both take the state and one row of samples and
  return the estimate. ``bench_ours_efo`` and ``bench_casadi_efo`` do the same
  for the EFO step (for information: it has no target).
* The driver, a third translation unit, calls each wrapper through a
  ``volatile`` function pointer, once per row of a looped table of realistic
  quantised samples (the topology's own discrete model driven by a 50 N /
  1 Hz force and an 8 Hz motor torque: ``bench/codegen.py``'s
  ``realistic_log``), and times ``--steps`` calls with
  ``clock_gettime(CLOCK_MONOTONIC)``. The four run alternately, ``--repeats``
  times per process, and the process runs ``--runs`` times; the fastest time
  of each is taken (the machine is shared).
* Every optimisation level of :data:`LEVELS`, with the same compiler and the
  same flags on both sides; every topology of ``generated/`` (or
  ``--generated DIR``), and an 8-mass chain generated for the run with the
  current templates (``bench/derive.py``'s chain with every mass measured
  and an observer section).

The sums of the estimates of ours and CasADi's are compared (they differ by
float rounding only). Target: ours/CasADi <= 0.8 at every level, KF step.
With ``--baseline DIR`` (an earlier generated tree), the same wrappers built
on its headers run in the same processes, alternating with the others, so
before and after are measured under the same load.

It is a measurement, not a test: it prints a table and always exits 0.
Usage: ``.venv/bin/python bench/percall.py [--topology NAME ...] [--no-chain]
[--steps N] [--runs N] [--repeats N] [--generated DIR] [--real float|double]
[--level "FLAGS" ...] [--baseline DIR]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["LEVELS", "TARGET", "WRAPPERS", "Subject", "chain_topology", "subjects",
           "wrappers", "driver", "build", "run", "measure_subject", "main"]

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
#: the optimisation flags measured, in the order of the table's columns
LEVELS = (("-O0",), ("-O1",), ("-O2",), ("-O3",), ("-Os",), ("-O3", "-march=native"))
TARGET = 0.8
TABLE = 1024          # rows in the looped sample table (a power of two)
CHAIN_MASSES = 8


def _bench_module(stem):
    """Another script of bench/, imported by path."""
    spec = importlib.util.spec_from_file_location(f"bench_{stem}",
                                                  Path(__file__).resolve().parent / f"{stem}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def chain_topology(n):
    """bench/derive.py's chain of ``n`` masses, every mass measured (the EFO
    inverts the model, so it needs them all), with an observer section."""
    text = _bench_module("derive").chain_text(n)
    masses = [f"x{i}" for i in range(1, n + 1)]
    text = text.replace('measured = ["x1"]',
                        "measured = [" + ", ".join(f'"{x}"' for x in masses) + "]")
    sensors = "".join(f"[observer.sensors.{x}]\nstep = 1e-6\n" for x in masses)
    return (text + "[observer]\nsample_time = 1e-3\n" + sensors
            + "[observer.noise.random_walk]\nw = 1.0e3\n[observer.noise.input]\nf = 1.0e-4\n")


@dataclass(frozen=True)
class Subject:
    """One topology: its generated directory, module and CasADi reference."""

    name: str
    include: Path        # the directory holding <name>_observer.h
    module: object       # its generated Python module
    topology: Path       # the topology file (for CasADi's functions)


def subjects(names, generated, chain, work):
    """The topologies to measure; the chain is generated into ``work``."""
    out = []
    for name in names:
        out.append(Subject(name, generated / name, _load_module(generated, name),
                           ROOT / "derive" / f"{name}.toml"))
    if chain:
        name = f"chain{CHAIN_MASSES}"
        source = work / f"{name}.toml"
        source.write_text(chain_topology(CHAIN_MASSES))
        exe = ROOT / ".venv" / "bin" / "rfsea-gen"
        subprocess.run([str(exe if exe.exists() else "rfsea-gen"), "generate", "--out",
                        str(work / "generated"), str(source)], check=True, capture_output=True)
        out.append(Subject(name, work / "generated" / name,
                           _load_module(work / "generated", name), source))
    return out


def _load_module(directory, name):
    path = Path(directory) / name / f"{name}_observer.py"
    spec = importlib.util.spec_from_file_location(f"_percall_{name}_observer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _casadi_sources(subject, work, real):
    """CasADi's C of the KF and EFO steps: {kind: (file, sz_iw, sz_w)}, and the
    sensor steps."""
    import rfsea_gen
    from rfsea_gen.numeric import build_functions

    actuator = rfsea_gen.load(subject.topology)
    functions = build_functions(actuator.derivation, actuator.observers)
    out = {}
    here = os.getcwd()
    try:
        os.chdir(work)
        for kind in ("kf", "efo"):
            f = getattr(functions, f"{kind}_step")
            path = f.generate(f"{subject.name}_{kind}_casadi.c",
                              {"with_header": False, "casadi_real": real, "casadi_int": "int"})
            out[kind] = (path, f.sz_iw(), f.sz_w())
    finally:
        os.chdir(here)
    return out, actuator.observers.spec.sensor_steps


def wrappers(subject, casadi, real):
    """The two translation units of wrappers: (ours, CasADi's kf, CasADi's efo)."""
    p, P, m = subject.name, subject.name.upper(), subject.module
    n_in, n_y = len(m.INPUTS), len(m.MEASURED)
    kf_args = "".join(f", r[{i}]" for i in range(n_in + n_y))
    efo_args = "".join(f", r[{n_in + j}]" for j in range(n_y))
    ours = f"""#define {P}_REAL {real}
#include "{p}_observer.h"
{p}_real bench_ours_kf(void *s, const {p}_real *r);
{p}_real bench_ours_efo(void *s, const {p}_real *r);
void bench_ours_init(void *kf, void *efo);
unsigned long bench_ours_sizes(void);

/* one step per call, inlined here as firmware would inline it */
{p}_real bench_ours_kf(void *s, const {p}_real *r)
{{
    return {p}_kf_step(({p}_kf_t *)s{kf_args});
}}

{p}_real bench_ours_efo(void *s, const {p}_real *r)
{{
    return {p}_efo_step(({p}_efo_t *)s{efo_args});
}}

void bench_ours_init(void *kf, void *efo)
{{
    {p}_kf_init(({p}_kf_t *)kf);
    {p}_efo_init(({p}_efo_t *)efo);
}}

unsigned long bench_ours_sizes(void)
{{
    return (unsigned long)(sizeof({p}_kf_t) > sizeof({p}_efo_t) ? sizeof({p}_kf_t)
                                                              : sizeof({p}_efo_t));
}}
"""
    inputs = {"kf": ("r", f"r + {n_in}"), "efo": (None, f"r + {n_in}")}
    theirs = {}
    for kind, (file, sz_iw, sz_w) in casadi.items():
        u, y = inputs[kind]
        args = f"arg[1] = {u};\n    arg[2] = {y};" if u else f"arg[1] = {y};"
        theirs[kind] = f"""#define casadi_real {real}
#define casadi_int int
#include "{file}"
casadi_real bench_casadi_{kind}(void *s, const casadi_real *r);

/* the state in two buffers, swapped each call: x[k] in, x[k+1] out */
typedef struct {{ casadi_real x[2][{_state_size(m, kind)}]; casadi_real est; int cur; }} state_t;

casadi_real bench_casadi_{kind}(void *s_, const casadi_real *r)
{{
    static casadi_int iw[{max(sz_iw, 1)}];
    static casadi_real w[{max(sz_w, 1)}];
    state_t *s = (state_t *)s_;
    const casadi_real *arg[3];
    casadi_real *res[2];
    arg[0] = s->x[s->cur];
    {args}
    res[0] = s->x[1 - s->cur];
    res[1] = &s->est;
    {kind}_step(arg, res, iw, w, 0);
    s->cur = 1 - s->cur;
    return s->est;
}}
"""
    return ours, theirs["kf"], theirs["efo"]


def _state_size(module, kind):
    return module.AD.shape[0] if kind == "kf" else len(module.MEASURED) * module.EFO_AF.shape[0]


#: the wrappers the driver times, in its order: (symbol, what it is); the
#: baseline's are the same translation unit as ours, built on another tree
WRAPPERS = (("bench_ours_kf", "kf"), ("bench_casadi_kf", "kf"), ("bench_ours_efo", "efo"),
            ("bench_casadi_efo", "efo"), ("bench_base_kf", "kf"), ("bench_base_efo", "efo"))
#: -D flags that give the baseline's copy of ours its own symbols
BASE_NAMES = [f"-Dbench_ours_{n}=bench_base_{n}" for n in ("kf", "efo", "init", "sizes")]


def driver(table, real, steps, repeats, baseline=False):
    """The timing program: each wrapper through a volatile pointer, alternately
    (the first four, and with ``baseline`` the baseline's two)."""
    rows = ",\n".join("    {" + ", ".join(repr(float(v)) + ("f" if real == "float" else "")
                                         for v in row) + "}" for row in table)
    n = 6 if baseline else 4
    inits = ["ours_kf", "0", "ours_efo", "0", "base_kf", "base_efo"][:n]
    return f"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <string.h>
#include <time.h>
typedef {real} real_t;
typedef real_t (*step_fn)(void *, const real_t *);
typedef void (*init_fn)(void *);
{"".join(f"real_t {w}(void *s, const real_t *r);{chr(10)}" for w, _ in WRAPPERS[:n])}void bench_ours_init(void *kf, void *efo);
unsigned long bench_ours_sizes(void);
{"void bench_base_init(void *kf, void *efo);" + chr(10) + "unsigned long bench_base_sizes(void);" if baseline else ""}

#define NT {len(table)}
#define NF {n}
static const real_t table_[NT][{table.shape[1]}] = {{
{rows}
}};
/* big enough and aligned for any of the states */
static union {{ double d[1024]; long l; }} states_[NF], scratch_;
static void ours_kf(void *s) {{ bench_ours_init(s, &scratch_); }}
static void ours_efo(void *s) {{ bench_ours_init(&scratch_, s); }}
{"static void base_kf(void *s) { bench_base_init(s, &scratch_); }" + chr(10) + "static void base_efo(void *s) { bench_base_init(&scratch_, s); }" if baseline else ""}
/* volatile: the call cannot be inlined or its loop transformed across steps */
static step_fn volatile steps_[NF] = {{{", ".join(w for w, _ in WRAPPERS[:n])}}};
/* ours start from init; CasADi's state is zero, as init leaves ours */
static const init_fn inits_[NF] = {{{", ".join(inits)}}};
static volatile double sink_;

static double now_(void)
{{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}}

static double time_(int which, double *sum)
{{
    void *s = &states_[which];
    double acc = 0.0, t0;
    long k;
    memset(s, 0, sizeof states_[which]);
    if (inits_[which]) inits_[which](s);
    t0 = now_();
    for (k = 0; k < {steps}L; ++k)
        acc += (double)steps_[which](s, table_[k & (NT - 1)]);
    t0 = now_() - t0;
    sink_ = acc;
    *sum = acc;
    return t0;
}}

int main(void)
{{
    double best[NF], sum[NF];
    int rep, which;
    if (bench_ours_sizes() > sizeof states_[0]) return 1;
    for (which = 0; which < NF; ++which) best[which] = 1e300;
    for (rep = 0; rep < {repeats}; ++rep)
        for (which = 0; which < NF; ++which) {{
            double t = time_(which, &sum[which]);
            if (t < best[which]) best[which] = t;
        }}
    for (which = 0; which < NF; ++which)
        printf("%.6f %.17g\\n", 1e9 * best[which] / (double){steps}, sum[which]);
    return 0;
}}
"""


def build(sources, include, flags, binary, compiler, baseline=None):
    """Compile each source as its own translation unit and link them; with
    ``baseline`` (a header directory), ours once more on it, renamed."""
    units = [(src, include, []) for src in sources]
    if baseline is not None:
        units.append((sources[0], baseline, BASE_NAMES))
    objects = []
    for i, (src, inc, defines) in enumerate(units):
        obj = src.with_suffix(f".{binary.name}.{i}.o")
        cmd = [compiler, "-std=c99", *flags, *defines, "-w", "-I", str(inc), "-I",
               str(src.parent), "-c", str(src), "-o", str(obj)]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        objects.append(obj)
    subprocess.run([compiler, *flags, *map(str, objects), "-o", str(binary), "-lm"],
                   check=True, capture_output=True, text=True)
    return binary


def run(binary, runs):
    """Fastest ns/call of each wrapper over ``runs`` processes, and the sums of
    the estimates (of the last run)."""
    best, sums = None, None
    for _ in range(runs):
        lines = subprocess.run([str(binary)], capture_output=True, text=True,
                               check=True).stdout.split("\n")
        values = [list(map(float, ln.split())) for ln in lines if ln.strip()]
        best = [v[0] for v in values] if best is None else [min(b, v[0])
                                                            for b, v in zip(best, values)]
        sums = [v[1] for v in values]
    return best, sums


def _agree(a, b):
    return abs(a - b) / max(abs(b), 1e-30)


def measure_subject(subject, work, compiler, args):
    """Rows of the table for one topology: one per level. With ``args.baseline``
    (a generated tree holding the topology) a row also has the baseline's KF and
    EFO times, measured in the same process."""
    casadi, sensor_steps = _casadi_sources(subject, work, args.real)
    table = _bench_module("codegen").realistic_log(subject.module, TABLE, sensor_steps)
    ours, kf_c, efo_c = wrappers(subject, casadi, args.real)
    base = getattr(args, "baseline", None)
    base = Path(base) / subject.name if base and (Path(base) / subject.name).is_dir() else None
    stem = work / subject.name
    sources = [Path(f"{stem}_ours.c"), Path(f"{stem}_casadi_kf.c"), Path(f"{stem}_casadi_efo.c"),
               Path(f"{stem}_driver.c")]
    program = driver(table, args.real, args.steps, args.repeats, base is not None)
    for src, text in zip(sources, (ours, kf_c, efo_c, program)):
        src.write_text(text)
    rows = []
    for flags in args.levels:
        label = " ".join(flags)
        try:
            binary = build(sources, subject.include, flags,
                           work / f"{subject.name}{label.replace(' ', '').replace('=', '')}",
                           compiler, base)
            times, sums = run(binary, args.runs)
        except subprocess.CalledProcessError as exc:
            rows.append((subject.name, label, "failed", (exc.stderr or "")[-80:].strip()))
            continue
        agree = max(_agree(sums[0], sums[1]), _agree(sums[2], sums[3]))
        rows.append((subject.name, label, *times[:4], agree, *times[4:]))
    return rows


def _format(rows, target):
    baseline = any(len(r) == 9 for r in rows)
    head = ("topology", "flags", "KF ours", "KF CasADi", "KF ratio", "EFO ours", "EFO CasADi",
            "EFO ratio", "sums agree") + (("KF before", "ratio before", "EFO before")
                                          if baseline else ()) + ("",)
    out = [head]
    for r in rows:
        if len(r) == 4:
            out.append(tuple(r) + ("",) * (len(head) - 4))
            continue
        name, label, kf, kf_ref, efo, efo_ref, agree = r[:7]
        ratio = kf / kf_ref
        cells = (name, label, f"{kf:.2f}", f"{kf_ref:.2f}", f"{ratio:.2f}", f"{efo:.2f}",
                 f"{efo_ref:.2f}", f"{efo / efo_ref:.2f}", f"{agree:.0e}")
        if baseline:
            cells += (f"{r[7]:.2f}", f"{r[7] / kf_ref:.2f}", f"{r[8]:.2f}") if len(r) == 9 \
                else ("", "", "")
        out.append(cells + ("" if ratio <= target else "missed",))
    widths = [max(len(r[i]) for r in out) for i in range(len(head))]
    return ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in out]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", action="append",
                        help="topologies of --generated (default: all of them)")
    parser.add_argument("--no-chain", action="store_true", help="leave out the 8-mass chain")
    parser.add_argument("--steps", type=int, default=200_000, help="calls per timing")
    parser.add_argument("--repeats", type=int, default=15, help="alternations per process")
    parser.add_argument("--runs", type=int, default=3, help="processes per build")
    parser.add_argument("--generated", type=Path, default=GENERATED,
                        help="the generated tree to measure (default: generated/)")
    parser.add_argument("--real", choices=("float", "double"), default="float")
    parser.add_argument("--baseline", type=Path,
                        help="an earlier generated tree: its KF and EFO steps are timed in "
                             "the same processes (before/after under the same load)")
    parser.add_argument("--level", action="append",
                        help='flags of one build, e.g. "-O3 -march=native" (default: LEVELS)')
    args = parser.parse_args(argv)
    args.levels = [tuple(level.split()) for level in args.level] if args.level else LEVELS
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    print(f"bench/percall.py  ({args.real}; ns per call through a volatile function pointer, "
          f"fastest of {args.runs} x {args.repeats} runs of {args.steps} calls; "
          f"target KF ratio <= {TARGET})")
    if compiler is None:
        print("skipped: no C compiler")
        return 0
    names = args.topology or sorted(p.name for p in args.generated.iterdir()
                                    if p.is_dir() and not p.name.startswith("."))
    version = subprocess.run([compiler, "--version"], capture_output=True,
                             text=True).stdout.splitlines()[0]
    print(f"compiler: {version}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for subject in subjects(names, args.generated, not args.no_chain, work):
            rows.extend(measure_subject(subject, work, compiler, args))
    for line in _format(rows, TARGET):
        print(line)
    worst = max((r[2] / r[3] for r in rows if len(r) >= 7), default=float("nan"))
    print(f"largest KF ratio {worst:.2f}: target {'met' if worst <= TARGET else 'missed'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
