"""The cycle counter of bench/cycles.py, checked against counts worked out by hand.

* The TRM tables (``m0_cycles``, ``m4_cycles``) on single instructions, and the
  attribution of a trace to the calls of one function, on made-up traces.
* Under qemu-system-arm (slow): small hand-written functions whose cycles are
  known from the Cortex-M0 and Cortex-M4 TRMs (a counted loop, loads and
  stores, push and pop, FPU arithmetic), the soft-float helper calls of a
  float product on the Cortex-M0, and a generated KF step: two traces of the
  same image give the same cycles, and the figure is in a sane range.

Missing toolchains skip the qemu tests, or fail them under
``RFSEA_REQUIRE_TOOLCHAINS=1``.
"""

import importlib.util
import sys

import pytest

from harness import GENERATED, ROOT, SHIPPED, tool

_spec = importlib.util.spec_from_file_location("bench_cycles", ROOT / "bench" / "cycles.py")
cycles = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = cycles   # its dataclasses look their module up there
_spec.loader.exec_module(cycles)

Instruction = cycles.Instruction


def insn(mnemonic, operands="", pc=0x100, size=2, function="f"):
    return Instruction(pc, size, mnemonic, operands, function)


# --------------------------------------------------------------------------- the tables

@pytest.mark.parametrize("mnemonic,operands,taken,expected", [
    ("adds", "r0, r0, #1", False, 1),
    ("muls", "r0, r1, r0", False, 1),
    ("ldr", "r3, [pc, #12]", False, 2),
    ("str", "r1, [sp, #4]", False, 2),
    ("push", "{r4, r5, r6, lr}", False, 5),
    ("pop", "{r4, r5, r6}", False, 4),
    ("pop", "{r4, r5, pc}", False, 6),
    ("ldmia", "r0!, {r1, r2, r3}", False, 4),
    ("bne", "120 <f+0x20>", True, 3),
    ("bne", "120 <f+0x20>", False, 1),
    ("b", "120 <f+0x20>", True, 3),
    ("bl", "200 <g>", True, 4),
    ("bx", "lr", True, 3),
    ("mov", "pc, r3", True, 3),
])
def test_m0_table(mnemonic, operands, taken, expected):
    assert cycles.m0_cycles(insn(mnemonic, operands), taken) == expected


@pytest.mark.parametrize("mnemonic,operands,taken,previous,expected", [
    ("adds", "r0, r0, #1", False, None, 1),
    ("mla", "r0, r1, r2, r3", False, None, 2),
    ("ldr", "r1, [r0]", False, None, 2),
    ("ldr", "r1, [r0, #4]", False, ("ldr", "r2, [r0]"), 1),
    ("ldr", "r1, [r2, #4]", False, ("ldr", "r2, [r0]"), 2),      # needs the loaded r2
    ("ldr", "r1, [r3]", False, ("adds", "r3, r3, #4"), 3),       # needs the ALU's r3
    ("ldr", "r1, [r3]", False, ("cmp", "r3, #4"), 2),
    ("str", "r1, [r0, #4]", False, None, 1),                      # immediate offset
    ("str", "r1, [r0, r2]", False, None, 2),
    ("str", "r1, [r0, r2]", False, ("ldr", "r3, [r4]"), 1),
    ("str", "r1, [r0, r2]", False, ("str", "r3, [r4]"), 2),
    ("ldr", "r1, [r0, #4]", False, ("str", "r2, [r0]"), 2),
    ("ldrd", "r2, r3, [r0]", False, None, 3),
    ("push", "{r4, r5, lr}", False, None, 4),
    ("pop", "{r4, r5, pc}", True, None, 6),
    ("beq", "120 <f+0x20>", True, None, 3),
    ("beq", "120 <f+0x20>", False, None, 1),
    ("cbz", "r0, 120 <f+0x20>", False, None, 1),
    ("bl", "200 <g>", True, None, 3),
    ("vldr", "s15, [pc, #780]", False, None, 2),
    ("vldr", "s15, [r3, #4]", False, ("mov", "r3, r0"), 3),
    ("vmul.f32", "s14, s0, s15", False, None, 1),
    ("vfma.f32", "s14, s0, s15", False, None, 3),
    ("vdiv.f32", "s14, s0, s15", False, None, 14),
    ("vpush", "{d8-d9}", False, None, 5),
    ("vpop", "{s16-s18}", False, None, 4),
    ("vmov", "r0, r1, d0", False, None, 2),
    ("vmov", "s0, r1", False, None, 1),
    ("ite", "gt", False, None, 1),
    ("movgt", "r0, #1", False, None, 1),
])
def test_m4_table(mnemonic, operands, taken, previous, expected):
    before = insn(*previous) if previous else None
    assert cycles.m4_cycles(insn(mnemonic, operands), taken, before) == expected


@pytest.mark.parametrize("cost", [cycles.m0_cycles, cycles.m4_cycles])
def test_unknown_instruction_is_refused(cost):
    with pytest.raises(cycles.UnknownInstruction, match="frobnicate"):
        cost(insn("frobnicate", "r0"), False)


@pytest.mark.parametrize("operands,expected", [
    ("{r4}", 1), ("{r4, lr}", 2), ("{r4-r7, lr}", 5), ("{s16-s21}", 6), ("{d8-d9}", 4),
])
def test_register_lists(operands, expected):
    assert cycles._registers(operands) == expected


# --------------------------------------------------------------------------- attribution

def _program():
    """A made-up image: main calls f twice between the markers (and once before);
    f calls g."""
    listing = [
        (0x10, 4, "bl", "40 <begin>", "main"),   # -> begin
        (0x14, 4, "bl", "80 <f>", "main"),
        (0x18, 2, "adds", "r0, #1", "main"),
        (0x1a, 4, "bl", "80 <f>", "main"),
        (0x1e, 4, "bl", "60 <end>", "main"),
        (0x40, 2, "bx", "lr", "begin"),
        (0x60, 2, "bx", "lr", "end"),
        (0x80, 2, "push", "{r4, lr}", "f"),
        (0x82, 4, "bl", "a0 <g>", "f"),
        (0x86, 2, "pop", "{r4, pc}", "f"),
        (0xa0, 2, "movs", "r0, #0", "g"),
        (0xa2, 2, "bx", "lr", "g"),
    ]
    return {pc: Instruction(pc, size, m, ops, fn) for pc, size, m, ops, fn in listing}


F_CALL = [0x80, 0x82, 0xa0, 0xa2, 0x86]


def test_calls_are_counted_from_the_branch_to_the_return():
    insns = _program()
    pcs = ([0x14, *F_CALL, 0x18, 0x10, 0x40, 0x14, *F_CALL, 0x18, 0x1a, *F_CALL, 0x1e, 0x60])
    calls = cycles.call_cycles(pcs, insns, 0x80, cycles.m0_cycles, begin=0x40, end=0x60)
    # bl 4 + push 3 + bl 4 + movs 1 + bx 3 + pop {r4, pc} 5
    assert [c.cycles for c in calls] == [20, 20]
    assert [c.instructions for c in calls] == [6, 6]
    assert calls[0].functions == {"f": 4 + 3 + 4 + 5, "g": 1 + 3}
    assert calls[0].kinds["branch"] == 11
    assert calls[0].entries == {"g": 1}


def test_calls_of_a_callee_are_counted_too():
    insns = _program()
    pcs = [0x10, 0x40, 0x14, *F_CALL, 0x18, 0x1e, 0x60]
    calls = cycles.call_cycles(pcs, insns, 0xa0, cycles.m0_cycles, begin=0x40, end=0x60)
    assert [c.cycles for c in calls] == [4 + 1 + 3]


def test_a_trace_without_the_markers_is_refused():
    with pytest.raises(RuntimeError, match="markers"):
        cycles.call_cycles([0x10, 0x14], _program(), 0x80, cycles.m0_cycles, 0x40, 0x60)


# --------------------------------------------------------------------------- under qemu

def _toolchain():
    for name in ("arm-none-eabi-gcc", "arm-none-eabi-objdump", "arm-none-eabi-nm",
                 "qemu-system-arm"):
        tool(name)


def _asm_program(body, signature="void f(void *p)", argument="(void *)buffer"):
    """``f`` written in assembly, called three times between the markers."""
    lines = "".join(f'        "{line}\\n"\n' for line in body)
    return f"""#include <stdint.h>
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);
static uint32_t buffer[8];
__attribute__((naked, noinline)) {signature}
{{
    __asm__ volatile(".syntax unified\\n"
{lines}        "bx lr\\n");
}}
int main(void)
{{
    int k;
    cycles_begin();
    for (k = 0; k < 3; ++k) f({argument});
    cycles_end();
    rt_hex("done ", buffer[0]);
    return 0;
}}
"""


# each: the body (then BX LR), and its cycles on the M0 and the M4 with the
# caller's BL and the BX LR: M0 BL 4, BX 3; M4 BL 1+P = 3, BX 3
HAND_COUNTED = {
    # MOVS 1; 10 x (ADDS 1 + SUBS 1); BNE taken 9 x 3 (M4: 1+P = 3), not taken 1
    "loop": (["movs r0, #10", "1:", "adds r1, r1, #1", "subs r0, r0, #1", "bne 1b"],
             4 + 1 + 20 + 27 + 1 + 3, 3 + 1 + 20 + 27 + 1 + 3),
    # M0: 4 x 2; M4: LDR 2, LDR after LDR 1, STR after LDR 1, STR #imm 1
    "loads and stores": (["ldr r1, [r0]", "ldr r2, [r0, #4]", "str r1, [r0, #8]",
                          "str r2, [r0, #12]"], 4 + 8 + 3, 3 + 2 + 1 + 1 + 1 + 3),
    # M4: the load's address waits for the ADDS (no forwarding): 2 + 1
    "address from an add": (["adds r0, r0, #4", "ldr r1, [r0]"], 4 + 1 + 2 + 3,
                            3 + 1 + 3 + 3),
    # PUSH 1+N; M0 POP with PC 4+N (N without PC), M4 1+N+P; no BX LR is reached
    "push and pop": (["push {r4, r5, r6, r7, lr}", "pop {r4, r5, r6, r7, pc}"],
                     4 + 6 + 8, 3 + 6 + 8),
}


@pytest.mark.slow
@pytest.mark.parametrize("target", ["m0", "m4f"])
@pytest.mark.parametrize("case", sorted(HAND_COUNTED))
def test_hand_counted_functions(case, target, tmp_path):
    _toolchain()
    body, m0, m4 = HAND_COUNTED[case]
    m = cycles.measure(_asm_program(body), cycles.TARGETS[target], "-O2", "f", tmp_path,
                       warm_up=0)
    assert m.cycles == ((m0 if target == "m0" else m4),) * 3
    assert "done " in m.output


@pytest.mark.slow
def test_fpu_timings(tmp_path):
    """VLDR 2, VMUL 1, VFMA 3, VADD 1, VDIV 14, VSTR 2 on the Cortex-M4F."""
    _toolchain()
    body = ["vldr s0, [r0]", "vmul.f32 s1, s0, s0", "vfma.f32 s1, s0, s0",
            "vadd.f32 s1, s1, s0", "vdiv.f32 s1, s1, s0", "vstr s1, [r0, #4]"]
    m = cycles.measure(_asm_program(body), cycles.TARGETS["m4f"], "-O2", "f", tmp_path,
                       warm_up=0)
    assert m.cycles == (3 + 2 + 1 + 3 + 1 + 14 + 2 + 3,) * 3


@pytest.mark.slow
def test_soft_float_products_call_the_helper(tmp_path):
    """a*b*c*d in soft float: three __aeabi_fmul calls per call, each counted,
    and their cycles are part of the caller's."""
    _toolchain()
    program = """#include <stdint.h>
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);
static volatile float in_[4] = {1.5f, -2.25f, 3.0f, 0.5f};
__attribute__((noipa)) float product(float a, float b, float c, float d) { return a * b * c * d; }
int main(void)
{
    float acc = 0.0f;
    int k;
    cycles_begin();
    for (k = 0; k < 2; ++k) acc += product(in_[0], in_[1], in_[2], in_[3]);
    cycles_end();
    rt_hex("done ", (uint32_t)(int32_t)acc);
    return 0;
}
"""
    target = cycles.TARGETS["m0"]
    elf = cycles.build(program, target, "-O2", tmp_path, "product")
    names, insns = cycles.symbols(elf), cycles.disassemble(elf)
    pcs, output = cycles.trace(elf, target, tmp_path)
    window = (names["cycles_begin"][0], names["cycles_end"][0])
    products = cycles.call_cycles(pcs, insns, names["product"][0], target.cost, *window)
    helper = cycles.call_cycles(pcs, insns, names["__aeabi_fmul"][0], target.cost, *window)
    assert "done fffffff6" in output   # 2 x (1.5 x -2.25 x 3 x 0.5) = -10.125 -> -10
    assert len(products) == 2 and len(helper) == 6
    assert all("__aeabi_fmul" in c.functions for c in products)
    assert sum(c.cycles for c in products) > sum(c.cycles for c in helper) > 6 * 20


@pytest.mark.slow
@pytest.mark.parametrize("target,low,high", [("m0", 1000, 50000), ("m4f", 40, 2000)])
@pytest.mark.parametrize("name", SHIPPED)
def test_generated_kf_step_cycles_are_deterministic(name, target, low, high, tmp_path):
    """The float KF step of a generated header: two traces of one image agree call
    by call, and the mean is in a sane range for the processor."""
    _toolchain()
    module = cycles.load_module(GENERATED, name)
    steps = {m: 1e-6 for m in module.MEASURED}
    table = cycles.realistic_samples(module, 8, steps)
    program = cycles.observer_program(name, module, table, "kf")
    spec = cycles.TARGETS[target]
    elf = cycles.build(program, spec, "-O2", tmp_path, "kf", [GENERATED / name])
    names, insns = cycles.symbols(elf), cycles.disassemble(elf)
    window = (names["cycles_begin"][0], names["cycles_end"][0])
    runs = []
    for _ in range(2):
        pcs, output = cycles.trace(elf, spec, tmp_path)
        assert "status 00000000" in output
        runs.append([c.cycles for c in cycles.call_cycles(pcs, insns, names["bench_step"][0],
                                                          spec.cost, *window)])
    assert len(runs[0]) == 8
    assert runs[0] == runs[1]
    assert low < sum(runs[0][1:]) / 7 < high


@pytest.mark.slow
def test_integer_program_drives_the_documented_api(tmp_path):
    """``fixed_program`` on a stand-in ``<name>_observer_q.h`` whose step returns the
    sum of its arguments: the samples reach it as counts, rounded to nearest."""
    _toolchain()
    import numpy as np

    class Module:
        INPUTS, MEASURED = ("u",), ("a", "b")

    header = tmp_path / "inc" / "toy_observer_q.h"
    header.parent.mkdir()
    header.write_text("""#include <stdint.h>
#define TOY_Q_U_LSB_U 0.5
#define TOY_Q_Y_LSB_A 0.25
#define TOY_Q_Y_LSB_B 2.0
typedef struct { int32_t n; } toy_kfq_t;
static inline void toy_kfq_init(toy_kfq_t *kf) { kf->n = 0; }
static inline int32_t toy_kfq_step(toy_kfq_t *kf, int32_t u, int32_t a, int32_t b)
{
    ++kf->n;
    return u + a + b;
}
""")
    table = np.array([[1.2, -0.3, 5.1], [-1.3, 0.9, -3.0], [0.0, 2.0, 0.9]])
    program = cycles.fixed_program("toy", Module, table)
    m = cycles.measure(program, cycles.TARGETS["m0"], "-Os", "bench_step", tmp_path,
                       include=[header.parent], warm_up=0)
    counts = np.round(np.abs(table) / [0.5, 0.25, 2.0]) * np.sign(table)
    assert f"sum {int(counts.sum()) & 0xffffffff:08x}" in m.output
    assert len(m.cycles) == 3 and not m.helpers


@pytest.mark.slow
def test_integer_efo_program_drives_the_documented_api(tmp_path):
    """``fixed_efo_program`` on a stand-in ``<name>_efoq_step`` that returns the sum
    of its arguments: only the measured columns reach it, as counts."""
    _toolchain()
    import numpy as np

    class Module:
        INPUTS, MEASURED = ("u",), ("a", "b")

    header = tmp_path / "inc" / "toy_observer_q.h"
    header.parent.mkdir()
    header.write_text("""#include <stdint.h>
#define TOY_Q_Y_LSB_A 0.25
#define TOY_Q_Y_LSB_B 2.0
typedef struct { int32_t n; } toy_efoq_t;
static inline void toy_efoq_init(toy_efoq_t *efo) { efo->n = 0; }
static inline int32_t toy_efoq_step(toy_efoq_t *efo, int32_t a, int32_t b)
{
    ++efo->n;
    return a + b;
}
""")
    table = np.array([[1.2, -0.3, 5.1], [-1.3, 0.9, -3.0], [0.0, 2.0, 0.9]])
    program = cycles.fixed_efo_program("toy", Module, table)
    m = cycles.measure(program, cycles.TARGETS["m0"], "-Os", "bench_step", tmp_path,
                       include=[header.parent], warm_up=0)
    counts = np.round(np.abs(table[:, 1:]) / [0.25, 2.0]) * np.sign(table[:, 1:])
    assert f"sum {int(counts.sum()) & 0xffffffff:08x}" in m.output
    assert len(m.cycles) == 3 and not m.helpers


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["kf", "efo"])
@pytest.mark.parametrize("opt", ["-O2", "-Os"])
def test_generated_fast_path_runs_alone(kind, opt, tmp_path):
    """On nominal samples the M4F float step runs its fast path only: the slow
    path is a function of its own (out of line, cold), never entered, and the
    wrapper calls nothing else."""
    _toolchain()
    name = "rfsea"
    module = cycles.load_module(GENERATED, name)
    steps = {m: 1e-6 for m in module.MEASURED}
    table = cycles.realistic_samples(module, 8, steps)
    program = cycles.observer_program(name, module, table, kind)
    m = cycles.measure(program, cycles.TARGETS["m4f"], opt, "bench_step", tmp_path,
                       include=[GENERATED / name])
    elf = tmp_path / "bench.elf"
    assert f"{name}_{kind}_step_fault_" in cycles.symbols(elf)
    assert m.helpers == {} and m.helper_calls == {}
    assert "status 00000000" in m.output
