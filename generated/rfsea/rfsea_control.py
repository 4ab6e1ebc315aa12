"""rfsea force and impedance controller: generated from templates/control.py.j2 by rfsea-gen 0.1.0.

Do not edit: change the topology file and run `rfsea-gen generate rfsea.toml`.

Reaction-force-sensing SEA, unlumped model: the motor housing floats on the spring
Topology file rfsea.toml, sha256 896713506f6d8ab11a3834d37db044faa7931000bbc518ec727ebc01a0f35df9.
Sample time 0.001 s. The Python twin of rfsea_control.h; only numpy is needed.

F_s = 141350.0*x_s (controlled force, N); x_l = 0.00012732365673542143*theta_m + 1.0*x_s (m).
Outer loop (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l, derivatives from
the filtered differentiator (state ``zi``, outputs [x_l, x_l', x_l'']).
Inner loop (state ``zc``): feedforward, PD feedback and disturbance observer on the
nominal model P_n, K_n = -402.6537042613118 N/(N m), w_n = 10.775058777249248 Hz, zeta_n = 0.06939136336247743;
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
REF_LIMIT = 370540544.0

#: The paper's impedances (M_g kg, B_g N s/m, K_g N/m).
IMPEDANCES = {
    "low": (100.0, 700.0, 2000.0),
    "middle": (100.0, 1000.0, 8000.0),
    "high": (100.0, 3000.0, 100000.0),
}

C_LOAD = np.array([0.00012732365673542143, 1.0])
C_FORCE = np.array([0.0, 141350.0])
IMP_A = np.array([
    [0.9953298477019402, 0.0009056898248631312],
    [-9.34030459611919, 0.8113796497262137],
])
IMP_B = np.array([
    [0.004670152298059802],
    [9.34030459611919],
])
IMP_C = np.array([
    [0.0, 0.0],
    [-4.670152298059595, 0.9056898248631068],
    [-9340.30459611919, -188.62035027378653],
])
IMP_D = np.array([
    [1.0],
    [4.670152298059595],
    [9340.30459611919],
])
LOOP_A = np.array([
    [0.9919586462624765, 0.0008772030618657787, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-16.082707475046515, 0.7544061237315439, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.19259381831814099, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.9919586462624764, 0.0008772030618657819, 0.0, 0.0],
    [0.0, 0.0, 0.0, -16.082707475046515, 0.7544061237315439, 0.0, 0.0],
    [5.0716632792436614e-05, 1.029548035353953e-06, 4.6999206048655983e-05, -5.0716632792436614e-05, -1.029548035353953e-06, 1.0, 0.0008807442498986343],
    [0.10143326558487323, 0.002059096070707906, 0.09399841209731197, -0.10143326558487323, -0.002059096070707906, 0.0, 0.7614884997972684],
])
LOOP_B = np.array([
    [4.386015309328962e-07, 0.0, 0.0],
    [0.000877203061865772, 0.0, 0.0],
    [0.0005962969091590706, 0.0, -84.28656810963463],
    [0.0, 0.0, 0.06199632639736309],
    [0.0, 0.0, 123.99265279472687],
    [-4.185145929738426e-08, 0.0, 0.005915703771685265],
    [-8.370291859476852e-05, 0.0, 11.83140754337053],
])
LOOP_C = np.array([
    [115.63259408731335, 2.347342548404129, 107.1569585010129, -115.63259408731334, -2.3473425484041295, 18334.07585335978, 8.07381594252601],
])
LOOP_D = np.array([
    [-0.09542023076930001, 0.0, 13487.649619240558],
])
#: at rest for constant samples y: zi = REST_IMP * (C_LOAD @ y), zc = REST_LOOP @ y
REST_IMP = np.array([1.0000000000000004, 0.0])
REST_LOOP = np.array([
    [0.0, 7.709687749224268],
    [0.0, 0.0],
    [0.0, 0.0],
    [0.0, 7.709687749224424],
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
