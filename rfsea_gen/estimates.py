"""The three estimates of an external force, as one record.

Every simulation (the open-loop observer study of :mod:`rfsea_gen.simulate`
and the closed-loop stage of :mod:`rfsea_gen.stage`) reports the same three
estimates of the first estimated input of the observers' model:

``static``
    the EFO operator's ``s^0`` term applied to the measured coordinates: the
    force the actuator would report at rest (for the paper's actuator the
    spring force ``K_s x_s``; nothing here assumes a spring);
``efo``
    the external-force observer's estimate;
``kf``
    the Kalman filter's estimate.

An :class:`Estimates` holds one value of each: the signals (arrays, one value
a sample) or a statistic of their errors (floats: RMS, mean). An estimate the
observers do not have (no EFO for these sensors, no static estimate) is None
throughout: :meth:`Estimates.map` keeps it None and figures leave it out.
:func:`estimates_figure` plots them against the true force.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable, ClassVar

import numpy as np

__all__ = ["Estimates", "COLOURS", "rms", "error_statistics", "estimates_figure"]


@dataclass(frozen=True)
class Estimates:
    """The static, EFO and KF estimate (or one statistic of each).

    Iterate with :meth:`items` (in the fixed order static, efo, kf); label a
    value with ``Estimates.LABELS[name]``; write JSON with :meth:`as_dict`.
    """

    static: object
    efo: object
    kf: object

    #: Words for each estimate, for legends and tables.
    LABELS: ClassVar[dict] = {"static": "static estimate", "efo": "EFO", "kf": "KF"}

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """``("static", "efo", "kf")``."""
        return tuple(f.name for f in fields(cls))

    def items(self):
        """``(name, value)`` pairs in the order static, efo, kf."""
        return [(name, getattr(self, name)) for name in self.names()]

    def map(self, function: Callable) -> "Estimates":
        """The record of ``function(value)`` for each value (None stays None)."""
        return Estimates(*(None if value is None else function(value)
                           for _, value in self.items()))

    def present(self):
        """``(name, value)`` pairs of the estimates that exist (not None)."""
        return [(name, value) for name, value in self.items() if value is not None]

    def as_dict(self) -> dict:
        """``{"static": ..., "efo": ..., "kf": ...}`` (for JSON)."""
        return dict(self.items())


def rms(error: np.ndarray) -> float:
    """Root mean square of ``error``."""
    return float(np.sqrt(np.mean(np.square(error))))


def error_statistics(estimates: Estimates, true_force: np.ndarray,
                     keep: np.ndarray) -> tuple[Estimates, Estimates]:
    """``(rms, mean)`` of each estimate's error against ``true_force`` over the
    samples where ``keep`` is true (those after the settling time)."""
    errors = estimates.map(lambda est: est[keep] - true_force[keep])
    return errors.map(rms), errors.map(lambda e: float(np.mean(e)))


#: Line colour of each estimate in a figure (and of the extended Kalman
#: filter's, which a nonlinear model's simulation adds).
COLOURS = {"static": "tab:gray", "efo": "tab:blue", "kf": "tab:red", "ekf": "tab:green"}


def estimates_figure(columns: dict, title: str = ""):
    """True and estimated force (top) and the errors (bottom), one column each.

    ``columns`` maps a column title to ``(result, settling time)``; a result
    has ``t``, ``true_force``, ``estimates`` and ``rms`` (:class:`Estimates`)
    and ``force_name`` and ``force_unit``, and may have ``ekf`` and ``ekf_rms``
    (the extended Kalman filter's estimate, None without one). Returns a :class:`matplotlib.figure.Figure` made
    without pyplot, so no backend is chosen or switched.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6 * len(columns), 6))
    axes = fig.subplots(2, len(columns), squeeze=False, sharex=True)
    for col, (label, (r, settle)) in enumerate(columns.items()):
        top, bottom = axes[0, col], axes[1, col]
        unit = r.force_unit
        top.plot(r.t, r.true_force, "k", lw=2, label=f"true {r.force_name}")
        lines = [(Estimates.LABELS[name], COLOURS[name], est, getattr(r.rms, name))
                 for name, est in r.estimates.present()]
        if getattr(r, "ekf", None) is not None:
            lines.append(("EKF", COLOURS["ekf"], r.ekf, r.ekf_rms))
        for text, colour, est, error in lines:
            top.plot(r.t, est, color=colour, lw=1, label=text)
            bottom.plot(r.t, est - r.true_force, color=colour, lw=1,
                        label=f"{text}: RMS {error:.2f} {unit}")
        top.set_title(label, fontsize=9)
        top.set_ylabel(f"{r.force_name} [{unit}]")
        bottom.set_ylabel(f"estimation error [{unit}]")
        bottom.set_xlabel("time [s]")
        bottom.axvspan(0, settle, color="0.92", zorder=0)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
