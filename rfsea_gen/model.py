"""Numeric model: the derivation evaluated at parameter values.

The state space is formed here by numeric elimination from the second-order
matrices (a linear solve, not a symbolic inverse), so it exists for every
model size; the symbolic ``A``, ``B`` of the derivation, where formed, must
agree with it (a test checks that).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
import sympy as sp

from .lagrange import Derivation, augmented_state_space

__all__ = ["Model", "numeric_model", "parametric_model", "evaluate"]


@dataclass(frozen=True)
class Model:
    """A linear SEA model at one set of parameter values.

    ``mass q'' + damping q' + stiffness q = forcing u`` for the independent
    coordinates ``q``; ``embedding`` maps them to all coordinates. The
    augmented state space is ``x' = A x + B u_known``, ``y = C x + D u_known``
    with the estimated inputs as constant states at the end of ``x``.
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
    units: Mapping = field(default_factory=dict)   # coordinate or input -> unit text

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    def plant_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The non-augmented model: ``x = [q; q']``, all inputs, all coordinates.

        Returns ``(A, B, C)``: the estimated inputs' columns of the augmented
        ``A`` become inputs again, and ``C`` maps to every coordinate.
        """
        n = self.n_dof
        known = [self.all_inputs.index(u) for u in self.inputs]
        estimated = [self.all_inputs.index(u) for u in self.estimated]
        B = np.zeros((2 * n, len(self.all_inputs)))
        B[:, known] = self.B[: 2 * n]
        B[:, estimated] = self.A[: 2 * n, 2 * n:]
        C = np.hstack([self.embedding, np.zeros_like(self.embedding)])
        return self.A[: 2 * n, : 2 * n].copy(), B, C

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
        """Accelerations of the independent coordinates for all inputs ``u``."""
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
    return _assemble(d, values, lambda matrix: evaluate(matrix, values), _at_rest(d))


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

    def model(values: Mapping | None = None) -> Model:
        values = dict(d.topology.values if values is None else values)
        current[:] = [float(values[s]) for s in symbols]
        return _assemble(d, values, evaluate_fast, embedding)
    return model


def _at_rest(d: Derivation) -> sp.Matrix:
    """The embedding with every coordinate at zero (it is linear: it does not depend
    on them, but a constraint may be written so that it seems to)."""
    return d.embedding.xreplace({c.symbol: 0 for c in d.topology.coordinates})


def _assemble(d: Derivation, values: dict, evaluate_at, embedding: sp.Matrix) -> Model:
    """The :class:`Model` of ``d`` with each symbolic matrix evaluated by ``evaluate_at``."""
    top = d.topology
    mass, damping, stiffness, forcing = (evaluate_at(m) for m in
                                         (d.mass, d.damping, d.stiffness, d.forcing))
    embedding = evaluate_at(embedding)
    solved = np.linalg.solve(mass, np.hstack([-stiffness, -damping, forcing]))
    A, B = augmented_state_space(solved, top.inputs, lambda r, c: np.zeros((r, c)), np.eye)
    if d.A is not None:
        # exact evaluation keeps structural zeros exactly zero
        A, B = evaluate_at(d.A), evaluate_at(d.B)
    C = evaluate_at(d.C)
    D = evaluate_at(d.D)
    return Model(name=top.name, states=d.states, inputs=d.inputs, estimated=d.estimated,
                 outputs=d.outputs, coordinates=d.coordinates, all_inputs=d.all_inputs,
                 parameters={str(k): float(v) for k, v in values.items()},
                 mass=mass, damping=damping, stiffness=stiffness, forcing=forcing,
                 embedding=embedding, A=A, B=B, C=C, D=D, path=top.path,
                 state_units=d.state_units,
                 units={x.name: x.unit_text for x in (*top.coordinates, *top.inputs)})
