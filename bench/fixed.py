"""Figures of the integer-only observers (``<name>_observer_q.h``), in one run.

For every shipped topology: the count ranges and the estimate's format, the
RMS difference of the integer KF and EFO steps (their bit-exact Python
references) from the double KF and EFO on the paper's Case 2, how many of the
step's accumulators are int32 and int64, and the code size of
``<name>_kfq_step`` and ``<name>_efoq_step`` for the Cortex-M0 and the
Cortex-M3 (``arm-none-eabi-gcc -mthumb -Os``), with their instruction counts.
Cycles are ``bench/cycles.py``'s (``--generated DIR`` measures a tree with the
header).

    .venv/bin/python bench/fixed.py
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import rfsea_gen  # noqa: E402
from rfsea_gen import render  # noqa: E402
from rfsea_gen.context import context  # noqa: E402
from rfsea_gen.fixed import (FixedEFOReference, FixedKalman, counts, fixed_context,  # noqa: E402
                             fixed_design, fixed_efo_design)
from rfsea_gen.simulate import CASES, run_observers, simulate  # noqa: E402

TEMPLATE = "observer_q.h.j2"


def header(act) -> str:
    ctx = {**context(act.observers, act.derivation),
           "q": fixed_context(act.observers, act.derivation)}
    module = render._environment().get_template(TEMPLATE).make_module({"ctx": ctx})
    name = ctx["name"]
    return render._preamble(TEMPLATE, f"{name}/{name}_observer_q.h", ctx, module) + str(module)


def rms_against_double(act) -> float:
    d = fixed_design(act.observers)
    case = CASES["paper-2"]
    result = simulate(act.observers, act.model, case)
    torque = case.torque(result.t)
    reference = run_observers(act.observers, torque, result.measurements).kf
    columns = np.column_stack([counts(np.column_stack([torque] * len(act.model.inputs)),
                                      d.u_lsb), counts(result.measurements, d.y_lsb)])
    estimate = FixedKalman(d).run(columns) * d.est_lsb
    return float(np.sqrt(np.mean((estimate - reference) ** 2)))


def efo_rms_against_double(act) -> float:
    d = fixed_efo_design(act.observers)
    case = CASES["paper-2"]
    result = simulate(act.observers, act.model, case)
    reference = run_observers(act.observers, case.torque(result.t), result.measurements).efo
    estimate = FixedEFOReference(d).run(counts(result.measurements, d.y_lsb)) * d.est_lsb
    return float(np.sqrt(np.mean((estimate - reference) ** 2)))


def accumulators(act) -> str:
    """int32 / int64 accumulators of the KF and the EFO steps."""
    d, e = fixed_design(act.observers), fixed_efo_design(act.observers)
    kf = (*d.innovation, *d.fused, d.correct)
    efo = (*e.filter, e.estimate)
    return (f"KF {sum(not r.wide for r in kf)}/{sum(r.wide for r in kf)}, "
            f"EFO {sum(not r.wide for r in efo)}/{sum(r.wide for r in efo)}")


def code_size(act, cpu, workdir: Path, kind="kf"):
    """(.text bytes, instructions) of a wrapper around the inlined step (``kind``
    "kf" or "efo")."""
    name = act.derivation.topology.name
    (workdir / f"{name}_observer_q.h").write_text(header(act))
    n = len(act.model.outputs) + (len(act.model.inputs) if kind == "kf" else 0)
    params = ", ".join(f"int32_t a{i}" for i in range(n))
    args = "".join(f", a{i}" for i in range(n))
    src = workdir / f"{name}_{cpu}_{kind}.c"
    src.write_text(f'#include "{name}_observer_q.h"\n'
                   f"int32_t step_({name}_{kind}q_t *s, {params});\n"
                   f"int32_t step_({name}_{kind}q_t *s, {params}) "
                   f"{{ return {name}_{kind}q_step(s{args}); }}\n")
    obj = src.with_suffix(".o")
    subprocess.run(["arm-none-eabi-gcc", f"-mcpu={cpu}", "-mthumb", "-Os", "-std=c99",
                    "-I", str(workdir), "-c", str(src), "-o", str(obj)], check=True)
    size = subprocess.run(["arm-none-eabi-size", str(obj)], check=True, capture_output=True,
                          text=True).stdout.splitlines()[-1].split()[0]
    dump = subprocess.run(["arm-none-eabi-objdump", "-d", str(obj)], check=True,
                          capture_output=True, text=True).stdout
    instructions = sum(1 for line in dump.splitlines()
                       if line.count("\t") >= 2 and ".word" not in line)
    return int(size), instructions


def main():
    have_arm = shutil.which("arm-none-eabi-gcc") is not None
    print("topology | counts accepted | estimate LSB, full scale | RMS vs double KF / EFO | "
          "int32/int64 accumulators | M0 -Os .text / instructions KF, EFO | "
          "M3 -Os .text / instructions KF, EFO")
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted((ROOT / "derive").glob("*.toml")):
            act = rfsea_gen.load(path)
            d = fixed_design(act.observers)
            unit = act.model.units[act.model.estimated[0]]
            ranges = ", ".join(f"{y} {v}" for y, v in zip(act.model.outputs, d.y_max))
            sizes = [", ".join(f"{s} B / {i}" for s, i in
                               (code_size(act, cpu, Path(tmp), kind) for kind in ("kf", "efo")))
                     if have_arm else "-" for cpu in ("cortex-m0", "cortex-m3")]
            print(f"{path.stem} | {ranges} | {d.est_lsb:g} {unit}, {d.est_max * d.est_lsb:g} | "
                  f"{rms_against_double(act):.4f} / {efo_rms_against_double(act):.4f} {unit} | "
                  f"{accumulators(act)} | " + " | ".join(sizes))


if __name__ == "__main__":
    main()
