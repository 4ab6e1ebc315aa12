"""The simulated plant and its sensors, shared by every simulation.

A simulation drives a plant (a numeric :class:`~rfsea_gen.model.Model`,
possibly another topology than the observers' model) and reads it through
the observers' sensors:

Inputs
    The command (the torque ``tau``) drives the plant's FIRST known input,
    the external force ``F`` its FIRST estimated input; any other input is
    held at zero. A plant without a known input gets no torque; one that a
    controller must drive is refused (:func:`plant_io` with ``actuated``).

Outputs
    The observers' model's measured signals, in its order, read from the
    plant's coordinates or its ``[outputs]`` (sensors on expressions, which
    may read velocities) by name, whatever the plant's own ``measured`` list
    says: ``y = C_y x`` with ``x = [q; q']`` (:meth:`Model.signal_row
    <rfsea_gen.model.Model.signal_row>`). A plant without one of them is
    refused before anything is integrated.

Sensors
    The encoders are quantised to the observers' sensor steps
    (:func:`quantise`); the observers and the controller see only the
    quantised samples.

Integration
    The torque is digital: it is held over each sample (zero-order hold),
    while the external force varies continuously. A linear plant
    (:class:`SampledPlant`) has two integrators, a nonlinear one
    (:class:`NonlinearPlant`) the first:

    * ``advance``, ``solve_ivp`` (DOP853, rtol 1e-10, an absolute tolerance
      scaled to each coordinate) over one sample, the one sampling loop of
      both kinds (:func:`sample_by_steps`);
    * :func:`plant_discretisation`, exact for a linear plant:
      ``x[k+1] = Phi x[k] + Gamma tau[k] + f[k]`` with ``Phi``, ``Gamma`` the
      exact zero-order-hold discretisation and ``f[k]`` the exact response to
      the external force taken as piecewise linear or as a local cubic on a
      grid ``substeps`` times finer than the sample time (through the
      augmented matrix exponential); :func:`sample_states` runs it open loop.

Nonlinear plants
    A plant whose derivation is not linear is integrated through its full
    reduced equations (:func:`rfsea_gen.numeric.dynamics`, CasADi), never
    through its linearisation: :func:`nonlinear_plant` starts it at rest at
    its operating point (the origin without one), its holding inputs applied
    on top of the torque. The observers, linear about that point, read
    deviations: :meth:`NonlinearPlant.measure` gives the absolute signals
    (what the encoders count), :attr:`NonlinearPlant.offset` their values at
    the point. A nonlinear plant with massless coordinates is refused (its
    accelerations are not all defined).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import math

import numpy as np
import scipy.linalg as la
from scipy.integrate import solve_ivp

from .errors import ControlError, DesignError
from .lti import recurse
from .model import Model
from .observers import Designs, zoh

__all__ = ["SampledPlant", "NonlinearPlant", "nonlinear_plant", "operating_state", "sample_by_steps",
           "plant_io", "measurement_matrix", "sensor_steps", "quantise",
           "plant_discretisation", "FORCE_HOLDS", "Discretisation", "sample_states",
           "simulate_log"]


@dataclass(frozen=True)
class SampledPlant:
    """``x' = A x + b_tau tau + b_F F``, ``y = C_y x`` with ``x = [q; q']`` (the
    plant's states: ``[q; q_r']`` with first-order coordinates).

    ``b_tau`` is the column of the plant's first known input (zero without
    one), ``b_F`` that of its first estimated input; ``C_y`` reads the
    observers' model's measured coordinates and outputs. ``atol`` is the absolute
    tolerance of :meth:`advance` for each state.
    """

    model: Model
    A: np.ndarray
    b_tau: np.ndarray
    b_F: np.ndarray
    C_y: np.ndarray
    atol: np.ndarray

    @property
    def n_rigid(self) -> int:
        """How many rigid-body modes (eigenvalues of ``A`` at 0) the plant has."""
        return int(np.sum(np.abs(np.linalg.eigvals(self.A)) < 1e-9))

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The measured signals ``y`` of a state, or of states one per row."""
        return x @ self.C_y.T

    def coordinates(self, x: np.ndarray) -> np.ndarray:
        """All the plant's coordinates of states one per row."""
        return x[:, :self.model.n_dof] @ self.model.embedding.T

    def advance(self, x: np.ndarray, t0: float, t1: float, torque: float, force) -> np.ndarray:
        """The state at ``t1`` from ``x`` at ``t0``: ``torque`` held, ``force(t)`` the
        external force (``solve_ivp``, DOP853, rtol 1e-10)."""
        A, b_F = self.A, self.b_F
        held = self.b_tau * torque

        def rhs(t, x):
            return A @ x + held + b_F * float(force(t))

        return solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=1e-10,
                         atol=self.atol).y[:, -1]

    @property
    def initial(self) -> np.ndarray:
        """The state a run starts from: rest at the origin (the linearisation point)."""
        return np.zeros(len(self.A))

    #: the signals at the initial state (the linear plant is in deviations already)
    offset = 0.0
    #: which plant is integrated, and how, in words
    kind = "linear plant"


@dataclass(frozen=True)
class NonlinearPlant:
    """The full reduced equations ``x' = f(x, u)`` of a nonlinear plant, ``x = [q; q']``.

    ``f`` and ``h`` are the CasADi dynamics and the observers' signals at the
    plant's parameter values; ``initial`` is the operating point at rest,
    ``holding`` the known inputs that hold it (the torque is added to the
    first), ``offset`` the signals there. ``linear`` is the plant's
    linearisation there (its tolerances, its model).
    """

    linear: SampledPlant
    f: object
    h: object
    initial: np.ndarray
    holding: np.ndarray
    offset: np.ndarray
    n_estimated: int
    kind = "nonlinear plant"

    @property
    def model(self) -> Model:
        return self.linear.model

    def _augmented(self, x: np.ndarray, force: float) -> np.ndarray:
        extra = np.zeros(self.n_estimated)
        if self.n_estimated:
            extra[0] = force
        return np.concatenate([x, extra])

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The absolute signals (not deviations) of states one per row."""
        x = np.atleast_2d(x)
        aug = np.hstack([x, np.zeros((len(x), self.n_estimated))])
        return np.asarray(self.h.map(len(x))(aug.T)).T.reshape(len(x), -1)

    def advance(self, x: np.ndarray, t0: float, t1: float, torque: float, force) -> np.ndarray:
        """The state at ``t1`` from ``x`` at ``t0``: the holding inputs and ``torque``
        (on the first known input) held, ``force(t)`` on the first estimated input."""
        u = self.holding.copy()
        if u.size:
            u[0] += torque
        n = len(x)

        def rhs(t, x):
            return np.asarray(self.f(self._augmented(x, float(force(t))), u)).ravel()[:n]

        return solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=1e-10,
                         atol=self.linear.atol).y[:, -1]


def nonlinear_plant(derivation, observer_model: Model) -> NonlinearPlant:
    """The nonlinear plant of ``derivation`` (the plant's), read by ``observer_model``'s
    sensors, at the topology's parameter values.

    Raises
    ------
    DesignError
        At the plant's file, key ``coordinates``: the plant has massless
        coordinates (its full equations give them no acceleration); see also
        :func:`plant_io`.
    """
    import casadi as ca

    from . import numeric
    from .model import numeric_model

    d = derivation
    linear = plant_io(numeric_model(d), observer_model)
    try:
        dynamics = numeric.dynamics(d)
    except ValueError:
        from .model import massless_coordinates

        massless = massless_coordinates(d)
        names = ", ".join(d.independent_coordinates[i].name for i in massless)
        have = "has" if len(massless) == 1 else "have"
        raise DesignError(d.topology.path, "coordinates", f"cannot simulate the nonlinear "
                          f"plant {d.topology.name}: ({names}) {have} no inertia, so its full "
                          "equations give no acceleration there; give it a mass, or "
                          "simulate a linear plant") from None
    values = [p.value for p in d.topology.parameters]
    x = ca.SX.sym("x", len(d.states))
    u = ca.SX.sym("u", len(d.inputs))
    f = ca.Function("f", [x, u], [dynamics(x, u, values)])
    h_sym = numeric.signals(d, observer_model.outputs)
    h = ca.Function("h", [x], [h_sym(x, values)])
    initial, holding = operating_state(d)
    plant = NonlinearPlant(linear, f, h, initial, holding, np.zeros(len(observer_model.outputs)),
                           len(d.estimated))
    return replace(plant, offset=plant.measure(initial)[0])


def operating_state(d, augmented: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(x, u)``: the plant state ``[q; q']`` at rest at the derivation's operating
    point (the origin without one), with ``augmented`` the estimated inputs
    after it (zero: they never hold the point), and the known inputs that hold
    it, at the topology's parameter values."""
    point = {str(k): float(v) for k, v in d.operating_point.items()}
    q = [point.get(c.name, 0.0) for c in d.independent_coordinates]
    held = {name: _holding_value(v, d) for name, v in d.holding.items()}
    extra = len(d.estimated) if augmented else 0
    return (np.concatenate([q, np.zeros(len(q) + extra)]),
            np.array([held.get(name, 0.0) for name in d.inputs]))


def _holding_value(value, d) -> float:
    """An exact holding value at the topology's parameter values."""
    return float(value.xreplace(d.topology.values) if hasattr(value, "xreplace") else value)


def sample_by_steps(plant, T: float, torque: np.ndarray, force, progress=None,
                    text: str = "") -> np.ndarray:
    """The plant's states at the sample instants ``k T`` from ``plant.initial``, open
    loop, by ``plant.advance`` over each sample (a :class:`SampledPlant` or a
    :class:`NonlinearPlant`); ``progress`` as :func:`rfsea_gen.progress.chunked`."""
    from .progress import chunked

    n_samples = len(torque)
    x = plant.initial
    states = np.empty((n_samples, len(x)))
    for chunk in chunked(n_samples, progress, text):
        for k in chunk:
            states[k] = x
            x = plant.advance(x, k * T, (k + 1) * T, torque[k], force)
    return states


def plant_io(plant: Model, observer_model: Model, actuated: bool = False) -> SampledPlant:
    """The plant driven through its first known and estimated input and measured as
    ``observer_model`` measures.

    Raises
    ------
    ControlError
        At the plant's file, key ``inputs``: ``actuated`` and the plant has no
        known input for a controller to drive.
    DesignError
        At the plant's file, key ``inputs``: the plant has no estimated input
        for the external force; key ``coordinates`` (``outputs``): the plant
        has no coordinate (no ``[outputs]`` entry) of a name ``observer_model``
        measures as a coordinate (as an output).
    """
    if actuated and not plant.inputs:
        raise ControlError(plant.path, "inputs", f"the plant {plant.name} has no known input "
                           "(an actuator) for the controller to drive")
    if not plant.estimated:
        raise DesignError(plant.path, "inputs", f"the plant {plant.name} has no estimated "
                          "input for the external force to drive")
    A, B, _ = plant.plant_state_space()
    b_tau = (B[:, plant.all_inputs.index(plant.inputs[0])] if plant.inputs
             else np.zeros(len(A)))
    b_F = B[:, plant.all_inputs.index(plant.estimated[0])]
    return SampledPlant(model=plant, A=A, b_tau=b_tau, b_F=b_F,
                        C_y=measurement_matrix(plant, observer_model.outputs, observer_model),
                        atol=_tolerances(plant))


def _tolerances(plant: Model) -> np.ndarray:
    """The absolute tolerance of each plant state: 1e-14 of a position's scale
    (its largest share of a coordinate), 1e-12 of it for its velocity state
    (first-order coordinates have none)."""
    scale = np.maximum(np.abs(plant.embedding).max(axis=0), 1e-300)
    rates = plant.rate_rows()[:, plant.n_dof:plant.n_plant_states]
    # each velocity state is the rate of the coordinate whose row of `rates` it is
    velocity_scale = scale[np.argmax(np.abs(rates), axis=0)] if rates.size else scale[:0]
    return np.concatenate([1e-14 / scale, 1e-12 / velocity_scale])


def measurement_matrix(plant: Model, names, reader: Model | None = None) -> np.ndarray:
    """``C_y`` over the plant's ``[q; q']`` reading the signals ``names`` (its
    coordinates or ``[outputs]`` entries), one row each.

    Raises
    ------
    DesignError
        At the plant's file, naming the first signal the plant has neither as a
        coordinate nor as an output: key ``coordinates`` when ``reader`` (the
        model whose sensors these are; default the plant) has it as a
        coordinate, ``outputs`` otherwise.
    """
    rows = [plant.signal_row(name) for name in names]
    through = [name for name in names if name in plant.output_feedthrough]
    if through:
        raise DesignError(plant.path, f"outputs.{through[0]}", f"reads the rate of a "
                          f"first-order coordinate ({', '.join(plant.first_order)}), which "
                          "follows the inputs instantly: a plant simulation cannot read it "
                          "from its state; measure a position or a velocity with inertia")
    missing = [name for name, row in zip(names, rows) if row is None]
    if missing:
        name = missing[0]
        if name in (reader or plant).coordinates:
            raise DesignError(plant.path, "coordinates", f"the plant {plant.name} has no "
                              f"coordinate {name} to measure")
        raise DesignError(plant.path, "outputs", f"the plant {plant.name} has no output "
                          f"{name} to measure (declare it in its [outputs], or as a "
                          "coordinate)")
    return np.array(rows, dtype=float).reshape(len(names), plant.n_plant_states)


def sensor_steps(designs: Designs) -> np.ndarray:
    """The quantisation step of each measured coordinate or output of the observers' model."""
    return np.array([designs.spec.sensor_steps[name] for name in designs.model.outputs])


def quantise(y: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """``y`` rounded to whole sensor ``steps`` (one step per column)."""
    return np.round(y / steps) * steps


#: How the exact integrator takes the external force between fine-grid points.
FORCE_HOLDS = ("cubic", "linear")
#: Fine-grid points of each hold, in sub-steps from the sub-step's start: the
#: cubic's one before it and one beyond it, the line's two ends.
_HOLD_POINTS = {"cubic": np.array([-1.0, 0.0, 1.0, 2.0]), "linear": np.array([0.0, 1.0])}


@dataclass(frozen=True)
class Discretisation:
    """``x[k+1] = Phi x[k] + Gamma tau[k] + W @ F_k`` of a :class:`SampledPlant`.

    ``F_k`` are the force's values on the fine grid of sample ``k``
    (:meth:`windows`): ``substeps + 1`` points from ``k T`` to ``(k + 1) T``,
    plus ``lead`` before and after for the cubic hold. Unpacks as
    ``Phi, Gamma, W = discretisation``.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    W: np.ndarray
    substeps: int
    lead: int

    def __iter__(self):
        return iter((self.Phi, self.Gamma, self.W))

    def windows(self, force, T: float, n_samples: int) -> np.ndarray:
        """``F(k T + j T / m)``, ``j = -lead .. m + lead``, one row per sample."""
        m, lead = self.substeps, self.lead
        h = T / m
        fine = np.asarray(force((np.arange(n_samples * m + 1 + 2 * lead) - lead) * h), float)
        fine = np.broadcast_to(fine, (n_samples * m + 1 + 2 * lead,))
        idx = np.arange(n_samples)[:, None] * m + np.arange(m + 1 + 2 * lead)[None]
        return fine[idx]

    def drive(self, force, T: float, n_samples: int) -> np.ndarray:
        """``f[k] = W @ F_k``: the force's share of each sample's step, ``(n_samples, n_x)``."""
        return self.windows(force, T, n_samples) @ self.W.T


def plant_discretisation(plant: SampledPlant, T: float, substeps: int,
                         hold: str = "linear") -> Discretisation:
    """The plant's exact step over one sample, the torque held and the force ``hold``.

    Over each of the ``m = substeps`` sub-steps of length ``h = T / m`` the
    external force is the polynomial through its fine-grid values: the line
    through the sub-step's two ends (``"linear"``: exact for a force
    piecewise linear on the grid, such as a CSV profile) or the cubic
    through the values at ``-h, 0, h, 2h`` from its start (``"cubic"``: an
    error of the order of ``(h w)^4`` for a smooth force at ``w`` rad/s,
    rounding level for the paper's sinusoids at ``m = 10``; it reads the
    force one fine step before ``t = 0``). Both are integrated exactly
    through the matrix exponential of the plant augmented with the
    polynomial's Taylor chain.
    """
    points = _HOLD_POINTS[hold]
    degree = len(points) - 1
    A, b_tau, b_F = plant.A, plant.b_tau, plant.b_F
    n = len(A)
    Phi, Gam = zoh(A, b_tau[:, None], T)
    h = T / substeps
    # x' = A x + b_F v0, v_i' = v_(i+1) / h: v0(s) = sum_i e_i (s/h)^i / i!
    M = np.zeros((n + degree + 1, n + degree + 1))
    M[:n, :n], M[:n, n] = A, b_F
    for i in range(degree):
        M[n + i, n + i + 1] = 1.0 / h
    E = la.expm(M * h)
    Ph, G = E[:n, :n], E[:n, n:]
    taylor = points[:, None] ** np.arange(degree + 1) / [math.factorial(i)
                                                        for i in range(degree + 1)]
    per_substep = G @ np.linalg.inv(taylor)      # weights of the hold's points
    lead = int(-points[0])
    W = np.zeros((n, substeps + 1 + 2 * lead))
    power = np.eye(n)
    for j in range(substeps - 1, -1, -1):   # sub-step j contributes Ph^(m-1-j)
        W[:, j:j + degree + 1] += power @ per_substep
        power = power @ Ph
    return Discretisation(Phi, Gam[:, 0], W, substeps, lead)


def sample_states(plant: SampledPlant, T: float, torque: np.ndarray, force,
                  substeps: int = 10, hold: str = "cubic") -> np.ndarray:
    """The plant's states at the sample instants ``k T``, from rest, open loop.

    ``torque[k]`` is held over sample ``k`` (one value per sample); ``force(t)``
    drives the first estimated input, held as ``hold`` on a grid ``substeps``
    times finer than ``T`` (:func:`plant_discretisation`). Returns
    ``(len(torque), n_x)``.
    """
    torque = np.asarray(torque, float)
    step = plant_discretisation(plant, T, substeps, hold)
    return recurse(step.Phi, step.drive(force, T, len(torque)) + np.outer(torque, step.Gamma))


def simulate_log(model: Model, t, inputs: dict, steps: dict, input_noise: dict | None = None,
                 seed: int = 0, path: str = "<simulated>"):
    """What a bench would record from ``model``: a :class:`~rfsea_gen.logs.Log`.

    The plant (``x = [q; q']``, every input) is integrated exactly over each
    sample with the inputs held (zero-order hold); an input not in
    ``inputs`` is zero. ``input_noise`` maps known inputs to the intensity
    (unit^2 s) of white noise added to what the plant gets but not to what
    is logged; ``steps`` maps each measured coordinate or output to its
    sensor's step (the logged value is rounded to it).
    """
    from scipy import signal

    from .logs import Log

    t = np.asarray(t, dtype=float)
    T = float(t[1] - t[0])
    A, B, _ = model.plant_state_space()
    rng = np.random.default_rng(seed)
    drive = np.zeros((t.size, B.shape[1]))
    for name, values in inputs.items():
        drive[:, model.all_inputs.index(name)] = values
    for name, intensity in (input_noise or {}).items():
        drive[:, model.all_inputs.index(name)] += (np.sqrt(intensity / T)
                                                   * rng.standard_normal(t.size))
    Ad, Bd = zoh(A, B, T)
    C_y = measurement_matrix(model, model.outputs)
    _, y, _ = signal.dlsim((Ad, Bd, C_y, np.zeros((len(C_y), B.shape[1])), T), drive)
    columns = {name: np.asarray(values, dtype=float) for name, values in inputs.items()}
    y = quantise(y, np.array([steps[name] for name in model.outputs]))
    columns.update({name: y[:, j] for j, name in enumerate(model.outputs)})
    units = {"t": "s", **{name: "" for name in columns}}
    return Log(path, t, columns, units, T, 0.0)
