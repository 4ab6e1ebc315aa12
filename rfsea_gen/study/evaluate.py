"""One task of a study: a block of draws for one observers' model and one choice.

A :class:`Task` is plain and picklable (it travels to a process or a Dask
worker); :func:`evaluate` turns it into table rows, one per draw. A worker
derives each topology once (:func:`prepared`, cached per process). For one
task the observers (and the controller of a closed-loop scenario) are
designed once; each draw builds its plant from the draw's own random
numbers, ``np.random.default_rng([seed, draw])``, so a draw gives the same
row whichever worker runs it and whatever the other draws are.

A design the choices make impossible marks every draw of the task
``refused``; a draw whose plant cannot be built or simulated is ``refused``
(a located error) or ``failed`` (a numerical failure), with its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import RfseaError
from ..estimates import Estimates
from ..lagrange import derive
from ..model import numeric_model, parametric_model
from ..observers import design
from ..simulate import CASES, Case, simulate_batch
from .spec import Study

__all__ = ["Task", "RecordedCase", "evaluate", "prepared", "draw_errors", "OBSERVERS",
           "NUMERICAL_FAILURES"]

#: The estimates recorded per draw.
OBSERVERS = Estimates.names()
#: Failures of a draw recorded as ``failed`` rather than raised.
NUMERICAL_FAILURES = (np.linalg.LinAlgError, ArithmeticError, ValueError)


@dataclass(frozen=True, eq=False)
class Task:
    """Draws ``start..stop-1`` of observers' model ``design`` (an index into
    ``study.designs``) under choice combination ``combination``."""

    study: Study
    design: int
    combination: int
    start: int
    stop: int


@dataclass(frozen=True, eq=False)
class RecordedCase(Case):
    """A log as an open-loop case: the first known input held per sample, the
    force linear between samples (zero without a force column)."""

    t_log: np.ndarray | None = None
    torque_log: np.ndarray | None = None
    force_log: np.ndarray | None = None

    def force(self, t):
        t = np.asarray(t, float)
        if self.force_log is None:
            return np.zeros_like(t)
        return np.interp(t + self.t_log[0], self.t_log, self.force_log)

    def torque(self, t):
        t = np.asarray(t, float)
        if self.torque_log is None:
            return np.zeros_like(t)
        T = self.t_log[1] - self.t_log[0]
        k = np.clip(np.rint(t / T).astype(int), 0, len(self.torque_log) - 1)
        return self.torque_log[k]


#: Derivations per study, by the study file and its topologies' hashes.
_DERIVED: dict = {}


def prepared(study: Study):
    """The derivations of the study's observers' models and plant (the last),
    derived once per process."""
    key = (study.path, tuple(t.source_sha256 for t in (*study.designs, study.plant)))
    if key not in _DERIVED:
        _DERIVED.clear()    # one study at a time: keep memory flat in a long-lived worker
        _DERIVED[key] = tuple(derive(t) for t in (*study.designs, study.plant))
    return _DERIVED[key]


def _plant_family(study: Study):
    """The plant's :func:`~rfsea_gen.model.parametric_model`, compiled once per process."""
    derivation = prepared(study)[-1]
    key = ("plant", id(derivation))
    if key not in _FAMILIES or _FAMILIES[key][0] is not derivation:
        _FAMILIES.clear()
        _FAMILIES[key] = (derivation, parametric_model(derivation))
    return _FAMILIES[key][1]


_FAMILIES: dict = {}


def draw_errors(study: Study, draw: int) -> dict:
    """The relative error of each varied plant parameter in ``draw``."""
    rng = np.random.default_rng([study.seed, draw])
    return {d.parameter: d.sample(rng) for d in study.errors}


def evaluate(task: Task) -> list[dict]:
    """The rows of a task's draws (see the module docstring)."""
    study = task.study
    derivations = prepared(study)
    choice = study.combinations[task.combination]
    base = {"design": study.designs[task.design].name, **choice}
    draws = range(task.start, task.stop)
    try:
        designs, controller = _design(study, derivations[task.design], choice)
    except RfseaError as err:
        return [_row(base, study, k, "refused", str(err)) for k in draws]
    rows, plants = {}, {}
    for k in draws:
        try:
            plants[k] = _plant(study, derivations[-1], choice, draw_errors(study, k),
                               _plant_family(study))
        except RfseaError as err:
            rows[k] = _row(base, study, k, "refused", str(err))
    runs = _run(study, designs, controller, plants)
    for k, outcome in runs.items():
        if isinstance(outcome, Exception):
            status = "refused" if isinstance(outcome, RfseaError) else "failed"
            rows[k] = _row(base, study, k, status, _reason(outcome))
        else:
            rows[k] = _row(base, study, k, "ok", "", outcome, designs)
    return [rows[k] for k in draws]


def _reason(err: Exception) -> str:
    text = str(err) or type(err).__name__
    return text if isinstance(err, RfseaError) else f"{type(err).__name__}: {text}"


def _design(study: Study, derivation, choice: dict):
    """The observers (and controller) of one observers' model under one choice."""
    top = derivation.topology
    values = _values(top, choice)
    spec = _spec(top, choice)
    model = numeric_model(derivation, values)
    designs = design(replace(top, observer=spec), model)
    controller = None
    if study.scenario.kind == "profile":
        from ..control import design_controller
        controller = design_controller(model, designs, top.control)
    return designs, controller


def _values(top, choice: dict) -> dict:
    """The topology's parameter values with the ``parameters.*`` choices."""
    values = dict(top.values)
    for p in top.parameters:
        if f"parameters.{p.name}" in choice:
            values[p.symbol] = float(choice[f"parameters.{p.name}"])
    return values


def _spec(top, choice: dict):
    """The topology's observer settings with the design choices."""
    from ..errors import DesignError

    spec = top.observer
    if spec is None:
        raise DesignError(top.path, "observer", "missing section: observer design needs the "
                          "sample time, the sensors and the noise model")
    steps, walk, noise = dict(spec.sensor_steps), dict(spec.random_walk), dict(spec.input_noise)
    sensors = (top.raw.get("observer") or {}).get("sensors") or {}
    for key, value in choice.items():
        group, _, name = key.partition(".")
        if group == "step":
            steps[name] = float(value)
        elif group == "counts":
            steps[name] = float(sensors[name]["range"]) / value
        elif group == "random_walk":
            walk[name] = float(value)
        elif group == "input_noise":
            noise[name] = float(value)
    spec = replace(spec, sensor_steps=steps, random_walk=walk, input_noise=noise,
                   sample_time=float(choice.get("sample_time", spec.sample_time)),
                   q_cutoff_hz=float(choice.get("q_cutoff_hz", spec.q_cutoff_hz)),
                   q_order=int(choice.get("q_order", spec.q_order)))
    if spec.q_cutoff_hz >= 0.5 / spec.sample_time:
        raise DesignError(top.path, "observer.q_filter.cutoff_hz",
                          f"{spec.q_cutoff_hz:g} Hz is not below the Nyquist frequency "
                          f"{0.5 / spec.sample_time:g} Hz")
    return spec


def _plant(study: Study, derivation, choice: dict, errors: dict, family):
    """The plant of one draw: nominal values, the hardware choices, the draw's errors."""
    from ..errors import StudyError

    top = derivation.topology
    values = _values(top, choice)
    for p in top.parameters:
        if p.name in errors:
            value = values[p.symbol] * (1.0 + errors[p.name])
            if value * values[p.symbol] <= 0 and values[p.symbol] != 0:
                raise StudyError(study.path, f"errors.{p.name}", f"the draw's error "
                                 f"{errors[p.name]:+.3g} gives {p.name} = {value:.4g}, of "
                                 "another sign than its nominal value")
            values[p.symbol] = value
    return family(values)


def _scenario_case(study: Study, designs) -> Case:
    sc = study.scenario
    if sc.kind == "case":
        return CASES[sc.name]
    first = designs.model.inputs[0] if designs.model.inputs else None
    torque = sc.inputs.get(first) if first else None
    duration = float(sc.t[-1] - sc.t[0])
    return RecordedCase(sc.name, f"log {sc.name}", duration=duration, settle=0.0,
                        t_log=sc.t, torque_log=torque, force_log=sc.force)


def _run(study: Study, designs, controller, plants: dict) -> dict:
    """Each draw's simulation result, or the exception that stopped it."""
    sc = study.scenario
    if sc.kind != "profile":
        case = _scenario_case(study, designs)
        try:
            results = simulate_batch(designs, list(plants.values()), case)
            return dict(zip(plants, results))
        except (RfseaError, *NUMERICAL_FAILURES):
            pass   # one bad plant spoils the batch: run them one by one
        return {k: _one(lambda p=p: simulate_batch(designs, [p], case)[0])
                for k, p in plants.items()}
    from ..control import check_stability
    from ..profiles import profile
    from ..stage import Excitation, simulate_axis

    m = controller.mode(sc.mode)
    drive = Excitation.of(profile(sc.name, controller))   # the application's first axis

    def closed_loop(plant):
        check_stability(controller, plant, designs, m)
        return simulate_axis(designs, controller, plant, m, drive)
    return {k: _one(lambda p=p: closed_loop(p)) for k, p in plants.items()}


def _one(run):
    try:
        return run()
    except (RfseaError, *NUMERICAL_FAILURES) as err:
        return err


def _slowest_hz(poles, T: float) -> float:
    """The slowest pole as a frequency, ``|ln z| / (2 pi T)`` of the largest ``|z|``."""
    z = complex(poles[np.argmax(np.abs(poles))])
    if z == 0:
        return math.inf
    return float(abs(np.log(z)) / (2 * np.pi * T))


def _row(base: dict, study: Study, draw: int, status: str, reason: str, result=None,
         designs=None) -> dict:
    row = {**base, "draw": draw, "status": status, "reason": reason}
    row.update({f"error.{name}": e for name, e in draw_errors(study, draw).items()})
    for key in OBSERVERS:
        row[f"rms.{key}"] = row[f"peak.{key}"] = math.nan
    row["kf.slowest_pole_hz"] = row["efo.slowest_pole_hz"] = math.nan
    if result is None:
        return row
    keep = result.t >= (result.settle if hasattr(result, "settle") else result.case.settle)
    # an observer the sensors do not allow (no EFO) keeps its NaN columns
    finite = all(np.all(np.isfinite(e)) for _, e in result.estimates.present())
    if not finite:
        row.update(status="failed", reason="an estimate is not finite")
        return row
    for key, estimate in result.estimates.present():
        error = (estimate - result.true_force)[keep]
        row[f"rms.{key}"] = float(np.sqrt(np.mean(error ** 2))) if error.size else math.nan
        row[f"peak.{key}"] = float(np.max(np.abs(error))) if error.size else math.nan
    T = designs.kalman.sample_time
    row["kf.slowest_pole_hz"] = _slowest_hz(designs.kalman.poles, T)
    if designs.efo is not None:
        row["efo.slowest_pole_hz"] = _slowest_hz(designs.efo.poles, T)
    return row
