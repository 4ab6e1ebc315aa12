"""Dimensional analysis of sympy expressions.

A unit string in a topology file *declares a dimension*, nothing more:
``"g"`` and ``"kg"`` are both mass and no scale factor is ever applied, so
every value must be given in SI units (kg, m, s, A, K, rad).  Radians are
dimensionless (the SI convention), so a torque in ``N*m`` times an angle in
``rad`` is an energy in ``J``.  Prefixed units (``mm``, ``kN``) are refused.
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, fields
from fractions import Fraction
from types import MappingProxyType

import sympy
from sympy.core.function import AppliedUndef
from sympy.core.relational import Relational

__all__ = ["UnitError", "Dim", "DIMENSIONLESS", "UNITS",
           "parse_unit", "dimension_of", "format_dim"]


class UnitError(ValueError):
    """A unit string or an expression's dimensions are wrong (one-line message)."""


def _fraction(value) -> Fraction:
    if isinstance(value, (int, Fraction)):
        return Fraction(value)
    if isinstance(value, sympy.Rational):
        return Fraction(int(value.p), int(value.q))
    raise TypeError(f"dimension exponent must be rational, not {value!r}")


def _power_text(name: str, exp: Fraction) -> str:
    if exp == 1:
        return name
    return f"{name}^{exp}" if exp.denominator == 1 else f"{name}^({exp})"


@dataclass(frozen=True, repr=False)
class Dim:
    """A physical dimension: rational exponents of kg, m, s, A and K.

    Immutable and hashable; supports ``*``, ``/``, ``**`` (rational power)
    and ``==``.  ``str()`` gives the base form, e.g. ``"kg*m^2/s^2"``, and
    ``"1"`` when dimensionless.
    """

    kg: Fraction = Fraction(0)
    m: Fraction = Fraction(0)
    s: Fraction = Fraction(0)
    A: Fraction = Fraction(0)
    K: Fraction = Fraction(0)

    def __post_init__(self):
        for f in fields(self):   # normalise so that equal dims hash equally
            object.__setattr__(self, f.name, _fraction(getattr(self, f.name)))

    @property
    def exponents(self) -> tuple[Fraction, ...]:
        """Exponents in the order kg, m, s, A, K."""
        return (self.kg, self.m, self.s, self.A, self.K)

    @property
    def is_dimensionless(self) -> bool:
        return not any(self.exponents)

    def __mul__(self, other: Dim) -> Dim:
        if not isinstance(other, Dim):
            return NotImplemented
        return Dim(*(a + b for a, b in zip(self.exponents, other.exponents)))

    def __truediv__(self, other: Dim) -> Dim:
        if not isinstance(other, Dim):
            return NotImplemented
        return Dim(*(a - b for a, b in zip(self.exponents, other.exponents)))

    def __pow__(self, power) -> Dim:
        power = _fraction(power)
        return Dim(*(a * power for a in self.exponents))

    def __str__(self) -> str:
        names = [f.name for f in fields(self)]
        top = [_power_text(n, e) for n, e in zip(names, self.exponents) if e > 0]
        bottom = [_power_text(n, -e) for n, e in zip(names, self.exponents) if e < 0]
        text = "*".join(top) or "1"
        if len(bottom) > 1:
            return f"{text}/({'*'.join(bottom)})"
        return f"{text}/{bottom[0]}" if bottom else text

    def __repr__(self) -> str:
        return f"Dim({str(self)!r})"


DIMENSIONLESS = Dim()
_KG, _M, _S, _A, _K = (Dim(**{f.name: 1}) for f in fields(Dim))
_N = _KG * _M / _S**2
_J, _V = _N * _M, _N * _M / _S / _A

#: Unit names accepted by :func:`parse_unit` and their dimensions.
UNITS: Mapping[str, Dim] = MappingProxyType({
    "1": DIMENSIONLESS, "rad": DIMENSIONLESS,
    "kg": _KG, "g": _KG, "m": _M, "s": _S, "A": _A, "K": _K,
    "Hz": _S**-1, "N": _N, "J": _J, "W": _J / _S, "Pa": _N / _M**2,
    "C": _A * _S, "V": _V, "ohm": _V / _A, "H": _V * _S / _A,
})

# Shown by format_dim instead of the base form.  J is the same dimension
# as N*m and prints as "N*m", which reads right for torques and energies.
_NAMED = {d: name for name, d in [
    ("N", _N), ("N*m", _J), ("W", _J / _S), ("Pa", _N / _M**2),
    ("N/m", _N / _M), ("N*s/m", _N * _S / _M), ("N*m*s", _J * _S)]}

_UNIT_TOKEN = re.compile(r"\s*(?:([A-Za-z]+|[0-9]+)|(\*\*|[-+*/^()]))")
_MAX_UNIT_LENGTH = 200   # bounds the recursion on parentheses


def _unit_tokens(text: str) -> list[str]:
    tokens, pos = [], 0
    while pos < len(text.rstrip()):
        match = _UNIT_TOKEN.match(text, pos)
        if match is None:
            bad = text[pos:].lstrip()[0]
            raise UnitError(f"unexpected character {bad!r} in unit {text!r}")
        tokens.append(match.group(1) or match.group(2))
        pos = match.end()
    return tokens


class _UnitParser:
    def __init__(self, text: str):
        self.text, self.tokens, self.pos = text, _unit_tokens(text), 0

    def peek(self) -> str | None:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def next(self) -> str:
        tok = self.peek()
        if tok is None:
            raise UnitError(f"unit {self.text!r} ends unexpectedly")
        self.pos += 1
        return tok

    def unit(self) -> Dim:
        dim = self.factor()
        while self.peek() in ("*", "/"):
            dim = dim * self.factor() if self.next() == "*" else dim / self.factor()
        return dim

    def factor(self) -> Dim:
        tok = self.next()
        if tok == "(":
            dim = self.unit()
            if self.next() != ")":
                raise UnitError(f"expected ')' in unit {self.text!r}")
        elif tok in UNITS:
            dim = UNITS[tok]
        elif tok[0].isalpha():
            raise UnitError(f"unknown unit {tok!r}")
        else:
            raise UnitError(f"unexpected {tok!r} in unit {self.text!r}")
        if self.peek() in ("^", "**"):
            self.next()
            sign = self.next() if self.peek() in ("-", "+") else "+"
            exp = self.next()
            if not exp.isdigit():
                raise UnitError(f"unit exponent must be an integer in {self.text!r}")
            dim = dim ** int(sign + exp)
        return dim


def parse_unit(text: str) -> Dim:
    """Parse a unit string such as ``"N*m*s/rad"`` or ``"m/s^2"`` into a Dim.

    Unit names (see :data:`UNITS`) are joined left to right by ``*`` and
    ``/`` (``m/s/s`` is ``m/s^2``); each factor may carry ``^`` and an
    integer (``s^-1``); parentheses group.  ``"1"`` is dimensionless.

    Raises
    ------
    UnitError
        For an unknown unit name (``"unknown unit 'xyz'"``) or bad syntax.
    """
    if not isinstance(text, str) or not text.strip():
        raise UnitError(f"unit must be a non-empty string, not {text!r}")
    if len(text) > _MAX_UNIT_LENGTH:
        raise UnitError(f"unit string longer than {_MAX_UNIT_LENGTH} characters")
    parser = _UnitParser(text)
    dim = parser.unit()
    if parser.peek() is not None:
        raise UnitError(f"unexpected {parser.peek()!r} in unit {text!r}")
    return dim


def format_dim(d: Dim) -> str:
    """Readable form: a named unit (N, N*m, W, Pa, N/m, ...) or the base form."""
    return _NAMED.get(d, str(d))


def _common(sides, dims) -> Dim:
    """Dimension shared by (label, expr) pairs; zero fits any dimension."""
    first = None
    for label, term in sides:
        if term == 0:
            continue
        dim = dimension_of(term, dims)
        if first is None:
            first = (label, term, dim)
        elif dim != first[2]:
            raise UnitError(f"{label} {term} has dimension {format_dim(dim)} but "
                            f"{first[0]} {first[1]} has dimension {format_dim(first[2])}")
    return DIMENSIONLESS if first is None else first[2]


def _dimensionless(pairs, where: str, dims) -> Dim:
    """Check that every (label, expr) pair is dimensionless."""
    for label, arg in pairs:
        dim = dimension_of(arg, dims)
        if not dim.is_dimensionless:
            raise UnitError(f"{label} {arg} of {where} has dimension "
                            f"{format_dim(dim)}, expected dimensionless")
    return DIMENSIONLESS


def dimension_of(expr: sympy.Basic, dims: Mapping[sympy.Basic, Dim]) -> Dim:
    """Dimension of a sympy expression, checking it is consistent.

    ``dims`` maps symbols (or any subexpression, e.g. ``x(t)``) to dims.
    Numbers are dimensionless; the terms of a sum and the sides of an
    equation must agree (zero fits anything); powers need a rational
    exponent or a dimensionless base and exponent; function arguments must
    be dimensionless (except ``Abs``, which keeps the dimension, and
    ``sign``); ``Derivative(f, t)`` is ``dim(f)/dim(t)``.

    Raises
    ------
    UnitError
        ``"no unit declared for 'x'"``, or a mismatch naming both terms, e.g.
        ``"term K_s/N_m has dimension N/m but term J_m*theta_m_ddot has
        dimension N*m"``.
    """
    if expr in dims:
        return dims[expr]
    if isinstance(expr, (int, float, sympy.Number)) or expr.is_NumberSymbol \
            or expr is sympy.I:
        return DIMENSIONLESS
    if isinstance(expr, (sympy.Symbol, AppliedUndef)):
        raise UnitError(f"no unit declared for '{expr}'")
    if isinstance(expr, sympy.Add):
        return _common((("term", t) for t in expr.args), dims)
    if isinstance(expr, Relational):
        return _common([("left side", expr.lhs), ("right side", expr.rhs)], dims)
    if isinstance(expr, sympy.Mul):
        result = DIMENSIONLESS
        for arg in expr.args:
            result = result * dimension_of(arg, dims)
        return result
    if isinstance(expr, sympy.Pow):
        if isinstance(expr.exp, sympy.Rational):
            return dimension_of(expr.base, dims) ** expr.exp
        return _dimensionless([("base", expr.base), ("exponent", expr.exp)], str(expr), dims)
    if isinstance(expr, sympy.Derivative):
        result = dimension_of(expr.expr, dims)
        for var, count in expr.variable_count:
            result = result / dimension_of(var, dims) ** int(count)
        return result
    if isinstance(expr, sympy.Abs):
        return dimension_of(expr.args[0], dims)
    if isinstance(expr, sympy.sign):
        dimension_of(expr.args[0], dims)   # still require declared units
        return DIMENSIONLESS
    if isinstance(expr, sympy.Function):
        return _dimensionless((("argument", a) for a in expr.args), expr.func.__name__, dims)
    raise UnitError(f"cannot determine the dimension of {expr}")
