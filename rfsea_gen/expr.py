"""Restricted expression parser for the text found in topology files.

Topology files are written by people and may be hostile, so their
expressions are never handed to :func:`sympy.sympify`, :func:`eval` or
anything like them: ``sympify`` evaluates Python, turns ``^`` into XOR,
maps ``Q``, ``N``, ``E``, ``I``, ``S``, ``beta``, ``gamma`` to sympy objects
and silently invents symbols for misspelt names.  Instead a small tokenizer
and recursive-descent parser build sympy objects directly.

Grammar (lowest precedence first)::

    expr   := term (('+' | '-') term)*
    term   := unary (('*' | '/') unary)*
    unary  := ('+' | '-') unary | power
    power  := atom (('^' | '**') unary)?        # right-associative
    atom   := NUMBER | NAME | NAME '(' args ')' | '(' expr ')'

so ``-x^2`` is ``-(x^2)``, ``2^3^2`` is ``2^9`` and ``x^-1`` is allowed.
Every name must be declared in ``names`` or be one of :data:`FUNCTIONS`;
``diff(e)`` / ``diff(e, n)`` is delegated to a caller-supplied callback.
"""
from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import mpmath
import sympy
from sympy import S

__all__ = ["ExprError", "FUNCTIONS", "NON_SMOOTH", "parse"]


class ExprError(ValueError):
    """An expression is malformed or refused.

    The message is one line saying what is wrong and, where it applies, the
    1-based character column, e.g. ``"unknown name 'M_x' at column 5"``.
    It names no file or key: callers prefix those.
    """


#: Functions callable from expressions; each takes exactly one argument.
#: ``abs`` and ``sign`` are not differentiable where their argument is zero:
#: the derivation refuses a model that would differentiate them there
#: (:data:`NON_SMOOTH` names the smoothing it suggests).
FUNCTIONS: dict[str, Callable[[sympy.Expr], sympy.Expr]] = {
    "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "tanh": sympy.tanh,
    "exp": sympy.exp, "log": sympy.log, "sqrt": sympy.sqrt,
    "abs": sympy.Abs, "sign": sympy.sign,
}

#: The non-smooth functions (sympy class -> expression-language name and a
#: smooth replacement, a format string of the argument ``{v}``).
NON_SMOOTH: dict[type, tuple[str, str]] = {
    sympy.Abs: ("abs", "sqrt({v}^2 + e^2) with a small parameter e"),
    sympy.sign: ("sign", "tanh({v}/v_c) with a small parameter v_c"),
}

# ASCII-only classes: \d and \w would accept Unicode digits and letters.
_TOKEN = re.compile(r"""
    (?P<space>[ \t\r\n]+)
  | (?P<num>(?:[0-9]+(?:\.[0-9]+)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>\*\*|[-+*/^(),])
""", re.VERBOSE)

_MAX_DECIMAL_EXPONENT = 99   # 1e99 is plenty for SI values; 1e999999 is an attack
_NUMBER_BITS = 1 << 16       # total growth allowed in exact numbers, see _spend
_ROOT_BITS = 256             # sympy factors numbers to take roots: keep them small
_MAX_DIFF_ORDER = 4
#: Largest |log10| of a constant an expression may hold.  Every value is
#: evaluated in double precision in the end (floats reach about 1e308), and
#: a constant beyond 1e300 or below 1e-300 leaves no room to multiply it by a
#: parameter; sympy would also decide the signs of such constants by numerical
#: evaluation, which for towers like exp(exp(exp(100))) never finishes.
MAX_CONSTANT_DECADES = 300
_EVAL_DIGITS = 15            # precision of the magnitude checks
#: The most digits evalf may work with: sin(1e300) needs 300 digits for its
#: argument reduction, a cancelling sum (sin(1)^2 + cos(1)^2 - 1) as many to
#: be told from zero below 1e-300; a few milliseconds either way.
_MAX_EVAL_DIGITS = 2 * MAX_CONSTANT_DECADES + 2 * _EVAL_DIGITS
_UNDEFINED = (S.ComplexInfinity, S.NaN, S.Infinity, S.NegativeInfinity)


@dataclass(frozen=True)
class _Token:
    kind: str   # "num", "name", "op" or "end"
    text: str
    col: int    # 1-based

    def describe(self) -> str:
        if self.kind == "end":
            return "end of input"
        return {"num": "number ", "name": "name "}.get(self.kind, "") + repr(self.text)


def _tokenize(text: str, max_terms: int) -> list[_Token]:
    tokens, pos = [], 0
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None:
            raise ExprError(f"unexpected character {text[pos]!r} at column {pos + 1}")
        if match.lastgroup != "space":
            if len(tokens) >= max_terms:
                raise ExprError(f"too many tokens (limit {max_terms}) at column {pos + 1}")
            tokens.append(_Token(match.lastgroup, match.group(), pos + 1))
        pos = match.end()
    return tokens + [_Token("end", "", len(text) + 1)]


def _number(tok: _Token) -> sympy.Rational:
    """Exact value of a decimal literal, built from its digits (never float)."""
    mantissa, _, exp = tok.text.lower().partition("e")
    whole, _, frac = mantissa.partition(".")
    power = int(exp or 0)
    if abs(power) > _MAX_DECIMAL_EXPONENT:
        raise ExprError(f"number {tok.text!r} is out of range at column {tok.col}")
    power -= len(frac)
    digits = int(whole + frac)
    return sympy.Rational(digits * 10**max(power, 0), 10**max(-power, 0))


class _Parser:
    def __init__(self, tokens, names, derivative, max_depth, max_exponent):
        self.tokens, self.pos = tokens, 0
        self.names, self.derivative = names, derivative
        self.max_depth, self.max_exponent = max_depth, max_exponent
        self.depth, self.budget = 0, _NUMBER_BITS

    # -- token helpers
    def peek(self) -> _Token:
        return self.tokens[self.pos]

    def next(self) -> _Token:
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def accept(self, *ops: str) -> _Token | None:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ops:
            self.pos += 1
            return tok
        return None

    def expect(self, op: str) -> None:
        if self.accept(op) is None:
            tok = self.peek()
            raise ExprError(f"expected '{op}' but found {tok.describe()} at column {tok.col}")

    # -- grammar
    def expr(self) -> sympy.Expr:
        value = self.term()
        while tok := self.accept("+", "-"):
            rhs = self.term()
            value = value + rhs if tok.text == "+" else value - rhs
        return value

    def term(self) -> sympy.Expr:
        value = self.unary()
        while tok := self.accept("*", "/"):
            rhs = self.unary()
            value = value * rhs if tok.text == "*" else self.divide(value, rhs, tok)
        return value

    def unary(self) -> sympy.Expr:
        # Every kind of nesting (parentheses, arguments, signs, exponents)
        # passes through here, so this one counter bounds the recursion.
        self.depth += 1
        try:
            if self.depth > self.max_depth:
                raise ExprError(f"expression nested more than {self.max_depth} levels deep "
                                f"at column {self.peek().col}")
            if tok := self.accept("+", "-"):
                operand = self.unary()
                return -operand if tok.text == "-" else operand
            base = self.atom()
            if tok := self.accept("^", "**"):
                return self.power(base, self.unary(), tok)
            return base
        finally:
            self.depth -= 1

    def atom(self) -> sympy.Expr:
        tok = self.next()
        if tok.kind == "num":
            return _number(tok)
        if tok.kind == "name":
            return self.call(tok) if self.peek().text == "(" else self.name(tok)
        if tok.text == "(":
            value = self.expr()
            self.expect(")")
            return value
        raise ExprError(f"unexpected {tok.describe()} at column {tok.col}")

    def name(self, tok: _Token) -> sympy.Expr:
        if tok.text in self.names:
            return self.names[tok.text]
        if tok.text in FUNCTIONS or tok.text == "diff":
            raise ExprError(f"function '{tok.text}' must be called, as "
                            f"{tok.text}(...), at column {tok.col}")
        raise ExprError(f"unknown name {tok.text!r} at column {tok.col}")

    def call(self, tok: _Token) -> sympy.Expr:
        if tok.text == "diff":
            return self.diff(tok)
        if tok.text not in FUNCTIONS:
            self.name(tok)   # raises if undeclared
            raise ExprError(f"{tok.text!r} is not a function at column {tok.col}")
        self.expect("(")
        args = [self.expr()]
        while self.accept(","):
            args.append(self.expr())
        self.expect(")")
        if len(args) != 1:
            raise ExprError(f"{tok.text}() takes 1 argument, got {len(args)}, "
                            f"at column {tok.col}")
        if tok.text == "sqrt":   # same value as sympy.sqrt, but with the power checks
            return self.power(args[0], S.Half, tok)
        _check_constants(args[0], tok.col)   # a product of literals is not checked yet
        _check_argument(tok.text, args[0], tok.col)
        return self.checked(FUNCTIONS[tok.text](args[0]), tok)

    def diff(self, tok: _Token) -> sympy.Expr:
        if self.derivative is None:
            raise ExprError(f"diff(...) is not allowed here at column {tok.col}")
        self.expect("(")
        arg, order = self.expr(), 1
        if self.accept(","):
            ntok = self.next()
            if ntok.kind != "num" or not ntok.text.isdigit() \
                    or not 1 <= int(ntok.text) <= _MAX_DIFF_ORDER:
                raise ExprError(f"diff order must be an integer literal from 1 to "
                                f"{_MAX_DIFF_ORDER} at column {ntok.col}")
            order = int(ntok.text)
        self.expect(")")
        return self.derivative(arg, order)

    # -- guarded sympy construction
    def divide(self, num, den, tok: _Token) -> sympy.Expr:
        if den == 0:
            raise ExprError(f"division by zero at column {tok.col}")
        return num * self.power(den, S.NegativeOne, tok)   # exactly what num/den builds

    def power(self, base, exponent, tok: _Token) -> sympy.Expr:
        # Everything is checked before sympy evaluates the power.
        if not isinstance(exponent, sympy.Rational):
            raise ExprError(f"exponent must be a number at column {tok.col}")
        limit = self.max_exponent
        if abs(exponent) > limit or exponent.q > limit:
            raise ExprError(f"exponent {exponent} is out of range (magnitude and "
                            f"denominator at most {limit}) at column {tok.col}")
        if base == 0 and exponent < 0:
            raise ExprError(f"division by zero at column {tok.col}")
        self.spend(base, exponent, tok)
        _check_constants(base, tok.col)
        return self.checked(base**exponent, tok)

    def spend(self, base, exponent, tok: _Token) -> None:
        # sympy computes numeric powers exactly and distributes integer powers
        # over numeric factors ((2*x)^n -> 2^n*x^n), so nested powers such as
        # ((9^12)^12)^12 would grow numbers without bound.  Charge each power
        # for the digits it may create; sums and products of the results stay
        # no bigger than their inputs, so every number remains cheap.
        # Roots are taken by factoring, which is slow for big numbers.
        numbers = base.atoms(sympy.Rational)
        if exponent.q != 1 and any(max(abs(r.p), r.q).bit_length() > _ROOT_BITS
                                   for r in numbers):
            raise ExprError(f"number too large to take a root of at column {tok.col}")
        size = abs(exponent)
        if size <= 1:
            return
        bits = sum(r.p.bit_length() + r.q.bit_length() for r in numbers)
        self.budget -= bits * -(-size.p // size.q)
        if self.budget < 0:
            raise ExprError(f"numbers grow too large at column {tok.col}")

    def checked(self, value, tok: _Token) -> sympy.Expr:
        if value in _UNDEFINED:   # e.g. log(0)
            raise ExprError(f"undefined value ({value}) at column {tok.col}")
        _check_constants(value, tok.col)
        return value


# -- bounded constants
#
# Constants are checked as they are built, innermost first, so a tower of
# functions is stopped at the first level whose value is out of range and no
# evaluation ever meets an unbounded argument.  The checks evaluate with
# mpmath at a fixed precision through evalf; sympy's own comparisons would
# raise the precision without bound.

def _magnitude(value: sympy.Expr, col: int):
    """``log10 |value|`` of a constant (None for zero), at bounded precision."""
    if value.is_Rational:   # exact: no evaluation needed
        return None if value == 0 else math.log10(abs(value.p)) - math.log10(value.q)
    try:
        number = value.evalf(_EVAL_DIGITS, maxn=_MAX_EVAL_DIGITS, strict=True)
    except sympy.core.evalf.PrecisionExhausted:   # sin(1)^2 + cos(1)^2 - 1: zero, or nearly
        raise ExprError(f"the constant {_short(value)} cannot be told from zero"
                        f"{_at(col)}") from None
    except (ValueError, OverflowError, TypeError):
        number = None
    if number is None or not number.is_number:
        raise ExprError(f"cannot evaluate the constant {_short(value)}{_at(col)}")
    real, imaginary = number.as_real_imag()
    if imaginary != 0:   # log(-1): every quantity here is real
        raise ExprError(f"the constant {_short(value)} is not real{_at(col)}")
    if real == 0:
        raise ExprError(f"the constant {_short(value)} cannot be told from zero{_at(col)}")
    # in mpmath, not floats: 1e-400 must not underflow to zero here
    return float(mpmath.log10(abs(mpmath.mpf(real))))


def _check_constant(value: sympy.Expr, col: int) -> None:
    decades = _magnitude(value, col)
    if decades is not None and abs(decades) > MAX_CONSTANT_DECADES:
        raise ExprError(f"constant {_short(value)} is out of range (its magnitude must be "
                        f"between 1e-{MAX_CONSTANT_DECADES} and "
                        f"1e{MAX_CONSTANT_DECADES}){_at(col)}")


def _constant_parts(value: sympy.Expr):
    """The largest constant subexpressions of ``value``: itself when it is constant,
    else the constant factor or term of a product or sum and those of every argument."""
    if not value.free_symbols:
        return [value]
    parts = []
    if value.is_Mul or value.is_Add:
        constant, _ = value.as_independent(*value.free_symbols, as_Add=value.is_Add)
        if constant not in (S.Zero, S.One):
            parts.append(constant)
    for arg in value.args:
        if arg.free_symbols:
            parts.extend(_constant_parts(arg))
    return parts


def _check_constants(value: sympy.Expr, col: int) -> None:
    for part in _constant_parts(value):
        _check_constant(part, col)


def _check_argument(name: str, argument: sympy.Expr, col: int) -> None:
    """Refuse a function argument whose value would leave the range, before
    sympy evaluates the function."""
    if argument.free_symbols:
        return
    if name == "exp":   # exp(x) stays within 1e+-300 only for |x| below 300 ln 10
        limit = MAX_CONSTANT_DECADES * 2.302585092994046
        real = complex(argument.evalf(_EVAL_DIGITS)).real
        if abs(real) > limit:
            raise ExprError(f"exp({_short(argument)}) is out of range (the argument must "
                            f"be between -{limit:.0f} and {limit:.0f}) at column {col}")


def _at(col: int | None) -> str:
    return "" if col is None else f" at column {col}"


def _short(value: sympy.Expr, width: int = 40) -> str:
    text = str(value)
    if value.is_Rational and len(text) > width:   # 1/1000...000 as 1.000e-396
        text = str(sympy.Float(value, 4))
    return text if len(text) <= width else text[:width - 3] + "..."


def parse(text: str, names: Mapping[str, sympy.Expr], *,
          derivative: Callable[[sympy.Expr, int], sympy.Expr] | None = None,
          max_length: int = 4000, max_depth: int = 40, max_exponent: int = 12,
          max_terms: int = 2000) -> sympy.Expr:
    """Parse ``text`` into a sympy expression without evaluating it as code.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"1/2*M_l*diff(x_l)^2"``.
    names : Mapping[str, sympy.Expr]
        Every name the text may use and the sympy object it stands for.
        A name may also be a function name; it is then a value unless called.
    derivative : callable, optional
        ``derivative(expr, n)`` gives the n-th (1 to 4) time derivative used
        for ``diff(expr, n)``; when None, ``diff`` is refused.
    max_length, max_depth, max_exponent, max_terms : int
        Limits on characters, nesting, numeric exponent magnitude (and
        denominator) and tokens; texts beyond them are refused before any
        expensive sympy work.

    Returns
    -------
    sympy.Expr
        Built with sympy's ordinary operators, so ``parse("1/2*m*v^2", ...)``
        equals ``sympy.Rational(1, 2)*m*v**2``.

    Raises
    ------
    ExprError
        For any malformed, undeclared, undefined or oversized input.
    """
    if not isinstance(text, str):
        raise ExprError(f"expected an expression string, not {type(text).__name__}")
    if len(text) > max_length:
        raise ExprError(f"expression is {len(text)} characters long (limit {max_length})")
    tokens = _tokenize(text, max_terms)
    if tokens[0].kind == "end":
        raise ExprError("empty expression")
    parser = _Parser(tokens, names, derivative, max_depth, max_exponent)
    value = parser.expr()
    tok = parser.peek()
    if tok.kind != "end":
        raise ExprError(f"unexpected {tok.describe()} at column {tok.col}")
    _check_constants(value, None)   # products and sums of checked constants may still grow
    return value
