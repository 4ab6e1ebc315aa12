"""Firmware figures of the generated observer headers, measured in one run.

For every topology in generated/ (observer and control headers in one
object): Cortex-M4F code size (.text of each step function and in all, .rodata) and stack use (-fstack-usage) in float and in double
(the double build needs the soft-float helpers; only float is meant for an
M4F), and host steps per second of the KF and EFO steps in both precisions.

    .venv/bin/python bench/firmware.py [--generated DIR]

``--generated`` measures another copy of ``generated/`` (an earlier one, to
compare a template change).
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_firmware import M4F, _sections, _stack, _symbols, _wrappers  # noqa: E402

HOST_BENCH = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "{name}_observer.h"
static double now(void) {{ struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
                           return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec; }}
int main(void)
{{
    {name}_kf_t kf; {name}_efo_t efo; volatile {name}_real sink = 0;
    long k, n = 20000000; double t0, best_kf = 1e9, best_efo = 1e9; int r;
    for (r = 0; r < 5; ++r) {{
        {name}_kf_init(&kf); {name}_efo_init(&efo);
        t0 = now();
        for (k = 0; k < n; ++k) sink = {name}_kf_step(&kf{kf_args});
        if (now() - t0 < best_kf) best_kf = now() - t0;
        t0 = now();
        for (k = 0; k < n; ++k) sink = {name}_efo_step(&efo{efo_args});
        if (now() - t0 < best_efo) best_efo = now() - t0;
    }}
    (void)sink;
    printf("%.4g %.4g\n", (double)n / best_kf, (double)n / best_efo);
    return 0;
}}
"""


def _signal_args(module, real):
    """Arguments that vary with k so nothing is hoisted out of the loop."""
    names = list(module.INPUTS) + list(module.MEASURED)
    return [f"({real})(1e-6 * (double)(k % {97 + 10 * i}))" for i, _ in enumerate(names)]


GENERATED = ROOT / "generated"


def m4f_row(name, real, work):
    gcc = shutil.which("arm-none-eabi-gcc")
    src = work / f"fw_{real}.c"
    controller = (GENERATED / name / f"{name}_control.h").exists()
    src.write_text(_wrappers(name, real, controller))
    obj = work / f"fw_{real}.o"
    flags = [f for f in M4F if f != "-Werror" and f != "-Wdouble-promotion"]
    subprocess.run([gcc, *flags, f"-I{GENERATED / name}", "-c", str(src), "-o",
                    str(obj)], check=True, cwd=work)
    (work / "fw.su").write_text((work / f"fw_{real}.su").read_text())
    symbols = _symbols("arm-none-eabi-nm", obj)
    sections = _sections("arm-none-eabi-size", obj)
    stack = _stack(work)
    # a topology without a controller has no control step: its columns are 0
    ctl = (symbols["fw_ctl_step"][1], stack["fw_ctl_step"]) if controller else (0, 0)
    return (symbols["fw_kf_step"][1], stack["fw_kf_step"], symbols["fw_efo_step"][1],
            stack["fw_efo_step"], *ctl, sections.get(".text", 0), sections.get(".rodata", 0))


def host_rate(name, real, work, module):
    args = _signal_args(module, real)
    n_in = len(module.INPUTS)
    src = work / f"host_{real}.c"
    src.write_text(HOST_BENCH.format(name=name, kf_args="".join(", " + a for a in args),
                                     efo_args="".join(", " + a for a in args[n_in:])))
    exe = work / f"host_{real}"
    subprocess.run(["cc", "-std=c99", "-O2", f"-D{name.upper()}_REAL={real}",
                    f"-I{GENERATED / name}", str(src), "-o", str(exe)], check=True)
    kf, efo = subprocess.run([str(exe)], capture_output=True, text=True,
                             check=True).stdout.split()
    return float(kf), float(efo)


def main():
    global GENERATED
    from harness import generated_module
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generated", type=Path, default=GENERATED,
                        help="the generated/ directory to measure")
    GENERATED = parser.parse_args().generated.resolve()
    names = sorted(p.name for p in GENERATED.iterdir() if p.is_dir())
    have_arm = shutil.which("arm-none-eabi-gcc") is not None
    print("Cortex-M4F (-Os, fpv4-sp-d16 hard float) and host (cc -O2) figures per topology\n")
    print(f"{'header':24s} {'real':6s} {'kf_step':>14s} {'efo_step':>14s} {'ctl_step':>14s} {'.text':>7s} "
          f"{'.rodata':>7s}   {'host kf':>12s} {'host efo':>12s}")
    print(f"{'':24s} {'':6s} {'code/stack B':>14s} {'code/stack B':>14s} {'code/stack B':>14s} {'B':>7s} {'B':>7s}"
          f"   {'steps/s':>12s} {'steps/s':>12s}")
    for name in names:
        module = generated_module(name)
        for real in ("float", "double"):
            with tempfile.TemporaryDirectory() as tmp:
                work = Path(tmp)
                if have_arm:
                    kf, kf_st, efo, efo_st, ctl, ctl_st, text, rodata = m4f_row(name, real, work)
                    arm = (f"{kf:>7d}/{kf_st:<6d} {efo:>7d}/{efo_st:<6d} {ctl:>7d}/{ctl_st:<6d} "
                           f"{text:>7d} {rodata:>7d}")
                else:
                    arm = f"{'(no arm-none-eabi-gcc)':>60s}"
                rate_kf, rate_efo = host_rate(name, real, work, module)
            print(f"{name:24s} {real:6s} {arm}   {rate_kf:12.3g} {rate_efo:12.3g}")
    print("\ntargets: RFSEA KF step (float) < 1024 B code and < 128 B stack")


if __name__ == "__main__":
    main()
