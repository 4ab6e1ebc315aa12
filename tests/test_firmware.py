"""Firmware-grade checks of the generated observer headers.

* Cortex-M4F: every header compiles in float with the firmware flags; the
  object of the KF, the EFO and the controller calls nothing (no
  double-precision helpers ``__aeabi_d*``, no libm); the extended Kalman
  filter of a nonlinear model calls exactly the float libm functions of its
  model (``sinf``, ...), never a double one; neither has writable static
  data, and their code size and stack use are reported and held to targets.
* ARM Linux under qemu-arm: the float build runs on a paper Case 2 run and
  matches the host float build bit for bit.
* Host: the harness is clean under AddressSanitizer/UBSan and cppcheck.

The host builds drive the headers with the shared harness (``harness.Harness``).
Toolchains that are missing make these tests skip with the reason, unless
``RFSEA_REQUIRE_TOOLCHAINS=1`` (set by CI), which turns a skip into a failure.
"""

import os
import re

import numpy as np
import pytest

from harness import (GENERATED, LANGUAGES, SHIPPED, WARNINGS, Harness, compile_harness, compiler,
                     generated_module, read_rows, run, run_binary, tool, write_rows)

pytestmark = pytest.mark.slow

M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-Os",
       "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-fstack-usage"]
KF_STEP_CODE_LIMIT = 1024   # bytes of .text for the KF step
KF_STEP_STACK_LIMIT = 128   # bytes of stack for the KF step
# the EKF (arm_sea: 5 states, 961 operations per step, measured 6.1 kB of
# .text, 232 B of stack in predict): room for a few more states
EKF_CODE_LIMIT = 16384      # bytes of .text for the whole EKF
EKF_STACK_LIMIT = 512       # bytes of stack for any EKF function


def _api(name):
    mod = generated_module(name)
    return list(mod.INPUTS), list(mod.MEASURED)


def _wrappers(name, real, controller=True):
    """A translation unit that instantiates every function of the observer and
    control headers (they are static inline, so nothing is emitted unless used)
    but the EKF's (:func:`_ekf_wrappers`); ``controller`` False: the topology
    has none, so no control header."""
    inputs, measured = _api(name)
    P, p = name.upper(), name
    params = lambda names: "".join(f", {real} {n}" for n in names)  # noqa: E731
    args = lambda names: "".join(f", {n}" for n in names)  # noqa: E731
    return f"""#define {P}_REAL {real}
#include "{name}_observer.h"
void fw_kf_init({p}_kf_t *kf) {{ {p}_kf_init(kf); }}
void fw_kf_init_from({p}_kf_t *kf{params(measured)}) {{ {p}_kf_init_from(kf{args(measured)}); }}
{real} fw_kf_update({p}_kf_t *kf{params(measured)}) {{ return {p}_kf_update(kf{args(measured)}); }}
void fw_kf_predict({p}_kf_t *kf{params(inputs)}) {{ {p}_kf_predict(kf{args(inputs)}); }}
{real} fw_kf_step({p}_kf_t *kf{params(inputs + measured)}) {{ return {p}_kf_step(kf{args(inputs + measured)}); }}
void fw_efo_init({p}_efo_t *efo) {{ {p}_efo_init(efo); }}
void fw_efo_init_from({p}_efo_t *efo{params(measured)}) {{ {p}_efo_init_from(efo{args(measured)}); }}
{real} fw_efo_step({p}_efo_t *efo{params(measured)}) {{ return {p}_efo_step(efo{args(measured)}); }}
""" + (f"""#include "{name}_control.h"
void fw_ctl_init({p}_ctl_t *ctl, unsigned int mode, {real} M_g, {real} B_g, {real} K_g) {{ {p}_ctl_init(ctl, mode, M_g, B_g, K_g); }}
{real} fw_ctl_step({p}_ctl_t *ctl, {real} ref{params(measured)}) {{ return {p}_ctl_step(ctl, ref{args(measured)}); }}
void fw_ctl_rest_from({p}_ctl_t *ctl{params(measured)}) {{ {p}_ctl_rest_from(ctl{args(measured)}); }}
""" if controller else "")


def _ekf_wrappers(name, real):
    """A translation unit that instantiates every function of the extended Kalman
    filter (a nonlinear model's observer header has one)."""
    inputs, measured = _api(name)
    P, p = name.upper(), name
    params = lambda names: "".join(f", {real} {n}" for n in names)  # noqa: E731
    args = lambda names: "".join(f", {n}" for n in names)  # noqa: E731
    return f"""#define {P}_REAL {real}
#include "{name}_observer.h"
void fw_ekf_init({p}_ekf_t *ekf) {{ {p}_ekf_init(ekf); }}
{real} fw_ekf_update({p}_ekf_t *ekf{params(measured)}) {{ return {p}_ekf_update(ekf{args(measured)}); }}
void fw_ekf_predict({p}_ekf_t *ekf{params(inputs)}) {{ {p}_ekf_predict(ekf{args(inputs)}); }}
{real} fw_ekf_step({p}_ekf_t *ekf{params(inputs + measured)}) {{ return {p}_ekf_step(ekf{args(inputs + measured)}); }}
"""


def _wrapper_sources(act, real):
    """``{stem: source}``: the KF, EFO and controller functions (``fw``) and, for
    a topology with an EKF, the EKF's (``ekf``)."""
    sources = {"fw": _wrappers(act.name, real, act.controller is not None)}
    if act.observers.ekf is not None:
        sources["ekf"] = _ekf_wrappers(act.name, real)
    return sources


def _float_libm(name):
    """The float libm functions the header's EKF calls: each ``<NAME>_SIN_(...)``
    used in an assignment is ``sinf`` in a float build."""
    header = (GENERATED / name / f"{name}_observer.h").read_text()
    return sorted({f.lower() + "f" for f in re.findall(rf"=\s*{name.upper()}_([A-Z]+)_\(", header)})


def _symbols(nm, obj):
    """name -> (type letter, size) from ``nm -S``."""
    out = {}
    for line in run([nm, "-S", obj]).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4:
            out[parts[3]] = (parts[2], int(parts[1], 16))
    return out


def _undefined(obj):
    """The symbols ``obj`` needs from elsewhere (``nm -u``: one ``U name`` a line)."""
    out = run([tool("arm-none-eabi-nm"), "-u", obj]).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


def _sections(size_tool, obj):
    out = {}
    for line in run([size_tool, "-A", obj]).stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            out[parts[0]] = out.get(parts[0], 0) + int(parts[1])
    return out


@pytest.fixture(scope="module")
def m4f_objects(tmp_path_factory, shipped_actuator):
    """name -> its work directory with ``fw.o`` (KF, EFO, controller) and, for a
    topology with an EKF, ``ekf.o`` (and their ``.su`` stack reports)."""
    gcc = tool("arm-none-eabi-gcc")
    built = {}
    for name in SHIPPED:
        work = tmp_path_factory.mktemp(f"m4f_{name}")
        for stem, source in _wrapper_sources(shipped_actuator(name), "float").items():
            src = work / f"{stem}.c"
            src.write_text(source)
            run([gcc, *M4F, f"-I{GENERATED / name}", "-c", src, "-o", work / f"{stem}.o"],
                cwd=work)
        built[name] = work
    return built


@pytest.mark.parametrize("name", SHIPPED)
def test_m4f_object_calls_nothing(m4f_objects, name):
    undefined = _undefined(m4f_objects[name] / "fw.o")
    assert not [s for s in undefined if s.startswith("__aeabi_d")], undefined
    assert undefined == [], f"calls into libraries: {undefined}"


#: the shipped topologies whose observer header has an extended Kalman filter
#: (a nonlinear model's)
WITH_EKF = [n for n in SHIPPED
            if "_ekf_step(" in (GENERATED / n / f"{n}_observer.h").read_text()]


def test_a_shipped_topology_has_an_ekf():
    assert WITH_EKF


@pytest.mark.parametrize("name", WITH_EKF)
def test_m4f_ekf_calls_only_the_float_libm_functions_it_uses(m4f_objects, name):
    """The float EKF calls sinf, cosf, tanhf ... of its model (from libm, hence
    -lm), no double function (sin, __aeabi_d*), nothing else."""
    obj = m4f_objects[name] / "ekf.o"
    assert obj.exists()
    undefined = _undefined(obj)
    used = _float_libm(name)
    assert used, "an EKF of a nonlinear model calls a nonlinear function"
    assert not [s for s in undefined if s.startswith("__aeabi_d") or s + "f" in used], undefined
    assert undefined == used, f"calls into libraries: {undefined}, expected {used}"


@pytest.mark.parametrize("name", SHIPPED)
def test_m4f_object_has_no_writable_static_data(m4f_objects, name):
    for obj in sorted(m4f_objects[name].glob("*.o")):
        sections = _sections(tool("arm-none-eabi-size"), obj)
        assert sections.get(".data", 0) == 0 and sections.get(".bss", 0) == 0, (obj.name,
                                                                                sections)
        symbols = _symbols(tool("arm-none-eabi-nm"), obj)
        assert not [s for s, (kind, _) in symbols.items() if kind in "dDbB"], (obj.name,
                                                                                symbols)


def _stack(work, stem="fw"):
    usage = {}
    for line in (work / f"{stem}.su").read_text().splitlines():
        where, size, _ = line.split("\t")
        usage[where.rsplit(":", 1)[-1]] = int(size)
    return usage


@pytest.mark.parametrize("name", SHIPPED)
def test_m4f_code_size_and_stack(m4f_objects, name, record_property):
    work = m4f_objects[name]
    symbols = _symbols(tool("arm-none-eabi-nm"), work / "fw.o")
    sections = _sections(tool("arm-none-eabi-size"), work / "fw.o")
    stack = _stack(work)
    code = {f: symbols[f][1] for f in symbols if f.startswith("fw_")}
    report = (f"{name} M4F float: .text {sections.get('.text', 0)} B, .rodata "
              f"{sections.get('.rodata', 0)} B; kf_step {code['fw_kf_step']} B code, "
              f"{stack['fw_kf_step']} B stack; efo_step {code['fw_efo_step']} B, "
              f"{stack['fw_efo_step']} B stack")
    if "fw_ctl_step" in code:
        report += f"; ctl_step {code['fw_ctl_step']} B, {stack['fw_ctl_step']} B stack"
    ekf = (work / "ekf.o").exists()
    if ekf:
        ekf_text = _sections(tool("arm-none-eabi-size"), work / "ekf.o").get(".text", 0)
        ekf_stack = _stack(work, "ekf")
        report += (f"; EKF .text {ekf_text} B, stack up to {max(ekf_stack.values())} B "
                   f"({', '.join(f'{f} {v}' for f, v in sorted(ekf_stack.items()) if v)})")
    print(report)
    record_property("m4f", report)
    assert code["fw_kf_step"] < KF_STEP_CODE_LIMIT, report
    assert stack["fw_kf_step"] < KF_STEP_STACK_LIMIT, report
    assert all(v < KF_STEP_STACK_LIMIT for v in stack.values()), stack
    if ekf:
        assert ekf_text < EKF_CODE_LIMIT, report
        assert all(v < EKF_STACK_LIMIT for v in ekf_stack.values()), report


# --------------------------------------------------------------------------- qemu-arm


def _main_harness(name):
    return Harness(name, generated_module(name)).main()


@pytest.mark.parametrize("name", SHIPPED)
def test_qemu_arm_float_matches_host_bit_for_bit(tmp_path, case2, name):
    cross, qemu = tool("arm-linux-gnueabihf-gcc"), tool("qemu-arm")
    source = _main_harness(name)
    arm, _ = compile_harness(source, tmp_path, "arm", name, real="float", cc=cross,
                             flags=("-O2", "-static"))
    host, _ = compile_harness(source, tmp_path, "host", name, real="float")
    rows = case2(name)
    data = write_rows(tmp_path / "in.bin", rows)
    run_binary(arm, data, tmp_path / "arm.bin", runner=[qemu])
    run_binary(host, data, tmp_path / "host.bin")
    on_arm, native = read_rows(tmp_path / "arm.bin", 3), read_rows(tmp_path / "host.bin", 3)
    assert on_arm.shape == (len(rows), 3)
    # both follow IEEE single precision without contraction (-std=c99 implies
    # -ffp-contract=off), so every operation rounds the same way (the harness
    # widens the float results to double, exactly)
    assert np.array_equal(on_arm.view(np.uint64), native.view(np.uint64))


# --------------------------------------------------------------------------- host hygiene


def test_sanitizers_are_clean(tmp_path, case2):
    name = "rfsea"
    exe, _ = compile_harness(_main_harness(name), tmp_path, "asan", name,
                             flags=("-O1", "-g", "-fsanitize=address,undefined",
                                    "-fno-sanitize-recover=all"))
    rows = np.array(case2(name))
    rows[100, 1] = np.nan     # a bad sample on the way: skipped, flagged, no UB
    rows[200, 2] = np.inf
    rows[300, 0] = -np.inf
    data = write_rows(tmp_path / "in.bin", rows)
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1:abort_on_error=1",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
    run_binary(exe, data, tmp_path / "out.bin", env=env)
    assert np.all(np.isfinite(read_rows(tmp_path / "out.bin", 3)))


@pytest.mark.parametrize("kind", ["main", "nonfinite", "interleaved"])
def test_cppcheck_is_clean(tmp_path, kind):
    cppcheck = tool("cppcheck")
    for name in SHIPPED:
        src = tmp_path / f"{name}.c"
        src.write_text(getattr(Harness(name, generated_module(name)), kind)())
        proc = run([cppcheck, "--std=c99", "--enable=warning,style,performance,portability",
                    "--error-exitcode=1", "--inline-suppr", "--quiet",
                    "--suppress=missingIncludeSystem", f"-I{GENERATED / name}", src])
        findings = [ln for ln in proc.stderr.splitlines() if re.search(r"\b(error|warning|style)\b", ln)]
        assert findings == [], "\n".join(findings)


@pytest.mark.parametrize("order", [("observer", "control"), ("control", "observer")])
@pytest.mark.parametrize("language", list(LANGUAGES))
@pytest.mark.parametrize("real", ["float", "double"])
def test_headers_combine_in_either_order(tmp_path, shipped_actuator, order, language, real):
    cc = compiler(language)
    for name in SHIPPED:
        # a topology without a controller has the observer header alone
        kinds = [k for k in order
                 if k == "observer" or shipped_actuator(name).controller is not None]
        src = tmp_path / f"{name}.c"
        src.write_text(f"#define {name.upper()}_REAL {real}\n"
                       + "".join(f'#include "{name}_{kind}.h"\n' for kind in kinds)
                       + f"int main(void) {{ {name}_kf_t kf; {name}_kf_init(&kf); "
                       f"return (int)kf.status; }}\n")
        run([cc, *LANGUAGES[language], "-O2", *WARNINGS, f"-I{GENERATED / name}", src, "-o",
             tmp_path / name])


@pytest.mark.parametrize("real", ["float", "double"])
def test_cppcheck_is_clean_on_every_function(tmp_path, shipped_actuator, real):
    """Both headers together, every function instantiated (init_from, the fault
    paths, rest_from, the EKF): cppcheck finds nothing."""
    cppcheck = tool("cppcheck")
    for name, stem, source in [(n, stem, source) for n in SHIPPED for stem, source in
                               _wrapper_sources(shipped_actuator(n), real).items()]:
        src = tmp_path / f"{name}_{stem}_{real}.c"
        src.write_text(source)
        proc = run([cppcheck, "--std=c99", "--enable=warning,style,performance,portability",
                    "--error-exitcode=1", "--inline-suppr", "--quiet",
                    "--suppress=missingIncludeSystem", f"-I{GENERATED / name}", src])
        findings = [ln for ln in proc.stderr.splitlines() if re.search(r"\b(error|warning|style)\b", ln)]
        assert findings == [], "\n".join(findings)
