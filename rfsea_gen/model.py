"""Numeric model: the derivation evaluated at parameter values.

The state space is formed here by numeric elimination from the second-order
matrices (a linear solve, not a symbolic inverse), so it exists for every
model size; the symbolic ``A``, ``B`` of the derivation, where formed, must
agree with it (a test checks that).

A coordinate with no inertia (left out of the kinetic energy: a zero row and
column of the mass matrix) is eliminated here by static condensation,
exactly: it follows the others through its springs at every instant. The
model's matrices, states and embedding are then the condensed model's
(``Model.condensed`` names what was eliminated), so everything downstream
(state space, transfer matrix, simulation, observers) works on it.

A coordinate with no inertia but damping on it (``Model.first_order``) is a
first-order state: its equation ``C_0. q' + K_0. q = F_0 u`` gives its rate.
The plant state is then ``[q; q_r']``: every kept coordinate's position
(``x[:n_dof]``, as always), then the velocities of the coordinates with
inertia only (``Model.n_plant_states`` counts them). The rate of the
first-order coordinate is substituted wherever a velocity appears (the
damping couplings of the other equations, sensors that read velocities).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np
import sympy as sp

from .lagrange import Derivation, augmented_state_space, damped_massless

__all__ = ["Model", "numeric_model", "parametric_model", "evaluate", "massless_coordinates",
           "first_order_coordinates", "held_static"]


@dataclass(frozen=True)
class Model:
    """A linear SEA model at one set of parameter values.

    ``mass q'' + damping q' + stiffness q = forcing u`` for the independent
    coordinates ``q``; ``embedding`` maps them to all coordinates. The
    augmented state space is ``x' = A x + B u_known``, ``y = C x + D u_known``
    with the estimated inputs as constant states at the end of ``x``. The
    plant state (the first :attr:`n_plant_states` of ``x``) is ``[q; q']``,
    or ``[q; q_r']`` with first-order coordinates (no velocity state for them).
    """

    name: str
    states: tuple
    inputs: tuple
    estimated: tuple
    outputs: tuple
    coordinates: tuple
    all_inputs: tuple
    parameters: dict
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    forcing: np.ndarray
    embedding: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    path: str = ""         # the topology file, for messages
    state_units: tuple = ()
    units: Mapping = field(default_factory=dict)   # coordinate, output or input -> unit text
    #: each ``[outputs]`` entry (sensor on an expression) -> its row over the plant
    #: states (``[q; q']``, or ``[q; q_r']`` with first-order coordinates)
    output_rows: Mapping = field(default_factory=dict)
    #: the independent coordinates with no inertia, eliminated by static
    #: condensation: ``mass`` ... ``forcing`` and ``embedding`` are the condensed
    #: model's, over the other independent coordinates (``states`` lacks them)
    condensed: tuple = ()
    #: the independent coordinates with no inertia but damping: first-order
    #: states (a position, no velocity); ``mass`` has zero rows for them
    first_order: tuple = ()
    #: ``q' = rates @ [x_plant; u_all]`` (all inputs in ``all_inputs`` order), one
    #: row per coordinate; None without first-order coordinates (``q'`` is then
    #: the velocity states)
    rates: np.ndarray | None = None
    #: each ``[outputs]`` entry that reads a first-order coordinate's rate -> its
    #: feedthrough row over ``all_inputs`` (a plant cannot be read through it)
    output_feedthrough: Mapping = field(default_factory=dict)

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    @property
    def n_plant_states(self) -> int:
        """The plant's states, ``x[:n_plant_states]``: ``2 n_dof``, less one per
        first-order coordinate."""
        return self.A.shape[0] - len(self.estimated)

    def rate_rows(self) -> np.ndarray:
        """``R`` with ``q' = R @ [x_plant; u_all]`` (see :attr:`rates`)."""
        if self.rates is not None:
            return self.rates
        n, n_p = self.n_dof, self.n_plant_states
        R = np.zeros((n, n_p + len(self.all_inputs)))
        R[:, n:2 * n] = np.eye(n)
        return R

    def augmented_row(self, row: np.ndarray, velocity: bool = False) -> np.ndarray | None:
        """``row @ q`` (or ``row @ q'`` with ``velocity``) as a row over the augmented
        state ``x``; None when it reads an input (a first-order coordinate's rate)."""
        out = np.zeros(self.A.shape[0])
        if not velocity:
            out[: self.n_dof] = row
            return out
        n_p = self.n_plant_states
        R = self.rate_rows()
        through = row @ R[:, n_p:]
        est = [self.all_inputs.index(u) for u in self.estimated]
        known = [self.all_inputs.index(u) for u in self.inputs]
        if np.any(through[known]):
            return None
        out[:n_p], out[n_p:] = row @ R[:, :n_p], through[est]
        return out

    def signal_row(self, name: str) -> np.ndarray | None:
        """The row over the plant states that reads a coordinate or an ``[outputs]`` entry
        of this model by name (None when it has neither of that name): what a
        simulation measures when another model's observers read this plant."""
        if name in self.output_rows:
            return np.asarray(self.output_rows[name], dtype=float)
        if name in self.coordinates:
            row = self.embedding[self.coordinates.index(name)]
            return np.concatenate([row, np.zeros(self.n_plant_states - self.n_dof)])
        return None

    @property
    def measured_coordinates_matrix(self) -> np.ndarray | None:
        """``C_q`` with the measured signals ``y = C_q q`` when every one is a plain
        coordinate (rows of :attr:`embedding`); None when one is an ``[outputs]``
        expression (what a model inverse such as the EFO needs)."""
        if any(name not in self.coordinates for name in self.outputs):
            return None
        return self.embedding[[self.coordinates.index(name) for name in self.outputs]]

    def plant_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The non-augmented model: ``x = [q; q']`` (``[q; q_r']`` with first-order
        coordinates), all inputs, all coordinates.

        Returns ``(A, B, C)``: the estimated inputs' columns of the augmented
        ``A`` become inputs again, and ``C`` maps to every coordinate.
        """
        n_p = self.n_plant_states
        known = [self.all_inputs.index(u) for u in self.inputs]
        estimated = [self.all_inputs.index(u) for u in self.estimated]
        B = np.zeros((n_p, len(self.all_inputs)))
        B[:, known] = self.B[:n_p]
        B[:, estimated] = self.A[:n_p, n_p:]
        C = np.hstack([self.embedding, np.zeros((len(self.embedding), n_p - self.n_dof))])
        return self.A[:n_p, :n_p].copy(), B, C

    def transfer(self, s) -> np.ndarray:
        """Transfer matrix from all inputs to all coordinates at complex ``s``.

        Returns an array of shape ``(len(s), n_coordinates, n_inputs)``.
        """
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        Z = (self.mass[None] * s[:, None, None] ** 2 + self.damping[None] * s[:, None, None]
             + self.stiffness[None])
        G = np.linalg.solve(Z, np.broadcast_to(self.forcing, (len(s),) + self.forcing.shape))
        return self.embedding[None] @ G

    def second_order_rhs(self, q, qd, u) -> np.ndarray:
        """Accelerations of the independent coordinates for all inputs ``u`` (a model
        without first-order coordinates: ``mass`` must be regular)."""
        return np.linalg.solve(self.mass, self.forcing @ u - self.damping @ qd
                               - self.stiffness @ q)


def evaluate(matrix: sp.Matrix, values: Mapping) -> np.ndarray:
    """A symbolic matrix at numeric parameter values, as a float array."""
    numeric = matrix.xreplace(dict(values))
    try:
        return np.array(numeric.tolist(), dtype=float).reshape(matrix.shape) + 0.0
    except TypeError:
        free = sorted(str(s) for s in numeric.free_symbols)
        raise ValueError(f"symbols without a value: {', '.join(free)}") from None


def numeric_model(derivation: Derivation, values: Mapping | None = None) -> Model:
    """Evaluate a derivation at the topology's parameter values (or ``values``).

    Parameters
    ----------
    derivation : Derivation
    values : mapping of sympy.Symbol to float, optional
        Replaces the file's values; every parameter must be covered.
    """
    d = derivation
    values = dict(d.topology.values if values is None else values)
    return _assemble(d, values, lambda matrix: evaluate(matrix, values), _at_rest(d),
                     massless_coordinates(d))


def parametric_model(derivation: Derivation) -> Callable[[Mapping], Model]:
    """``model(values)``: :func:`numeric_model` compiled once for many parameter values.

    The derivation's matrices are turned into numpy functions of the
    parameters (``sympy.lambdify``) once, so each call costs microseconds
    instead of a symbolic substitution: what a Monte Carlo study over
    thousands of plants needs. The results equal :func:`numeric_model`'s to
    rounding (floating-point evaluation of each entry instead of exact
    substitution, so a structural zero stays exactly zero but other entries
    may differ in the last bit).
    """
    d = derivation
    symbols = [p.symbol for p in d.topology.parameters]
    compiled = {}

    def evaluate_fast(matrix):
        key = id(matrix)
        if key not in compiled:
            function = sp.lambdify(symbols, matrix, modules="numpy", cse=True)
            compiled[key] = (matrix, function)   # the matrix kept alive: its id stays its own
        return np.array(compiled[key][1](*current), dtype=float).reshape(matrix.shape) + 0.0

    current: list = []
    embedding = _at_rest(d)
    massless = massless_coordinates(d)

    def model(values: Mapping | None = None) -> Model:
        values = dict(d.topology.values if values is None else values)
        current[:] = [float(values[s]) for s in symbols]
        return _assemble(d, values, evaluate_fast, embedding, massless)
    return model


def _at_rest(d: Derivation) -> sp.Matrix:
    """The embedding at the linearisation point: every coordinate at zero, or at
    ``[model] operating_point`` (a constraint nonlinear in the independent
    coordinates makes it depend on them)."""
    point = {c.symbol: sp.S.Zero for c in d.topology.coordinates}
    point.update({d.topology.coordinate(name).symbol: value
                  for name, value in d.operating_point.items()})
    return d.embedding.xreplace(point)


def _assemble(d: Derivation, values: dict, evaluate_at, embedding: sp.Matrix,
              massless: tuple = ()) -> Model:
    """The :class:`Model` of ``d`` with each symbolic matrix evaluated by ``evaluate_at``,
    the ``massless`` coordinates (indices) condensed out, or kept as first-order
    states where they are damped."""
    top = d.topology
    mass, damping, stiffness, forcing = (evaluate_at(m) for m in
                                         (d.mass, d.damping, d.stiffness, d.forcing))
    embedding = evaluate_at(embedding)
    C = evaluate_at(d.C)
    D = evaluate_at(d.D)
    output_rows = {name: evaluate_at(row)[0] for name, row in d.output_rows.items()}
    states, state_units = d.states, d.state_units
    damped = damped_massless(d.damping, massless)
    condensed = tuple(i for i in massless if i not in damped)
    if condensed:
        T = _condensation(stiffness, condensed)
        mass, damping, stiffness, forcing = (T.T @ mass @ T, T.T @ damping @ T,
                                             T.T @ stiffness @ T, T.T @ forcing)
        embedding = embedding @ T
        C, output_rows = _condensed_rows(C, T), {k: _condensed_rows(r[None], T)[0]
                                                 for k, r in output_rows.items()}
    if massless:
        states, state_units = _kept_states(d, condensed, massless)
    rates, feedthrough = None, {}
    if damped:
        kept = [i for i in range(d.mass.shape[0]) if i not in condensed]
        first = [kept.index(i) for i in damped]
        A, B, rates = _first_order_state_space(mass, damping, stiffness, forcing, first,
                                               top.inputs)
        C, D = _rows_on_rates(C, D, rates, top.inputs)
        output_rows, feedthrough = _output_rows_on_rates(output_rows, rates,
                                                         A.shape[0] - len(d.estimated))
    else:
        solved = np.linalg.solve(mass, np.hstack([-stiffness, -damping, forcing]))
        A, B = augmented_state_space(solved, top.inputs, lambda r, c: np.zeros((r, c)), np.eye)
    if d.A is not None:
        # exact evaluation keeps structural zeros exactly zero
        A, B = evaluate_at(d.A), evaluate_at(d.B)
    return Model(name=top.name, states=states, inputs=d.inputs, estimated=d.estimated,
                 outputs=d.outputs, coordinates=d.coordinates, all_inputs=d.all_inputs,
                 parameters={str(k): float(v) for k, v in values.items()},
                 mass=mass, damping=damping, stiffness=stiffness, forcing=forcing,
                 embedding=embedding, A=A, B=B, C=C, D=D, path=top.path,
                 state_units=state_units,
                 units={x.name: x.unit_text for x in (*top.coordinates, *top.outputs,
                                                      *top.inputs)},
                 output_rows=output_rows,
                 condensed=tuple(top.independent[i] for i in condensed),
                 first_order=tuple(top.independent[i] for i in damped), rates=rates,
                 output_feedthrough=feedthrough)


def massless_coordinates(d: Derivation) -> tuple:
    """Indices (among the independent coordinates) of those with no inertia: a zero
    row and column of the mass matrix. The derivation has checked that each
    without damping can be condensed (no input on it, its stiffness block
    regular) and each with damping is a first-order state (its damping block
    regular): :func:`first_order_coordinates`."""
    n = d.mass.shape[0]
    return tuple(i for i in range(n) if d.mass.row(i).is_zero_matrix
                 and d.mass.col(i).is_zero_matrix)


def first_order_coordinates(d: Derivation) -> tuple:
    """Indices of the massless coordinates with damping on them: first-order states."""
    return damped_massless(d.damping, massless_coordinates(d))


def _first_order_state_space(mass, damping, stiffness, forcing, first, inputs):
    """``(A, B, rates)`` of ``x = [q; q_r'; estimated]`` with the coordinates
    ``first`` (indices) massless and damped: first-order states.

    Their equations ``C_00 q_0' + C_0r q_r' + K_0. q = F_0 u`` (``M_0. = 0``) give
    ``q_0'``; it is substituted in the others, ``M_rr q_r'' + C_rr q_r' + C_r0 q_0'
    + K_r. q = F_r u``, which then give ``q_r''``. ``rates`` is ``q' = rates @
    [q; q_r'; u_all]``.
    """
    n = mass.shape[0]
    r = [i for i in range(n) if i not in first]
    n_p, n_u = n + len(r), forcing.shape[1]
    # each equation's right-hand side over [q, q_r', u]: F u - C_.r q_r' - K q
    rhs = np.hstack([-stiffness, -damping[:, r], forcing])
    rates = np.zeros((n, n_p + n_u))
    rates[r, n + np.arange(len(r))] = 1.0
    C_00, C_r0 = damping[np.ix_(first, first)], damping[np.ix_(r, first)]
    rates[first] = _cancelled(np.linalg.solve(C_00, rhs[first]),
                              np.abs(np.linalg.inv(C_00)) @ np.abs(rhs[first]))
    substituted = _cancelled(rhs[r] - C_r0 @ rates[first],
                             np.abs(rhs[r]) + np.abs(C_r0) @ np.abs(rates[first]))
    accelerations = np.linalg.solve(mass[np.ix_(r, r)], substituted)
    dynamics = np.vstack([rates[:, :n_p], accelerations[:, :n_p]])
    drive = np.vstack([rates[:, n_p:], accelerations[:, n_p:]])
    known = [j for j, i in enumerate(inputs) if not i.estimated]
    estimated = [j for j, i in enumerate(inputs) if i.estimated]
    A = np.zeros((n_p + len(estimated),) * 2)
    A[:n_p, :n_p] = dynamics
    A[:n_p, n_p:] = drive[:, estimated]
    B = np.zeros((n_p + len(estimated), len(known)))
    B[:n_p] = drive[:, known]
    return A, B, rates


def _cancelled(values: np.ndarray, magnitude: np.ndarray) -> np.ndarray:
    """``values`` with the entries that are rounding left over from terms that
    cancel (within a few ulps of the terms' ``magnitude``) set to exactly zero:
    the substitution of a first-order rate cancels whole terms (a massless
    node passes a spring's torque on; the gearbox spring's own terms vanish),
    and a structural zero must stay zero (a rigid-body pole at exactly 0)."""
    out = values.copy()
    out[np.abs(values) <= 8 * np.finfo(float).eps * magnitude] = 0.0
    return out


def _rows_on_rates(C, D, rates, inputs):
    """Measurement rows over ``[q; q'; estimated]`` (and ``D`` over the known inputs)
    as rows over ``[q; q_r'; estimated]``: ``q' = rates @ [x_plant; u]``, so a
    velocity term may add a feedthrough (into ``D``, or the estimated columns)."""
    n = rates.shape[0]
    n_p = rates.shape[1] - len(inputs)
    known = [j for j, i in enumerate(inputs) if not i.estimated]
    estimated = [j for j, i in enumerate(inputs) if i.estimated]
    velocity = C[:, n:2 * n] @ rates
    plant = velocity[:, :n_p].copy()
    plant[:, :n] += C[:, :n]
    rows = np.hstack([plant, C[:, 2 * n:] + velocity[:, n_p:][:, estimated]])
    return rows, D + velocity[:, n_p:][:, known]


def _output_rows_on_rates(output_rows, rates, n_plant):
    """Each output's row over ``[q; q']`` as one over the plant states, and (for
    those that read a first-order coordinate's rate) its feedthrough over all
    inputs."""
    n = rates.shape[0]
    rows, feedthrough = {}, {}
    for name, row in output_rows.items():
        velocity = row[n:2 * n] @ rates
        plant = velocity[:n_plant].copy()
        plant[:n] += row[:n]
        rows[name] = plant
        if np.any(velocity[n_plant:]):
            feedthrough[name] = velocity[n_plant:]
    return rows, feedthrough


def _condensation(stiffness: np.ndarray, massless: tuple) -> np.ndarray:
    """``T`` with ``q = T q_kept``: static condensation of the massless coordinates.

    A massless coordinate without damping or input obeys ``K_00 q_0 + K_0k q_k = 0``
    at every instant, so ``q_0 = -K_00^-1 K_0k q_k`` exactly; the condensed
    matrices are ``T' M T``, ``T' C T``, ``T' K T`` and ``T' F``.
    """
    n = stiffness.shape[0]
    kept = [i for i in range(n) if i not in massless]
    zero = list(massless)
    T = np.zeros((n, len(kept)))
    T[kept, range(len(kept))] = 1.0
    T[zero] = -np.linalg.solve(stiffness[np.ix_(zero, zero)], stiffness[np.ix_(zero, kept)])
    return T


def held_static(model: "Model", coordinates: tuple) -> "Model":
    """``model`` with the independent ``coordinates`` held quasi-static: each
    follows the others through its springs (``q_s = -K_ss^-1 K_sm q_m``, the
    static condensation :func:`_condensation` applies to massless coordinates,
    here to coordinates whose inertia a reduction neglects). Its second-order
    matrices, embedding and measurement rows are the condensed ones; its state
    names drop the held coordinates' positions (the first-order ``A``, ``B``
    stay the full model's: this is a model for a model inverse).

    Raises
    ------
    numpy.linalg.LinAlgError
        When no spring holds the coordinates (``K_ss`` singular).
    """
    T = _condensation(model.stiffness, tuple(coordinates))
    kept = [i for i in range(model.n_dof) if i not in coordinates]
    return replace(model, mass=T.T @ model.mass @ T, damping=T.T @ model.damping @ T,
                   stiffness=T.T @ model.stiffness @ T, forcing=T.T @ model.forcing,
                   embedding=model.embedding @ T,
                   C=_condensed_rows(np.asarray(model.C, dtype=float), T),
                   states=tuple(model.states[i] for i in kept) + tuple(model.states[model.n_dof:]))


def _condensed_rows(C: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Rows over ``[q; q'; rest]`` as rows over ``[q_kept; q_kept'; rest]``."""
    n, k = T.shape
    return np.hstack([C[:, :n] @ T, C[:, n:2 * n] @ T, C[:, 2 * n:]])


def _kept_states(d: Derivation, condensed: tuple, massless: tuple) -> tuple[tuple, tuple]:
    """The states and their units without the ``condensed`` coordinates and the
    ``massless`` ones' velocities."""
    n = d.mass.shape[0]
    dropped = set(condensed) | {n + i for i in massless}
    keep = [i for i in range(len(d.states)) if i not in dropped]
    return tuple(d.states[i] for i in keep), tuple(d.state_units[i] for i in keep)
