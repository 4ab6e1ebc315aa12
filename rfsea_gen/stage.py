"""Closed-loop simulation of a topology's application under force or impedance control.

The application is the file's ``[control.stage]`` table (the RFSEA's is the
paper's two-axis XY stage), or one axis, ``x``, without one. Each axis is an
independent instance of the topology, driven by the controller of
:mod:`rfsea_gen.control` (or, in ``open`` mode, by the reference itself: no
controller design is needed) and watched by both observers.

Plant and digital part
    The torque is held over each sample (zero-order hold), the encoders are
    quantised, and the controller and observers see only quantised samples
    (:mod:`rfsea_gen.plant`). The default integrator is exact for a linear
    plant (:func:`~rfsea_gen.plant.plant_discretisation`: zero-order hold for
    the torque, the external force piecewise linear, or a local cubic, on a
    grid ``substeps`` times finer than the sample time); ``integrator="ivp"`` integrates the
    plant with ``solve_ivp`` per sample instead. The controller and both
    observers run as one discrete system.

Results
    An :class:`AxisResult` per axis: the samples, the three estimates
    (:class:`~rfsea_gen.estimates.Estimates`) and the RMS and mean of their
    errors after the profile's settling time. :func:`realised_impedance`
    measures the impedance the stage presents from a sinusoidal run.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .control import Mode, Signals, StateSpaceBlock, check_stability, controller_matrices
from .errors import ControlError
from .estimates import Estimates, error_statistics, estimates_figure
from .model import Model
from .observers import Designs
from .plant import SampledPlant, plant_discretisation, plant_io, quantise, sensor_steps
from .profiles import Profile, zero
from .progress import chunked, part

__all__ = ["Excitation", "SimulationOptions", "AxisResult", "INTEGRATORS", "simulate_axis",
           "simulate_stage", "realised_impedance", "figure"]

#: The plant integrators of a closed-loop run.
INTEGRATORS = ("exact", "ivp")


@dataclass(frozen=True)
class Excitation:
    """What drives one axis: the external force ``force(t)`` on the plant's first
    estimated input, a ``torque(t)`` added to the command, and the controller's
    ``reference(t)`` (``F_ref``, or the torque itself in ``open`` mode; zero when
    None), over ``duration`` seconds; ``settle`` seconds are left out of the
    error statistics."""

    force: Callable
    duration: float
    settle: float = 1.0
    torque: Callable = zero
    reference: Callable | None = None

    @classmethod
    def of(cls, prof: Profile, axis: str | None = None, **changes) -> "Excitation":
        """The excitation of one axis of a profile (its first when None); ``changes``
        replace its fields (e.g. ``duration``)."""
        force = prof.forces[axis if axis is not None else next(iter(prof.forces))]
        return replace(cls(force, prof.duration, prof.settle, prof.torque), **changes)


@dataclass(frozen=True)
class SimulationOptions:
    """How an axis is simulated: the plant ``integrator`` (one of
    :data:`INTEGRATORS`), the force grid of the exact one (``substeps`` per
    sample) and how it holds the force between grid points (``force_hold``,
    one of :data:`~rfsea_gen.plant.FORCE_HOLDS`: ``"linear"``, exact for the
    piecewise-linear forces of CSV profiles and kinked profiles, or
    ``"cubic"`` for smooth ones), and whether the encoders are quantised."""

    integrator: str = "exact"
    substeps: int = 10
    force_hold: str = "linear"
    quantise: bool = True


@dataclass(frozen=True)
class AxisResult:
    """One axis of a closed-loop run: samples, estimates and their error statistics
    after ``settle`` seconds."""

    axis: str
    t: np.ndarray
    true_force: np.ndarray
    torque: np.ndarray          # applied
    torque_ctl: np.ndarray      # the controller's command
    reference: np.ndarray       # ref input of the controller
    measurements: np.ndarray    # quantised samples
    coordinates: np.ndarray     # plant coordinates at the samples
    load_position: np.ndarray
    estimates: Estimates
    settle: float
    rms: Estimates
    mean_error: Estimates
    force_name: str = ""        # the estimated input
    force_unit: str = ""        # its unit, as the topology writes it


def _digital(ctl: Signals, designs: Designs, m: Mode) -> StateSpaceBlock:
    """Controller and both observers as one discrete system.

    State ``[zi, zc, x_kf, xi_efo]``; inputs ``[ref, tau_add, y]``; outputs
    ``[tau, tau_ctl, F_kf, F_efo]`` with ``tau = tau_ctl + tau_add`` applied.
    """
    cA, cB, cC, cD = controller_matrices(ctl, m)
    kf, efo = designs.kalman, designs.efo
    n_y, n_c, n_k = kf.C.shape[0], cA.shape[0], kf.Ad.shape[0]
    order = efo.order if efo is not None else 0   # no EFO: its output row stays zero
    n_e = n_y * order
    N, n_in = n_c + n_k + n_e, 2 + n_y
    A, B = np.zeros((N, N)), np.zeros((N, n_in))
    C, D = np.zeros((4, N)), np.zeros((4, n_in))
    # controller
    A[:n_c, :n_c] = cA
    B[:n_c, [0] + list(range(2, n_in))] = cB
    C[1, :n_c] = cC[0]
    D[1, [0] + list(range(2, n_in))] = cD[0]
    C[0], D[0] = C[1], D[1]
    D[0, 1] += 1.0
    # Kalman filter: x+ = Ad (I - M C) x + Ad M y + Bd tau
    ks = slice(n_c, n_c + n_k)
    I_MC = np.eye(n_k) - kf.M @ kf.C
    A[ks, ks] = kf.Ad @ I_MC
    B[ks, 2:] = kf.Ad @ kf.M
    A[ks] += kf.Bd[:, :1] @ C[:1]
    B[ks] += kf.Bd[:, :1] @ D[:1]
    est = n_k - len(designs.model.estimated)
    C[2, ks] = I_MC[est]
    D[2, 2:] = kf.M[est]
    # EFO: xi_j+ = Af xi_j + bf y_j; F = sum G_j xi_j + H y
    if efo is None:
        return StateSpaceBlock(A, B, C, D)
    for j in range(n_y):
        es = slice(n_c + n_k + j * order, n_c + n_k + (j + 1) * order)
        A[es, es] = efo.Af
        B[es, 2 + j] = efo.bf
        C[3, es] = efo.G[0, j]
    D[3, 2:] = efo.H[0]
    return StateSpaceBlock(A, B, C, D)


def simulate_axis(designs: Designs, ctl: Signals, plant: Model, m: Mode,
                  excitation: Excitation, options: SimulationOptions = SimulationOptions(),
                  axis: str = "x", progress=None) -> AxisResult:
    """Closed-loop run of one axis of ``plant`` under the controller ``ctl`` in mode ``m``
    (a :class:`~rfsea_gen.control.ControllerDesign`; plain
    :class:`~rfsea_gen.control.Signals` for ``open`` mode).

    ``progress(done, total, text)``, if given, is called after each chunk of
    samples (:mod:`rfsea_gen.progress`): ``done`` samples of ``total``.

    Raises
    ------
    ControlError
        At the observers' topology, key ``integrator``: an unknown integrator;
        see also :func:`~rfsea_gen.plant.plant_io`.
    """
    if options.integrator not in INTEGRATORS:
        raise ControlError(designs.model.path, "integrator", f"unknown integrator "
                           f"{options.integrator!r} ({' or '.join(INTEGRATORS)})")
    T = ctl.sample_time
    N = int(round(excitation.duration / T)) + 1
    t = np.arange(N) * T
    sp = plant_io(plant, designs.model, actuated=True)
    steps = sensor_steps(designs)
    digital = _digital(ctl, designs, m)
    ref = (np.zeros(N) if excitation.reference is None
           else np.asarray(excitation.reference(t), float))
    extra = np.asarray(excitation.torque(t), float) * np.ones(N)
    exo = np.column_stack([ref, extra])
    run = _run_exact if options.integrator == "exact" else _run_ivp
    X, Y, Wst = run(sp, digital, exo, excitation.force, T, steps, options, progress,
                    f"axis {axis}")
    dC, dD = digital.C, digital.D
    out = Wst @ dC.T + exo @ dD[:, :2].T + Y @ dD[:, 2:].T
    true = np.asarray(excitation.force(t), float)
    static = Y @ ctl.c_force if np.all(np.isfinite(ctl.c_force)) else None
    estimates = Estimates(static=static, efo=out[:, 3] if designs.efo else None,
                          kf=out[:, 2])
    rms, mean = error_statistics(estimates, true, t >= excitation.settle)
    return AxisResult(axis=axis, t=t, true_force=true, torque=out[:, 0], torque_ctl=out[:, 1],
                      reference=ref, measurements=Y, coordinates=sp.coordinates(X),
                      load_position=Y @ ctl.c_load, estimates=estimates, settle=excitation.settle,
                      rms=rms, mean_error=mean, force_name=designs.model.estimated[0],
                      force_unit=designs.model.units.get(designs.model.estimated[0], ""))


def _run_exact(sp: SampledPlant, digital: StateSpaceBlock, exo, force, T, steps,
               options: SimulationOptions, progress=None, text=""):
    """Plant and digital part stepped together: ``S = [x; w]``, one loop over samples
    (``progress`` and ``text`` as :func:`~rfsea_gen.progress.chunked` takes them)."""
    dA, dB, dC, dD = digital
    N, substeps = len(exo), options.substeps
    step = plant_discretisation(sp, T, substeps, options.force_hold)
    Phi, Gam = step.Phi, step.Gamma
    f = step.drive(force, T, N)                          # (N, n_x): the force's share
    nx, nw = Phi.shape[0], dA.shape[0]
    Psi = np.zeros((nx + nw, nx + nw))
    Psi[:nx, :nx] = Phi
    Psi[:nx, nx:] = np.outer(Gam, dC[0])
    Psi[nx:, nx:] = dA
    Gy = np.vstack([np.outer(Gam, dD[0, 2:]), dB[:, 2:]])
    g = np.hstack([f + np.outer(exo @ dD[0, :2], Gam), exo @ dB[:, :2].T])
    # the quantiser folded into the loop, which works in encoder counts:
    # y = steps * rint(C_y x / steps)
    scale = steps if options.quantise else np.ones_like(steps)
    Cq = np.hstack([sp.C_y / scale[:, None], np.zeros((len(steps), nw))])
    Gq = Gy * scale[None]
    rint = np.rint if options.quantise else (lambda v: v)
    S = np.zeros(nx + nw)
    hist = np.empty((N, nx + nw))
    counts = np.empty((N, len(steps)))
    dot = np.dot
    for chunk in chunked(N, progress, text):
        for k in chunk:
            hist[k] = S
            c = rint(dot(Cq, S))
            counts[k] = c
            S = dot(Psi, S) + dot(Gq, c) + g[k]
    return hist[:, :nx], counts * scale, hist[:, nx:]


def _run_ivp(sp: SampledPlant, digital: StateSpaceBlock, exo, force, T, steps,
             options: SimulationOptions, progress=None, text=""):
    """The plant by ``solve_ivp`` per sample (:meth:`SampledPlant.advance`), torque held."""
    dA, dB, dC, dD = digital
    N, nx, nw = len(exo), len(sp.A), dA.shape[0]
    x, w = np.zeros(nx), np.zeros(nw)
    X, Wst, Y = np.empty((N, nx)), np.empty((N, nw)), np.empty((N, len(steps)))
    for chunk in chunked(N, progress, text):
        for k in chunk:
            X[k], Wst[k] = x, w
            y = sp.measure(x)
            if options.quantise:
                y = quantise(y, steps)
            Y[k] = y
            u = np.concatenate([exo[k], y])
            tau = dC[0] @ w + dD[0] @ u
            w = dA @ w + dB @ u
            x = sp.advance(x, k * T, (k + 1) * T, tau, force)
    return X, Y, Wst


def simulate_stage(designs: Designs, ctl: Signals, plant: Model, m: Mode,
                   prof: Profile, options: SimulationOptions = SimulationOptions(),
                   progress=None) -> dict[str, AxisResult]:
    """Every axis of the application (``ctl.axes``: independent instances of the
    topology), after :func:`~rfsea_gen.control.check_stability` (which raises a
    ControlError for an unstable loop). ``progress(done, total, text)``, if
    given, counts the samples of all axes together (:mod:`rfsea_gen.progress`)."""
    check_stability(ctl, plant, designs, m)
    axes = tuple(prof.forces)
    return {axis: simulate_axis(designs, ctl, plant, m, Excitation.of(prof, axis), options,
                                axis=axis, progress=part(progress, k, len(axes)))
            for k, axis in enumerate(axes)}


def realised_impedance(result: AxisResult, hz: float, periods_from: float) -> complex:
    """``F_ext / x_l`` at ``hz`` from a run: least-squares fit of both at that frequency
    over the samples after ``periods_from`` seconds (an integer number of periods)."""
    t = result.t
    keep = t >= periods_from
    w = 2 * np.pi * hz
    basis = np.column_stack([np.cos(w * t[keep]), np.sin(w * t[keep]), np.ones(keep.sum()),
                             t[keep]])

    def phasor(v):
        c = np.linalg.lstsq(basis, v[keep], rcond=None)[0]
        return c[0] - 1j * c[1]
    return phasor(result.true_force) / phasor(result.load_position)


def figure(results: dict, title: str = ""):
    """Estimates and errors per axis (like the paper's Figs. 13-15); ``results`` as
    :func:`simulate_stage` returns them."""
    return estimates_figure({f"axis {axis}": (r, r.settle) for axis, r in results.items()},
                            title)
