"""Tests for rfsea_gen.units: unit strings (dimension and factor to SI) and
dimensional analysis."""
import math
import subprocess
import sys
from fractions import Fraction

import pint
import pytest
import sympy
from hypothesis import given, settings, strategies as st

from rfsea_gen.units import (DIMENSIONLESS, NON_SI, UNITS, Dim, UnitError, dimension_of,
                             format_dim, parse_scaled_unit, parse_unit)

from harness import DERIVE

KG, M, S, A, K = Dim(kg=1), Dim(m=1), Dim(s=1), Dim(A=1), Dim(K=1)
NEWTON = Dim(kg=1, m=1, s=-2)
JOULE = Dim(kg=1, m=2, s=-2)


@pytest.mark.parametrize("text, expected", [
    ("kg", KG), ("m", M), ("s", S), ("A", A), ("K", K),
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
    ("mm", "'mm' is 0.001 m, not SI"),
    ("g", "'g' is 0.001 kg, not SI"),
    ("kN*m", "'kN*m' is 1000 N*m, not SI"),
    ("deg", "'deg' is 0.01745329252 rad, not SI"),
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


# -- scale factors to SI

SCALED = [
    # (text, dimension, factor, SI text)
    ("g", KG, Fraction(1, 1000), "kg"),
    ("mg", KG, Fraction(1, 10**6), "kg"),
    ("mm", M, Fraction(1, 1000), "m"),
    ("um", M, Fraction(1, 10**6), "m"),
    ("kN", NEWTON, 1000, "N"),
    ("kN/m", Dim(kg=1, s=-2), 1000, "N/m"),
    ("N*s/mm", Dim(kg=1, s=-1), 1000, "N*s/m"),
    ("mN*m", JOULE, Fraction(1, 1000), "N*m"),
    ("g*mm^2", Dim(kg=1, m=2), Fraction(1, 10**9), "kg*m^2"),
    ("g*cm^2", Dim(kg=1, m=2), Fraction(1, 10**7), "kg*m^2"),
    ("kN*mm", JOULE, 1, "N*m"),
    ("min", S, 60, "s"),
    ("h", S, 3600, "s"),
    ("1/min", Dim(s=-1), Fraction(1, 60), "1/s"),
    ("ms", S, Fraction(1, 1000), "s"),
    ("kHz", Dim(s=-1), 1000, "Hz"),
    ("mrad", DIMENSIONLESS, Fraction(1, 1000), "rad"),
    ("deg", DIMENSIONLESS, math.pi / 180, "rad"),
    ("turn", DIMENSIONLESS, 2 * math.pi, "rad"),
    ("rpm", Dim(s=-1), 2 * math.pi / 60, "rad/s"),
    ("N*m/rpm", Dim(kg=1, m=2, s=-1), 60 / (2 * math.pi), "N*m*s/rad"),
    ("N*mm*s/deg", Dim(kg=1, m=2, s=-1), 0.18 / math.pi, "N*m*s/rad"),
    ("mA", A, Fraction(1, 1000), "A"),
    ("mK", K, Fraction(1, 1000), "K"),
    ("kohm", Dim(kg=1, m=2, s=-3, A=-2), 1000, "ohm"),
    ("mWb", Dim(kg=1, m=2, s=-2, A=-1), Fraction(1, 1000), "Wb"),
]


@pytest.mark.parametrize("text, dim, factor, si_text", SCALED, ids=[c[0] for c in SCALED])
def test_scaled_units_give_their_dimension_factor_and_si_unit(text, dim, factor, si_text):
    unit = parse_scaled_unit(text)
    assert unit.dim == dim
    assert float(unit.factor) == pytest.approx(float(factor), rel=1e-15)
    if isinstance(factor, (int, Fraction)):   # decimal prefixes and minutes are exact
        assert unit.factor == factor
    assert unit.si_text == si_text
    assert not unit.is_si


@pytest.mark.parametrize("text, dim, factor, si_text", SCALED, ids=[c[0] for c in SCALED])
def test_the_si_unit_reads_back_as_si(text, dim, factor, si_text):
    back = parse_scaled_unit(parse_scaled_unit(text).si_text)
    assert (back.dim, back.factor, back.si_text, back.is_si) == (dim, 1, si_text, True)


@pytest.mark.parametrize("text", [c[0] for c in SCALED if c[2] != 1])
def test_parse_unit_refuses_every_unit_with_a_scale(text):
    with pytest.raises(UnitError, match="not SI"):
        parse_unit(text)


@pytest.mark.parametrize("text, value, si", [
    ("g", 22000.0, 22.0),
    ("kN/m", 2.0, 2000.0),
    ("kN/m", 141.35, 141350.0),
    ("mN*m*s/rad", 0.06, 6e-5),
    ("mm", 10.0, 0.01),
    ("rpm", 60.0, 2 * math.pi),
    ("turn", 1.0, 2 * math.pi),
    ("min", 1.5, 90.0),
])
def test_values_convert_exactly_as_written(text, value, si):
    # the written decimal times the exact factor, rounded once: the very
    # double the SI file would hold
    assert parse_scaled_unit(text).to_si(value) == si


def test_thirty_degrees():
    unit = parse_scaled_unit("deg")
    assert unit.to_si(30.0) == pytest.approx(math.pi / 6, rel=1e-15)
    assert unit.to_si(30.0) == pytest.approx(0.5236, abs=1e-4)


@pytest.mark.parametrize("text, power, value, si", [
    ("kN", 2, 1e-3, 1e3), ("mN*m", 2, 1e-2, 1e-8), ("mm", -1, 1.0, 1000.0)])
def test_powers_convert_with_the_factor_to_that_power(text, power, value, si):
    unit = parse_scaled_unit(text)
    assert unit.to_si(value, power) == pytest.approx(si, rel=1e-15)
    assert unit.from_si(unit.to_si(value, power), power) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["kg", "N*m*s/rad", "rad/s", "1", "J", "N/m", "m/s^2", "Pa"])
def test_si_units_are_taken_as_written(text):
    unit = parse_scaled_unit(text)
    assert (unit.factor, unit.si_text, unit.is_si) == (1, text, True)
    assert unit.to_si(0.1) == 0.1


@pytest.mark.parametrize("text, message", [
    ("degC", "unit 'degC' has an offset (0 degC is not 0 in SI): give temperatures in K"),
    ("degF", "unit 'degF' has an offset"),
    ("dB", "unit 'dB' is logarithmic, not a scale of SI units"),
    ("Np", "unit 'Np' is logarithmic"),
    ("ton", "unit 'ton' (pint: ton) is not accepted"),          # short or metric?
    ("c", "(pint: speed_of_light) is not accepted"),              # a constant, not a unit
    ("Nm", "(pint: number_meter) is not accepted"),              # N*m was meant
    ("MM", "(pint: megamolar) is not accepted"),
    ("count", "unit 'count' (pint: count) is not accepted"),
    ("bit", "is not accepted"),
    ("percent", "is not accepted"),
    ("mol", "(pint: mole) is not accepted"),
    ("kdeg", "(pint: kilodegree) is not accepted"),              # prefixes are for SI units
    ("KiN", "'kibi' is not an SI decimal prefix"),
    ("Kg", "unknown unit 'Kg'"),
    ("N*m*degC", "unit 'degC' has an offset"),
])
def test_ambiguous_offset_and_non_physical_units_are_refused(text, message):
    with pytest.raises(UnitError) as info:
        parse_scaled_unit(text)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.fixture(scope="module")
def registry():
    return pint.UnitRegistry()


@pytest.mark.parametrize("symbol", [s for s in UNITS if s != "1"])
def test_the_si_symbols_read_without_pint_agree_with_pint(registry, symbol):
    quantity = registry.Quantity(1, symbol)
    assert quantity.to_base_units().magnitude == pytest.approx(1.0, rel=1e-15)
    names = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A",
             "[temperature]": "K"}
    assert Dim(**{names[k]: Fraction(v) for k, v in quantity.dimensionality.items()}) \
        == UNITS[symbol]


@pytest.mark.parametrize("name", sorted(NON_SI.values()))
def test_the_non_si_units_are_accepted(name):
    unit = parse_scaled_unit(name)
    assert unit.factor != 1 and unit.si_text in ("rad", "s", "rad/s")


@pytest.mark.slow
def test_a_topology_in_si_units_never_loads_pint():
    code = ("import sys; from rfsea_gen.topology import load; load(sys.argv[1]); "
            "print('pint' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code, str(DERIVE / "rfsea.toml")],
                          capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "False"
