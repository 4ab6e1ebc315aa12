"""Render the templates and write ``generated/``: the one place that writes files.

``artefacts`` lists ``(template, output)`` pairs; ``context`` builds the
template context as a plain, sorted dict of already-printed numbers and
strings (constant matrices unrolled, nonzeros only); ``render`` fills the
templates; ``write`` replaces files atomically (temporary file, then
rename) and only after every artefact of a topology has rendered, so a
failing generation leaves the previous output untouched.
"""

from __future__ import annotations

import difflib
import json
import os
import tempfile
from pathlib import Path

import jinja2
import numpy as np

from . import __version__
from .observers import Designs

__all__ = ["TEMPLATES", "artefacts", "context", "render", "write", "stale", "literal",
           "write_text_atomic", "save_figure"]

#: The project's templates (the package is installed in place, see the Makefile).
TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


def artefacts(name: str) -> list[tuple[str, str]]:
    """``(template, output)`` pairs for one topology, outputs relative to ``generated/``."""
    return [
        ("observer.h.j2", f"{name}/{name}_observer.h"),
        ("observer.py.j2", f"{name}/{name}_observer.py"),
        ("control.h.j2", f"{name}/{name}_control.h"),
        ("control.py.j2", f"{name}/{name}_control.py"),
        ("context.json.j2", f"{name}/{name}_context.json"),
    ]


# --------------------------------------------------------------------------- numbers


def literal(value: float) -> str:
    """Shortest text that reads back as the same double."""
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"cannot print a non-finite constant ({value})")
    text = repr(value + 0.0)  # + 0.0 turns -0.0 into 0.0
    return text if any(c in text for c in ".en") else text + ".0"


def literal_single(value: float) -> str:
    """Shortest text that reads back as the float32 nearest to ``value``."""
    single = np.float32(value)
    if not np.isfinite(single):
        raise ValueError(f"constant {value!r} overflows single precision")
    text = np.format_float_scientific(single, unique=True, trim="-", exp_digits=2)
    mantissa, exponent = text.split("e")
    mantissa = mantissa if "." in mantissa else mantissa + ".0"
    return f"{mantissa}e{exponent}" if int(exponent) else mantissa


def _terms(row, kind, names=None):
    """Nonzero coefficients of a row as printed terms.

    Each term names its variable by ``kind`` (state, innovation, input,
    measured, filter) and ``index`` (and ``name`` where it has one), so each
    template can spell it in its own language.
    """
    out = []
    for index, value in enumerate(row):
        if value == 0:
            continue
        out.append({"kind": kind, "index": index, "name": names[index] if names else "",
                    "negative": bool(value < 0), "one": bool(abs(value) == 1.0),
                    "double": literal(abs(value)), "single": literal_single(abs(value))})
    return out


def comment_text(text: str) -> str:
    """Text safe in a C block comment and a Python docstring.

    Defence in depth: topology.py already refuses such text in descriptions.
    """
    text = "".join(c if 32 <= ord(c) < 127 else "?" for c in str(text))
    for bad, good in (("*/", "* /"), ("/*", "/ *"), ("\\", "/"), ('"' * 3, "'" * 3),
                      ("{", "("), ("}", ")")):
        text = text.replace(bad, good)
    return text


def _matrix(matrix) -> list:
    return [[literal(v) for v in row] for row in np.atleast_2d(matrix)]


# --------------------------------------------------------------------------- context


def context(designs: Designs, topology, derivation, controller=None) -> dict:
    """The template context: everything the templates print, already printed.

    ``controller`` is the :class:`~rfsea_gen.control.ControllerDesign`; it is
    designed here from ``designs`` when not given.
    """
    m, kf, efo = designs.model, designs.kalman, designs.efo
    n_x, n_y = kf.Ad.shape[0], kf.C.shape[0]
    n_e = len(m.estimated)
    AM = kf.Ad @ kf.M
    estimate_index = list(range(n_x - n_e, n_x))
    units = {c.name: c.unit_text for c in topology.coordinates}
    units.update({u.name: u.unit_text for u in topology.inputs})
    units = {k: comment_text(v) for k, v in units.items()}
    state_units = [units[s] if s in units else f"{units[s[:-4]]}/s" for s in m.states]
    ctx = {
        "generator": f"rfsea-gen {__version__}",
        "name": topology.name,
        "prefix": topology.name,
        "PREFIX": topology.name.upper(),
        "description": comment_text(topology.description),
        "source": comment_text(Path(topology.path).name),
        "source_sha256": topology.source_sha256,
        "linear": derivation.linear,
        "sample_time": literal(kf.sample_time),
        "sample_rate_hz": literal(1.0 / kf.sample_time),
        "states": [{"name": s, "index": i, "unit": u}
                   for i, (s, u) in enumerate(zip(m.states, state_units))],
        "inputs": [{"name": u, "index": i, "unit": units[u]} for i, u in enumerate(m.inputs)],
        "outputs": [{"name": y, "index": j, "unit": units[y],
                     "step": literal(designs.spec.sensor_steps[y])}
                    for j, y in enumerate(m.outputs)],
        "estimated": [{"name": e, "index": k, "state": estimate_index[k], "unit": units[e],
                       "random_walk": _predicts_itself(kf, estimate_index[k])}
                      for k, e in enumerate(m.estimated)],
        "parameters": [{"name": p.name, "value": literal(p.value), "unit": comment_text(p.unit_text)}
                       for p in topology.parameters],
        "kf": {
            "n": n_x,
            "Ad": _matrix(kf.Ad), "Bd": _matrix(kf.Bd), "C": _matrix(kf.C),
            "M": _matrix(kf.M), "AM": _matrix(AM), "Qd": _matrix(kf.Qd), "R": _matrix(kf.R),
            "innovation": [{"index": j, "name": y, "terms": _terms(kf.C[j], "state")}
                           for j, y in enumerate(m.outputs)],
            "correct": [{"index": i, "terms": _terms(kf.M[i], "innovation")}
                       for i in range(n_x)],
            "propagate": [{"index": i, "terms": _terms(kf.Ad[i], "state")
                         + _terms(kf.Bd[i], "input", m.inputs)} for i in range(n_x)],
            "fused": [{"index": i, "terms": _terms(kf.Ad[i], "state")
                      + _terms(AM[i], "innovation") + _terms(kf.Bd[i], "input", m.inputs)}
                     for i in range(n_x)],
            "spectral_radius": literal(float(np.max(np.abs(kf.poles)))),
        },
        "efo": {
            "order": efo.order,
            "cutoff_hz": literal(efo.cutoff_hz),
            "Af": _matrix(efo.Af), "bf": [literal(v) for v in efo.bf],
            "G": [_matrix(efo.G[k]) for k in range(n_e)],
            "H": _matrix(efo.H),
            # one Q filter per measured signal: xi[k+1] = Af xi[k] + bf y[k]
            "filter": [{"index": i, "terms": _terms(efo.Af[i], "filter")
                        + _terms([efo.bf[i]], "measured", ["y"])} for i in range(efo.order)],
            # estimate k = sum over signals j of G[k, j] xi_j + H[k, j] y_j
            "output": [{"index": k, "signals": [
                {"index": j, "name": y, "terms": _terms(efo.G[k, j], "filter")
                 + _terms([efo.H[k, j]], "measured", [y])} for j, y in enumerate(m.outputs)]}
                for k in range(n_e)],
            "spectral_radius": literal(float(np.max(np.abs(efo.poles)))),
        },
    }
    ctx["control"] = _control_context(designs, controller)
    return _sorted(ctx)


def _linear_text(row, names):
    """``c0 a + c1 b`` for the nonzero coefficients of ``row`` (for comments)."""
    terms = [f"{literal(v)}*{n}" for v, n in zip(row, names) if v != 0]
    return " + ".join(terms).replace("+ -", "- ") or "0"


def _control_context(designs: Designs, controller=None) -> dict:
    """The force/impedance controller (``rfsea_gen.control``), printed."""
    from .control import IMPEDANCES, design_controller

    m = designs.model
    ctl = controller if controller is not None else design_controller(m, designs)
    names = list(m.outputs)
    hz = 1 / (2 * np.pi)
    iA, iB, iC, iD = ctl.impedance_A, ctl.impedance_B, ctl.impedance_C, ctl.impedance_D
    lA, lB, lC, lD = ctl.loop_A, ctl.loop_B, ctl.loop_C, ctl.loop_D

    def loop_terms(Arow, Brow):
        return (_terms(Arow, "loop") + _terms(Brow[:1], "force_ref", ["F_r_"])
                + _terms(Brow[1:], "measured", names))
    return {
        "load": ctl.load,
        "load_text": _linear_text(ctl.c_load, names),
        "force_text": _linear_text(ctl.c_force, names),
        "Kn": literal(ctl.nominal.gain), "wn_hz": literal(ctl.nominal.wn * hz),
        "zeta_n": literal(ctl.nominal.zeta), "kp": literal(ctl.gains["kp"]),
        "kd": literal(ctl.gains["kd"]), "tau_d": literal(ctl.gains["tau_d"]),
        "wc_hz": literal(ctl.gains["wc"] * hz), "wd_hz": literal(ctl.gains["wd"] * hz),
        "n_imp": iA.shape[0], "n_loop": lA.shape[0],
        "impedances": [{"name": k, "M_g": literal(v[0]), "B_g": literal(v[1]),
                        "K_g": literal(v[2])} for k, v in IMPEDANCES.items()],
        "load_terms": _terms(ctl.c_load, "measured", names),
        "imp_out": [{"index": i, "terms": _terms(iC[i], "imp") + _terms(iD[i], "load", ["x_l_"])}
                    for i in range(iC.shape[0])],
        "imp_next": [{"index": i, "terms": _terms(iA[i], "imp")
                      + _terms(iB[i], "load", ["x_l_"])} for i in range(iA.shape[0])],
        "loop_out": loop_terms(lC[0], lD[0]),
        "loop_next": [{"index": i, "terms": loop_terms(lA[i], lB[i])}
                      for i in range(lA.shape[0])],
        "C_LOAD": [literal(v) for v in ctl.c_load], "C_FORCE": [literal(v) for v in ctl.c_force],
        "IMP_A": _matrix(iA), "IMP_B": _matrix(iB), "IMP_C": _matrix(iC), "IMP_D": _matrix(iD),
        "LOOP_A": _matrix(lA), "LOOP_B": _matrix(lB), "LOOP_C": _matrix(lC),
        "LOOP_D": _matrix(lD),
    }


def _predicts_itself(kf, i) -> bool:
    """True when state i's prediction is exactly itself (Ad row = e_i, Bd row = 0)."""
    unit = np.zeros(kf.Ad.shape[1])
    unit[i] = 1.0
    return bool(np.array_equal(kf.Ad[i], unit) and not np.any(kf.Bd[i]))


def _sorted(value):
    if isinstance(value, dict):
        return {k: _sorted(value[k]) for k in sorted(value)}
    if isinstance(value, list):
        return [_sorted(v) for v in value]
    return value


# --------------------------------------------------------------------------- render and write


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True,
                             autoescape=False)
    env.filters["tojson_sorted"] = lambda v: json.dumps(v, indent=1, sort_keys=True)
    return env


def render(ctx: dict) -> dict[str, str]:
    """Output path (relative to ``generated/``) -> rendered text."""
    env = _environment()
    out = {}
    for template, output in artefacts(ctx["name"]):
        text = env.get_template(template).render(ctx=ctx, template=template)
        out[output] = text
    return out


def write_text_atomic(path: Path, text: str) -> None:
    """Write through a temporary file in the same directory, then rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        _publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _publish(tmp: str, path: Path) -> None:
    """Give a finished temporary file ordinary permissions and rename it into place."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600
    os.replace(tmp, path)


def save_figure(fig, path: str | Path) -> None:
    """Save a matplotlib figure atomically; the format follows the suffix."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120, metadata=_figure_metadata(path.suffix))
        _publish(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _figure_metadata(suffix):
    # no creation dates, so a figure is byte-identical on every run
    if suffix == ".png":
        return {"Software": None}
    if suffix == ".svg":
        return {"Date": None}
    return {}


def write(rendered: dict[str, str], root: Path) -> list[Path]:
    """Write every rendered file under ``root``; unchanged files are left alone."""
    written = []
    for relative, text in rendered.items():
        path = Path(root) / relative
        if path.exists() and path.read_text(encoding="utf-8") == text:
            continue
        write_text_atomic(path, text)
        written.append(path)
    return written


def stale(rendered: dict[str, str], root: Path) -> list[str]:
    """Unified diffs of every file under ``root`` that differs from ``rendered``."""
    diffs = []
    for relative, text in rendered.items():
        path = Path(root) / relative
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        if old != text:
            diffs.append("".join(difflib.unified_diff(
                old.splitlines(keepends=True), text.splitlines(keepends=True),
                fromfile=f"committed/{relative}", tofile=f"generated/{relative}", n=2)))
    return diffs
