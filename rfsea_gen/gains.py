"""The Kalman filter's gains as data: the runtime form of the generated float KF.

The generated ``<name>_observer.h`` has two forms of the Kalman filter. The
default, ``<name>_kf_step``, has its matrices unrolled into literal
constants: the fast one. The runtime form, ``<name>_kfg_step(&kf, &gains,
...)``, reads them from a ``<name>_kf_gains_t`` struct, so firmware can load
the gains designed for other parameter values or another sample time
without being rebuilt; ``<name>_kf_default_gains`` holds the literal
form's design.

:func:`kalman_gains` takes the numbers from the same design as
``generate`` (:mod:`rfsea_gen.observers`, the rest map and the state bounds
of :mod:`rfsea_gen.context`); :func:`gains_context` prints them for the
template (``templates/_kf_gains.h.j2``); :func:`c_initializer` and
:func:`json_text` are what ``rfsea-gen gains`` prints. The struct's members
(:attr:`KalmanGains.members`), in order:

``Ad``, ``AM``, ``Bd``
    the fused step ``x[k+1|k] = Ad x + AM e + Bd u`` with ``e = y - C x`` and
    ``AM = Ad M`` (``Bd`` is left out for a topology without known inputs:
    C has no empty arrays);
``C``, ``M``
    the innovation and the update gain of the two-call form,
    ``x[k|k] = x[k|k-1] + M e``;
``rest``
    ``init_from``: ``x[k|k-1] = rest y``, the filter's fixed point for constant
    samples and zero input (:func:`rfsea_gen.context.kalman_rest`);
``limit``, ``bound_square``
    the sensor limits and the squared state bounds the fault checks use
    (:func:`rfsea_gen.context.state_bounds`: they follow the gains).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from dataclasses import dataclass

import numpy as np

from . import __version__
from .context import _both, _sensor_scales, kalman_rest, state_bounds
from .errors import DesignError, UsageError
from .observers import Designs, design
from .printing import comment_text
from .reserved import C_KEYWORDS
from .topology import Topology

__all__ = ["KalmanGains", "kalman_gains", "gains_for", "at_sample_time", "parse_sample_time",
           "gains_context", "check_symbol", "default_symbol", "c_initializer", "json_text",
           "SAMPLE_TIME_RANGE", "FORMATS"]

#: The sample times a topology file accepts (``observer.sample_time``), in s.
SAMPLE_TIME_RANGE = (1e-7, 10.0)

#: What ``rfsea-gen gains --format`` prints.
FORMATS = ("c", "json")

#: What each member of ``<name>_kf_gains_t`` holds, for the comments.
_MEANING = {
    "Ad": "state transition (zero-order hold)",
    "AM": "fused step's innovation gain, Ad M",
    "Bd": "input matrix (zero-order hold)",
    "C": "measurement matrix: the innovation e = y - C x",
    "M": "update gain: x[k|k] = x[k|k-1] + M e",
    "rest": "init_from: x[k|k-1] = rest y",
    "limit": "sensor limits: a sample beyond is a fault",
    "bound_square": "squared state bounds: a state beyond is a fault",
}

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class KalmanGains:
    """The numbers of one Kalman filter design that ``<name>_kf_gains_t`` holds.

    Attributes
    ----------
    name : str
        The topology's name (the C prefix).
    sample_time : float
        The sample time the matrices are discretised for, s.
    parameters : dict
        The parameter values of the design, by name.
    source, source_sha256 : str
        The topology file's name and the sha256 of its text.
    states, inputs, outputs : tuple of str
        The state, the known inputs and the measured coordinates, in the
        order of the matrices' rows and columns.
    estimate_state : int
        The state that is the (first) estimated input.
    members : dict
        Member name -> array, in the struct's order (see the module).
    """

    name: str
    sample_time: float
    parameters: dict
    source: str
    source_sha256: str
    states: tuple
    inputs: tuple
    outputs: tuple
    estimate_state: int
    members: dict


def kalman_gains(designs: Designs, topology: Topology) -> KalmanGains:
    """The runtime gains of the Kalman filter of ``designs``.

    Parameters
    ----------
    designs : Designs
        The observers, as :func:`rfsea_gen.observers.design` makes them.
    topology : Topology
        The topology they were designed for (its name, parameters and file).

    Returns
    -------
    KalmanGains
        The literal step's numbers: the same matrices, rest map, limits and
        bounds as ``generate`` prints into ``<name>_kf_step``.
    """
    kf, m = designs.kalman, designs.model
    steps, limits = _sensor_scales(designs)
    bound, _ = state_bounds(designs)
    members = {"Ad": kf.Ad, "AM": kf.Ad @ kf.M, "Bd": kf.Bd, "C": kf.C, "M": kf.M,
               "rest": kalman_rest(kf, steps), "limit": limits, "bound_square": bound * bound}
    if not m.inputs:
        del members["Bd"]
    n_estimated = len(m.estimated)
    return KalmanGains(
        name=topology.name, sample_time=float(kf.sample_time),
        parameters={p.name: float(p.value) for p in topology.parameters},
        source=comment_text(_file_name(topology.path)), source_sha256=topology.source_sha256,
        states=tuple(kf.states or m.states), inputs=tuple(m.inputs), outputs=tuple(m.outputs),
        estimate_state=kf.Ad.shape[0] - n_estimated,
        members={k: np.array(v, dtype=float) for k, v in members.items()})


def _file_name(path) -> str:
    return str(path).replace("\\", "/").rsplit("/", 1)[-1]


def parse_sample_time(text: str) -> float:
    """The value of ``--sample-time``: a finite number of seconds, within
    :data:`SAMPLE_TIME_RANGE` as in a topology file.

    Raises
    ------
    UsageError
        For text that is not such a number.
    """
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    low, high = SAMPLE_TIME_RANGE
    if not math.isfinite(value) or value <= 0:
        raise UsageError("--sample-time", text, "expected a positive, finite number of seconds")
    if not low <= value <= high:
        raise UsageError("--sample-time", text, f"{value:g} s is outside {low:g} s to {high:g} s")
    return value


def at_sample_time(topology: Topology, sample_time: float) -> Topology:
    """``topology`` with its observers sampled every ``sample_time`` seconds.

    Raises
    ------
    UsageError
        When the topology's Q filter cut-off is not below the new Nyquist
        frequency (as ``observer.q_filter.cutoff_hz`` is checked in a file).
    DesignError
        When the topology has no ``[observer]`` section.
    """
    spec = topology.observer
    if spec is None:
        raise DesignError(topology.path, "observer", "missing section: the gains need the "
                          "sample time, the sensors and the noise model")
    if spec.q_cutoff_hz >= 0.5 / sample_time:
        raise UsageError("--sample-time", f"{sample_time:g}", f"its Nyquist frequency "
                         f"{0.5 / sample_time:g} Hz is not above the Q filter's cut-off "
                         f"{spec.q_cutoff_hz:g} Hz (observer.q_filter.cutoff_hz)")
    return dataclasses.replace(topology, observer=dataclasses.replace(
        spec, sample_time=float(sample_time)))


def gains_for(actuator, sample_time: float | None = None, header=None) -> KalmanGains:
    """The runtime gains of an :class:`~rfsea_gen.actuator.Actuator`.

    Parameters
    ----------
    actuator : Actuator
        The topology through the pipeline (with any parameter overrides).
    sample_time : float, optional
        Design for this sample time instead of the file's.
    header : Actuator, optional
        The topology the firmware's header was generated from (by default
        ``actuator`` itself): the gains must fit its struct.

    Returns
    -------
    KalmanGains

    Raises
    ------
    UsageError
        A sample time the topology cannot be sampled at, or gains whose
        filter has other states than the header's (a mode residualised at one
        rate and not at the other).
    DesignError
        A design the topology's settings make impossible.

    Examples
    --------
    >>> act = rfsea_gen.load("derive/rfsea.toml", K_s=2.0e5)      # doctest: +SKIP
    >>> gains_for(act, sample_time=5e-4).members["M"]            # doctest: +SKIP
    """
    if sample_time is None:
        gains = kalman_gains(actuator.observers, actuator.topology)
    else:
        topology = at_sample_time(actuator.topology, sample_time)
        try:
            designs = design(topology, actuator.model)
        except DesignError as err:
            if err.key != "observer.sample_time":
                raise
            raise UsageError("--sample-time", f"{sample_time:g}", err.message) from None
        gains = kalman_gains(designs, topology)
    _check_fits_header(header or actuator, gains, sample_time)
    return gains


def _check_fits_header(header, gains: KalmanGains, sample_time) -> None:
    """Refuse gains whose filter has other states than the generated header's.

    The header is generated from the file as written; another sample time or
    parameter values can change which modes the observers' model residualises
    or leaves out, and then the gains do not fit the header's struct.
    """
    header = header.observers.kalman.states
    if tuple(gains.states) == tuple(header):
        return
    option, value = (("--sample-time", f"{sample_time:g}") if sample_time is not None
                     else ("--param", "values"))
    raise UsageError(option, value, f"the observers' model then has the states "
                     f"({', '.join(gains.states)}), the generated header's has "
                     f"({', '.join(header)}): these gains do not fit its struct; "
                     "generate the header for this design instead")


# --------------------------------------------------------------------------- printed


def gains_context(gains: KalmanGains) -> dict:
    """The gains printed for the templates: ``members``, a list in the struct's
    order of ``{"name", "meaning", "shape", "values"}``, each value printed
    for both C precisions (``{"double", "single"}``), vectors as lists and
    matrices as lists of rows; ``estimate_state``; the dimensions."""
    members = []
    for name, value in gains.members.items():
        if value.ndim == 1:
            printed = [_both(v) for v in value]
        else:
            printed = [[_both(v) for v in row] for row in value]
        members.append({"name": name, "meaning": _MEANING[name], "shape": list(value.shape),
                        "values": printed})
    return {"members": members, "estimate_state": gains.estimate_state,
            "n": len(gains.states), "n_inputs": len(gains.inputs),
            "n_outputs": len(gains.outputs)}


def default_symbol(name: str) -> str:
    """The C variable ``rfsea-gen gains --format c`` declares by default."""
    return f"{name}_kf_gains"


def check_symbol(symbol: str) -> str:
    """``symbol``, if it can name the C variable of the gains.

    Raises
    ------
    UsageError
        For text that is not a C identifier, a keyword, or a name C reserves
        (a leading underscore).
    """
    if not _IDENTIFIER.match(symbol):
        raise UsageError("--symbol", symbol, "expected a C identifier (a letter, then letters, "
                         "digits or underscores)")
    if symbol in C_KEYWORDS:
        raise UsageError("--symbol", symbol, "is a keyword of C or C++")
    return symbol


def _c_value(both: dict, P: str) -> str:
    return f"{P}_LIT({both['double']}, {both['single']})"


def _c_member(member: dict, P: str, indent: str) -> str:
    """One member's initializer: ``{a, b}`` or ``{{a, b}, {c, d}}``, one row a line."""
    values = member["values"]
    if len(member["shape"]) == 1:
        body = ", ".join(_c_value(v, P) for v in values)
        return f"{indent}{{{body}}},  /* {member['name']}: {member['meaning']} */\n"
    rows = ",\n".join(indent + "    {" + ", ".join(_c_value(v, P) for v in row) + "}"
                      for row in values)
    return (f"{indent}{{  /* {member['name']}: {member['meaning']} */\n"
            f"{rows}\n{indent}}},\n")


def _parameter_lines(gains: KalmanGains) -> str:
    items = [f"{k} = {v!r}" for k, v in gains.parameters.items()]
    lines, line = [], " *  "
    for item in items:
        if len(line) + len(item) > 90:
            lines.append(line.rstrip(",") + "\n")
            line = " *  "
        line += f" {item},"
    lines.append(line.rstrip(",") + "\n")
    return "".join(lines)


def c_initializer(gains: KalmanGains, symbol: str | None = None) -> str:
    """The C definition ``const <name>_kf_gains_t <symbol> = {...};`` of the gains,
    to compile against ``<name>_observer.h`` (float or double: every number
    is a ``<NAME>_LIT`` pair, as in the header).

    Parameters
    ----------
    gains : KalmanGains
    symbol : str, optional
        The variable's name; default :func:`default_symbol`.
    """
    p, P = gains.name, gains.name.upper()
    symbol = check_symbol(symbol or default_symbol(p))
    printed = gains_context(gains)
    body = "".join(_c_member(m, P, "    ") for m in printed["members"])
    return (f"/* {p}_kf_gains_t for {p}_kfg_step: generated by rfsea-gen {__version__} from "
            f"{gains.source}\n"
            f" * (sha256 {gains.source_sha256}),\n"
            f" * sample time {gains.sample_time!r} s, parameters:\n"
            f"{_parameter_lines(gains)}"
            f" * Compile it after #include \"{p}_observer.h\" (float or double).\n */\n"
            f"const {p}_kf_gains_t {symbol} = {{\n{body}}};\n")


def json_text(gains: KalmanGains) -> str:
    """The gains as one strict JSON object: the struct's members under
    ``"gains"`` (numbers as JSON numbers, printed as ``repr`` prints a double,
    so they read back exactly and equal the C initializer's), with the
    design's topology, sample time, parameters and the names of the rows and
    columns."""
    document = {
        "generator": f"rfsea-gen {__version__}", "topology": gains.name,
        "source": gains.source, "source_sha256": gains.source_sha256,
        "sample_time": gains.sample_time, "parameters": gains.parameters,
        "states": list(gains.states), "inputs": list(gains.inputs),
        "outputs": list(gains.outputs), "estimate_state": gains.estimate_state,
        "gains": {k: v.tolist() for k, v in gains.members.items()},
    }
    return json.dumps(document, indent=2, allow_nan=False) + "\n"
