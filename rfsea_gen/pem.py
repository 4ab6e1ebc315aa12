"""Identify model parameters from a time-domain log by the prediction-error method.

A log (:mod:`rfsea_gen.logs`) holds, at a fixed sample time, the known
inputs (the motor torque), the measured coordinates (the encoders) and
perhaps a load cell. :func:`identify_log` fits the chosen parameters so that
the one-step-ahead predictions of a Kalman filter built from the model
explain the measurements best: it minimises the filter's innovations.

The predictor
    For parameter values ``theta`` the numeric model
    (:func:`~rfsea_gen.model.numeric_model`) is discretised exactly at the
    log's sample time (zero-order hold on the inputs, Van Loan for the
    noise), and the steady-state Kalman filter is designed on it with the
    file's sensors and noise settings by the observers' own
    :func:`~rfsea_gen.observers.design_kalman`: measurement covariance from
    the encoder steps, process noise from ``[observer.noise.input]`` (the
    unrecorded torque noise) entering through the inputs' columns.

    It is the filter of the *plant*, ``x = [q; q']``, not of the augmented
    model whose external force is a random-walk state. The file's random
    walk is an observer tuning: fast enough (1e3 N^2/s in the shipped
    files) to track the forces the firmware must see, so in a fit it lets
    the filter explain any motion of the load as force. Measured on a 20 s
    chirp of the unlumped RFSEA, the augmented filter left M_l 4 % off (7
    of its standard errors) and B_s 16 % off, with standard errors of 5-9 %
    on B_l and B_s; the plant's filter recovers all six within 0.2 %.
    What a log's unrecorded external force usually is instead, a hand, a
    cable or gravity on a bench, is a constant: each estimated input not in
    the log is an unknown constant, solved for with the initial state (see
    below). A logged estimated input (a load-cell column named after it)
    is a known input on its column of the model. The filter is designed
    with those forces as further, noiseless inputs, so it goes through the
    observers' reductions like any filter (an unobservable rigid body left
    out, a fast mode residualised): the initial state and the innovations
    live on the filter's own states (``KalmanDesign.states``), fewer than the
    plant's when a reduction applies. (A locked load's reaction
    force is neither: log it as the estimated input, or describe the locked
    actuator in its own topology.)

The innovations
    With the predictor gain ``K`` the filter ``s[k+1] = Ad s + Bd u + K e``,
    ``e = y - C s - D u`` is the linear time-invariant system
    ``s[k+1] = F s + G w``, ``e = -C s + J w`` with ``F = Ad - K C`` and
    ``w = [u; y]``. It is evaluated in blocks (:func:`lti_response`): the
    response within a block is one matrix product with the block Toeplitz
    matrix of its Markov parameters, and only the block boundaries recur, so
    a 20 s log at 1 kHz costs a few milliseconds and no Python call per
    sample. The initial state is not guessed: the innovations are affine in
    it and in the constant external forces, and both are solved for by
    linear least squares at every evaluation (variable projection), so
    there is no start-up transient to discard.

The residual
    The innovations whitened by their covariance ``S = C P C' + R``
    (``L^-1 e`` with ``S = L L'``), times ``(det S / det S0)^(1/(2 n_y))``
    with ``S0`` at the starting values. Minimising the sum of squares of
    that residual maximises the Gaussian likelihood of the innovations with
    the file's noise intensities known up to one common factor (the factor
    concentrated out): a fit cannot lower it by inflating ``S`` (in a trial
    with the augmented filter, a fit without the factor ran off to a
    singular point), and the file's noise levels need only be right in
    proportion. The noise itself is not fitted. The fit is :func:`rfsea_gen.identify.fit_parameters`: least
    squares in log-parameters, standard errors from the Jacobian, as for the
    FRF fit. The reported residual is the RMS of the whitened innovations:
    about 1 when the model and the file's noise settings fit the log.

Alignment: row ``k`` of the log holds the measurements sampled at ``t[k]``
and the input applied (held) from ``t[k]`` to ``t[k+1]``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .errors import DataError, DesignError
from .identify import Identification, _fitted, estimate_lines, fit_parameters
from .lagrange import Derivation
from .model import Model, numeric_model
from .observers import design_kalman

__all__ = ["Predictor", "identify_log", "log_lines", "lti_response", "BLOCK",
           "JITTER_TOLERANCE", "TOLERANCE"]

#: Samples per block of :func:`lti_response`.
BLOCK = 64
#: The most multiply-adds in one matrix product of :func:`_product`: below
#: OpenBLAS's threshold for using its threads (65536 * 4 for a matrix product,
#: 2304 * 4 for a matrix-vector one).
SERIAL_PRODUCT = 200_000
SERIAL_VECTOR = 9_000
#: ``least_squares``' tolerances: a relative change of the sum of squares of
#: 1e-8 is a ten-thousandth of one unit (one standard deviation's worth) for
#: a log of 10^4 samples: far below what the data resolve.
TOLERANCE = 1e-8
#: Ridge of the initial-state least squares (relative to unit-scaled columns).
RIDGE = 1e-10
#: Largest jitter of the log's sample times (a fraction of the sample time)
#: that the fit accepts: it assumes equally spaced samples.
JITTER_TOLERANCE = 0.05


# --------------------------------------------------------------------------- LTI response


def _product(a, b):
    """``a @ b`` in chunks of rows of ``a``, each small enough that OpenBLAS keeps
    to one thread. Here the products are many and mid-sized, and on a loaded
    two-core machine waking the BLAS threads costs ten times what they save:
    worse, it slows every small LAPACK call after it (the Kalman design)."""
    a, b = np.asarray(a), np.asarray(b)
    work = a.shape[1] * (b.shape[1] if b.ndim == 2 else 1)
    rows = max(1, (SERIAL_PRODUCT if b.ndim == 2 else SERIAL_VECTOR) // max(work, 1))
    if rows >= a.shape[0]:
        return a @ b
    return np.concatenate([a[i:i + rows] @ b for i in range(0, a.shape[0], rows)])


def _gram(a, b):
    """``(a' a, a' b)`` summed over chunks of rows (see :func:`_product`)."""
    both = np.column_stack([a, b])
    n = both.shape[1]
    rows = max(1, SERIAL_PRODUCT // (n * n))
    gram = sum(both[i:i + rows].T @ both[i:i + rows] for i in range(0, len(both), rows))
    return gram[:-1, :-1], gram[:-1, -1]


def lti_response(F, G, H, J, w, free=False):
    """The response ``z[k] = H x[k] + J w[k]``, ``x[k+1] = F x[k] + G w[k]``, ``x[0] = 0``.

    ``w`` is ``(N, n_w)``; returns ``z`` as ``(N, n_z)`` and, with ``free``,
    also ``O`` of shape ``(N, n_z, n_x)`` with ``O[k] = H F^k``: the response
    to an initial state ``x0`` is then ``z + O @ x0``.

    Blocks of :data:`BLOCK` samples: within a block the forced response is
    one product with the block Toeplitz matrix of the Markov parameters
    ``J, H G, H F G, ...``; the state recurs only from block to block. Exact
    (to rounding) for any ``F``; meant for a stable one.
    """
    w = np.asarray(w, dtype=float)
    N, n_w = w.shape
    n, n_z = F.shape[0], H.shape[0]
    L = min(BLOCK, N)
    nb = -(-N // L)
    P = np.empty((L, n, n))                      # F^0 ... F^(L-1)
    P[0] = np.eye(n)
    for i in range(1, L):
        P[i] = P[i - 1] @ F
    FL = P[-1] @ F
    HP = H @ P                                   # (L, n_z, n): H F^i
    markov = np.concatenate([J[None], HP[:-1] @ G])   # (L, n_z, n_w): J, HG, HFG, ...
    lag = np.arange(L)[:, None] - np.arange(L)[None, :]
    T = np.where((lag >= 0)[..., None, None], markov[np.maximum(lag, 0)], 0.0)
    T = T.transpose(0, 2, 1, 3).reshape(L * n_z, L * n_w)
    R = (P[::-1] @ G).transpose(1, 0, 2).reshape(n, L * n_w)   # [F^(L-1) G, ..., G]
    blocks = np.zeros((nb * L, n_w))
    blocks[:N] = w
    blocks = blocks.reshape(nb, L * n_w)
    forced = _product(blocks, T.T)               # (nb, L n_z)
    pushed = _product(blocks, R.T)               # (nb, n): each block's own effect on the next
    X = np.empty((nb, n))                        # the state at each block's start
    X[0] = 0.0
    for b in range(1, nb):
        X[b] = FL @ X[b - 1] + pushed[b - 1]
    HP2 = HP.reshape(L * n_z, n)
    z = (forced + _product(X, HP2.T)).reshape(nb * L, n_z)
    if not free:
        return z[:N]
    powers = np.empty((nb, n, n))                # F^(bL)
    powers[0] = np.eye(n)
    for b in range(1, nb):
        powers[b] = FL @ powers[b - 1]
    O = (HP2 @ powers).reshape(nb * L, n_z, n)
    return z[:N], O[:N]


# --------------------------------------------------------------------------- predictor


class Predictor:
    """The Kalman filter's innovations on one log, as a function of the parameter values.

    Parameters
    ----------
    derivation : Derivation
        The topology, with its ``[observer]`` noise settings and sensors.
    log : rfsea_gen.logs.Log
        Must hold every known input and every measured coordinate by the
        topology's names (SI units); a column named after an estimated input
        is taken as its measurement (a load cell).

    Raises
    ------
    DataError
        At the log: a missing column, a missing sample, uneven sampling, or
        inputs that carry no excitation.
    DesignError
        At the topology: no ``[observer]`` section, or a Kalman filter the
        noise settings cannot give at the log's sample time.
    """

    def __init__(self, derivation: Derivation, log):
        top = derivation.topology
        if top.observer is None:
            raise DesignError(top.path, "observer", "missing section: the prediction-error "
                              "fit needs the sensors and the noise model of the Kalman filter")
        self.derivation, self.log = derivation, log
        self.inputs = tuple(derivation.inputs)
        self.logged = tuple(u for u in derivation.estimated if u in log.columns)
        self.constant = tuple(u for u in derivation.estimated if u not in self.logged)
        self.outputs = tuple(derivation.outputs)
        if log.jitter > JITTER_TOLERANCE:
            raise DataError(log.path, "column t", f"the samples are not evenly spaced (jitter "
                            f"{log.jitter:.3g} of the sample time {log.sample_time:.6g} s, "
                            f"above {JITTER_TOLERANCE:g}): the fit needs one sample time")
        columns = {}
        for name in (*self.inputs, *self.logged, *self.outputs):
            values = log.column(name)
            missing = np.flatnonzero(~np.isfinite(values))
            if missing.size:
                raise DataError(log.path, f"column {name}", f"sample {missing[0] + 1} (t = "
                                f"{log.t[missing[0]]:g} s) is missing: the fit needs every "
                                "sample of the inputs and measurements")
            columns[name] = values
        excited = [n for n in (*self.inputs, *self.logged) if np.ptp(columns[n]) > 0]
        if not excited:
            named = ", ".join((*self.inputs, *self.logged)) or "no input"
            raise DataError(log.path, f"column {named}", "is constant: the log carries no "
                            "excitation, so the data do not determine the parameters (record "
                            "a chirp or a PRBS)")
        self.w = np.column_stack([columns[n] for n in (*self.inputs, *self.logged,
                                                       *self.outputs)])
        spec = top.observer
        if spec.process is not None:  # the plant's block of the augmented model's
            n = numeric_model(derivation).n_plant_states
            spec = dataclasses.replace(spec, process=tuple(tuple(row[:n])
                                                           for row in spec.process[:n]))
        elif not any(spec.input_noise.get(u, 0.0) > 0 for u in self.inputs):
            raise DesignError(top.path, "observer.noise.input", "the prediction-error fit "
                              "needs the intensity of the unrecorded noise on the known inputs "
                              f"({', '.join(self.inputs) or 'none'}): without it the Kalman "
                              "filter is a plain simulation, which drifts")
        self.spec = dataclasses.replace(spec, sample_time=log.sample_time)
        self._symbols = [p.symbol for p in top.parameters]
        self.reference = None

    def model(self, values) -> Model:
        """The numeric model at ``values`` (every parameter, in the topology's order)."""
        return numeric_model(self.derivation, dict(zip(self._symbols, values)))

    def innovations(self, values, fail=None):
        """``(e, L)``: the whitened innovations ``(N, n_y)`` from the best initial
        state and constant external force, and the Cholesky factor ``L`` of their
        steady covariance ``S = L L'`` (the innovations are ``e @ L.T``), at
        ``values``. ``fail(key, message)`` is what a failed filter design calls
        (default: raise :class:`DesignError`)."""
        m = self.model(values)
        if fail is None:
            def fail(key, message):
                raise DesignError(self.derivation.topology.path, key, message)
        kf, Bd, Bf, D = self._filter(m, fail)
        n = kf.Ad.shape[0]
        K = kf.Ad @ kf.M
        C = kf.C
        F = kf.Ad - K @ C
        n_y, n_l = len(self.outputs), len(self.logged)
        S = C @ kf.P @ C.T + kf.R
        chol = np.linalg.cholesky(S)
        whiten = np.linalg.inv(chol)
        H = -whiten @ C
        # the whitened innovations, and their responses to the initial state and to a
        # constant unlogged external force: both fitted by linear least squares
        G = np.hstack([Bd - K @ D, Bf[:, :n_l], K])
        J = whiten @ np.hstack([-D, np.zeros((n_y, n_l)), np.eye(n_y)])
        e, O = lti_response(F, G, H, J, self.w, free=True)
        regressors = O.reshape(-1, n)
        if self.constant:
            Z = lti_response(F, Bf[:, n_l:], H, np.zeros((n_y, len(self.constant))),
                             np.ones((len(e), len(self.constant))))
            regressors = np.hstack([regressors, Z.reshape(-1, len(self.constant))])
        aa, ab = _gram(regressors, -e.ravel())
        scale = np.maximum(np.sqrt(np.diag(aa)), 1e-300)
        # a ridge rather than a rank cut-off: smooth in the parameters, as the
        # finite-difference Jacobian needs
        aa = aa / np.outer(scale, scale) + RIDGE * np.eye(len(aa))
        best = np.linalg.solve(aa, ab / scale) / scale
        return e + _product(regressors, best).reshape(e.shape), chol

    def _filter(self, m: Model, fail):
        """The plant's Kalman filter at ``m`` and, on the filter's own states, the
        known inputs' and the external forces' discrete columns and the known
        inputs' feedthrough: ``(kf, Bd, Bf, D)``.

        The filter is designed on the plant with the logged and the constant
        external forces as further inputs without noise, so whatever the
        design's reductions do to the plant (leave out an unobservable rigid
        body, residualise a fast mode) they do to the forces' columns too; the
        innovations and the initial state then live on ``kf.states``. A
        reduced filter reads no feedthrough (it carries what it keeps as held
        inputs), an unreduced one the model's.
        """
        A, B, _ = m.plant_state_space()
        n = m.n_plant_states
        forces = (*self.logged, *self.constant)
        columns = [m.all_inputs.index(u) for u in (*m.inputs, *forces)]
        plant = dataclasses.replace(m, A=A, B=B[:, columns], C=m.C[:, :n], states=m.states[:n],
                                    inputs=(*m.inputs, *forces), estimated=(),
                                    D=np.zeros((len(self.outputs), len(columns))))
        kf = design_kalman(plant, self.spec, fail)
        n_u = len(m.inputs)
        Bd, Bf = kf.Bd[:, :n_u], kf.Bd[:, n_u:]
        full = kf.Ad.shape[0] == n and (kf.basis is None or np.allclose(kf.basis, np.eye(n)))
        D = m.D if full else np.zeros((len(self.outputs), n_u))
        return kf, Bd, Bf, D

    def residual(self, values) -> np.ndarray:
        """The fit's residual at ``values`` (see the module docstring); NaN where
        the Kalman filter cannot be designed."""
        try:
            e, chol = self.innovations(values, fail=_reject)
        except (_Rejected, np.linalg.LinAlgError):
            return np.full(self.w.shape[0] * len(self.outputs), np.nan)
        logdet = 2 * float(np.sum(np.log(np.diag(chol))))
        if self.reference is None:
            self.reference = logdet
        factor = np.exp((logdet - self.reference) / (2 * len(self.outputs)))
        return e.ravel() * factor

    def rms(self, values) -> float:
        """The RMS of the whitened innovations at ``values``."""
        return float(np.sqrt(np.mean(self.innovations(values)[0]**2)))


class _Rejected(Exception):
    pass


def _reject(key, message):
    raise _Rejected(message)


def identify_log(derivation: Derivation, log, fit=None, max_nfev=None,
                 progress=None) -> Identification:
    """Fit parameters to a time-domain log by the prediction-error method.

    Starts from the topology's values; see the module docstring for the
    method. Arguments and result as :func:`rfsea_gen.identify.identify`.

    Raises
    ------
    DataError
        For an unusable log (:class:`Predictor`), an unknown parameter, or a
        fit that does not converge or whose Jacobian is singular.
    DesignError
        When the Kalman filter cannot be designed at the starting values.
    """
    top = derivation.topology
    fit = _fitted(top, fit)
    predictor = Predictor(derivation, log)
    start = np.array([p.value for p in top.parameters])
    predictor.innovations(start)  # a design that fails at the start is the file's fault
    where = f"fit of {', '.join(fit)}"
    return fit_parameters(top, fit, predictor.residual, log.path, where, max_nfev, progress,
                          rms=predictor.rms, tolerance=TOLERANCE)


def log_lines(result: Identification, name: str, log) -> list[str]:
    """A readable table of the estimates from a log."""
    return estimate_lines(result, f"{name}: log of {len(log.t)} samples every "
                                  f"{log.sample_time:.6g} s ({log.t[-1] - log.t[0]:.4g} s), "
                                  "prediction-error fit",
                          "RMS of the whitened innovations; about 1 when the file's noise "
                          "settings fit the log")


# --------------------------------------------------------------------------- synthetic log
