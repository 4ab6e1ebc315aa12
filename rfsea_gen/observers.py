"""External-force observers: the model-inverse EFO and the steady-state Kalman filter.

Both are designed from a numeric :class:`~rfsea_gen.model.Model` and the
topology's observer settings, for any topology. The Kalman filter exists
whenever the estimated inputs are detectable from the sensors: it is designed
on the part of the model that reaches them (:func:`observer_model`). The EFO
exists when its model inverse does; otherwise :func:`design` leaves it out
with a note (``Designs.efo`` None), since the sensors, not a setting, decide it.

EFO (the paper's (14)-(15))
    The reduced equations ``Z(s) q = F_k u_k + F_e u_e`` with
    ``Z(s) = M s^2 + C s + K`` are combined with a left annihilator ``W`` of
    the known-input columns, so that ``u_e = T Z(s) q`` with
    ``T = (W F_e)^+ W`` needs only measured signals (for the RFSEA this is
    ``F_ext = P_l^-1 x_l + P_s^-1 x_s``). ``q`` follows from the measured
    coordinates; the improper operator is made proper by the Q filter
    ``w_c^n / (s + w_c)^n``. Each measured signal runs through one copy of
    the Q filter whose states are the filtered signal and its derivatives;
    the estimate is a fixed combination of them.

    Discretisation: Tustin (bilinear). It maps the stable filter to a stable
    one and keeps the DC gain exactly; it does not alias the differentiating
    numerator, and at 25 Hz against 1 kHz its frequency warping is below
    0.3 %. Impulse invariance would scale the gain by the sample time and
    alias the inverse-plant term; zero-order hold assumes staircase inputs,
    which sampled positions are not, and adds half a sample of lag. The DC
    gain of the discrete EFO is checked against the continuous one.

Kalman filter (the paper's (35)-(37))
    The augmented model is discretised exactly with a zero-order hold on the
    inputs; continuous process noise is discretised exactly by Van Loan's
    method (as MATLAB's ``kalmd``). The gain comes from the discrete
    algebraic Riccati equation. The generated filter uses the *filtered*
    (current-estimate) gain ``M = P C' (C P C' + R)^-1``:
    ``update`` forms ``x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1])`` and
    ``predict`` forms ``x[k+1|k] = Ad x[k|k] + Bd u[k]``. The predictor gain
    that ``control.dlqe`` returns is ``Ad M``.
    Default covariances come from the sensors (a quantiser of step ``q`` has
    variance ``q^2/12``) and from the stated noise model (each estimated input
    a random walk; white noise on the known inputs). The covariances printed
    in the paper, (36)-(37), cannot be read reliably and, read literally,
    give a useless filter; they are not used.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from math import comb

import numpy as np
import scipy.linalg as la

from . import reduction
from .printing import state_combination
from .model import Model, held_static
from .errors import DesignError
from .topology import ObserverSpec, Topology

__all__ = [
    "KalmanDesign", "EFODesign", "Designs", "design", "design_kalman", "design_efo",
    "zoh", "van_loan", "tustin", "POLE_MARGIN", "NoInverse", "inverse_operator",
    "static_estimate_row", "observer_model",
]

#: Observer poles must lie inside a circle of radius 1 - POLE_MARGIN: a pole
#: closer to the unit circle makes an observer that forgets its errors over
#: thousands of samples and drifts with rounding.
POLE_MARGIN = 1e-3


@dataclass(frozen=True)
class KalmanDesign:
    """Steady-state Kalman filter in filtered (current-estimate) form.

    ``R`` is the discrete measurement covariance (per sample), ``Qd`` the
    exact discretisation of the continuous process-noise intensity ``W``
    (:func:`van_loan`).
    """

    sample_time: float
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    Qd: np.ndarray
    R: np.ndarray
    P: np.ndarray          # a-priori (predicted) error covariance
    M: np.ndarray          # filtered gain
    poles: np.ndarray      # eigenvalues of Ad (I - M C)
    W: np.ndarray | None = None   # continuous process-noise intensity that Qd discretises
    #: the filter's states: the observer model's (the full model's, or fewer
    #: when a reduction left some out, the estimated inputs always last),
    #: their units, the map back to the full model's augmented state
    #: (``x_full ~= basis @ x``) and one line per reduction step
    states: tuple = ()
    state_units: tuple = ()
    basis: np.ndarray | None = None
    notes: tuple = ()

    @property
    def predictor_gain(self) -> np.ndarray:
        return self.Ad @ self.M


@dataclass(frozen=True)
class EFODesign:
    """Model-inverse external-force observer with a Q filter, discretised by Tustin.

    One filter ``xi[k+1] = Af xi[k] + bf y_j[k]`` per measured signal ``j``,
    and ``u_e[k] = sum_j G[:, j, :] @ xi_j[k] + H[:, j] * y_j[k]``.
    """

    sample_time: float
    order: int
    cutoff_hz: float
    operator: np.ndarray   # (3, n_estimated, n_measured): s^0, s^1, s^2 coefficients
    Af: np.ndarray
    bf: np.ndarray
    G: np.ndarray          # (n_estimated, n_measured, order)
    H: np.ndarray          # (n_estimated, n_measured)
    dc_gain: np.ndarray    # continuous DC gain, (n_estimated, n_measured)
    poles: np.ndarray

    @property
    def static_row(self) -> np.ndarray:
        """``c`` with ``c @ y`` the static estimate of the first estimated input: the
        inverse model's ``s^0`` term (for a spring, the spring force ``K_s x_s``)."""
        return self.operator[0][0]


@dataclass(frozen=True)
class Designs:
    """The observers of one model: the Kalman filter always, the EFO when its
    model inverse exists.

    ``efo`` is None when the sensors do not determine the EFO's inverse (a
    structural property of the topology, not a wrong setting); ``omitted``
    then maps ``"efo"`` to the reason. ``notes`` has one line per thing left
    out (the EFO, states of the Kalman filter's model), for the user.
    ``static`` is the row ``c`` of the static estimate ``c @ y`` of the first
    estimated input (the inverse model's ``s^0`` term: for a spring, the
    spring force), None when the measured outputs do not determine it.
    """

    model: Model
    spec: ObserverSpec
    kalman: KalmanDesign
    efo: EFODesign | None
    notes: tuple = ()
    omitted: dict = field(default_factory=dict)
    static: np.ndarray | None = None
    #: the extended Kalman filter (:class:`~rfsea_gen.ekf.EKFDesign`) of a
    #: nonlinear model, None for a linear one (or when it cannot be made: then
    #: ``omitted["ekf"]`` says why)
    ekf: object | None = None

    @property
    def observers(self) -> tuple:
        """The observers that exist, of ``("kf", "efo", "ekf")``."""
        return ("kf",) + ("efo",) * (self.efo is not None) + ("ekf",) * (self.ekf is not None)

    @property
    def static_row(self) -> np.ndarray | None:
        """The static estimate's row (see the class docstring)."""
        return self.efo.static_row if self.efo is not None else self.static


def design(topology: Topology, model: Model, derivation=None) -> Designs:
    """Design the observers from a topology's ``[observer]`` section.

    The Kalman filter is designed whenever the estimated inputs are
    detectable, on the part of the model that reaches them
    (:func:`observer_model`). The EFO is designed when its model inverse
    exists; otherwise ``efo`` is None and a note says why. Given the
    ``derivation`` of a nonlinear model, the extended Kalman filter is
    designed too (:func:`rfsea_gen.ekf.design_ekf`), or left out with a note.

    Raises
    ------
    DesignError
        With the key of the setting that makes the design impossible.
    """
    spec = topology.observer
    if spec is None:
        raise DesignError(topology.path, "observer", "missing section: observer design needs "
                            "the sample time, the sensors and the noise model")
    fail = _failer(topology)
    _check_sample_time(model, spec, fail)
    linear = _linear_designs(topology, model, spec, fail)
    if derivation is None or derivation.linear:
        return linear
    from .ekf import NoEKF, design_ekf
    try:
        return dataclasses.replace(linear, ekf=design_ekf(derivation, model, spec, fail))
    except NoEKF as why:
        return dataclasses.replace(linear, notes=linear.notes + (f"no EKF: {why.message}",),
                                   omitted={**linear.omitted, "ekf": why.message})


def _linear_designs(topology: Topology, model: Model, spec, fail) -> Designs:
    """The Kalman filter and the EFO (see :func:`design`)."""
    kalman = design_kalman(model, spec, fail)
    inverse_model, notes = model, kalman.notes
    try:
        operator = inverse_operator(model)
    except NoInverse as why:
        reason = why.message
        inverse_model, note = _quasi_static_model(model, spec)
        try:
            operator = inverse_operator(inverse_model) if note else None
        except NoInverse:
            operator = None
        if operator is None:
            static = static_estimate_row(model)
            if static is None and note:
                static = static_estimate_row(inverse_model)
            return Designs(model, spec, kalman, None, notes=notes + (f"no EFO: {reason}",),
                           omitted={"efo": reason}, static=static)
        notes += (note,)
    efo = design_efo(inverse_model, spec, fail, operator)
    return Designs(model, spec, kalman, efo, notes=notes, static=efo.static_row)


def _quasi_static_model(model: Model, spec: ObserverSpec):
    """The model with the coordinates the residualised fast modes mostly move held
    quasi-statically (Guyan's static condensation), for the EFO's inverse, and a
    note; ``(model, None)`` when nothing is residualised or it cannot be done.

    With a stiff bar between a small flange and the link, the flange follows
    the link and the spring statically: the encoders of motor and flange then
    determine what the inverse model reads, though not every coordinate of the
    full model. The condensation is exact at DC, like the residualisation; a
    slave coordinate an input acts on would make the coordinates read the
    input, so then nothing is condensed.
    """
    independent = list(model.states[: model.n_dof])
    slaves = sorted({independent.index(m.coordinate) for m in reduction.fast_modes(model, spec)
                     if m.coordinate in independent})
    masters = [i for i in range(model.n_dof) if i not in slaves]
    if not slaves or not masters or getattr(model, "n_plant_states", 2 * model.n_dof) \
            != 2 * model.n_dof or np.any(model.forcing[slaves]):
        return model, None
    try:
        condensed = held_static(model, tuple(slaves))
    except np.linalg.LinAlgError:
        return model, None
    names = ", ".join(independent[i] for i in slaves)
    return condensed, (f"EFO: designed with ({names}) quasi-static, as the Kalman filter's "
                       "reduction holds it")


def observer_model(model: Model, spec: ObserverSpec) -> reduction.StateSpace:
    """The first-order model the Kalman filter is designed on: the reduction
    the sample rate calls for (:func:`rfsea_gen.reduction.observer_state_space`),
    then the part of it that reaches the estimated inputs
    (:func:`rfsea_gen.reduction.observable_part`). A state that part counts
    relative to a left-out one is named after the coordinate it equals, if
    any (a spring deflection under a torque sensor alone)."""
    ss = reduction.observer_state_space(model, spec)
    return reduction.observable_part(ss, named=_coordinate_rows(model, ss))


def _coordinate_rows(model: Model, ss) -> dict:
    """Each coordinate and its velocity (``<name>_dot``) as a row over ``ss``'s
    states (through its basis to the model's augmented state)."""
    rows = {}
    for name, row in zip(model.coordinates, model.embedding):
        for suffix, velocity in (("", False), ("_dot", True)):
            # (a velocity that reads a known input, through a first-order
            # coordinate's rate, is no combination of states: None)
            full = model.augmented_row(row, velocity)
            if full is not None:
                rows[name + suffix] = full @ ss.basis
    return rows


def _failer(topology):
    def fail(key, message):
        raise DesignError(topology.path, key, message)
    return fail


def _check_sample_time(model, spec, fail):
    # the observers are designed on the reduced model, whose modes above the
    # cut-off are residualised: only a mode the reduction keeps can be too fast
    # (with the automatic cut-off, a quarter of the sample rate, none is)
    reduced = reduction.observer_state_space(model, spec)
    eig = np.linalg.eigvals(reduced.A)
    fastest = float(np.max(np.abs(eig), initial=0.0))
    if fastest * spec.sample_time >= np.pi / 2:
        hz, limit = fastest / (2 * np.pi), reduction.AUTO_FRACTION / spec.sample_time
        fail("observer.reduce_above_hz", f"{spec.reduce_above_hz:g} Hz keeps the mode at "
                                         f"{hz:.4g} Hz, too fast for the sample time "
                                         f"{spec.sample_time:g} s: give at most {limit:.4g} Hz "
                                         f"(or leave the key out), or sample at least "
                                         f"{4 * hz:.4g} Hz")


# --------------------------------------------------------------------------- discretisation


def zoh(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation with a zero-order hold on the inputs: ``(Ad, Bd)``."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = la.expm(block * T)
    return E[:n, :n], E[:n, n:]


def van_loan(A: np.ndarray, W: np.ndarray, T: float) -> np.ndarray:
    """Exact discrete covariance of continuous white process noise of intensity ``W``."""
    n = A.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:], block[n:, n:] = -A, W, A.T
    E = la.expm(block * T)
    Qd = E[n:, n:].T @ E[:n, n:]
    return (Qd + Qd.T) / 2


def tustin(A, B, C, D, T):
    """Bilinear (Tustin) discretisation, in the form that keeps the state scale."""
    n = A.shape[0]
    left = np.eye(n) - A * T / 2
    Ad = np.linalg.solve(left, np.eye(n) + A * T / 2)
    Bd = np.linalg.solve(left, B) * T
    Cd = C @ np.linalg.inv(left)
    Dd = D + Cd @ B * T / 2
    return Ad, Bd, Cd, Dd


# --------------------------------------------------------------------------- Kalman filter


#: Largest magnitude of a covariance entry (process intensity or measurement
#: variance, in the states' units). The Riccati solver forms products of
#: covariances, so entries beyond 1e100 overflow double precision, or lose
#: every digit of the smaller ones; no sensor or disturbance is that noisy.
MAX_COVARIANCE = 1e100


def _bounded(X, key, fail):
    """``X``, refused when an entry overflowed or exceeds :data:`MAX_COVARIANCE`."""
    largest = float(np.max(np.abs(X), initial=0.0))
    if not np.all(np.isfinite(X)) or largest > MAX_COVARIANCE:
        fail(key, f"the noise covariance it makes is too large ({largest:.3g}, limit "
                  f"{MAX_COVARIANCE:g} in the states' units): give a realistic intensity")
    return X


def _covariances(model, spec: ObserverSpec, fail):
    """``(W, R)`` of an observer model (a :class:`~rfsea_gen.reduction.StateSpace`
    or a :class:`Model`). An explicit ``process`` intensity may be written for
    the observer model's states or for the full model's (it is then carried
    to the reduced states as the inputs are:
    :func:`rfsea_gen.reduction.reduced_process_noise`)."""
    n_x = model.A.shape[0]
    basis = getattr(model, "basis", None)
    with np.errstate(over="ignore", invalid="ignore"):   # refused by _bounded instead
        if spec.process is not None:
            W = np.array(spec.process)
            if basis is not None and W.shape == (basis.shape[0],) * 2 != (n_x, n_x):
                # carried to the reduced states as the inputs are (the reduction's
                # left inverse, not the basis's pseudo-inverse)
                W = reduction.reduced_process_noise(model, W)
            if W.shape != (n_x, n_x):
                fail("observer.noise.process", f"must be {n_x}x{n_x} (the states "
                                               f"{', '.join(model.states)})")
            _bounded(W, "observer.noise.process", fail)
        else:
            W = np.zeros((n_x, n_x))
            n_e = len(model.estimated)
            for k, name in enumerate(model.estimated):
                W[n_x - n_e + k, n_x - n_e + k] = _bounded(
                    np.array(spec.random_walk[name]), f"observer.noise.random_walk.{name}", fail)
            for j, name in enumerate(model.inputs):
                q = spec.input_noise.get(name, 0.0)
                W += _bounded(q * np.outer(model.B[:, j], model.B[:, j]),
                              f"observer.noise.input.{name}", fail)
        if spec.measurement is not None:
            R = np.array(spec.measurement)
            if R.shape != (len(model.outputs),) * 2:
                fail("observer.noise.measurement", f"must be {len(model.outputs)}x"
                                                   f"{len(model.outputs)} (the outputs)")
            _bounded(R, "observer.noise.measurement", fail)
        else:
            R = np.diag([spec.sensor_steps[name] ** 2 / 12 for name in model.outputs])
    _check_covariance(W, "observer.noise.process", "positive semidefinite", 0.0, fail)
    _check_covariance(R, "observer.noise.measurement", "positive definite", None, fail)
    return W, R


def _check_covariance(X, key, what, floor, fail):
    if not np.allclose(X, X.T, rtol=1e-12, atol=0):
        fail(key, "covariance must be symmetric")
    eig = np.linalg.eigvalsh(X)
    scale = max(abs(eig).max(), 1e-300)
    if (floor is None and eig.min() <= 1e-14 * scale) or eig.min() < -1e-12 * scale:
        fail(key, f"covariance is not {what} (smallest eigenvalue {eig.min():.3g})")


def _undetectable_mode(Ad, C, states):
    """Name of a mode that is not stable and not seen by C, or None.

    The mode is named by the state direction C cannot see (the null space of
    the PBH matrix ``[z I - Ad; C]``), not by an eigenvector of ``Ad``: with a
    repeated eigenvalue (two random walks, a rigid-body mode) an eigenvector
    is an arbitrary member of the eigenspace, while the invisible direction is
    unique (for a one-dimensional null space), e.g. the difference of two
    estimated inputs acting on the same coordinate.
    """
    n = Ad.shape[0]
    # balanced states: a deflection in metres beside a force in newtons would
    # otherwise make a weakly but truly visible direction look invisible
    scale = reduction._state_scales(Ad - np.eye(n), C)
    Ad, C = Ad * scale[None, :] / scale[:, None], C * scale[None, :]
    for lam in np.linalg.eigvals(Ad):
        if abs(lam) < 1 - 1e-9:
            continue
        pbh = np.vstack([lam * np.eye(n) - Ad, C])
        _, s, vh = np.linalg.svd(pbh)
        if s[-1] <= 1e-9 * s[0]:
            direction = state_combination(scale * vh[-1].conj(), states)
            return f"the mode at z = {lam.real:.6g}{lam.imag:+.3g}j, in the direction {direction},"
    return None


def design_kalman(model: Model, spec: ObserverSpec, fail) -> KalmanDesign:
    """Steady-state Kalman filter at ``spec.sample_time``, designed on
    :func:`observer_model` (the augmented model, less what does not reach
    the estimated inputs)."""
    T = spec.sample_time
    try:
        ss = observer_model(model, spec)
    except reduction.UndetectableError as err:
        fail("model.measured", f"the model is not detectable from "
                               f"({', '.join(model.outputs)}): {err}")
    Ad, Bd = zoh(ss.A, ss.B, T)
    W, R = _covariances(ss, spec, fail)
    Qd = van_loan(ss.A, W, T)
    C = ss.C
    held = held_inputs(ss, T)
    notes = _feedthrough_note(ss, held)
    if held:
        Ad, Bd, C, Qd, W, ss = _with_held_inputs(ss, held, Ad, Bd, C, Qd, W, model.units)
    mode = _undetectable_mode(Ad, C, ss.states)
    if mode:
        fail("model.measured", f"the model is not detectable from ({', '.join(model.outputs)}): "
                               f"{mode} is invisible to them")
    try:
        P = la.solve_discrete_are(Ad.T, C.T, Qd, R)
    except (np.linalg.LinAlgError, ValueError) as err:
        fail("observer.noise", f"the Riccati equation has no stabilising solution ({err}); "
                               "every unstable or marginal mode needs process noise")
    if not np.all(np.isfinite(P)):
        fail("observer.noise", f"the Riccati solution is not finite: the {len(Ad)}-state model "
                               f"is too ill-conditioned for the Riccati solve at {T:g} s "
                               "with these covariances")
    P = (P + P.T) / 2
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    closed = Ad @ (np.eye(len(Ad)) - M @ C)
    poles = np.linalg.eigvals(closed)
    radius = float(np.max(np.abs(poles)))
    if radius >= 1 - POLE_MARGIN:
        fail("observer.noise", _slow_pole(Ad, closed, P, ss.states, T))
    return KalmanDesign(T, Ad, Bd, C, Qd, R, P, M, poles, W=W, states=tuple(ss.states),
                        state_units=tuple(ss.state_units), basis=ss.basis,
                        notes=tuple(ss.notes) + notes)


def _feedthrough_note(ss, held) -> tuple:
    """A note when the filter leaves out a feedthrough too small to carry."""
    D = np.asarray(ss.D, dtype=float).copy()
    D[:, held] = 0.0
    if not D.size or not np.any(D):
        return ()
    i, j = np.unravel_index(int(np.argmax(np.abs(D))), D.shape)
    return (f"the filter leaves out the feedthrough of {ss.inputs[j]} into {ss.outputs[i]} "
            f"that the reduction makes ({abs(D[i, j]):.3g} per unit), below "
            f"{FEEDTHROUGH_FRACTION:g} of its response at a quarter of the sample rate",)


#: A known input's feedthrough ``D`` into the outputs is carried by the filter
#: (as a held-input state) when it is more than this fraction of that input's
#: response at a quarter of the sample rate; below it the filter leaves it out
#: and a note says how large it is. (A motor torque seen through a residualised
#: flange mode is a few 1e-6 of its response; a torque acting on the
#: residualised inertia itself is of the order of its whole response.)
FEEDTHROUGH_FRACTION = 1e-3


def held_inputs(ss, T: float) -> list:
    """Indices of the known inputs that ``ss`` feeds through to its outputs.

    A residualised fast mode follows the inputs quasi-statically, so the
    reduced outputs read them directly: ``y = C x + D u``. A sample
    ``y[k]`` then sees the input held since sample ``k - 1``.
    """
    D = np.asarray(ss.D, dtype=float)
    if not D.size or not np.any(D):
        return []
    w = np.pi / (2 * T)
    G = ss.C @ np.linalg.solve(1j * w * np.eye(ss.n_states) - ss.A, ss.B) + D
    scale = np.maximum(np.abs(G).max(axis=0), 1e-300)
    return [j for j in range(D.shape[1])
            if np.abs(D[:, j]).max() > FEEDTHROUGH_FRACTION * scale[j]]


def _with_held_inputs(ss, held, Ad, Bd, C, Qd, W, units):
    """The discrete model with a state ``<input>_held`` per fed-through known input,
    inserted before the estimated inputs: ``h[k+1] = u[k]`` and
    ``y[k] = C x[k] + D h[k]``, exact for inputs held over each sample (the
    sample ``y[k]`` is taken while ``u[k-1]`` is applied)."""
    k, at = len(held), ss.n_states - len(ss.estimated)

    def grow(X, axes):
        """``X`` with ``k`` zero rows/columns inserted at ``at`` along ``axes``."""
        for axis in axes:
            X = np.insert(X, [at] * k, 0.0, axis=axis)
        return X

    Ad_h, Qd_h, W_h = grow(Ad, (0, 1)), grow(Qd, (0, 1)), grow(W, (0, 1))
    Bd_h, C_h = grow(Bd, (0,)), grow(C, (1,))
    for i, j in enumerate(held):
        Bd_h[at + i, j] = 1.0
        C_h[:, at + i] = ss.D[:, j]
    names = tuple(f"{ss.inputs[j]}_held" for j in held)
    reach = np.abs(ss.D[:, held])
    fed = [y for i, y in enumerate(ss.outputs)
           if np.any(reach[i] > FEEDTHROUGH_FRACTION * reach.max(axis=0))]
    reduced = dataclasses.replace(
        ss, states=ss.states[:at] + names + ss.states[at:],
        state_units=ss.state_units[:at] + tuple(units.get(ss.inputs[j], "") for j in held)
        + ss.state_units[at:],
        basis=grow(ss.basis, (1,)),
        notes=tuple(ss.notes) + (f"the filter holds ({', '.join(ss.inputs[j] for j in held)}) "
                                 f"as the states ({', '.join(names)}): the reduction feeds "
                                 f"them through to ({', '.join(fed)}), and a sample sees "
                                 "the input held since the previous one",))
    return Ad_h, Bd_h, C_h, Qd_h, W_h, reduced


def _slow_pole(Ad, closed, P, states, T) -> str:
    """Why the Kalman filter is too slow: which mode, how slow, and what would help."""
    eig, vec = np.linalg.eig(closed)
    k = int(np.argmax(np.abs(eig)))
    z, v = eig[k], vec[:, k]
    radius = abs(z)
    hz = abs(np.angle(z)) / (2 * np.pi * T)
    mode = f"a mode at {hz:.4g} Hz" if hz > 0 else "a non-oscillating mode"
    # the states have different units: compare them in their own spreads
    spread = np.sqrt(np.maximum(np.diag(P), 1e-300))
    where = f"{mode}, mostly {states[int(np.argmax(np.abs(v) / spread))]}"
    open_loop = np.linalg.eigvals(Ad)
    own = abs(open_loop[int(np.argmin(np.abs(open_loop - z)))])
    if radius >= 1:
        why = ("it never forgets an error: the Riccati equation has no stabilising solution "
               "for it")
    elif 1 - radius < 2 * (1 - own):
        why = (f"it forgets an error in about {-1 / np.log(radius):.3g} samples, barely "
               "faster than the model's own decay: the process noise reaches it too weakly")
    else:
        why = (f"it forgets an error in about {-1 / np.log(radius):.3g} samples: the process "
               "noise reaching it is too weak for a faster correction")
    return (f"the Kalman filter's slowest pole has |z| = {radius:.9f} ({where}), not inside "
            f"1 - {POLE_MARGIN:g}; {why}. Give that mode process noise (a random walk or "
            "observer.noise.process) or more damping, or sample slower")


# --------------------------------------------------------------------------- EFO


def _left_annihilator(F_known, n):
    """Rows spanning the left null space of the known-input columns."""
    if F_known.shape[1] == 0:
        return np.eye(n)
    u, s, _ = np.linalg.svd(F_known)
    rank = int(np.sum(s > 1e-12 * max(s.max(), 1e-300)))
    return u[:, rank:].T


class NoInverse(Exception):
    """The EFO's model inverse does not exist for these sensors (a structural
    property of the topology): ``key`` and ``message`` say why."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key, self.message = key, message


def _measured_coordinates(model: Model) -> np.ndarray | None:
    """``Cq`` with ``y = Cq q`` (the measured outputs from the independent
    coordinates), None when an output is not a plain coordinate."""
    matrix = getattr(model, "measured_coordinates_matrix", None)
    if matrix is not None or hasattr(model, "measured_coordinates_matrix"):
        return matrix
    if not all(name in model.coordinates for name in model.outputs):
        return None
    return model.embedding[[model.coordinates.index(name) for name in model.outputs]]


def _position_outputs(model: Model) -> np.ndarray | None:
    """``Cq`` with ``y = Cq q`` when every output is a combination of the
    coordinates alone (an ``[outputs]`` torque sensor ``k*(q_g - q_l)``), else
    None (a velocity or feedthrough term)."""
    n = model.n_dof
    C = np.asarray(model.C, dtype=float)
    if C.shape[1] != 2 * n + len(model.estimated) or np.any(C[:, n:]) or np.any(model.D):
        return None
    return C[:, :n]


def _estimated_equation(model: Model) -> np.ndarray:
    """``T`` with ``u_e = T (M q'' + C q' + K q)``: the equations free of the known
    inputs, solved for the estimated ones (raises :class:`NoInverse`)."""
    known = [model.all_inputs.index(n) for n in model.inputs]
    estimated = [model.all_inputs.index(n) for n in model.estimated]
    W = _left_annihilator(model.forcing[:, known], model.n_dof)
    WF = W @ model.forcing[:, estimated]
    if WF.size == 0 or np.linalg.matrix_rank(WF) < len(estimated):
        raise NoInverse("inputs", "the EFO needs an equation that contains the estimated "
                                  "inputs but not the known ones; this topology has none")
    return np.linalg.pinv(WF) @ W


#: What the inverse model's s^0, s^1, s^2 terms need of the coordinates.
_DERIVATIVES = ("positions", "velocities", "accelerations")


def _through_outputs(rows: np.ndarray, Cq: np.ndarray, what: str, model: Model) -> np.ndarray:
    """``P`` with ``P @ Cq == rows`` (the combinations ``rows @ q`` read from the
    measured outputs), or :class:`NoInverse` naming the combination they miss."""
    P = rows @ np.linalg.pinv(Cq)
    missing = rows - P @ Cq
    scale = max(float(np.abs(rows).max(initial=0.0)), 1e-300)
    if np.abs(missing).max(initial=0.0) > 1e-9 * scale:
        k = int(np.argmax(np.abs(missing).max(axis=1)))
        coordinates = model.states[: model.n_dof]
        raise NoInverse("model.measured", f"the EFO needs the {what} of "
                                          f"{state_combination(rows[k], coordinates)}, which the "
                                          f"measured outputs ({', '.join(model.outputs)}) do "
                                          "not determine")
    return P


def inverse_operator(model: Model) -> np.ndarray:
    """Coefficients ``P_k`` of ``u_e = sum_k P_k s^k y``, k = 0, 1, 2.

    The inverse exists when each of ``T K``, ``T C``, ``T M`` (``u_e = T Z(s)
    q``) is a combination of the measured outputs' rows ``Cq``: the measured
    coordinates need not determine every coordinate, only what the inverse
    model reads of them.

    Raises
    ------
    NoInverse
        When the topology has no equation free of the known inputs, an output
        is not a plain coordinate, or the outputs miss a combination the
        inverse needs.
    """
    T = _estimated_equation(model)
    Cq = _measured_coordinates(model)
    if Cq is None:
        Cq = _position_outputs(model)
    if Cq is None:
        raise NoInverse("model.measured", "the EFO needs outputs that read positions only; "
                                          f"({', '.join(model.outputs)}) read velocities or "
                                          "inputs too")
    operator = np.array([_through_outputs(T @ K, Cq, what, model) for K, what in
                         zip((model.stiffness, model.damping, model.mass), _DERIVATIVES)])
    if not np.any(operator):
        raise NoInverse("model.measured", "the measured coordinates carry no information "
                                          "about the estimated inputs")
    return operator


def _inverse_operator(model: Model, fail):
    """:func:`inverse_operator`, its refusal as ``fail``'s error."""
    try:
        return inverse_operator(model)
    except NoInverse as why:
        fail(why.key, why.message)


def static_estimate_row(model: Model) -> np.ndarray | None:
    """The static estimate's row without an EFO: ``c`` with ``c @ y = (T K q)[0]``,
    the inverse model's ``s^0`` term, when the measured outputs determine it
    (a torque sensor alone gives the spring force), else None."""
    try:
        T = _estimated_equation(model)
        Cq = _measured_coordinates(model)
        if Cq is None:
            Cq = _position_outputs(model)
        if Cq is None:
            return None
        return _through_outputs((T @ model.stiffness)[:1], Cq, _DERIVATIVES[0], model)[0]
    except NoInverse:
        return None


def _q_filter(order, wc):
    """Q(s) = wc^n/(s+wc)^n with states [y_f, y_f', ...]; outputs y_f ... y_f^(n)."""
    A = np.zeros((order, order))
    A[:-1, 1:] = np.eye(order - 1)
    A[-1, :] = [-comb(order, k) * wc ** (order - k) for k in range(order)]
    b = np.zeros((order, 1))
    b[-1, 0] = wc**order
    C = np.vstack([np.eye(order), A[-1:, :]])
    D = np.zeros((order + 1, 1))
    D[-1, 0] = wc**order
    return A, b, C, D


def design_efo(model: Model, spec: ObserverSpec, fail, operator=None) -> EFODesign:
    """Model-inverse EFO, Q-filtered and discretised by Tustin.

    ``operator`` is :func:`inverse_operator`'s (computed here when None; its
    refusal is then ``fail``'s error). A Q filter or cut-off the inverse
    cannot have is always refused: those are the file's settings.
    """
    if operator is None:
        operator = _inverse_operator(model, fail)
    if not np.any(operator):
        fail("model.measured", "the measured coordinates carry no information about the "
                               "estimated inputs")
    degree = max(k for k in range(3) if np.any(operator[k] != 0))
    if spec.q_order < degree:
        fail("observer.q_filter.order", f"a Q filter of order {spec.q_order} leaves the EFO "
                                        f"improper: the inverse model has degree {degree} in s")
    wc = 2 * np.pi * spec.q_cutoff_hz
    A, b, C, D = _q_filter(spec.q_order, wc)
    Af, bf, Cf, Df = tustin(A, b, C, D, spec.sample_time)
    n_e, n_y = operator.shape[1:]
    weights = np.zeros((n_e, n_y, spec.q_order + 1))
    weights[:, :, : degree + 1] = np.moveaxis(operator[: degree + 1], 0, -1)
    G = weights @ Cf
    H = (weights @ Df)[..., 0]
    dc_continuous = operator[0]
    dc_discrete = (G @ np.linalg.solve(np.eye(spec.q_order) - Af, bf))[..., 0] + H
    scale = max(np.abs(dc_continuous).max(), 1e-300)
    if np.abs(dc_discrete - dc_continuous).max() > 1e-9 * scale:
        fail("observer.q_filter", "the discrete EFO's DC gain differs from the continuous one")
    poles = np.linalg.eigvals(Af)
    if np.max(np.abs(poles)) >= 1 - POLE_MARGIN:
        fail("observer.q_filter.cutoff_hz", f"{spec.q_cutoff_hz:g} Hz puts the EFO's poles at "
                                            f"|z| = {np.max(np.abs(poles)):.6f}, not inside "
                                            f"1 - {POLE_MARGIN:g}: raise the cut-off")
    return EFODesign(spec.sample_time, spec.q_order, spec.q_cutoff_hz, operator, Af, bf[:, 0],
                     G, H, dc_continuous, poles)
