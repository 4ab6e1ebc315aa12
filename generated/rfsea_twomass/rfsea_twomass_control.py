"""rfsea_twomass force and impedance controller: generated from templates/control.py.j2 by rfsea-gen 0.1.0.

Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.

Reaction-force-sensing SEA, two-mass model: massless housing on the spring
Topology file rfsea_twomass.toml, sha256 7e38efeab32c9c9051675510fea6a438d3b98d4aa3a7fb6654d65641eb589591.
Sample time 0.001 s. The Python twin of rfsea_twomass_control.h; only numpy is needed.

F_s = 141350.0*x_s (controlled force, N); x_l = 0.00012732365673542143*theta_m + 1.0*x_s (m).
Outer loop (38): F_s^r = ref + M_g x_l'' + B_g x_l' + K_g x_l, derivatives from
the filtered differentiator (state ``zi``, outputs [x_l, x_l', x_l'']).
Inner loop (state ``zc``): feedforward, PD feedback and disturbance observer on the
nominal model P_n, K_n = -678.5532656839137 N/(N m), w_n = 10.694612042341697 Hz, zeta_n = 0.0760541799091267;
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
    [0.9978867231595835, 0.000936044688127677],
    [-4.226553680833374, 0.872089376255434],
])
IMP_B = np.array([
    [0.002113276840416678],
    [4.226553680833374],
])
IMP_C = np.array([
    [0.0, 0.0],
    [-2.113276840416687, 0.936044688127717],
    [-4226.553680833373, -127.91062374456615],
])
IMP_D = np.array([
    [1.0],
    [2.113276840416687],
    [4226.553680833373],
])
LOOP_A = np.array([
    [0.9920707659421107, 0.000878034207215521, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-15.85846811577865, 0.7560684144310275, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.1961992258834926, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.9920707659421107, 0.0008780342072155184, 0.0, 0.0],
    [0.0, 0.0, 0.0, -15.85846811577865, 0.7560684144310275, 0.0, 0.0],
    [2.9729511729460746e-05, 6.053292462687505e-07, 2.7650395838743227e-05, -2.9729511729460746e-05, -6.053292462687505e-07, 1.0, 0.0008815291326262346],
    [0.05945902345892149, 0.001210658492537501, 0.05530079167748645, -0.05945902345892149, -0.001210658492537501, 0.0, 0.7630582652524691],
])
LOOP_B = np.array([
    [4.390171036077605e-07, 0.0, 0.0],
    [0.0008780342072155137, 0.0, 0.0],
    [0.0005980996129417463, 0.0, -84.54138028931584],
    [0.0, 0.0, 0.06205506759495625],
    [0.0, 0.0, 124.11013518991287],
    [-2.481865722132198e-08, 0.0, 0.003508117198233861],
    [-4.963731444264395e-05, 0.0, 7.016234396467722],
])
LOOP_C = np.array([
    [67.71834510580435, 1.3788283902706135, 62.98250253012392, -67.71834510580435, -1.3788283902706133, 18061.332901903883, 7.960795563544501],
])
LOOP_D = np.array([
    [-0.05653232417909711, 0.0, 7990.844022715377],
])
#: at rest for constant samples y: zi = REST_IMP * (C_LOAD @ y), zc = REST_LOOP @ y
REST_IMP = np.array([1.000000000000005, 0.0])
REST_LOOP = np.array([
    [0.0, 7.8261112160275506],
    [0.0, 0.0],
    [0.0, 0.0],
    [0.0, 7.826111216027701],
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
