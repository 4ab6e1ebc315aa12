"""fsea external-force observers: generated from templates/observer.py.j2 by rfsea-gen 0.1.0.

Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.

Force-sensing SEA: grounded stator, spring between the screw nut and the load
Topology file fsea.toml, sha256 b93922aeaa9d8017396d2775abad017770c028cb0a57a303926e159f24513947.
Model: linear, exact; sample time 0.001 s.

State x (SI units): theta_m [rad], x_l [m], theta_m_dot [rad/s], x_l_dot [m/s], F_ext [N].

Inputs: tau_m [N*m].
Measured: theta_m [rad], x_s [m].
Estimated: F_ext [N].

KalmanFilter is the steady-state Kalman filter in filtered form: ``update``
gives x[k|k] = x[k|k-1] + L (y[k] - C x[k|k-1]) and ``predict`` gives
x[k+1|k] = AD x[k|k] + BD u[k]. ``L`` is the filtered gain; the predictor
gain is ``AD @ L``. ExternalForceObserver is the model-inverse EFO with a
Q filter of order 2 at 25.0 Hz, discretised by Tustin. ``estimate``
runs both over whole logs at once. Only numpy is needed.

``init_from(*y)`` starts either at rest at the samples y (the filter's fixed
point for constant samples and zero input: no spurious force at boot);
``reset()`` starts from zero. Faults set bits of ``status`` that stay set
until the next reset or init_from: STATUS_MEASUREMENT (a non-finite sample)
and STATUS_RANGE (a sample beyond its sensor's limit, LIMITS) skip the
correction; STATUS_INPUT (a non-finite input, replaced by 0); STATUS_STATE
(the state left its bounds, KF_BOUND and EFO_BOUND, or became non-finite:
the KF restarts at rest at its filtered samples C x[k|k], the EFO at the
current samples). The outputs are finite whatever the arguments; the
header does the same.
"""

import numpy as np

__all__ = ["TS", "STATES", "INPUTS", "MEASURED", "ESTIMATED", "AD", "BD", "C", "L", "EFO_AF", "EFO_BF", "EFO_G", "EFO_H", "LIMITS", "KF_REST", "KF_BOUND", "EFO_REST", "EFO_STATIC", "EFO_BOUND", "STATUS_MEASUREMENT", "STATUS_INPUT", "STATUS_RANGE", "STATUS_STATE", "OBSERVERS", "OMITTED", "KalmanFilter", "ExternalForceObserver", "estimate"]

TS = 0.001
STATES = ("theta_m", "x_l", "theta_m_dot", "x_l_dot", "F_ext", )
INPUTS = ("tau_m", )
MEASURED = ("theta_m", "x_s", )
ESTIMATED = ("F_ext", )
#: the observers this module has, and why one is left out
OBSERVERS = ("kf", "efo", )
OMITTED = {}
STATUS_MEASUREMENT = 1
STATUS_INPUT = 2
STATUS_RANGE = 4
STATUS_STATE = 8
#: the largest |sample| each sensor reports, in MEASURED order
LIMITS = np.array([674651.8852261009, 2621.44, ])

AD = np.array([
    [0.999821694854902, 1.4004086095992012, 0.000995242603655339, 0.0006637973641604779, 8.30271299809171e-09],
    [4.074301285310529e-07, 0.9968000437705171, 1.9310468775577526e-10, 0.0009939515257657522, 2.263958723070362e-08],
    [-0.3557956877819785, 2794.4193318396597, 0.9904409529358658, 1.7897641598209697, 3.0172607461839895e-05],
    [0.0008130373733928889, -6.385595530627752, 5.20658664675191e-07, 0.9868606053465939, 4.517961480753418e-05],
    [0.0, 0.0, 0.0, 0.0, 1.0],
])
BD = np.array([
    [0.07787779684281541],
    [8.302712998091707e-09],
    [155.50665682114672],
    [3.0172607461839895e-05],
    [0.0],
])
C = np.array([
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [-0.00012732365673542143, 1.0, 0.0, 0.0, 0.0],
])
L = np.array([
    [0.9604269278035544, -2.770225905704866],
    [8.046010661572737e-05, 0.6291427747447969],
    [1069.6319561115279, -6016.140822912537],
    [0.039085236535943285, 305.5298254549186],
    [215.84156958110665, 1727259.2441850922],
])

EFO_AF = np.array([
    [0.9893943474950859, 0.0008596618120777663],
    [-21.211305009828294, 0.7193236241555615],
])
EFO_BF = np.array([0.010605652504914027, 21.211305009828294])
EFO_G = np.array([
    np.array([
        [-59.68549028736383, -0.7643172786042255],
        [-328381.5082580884, -5924.998071351941],
    ]),
])
EFO_H = np.array([
    [59.68549028735015, 469731.5082580884],
])

#: x[k|k-1] = KF_REST @ y: the KF's fixed point for constant samples y, zero input
KF_REST = np.array([
    [0.9999999999999999, 2.6047521935136255],
    [0.00012732365673542143, 1.000006151832304],
    [0.0, 3894.3545822884075],
    [0.0, 0.0061685219151313055],
    [0.0, 141376.906645772],
])
#: xi_j = EFO_REST * y_j: a Q filter at rest; the EFO estimate there is EFO_STATIC @ y
EFO_REST = np.array([0.9999999999999993, 0.0])
EFO_STATIC = np.array([
    [0.0, 141350.00000000023],
])
#: the largest |state| accepted (8 times what samples within LIMITS can reach)
KF_BOUND = np.array([17551963.85776628, 51595.543506068716, 12357814463.7146, 26700552.128192957, 129244636028.42552, ])
EFO_BOUND = np.array([
    [5397215.0818087775, 625345916.1142912],
    [20971.519999999888, 2429855.8030253705],
])

_ESTIMATED_STATES = [4, ]


_LIMITS = LIMITS.tolist()
_KF_BOUND = KF_BOUND.tolist()
_EFO_BOUND = EFO_BOUND.ravel().tolist()
#: an input below this cannot overflow a step from a state within its bounds
_SAFE_INPUT = 1e150


def _rejected(y):
    """0 for samples within their limits, else the status flag that rejects them."""
    if all(abs(v) <= limit for v, limit in zip(y, _LIMITS)):   # False for NaN too
        return 0
    return STATUS_RANGE if all(np.isfinite(y)) else STATUS_MEASUREMENT


def _within(x, bound):
    return all(abs(v) <= b for v, b in zip(x.tolist(), bound))


class KalmanFilter:
    """Steady-state Kalman filter; ``x`` is x[k|k-1] between calls."""

    def __init__(self):
        self.reset()

    def reset(self):
        """Start from zero."""
        self.x = np.zeros(5)
        self.status = 0

    def init_from(self, theta_m, x_s):
        """Start at rest at the samples: x[k|k-1] = KF_REST @ y. Samples not finite
        or beyond their limits start from zero, with the flag set."""
        self.reset()
        self.status = _rejected((theta_m, x_s, ))
        if not self.status:
            self.x = KF_REST @ np.array([theta_m, x_s], dtype=float)

    def update(self, theta_m, x_s):
        """Correct with the samples at k; returns the estimate of F_ext at k."""
        flag = _rejected((theta_m, x_s, ))
        if flag:
            self.status |= flag
        else:
            y = np.array([theta_m, x_s], dtype=float)
            self.x = self.x + L @ (y - C @ self.x)
        return float(self.x[4])

    def predict(self, tau_m):
        """Propagate to k+1 with the input held over the sample."""
        u = np.array([tau_m], dtype=float)
        if not np.all(np.isfinite(u)):
            self.status |= STATUS_INPUT
            u = np.where(np.isfinite(u), u, 0.0)
        if np.all(np.abs(u) < _SAFE_INPUT):
            x = AD @ self.x + BD @ u
        else:
            with np.errstate(over="ignore", invalid="ignore"):   # caught below
                x = AD @ self.x + BD @ u
        if _within(x, _KF_BOUND):
            self.x = x
            return
        status = self.status | STATUS_STATE
        self.init_from(*(C @ self.x))   # restart at rest at the filtered samples C x[k|k]
        self.status = status

    def step(self, tau_m, theta_m, x_s):
        """Update with the samples at k, then predict; returns the estimate at k
        (the one at rest instead when only a corrupted state could give it)."""
        estimate_k = self.update(theta_m, x_s)
        self.predict(tau_m)
        if not abs(estimate_k) <= _KF_BOUND[4]:
            return float(self.x[4])
        return estimate_k


class ExternalForceObserver:
    """Model-inverse EFO: one Q filter per measured signal."""

    def __init__(self):
        self.reset()

    def reset(self):
        """Start from zero."""
        self.xi = np.zeros((2, 2))
        self.estimate = np.zeros(1)
        self.status = 0

    def init_from(self, theta_m, x_s):
        """Start at rest at the samples: each Q filter at its constant signal, the
        estimate the static one. Samples not finite or beyond their limits start
        from zero, with the flag set."""
        self.reset()
        y = np.array([theta_m, x_s], dtype=float)
        self.status = _rejected(y.tolist())
        if not self.status:
            self.xi = np.outer(y, EFO_REST)
            self.estimate = EFO_STATIC @ y

    def step(self, theta_m, x_s):
        """Returns the estimate of F_ext at k from the samples at k."""
        flag = _rejected((theta_m, x_s, ))
        if flag:
            self.status |= flag
            return float(self.estimate[0])
        y = np.array([theta_m, x_s], dtype=float)
        estimate = np.einsum("kjn,jn->k", EFO_G, self.xi) + EFO_H @ y
        xi = self.xi @ EFO_AF.T + np.outer(y, EFO_BF)
        if not _within(xi.ravel(), _EFO_BOUND):
            status = self.status | STATUS_STATE
            self.init_from(*y)
            self.status = status
            return float(self.estimate[0])
        self.estimate, self.xi = estimate, xi
        return float(self.estimate[0])


# --------------------------------------------------------------------------- batch

def _impulse_responses(Phi, Gamma, out_C, out_D, tol=1e-17, limit=1 << 16):
    """Impulse response of x+ = Phi x + Gamma v, z = out_C x + out_D v, until negligible."""
    rows = [out_D]
    state = Gamma.copy()
    peak = max(np.abs(out_D).max(), 1e-300)
    quiet = 0
    while len(rows) < limit:
        h = out_C @ state
        rows.append(h)
        peak = max(peak, np.abs(h).max())
        quiet = quiet + 1 if np.abs(h).max() < tol * peak and np.abs(state).max() < tol * max(
            np.abs(Gamma).max(), 1e-300) * 1e3 else 0
        if quiet >= 8:
            break
        state = Phi @ state
    return np.array(rows)  # (length, n_outputs, n_inputs)


def _kf_responses():
    I = np.eye(AD.shape[0])
    Phi = AD @ (I - L @ C)
    Gamma = np.hstack([AD @ L, BD])
    out_C = (I - L @ C)[_ESTIMATED_STATES]
    out_D = np.hstack([L[_ESTIMATED_STATES], np.zeros((len(_ESTIMATED_STATES), BD.shape[1]))])
    return _impulse_responses(Phi, Gamma, out_C, out_D)


def _efo_responses():
    n_y, order = EFO_H.shape[1], EFO_AF.shape[0]
    Phi = np.kron(np.eye(n_y), EFO_AF)
    Gamma = np.kron(np.eye(n_y), EFO_BF[:, None])
    out_C = EFO_G.reshape(EFO_G.shape[0], n_y * order)
    return _impulse_responses(Phi, Gamma, out_C, EFO_H)


_KERNEL = {}


def _kernel():
    """Impulse responses from [measured..., inputs...] to [KF, EFO] estimates
    (the KF's alone in a module without an EFO; the EKF is not linear)."""
    if not _KERNEL:
        kf = _kf_responses()
        has_efo = "efo" in OBSERVERS
        efo = _efo_responses() if has_efo else kf[:0]
        taps = max(len(kf), len(efo))
        h = np.zeros((taps, 1 + has_efo, kf.shape[2]))
        h[: len(kf), 0, :] = kf[:, 0, :]
        if has_efo:
            h[: len(efo), 1, : efo.shape[2]] = efo[:, 0, :]
        _KERNEL["h"] = h
    return _KERNEL["h"]


def _convolve(h, signals):
    """sum_i (h[:, :, i] * signals[i])[:n], by overlap-add with batched real FFTs."""
    taps, n_out, n_in = h.shape
    n = signals.shape[1]
    size = 1 << max(13, int(np.ceil(np.log2(4 * taps))))
    block = size - taps + 1          # each block's tail spills into the next one only
    n_blocks = -(-n // block)
    padded = np.zeros((n_in, n_blocks * block))
    padded[:, :n] = signals
    spectra = np.fft.rfft(padded.reshape(n_in, n_blocks, block), n=size, axis=-1)
    kernel = np.fft.rfft(h, n=size, axis=0)  # (freq, n_out, n_in)
    out = np.zeros((n_out, (n_blocks + 1) * block))
    for o in range(n_out):
        mixed = spectra[0] * kernel[:, o, 0]
        for i in range(1, n_in):
            mixed += spectra[i] * kernel[:, o, i]
        pieces = np.fft.irfft(mixed, n=size, axis=-1)  # (n_blocks, size)
        out[o, : n_blocks * block] += pieces[:, :block].ravel()
        tail = out[o, block:].reshape(n_blocks, block)
        tail[:, : size - block] += pieces[:, block:]
    return out[:, :n]


def estimate(tau_m, theta_m, x_s):
    """Run the Kalman filter and the EFO over whole logs, from their initial state.

    Parameters are equal-length 1-D arrays sampled every TS. Returns
    ``(kf, efo)``: the estimates of F_ext at each sample, identical (to
    rounding) to calling ``KalmanFilter.step`` and ``ExternalForceObserver.step``
    sample by sample. Both filters are linear and time-invariant, so the
    logs are convolved with their impulse responses (batched FFTs), with
    no loop over samples. Logs must be finite.
    """
    logs = [np.asarray(v, dtype=float) for v in (tau_m, theta_m, x_s)]
    if any(v.ndim != 1 or v.shape != logs[0].shape for v in logs):
        raise ValueError("estimate() needs 1-D logs of equal length")
    inputs = np.array(logs[:1]).reshape(1, -1)
    measured = np.array(logs[1:])
    if not (np.all(np.isfinite(measured)) and np.all(np.isfinite(inputs))):
        raise ValueError("estimate() needs finite logs; use the classes to skip bad samples")
    kf, *efo = _convolve(_kernel(), np.vstack([measured, inputs]))
    return kf, (efo[0] if efo else None)
