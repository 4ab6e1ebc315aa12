"""Command line: argparse and printing over :func:`rfsea_gen.load`; no work happens here.

Exit status: 0 success; 1 a check that fails (a stale generated file, a
printed equation that disagrees); 2 bad input or usage, reported as one
line ``rfsea-gen: error: <file>: <key>: <problem>``, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import sympy as sp

from . import __version__
from .errors import OutputError, RfseaError, UsageError
from .progress import progress_bar

__all__ = ["main", "build_parser"]


# --------------------------------------------------------------------------- helpers


def _overrides(params) -> dict:
    out = {}
    for item in params:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or number is None or not math.isfinite(number):
            raise UsageError("--param", item, "expected NAME=VALUE with a finite number")
        out[name.strip()] = number
    return out


def _load(path, params=()):
    from .actuator import load

    return load(path, **_overrides(params))


def _plot_path(path: str) -> str:
    if Path(path).suffix.lower() not in (".png", ".svg"):
        raise UsageError("--plot", path, "the file name must end in .png or .svg")
    _check_output_file(path)
    return path


def _check_output_file(path: str) -> None:
    """Refuse, before any work, an output file that cannot be written (a directory,
    device, FIFO or symbolic link, or one in a directory that cannot be written)."""
    from .emit import check_output_directory

    check_output_directory(Path(path).parent, [Path(path).name])


def _save_plot(fig, path):
    from .emit import save_figure

    save_figure(fig, path)


def _rows(matrix: np.ndarray) -> list:
    return [[float(v) for v in row] for row in np.atleast_2d(matrix)]


def _symbolic_rows(matrix) -> list | None:
    return None if matrix is None else [[str(v) for v in matrix.row(i)]
                                        for i in range(matrix.rows)]


def _print_json(value) -> int:
    """Print ``value`` as strict JSON: a number that is not finite (an RMS error
    that overflowed) becomes null, and the key ``non_finite`` lists where, as
    dotted paths, so the output stays readable by any JSON parser."""
    found: list[str] = []
    value = _finite_or_null(value, "", found)
    if found and isinstance(value, dict):
        value = {**value, "non_finite": found}
    print(json.dumps(value, indent=2, allow_nan=False))
    return 0


def _finite_or_null(value, where: str, found: list):
    if isinstance(value, dict):
        return {k: _finite_or_null(v, f"{where}.{k}" if where else str(k), found)
                for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v, f"{where}[{i}]", found) for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        found.append(where)
        return None
    return value


def _need_matplotlib(args):
    """Refuse a plot before any work when matplotlib is missing."""
    if getattr(args, "plot", None) or args.command == "report":
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise UsageError("--plot" if args.command != "report" else "report", "",
                             "needs matplotlib: pip install 'rfsea-gen[plot]'") from None


# --------------------------------------------------------------------------- ss


def cmd_ss(args) -> int:
    act = _load(args.topology, args.param)
    _symbolic_note(args.topology, act)
    d, m = act.derivation, act.model
    if args.json:
        return _print_json({
            "topology": m.name, "states": list(m.states), "inputs": list(m.inputs),
            "estimated": list(m.estimated), "outputs": list(m.outputs),
            "A": _rows(m.A), "B": _rows(m.B), "C": _rows(m.C), "D": _rows(m.D),
            "parameters": m.parameters, "linear": d.linear,
            "linearisation": d.linearisation,
            "operating_point": {k: float(v) for k, v in d.operating_point.items()},
            "holding_inputs": {k: float(v.xreplace(act.topology.values))
                               for k, v in d.holding.items()},
            "symbolic": {k: _symbolic_rows(getattr(d, k)) for k in "ABCD"},
            "conversions": [c.as_dict() for c in act.topology.conversions],
            "output_definitions": _output_definitions(act.topology, m)})
    if args.latex:
        for name in "ABCD":
            matrix = getattr(d, name)
            if matrix is not None:
                print(f"{name} = {sp.latex(matrix)}")
        return 0
    kind = ("exact (the model is linear)" if d.linearisation == "linear"
            else d.linearisation)
    if d.operating_point:
        kind += "; x, u and y are deviations from that point"
    print(f"{m.name}: augmented state space, {kind}")
    _print_conversions(act.topology.conversions)
    print(f"  x = [{', '.join(m.states)}]   (estimated inputs are constant states)")
    print(f"  u = [{', '.join(m.inputs)}]   y = [{', '.join(m.outputs)}]")
    for o in act.topology.outputs:
        print(f"  {o.name} = {o.text}   ({o.unit_text}"
              + (f", declared in {o.given_unit}" if o.given_unit else "") + ")")
    print("  x' = A x + B u,  y = C x + D u\n")
    for name in "AB":
        matrix = getattr(d, name)
        if matrix is None:
            # massless coordinates: the state space is formed numerically (see the note)
            why = ("not formed symbolically (massless coordinates)" if m.condensed
                   or getattr(m, "first_order", ()) else "too large for a symbolic form")
            print(f"{name}: {why}; numeric below")
            continue
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                if matrix[i, j] != 0:
                    print(f"  {name}[{i + 1},{j + 1}] = {matrix[i, j]}")
    print()
    with np.printoptions(precision=6, linewidth=120, suppress=False):
        for name in "ABCD":
            print(f"{name} =\n{getattr(m, name)}\n")
    return 0


def _output_definitions(topology, m) -> list:
    """Each ``[outputs]`` entry of ``ss --json``: its expression as written, its SI
    unit, and its row over the plant state ``[q; q']`` (SI)."""
    return [{"name": o.name, "value": o.text, "unit": o.unit_text,
             "measured": o.name in m.outputs, "row": _rows(m.signal_row(o.name)[None])[0]}
            for o in topology.outputs]


def _print_conversions(conversions) -> None:
    """The quantities the file gives in other units than SI, as they were converted."""
    if not conversions:
        return
    print("  converted to SI at load (every number below is SI):")
    for c in conversions:
        if c.given_value is None:
            what = f"{c.given_unit} -> {c.si_unit}"
        else:
            what = f"{c.given_value:g} {c.given_unit} -> {c.si_value:g} {c.si_unit}"
        print(f"    {c.name}: {what}" + ("" if c.factor is None else f"  (x {c.factor:.10g})"))


# --------------------------------------------------------------------------- tf


def _exact_zero_roots(roots, polynomial):
    """Numeric ``roots`` of a polynomial whose symbolic form is ``polynomial``,
    with its exact roots at 0 (its factor ``s^k``) set to exactly 0: the ``k``
    smallest in magnitude, which are rounding noise (``1e-14``)."""
    from .lagrange import zero_root_multiplicity

    roots = np.array(roots, dtype=complex)
    if polynomial is None:   # numeric only: nothing is known exactly
        return roots
    smallest = np.argsort(np.abs(roots), kind="stable")[:zero_root_multiplicity(polynomial)]
    roots[smallest] = 0.0
    return roots


def _exact_zero_coefficients(coefficients, polynomial):
    """Numeric coefficients (descending powers of s) with the trailing ones that
    are zero in the symbolic ``polynomial`` set to exactly 0."""
    from .lagrange import zero_root_multiplicity

    out = [float(c) for c in coefficients]
    if polynomial is not None:
        for k in range(1, min(zero_root_multiplicity(polynomial), len(out)) + 1):
            out[-k] = 0.0
    return out


def cmd_tf(args) -> int:
    from .frf import poles as model_poles

    act = _load(args.topology, args.param)
    d, m = act.derivation, act.model
    if args.latex:
        if d.numerators is None:
            raise UsageError("--latex", args.topology, "the model is too large for a symbolic "
                             "transfer matrix")
        print(r"G(s) = \frac{1}{\Delta(s)}" + sp.latex(d.numerators))
        print(r"\Delta(s) = " + sp.latex(d.denominator))
        return 0
    _symbolic_note(args.topology, act)
    g = act.transfer_matrix()
    num, den = g.numerators, g.denominator
    poles = _exact_zero_roots(model_poles(m), d.denominator)
    if args.json:
        return _print_json({
            "topology": m.name, "inputs": list(m.all_inputs), "outputs": list(m.coordinates),
            "denominator": {"symbolic": None if d.denominator is None else str(d.denominator),
                            "coefficients": _exact_zero_coefficients(den, d.denominator)},
            "numerators": [[{"symbolic": None if d.numerators is None
                             else str(d.numerators[i, j]),
                             "coefficients": _exact_zero_coefficients(
                                 num[i][j], None if d.numerators is None else d.numerators[i, j])}
                            for j in range(len(m.all_inputs))]
                           for i in range(len(m.coordinates))],
            "poles": [[float(p.real), float(p.imag)] for p in poles],
            "signals": _output_transfers(act)})
    signals = [o.name for o in act.topology.outputs]
    print(f"{m.name}: transfer matrix, inputs [{', '.join(m.all_inputs)}] "
          f"to coordinates [{', '.join(m.coordinates)}]"
          + (f" and outputs [{', '.join(signals)}]" if signals else "")
          + ", over a common denominator")
    if d.denominator is not None:
        print(f"  Delta(s) = {d.denominator}")
        for out in (*m.coordinates, *signals):
            for inp in m.all_inputs:
                print(f"  {out}/{inp} = ({sp.factor(d.numerator(out, inp))}) / Delta(s)")
    print("\nnumeric poles (rad/s):")
    for p in poles:
        if p == 0:   # exact: a factor s of Delta(s), the rigid-body pole
            print("  0   (exact: s divides Delta(s))")
            continue
        print(f"  {p.real:+.6g} {p.imag:+.6g}j"
              + (f"   ({abs(p) / (2 * np.pi):.4g} Hz)" if abs(p) > 0 else ""))
    return 0


def _output_transfers(act) -> list:
    """Each ``[outputs]`` entry's responses for ``tf --json``: its expression, and per
    input its numerator over the common denominator, symbolic and numeric (over
    the monic ``det(sI - A)``, as the coordinates' ``numerators``)."""
    from .frf import numerator

    d, m = act.derivation, act.model
    out = []
    for o in act.topology.outputs:
        symbolic = [None if d.numerators is None else d.numerator(o.name, inp)
                    for inp in m.all_inputs]
        out.append({"name": o.name, "value": o.text, "unit": o.unit_text, "numerators": [
            {"symbolic": None if e is None else str(e),
             "coefficients": _exact_zero_coefficients(numerator(m, o.name, inp), e)}
            for inp, e in zip(m.all_inputs, symbolic)]})
    return out


# --------------------------------------------------------------------------- check


def cmd_check(args) -> int:
    from .checks import Status, all_ok

    act = _load(args.topology, args.param)
    results = act.checks()
    ok = all_ok(results)
    if args.json:
        _print_json({"topology": act.name, "linearisation": act.derivation.linearisation,
                     "checks": [r.as_dict() for r in results], "ok": ok})
        return 0 if ok else 1
    print(f"{act.name}: model {act.derivation.linearisation}")
    if not results:
        print(f"{act.name}: no reference equations in {args.topology}; nothing to check")
        return 0
    width = max(8, *(len(r.name) for r in results))   # the status column lines up
    for r in results:
        print(f"{r.name:{width}s} {r.status.value.upper():13s} {r.kind}")
        print(f"    printed: {r.printed}")
        if r.status is not Status.AGREES:
            print(f"    derived: {r.derived}")
            for e in r.evidence:
                lead = f"    {e.response}: " if e.response else "    "
                print(f"{lead}{e.symbolic}")
                print(f"    dimensions: {e.dimensions}; numeric relative difference "
                      f"{e.relative:.3g}")
            if r.erratum:
                print(f"    erratum: {r.erratum}")
    counts = {s: sum(r.status is s for r in results) for s in Status}
    print("\n" + ", ".join(f"{v} {k.value}" for k, v in counts.items() if v)
          + ("  -> OK" if ok else "  -> FAILED"))
    return 0 if ok else 1


# --------------------------------------------------------------------------- generate


def _symbolic_note(path, act) -> None:
    """Say on stderr when the derivation left the state space to numeric work, and
    when a nonlinear model was linearised about the origin by default."""
    if act.derivation.symbolic_note:
        print(f"rfsea-gen: note: {path}: {act.derivation.symbolic_note}", file=sys.stderr)
    if act.derivation.linearisation_note:
        print(f"rfsea-gen: note: {path}: {act.derivation.linearisation_note}",
              file=sys.stderr)


def cmd_generate(args) -> int:
    from .actuator import render_all
    from .emit import stale, write

    paths = args.topology or sorted(str(p) for p in Path("derive").glob("*.toml"))
    if not paths:
        raise UsageError("generate", "", "no topology files given and none in derive/")
    actuators = [_load(path, args.param) for path in paths]
    rendered = render_all(actuators)  # everything renders before anything is written
    for path, act in zip(paths, actuators):
        _symbolic_note(path, act)
        for note in act.observers.notes:   # what the observers leave out, and why
            print(f"rfsea-gen: note: {path}: {note}", file=sys.stderr)
        if act.controller_note:
            print(f"rfsea-gen: note: {path}: observers only, no controller: "
                  f"{act.controller_note}", file=sys.stderr)
        if act.integer_note:
            print(f"rfsea-gen: note: {path}: no integer-only header: {act.integer_note}",
                  file=sys.stderr)
    root = Path(args.out)
    if args.check:
        diffs = stale(rendered, root)
        for diff in diffs:
            sys.stdout.write(diff)
        if diffs:
            print(f"rfsea-gen: {len(diffs)} generated file(s) are stale, missing or not "
                  f"written by rfsea-gen: run `rfsea-gen generate {' '.join(paths)}`",
                  file=sys.stderr)
            return 1
        print(f"{len(rendered)} generated files are up to date")
        return 0
    written = write(rendered, root)
    print(f"{len(rendered)} files in {root}/ ({len(written)} rewritten)")
    return 0


# --------------------------------------------------------------------------- simulate


def _impedance_option(text):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UsageError("--impedance", text, "expected M_g,B_g,K_g (three finite numbers)")
    return values


def _estimate_lines(rms, mean=None, unit=""):
    from .estimates import Estimates

    for key, label in Estimates.LABELS.items():
        if getattr(rms, key) is None:   # an observer these sensors do not allow
            continue
        text = f"    {label:15s} {getattr(rms, key):8.3f} {unit}"
        if mean is not None:
            text += f"  ({getattr(mean, key):+.3f} {unit})"
        yield text


def _positive_option(option, text, nyquist=None):
    """A finite number >= 0 (> 0 and below ``nyquist`` for a frequency) from ``text``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 0 or (nyquist is not None and value == 0):
        raise UsageError(option, text, "expected a finite number"
                         + (" above 0" if nyquist is not None else " at least 0"))
    if nyquist is not None and value >= nyquist:
        raise UsageError(option, text, f"must be below half the sample rate ({nyquist:g} Hz)")
    return value


def _simulation_cases(args, act) -> dict:
    """The open-loop cases of ``act``: the paper's for a file with a named application
    (``[control.stage]``), else scaled from the plant; with the options'
    force amplitude and frequency."""
    from dataclasses import replace

    from .simulate import default_cases

    control = act.topology.control
    cases = default_cases(act.observers, control is not None and control.stage is not None)
    changes = {}
    if args.force_amplitude is not None:
        changes["force_amplitude"] = _positive_option("--force-amplitude", args.force_amplitude)
    if args.force_hz is not None:
        nyquist = 0.5 / act.observers.kalman.sample_time
        hz = changes["force_hz"] = _positive_option("--force-hz", args.force_hz, nyquist)
        if hz < _SLOWEST_FORCE_HZ:
            raise UsageError("--force-hz", args.force_hz, f"must be at least "
                             f"{_SLOWEST_FORCE_HZ:g} Hz (three periods in at most "
                             f"{3 / _SLOWEST_FORCE_HZ:g} s)")
    return {name: replace(case, **changes, duration=max(case.duration,
                                                        3.0 / changes.get("force_hz", math.inf)))
            for name, case in cases.items()}


#: The slowest ``--force-hz``: a run spans three periods of the force, at most 600 s.
_SLOWEST_FORCE_HZ = 0.005


def _force_label(act, plant) -> str:
    """The estimated input's description, when the plant's first estimated input is it."""
    name = act.model.estimated[0]
    if plant.estimated[:1] != (name,):
        return ""
    return next((u.description for u in act.topology.inputs if u.name == name), "")


def cmd_simulate(args) -> int:
    from .simulate import figure, simulate

    if args.plot:
        _plot_path(args.plot)
    act = _load(args.topology, args.param)
    designs = act.observers
    plant_act = _load(args.plant) if args.plant else act
    plant = plant_act.model if args.plant else designs.model
    all_cases = _simulation_cases(args, act)
    if args.control or args.profile or args.impedance:
        return _simulate_closed_loop(args, act, plant, all_cases)
    cases = list(all_cases) if args.case == "all" else [args.case]
    results = {}
    label = _force_label(act, plant)
    for c in cases:
        with progress_bar(f"simulate {c}", enabled=not args.json, unit="sample") as bar:
            results[c] = simulate(designs, plant, all_cases[c], progress=bar,
                                  integrator=args.integrator or "exact", label=label,
                                  derivation=plant_act.derivation)
    integration = next(iter(results.values())).integration
    force_unit = act.topology.unit_text(designs.model.estimated[0])
    if args.plot:
        _save_plot(figure(results, f"observers: {designs.model.name}, plant: {plant.name}"),
                   args.plot)
    if args.json:
        return _print_json({
            "observer": designs.model.name, "plant": plant.name,
            "sample_time": designs.kalman.sample_time,
            "estimated": designs.model.estimated[0], "unit": force_unit,
            "integration": integration,
            "cases": {c: {"description": r.case.description, "settle_s": r.case.settle,
                          "rms": {**r.rms.as_dict(),
                                  **({"ekf": r.ekf_rms} if r.ekf is not None else {})},
                          **({"swing": r.swing} if r.swing else {})}
                      for c, r in results.items()}})
    print(f"observers on {designs.model.name}, plant {plant.name} ({integration}), "
          f"{1 / designs.kalman.sample_time:g} Hz, quantised encoders")
    for c, r in results.items():
        print(f"  {c}: {r.case.description}; RMS error after {r.case.settle:g} s:")
        for line in _estimate_lines(r.rms, unit=force_unit):
            print(line)
        if r.ekf is not None:
            print(f"    {'EKF':15s} {r.ekf_rms:8.3f} {force_unit}")
        if r.swing:
            print("    largest swing from the operating point: " + ", ".join(
                f"{name} {value:.3g} {act.topology.unit_text(name)}"
                for name, value in r.swing.items()))
    return 0


def _simulate_closed_loop(args, act, plant, cases=None) -> int:
    """``simulate --control/--profile``: the file's application (its stage's axes,
    or one axis) under control; ``open`` mode needs no controller design."""
    from .errors import ControlError
    from .profiles import profile, profile_names

    ctl = act.controller
    if ctl is None and (args.impedance or (args.control or "open") != "open"):
        raise UsageError("--control", args.topology, f"no controller: {act.controller_note} "
                         "(only --control open runs without one)")
    name = args.control or (f"impedance-{ctl.impedances[0].name}" if args.impedance else "open")
    if args.impedance and not name.startswith("impedance"):
        raise UsageError("--impedance", args.impedance, f"applies to the impedance modes, "
                         f"not --control {name}")
    impedance = _impedance_option(args.impedance) if args.impedance else None
    signals = act.signals
    if name not in signals.modes:
        raise UsageError("--control", name, f"not a control mode of {args.topology} (one of "
                         f"{', '.join(signals.modes)})")
    try:
        m = signals.mode(name, impedance)
    except ControlError as err:  # an impedance out of range: the option's fault
        raise UsageError("--impedance", args.impedance, err.message) from None
    prof_name = args.profile or ("paper-1" if args.case == "all" else args.case)
    if not prof_name.lower().endswith(".csv") and prof_name not in profile_names(signals):
        raise UsageError("--profile", prof_name, f"not a profile of {args.topology} (one of "
                         f"{', '.join(profile_names(signals))}, or a FILE.csv with columns t, "
                         f"{signals.force})")
    prof = profile(prof_name, signals, cases)
    return _report_closed_loop(args, act, plant, signals, m, prof)


def _report_closed_loop(args, act, plant, ctl, m, prof) -> int:
    """Run the application's axes and print (or plot, or --json) their errors."""
    from .errors import ControlError
    from .stage import SimulationOptions, figure, simulate_stage

    designs = act.observers
    application = ctl.stage.name if ctl.stage is not None else "one axis"
    try:
        with progress_bar(f"{application} {m.name}", enabled=not args.json,
                          unit="sample") as bar:
            results = simulate_stage(designs, ctl, plant, m, prof, SimulationOptions(
                integrator=args.integrator or "exact"), progress=bar)
    except ControlError as err:  # an unstable loop: the mode or impedance chosen
        option = ("--impedance", args.impedance) if args.impedance else ("--control", m.name)
        raise UsageError(*option, err.message) from None
    force_unit = act.topology.unit_text(designs.model.estimated[0])
    if args.plot:
        _save_plot(figure(results, f"{designs.model.name}: {m.name}, {prof.description}"),
                   args.plot)
    if args.json:
        return _print_json({
            "observer": designs.model.name, "plant": plant.name, "control": m.name,
            "application": ctl.stage.name if ctl.stage is not None else None,
            "profile": prof.name, "description": prof.description, "settle_s": prof.settle,
            "sample_time": ctl.sample_time, "estimated": ctl.force, "unit": force_unit,
            "units": {"force": ctl.units.force, "load": ctl.units.load,
                      "command": ctl.units.command},
            "axes": {a: {"rms": r.rms.as_dict(), "mean_error": r.mean_error.as_dict()}
                     for a, r in results.items()}})
    axes = f"{len(results)} {plant.name} ax{'es' if len(results) > 1 else 'is'}"
    where = f"{ctl.stage.name} stage, {axes}" if ctl.stage is not None else axes.capitalize()
    print(f"{where}, control {m.name}, {1 / ctl.sample_time:g} Hz, "
          f"quantised encoders; profile {prof.name}: {prof.description}")
    for a, r in results.items():
        print(f"  axis {a}: RMS (mean) error of the estimates of {ctl.force} after "
              f"{r.settle:g} s:")
        for line in _estimate_lines(r.rms, r.mean_error, force_unit):
            print(line)
    return 0


# --------------------------------------------------------------------------- frf


def cmd_frf(args) -> int:
    from .frf import figure, frequency_grid, frequency_response, report_lines

    try:
        freq = frequency_grid(args.fmin, args.fmax)
    except ValueError as err:
        raise UsageError("--fmin/--fmax", "", str(err)) from None
    if args.plot:
        _plot_path(args.plot)
    actuators = [_load(args.topology, args.param)] + [_load(p) for p in args.compare]
    results = [(frequency_response(a.model, freq), a.topology) for a in actuators]
    if args.plot:
        names = ", ".join(fr.name for fr, _ in results)
        _save_plot(figure(results, f"frequency responses: {names}"), args.plot)
    if args.json:
        out = results[0][0].as_dict()
        if args.compare:
            out["compare"] = [fr.as_dict() for fr, _ in results[1:]]
        return _print_json(out)
    for k, (fr, _) in enumerate(results):
        print(("\n" if k else "") + "\n".join(report_lines(fr)))
    return 0


# --------------------------------------------------------------------------- identify


def cmd_identify(args) -> int:
    from .emit import write_text_atomic
    from .identify import identify, read_frf, report_lines
    from .topology_edit import with_values_text

    if args.plot:
        _plot_path(args.plot)
    if args.write:
        _check_output_file(args.write)
    act = _load(args.topology, args.param)
    if args.log:
        from .logs import log_for
        from .pem import identify_log, log_lines

        data = log_for(act, args.log)
        fitter, lines = identify_log, log_lines
    else:
        data = read_frf(args.frf)
        fitter, lines = identify, report_lines
    with progress_bar("identify", enabled=not args.json, unit="eval") as bar:
        result = fitter(act.derivation, data, args.fit, progress=bar)
    if args.plot:
        from .spectra import identify_figure

        _save_plot(identify_figure(act, data, result), args.plot)
    if args.write:  # validated in full before anything is written
        # identified values are SI; the file may write them in other units (g, mm)
        write_text_atomic(Path(args.write), with_values_text(
            act.topology, act.topology.in_file_units(result.parameters)))
    if args.json:
        return _print_json(result.as_dict())
    print("\n".join(lines(result, act.name, data)))
    if args.write:
        print(f"  written to {args.write}")
    return 0


# --------------------------------------------------------------------------- replay


def cmd_replay(args) -> int:
    """The generated observers over a log; the JSON's error figures are null
    without --reference."""
    from .emit import write_text_atomic
    from .logs import log_for
    from .replay import estimates_csv, figure, replay

    if args.plot:
        _plot_path(args.plot)
    if args.out:
        _check_output_file(args.out)
    act = _load(args.topology, args.param)
    log = log_for(act, args.log)
    if args.reference is not None and args.reference not in log.columns:
        raise UsageError("--reference", args.reference, f"not a column of {log.path} (it "
                         f"has {', '.join(log.columns)})")
    with progress_bar("replay", enabled=not args.json, unit="sample") as bar:
        result = replay(act, log, args.reference, progress=bar)
    if args.out:
        write_text_atomic(Path(args.out), estimates_csv(result))
    if args.plot:
        _save_plot(figure(result, f"{act.name}: replay of {args.log}"), args.plot)
    if args.json:
        return _print_json(result.as_dict())
    print(f"replay of {args.log} on {act.name}: {result.t.size} samples every "
          f"{result.sample_time:.6g} s (jitter {result.jitter:.2%}); estimates of "
          f"{result.estimated} [{result.unit}]")
    for name, run in result.observers.items():
        parts = [f"{bit.removeprefix('STATUS_').lower()} flagged on {run.flagged(v)} samples"
                 for bit, v in result.status_bits.items() if run.flagged(v)]
        if run.errors is not None:
            e, unit = run.errors, result.unit
            parts.insert(0, f"against {result.reference}: RMS {e.rms:.4g} {unit}, max "
                            f"{e.max_abs:.4g} {unit}, lag {e.lag_s * 1e3:+.2f} ms")
        print(f"  {name:4s} " + ("; ".join(parts) or "no flags raised"))
    for path in (args.out, args.plot):
        if path:
            print(f"  written to {path}")
    return 0


# --------------------------------------------------------------------------- gains


def cmd_gains(args) -> int:
    """The runtime Kalman gains (``<name>_kf_gains_t``) as C or JSON."""
    from .emit import write_text_atomic
    from .gains import (FORMATS, c_initializer, check_symbol, gains_for, json_text,
                        parse_sample_time)

    if args.format not in FORMATS:
        raise UsageError("--format", args.format, f"expected one of {', '.join(FORMATS)}")
    if args.symbol is not None:
        check_symbol(args.symbol)
    sample_time = None if args.sample_time is None else parse_sample_time(args.sample_time)
    if args.out:
        _check_output_file(args.out)
    actuator = _load(args.topology, args.param)
    header = _load(args.topology, []) if args.param else actuator
    gains = gains_for(actuator, sample_time, header=header)
    text = c_initializer(gains, args.symbol) if args.format == "c" else json_text(gains)
    if args.out:
        write_text_atomic(Path(args.out), text)
        print(f"written to {args.out}")
    else:
        sys.stdout.write(text)
    return 0


# --------------------------------------------------------------------------- report


def cmd_report(args) -> int:
    from .emit import check_output_directory, write_files
    from .report import PAGES, build_report, report_files

    out = Path(args.out)
    check_output_directory(out, PAGES)  # before minutes of work, not after
    act = _load(args.topology, args.param)
    with progress_bar("report", unit="step") as bar:
        report = build_report(act, progress=bar.step)
    files = report_files(report, out)
    write_files(files)  # all or nothing
    for path in sorted(files):
        print(path)
    return 0


# --------------------------------------------------------------------------- study


def _study_file(name: str) -> Path:
    """A study file, or the name of a shipped study (``unlumped``)."""
    from .study import shipped_study

    path = Path(name)
    if not path.exists() and shipped_study(name) is not None:
        return shipped_study(name)
    return path


def cmd_study(args) -> int:
    from .emit import check_output_directory, figure_bytes, write_files
    from .study import FORMATS, csv_text, parquet_bytes, read_study, run_study, summary
    from .study.figures import FIGURES

    if args.workers < 1:
        raise UsageError("--workers", str(args.workers), "must be at least 1")
    study = read_study(_study_file(args.study))
    out = Path(args.out or f"{study.name}_study")
    table = out / f"{study.name}{FORMATS[args.format]}"
    check_output_directory(out, [table.name])
    if args.format == "parquet":
        _need_pyarrow()   # before the work, not after
    with progress_bar(f"study {study.name}", total=study.runs, enabled=not args.json,
                      unit="draw") as bar:
        run = run_study(study, workers=args.workers, scheduler=args.scheduler, progress=bar)
    files = {table: csv_text(run) if args.format == "csv" else parquet_bytes(run)}
    if not args.no_figures and _has_matplotlib():
        for suffix, make in FIGURES.items():
            fig = make(run)
            if fig is not None:
                files[out / f"{study.name}_{suffix}.png"] = figure_bytes(fig, ".png")
    write_files(files)   # all or nothing
    result = summary(run)
    if args.json:
        return _print_json({**result, "files": sorted(str(p) for p in files)})
    _print_study(result, run)
    for path in sorted(files):
        print(f"  written to {path}")
    return 0


def _need_pyarrow():
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise UsageError("--format", "parquet", "needs pyarrow: pip install "
                         "'rfsea-gen[parquet]'") from None


def _has_matplotlib() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def _print_study(result: dict, run) -> None:
    from .estimates import Estimates

    study = run.study
    where = (f"Dask at {run.scheduler}" if run.scheduler else
             f"{run.workers} worker{'s' * (run.workers > 1)}")
    unit = study.designs[0].unit_text(next(u.name for u in study.designs[0].inputs
                                           if u.estimated))
    print(f"study {study.name}: {result['runs']} runs ({study.draws} draws x "
          f"{len(study.designs)} observers' models x {len(study.combinations)} combinations "
          f"of choices), plant {study.plant.name}, {result['scenario']}, seed {study.seed}, "
          f"on {where}")
    for name, group in result["designs"].items():
        print(f"  observers of {name}: {group['ok']} ok, {group['refused']} refused, "
              f"{group['failed']} failed; RMS error p5 / p50 / p95 / max:")
        for key, label in Estimates.LABELS.items():
            stats = group["rms"][key]
            cells = " / ".join("-" if stats[k] is None else f"{stats[k]:.3f}"
                               for k in ("p5", "p50", "p95", "max"))
            print(f"    {label:15s} {cells} {unit}")
        for reason in group["reasons"]:
            print(f"    not ok: {reason}")


# --------------------------------------------------------------------------- init


def cmd_init(args) -> int:
    from .emit import write_text_atomic
    from .examples import scaffold

    text = scaffold(args.name, str(args.example))  # validates NAME before it names a file
    path = Path(args.out) / f"{args.name}.toml"
    if path.exists():
        raise OutputError(path, "", "already exists; refusing to overwrite it")
    write_text_atomic(path, text)
    print(path)
    return 0


class _Lazy:
    """An option's default that is worked out only when it is used or printed."""

    def __init__(self, get):
        self.get = get

    def __str__(self):
        return self.get()


# --------------------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    from . import examples
    from .control import BASE_MODES
    from .frf import DEFAULT_BAND
    from .profiles import PROFILES
    from .simulate import CASES
    from .stage import INTEGRATORS

    p = argparse.ArgumentParser(prog="rfsea-gen", description="Derive, check and generate "
                                "external-force observers for series elastic actuators.",
                                epilog="exit status: 0 success, 1 a check failed (stale output, "
                                "a disagreeing equation), 2 bad input or usage")
    p.add_argument("--version", action="version", version=f"rfsea-gen {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def command(name, run, help, topology=True):
        q = sub.add_parser(name, help=help)
        if topology:
            q.add_argument("topology")
        q.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                       help="override a parameter value (repeatable)")
        q.set_defaults(run=run)
        return q

    for name, run, help in (("ss", cmd_ss, "print the augmented state-space model"),
                            ("tf", cmd_tf, "print the transfer matrix")):
        q = command(name, run, help)
        form = q.add_mutually_exclusive_group()
        form.add_argument("--json", action="store_true", help="one JSON object on stdout")
        form.add_argument("--latex", action="store_true", help="symbolic matrices as LaTeX")

    ch = command("check", cmd_check, "check the derivation against the file's references")
    ch.add_argument("--json", action="store_true")

    gen = command("generate", cmd_generate, "write the observer module and C header of each "
                  "topology to generated/", topology=False)
    gen.add_argument("topology", nargs="*", help="topology files (default: derive/*.toml)")
    gen.add_argument("--out", default="generated", help="output directory (default generated)")
    gen.add_argument("--check", action="store_true",
                     help="write nothing; exit 1 and show the diff if the output is stale")

    sim = command("simulate", cmd_simulate, "the paper's observer study: plant integration, "
                  "quantised encoders, RMS errors of the estimates")
    sim.add_argument("--case", default="paper-2", choices=[*CASES, "all"])
    sim.add_argument("--plant", help="plant topology, if it differs from the observers' model")
    sim.add_argument("--json", action="store_true")
    sim.add_argument("--plot", metavar="FILE", help="save estimates and errors (PNG or SVG)")
    sim.add_argument("--control", metavar="MODE",
                     help=f"closed loop (every axis of the file's [control.stage], or one) "
                          f"under this mode: {', '.join(BASE_MODES)} or impedance-NAME, one "
                          "of the file's [control.impedance.NAME] (default: low, middle, "
                          "high, scaled from the plant); open needs no controller")
    sim.add_argument("--profile", metavar="NAME|FILE.csv",
                     help=f"external force: {', '.join(PROFILES)} (push and stepping when "
                          "the file's stage describes them) or a CSV with columns t and the "
                          "estimated input's name[, NAME_AXIS] (implies the closed loop)")
    sim.add_argument("--impedance", metavar="M_G,B_G,K_G",
                     help="custom impedance for the impedance modes, in the estimated "
                          "input's units (checked for stability); write a value list that "
                          "starts with a minus as --impedance=-1,0,0")
    sim.add_argument("--force-amplitude", metavar="VALUE",
                     help="the cases' external force amplitude, in the estimated input's unit "
                          "(default: the paper's for a file with a [control.stage], else the "
                          "spread of its random walk in a second)")
    sim.add_argument("--force-hz", metavar="HZ",
                     help="the cases' external force frequency (default 1 Hz, at most a "
                          "tenth of the plant's lowest resonance)")
    sim.add_argument("--integrator", choices=INTEGRATORS,
                     help="plant integration: exact discretisation (default) or solve_ivp "
                          "per sample (the reference, about 100 times slower)")

    frf = command("frf", cmd_frf, "frequency responses of every input to every coordinate, "
                  "with resonances and antiresonances")
    frf.add_argument("--compare", action="append", default=[], metavar="OTHER.toml",
                     help="overlay another topology (repeatable; --param does not apply to it)")
    frf.add_argument("--json", action="store_true", help="one JSON object on stdout")
    frf.add_argument("--plot", metavar="FILE", help="save Bode plots (PNG or SVG)")
    frf.add_argument("--fmin", type=float, default=DEFAULT_BAND[0], metavar="HZ",
                     help=f"lowest frequency (default {DEFAULT_BAND[0]:g} Hz)")
    frf.add_argument("--fmax", type=float, default=DEFAULT_BAND[1], metavar="HZ",
                     help=f"highest frequency (default {DEFAULT_BAND[1]:g} Hz)")

    ident = command("identify", cmd_identify, "fit parameters to measured frequency responses "
                    "or to a time-domain log")
    source = ident.add_mutually_exclusive_group(required=True)
    source.add_argument("--frf", metavar="DATA.csv",
                        help="measured FRFs: freq_hz and <output>/<input>_re/_im "
                             "(or _mag_db/_phase_deg) columns, optionally _coh")
    source.add_argument("--log", metavar="LOG.csv",
                        help="a time-domain log (t, the known inputs, the measured "
                             "coordinates): prediction-error fit with the file's Kalman filter")
    ident.add_argument("--plot", metavar="FILE",
                       help="save the measured FRFs (from the log: H1 estimate) against the "
                            "starting and the fitted model (PNG or SVG)")
    ident.add_argument("--fit", action="extend", nargs="+", default=[], metavar="NAME",
                       help="parameters to fit (default: all not marked fixed)")
    ident.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ident.add_argument("--write", metavar="OUT.toml",
                       help="write the topology file with the identified values")

    rp = command("replay", cmd_replay, "run the generated observers over a recorded log "
                 "(CSV: t, the known inputs, the measured coordinates)")
    rp.add_argument("log", metavar="LOG.csv", help="the log: a header row t,<name>,..., "
                    "optionally a unit row, one row per sample")
    rp.add_argument("--reference", metavar="COLUMN",
                    help="a column of the log to compare the estimates with (a load cell)")
    rp.add_argument("--out", metavar="EST.csv", help="write t and each observer's estimates")
    rp.add_argument("--json", action="store_true", help="one JSON object on stdout (the "
                    "error figures are null without --reference)")
    rp.add_argument("--plot", metavar="FILE", help="save estimates and errors (PNG or SVG)")

    gn = command("gains", cmd_gains, "print the Kalman filter's gains for the generated "
                 "<name>_kfg_step (other parameters or sample time, no rebuild)")
    gn.add_argument("--sample-time", metavar="T", help="design for this sample time, s "
                    "(default: the topology file's)")
    gn.add_argument("--format", default="c", metavar="c|json",
                    help="a C initializer of <name>_kf_gains_t (default), or JSON")
    gn.add_argument("--symbol", metavar="NAME", help="the C variable's name "
                    "(default <name>_kf_gains)")
    gn.add_argument("--out", metavar="FILE", help="write to FILE instead of stdout")

    rep = command("report", cmd_report, "write a derivation report (HTML and Markdown) "
                  "a reviewer can read top to bottom")
    rep.add_argument("--out", required=True, metavar="DIR", help="output directory")

    st = sub.add_parser("study", help="Monte Carlo design study: observer errors over "
                        "plant parameter errors and hardware choices")
    st.add_argument("study", metavar="STUDY.toml",
                    help="the study file, or the name of a shipped study (unlumped)")
    st.add_argument("--workers", type=int, default=1, metavar="N",
                    help="local processes (default 1)")
    st.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on a dask.distributed scheduler (tcp://host:8786); needs "
                         "pip install 'rfsea-gen[dask]'")
    st.add_argument("--out", metavar="DIR",
                    help="output directory (default: <study name>_study)")
    st.add_argument("--format", choices=["csv", "parquet"], default="csv",
                    help="the table's format (parquet needs pyarrow)")
    st.add_argument("--no-figures", action="store_true", help="write the table only")
    st.add_argument("--json", action="store_true",
                    help="one JSON object on stdout: percentiles per observer")
    st.set_defaults(run=cmd_study)

    init = sub.add_parser("init", help="write NAME.toml, a commented topology file to start "
                          "from, copied from an example")
    init.add_argument("name", metavar="NAME", help="the topology's name (also its C prefix)")
    init.add_argument("--from", dest="example", choices=examples.names(),
                      default=_Lazy(examples.default),
                      help="the example to start from (default: %(default)s, the simplest: "
                           "the fewest parameters)")
    init.add_argument("--out", default=".", metavar="DIR",
                      help="directory to write NAME.toml in (default: the current one)")
    init.set_defaults(run=cmd_init)
    return p


def main(argv=None) -> int:
    import jinja2

    args = build_parser().parse_args(argv)
    try:
        _need_matplotlib(args)
        # numerical warnings would break the one-line error (or clean output) promise:
        # what they warn of is refused, or reported, by the checks themselves
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return args.run(args)
    except RfseaError as err:
        return _fail(err)
    except jinja2.TemplateError as err:  # a broken or missing template: the installation
        return _fail(f"template: {err}")
    except BrokenPipeError:
        return 0
    except OSError as err:  # an output path that cannot be written
        where = err.filename or getattr(args, "out", None) or "output"
        return _fail(OutputError(where, "", f"cannot write: {err.strerror or err}"))
    except (np.linalg.LinAlgError, OverflowError, FloatingPointError, MemoryError) as err:
        # the last line of defence: extreme values the validation let through
        return _fail(f"{_inputs_named(args)}: numerical failure "
                     f"({type(err).__name__}: {err}); check the magnitudes of the values")


def _inputs_named(args) -> str:
    """The topology file(s) of the command, for a message (``generate`` takes several)."""
    topology = getattr(args, "topology", None) or "input"
    return topology if isinstance(topology, str) else ", ".join(topology)


def _fail(message) -> int:
    text = " ".join(str(message).split())  # one line, whatever the message held
    print(f"rfsea-gen: error: {text}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
