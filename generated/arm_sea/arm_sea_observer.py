"""arm_sea external-force observers: generated from templates/observer.py.j2 by rfsea-gen 0.1.0.

Do not edit: change the topology file and run `rfsea-gen generate arm_sea.toml`.

Rotary SEA lifting an arm against gravity, with Coulomb friction on the motor
Topology file arm_sea.toml, sha256 38185cffdc1795296d7b5971f29b4940443144a32014f52a9d75bf01c5d574f3.
Model: nonlinear, linearised about the operating point theta_m = 0 rad,
theta_l = 0 rad (held by tau_m = 0 N*m); states, inputs and measurements are
deviations from that point; sample time 0.001 s.

State x (SI units): theta_m [rad], theta_l [rad], theta_m_dot [rad/s], theta_l_dot [rad/s], tau_ext [N*m].

Inputs: tau_m [N*m].
Measured: theta_m [rad], theta_l [rad].
Estimated: tau_ext [N*m].

KalmanFilter is the steady-state Kalman filter in filtered form: ``update``
gives x[k|k] = x[k|k-1] + L (y[k] - C x[k|k-1]) and ``predict`` gives
x[k+1|k] = AD x[k|k] + BD u[k]. ``L`` is the filtered gain; the predictor
gain is ``AD @ L``. ExternalForceObserver is the model-inverse EFO with a
Q filter of order 2 at 20.0 Hz, discretised by Tustin. ``estimate``
runs both over whole logs at once. Only numpy is needed.

ExtendedKalmanFilter is the extended Kalman filter on the nonlinear model,
in absolute values (inputs, samples and estimate are the actuator's own, not
deviations): RK4 with 1 sub-step per sample, Jacobians by CasADi's
algorithmic differentiation, one scalar measurement at a time in Joseph
form; the same instructions as the C header's. It starts at the operating
point at rest (EKF_X0, EKF_U0) with EKF_P0.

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

import math

import numpy as np

__all__ = ["TS", "STATES", "INPUTS", "MEASURED", "ESTIMATED", "AD", "BD", "C", "L", "EFO_AF", "EFO_BF", "EFO_G", "EFO_H", "LIMITS", "KF_REST", "KF_BOUND", "Y0", "U0", "EFO_REST", "EFO_STATIC", "EFO_BOUND", "EKF_STATES", "EKF_SUBSTEPS", "EKF_X0", "EKF_U0", "EKF_P0", "EKF_QD", "EKF_R", "EKF_BOUND", "STATUS_MEASUREMENT", "STATUS_INPUT", "STATUS_RANGE", "STATUS_STATE", "OBSERVERS", "OMITTED", "KalmanFilter", "ExternalForceObserver", "ExtendedKalmanFilter", "estimate"]

TS = 0.001
STATES = ("theta_m", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext", )
INPUTS = ("tau_m", )
MEASURED = ("theta_m", "theta_l", )
ESTIMATED = ("tau_ext", )
#: the observers this module has, and why one is left out
OBSERVERS = ("kf", "efo", "ekf", )
OMITTED = {}
STATUS_MEASUREMENT = 1
STATUS_INPUT = 2
STATUS_RANGE = 4
STATUS_STATE = 8
#: the largest |sample| each sensor reports, in MEASURED order
LIMITS = np.array([823549.6645826427, 51471.85403641517, ])
#: the operating point the KalmanFilter and the EFO are linearised about: they
#: read the samples less Y0 (MEASURED order) and the inputs less U0 (INPUTS order)
Y0 = np.array([0.0, 0.0, ])
U0 = np.array([0.0, ])

AD = np.array([
    [0.9982058801373258, 0.08970576343485398, 0.0008497065667353829, 3.071814744869894e-05, 3.9024610409229663e-08],
    [1.4992155864506146e-05, 0.9992356803078944, 4.60772211730484e-09, 0.0009996202041013715, 2.4994731362925426e-06],
    [-3.39790472251807, 169.89433209082407, 0.7146871223699531, 0.08969808389799179, 0.00015359073724349466],
    [0.029970175234571926, -1.5279275843353, 1.3454712584698771e-05, 0.9989857752568692, 0.004998101020506858],
    [0.0, 0.0, 0.0, 0.0, 1.0],
])
BD = np.array([
    [0.01495295008613893],
    [3.902461040922965e-08],
    [28.32355222451275],
    [0.00015359073724349466],
    [0.0],
])
C = np.array([
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
])
L = np.array([
    [0.6613471515632716, 0.03422216127944837],
    [0.00013368031749784513, 0.5224672230343164],
    [330.9002150301321, 76.47235971088165],
    [0.03823452765401932, 190.89767666692603],
    [0.027368560089161675, 7062.0527568965035],
])

EFO_AF = np.array([
    [0.9930102666394285, 0.0008852600717967971],
    [-13.979466721142813, 0.7705201435935757],
])
EFO_BF = np.array([0.006989733360571523, 13.979466721142813])
EFO_G = np.array([
    np.array([
        [-5.979030799918285, -0.0026557802153904394],
        [-2491.4258616859565, -45.71631394653424],
    ]),
])
EFO_H = np.array([
    [-0.02096920008171482, 2797.3118616859565],
])

#: x[k|k-1] = KF_REST @ y: the KF's fixed point for constant samples y, zero input
KF_REST = np.array([
    [0.9927817527047739, 0.3609123647613018],
    [2.7973882614357697e-08, 0.9999986013058693],
    [-5.9001524773115, 295.0076238655809],
    [-0.0010974871113187442, 0.0548743555657827],
    [-6.026219860652567, 307.1969930326297],
])
#: xi_j = EFO_REST * y_j: a Q filter at rest; the EFO estimate there is EFO_STATIC @ y
EFO_REST = np.array([1.0, 0.0])
EFO_STATIC = np.array([
    [-6.0, 305.88599999999997],
])
#: the largest |state| accepted (8 times what samples within LIMITS can reach)
KF_BOUND = np.array([9492617.619631333, 920943.5215774475, 3447121292.362744, 362451752.196251, 12438654816.597042, ])
EFO_BOUND = np.array([
    [6588397.316661106, 610746617.445598],
    [411774.83229131915, 38171663.590349875],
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

    def init_from(self, theta_m, theta_l):
        """Start at rest at the samples: x[k|k-1] = KF_REST @ y. Samples not finite
        or beyond their limits start from zero, with the flag set."""
        self.reset()
        self.status = _rejected((theta_m, theta_l, ))
        if not self.status:
            self.x = KF_REST @ np.array([theta_m, theta_l], dtype=float)

    def update(self, theta_m, theta_l):
        """Correct with the samples at k; returns the estimate of tau_ext at k."""
        flag = _rejected((theta_m, theta_l, ))
        if flag:
            self.status |= flag
        else:
            y = np.array([theta_m, theta_l], dtype=float)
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

    def step(self, tau_m, theta_m, theta_l):
        """Update with the samples at k, then predict; returns the estimate at k
        (the one at rest instead when only a corrupted state could give it)."""
        estimate_k = self.update(theta_m, theta_l)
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

    def init_from(self, theta_m, theta_l):
        """Start at rest at the samples: each Q filter at its constant signal, the
        estimate the static one. Samples not finite or beyond their limits start
        from zero, with the flag set."""
        self.reset()
        y = np.array([theta_m, theta_l], dtype=float)
        self.status = _rejected(y.tolist())
        if not self.status:
            self.xi = np.outer(y, EFO_REST)
            self.estimate = EFO_STATIC @ y

    def step(self, theta_m, theta_l):
        """Returns the estimate of tau_ext at k from the samples at k."""
        flag = _rejected((theta_m, theta_l, ))
        if flag:
            self.status |= flag
            return float(self.estimate[0])
        y = np.array([theta_m, theta_l], dtype=float)
        estimate = np.einsum("kjn,jn->k", EFO_G, self.xi) + EFO_H @ y
        xi = self.xi @ EFO_AF.T + np.outer(y, EFO_BF)
        if not _within(xi.ravel(), _EFO_BOUND):
            status = self.status | STATUS_STATE
            self.init_from(*y)
            self.status = status
            return float(self.estimate[0])
        self.estimate, self.xi = estimate, xi
        return float(self.estimate[0])


#: the extended Kalman filter's states, start (the operating point at rest and
#: its holding inputs), start covariance, noise and bounds about the start
EKF_STATES = ("theta_m", "theta_l", "theta_m_dot", "theta_l_dot", "tau_ext", )
EKF_SUBSTEPS = 1
EKF_X0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, ])
EKF_U0 = np.array([0.0, ])
EKF_P0 = np.array([
    [2.3933258823532785e-08, 1.0131042869676115e-11, 1.1976337421039225e-05, 3.3180132972773412e-09, 7.255059710113873e-08],
    [1.0131042869676115e-11, 5.238150997094096e-11, 1.1018214446777115e-08, 1.9138908835296813e-08, 7.080091510912855e-07],
    [1.1976337421039225e-05, 1.1018214446777115e-08, 0.0123780042406635, 3.6929824102230466e-06, 0.00011521515327685909],
    [3.3180132972773412e-09, 1.9138908835296813e-08, 3.6929824102230466e-06, 9.437693143068856e-06, 0.00043953492288749353],
    [7.255059710113873e-08, 7.080091510912855e-07, 0.00011521515327685909, 0.00043953492288749353, 0.029706880502433353],
])
EKF_QD = np.array([
    [2.9032783482334166e-09, 9.131842715105761e-15, 4.011118056880809e-06, 3.369749733600606e-11, 3.944877829771925e-11],
    [9.131842715105761e-15, 6.2480288375513135e-15, 1.029256016603221e-11, 1.5618532848193032e-11, 4.1660876984836445e-09],
    [4.011118056880809e-06, 1.029256016603221e-11, 0.008097480386850079, 4.0730459461781325e-08, 1.9512305204614807e-07],
    [3.369749733600606e-11, 1.5618532848193032e-11, 4.0730459461781325e-08, 4.164653311416531e-08, 1.2497365681462715e-05],
    [3.944877829771925e-11, 4.1660876984836445e-09, 1.9512305204614807e-07, 1.2497365681462715e-05, 0.005],
])
EKF_R = np.array([
    [1.2255713841678399e-08, 0.0],
    [0.0, 4.7873882194056246e-11],
])
EKF_BOUND = np.array([9492544.066197943, 920943.4095931234, 3447424248.8775325, 362451854.7975539, 12438661497.161476, ])

_EKF_X0 = EKF_X0.tolist()
_EKF_U0 = EKF_U0.tolist()
_EKF_P0 = [2.3933258823532785e-08, 1.0131042869676115e-11, 1.1976337421039225e-05, 3.3180132972773412e-09, 7.255059710113873e-08, 5.238150997094096e-11, 1.1018214446777115e-08, 1.9138908835296813e-08, 7.080091510912855e-07, 0.0123780042406635, 3.6929824102230466e-06, 0.00011521515327685909, 9.437693143068856e-06, 0.00043953492288749353, 0.029706880502433353, ]
_EKF_BOUND = EKF_BOUND.tolist()
#: (row, column) of each stored covariance entry: the upper triangle, row by row
_EKF_PAIRS = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 1), (1, 2), (1, 3), (1, 4), (2, 2), (2, 3), (2, 4), (3, 3), (3, 4), (4, 4), ]
#: the stored index of each variance (the diagonal of the covariance)
_EKF_DIAGONAL = [0, 5, 9, 12, 14, ]


def _ekf_predict(x, cov, u):
    """CasADi's ekf_predict: (x[k|k], covariance, u) -> (x[k+1|k], covariance), packed."""
    x_next = [0.0] * 5
    P_next = [0.0] * 15
    w0 = x[0]
    w1 = 0.00016666666666666666
    w2 = x[2]
    w3 = 0.0005
    w4 = u[0]
    w5 = 1e-05
    w6 = w5 * w2
    w6 = w4 - w6
    w7 = 0.02
    w8 = 2.0
    w9 = w2 / w8
    w9 = math.tanh(w9)
    w10 = w7 * w9
    w6 = w6 - w10
    w10 = 300.0
    w11 = x[1]
    w12 = w10 * w11
    w13 = 50.0
    w12 = w12 / w13
    w6 = w6 + w12
    w12 = w10 * w0
    w14 = 2500.0
    w12 = w12 / w14
    w6 = w6 - w12
    w12 = 3e-05
    w6 = w6 / w12
    w15 = w3 * w6
    w15 = w2 + w15
    w16 = w15 + w15
    w16 = w2 + w16
    w17 = w5 * w15
    w17 = w4 - w17
    w18 = w15 / w8
    w18 = math.tanh(w18)
    w19 = w7 * w18
    w17 = w17 - w19
    w19 = x[3]
    w20 = w3 * w19
    w20 = w11 + w20
    w21 = w10 * w20
    w21 = w21 / w13
    w17 = w17 + w21
    w21 = w3 * w2
    w21 = w0 + w21
    w22 = w10 * w21
    w22 = w22 / w14
    w17 = w17 - w22
    w17 = w17 / w12
    w22 = w3 * w17
    w22 = w2 + w22
    w23 = w22 + w22
    w16 = w16 + w23
    w23 = 0.001
    w24 = w5 * w22
    w24 = w4 - w24
    w25 = w22 / w8
    w25 = math.tanh(w25)
    w26 = w7 * w25
    w24 = w24 - w26
    w26 = x[4]
    w27 = w10 * w11
    w27 = w26 - w27
    w28 = 0.05
    w29 = w28 * w19
    w27 = w27 - w29
    w29 = w10 * w0
    w29 = w29 / w13
    w27 = w27 + w29
    w29 = 5.886
    w30 = math.sin(w11)
    w30 = w29 * w30
    w27 = w27 - w30
    w30 = 0.19999999999999998
    w27 = w27 / w30
    w31 = w3 * w27
    w31 = w19 + w31
    w32 = w3 * w31
    w32 = w11 + w32
    w33 = w10 * w32
    w33 = w33 / w13
    w24 = w24 + w33
    w15 = w3 * w15
    w15 = w0 + w15
    w33 = w10 * w15
    w33 = w33 / w14
    w24 = w24 - w33
    w24 = w24 / w12
    w33 = w23 * w24
    w33 = w2 + w33
    w16 = w16 + w33
    w16 = w1 * w16
    w16 = w0 + w16
    x_next[0] = w16
    w16 = w31 + w31
    w16 = w19 + w16
    w34 = w10 * w20
    w34 = w26 - w34
    w31 = w28 * w31
    w34 = w34 - w31
    w21 = w10 * w21
    w21 = w21 / w13
    w34 = w34 + w21
    w21 = math.sin(w20)
    w21 = w29 * w21
    w34 = w34 - w21
    w34 = w34 / w30
    w3 = w3 * w34
    w3 = w19 + w3
    w21 = w3 + w3
    w16 = w16 + w21
    w21 = w10 * w32
    w21 = w26 - w21
    w31 = w28 * w3
    w21 = w21 - w31
    w15 = w10 * w15
    w15 = w15 / w13
    w21 = w21 + w15
    w15 = math.sin(w32)
    w15 = w29 * w15
    w21 = w21 - w15
    w21 = w21 / w30
    w15 = w23 * w21
    w15 = w19 + w15
    w16 = w16 + w15
    w16 = w1 * w16
    w16 = w11 + w16
    x_next[1] = w16
    w17 = w17 + w17
    w6 = w6 + w17
    w24 = w24 + w24
    w6 = w6 + w24
    w24 = w5 * w33
    w4 = w4 - w24
    w33 = w33 / w8
    w33 = math.tanh(w33)
    w8 = w7 * w33
    w4 = w4 - w8
    w3 = w23 * w3
    w3 = w11 + w3
    w8 = w10 * w3
    w8 = w8 / w13
    w4 = w4 + w8
    w22 = w23 * w22
    w0 = w0 + w22
    w22 = w10 * w0
    w22 = w22 / w14
    w4 = w4 - w22
    w4 = w4 / w12
    w6 = w6 + w4
    w6 = w1 * w6
    w2 = w2 + w6
    x_next[2] = w2
    w34 = w34 + w34
    w27 = w27 + w34
    w21 = w21 + w21
    w27 = w27 + w21
    w21 = w10 * w3
    w21 = w26 - w21
    w15 = w28 * w15
    w21 = w21 - w15
    w0 = w10 * w0
    w0 = w0 / w13
    w21 = w21 + w0
    w0 = math.sin(w3)
    w0 = w29 * w0
    w21 = w21 - w0
    w21 = w21 / w30
    w27 = w27 + w21
    w27 = w1 * w27
    w19 = w19 + w27
    x_next[3] = w19
    x_next[4] = w26
    w26 = 1.0
    w19 = -4.000000000000001
    w27 = 33.333333333333336
    w21 = 2.0000000000000005e-05
    w30 = -0.020000000000000004
    w18 = w18 * w18
    w18 = w26 - w18
    w30 = w30 * w18
    w21 = w21 - w30
    w30 = -0.12000000000000001
    w21 = w21 + w30
    w30 = w27 * w21
    w19 = w19 + w30
    w30 = 4.5e-05
    w0 = 0.0001666666666666667
    w13 = w0 * w21
    w25 = w25 * w25
    w25 = w26 - w25
    w15 = 8.333333333333334
    w34 = w15 * w21
    w34 = w25 * w34
    w34 = w7 * w34
    w13 = w13 + w34
    w30 = w30 - w13
    w13 = -0.11988
    w30 = w30 + w13
    w13 = w27 * w30
    w19 = w19 + w13
    w19 = w1 * w19
    w19 = w26 + w19
    w13 = cov[0]
    w34 = w19 * w13
    w2 = 200.0
    w6 = -0.001
    w6 = w6 - w18
    w4 = 6.0
    w6 = w6 + w4
    w12 = w27 * w6
    w2 = w2 + w12
    w12 = 1.25e-06
    w22 = -300.0
    w11 = math.cos(w11)
    w11 = w29 * w11
    w11 = w22 - w11
    w12 = w12 * w11
    w12 = w26 + w12
    w14 = w4 * w12
    w0 = w0 * w6
    w15 = w15 * w6
    w15 = w25 * w15
    w15 = w7 * w15
    w0 = w0 + w15
    w14 = w14 - w0
    w0 = -0.006
    w14 = w14 + w0
    w0 = w27 * w14
    w2 = w2 + w0
    w2 = w1 * w2
    w0 = cov[1]
    w15 = w2 * w0
    w34 = w34 + w15
    w15 = 16.666666666666668
    w8 = -1e-05
    w24 = 0.01
    w9 = w9 * w9
    w9 = w26 - w9
    w24 = w24 * w9
    w8 = w8 - w24
    w24 = w15 * w8
    w24 = w26 + w24
    w9 = w24 + w24
    w9 = w26 + w9
    w17 = -6e-05
    w16 = w5 * w24
    w31 = 0.5
    w35 = w31 * w24
    w18 = w18 * w35
    w18 = w7 * w18
    w16 = w16 + w18
    w17 = w17 - w16
    w16 = w15 * w17
    w16 = w26 + w16
    w18 = w16 + w16
    w9 = w9 + w18
    w18 = w5 * w16
    w35 = w31 * w16
    w35 = w25 * w35
    w35 = w7 * w35
    w18 = w18 + w35
    w35 = 6e-05
    w35 = w35 * w24
    w18 = w18 + w35
    w35 = w27 * w18
    w35 = w26 - w35
    w9 = w9 + w35
    w9 = w1 * w9
    w36 = cov[2]
    w37 = w9 * w36
    w34 = w34 + w37
    w37 = 0.10000000000000002
    w38 = -5.000000000000002e-07
    w39 = 0.0005000000000000001
    w39 = w39 * w25
    w38 = w38 - w39
    w39 = 0.0029996249999999997
    w38 = w38 + w39
    w27 = w27 * w38
    w27 = w37 + w27
    w27 = w1 * w27
    w39 = cov[3]
    w25 = w27 * w39
    w34 = w34 + w25
    w25 = 4.166666666666667e-08
    w40 = cov[4]
    w41 = w25 * w40
    w34 = w34 + w41
    w41 = w34 * w19
    w42 = w19 * w0
    w43 = cov[5]
    w44 = w2 * w43
    w42 = w42 + w44
    w44 = cov[6]
    w45 = w9 * w44
    w42 = w42 + w45
    w45 = cov[7]
    w46 = w27 * w45
    w42 = w42 + w46
    w46 = cov[8]
    w47 = w25 * w46
    w42 = w42 + w47
    w47 = w42 * w2
    w41 = w41 + w47
    w47 = w19 * w36
    w48 = w2 * w44
    w47 = w47 + w48
    w48 = cov[9]
    w49 = w9 * w48
    w47 = w47 + w49
    w49 = cov[10]
    w50 = w27 * w49
    w47 = w47 + w50
    w50 = cov[11]
    w51 = w25 * w50
    w47 = w47 + w51
    w51 = w47 * w9
    w41 = w41 + w51
    w51 = w19 * w39
    w52 = w2 * w45
    w51 = w51 + w52
    w52 = w9 * w49
    w51 = w51 + w52
    w52 = cov[12]
    w53 = w27 * w52
    w51 = w51 + w53
    w53 = cov[13]
    w54 = w25 * w53
    w51 = w51 + w54
    w54 = w51 * w27
    w41 = w41 + w54
    w19 = w19 * w40
    w2 = w2 * w46
    w19 = w19 + w2
    w9 = w9 * w50
    w19 = w19 + w9
    w27 = w27 * w53
    w19 = w19 + w27
    w27 = cov[14]
    w9 = w25 * w27
    w19 = w19 + w9
    w25 = w25 * w19
    w41 = w41 + w25
    w25 = 2.9032783482334166e-09
    w41 = w41 + w25
    P_next[0] = w41
    w41 = 0.05999625
    w25 = 0.005
    w9 = 5.991000093749999
    w2 = 4.4145000000000005e-05
    w32 = math.cos(w32)
    w2 = w2 * w32
    w9 = w9 - w2
    w2 = w25 * w9
    w41 = w41 + w2
    w41 = w1 * w41
    w2 = w34 * w41
    w54 = w25 * w11
    w55 = 0.000125
    w56 = w55 * w11
    w22 = w22 - w56
    w20 = math.cos(w20)
    w56 = w29 * w20
    w22 = w22 - w56
    w56 = w25 * w22
    w54 = w54 + w56
    w56 = 0.3
    w57 = w10 * w12
    w55 = w55 * w22
    w57 = w57 + w55
    w57 = w56 - w57
    w12 = w32 * w12
    w12 = w29 * w12
    w57 = w57 - w12
    w12 = w25 * w57
    w54 = w54 + w12
    w54 = w1 * w54
    w54 = w26 + w54
    w12 = w42 * w54
    w2 = w2 + w12
    w12 = 1.5e-05
    w55 = -3.75e-07
    w58 = 0.003
    w58 = w58 * w24
    w55 = w55 + w58
    w58 = w25 * w55
    w12 = w12 + w58
    w12 = w1 * w12
    w58 = w47 * w12
    w2 = w2 + w58
    w58 = 2.9997499999999997
    w24 = 0.0025
    w59 = -0.19999375
    w60 = 0.0029430000000000003
    w60 = w60 * w20
    w59 = w59 - w60
    w24 = w24 * w59
    w24 = w26 + w24
    w60 = w24 + w24
    w58 = w58 + w60
    w60 = -0.14998124999999998
    w20 = w28 * w24
    w60 = w60 - w20
    w20 = 0.0029426321249999996
    w20 = w20 * w32
    w60 = w60 - w20
    w20 = w25 * w60
    w20 = w26 + w20
    w58 = w58 + w20
    w58 = w1 * w58
    w61 = w51 * w58
    w2 = w2 + w61
    w61 = 0.009999375
    w62 = 0.999500015625
    w63 = 7.357500000000001e-06
    w63 = w63 * w32
    w62 = w62 - w63
    w63 = w25 * w62
    w61 = w61 + w63
    w61 = w1 * w61
    w63 = w19 * w61
    w2 = w2 + w63
    w63 = 9.131842715105761e-15
    w2 = w2 + w63
    P_next[1] = w2
    w2 = -4000.0000000000005
    w63 = 66666.66666666667
    w32 = w63 * w21
    w2 = w2 + w32
    w32 = w63 * w30
    w2 = w2 + w32
    w32 = 33333.333333333336
    w64 = 8.998875000000002e-05
    w65 = 0.0003333333333333334
    w66 = w65 * w30
    w33 = w33 * w33
    w33 = w26 - w33
    w30 = w15 * w30
    w30 = w33 * w30
    w30 = w7 * w30
    w66 = w66 + w30
    w64 = w64 - w66
    w66 = 0.12000000000000001
    w30 = 0.01666666666666667
    w30 = w30 * w21
    w30 = w26 + w30
    w66 = w66 * w30
    w64 = w64 - w66
    w64 = w32 * w64
    w2 = w2 + w64
    w2 = w1 * w2
    w64 = w34 * w2
    w66 = 200000.0
    w21 = w63 * w6
    w66 = w66 + w21
    w21 = w63 * w14
    w66 = w66 + w21
    w21 = 2.5e-06
    w67 = w21 * w22
    w67 = w26 + w67
    w68 = w4 * w67
    w69 = w65 * w14
    w14 = w15 * w14
    w14 = w33 * w14
    w14 = w7 * w14
    w69 = w69 + w14
    w68 = w68 - w69
    w69 = 0.0020000000000000005
    w69 = w69 * w6
    w68 = w68 - w69
    w68 = w32 * w68
    w66 = w66 + w68
    w66 = w1 * w66
    w68 = w42 * w66
    w64 = w64 + w68
    w8 = w32 * w8
    w17 = w63 * w17
    w8 = w8 + w17
    w18 = w32 * w18
    w18 = -w18
    w18 = w18 + w18
    w8 = w8 + w18
    w18 = 4.500000000000001e-08
    w5 = w5 * w35
    w35 = w31 * w35
    w35 = w33 * w35
    w35 = w7 * w35
    w5 = w5 + w35
    w18 = w18 - w5
    w5 = 0.00012
    w5 = w5 * w16
    w18 = w18 - w5
    w18 = w32 * w18
    w8 = w8 + w18
    w8 = w1 * w8
    w8 = w26 + w8
    w18 = w47 * w8
    w64 = w64 + w18
    w18 = 200.00000000000003
    w63 = w63 * w38
    w18 = w18 + w63
    w63 = 0.006
    w5 = w63 * w24
    w65 = w65 * w38
    w15 = w15 * w38
    w15 = w33 * w15
    w7 = w7 * w15
    w65 = w65 + w7
    w5 = w5 - w65
    w65 = -6.000000000000002e-06
    w5 = w5 + w65
    w5 = w32 * w5
    w18 = w18 + w5
    w18 = w1 * w18
    w5 = w51 * w18
    w64 = w64 + w5
    w5 = -2.5e-09
    w21 = w21 * w33
    w5 = w5 - w21
    w21 = 1.4998125000000001e-05
    w5 = w5 + w21
    w32 = w32 * w5
    w31 = w31 + w32
    w31 = w1 * w31
    w32 = w19 * w31
    w64 = w64 + w32
    w32 = 4.011118056880809e-06
    w64 = w64 + w32
    P_next[2] = w64
    w64 = 89.9925
    w32 = 10.0
    w5 = w32 * w9
    w64 = w64 + w5
    w5 = 5.0
    w21 = -0.004499437500000001
    w33 = 0.00025
    w9 = w33 * w9
    w21 = w21 - w9
    w4 = w4 * w30
    w21 = w21 + w4
    w4 = 8.827896375000001e-05
    w3 = math.cos(w3)
    w4 = w4 * w3
    w21 = w21 - w4
    w21 = w5 * w21
    w64 = w64 + w21
    w64 = w1 * w64
    w34 = w34 * w64
    w11 = w5 * w11
    w22 = w32 * w22
    w11 = w11 + w22
    w22 = w32 * w57
    w11 = w11 + w22
    w37 = w37 * w6
    w10 = w10 * w67
    w57 = w33 * w57
    w10 = w10 + w57
    w37 = w37 - w10
    w67 = w3 * w67
    w67 = w29 * w67
    w37 = w37 - w67
    w37 = w5 * w37
    w11 = w11 + w37
    w11 = w1 * w11
    w42 = w42 * w11
    w34 = w34 + w42
    w42 = 0.03
    w37 = w32 * w55
    w42 = w42 + w37
    w37 = -2.2500000000000005e-06
    w55 = w33 * w55
    w37 = w37 - w55
    w63 = w63 * w16
    w37 = w37 + w63
    w63 = 4.414500000000001e-08
    w63 = w63 * w3
    w37 = w37 - w63
    w37 = w5 * w37
    w42 = w42 + w37
    w42 = w1 * w42
    w47 = w47 * w42
    w34 = w34 + w47
    w47 = -0.25
    w59 = w32 * w59
    w47 = w47 + w59
    w60 = w32 * w60
    w47 = w47 + w60
    w60 = 0.0003000000000000001
    w56 = w56 * w24
    w28 = w28 * w20
    w56 = w56 + w28
    w60 = w60 - w56
    w23 = w23 * w24
    w23 = w3 * w23
    w29 = w29 * w23
    w60 = w60 - w29
    w60 = w5 * w60
    w47 = w47 + w60
    w47 = w1 * w47
    w26 = w26 + w47
    w51 = w51 * w26
    w34 = w34 + w51
    w51 = 14.99875
    w32 = w32 * w62
    w51 = w51 + w32
    w32 = 0.99925009375
    w33 = w33 * w62
    w32 = w32 - w33
    w33 = 1.4713160625e-05
    w33 = w33 * w3
    w32 = w32 - w33
    w5 = w5 * w32
    w51 = w51 + w5
    w1 = w1 * w51
    w51 = w19 * w1
    w34 = w34 + w51
    w51 = 3.369749733600606e-11
    w34 = w34 + w51
    P_next[3] = w34
    w34 = 3.944877829771925e-11
    w19 = w19 + w34
    P_next[4] = w19
    w19 = w41 * w13
    w34 = w54 * w0
    w19 = w19 + w34
    w34 = w12 * w36
    w19 = w19 + w34
    w34 = w58 * w39
    w19 = w19 + w34
    w34 = w61 * w40
    w19 = w19 + w34
    w34 = w19 * w41
    w51 = w41 * w0
    w5 = w54 * w43
    w51 = w51 + w5
    w5 = w12 * w44
    w51 = w51 + w5
    w5 = w58 * w45
    w51 = w51 + w5
    w5 = w61 * w46
    w51 = w51 + w5
    w5 = w51 * w54
    w34 = w34 + w5
    w5 = w41 * w36
    w32 = w54 * w44
    w5 = w5 + w32
    w32 = w12 * w48
    w5 = w5 + w32
    w32 = w58 * w49
    w5 = w5 + w32
    w32 = w61 * w50
    w5 = w5 + w32
    w32 = w5 * w12
    w34 = w34 + w32
    w32 = w41 * w39
    w33 = w54 * w45
    w32 = w32 + w33
    w33 = w12 * w49
    w32 = w32 + w33
    w33 = w58 * w52
    w32 = w32 + w33
    w33 = w61 * w53
    w32 = w32 + w33
    w33 = w32 * w58
    w34 = w34 + w33
    w41 = w41 * w40
    w54 = w54 * w46
    w41 = w41 + w54
    w12 = w12 * w50
    w41 = w41 + w12
    w58 = w58 * w53
    w41 = w41 + w58
    w58 = w61 * w27
    w41 = w41 + w58
    w61 = w41 * w61
    w34 = w34 + w61
    w61 = 6.2480288375513135e-15
    w34 = w34 + w61
    P_next[5] = w34
    w34 = w19 * w2
    w61 = w51 * w66
    w34 = w34 + w61
    w61 = w5 * w8
    w34 = w34 + w61
    w61 = w32 * w18
    w34 = w34 + w61
    w61 = w41 * w31
    w34 = w34 + w61
    w61 = 1.029256016603221e-11
    w34 = w34 + w61
    P_next[6] = w34
    w19 = w19 * w64
    w51 = w51 * w11
    w19 = w19 + w51
    w5 = w5 * w42
    w19 = w19 + w5
    w32 = w32 * w26
    w19 = w19 + w32
    w32 = w41 * w1
    w19 = w19 + w32
    w32 = 1.5618532848193032e-11
    w19 = w19 + w32
    P_next[7] = w19
    w19 = 4.1660876984836445e-09
    w41 = w41 + w19
    P_next[8] = w41
    w41 = w2 * w13
    w19 = w66 * w0
    w41 = w41 + w19
    w19 = w8 * w36
    w41 = w41 + w19
    w19 = w18 * w39
    w41 = w41 + w19
    w19 = w31 * w40
    w41 = w41 + w19
    w19 = w41 * w2
    w32 = w2 * w0
    w5 = w66 * w43
    w32 = w32 + w5
    w5 = w8 * w44
    w32 = w32 + w5
    w5 = w18 * w45
    w32 = w32 + w5
    w5 = w31 * w46
    w32 = w32 + w5
    w5 = w32 * w66
    w19 = w19 + w5
    w5 = w2 * w36
    w51 = w66 * w44
    w5 = w5 + w51
    w51 = w8 * w48
    w5 = w5 + w51
    w51 = w18 * w49
    w5 = w5 + w51
    w51 = w31 * w50
    w5 = w5 + w51
    w51 = w5 * w8
    w19 = w19 + w51
    w51 = w2 * w39
    w34 = w66 * w45
    w51 = w51 + w34
    w34 = w8 * w49
    w51 = w51 + w34
    w34 = w18 * w52
    w51 = w51 + w34
    w34 = w31 * w53
    w51 = w51 + w34
    w34 = w51 * w18
    w19 = w19 + w34
    w2 = w2 * w40
    w66 = w66 * w46
    w2 = w2 + w66
    w8 = w8 * w50
    w2 = w2 + w8
    w18 = w18 * w53
    w2 = w2 + w18
    w18 = w31 * w27
    w2 = w2 + w18
    w31 = w2 * w31
    w19 = w19 + w31
    w31 = 0.008097480386850079
    w19 = w19 + w31
    P_next[9] = w19
    w41 = w41 * w64
    w32 = w32 * w11
    w41 = w41 + w32
    w5 = w5 * w42
    w41 = w41 + w5
    w51 = w51 * w26
    w41 = w41 + w51
    w51 = w2 * w1
    w41 = w41 + w51
    w51 = 4.0730459461781325e-08
    w41 = w41 + w51
    P_next[10] = w41
    w41 = 1.9512305204614807e-07
    w2 = w2 + w41
    P_next[11] = w2
    w13 = w64 * w13
    w2 = w11 * w0
    w13 = w13 + w2
    w2 = w42 * w36
    w13 = w13 + w2
    w2 = w26 * w39
    w13 = w13 + w2
    w2 = w1 * w40
    w13 = w13 + w2
    w13 = w13 * w64
    w0 = w64 * w0
    w43 = w11 * w43
    w0 = w0 + w43
    w43 = w42 * w44
    w0 = w0 + w43
    w43 = w26 * w45
    w0 = w0 + w43
    w43 = w1 * w46
    w0 = w0 + w43
    w0 = w0 * w11
    w13 = w13 + w0
    w36 = w64 * w36
    w44 = w11 * w44
    w36 = w36 + w44
    w48 = w42 * w48
    w36 = w36 + w48
    w48 = w26 * w49
    w36 = w36 + w48
    w48 = w1 * w50
    w36 = w36 + w48
    w36 = w36 * w42
    w13 = w13 + w36
    w39 = w64 * w39
    w45 = w11 * w45
    w39 = w39 + w45
    w49 = w42 * w49
    w39 = w39 + w49
    w52 = w26 * w52
    w39 = w39 + w52
    w52 = w1 * w53
    w39 = w39 + w52
    w39 = w39 * w26
    w13 = w13 + w39
    w64 = w64 * w40
    w11 = w11 * w46
    w64 = w64 + w11
    w42 = w42 * w50
    w64 = w64 + w42
    w26 = w26 * w53
    w64 = w64 + w26
    w26 = w1 * w27
    w64 = w64 + w26
    w1 = w64 * w1
    w13 = w13 + w1
    w1 = 4.164653311416531e-08
    w13 = w13 + w1
    P_next[12] = w13
    w13 = 1.2497365681462715e-05
    w64 = w64 + w13
    P_next[13] = w64
    w27 = w27 + w25
    P_next[14] = w27
    return x_next, P_next


def _ekf_update(x, cov, y):
    """CasADi's ekf_update: (x[k|k-1], covariance, y) -> (x[k|k], covariance), packed."""
    x_filtered = [0.0] * 5
    P_filtered = [0.0] * 15
    w0 = x[0]
    w1 = 9032.972622590642
    w2 = cov[0]
    w3 = w1 * w2
    w4 = 81594594.40047206
    w4 = w4 * w2
    w5 = 1.0
    w4 = w4 + w5
    w3 = w3 / w4
    w6 = y[0]
    w6 = w6 - w0
    w6 = w1 * w6
    w7 = w3 * w6
    w0 = w0 + w7
    w7 = 144527.56196145026
    w8 = w1 * w3
    w8 = w5 - w8
    w9 = cov[1]
    w10 = w8 * w9
    w11 = w8 * w2
    w12 = w1 * w9
    w12 = w12 / w4
    w13 = w1 * w12
    w14 = w11 * w13
    w10 = w10 - w14
    w14 = w3 * w12
    w10 = w10 + w14
    w14 = w7 * w10
    w15 = 20888216166.520847
    w16 = cov[5]
    w17 = w13 * w9
    w16 = w16 - w17
    w17 = w13 * w2
    w17 = w9 - w17
    w18 = w17 * w13
    w16 = w16 - w18
    w18 = w12 * w12
    w16 = w16 + w18
    w15 = w15 * w16
    w15 = w15 + w5
    w14 = w14 / w15
    w18 = y[1]
    w19 = x[1]
    w18 = w18 - w19
    w18 = w7 * w18
    w20 = w12 * w6
    w21 = w7 * w20
    w18 = w18 - w21
    w21 = w14 * w18
    w0 = w0 + w21
    x_filtered[0] = w0
    w19 = w19 + w20
    w20 = w7 * w16
    w20 = w20 / w15
    w0 = w20 * w18
    w19 = w19 + w0
    x_filtered[1] = w19
    w19 = x[2]
    w0 = cov[2]
    w21 = w1 * w0
    w21 = w21 / w4
    w22 = w21 * w6
    w19 = w19 + w22
    w22 = cov[6]
    w23 = w1 * w21
    w24 = w23 * w9
    w24 = w22 - w24
    w25 = w23 * w2
    w25 = w0 - w25
    w26 = w25 * w13
    w24 = w24 - w26
    w26 = w21 * w12
    w24 = w24 + w26
    w26 = w7 * w24
    w26 = w26 / w15
    w27 = w26 * w18
    w19 = w19 + w27
    x_filtered[2] = w19
    w19 = x[3]
    w27 = cov[3]
    w28 = w1 * w27
    w28 = w28 / w4
    w29 = w28 * w6
    w19 = w19 + w29
    w29 = cov[7]
    w30 = w1 * w28
    w31 = w30 * w9
    w31 = w29 - w31
    w32 = w30 * w2
    w32 = w27 - w32
    w33 = w32 * w13
    w31 = w31 - w33
    w33 = w28 * w12
    w31 = w31 + w33
    w33 = w7 * w31
    w33 = w33 / w15
    w34 = w33 * w18
    w19 = w19 + w34
    x_filtered[3] = w19
    w19 = x[4]
    w34 = cov[4]
    w35 = w1 * w34
    w35 = w35 / w4
    w6 = w35 * w6
    w19 = w19 + w6
    w6 = cov[8]
    w1 = w1 * w35
    w9 = w1 * w9
    w9 = w6 - w9
    w2 = w1 * w2
    w2 = w34 - w2
    w4 = w2 * w13
    w9 = w9 - w4
    w4 = w35 * w12
    w9 = w9 + w4
    w4 = w7 * w9
    w4 = w4 / w15
    w18 = w4 * w18
    w19 = w19 + w18
    x_filtered[4] = w19
    w19 = w11 * w8
    w18 = w3 * w3
    w19 = w19 + w18
    w18 = w7 * w14
    w15 = w17 * w8
    w36 = w12 * w3
    w15 = w15 + w36
    w15 = w18 * w15
    w19 = w19 - w15
    w15 = w18 * w16
    w10 = w10 - w15
    w15 = w10 * w18
    w19 = w19 - w15
    w15 = w14 * w14
    w19 = w19 + w15
    P_filtered[0] = w19
    w19 = w7 * w20
    w5 = w5 - w19
    w19 = w10 * w5
    w15 = w14 * w20
    w19 = w19 + w15
    P_filtered[1] = w19
    w19 = w8 * w0
    w15 = w11 * w23
    w19 = w19 - w15
    w15 = w3 * w21
    w19 = w19 + w15
    w15 = w13 * w0
    w22 = w22 - w15
    w15 = w17 * w23
    w22 = w22 - w15
    w15 = w12 * w21
    w22 = w22 + w15
    w15 = w18 * w22
    w19 = w19 - w15
    w15 = w7 * w26
    w36 = w10 * w15
    w19 = w19 - w36
    w36 = w14 * w26
    w19 = w19 + w36
    P_filtered[2] = w19
    w19 = w8 * w27
    w36 = w11 * w30
    w19 = w19 - w36
    w36 = w3 * w28
    w19 = w19 + w36
    w36 = w13 * w27
    w29 = w29 - w36
    w36 = w17 * w30
    w29 = w29 - w36
    w36 = w12 * w28
    w29 = w29 + w36
    w36 = w18 * w29
    w19 = w19 - w36
    w36 = w7 * w33
    w37 = w10 * w36
    w19 = w19 - w37
    w37 = w14 * w33
    w19 = w19 + w37
    P_filtered[3] = w19
    w8 = w8 * w34
    w11 = w11 * w1
    w8 = w8 - w11
    w3 = w3 * w35
    w8 = w8 + w3
    w13 = w13 * w34
    w6 = w6 - w13
    w17 = w17 * w1
    w6 = w6 - w17
    w12 = w12 * w35
    w6 = w6 + w12
    w18 = w18 * w6
    w8 = w8 - w18
    w7 = w7 * w4
    w10 = w10 * w7
    w8 = w8 - w10
    w14 = w14 * w4
    w8 = w8 + w14
    P_filtered[4] = w8
    w8 = w5 * w16
    w14 = w8 * w5
    w10 = w20 * w20
    w14 = w14 + w10
    P_filtered[5] = w14
    w14 = w5 * w22
    w10 = w8 * w15
    w14 = w14 - w10
    w10 = w20 * w26
    w14 = w14 + w10
    P_filtered[6] = w14
    w14 = w5 * w29
    w10 = w8 * w36
    w14 = w14 - w10
    w10 = w20 * w33
    w14 = w14 + w10
    P_filtered[7] = w14
    w5 = w5 * w6
    w8 = w8 * w7
    w5 = w5 - w8
    w20 = w20 * w4
    w5 = w5 + w20
    P_filtered[8] = w5
    w5 = cov[9]
    w0 = w23 * w0
    w5 = w5 - w0
    w0 = w25 * w23
    w5 = w5 - w0
    w0 = w21 * w21
    w5 = w5 + w0
    w22 = w15 * w22
    w5 = w5 - w22
    w22 = w15 * w16
    w24 = w24 - w22
    w22 = w24 * w15
    w5 = w5 - w22
    w22 = w26 * w26
    w5 = w5 + w22
    P_filtered[9] = w5
    w5 = cov[10]
    w22 = w23 * w27
    w5 = w5 - w22
    w22 = w25 * w30
    w5 = w5 - w22
    w22 = w21 * w28
    w5 = w5 + w22
    w22 = w15 * w29
    w5 = w5 - w22
    w22 = w24 * w36
    w5 = w5 - w22
    w22 = w26 * w33
    w5 = w5 + w22
    P_filtered[10] = w5
    w5 = cov[11]
    w23 = w23 * w34
    w5 = w5 - w23
    w25 = w25 * w1
    w5 = w5 - w25
    w21 = w21 * w35
    w5 = w5 + w21
    w15 = w15 * w6
    w5 = w5 - w15
    w24 = w24 * w7
    w5 = w5 - w24
    w26 = w26 * w4
    w5 = w5 + w26
    P_filtered[11] = w5
    w5 = cov[12]
    w27 = w30 * w27
    w5 = w5 - w27
    w27 = w32 * w30
    w5 = w5 - w27
    w27 = w28 * w28
    w5 = w5 + w27
    w29 = w36 * w29
    w5 = w5 - w29
    w29 = w36 * w16
    w31 = w31 - w29
    w29 = w31 * w36
    w5 = w5 - w29
    w29 = w33 * w33
    w5 = w5 + w29
    P_filtered[12] = w5
    w5 = cov[13]
    w30 = w30 * w34
    w5 = w5 - w30
    w32 = w32 * w1
    w5 = w5 - w32
    w28 = w28 * w35
    w5 = w5 + w28
    w36 = w36 * w6
    w5 = w5 - w36
    w31 = w31 * w7
    w5 = w5 - w31
    w33 = w33 * w4
    w5 = w5 + w33
    P_filtered[13] = w5
    w5 = cov[14]
    w34 = w1 * w34
    w5 = w5 - w34
    w2 = w2 * w1
    w5 = w5 - w2
    w35 = w35 * w35
    w5 = w5 + w35
    w6 = w7 * w6
    w5 = w5 - w6
    w16 = w7 * w16
    w9 = w9 - w16
    w9 = w9 * w7
    w5 = w5 - w9
    w4 = w4 * w4
    w5 = w5 + w4
    P_filtered[14] = w5
    return x_filtered, P_filtered


def _ekf_within(x, cov):
    """Every state within its bound about the start, every variance positive and
    within its state's bound squared, every covariance within twice the
    geometric mean of its variances (False for NaN)."""
    if len(x) != 5 or not all(abs(v - s) <= b for v, s, b in zip(x, _EKF_X0, _EKF_BOUND)):
        return False
    return all((0.0 < cov[k] <= _EKF_BOUND[i] ** 2) if i == j else
               math.isfinite(cov[k]) and
               cov[k] * cov[k] <= 4.0 * cov[_EKF_DIAGONAL[i]] * cov[_EKF_DIAGONAL[j]]
               for k, (i, j) in enumerate(_EKF_PAIRS))


class ExtendedKalmanFilter:
    """Extended Kalman filter on the nonlinear model, in absolute values; ``x``
    is x[k|k-1] between calls and ``covariance`` its covariance (``_P`` stores its
    upper triangle, row by row, as the C struct's ``P``)."""

    def __init__(self):
        self.reset()

    def reset(self):
        """Start at the operating point at rest, with EKF_P0."""
        self.x = list(_EKF_X0)
        self._P = list(_EKF_P0)
        self.status = 0

    @property
    def covariance(self):
        """The covariance of x, as a symmetric matrix."""
        full = np.zeros((5, 5))
        for v, (i, j) in zip(self._P, _EKF_PAIRS):
            full[i, j] = full[j, i] = v
        return full

    def update(self, theta_m, theta_l):
        """Correct with the samples at k; returns the estimate of tau_ext at k
        (restarting first, with STATUS_STATE, from a state or covariance out of bounds)."""
        if not _ekf_within(self.x, self._P):   # corrupted since the last predict
            status = self.status | STATUS_STATE
            self.reset()
            self.status = status
        y = [theta_m, theta_l]
        flag = _rejected(y)
        if flag:
            self.status |= flag
            return float(self.x[4])
        try:
            self.x, self._P = _ekf_update(self.x, self._P, [float(v) for v in y])
        except (ArithmeticError, ValueError):   # C gives inf or NaN: predict restarts
            self.x = [math.nan] * 5
        return float(self.x[4])

    def predict(self, tau_m):
        """Propagate to k+1 with the input held over the sample; restart at the
        start (with STATUS_STATE) when the state or covariance leaves its bounds."""
        u = [float(tau_m), ]
        if not all(math.isfinite(v) for v in u):
            # the holding input: what a zero deviation is to the linear KF
            self.status |= STATUS_INPUT
            u = [v if math.isfinite(v) else held for v, held in zip(u, _EKF_U0)]
        try:
            x, cov = _ekf_predict(self.x, self._P, u)
        except (ArithmeticError, ValueError):
            x, cov = [math.nan], []
        if _ekf_within(x, cov):
            self.x, self._P = x, cov
            return
        status = self.status | STATUS_STATE
        self.reset()
        self.status = status

    def step(self, tau_m, theta_m, theta_l):
        """Update with the samples at k, then predict; returns the estimate at k
        (the one at the start instead when only a corrupted state could give it)."""
        estimate_k = self.update(theta_m, theta_l)
        self.predict(tau_m)
        if not abs(estimate_k - _EKF_X0[4]) <= _EKF_BOUND[4]:
            return float(self.x[4])
        return estimate_k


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


def estimate(tau_m, theta_m, theta_l):
    """Run the Kalman filter and the EFO over whole logs, from their initial state.

    Parameters are equal-length 1-D arrays sampled every TS. Returns
    ``(kf, efo)``: the estimates of tau_ext at each sample, identical (to
    rounding) to calling ``KalmanFilter.step`` and ``ExternalForceObserver.step``
    sample by sample. Both filters are linear and time-invariant, so the
    logs are convolved with their impulse responses (batched FFTs), with
    no loop over samples. Logs must be finite.
    """
    logs = [np.asarray(v, dtype=float) for v in (tau_m, theta_m, theta_l)]
    if any(v.ndim != 1 or v.shape != logs[0].shape for v in logs):
        raise ValueError("estimate() needs 1-D logs of equal length")
    inputs = np.array(logs[:1]).reshape(1, -1)
    measured = np.array(logs[1:])
    if not (np.all(np.isfinite(measured)) and np.all(np.isfinite(inputs))):
        raise ValueError("estimate() needs finite logs; use the classes to skip bad samples")
    kf, *efo = _convolve(_kernel(), np.vstack([measured, inputs]))
    return kf, (efo[0] if efo else None)
