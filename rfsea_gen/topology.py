"""Read and validate a topology file: the one place that reads them.

A topology file is TOML. It declares parameters, generalised coordinates,
energies, holonomic constraints, inputs (generalised forces), optional
sensors on expressions (``[outputs]``), which coordinates are independent,
which coordinates or outputs are measured, and optional reference equations.
Every expression is parsed by :mod:`rfsea_gen.expr`, which never evaluates
text as Python; every name must be declared and be a valid, non-reserved
identifier in both Python and C.
"""

from __future__ import annotations

import dataclasses
import hashlib
import keyword
import math
import re
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Mapping

import sympy as sp

from . import expr as _expr
from . import units as _units
from .errors import TopologyError
from .files import read_bytes_limited
from .reserved import PREFIXED_FAMILIES, prefixed_names, reserved_reason

__all__ = [
    "Parameter",
    "Coordinate",
    "Input",
    "Output",
    "Force",
    "Reference",
    "ObserverSpec",
    "Conversion",
    "ControlSpec",
    "ImpedanceTarget",
    "StageSpec",
    "SteppingSpec",
    "Topology",
    "load",
    "loads",
    "time_derivative",
    "LAPLACE",
]

#: The Laplace variable, usable only in transfer-function references.
LAPLACE = sp.Symbol("s")

MAX_FILE_BYTES = 200_000
#: Deepest nesting of arrays and tables: a topology needs five (the rows of
#: observer.noise.process); the TOML reader recurses once per level.
MAX_NESTING = 16
#: Limits that keep the symbolic work of one file small: entries per table,
#: and terms an expression may have once expanded.
MAX_NAMES = 64
MAX_EXPANDED_TERMS = 5_000
MAX_NAME_LENGTH = 32
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")

RESERVED_SUFFIXES = ("_dot", "_ddot")
RESERVED_PREFIXES = ("lambda_",)

#: Largest magnitude of an ``[model] operating_point`` value, in the
#: coordinate's unit: far beyond any actuator's travel, and small enough that
#: the powers an energy may take of it stay finite in double precision.
MAX_OPERATING_VALUE = 1e6

TOP_KEYS = {
    "topology", "parameters", "coordinates", "energy", "constraints",
    "inputs", "outputs", "model", "definitions", "references", "observer", "control",
    "forces",
}
REFERENCE_KINDS = ("equation", "entry", "denominator", "transfer")


@dataclass(frozen=True)
class Parameter:
    """A parameter: ``value`` in SI, in ``unit_text``; ``given_value`` and
    ``given_unit`` as the file wrote them when that was not SI (``22000 g``)."""

    name: str
    symbol: sp.Symbol
    value: float
    unit: Any
    unit_text: str
    description: str
    fixed: bool
    given_value: float | None = None
    given_unit: str = ""
    #: a value in ``given_unit`` times ``factor`` is the SI value (exact)
    factor: Fraction = Fraction(1)

    def in_given_unit(self, value: float) -> float:
        """An SI value of this parameter in the unit the file writes it in."""
        if self.factor == 1:
            return value
        return _units.Unit(self.given_unit, self.unit, self.factor, self.unit_text).from_si(value)


@dataclass(frozen=True)
class Coordinate:
    """A generalised coordinate: its states are in the SI ``unit_text``
    (``m``, ``rad``) whatever unit the file declares (``given_unit``: ``mm``)."""

    name: str
    symbol: sp.Symbol
    velocity: sp.Symbol
    acceleration: sp.Symbol
    unit: Any
    unit_text: str
    description: str
    given_unit: str = ""
    factor: Fraction = Fraction(1)


@dataclass(frozen=True)
class Input:
    """An input (generalised force), in the SI ``unit_text`` (``given_unit``:
    as declared, when that was not SI)."""

    name: str
    symbol: sp.Symbol
    unit: Any
    unit_text: str
    acts_on: sp.Expr
    estimated: bool
    description: str
    given_unit: str = ""
    factor: Fraction = Fraction(1)


@dataclass(frozen=True)
class Output:
    """A sensor on an expression (the file's ``[outputs]``): ``expression`` of
    the coordinates, their velocities and the parameters, in the SI
    ``unit_text`` (``given_unit``: as declared, when that was not SI).

    ``measured`` may name it like a coordinate; its sensor's resolution comes
    from ``[observer.sensors]`` like a coordinate's. ``text`` is the
    expression as written in the file.
    """

    name: str
    expression: sp.Expr
    unit: Any
    unit_text: str
    description: str
    text: str
    given_unit: str = ""
    factor: Fraction = Fraction(1)


@dataclass(frozen=True)
class Force:
    """A non-conservative generalised force (the file's ``[forces]``):
    ``expression`` of the coordinates, their velocities and the parameters,
    acting on the coordinate ``acts_on`` (virtual work ``expression * d acts_on``).

    ``unit`` is the coordinate's generalised-force dimension (``N`` on a
    coordinate in ``m``, ``N*m`` on one in ``rad``); the value is in SI, as the
    parameters it is built from. ``text`` is the expression as written.
    """

    name: str
    acts_on: str
    expression: sp.Expr
    unit: Any
    unit_text: str
    description: str
    text: str


@dataclass(frozen=True)
class Conversion:
    """A quantity the file gives in a unit other than SI, and what it became.

    ``name`` is the file's key (``parameters.M_l``, ``coordinates.x_s``,
    ``observer.sensors.x_s.step``); a coordinate or an input has a unit but
    no value (``given_value`` and ``si_value`` None). ``factor`` is the SI
    value of one ``given_unit`` (squared for a noise intensity).
    """

    name: str
    given_unit: str
    si_unit: str
    factor: float | None   # None for a matrix: each entry has its own
    given_value: float | None = None
    si_value: float | None = None

    def as_dict(self) -> dict:
        return {"name": self.name, "given_value": self.given_value,
                "given_unit": self.given_unit, "si_value": self.si_value,
                "si_unit": self.si_unit, "factor": self.factor}


@dataclass(frozen=True)
class Reference:
    """A printed equation to check the derivation against.

    ``printed`` holds the parsed expression (``equation``: a pair
    ``(lhs, rhs)``; ``transfer``: a dict ``(output, input) -> expr``;
    otherwise an expression) and ``text`` the text as written in the file.
    """

    name: str
    kind: str
    text: Any
    printed: Any
    erratum: str | None
    options: Mapping[str, Any]


@dataclass(frozen=True)
class ObserverSpec:
    """Observer design settings (the file's ``[observer]`` section, with defaults).

    ``sensor_steps`` maps each measured coordinate or output to its quantisation step
    and ``sensor_limits`` to the largest magnitude its sensor can report (the
    ``limit`` key, by default what a 32-bit signed count holds:
    ``DEFAULT_LIMIT_COUNTS`` steps); the generated code rejects a sample
    beyond it as a measurement fault;
    ``random_walk`` maps each estimated input to the intensity of the random
    walk that models it (unit^2/s); ``input_noise`` maps known inputs to the
    intensity of white noise on them (unit^2*s). ``process`` (continuous,
    states x states) and ``measurement`` (discrete, outputs x outputs)
    replace the covariances built from those when given.
    """

    sample_time: float = 1e-3
    q_order: int = 2
    q_cutoff_hz: float = 25.0
    sensor_steps: Mapping[str, float] = field(default_factory=dict)
    sensor_limits: Mapping[str, float] = field(default_factory=dict)
    random_walk: Mapping[str, float] = field(default_factory=dict)
    input_noise: Mapping[str, float] = field(default_factory=dict)
    process: tuple | None = None
    measurement: tuple | None = None
    #: ``[observer.fixed]``: full scales of the integer-only observers (see
    #: :mod:`rfsea_gen.fixed`): known input -> largest |value|, and the largest
    #: |estimate| (None: the defaults derived from the model)
    fixed_inputs: Mapping[str, float] = field(default_factory=dict)
    fixed_estimate: float | None = None
    #: ``[observer] reduce_above_hz``: modes above it are residualised for the
    #: observers (:mod:`rfsea_gen.reduction`); None: those at or above a quarter
    #: of the sample rate
    reduce_above_hz: float | None = None


@dataclass(frozen=True)
class Topology:
    """A validated topology: symbols, parsed expressions, parameter values."""

    path: str
    name: str
    description: str
    assumptions: tuple[str, ...]
    parameters: tuple[Parameter, ...]
    coordinates: tuple[Coordinate, ...]
    inputs: tuple[Input, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    dissipation: sp.Expr
    constraints: tuple[tuple[str, sp.Expr], ...]
    independent: tuple[str, ...]
    measured: tuple[str, ...]
    references: tuple[Reference, ...]
    observer: ObserverSpec | None
    source_sha256: str
    raw: Mapping[str, Any] = field(repr=False)
    source_text: str = field(default="", repr=False)
    #: the ``[control]`` section, or None (the controller then scales its defaults)
    control: "ControlSpec | None" = None
    #: every quantity the file gives in a unit other than SI, converted at load
    conversions: tuple[Conversion, ...] = ()
    #: the ``[outputs]`` table: sensors on expressions, which ``measured`` may name
    outputs: tuple[Output, ...] = ()
    #: the ``[forces]`` table: non-conservative generalised forces on coordinates
    forces: tuple[Force, ...] = ()
    #: ``[model] operating_point``: (independent coordinate, exact SI value) pairs
    #: the model is linearised about (the others at zero); empty: the origin
    operating_point: tuple[tuple[str, sp.Expr], ...] = ()

    def coordinate(self, name: str) -> Coordinate:
        return next(c for c in self.coordinates if c.name == name)

    def output(self, name: str) -> Output:
        return next(o for o in self.outputs if o.name == name)

    def unit_text(self, name: str) -> str:
        """The SI unit of a coordinate, output, input or parameter (as written when
        the file gives it in SI; ``m`` for a coordinate declared in ``mm``)."""
        return next(x.unit_text for x in (*self.coordinates, *self.outputs, *self.inputs,
                                          *self.parameters)
                    if x.name == name)

    @property
    def dependent(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.coordinates if c.name not in self.independent)

    @property
    def values(self) -> dict[sp.Symbol, float]:
        """Parameter symbol -> value, for substitution."""
        return {p.symbol: p.value for p in self.parameters}

    @property
    def units(self) -> dict[sp.Symbol, Any]:
        """Every declared symbol (and derivative) -> its dimension."""
        dims = {p.symbol: p.unit for p in self.parameters}
        dims.update({u.symbol: u.unit for u in self.inputs})
        per_second = _units.parse_unit("1/s")
        for c in self.coordinates:
            dims[c.symbol] = c.unit
            dims[c.velocity] = c.unit * per_second
            dims[c.acceleration] = c.unit * per_second**2
        dims[LAPLACE] = per_second
        return dims

    def with_values(self, overrides: Mapping[str, float]) -> "Topology":
        """A copy with some parameter values replaced, validated as in a file.

        The copy's source text is the file's with those values written in
        (:func:`rfsea_gen.topology_edit.replace_values`), so its text, its
        sha256 and its values always agree: what is generated from it, or
        written back by ``identify --write``, is the model that was used.
        """
        from .topology_edit import replace_values  # it edits what this module reads

        for name in overrides:
            if name not in {p.name for p in self.parameters}:
                raise TopologyError(self.path, f"parameters.{name}", "no such parameter")
        overrides = self.in_file_units(overrides)
        if not self.source_text:  # built from tables, not from a file's text
            raw = _copy_tables(self.raw)
            for name, value in overrides.items():
                raw["parameters"][name]["value"] = value
            return _build(self.path, raw, self.source_sha256)
        return loads(replace_values(self.source_text, overrides, self.path, digits=None),
                     self.path)


    def in_file_units(self, values: Mapping[str, float]) -> dict[str, float]:
        """SI parameter values (``--param``, identified values) in the units the
        file writes them in, to be written into its text."""
        given = {p.name: p for p in self.parameters}
        return {name: given[name].in_given_unit(value) if name in given else value
                for name, value in values.items()}


def _copy_tables(table):
    if isinstance(table, dict):
        return {k: _copy_tables(v) for k, v in table.items()}
    if isinstance(table, list):
        return [_copy_tables(v) for v in table]
    return table


# --------------------------------------------------------------------------- entry points


def load(path: str | Path) -> Topology:
    """Read, parse and validate a topology file.

    Raises
    ------
    TopologyError
        With a one-line message naming the file, the key and the problem.
    """
    path = Path(path)
    # bounded: a FIFO, a device or a huge file is refused before it is read
    return loads(read_bytes_limited(path, MAX_FILE_BYTES, "file", TopologyError), path)


def loads(data: bytes | str, path: str | Path = "<string>") -> Topology:
    """Parse and validate topology text (``path`` is used in messages only)."""
    if isinstance(data, str):
        data = data.encode("utf-8")
    if len(data) > MAX_FILE_BYTES:
        raise TopologyError(path, "file", f"larger than {MAX_FILE_BYTES} bytes")
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise TopologyError(path, "file", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as err:
        raise TopologyError(path, "toml", f"syntax error: {err}") from None
    except RecursionError:   # tomllib recurses once per nested array or inline table
        raise TopologyError(path, "toml", f"arrays or tables nested more than "
                                          f"{MAX_NESTING} deep") from None
    _check_nesting(path, raw)
    return dataclasses.replace(_build(path, raw, hashlib.sha256(data).hexdigest()),
                               source_text=data.decode("utf-8"))


def _check_nesting(path, raw) -> None:
    """Refuse arrays and tables nested deeper than any topology needs (the
    readers below recurse through them)."""
    level = [raw]
    for _ in range(MAX_NESTING + 1):
        level = [v for item in level
                 for v in (item.values() if isinstance(item, dict) else item)
                 if isinstance(v, (dict, list))]
        if not level:
            return
    raise TopologyError(path, "toml", f"arrays or tables nested more than {MAX_NESTING} deep")


def time_derivative(expression: sp.Expr, coordinates, order: int = 1) -> sp.Expr:
    """Total time derivative of an expression in coordinates and velocities.

    Parameters and inputs are constant; accelerations are the highest
    derivative represented, so differentiating one is an error.
    """
    for _ in range(order):
        if any(expression.has(c.acceleration) for c in coordinates):
            raise ValueError("derivatives above the second are not supported")
        expression = sum(
            (sp.diff(expression, c.symbol) * c.velocity
             + sp.diff(expression, c.velocity) * c.acceleration
             for c in coordinates),
            sp.S.Zero,
        )
    return expression


# --------------------------------------------------------------------------- building


class _Reader:
    """Typed access to the raw TOML tables, raising located errors."""

    def __init__(self, path):
        self.path = path
        self.conversions: list[Conversion] = []

    def fail(self, key, message):
        raise TopologyError(self.path, key, message)

    def table(self, raw, key, required=True):
        value = _dig(raw, key)
        if value is None:
            if required:
                self.fail(key, "missing table")
            return {}
        if not isinstance(value, dict):
            self.fail(key, f"must be a table, not {_toml_type(value)}")
        if len(value) > MAX_NAMES:
            self.fail(key, f"has more than {MAX_NAMES} entries")
        return value

    def string(self, raw, key, required=True, default=""):
        value = _dig(raw, key)
        if value is None:
            if required:
                self.fail(key, "missing")
            return default
        if not isinstance(value, str):
            self.fail(key, f"must be a string, not {_toml_type(value)}")
        return value

    def text(self, raw, key):
        """Free text (descriptions): printed into generated comments, so kept tame."""
        value = self.string(raw, key, required=False)
        problem = text_problem(value)
        if problem:
            self.fail(key, problem)
        return value

    def boolean(self, raw, key, default=False):
        value = _dig(raw, key)
        if value is None:
            return default
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, not {_toml_type(value)}")
        return value

    def number(self, raw, key, required=True):
        value = _dig(raw, key)
        if value is None:
            if required:
                self.fail(key, "missing value")
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, not {_toml_type(value)}")
        if not math.isfinite(value):
            self.fail(key, f"must be finite (got {value})")
        return float(value)

    def names(self, raw, key, allowed, what):
        value = _dig(raw, key)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            self.fail(key, f"must be a list of {what} names")
        for v in value:
            if v not in allowed:
                self.fail(key, f"'{v}' is not a declared {what}")
        if len(set(value)) != len(value):
            self.fail(key, "lists a name twice")
        return tuple(value)

    def keys(self, raw, key, allowed):
        table = raw if key is None else _dig(raw, key)
        for k in table:
            if k not in allowed:
                where = k if key is None else f"{key}.{k}"
                self.fail(where, f"unknown key (expected one of: {', '.join(sorted(allowed))})")

    def identifier(self, key, name, taken):
        problem = identifier_problem(name)
        if problem:
            self.fail(key, problem)
        if name in taken:
            article = "an" if taken[name][0] in "aeiou" else "a"
            self.fail(key, f"name '{name}' is already declared as {article} {taken[name]}")
        # generated C macros upper-case the names (PREFIX_X_THETA_M)
        clash = next((t for t in taken if t.upper() == name.upper()), None)
        if clash:
            self.fail(key, f"name '{name}' differs from '{clash}' only in case")

    def expression(self, key, text, names, coordinates=None, required=True):
        if text is None and not required:
            return sp.S.Zero
        if not isinstance(text, str):
            self.fail(key, f"must be an expression string, not {_toml_type(text)}")

        def derivative(e, n):
            if coordinates is None:
                raise _expr.ExprError("diff(...) is not allowed here")
            try:
                return time_derivative(e, coordinates, n)
            except ValueError as err:
                raise _expr.ExprError(str(err)) from None

        try:
            parsed = _expr.parse(text, names, derivative=derivative)
        except _expr.ExprError as err:
            self.fail(key, str(err))
        if expanded_terms(parsed) > MAX_EXPANDED_TERMS:
            self.fail(key, f"expression would expand to more than {MAX_EXPANDED_TERMS} terms")
        return parsed

    def unit(self, key, text):
        """The dimension of a unit that needs no scale (``mm`` is refused)."""
        if not isinstance(text, str):
            self.fail(key, "missing unit string")
        try:
            return _units.parse_unit(text)
        except _units.UnitError as err:
            self.fail(key, str(err))

    def scaled_unit(self, key, text):
        """A :class:`~rfsea_gen.units.Unit`: dimension and factor to SI."""
        if not isinstance(text, str):
            self.fail(key, "missing unit string")
        try:
            return _units.parse_scaled_unit(text)
        except _units.UnitError as err:
            self.fail(key, str(err))

    def to_si(self, key, value, unit, power=1, label=None, per=""):
        """``value`` given in ``unit`` (to ``power``, times ``per``: ``"/s"``) in
        SI, recorded as a conversion under ``label`` (default ``key``) when it is
        not SI already."""
        if value is None or unit.is_si:
            return value
        si = unit.to_si(value, power)
        if not math.isfinite(si) or (si == 0) != (value == 0):
            self.fail(key, f"{value:g} {unit.text} is out of range in SI ({si:g} "
                           f"{unit.si_text})")
        self.conversions.append(Conversion(
            label or key, _power_unit(unit.text, power) + per,
            _power_unit(unit.si_text, power) + per, float(unit.factor ** power), value, si))
        return si

    def unit_conversion(self, key, unit):
        """Record that a coordinate's or input's states are in SI, not ``unit``."""
        if not unit.is_si:
            self.conversions.append(Conversion(key, unit.text, unit.si_text, float(unit.factor)))

    def dimension(self, key, expression, dims, expected=None, what=""):
        try:
            found = _units.dimension_of(expression, dims)
        except _units.UnitError as err:
            self.fail(key, f"inconsistent units: {err}")
        if expected is not None and found != expected:
            self.fail(key, f"{what} has dimension {_units.format_dim(found)}, "
                           f"expected {_units.format_dim(expected)}")
        return found


def _power_unit(text: str, power: int) -> str:
    """``text`` to ``power`` (``(N)^2`` for a noise intensity's variance)."""
    if power == 1:
        return text
    return f"({text})^{power}" if any(c in text for c in "*/^") else f"{text}^{power}"


MAX_TEXT_LENGTH = 400
_TEXT_FORBIDDEN = ("*/", "/*", '"' * 3, "\\", "{{", "}}", "{%", "%}")


def text_problem(text: str) -> str | None:
    """Why ``text`` cannot be a description, or None if it can."""
    if len(text) > MAX_TEXT_LENGTH:
        return f"text longer than {MAX_TEXT_LENGTH} characters"
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        return "text must be one line without control characters"
    bad = next((t for t in _TEXT_FORBIDDEN if t in text), None)
    if bad:
        return f"text must not contain {bad!r} (it is printed into generated comments)"
    # "??" starts a C trigraph ("??/" is a backslash); comments print each
    # non-ASCII character as "?", so those count as question marks here
    if "??" in "".join("?" if ord(c) > 127 else c for c in text):
        return ("text must not contain '??' (a C trigraph in generated comments; "
                "a non-ASCII character is printed there as '?')")
    return None


def identifier_problem(name: str) -> str | None:
    """Why ``name`` cannot be a declared name, or None if it can."""
    if not isinstance(name, str) or not NAME_RE.match(name):
        return (f"name {name!r} is not an identifier (a letter, then letters, "
                "digits or underscores)")
    if len(name) > MAX_NAME_LENGTH:
        return f"name '{name}' is longer than {MAX_NAME_LENGTH} characters"
    if "__" in name:
        return f"name '{name}' contains '__' (C++ reserves such names)"
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return f"name '{name}' is reserved: a keyword of Python"
    why = reserved_reason(name)
    if why:
        return f"name '{name}' is reserved: {why}"
    # the generated code derives theta_m_dot and <NAME>_X_THETA_M_DOT from theta_m
    suffix = next((s for s in RESERVED_SUFFIXES if name.lower().endswith(s)), None)
    if suffix:
        return (f"name '{name}' ends in '{suffix}' (in any case): rfsea-gen derives such "
                "names from the coordinates")
    if name.startswith(RESERVED_PREFIXES) or name.endswith("_"):
        return f"name '{name}' is reserved by rfsea-gen (generated code uses it)"
    return None


def _generated_collisions(r, topology, parameters, coordinates, inputs, outputs=()):
    """Refuse a declared name whose generated identifiers collide, ignoring case,
    with another's: the topology's prefixed names (``<name>_real``, ``<NAME>_TS``),
    the derived ``theta_m_dot`` and the macros upper-cased from the names
    (``<NAME>_X_THETA_M_DOT``). Case is ignored because the macros upper-case
    the names, and so that no two generated names differ only in case."""
    # parameters become numbers; coordinates and inputs are states and samples,
    # named in macros (the families are a superset: all of them, not just the states)
    declared = ([("parameter", p.name, (p.name,), False) for p in parameters]
                + [("coordinate", c.name, (c.name, c.name + "_dot", c.name + "_ddot"), True)
                   for c in coordinates]
                + [("input", u.name, (u.name,), True) for u in inputs]
                + [("output", o.name, (o.name,), True) for o in outputs])
    claimed = {ident.upper(): (ident, f"the topology's name '{topology}'")
               for ident in prefixed_names(topology)}
    # first what the generator derives, then the names as declared: a clash is
    # reported at the declared name that takes a generated identifier
    for kind, name, forms, macros in declared:
        derived = [*forms[1:], *(f"{topology.upper()}_{family}{form.upper()}"
                                 for family in PREFIXED_FAMILIES if macros for form in forms)]
        for ident in derived:
            _claim(r, claimed, ident, f"{kind} '{name}'", f"{kind}s.{name}", name)
    for kind, name, _, _ in declared:
        _claim(r, claimed, name, f"{kind} '{name}'", f"{kind}s.{name}", name)


def _claim(r, claimed, ident, origin, key, name):
    """Record that ``origin`` generates ``ident``; fail at ``key`` if another did."""
    other = claimed.setdefault(ident.upper(), (ident, origin))
    if other[1] == origin:
        return
    what = f"name '{name}'" if ident == name else f"name '{name}' generates '{ident}', which"
    case = "" if other[0] == ident else " (generated names are compared ignoring case)"
    r.fail(key, f"{what} collides with '{other[0]}', generated from {other[1]}{case}")


def expanded_terms(e: sp.Expr) -> int:
    """An upper bound on the number of terms ``sympy.expand(e)`` can produce."""
    if e.is_Add:
        return sum(expanded_terms(a) for a in e.args)
    if e.is_Mul:
        out = 1
        for a in e.args:
            out = min(out * expanded_terms(a), 10**9)
        return out
    if e.is_Pow and e.exp.is_Integer and e.exp > 0:
        return min(expanded_terms(e.base) ** int(e.exp), 10**9)
    return 1


def _dig(raw, key):
    value = raw
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _toml_type(value):
    return {bool: "a boolean", int: "an integer", float: "a float", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)


def _build(path, raw, sha256) -> Topology:
    r = _Reader(path)
    r.keys(raw, None, TOP_KEYS)
    r.table(raw, "topology")
    r.keys(raw, "topology", {"name", "description", "assumptions"})
    name = r.string(raw, "topology.name")
    r.identifier("topology.name", name, {})
    assumptions = _dig(raw, "topology.assumptions") or []
    if not isinstance(assumptions, list) or not all(isinstance(a, str) for a in assumptions):
        r.fail("topology.assumptions", "must be a list of strings")
    for i, a in enumerate(assumptions):
        if text_problem(a):
            r.fail(f"topology.assumptions[{i}]", text_problem(a))

    taken: dict[str, str] = {}
    names: dict[str, sp.Expr] = {}
    parameters = _parameters(r, raw, taken, names)
    coordinates = _coordinates(r, raw, taken, names)
    dims = {p.symbol: p.unit for p in parameters}
    per_second = _units.parse_unit("1/s")
    for c in coordinates:
        dims.update({c.symbol: c.unit, c.velocity: c.unit * per_second,
                     c.acceleration: c.unit * per_second**2})
    inputs = _inputs(r, raw, taken, names, coordinates, dims)
    outputs = _outputs(r, raw, taken, names, coordinates, inputs, dims)
    forces = _forces(r, raw, taken, names, coordinates, inputs, dims)
    _generated_collisions(r, name, parameters, coordinates, inputs, outputs)
    kinetic, potential, dissipation = _energies(r, raw, names, coordinates, dims)
    constraints = _constraints(r, raw, names, coordinates, dims)
    independent, measured = _model_section(r, raw, coordinates, constraints, outputs)
    operating_point = _operating_point(r, raw, coordinates, independent)

    dims.update({u.symbol: u.unit for u in inputs})
    # references may print an output by its name (its expression)
    references = _references(r, raw, {**names, **{o.name: o.expression for o in outputs}},
                             coordinates, parameters, inputs)
    observer = _observer(r, raw, coordinates, inputs, measured, outputs)
    control = _control(r, raw, inputs, dims)
    return Topology(
        path=str(path), name=name, description=r.text(raw, "topology.description"),
        assumptions=tuple(assumptions), parameters=parameters, coordinates=coordinates,
        inputs=inputs, kinetic=kinetic, potential=potential, dissipation=dissipation,
        constraints=constraints, independent=independent, measured=measured,
        references=references, observer=observer, source_sha256=sha256, raw=raw,
        control=control, conversions=tuple(r.conversions), outputs=outputs,
        forces=forces, operating_point=operating_point,
    )


def _parameters(r, raw, taken, names):
    table = r.table(raw, "parameters")
    if not table:
        r.fail("parameters", "declares no parameters")
    out = []
    for pname, spec in table.items():
        key = f"parameters.{pname}"
        r.identifier(key, pname, taken)
        if not isinstance(spec, dict):
            r.fail(key, "must be a table with value, unit and description")
        r.keys(raw, key, {"value", "unit", "description", "fixed", "positive"})
        value = r.number(raw, f"{key}.value")
        if r.boolean(raw, f"{key}.positive", True) and value <= 0:
            r.fail(f"{key}.value", f"must be positive (got {value:g}); set positive = false "
                                   "if a non-positive value is meant")
        unit_text = r.string(raw, f"{key}.unit")
        unit = r.scaled_unit(f"{key}.unit", unit_text)
        si_value = r.to_si(f"{key}.value", value, unit, label=key)
        positive = r.boolean(raw, f"{key}.positive", True)
        symbol = sp.Symbol(pname, positive=True) if positive else sp.Symbol(pname, real=True)
        given = {} if unit.is_si else {"given_value": value, "given_unit": unit_text,
                                       "factor": unit.factor}
        out.append(Parameter(pname, symbol, si_value, unit.dim, unit.si_text,
                             r.text(raw, f"{key}.description"),
                             r.boolean(raw, f"{key}.fixed"), **given))
        taken[pname], names[pname] = "parameter", symbol
    return tuple(out)


def _coordinates(r, raw, taken, names):
    table = r.table(raw, "coordinates")
    if not table:
        r.fail("coordinates", "declares no coordinates")
    out = []
    for cname, spec in table.items():
        key = f"coordinates.{cname}"
        r.identifier(key, cname, taken)
        if not isinstance(spec, dict):
            r.fail(key, "must be a table with unit and description")
        r.keys(raw, key, {"unit", "description"})
        unit = r.scaled_unit(f"{key}.unit", r.string(raw, f"{key}.unit"))
        r.unit_conversion(key, unit)
        out.append(Coordinate(cname, sp.Symbol(cname, real=True),
                              sp.Symbol(cname + "_dot", real=True),
                              sp.Symbol(cname + "_ddot", real=True),
                              unit.dim, unit.si_text, r.text(raw, f"{key}.description"),
                              **_given(unit)))
        taken[cname], names[cname] = "coordinate", out[-1].symbol
    return tuple(out)


def _inputs(r, raw, taken, names, coordinates, dims):
    table = r.table(raw, "inputs")
    if not table:
        r.fail("inputs", "declares no inputs")
    energy = _units.parse_unit("J")
    out = []
    for uname, spec in table.items():
        key = f"inputs.{uname}"
        r.identifier(key, uname, taken)
        if not isinstance(spec, dict):
            r.fail(key, "must be a table with unit, acts_on and description")
        r.keys(raw, key, {"unit", "acts_on", "estimated", "description"})
        scaled = r.scaled_unit(f"{key}.unit", r.string(raw, f"{key}.unit"))
        r.unit_conversion(key, scaled)
        unit = scaled.dim
        # acts_on may use parameters too (a lever arm), but not other inputs
        acts_on = r.expression(f"{key}.acts_on", _dig(raw, f"{key}.acts_on"),
                               _without_inputs(names, raw))
        if not any(acts_on.has(c.symbol) for c in coordinates):
            r.fail(f"{key}.acts_on", "must depend on at least one coordinate")
        symbol = sp.Symbol(uname, real=True)
        r.dimension(f"{key}.acts_on", symbol * acts_on, {**dims, symbol: unit}, energy,
                    f"the virtual work {uname}*({acts_on})")
        out.append(Input(uname, symbol, unit, scaled.si_text, acts_on,
                         r.boolean(raw, f"{key}.estimated"), r.text(raw, f"{key}.description"),
                         **_given(scaled)))
        taken[uname], names[uname] = "input", symbol
    return tuple(out)


def _outputs(r, raw, taken, names, coordinates, inputs, dims):
    """The ``[outputs]`` table: each a ``{ value, unit, description }`` whose value is
    an expression of the coordinates, their velocities and the parameters, in its unit."""
    table = r.table(raw, "outputs", required=False)
    out = []
    for oname, spec in table.items():
        key = f"outputs.{oname}"
        r.identifier(key, oname, taken)
        if not isinstance(spec, dict):
            r.fail(key, 'must be a table { value = "expression", unit = "...", '
                        'description = "..." }')
        r.keys(raw, key, {"value", "unit", "description"})
        text = _dig(raw, f"{key}.value")
        if text is None:
            r.fail(f"{key}.value", "missing: the output's expression of the coordinates")
        e = r.expression(f"{key}.value", text, names, coordinates)
        _check_output_symbols(r, f"{key}.value", e, coordinates, inputs)
        scaled = r.scaled_unit(f"{key}.unit", r.string(raw, f"{key}.unit"))
        found = r.dimension(f"{key}.value", e, dims)
        if found != scaled.dim:
            r.fail(f"{key}.unit", f"{scaled.text!r} has dimension "
                                  f"{_units.format_dim(scaled.dim)}, but {text} has "
                                  f"dimension {_units.format_dim(found)}")
        r.unit_conversion(key, scaled)
        out.append(Output(oname, e, scaled.dim, scaled.si_text,
                          r.text(raw, f"{key}.description"), text, **_given(scaled)))
        taken[oname] = "output"
    return tuple(out)


def _forces(r, raw, taken, names, coordinates, inputs, dims):
    """The ``[forces]`` table: each a ``{ acts_on, unit, value, description }``, a
    generalised force on one coordinate, in that coordinate's force unit."""
    table = r.table(raw, "forces", required=False)
    joule = _units.parse_unit("J")
    by_name = {c.name: c for c in coordinates}
    out = []
    for fname, spec in table.items():
        key = f"forces.{fname}"
        r.identifier(key, fname, taken)
        if not isinstance(spec, dict):
            r.fail(key, 'must be a table { acts_on = "coordinate", unit = "...", '
                        'value = "expression", description = "..." }')
        r.keys(raw, key, {"acts_on", "unit", "value", "description"})
        target = r.string(raw, f"{key}.acts_on")
        if target not in by_name:
            r.fail(f"{key}.acts_on", f"{target!r} is not a coordinate (coordinates: "
                                     f"{', '.join(by_name)})")
        text = _dig(raw, f"{key}.value")
        if text is None:
            r.fail(f"{key}.value", "missing: the force's expression of the coordinates, "
                                   "their velocities and the parameters")
        e = r.expression(f"{key}.value", text, _without_inputs(names, raw), coordinates)
        _check_force_symbols(r, f"{key}.value", e, coordinates)
        expected = joule / by_name[target].unit
        scaled = r.scaled_unit(f"{key}.unit", r.string(raw, f"{key}.unit"))
        if scaled.dim != expected:
            r.fail(f"{key}.unit", f"{scaled.text!r} has dimension "
                                  f"{_units.format_dim(scaled.dim)}, but a generalised force "
                                  f"on {target} has dimension {_units.format_dim(expected)}")
        found = r.dimension(f"{key}.value", e, dims)
        if found != expected:
            r.fail(f"{key}.value", f"{text} has dimension {_units.format_dim(found)}, but a "
                                   f"generalised force on {target} has dimension "
                                   f"{_units.format_dim(expected)}")
        out.append(Force(fname, target, e, expected, scaled.si_text,
                         r.text(raw, f"{key}.description"), text))
        taken[fname] = "force"
    return tuple(out)


def _check_force_symbols(r, key, e, coordinates):
    """A force is a function of the coordinates, their velocities and the parameters."""
    if any(e.has(c.acceleration) for c in coordinates):
        c = next(c for c in coordinates if e.has(c.acceleration))
        r.fail(key, f"depends on diff({c.name}, 2): a force may use the coordinates and "
                    "their velocities, not accelerations")


def _check_output_symbols(r, key, e, coordinates, inputs):
    """An output is a function of the coordinates, their velocities and the parameters."""
    used = sorted(u.name for u in inputs if e.has(u.symbol))
    if used:
        r.fail(key, f"depends on the input {used[0]}: an output is an expression of the "
                    "coordinates, their velocities (diff) and the parameters")
    if any(e.has(c.acceleration) for c in coordinates):
        c = next(c for c in coordinates if e.has(c.acceleration))
        r.fail(key, f"depends on diff({c.name}, 2): an output may use the coordinates and "
                    "their velocities, not accelerations")
    if not any(e.has(c.symbol) or e.has(c.velocity) for c in coordinates):
        r.fail(key, "does not involve any coordinate or velocity")


def _given(unit):
    """The ``given_unit`` and ``factor`` fields of a coordinate or input."""
    return {} if unit.is_si else {"given_unit": unit.text, "factor": unit.factor}


def _energies(r, raw, names, coordinates, dims):
    r.table(raw, "energy")
    r.keys(raw, "energy", {"kinetic", "potential", "dissipation"})
    joule, watt = _units.parse_unit("J"), _units.parse_unit("W")
    out = []
    for key, expected, label, required in (("kinetic", joule, "kinetic energy", True),
                                           ("potential", joule, "potential energy", False),
                                           ("dissipation", watt, "Rayleigh dissipation", False)):
        full = f"energy.{key}"
        e = r.expression(full, _dig(raw, full), _without_inputs(names, raw), coordinates,
                         required=required)
        _check_derivative_order(r, full, e, coordinates, 0 if key == "potential" else 1, label)
        if e != 0:
            r.dimension(full, e, dims, expected, f"the {label}")
        out.append(e)
    return tuple(out)


def _check_derivative_order(r, key, e, coordinates, highest, label):
    """Energies are functions of q (and q' for T and D), never of higher derivatives."""
    for c in coordinates:
        if e.has(c.acceleration) or (highest == 0 and e.has(c.velocity)):
            what = "velocities" if highest == 0 else "accelerations"
            r.fail(key, f"the {label} cannot depend on {what} (it has "
                        f"diff({c.name}{', 2' if e.has(c.acceleration) else ''}))")


def _without_inputs(names, raw):
    inputs = set((raw.get("inputs") or {}).keys())
    return {k: v for k, v in names.items() if k not in inputs}


def _constraints(r, raw, names, coordinates, dims):
    table = r.table(raw, "constraints", required=False)
    allowed = _without_inputs(names, raw)
    out = []
    for cname, text in table.items():
        key = f"constraints.{cname}"
        problem = identifier_problem(cname)
        if problem:
            r.fail(key, problem)
        e = r.expression(key, text, allowed)
        if not any(e.has(c.symbol) for c in coordinates):
            r.fail(key, "does not involve any coordinate")
        r.dimension(key, e, dims)
        out.append((cname, e))
    return tuple(out)


def _model_section(r, raw, coordinates, constraints, outputs=()):
    r.table(raw, "model")
    r.keys(raw, "model", {"independent", "measured", "operating_point"})
    names = {c.name for c in coordinates}
    independent = r.names(raw, "model.independent", names, "coordinate")
    measured = r.names(raw, "model.measured", names | {o.name for o in outputs},
                       "coordinate or output" if outputs else "coordinate")
    if not independent:
        r.fail("model.independent", "names no coordinate")
    if not measured:
        r.fail("model.measured", "names no coordinate" + (" or output" if outputs else ""))
    if len(coordinates) - len(independent) != len(constraints):
        r.fail("model.independent",
               f"{len(coordinates)} coordinates with {len(constraints)} constraints leave "
               f"{len(coordinates) - len(constraints)} independent, but {len(independent)} are listed")
    # keep declaration order: the state follows the order coordinates are declared in
    order = [c.name for c in coordinates]
    if list(independent) != sorted(independent, key=order.index):
        r.fail("model.independent", "must list coordinates in their declaration order")
    return independent, measured


def _operating_point(r, raw, coordinates, independent):
    """``[model] operating_point``: a configuration of the independent coordinates,
    each in its coordinate's unit (converted to SI, exactly), velocities zero."""
    key = "model.operating_point"
    table = _dig(raw, key)
    if table is None:
        return ()
    if not isinstance(table, dict):
        r.fail(key, 'must be a table of coordinate values, e.g. { theta_l = 0.5 }')
    by_name = {c.name: c for c in coordinates}
    out = []
    for name in table:
        if name not in independent:
            what = "a dependent coordinate" if name in by_name else "not a coordinate"
            r.fail(f"{key}.{name}", f"is {what}: the operating point gives the independent "
                                    f"coordinates ({', '.join(independent)})")
        value = r.number(raw, f"{key}.{name}")
        if abs(value) > MAX_OPERATING_VALUE:   # x^4 of 1e300 would overflow every double
            r.fail(f"{key}.{name}", f"{value:g} is out of range (at most "
                                    f"{MAX_OPERATING_VALUE:g} in magnitude)")
        c = by_name[name]
        # exact: a decimal from the file stays a rational, and so its linearisation
        si = sp.Rational(repr(value)) * sp.Rational(c.factor.numerator, c.factor.denominator)
        if c.factor != 1:
            r.conversions.append(Conversion(f"{key}.{name}", c.given_unit, c.unit_text,
                                            float(c.factor), value, float(si)))
        out.append((name, si))
    order = list(independent)
    return tuple(sorted(out, key=lambda pair: order.index(pair[0])))


def _references(r, raw, names, coordinates, parameters, inputs):
    definitions = {}
    namespace = dict(names)
    namespace["s"] = LAPLACE
    table = r.table(raw, "definitions", required=False)
    for dname, text in table.items():
        key = f"definitions.{dname}"
        _local_name(r, key, dname, namespace)
        definitions[dname] = r.expression(key, text, namespace)
        namespace[dname] = definitions[dname]
    out = []
    refs = r.table(raw, "references", required=False)
    for rname, spec in refs.items():
        key = f"references.{rname}"
        problem = identifier_problem(rname)
        if problem:
            r.fail(key, problem)
        if not isinstance(spec, dict):
            r.fail(key, "must be a table")
        kind = r.string(raw, f"{key}.kind")
        if kind not in REFERENCE_KINDS:
            r.fail(f"{key}.kind", f"must be one of {', '.join(REFERENCE_KINDS)}")
        out.append(_reference(r, raw, key, rname, kind, namespace, coordinates))
        _check_reference_symbols(r, key, out[-1], coordinates, parameters, inputs)
        symbol = r.string(raw, f"{key}.symbol", required=False, default="")
        if symbol:
            _local_name(r, f"{key}.symbol", symbol, namespace)
            namespace[symbol] = out[-1].printed
    return tuple(out)


def _check_reference_symbols(r, key, ref, coordinates, parameters, inputs):
    """A reference holds only what its kind can be checked with: matrix entries and
    their denominators are functions of the parameters alone, transfer functions
    add the Laplace variable, equations the coordinates, their derivatives and
    the inputs (the Laplace variable belongs to transfer functions only)."""
    allowed = {p.symbol for p in parameters}
    what = "parameters"
    if ref.kind == "equation":
        allowed |= {u.symbol for u in inputs}
        allowed |= {x for c in coordinates for x in (c.symbol, c.velocity, c.acceleration)}
        what = "parameters, coordinates (and their derivatives) and inputs"
    elif ref.kind == "transfer" or ref.options.get("matrix") == "transfer":
        allowed.add(LAPLACE)
        what = "parameters and s"
    if ref.kind == "transfer":
        expressions = list(ref.printed.values())
    elif ref.kind == "equation":
        expressions = list(ref.printed)
    else:
        expressions = [ref.printed, ref.options.get("factor", sp.S.One)]
    found = set().union(*(sp.sympify(e).free_symbols for e in expressions))
    bad = sorted(str(x) for x in found - allowed)
    article = "an" if ref.kind[0] in "aeiou" else "a"
    if bad:
        r.fail(f"{key}.printed", f"uses {', '.join(bad)}: {article} {ref.kind} reference may "
                                 f"hold only {what}")


def _local_name(r, key, name, namespace):
    """Definitions and reference symbols never reach generated code, so any
    identifier not yet used in the reference namespace will do."""
    if not NAME_RE.match(name) or len(name) > MAX_NAME_LENGTH or name in ("s", "diff") \
            or name in _expr.FUNCTIONS:
        r.fail(key, f"name {name!r} is not a usable identifier here")
    if name in namespace:
        r.fail(key, f"name '{name}' is already declared")


def _reference(r, raw, key, rname, kind, namespace, coordinates):
    common = {"kind", "printed", "erratum", "symbol"}
    extra = {"equation": set(), "entry": {"matrix", "row", "col", "factor"},
             "denominator": {"matrix", "rows"}, "transfer": set()}[kind]
    r.keys(raw, key, common | extra)
    erratum = r.string(raw, f"{key}.erratum", required=False, default=None)
    if erratum is not None and text_problem(erratum):  # free text, like a description
        r.fail(f"{key}.erratum", text_problem(erratum))
    options = {k: _dig(raw, f"{key}.{k}") for k in extra if _dig(raw, f"{key}.{k}") is not None}
    text = _dig(raw, f"{key}.printed")
    if kind == "transfer":
        if not isinstance(text, dict) or not text:
            r.fail(f"{key}.printed", "must be a table of \"output/input\" = expression")
        printed = {}
        for pair, etext in text.items():
            parts = pair.split("/")
            if len(parts) != 2:
                r.fail(f"{key}.printed.{pair}", "key must be \"output/input\"")
            printed[tuple(parts)] = r.expression(f"{key}.printed.{pair}", etext, namespace)
        return Reference(rname, kind, dict(text), printed, erratum, options)
    if kind == "equation":
        if not isinstance(text, str) or text.count("=") != 1:
            r.fail(f"{key}.printed", "must be one equation 'lhs = rhs'")
        lhs, rhs = text.split("=")
        # a pair, not sympy.Eq: Eq(0, 0) would collapse to True
        printed = (r.expression(f"{key}.printed", lhs, namespace, coordinates),
                   r.expression(f"{key}.printed", rhs, namespace, coordinates))
        return Reference(rname, kind, text, printed, erratum, options)
    printed = r.expression(f"{key}.printed", text, namespace, coordinates)
    if kind == "entry":
        for k in ("matrix", "row", "col"):
            if k not in options:
                r.fail(f"{key}.{k}", "missing")
        if options["matrix"] not in ("A", "B", "C", "D"):
            r.fail(f"{key}.matrix", "must be A, B, C or D")
        for k in ("row", "col"):
            if isinstance(options[k], bool) or not isinstance(options[k], int) or options[k] < 1:
                r.fail(f"{key}.{k}", "must be a positive integer (1-based, as printed)")
        options["factor"] = r.expression(f"{key}.factor", options.get("factor", "1"), namespace)
    if kind == "denominator":
        if options.get("matrix") not in ("A", "B", "transfer"):
            r.fail(f"{key}.matrix", "must be A, B or transfer")
        rows = options.get("rows", [])
        if not isinstance(rows, list) or not all(isinstance(i, int) and i >= 1 for i in rows):
            r.fail(f"{key}.rows", "must be a list of positive row numbers (1-based)")
    return Reference(rname, kind, text, printed, erratum, options)


def _observer(r, raw, coordinates, inputs, measured, outputs=()):
    """The ``[observer]`` section: sample time, Q filter, sensors, noise model."""
    base = "observer"
    if not r.table(raw, base, required=False):
        return None  # the derivation needs none; observer design says so if asked
    r.keys(raw, base, {"sample_time", "q_filter", "sensors", "noise", "fixed",
                       "reduce_above_hz"})
    sample_time = r.number(raw, f"{base}.sample_time", required=False)
    sample_time = 1e-3 if sample_time is None else sample_time
    if sample_time <= 0:
        r.fail(f"{base}.sample_time", f"must be positive (got {sample_time:g} s)")
    if not 1e-7 <= sample_time <= 10.0:
        r.fail(f"{base}.sample_time", f"{sample_time:g} s is outside 1e-7 s to 10 s")
    if r.table(raw, f"{base}.q_filter", required=False):
        r.keys(raw, f"{base}.q_filter", {"order", "cutoff_hz"})
    order = _dig(raw, f"{base}.q_filter.order")
    order = 2 if order is None else order
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 8:
        r.fail(f"{base}.q_filter.order", "must be an integer from 1 to 8")
    cutoff = r.number(raw, f"{base}.q_filter.cutoff_hz", required=False)
    cutoff = 25.0 if cutoff is None else cutoff
    if cutoff <= 0:
        r.fail(f"{base}.q_filter.cutoff_hz", f"must be positive (got {cutoff:g})")
    if cutoff < 1e-3:
        r.fail(f"{base}.q_filter.cutoff_hz", f"{cutoff:g} Hz is below 1 mHz")
    if cutoff >= 0.5 / sample_time:
        r.fail(f"{base}.q_filter.cutoff_hz", f"{cutoff:g} Hz is not below the Nyquist "
                                             f"frequency {0.5 / sample_time:g} Hz")
    reduce_above = r.number(raw, f"{base}.reduce_above_hz", required=False)
    if reduce_above is not None and not reduce_above >= 1e-3:
        r.fail(f"{base}.reduce_above_hz", f"must be a frequency in Hz of at least 1 mHz "
                                          f"(got {reduce_above:g})")
    steps, limits = _sensors(r, raw, f"{base}.sensors", (*coordinates, *outputs), measured)
    units = {x.name: _unit_of(x) for x in (*coordinates, *outputs, *inputs)}
    if r.table(raw, f"{base}.noise", required=False):
        r.keys(raw, f"{base}.noise", {"random_walk", "input", "process", "measurement"})
    estimated = [u.name for u in inputs if u.estimated]
    known = [u.name for u in inputs if not u.estimated]
    walk = _intensities(r, raw, f"{base}.noise.random_walk", estimated, "estimated input",
                        units, "/s")
    for name in estimated:
        walk.setdefault(name, None)
    inputs_noise = _intensities(r, raw, f"{base}.noise.input", known, "known input", units,
                                "*s")
    independent = _dig(raw, "model.independent")
    # the states x = [q; q'; estimated inputs] and the outputs y (measured q or
    # [outputs]), in SI
    state_units = [units[q] for q in (*independent, *independent, *estimated)]
    process = _matrix_to_si(r, f"{base}.noise.process",
                            _matrix(r, raw, f"{base}.noise.process"), state_units)
    measurement = _matrix_to_si(r, f"{base}.noise.measurement",
                                _matrix(r, raw, f"{base}.noise.measurement"),
                                [units[y] for y in measured])
    missing = [n for n, v in walk.items() if v is None]
    if missing and process is None:
        r.fail(f"{base}.noise.random_walk", f"give the random-walk intensity of {missing[0]} "
                                           "(how fast it may change, unit^2/s) or an explicit "
                                           "process covariance")
    return ObserverSpec(sample_time=sample_time, q_order=order, q_cutoff_hz=cutoff,
                        sensor_steps=steps, sensor_limits=limits, random_walk={k: v for k, v in walk.items()
                                                         if v is not None},
                        input_noise=inputs_noise, process=process, measurement=measurement,
                        reduce_above_hz=reduce_above,
                        **_fixed(r, raw, f"{base}.fixed", known, estimated, units))


def _unit_of(x):
    """The :class:`~rfsea_gen.units.Unit` a coordinate or input is declared in."""
    return _units.Unit(x.given_unit or x.unit_text, x.unit, x.factor, x.unit_text)


def _matrix_to_si(r, key, matrix, units):
    """A covariance over quantities in ``units`` (given units) in SI: entry
    ``(i, j)`` times ``factor_i * factor_j``. Left as it is when its size is
    wrong (the observer design refuses it, naming the size it needs)."""
    if matrix is None or len(matrix) != len(units) or all(u.is_si for u in units):
        return matrix
    out = tuple(tuple(float(Fraction(v) * ui.factor * uj.factor) for v, uj in zip(row, units))
                for row, ui in zip(matrix, units))
    if not all(math.isfinite(v) for row in out for v in row):
        r.fail(key, "out of range once converted to SI units")
    r.conversions.append(Conversion(
        key, "given units (" + ", ".join(u.text for u in units) + ")",
        "SI (" + ", ".join(u.si_text for u in units) + ")", None))
    return out


def _fixed(r, raw, key, known, estimated, units):
    """``[observer.fixed]``: the integer observers' full scales, as ObserverSpec
    fields, in SI (given in the inputs' units)."""
    if not r.table(raw, key, required=False):
        return {}
    r.keys(raw, key, {"inputs", "estimate"})
    inputs = {}
    for name in r.table(raw, f"{key}.inputs", required=False):
        if name not in known:
            r.fail(f"{key}.inputs.{name}", "is not a known input")
        inputs[name] = r.to_si(f"{key}.inputs.{name}",
                               _full_scale(r, raw, f"{key}.inputs.{name}"), units[name])
    estimate = None
    if _dig(raw, f"{key}.estimate") is not None:
        # one full scale for every estimated input: in their one unit
        given = {units[name].text for name in estimated}
        if len(given) > 1:
            r.fail(f"{key}.estimate", "the estimated inputs are declared in different units "
                                      f"({', '.join(sorted(given))}): declare them in one")
        estimate = _full_scale(r, raw, f"{key}.estimate")
        if estimated:
            estimate = r.to_si(f"{key}.estimate", estimate, units[estimated[0]])
    return {"fixed_inputs": inputs, "fixed_estimate": estimate}


def _full_scale(r, raw, key):
    value = r.number(raw, key)
    if not 1e-12 <= value <= 1e12:
        r.fail(key, f"a full scale must be between 1e-12 and 1e12 (got {value:g})")
    return value


def _sensors(r, raw, key, signals, measured):
    """Quantisation step and limit of each measured coordinate's or output's sensor
    (``signals``: the coordinates and ``[outputs]`` entries): two dicts."""
    table = r.table(raw, key, required=False)
    names = {c.name for c in signals}
    what = "coordinate or output" if any(isinstance(s, Output) for s in signals) else "coordinate"
    steps, limits = {}, {}
    for name, spec in table.items():
        where = f"{key}.{name}"
        if name not in names:
            r.fail(where, f"is not a declared {what}")
        if name not in measured:
            r.fail(where, f"is not a measured {what}")
        if not isinstance(spec, dict):
            r.fail(where, "must be a table with step, or range with counts or bits")
        r.keys(raw, where, {"step", "range", "counts", "bits", "limit", "unit", "description"})
        unit = _sensor_unit(r, raw, where, next(c for c in signals if c.name == name))
        step = r.to_si(f"{where}.step", r.number(raw, f"{where}.step", required=False), unit)
        if step is None:
            span = r.to_si(f"{where}.range", r.number(raw, f"{where}.range"), unit)
            counts = _dig(raw, f"{where}.counts")
            bits = _dig(raw, f"{where}.bits")
            if (counts is None) == (bits is None):
                r.fail(where, "give step, or range with exactly one of counts and bits")
            value, label = (counts, "counts") if counts is not None else (bits, "bits")
            limit = 2**40 if label == "counts" else 40
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= limit:
                r.fail(f"{where}.{label}", f"must be a positive integer up to {limit}")
            step = span / (value if label == "counts" else 2**value)
        if not 1e-15 <= step <= 1e6:
            r.fail(where, f"the quantisation step must be between 1e-15 and 1e6 (got {step:g})")
        steps[name] = step
        limits[name] = _sensor_limit(r, raw, f"{where}.limit", step, unit)
    for name in measured:
        if name not in steps:
            r.fail(f"{key}.{name}", f"missing: every measured {what} needs its sensor's "
                                    "resolution (step, or range with counts or bits)")
    return steps, limits


#: The default sensor limit, in quantisation steps: what a 32-bit signed count holds.
DEFAULT_LIMIT_COUNTS = 2**31
#: The largest limit accepted: the generated float code must hold it (and its bounds).
_LARGEST_LIMIT = 1e30


def _sensor_unit(r, raw, key, coordinate):
    """The unit of a sensor table's numbers: its ``unit`` key, which must have its
    coordinate's (or output's) dimension, or the unit that one is declared in."""
    text = _dig(raw, f"{key}.unit")
    if text is None:
        return _unit_of(coordinate)
    unit = r.scaled_unit(f"{key}.unit", r.string(raw, f"{key}.unit"))
    if unit.dim != coordinate.unit:
        r.fail(f"{key}.unit", f"{text!r} has dimension {_units.format_dim(unit.dim)}, but "
                              f"{coordinate.name} is in {coordinate.unit_text}")
    return unit


def _sensor_limit(r, raw, key, step, unit):
    """The largest |value| a sensor reports, in SI: ``limit`` (given in the
    sensor's unit) or the default."""
    limit = r.to_si(key, r.number(raw, key, required=False), unit)
    if limit is None:
        return DEFAULT_LIMIT_COUNTS * step
    if limit <= 0:
        r.fail(key, f"must be positive (got {limit:g})")
    if limit < step:
        r.fail(key, f"must be at least one quantisation step ({step:g}; got {limit:g})")
    if limit > _LARGEST_LIMIT:
        r.fail(key, f"must be at most {_LARGEST_LIMIT:g} (got {limit:g})")
    return limit


def _intensities(r, raw, key, allowed, what, units, per):
    """Noise intensities by input, in SI: given in the input's unit squared
    (per second or times a second: the second is SI either way)."""
    table = r.table(raw, key, required=False)
    out = {}
    for name in table:
        if name not in allowed:
            r.fail(f"{key}.{name}", f"is not {'an' if what[0] in 'aeiou' else 'a'} {what}")
        value = r.number(raw, f"{key}.{name}")
        if value < 0:
            r.fail(f"{key}.{name}", f"a noise intensity cannot be negative (got {value:g})")
        out[name] = value if value == 0 else r.to_si(f"{key}.{name}", value, units[name], 2,
                                                     per=per)
    return out


def _matrix(r, raw, key):
    value = _dig(raw, key)
    if value is None:
        return None
    if (not isinstance(value, list) or not value
            or not all(isinstance(row, list) and len(row) == len(value) for row in value)):
        r.fail(key, "must be a square array of arrays of numbers")
    for i, row in enumerate(value):
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                r.fail(f"{key}[{i}][{j}]", "must be a finite number")
    return tuple(tuple(float(v) for v in row) for row in value)


# --------------------------------------------------------------------------- [control]

#: The three targets of an impedance mode: (key in the file, what it is, the
#: power of s that turns the estimated input's unit per load unit into its unit).
IMPEDANCE_TARGETS = (("mass", "mass or inertia", 2), ("damping", "damping", 1),
                     ("stiffness", "stiffness", 0))
#: Largest magnitude of an impedance target (in SI units): beyond it the
#: closed-loop matrices lose all precision.
IMPEDANCE_TARGET_LIMIT = 1e9
#: The inner force loop's bandwidth, as a multiple of the free-load resonance.
DEFAULT_BANDWIDTH = 2.0


@dataclass(frozen=True)
class ImpedanceTarget:
    """One impedance mode of ``[control.impedance.<name>]``: the virtual mass (or
    inertia), damping and stiffness, in SI units of the estimated input per load
    coordinate (``units``: the unit strings as written in the file)."""

    name: str
    mass: float
    damping: float
    stiffness: float
    units: tuple[str, str, str] = ("", "", "")


@dataclass(frozen=True)
class SteppingSpec:
    """``[control.stage.stepping]``: a person stepping in place on the stage.

    ``body_mass`` (kg) at ``step_hz`` steps per second; the lateral (first
    axis) and anterior-posterior (second axis) forces are the fractions
    ``lateral`` and ``anterior_posterior`` of the body weight (``gravity``, m/s^2).
    """

    body_mass: float = 70.0
    step_hz: float = 1.8
    lateral: float = 0.06
    anterior_posterior: float = 0.15
    gravity: float = 9.81


@dataclass(frozen=True)
class StageSpec:
    """``[control.stage]``: the closed-loop application the file describes.

    ``axes`` names its independent instances of the topology (one or two).
    The second axis gets ``second_share`` of the first's force, a quarter
    period later, in the sinusoidal profiles, and that share of the speed in
    ``push``. ``push_speed`` (the load coordinate's unit per second) enables
    the ``push`` profile; ``stepping`` the ``stepping`` profile.
    """

    name: str
    description: str = ""
    axes: tuple[str, ...] = ("x",)
    second_share: float = 0.5
    push_speed: float | None = None
    stepping: SteppingSpec | None = None


@dataclass(frozen=True)
class ControlSpec:
    """The file's ``[control]`` section.

    ``impedances``: the impedance modes (empty: the controller scales default
    targets from the plant, see :mod:`rfsea_gen.control.defaults`);
    ``bandwidth``: the inner loop's bandwidth as a multiple of the free-load
    resonance; ``source``: who chose the impedances, printed in the generated
    header ("the paper's"); ``stage``: the closed-loop application, or None
    (one axis, no application profiles).
    """

    impedances: tuple[ImpedanceTarget, ...] = ()
    bandwidth: float = DEFAULT_BANDWIDTH
    source: str = ""
    stage: StageSpec | None = None


def _control(r, raw, inputs, dims):
    """The ``[control]`` section (None when the file has none)."""
    base = "control"
    if _dig(raw, base) is None:
        return None
    r.table(raw, base)
    r.keys(raw, base, {"bandwidth", "source", "impedance", "stage"})
    bandwidth = r.number(raw, f"{base}.bandwidth", required=False)
    bandwidth = DEFAULT_BANDWIDTH if bandwidth is None else bandwidth
    if not 0.5 <= bandwidth <= 20.0:
        r.fail(f"{base}.bandwidth", f"must be between 0.5 and 20 times the free-load "
                                    f"resonance (got {bandwidth:g})")
    estimated = next((u for u in inputs if u.estimated), None)
    impedances = ()
    if r.table(raw, f"{base}.impedance", required=False):
        if estimated is None:
            r.fail(f"{base}.impedance", "needs an estimated input (the force it shapes)")
        per_load = estimated.unit / r.dimension(f"inputs.{estimated.name}.acts_on",
                                                estimated.acts_on, dims)
        impedances = tuple(_impedance(r, raw, f"{base}.impedance.{name}", name, estimated,
                                      per_load)
                           for name in r.table(raw, f"{base}.impedance"))
    stage = None
    if r.table(raw, f"{base}.stage", required=False):
        stage = _stage(r, raw, f"{base}.stage", estimated)
    return ControlSpec(impedances=impedances, bandwidth=bandwidth,
                       source=r.text(raw, f"{base}.source"), stage=stage)


def _impedance(r, raw, key, name, estimated, per_load):
    """One impedance mode: each target a ``{ value, unit }`` whose unit must be the
    estimated input's per load coordinate times s^k (kg for N on m, kg*m^2 for
    N*m on rad)."""
    problem = identifier_problem(name)
    if problem or name != name.lower():
        r.fail(key, problem or f"mode name {name!r} must be lower case")
    if not isinstance(_dig(raw, key), dict):
        r.fail(key, "must be a table with mass, damping and stiffness")
    r.keys(raw, key, {t for t, _, _ in IMPEDANCE_TARGETS})
    values, units = [], []
    second = _units.parse_unit("s")
    for target, what, power in IMPEDANCE_TARGETS:
        where = f"{key}.{target}"
        spec = _dig(raw, where)
        if not isinstance(spec, dict):
            r.fail(where, f"missing: the {what} as {{ value = ..., unit = \"...\" }}")
        r.keys(raw, where, {"value", "unit"})
        unit_text = r.string(raw, f"{where}.unit")
        expected = per_load * second**power
        unit = r.scaled_unit(f"{where}.unit", unit_text)   # g*cm^2 is read, as SI
        if unit.dim != expected:
            r.fail(f"{where}.unit", f"{unit_text!r} is not a {what} for {estimated.name} in "
                                    f"{estimated.unit_text}: expected the dimension of "
                                    f"{_units.format_dim(expected)}")
        value = r.to_si(f"{where}.value", r.number(raw, f"{where}.value"), unit)
        unit_text = unit.si_text
        if abs(value) > IMPEDANCE_TARGET_LIMIT:
            r.fail(f"{where}.value", f"{value:g} is out of range (at most "
                                     f"{IMPEDANCE_TARGET_LIMIT:g} in magnitude)")
        values.append(value)
        units.append(unit_text)
    return ImpedanceTarget(name, *values, units=tuple(units))


_FORCE = _units.parse_unit("N")


def _stage(r, raw, key, estimated):
    """``[control.stage]``: the closed-loop application (axes, profiles' settings)."""
    r.keys(raw, key, {"name", "description", "axes", "second_share", "push_speed", "stepping"})
    name = r.string(raw, f"{key}.name")
    if identifier_problem(name):
        r.fail(f"{key}.name", identifier_problem(name))
    axes = _dig(raw, f"{key}.axes")
    axes = ["x"] if axes is None else axes
    if (not isinstance(axes, list) or not 1 <= len(axes) <= 2
            or not all(isinstance(a, str) and NAME_RE.match(a) for a in axes)
            or len(set(axes)) != len(axes)):
        r.fail(f"{key}.axes", "must list one or two distinct axis names")
    share = r.number(raw, f"{key}.second_share", required=False)
    share = 0.5 if share is None else share
    if not 0.0 <= share <= 10.0:
        r.fail(f"{key}.second_share", f"must be between 0 and 10 (got {share:g})")
    speed = r.number(raw, f"{key}.push_speed", required=False)
    if speed is not None and not 0 < speed <= 1e6:
        r.fail(f"{key}.push_speed", f"must be positive, at most 1e6 (got {speed:g})")
    stepping = None
    if _dig(raw, f"{key}.stepping") is not None:
        stepping = _stepping(r, raw, f"{key}.stepping", estimated)
    return StageSpec(name=name, description=r.text(raw, f"{key}.description"),
                     axes=tuple(axes), second_share=share, push_speed=speed,
                     stepping=stepping)


def _stepping(r, raw, key, estimated):
    """``[control.stage.stepping]``: a person's ground-reaction forces, which are
    forces: the estimated input must be one."""
    r.table(raw, key)
    r.keys(raw, key, {f.name for f in dataclasses.fields(SteppingSpec)})
    if estimated is None or estimated.unit != _FORCE:
        unit = "none" if estimated is None else f"{estimated.name} in {estimated.unit_text}"
        r.fail(key, f"a person's stepping forces need an estimated input that is a force "
                    f"(N); here: {unit}")
    values = {}
    for f in dataclasses.fields(SteppingSpec):
        value = r.number(raw, f"{key}.{f.name}", required=False)
        if value is not None:
            if not 0 < value <= 1e6:
                r.fail(f"{key}.{f.name}", f"must be positive, at most 1e6 (got {value:g})")
            values[f.name] = value
    return SteppingSpec(**values)
