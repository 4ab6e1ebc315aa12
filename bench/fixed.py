"""Figures of the integer-only Kalman filter (``<name>_observer_q.h``), in one run.

For every shipped topology: the count ranges and the estimate's format, the
RMS difference of the integer step (its bit-exact Python reference) from the
double KF on the paper's Case 2, and the code size of ``<name>_kfq_step`` for
the Cortex-M0 and the Cortex-M3 (``arm-none-eabi-gcc -mthumb -Os``), with its
instruction count. Cycles are ``bench/cycles.py``'s (it measures the header
once it is in ``generated/``).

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
from rfsea_gen.fixed import FixedKalman, counts, fixed_context, fixed_design  # noqa: E402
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


def code_size(act, cpu, workdir: Path):
    """(.text bytes, instructions) of a wrapper around the inlined step."""
    name = act.derivation.topology.name
    (workdir / f"{name}_observer_q.h").write_text(header(act))
    n = len(act.model.inputs) + len(act.model.outputs)
    params = ", ".join(f"int32_t a{i}" for i in range(n))
    args = "".join(f", a{i}" for i in range(n))
    src = workdir / f"{name}_{cpu}.c"
    src.write_text(f'#include "{name}_observer_q.h"\n'
                   f"int32_t step_({name}_kfq_t *kf, {params});\n"
                   f"int32_t step_({name}_kfq_t *kf, {params}) "
                   f"{{ return {name}_kfq_step(kf{args}); }}\n")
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
    print("topology | counts accepted | estimate LSB, full scale | RMS vs double KF | "
          "M0 -Os .text / instructions | M3 -Os .text / instructions")
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted((ROOT / "derive").glob("*.toml")):
            act = rfsea_gen.load(path)
            d = fixed_design(act.observers)
            unit = act.model.units[act.model.estimated[0]]
            ranges = ", ".join(f"{y} {v}" for y, v in zip(act.model.outputs, d.y_max))
            sizes = ([code_size(act, cpu, Path(tmp)) for cpu in ("cortex-m0", "cortex-m3")]
                     if have_arm else [("-", "-")] * 2)
            print(f"{path.stem} | {ranges} | {d.est_lsb:g} {unit}, {d.est_max * d.est_lsb:g} | "
                  f"{rms_against_double(act):.4f} {unit} | "
                  + " | ".join(f"{s} B / {i}" for s, i in sizes))


if __name__ == "__main__":
    main()
