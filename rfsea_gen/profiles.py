"""External-force profiles for the closed-loop application of a topology.

A profile gives the external force on each axis of the application and a
command added to the controller's on each. The axes are those of the file's
``[control.stage]`` table (:class:`~rfsea_gen.topology.StageSpec`; the
RFSEA's is the paper's two-axis XY stage), or one axis, ``x``, without one.
Every force is in the estimated input's unit. The named ones
(:data:`PROFILES`; :func:`profile_names` says which a controller has):

``paper-1``, ``paper-2``
    the observer study's cases (:data:`rfsea_gen.simulate.CASES`) on the
    first axis; a second axis gets the stage's ``second_share`` of the force,
    a quarter period later (cosine);
``push``
    with a stage ``push_speed``: a hand that pushes the free load to that
    speed (the first axis) and ``second_share`` of it (the second) after a
    smooth ramp (the paper's zero-force experiment);
``stepping``
    with a ``[control.stage.stepping]`` table: a person stepping in place on
    the stage (forces in N, so the estimated input must be a force).

Any name ending in ``.csv`` is a CSV file with a column ``t`` and one named
after the estimated input (``F_ext`` for the RFSEA, ``tau_ext`` for a joint
whose estimated input is so called) for the first axis, optionally
``<force>_<axis>`` for a second axis (``F_ext_y``) (:func:`read_csv_profile`).
A CSV force profile lasts at most ``MAX_PROFILE_DURATION`` = 600 s and at
least ``MIN_PROFILE_SAMPLES`` samples.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Mapping

import numpy as np

from .errors import ControlError, DataError
from .logs import read_data_text
from .simulate import CASES

if TYPE_CHECKING:
    from .control import Signals
    from .topology import SteppingSpec

__all__ = ["Profile", "PROFILES", "MAX_PROFILE_DURATION", "MIN_PROFILE_SAMPLES",
           "profile", "profile_names", "read_csv_profile", "zero"]

#: Every named profile (besides a FILE.csv); ``push`` and ``stepping`` need a
#: stage that describes them (:func:`profile_names`).
PROFILES = ("paper-1", "paper-2", "push", "stepping")

#: Longest profile that is simulated, s (a CSV's last time): 600 s at 1 kHz
#: is 600,001 samples per axis.
MAX_PROFILE_DURATION = 600.0

#: Fewest sample intervals a profile must span.
MIN_PROFILE_SAMPLES = 10

#: Largest profile file that is read, bytes.
MAX_PROFILE_BYTES = 20_000_000


def zero(t):
    """A signal that is zero at every ``t``."""
    return np.zeros_like(np.asarray(t, float))


@dataclass(frozen=True)
class Profile:
    """External forces on the axes (``forces``: axis name -> function of time) and
    an additive command (each axis), all functions of time; ``settle`` is the
    time excluded from the error statistics."""

    name: str
    description: str
    duration: float
    settle: float
    forces: Mapping[str, Callable]
    torque: Callable = zero


def _push(M_load, B_load, speed, ramp=0.5, start=0.2):
    """The force that drives the free load at ``speed`` after a smooth ramp:
    ``F = M_load v' + B_load v`` with ``v = speed * smoothstep``."""
    def force(t):
        t = np.asarray(t, float)
        u = np.clip((t - start) / ramp, 0.0, 1.0)
        v = speed * u * u * (3 - 2 * u)
        a = np.where((t > start) & (t < start + ramp), speed * 6 * u * (1 - u) / ramp, 0.0)
        return M_load * a + B_load * v
    return force


def _stepping(spec: SteppingSpec):
    """A person stepping in place on the stage.

    Each step is a 0.4 s stance burst; the lateral force (first axis)
    alternates in sign between the feet, a half sine of ``lateral * m g``
    (41 N for 70 kg and 0.06); the anterior-posterior force (second axis) is
    one full sine of ``anterior_posterior * m g`` (103 N for 0.15), braking
    then propulsion. These are typical walking ground-reaction magnitudes
    (5-8 % and 15-20 % of body weight).
    """
    period, stance = 1 / spec.step_hz, 0.4
    weight = spec.body_mass * spec.gravity

    def phase(t):
        t = np.asarray(t, float) - 0.5
        k = np.floor(t / period)
        s = (t - k * period) / stance
        on = (t >= 0) & (s < 1)
        return k, np.where(on, s, 0.0), on

    def lateral(t):
        k, s, on = phase(t)
        return np.where(on, spec.lateral * weight * np.where(k % 2 == 0, 1, -1)
                        * np.sin(np.pi * s), 0.0)

    def anterior_posterior(t):
        _, s, on = phase(t)
        return np.where(on, -spec.anterior_posterior * weight * np.sin(2 * np.pi * s), 0.0)
    return lateral, anterior_posterior


def _share(ctl: Signals) -> float:
    return ctl.stage.second_share if ctl.stage is not None else 0.0


def _paper(name: str, ctl: Signals, cases=None) -> Profile:
    """The case ``name`` of ``cases`` (default :data:`~rfsea_gen.simulate.CASES`) on
    the first axis, the stage's share a quarter period later on a second."""
    case = (cases or CASES)[name]
    w = 2 * np.pi * case.force_hz
    share = _share(ctl)
    text = f"{ctl.force}: {case.force_amplitude:g} {ctl.units.force} at {case.force_hz:g} Hz"
    if case.torque_amplitude:
        text += (f" and {ctl.command}: {case.torque_amplitude:g} {ctl.units.command} at "
                 f"{case.torque_hz:g} Hz")
    forces = {ctl.axes[0]: case.force}
    for axis in ctl.axes[1:]:
        forces[axis] = (lambda t: share * case.force_amplitude * np.cos(w * np.asarray(t, float)))
    return Profile(name, text, case.duration, case.settle, forces, case.torque)


def _pushing(ctl: Signals) -> Profile:
    speed, share, unit = ctl.stage.push_speed, _share(ctl), f"{ctl.units.load}/s"
    speeds = dict(zip(ctl.axes, (speed, share * speed)))
    text = ", ".join(f"{v:g} {unit} ({axis})" for axis, v in speeds.items())
    return Profile("push", f"push to {text}: F = M_load v' + B_load v", 4.0, 1.5,
                   {axis: _push(ctl.load_mass, ctl.load_damping, v)
                    for axis, v in speeds.items()})


def _person(ctl: Signals) -> Profile:
    spec = ctl.stage.stepping
    weight = spec.body_mass * spec.gravity
    forces = dict(zip(ctl.axes, _stepping(spec)))
    parts = [f"lateral {spec.lateral * weight:.0f} {ctl.units.force} bursts ({ctl.axes[0]})"]
    if len(ctl.axes) > 1:
        parts.append(f"anterior-posterior {spec.anterior_posterior * weight:.0f} "
                     f"{ctl.units.force} ({ctl.axes[1]})")
    return Profile("stepping", f"{spec.body_mass:g} kg person stepping at {spec.step_hz:g} "
                   f"steps/s: {', '.join(parts)}", 6.0, 1.0, forces)


def profile_names(ctl: Signals) -> tuple[str, ...]:
    """The named profiles a controller's application has: the cases always,
    ``push`` and ``stepping`` when its stage describes them."""
    stage = ctl.stage
    push = stage and stage.push_speed and np.isfinite(ctl.load_mass + ctl.load_damping)
    return (("paper-1", "paper-2") + (("push",) if push else ())
            + (("stepping",) if stage and stage.stepping else ()))


def profile(name: str, ctl: Signals, cases=None) -> Profile:
    """A named external-force profile (one of :func:`profile_names`), or a CSV file
    (any name ending in .csv), for the axes of ``ctl``'s application.

    ``cases`` are the sinusoidal cases ``paper-1`` and ``paper-2`` stand for
    (default the paper's :data:`~rfsea_gen.simulate.CASES`; the CLI passes
    :func:`~rfsea_gen.simulate.default_cases`).

    Raises
    ------
    ControlError
        At the controller's topology, key ``control.profile``: an unknown name,
        or ``push``/``stepping`` for an application that does not describe them.
    DataError
        At the CSV file: see :func:`read_csv_profile`.
    """
    if name.lower().endswith(".csv"):
        return read_csv_profile(name, ctl.force, ctl.sample_time, ctl.axes)
    if name in profile_names(ctl):
        return {"push": _pushing, "stepping": _person}.get(
            name, lambda c: _paper(name, c, cases))(ctl)
    if name in PROFILES:
        need = "push_speed" if name == "push" else "a [control.stage.stepping] table"
        raise ControlError(ctl.path, "control.profile", f"profile {name!r} needs the "
                           f"application's {need} in [control.stage] (this file's profiles: "
                           f"{', '.join(profile_names(ctl))} or a FILE.csv)")
    raise ControlError(ctl.path, "control.profile", f"unknown profile {name!r} (one of "
                       f"{', '.join(profile_names(ctl))} or a FILE.csv)")


def read_csv_profile(path: str, force: str, sample_time: float | None = None,
                     axes: tuple[str, ...] = ("x",)) -> Profile:
    """A profile from a CSV with a column ``t`` and one named after the estimated
    input ``force`` (the first axis), optionally ``<force>_<axis>`` for a second.

    The force is linear between the rows and held after the last one. The
    times must be finite, start at or after 0 and increase strictly; the last
    one is the duration, at most :data:`MAX_PROFILE_DURATION` and, with a
    ``sample_time``, at least :data:`MIN_PROFILE_SAMPLES` sample intervals.

    Raises
    ------
    DataError
        At ``path``, keyed by ``file``, ``header``, ``row N, column C`` or
        ``column t``.
    """
    def fail(key, message):
        raise DataError(path, key, message)
    text = read_data_text(path, MAX_PROFILE_BYTES)
    try:
        rows = list(csv.DictReader(io.StringIO(text, newline="")))
        header = rows and list(rows[0]) or []
    except csv.Error as err:
        fail("file", f"not a CSV file ({err})")
    if not rows:
        fail("file", f"no data rows (need a header with t and {force})")
    for need in ("t", force):
        if need not in header:
            fail("header", f"missing column {need!r} (columns: {', '.join(map(str, header))}; "
                           f"the force column is named after the estimated input {force})")
    second = [f"{force}_{axis}" for axis in axes[1:] if f"{force}_{axis}" in header]
    cols = ["t", force] + second
    data = np.empty((len(rows), len(cols)))
    for i, row in enumerate(rows):
        for j, c in enumerate(cols):
            where = f"row {i + 2}, column {c}"
            try:
                data[i, j] = float(row[c])
            except (TypeError, ValueError):
                fail(where, f"not a number ({row[c]!r})")
            if not np.isfinite(data[i, j]):
                fail(where, f"not finite ({row[c]!r})")
    t = data[:, 0]
    if len(t) < 2 or np.any(np.diff(t) <= 0) or t[0] < 0:
        fail("column t", "must start at or after 0 and increase strictly (at least 2 rows)")
    last = f"row {len(t) + 1}, column t"
    if t[-1] > MAX_PROFILE_DURATION:
        fail(last, f"the profile lasts {t[-1]:g} s; at most {MAX_PROFILE_DURATION:g} s is "
             "simulated")
    if sample_time is not None and t[-1] < MIN_PROFILE_SAMPLES * sample_time:
        fail(last, f"the profile lasts {t[-1]:g} s; it must span at least "
             f"{MIN_PROFILE_SAMPLES} samples ({MIN_PROFILE_SAMPLES * sample_time:g} s)")
    columns = {axis: (data[:, cols.index(f"{force}_{axis}")] if f"{force}_{axis}" in cols
                      else np.zeros(len(t))) for axis in axes[1:]}
    columns = {axes[0]: data[:, 1], **columns}
    return Profile(path, f"CSV profile {path}", float(t[-1]), min(1.0, float(t[-1]) / 3),
                   {axis: (lambda s, f=f: np.interp(s, t, f, left=f[0]))
                    for axis, f in columns.items()})
