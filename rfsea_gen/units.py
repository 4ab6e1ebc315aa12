"""Units: a unit string gives a dimension and a scale factor to SI.

A unit string in a topology file (``"kg"``, ``"kN/m"``, ``"mm"``, ``"deg"``,
``"rpm"``) is parsed into a :class:`Unit`: its dimension over kg, m, s, A and
K, and the exact factor that takes a value given in it to SI (kg, m, s, A, K,
rad). Radians are dimensionless (the SI convention), so a torque in ``N*m``
times an angle in ``rad`` is an energy in ``J``, but they are kept in the SI
unit text: ``deg`` becomes ``rad`` and ``rpm`` becomes ``rad/s``.

The grammar is this module's own and strict (names joined by ``*`` and
``/``, integer powers, parentheses); the names are resolved by pint, which
knows the prefixes and the definitions of non-SI units. The coherent SI
symbols (``m``, ``N``, ``N*m*s/rad`` ...) are read without pint, so a file in
SI units never loads it. Refused, with a one-line :class:`UnitError`: unknown
names, names with two readings, offset scales (``degC``), logarithmic units
(``dB``), and every unit that is not an SI unit (with or without a decimal
prefix) or one of :data:`NON_SI` (physical constants such as ``c``, counts,
bits, the short ``ton``, ...).
"""
from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, fields
from fractions import Fraction
from types import MappingProxyType

import sympy
from sympy.core.function import AppliedUndef
from sympy.core.relational import Relational

__all__ = ["UnitError", "Dim", "DIMENSIONLESS", "UNITS", "NON_SI", "Unit",
           "parse_scaled_unit", "parse_unit", "dimension_of", "format_dim"]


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

#: The coherent SI unit symbols (factor 1) and their dimensions, read
#: without pint. Each may take a decimal prefix (``mm``, ``kN``); ``kg`` is
#: the SI unit of mass, ``g`` a prefixed form of it (a factor 0.001).
UNITS: Mapping[str, Dim] = MappingProxyType({
    "1": DIMENSIONLESS, "rad": DIMENSIONLESS,
    "kg": _KG, "m": _M, "s": _S, "A": _A, "K": _K,
    "Hz": _S**-1, "N": _N, "J": _J, "W": _J / _S, "Pa": _N / _M**2,
    "C": _A * _S, "V": _V, "ohm": _V / _A, "H": _V * _S / _A,
    "S": _A / _V, "F": _A * _S / _V, "Wb": _V * _S, "T": _V * _S / _M**2,
})

#: The units accepted beside the SI ones (pint's names for them): angles,
#: speeds of rotation and times, each an exact or defined multiple of SI.
#: They take no prefix.
NON_SI: Mapping[str, str] = MappingProxyType({
    "degree": "deg", "turn": "turn", "revolutions_per_minute": "rpm",
    "minute": "min", "hour": "h",
})

# the SI decimal prefixes (pint also knows binary ones: Ki, Mi ...)
_SI_PREFIXES = frozenset({
    "quecto", "ronto", "yocto", "zepto", "atto", "femto", "pico", "nano", "micro",
    "milli", "centi", "deci", "deca", "hecto", "kilo", "mega", "giga", "tera", "peta",
    "exa", "zetta", "yotta", "ronna", "quetta"})
# pint's base units of the SI system, and their symbols here
_BASE_SYMBOLS = {"kilogram": "kg", "meter": "m", "second": "s", "ampere": "A",
                 "kelvin": "K", "radian": "rad"}
_PINT_DIMENSIONS = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A",
                    "[temperature]": "K"}

# Shown by format_dim instead of the base form.  J is the same dimension
# as N*m and prints as "N*m", which reads right for torques and energies.
_NAMED = {d: name for name, d in [
    ("N", _N), ("N*m", _J), ("W", _J / _S), ("Pa", _N / _M**2),
    ("N/m", _N / _M), ("N*s/m", _N * _S / _M), ("N*m*s", _J * _S)]}

_UNIT_TOKEN = re.compile(r"\s*(?:([A-Za-z]+|[0-9]+)|(\*\*|[-+*/^()]))")
_MAX_UNIT_LENGTH = 200   # bounds the recursion on parentheses


@dataclass(frozen=True)
class Unit:
    """A parsed unit string: its dimension and how a value in it becomes SI.

    Attributes
    ----------
    text : str
        The unit as written.
    dim : Dim
        Its dimension.
    factor : Fraction
        A value ``v`` in this unit is ``v * factor`` in ``si_text``. Exact for
        decimal prefixes and minutes; for ``deg`` and ``rpm`` the exact
        decimal of pint's double.
    si_text : str
        The SI unit the values become: ``text`` itself when it is written in
        SI symbols, else built from SI symbols (``"kN/m"`` -> ``"N/m"``,
        ``"deg"`` -> ``"rad"``, ``"rpm"`` -> ``"rad/s"``).
    """

    text: str
    dim: Dim
    factor: Fraction
    si_text: str

    @property
    def is_si(self) -> bool:
        """True when the unit is written in SI symbols: nothing to convert."""
        return self.text == self.si_text

    def to_si(self, value: float, power: int = 1) -> float:
        """``value`` given in this unit (to ``power``: 2 for a variance) in SI.

        The number is taken as the decimal it is written as (``0.06`` is
        6/100, not the nearest double), multiplied by the exact factor and
        rounded once, so ``0.06 mN`` is the same double as ``6e-5 N``.
        """
        return float(_decimal(value) * self.factor**power)

    def from_si(self, value: float, power: int = 1) -> float:
        """The inverse of :meth:`to_si`: an SI value in this unit."""
        return float(_decimal(value) / self.factor**power)


def _decimal(value: float) -> Fraction:
    """The shortest decimal that reads back as ``value``: what a file writes."""
    return Fraction(repr(float(value))) if math.isfinite(value) else Fraction(value)


@dataclass(frozen=True)
class _Part:
    """A factor of a unit string: dimension, exact factor, SI symbols with powers."""

    dim: Dim
    factor: Fraction
    symbols: tuple[tuple[str, Fraction], ...]
    plain: bool   # written in SI symbols only

    def __mul__(self, other):
        return _Part(self.dim * other.dim, self.factor * other.factor,
                     _merge(self.symbols, other.symbols), self.plain and other.plain)

    def __truediv__(self, other):
        return self * other ** -1

    def __pow__(self, power: int):
        return _Part(self.dim ** power, self.factor ** power,
                     tuple((s, e * power) for s, e in self.symbols), self.plain)


def _merge(first, second):
    powers: dict[str, Fraction] = dict(first)
    for symbol, exp in second:
        powers[symbol] = powers.get(symbol, Fraction(0)) + exp
    return tuple((s, e) for s, e in powers.items() if e != 0)


def _symbols_text(symbols) -> str:
    top = [_power_text(s, e) for s, e in symbols if e > 0]
    bottom = [_power_text(s, -e) for s, e in symbols if e < 0]
    text = "*".join(top) or "1"
    if len(bottom) > 1:
        return f"{text}/({'*'.join(bottom)})"
    return f"{text}/{bottom[0]}" if bottom else text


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

    def unit(self) -> _Part:
        part = self.factor()
        while self.peek() in ("*", "/"):
            part = part * self.factor() if self.next() == "*" else part / self.factor()
        return part

    def factor(self) -> _Part:
        tok = self.next()
        if tok == "(":
            part = self.unit()
            if self.next() != ")":
                raise UnitError(f"expected ')' in unit {self.text!r}")
        elif tok == "1":
            part = _Part(DIMENSIONLESS, Fraction(1), (), True)
        elif tok[0].isalpha():
            part = _named(tok)
        else:
            raise UnitError(f"unexpected {tok!r} in unit {self.text!r}")
        if self.peek() in ("^", "**"):
            self.next()
            sign = self.next() if self.peek() in ("-", "+") else "+"
            exp = self.next()
            if not exp.isdigit():
                raise UnitError(f"unit exponent must be an integer in {self.text!r}")
            part = part ** int(sign + exp)
        return part


def _named(name: str) -> _Part:
    """One unit name: an SI symbol directly, anything else through pint."""
    if name in UNITS:
        return _Part(UNITS[name], Fraction(1), ((name, Fraction(1)),), True)
    return _pint_part(name)


@functools.lru_cache(maxsize=1)
def _registry():
    import pint   # loaded only for a unit that is not an SI symbol

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=False)


@functools.lru_cache(maxsize=1)
def _si_names() -> dict[str, str]:
    """pint's name of each SI symbol in UNITS (``"newton"``: ``"N"``), and the gram."""
    registry = _registry()
    names = {registry.parse_unit_name(symbol)[0][1]: symbol
             for symbol in UNITS if symbol not in ("1", "kg")}
    return {**names, "gram": "kg"}


def _reading(name: str) -> tuple[str, str]:
    """``(prefix, unit)``: pint's one reading of a unit name."""
    try:
        readings = _registry().parse_unit_name(name)
    except Exception:   # pint's own errors on names it cannot split
        readings = ()
    readings = tuple((prefix, unit) for prefix, unit, _ in readings)
    if not readings:
        raise UnitError(f"unknown unit {name!r}")
    # a unit's own name or symbol wins over a prefixed reading, as in SI
    # ("Pa" the pascal, not a peta-year; "min" the minute, not a milli-inch)
    plain = [r for r in readings if not r[0]]
    if plain:
        return plain[0]
    if len(set(readings)) > 1:
        options = " or ".join(f"{p}{u}" for p, u in readings)
        raise UnitError(f"unit {name!r} is ambiguous ({options})")
    return readings[0]


def _scale_of(name: str, written: str) -> float:
    """The SI magnitude of one ``name`` (``written`` in the file), refusing
    offsets and logarithmic units."""
    registry = _registry()
    try:
        zero, one, two = (registry.Quantity(x, name).to_base_units().magnitude
                          for x in (0, 1, 2))
    except Exception:   # pint refuses arithmetic on some non-multiplicative units
        raise UnitError(f"unit {written!r} is not a plain scale of SI units") from None
    if not math.isclose(two - one, one - zero, rel_tol=1e-12):
        raise UnitError(f"unit {written!r} is logarithmic, not a scale of SI units")
    if zero != 0:
        raise UnitError(f"unit {written!r} has an offset (0 {written} is not 0 in SI): "
                        "give temperatures in K")
    return float(one)


def _pint_part(name: str) -> _Part:
    prefix, unit = _reading(name)
    _scale_of(unit, name)   # an offset or a logarithm is refused by name, before the rest
    si_names = _si_names()
    if unit in si_names:
        if prefix and prefix not in _SI_PREFIXES:
            raise UnitError(f"unit {name!r}: {prefix!r} is not an SI decimal prefix")
    elif unit not in NON_SI or prefix:
        accepted = ", ".join(NON_SI.values())
        raise UnitError(f"unit {name!r} (pint: {prefix}{unit}) is not accepted: give SI "
                        f"units (with decimal prefixes) or {accepted}")
    quantity = _registry().Quantity(1, name)
    dim = _pint_dimension(name, quantity.dimensionality)
    factor = Fraction(repr(_scale_of(name, name)))   # the decimal pint's double stands for
    if unit in si_names and unit != "gram":
        symbols = ((si_names[unit], Fraction(1)),)
    else:
        base = quantity.to_base_units().units
        symbols = tuple((_BASE_SYMBOLS[u], Fraction(e).limit_denominator(1000))
                        for u, e in base._units.items())
    return _Part(dim, factor, symbols, False)


def _pint_dimension(name: str, dimensionality) -> Dim:
    exponents = {}
    for dimension, exp in dimensionality.items():
        if dimension not in _PINT_DIMENSIONS:
            raise UnitError(f"unit {name!r} has the dimension {dimension}, which "
                            "rfsea-gen does not use")
        exponents[_PINT_DIMENSIONS[dimension]] = Fraction(exp).limit_denominator(1000)
    return Dim(**exponents)


def parse_scaled_unit(text: str) -> Unit:
    """Parse a unit string such as ``"kN*m/rad"``, ``"mm"`` or ``"rpm"``.

    Unit names are joined left to right by ``*`` and ``/`` (``m/s/s`` is
    ``m/s^2``); each factor may carry ``^`` and an integer (``s^-1``);
    parentheses group; ``"1"`` is dimensionless. A name is an SI symbol
    (:data:`UNITS`), one with a decimal prefix (``mm``, ``kN``, ``g``), or
    one of :data:`NON_SI` (``deg``, ``rpm``, ``min``, ``h``, ``turn``).

    Raises
    ------
    UnitError
        For an unknown, ambiguous, offset, logarithmic or unaccepted name, or
        bad syntax, in one line.
    """
    if not isinstance(text, str) or not text.strip():
        raise UnitError(f"unit must be a non-empty string, not {text!r}")
    if len(text) > _MAX_UNIT_LENGTH:
        raise UnitError(f"unit string longer than {_MAX_UNIT_LENGTH} characters")
    parser = _UnitParser(text)
    part = parser.unit()
    if parser.peek() is not None:
        raise UnitError(f"unexpected {parser.peek()!r} in unit {text!r}")
    si_text = text if part.plain else _symbols_text(part.symbols)
    return Unit(text, part.dim, part.factor, si_text)


def parse_unit(text: str) -> Dim:
    """The dimension of a unit string that needs no scale factor.

    For callers that take values as they are (log columns, the module's own
    unit constants): ``"N*m*s/rad"`` and ``"m/s^2"`` are accepted, a unit
    with a factor other than 1 (``"mm"``, ``"g"``, ``"deg"``) is refused, so
    no value is ever read at the wrong scale. See :func:`parse_scaled_unit`.

    Raises
    ------
    UnitError
        As :func:`parse_scaled_unit`, and ``"'mm' is 0.001 m, not SI"``.
    """
    unit = parse_scaled_unit(text)
    if unit.factor != 1:
        raise UnitError(f"{text!r} is {float(unit.factor):.10g} {unit.si_text}, not SI")
    return unit.dim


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
