"""Simulation of the paper's observer study (Section III-C, Figs. 9 and 10).

The plant is sampled exactly (:func:`~rfsea_gen.plant.sample_states`): the
torque is a zero-order hold (it is a digital command) and the external force
is taken as a local cubic on a grid ``substeps`` times finer than the sample
time, through the matrix exponential, so a linear plant's samples agree with
a tight ``solve_ivp`` integration to about 1e-14 for the paper's cases. ``integrator="ivp"`` integrates the plant with ``solve_ivp``
(DOP853, tight tolerances) one sample interval at a time instead, the
reference the tests compare against. The encoders are quantised; the
observers run on the quantised samples only, as linear recursions
(:mod:`rfsea_gen.lti`). A plant whose derivation is nonlinear (given as
``derivation``) is integrated through its full equations with ``solve_ivp``
whatever the integrator (:class:`~rfsea_gen.plant.NonlinearPlant`), from its
operating point with its holding inputs; the observers read the deviations
of the quantised signals from their values there, are told the torque (the
deviation from the holding input), and the true force is the case's.
:attr:`SimulationResult.integration` says which plant was integrated, and
how. The plant may be a different topology from the observers' model
(two-mass observers on the unlumped plant reproduce Fig. 9).

Inputs, for any topology: a case's force drives the FIRST estimated input of
the plant (other estimated inputs are zero) and its torque the FIRST known
input (other known inputs are zero; a plant without a known input gets no
torque). The observers are told the same torque on their model's first
known input, and the estimates reported (an
:class:`~rfsea_gen.estimates.Estimates`) are those of the first estimated
input of the observers' model.

:func:`simulate_batch` runs one case on many plants at once (a Monte Carlo
study's draws): the plants must share the observers' measured coordinates;
their recursions run as one batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .errors import DesignError
from .estimates import Estimates, error_statistics, estimates_figure
from .model import Model
from .observers import Designs
from .lti import recurse
from .plant import (SampledPlant, nonlinear_plant, plant_discretisation, plant_io,
                    sample_by_steps, sample_states, sensor_steps)
from .plant import quantise as quantised

__all__ = ["CASES", "FORCE_HZ", "FORCE_RESONANCE_SHARE", "TORQUE_RESONANCE_SHARE",
           "TORQUE_FORCE_SHARE", "FREE_GAIN_FLOOR", "Case", "plant_cases", "default_cases", "SimulationResult",
           "INTEGRATORS", "simulate", "simulate_batch",
           "run_observers", "figure"]

#: The plant integrators of an open-loop run.
INTEGRATORS = ("exact", "ivp")


@dataclass(frozen=True)
class Case:
    """An excitation: a sinusoidal external force on the first estimated input and a
    sinusoidal torque on the first known input."""

    name: str
    description: str
    force_amplitude: float = 50.0      # in the first estimated input's unit
    force_hz: float = 1.0
    torque_amplitude: float = 0.0      # in the first known input's unit
    torque_hz: float = 8.0
    duration: float = 3.0              # s
    settle: float = 1.0                # s excluded from the RMS

    def force(self, t):
        return self.force_amplitude * np.sin(2 * np.pi * self.force_hz * np.asarray(t))

    def torque(self, t):
        return self.torque_amplitude * np.sin(2 * np.pi * self.torque_hz * np.asarray(t))

    def describe(self, model: Model, label: str = "") -> str:
        """The case in the words of ``model``: its first estimated and known input.

        Each input is named with its unit; ``label`` (the estimated input's
        description, say "external torque on the link") is added in brackets.
        """
        force = model.estimated[0]
        named = f"{force} ({label})" if label else force
        text = (f"{named}: {self.force_amplitude:g} {model.units.get(force, '')} at "
                f"{self.force_hz:g} Hz")
        if not model.inputs:
            return text + " (no known input)"
        if self.torque_amplitude == 0:
            return text + f", nothing on {model.inputs[0]}"
        command = model.inputs[0]
        return text + (f" and {command}: {self.torque_amplitude:g} "
                       f"{model.units.get(command, '')} at {self.torque_hz:g} Hz")


#: The paper's cases (its Section III-C), in whatever units the topology uses:
#: kept for a file that describes a named application (``[control.stage]``),
#: whose figures are the paper's; every other topology gets :func:`plant_cases`.
CASES = {
    "paper-1": Case("paper-1", "external force 50 at 1 Hz, nothing on the first known input"),
    "paper-2": Case("paper-2", "external force 50 at 1 Hz and 0.0552 at 8 Hz on the first "
                    "known input", torque_amplitude=0.0552),
}

#: The scaled cases' force frequency, Hz, at most :data:`FORCE_RESONANCE_SHARE`
#: of the plant's lowest resonance (a slow force, as the paper's 1 Hz).
FORCE_HZ = 1.0
FORCE_RESONANCE_SHARE = 0.1
#: The scaled second case's torque frequency as a fraction of the lowest
#: resonance (the paper's 8 Hz is 0.74 of the RFSEA's 10.8 Hz): near enough to
#: excite the dynamics the static estimate misses.
TORQUE_RESONANCE_SHARE = 0.75
#: The scaled torque's locked-load reaction as a share of the force amplitude
#: (the paper's 0.0552 N m makes 22 N at the RFSEA's spring, 0.44 of 50 N).
TORQUE_FORCE_SHARE = 0.5
#: Below this fraction of the locked-load reaction, the free-load gain counts
#: as zero (its rounding residue, not a gain).
FREE_GAIN_FLOOR = 1e-6


def plant_cases(designs: Designs) -> dict[str, Case]:
    """The two cases scaled from the plant and the file, not the paper's numbers.

    ``paper-1`` is a force alone, ``paper-2`` the force and a torque, as the
    paper's cases, with:

    * the force amplitude the spread ``sqrt(q * 1 s)`` of the file's random
      walk ``q`` of the estimated input (``[observer.noise.random_walk]``):
      the file's own statement of how large the forces it must track grow
      in a second (the known input has no stated range in a file, and the
      sensors' limits default to what a 32-bit count holds, so neither
      scales every actuator); 1 in its unit without a random walk;
    * the force at :data:`FORCE_HZ`, at most :data:`FORCE_RESONANCE_SHARE`
      of the plant's lowest resonance;
    * the torque at :data:`TORQUE_RESONANCE_SHARE` of that resonance, its
      amplitude the one whose steady effect on the static estimate with the
      load free (the controller's nominal gain) is :data:`TORQUE_FORCE_SHARE`
      of the force amplitude; without a static estimate, or when that effect
      vanishes (a load its own stiffness holds), whose reaction at the locked
      load is;
    * at least three periods of the force (3 s at 1 Hz), the first second
      left out of the RMS.

    Amplitudes are rounded to three significant digits.
    """
    model = designs.model
    force = model.estimated[0]
    q = float(designs.spec.random_walk.get(force, 0.0))
    amplitude = _rounded(np.sqrt(q)) if q > 0 else 1.0
    resonance = _lowest_resonance_hz(model)
    force_hz = FORCE_HZ if resonance is None else min(FORCE_HZ, _rounded(
        FORCE_RESONANCE_SHARE * resonance))
    torque_hz = 8 * force_hz if resonance is None else _rounded(
        TORQUE_RESONANCE_SHARE * resonance)
    locked = _locked_reaction(model)
    gain = _free_load_gain(designs)
    # a load held by its own stiffness (gravity about a point) makes the
    # torque's steady share of the static estimate vanish: use the locked
    # reaction then, not an amplitude blown up by rounding
    gain = gain if gain > FREE_GAIN_FLOOR * locked else locked
    torque = _rounded(TORQUE_FORCE_SHARE * amplitude / gain) if gain > 0 else 0.0
    where = "scaled from the plant"
    duration = max(3.0, 3.0 / force_hz)      # three periods of the force at least
    return {"paper-1": Case("paper-1", f"a force alone, {where}", amplitude, force_hz,
                            duration=duration),
            "paper-2": Case("paper-2", f"a force and a torque, {where}", amplitude, force_hz,
                            torque, torque_hz, duration=duration)}


def default_cases(designs: Designs, named_application: bool) -> dict[str, Case]:
    """The cases a topology is studied with: the paper's (:data:`CASES`) when its
    file describes a named application (``[control.stage]``), else
    :func:`plant_cases`."""
    return dict(CASES) if named_application else plant_cases(designs)


def _rounded(value: float) -> float:
    return float(f"{value:.3g}")


def _lowest_resonance_hz(model: Model) -> float | None:
    """The lowest complex pole pair of the plant (load free), Hz; None without one."""
    n = model.n_plant_states
    poles = np.linalg.eigvals(model.A[:n, :n])
    scale = max(np.abs(poles).max(), 1e-300)
    upper = poles[poles.imag > 1e-9 * scale]
    return float(np.abs(upper).min() / (2 * np.pi)) if upper.size else None


def _free_load_gain(designs: Designs) -> float:
    """``|F_s / tau|`` at DC with the load free (the static estimate's steady share of
    the first known input, Richardson extrapolation at s -> 0 past the rigid
    body's cancelled pole); 0 without a static estimate or a known input."""
    model = designs.model
    if designs.static_row is None or not model.inputs:
        return 0.0
    sp = plant_io(model, model, actuated=True)
    c = designs.static_row @ sp.C_y
    scale = max(np.abs(np.linalg.eigvals(sp.A)).max(), 1e-300)

    def P(s):
        return c @ np.linalg.solve(s * np.eye(len(sp.A)) - sp.A, sp.b_tau)
    eps = 1e-6 * scale
    gain = abs(float(np.real(2 * P(eps) - P(2 * eps))))
    return gain if np.isfinite(gain) else 0.0


def _locked_reaction(model: Model) -> float:
    """``|F / tau|``: the estimated input's reaction, per unit of the first known
    input, that holds the load coordinate at rest (static, the load locked);
    0 without a known input or when the load does not feel it."""
    if not model.inputs:
        return 0.0
    names = list(model.all_inputs)
    b = model.forcing[:, names.index(model.inputs[0])]
    c = model.forcing[:, names.index(model.estimated[0])]
    n = len(b)
    # K q = b tau + c F with c' q = 0 (the load coordinate held)
    bordered = np.block([[model.stiffness, -c[:, None]], [c[None], np.zeros((1, 1))]])
    solution = np.linalg.lstsq(bordered, np.concatenate([b, [0.0]]), rcond=None)[0]
    if not np.allclose(bordered @ solution, np.concatenate([b, [0.0]]),
                       atol=1e-9 * max(np.abs(b).max(), 1e-300)):
        return 0.0      # the torque moves something nothing holds: no static reaction
    return float(abs(solution[n]))


@dataclass(frozen=True)
class SimulationResult:
    """One case as run: samples, estimates and the RMS of their errors after
    ``case.settle``."""

    case: Case                 # as run: its description names the plant's inputs
    t: np.ndarray
    true_force: np.ndarray
    estimates: Estimates       # each estimate at each sample
    measurements: np.ndarray   # quantised samples, (n_samples, n_measured)
    rms: Estimates             # RMS error of each estimate after the settling time
    force_name: str = ""       # the estimated input the estimates are of
    force_unit: str = ""       # its unit, as the topology writes it
    #: the plant integrated, and how: "linear plant, exact", "linear plant,
    #: solve_ivp" or "nonlinear plant, solve_ivp"
    integration: str = "linear plant, exact"
    #: for a nonlinear plant, each measured signal's largest deviation from the
    #: operating point (how far the run left the point the observers are
    #: linearised about); empty for a linear plant
    swing: dict = field(default_factory=dict)
    #: the extended Kalman filter's estimate at each sample, and the RMS of its
    #: error after the settling time (None without an EKF: a linear model)
    ekf: np.ndarray | None = None
    ekf_rms: float | None = None


def _torque(plant: SampledPlant, case: Case, T: float, n_samples: int) -> np.ndarray:
    """The torque held over each sample: the case's, or zero without a known input."""
    if not plant.model.inputs:
        return np.zeros(n_samples)
    return case.torque(np.arange(n_samples) * T) * np.ones(n_samples)


def _plant_samples(plant: SampledPlant, case: Case, T: float, n_samples: int,
                   integrator: str = "exact", substeps: int = 10, progress=None):
    """The plant's states at the sample instants, and the torque applied.

    The torque drives the first known input, held per sample (zero without a
    known input); the force drives the first estimated input. ``progress`` is
    called after each chunk of samples (:func:`rfsea_gen.progress.chunked`);
    the exact integrator reports once, when all are done.
    """
    torque = _torque(plant, case, T, n_samples)
    text = f"{case.name}: plant"
    if integrator == "exact":
        states = sample_states(plant, T, torque, case.force, substeps)
        if progress is not None:
            progress(n_samples, n_samples, text)
        return states, torque
    return sample_by_steps(plant, T, torque, case.force, progress, text), torque


def _known_inputs(designs: Designs, torque, measured: np.ndarray) -> np.ndarray:
    """``torque`` as one column per known input of the observers' model, shaped as
    ``measured`` without its last axis (see :func:`run_observers`)."""
    n_u = designs.kalman.Bd.shape[1]
    torque = np.asarray(torque, float)
    samples = measured.shape[:-1]
    if torque.shape == samples:
        u = np.zeros(samples + (n_u,))
        if n_u:
            u[..., 0] = torque
        return u
    if torque.shape != samples + (n_u,):
        raise ValueError(f"torque: expected {samples[-1]} samples of {n_u} known inputs, got "
                         f"shape {torque.shape}")
    return torque


def run_observers(designs: Designs, torque: np.ndarray, measured: np.ndarray) -> Estimates:
    """KF, EFO and static estimates of the first estimated input from sampled signals
    (the EFO's None without an EFO, the static one None without a static row).

    ``torque`` is either one signal, the first known input (the others are
    zero), or one column per known input of the observers' model. The static
    estimate is the EFO operator's ``s^0`` term (for the RFSEA the spring
    force ``K_s x_s``).

    A batch of runs has a leading axis: ``measured`` of shape ``(D, N,
    n_measured)`` and ``torque`` of shape ``(D, N)`` (or ``(D, N, n_known)``)
    give estimates of shape ``(D, N)``.

    Both observers are linear recursions once their inputs are known:
    the KF's predicted state ``x[k+1] = Ad (I - M C) x[k] + Ad M y[k] + Bd u[k]``
    with the estimate read from ``x[k|k] = (I - M C) x[k] + M y[k]``, and the
    EFO's Q-filter states ``xi_j[k+1] = Af xi_j[k] + bf y_j[k]``.
    """
    kf, efo = designs.kalman, designs.efo
    measured = np.asarray(measured, float)
    u = _known_inputs(designs, torque, measured)
    n_x, n_e = kf.Ad.shape[0], len(designs.model.estimated)
    est = n_x - n_e
    I_MC = np.eye(n_x) - kf.M @ kf.C
    x = recurse(kf.Ad @ I_MC, measured @ (kf.Ad @ kf.M).T + u @ kf.Bd.T)
    out_kf = x @ I_MC[est] + measured @ kf.M[est]
    static = designs.static_row
    static = None if static is None else measured @ static
    if efo is None:
        return Estimates(static=static, efo=None, kf=out_kf)
    n_y, order = measured.shape[-1], efo.order
    xi = recurse(np.kron(np.eye(n_y), efo.Af),
                 (measured[..., :, None] * efo.bf).reshape(measured.shape[:-1] + (n_y * order,)))
    out_efo = xi @ efo.G[0].reshape(-1) + measured @ efo.H[0]
    return Estimates(static=static, efo=out_efo, kf=out_kf)


def simulate(designs: Designs, plant: Model, case: Case, quantise: bool = True,
             progress=None, integrator: str = "exact", substeps: int = 10,
             label: str = "", derivation=None) -> SimulationResult:
    """Run one case: integrate the plant, sample and quantise, run the observers.

    The estimates are those of the first estimated input of the observers'
    model; the true force is the case's force on the plant's first estimated
    input. A plant without one of the observers' measured coordinates is
    refused (:func:`~rfsea_gen.plant.plant_io`) before anything is integrated.
    ``integrator`` is ``"exact"`` (the default) or ``"ivp"`` (see the module
    docstring); ``substeps`` is the exact integrator's force grid per sample.
    ``progress(done, total, text)``, if given, is called after each chunk of
    integrated samples (:mod:`rfsea_gen.progress`). ``label`` describes the
    force in the result's description (:meth:`Case.describe`). ``derivation``
    is the plant's: when it is not linear the plant integrated is the
    nonlinear one at the derivation's parameter values (see the module
    docstring), by ``solve_ivp`` whatever ``integrator`` says.

    Raises
    ------
    DesignError
        At the observers' topology, key ``integrator``: an unknown integrator;
        see also :func:`~rfsea_gen.plant.plant_io` and
        :func:`~rfsea_gen.plant.nonlinear_plant`.
    """
    _check_integrator(designs, integrator)
    if derivation is not None and not derivation.linear:
        sampled, integrator = nonlinear_plant(derivation, designs.model), "ivp"
    else:
        sampled = plant_io(plant, designs.model)
    T = designs.kalman.sample_time
    n_samples = int(round(case.duration / T)) + 1
    states, torque = _plant_samples(sampled, case, T, n_samples, integrator, substeps, progress)
    measured = sampled.measure(states)
    if quantise:
        measured = quantised(measured, sensor_steps(designs))
    swing, absolute = {}, None
    if sampled.kind == "nonlinear plant":
        absolute = measured
        measured = measured - sampled.offset     # the linear observers read deviations
        swing = {name: float(v) for name, v in
                 zip(designs.model.outputs, np.abs(measured).max(axis=0, initial=0.0))}
    how = "exact" if integrator == "exact" else "solve_ivp"
    result = replace(_result(designs, plant, case, T, torque, measured, label=label),
                     integration=f"{sampled.kind}, {how}", swing=swing)
    return _with_ekf(result, designs, torque, measured, absolute)


def _with_ekf(result: SimulationResult, designs: Designs, torque, measured,
              absolute=None) -> SimulationResult:
    """``result`` with the extended Kalman filter's estimate, when the observers have
    one: it reads the absolute samples (``absolute``, or the deviations
    ``measured`` about its start) and inputs (the torque on the holding inputs)."""
    ekf = designs.ekf
    if ekf is None:
        return result
    if absolute is None:
        absolute = measured + ekf.y0
    u = _known_inputs(designs, torque, measured) + ekf.u0
    estimate = ekf.run(u, absolute)[:, 0]
    keep = result.t >= result.case.settle
    error = estimate[keep] - result.true_force[keep]
    return replace(result, ekf=estimate, ekf_rms=float(np.sqrt(np.mean(error ** 2))))


def simulate_batch(designs: Designs, plants, case: Case, quantise: bool = True,
                   substeps: int = 10) -> list[SimulationResult]:
    """:func:`simulate` of one case on each of ``plants`` (exact integrator), as one batch.

    The plants (models of one topology at different parameter values, say)
    are sampled exactly, each with its own discretisation, and their
    recursions and the observers' run as one batch
    (:func:`~rfsea_gen.lti.recurse`); the results equal :func:`simulate`'s to
    rounding.
    """
    sampled = [plant_io(p, designs.model) for p in plants]
    if not sampled:
        return []
    T = designs.kalman.sample_time
    n_samples = int(round(case.duration / T)) + 1
    shapes = {len(sp.A) for sp in sampled}
    if len(shapes) > 1:
        return [simulate(designs, p, case, quantise, substeps=substeps) for p in plants]
    steps = [plant_discretisation(sp, T, substeps, "cubic") for sp in sampled]
    torque = np.stack([_torque(sp, case, T, n_samples) for sp in sampled])
    windows = steps[0].windows(case.force, T, n_samples)
    g = (np.einsum("kj,dnj->dkn", windows, np.stack([s.W for s in steps]))
         + torque[..., None] * np.stack([s.Gamma for s in steps])[:, None, :])
    Phi = np.stack([s.Phi for s in steps])
    states = recurse(Phi, g)
    C_y = np.stack([sp.C_y for sp in sampled])
    measured = np.einsum("dkn,dyn->dky", states, C_y)
    if quantise:
        measured = quantised(measured, sensor_steps(designs))
    batch = run_observers(designs, torque, measured)
    return [_result(designs, p, case, T, torque[i], measured[i],
                    batch.map(lambda e, i=i: e[i]))
            for i, p in enumerate(plants)]


def _check_integrator(designs: Designs, integrator: str) -> None:
    if integrator not in INTEGRATORS:
        raise DesignError(designs.model.path, "integrator", f"unknown integrator "
                          f"{integrator!r} ({' or '.join(INTEGRATORS)})")


def _result(designs, plant, case, T, torque, measured, estimates=None,
            label="") -> SimulationResult:
    """The observers' estimates of a sampled run and their errors, as a result."""
    n_samples = len(measured)
    t = np.arange(n_samples) * T
    if estimates is None:
        estimates = run_observers(designs, torque, measured)
    true_force = case.force(t) * np.ones(n_samples)
    errors = error_statistics(estimates, true_force, t >= case.settle)[0]
    return SimulationResult(case=replace(case, description=case.describe(plant, label)), t=t,
                            true_force=true_force, estimates=estimates, measurements=measured,
                            rms=errors, force_name=designs.model.estimated[0],
                            force_unit=designs.model.units.get(designs.model.estimated[0], ""))


def figure(results: dict, title: str = ""):
    """Estimates and errors like the paper's Figs. 9/10: one column per case."""
    return estimates_figure({f"{label}: {r.case.description}": (r, r.case.settle)
                             for label, r in results.items()}, title)
