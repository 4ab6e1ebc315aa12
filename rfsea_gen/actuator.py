"""The pipeline of one topology, carried by one object: :func:`load` and :class:`Actuator`.

``load(path)`` reads and validates the topology file and derives it; the
numeric model, the observers and the controller are designed when first
asked for, so a command that needs only the derivation (``ss``, ``tf``,
``check``) never pays for, or fails on, the observer design. Every stage
hands the next a plain value::

    topology file -> Topology -> Derivation -> Model -> Designs, ControllerDesign
                  -> context (plain dict) -> rendered text -> files

The command line, the report and notebooks all go through this object.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ControlError, TopologyError
from .lagrange import Derivation, derive
from .model import Model, numeric_model
from .topology import Topology
from .topology import load as load_topology

__all__ = ["Actuator", "Generated", "TransferMatrix", "load", "render_all"]


def load(path: str | Path, **overrides: float) -> "Actuator":
    """Read, validate and derive a topology file.

    Parameters
    ----------
    path : str or Path
        The topology file (TOML).
    **overrides : float
        Parameter values that replace the file's, by parameter name.

    Returns
    -------
    Actuator
        The derived topology; observers and controller are designed on
        first access.

    Raises
    ------
    TopologyError
        With a one-line message naming the file, the key and the problem.

    Examples
    --------
    >>> import rfsea_gen
    >>> act = rfsea_gen.load("derive/rfsea.toml", K_s=2.0e5)   # doctest: +SKIP
    >>> act.model.states                                       # doctest: +SKIP
    ('theta_m', 'x_s', 'theta_m_dot', 'x_s_dot', 'F_ext')
    >>> sys = act.state_space()      # python-control StateSpace  # doctest: +SKIP
    >>> files = act.render()         # {'rfsea/rfsea_observer.h': '...', ...}  # doctest: +SKIP
    """
    topology = load_topology(path)
    if overrides:
        topology = topology.with_values(overrides)
    return Actuator(topology, derive(topology))


@dataclass(frozen=True)
class Generated:
    """What :meth:`Actuator.write` wrote: every file, and those that changed."""

    root: Path
    files: tuple
    rewritten: tuple


@dataclass(frozen=True)
class TransferMatrix:
    """``G(s) = N(s) / den(s)`` from every input to every coordinate, numerically.

    ``numerators[i][j]`` are the coefficients (descending powers of ``s``) of
    output ``i`` / input ``j`` over the common monic ``denominator``.
    """

    inputs: tuple
    outputs: tuple
    numerators: tuple
    denominator: np.ndarray

    def __call__(self, s) -> np.ndarray:
        """The matrix at complex ``s``: shape ``(len(s), outputs, inputs)``."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        den = np.polyval(self.denominator, s)
        return np.array([[np.polyval(n, s) / den for n in row] for row in self.numerators]
                        ).transpose(2, 0, 1)


@dataclass(frozen=True)
class _ControlOutcome:
    """A design that may be left out (the controller, the integer header), or why."""

    design: object
    note: str | None


@dataclass(frozen=True)
class Actuator:
    """One topology through the pipeline.

    Attributes
    ----------
    topology : Topology
        The validated file.
    derivation : Derivation
        The symbolic derivation.
    model : Model
        The derivation at the file's parameter values.
    observers : Designs
        The Kalman filter and the EFO (raises :class:`DesignError` when the
        file's settings make them impossible).
    controller : ControllerDesign or None
        The force and impedance controller, with the file's ``[control]``
        targets or defaults scaled from the plant; None when the topology
        cannot have one, and then ``controller_note`` says why (a file with
        a ``[control]`` table raises the :class:`ControlError` instead).
    signals : Signals
        How a controller meets the model, enough for ``open`` mode without
        a controller design.

    Examples
    --------
    >>> act = load("derive/fsea.toml")                  # doctest: +SKIP
    >>> act.observers.kalman.M                          # doctest: +SKIP
    >>> act.controller_note or "controller designed"    # doctest: +SKIP
    >>> act.write("generated")                          # doctest: +SKIP
    """

    topology: Topology
    derivation: Derivation

    @property
    def name(self) -> str:
        return self.topology.name

    @functools.cached_property
    def model(self) -> Model:
        return numeric_model(self.derivation)

    @functools.cached_property
    def observers(self):
        from .observers import design

        return design(self.topology, self.model, self.derivation)

    @functools.cached_property
    def _control(self) -> "_ControlOutcome":
        from .control import design_controller

        observers = self.observers   # their failures are the file's, never hidden here
        spec = self.topology.control
        try:
            # a division by zero or an overflow (a plant with no stiffness at its
            # values, say) means no controller, not a broken run
            with np.errstate(divide="raise", over="raise", invalid="raise"):
                return _ControlOutcome(design_controller(self.model, observers, spec), None)
        except ControlError as err:  # the observers do not depend on a controller
            if spec is not None:     # ... but a [control] table asked for one: its error
                raise
            return _ControlOutcome(None, err.message)
        except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as err:
            return _ControlOutcome(None, f"the controller design fails numerically at "
                                         f"the parameter values ({err})")

    @functools.cached_property
    def _integer(self) -> "_ControlOutcome":
        from .errors import DesignError
        from .fixed import fixed_context

        observers = self.observers
        try:
            return _ControlOutcome(fixed_context(observers, self.derivation), None)
        except DesignError as err:   # the float observers do not depend on it
            return _ControlOutcome(None, err.message)

    @property
    def integer_note(self) -> str | None:
        """Why there is no integer-only header (None when there is one)."""
        return self._integer.note

    @property
    def controller(self):
        return self._control.design

    @functools.cached_property
    def signals(self):
        """The controller's :class:`~rfsea_gen.control.Signals`: its design when
        there is one, else the wiring alone (``open`` mode needs no more)."""
        from .control import control_signals

        return self.controller or control_signals(self.model, self.observers,
                                                  self.topology.control)

    @property
    def controller_note(self) -> str | None:
        """Why there is no controller (None when there is one)."""
        return self._control.note

    # ----------------------------------------------------------------- analysis

    def checks(self) -> list:
        """The file's reference equations checked against the derivation
        (:func:`rfsea_gen.checks.check`)."""
        from .checks import check

        return check(self.derivation)

    def state_space(self, augmented: bool = True):
        """The model as a state space with named states, inputs and outputs.

        Parameters
        ----------
        augmented : bool
            True (default): the observers' model, the estimated inputs as
            constant states, the known inputs as inputs and the measured
            coordinates as outputs. False: the plant, ``x = [q; q']``, every
            input, every coordinate as output.

        Returns
        -------
        control.StateSpace or scipy.signal.StateSpace
            python-control's, with names, when it is installed; otherwise
            scipy's (the names are then on ``.states``, ``.inputs``,
            ``.outputs`` of :attr:`model`).
        """
        m = self.model
        if augmented:
            A, B, C, D = m.A, m.B, m.C, m.D
            names = (m.states, m.inputs, m.outputs)
        else:
            A, B, C = m.plant_state_space()
            D = np.zeros((C.shape[0], B.shape[1]))
            names = (m.states[:m.n_plant_states], m.all_inputs, m.coordinates)
        try:
            import control
        except ImportError:
            from scipy import signal

            return signal.StateSpace(A, B, C, D)
        states, inputs, outputs = (list(v) for v in names)
        return control.ss(A, B, C, D, states=states, inputs=inputs, outputs=outputs,
                          name=self.name)

    def transfer_matrix(self) -> TransferMatrix:
        """The transfer matrix from every input to every coordinate, numerically,
        over the common denominator ``det(sI - A)``."""
        from .frf import numerator

        m = self.model
        num = tuple(tuple(numerator(m, out, inp) for inp in m.all_inputs)
                    for out in m.coordinates)
        return TransferMatrix(m.all_inputs, m.coordinates, num,
                              np.poly(m.plant_state_space()[0]))

    def transfer(self):
        """Transfer matrix from every input to every coordinate.

        Returns
        -------
        control.TransferFunction or TransferMatrix
            python-control's MIMO transfer function, with names, when it is
            installed; otherwise :meth:`transfer_matrix`.
        """
        g = self.transfer_matrix()
        try:
            import control
        except ImportError:
            return g
        den = list(g.denominator)
        return control.tf([[list(n) for n in row] for row in g.numerators],
                          [[den] * len(g.inputs)] * len(g.outputs),
                          inputs=list(g.inputs), outputs=list(g.outputs), name=self.name)

    # ----------------------------------------------------------------- code

    def context(self) -> dict:
        """The template context: a plain, sorted dict of printed numbers and strings."""
        from .context import context

        return context(self.observers, self.derivation, self.controller,
                       integer=self._integer.design)

    def render(self) -> dict[str, str]:
        """Every generated file, rendered in memory: path relative to the output
        directory (``<name>/<name>_observer.h`` ...) -> text."""
        from .render import render

        return render(self.context())

    def write(self, out: str | Path = "generated") -> Generated:
        """Write the generated files under ``out``: each topology's directory
        ``out/<name>/`` is replaced whole, in one atomic step (see
        :func:`rfsea_gen.emit.write`); a directory already up to date is left alone."""
        from .emit import write

        rendered = self.render()
        root = Path(out)
        changed = write(rendered, root)
        return Generated(root, tuple(root / r for r in rendered), tuple(changed))

    def stale(self, out: str | Path = "generated") -> list[str]:
        """Unified diffs of the files under ``out`` that differ from what
        :meth:`render` makes (empty: up to date)."""
        from .emit import stale

        return stale(self.render(), Path(out))


def render_all(actuators) -> dict[str, str]:
    """The rendered files of several actuators, refusing two that would write
    the same file (two topologies with one name)."""
    rendered: dict[str, str] = {}
    for act in actuators:
        for relative, text in act.render().items():
            if relative in rendered:
                raise TopologyError(act.topology.path, "topology.name", "collides with "
                                    f"another file's ({relative})")
            rendered[relative] = text
    return rendered

