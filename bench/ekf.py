"""Benchmark: the generated extended Kalman filter, measured side by side in one run.

For a nonlinear topology (``derive/arm_sea.toml`` by default) this prints:

1. Host step time. The header's ``<name>_ekf_step`` (double and float) against
   CasADi's own C code of the same step (``EKFDesign.step``, which the header
   is printed from, through ``Function.generate`` with ``casadi_real`` double
   or float), and the KF step for scale. Each is a thin wrapper in its own
   translation unit (CasADi's file included in its wrapper's unit, so its step
   may be inlined there as ours is), compiled with the same compiler and
   flags (``-std=c99 -O2``), called by one driver through a ``volatile``
   function pointer once per row of a looped table of samples from the
   nonlinear plant (the large-swing case of part 4, quantised like the
   encoders); all of them run alternately, ``--repeats`` times per process,
   in ``--runs`` processes, and the fastest time of each is taken. Ours does
   more than CasADi's step: it checks the samples, the input and the new
   state and covariance (the status flags); CasADi's float code calls the
   double ``sin``/``cos``/``tanh`` (it does not know ``sinf``). The sums of the
   estimates of the two are compared.
   With valgrind, the same binary (fewer steps, one repetition) runs under
   ``valgrind --tool=callgrind`` and the instructions of each wrapper,
   inclusive of what it calls (libm too), are counted per step: a figure that
   does not depend on the machine's load.
2. Cortex-M4F (``-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard``,
   float, ``-O2`` and ``-Os``): ``.text`` of an object holding only a
   ``noipa`` function that calls ``<name>_ekf_step`` (the step inlined in it,
   or its static parts beside it), the libm functions it calls (their code is
   not counted), and its stack (``-fstack-usage``: the function's frame plus
   the largest frame of a static function it calls). The same for the KF step
   and for CasADi's float ``ekf_step``. Then cycles per step of the EKF and KF
   steps by ``bench/cycles.py``'s method (qemu instruction trace, the
   Cortex-M4's TRM timings; libm's ``sinf``/``cosf``/``tanhf`` from newlib
   included), when ``qemu-system-arm`` is there.
3. Float against double over ``--long-steps`` steps (default 10^7, the
   README's figure; 20-40 s of the run): the double and the float
   ``<name>_ekf_step`` run side by side in one C program on the same
   quantised samples of the nonlinear plant, integrated in C in double by
   CasADi's C code of the plant's full equations (classic RK4,
   :data:`PLANT_SUBSTEPS` sub-steps per sample, the external force held over
   each sample), driven by :data:`LONG_DRIVE` (a motor torque that swings the
   arm about +-1 rad and a smaller external torque). Printed: the largest
   ``|estimate_float - estimate_double|``, absolutely and relative to the
   force's amplitude; the smallest eigenvalue of the float ``P`` (and the
   double one) at :data:`CHECKPOINTS` checkpoints; how many times each filter
   restarted (``STATUS_STATE``); the largest swing; the RMS error of each
   estimate after the first second.
4. EKF against the linearised KF, the EFO and the static estimate: the RMS of
   the force estimate's error after the first second, at a small and a large
   swing (:data:`CASES`), on the nonlinear plant
   (:func:`rfsea_gen.simulate.simulate` with the derivation: ``solve_ivp`` of
   the full equations, the encoders quantised). The linear observers read
   deviations from the operating point (simulate's own); the EKF reads the
   absolute samples. The EKF's figure is ``simulate``'s (its result's
   ``ekf_rms``), checked against ``EKFDesign.run`` on the same samples (the
   largest difference is printed); with a ``simulate`` that has no EKF, the
   EKF column is ``EKFDesign.run``'s (the row says which).

``--held-arm`` adds the script's own second topology (:data:`HELD_ARM`: a
stiffening spring, the arm held at 0.5 rad, so the filters start away from
zero), with its own drives; a file given with ``--topology`` gets
``arm_sea``'s drives (:data:`CASES`, :data:`LONG_DRIVE`).

It is a measurement, not a test: it prints a table and always exits 0. A
part whose tool is missing says so and the others go on.
Usage: ``.venv/bin/python bench/ekf.py [--topology FILE ...] [--held-arm] [--steps N]
[--runs N] [--repeats N] [--long-steps N] [--no-callgrind] [--generated DIR]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CASES", "LONG_DRIVE", "HELD_ARM", "HELD_ARM_CASES", "HELD_ARM_LONG", "Drive",
           "Subject", "subject", "run_case", "accuracy_rows", "ours_unit", "casadi_unit",
           "driver", "host_rows", "m4_unit", "m4_rows", "plant_functions", "long_program",
           "long_rows", "main"]

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
TOPOLOGY = ROOT / "derive" / "arm_sea.toml"
HOST_FLAGS = ("-std=c99", "-O2")
M4F = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
TABLE = 1024          # rows of the looped sample table (a power of two)
CALLGRIND_STEPS = 20000
PLANT_SUBSTEPS = 4    # RK4 sub-steps per sample of the C plant of part 3
CHECKPOINTS = 1000    # covariance checkpoints of part 3
SETTLE = 1.0          # s left out of the RMS figures


@dataclass(frozen=True)
class Drive:
    """The excitation of a run: a sinusoidal torque on the first known input (on
    top of its holding value) and a sinusoidal force on the first estimated one."""

    name: str
    torque_amplitude: float
    torque_hz: float
    force_amplitude: float
    force_hz: float
    duration: float


#: Part 4's cases for derive/arm_sea.toml: a motor torque (0.5 Hz, below the
#: arm's pendulum mode) that swings the arm about 0.14 rad and about 1 rad (the
#: motor's Coulomb friction takes 0.02 N m of it), and a 0.5 N m, 2 Hz torque
#: on the arm to estimate. The swing reached is printed.
CASES = (Drive("small swing", 0.025, 0.5, 0.5, 2.0, 3.0),
         Drive("large swing", 0.055, 0.5, 0.5, 2.0, 3.0))
#: Part 3's drive: slower (0.2 Hz), so that the arm swings about +-1 rad for
#: hours without building up at its pendulum mode.
LONG_DRIVE = Drive("long run", 0.1, 0.2, 0.5, 2.0, 0.0)

#: ``--held-arm``'s topology, written here (not a shipped one): arm_sea's
#: actuator with a stiffening spring, linearised about the arm held at 0.5 rad
#: by a deflected spring (so the start has a non-zero state, holding torque and
#: signals), with its own drives (a held arm goes over the top sooner).
HELD_ARM = """# arm_sea's actuator, with a cubic stiffening spring, held at 0.5 rad
[topology]
name = "held_arm"
description = "Rotary SEA holding an arm against gravity through a stiffening spring"
assumptions = ["the gearbox is rigid", "theta_l = 0 is the arm hanging straight down"]

[parameters]
J_m = { value = 3.0e-5, unit = "kg*m^2",    description = "rotor and gearbox input inertia" }
B_m = { value = 1.0e-5, unit = "N*m*s/rad", description = "rotor viscous friction" }
F_c = { value = 0.02,   unit = "N*m",       description = "rotor Coulomb friction" }
v_c = { value = 2.0,    unit = "rad/s",     description = "rotor speed over which the friction reverses" }
N   = { value = 50.0,   unit = "1",         description = "gear ratio", fixed = true }
K_1 = { value = 300.0,  unit = "N*m/rad",   description = "torsion spring, linear term" }
K_3 = { value = 3.0e4,  unit = "N*m/rad^3", description = "torsion spring, cubic stiffening" }
J_l = { value = 0.02,   unit = "kg*m^2",    description = "link and arm inertia about the centre of mass" }
B_l = { value = 0.05,   unit = "N*m*s/rad", description = "joint viscous friction" }
m_a = { value = 2.0,    unit = "kg",        description = "arm mass" }
l_a = { value = 0.3,    unit = "m",         description = "joint axis to the arm's centre of mass" }
g   = { value = 9.81,   unit = "m/s^2",     description = "gravity", fixed = true }

[coordinates]
theta_m = { unit = "rad", description = "motor angle" }
theta_l = { unit = "rad", description = "link (arm) angle from hanging" }

[energy]
kinetic     = "1/2*J_m*diff(theta_m)^2 + 1/2*(J_l + m_a*l_a^2)*diff(theta_l)^2"
potential   = "1/2*K_1*(theta_m/N - theta_l)^2 + 1/4*K_3*(theta_m/N - theta_l)^4 + m_a*g*l_a*(1 - cos(theta_l))"
dissipation = "1/2*B_m*diff(theta_m)^2 + 1/2*B_l*diff(theta_l)^2"

[forces]
coulomb = { acts_on = "theta_m", unit = "N*m", value = "-F_c*tanh(diff(theta_m)/v_c)", description = "motor Coulomb friction, smoothed" }

[inputs]
tau_m   = { unit = "N*m", acts_on = "theta_m", description = "motor torque" }
tau_ext = { unit = "N*m", acts_on = "theta_l", estimated = true, description = "external torque on the arm" }

[model]
independent = ["theta_m", "theta_l"]
measured    = ["theta_m", "theta_l"]
# the spring deflected by d with K_1*d + K_3*d^3 = m_a*g*l_a*sin(0.5) holds the arm
operating_point = { theta_m = 25.4662618385195, theta_l = 0.5 }

[observer]
sample_time = 1e-3

[observer.q_filter]
order = 2
cutoff_hz = 20.0

[observer.sensors.theta_m]
unit = "turn"
range = 1.0
counts = 16384

[observer.sensors.theta_l]
unit = "turn"
range = 1.0
bits = 18

[observer.noise.random_walk]
tau_ext = 20.0

[observer.noise.input]
tau_m = 1.0e-8
"""
HELD_ARM_CASES = (Drive("small swing", 0.025, 0.5, 0.5, 2.0, 3.0),
                  Drive("large swing", 0.045, 0.5, 0.5, 2.0, 3.0))
HELD_ARM_LONG = Drive("long run", 0.06, 0.2, 0.5, 2.0, 0.0)


# --------------------------------------------------------------------------- subjects

@dataclass(frozen=True)
class Subject:
    """One nonlinear topology: its generated header and module, its actuator."""

    name: str
    include: Path       # the directory holding <name>_observer.h
    module: object      # its generated Python module
    actuator: object    # rfsea_gen.load of the topology file
    cases: tuple        # part 4's drives
    long_drive: Drive   # part 3's drive

    @property
    def ekf(self):
        return self.actuator.observers.ekf


def _load_module(directory, name):
    path = Path(directory) / name / f"{name}_observer.py"
    spec = importlib.util.spec_from_file_location(f"_ekf_bench_{name}_observer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def subject(path, generated, work, cases=CASES, long_drive=LONG_DRIVE):
    """The topology at ``path``: its header from ``generated`` when that holds
    it, else generated into ``work`` with the current templates."""
    import rfsea_gen

    actuator = rfsea_gen.load(path)
    name = actuator.derivation.topology.name
    directory = Path(generated)
    if not (directory / name / f"{name}_observer.h").exists():
        directory = work / "generated"
        exe = ROOT / ".venv" / "bin" / "rfsea-gen"
        subprocess.run([str(exe if exe.exists() else "rfsea-gen"), "generate", "--out",
                        str(directory), str(path)], check=True, capture_output=True)
    return Subject(name, directory / name, _load_module(directory, name), actuator, cases,
                   long_drive)


# --------------------------------------------------------------------------- 4. accuracy

def _case(drive, settle=SETTLE):
    from rfsea_gen.simulate import Case

    return Case(drive.name, drive.name, force_amplitude=drive.force_amplitude,
                force_hz=drive.force_hz, torque_amplitude=drive.torque_amplitude,
                torque_hz=drive.torque_hz, duration=drive.duration, settle=settle)


def run_case(s, drive):
    """simulate's run of ``drive`` on the nonlinear plant, and the EKF's estimates on
    its samples (absolute: simulate's deviations plus the operating point's
    signals; the torque on top of the holding inputs)."""
    from rfsea_gen.plant import nonlinear_plant
    from rfsea_gen.simulate import simulate

    designs, d = s.actuator.observers, s.actuator.derivation
    result = simulate(designs, designs.model, _case(drive), derivation=d)
    plant = nonlinear_plant(d, designs.model)
    u = np.tile(plant.holding, (len(result.t), 1))
    if u.shape[1]:
        u[:, 0] += _case(drive).torque(result.t)
    y = result.measurements + plant.offset
    return result, u, y, s.ekf.run(u, y)[:, 0]


def _rms(error, keep):
    return float(np.sqrt(np.mean(np.asarray(error)[keep] ** 2)))


def accuracy_rows(s):
    """Part 4's rows, and the large-swing samples [u..., y...] for the other parts."""
    rows, table = [], None
    unit = s.actuator.observers.model.units.get(s.ekf.estimated[0], "")
    for drive in s.cases:
        t0 = time.perf_counter()
        result, u, y, ekf = run_case(s, drive)
        keep = result.t >= SETTLE
        rms = {name: _rms(v - result.true_force, keep) for name, v in result.estimates.present()}
        theirs = getattr(result, "ekf", None)
        source = "EKFDesign.run"
        if theirs is not None:
            rms["ekf"] = float(result.ekf_rms)
            gap = float(np.max(np.abs(np.asarray(theirs) - ekf)))
            source = f"simulate (EKFDesign.run on its samples: max difference {gap:.2g})"
        else:
            rms["ekf"] = _rms(ekf - result.true_force, keep)
        swing = ", ".join(f"{k} {v:.3g}" for k, v in result.swing.items())
        cells = ", ".join(f"{k} {rms[k]:.4g}" for k in ("ekf", "kf", "efo", "static")
                          if k in rms)
        rows.append((f"{s.name} {drive.name}", f"RMS error [{unit}]: {cells}",
                     f"swing from the operating point: {swing}; force {drive.force_amplitude:g} "
                     f"{unit} at {drive.force_hz:g} Hz, torque {drive.torque_amplitude:g} at "
                     f"{drive.torque_hz:g} Hz; EKF from {source}; "
                     f"{time.perf_counter() - t0:.0f} s"))
        table = np.column_stack([u, y])[:TABLE]
    return rows, table


# --------------------------------------------------------------------------- 1. host

def _casadi_file(function, name, real, work):
    """CasADi's C of ``function`` renamed ``name`` (so that a double and a float
    copy link together), as a file in ``work``."""
    here = os.getcwd()
    try:
        os.chdir(work)
        path = function.generate(f"{name}_casadi.c", {"with_header": False, "casadi_real": real,
                                                      "casadi_int": "int"})
    finally:
        os.chdir(here)
    path = Path(work) / path
    text = re.sub(rf"\b{function.name()}", name, path.read_text())
    path.write_text(text)
    return path


def _args(n):
    return "".join(f", r[{i}]" for i in range(n))


def ours_unit(s, real, suffix):
    """Our EKF and KF steps, each in a wrapper: ``bench_ours_ekf<suffix>`` ..."""
    p, P, m = s.name, s.name.upper(), s.module
    n = len(m.INPUTS) + len(m.MEASURED)
    return f"""#define {P}_REAL {real}
#include <string.h>
#include "{p}_observer.h"
double bench_ours_ekf{suffix}(void *s, const void *r_);
double bench_ours_kf{suffix}(void *s, const void *r_);
void init_ours_ekf{suffix}(void *s);
void init_ours_kf{suffix}(void *s);
unsigned long size_ours{suffix}(void);

double bench_ours_ekf{suffix}(void *s, const void *r_)
{{
    const {real} *r = (const {real} *)r_;
    return (double){p}_ekf_step(({p}_ekf_t *)s{_args(n)});
}}

double bench_ours_kf{suffix}(void *s, const void *r_)
{{
    const {real} *r = (const {real} *)r_;
    return (double){p}_kf_step(({p}_kf_t *)s{_args(n)});
}}

void init_ours_ekf{suffix}(void *s) {{ {p}_ekf_init(({p}_ekf_t *)s); }}
void init_ours_kf{suffix}(void *s) {{ {p}_kf_init(({p}_kf_t *)s); }}
unsigned long size_ours{suffix}(void)
{{
    return (unsigned long)(sizeof({p}_ekf_t) + sizeof({p}_kf_t));
}}
"""


def casadi_unit(s, file, real, suffix):
    """CasADi's ``ekf_step`` in a wrapper: ``bench_casadi_ekf<suffix>``, the state in
    two buffers swapped each call, started at the design's x0 and P0."""
    from rfsea_gen.ekf import pack

    e = s.ekf
    n, n_p, n_u = e.n, e.n * (e.n + 1) // 2, len(e.inputs)
    f = e.step
    x0 = ", ".join(repr(float(v)) for v in e.x0)
    p0 = ", ".join(repr(float(v)) for v in pack(e.P0))
    return f"""#define casadi_real {real}
#define casadi_int int
#include <string.h>
#include "{file}"
double bench_casadi_ekf{suffix}(void *s, const void *r_);
void init_casadi_ekf{suffix}(void *s);

typedef struct {{ casadi_real x[2][{n}]; casadi_real P[2][{n_p}]; casadi_real est; int cur; }}
    state_t;
static const casadi_real x0_[{n}] = {{{x0}}};
static const casadi_real P0_[{n_p}] = {{{p0}}};

double bench_casadi_ekf{suffix}(void *s_, const void *r_)
{{
    static casadi_int iw[{max(f.sz_iw(), 1)}];
    static casadi_real w[{max(f.sz_w(), 1)}];
    const casadi_real *r = (const casadi_real *)r_;
    state_t *s = (state_t *)s_;
    const casadi_real *arg[4];
    casadi_real *res[3];
    arg[0] = s->x[s->cur];
    arg[1] = s->P[s->cur];
    arg[2] = r;
    arg[3] = r + {n_u};
    res[0] = s->x[1 - s->cur];
    res[1] = s->P[1 - s->cur];
    res[2] = &s->est;
    ekf_step{suffix}(arg, res, iw, w, 0);
    s->cur = 1 - s->cur;
    return (double)s->est;
}}

void init_casadi_ekf{suffix}(void *s_)
{{
    state_t *s = (state_t *)s_;
    memcpy(s->x[0], x0_, sizeof x0_);
    memcpy(s->P[0], P0_, sizeof P0_);
    s->cur = 0;
}}
"""


#: the wrappers the driver times, in its order: (symbol, label, precision, table)
WRAPPERS = (("bench_ours_ekf_d", "ours ekf_step", "double", "abs"),
            ("bench_casadi_ekf_d", "CasADi ekf_step", "double", "abs"),
            ("bench_ours_ekf_f", "ours ekf_step", "float", "abs"),
            ("bench_casadi_ekf_f", "CasADi ekf_step", "float", "abs"),
            ("bench_ours_kf_d", "ours kf_step", "double", "dev"),
            ("bench_ours_kf_f", "ours kf_step", "float", "dev"))


def _rows_c(table, real):
    f = "f" if real == "float" else ""
    return ",\n".join("    {" + ", ".join(repr(float(v)) + f for v in row) + "}" for row in table)


def driver(tables, steps, repeats):
    """The timing program: every wrapper of :data:`WRAPPERS` through a volatile
    pointer, alternately; ``tables`` maps (precision, "abs"/"dev") to rows."""
    decls = "".join(f"double {w}(void *s, const void *r);\nvoid {w.replace('bench_', 'init_')}"
                    f"(void *s);\n" for w, *_ in WRAPPERS)
    data = "".join(f"static const {real} t_{real}_{kind}[NT][NC] = {{\n"
                   f"{_rows_c(rows, real)}\n}};\n" for (real, kind), rows in tables.items())
    ncols = next(iter(tables.values())).shape[1]
    steps_ = ", ".join(w for w, *_ in WRAPPERS)
    inits_ = ", ".join(w.replace("bench_", "init_") for w, *_ in WRAPPERS)
    rows_ = ", ".join(f"t_{r}_{k}" for _, _, r, k in WRAPPERS)
    strides = ", ".join(f"sizeof({r}) * NC" for _, _, r, _ in WRAPPERS)
    return f"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <string.h>
#include <time.h>
#define NT {len(next(iter(tables.values())))}
#define NC {ncols}
#define NF {len(WRAPPERS)}
{decls}unsigned long size_ours_d(void);
{data}
typedef double (*step_fn)(void *, const void *);
typedef void (*init_fn)(void *);
/* volatile: the call cannot be inlined or its loop transformed across steps */
static step_fn volatile steps_[NF] = {{{steps_}}};
static const init_fn inits_[NF] = {{{inits_}}};
static const void *const rows_[NF] = {{{rows_}}};
static const unsigned long stride_[NF] = {{{strides}}};
static union {{ double d[512]; long l; }} states_[NF];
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
    const char *rows = (const char *)rows_[which];
    double acc = 0.0, t0;
    long k;
    memset(s, 0, sizeof states_[which]);
    inits_[which](s);
    t0 = now_();
    for (k = 0; k < {steps}L; ++k)
        acc += steps_[which](s, rows + (unsigned long)(k & (NT - 1)) * stride_[which]);
    t0 = now_() - t0;
    sink_ = acc;
    *sum = acc;
    return t0;
}}

int main(void)
{{
    double best[NF], sum[NF];
    int rep, which;
    if (size_ours_d() > sizeof states_[0]) return 1;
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


def _host_sources(s, table, work):
    """The translation units of part 1, written into ``work``; and the tables."""
    e = s.ekf
    offsets = np.concatenate([e.u0, _offset(s)])   # the KF reads deviations
    tables = {}
    for real in ("double", "float"):
        tables[real, "abs"] = table
        tables[real, "dev"] = table - offsets
    units = {"ours_d.c": ours_unit(s, "double", "_d"), "ours_f.c": ours_unit(s, "float", "_f")}
    for real, suffix in (("double", "_d"), ("float", "_f")):
        file = _casadi_file(e.step, f"ekf_step{suffix}", real, work)
        units[f"casadi{suffix}.c"] = casadi_unit(s, file.name, real, suffix)
    paths = []
    for name, text in units.items():
        (work / name).write_text(text)
        paths.append(work / name)
    return paths, tables


def _offset(s):
    """The measured signals at the operating point (what the linear observers subtract)."""
    from rfsea_gen.plant import nonlinear_plant

    return nonlinear_plant(s.actuator.derivation, s.actuator.observers.model).offset


def _build_host(units, program, include, binary, flags=HOST_FLAGS):
    objects = []
    for src in [*units, program]:
        obj = src.with_suffix(f".{binary.name}.o")
        subprocess.run(["gcc", *flags, "-w", "-I", str(include), "-I", str(src.parent), "-c",
                        str(src), "-o", str(obj)], check=True, capture_output=True, text=True)
        objects.append(str(obj))
    subprocess.run(["gcc", *flags, *objects, "-o", str(binary), "-lm"], check=True,
                   capture_output=True, text=True)
    return binary


def _run_host(binary, runs):
    best, sums = None, None
    for _ in range(runs):
        out = subprocess.run([str(binary)], capture_output=True, text=True, check=True).stdout
        values = [list(map(float, ln.split())) for ln in out.splitlines() if ln.strip()]
        best = [v[0] for v in values] if best is None else [min(b, v[0])
                                                            for b, v in zip(best, values)]
        sums = [v[1] for v in values]
    return best, sums


def _callgrind(binary, work):
    """Instructions of each wrapper per step (inclusive), or None without valgrind."""
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    out = work / "callgrind.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    str(binary)], check=True, capture_output=True, text=True)
    text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                          capture_output=True, text=True, check=True).stdout
    counts = {}
    for line in text.splitlines():
        found = re.match(r"\s*([\d,]+)\s.*?\b(bench_\w+)", line)
        if found:
            counts.setdefault(found.group(2), int(found.group(1).replace(",", "")))
    return {w: counts.get(w, 0) / CALLGRIND_STEPS for w, *_ in WRAPPERS}


def host_rows(s, table, work, args):
    """Part 1's rows."""
    units, tables = _host_sources(s, table, work)
    program = work / "driver.c"
    program.write_text(driver(tables, args.steps, args.repeats))
    binary = _build_host(units, program, s.include, work / "ekf_host")
    times, sums = _run_host(binary, args.runs)
    counts = None
    if not args.no_callgrind:
        program_cg = work / "driver_cg.c"
        program_cg.write_text(driver(tables, CALLGRIND_STEPS, 1))
        counts = _callgrind(_build_host(units, program_cg, s.include, work / "ekf_cg"), work)
    rows = []
    for real, ours, theirs in (("double", 0, 1), ("float", 2, 3)):
        gap = abs(sums[ours] - sums[theirs]) / max(abs(sums[theirs]), 1e-300)
        insns = ""
        if counts:
            insns = (f"; instructions (callgrind) {counts[WRAPPERS[ours][0]]:.0f} vs "
                     f"{counts[WRAPPERS[theirs][0]]:.0f}, ratio "
                     f"{counts[WRAPPERS[ours][0]] / counts[WRAPPERS[theirs][0]]:.2f}")
        rows.append((f"{s.name} host ekf_step {real} -O2",
                     f"ours {times[ours]:.0f} ns, CasADi {times[theirs]:.0f} ns",
                     f"ratio ours/CasADi {times[ours] / times[theirs]:.2f}{insns}; sums of "
                     f"the estimates agree to {gap:.1e}"))
    for real, kf, ekf in (("double", 4, 0), ("float", 5, 2)):
        insns = (f"; instructions {counts[WRAPPERS[kf][0]]:.0f} (EKF/KF "
                 f"{counts[WRAPPERS[ekf][0]] / counts[WRAPPERS[kf][0]]:.1f}x)" if counts else "")
        rows.append((f"{s.name} host kf_step {real} -O2", f"ours {times[kf]:.0f} ns",
                     f"EKF/KF {times[ekf] / times[kf]:.1f}x{insns}"))
    if counts is None and not args.no_callgrind:
        rows.append(("", "", "callgrind: valgrind not found"))
    return rows


# --------------------------------------------------------------------------- 2. Cortex-M4F

def m4_unit(s, kind):
    """A ``noipa`` function that calls the float ``<name>_<kind>_step``."""
    p, P, m = s.name, s.name.upper(), s.module
    names = list(m.INPUTS) + list(m.MEASURED)
    params = "".join(f", float {a}" for a in names)
    passed = "".join(f", {a}" for a in names)
    return f"""#define {P}_REAL float
#include "{p}_observer.h"
float bench_step({p}_{kind}_t *s{params});

__attribute__((noipa)) float bench_step({p}_{kind}_t *s{params})
{{
    return {p}_{kind}_step(s{passed});
}}
"""


def _text_size(obj):
    out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return sum(int(line.split()[1]) for line in out.splitlines()
               if line.startswith(".text"))


def _undefined(obj):
    out = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


def _stack(su_file, top):
    """The frame of ``top`` plus the largest other frame in ``su_file``, and whether
    any frame is dynamic."""
    frames, dynamic = {}, False
    for line in Path(su_file).read_text().splitlines():
        where, size, kind = line.rsplit("\t", 2)
        frames[where.rsplit(":", 1)[-1]] = int(size)
        dynamic |= kind.strip() != "static"
    own = frames.pop(top, 0)
    return own + max(frames.values(), default=0), own, dynamic


def _m4_object(source, work, stem, opt):
    src = work / f"{stem}.c"
    src.write_text(source) if isinstance(source, str) else shutil.copy(source, src)
    obj = work / f"{stem}{opt}.o"
    subprocess.run(["arm-none-eabi-gcc", *M4F, opt, "-std=c99", "-ffunction-sections",
                    "-fdata-sections", "-fstack-usage", "-w", "-I", str(work), "-c", str(src),
                    "-o", str(obj)], check=True, capture_output=True, text=True,
                   cwd=work)
    return obj, obj.with_suffix(".su")


def m4_rows(s, table, work):
    """Part 2's rows: sizes and stack, then cycles by bench/cycles.py's method."""
    if shutil.which("arm-none-eabi-gcc") is None:
        return [(f"{s.name} Cortex-M4F", "skipped", "arm-none-eabi-gcc not found")]
    for header in s.include.glob("*.h"):
        shutil.copy(header, work / header.name)
    casadi = _casadi_file(s.ekf.step, "ekf_step_m4", "float", work)
    rows = []
    for opt in ("-O2", "-Os"):
        figures = {}
        for kind in ("ekf", "kf"):
            obj, su = _m4_object(m4_unit(s, kind), work, f"m4_{kind}", opt)
            total, own, dynamic = _stack(su, "bench_step")
            calls = ", ".join(_undefined(obj)) or "nothing"
            figures[kind] = (_text_size(obj), total, own, dynamic, calls)
        obj, su = _m4_object(casadi, work, "m4_casadi", opt)
        frames = {ln.split("\t")[0].rsplit(":", 1)[-1]: int(ln.split("\t")[1])
                  for ln in su.read_text().splitlines()}
        casadi_text, casadi_calls = _casadi_step_text(obj), ", ".join(_undefined(obj))
        for kind in ("ekf", "kf"):
            text, total, own, dynamic, calls = figures[kind]
            more = ""
            if kind == "ekf":
                more = (f"; CasADi's float ekf_step: .text {casadi_text} B (its step and "
                        f"helpers), stack {max(frames.values(), default=0)} B, calls "
                        f"{casadi_calls or 'nothing'}")
            rows.append((f"{s.name} M4F float {kind}_step {opt}",
                         f".text {text} B, stack {total} B" + (" (dynamic)" if dynamic else ""),
                         f"calls {calls}{more}"))
    return rows + _cycle_rows(s, table, work)


def _casadi_step_text(obj):
    """Bytes of CasADi's step function and the static functions it runs (not the
    metadata functions: names, sparsities, work sizes)."""
    out = subprocess.run(["arm-none-eabi-nm", "-S", "--size-sort", str(obj)],
                         capture_output=True, text=True, check=True).stdout
    total = 0
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT" and (
                parts[3] == "ekf_step_m4" or re.fullmatch(r"casadi_(f\d+|sq|fmin|fmax|sign)",
                                                          parts[3])):
            total += int(parts[1], 16)
    return total


def _cycles_module():
    spec = importlib.util.spec_from_file_location(
        "bench_cycles", Path(__file__).resolve().parent / "cycles.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module     # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _cycle_rows(s, table, work):
    """Cycles per call of the float EKF and KF steps on the Cortex-M4F."""
    if shutil.which("qemu-system-arm") is None:
        return [(f"{s.name} M4F cycles", "skipped", "qemu-system-arm not found")]
    cycles = _cycles_module()
    rows_ekf = table[:cycles.CALLS]
    rows_kf = rows_ekf - np.concatenate([s.ekf.u0, _offset(s)])
    # libm (newlib's sinf, cosf, tanhf): cycles.build links only -lc -lgcc
    libm = [Path("-lm")]
    target = cycles.TARGETS["m4f"]
    rows = []
    for opt in ("-O2", "-Os"):
        found = {}
        for kind, rows_k in (("ekf", rows_ekf), ("kf", rows_kf)):
            # the EKF step takes the KF step's arguments: its program is the KF's renamed
            program = cycles.observer_program(s.name, s.module, rows_k, "kf").replace(
                f"{s.name}_kf_", f"{s.name}_{kind}_")
            try:
                found[kind] = cycles.measure(program, target, opt, "bench_step",
                                             work, f"cyc_{kind}{opt}", (s.include,), libm)
            except Exception as exc:  # noqa: BLE001 - a benchmark reports, it does not stop
                found[kind] = str(exc).strip().splitlines()[-1][:100]
        ekf, kf = found["ekf"], found["kf"]
        if isinstance(ekf, str) or isinstance(kf, str):
            rows.append((f"{s.name} M4F cycles {opt}", "failed",
                         ekf if isinstance(ekf, str) else kf))
            continue
        helpers = ", ".join(f"{n} {c:.0f}" for n, c in sorted(ekf.helper_calls.items()))
        rows.append((f"{s.name} M4F cycles ekf_step {opt}",
                     f"{ekf.mean:.0f} ({min(ekf.cycles)}-{max(ekf.cycles)})",
                     f"kf_step {kf.mean:.0f}: EKF/KF {ekf.mean / kf.mean:.1f}x; "
                     f"{ekf.helper_cycles / ekf.mean:.0%} of the EKF's cycles in libm "
                     f"(calls per step: {helpers or 'none'}); mean over {len(ekf.cycles)} calls"))
    return rows


# --------------------------------------------------------------------------- 3. float and double

def plant_functions(s, substeps=PLANT_SUBSTEPS):
    """CasADi functions of the nonlinear plant: ``plant_step(x, u, F) -> x_next`` (RK4,
    the force held over the sample) and ``plant_y(x) -> y`` (absolute signals)."""
    import casadi as ca

    from rfsea_gen.plant import nonlinear_plant

    d, designs = s.actuator.derivation, s.actuator.observers
    plant = nonlinear_plant(d, designs.model)
    n, n_e = len(plant.initial), plant.n_estimated
    x, u, F = ca.SX.sym("x", n), ca.SX.sym("u", len(plant.holding)), ca.SX.sym("F")
    extra = ca.vertcat(F, ca.SX.zeros(n_e - 1)) if n_e > 1 else F

    def rhs(state):
        return plant.f(ca.vertcat(state, extra), u)[:n]

    h = designs.kalman.sample_time / substeps
    state = x
    for _ in range(substeps):
        k1 = rhs(state)
        k2 = rhs(state + h / 2 * k1)
        k3 = rhs(state + h / 2 * k2)
        k4 = rhs(state + h * k3)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("plant_step", [x, u, F], [state])
    y = ca.Function("plant_y", [x], [plant.h(ca.vertcat(x, ca.SX.zeros(n_e)))])
    return plant, step, y


def long_program(s, plant, functions, steps, drive, checkpoints):
    """The C program of part 3 (with the plant's CasADi file of ``functions``
    included)."""
    m, e = s.module, s.ekf
    n, n_p, n_u, n_y = len(plant.initial), e.n * (e.n + 1) // 2, len(e.inputs), len(m.MEASURED)
    quanta = [s.actuator.observers.spec.sensor_steps[name] for name in m.MEASURED]
    x0 = ", ".join(repr(float(v)) for v in plant.initial)
    hold = ", ".join(repr(float(v)) for v in plant.holding) or "0.0"
    q = ", ".join(repr(float(v)) for v in quanta)
    offset = ", ".join(repr(float(v)) for v in plant.offset)
    u_args = "".join(f", u[{i}]" for i in range(n_u))
    y_args_d = "".join(f", y[{j}]" for j in range(n_y))
    y_args_f = "".join(f", (float)y[{j}]" for j in range(n_y))
    u_args_f = "".join(f", (float)u[{i}]" for i in range(n_u))
    every = max(1, steps // checkpoints)
    settle = int(round(SETTLE / e.sample_time))
    return f"""#include <math.h>
#include <stdio.h>
#include <string.h>
#include "plant_casadi.c"
#include "ekf_double.h"
#include "ekf_float.h"
#define PI_ 3.14159265358979323846

int main(void)
{{
    static casadi_real w[{max(1, *(f.sz_w() for f in functions))}];
    static casadi_int iw[{max(1, *(f.sz_iw() for f in functions))}];
    double x[{n}] = {{{x0}}}, xn[{n}], y[{n_y}], u[{max(n_u, 1)}];
    const double hold[{max(n_u, 1)}] = {{{hold}}}, quanta[{n_y}] = {{{q}}};
    const double offset[{n_y}] = {{{offset}}};   /* the signals at the operating point */
    dbl_ekf_t ed;
    flt_ekf_t ef;
    double max_diff = 0.0, max_swing[{n_y}] = {{0.0}}, se_d = 0.0, se_f = 0.0, se_fd = 0.0;
    double force = 0.0;
    long k, restarts_d = 0, restarts_f = 0, other_d = 0, other_f = 0, kept = 0, at_max = 0;
    int j;
    dbl_ekf_init(&ed);
    flt_ekf_init(&ef);
    for (k = 0; k < {steps}L; ++k) {{
        const double t = {e.sample_time!r} * (double)k;
        const double *arg[3];
        double *res[1];
        double est_d, est_f, diff;
        for (j = 0; j < {max(n_u, 1)}; ++j) u[j] = hold[j];
        u[0] += {drive.torque_amplitude!r} * sin(2.0 * PI_ * {drive.torque_hz!r} * t);
        force = {drive.force_amplitude!r} * sin(2.0 * PI_ * {drive.force_hz!r} * t);
        arg[0] = x;
        res[0] = y;
        plant_y(arg, res, iw, w, 0);
        for (j = 0; j < {n_y}; ++j) {{
            const double dev = fabs(y[j] - offset[j]);
            if (dev > max_swing[j]) max_swing[j] = dev;
            y[j] = quanta[j] * floor(y[j] / quanta[j] + 0.5);
        }}
        est_d = dbl_ekf_step(&ed{u_args}{y_args_d});
        est_f = (double)flt_ekf_step(&ef{u_args_f}{y_args_f});
        diff = fabs(est_f - est_d);
        if (diff > max_diff) {{ max_diff = diff; at_max = k; }}
        se_fd += diff * diff;
        if (ed.status & DBL_STATUS_STATE) ++restarts_d;
        if (ef.status & FLT_STATUS_STATE) ++restarts_f;
        if (ed.status & ~DBL_STATUS_STATE) ++other_d;
        if (ef.status & ~FLT_STATUS_STATE) ++other_f;
        ed.status = 0u;
        ef.status = 0u;
        if (k >= {settle}L) {{
            se_d += (est_d - force) * (est_d - force);
            se_f += (est_f - force) * (est_f - force);
            ++kept;
        }}
        if (k % {every}L == 0) {{
            printf("P");
            for (j = 0; j < {n_p}; ++j) printf(" %.9g", (double)ef.P[j]);
            for (j = 0; j < {n_p}; ++j) printf(" %.17g", ed.P[j]);
            printf("\\n");
        }}
        arg[0] = x;
        arg[1] = u;
        arg[2] = &force;
        res[0] = xn;
        plant_step(arg, res, iw, w, 0);
        memcpy(x, xn, sizeof x);
    }}
    printf("R %.17g %ld %ld %ld %ld %ld %.17g %.17g %.17g", max_diff, at_max, restarts_d,
           restarts_f, other_d, other_f, sqrt(se_d / (double)(kept ? kept : 1)),
           sqrt(se_f / (double)(kept ? kept : 1)), sqrt(se_fd / (double){steps}));
    for (j = 0; j < {n_y}; ++j) printf(" %.17g", max_swing[j]);
    printf("\\n");
    return 0;
}}
"""


def _renamed_header(s, work, prefix, real):
    """The observer header with its prefix renamed (two precisions in one program)."""
    text = (s.include / f"{s.name}_observer.h").read_text()
    text = re.sub(rf"\b{s.name}_", f"{prefix}_", text)
    text = re.sub(rf"\b{s.name.upper()}_", f"{prefix.upper()}_", text)
    path = work / f"ekf_{real}.h"
    path.write_text(f"#define {prefix.upper()}_REAL {real}\n" + text)
    return path


def long_rows(s, work, steps):
    """Part 3's rows."""
    from rfsea_gen.ekf import unpack

    t0 = time.perf_counter()
    plant, step, y = plant_functions(s)
    import casadi as ca

    here = os.getcwd()
    try:
        os.chdir(work)
        gen = ca.CodeGenerator("plant_casadi.c", {"with_header": False, "casadi_real": "double",
                                                  "casadi_int": "int"})
        gen.add(step)
        gen.add(y)
        gen.generate()
    finally:
        os.chdir(here)
    _renamed_header(s, work, "dbl", "double")
    _renamed_header(s, work, "flt", "float")
    src = work / "long.c"
    src.write_text(long_program(s, plant, (step, y), steps, s.long_drive, CHECKPOINTS))
    binary = work / "long"
    subprocess.run(["gcc", *HOST_FLAGS, "-w", "-I", str(work), str(src), "-o", str(binary), "-lm"],
                   check=True, capture_output=True, text=True)
    out = subprocess.run([str(binary)], capture_output=True, text=True, check=True).stdout
    n = s.ekf.n
    n_p = n * (n + 1) // 2
    low_f, low_d, checks = math.inf, math.inf, 0
    result = None
    for line in out.splitlines():
        if line.startswith("P "):
            values = np.array(line.split()[1:], dtype=float)
            low_f = min(low_f, float(np.linalg.eigvalsh(unpack(values[:n_p], n)).min()))
            low_d = min(low_d, float(np.linalg.eigvalsh(unpack(values[n_p:], n)).min()))
            checks += 1
        elif line.startswith("R "):
            result = line.split()[1:]
    diff, at_max = float(result[0]), int(result[1])
    restarts_d, restarts_f, other_d, other_f = map(int, result[2:6])
    rms_d, rms_f, rms_fd = float(result[6]), float(result[7]), float(result[8])
    swing = ", ".join(f"{name} {float(v):.3g}" for name, v in zip(s.module.MEASURED, result[9:]))
    d = s.long_drive
    unit = s.actuator.observers.model.units.get(s.ekf.estimated[0], "")
    return [(f"{s.name} float vs double, {steps:.0e} steps",
             f"max |float - double| {diff:.3g} {unit} ({diff / d.force_amplitude:.2g} of the "
             f"force amplitude {d.force_amplitude:g}) at t = {at_max * s.ekf.sample_time:g} s; "
             f"RMS {rms_fd:.3g} {unit}",
             f"min eigenvalue of P over {checks} checkpoints: float {low_f:.3g}, double "
             f"{low_d:.3g}; restarts (STATUS_STATE): double {restarts_d}, float {restarts_f}; "
             f"other status: double {other_d}, float {other_f} steps"),
            ("", f"RMS error after {SETTLE:g} s: double {rms_d:.4g}, float {rms_f:.4g} {unit}",
             f"swing: {swing}; torque {d.torque_amplitude:g} at {d.torque_hz:g} Hz, force "
             f"{d.force_amplitude:g} at {d.force_hz:g} Hz (held per sample); plant: CasADi C "
             f"of the full equations, RK4 x{PLANT_SUBSTEPS}, double; "
             f"{time.perf_counter() - t0:.0f} s")]


# --------------------------------------------------------------------------- main

def _print(rows):
    widths = [max(len(r[i]) for r in rows) for i in range(2)]
    for r in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(r[:2], widths)) + "  " + r[2])


def _last_line(exc):
    text = str(exc).strip().splitlines()
    if isinstance(exc, subprocess.CalledProcessError) and exc.stderr:
        text = str(exc.stderr).strip().splitlines() or text
    return text[-1][:160] if text else repr(exc)


def _part(rows, title, fn):
    try:
        rows.extend(fn())
    except Exception as exc:  # noqa: BLE001 - report and go on to the next part
        rows.append((title, "failed", _last_line(exc)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", type=Path, action="append",
                        help="nonlinear topology files (default: derive/arm_sea.toml)")
    parser.add_argument("--generated", type=Path, default=GENERATED,
                        help="where the headers are (default generated/; a topology not "
                             "there is generated for the run)")
    parser.add_argument("--steps", type=int, default=100000, help="host steps per timing")
    parser.add_argument("--runs", type=int, default=5, help="host processes")
    parser.add_argument("--repeats", type=int, default=7, help="timings per process")
    parser.add_argument("--long-steps", type=int, default=10_000_000,
                        help="steps of the float/double run (default 10^7: 20-40 s)")
    parser.add_argument("--no-callgrind", action="store_true", help="skip the callgrind count")
    parser.add_argument("--held-arm", action="store_true",
                        help="also the script's own held-arm topology (HELD_ARM)")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"bench/ekf.py  (host: gcc {' '.join(HOST_FLAGS)}, best of {args.repeats} x "
          f"{args.runs} runs of {args.steps} steps; load average {load:.2f} on "
          f"{os.cpu_count()} CPUs)")
    rows = []
    chosen = [(path, CASES, LONG_DRIVE) for path in args.topology or [TOPOLOGY]]
    if args.held_arm:
        chosen.append((HELD_ARM, HELD_ARM_CASES, HELD_ARM_LONG))
    for path, cases, long_drive in chosen:
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            if path is HELD_ARM:
                path = work / "held_arm.toml"
                path.write_text(HELD_ARM)
            try:
                s = subject(path, args.generated, work, cases, long_drive)
            except Exception as exc:  # noqa: BLE001
                rows.append((str(path), "failed", _last_line(exc)))
                continue
            if s.ekf is None:
                rows.append((s.name, "no EKF", "the model is linear or has no EKF"))
                continue
            try:
                found, table = accuracy_rows(s)
            except Exception as exc:  # noqa: BLE001 - report and go on
                found, table = [(f"{s.name} accuracy", "failed", _last_line(exc))], None
            if table is not None:
                _part(rows, f"{s.name} host", lambda: host_rows(s, table, work, args))
                _part(rows, f"{s.name} Cortex-M4F", lambda: m4_rows(s, table, work))
            _part(rows, f"{s.name} float vs double", lambda: long_rows(s, work, args.long_steps))
            rows.extend(found)
    _print(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
