"""Extended Kalman filter for a nonlinear model, built with CasADi.

The filter's model is the derivation's own nonlinear augmented dynamics
``x' = f(x, u)`` (:func:`rfsea_gen.numeric.dynamics`: the reduced equations
of motion, the estimated inputs as random walks) and its measurements
``y = h(x)``, in absolute coordinates (not deviations from an operating
point): the inputs it is given and the force it returns are the actuator's
own.

Discretisation
    Classic fourth-order Runge-Kutta over ``substeps`` equal sub-steps per
    sample, the known inputs held (:func:`rk4`). ``substeps`` keeps
    ``h |lambda| <= RK4_REACH`` for the fastest mode of the linearisation at
    the start point: RK4's error per sub-step is then about
    ``(h lambda)^5 / 120``, a few 1e-4 of the motion of that mode and far
    less for the slower ones.

Jacobians
    ``F = d phi / d x`` of the discrete step and ``H = d h / d x`` by CasADi's
    algorithmic differentiation of the same expression graph (exact for the
    discrete map the filter propagates, not a finite difference).

Covariances
    Process noise: the file's ``[observer.noise]``, as for the linear Kalman
    filter (:func:`rfsea_gen.observers.design` of the same file), for the full
    model, discretised by Van Loan's method at the start point; it is
    constant. Measurement noise: the same ``R``, whitened once
    (``R = L L'``) so that the update processes one scalar measurement at a
    time, in Joseph form::

        s = h P h' + 1,  k = P h' / s,  x += k e,
        P = (I - k h) P (I - k h)' + k k'

    which keeps ``P`` positive semidefinite under rounding; the linearisation
    of every scalar is the one at the predicted state, so the sequence equals
    the batch update. ``P`` is stored as its upper triangle (row by row,
    :func:`packed_pairs`): symmetric by construction.

Start
    At the operating point (the origin without one) at rest, its holding
    inputs applied, with the steady-state a-priori covariance of the
    linearised filter there (the discrete Riccati equation of ``F``, ``H``).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import ceil

import casadi as ca
import numpy as np
import scipy.linalg as la

__all__ = ["EKFDesign", "NoEKF", "design_ekf", "rk4", "packed_pairs", "pack", "unpack",
           "RK4_REACH", "MAX_SUBSTEPS"]

#: Largest ``h |lambda|`` of a sub-step for the fastest mode (RK4 is stable up
#: to about 2.8; at 0.5 its error per sub-step is ``0.5^5/120 = 2.6e-4`` of that
#: mode's motion).
RK4_REACH = 0.5
#: More sub-steps than this per sample: the model's fastest mode is too fast
#: for the sample rate (the generated step would be mostly that mode).
MAX_SUBSTEPS = 32


class NoEKF(Exception):
    """The extended Kalman filter cannot be made for this model: ``message`` says why."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


@dataclass(frozen=True)
class EKFDesign:
    """An extended Kalman filter (see the module docstring).

    ``predict(x, P, u) -> (x_next, P_next)`` and ``update(x, P, y) ->
    (x_filtered, P_filtered)`` are CasADi ``SX`` functions with ``P`` packed
    (:func:`pack`); ``step(x, P, u, y) -> (x_next, P_next, estimate)`` is
    update then predict, returning the filtered estimate of the first
    estimated input.
    """

    sample_time: float
    substeps: int
    states: tuple
    state_units: tuple
    inputs: tuple
    outputs: tuple
    estimated: tuple
    x0: np.ndarray          # the start: the operating point at rest
    u0: np.ndarray          # the known inputs that hold it
    y0: np.ndarray          # the measured signals there
    P0: np.ndarray          # the start's a-priori covariance (full, symmetric)
    F0: np.ndarray          # d phi / d x at the start
    H0: np.ndarray          # d h / d x at the start
    Qd: np.ndarray
    R: np.ndarray
    fastest_hz: float       # the fastest mode at the start, that sets the sub-steps
    predict: ca.Function
    update: ca.Function
    step: ca.Function

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def estimate_index(self) -> int:
        """The state of the first estimated input."""
        return self.n - len(self.estimated)

    @property
    def gain0(self) -> np.ndarray:
        """The filtered gain of the linearised filter at the start."""
        S = self.H0 @ self.P0 @ self.H0.T + self.R
        return self.P0 @ self.H0.T @ np.linalg.inv(S)

    def run(self, u: np.ndarray, y: np.ndarray, x=None, P=None) -> np.ndarray:
        """The filtered estimates of the estimated inputs over a log (``u`` and
        ``y`` one sample per row, absolute values), from the start or ``x``, ``P``."""
        x = self.x0 if x is None else np.asarray(x, dtype=float)
        p = pack(self.P0 if P is None else P)
        u = np.asarray(u, dtype=float).reshape(len(y), -1)
        out = np.empty((len(y), len(self.estimated)))
        for k in range(len(y)):
            xf, pf = self.update(x, p, y[k])
            out[k] = np.asarray(xf).ravel()[self.estimate_index:]
            x, p = self.predict(xf, pf, u[k])
        return out


def packed_pairs(n: int) -> list:
    """The ``(i, j)`` of the stored covariance entries, ``i <= j``, row by row."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def pack(P) -> np.ndarray:
    """The stored (upper-triangle) entries of a symmetric ``P``."""
    P = np.asarray(P, dtype=float)
    return np.array([P[i, j] for i, j in packed_pairs(P.shape[0])])


def unpack(p, n: int):
    """The symmetric matrix of stored entries ``p`` (numbers or CasADi)."""
    if isinstance(p, (ca.SX, ca.MX)):
        P = ca.SX.zeros(n, n) if isinstance(p, ca.SX) else ca.MX.zeros(n, n)
    else:
        P = np.zeros((n, n))
    for k, (i, j) in enumerate(packed_pairs(n)):
        P[i, j] = p[k]
        P[j, i] = p[k]
    return P


def _pack_sx(P, n):
    # dense: every stored entry is written, a structural zero as a zero
    return ca.densify(ca.vertcat(*[P[i, j] for i, j in packed_pairs(n)]))


def rk4(f, x, u, T: float, substeps: int):
    """``x`` after ``T`` by ``substeps`` classic Runge-Kutta steps of ``x' = f(x, u)``."""
    h = T / substeps
    for _ in range(substeps):
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def design_ekf(derivation, model, spec, fail) -> EKFDesign:
    """The extended Kalman filter of ``derivation`` at the file's values.

    ``model`` is its numeric model (the linearisation at the operating point,
    whose process and measurement noise the filter takes), ``spec`` the
    ``[observer]`` settings, ``fail(key, message)`` raises a file's error.

    The sub-steps are chosen for the fastest mode of the linearisation at the
    start: a model that stiffens away from it (a hardening spring) may need
    more where it swings; give a shorter sample time then.

    Raises
    ------
    NoEKF
        When the model has coordinates without inertia (no acceleration to
        integrate), has no stabilising Riccati solution at its start point,
        has a mode too fast for the sample rate, process noise written for
        other states, or an operation or constant the generated code cannot
        spell.
    """
    from . import numeric
    from .model import massless_coordinates
    from .plant import operating_state
    from .observers import _covariances, van_loan

    d = derivation
    massless = massless_coordinates(d)
    if massless:
        names = ", ".join(d.independent_coordinates[i].name for i in massless)
        have = "has" if len(massless) == 1 else "have"
        raise NoEKF(f"({names}) {have} no inertia, so the full equations give no acceleration "
                    "for the extended Kalman filter to integrate (the Kalman filter and the EFO "
                    "condense it); give it a mass to have an EKF")
    dynamics = numeric.dynamics(d)
    T = spec.sample_time
    values = [p.value for p in d.topology.parameters]
    n, m = len(d.states), len(d.inputs)
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
    xdot = dynamics(x, u, values)
    y = numeric.outputs(d)(x, values)
    x0, u0 = operating_state(d, augmented=True)
    A0 = _evaluate(ca.jacobian(xdot, x), x, u, x0, u0)
    substeps, fastest_hz = _substeps(A0, T)
    if substeps > MAX_SUBSTEPS:
        raise NoEKF(f"the mode at {fastest_hz:.4g} Hz needs {substeps} Runge-Kutta sub-steps "
                    f"per sample of {T:g} s (at most {MAX_SUBSTEPS}): sample faster")
    f = ca.Function("f", [x, u], [xdot])
    phi = rk4(f, x, u, T, substeps)
    F, H = ca.jacobian(phi, x), ca.jacobian(y, x)
    F0, H0 = _evaluate(F, x, u, x0, u0), _evaluate(H, x, u, x0, u0)
    y0 = _evaluate(y, x, u, x0, u0).ravel()
    W, R = _covariances(model, spec, fail)
    if W.shape != (n, n):
        raise NoEKF(f"the process noise is written for {W.shape[0]} states, the extended "
                    f"Kalman filter has {n}")
    Qd = van_loan(A0, W, T)
    P0 = _steady_covariance(F0, H0, Qd, R, model.outputs)
    predict, update, step = _functions(x, u, phi, F, y, H, Qd, R, n, len(d.estimated))
    _check_printable(predict, update)
    return EKFDesign(T, substeps, tuple(d.states), tuple(d.state_units), tuple(d.inputs),
                     tuple(d.outputs), tuple(d.estimated), x0, u0, y0, P0, F0, H0, Qd, R,
                     fastest_hz, predict, update, step)


def _check_printable(*functions) -> None:
    """:class:`NoEKF` unless the generated code can spell every instruction and
    constant of ``functions`` (in float too)."""
    from .instructions import operation_names, programme, unsupported

    missing = set().union(*(unsupported(f) for f in functions))
    if missing:
        raise NoEKF(f"the model's equations use CasADi operations "
                    f"({', '.join(operation_names(missing))}) that the generated code cannot "
                    "spell")
    for f in functions:
        try:
            programme(f)
        except ValueError as err:      # a constant beyond single precision
            raise NoEKF(f"{err} in {f.name()}: the float build could not hold it") from None


def _substeps(A0, T: float) -> tuple[int, float]:
    """The RK4 sub-steps per sample for the fastest mode of ``A0``, and its frequency
    in Hz (see :data:`RK4_REACH`)."""
    rate = float(np.max(np.abs(np.linalg.eigvals(A0)), initial=0.0))
    return max(1, ceil(T * rate / RK4_REACH)), rate / (2 * np.pi)


def _evaluate(expression, x, u, x0, u0) -> np.ndarray:
    return np.array(ca.Function("e", [x, u], [expression])(x0, u0), dtype=float)


def _steady_covariance(F0, H0, Qd, R, outputs) -> np.ndarray:
    """The linearised filter's steady a-priori covariance at the start."""
    try:
        P = la.solve_discrete_are(F0.T, H0.T, Qd, R)
    except (np.linalg.LinAlgError, ValueError):
        P = None
    if P is None or not np.all(np.isfinite(P)):
        raise NoEKF(f"the model linearised at its start point has no stabilising Riccati "
                    f"solution with ({', '.join(outputs)}) measured: a mode they do not "
                    "see, or one the process noise does not reach, would make the extended "
                    "Kalman filter's covariance grow without bound")
    return (P + P.T) / 2


def _functions(x, u, phi, F, y, H, Qd, R, n, n_estimated):
    """The CasADi predict, update and step functions (packed covariances)."""
    p = ca.SX.sym("P", n * (n + 1) // 2)
    P = unpack(p, n)
    P_next = F @ P @ F.T + ca.DM(Qd)
    predict = ca.Function("ekf_predict", [x, p, u], [ca.densify(phi), _pack_sx(P_next, n)],
                          ["x", "P", "u"], ["x_next", "P_next"])
    meas = ca.SX.sym("y", y.shape[0])
    # whitened: R = L L', e = L^-1 (y - h(x)), rows L^-1 H, unit variances
    L_inv = np.linalg.inv(np.linalg.cholesky(R))
    e = ca.DM(L_inv) @ (meas - y)
    rows = ca.DM(L_inv) @ H
    xf, Pf = x, P
    for j in range(y.shape[0]):
        row = rows[j, :]
        # the residual of scalar j at the state the previous scalars corrected,
        # linearised at the prediction: the batch update, one scalar at a time
        innovation = e[j] - row @ (xf - x)
        PhT = Pf @ row.T
        gain = PhT / (row @ PhT + 1)
        xf = xf + gain * innovation
        I_KH = ca.DM.eye(n) - gain @ row
        Pf = I_KH @ Pf @ I_KH.T + gain @ gain.T
    update = ca.Function("ekf_update", [x, p, meas], [ca.densify(xf), _pack_sx(Pf, n)],
                         ["x", "P", "y"], ["x_filtered", "P_filtered"])
    xn, pn = predict(xf, _pack_sx(Pf, n), u)
    step = ca.Function("ekf_step", [x, p, u, meas], [xn, pn, ca.densify(xf[n - n_estimated])],
                       ["x", "P", "u", "y"], ["x_next", "P_next", "estimate"])
    return predict, update, step
