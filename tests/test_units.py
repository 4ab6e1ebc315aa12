"""Tests for dimensional analysis in rfsea_gen.units."""
from fractions import Fraction

import pytest
import sympy
from hypothesis import given, settings, strategies as st

from rfsea_gen.units import (DIMENSIONLESS, UNITS, Dim, UnitError, dimension_of,
                             format_dim, parse_unit)

KG, M, S, A, K = Dim(kg=1), Dim(m=1), Dim(s=1), Dim(A=1), Dim(K=1)
NEWTON = Dim(kg=1, m=1, s=-2)
JOULE = Dim(kg=1, m=2, s=-2)


@pytest.mark.parametrize("text, expected", [
    ("kg", KG), ("g", KG), ("m", M), ("s", S), ("A", A), ("K", K),
    ("kg*m^2", Dim(kg=1, m=2)),
    ("N*m*s/rad", Dim(kg=1, m=2, s=-1)),
    ("rad/m", Dim(m=-1)),
    ("N/m", Dim(kg=1, s=-2)),
    ("N*s/m", Dim(kg=1, s=-1)),
    ("m/s^2", Dim(m=1, s=-2)),
    ("m/s/s", Dim(m=1, s=-2)),
    ("s^-1", Dim(s=-1)),
    ("m**2", Dim(m=2)),
    ("1", DIMENSIONLESS), ("rad", DIMENSIONLESS), ("1/s", Dim(s=-1)),
    ("Hz", Dim(s=-1)), ("N", NEWTON), ("J", JOULE),
    ("W", Dim(kg=1, m=2, s=-3)), ("Pa", Dim(kg=1, m=-1, s=-2)),
    ("V", Dim(kg=1, m=2, s=-3, A=-1)), ("ohm", Dim(kg=1, m=2, s=-3, A=-2)),
    ("kg/(m*s^2)", Dim(kg=1, m=-1, s=-2)),
    (" N * m ", JOULE),
])
def test_parse_unit(text, expected):
    assert parse_unit(text) == expected


def test_radian_is_dimensionless():
    assert parse_unit("N*m*rad") == parse_unit("J")
    assert parse_unit("N*m/rad") == parse_unit("N*m")


@pytest.mark.parametrize("text, message", [
    ("xyz", "unknown unit 'xyz'"),
    ("mm", "unknown unit 'mm'"),
    ("kN*m", "unknown unit 'kN'"),
    ("", "unit must be a non-empty string, not ''"),
    ("m^", "unit 'm^' ends unexpectedly"),
    ("m^x", "unit exponent must be an integer in 'm^x'"),
    ("m^1.5", "unexpected character '.' in unit 'm^1.5'"),
    ("(m", "unit '(m' ends unexpectedly"),
    ("m)", "unexpected ')' in unit 'm)'"),
    ("2*m", "unexpected '2' in unit '2*m'"),
    ("kg m", "unexpected 'm' in unit 'kg m'"),
    ("m-1", "unexpected '-' in unit 'm-1'"),
    ("m * ?", "unexpected character '?' in unit 'm * ?'"),
])
def test_parse_unit_errors(text, message):
    with pytest.raises(UnitError) as info:
        parse_unit(text)
    assert str(info.value) == message


@pytest.mark.parametrize("dim, text", [
    (DIMENSIONLESS, "1"), (JOULE, "kg*m^2/s^2"), (Dim(s=-1), "1/s"),
    (Dim(kg=1, m=-1, s=-2), "kg/(m*s^2)"), (Dim(m=Fraction(1, 2)), "m^(1/2)"),
])
def test_str(dim, text):
    assert str(dim) == text


@pytest.mark.parametrize("unit, text", [
    ("N", "N"), ("J", "N*m"), ("N*m", "N*m"), ("W", "W"), ("Pa", "Pa"),
    ("N/m", "N/m"), ("N*s/m", "N*s/m"), ("N*m*s/rad", "N*m*s"),
    ("kg*m^2", "kg*m^2"), ("rad", "1"),
])
def test_format_dim(unit, text):
    assert format_dim(parse_unit(unit)) == text


def test_dim_algebra():
    assert KG * M / S**2 == NEWTON
    assert (JOULE / KG) ** Fraction(1, 2) == Dim(m=1, s=-1)
    assert (M**2) ** sympy.Rational(1, 2) == M
    assert hash(Dim(m=2)) == hash(Dim(m=Fraction(4, 2)))
    assert len({parse_unit("J"), parse_unit("N*m"), parse_unit("W*s")}) == 1


exponents = st.integers(-4, 4)


@settings(max_examples=200, deadline=None)
@given(st.builds(Dim, exponents, exponents, exponents, exponents, exponents))
def test_str_round_trips_through_parse_unit(dim):
    assert parse_unit(str(dim)) == dim


# -- dimension_of

Ml, v, Jm, w, Ks, Nm, th, x, t = sympy.symbols("M_l v J_m omega K_s N_m theta_m_ddot x t")
DIMS = {Ml: KG, v: parse_unit("m/s"), Jm: parse_unit("kg*m^2"), w: parse_unit("rad/s"),
        Ks: parse_unit("N/m"), Nm: parse_unit("rad/m"), th: parse_unit("rad/s^2"),
        x: M, t: S}


@pytest.mark.parametrize("expr, expected", [
    (Ml * v**2 / 2, JOULE),
    (Ml * v**2 / 2 + Jm * w**2 / 2, JOULE),
    (Ks * x**2 / 2 - 3 * Ml * v**2, JOULE),
    (Jm * th, JOULE),
    (sympy.sqrt(Ks / Ml), Dim(s=-1)),
    (sympy.Integer(7) + sympy.pi + sympy.sin(w * t), DIMENSIONLESS),
    (sympy.exp(-x / (v * t)) * x, M),
    (2 ** (w * t), DIMENSIONLESS),
    (sympy.Abs(v) * Ml, parse_unit("kg*m/s")),
    (sympy.sign(v) * Ks * x, NEWTON),
    (sympy.Eq(Ml * v**2, Ks * x**2), JOULE),
    (sympy.Eq(Jm * th, 0), JOULE),
    (sympy.S.Zero, DIMENSIONLESS),
])
def test_dimension_of(expr, expected):
    assert dimension_of(expr, DIMS) == expected


def test_symbolic_exponent_needs_dimensionless_base():
    with pytest.raises(UnitError) as info:
        dimension_of((Ks / Ml) ** (w * t), DIMS)
    assert str(info.value) == ("base K_s/M_l of (K_s/M_l)**(omega*t) has dimension "
                               "1/s^2, expected dimensionless")


def test_derivatives_and_functions_of_time():
    q = sympy.Function("q")(t)
    dims = {**DIMS, q: M}
    assert dimension_of(Ml * sympy.diff(q, t, 2), dims) == NEWTON
    with pytest.raises(UnitError, match="no unit declared for 'q\\(t\\)'"):
        dimension_of(q, DIMS)


def test_mismatched_sum_names_both_terms():
    K = sympy.Symbol("K_s")
    dims = {**DIMS, K: parse_unit("N/m")}
    with pytest.raises(UnitError) as info:
        dimension_of(K / Nm + Jm * th, dims)
    assert str(info.value) in (
        "term K_s/N_m has dimension N but term J_m*theta_m_ddot has dimension N*m",
        "term J_m*theta_m_ddot has dimension N*m but term K_s/N_m has dimension N",
    )


def test_same_term_with_other_coefficients_is_fine():
    assert dimension_of(2 * Ks * x + sympy.Rational(1, 3) * Ks * x**2 / x, DIMS) == NEWTON


def test_mismatched_equation_sides():
    with pytest.raises(UnitError, match="side .* has dimension N .* side .* has dimension"):
        dimension_of(sympy.Eq(Ml * v**2, Ks * x), DIMS)


def test_function_argument_must_be_dimensionless():
    with pytest.raises(UnitError) as info:
        dimension_of(sympy.sin(x), DIMS)
    assert str(info.value) == "argument x of sin has dimension m, expected dimensionless"


def test_missing_unit():
    with pytest.raises(UnitError) as info:
        dimension_of(Ml * sympy.Symbol("b_m"), DIMS)
    assert str(info.value) == "no unit declared for 'b_m'"


def test_dimensionless_sum_with_number_mismatch():
    with pytest.raises(UnitError, match="has dimension m but term .* has dimension 1|"
                                        "has dimension 1 but term .* has dimension m"):
        dimension_of(x + 1, DIMS)


def test_units_table_is_read_only():
    with pytest.raises(TypeError):
        UNITS["mm"] = M
