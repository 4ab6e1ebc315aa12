"""Check the derivation against the reference equations of a topology file.

Every reference gets three pieces of evidence a reviewer can follow: the
symbolic difference between print and derivation, a dimensional analysis of
the printed expression, and a numeric spot check at the file's parameter
values. Status is ``agrees``, ``erratum`` (disagrees, and the file records
why), ``disagrees`` (unexplained), or ``stale-erratum`` (marked as an
erratum but agrees: the record is wrong).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from enum import Enum

import sympy as sp

from . import units as _units
from .errors import TopologyError
from .lagrange import Derivation, kinematic_substitution
from .topology import LAPLACE

__all__ = ["Status", "Evidence", "CheckResult", "check", "all_ok"]

_SPOT_FREQUENCY_HZ = 7.0


class Status(str, Enum):
    """The outcome of one check (a ``str``, so it prints and serialises as its value)."""

    AGREES = "agrees"
    ERRATUM = "erratum"              # disagrees, and the file records why
    DISAGREES = "disagrees"          # disagrees, unexplained
    STALE_ERRATUM = "stale-erratum"  # recorded as an erratum, but agrees

    @property
    def ok(self) -> bool:
        """True when the file's record matches the derivation."""
        return self in (Status.AGREES, Status.ERRATUM)

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Evidence:
    """One comparison of a printed expression with the derivation.

    ``symbolic`` states the symbolic difference, ``consistent`` and
    ``dimensions`` the dimensional analysis of the printed expression,
    ``relative`` the numeric relative difference at the file's parameter
    values; ``numbers`` the values behind it, by name, for a reader.
    ``response`` names the transfer-matrix entry (``output/input``), or is
    empty for a single expression.
    """

    symbolic: str
    consistent: bool
    dimensions: str
    relative: float
    numbers: tuple = ()
    response: str = ""

    def as_dict(self) -> dict:
        return {"response": self.response, "symbolic_difference": self.symbolic,
                "dimensions": {"consistent": self.consistent, "detail": self.dimensions},
                "numeric": {"relative": self.relative, **dict(self.numbers)}}


@dataclass(frozen=True)
class CheckResult:
    """One reference equation against the derivation.

    ``derived`` is the derivation's form of what the file prints (the
    correction, for an erratum) and ``derived_expr`` the same as a sympy
    expression (None for a transfer matrix, which has one per response).
    """

    name: str
    kind: str
    status: Status
    printed: str
    derived: str
    evidence: tuple
    erratum: str | None = None
    derived_expr: object = None

    @property
    def relative(self) -> float:
        """The largest numeric relative difference of the evidence."""
        return max(e.relative for e in self.evidence)

    @property
    def consistent(self) -> bool:
        """True when every printed expression is dimensionally consistent."""
        return all(e.consistent for e in self.evidence)

    def as_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "status": self.status.value,
                "printed": self.printed, "derived": self.derived,
                "evidence": [e.as_dict() for e in self.evidence], "erratum": self.erratum}


@dataclass(frozen=True)
class _Comparison:
    agrees: bool
    printed: str
    derived: str
    evidence: tuple
    derived_expr: object = None


def all_ok(results) -> bool:
    """True when every disagreement is a recorded erratum."""
    return all(r.status.ok for r in results)


def check(derivation: Derivation) -> list[CheckResult]:
    """Compare the derivation with every reference equation of its topology.

    Raises
    ------
    TopologyError
        At ``references.<name>`` for a reference the model cannot answer.
    """
    checkers = {"equation": _check_equation, "entry": _check_entry,
                "denominator": _check_denominator, "transfer": _check_transfer}
    out = []
    for ref in derivation.topology.references:
        try:
            c = checkers[ref.kind](derivation, ref)
        except (ValueError, TypeError) as err:  # a reference this model cannot answer
            raise TopologyError(derivation.topology.path, f"references.{ref.name}",
                                str(err)) from None
        if c.agrees:
            status = Status.STALE_ERRATUM if ref.erratum else Status.AGREES
        else:
            status = Status.ERRATUM if ref.erratum else Status.DISAGREES
        out.append(CheckResult(ref.name, ref.kind, status, c.printed, c.derived,
                               tuple(c.evidence), ref.erratum, c.derived_expr))
    return out


# --------------------------------------------------------------------------- helpers


def _dimensions(derivation, expression, expected=None) -> tuple[bool, str]:
    """Dimensional analysis of a printed expression: ``(consistent, sentence)``."""
    dims = derivation.topology.units
    try:
        found = _units.dimension_of(expression, dims)
    except _units.UnitError as err:
        return False, str(err)
    if expected is not None and found != expected:
        return False, (f"has dimension {_units.format_dim(found)}, expected "
                       f"{_units.format_dim(expected)}")
    return True, f"consistent, dimension {_units.format_dim(found)}"


def _evidence(d, symbolic, printed, relative, numbers=(), expected=None, response=""):
    consistent, detail = _dimensions(d, printed, expected)
    return Evidence(symbolic, consistent, detail, float(relative), tuple(numbers), response)


def _relative(a: complex, b: complex) -> float:
    scale = max(abs(a), abs(b), 1e-300)
    return float(abs(a - b) / scale)


def _on_model(d: Derivation, expression):
    """An expression in any coordinates/derivatives, evaluated on the model's
    trajectories: dependent coordinates and all accelerations eliminated."""
    kinematics = kinematic_substitution(d.topology, d.dependent_solution)
    return sp.cancel(sp.expand(expression.xreplace(kinematics)).xreplace(d.accelerations))


def _random_point(d: Derivation, seed: int):
    rng = random.Random(seed)
    point = {}
    for c in d.topology.coordinates:
        point[c.symbol] = rng.uniform(-1e-3, 1e-3)
        point[c.velocity] = rng.uniform(-1e-2, 1e-2)
        point[c.acceleration] = rng.uniform(-1e-1, 1e-1)
    for u in d.topology.inputs:
        point[u.symbol] = rng.uniform(-1, 1)
    return point


def _spot(d):
    """The file's parameters and the Laplace variable at the spot frequency."""
    return {**d.topology.values, LAPLACE: complex(0, 2 * math.pi * _SPOT_FREQUENCY_HZ)}


# --------------------------------------------------------------------------- kinds


def _check_equation(d, ref):
    lhs, rhs = ref.printed
    residual = _on_model(d, lhs - rhs)
    corrected_rhs = sp.expand(rhs + residual)
    point = {**d.topology.values, **_random_point(d, 1)}
    terms = sp.Add.make_args(sp.expand(lhs)) + sp.Add.make_args(sp.expand(rhs))
    scale = max((abs(complex(t.xreplace(point))) for t in terms), default=1.0)
    value = abs(complex(residual.xreplace(point)))
    evidence = _evidence(d, f"on the model's trajectories, lhs - rhs = {residual}", lhs - rhs,
                         value / max(scale, 1e-300),
                         [("lhs_minus_rhs", value),
                          ("point", "file parameters, random state and inputs")])
    return _Comparison(residual == 0, ref.text, f"{lhs} = {corrected_rhs}", (evidence,),
                       sp.Eq(lhs, corrected_rhs))


def _matrix(d, name):
    matrix = {"A": d.A, "B": d.B, "C": d.C, "D": d.D}[name]
    if matrix is None:
        raise ValueError(f"model too large for a symbolic {name}")
    return matrix


def _check_entry(d, ref):
    name, row, col = ref.options["matrix"], ref.options["row"], ref.options["col"]
    matrix = _matrix(d, name)
    if row > matrix.rows or col > matrix.cols:
        raise ValueError(f"{name} is {matrix.rows}x{matrix.cols}: there is no entry "
                         f"[{row},{col}]")
    derived_entry = matrix[row - 1, col - 1]
    factor = ref.options["factor"]
    claimed = ref.printed * factor
    difference = sp.cancel(derived_entry - claimed)
    derived_scaled = sp.factor_terms(sp.expand(sp.cancel(derived_entry / factor)))
    values = d.topology.values
    a, b = complex(derived_entry.xreplace(values)), complex(claimed.xreplace(values))
    expected = None
    if derived_entry != 0:
        expected = _units.dimension_of(derived_entry, d.topology.units)
    evidence = _evidence(d, f"{name}[{row},{col}] - printed*({factor}) = {difference}",
                         claimed, _relative(a, b), [("derived", a.real), ("printed", b.real)],
                         expected)
    return _Comparison(difference == 0, ref.text, str(derived_scaled), (evidence,),
                       derived_scaled)


def _common_denominator(entries):
    denominators = [sp.fraction(sp.cancel(e))[1] for e in entries if e != 0]
    out = sp.S.One
    for den in denominators:
        out = sp.lcm(out, den)
    return sp.expand(out)


def _check_denominator(d, ref):
    if ref.options["matrix"] == "transfer":
        return _check_transfer_denominator(d, ref)
    matrix = _matrix(d, ref.options["matrix"])
    rows = ref.options.get("rows") or list(range(1, matrix.rows + 1))
    if max(rows) > matrix.rows:
        raise ValueError(f"rows: {ref.options['matrix']} has {matrix.rows} rows")
    entries = [matrix[r - 1, j] for r in rows for j in range(matrix.cols)]
    derived = _common_denominator(entries)
    ratio = sp.cancel(derived / ref.printed)
    agrees = bool(ratio.is_number and ratio != 0)
    values = d.topology.values
    a, b = float(derived.xreplace(values)), float(ref.printed.xreplace(values))
    # a common denominator is defined up to a constant factor: compare after it
    factor = complex(ratio) if agrees else 1.0
    evidence = _evidence(d, f"derived common denominator / printed = {ratio}", ref.printed,
                         _relative(a, factor * b),
                         [("derived", a), ("printed", b), ("ratio", a / b if b else float("inf"))])
    return _Comparison(agrees, ref.text, str(derived), (evidence,), derived)


def _check_transfer_denominator(d, ref):
    """Zeros of the printed D(s) must be the model's poles, apart from free-body
    poles at s = 0 that the printed building blocks cancel."""
    s = LAPLACE
    if d.denominator is None:
        raise ValueError("model too large for a symbolic transfer matrix")
    numerator = sp.fraction(sp.cancel(sp.together(ref.printed)))[0]
    quotient, remainder = sp.div(sp.Poly(d.denominator, s), sp.Poly(numerator, s))
    q = quotient.as_expr()
    monomial = len(quotient.terms()) == 1 and quotient.degree() >= 0
    agrees = bool(remainder.is_zero and monomial)
    values = _spot(d)
    a = complex(d.denominator.xreplace(values))
    b = complex((numerator * q).xreplace(values))
    symbolic = (
        f"derived denominator = ({q}) * numerator of printed D(s)" if agrees else
        f"derived denominator = ({q}) * numerator of printed D(s): the printed D(s) "
        "lacks poles of the model" if remainder.is_zero else
        "numerator of printed D(s) does not divide the derived denominator "
        f"(remainder {remainder.as_expr()})")
    evidence = _evidence(d, symbolic, ref.printed, _relative(a, b),
                         [("at_hz", _SPOT_FREQUENCY_HZ), ("derived", [a.real, a.imag]),
                          ("printed_scaled", [b.real, b.imag])])
    return _Comparison(agrees, ref.text, str(d.denominator), (evidence,), d.denominator)


def _check_transfer(d, ref):
    values = _spot(d)
    dims = d.topology.units
    all_agree, evidence, derived_text = True, [], {}
    for (output, input_), printed in ref.printed.items():
        key = f"{output}/{input_}"
        derived = d.transfer(output, input_)   # a coordinate or an [outputs] entry
        difference = sp.cancel(sp.together(printed - derived))
        out_dim = (d.topology.coordinate(output).unit if output in d.coordinates
                   else d.topology.output(output).unit)
        in_dim = dims[next(u.symbol for u in d.topology.inputs if u.name == input_)]
        a, b = complex(derived.xreplace(values)), complex(printed.xreplace(values))
        evidence.append(_evidence(d, f"printed - derived = {difference}", printed,
                                  _relative(a, b), [("at_hz", _SPOT_FREQUENCY_HZ)],
                                  out_dim / in_dim, key))
        derived_text[key] = str(sp.factor(d.numerator(output, input_))) + " / D(s)"
        all_agree = all_agree and difference == 0
    printed_text = "; ".join(f"{k} = {v}" for k, v in ref.text.items())
    return _Comparison(all_agree, printed_text,
                       "; ".join(f"{k} = {v}" for k, v in derived_text.items()), tuple(evidence))
