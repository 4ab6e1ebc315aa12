"""Tests for the restricted expression parser rfsea_gen.expr."""
import operator
import string

import re

import pytest
import sympy
from hypothesis import given, settings, strategies as st

from rfsea_gen.expr import FUNCTIONS, ExprError, parse

x, y, z, m, v = sympy.symbols("x y z m v")
TRAPS = ["Q", "N", "E", "I", "S", "beta", "gamma"]
NAMES = {"x": x, "y": y, "z": z, "m": m, "v": v,
         **{name: sympy.Symbol(name) for name in TRAPS}}


@pytest.mark.parametrize("text, expected", [
    ("1/2*m*v^2", sympy.Rational(1, 2) * m * v**2),
    ("-x^2", -(x**2)),
    ("2^3^2", sympy.Integer(512)),
    ("x^-1", 1 / x),
    ("x^-y^0", 1 / x),
    ("x**2", x**2),
    ("x ** 2 ^ 2", x**4),
    ("(x+y)^2", (x + y)**2),
    ("x - y - z", x - y - z),
    ("x / y / z", x / (y * z)),
    ("x / y * z", x * z / y),
    ("x + y * z", x + y * z),
    ("(x + y) * z", (x + y) * z),
    ("-x + y", y - x),
    ("- - x", x),
    ("+x", x),
    ("2*-x", -2 * x),
    ("x^(1/2)", sympy.sqrt(x)),
    ("sqrt(x) * sin(y) + cos(z) - tan(m) + exp(v) + log(x)",
     sympy.sqrt(x) * sympy.sin(y) + sympy.cos(z) - sympy.tan(m) + sympy.exp(v)
     + sympy.log(x)),
    ("0.5", sympy.Rational(1, 2)),
    (".25", sympy.Rational(1, 4)),
    ("1e-3", sympy.Rational(1, 1000)),
    ("1.5E+4", sympy.Integer(15000)),
    ("2.50e1", sympy.Integer(25)),
    ("0.1 + 0.2", sympy.Rational(3, 10)),
    ("x\t*\n y", x * y),
])
def test_values(text, expected):
    assert parse(text, NAMES) == expected


@pytest.mark.parametrize("text, expected", [
    ("tanh(x/v)", sympy.tanh(x / v)),
    ("abs(x - y)", sympy.Abs(x - y)),
    ("sign(v)", sympy.sign(v)),
    ("abs(-2) + sign(-3)", sympy.Integer(1)),
    ("tanh(0)", sympy.Integer(0)),
])
def test_non_smooth_and_hyperbolic_functions(text, expected):
    assert parse(text, NAMES) == expected


@pytest.mark.parametrize("name", ["tanh", "abs", "sign"])
def test_new_functions_must_be_called(name):
    with pytest.raises(ExprError, match=f"function '{name}' must be called"):
        parse(f"2*{name}", NAMES)


def test_integers_are_integers():
    assert isinstance(parse("42", {}), sympy.Integer)


@pytest.mark.parametrize("name", TRAPS)
def test_sympy_trap_names_are_plain_symbols(name):
    assert parse(name, NAMES) == sympy.Symbol(name)
    assert parse(f"2*{name}^2", NAMES) == 2 * sympy.Symbol(name)**2


@pytest.mark.parametrize("name", TRAPS + ["pi", "oo", "zoo", "nan", "inf", "Infinity"])
def test_undeclared_names_are_errors(name):
    with pytest.raises(ExprError, match=f"unknown name '{name}' at column 3"):
        parse(f"x+{name}", {"x": x})


def test_misspelt_name_reports_column():
    with pytest.raises(ExprError, match=r"^unknown name 'M_x' at column 5$"):
        parse("2 * M_x", {"M_l": sympy.Symbol("M_l")})


@pytest.mark.parametrize("text, message", [
    ("__import__('os').system('echo hi')", "unexpected character \"'\" at column 12"),
    ("__import__(os)", "unknown name '__import__' at column 1"),
    ("x.__class__", "unexpected character '.' at column 2"),
    ("x.y", "unexpected character '.' at column 2"),
    ("lambda: 1", "unexpected character ':' at column 7"),
    ("lambda", "unknown name 'lambda' at column 1"),
    ('"a"', "unexpected character '\"' at column 1"),
    ("'a'", "unexpected character \"'\" at column 1"),
    ("x; y", "unexpected character ';' at column 2"),
    ("[1]", "unexpected character '[' at column 1"),
    ("{1}", "unexpected character '{' at column 1"),
    ("x if y else z", "unexpected name 'if' at column 3"),
    ("eval('1')", "unexpected character \"'\" at column 6"),
    ("eval(1)", "unknown name 'eval' at column 1"),
    ("x = 1", "unexpected character '=' at column 3"),
    ("x == y", "unexpected character '=' at column 3"),
    ("x @ y", "unexpected character '@' at column 3"),
    ("x \\ y", "unexpected character '\\\\' at column 3"),
    ("sin(x=1)", "unexpected character '=' at column 6"),
    ("x ^ y", "exponent must be a number at column 3"),
    ("2 ^ x", "exponent must be a number at column 3"),
    ("x ^ sqrt(2)", "exponent must be a number at column 3"),
    ("", "empty expression"),
    ("   ", "empty expression"),
    ("x y", "unexpected name 'y' at column 3"),
    ("2x", "unexpected name 'x' at column 2"),
    ("x +", "unexpected end of input at column 4"),
    ("(x + y", "expected ')' but found end of input at column 7"),
    ("x + y)", "unexpected ')' at column 6"),
    ("()", "unexpected ')' at column 2"),
    ("1.", "unexpected character '.' at column 2"),
    ("1.2.3", "unexpected number '.3' at column 4"),
    ("sin(x, y)", "sin() takes 1 argument, got 2, at column 1"),
    ("sin()", "unexpected ')' at column 5"),
    ("m(2)", "'m' is not a function at column 1"),
    ("sin + 1", "function 'sin' must be called, as sin(...), at column 1"),
    ("diff(x)", "diff(...) is not allowed here at column 1"),
    ("1/0", "division by zero at column 2"),
    ("x/(y - y)", "division by zero at column 2"),
    ("0^-1", "division by zero at column 2"),
    ("log(0)", "undefined value (zoo) at column 1"),
    ("1e100", "number '1e100' is out of range at column 1"),
    ("x\u00b2", "unexpected character '\u00b2' at column 2"),
    ("\u0661", "unexpected character '\u0661' at column 1"),
])
def test_rejected(text, message):
    with pytest.raises(ExprError) as info:
        parse(text, NAMES)
    assert str(info.value) == message


def test_non_string_rejected():
    with pytest.raises(ExprError, match="expected an expression string, not int"):
        parse(3, NAMES)


def test_declared_function_name_can_be_a_value():
    assert parse("log * log(x)", {"log": z, "x": x}) == z * sympy.log(x)


# -- resource limits: each must be refused before sympy does heavy work


@pytest.mark.parametrize("text, message", [
    ("x^1000000", "exponent 1000000 is out of range"),
    ("(x + y)^99", "exponent 99 is out of range"),
    ("2^2^2^2^2", "exponent 16 is out of range"),
    ("x^(1/1000)", "exponent 1/1000 is out of range"),
    ("x^-13", "exponent -13 is out of range"),
    ("1e999999999", "out of range"),
    ("((((((9^12)^12)^12)^12)^12)^12)", "numbers grow too large|is out of range"),
    ("(((((3*x)^12)^12)^12)^12)^12", "numbers grow too large|is out of range"),
    ("sqrt(" + "9" * 3000 + ")", "number too large to take a root of"),
    ("(" * 41 + "x" + ")" * 41, "nested more than 40 levels deep"),
    ("-" * 41 + "x", "nested more than 40 levels deep"),
    ("sin(" * 41 + "x" + ")" * 41, "nested more than 40 levels deep"),
    ("+".join(["x"] * 1001), "too many tokens (limit 2000)"),
    ("x" * 4001, "expression is 4001 characters long (limit 4000)"),
])
def test_resource_limits(text, message):
    # "a|b": either message is right (which limit is met first may change)
    with pytest.raises(ExprError, match="|".join(map(re.escape, message.split("|")))):
        parse(text, NAMES)


def test_limits_are_configurable():
    assert parse("x^20", NAMES, max_exponent=20) == x**20
    with pytest.raises(ExprError, match="characters long"):
        parse("x + y", NAMES, max_length=4)
    with pytest.raises(ExprError, match="nested more than 2"):
        parse("((x))", NAMES, max_depth=2)
    with pytest.raises(ExprError, match="too many tokens"):
        parse("x + y", NAMES, max_terms=2)


def test_at_limits_is_accepted():
    assert parse("(" * 39 + "x" + ")" * 39, NAMES) == x
    assert parse("x^12 * x^-12", NAMES) == 1
    assert parse("+".join(["x"] * 1000), NAMES) == 1000 * x


# -- diff


def test_diff_calls_callback_with_expression_and_order():
    calls = []

    def derivative(expr, n):
        calls.append((expr, n))
        return sympy.Symbol(f"d{n}")

    result = parse("1/2*m*diff(x)^2 + diff(x^2, 3) + diff(y, 1)", NAMES,
                   derivative=derivative)
    assert calls == [(x, 1), (x**2, 3), (y, 1)]
    d1, d3 = sympy.symbols("d1 d3")
    assert result == m * d1**2 / 2 + d3 + d1


@pytest.mark.parametrize("text, message", [
    ("diff(x, 0)", "diff order must be an integer literal from 1 to 4 at column 9"),
    ("diff(x, 5)", "diff order must be an integer literal from 1 to 4 at column 9"),
    ("diff(x, 1.5)", "diff order must be an integer literal from 1 to 4 at column 9"),
    ("diff(x, y)", "diff order must be an integer literal from 1 to 4 at column 9"),
    ("diff(x, 2, 3)", "expected ')' but found ',' at column 10"),
    ("diff()", "unexpected ')' at column 6"),
    ("diff", "function 'diff' must be called, as diff(...), at column 1"),
])
def test_diff_errors(text, message):
    with pytest.raises(ExprError) as info:
        parse(text, NAMES, derivative=lambda e, n: e)
    assert str(info.value) == message


# -- properties

TOKENS = list("xyz0123456789.+-*/^(), \t") + ["**", "e", "sin(", "diff(", "1e9", "^12"]
printable = st.text(alphabet=string.printable, max_size=60)
grammarish = st.lists(st.sampled_from(TOKENS), max_size=40).map("".join)


@settings(max_examples=300, deadline=None)
@given(st.one_of(printable, grammarish))
def test_random_text_only_raises_expr_error(text):
    try:
        result = parse(text, NAMES, derivative=lambda e, n: sympy.Symbol(f"d{n}") * e)
    except ExprError:
        return
    assert isinstance(result, sympy.Basic)


class Undefined(Exception):
    """The directly built expression divides by zero or is undefined."""


LEAF_SYMBOLS = ["x", "y", "z"] + TRAPS
leaves = st.one_of(st.sampled_from(LEAF_SYMBOLS), st.integers(0, 20),
                   st.sampled_from(["0.5", "2.25", "1e-2"]))
trees = st.recursive(leaves, lambda sub: st.one_of(
    st.tuples(st.sampled_from("+-*/"), sub, sub),
    st.tuples(st.just("neg"), sub),
    st.tuples(st.just("^"), sub, st.integers(-3, 3)),
    st.tuples(st.sampled_from(sorted(FUNCTIONS)), sub),
), max_leaves=8)


def to_text(tree) -> str:
    if not isinstance(tree, tuple):
        return str(tree)
    op, *args = tree
    if op == "neg":
        return f"-({to_text(args[0])})"
    if op in FUNCTIONS:
        return f"{op}({to_text(args[0])})"
    return f"({to_text(args[0])}) {op} ({to_text(args[1])})"


OPERATORS = {"+": operator.add, "-": operator.sub, "*": operator.mul,
             "/": operator.truediv, "^": operator.pow}


def to_sympy(tree):
    """The expression a tree stands for, built with sympy operators."""
    if isinstance(tree, int):
        return sympy.Integer(tree)
    if isinstance(tree, str):
        return NAMES[tree] if tree in NAMES else sympy.Rational(tree)
    op, *args = tree
    a = to_sympy(args[0])
    if op == "neg":
        return -a
    if op in FUNCTIONS:
        return check(FUNCTIONS[op](a))
    b = sympy.Integer(args[1]) if op == "^" else to_sympy(args[1])
    if (op == "/" and b == 0) or (op == "^" and a == 0 and b < 0):
        raise Undefined
    return check(OPERATORS[op](a, b))


def check(value):
    if value.has(sympy.zoo, sympy.nan, sympy.oo) or any(map(out_of_range, constants(value))):
        raise Undefined
    return value


def constants(value):
    """Every constant node of ``value`` and the constant factor or term of each
    product or sum."""
    for node in sympy.preorder_traversal(value):
        if not node.free_symbols:
            yield node
        elif node.is_Mul or node.is_Add:
            yield node.as_independent(*node.free_symbols, as_Add=node.is_Add)[0]


def out_of_range(constant):
    """Not real, or beyond 1e+-300 (sympy Floats: 1e-400 is not 0 in them)."""
    real, imaginary = constant.evalf(30).as_real_imag()
    return imaginary != 0 or (real != 0 and not 1e-300 <= abs(real) <= 1e300)


@settings(max_examples=300, deadline=None)
@given(trees)
def test_round_trip_matches_direct_construction(tree):
    text = to_text(tree)
    try:
        expected = to_sympy(tree)
    except Undefined:
        with pytest.raises(ExprError):
            parse(text, NAMES)
        return
    assert parse(text, NAMES) == expected


# -- constants: bounded magnitude, decided without unbounded evaluation


@pytest.mark.parametrize("text, message", [
    ("exp(exp(exp(100)))", "exp(exp(100)) is out of range"),
    ("x*exp(exp(exp(exp(exp(9)))))", "is out of range"),
    ("exp(691)", "exp(691) is out of range"),
    ("exp(-700)*x", "exp(-700) is out of range"),
    ("1e99*1e99*1e99*1e99*x", "constant 1.000e+396 is out of range"),
    ("(1e-99)^4*x", "constant 1.000e-396 is out of range"),
    ("x*exp(600)^2", "is out of range"),
    ("log(-1)*x", "the constant I*pi is not real"),
    ("(sin(1)^2 + cos(1)^2 - 1)*x", "cannot be told from zero"),
])
def test_constants_out_of_range_are_refused(text, message):
    with pytest.raises(ExprError, match=re.escape(message)):
        parse(text, NAMES)


@pytest.mark.parametrize("text", ["exp(690)*x", "exp(-690)*x", "1e-99*1e-99*1e-99*x",
                                  "x*exp(sin(1e99))", "x*(2 - sqrt(3))", "log(1e99)*x"])
def test_constants_within_range_are_accepted(text):
    parse(text, NAMES)
