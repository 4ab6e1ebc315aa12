"""fsea force and impedance controller: generated from templates/control.py.j2 by rfsea-gen 0.1.0.

Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.

Force-sensing SEA: grounded stator, spring between the screw nut and the load
Topology file fsea.toml, sha256 b93922aeaa9d8017396d2775abad017770c028cb0a57a303926e159f24513947.
Sample time 0.001 s. The Python twin of fsea_control.h; only numpy is needed.

F_s = -1.367634656782371e-11*theta_m + 141350.0*x_s (controlled force, N); x_l = 0.0001273236567353246*theta_m + 1.0*x_s (m).
Outer loop (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l, derivatives from
the filtered differentiator (state ``zi``, outputs [x_l, x_l', x_l'']).
Inner loop (state ``zc``): feedforward, PD feedback and disturbance observer on the
nominal model P_n, K_n = -402.6576425152598 N/(N m), w_n = 13.10787397686307 Hz, zeta_n = 0.06110823284691106;
inputs [F_s^r, theta_m, x_s], output tau_m. Modes: ``open`` (the command is
``ref``), ``zero-force`` (F_s^r = ref) and ``impedance`` (the gains of the constructor).

Faults set bits of ``status`` until the next reset: STATUS_INVALID (a non-finite
ref or sample) and STATUS_RANGE (a sample beyond its sensor's limit, LIMITS,
or, but in open mode, a ref beyond REF_LIMIT, the largest force the sensors
can show) keep the state and return the last command; STATUS_STATE (the state or the
command became non-finite) restarts at rest at the current samples
(``rest_from``) and returns the last command. As the header does.
"""

import numpy as np

__all__ = ["TS", "MEASURED", "IMPEDANCES", "C_LOAD", "C_FORCE", "IMP_A", "IMP_B", "IMP_C",
           "IMP_D", "LOOP_A", "LOOP_B", "LOOP_C", "LOOP_D", "LIMITS", "REF_LIMIT", "REST_IMP", "REST_LOOP", "STATUS_INVALID", "STATUS_RANGE",
           "STATUS_STATE", "Controller"]

TS = 0.001
MEASURED = ("theta_m", "x_s", )
STATUS_INVALID = 1
STATUS_RANGE = 4
STATUS_STATE = 8
#: the largest |sample| each sensor reports, in MEASURED order
LIMITS = np.array([674651.8852261009, 2621.44, ])
#: the largest |ref| accepted but in open mode (N): |F_s| at the sensor limits
REF_LIMIT = 370540544.00000924

#: The paper's impedances (M_g kg, B_g N s/m, K_g N/m).
IMPEDANCES = {
    "low": (100.0, 700.0, 2000.0),
    "middle": (100.0, 1000.0, 8000.0),
    "high": (100.0, 3000.0, 100000.0),
}

C_LOAD = np.array([0.0001273236567353246, 1.0])
C_FORCE = np.array([-1.367634656782371e-11, 141350.0])
IMP_A = np.array([
    [0.9984299744872797, 0.0009447488545596548],
    [-3.140051025441105, 0.8894977091194007],
])
IMP_B = np.array([
    [0.0015700255127203554],
    [3.140051025441105],
])
IMP_C = np.array([
    [0.0, 0.0],
    [-1.5700255127205525, 0.9447488545597005],
    [-3140.0510254411042, -110.50229088059925],
])
IMP_D = np.array([
    [1.0],
    [1.5700255127205525],
    [3140.0510254411042],
])
LOOP_A = np.array([
    [0.9884199237232163, 0.0008536054378873594, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-23.160152553567272, 0.707210875774714, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.09673654362425219, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.9884199237232163, 0.0008536054378873618, 0.0, 0.0],
    [0.0, 0.0, 0.0, -23.160152553567272, 0.707210875774714, 0.0, 0.0],
    [7.050557410335987e-05, 1.1996262187289465e-06, 5.1574262116240325e-05, -7.050557410335987e-05, -1.1996262187289465e-06, 1.0, 0.0008585766293158275],
    [0.14101114820671973, 0.002399252437457893, 0.10314852423248065, -0.14101114820671973, -0.002399252437457893, 0.0, 0.7171532586316551],
])
LOOP_B = np.array([
    [4.268027189436797e-07, 0.0, 0.0],
    [0.000853605437887357, 0.0, 0.0],
    [0.0005483682718121261, 7.499674532101191e-15, -77.51185522064402],
    [0.0, -5.837101900363411e-18, 0.06032856432269047],
    [0.0, -1.167420380072641e-14, 120.65712864537791],
    [-3.817371249716673e-08, -5.220769218917154e-19, 0.0053958542614745185],
    [-7.634742499433346e-05, -1.0441538437834309e-15, 10.791708522949037],
])
LOOP_C = np.array([
    [165.1947632336051, 2.810727686313664, 120.83864471127265, -165.1947632336051, -2.810727686313664, 27132.15207589097, 11.64751583770145],
])
LOOP_D = np.array([
    [-0.0894411183500548, -1.2232277319690867e-12, 12642.502078780248],
])
#: at rest for constant samples y: zi = REST_IMP * (C_LOAD @ y), zc = REST_LOOP @ y
REST_IMP = np.array([1.0000000000000004, 0.0])
REST_LOOP = np.array([
    [0.0, 5.2096862646443],
    [0.0, 0.0],
    [0.0, 0.0],
    [0.0, 5.2096862646439694],
    [0.0, 0.0],
    [0.0, 0.0],
    [0.0, 0.0],
])


def _rejected(ref, y):
    """0 for a finite ref and samples within their limits, else the status flag."""
    if np.isfinite(ref) and np.all(np.abs(y) <= LIMITS):   # False for NaN too
        return 0
    return STATUS_RANGE if np.isfinite(ref) and np.all(np.isfinite(y)) else STATUS_INVALID


class Controller:
    """One axis: ``step(ref, theta_m, x_s)`` returns the command at k."""

    def __init__(self, mode="zero-force", M_g=0.0, B_g=0.0, K_g=0.0):
        if mode not in ("open", "zero-force", "impedance"):
            raise ValueError(f"unknown mode {mode!r}: open, zero-force or impedance")
        self.mode = mode
        gains = (K_g, B_g, M_g) if mode == "impedance" else (0.0, 0.0, 0.0)
        self.gains = np.array(gains, dtype=float)
        self.reset()

    def reset(self):
        self.zi = np.zeros(2)
        self.zc = np.zeros(7)
        self.tau = 0.0
        self.status = 0

    def rest_from(self, theta_m, x_s):
        """Put the filters at rest at the samples (mode, gains, command and status
        kept); samples not finite or beyond their limits change only the status."""
        y = np.array([theta_m, x_s], dtype=float)
        flag = _rejected(0.0, y)
        if flag:
            self.status |= flag
            return
        self.zi = REST_IMP * float(C_LOAD @ y)
        self.zc = REST_LOOP @ y

    def step(self, ref, theta_m, x_s):
        """The command at k from ``ref`` and the samples at k."""
        y = np.array([theta_m, x_s], dtype=float)
        flag = _rejected(ref, y)
        if flag:
            self.status |= flag
            return self.tau
        if self.mode == "open":
            self.tau = float(ref)
            return self.tau
        if not abs(ref) <= REF_LIMIT:
            self.status |= STATUS_RANGE
            return self.tau
        x_l = C_LOAD @ y
        d = IMP_C @ self.zi + IMP_D[:, 0] * x_l
        F_r = ref + self.gains @ d
        u = np.concatenate([[F_r], y])
        with np.errstate(all="ignore"):   # an absurd ref may overflow: caught below
            tau = float(LOOP_C[0] @ self.zc + LOOP_D[0] @ u)
            zi = IMP_A @ self.zi + IMP_B[:, 0] * x_l
            zc = LOOP_A @ self.zc + LOOP_B @ u
        if not (np.isfinite(tau) and np.all(np.isfinite(zi)) and np.all(np.isfinite(zc))):
            self.status |= STATUS_STATE
            self.rest_from(*y)
            return self.tau
        self.zi, self.zc, self.tau = zi, zc, tau
        return tau
