"""Symbolic derivation: Lagrange equations with multipliers, elimination, state space.

The steps follow Park, Paine & Oh (2017), Section II-C:

1. ``L = T - V + sum_k lambda_k C_k`` and, for every coordinate ``q_i``,
   ``d/dt dL/dq_i' - dL/dq_i + dD/dq_i' = Q_i`` (the paper's (5)-(9));
2. the constraints are solved for the dependent coordinates and the
   equations are projected onto the independent ones, which removes the
   multipliers (the paper's (10)-(11));
3. the reduced equations give mass, damping, stiffness and input matrices,
   the augmented state space ``x = [q; q'; estimated inputs]`` (the
   paper's (16)-(23)) and the transfer matrix with its common denominator
   (the paper's (12)-(13)).

Symbolic work stays polynomial: the inverse of the mass matrix is formed
as adjugate over determinant only for small models (or diagonal ones);
larger models keep the symbolic second-order form and leave the state
space to numeric elimination in :mod:`rfsea_gen.model`.

"Small" is measured, not only counted in coordinates: a file of a few
kilobytes can hold a fully coupled model whose determinant expands to tens
of thousands of terms (and whose adjugate over it takes minutes to cancel).
Before any determinant is formed, the number of terms it can expand to is
bounded by the permanent of the matrix of entry term counts (every product
of a permutation expands to at most the product of its entries' term
counts); beyond :data:`SYMBOLIC_BUDGET` the derivation keeps the
second-order form, says so in ``Derivation.symbolic_note``, and everything
downstream (state space, observers, transfer matrix) is computed
numerically.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import expr as _expr
from . import units as _units
from .errors import TopologyError
from .topology import LAPLACE, Topology, time_derivative

__all__ = ["Derivation", "derive", "kinematic_substitution",
           "augmented_state_space", "expansion_bound", "zero_root_multiplicity",
           "SYMBOLIC_LIMIT", "SYMBOLIC_BUDGET"]

#: Largest number of independent coordinates for which the symbolic state
#: space and transfer matrix are formed with a dense adjugate.
SYMBOLIC_LIMIT = 4
#: Largest number of terms a symbolic determinant may expand to (the bound of
#: :func:`expansion_bound`). The shipped examples need under 30; a fully
#: coupled two-coordinate model with five-term entries 450, and derives in a
#: few seconds; with seven-term entries it needs 882 and takes four times as
#: long, and three coupled coordinates with two-term entries need 1296.
SYMBOLIC_BUDGET = 500


@dataclass(frozen=True)
class Derivation:
    """Everything derived symbolically from a topology.

    Attributes
    ----------
    equations : tuple of sympy.Expr
        Equations of motion with multipliers, one per coordinate, as
        residuals ``d/dt dL/dq' - dL/dq + dD/dq' - Q = 0``.
    dependent_solution : dict
        Dependent coordinate symbol -> expression in the independent ones.
    embedding : sympy.Matrix
        ``d q / d q_ind`` (all coordinates by independent ones).
    multipliers : dict
        Multiplier symbol -> expression in independent coordinates,
        velocities, accelerations and inputs.
    reduced : tuple of sympy.Expr
        Multiplier-free equations, one per independent coordinate.
    mass, damping, stiffness, forcing : sympy.Matrix
        ``mass q'' + damping q' + stiffness q = forcing u`` with ``u`` all
        inputs in declaration order (exact when ``linear``).
    A, B, C, D : sympy.Matrix or None
        Augmented state space, None when the model is too large to invert
        symbolically (see ``SYMBOLIC_LIMIT``). ``C`` and ``D`` are always
        formed: one row per measured coordinate or output, ``C`` over
        ``[q; q'; estimated inputs]``, ``D`` over the known inputs.
    states, state_units : tuple of str
        Names of the augmented states (``q``, ``q_dot``, estimated inputs)
        and their units as text (``m``, ``m/s``, ``N``).
    numerators, denominator : sympy.Matrix, sympy.Expr, or None
        Transfer matrix from all inputs to all coordinates:
        ``numerators / denominator``, a polynomial in ``s`` each.
    symbolic_note : str or None
        Why ``A``, ``B`` and the transfer matrix were not formed
        symbolically (None when they were, or when only the size limit
        stopped them).
    """

    topology: Topology
    lagrangian: sp.Expr
    multiplier_symbols: tuple
    equations: tuple
    dependent_solution: dict
    embedding: sp.Matrix
    multipliers: dict
    reduced: tuple
    mass: sp.Matrix
    damping: sp.Matrix
    stiffness: sp.Matrix
    forcing: sp.Matrix
    linear: bool
    states: tuple
    inputs: tuple
    estimated: tuple
    outputs: tuple
    A: sp.Matrix | None
    B: sp.Matrix | None
    C: sp.Matrix
    D: sp.Matrix
    numerators: sp.Matrix | None
    denominator: sp.Expr | None
    state_units: tuple = ()
    symbolic_note: str | None = None
    #: each ``[outputs]`` entry by name: its expression in the independent
    #: coordinates and velocities (dependent coordinates substituted)
    output_expressions: dict = field(default_factory=dict)
    #: each ``[outputs]`` entry by name: its row over ``[q; q']`` (independent),
    #: linearised about the linearisation point (a 1 x 2n matrix; a plant reads it)
    output_rows: dict = field(default_factory=dict)
    #: ``[model] operating_point``: independent coordinate name -> exact SI value
    #: (empty: the model is linearised about the origin)
    operating_point: dict = field(default_factory=dict)
    #: known input name -> the exact value (in the parameters) that holds the
    #: operating point; the state space is in deviations from the point and these
    holding: dict = field(default_factory=dict)

    @property
    def linearisation(self) -> str:
        """``linear``, or ``nonlinear, linearised about <point>`` (and what holds it)."""
        where = _point_text(self.topology)
        if self.operating_point:
            held = ", ".join(f"{name} = {float(v.xreplace(self.topology.values)):.6g} "
                             f"{self.topology.unit_text(name)}"
                             for name, v in self.holding.items())
            where += f" (held by {held})" if held else ""
        if self.linear:
            return "linear" + (f", about {where}" if self.operating_point else "")
        return f"nonlinear, linearised about {where}"

    @property
    def linearisation_note(self) -> str | None:
        """The note ``generate`` and ``ss`` print for a nonlinear model linearised
        about the origin by default (None otherwise)."""
        if self.linear or self.operating_point:
            return None
        return ("nonlinear model linearised about the origin; give [model] operating_point "
                "to choose the point")

    @property
    def coordinates(self) -> tuple:
        return tuple(c.name for c in self.topology.coordinates)

    @property
    def all_inputs(self) -> tuple:
        return tuple(u.name for u in self.topology.inputs)

    @property
    def independent_coordinates(self) -> tuple:
        """The independent :class:`~rfsea_gen.topology.Coordinate` objects, in order."""
        return tuple(self.topology.coordinate(n) for n in self.topology.independent)

    def acceleration_form(self) -> tuple[sp.Matrix, sp.Matrix]:
        """``(M, r)`` with the reduced equations ``M(q) q'' + r(q, q', u) = 0``.

        Exact for nonlinear models too: the reduced equations are linear in
        the accelerations.
        """
        qdd = [c.acceleration for c in self.independent_coordinates]
        E = sp.Matrix(self.reduced)
        return E.jacobian(qdd), E.xreplace({a: 0 for a in qdd})

    @functools.cached_property
    def accelerations(self) -> dict:
        """Independent acceleration symbol -> expression in coordinates, velocities
        and inputs (the model's trajectories).

        With massless coordinates (a zero row and column of the mass matrix)
        their equations are algebraic: they are solved for those coordinates,
        which map (with their velocities and accelerations) to expressions in
        the others, as the static condensation of :mod:`rfsea_gen.model` does.
        A damped massless coordinate is a first-order state: its equation is
        solved for its velocity (an expression in the coordinates, the other
        velocities and the inputs); its acceleration is mapped only when that
        expression has no input in it (it would need the input's rate).
        """
        mass, rest = self.acceleration_form()
        coordinates = self.independent_coordinates
        n = len(coordinates)
        massless = [i for i in range(n) if mass.row(i).is_zero_matrix
                    and mass.col(i).is_zero_matrix]
        if not massless:
            qdd = [c.acceleration for c in coordinates]
            return {a: sp.cancel(v) for a, v in zip(qdd, mass.LUsolve(-rest))}
        damped = damped_massless(self.damping, massless)
        condensed = [i for i in massless if i not in damped]
        inertial = [i for i in range(n) if i not in massless]
        # linear in the massless coordinates (the derivation has checked their
        # stiffness block is regular): q_0 = -gain^-1 (algebraic at q_0 = 0)
        at = _solve_linear(rest, condensed, [coordinates[i].symbol for i in condensed])
        rest = rest.xreplace(at)
        # the damped ones' equations, linear in their velocities (damping block regular)
        rates = _solve_linear(rest, damped, [coordinates[i].velocity for i in damped])
        rest = rest.xreplace(rates)
        solved = mass.extract(inertial, inertial).LUsolve(-rest.extract(inertial, [0]))
        out = {coordinates[i].acceleration: sp.cancel(v) for i, v in zip(inertial, solved)}
        out.update({k: sp.cancel(v) for k, v in rates.items()})
        inputs = {u.symbol for u in self.topology.inputs}
        rate = {coordinates[i].symbol: coordinates[i].velocity for i in inertial}
        rate.update({coordinates[i].symbol: rates[coordinates[i].velocity] for i in damped})
        rate.update({coordinates[i].velocity: out[coordinates[i].acceleration]
                     for i in inertial})

        def derivative(value):
            """d/dt on the model's trajectories; None when it needs an input's rate."""
            if value.free_symbols & inputs:
                return None
            return sp.cancel(sum((sp.diff(value, x) * dx for x, dx in rate.items()), sp.S.Zero))

        for i in damped:
            acceleration = derivative(rates[coordinates[i].velocity])
            if acceleration is not None:
                out[coordinates[i].acceleration] = acceleration
        for i in condensed:
            c = coordinates[i]
            out[c.symbol] = sp.cancel(at[c.symbol])
            velocity = derivative(at[c.symbol])
            if velocity is not None:
                out[c.velocity] = velocity
                acceleration = derivative(velocity)
                if acceleration is not None:
                    out[c.acceleration] = acceleration
        return out

    def measured_expression(self, name: str) -> sp.Expr:
        """A measured coordinate's or output's expression in the independent
        coordinates and velocities (what a nonlinear sensor model reads)."""
        return _signal(self.topology, self.dependent_solution, self.output_expressions, name)

    def transfer(self, output: str, input: str) -> sp.Expr:
        """One entry of the transfer matrix, numerator over the common denominator
        (``output`` a coordinate or an ``[outputs]`` entry, :meth:`numerator`)."""
        return self.numerator(output, input) / self.denominator

    def numerator(self, output: str, input: str) -> sp.Expr:
        """The numerator over the common denominator of ``input`` -> ``output``.

        ``output`` is a coordinate or an ``[outputs]`` entry; an entry's response
        is its row over ``[q; q']`` (linearised about the origin) applied to the
        independent coordinates' responses ``Q`` and ``s Q``.

        Raises
        ------
        ValueError
            When the model is too large for a symbolic transfer matrix, or
            ``output``/``input`` names no coordinate, ``[outputs]`` entry or input.
        """
        if self.numerators is None:
            raise ValueError("model too large for a symbolic transfer matrix")
        if input not in self.all_inputs or (output not in self.coordinates
                                            and output not in self.output_rows):
            raise ValueError(f"{output}/{input}: no such response in the model (coordinates "
                             f"{', '.join(self.coordinates)}; outputs "
                             f"{', '.join(self.output_rows) or '-'}; inputs "
                             f"{', '.join(self.all_inputs)})")
        j = self.all_inputs.index(input)
        if output in self.coordinates:
            return self.numerators[self.coordinates.index(output), j]
        rows = [self.coordinates.index(c.name) for c in self.independent_coordinates]
        n, row = len(rows), self.output_rows[output]
        return sp.collect(sp.expand(sum((row[c] + LAPLACE * row[n + c]) * self.numerators[i, j]
                                        for c, i in enumerate(rows))), LAPLACE)


def derive(topology: Topology) -> Derivation:
    """Derive equations of motion, state space and transfer matrix.

    Raises
    ------
    TopologyError
        When the constraints cannot be solved for the dependent
        coordinates, the mass matrix is singular (other than by massless
        coordinates that static condensation eliminates: then ``A``, ``B``
        are None and ``symbolic_note`` says so), the origin is not an
        equilibrium, or a derived expression has inconsistent units.
    """
    top = topology
    lambdas = tuple(sp.Symbol(f"lambda_{name}", real=True) for name, _ in top.constraints)
    lagrangian = top.kinetic - top.potential + sum(
        (lam * c for lam, (_, c) in zip(lambdas, top.constraints)), sp.S.Zero)
    equations = tuple(_lagrange_equation(top, lagrangian, c) for c in top.coordinates)

    solution = _solve_constraints(top)
    substitution = kinematic_substitution(top, solution)
    independent = [top.coordinate(n) for n in top.independent]
    embedding = sp.Matrix([[sp.diff(solution.get(c.symbol, c.symbol), q.symbol)
                            for q in independent] for c in top.coordinates])
    substituted = sp.Matrix([sp.expand(e.xreplace(substitution)) for e in equations])
    reduced = tuple(sp.expand(e) for e in embedding.T * substituted)
    if any(e.has(*lambdas) for e in reduced):
        raise TopologyError(top.path, "constraints", "the multipliers do not cancel: "
                            "the constraints are not holonomic in the coordinates given")
    multipliers = _solve_multipliers(top, substituted, lambdas)
    point = _configuration(top, solution)
    where = _point_text(top)
    _check_smooth(top, reduced, point, where)
    _check_units(top, lambdas, equations, reduced)

    q = [c.symbol for c in independent]
    qd = [c.velocity for c in independent]
    qdd = [c.acceleration for c in independent]
    u = [i.symbol for i in top.inputs]
    E = sp.Matrix(reduced)
    # the linearisation point: the operating point (the origin without one),
    # at rest, held by the known inputs; the estimated inputs are zero there
    at_rest = {s: point.get(s, sp.S.Zero) for s in q + qd + qdd + u}
    jac = {name: E.jacobian(v) for name, v in (("M", qdd), ("C", qd), ("K", q), ("F", u))}
    linear = all(not m.has(*at_rest) for m in jac.values())
    holding = _holding_inputs(top, E.xreplace(at_rest), -jac["F"].xreplace(at_rest))
    at_rest.update(holding)
    mass, damping, stiffness = (jac[k].xreplace(at_rest) for k in ("M", "C", "K"))
    forcing = -jac["F"].xreplace(at_rest)
    massless = _massless_coordinates(top, mass, damping, stiffness, forcing)
    _check_mass(top, mass, massless)
    budget_note = _symbolic_note(mass, damping, stiffness)
    note = " ".join(filter(None, (_massless_note(top, massless, damped_massless(
        damping, massless)), budget_note))) or None
    for j, i in enumerate(top.inputs):
        if all(f == 0 for f in forcing[:, j]):
            raise TopologyError(top.path, f"inputs.{i.name}.acts_on", f"input {i.name} enters "
                                "no equation of motion (it acts on nothing that moves)")

    known = [i for i in top.inputs if not i.estimated]
    estimated = [i for i in top.inputs if i.estimated]
    A, B = (None, None) if note else _state_space(mass, damping, stiffness, forcing,
                                                   top.inputs)
    output_expressions = {o.name: sp.expand(o.expression.xreplace(substitution))
                          for o in top.outputs}
    _check_outputs(top, output_expressions, q + qd, at_rest, linear, where)
    measured = [_signal(top, solution, output_expressions, name) for name in top.measured]
    C, D = _measurement_matrices(measured, q + qd + [i.symbol for i in estimated],
                                 [i.symbol for i in known], at_rest)
    output_rows = {name: _measurement_matrices([e], q + qd, [], at_rest)[0]
                   for name, e in output_expressions.items()}
    numerators, denominator = (None, None) if budget_note else _transfer_matrix(
        mass, damping, stiffness, forcing, embedding.xreplace(at_rest))
    states = (tuple(c.name for c in independent)
              + tuple(c.name + "_dot" for c in independent)
              + tuple(i.name for i in estimated))
    state_units = (tuple(c.unit_text for c in independent)
                   + tuple(f"{c.unit_text}/s" for c in independent)
                   + tuple(i.unit_text for i in estimated))
    derivation = Derivation(
        topology=top, lagrangian=lagrangian, multiplier_symbols=lambdas, equations=equations,
        dependent_solution=solution, embedding=embedding, multipliers=multipliers,
        reduced=reduced, mass=mass, damping=damping, stiffness=stiffness, forcing=forcing,
        linear=linear, states=states, inputs=tuple(i.name for i in known),
        estimated=tuple(i.name for i in estimated), outputs=tuple(top.measured),
        A=A, B=B, C=C, D=D, numerators=numerators, denominator=denominator,
        state_units=state_units, symbolic_note=note, output_expressions=output_expressions,
        output_rows=output_rows, operating_point=dict(top.operating_point),
        holding={str(k): v for k, v in holding.items()})
    _check_state_space_units(derivation)
    return derivation


def _configuration(top, solution) -> dict:
    """The linearisation point: every coordinate (dependent ones through the
    constraints) at the operating point, or zero, and every velocity and
    acceleration zero (symbol -> exact value)."""
    given = {top.coordinate(name).symbol: value for name, value in top.operating_point}
    independent = {top.coordinate(n).symbol: given.get(top.coordinate(n).symbol, sp.S.Zero)
                   for n in top.independent}
    point = {s: sp.S.Zero for c in top.coordinates for s in (c.velocity, c.acceleration)}
    for c in top.coordinates:
        point[c.symbol] = (independent[c.symbol] if c.symbol in independent
                           else sp.expand(solution[c.symbol].xreplace(independent)))
    return point


def _point_text(top) -> str:
    """The linearisation point in words: ``the origin`` or ``theta_l = 0.5 rad``."""
    if not top.operating_point:
        return "the origin"
    return "the operating point " + ", ".join(
        f"{name} = {float(value):g} {top.coordinate(name).unit_text}"
        for name, value in top.operating_point)


def _holding_inputs(top, offset, forcing) -> dict:
    """Known input symbol -> the exact value that holds the linearisation point.

    ``offset`` is the reduced equations' residual there with every input zero
    (the generalised forces the inputs must balance), ``forcing`` the input
    matrix there. At the origin the residual must vanish (no input holds it:
    the model is written about its equilibrium); at an operating point the
    known inputs' columns are solved for it by least squares, and what is left
    over refuses the point.
    """
    known = [j for j, i in enumerate(top.inputs) if not i.estimated]
    if not top.operating_point:
        if any(sp.simplify(e) != 0 for e in offset):
            raise TopologyError(top.path, "energy.potential", "the origin is not an "
                                f"equilibrium (the resting generalised forces are "
                                f"{list(offset)}); give [model] operating_point to linearise "
                                "about a configuration the inputs hold, or write the energies "
                                "about the equilibrium")
        return {}
    columns = forcing.extract(list(range(forcing.rows)), known)
    values = sp.zeros(len(known), 1)
    if known:
        normal = (columns.T * columns).applyfunc(sp.simplify)
        if sp.simplify(normal.det()) != 0:
            values = normal.LUsolve(columns.T * offset).applyfunc(sp.simplify)
    residual = (offset - columns * values).applyfunc(sp.simplify)
    _check_held(top, residual)
    return {top.inputs[j].symbol: v for j, v in zip(known, values)}


def _check_held(top, residual) -> None:
    """Refuse an operating point whose residual generalised force is not zero."""
    for name, r in zip(top.independent, residual):
        numeric = complex(sp.N(r.xreplace(top.values))).real if r != 0 else 0.0
        if r != 0 and abs(numeric) > 1e-12 * max(1.0, _force_scale(top, r)):
            unit = _units.format_dim(_units.parse_unit("J") / top.coordinate(name).unit)
            known = ", ".join(i.name for i in top.inputs if not i.estimated) or "none"
            raise TopologyError(top.path, "model.operating_point", f"the known inputs "
                                f"({known}) cannot hold {_point_text(top)}: a generalised "
                                f"force of {-numeric:.6g} {unit} on {name} is left over "
                                f"({sp.sstr(-r)})")


def _force_scale(top, expression) -> float:
    """A magnitude to compare a residual force with: its terms' largest."""
    terms = [abs(complex(sp.N(t.xreplace(top.values))).real)
             for t in sp.Add.make_args(sp.expand(expression))]
    return max(terms, default=0.0)


def _expression_sources(top):
    """``(key, expression)`` of every expression of the file the derivation
    differentiates."""
    yield "energy.kinetic", top.kinetic
    yield "energy.potential", top.potential
    yield "energy.dissipation", top.dissipation
    for u in top.inputs:
        yield f"inputs.{u.name}.acts_on", u.acts_on
    for o in top.outputs:
        yield f"outputs.{o.name}.value", o.expression
    for f in top.forces:
        yield f"forces.{f.name}.value", f.expression
    for name, c in top.constraints:
        yield f"constraints.{name}", c


def _check_smooth(top, reduced, point, where):
    """Refuse a model whose derivation would differentiate ``abs`` or ``sign``
    where it is not differentiable: at the linearisation ``point`` (``where``
    says which), or anywhere, when the equations of motion hold the derivative
    of ``sign`` (an impulse no numeric function can evaluate). sympy would give
    a zero or an unevaluated ``DiracDelta`` there, silently."""
    moving = {s for c in top.coordinates for s in (c.symbol, c.velocity, c.acceleration)}
    impulses = set().union(*(e.atoms(sp.DiracDelta) for e in reduced))
    for key, expression in _expression_sources(top):
        for atom in sorted(expression.atoms(*_expr.NON_SMOOTH), key=str):
            argument = atom.args[0]
            if not argument.free_symbols & moving:
                continue   # a constant: never differentiated
            name, smooth = _expr.NON_SMOOTH[atom.func]
            text = _as_written(top, argument)
            smooth = smooth.format(v=text if argument.is_Symbol else f"({text})")
            if isinstance(atom, sp.sign) and any(
                    sp.expand(d.args[0] - argument) == 0 or sp.expand(d.args[0] + argument) == 0
                    for d in impulses):
                raise TopologyError(top.path, key, f"{name}({text}) is differentiated by "
                                    "the equations of motion, and its derivative is an impulse "
                                    f"where {text} = 0; smooth it, e.g. {smooth}")
            value = argument.xreplace(point).xreplace(top.values)
            if sp.simplify(value) == 0:
                raise TopologyError(top.path, key, f"{name}({text}) is not differentiable "
                                    f"where {text} = 0, which holds at {where} the model is "
                                    f"linearised about; smooth it, e.g. {smooth}")


def _as_written(top, expression) -> str:
    """``expression`` as the expression language writes it (``diff(q)``, not ``q_dot``)."""
    names = {c.velocity: sp.Symbol(f"diff({c.name})") for c in top.coordinates}
    names.update({c.acceleration: sp.Symbol(f"diff({c.name}, 2)") for c in top.coordinates})
    return str(expression.xreplace(names)).replace("**", "^")


def _solve_linear(equations, rows, unknowns) -> dict:
    """``unknowns`` from ``equations[rows] = 0``, which are linear in them."""
    if not rows:
        return {}
    system = sp.Matrix([equations[i] for i in rows])
    gain = system.jacobian(unknowns)
    value = gain.LUsolve(-system.xreplace({x: 0 for x in unknowns}))
    return dict(zip(unknowns, value))


def _signal(top, solution, output_expressions, name):
    """A measured coordinate or output in the independent coordinates and velocities."""
    if name in output_expressions:
        return output_expressions[name]
    symbol = top.coordinate(name).symbol
    return solution.get(symbol, symbol)


def _measurement_matrices(expressions, states, known, at_rest):
    """``(C, D)``: the measured ``expressions`` linearised about the origin, ``C`` over
    ``states`` and ``D`` over the ``known`` inputs (general: an expression with an
    input in it is feedthrough, though a topology's outputs never have one)."""
    y = sp.Matrix(expressions)
    C = y.jacobian(states).xreplace(at_rest) if states else sp.zeros(len(expressions), 0)
    D = y.jacobian(known).xreplace(at_rest) if known else sp.zeros(len(expressions), 0)
    return C.applyfunc(sp.expand), D.applyfunc(sp.expand)


def _check_outputs(top, expressions, states, at_rest, linear, where="the origin"):
    """Each ``[outputs]`` entry, in the independent coordinates, must vanish at the
    origin (about an operating point the observers read deviations from its
    value there), have a nonzero linearisation at the linearisation point, and
    be linear if the model is."""
    for name, e in expressions.items():
        key = f"outputs.{name}.value"
        text = top.output(name).text
        rest = sp.simplify(e.xreplace(at_rest))
        if rest != 0 and not top.operating_point:
            raise TopologyError(top.path, key, f"{text} is {rest} at the origin, not 0: "
                                "write the output about the equilibrium (the observers "
                                "read y = C x)")
        gradient = sp.Matrix([e]).jacobian(states)
        if all(sp.simplify(g.xreplace(at_rest)) == 0 for g in gradient):
            raise TopologyError(top.path, key, f"{text} has a zero linearisation about "
                                f"{where}: its sensor tells the observers nothing")
        moving = sorted(str(x) for x in gradient.free_symbols & set(states))
        if linear and moving:
            raise TopologyError(top.path, key, f"{text} is nonlinear in {', '.join(moving)}, "
                                "but the model is linear (exact): the observers would read "
                                "only its linearisation about the origin; write that (a "
                                "nonlinear sensor is accepted in a nonlinear model, which is "
                                "linearised about the origin as a whole)")


def _lagrange_equation(top, lagrangian, coordinate):
    """``d/dt dL/dq' - dL/dq + dD/dq' - Q`` for one coordinate (``Q``: the inputs'
    and the ``[forces]``' generalised forces on it)."""
    momentum = sp.diff(lagrangian, coordinate.velocity)
    generalised_force = sum((u.symbol * sp.diff(u.acts_on, coordinate.symbol)
                             for u in top.inputs), sp.S.Zero)
    # a [forces] entry does its virtual work on its coordinate alone; the
    # embedding projects it onto the independent coordinates, as an input's
    generalised_force += sum((f.expression for f in top.forces
                              if f.acts_on == coordinate.name), sp.S.Zero)
    return sp.expand(time_derivative(momentum, top.coordinates)
                     - sp.diff(lagrangian, coordinate.symbol)
                     + sp.diff(top.dissipation, coordinate.velocity)
                     - generalised_force)


def _solve_constraints(top):
    """Dependent coordinate symbol -> expression in the independent ones."""
    dependent = [top.coordinate(n) for n in top.dependent]
    if not dependent:
        return {}
    cons = sp.Matrix([c for _, c in top.constraints])
    qd = [c.symbol for c in dependent]
    jac = cons.jacobian(qd)
    names = ", ".join(top.dependent)
    if jac.has(*qd):
        raise TopologyError(top.path, "constraints", f"cannot be solved for the dependent "
                            f"coordinates {names}: they enter nonlinearly")
    det = sp.factor(jac.det())
    numeric = det.xreplace(top.values).xreplace({c.symbol: 0 for c in top.coordinates})
    if det == 0 or (numeric.is_number and abs(float(numeric)) < 1e-300):
        raise TopologyError(top.path, "constraints", f"cannot be solved for the dependent "
                            f"coordinates {names}: the constraint Jacobian is singular")
    rest = cons - jac * sp.Matrix(qd)
    values = jac.LUsolve(-rest)
    return {s: sp.cancel(v) for s, v in zip(qd, values)}


def kinematic_substitution(top: Topology, solution: dict) -> dict:
    """Dependent coordinates, velocities and accelerations in independent terms."""
    out = {}
    for c in top.coordinates:
        if c.symbol in solution:
            g = solution[c.symbol]
            out[c.symbol] = g
            out[c.velocity] = time_derivative(g, top.coordinates)
            out[c.acceleration] = time_derivative(g, top.coordinates, 2)
    return out


def _solve_multipliers(top, substituted, lambdas):
    if not lambdas:
        return {}
    rows = [top.coordinates.index(top.coordinate(n)) for n in top.dependent]
    eqs = sp.Matrix([substituted[r] for r in rows])
    coeff = eqs.jacobian(lambdas)
    rest = eqs - coeff * sp.Matrix(lambdas)
    values = coeff.LUsolve(-rest)
    return {lam: sp.expand(v) for lam, v in zip(lambdas, values)}


def expansion_bound(matrix: sp.Matrix) -> int:
    """An upper bound on the number of terms of ``det(matrix)`` once expanded.

    It is the permanent of the matrix of the entries' term counts (computed
    by Ryser's formula, ``2^n n^2`` operations): each of the ``n!``
    products of the determinant expands to at most the product of its
    entries' term counts. Cheap for any size this tool accepts.
    """
    counts = [[len(sp.Add.make_args(e)) if e != 0 else 0 for e in matrix.row(i)]
              for i in range(matrix.rows)]
    n, total = len(counts), 0
    for size in range(1, n + 1):
        for columns in itertools.combinations(range(n), size):
            product = 1
            for row in counts:
                product *= sum(row[c] for c in columns)
            total += (-1) ** size * product
    return (-1) ** n * total


def _symbolic_note(mass, damping, stiffness) -> str | None:
    """Why the state space and the transfer matrix are left to numeric work, or None."""
    n = mass.shape[0]
    if n > SYMBOLIC_LIMIT:
        return None   # the size limit decides alone (see _inverse_times, _transfer_matrix)
    s = LAPLACE
    # the transfer matrix's determinant is the larger of the two (A needs det(M))
    bound = expansion_bound((mass * s**2 + damping * s + stiffness).applyfunc(sp.expand))
    if bound <= SYMBOLIC_BUDGET:
        return None
    return (f"the symbolic state space and transfer matrix are not formed: the "
            f"determinant of the {n}x{n} model could expand to {bound} terms (budget "
            f"{SYMBOLIC_BUDGET}); they are computed numerically from the mass, damping "
            f"and stiffness matrices")


def _massless_coordinates(top, mass, damping, stiffness, forcing) -> tuple:
    """Indices of the independent coordinates with no inertia (a zero row and column
    of the mass matrix). :mod:`rfsea_gen.model` eliminates those without damping
    by static condensation and keeps those with damping as first-order states
    (:func:`damped_massless`); refused when neither is exact or possible here."""
    n = mass.shape[0]
    massless = tuple(i for i in range(n)
                     if all(mass[i, j] == 0 and mass[j, i] == 0 for j in range(n)))
    damped = damped_massless(damping, massless)
    for i in massless:
        name = top.independent[i]
        if i in damped:
            _check_first_order(top, damping, i, damped)
            continue
        for j, u in enumerate(top.inputs):
            if forcing[i, j] != 0:
                raise TopologyError(top.path, f"inputs.{u.name}.acts_on", f"{u.name} acts on "
                                    f"{name}, which has no inertia: its position would follow "
                                    f"{u.name} instantly, which this version does not model; "
                                    f"give {name} an inertia, a damper, or let {u.name} act "
                                    "on a coordinate that has one")
    _check_regular(top, stiffness, [i for i in massless if i not in damped], "energy.potential",
                   "has no inertia and no stiffness of its own that holds it (its stiffness "
                   "block is singular): it is undetermined; give it an inertia or a spring")
    _check_regular(top, damping, list(damped), "energy.dissipation",
                   "has no inertia and its damping block is singular: part of it has no "
                   "rate of its own; give it an inertia or a damper of its own")
    return massless


def damped_massless(damping, massless) -> tuple:
    """The ``massless`` coordinates (indices) with damping on them (a nonzero row or
    column of the damping matrix): first-order states, ``C_0. q' + K_0. q = F_0 u``."""
    n = damping.shape[0]
    return tuple(i for i in massless
                 if any(damping[i, j] != 0 or damping[j, i] != 0 for j in range(n)))


def _check_first_order(top, damping, i, damped):
    """A damped massless coordinate needs a damper of its own (``C_00 != 0``): with
    only a coupling to others its equation would give their accelerations, and its
    elimination would need their accelerations and the inputs' rates."""
    if damping[i, i] != 0:
        return
    name = top.independent[i]
    others = [top.independent[j] for j in range(damping.shape[0])
              if j != i and (damping[i, j] != 0 or damping[j, i] != 0)]
    raise TopologyError(top.path, "energy.dissipation", f"{name} has no inertia and no "
                        f"damping of its own, but damping couples it to ({', '.join(others)}): "
                        f"its equation has no rate of {name}, and eliminating it would need "
                        "their accelerations and the inputs' rates; give it an inertia or a "
                        "damper of its own")


def _check_regular(top, matrix, index, key, problem):
    """Refuse when the block ``matrix[index, index]`` is singular at the file's values."""
    if not index:
        return
    block = np.array(matrix.extract(index, index).xreplace(top.values), dtype=float)
    singular = np.linalg.svd(block, compute_uv=False)
    if singular.min() <= 1e-12 * max(singular.max(), 1e-300):
        names = ", ".join(top.independent[i] for i in index)
        raise TopologyError(top.path, key, f"({names}) {problem}")


def _massless_note(top, massless, damped=()) -> str | None:
    """The note of a derivation with massless coordinates (None without any)."""
    if not massless:
        return None
    condensed = ", ".join(top.independent[i] for i in massless if i not in damped)
    first = ", ".join(top.independent[i] for i in damped)
    parts = []
    if condensed:
        parts.append(f"({condensed}) has no inertia: eliminated by static condensation (it "
                     "follows the other coordinates through its springs)")
    if first:
        parts.append(f"({first}) has no inertia but damping: a first-order state (its "
                     "position, without a velocity)")
    return ("; ".join(parts) + "; the symbolic state space is not formed, it is computed "
            "numerically from the condensed model")


def _check_mass(top, mass, massless=()):
    # with massless coordinates, the condensed model's mass matrix (of the
    # others) is what must be positive definite
    kept = [i for i in range(mass.shape[0]) if i not in massless]
    mass = mass.extract(kept, kept)
    small = mass.shape[0] <= SYMBOLIC_LIMIT and expansion_bound(mass) <= SYMBOLIC_BUDGET
    det = mass.det(method="berkowitz") if small else None
    if not kept or (det is not None and sp.expand(det) == 0):
        raise TopologyError(top.path, "energy.kinetic", "the mass matrix of the independent "
                            "coordinates is singular for every parameter value")
    numeric = np.array(mass.xreplace(top.values), dtype=float)
    eig = np.linalg.eigvalsh((numeric + numeric.T) / 2)
    if eig.min() <= 1e-12 * max(eig.max(), 1e-300):
        names = ", ".join(top.independent[i] for i in kept)
        raise TopologyError(top.path, "energy.kinetic", "the mass matrix of "
                            f"({names}) is not positive definite at the parameter values "
                            f"(eigenvalues {', '.join(f'{e:.3g}' for e in eig)})")


def _inverse_times(mass, rhs):
    """``mass^-1 rhs`` as readable rational entries, or None if too large."""
    n = mass.shape[0]
    if mass.is_diagonal():
        return sp.Matrix(rhs.shape[0], rhs.shape[1],
                         lambda i, j: sp.cancel(rhs[i, j] / mass[i, i]))
    if n > SYMBOLIC_LIMIT:
        return None
    det = sp.expand(mass.det(method="berkowitz"))
    product = mass.adjugate(method="berkowitz") * rhs
    return product.applyfunc(lambda e: sp.cancel(sp.expand(e) / det))


def _state_space(mass, damping, stiffness, forcing, inputs):
    rhs = (-stiffness).row_join(-damping).row_join(forcing)
    solved = _inverse_times(mass, rhs)
    if solved is None:
        return None, None
    return augmented_state_space(solved, inputs, sp.zeros, sp.eye)


def augmented_state_space(solved, inputs, zeros, eye):
    """``(A, B)`` of ``x = [q; q'; estimated inputs]`` from ``solved = M^-1 [-K, -C, F]``.

    Works on sympy and numpy matrices alike (``zeros(rows, cols)`` and
    ``eye(n)`` make them), so the symbolic and the numeric state space are
    assembled by the same code. ``inputs`` are the topology's inputs (each
    with ``estimated``), in the column order of ``F``.
    """
    n = solved.shape[0]
    known = [j for j, i in enumerate(inputs) if not i.estimated]
    estimated = [j for j, i in enumerate(inputs) if i.estimated]
    ne = len(estimated)
    A = zeros(2 * n + ne, 2 * n + ne)
    A[:n, n:2 * n] = eye(n)
    A[n:2 * n, :2 * n] = solved[:, :2 * n]
    for k, j in enumerate(estimated):
        A[n:2 * n, 2 * n + k] = solved[:, 2 * n + j]
    B = zeros(2 * n + ne, len(known))
    for k, j in enumerate(known):
        B[n:2 * n, k] = solved[:, 2 * n + j]
    return A, B


def _transfer_matrix(mass, damping, stiffness, forcing, embedding):
    """Numerators (all coordinates x all inputs) and the common denominator."""
    s = LAPLACE
    n = mass.shape[0]
    if n > SYMBOLIC_LIMIT:
        return None, None
    Z = (mass * s**2 + damping * s + stiffness).applyfunc(sp.expand)
    determinant = sp.expand(Z.det(method="berkowitz"))
    # scale so the coefficients are polynomials in the parameters (for the
    # RFSEA the leading one is then the paper's alpha)
    scale = sp.S.One
    for coefficient in sp.Poly(determinant, s).coeffs():
        scale = sp.lcm(scale, sp.fraction(sp.cancel(coefficient))[1])
    denominator = sp.collect(sp.expand(determinant * scale), s)
    independent = Z.adjugate(method="berkowitz") * forcing
    numerators = (embedding * independent).applyfunc(
        lambda e: sp.collect(sp.expand(e * scale), s))
    return numerators, denominator


def zero_root_multiplicity(polynomial: sp.Expr) -> int:
    """How many times ``s = 0`` is a root of a polynomial in ``s``.

    It is the number of its trailing coefficients that are zero. In the
    symbolic transfer matrix they are exact: a topology with no spring to
    ground has the factor ``s`` in its denominator (the rigid-body pole),
    which a numeric eigenvalue solver returns as ``1e-14`` or so. A
    coefficient that vanishes only at some parameter values does not count.
    The zero polynomial has no root to count: 0.
    """
    expanded = sp.expand(polynomial)
    if expanded == 0:
        return 0
    coefficients = sp.Poly(expanded, LAPLACE).all_coeffs()
    count = 0
    for coefficient in reversed(coefficients):
        if sp.expand(coefficient) != 0:
            break
        count += 1
    return count


def _check_units(top, lambdas, equations, reduced):
    """Every equation of motion must be dimensionally consistent, term by term."""
    dims = top.units
    joule = _units.parse_unit("J")
    for lam, (name, c) in zip(lambdas, top.constraints):
        dims[lam] = joule / _units.dimension_of(c, dims)
    for coordinate, e in zip(top.coordinates, equations):
        _dimension_or_fail(top, f"equation of motion for {coordinate.name}", e, dims)
    for name, e in zip(top.independent, reduced):
        _dimension_or_fail(top, f"reduced equation for {name}", e, dims)


def _dimension_or_fail(top, what, expression, dims):
    try:
        return _units.dimension_of(expression, dims)
    except _units.UnitError as err:
        raise TopologyError(top.path, "units", f"{what}: {err}") from None


def _check_state_space_units(d):
    """``A[i, j]`` must have dimension ``dim(x_i) / (dim(x_j) s)``, ``B`` likewise.

    Not about an operating point: its values are numbers there, which have
    lost their units (``c + 3*K_3*(1/100)^2``); the equations of motion the
    entries are the derivatives of have been checked term by term."""
    if d.A is None or d.operating_point:
        return
    dims = d.topology.units
    state_dims = _state_dims(d, dims)
    per_second = _units.parse_unit("1/s")
    input_dims = [dims[d.topology.inputs[[i.name for i in d.topology.inputs].index(n)].symbol]
                  for n in d.inputs]
    for name, matrix, columns in (("A", d.A, state_dims), ("B", d.B, input_dims)):
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                if matrix[i, j] == 0:
                    continue
                found = _dimension_or_fail(d.topology, f"{name}[{i + 1},{j + 1}]",
                                           matrix[i, j], dims)
                expected = state_dims[i] * per_second / columns[j]
                if found != expected:
                    raise TopologyError(
                        d.topology.path, "units", f"derived {name}[{i + 1},{j + 1}] = "
                        f"{matrix[i, j]} has dimension {_units.format_dim(found)}, expected "
                        f"{_units.format_dim(expected)}")


def _state_dims(d, dims):
    top = d.topology
    n = len(top.independent)
    per_second = _units.parse_unit("1/s")
    coordinate_dims = [top.coordinate(name).unit for name in top.independent]
    estimated = [dims[next(i.symbol for i in top.inputs if i.name == e)] for e in d.estimated]
    return coordinate_dims + [c * per_second for c in coordinate_dims[:n]] + estimated
