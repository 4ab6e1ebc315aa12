"""The straight-line programme of a CasADi ``SX`` function, as plain data.

CasADi sorts an ``SX`` function's expression graph into a list of scalar
instructions over a small work vector whose slots it reuses (it has already
shared common subexpressions and dropped what no output needs).
:func:`programme` reads that list into plain lists that a template prints
line by line, in C (float or double) or in Python, so the generated
extended Kalman filter is CasADi's own arithmetic, operation for operation,
with nothing but its spelling left to the template.

Each instruction is a list whose first entry names it:

``["input", w, arg, k]``
    work slot ``w`` = nonzero ``k`` of the function's input ``arg`` (its name);
``["output", w, res, k]``
    nonzero ``k`` of the output ``res`` = slot ``w``;
``["const", w, double, single]``
    slot ``w`` = a constant, printed for both precisions;
``[op, w, a]`` and ``[op, w, a, b]``
    slot ``w`` = ``op`` of slots ``a`` (and ``b``), ``op`` one of
    :data:`UNARY` or :data:`BINARY`.
"""

from __future__ import annotations

import casadi as ca

from .printing import literal, literal_single

__all__ = ["programme", "unsupported", "operation_names", "UNARY", "BINARY", "INLINE",
           "UnsupportedOperation"]

#: unary operations, by CasADi's code, and their names in the programme
UNARY = {ca.OP_ASSIGN: "assign", ca.OP_NEG: "neg", ca.OP_EXP: "exp", ca.OP_LOG: "log",
         ca.OP_SQRT: "sqrt", ca.OP_SQ: "sq", ca.OP_TWICE: "twice", ca.OP_SIN: "sin",
         ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_TANH: "tanh", ca.OP_FABS: "fabs",
         ca.OP_SIGN: "sign", ca.OP_INV: "inv", ca.OP_SINH: "sinh", ca.OP_COSH: "cosh",
         ca.OP_ATAN: "atan", ca.OP_ASIN: "asin", ca.OP_ACOS: "acos"}
#: binary operations
BINARY = {ca.OP_ADD: "add", ca.OP_SUB: "sub", ca.OP_MUL: "mul", ca.OP_DIV: "div",
          ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2",
          ca.OP_FMIN: "fmin", ca.OP_FMAX: "fmax"}


#: the instructions the templates spell with operators (the others call a
#: function of libm or Python's math, named after the instruction)
INLINE = frozenset({"input", "output", "const", "assign", "neg", "sq", "twice", "inv", "sign",
                    "add", "sub", "mul", "div", "fmin", "fmax"})


def operation_names(codes) -> list:
    """CasADi's names (``OP_LE`` -> ``le``) of operation codes, sorted."""
    names = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}
    return sorted(names.get(c, str(c)) for c in codes)


class UnsupportedOperation(ValueError):
    """An operation the generated code has no spelling for."""


_STRUCTURAL = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}


def unsupported(function: ca.Function) -> set:
    """The CasADi operation codes of an ``SX`` function that :func:`programme` cannot
    spell (empty when it can print every instruction)."""
    return {function.instruction_id(k) for k in range(function.n_instructions())} \
        - _STRUCTURAL - set(UNARY) - set(BINARY)


def programme(function: ca.Function) -> dict:
    """The instructions of an ``SX`` function (see the module docstring).

    Returns
    -------
    dict
        ``work`` (the size of the work vector), ``slots`` (the slots the
        instructions write, sorted), ``code`` (the instructions),
        ``inputs`` and ``outputs`` (each name with its number of nonzeros),
        ``operations`` (the number of arithmetic instructions).

    Raises
    ------
    UnsupportedOperation
        For an operation outside :data:`UNARY` and :data:`BINARY`.
    ValueError
        For a sparse output (every entry must be written: densify it), or a
        constant that overflows single precision
        (:func:`~rfsea_gen.printing.literal_single`).
    """
    if not function.is_a("SXFunction"):
        function = function.expand()
    for i in range(function.n_out()):
        if not function.sparsity_out(i).is_dense():
            raise ValueError(f"output {function.name_out(i)} of {function.name()} is sparse: "
                             "densify it, so that every entry is written")
    in_names = function.name_in()
    out_names = function.name_out()
    code, operations = [], 0
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        args, res = function.instruction_input(k), function.instruction_output(k)
        if op == ca.OP_INPUT:
            code.append(["input", res[0], in_names[args[0]], args[1]])
        elif op == ca.OP_OUTPUT:
            code.append(["output", args[0], out_names[res[0]], res[1]])
        elif op == ca.OP_CONST:
            value = function.instruction_constant(k)
            code.append(["const", res[0], literal(value), literal_single(value)])
        elif op in UNARY:
            code.append([UNARY[op], res[0], args[0]])
            operations += 1
        elif op in BINARY:
            code.append([BINARY[op], res[0], args[0], args[1]])
            operations += 1
        else:
            raise UnsupportedOperation(f"CasADi operation {op} has no spelling in the "
                                       "generated code")
    slots = sorted({row[1] for row in code})
    return {"work": int(function.sz_w()), "slots": slots, "code": code, "operations": operations,
            "inputs": [[n, int(function.nnz_in(i))] for i, n in enumerate(in_names)],
            "outputs": [[n, int(function.nnz_out(i))] for i, n in enumerate(out_names)]}
