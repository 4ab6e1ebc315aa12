"""Replay a recorded log through the generated observers.

:func:`replay` runs the GENERATED Python observer module, the text that
:meth:`~rfsea_gen.actuator.Actuator.render` makes for
``<name>/<name>_observer.py``, executed into a fresh module object in memory
(nothing is written or imported from disk). That module is the C header's
algorithm (the same to rounding: the C ``step`` is fused; tested to 1e-9), so
a replay shows what the firmware would have estimated from the same samples:

* ``kf``: ``KalmanFilter``: per sample, ``update`` with the measured
  coordinates, then ``predict`` with the known inputs (what ``step`` does);
* ``efo``: ``ExternalForceObserver.step`` with the measured coordinates
  (both on the deviations from the operating point, ``Y0`` and ``U0``, when
  the model is linearised about one);
* ``ekf``: ``ExtendedKalmanFilter`` (a nonlinear model's), ``update`` then
  ``predict`` as the KF, on the log's values as they are (the EKF works in
  absolute values).

The KF's ``update`` and ``predict`` are called rather than ``step`` (which is
the two in the generated Python module) so that every estimated input is read
at ``x[k|k]``.

Every estimated input is replayed (the module keeps them all at no extra
cost); :attr:`Replay.estimated` is the FIRST, as in :mod:`rfsea_gen.simulate`,
and the error figures and the figure are of that one. A NaN in a measured
coordinate skips the correction (the KF reports its prediction, the EFO holds
its last estimate), a NaN in a known input is replaced by 0, a sample beyond
its sensor's limit is rejected, and a state driven out of its bounds (an
absurd but finite input) restarts the filter at rest at the current samples,
exactly as in the generated code; :attr:`ObserverReplay.status`
holds the status bits each sample raised (the module's words are sticky,
they are read and cleared per sample, which changes no estimate).

Against a reference column of the log (a load cell), each observer gets the
RMS and largest error over the samples where the reference is finite, and
the lag that maximises the cross-correlation of estimate and reference
(means removed, a plain sum over the overlap, so short lags are favoured
over a whole period of a periodic signal), in seconds at whole-sample
resolution; positive means the estimate is late.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import numpy as np

from .errors import DataError
from .estimates import rms
from .logs import Log
from .progress import chunked

__all__ = ["ErrorFigures", "ObserverReplay", "Replay", "OBSERVERS", "observer_module",
           "replay", "error_figures", "lag", "estimates_csv", "figure"]

#: The replayed observers: name -> class of the generated module.
OBSERVERS = {"kf": "KalmanFilter", "efo": "ExternalForceObserver",
             "ekf": "ExtendedKalmanFilter"}
#: The status bits of the generated module, by name.
STATUS_BITS = ("STATUS_MEASUREMENT", "STATUS_INPUT", "STATUS_RANGE", "STATUS_STATE")


@dataclass(frozen=True)
class ErrorFigures:
    """An estimate against a reference: RMS and largest error (the estimated
    input's unit) and the lag in seconds (positive: the estimate is late)."""

    rms: float
    max_abs: float
    lag_s: float

    def as_dict(self) -> dict:
        """For JSON: a figure that is not a finite number as None."""
        return {k: v if math.isfinite(v) else None for k, v in
                (("rms", self.rms), ("max_abs", self.max_abs), ("lag_s", self.lag_s))}


@dataclass(frozen=True, eq=False)
class ObserverReplay:
    """One observer over a log.

    ``estimates`` maps every estimated input to its estimate at each sample;
    ``status`` is the status word each sample's step raised (0: none);
    ``errors`` the first estimated input's against the reference (None without one).
    """

    estimates: dict
    status: np.ndarray
    errors: ErrorFigures | None

    def flagged(self, bit: int) -> int:
        """How many samples raised status ``bit``."""
        return int(np.count_nonzero(self.status & bit))


@dataclass(frozen=True, eq=False)
class Replay:
    """The generated observers over a log (see the module docstring).

    ``observers`` maps ``"kf"`` and ``"efo"`` (when the module has an EFO) to an
    :class:`ObserverReplay`;
    ``status_bits`` the module's status names to their bits; ``reference``
    names the reference column (None without one) and ``reference_values``
    holds it.
    """

    path: str
    t: np.ndarray
    sample_time: float
    jitter: float
    estimated: str
    unit: str
    observers: dict
    status_bits: dict
    reference: str | None = None
    reference_values: np.ndarray | None = None

    def estimate(self, observer: str) -> np.ndarray:
        """The observer's estimate of the first estimated input."""
        return self.observers[observer].estimates[self.estimated]

    def as_dict(self) -> dict:
        """The summary for JSON: samples, timing and, per observer, the error
        figures (None without a reference) and how many samples raised each status bit."""
        return {"samples": int(self.t.size), "sample_time": self.sample_time,
                "jitter": self.jitter, "estimated": self.estimated, "unit": self.unit,
                "reference": self.reference,
                "observers": {name: {**(run.errors.as_dict() if run.errors else
                                        dict.fromkeys(("rms", "max_abs", "lag_s"))),
                                     "flagged": {bit: run.flagged(value) for bit, value
                                                 in self.status_bits.items()}}
                              for name, run in self.observers.items()}}


def observer_module(actuator) -> types.ModuleType:
    """The generated observer module of ``actuator``, executed in memory."""
    name = actuator.name
    relative = f"{name}/{name}_observer.py"
    module = types.ModuleType(f"rfsea_replay_{name}_observer")
    module.__file__ = f"<generated {relative}>"
    exec(compile(actuator.render()[relative], module.__file__, "exec"), module.__dict__)
    return module


def replay(actuator, log: Log, reference: str | None = None, progress=None) -> Replay:
    """Run the generated observers over ``log`` (from :func:`rfsea_gen.logs.log_for`).

    Parameters
    ----------
    actuator : Actuator
        The topology whose generated observers are run.
    log : Log
        Has ``t``, every known input and every measured coordinate.
    reference : str, optional
        A column of the log to compare the first estimated input's estimates with.
    progress : callable, optional
        ``progress(done, total, text)`` after each chunk of samples.

    Raises
    ------
    DataError
        A column the observers need, or the reference, is not in the log.
    """
    module = observer_module(actuator)
    u = _matrix(log, module.INPUTS)
    y = _matrix(log, module.MEASURED)
    ref = log.column(reference) if reference is not None else None
    if ref is not None and not np.isfinite(ref).any():
        raise DataError(log.path, f"column {reference}", "has no finite sample to compare "
                        "the estimates with")
    states = [list(module.STATES).index(e) for e in module.ESTIMATED]
    # the observers the module has (no EFO when the sensors do not allow its inverse)
    present = [name for name in OBSERVERS if name in getattr(module, "OBSERVERS", ("kf", "efo"))]
    kf = module.KalmanFilter()
    efo = module.ExternalForceObserver() if "efo" in present else None
    ekf = module.ExtendedKalmanFilter() if "ekf" in present else None
    ekf_states = [list(module.EKF_STATES).index(e) for e in module.ESTIMATED] if ekf else []
    n, n_e = log.t.size, len(states)
    est = {name: np.empty((n, n_e)) for name in present}
    status = {name: np.zeros(n, dtype=int) for name in present}
    # the KF and the EFO are linearised about the operating point: they read the
    # deviations from it (Y0, U0); the EKF reads the log as it is
    rows_u = (u - getattr(module, "U0", 0.0)).tolist()
    rows_y = (y - getattr(module, "Y0", 0.0)).tolist()
    raw_u, raw_y = u.tolist(), y.tolist()
    for chunk in chunked(n, progress, f"replay {actuator.name}"):
        for k in chunk:
            kf.status = 0   # per-sample flags; no effect on the estimates
            kf.update(*rows_y[k])
            est["kf"][k] = kf.x[states]
            kf.predict(*rows_u[k])
            status["kf"][k] = kf.status
            if efo is not None:
                efo.status = 0
                efo.step(*rows_y[k])
                est["efo"][k] = efo.estimate
                status["efo"][k] = efo.status
            if ekf is not None:
                ekf.status = 0
                ekf.update(*raw_y[k])
                est["ekf"][k] = [ekf.x[i] for i in ekf_states]
                ekf.predict(*raw_u[k])
                status["ekf"][k] = ekf.status
    _check_finite(log, est)
    first = module.ESTIMATED[0]
    observers = {}
    for name in present:
        estimates = {e: est[name][:, j].copy() for j, e in enumerate(module.ESTIMATED)}
        errors = (None if ref is None else
                  error_figures(estimates[first], ref, log.sample_time))
        observers[name] = ObserverReplay(estimates, status[name], errors)
    return Replay(path=log.path, t=log.t, sample_time=log.sample_time, jitter=log.jitter,
                  estimated=first, unit=actuator.topology.unit_text(first),
                  observers=observers,
                  status_bits={b: int(getattr(module, b)) for b in STATUS_BITS},
                  reference=reference, reference_values=ref)


def _matrix(log: Log, names) -> np.ndarray:
    """The columns ``names`` of the log, one per column of the result."""
    return np.column_stack([log.column(c) for c in names]) if names else \
        np.zeros((log.t.size, 0))


def _check_finite(log: Log, estimates: dict) -> None:
    """Refuse a run whose estimates stopped being numbers: a sample too large for the
    observers (finite, but absurd) sends their state to infinity, and any error
    figure would then describe only the samples before it."""
    for name, values in estimates.items():
        bad = ~np.isfinite(values).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise DataError(log.path, f"sample {k + 1} (t = {log.t[k]:g} s)",
                            f"the {name} estimates are not finite from here on: a sample "
                            "too large for the observers")


def error_figures(estimate: np.ndarray, reference: np.ndarray, sample_time: float
                  ) -> ErrorFigures:
    """RMS and largest error, and the lag, of ``estimate`` against ``reference``
    over the samples where both are finite."""
    keep = np.isfinite(reference) & np.isfinite(estimate)
    if not keep.any():
        nan = float("nan")
        return ErrorFigures(nan, nan, nan)
    error = estimate[keep] - reference[keep]
    return ErrorFigures(rms(error), float(np.max(np.abs(error))),
                        lag(estimate, reference, keep) * sample_time)


def lag(estimate: np.ndarray, reference: np.ndarray, keep=None) -> int:
    """The shift ``d`` in samples that maximises ``sum_k e[k + d] r[k]`` (means removed,
    samples outside ``keep`` taken as the mean): positive when the estimate is late."""
    keep = np.ones(estimate.size, bool) if keep is None else keep
    e = np.where(keep, estimate - np.mean(estimate[keep]), 0.0)
    r = np.where(keep, reference - np.mean(reference[keep]), 0.0)
    n = e.size
    size = 1 << int(2 * n - 1).bit_length()      # zero padding: a linear correlation
    c = np.fft.irfft(np.fft.rfft(e, size) * np.conj(np.fft.rfft(r, size)), size)
    correlation = np.concatenate([c[size - n + 1:], c[:n]])   # lags -(n-1) .. n-1
    return int(np.argmax(correlation)) - (n - 1)


# --------------------------------------------------------------------------- output


def estimates_csv(result: Replay) -> str:
    """The estimates as a log: ``t,kf_<estimated>,...,efo_<estimated>,...`` with a unit
    row (so :func:`rfsea_gen.logs.read_log` reads it back); every number round-trips."""
    names = ["t"]
    units = ["s"]
    columns = [result.t]
    for obs, run in result.observers.items():
        for est, values in run.estimates.items():
            names.append(f"{obs}_{est}")
            units.append(result.unit if est == result.estimated else "")
            columns.append(values)
    lines = [",".join(names), ",".join(units)]
    lines += [",".join(repr(float(v)) for v in row) for row in np.column_stack(columns)]
    return "\n".join(lines) + "\n"


def figure(result: Replay, title: str = ""):
    """The estimates over the reference (top) and their errors (bottom; only with a
    reference). Made without pyplot, so no backend is chosen or switched."""
    from matplotlib.figure import Figure

    from .estimates import Estimates

    colours = {"kf": "tab:red", "efo": "tab:blue"}
    rows = 2 if result.reference is not None else 1
    fig = Figure(figsize=(8, 3 * rows + 0.5))
    axes = fig.subplots(rows, 1, squeeze=False, sharex=True)[:, 0]
    unit = result.unit
    top = axes[0]
    if result.reference is not None:
        top.plot(result.t, result.reference_values, "k", lw=2, label=result.reference)
    for name, run in result.observers.items():
        label = Estimates.LABELS.get(name, name)
        est = run.estimates[result.estimated]
        top.plot(result.t, est, color=colours.get(name), lw=1, label=label)
        if run.errors is not None:
            axes[1].plot(result.t, est - result.reference_values, color=colours.get(name),
                         lw=1, label=f"{label}: RMS {run.errors.rms:.3g} {unit}, "
                                     f"lag {run.errors.lag_s * 1e3:+.2f} ms")
    top.set_ylabel(f"{result.estimated} [{unit}]")
    if rows == 2:
        axes[1].set_ylabel(f"error [{unit}]")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title or f"replay of {result.path}", fontsize=9)
    fig.tight_layout()
    return fig

