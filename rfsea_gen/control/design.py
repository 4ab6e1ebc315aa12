"""Design of the force and impedance controller (the paper's Fig. 12).

Nominal model ``P_n(s)`` (tau -> F_s with the external force zero, i.e. a free load)
    The exact transfer of the model has a rigid-body pole at s = 0 cancelled
    by a zero (F_s does not depend on where the load is), a real pole-zero
    pair that nearly cancels (the load's B/M corner against the reflected
    rotor's; -9.36 and -9.09 rad/s for the RFSEA) and one lightly damped
    complex pair (the spring resonance with the load free, 10.7 Hz). The
    choice is the second-order model
    ``P_n(s) = K_n w_n^2 / (s^2 + 2 zeta_n w_n s + w_n^2)`` with that complex
    pair and the exact DC gain ``K_n`` of the model. With more than one
    complex pair (a cable or belt transmission, a second spring) the pair is
    the one whose mode carries most of the low-frequency gain
    (:func:`dominant_pair`), not the fastest. Its sign is the model's:
    for the RFSEA ``K_n = -402.7 N/(N m)`` (x_s/tau_m is negative at low
    frequency), so all gains below carry ``1/K_n`` and no sign is guessed.

Inner spring-force loop (Fig. 12)
    ``tau = C_ff F_s^r + C_fb (F_s^r - F_s) - d_hat`` with

    * ``C_ff(s) = P_n(s)^-1 L(s)``, ``L = w_f^2/(s + w_f)^2``, the nominal
      inverse made proper by a critically damped low-pass (w_f = w_c);
    * ``C_fb(s) = (k_p + k_d s/(tau_d s + 1)) / K_n``, a PD on the spring-force
      error. Tuning rule: pole placement on ``P_n``. With the PD the nominal
      closed loop has the characteristic polynomial
      ``s^2 + (2 zeta_n w_n + k_d w_n^2) s + (1 + k_p) w_n^2``; it is made
      ``s^2 + 2 zeta_c w_c s + w_c^2`` with ``w_c = bandwidth * w_n`` (the
      ``[control]`` table's ``bandwidth``, default 2: twice the free-load
      resonance, so the loop damps it) and ``zeta_c = 0.7``:
      ``k_p = (w_c/w_n)^2 - 1``, ``k_d = 2 (zeta_c w_c - zeta_n w_n)/w_n^2``;
      the derivative filter is ten times faster, ``tau_d = 1/(10 w_c)``;
    * the disturbance observer ``d_hat = Q (P_n^-1 F_s - tau)`` with
      ``Q(s) = w_q^2/(s + w_q)^2`` (relative degree 2, so ``Q P_n^-1`` is
      proper) and ``w_q = w_c``. Q(0) = 1 gives the loop integral action:
      no steady-state force error, whatever the load does.

    The loop ``tau = v - Q P_n^-1 F_s + Q tau`` is closed in continuous time
    (``Q tau`` is strictly proper), and the whole inner controller (inputs
    ``F_s^r`` and ``y``, output ``tau``) is discretised by Tustin at the
    observer sample time. Tustin is a substitution ``s -> 2/T (z-1)/(z+1)``,
    so this equals the interconnection of the separately discretised blocks.

Outer loop: impedance (38)
    ``F_s^r = F_ref + M_g x_l'' + B_g x_l' + K_g x_l``; ``x_l`` is used as
    measured, its derivatives come from a critically damped second-order
    filtered differentiator ``D(s) = w_d^2/(s + w_d)^2`` (states: filtered x_l
    and its derivative; the second derivative from the filter equation),
    discretised by Tustin. Tuning rule for w_d: the fastest of
    ``DIFFERENTIATOR_LADDER * w_c`` (0.75, 0.5, 0.35, 0.25) for which every
    impedance target (the file's ``[control.impedance.*]``, or the defaults
    scaled from the plant) gives a stable closed loop on the model (the
    acceleration term ``M_g x_l''`` is positive feedback that a fast loop
    with lag destabilises; 0.75 w_c = 16.2 Hz for the RFSEA). The gains stay
    run-time parameters, so one generated controller serves every mode.

    Expected realised impedance. With perfect force tracking the stage
    presents ``F_ext = Z_exp(s) x_l`` with
    ``Z_exp = K_g + D(s) (B_g s + M_g s^2) + M_load s^2 + B_load s``
    (plus the housing's ``(M_s s^2 + B_s s)/K_s`` relative term, below 0.5 %
    under 2 Hz for the RFSEA), where ``M_load``, ``B_load`` are the mass and
    damping seen at the load when the controlled force is zero
    (:func:`load_dynamics`; ``M_l``, ``B_l`` for the RFSEA): the design does
    not compensate the load's own dynamics, and at low frequency
    ``Z_exp -> K_g + (B_g + B_load) s + (M_g + M_load) s^2``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import ControlError
from ..model import Model
from ..observers import Designs, tustin
from ..plant import plant_io
from ..topology import DEFAULT_BANDWIDTH, ControlSpec, ImpedanceTarget, StageSpec
from ..units import UnitError, format_dim, parse_unit
from .controller import StateSpaceBlock
from .defaults import locked_stiffness, scaled_impedances
from .modes import Mode, mode, mode_names
from .stability import check_stability, closed_loop

__all__ = ["NominalModel", "ControllerGains", "ControlUnits", "Signals", "ControllerDesign",
           "DIFFERENTIATOR_LADDER", "control_signals", "design_controller", "nominal_model",
           "dominant_pair", "load_dynamics"]

#: Differentiator cutoffs tried, fastest first, as fractions of w_c.
DIFFERENTIATOR_LADDER = (0.75, 0.5, 0.35, 0.25)


@dataclass(frozen=True)
class NominalModel:
    """``P_n(s) = gain w_n^2 / (s^2 + 2 zeta w_n s + w_n^2)`` (tau -> F_s, free load)."""

    gain: float
    wn: float
    zeta: float

    def __call__(self, s):
        s = np.asarray(s, dtype=complex)
        return self.gain * self.wn**2 / (s**2 + 2 * self.zeta * self.wn * s + self.wn**2)


@dataclass(frozen=True)
class ControllerGains:
    """The tuned values of the controller (see the module docstring)."""

    kp: float        # feedback gain k_p
    kd: float        # derivative gain k_d [s]
    tau_d: float     # derivative filter time constant [s]
    wc: float        # loop bandwidth w_c [rad/s]
    zeta_c: float    # loop damping
    wf: float        # feedforward low-pass [rad/s]
    wq: float        # disturbance observer Q filter [rad/s]
    wd: float        # impedance differentiator [rad/s]


@dataclass(frozen=True)
class ControlUnits:
    """The units of the controller's signals and targets, as the topology writes
    them: the estimated input (``force``), the load coordinate (``load``), the
    command, and the impedance targets' mass (or inertia), damping and stiffness."""

    force: str = ""
    load: str = ""
    command: str = ""
    mass: str = ""
    damping: str = ""
    stiffness: str = ""


@dataclass(frozen=True)
class Signals:
    """How a controller meets the model, without any controller design.

    ``c_load @ y`` is ``x_l`` (the coordinate named ``load``); ``c_force @ y``
    is ``F_s``. ``load_mass`` and ``load_damping`` are ``M_load`` and
    ``B_load`` (:func:`load_dynamics`). ``command`` names the known input the
    controller drives, ``force`` the estimated input whose static estimate it
    controls; ``path`` is the topology file, for messages. ``units`` are
    their units; ``stage`` the file's closed-loop application (None: one
    axis); ``impedances`` the impedance targets (``scaled`` when they are the
    defaults of :mod:`rfsea_gen.control.defaults`), ``source`` who chose
    them. Enough for ``open`` mode, which needs no controller design.
    """

    sample_time: float
    load: str
    c_load: np.ndarray
    c_force: np.ndarray
    load_mass: float
    load_damping: float
    command: str = ""
    force: str = ""
    path: str = ""
    units: ControlUnits = ControlUnits()
    stage: StageSpec | None = None
    impedances: tuple[ImpedanceTarget, ...] = ()
    scaled: bool = False
    source: str = ""

    @property
    def impedance_gains(self) -> dict[str, tuple[float, float, float]]:
        """Each impedance target's ``(M_g, B_g, K_g)``, by mode name (without the
        ``impedance-`` prefix)."""
        return {t.name: (t.mass, t.damping, t.stiffness) for t in self.impedances}

    @property
    def modes(self) -> tuple[str, ...]:
        """Every mode this controller has."""
        return mode_names(self.impedance_gains)

    @property
    def axes(self) -> tuple[str, ...]:
        """The axes of the closed-loop application (one, ``x``, without a stage)."""
        return self.stage.axes if self.stage is not None else ("x",)

    def mode(self, name: str, impedance=None) -> Mode:
        """The mode ``name`` of this controller (:func:`~rfsea_gen.control.modes.mode`)."""
        return mode(name, impedance, self.path, self.impedance_gains)


@dataclass(frozen=True)
class ControllerDesign(Signals):
    """The discretised controller of one model (and its :class:`Signals`).

    ``impedance``: the filtered differentiator, ``x_l -> [x_l, x_l', x_l'']``
    (state ``zi``). ``loop``: the inner force loop, ``[F_s^r, y] -> tau``
    (state ``zc``). ``nominal`` and ``gains``: the nominal model and the tuned values.
    """

    nominal: NominalModel | None = None
    gains: ControllerGains | None = None
    impedance: StateSpaceBlock | None = None
    loop: StateSpaceBlock | None = None


def _load_row(model: Model):
    """The load coordinate's name and its row ``c_l`` with ``x_l = c_l @ y``.

    The load coordinate is the one the first estimated input acts on: its row
    of ``model.embedding`` (equal to the input's column of ``model.forcing``)
    composed with the measured map ``q = pinv(C_q) y``.
    """
    est = model.all_inputs.index(model.estimated[0])
    acts_on = model.forcing[:, est]          # d(acts_on)/dq: the virtual work's coordinate
    name = next((c for c, row in zip(model.coordinates, model.embedding)
                 if np.allclose(row, acts_on, rtol=1e-12, atol=1e-15)), "load")
    measured = model.measured_coordinates_matrix
    if measured is not None:
        return name, acts_on @ np.linalg.pinv(measured)
    # a sensor on an expression: the least-squares row over the measured signals'
    # rows (exact when they determine the load coordinate; only open mode,
    # which just reports x_l, runs on such sensors)
    rows = np.array([model.signal_row(y) for y in model.outputs])
    load_row = np.concatenate([acts_on, np.zeros(rows.shape[1] - len(acts_on))])
    return name, np.linalg.lstsq(rows.T, load_row, rcond=None)[0]


def nominal_model(model: Model, designs: Designs) -> NominalModel:
    """The second-order nominal model of tau -> F_s with the external force zero.

    The poles are the complex pair that carries most of the transfer's
    low-frequency gain (:func:`dominant_pair`: the spring resonance with the
    load free, not a faster mode the command hardly excites; without a complex
    pair, the two fastest poles); the gain is the model's exact DC gain
    (Richardson extrapolation of the transfer at s -> 0, which removes the
    cancelled rigid-body pole).
    """
    A, b, cF = _nominal_io(model, designs)
    poles = np.linalg.eigvals(A)
    p = dominant_pair(A, b, cF)
    if p is not None:
        wn, zeta = abs(p), -p.real / abs(p)
    else:
        p1, p2 = sorted(poles, key=abs)[-2:]
        wn = float(np.sqrt(abs(p1 * p2)))
        zeta = float(-(p1 + p2).real / (2 * wn))

    def P(s):
        return cF @ np.linalg.solve(s * np.eye(len(A)) - A, b)

    eps = 1e-6 * wn
    gain = float(2 * P(eps) - P(2 * eps))
    return NominalModel(gain, float(wn), float(zeta))


def _nominal_io(model: Model, designs: Designs):
    """``(A, b, c)``: the plant's state matrix, the command's column and the static
    force row ``F_s = c x`` (the static estimate of the first estimated input)."""
    sp = plant_io(model, designs.model, actuated=True)
    return sp.A, sp.b_tau, designs.static_row @ sp.C_y


def dominant_pair(A, b, c) -> complex | None:
    """The complex pole (upper half plane) of ``c (sI - A)^-1 b`` whose mode carries
    most of the transfer's low-frequency gain, or None without a complex pole.

    In the modal expansion ``sum r_i / (s - p_i)`` each mode adds ``-r_i/p_i``
    to the gain well below its frequency; the pair with the largest
    ``|r_i/p_i|`` is the resonance that shapes the command -> force transfer
    (for a cable or belt drive, the spring's, not a stiff transmission mode
    that the command barely excites). Poles with no residue (unobservable or
    uncontrollable) do not count.
    """
    poles, V = np.linalg.eig(A)
    scale = np.abs(poles).max()
    upper = poles.imag > 1e-9 * scale
    if not np.any(upper):
        return None
    residues = (c @ V) * np.linalg.solve(V, b)
    weight = np.where(upper, np.abs(residues / np.where(upper, poles, 1.0)), -1.0)
    return complex(poles[int(np.argmax(weight))])


def load_dynamics(model: Model, designs: Designs) -> tuple[float, float]:
    """``(M_load, B_load)``: ``F_ext = M_load x_l'' + B_load x_l'`` when ``F_s = 0``.

    From the EFO operator ``F_ext = P0 y + P1 y' + P2 y''``: the measured
    signals that have ``P0 y = 0`` and unit ``x_l`` are ``g``; then
    ``B_load = P1 g`` and ``M_load = P2 g`` (``B_l``, ``M_l`` for the RFSEA).
    """
    op = designs.efo.operator
    c_l = _load_row(model)[1]
    g = np.linalg.lstsq(np.vstack([op[0][0], c_l]), np.array([0.0, 1.0]), rcond=None)[0]
    return float(op[2][0] @ g), float(op[1][0] @ g)


def _differentiator(w) -> StateSpaceBlock:
    """Filtered differentiator: ``x_l`` itself, and ``s D(s) x_l``, ``s^2 D(s) x_l`` with
    ``D = w^2/(s + w)^2``; states [x_f, x_f'], outputs [x_l, x_f', x_f'']."""
    A = np.array([[0.0, 1.0], [-w * w, -2 * w]])
    B = np.array([[0.0], [w * w]])
    C = np.vstack([np.zeros((1, 2)), [[0.0, 1.0]], A[1:]])
    D = np.array([[1.0], [0.0], [w * w]])
    return StateSpaceBlock(A, B, C, D)


def _series_biproper(num, den) -> StateSpaceBlock:
    """Controllable canonical form of ``num(s)/den(s)`` (same degree, monic den)."""
    num, den = np.asarray(num, float), np.asarray(den, float)
    num, den = num / den[0], den / den[0]
    n = len(den) - 1
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -den[1:][::-1]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    d = num[0]
    C = (num[1:] - d * den[1:])[::-1][None]
    return StateSpaceBlock(A, B, C, np.array([[d]]))


def _inner_loop(Pn: NominalModel, c_force, n_y, gains: ControllerGains) -> StateSpaceBlock:
    """The continuous inner controller ``[F_s^r, y] -> tau`` as one state space."""
    Kn, wn, zn = Pn.gain, Pn.wn, Pn.zeta
    tau_d, wf, wq = gains.tau_d, gains.wf, gains.wq
    kp, kd = gains.kp, gains.kd
    inv_num = np.array([1.0, 2 * zn * wn, wn * wn]) / (Kn * wn * wn)   # P_n^-1 numerator
    ff = _series_biproper(inv_num * wf**2, [1.0, 2 * wf, wf**2])       # C_ff = P_n^-1 L
    fb = _series_biproper(np.array([kp * tau_d + kd, kp]) / Kn, [tau_d, 1.0])  # C_fb
    dobF = _series_biproper(inv_num * wq**2, [1.0, 2 * wq, wq**2])     # Q P_n^-1 on F_s
    q = _series_biproper([0.0, 0.0, wq**2], [1.0, 2 * wq, wq**2])      # Q on tau
    n_in = 1 + n_y
    # inputs w = [F_r, y]; F_s = c_force @ y; e = F_r - F_s
    sel_r = np.zeros((1, n_in))
    sel_r[0, 0] = 1.0
    sel_F = np.concatenate([[0.0], c_force])[None]
    # v = v_ff + v_fb - Q P_n^-1 F_s: each block, its input selection and its sign
    blocks = [(ff, sel_r, 1.0), (fb, sel_r - sel_F, 1.0), (dobF, sel_F, -1.0)]
    N = sum(b.A.shape[0] for b, _, _ in blocks) + q.A.shape[0]
    A = np.zeros((N, N))
    B = np.zeros((N, n_in))
    Cv = np.zeros((1, N))
    Dv = np.zeros((1, n_in))
    offset = 0
    for block, sel, sign in blocks:
        k = block.A.shape[0]
        A[offset:offset + k, offset:offset + k] = block.A
        B[offset:offset + k] = block.B @ sel
        Cv[0, offset:offset + k] = sign * block.C[0]
        Dv += sign * block.D @ sel
        offset += k
    # tau = v + Q tau, with Q tau = qC zq (strictly proper)
    Cu = Cv.copy()
    Cu[0, offset:] = q.C[0]
    Du = Dv
    A[offset:, offset:] = q.A
    A[offset:] += q.B @ Cu
    B[offset:] += q.B @ Du
    return StateSpaceBlock(A, B, Cu, Du)


def _units(model: Model, load: str, spec: ControlSpec | None) -> ControlUnits:
    """The units of the signals; the targets' as the file writes them, or derived
    from the estimated input's and the load coordinate's (kg*m^2 for N*m on rad)."""
    force, command = model.units.get(model.estimated[0], ""), model.units.get(model.inputs[0], "")
    load_unit = model.units.get(load, "")
    if spec is not None and spec.impedances:
        return ControlUnits(force, load_unit, command, *spec.impedances[0].units)
    per = f"({load_unit})" if any(c in load_unit for c in "*/") else load_unit
    try:
        mass = format_dim(parse_unit(force) / parse_unit(load_unit) * parse_unit("s") ** 2)
    except UnitError:
        mass = f"{force}*s^2/{per}"
    return ControlUnits(force, load_unit, command, mass, f"{force}*s/{per}", f"{force}/{per}")


def control_signals(model: Model, designs: Designs, spec: ControlSpec | None = None) -> Signals:
    """How a controller meets ``model``: enough to run ``open`` mode, no design.

    Needs no EFO: without one the static force row is the observers' own
    (``designs.static_row``; NaN entries when the sensors do not determine
    it, so its estimate is left out), and the load's mass and damping, which
    only the EFO's operator gives, are NaN (nothing in ``open`` mode uses them;
    the ``push`` profile is then not offered). ``spec`` is the topology's
    ``[control]`` section (None: scaled default targets, no stage). Raises a
    :class:`ControlError` at key ``inputs`` when the topology has no known
    input to actuate.
    """
    if not model.inputs:
        raise ControlError(model.path, "inputs", "the controller needs a known input (an "
                           f"actuator); topology {model.name} has none")
    load, c_load = _load_row(model)
    static = designs.static_row
    n_y = len(model.outputs)
    M_load, B_load = load_dynamics(model, designs) if designs.efo is not None else (np.nan,
                                                                                     np.nan)
    return Signals(sample_time=designs.kalman.sample_time, load=load, c_load=c_load,
                   c_force=static if static is not None else np.full(n_y, np.nan),
                   load_mass=M_load, load_damping=B_load,
                   command=model.inputs[0], force=model.estimated[0], path=model.path,
                   units=_units(model, load, spec), stage=spec.stage if spec else None,
                   impedances=spec.impedances if spec else (),
                   source=spec.source if spec else "")


def _need_efo(model: Model, designs: Designs) -> None:
    """Refuse a controller design without the EFO's model inverse.

    The controller feeds back the spring force and the load position, and its
    impedance law uses the load's mass and damping: all read from the measured
    coordinates through the EFO's model inverse. Without that inverse the
    sensors do not determine them; feeding back the Kalman filter's estimate
    instead would be another controller, whose loop (with the filter's
    dynamics inside it) the stability checks here do not cover. ``open``
    mode needs no design (:func:`control_signals`).
    """
    if designs.efo is None:
        raise ControlError(model.path, "model.measured", "the controller reads the spring "
                           "force, the load position and the load's dynamics through the "
                           "EFO's model inverse, which these sensors do not determine "
                           "(no EFO)")


def _targets(model: Model, signals: Signals, Pn: NominalModel) -> Signals:
    """The signals with their impedance targets: the file's, or scaled defaults."""
    if signals.impedances:
        return signals
    u = signals.units
    stiffness = locked_stiffness(model, signals.command, signals.force)
    return replace(signals, impedances=scaled_impedances(signals.load_mass, stiffness, Pn.wn,
                                                         (u.mass, u.damping, u.stiffness)),
                   scaled=True)


def design_controller(model: Model, designs: Designs,
                      spec: ControlSpec | None = None) -> ControllerDesign:
    """Design the force and impedance controller at the observer sample time.

    ``spec`` is the topology's ``[control]`` section: its impedance targets,
    the loop bandwidth (``bandwidth`` times the free-load resonance) and the
    stage; without it (or without targets) the targets are scaled from the
    plant (:mod:`rfsea_gen.control.defaults`), never taken from the paper.

    Raises
    ------
    ControlError
        At ``model.path``: key ``inputs`` when the topology has no known input
        to actuate; ``model.measured`` without an EFO; ``control`` (or
        ``control.bandwidth`` with a ``[control]`` table) when the inner loop
        is unstable on the model by itself; ``control.impedance.<name>``
        when no differentiator cutoff keeps the file's target ``<name>``
        stable, ``control`` when none keeps the scaled defaults stable.
    """
    signals = control_signals(model, designs, spec)
    _need_efo(model, designs)
    T = signals.sample_time
    Pn = nominal_model(model, designs)
    signals = _targets(model, signals, Pn)
    bandwidth = spec.bandwidth if spec is not None else DEFAULT_BANDWIDTH
    wc, zc = bandwidth * Pn.wn, 0.7
    gains = ControllerGains(kp=(wc / Pn.wn) ** 2 - 1, kd=2 * (zc * wc - Pn.zeta * Pn.wn) / Pn.wn**2,
                            tau_d=1 / (10 * wc), wc=wc, zeta_c=zc, wf=wc, wq=wc, wd=0.0)
    loop = StateSpaceBlock(*tustin(*_inner_loop(Pn, signals.c_force, len(model.outputs), gains),
                                   T))
    _check_inner_loop(model, designs, signals, Pn, gains, loop, spec)
    failed = None
    for factor in DIFFERENTIATOR_LADDER:
        gains = replace(gains, wd=factor * wc)
        ctl = ControllerDesign(**{f.name: getattr(signals, f.name) for f in fields(Signals)},
                               nominal=Pn, gains=gains, loop=loop,
                               impedance=StateSpaceBlock(*tustin(*_differentiator(gains.wd), T)))
        failed = _unstable_target(ctl, model, designs)
        if failed is None:
            return ctl
    if signals.scaled:
        raise ControlError(model.path, "control", "no differentiator cutoff keeps the default "
                           f"impedances (scaled from the plant) stable on {model.name}")
    raise ControlError(model.path, f"control.impedance.{failed}", f"impedance-{failed}: no "
                       f"differentiator cutoff keeps it stable on {model.name}; choose a "
                       "stiffer-damped or heavier impedance")


def _check_inner_loop(model, designs, signals, Pn, gains, loop, spec) -> None:
    """Refuse an inner force loop that is unstable on the model by itself (the
    ``zero-force`` mode, no impedance): no differentiator can help it, and the
    message names the resonance it was tuned on and where it goes unstable (a
    transmission mode the second-order nominal model leaves out, say)."""
    ctl = ControllerDesign(**{f.name: getattr(signals, f.name) for f in fields(Signals)},
                           nominal=Pn, gains=replace(gains, wd=gains.wc), loop=loop,
                           impedance=StateSpaceBlock(*tustin(*_differentiator(gains.wc),
                                                             signals.sample_time)))
    m = ctl.mode("zero-force")
    try:
        check_stability(ctl, model, designs, m)
        return
    except ControlError:
        pass
    eig = np.linalg.eigvals(closed_loop(ctl, model, designs, m))
    worst = eig[int(np.argmax(np.abs(eig)))]
    hz = abs(np.log(complex(worst))) / (2 * np.pi * signals.sample_time)
    key = "control.bandwidth" if spec is not None else "control"
    raise ControlError(model.path, key, f"the inner force loop ({gains.wc / (2 * np.pi):.3g} "
                       f"Hz, tuned on the {Pn.wn / (2 * np.pi):.3g} Hz resonance) is unstable "
                       f"on {model.name} by itself: a closed-loop pole at {hz:.3g} Hz "
                       f"(|z| = {abs(worst):.4g}), a mode the second-order nominal model "
                       "leaves out")


def _unstable_target(ctl: ControllerDesign, model: Model, designs: Designs) -> str | None:
    """The name of the first impedance target whose closed loop is unstable, or None."""
    for name in ctl.impedance_gains:
        try:
            check_stability(ctl, model, designs, ctl.mode(f"impedance-{name}"))
        except ControlError:
            return name
    return None
