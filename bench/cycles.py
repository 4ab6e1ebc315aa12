"""Cortex-M0 and Cortex-M4F cycles per call of the generated observer steps.

The cycles are counted, not timed: a bare-metal image runs under
``qemu-system-arm`` and qemu logs every instruction it executes; each one is
then charged its cost from the processor's Technical Reference Manual (TRM).
For every topology in ``generated/`` it prints, in one run:

* Cortex-M0, soft float (``-mcpu=cortex-m0 -mthumb -mfloat-abi=soft``, the
  float header), at ``-Os`` and ``-O2``: cycles per call of the KF and EFO
  steps, and their code size;
* Cortex-M4F, hard float (``-mcpu=cortex-m4 -mfpu=fpv4-sp-d16
  -mfloat-abi=hard``), at ``-O2`` and ``-Os``: cycles per call of the float KF
  step against CasADi's C code of the same discrete step (``Function.generate``
  with ``casadi_real`` float, compiled as its own translation unit with the
  same flags), the ratio, and where the cycles go on both sides (literal-pool
  loads, other loads and stores, register saves, arithmetic, compares,
  branches);
* when ``<name>_observer_q.h`` exists: cycles of the integer-only
  ``<name>_kfq_step`` (and ``<name>_efoq_step`` when the header has it) on the
  Cortex-M0 (``-Os`` and ``-O2``) and the ratio to the soft-float KF (EFO) step
  at the same flags.

Method
------
Image. ``-M microbit`` (nRF51, Cortex-M0) and ``-M mps2-an386`` (Cortex-M4
with FPU). The image is the program below, a vector table and a reset handler
(copy ``.data``, zero ``.bss``, enable the FPU), linked with newlib and libgcc
(the soft-float helpers) by our own linker script; semihosting (``BKPT
0xab``) prints the result and ends qemu. The program calls the step, through
a ``noipa`` wrapper that holds the inlined ``static inline`` step (what
firmware does), on ``N`` rows of realistic samples (the topology's own
discrete model driven by a 50 N / 1 Hz force and an 8 Hz motor torque,
quantised like its encoders), between calls of two marker functions
``cycles_begin`` and ``cycles_end``.

Trace. ``-d exec,nochain -singlestep`` makes every executed instruction a
translation block of its own and logs its PC. Only the window between the
two markers counts, and inside it only the calls of the measured function:
a call is the caller's ``BL`` plus every instruction until control comes
back to the instruction after that ``BL`` (so the soft-float helpers it
calls are in, the loop that loads the arguments is out). PCs are mapped to
instructions with ``arm-none-eabi-objdump -d``; a conditional branch is taken
when the next PC is not the next instruction. The first call is left out
(the state leaves zero); the others give the mean and the range.

Timings, with zero-wait-state memory (both boards' memories are on-chip or
SSRAM), no interrupts, and the pipeline refill ``P`` of a taken branch = 2:

* Cortex-M0 (TRM r0p0, table 3-1, the fast 1-cycle multiplier): ALU, MOVS,
  MULS, ADR 1; ``LDR*``/``STR*`` (also PC- and SP-relative) 2; ``LDM``/``STM``/
  ``PUSH``/``POP`` 1+N; ``POP {..., pc}`` 4+N (N the other registers);
  ``B<cc>`` 3 taken, 1 not; ``B`` 3; ``BL`` 4; ``BX``/``BLX`` 3; ``ADD``/``MOV``
  to PC 3; ``MRS``/``MSR``/``DMB``/``DSB``/``ISB`` 4; ``WFE``/``WFI`` 2.
* Cortex-M4 (TRM r0p1, table 3-1 and the FPU table): ALU, ``MUL``, ``UMULL``/
  ``SMULL``/``UMLAL``/``SMLAL`` 1; ``MLA``/``MLS`` 2; ``SDIV``/``UDIV`` 12 (the
  worst case); ``LDR*``/``STR*`` single 2, but 1 when it follows a single
  integer load whose result its address does not need (the TRM's pipelining
  of neighbouring loads and stores; nothing pipelines after a store), and a
  store with an immediate offset 1 (the TRM: "STR Rx,[Ry,#imm] is always one
  cycle", through the write buffer); a load or store whose address needs the
  register the previous data-processing instruction wrote, 1 more (no
  forwarding path to the address generator; also for VLDR/VSTR); the
  possible extra cycle of a PC-relative load (fetch contention) is not
  counted; ``LDRD``/``STRD`` 3; ``LDM``/``STM``/``PUSH``/``POP``
  1+N, plus P with PC among the registers; ``LDR pc`` 2+P; ``B`` 1+P; ``B<cc>``
  and ``CBZ``/``CBNZ`` 1+P taken, 1 not; ``BL``/``BX``/``BLX`` 1+P; ALU to PC
  1+P; ``TBB``/``TBH`` 2+P; ``IT`` 1 (folding not modelled). FPv4-SP:
  ``VLDR``/``VSTR`` 2 (no pipelining assumed); ``VLDM``/``VSTM``/``VPUSH``/
  ``VPOP`` 1+N (N words); ``VADD``/``VSUB``/``VMUL``/``VNMUL``/``VNEG``/``VABS``/
  ``VCMP``/``VCVT``/``VMOV``/``VMRS``/``VMSR`` 1 (``VMOV`` of two core
  registers 2); ``VMLA``/``VMLS``/``VNMLA``/``VNMLS``/``VFMA``/``VFMS``/
  ``VFNMA``/``VFNMS`` 3; ``VDIV``/``VSQRT`` 14.

An instruction inside an IT block is charged its full cost whether or not
its condition passed: qemu logs it either way. An instruction the tables do
not know stops the count with its name, rather than being guessed.

Code size is ``arm-none-eabi-nm -S`` of the wrapper (the step inlined in it)
and, separately, of the library helpers its calls executed.

It is a measurement, not a test: it prints a table and always exits 0.
Usage: ``.venv/bin/python bench/cycles.py [--topology NAME ...] [--calls N]
[--generated DIR]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Target", "TARGETS", "Instruction", "Call", "Measurement", "KINDS",
           "UnknownInstruction", "instruction_kind", "disassemble", "symbols", "trace",
           "call_cycles", "m0_cycles", "m4_cycles", "build", "measure", "observer_program",
           "casadi_program", "fixed_program", "fixed_efo_program", "realistic_samples",
           "load_module", "main"]

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
CALLS = 32           # calls of the step per image
BRANCH_REFILL = 2    # P: pipeline refill of a taken branch on the Cortex-M4
WARM_UP = 1          # first calls left out of the figures (the state leaves zero)


# --------------------------------------------------------------------------- targets

@dataclass(frozen=True)
class Target:
    """A processor, the qemu board that emulates it, and its cycle table."""

    name: str
    machine: str
    flags: tuple
    flash: tuple   # (origin, length)
    ram: tuple

    @property
    def cost(self):
        return m0_cycles if self.name == "m0" else m4_cycles


TARGETS = {
    "m0": Target("m0", "microbit", ("-mcpu=cortex-m0", "-mthumb", "-mfloat-abi=soft"),
                 (0x0, 256 * 1024), (0x20000000, 16 * 1024)),
    "m4f": Target("m4f", "mps2-an386", ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16",
                                        "-mfloat-abi=hard"),
                  (0x0, 1024 * 1024), (0x20000000, 1024 * 1024)),
}

RUNTIME = r"""/* vector table, reset handler, semihosting and the two trace markers */
#include <stdint.h>

extern uint32_t __stack_top, __data_load, __data_start, __data_end, __bss_start, __bss_end;
int main(void);
void rt_write(const char *text);
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void rt_write(const char *text) { semihost(0x04, text); }

void rt_hex(const char *label, uint32_t value)
{
    char text[12];
    int i;
    rt_write(label);
    for (i = 0; i < 8; ++i)
        text[i] = "0123456789abcdef"[(value >> (28 - 4 * i)) & 0xfu];
    text[8] = '\n';
    text[9] = 0;
    rt_write(text);
}

static void rt_exit(int status)
{
    /* SYS_EXIT: ADP_Stopped_ApplicationExit ends qemu with 0, RunTimeErrorUnknown with 1 */
    semihost(0x18, (const void *)(uintptr_t)(status == 0 ? 0x20026u : 0x20023u));
    for (;;) { }
}

__attribute__((noinline)) void cycles_begin(void) { __asm__ volatile("" ::: "memory"); }
__attribute__((noinline)) void cycles_end(void) { __asm__ volatile("" ::: "memory"); }

static void reset_handler(void)
{
    uint32_t *src = &__data_load, *dst = &__data_start;
    while (dst < &__data_end) *dst++ = *src++;
    for (dst = &__bss_start; dst < &__bss_end; ) *dst++ = 0u;
#if defined(__ARM_FP)
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;  /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    rt_exit(main());
}

static void fault_handler(void)
{
    rt_write("fault\n");
    rt_exit(1);
}

__attribute__((section(".vectors"), used)) const uintptr_t rt_vectors[16] = {
    (uintptr_t)&__stack_top, (uintptr_t)reset_handler,
    (uintptr_t)fault_handler, (uintptr_t)fault_handler, (uintptr_t)fault_handler,
    (uintptr_t)fault_handler, (uintptr_t)fault_handler, 0, 0, 0, 0,
    (uintptr_t)fault_handler, (uintptr_t)fault_handler, 0,
    (uintptr_t)fault_handler, (uintptr_t)fault_handler,
};
"""

LINKER_SCRIPT = """ENTRY(rt_vectors)
MEMORY
{{
    FLASH (rx) : ORIGIN = {flash[0]:#x}, LENGTH = {flash[1]:#x}
    RAM (rwx) : ORIGIN = {ram[0]:#x}, LENGTH = {ram[1]:#x}
}}
SECTIONS
{{
    .text : {{ KEEP(*(.vectors)) *(.text*) *(.rodata*) . = ALIGN(4); }} > FLASH
    .ARM.exidx : {{ *(.ARM.exidx*) }} > FLASH
    .data : {{ __data_start = .; *(.data*) . = ALIGN(4); __data_end = .; }} > RAM AT > FLASH
    __data_load = LOADADDR(.data);
    .bss (NOLOAD) : {{ __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end = .; }} > RAM
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}}
"""


def build(program, target, optimisation, workdir, stem, include=(), extra=()):
    """Compile ``program`` (C source text) with the runtime, and the C files
    ``extra`` (separate translation units), into an ELF image."""
    gcc = shutil.which("arm-none-eabi-gcc")
    workdir = Path(workdir)
    (workdir / "rt.c").write_text(RUNTIME)
    (workdir / f"{target.name}.ld").write_text(LINKER_SCRIPT.format(flash=target.flash,
                                                                    ram=target.ram))
    src = workdir / f"{stem}.c"
    src.write_text(program)
    elf = workdir / f"{stem}.elf"
    includes = [f"-I{path}" for path in include]
    cmd = [gcc, *target.flags, optimisation, "-std=c99", "-ffunction-sections",
           "-nostartfiles", "-T", str(workdir / f"{target.name}.ld"), *includes,
           str(workdir / "rt.c"), str(src), *map(str, extra), "-o", str(elf),
           "-Wl,--gc-sections", "-lc", "-lgcc"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)}\n{proc.stderr}")
    return elf


# --------------------------------------------------------------------------- disassembly

@dataclass(frozen=True)
class Instruction:
    pc: int
    size: int
    mnemonic: str    # lower case, without the .n/.w width qualifier
    operands: str
    function: str


_LINE = re.compile(r"^\s*([0-9a-f]+):\s+((?:[0-9a-f]{4}\s)+)\s*(\S+)\s*(.*)$")
_FUNCTION = re.compile(r"^[0-9a-f]+ <(.+)>:$")


def disassemble(elf):
    """pc -> :class:`Instruction` for every instruction ``objdump -d`` lists."""
    text = subprocess.run(["arm-none-eabi-objdump", "-d", str(elf)], capture_output=True,
                          text=True, check=True).stdout
    out, function = {}, "?"
    for line in text.splitlines():
        head = _FUNCTION.match(line)
        if head:
            function = head.group(1)
            continue
        m = _LINE.match(line)
        if not m or m.group(3).startswith("."):   # .word: a literal pool entry
            continue
        pc, halves = int(m.group(1), 16), m.group(2).split()
        mnemonic = re.sub(r"\.[nw]$", "", m.group(3).lower())
        operands = m.group(4).split("@")[0].split(";")[0].strip().lower()
        out[pc] = Instruction(pc, 2 * len(halves), mnemonic, operands, function)
    return out


def symbols(elf):
    """name -> (address without the Thumb bit, size) of the image's functions."""
    text = subprocess.run(["arm-none-eabi-nm", "-S", "--defined-only", str(elf)],
                          capture_output=True, text=True, check=True).stdout
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            out[parts[3]] = (int(parts[0], 16) & ~1, int(parts[1], 16))
    return out


# --------------------------------------------------------------------------- trace

_TRACE = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")


def trace(elf, target, workdir, timeout=300):
    """Run ``elf`` under qemu; returns (the executed PCs in order, semihosting output)."""
    log = Path(workdir) / f"{Path(elf).stem}.trace"
    cmd = ["qemu-system-arm", "-M", target.machine, "-nographic", "-monitor", "none",
           "-serial", "none", "-semihosting-config", "enable=on,target=native",
           "-singlestep", "-d", "exec,nochain", "-D", str(log), "-kernel", str(elf)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stdout}"
                           f"{proc.stderr}")
    pcs = []
    with open(log) as lines:
        for line in lines:
            m = _TRACE.match(line)
            if m:
                pcs.append(int(m.group(1), 16))
    log.unlink()
    return pcs, proc.stdout + proc.stderr   # semihosting writes to qemu's stderr


# --------------------------------------------------------------------------- timings

_CONDITIONS = ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge",
               "lt", "gt", "le", "al")
_CONDITIONAL_BRANCH = {"b" + c for c in _CONDITIONS}
_M0_ONE = {"adcs", "adds", "add", "adr", "ands", "asrs", "bics", "cmn", "cmp", "eors", "lsls",
           "lsrs", "mov", "movs", "muls", "mvns", "negs", "rsbs", "orrs", "rev", "rev16", "revsh",
           "rors", "sbcs", "subs", "sub", "sxtb", "sxth", "tst", "uxtb", "uxth", "nop", "cpsid",
           "cpsie", "bkpt", "svc", "sev", "yield"}
_M4_ALU = {"adc", "add", "addw", "adr", "and", "asr", "bfc", "bfi", "bic", "clz", "cmn", "cmp",
           "eor", "lsl", "lsr", "mov", "movw", "movt", "mvn", "neg", "orn", "orr", "rbit", "rev",
           "rev16", "revsh", "ror", "rrx", "rsb", "sbc", "sbfx", "sub", "subw", "sxtb", "sxth",
           "teq", "tst", "ubfx", "uxtb", "uxth", "ssat", "usat", "sel", "mul", "umull", "smull",
           "umlal", "smlal", "smulbb", "smlabb", "uxtab", "uxtah", "sxtab", "sxtah", "nop",
           "bkpt", "svc", "cpsid", "cpsie", "sev", "wfe", "wfi", "yield", "qadd", "qsub"}
_M4_FP_ONE = {"vadd", "vsub", "vmul", "vnmul", "vneg", "vabs", "vcmp", "vcmpe", "vcvt", "vcvtr",
              "vmov", "vmrs", "vmsr"}
_M4_FP_THREE = {"vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"}
_M4_FP_FOURTEEN = {"vdiv", "vsqrt"}
_SINGLE_LOAD = re.compile(r"^ldr(b|h|sb|sh|ex|t|bt|ht)?$")
_SINGLE_STORE = re.compile(r"^str(b|h|ex|t|bt|ht)?$")
_REGISTER = re.compile(r"\b(r\d+|sp|lr|ip|fp|sl|sb)\b")


def _registers(operands):
    """How many 32-bit registers a register list ``{r4-r7, lr}`` or ``{d8-d9}`` moves."""
    body = operands[operands.index("{") + 1:operands.index("}")]
    count = 0
    for item in body.split(","):
        item = item.strip()
        if "-" in item:
            first, last = item.split("-")
            n = int(last.strip()[1:]) - int(first.strip()[1:]) + 1
        else:
            first, n = item, 1
        count += n * (2 if first.strip().startswith("d") else 1)
    return count


def _writes_pc(operands):
    return operands.split(",")[0].strip() == "pc"


def _base(mnemonic):
    """``vmul.f32`` -> ``vmul``; a Thumb-2 condition or S suffix stays (handled by callers)."""
    return mnemonic.split(".")[0]


class UnknownInstruction(ValueError):
    """The cycle table has no entry for an instruction the trace executed."""


def m0_cycles(insn, taken, previous=None):
    """Cortex-M0 cycles of ``insn``; ``taken``: control went elsewhere than the next
    instruction. ``previous`` is unused (the M0 pipelines nothing)."""
    m, ops = _base(insn.mnemonic), insn.operands
    if m in _CONDITIONAL_BRANCH:
        return 3 if taken else 1
    if m == "b":
        return 3
    if m == "bl":
        return 4
    if m in ("bx", "blx"):
        return 3
    if m in ("push", "ldm", "ldmia", "stm", "stmia"):
        return 1 + _registers(ops)
    if m == "pop":
        n = _registers(ops)
        return 4 + (n - 1) if "pc" in ops else 1 + n
    if _SINGLE_LOAD.match(m) or _SINGLE_STORE.match(m):
        return 2
    if m in ("mov", "add") and _writes_pc(ops):
        return 3
    if m in ("mrs", "msr", "dmb", "dsb", "isb"):
        return 4
    if m in ("wfe", "wfi"):
        return 2
    if m in _M0_ONE:
        return 1
    raise UnknownInstruction(f"Cortex-M0 table: no timing for {insn.mnemonic} {ops}")


def _m4_condition_free(m):
    """A Thumb-2 mnemonic without its IT condition suffix (``addeq`` -> ``add``)."""
    for c in _CONDITIONS:
        if m.endswith(c) and len(m) > len(c) and m[:-len(c)] not in ("", "b", "t"):
            stem = m[:-len(c)]
            if stem in _M4_ALU or stem.rstrip("s") in _M4_ALU or _SINGLE_LOAD.match(stem) \
                    or _SINGLE_STORE.match(stem) or stem in _M4_FP_ONE | _M4_FP_THREE \
                    or stem in ("mla", "mls", "ldrd", "strd", "bx", "bl", "blx", "pop", "push",
                                "vldr", "vstr"):
                return stem
    return m


def _is_single_integer_load(insn):
    m = _m4_condition_free(_base(insn.mnemonic))
    return bool(_SINGLE_LOAD.match(m)) and not _writes_pc(insn.operands)


def _address_registers(operands):
    """The core registers a load or store forms its address from (in the brackets)."""
    if "[" not in operands:
        return set()
    return set(_REGISTER.findall(operands[operands.index("["):operands.index("]") + 1]))


def _destination(insn):
    """The core register a data-processing instruction writes, else None."""
    if insn is None or insn.mnemonic.startswith("v"):
        return None
    m = _m4_condition_free(_base(insn.mnemonic))
    if m in ("cmp", "cmn", "tst", "teq") or not (m in _M4_ALU or m[:-1] in _M4_ALU):
        return None
    return insn.operands.split(",")[0].strip()


def _address_stall(insn, previous):
    """1 when the address needs the register the previous data-processing
    instruction wrote: the TRM's stall, there is no forwarding path to the
    address generator."""
    written = _destination(previous)
    return 1 if written is not None and written in _address_registers(insn.operands) else 0


def _single_transfer_cycles(insn, m, previous):
    """LDR*/STR* (not to the PC): 2; 1 after a single integer load whose result the
    address does not need (pipelined); a store with an immediate offset 1 (its data
    phase overlaps the next instruction, through the write buffer)."""
    if previous is not None and _is_single_integer_load(previous):
        loaded = previous.operands.split(",")[0].strip()
        if loaded not in _address_registers(insn.operands):
            return 1
    if _SINGLE_STORE.match(m) and len(_address_registers(insn.operands)) == 1:
        return 1
    return 2


def m4_cycles(insn, taken, previous=None):
    """Cortex-M4 (FPv4-SP) cycles of ``insn``; ``previous``: the instruction executed
    just before it, for the pipelining of neighbouring loads and stores."""
    p, ops = BRANCH_REFILL, insn.operands
    m = _base(insn.mnemonic)
    if insn.mnemonic.startswith("v"):
        return _m4_fp_cycles(m, ops, insn) + (_address_stall(insn, previous) if "[" in ops else 0)
    if m in _CONDITIONAL_BRANCH:
        return 1 + p if taken else 1
    if m in ("cbz", "cbnz"):
        return 1 + p if taken else 1
    if m in ("b", "bl", "bx", "blx"):
        return 1 + p
    m = _m4_condition_free(m)
    if m.startswith("it"):
        return 1
    if m in ("tbb", "tbh"):
        return 2 + p
    if m in ("push", "pop", "ldm", "ldmia", "ldmfd", "ldmdb", "stm", "stmia", "stmea",
             "stmdb", "stmfd"):
        return 1 + _registers(ops) + (p if "pc" in ops and m.startswith(("pop", "ldm")) else 0)
    if m in ("ldrd", "strd"):
        return 3 + _address_stall(insn, previous)
    if _SINGLE_LOAD.match(m) or _SINGLE_STORE.match(m):
        if _SINGLE_LOAD.match(m) and _writes_pc(ops):
            return 2 + p
        return _single_transfer_cycles(insn, m, previous) + _address_stall(insn, previous)
    if m in ("mla", "mls"):
        return 2
    if m in ("sdiv", "udiv"):
        return 12
    if m in ("mrs", "msr"):
        return 2
    if m in ("dmb", "dsb", "isb"):
        return 4
    if m in _M4_ALU or m.rstrip("s") in _M4_ALU or (m.endswith("s") and m[:-1] in _M4_ALU):
        return 1 + p if _writes_pc(ops) else 1
    raise UnknownInstruction(f"Cortex-M4 table: no timing for {insn.mnemonic} {ops}")


def _m4_fp_cycles(m, ops, insn):
    m = _m4_condition_free(m)
    if m in ("vldr", "vstr"):
        return 2
    if m in ("vldm", "vldmia", "vldmdb", "vstm", "vstmia", "vstmdb", "vpush", "vpop"):
        return 1 + _registers(ops)
    if m == "vmov" and ops.count("r") >= 2 and re.search(r"\br\d+\s*,\s*r\d+", ops):
        return 2
    if m in _M4_FP_ONE:
        return 1
    if m in _M4_FP_THREE:
        return 3
    if m in _M4_FP_FOURTEEN:
        return 14
    raise UnknownInstruction(f"Cortex-M4 table: no timing for {insn.mnemonic} {ops}")


# --------------------------------------------------------------------------- counting

@dataclass
class Call:
    """One call of the measured function: its cycles and what they were spent on."""

    cycles: int = 0
    instructions: int = 0
    kinds: dict = field(default_factory=dict)      # kind of instruction -> cycles
    functions: dict = field(default_factory=dict)  # function executed -> its cycles
    entries: dict = field(default_factory=dict)    # function -> BL/BLX calls into it


KINDS = ("literal load", "load/store", "push/pop", "arithmetic", "compare", "branch")


def instruction_kind(insn):
    """One of :data:`KINDS`: what an instruction's cycles are spent on. A literal
    load is a PC-relative load (a constant from the literal pool)."""
    m = insn.mnemonic
    if "[pc" in insn.operands and m.startswith(("ldr", "vldr")):
        return "literal load"
    if m.startswith(("push", "pop", "vpush", "vpop")):
        return "push/pop"
    if m.startswith(("ldr", "str", "ldm", "stm", "vldr", "vstr", "vldm", "vstm")):
        return "load/store"
    if m.startswith(("cmp", "cmn", "tst", "teq", "vcmp", "vmrs", "it")):
        return "compare"
    if m in _CONDITIONAL_BRANCH or m.startswith(("b", "cb", "tb")) and m not in ("bic", "bics",
                                                                            "bfc", "bfi"):
        return "branch"
    return "arithmetic"


def _window(pcs, begin, end):
    """The PCs executed after the first entry of ``begin`` and before that of ``end``."""
    try:
        start = pcs.index(begin)
        stop = pcs.index(end, start)
    except ValueError as exc:
        raise RuntimeError("the trace does not reach both markers") from exc
    return pcs[start:stop]


def call_cycles(pcs, insns, entry, cost, begin=None, end=None):
    """Per call of the function at ``entry``: a :class:`Call` each, in order.

    A call runs from the caller's branch into ``entry`` until control reaches the
    instruction after that branch; ``begin``/``end`` (marker addresses) restrict
    the trace first. ``cost(insn, taken, previous)`` gives the cycles.
    """
    if begin is not None:
        pcs = _window(pcs, begin, end)
    calls, current, back = [], None, None
    for i in range(1, len(pcs)):
        pc = pcs[i]
        if current is None and pc == entry:
            caller = insns[pcs[i - 1]]
            back = caller.pc + caller.size
            current = Call()
            _charge(current, caller, pc, None, cost)
            current.functions.clear()   # the caller's branch is charged, its function is not in
            current.functions[insns[entry].function] = current.cycles
        elif current is not None and pc == back:
            calls.append(current)
            current = None
        if current is not None:
            insn = insns.get(pc)
            if insn is None:
                raise RuntimeError(f"pc {pc:#x} is not in the disassembly")
            following = pcs[i + 1] if i + 1 < len(pcs) else None
            previous = insns.get(pcs[i - 1])
            if pc != entry and _called(previous, pc):
                current.entries[insn.function] = current.entries.get(insn.function, 0) + 1
            _charge(current, insn, following, previous, cost)
    return calls


def _called(previous, pc):
    """``pc`` was reached by a call (BL or BLX) from ``previous``."""
    return (previous is not None and previous.mnemonic in ("bl", "blx")
            and pc != previous.pc + previous.size)


def _charge(call, insn, following, previous, cost):
    taken = following is not None and following != insn.pc + insn.size
    cycles = cost(insn, taken, previous)
    call.cycles += cycles
    call.instructions += 1
    call.functions[insn.function] = call.functions.get(insn.function, 0) + cycles
    kind = instruction_kind(insn)
    call.kinds[kind] = call.kinds.get(kind, 0) + cycles


# --------------------------------------------------------------------------- measurement

@dataclass(frozen=True)
class Measurement:
    """Cycles per call (after the warm-up calls) and the code it ran."""

    cycles: tuple           # per call
    kinds: dict             # kind of instruction -> mean cycles per call
    code_size: int          # bytes of the measured function
    helpers: dict           # other functions the calls executed: name -> bytes
    helper_cycles: float    # mean cycles per call spent in them
    helper_calls: dict      # name -> mean BL/BLX calls into it per call
    output: str             # what the program printed

    @property
    def mean(self):
        return sum(self.cycles) / len(self.cycles)



def measure(program, target, optimisation, function, workdir, stem="bench", include=(),
            extra=(), warm_up=WARM_UP):
    """Build ``program`` (and the C files ``extra``), trace it, and count the calls
    of ``function``."""
    elf = build(program, target, optimisation, workdir, stem, include, extra)
    table, insns = symbols(elf), disassemble(elf)
    pcs, output = trace(elf, target, workdir)
    calls = call_cycles(pcs, insns, table[function][0], target.cost,
                        table["cycles_begin"][0], table["cycles_end"][0])
    if len(calls) <= warm_up:
        raise RuntimeError(f"{function}: {len(calls)} calls traced")
    calls = calls[warm_up:]
    owner = insns[table[function][0]].function
    # aliases (``__aeabi_fcmpeq`` and ``__eqsf2``...) share an address: count each once
    by_address = {table[name]: name for c in calls for name in sorted(c.functions)
                  if name != owner and name in table}
    helpers = {name: size for (_, size), name in by_address.items()}
    kinds = {k: sum(c.kinds.get(k, 0) for c in calls) / len(calls) for k in KINDS}
    in_helpers = sum(n for c in calls for f, n in c.functions.items() if f != owner) / len(calls)
    entries = {}
    for c in calls:
        for name, n in c.entries.items():
            entries[name] = entries.get(name, 0) + n / len(calls)
    return Measurement(tuple(c.cycles for c in calls), kinds, table[function][1], helpers,
                       in_helpers, entries, output)


# --------------------------------------------------------------------------- programs

def _literal(value, real):
    text = repr(float(value))
    return text + "f" if real == "float" else text


def _rows(table, real):
    return ",\n".join("    {" + ", ".join(_literal(v, real) for v in row) + "}" for row in table)


def observer_program(name, module, table, kind):
    """The float KF (``kind`` "kf") or EFO ("efo") step over ``table``, wrapped."""
    p, P = name, name.upper()
    args = list(module.INPUTS) + list(module.MEASURED) if kind == "kf" else list(module.MEASURED)
    first = 0 if kind == "kf" else len(module.INPUTS)
    params = "".join(f", {p}_real {a}" for a in args)
    passed = "".join(f", {a}" for a in args)
    row = "".join(f", r[{first + i}]" for i in range(len(args)))
    return f"""#include <stdint.h>
#include <string.h>
#define {P}_REAL float
#include "{p}_observer.h"
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);
static const float rows_[{len(table)}][{table.shape[1]}] = {{
{_rows(table, "float")}
}};

__attribute__((noipa)) {p}_real bench_step({p}_{kind}_t *s{params})
{{
    return {p}_{kind}_step(s{passed});
}}

int main(void)
{{
    {p}_{kind}_t s;
    float acc = 0.0f;
    uint32_t bits;
    int k;
    {p}_{kind}_init(&s);
    cycles_begin();
    for (k = 0; k < {len(table)}; ++k) {{
        const float *r = rows_[k];
        acc += bench_step(&s{row});
    }}
    cycles_end();
    memcpy(&bits, &acc, sizeof bits);
    rt_hex("sum ", bits);
    rt_hex("status ", s.status);
    return 0;
}}
"""


def casadi_program(module, table, sz_iw, sz_w):
    """CasADi's generated ``kf_step`` (float; compiled as its own translation unit, so
    that it is called like the wrapper of ours) over ``table``, state kept in two
    buffers."""
    n_in, n_x = len(module.INPUTS), module.AD.shape[0]
    return f"""#include <stdint.h>
#include <string.h>
#define casadi_real float
#define casadi_int int
int kf_step(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w, int mem);
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);
static const float rows_[{len(table)}][{table.shape[1]}] = {{
{_rows(table, "float")}
}};

int main(void)
{{
    static casadi_int iw[{max(sz_iw, 1)}];
    static casadi_real w[{max(sz_w, 1)}];
    static float x[2][{n_x}];
    const casadi_real *arg[3];
    casadi_real *res[2];
    float est = 0.0f, acc = 0.0f;
    uint32_t bits;
    int k, cur = 0;
    cycles_begin();
    for (k = 0; k < {len(table)}; ++k) {{
        arg[0] = x[cur];
        arg[1] = rows_[k];
        arg[2] = rows_[k] + {n_in};
        res[0] = x[1 - cur];
        res[1] = &est;
        kf_step(arg, res, iw, w, 0);
        cur = 1 - cur;
        acc += est;
    }}
    cycles_end();
    memcpy(&bits, &acc, sizeof bits);
    rt_hex("sum ", bits);
    return 0;
}}
"""


def fixed_program(name, module, table):
    """The integer ``<name>_kfq_step`` over ``table`` converted to counts with the
    header's LSB macros (rounded to nearest at compile time)."""
    P = name.upper()
    lsb = ([f"{P}_Q_U_LSB_{n.upper()}" for n in module.INPUTS]
           + [f"{P}_Q_Y_LSB_{n.upper()}" for n in module.MEASURED])
    return _integer_program(name, "kfq", lsb, [list(row) for row in table])


def fixed_efo_program(name, module, table):
    """The integer ``<name>_efoq_step`` over the measured columns of ``table``,
    converted to counts as in :func:`fixed_program`."""
    P, first = name.upper(), len(module.INPUTS)
    lsb = [f"{P}_Q_Y_LSB_{n.upper()}" for n in module.MEASURED]
    return _integer_program(name, "efoq", lsb, [list(row)[first:] for row in table])


def _integer_program(p, kind, lsb, table):
    """A program that steps ``<p>_<kind>_step`` (from ``<p>_observer_q.h``) over
    the rows of ``table``, each value converted to counts of its LSB macro."""
    params = "".join(f", int32_t a{i}" for i in range(len(lsb)))
    passed = "".join(f", a{i}" for i in range(len(lsb)))
    rows = ",\n".join("    {" + ", ".join(f"COUNTS({float(row[j])!r}, {lsb[j]})"
                                          for j in range(len(lsb))) + "}" for row in table)
    row = "".join(f", r[{i}]" for i in range(len(lsb)))
    return f"""#include <stdint.h>
#include "{p}_observer_q.h"
#define COUNTS(v, lsb) ((int32_t)((v) / (lsb) + ((v) >= 0 ? 0.5 : -0.5)))
void rt_hex(const char *label, uint32_t value);
void cycles_begin(void);
void cycles_end(void);
static const int32_t rows_[{len(table)}][{len(lsb)}] = {{
{rows}
}};

__attribute__((noipa)) int32_t bench_step({p}_{kind}_t *s{params})
{{
    return {p}_{kind}_step(s{passed});
}}

int main(void)
{{
    {p}_{kind}_t s;
    uint32_t acc = 0u;
    int k;
    {p}_{kind}_init(&s);
    cycles_begin();
    for (k = 0; k < {len(table)}; ++k) {{
        const int32_t *r = rows_[k];
        acc += (uint32_t)bench_step(&s{row});
    }}
    cycles_end();
    rt_hex("sum ", acc);
    return 0;
}}
"""


# --------------------------------------------------------------------------- the benchmark

def load_module(directory, name):
    path = Path(directory) / name / f"{name}_observer.py"
    spec = importlib.util.spec_from_file_location(f"_cycles_{name}_observer", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def realistic_samples(module, n, steps, seed=0):
    """Rows [inputs..., measured...] of realistic quantised samples: the same
    signals as bench/codegen.py's timing table (its ``realistic_log``)."""
    spec = importlib.util.spec_from_file_location(
        "bench_codegen", Path(__file__).resolve().parent / "codegen.py")
    codegen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(codegen)
    return codegen.realistic_log(module, n, steps, seed)


def casadi_source(name, workdir):
    """CasADi's C for the topology's discrete KF step, in float; (file, sz_iw, sz_w)."""
    import rfsea_gen
    from rfsea_gen.numeric import build_functions

    actuator = rfsea_gen.load(ROOT / "derive" / f"{name}.toml")
    f = build_functions(actuator.derivation, actuator.observers).kf_step
    here = os.getcwd()
    try:
        os.chdir(workdir)
        path = f.generate(f"{name}_kf_casadi.c", {"with_header": False, "casadi_real": "float",
                                                   "casadi_int": "int"})
    finally:
        os.chdir(here)
    return path, f.sz_iw(), f.sz_w(), actuator.observers.spec.sensor_steps


def _cell(fn):
    """Run one measurement; a failure becomes its message (the script always goes on)."""
    try:
        return fn()
    except Exception as exc:  # noqa: BLE001 - a benchmark reports, it does not stop
        return str(exc).strip().splitlines()[-1][:100] if str(exc).strip() else repr(exc)


def _figure(m):
    if isinstance(m, str):
        return f"failed: {m}"
    spread = "" if min(m.cycles) == max(m.cycles) else f" ({min(m.cycles)}-{max(m.cycles)})"
    return f"{m.mean:.0f}{spread}"


def _size(m):
    """Code of the step, and of the helpers it ran with the cycles spent in them."""
    if isinstance(m, str):
        return ""
    if not m.helpers:
        return f"code {m.code_size} B"
    share = m.helper_cycles / m.mean
    calls = ", ".join(f"{name} {n:.0f}" for name, n in sorted(m.helper_calls.items()))
    return (f"code {m.code_size} B + helpers {sum(m.helpers.values())} B; "
            f"{share:.0%} of the cycles in helpers, calls: {calls}")


def _ok(*ms):
    return not any(isinstance(m, str) for m in ms)


@dataclass(frozen=True)
class Subject:
    """One topology's inputs to the measurements."""

    name: str
    module: object
    table: object      # rows [inputs..., measured...]
    include: tuple     # the header directory
    casadi: tuple      # (file, sz_iw, sz_w) of CasADi's float C
    work: Path


def m0_rows(subject):
    """Soft-float KF and EFO steps on the Cortex-M0; returns (rows, {(kind, opt): m})."""
    rows, found = [], {}
    for opt in ("-Os", "-O2"):
        for kind in ("kf", "efo"):
            program = observer_program(subject.name, subject.module, subject.table, kind)
            m = _cell(lambda: measure(program, TARGETS["m0"], opt, "bench_step", subject.work,
                                      f"m0_{kind}{opt}", subject.include))
            found[kind, opt] = m
            rows.append((f"{subject.name} M0 soft-float {kind}_step {opt}", _figure(m), "",
                         _size(m)))
    return rows, found


def m4_rows(subject):
    """The float KF step on the Cortex-M4F against CasADi's, with where the cycles go."""
    rows = []
    casadi_file, sz_iw, sz_w = subject.casadi
    ours_program = observer_program(subject.name, subject.module, subject.table, "kf")
    theirs_program = casadi_program(subject.module, subject.table, sz_iw, sz_w)
    for opt in ("-O2", "-Os"):
        ours = _cell(lambda: measure(ours_program, TARGETS["m4f"], opt, "bench_step",
                                     subject.work, f"m4_kf{opt}", subject.include))
        theirs = _cell(lambda: measure(theirs_program, TARGETS["m4f"], opt, "kf_step",
                                       subject.work, f"m4_casadi{opt}",
                                       extra=[subject.work / casadi_file]))
        ratio = f"ratio {ours.mean / theirs.mean:.2f} (target <= 0.75)" if _ok(ours, theirs) \
            else ""
        rows.append((f"{subject.name} M4F float kf_step {opt}", _figure(ours),
                     f"CasADi {_figure(theirs)}", ratio))
        if _ok(ours, theirs):
            spent = ", ".join(f"{k} {ours.kinds[k]:.0f}/{theirs.kinds[k]:.0f}" for k in KINDS)
            rows.append(("", "", "", f"ours/CasADi cycles: {spent}; code {ours.code_size}/"
                                     f"{theirs.code_size} B"))
    return rows


def fixed_rows(subject, soft):
    """The integer ``kfq_step`` on the Cortex-M0 against the soft-float KF step."""
    header = Path(subject.include[0]) / f"{subject.name}_observer_q.h"
    if not header.exists():
        return [(f"{subject.name} M0 integer kfq_step", "no header", f"({header.name} missing)",
                 "")]
    rows = []
    program = fixed_program(subject.name, subject.module, subject.table)
    for opt in ("-Os", "-O2"):
        q = _cell(lambda: measure(program, TARGETS["m0"], opt, "bench_step", subject.work,
                                  f"m0_kfq{opt}", subject.include))
        base = soft["kf", opt]
        ratio = f"soft-float/integer {base.mean / q.mean:.1f}x (target >= 10x)" \
            if _ok(q, base) else ""
        rows.append((f"{subject.name} M0 integer kfq_step {opt}", _figure(q), ratio, _size(q)))
    if f"{subject.name}_efoq_step" not in header.read_text():
        return rows
    program = fixed_efo_program(subject.name, subject.module, subject.table)
    for opt in ("-Os", "-O2"):
        q = _cell(lambda: measure(program, TARGETS["m0"], opt, "bench_step", subject.work,
                                  f"m0_efoq{opt}", subject.include))
        base = soft["efo", opt]
        ratio = f"soft-float/integer {base.mean / q.mean:.1f}x" if _ok(q, base) else ""
        rows.append((f"{subject.name} M0 integer efoq_step {opt}", _figure(q), ratio, _size(q)))
    return rows


def topology_rows(name, directory, calls, work):
    """Every figure of one topology, as printable rows."""
    module = load_module(directory, name)
    casadi_file, sz_iw, sz_w, steps = casadi_source(name, work)
    subject = Subject(name, module, realistic_samples(module, calls, steps),
                      (Path(directory) / name,), (casadi_file, sz_iw, sz_w), work)
    soft_rows, soft = m0_rows(subject)
    return soft_rows + m4_rows(subject) + fixed_rows(subject, soft)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", action="append",
                        help="topologies (default: every directory of --generated)")
    parser.add_argument("--calls", type=int, default=CALLS, help="calls of each step per image")
    parser.add_argument("--generated", type=Path, default=GENERATED,
                        help="the generated tree to measure (default: generated/)")
    args = parser.parse_args(argv)
    missing = [t for t in ("arm-none-eabi-gcc", "arm-none-eabi-objdump", "qemu-system-arm")
               if shutil.which(t) is None]
    print(f"bench/cycles.py  (qemu instruction trace, TRM timings; mean cycles per call over "
          f"{args.calls - WARM_UP} calls, min-max when they differ)")
    if missing:
        print(f"skipped: {', '.join(missing)} not found")
        return 0
    names = args.topology or sorted(p.name for p in args.generated.iterdir()
                                    if p.is_dir() and not p.name.startswith("."))
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            try:
                rows.extend(topology_rows(name, args.generated, args.calls, Path(tmp)))
            except Exception as exc:  # noqa: BLE001 - report and go on to the next topology
                rows.append((name, "failed", str(exc).strip().splitlines()[-1][:100], ""))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
