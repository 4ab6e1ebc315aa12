"""Observer models: the first-order model an observer is designed on, and its reductions.

The numeric :class:`~rfsea_gen.model.Model` is the full model the plant
simulation integrates. An observer is designed on a :class:`StateSpace`:
the full augmented model, or a reduction of it that the sample rate and the
sensors call for (unobservable rigid-body modes that do not reach the
estimated inputs left out, parasitic fast modes residualised). Each
reduction keeps the map back to the full model's states and says, in one
line per step, what it dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["StateSpace", "full_state_space"]


@dataclass(frozen=True)
class StateSpace:
    """``x' = A x + B u``, ``y = C x + D u`` (continuous time), the model an observer uses.

    ``x`` holds the plant states then the estimated inputs (as constant
    states, last); ``u`` the known inputs; ``y`` the measured outputs.
    ``basis`` maps this model's state to the full model's augmented state
    (``x_full ~= basis @ x``, exact for the identity reduction; on the slow
    manifold for a residualised one). ``notes`` has one line per reduction
    step, in the topology's names (what was dropped, and why).
    """

    states: tuple
    state_units: tuple
    inputs: tuple
    estimated: tuple
    outputs: tuple
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    basis: np.ndarray
    notes: tuple = field(default=())

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def estimated_rows(self) -> tuple:
        """Indices of the estimated inputs among ``states`` (the last ones)."""
        n, k = self.n_states, len(self.estimated)
        return tuple(range(n - k, n))


def full_state_space(model) -> StateSpace:
    """The full augmented model of a :class:`~rfsea_gen.model.Model`, unreduced."""
    n_x = model.A.shape[0]
    return StateSpace(states=tuple(model.states), state_units=tuple(model.state_units),
                      inputs=tuple(model.inputs), estimated=tuple(model.estimated),
                      outputs=tuple(model.outputs), A=model.A, B=model.B, C=model.C,
                      D=model.D, basis=np.eye(n_x))
