"""A derivation report a reviewer can read top to bottom (HTML and Markdown).

``build_report(actuator)`` gathers every stage's results of one
:class:`~rfsea_gen.actuator.Actuator` into a :class:`Report`: sections of
text, formulas, tables and figures, in reading order; ``to_markdown``
and ``to_html`` print it, and ``report_files`` lists every file of it.
Writing is left to :mod:`rfsea_gen.emit`.

A formula is made of sympy objects, never of text: the Markdown prints it as
LaTeX between ``$$``, the HTML as presentation MathML, which browsers render
natively. The HTML embeds its figures and style and loads nothing: no
script, no style sheet or font from elsewhere, and a Content-Security-Policy
that forbids any fetch, so the page reads the same offline or archived.
Every text from the topology file (descriptions, assumptions, errata,
printed references) is escaped for the page it lands in; the only
file-supplied strings in a formula are declared names, which are
identifiers.
"""

from __future__ import annotations

import base64
import functools
import html
import importlib
import math
import re
from dataclasses import asdict, dataclass, field

import numpy as np
import sympy as sp
from sympy.printing.mathml import MathMLPresentationPrinter

from .checks import Status
from .lagrange import Derivation
from .topology import LAPLACE

__all__ = ["PAGES", "CSP", "Formula", "Section", "Report", "build_report", "report_files",
           "to_markdown", "to_html"]

#: The report's pages, beside its figures.
PAGES = ("report.md", "report.html")


@dataclass(frozen=True)
class Formula:
    """A displayed formula: chains of sympy objects joined by ``=`` (``a = b``,
    ``a = b = 0``), set side by side with commas, then an optional tag in
    parentheses (the coordinate an equation belongs to)."""
    chains: tuple   # of tuples of sympy objects
    tag: object = None


@dataclass
class Section:
    title: str
    blocks: list = field(default_factory=list)   # (kind, content): text, math, table, figure

    def text(self, value):
        self.blocks.append(("text", value))

    def math(self, *chains, tag=None):
        """A formula of ``chains`` (each a sequence of sympy objects or numbers;
        strings are refused, so no text reaches a formula)."""
        chains = tuple(tuple(sp.sympify(x, strict=True) for x in c) for c in chains)
        self.blocks.append(("math", Formula(chains, tag)))

    def table(self, header, rows):
        self.blocks.append(("table", (list(header), [list(map(str, r)) for r in rows])))

    def figure(self, name, caption):
        self.blocks.append(("figure", (name, caption)))


@dataclass
class Report:
    title: str
    sections: list
    figures: dict          # name -> matplotlib figure
    dotted: dict = field(default_factory=dict)   # symbol -> (symbol printed, dots over it)


def _dotted(topology) -> dict:
    """Velocity and acceleration symbols -> (their coordinate's symbol, 1 or 2 dots)."""
    return {s: (c.symbol, n) for c in topology.coordinates
            for s, n in ((c.velocity, 1), (c.acceleration, 2))}


# the names the report gives to what it prints
_T, _V, _D, _L, _M, _C, _K, _F, _A, _B = sp.symbols("T V D L M C K F A B", real=True)
_G, _DELTA = sp.Function("G")(LAPLACE), sp.Function("Delta")(LAPLACE)


# --------------------------------------------------------------------------- sections


def _topology_section(d: Derivation) -> Section:
    top = d.topology
    s = Section("1. Topology")
    s.text(f"{top.description} (file {top.path}, sha256 {top.source_sha256[:16]}...).")
    for a in top.assumptions:
        s.text(f"Assumption: {a}.")
    s.table(["parameter", "value", "unit", "description"],
            [(p.name, f"{p.value:g}", p.unit_text, p.description) for p in top.parameters])
    s.table(["coordinate", "unit", "role"],
            [(c.name, c.unit_text, ("independent" if c.name in top.independent else "dependent")
              + (", measured" if c.name in top.measured else "")) for c in top.coordinates])
    s.math((_T, top.kinetic))
    s.math((_V, top.potential))
    s.math((_D, top.dissipation))
    for name, c in top.constraints:
        s.math((sp.Symbol(f"C_{name}"), c, 0))
    s.table(["input", "unit", "acts on", "estimated"],
            [(u.name, u.unit_text, str(u.acts_on), "yes" if u.estimated else "no")
             for u in top.inputs])
    if top.conversions:
        s.text("The file gives these quantities in other units than SI; they were converted "
               "at load, and every number in this report and in the generated code is SI:")
        s.table(["quantity", "given", "SI", "factor"],
                [(c.name, _given_text(c.given_value, c.given_unit),
                  _given_text(c.si_value, c.si_unit),
                  "per entry" if c.factor is None else f"{c.factor:.10g}")
                 for c in top.conversions])
    return s


def _given_text(value, unit) -> str:
    """A value and its unit, or the unit alone (a coordinate's, an input's)."""
    return unit if value is None else f"{value:g} {unit}"


def _derivation_section(d: Derivation, model=None) -> Section:
    top = d.topology
    # the numeric model's states: without the condensed massless coordinates,
    # and without a velocity for a first-order one
    states = model.states if model is not None else d.states
    s = Section("2. Derivation")
    s.text("Lagrangian with multipliers, and Lagrange's equations "
           "d/dt dL/dq' - dL/dq + dD/dq' = Q for every coordinate:")
    s.math((_L, d.lagrangian))
    for c, e in zip(top.coordinates, d.equations):
        s.math((e, 0), tag=c.symbol)
    if d.dependent_solution:
        s.text("Constraints solved for the dependent coordinates:")
        for q, g in d.dependent_solution.items():
            s.math((q, g))
    if d.multipliers:
        s.text("Multipliers, recovered from the dependent coordinates' equations:")
        for lam, v in d.multipliers.items():
            s.math((lam, v))
    s.text("Multiplier-free equations, projected onto the independent coordinates:")
    for name, e in zip(top.independent, d.reduced):
        s.math((e, 0), tag=top.coordinate(name).symbol)
    s.text("Second-order model M q'' + C q' + K q = F u (u: all inputs):")
    s.math((_M, d.mass), (_C, d.damping), (_K, d.stiffness), (_F, d.forcing))
    s.text(f"Augmented state x = [{', '.join(states)}], input u = [{', '.join(d.inputs)}], "
           f"output y = [{', '.join(d.outputs)}]"
           + ("; the model is linear, so this is exact." if d.linear
              else "; linearised about the origin."))
    if d.A is not None:
        s.math((_A, d.A))
        s.math((_B, d.B), (_C, d.C))
    else:
        s.text(d.symbolic_note if d.symbolic_note else
               "The model is too large for a symbolic state space; it is formed numerically.")
    if d.numerators is not None:
        s.text(f"Transfer matrix from [{', '.join(d.all_inputs)}] to "
               f"[{', '.join(d.coordinates)}], over the common denominator:")
        s.math((_G, sp.MatMul(1 / _DELTA, sp.ImmutableMatrix(d.numerators), evaluate=False)))
        s.math((_DELTA, d.denominator))
    return s


def _checks_section(results) -> Section:
    s = Section("3. Checks against the reference equations")
    if not results:
        s.text("The topology file carries no reference equations.")
        return s
    s.text("Each printed equation is compared symbolically (difference on the model's "
           "trajectories), dimensionally, and numerically at the file's parameters. "
           "An erratum is a disagreement recorded in the file with its reason.")
    rows = []
    for r in results:
        agrees = r.status is Status.AGREES
        rows.append((r.name, r.status.value, r.printed, "" if agrees else r.derived,
                     "; ".join(e.dimensions for e in r.evidence), f"{r.relative:.2e}",
                     r.erratum or ""))
    s.table(["name", "status", "printed", "derived", "dimensions", "numeric rel. diff",
             "erratum"], rows)
    return s


def _frf_section(d: Derivation, model, figures) -> Section:
    from .frf import figure, frequency_response

    s = Section("4. Frequency responses")
    fr = frequency_response(model)
    figures["frf"] = figure([(fr, d.topology)], f"{d.topology.name}: frequency responses")
    s.figure("frf", "Bode plots of every input to every coordinate (collocated responses "
                    "as velocities, as in the paper's Figs. 5 and 7).")
    s.table(["response", "resonances (Hz, damping)", "antiresonances (Hz, damping)"],
            [(f"{r.output}/{r.input}",
              ", ".join(f"{m.frequency_hz:.4g} ({m.damping:.3g})" for m in r.resonances) or "-",
              ", ".join(f"{m.frequency_hz:.4g} ({m.damping:.3g})" for m in r.antiresonances)
              or "-") for r in fr.responses])
    return s


def _observer_section(designs) -> Section:
    kf, efo, spec = designs.kalman, designs.efo, designs.spec
    s = Section("5. Observer design")
    s.text(f"Sample time {kf.sample_time:g} s. Measurement noise from the encoders' "
           f"quantisation (q^2/12): "
           + ", ".join(f"{k}: step {v:.4g}" for k, v in spec.sensor_steps.items())
           + ". Estimated inputs as random walks: "
           + ", ".join(f"{k}: {v:g}/s" for k, v in spec.random_walk.items()) + ".")
    s.text("Kalman filter, filtered (current-estimate) gain L = P C' (C P C' + R)^-1; "
           "the predictor gain is Ad L.")
    for note in kf.notes:   # what the Kalman filter's model leaves out, and why
        s.text(f"The Kalman filter's model: {note}.")
    s.table(["state"] + list(designs.model.outputs),
            [(name, *(f"{v:.6g}" for v in row)) for name, row in
             zip(kf.states or designs.model.states, kf.M)])
    s.text("KF error-dynamics poles |z|: "
           + ", ".join(f"{abs(p):.4f}" for p in sorted(kf.poles, key=abs, reverse=True)))
    _ekf_text(s, designs)
    if efo is None:
        s.text(f"No EFO for these sensors: {designs.omitted['efo']}. Only the Kalman "
               "filter is generated.")
        return s
    s.text(f"EFO: Q filter of order {efo.order} at {efo.cutoff_hz:g} Hz, Tustin; inverse "
           "model u_e = sum_k P_k s^k y, coefficients per measured signal:")
    s.table(["power of s"] + list(designs.model.outputs),
            [(f"s^{k}", *(f"{v:.6g}" for v in efo.operator[k][0])) for k in range(3)])
    s.text("EFO poles |z|: " + ", ".join(f"{abs(p):.4f}" for p in efo.poles))
    return s


def _ekf_text(s: Section, designs) -> None:
    """The extended Kalman filter of a nonlinear model, or why there is none."""
    e = designs.ekf
    if e is None:
        if "ekf" in designs.omitted:
            s.text(f"No extended Kalman filter: {designs.omitted['ekf']}.")
        return
    start = ", ".join(f"{name} = {v:.6g}" for name, v in zip(e.states, e.x0) if v) or "the origin"
    s.text(f"Extended Kalman filter on the nonlinear model, in absolute values: RK4 with "
           f"{e.substeps} sub-step(s) per sample (fastest mode at the start "
           f"{e.fastest_hz:.4g} Hz), Jacobians by CasADi's algorithmic differentiation, the "
           "file's process noise for the full model and the Kalman filter's measurement "
           "noise, scalar updates in "
           f"Joseph form. It starts at {start} at rest with the steady covariance of the "
           "filter linearised there; its standard deviations:")
    s.table(["state", "start", "standard deviation"],
            [(name, f"{x:.6g}", f"{np.sqrt(p):.4g}")
             for name, x, p in zip(e.states, e.x0, np.diag(e.P0))])


def _estimate_columns(unit, suffix="", present=None):
    """Column titles of the estimates (``present``: the names that exist, default all)."""
    from .estimates import Estimates

    return [f"{label}{suffix} [{unit}]" for name, label in Estimates.LABELS.items()
            if present is None or name in present]


def _estimate_cells(values):
    return [f"{v:.3f}" for _, v in values.present()]


def _simulation_section(act, figures) -> Section:
    from .simulate import default_cases, figure, simulate

    designs = act.observers
    control = act.topology.control
    named = control is not None and control.stage is not None
    cases = default_cases(designs, named)
    s = Section("6. Simulation of the paper's study" if named else "6. Simulation")
    s.text("; ".join(f"{c.name}: {c.describe(designs.model)}" for c in cases.values()) + ".")
    results = {name: simulate(designs, designs.model, case, derivation=act.derivation)
               for name, case in cases.items()}
    figures["simulation"] = figure(results, f"observers and plant: {designs.model.name}")
    s.figure("simulation", "Estimates and errors (grey: settling time excluded from the RMS).")
    first = next(iter(results.values()))
    present = [name for name, _ in first.rms.present()]
    s.text(f"Plant: {first.integration}.")
    if designs.efo is None:
        s.text(f"No EFO estimate: {designs.omitted['efo']}.")
    unit = act.topology.unit_text(act.model.estimated[0])
    ekf = first.ekf is not None
    s.table(["case"] + _estimate_columns(unit, " RMS", present) + [f"EKF RMS [{unit}]"] * ekf,
            [(c, *_estimate_cells(r.rms), *([f"{r.ekf_rms:.3f}"] if ekf else []))
             for c, r in results.items()])
    for c, r in results.items():
        if r.swing:
            s.text(f"{c}: largest swing from the operating point: " + ", ".join(
                f"{name} {v:.3g} {act.topology.unit_text(name)}" for name, v in r.swing.items()))
    return s


_GAIN_NAMES = {"kp": "feedback gain k_p", "kd": "derivative gain k_d [s]",
               "tau_d": "derivative filter tau_d [s]", "wc": "loop bandwidth w_c [rad/s]",
               "zeta_c": "loop damping zeta_c", "wf": "feedforward low-pass w_f [rad/s]",
               "wq": "disturbance observer Q filter w_q [rad/s]",
               "wd": "impedance differentiator w_d [rad/s]"}


def _control_section(act, figures) -> Section:
    from .profiles import profile, profile_names
    from .stage import figure, simulate_stage

    model, designs, ctl = act.model, act.observers, act.controller
    stage = act.topology.control.stage if act.topology.control is not None else None
    s = Section("7. Force and impedance control"
                + (f" of the {stage.name.upper()} stage" if stage is not None else ""))
    if ctl is None:
        s.text(f"This topology has no controller: {act.controller_note}")
        return s
    axes = (f"The {len(ctl.axes)} axes of the stage ({stage.description or stage.name}) are "
            "independent instances of the topology" if stage is not None and len(ctl.axes) > 1
            else "One axis, the topology itself, is simulated")
    s.text("Inner spring-force loop (feedforward, feedback, disturbance observer on a "
           "nominal model) and the outer impedance law F_r = M_g x_l'' + B_g x_l' + K_g x_l. "
           f"{axes}; every mode's closed loop is checked for stability before it is simulated.")
    u = ctl.units
    origin = ("scaled from the plant (no [control.impedance] table)" if ctl.scaled
              else "from the topology file's [control.impedance] tables")
    s.text(f"Impedance targets, {origin}, in {u.mass}, {u.damping} and {u.stiffness}:")
    s.table(["mode", f"M_g [{u.mass}]", f"B_g [{u.damping}]", f"K_g [{u.stiffness}]"],
            [(f"impedance-{t.name}", f"{t.mass:.6g}", f"{t.damping:.6g}", f"{t.stiffness:.6g}")
             for t in ctl.impedances])
    n = ctl.nominal
    s.text(f"The controller drives {ctl.command} and controls the static estimate of "
           f"{ctl.force}; the load coordinate is {ctl.load}. Nominal model P_n(s) = "
           f"K_n w_n^2/(s^2 + 2 zeta_n w_n s + w_n^2) with K_n = {n.gain:.6g}, "
           f"w_n = {n.wn / (2 * math.pi):.4g} Hz, zeta_n = {n.zeta:.3g}.")
    s.table(["design value", "value"],
            [(_GAIN_NAMES[k], f"{v:.6g}") for k, v in sorted(asdict(ctl.gains).items())]
            + [(f"load mass (uncompensated) [{u.mass}]", f"{ctl.load_mass:.6g}"),
               (f"load damping (uncompensated) [{u.damping}]", f"{ctl.load_damping:.6g}")])
    rows = []
    available = profile_names(ctl)
    push = "push" if "push" in available else "paper-1"
    stepping = "stepping" if "stepping" in available else "paper-1"
    impedances = [f"impedance-{t.name}" for t in ctl.impedances]
    shown = {"zero-force", impedances[len(impedances) // 2]}
    for name, profile_name in [("zero-force", push)] + [(m, stepping) for m in impedances]:
        result = simulate_stage(designs, ctl, model, ctl.mode(name), profile(profile_name, ctl))
        if name in shown:
            key = f"control_{name.replace('-', '_')}"
            figures[key] = figure(result, f"{model.name}: {name}, {profile_name}")
            s.figure(key, f"{name} control, {profile_name} profile: true and estimated "
                          "external force per axis.")
        for axis, r in result.items():
            rows.append((name, profile_name, axis, *_estimate_cells(r.rms)))
    s.table(["mode", "profile", "axis"] + _estimate_columns(act.topology.unit_text(act.model.estimated[0]), " RMS"), rows)
    return s


def _generated_section(act) -> Section:
    s = Section("8. Generated files")
    s.text(f"Written by `rfsea-gen generate {act.topology.path}` (under generated/ by "
           "default).")
    s.table(["file", "bytes"], [(f"generated/{name}", len(text.encode("utf-8")))
                                for name, text in sorted(act.render().items())])
    return s


def build_report(actuator, progress=None) -> Report:
    """Every stage's results for one topology, in reading order.

    Parameters
    ----------
    actuator : Actuator
        From :func:`rfsea_gen.load`.
    progress : callable, optional
        Called with a short message (``[k/n] step``) before each step; by
        default nothing is printed.

    Examples
    --------
    >>> report = build_report(rfsea_gen.load("derive/rfsea.toml"))  # doctest: +SKIP
    >>> html = to_html(report)                                       # doctest: +SKIP
    """
    act = actuator
    d, designs = act.derivation, act.observers
    figures: dict = {}
    steps = [("topology", lambda: _topology_section(d)),
             ("derivation", lambda: _derivation_section(d, act.model)),
             ("checks", lambda: _checks_section(act.checks())),
             ("frequency responses", lambda: _frf_section(d, act.model, figures)),
             ("observers", lambda: _observer_section(designs)),
             ("simulation", lambda: _simulation_section(act, figures)),
             ("control", lambda: _control_section(act, figures)),
             ("generated files", lambda: _generated_section(act))]
    sections = []
    for k, (label, make) in enumerate(steps, 1):
        if progress is not None:
            progress(f"[{k}/{len(steps)}] {label}")
        sections.append(make())
    return Report(f"rfsea-gen report: {act.name}", sections, figures, _dotted(act.topology))


def report_files(report: Report, out) -> dict:
    """Every file of the report under directory ``out``: path -> text or bytes
    (``report.html``, ``report.md`` and each figure as PNG and SVG)."""
    from pathlib import Path

    from .emit import figure_bytes

    out = Path(out)
    files = {out / f"{name}{suffix}": figure_bytes(fig, suffix)
             for name, fig in report.figures.items() for suffix in (".png", ".svg")}
    markdown, page = PAGES
    files[out / markdown] = to_markdown(report)
    files[out / page] = to_html(report)
    return files


# --------------------------------------------------------------------------- printing


def _latex(report: Report):
    """Formula -> LaTeX, velocities and accelerations as dotted symbols."""
    names = {s: rf"\{'d' * (n - 1)}dot{{{sp.latex(base)}}}"
             for s, (base, n) in report.dotted.items()}

    def tex(x):
        return sp.latex(x, symbol_names=names)

    def formula(f: Formula) -> str:
        text = r",\ ".join(" = ".join(map(tex, chain)) for chain in f.chains)
        return _checked_tex(text if f.tag is None else rf"{text} \quad ({tex(f.tag)})")
    return formula


@functools.cache
def _sympy_tex_commands() -> frozenset:
    """Every TeX command sympy prints for the formulas of a report: layout,
    functions, and what it makes of identifiers (Greek letters, modifiers such
    as ``xhat``); none of them can link, load, style or define anything."""
    latex = importlib.import_module("sympy.printing.latex")
    letters = set(latex.greek_letters_set) | set(latex.other_symbols)
    names = letters | {n.capitalize() for n in letters} | {f"x{m}" for m in latex.modifier_dict}
    names |= {"varepsilon", "vartheta", "varphi", "varrho", "varsigma", "varpi", "varkappa"}
    from_names = {c for n in names for c in _TEX_COMMAND.findall(sp.latex(sp.Symbol(n)))
                  if c.isalpha()}
    layout = {"frac", "sqrt", "left", "right", "begin", "end", "cdot", "quad", "qquad",
              "operatorname", "mathrm", "mathit", "mathbf", "infty", "exp", "log", "ln",
              "langle", "rangle", "times", "dot", "ddot", "partial", "pi", "e", "lim"}
    return frozenset(from_names | layout | set(latex.accepted_latex_functions))


# a command's name, or the one character after a backslash (\\\\ ends a matrix row)
_TEX_COMMAND = re.compile(r"\\([A-Za-z]+|.)", re.S)


def _checked_tex(text: str) -> str:
    """``text`` (sympy's LaTeX) when every command in it is one sympy prints for
    formulas; a report's formulas are made of sympy objects and identifiers,
    so anything else (``\\href``, ``\\url``, ``\\htmlClass`` ...) is a bug,
    refused before a math renderer sees it."""
    commands = {c for c in _TEX_COMMAND.findall(text) if c.isalpha()}
    unexpected = commands - _sympy_tex_commands()
    if unexpected:
        raise ValueError(f"unexpected TeX command(s) {sorted(unexpected)} in a formula")
    return text


class _MathML(MathMLPresentationPrinter):
    """sympy's presentation MathML of a :class:`Formula` as one ``<math>``
    element: velocities and accelerations dotted (``<mover>``),
    undefined functions under their own names (sympy lower-cases them), and
    every node checked before it is printed: sympy writes token text
    unescaped, so the text is escaped here, and only layout elements and
    attributes pass (nothing that can link, load or run)."""

    ELEMENTS = frozenset("math mrow mi mn mo mspace msub msup msubsup mfrac msqrt mroot "
                         "mover munder munderover mtable mtr mtd menclose".split())
    ATTRIBUTES = frozenset({"display", "mathvariant", "linethickness", "bevelled",
                            "notation", "width", "separator"})
    _BARE_AMPERSAND = re.compile(r"&(?!#x[0-9A-Fa-f]+;|#[0-9]+;|[A-Za-z][A-Za-z0-9]*;)")

    def __init__(self, dotted):
        super().__init__()
        self._dotted = dotted

    def _node(self, tag, text=None, **attributes):
        node = self.dom.createElement(tag)
        for name, value in attributes.items():
            node.setAttribute(name, value)
        if text is not None:
            node.appendChild(self.dom.createTextNode(text))
        return node

    def _print_Symbol(self, sym, style="plain"):
        if sym not in self._dotted:
            return super()._print_Symbol(sym, style)
        base, dots = self._dotted[sym]
        printed = super()._print_Symbol(base, style)
        # the dots go over the letter, not over its subscript; as an over-script, not an
        # accent, which a browser without a math font draws into tall letters (theta)
        letter = printed if printed.tagName == "mi" else printed.firstChild
        over = self._node("mover")
        if letter is not printed:
            printed.replaceChild(over, letter)
        over.appendChild(letter)
        over.appendChild(self._node("mo", "\u02d9" if dots == 1 else "\u00a8"))
        return over if letter is printed else printed

    def _print_AppliedUndef(self, e):
        row = self._node("mrow")
        row.appendChild(self._print(sp.Symbol(e.func.__name__)))
        row.appendChild(self._paren_comma_separated(*e.args))
        return row

    def _checked(self, node):
        if node.nodeType == node.TEXT_NODE:
            node.data = (self._BARE_AMPERSAND.sub("&amp;", node.data)
                         .replace("<", "&lt;").replace(">", "&gt;"))
            if node.data == "-" and node.parentNode.tagName == "mo":
                node.data = "&#x2212;"   # a minus sign, not a hyphen
            return
        if node.nodeType != node.ELEMENT_NODE or node.tagName not in self.ELEMENTS \
                or not set(node.attributes.keys()) <= self.ATTRIBUTES:
            raise ValueError(f"unexpected MathML node {node.toxml()[:80]!r}")
        for child in node.childNodes:
            self._checked(child)

    def formula(self, f: Formula) -> str:
        row = self._node("mrow")
        for i, chain in enumerate(f.chains):
            if i:
                row.appendChild(self._node("mo", ",", separator="true"))
                row.appendChild(self._node("mspace", width="1em"))
            for j, x in enumerate(chain):
                if j:
                    row.appendChild(self._node("mo", "="))
                row.appendChild(self._print(x))
        if f.tag is not None:
            row.appendChild(self._node("mspace", width="2em"))
            row.appendChild(self._paren_comma_separated(f.tag))
        math = self._node("math", display="block")
        math.appendChild(row)
        self._checked(math)
        return math.toxml().encode("ascii", "xmlcharrefreplace").decode("ascii")


# escaped wherever they are: links, images, HTML, entities, code, emphasis, strikethrough,
# math ($), a table cell's end
_MD_INLINE = re.compile(r"([\\`*\[\]<>|$&~!])")
# escaped where they would start something: emphasis by underscores (not inside a
# name such as x_l), a URL scheme (http:, javascript:, mailto:), a www. autolink
_MD_CONTEXT = re.compile(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])|(?<=[A-Za-z0-9.+-]):(?=\S)"
                         r"|(?<=\bwww)\.", re.IGNORECASE)
_MD_BLOCK_START = re.compile(r"[#>+=~_-]|\d+[.)]")


def _md(text: str) -> str:
    """Text as inline Markdown that prints as itself, on one line: nothing in
    it can open a link (nor an autolink), an image, HTML, an entity, code,
    emphasis or math, or end a table cell."""
    text = _MD_INLINE.sub(r"\\\1", " ".join(str(text).split()))
    text = _MD_CONTEXT.sub(lambda m: "\\" + m.group(0), text)
    # e-mail and @mention autolinks are found in the rendered text, where an escape
    # is gone: an invisible word joiner after the @ keeps them from forming
    return text.replace("@", "@\u2060")


def _md_paragraph(text: str) -> str:
    """:func:`_md`, and a paragraph that cannot start as a heading, list,
    quote, rule or fence."""
    text = _md(text)
    start = _MD_BLOCK_START.match(text)
    return text if start is None else f"{text[:start.end() - 1]}\\{text[start.end() - 1:]}"


def to_markdown(report: Report) -> str:
    latex = _latex(report)
    out = [f"# {_md(report.title)}", ""]
    for section in report.sections:
        out += [f"## {_md(section.title)}", ""]
        for kind, content in section.blocks:
            if kind == "text":
                out += [_md_paragraph(content), ""]
            elif kind == "math":
                out += ["$$", latex(content), "$$", ""]
            elif kind == "table":
                header, rows = content
                out.append("| " + " | ".join(map(_md, header)) + " |")
                out.append("|" + "---|" * len(header))
                out += ["| " + " | ".join(map(_md, row)) + " |" for row in rows]
                out.append("")
            else:
                name, caption = content
                out += [f"![{_md(caption)}]({name}.png)", "",
                        f"*{_md(caption)}* ([SVG]({name}.svg))", ""]
    return "\n".join(out)


def _png(fig) -> str:
    from .emit import figure_bytes

    return base64.b64encode(figure_bytes(fig, ".png")).decode("ascii")


_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45;
color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px
solid #bbb;padding:0.25em 0.5em;vertical-align:top}th{background:#eee}.math{overflow-x:auto;
background:#f8f8f8;padding:0.4em}img{max-width:100%}.agrees{color:#060}.erratum{color:#a60}
.disagrees{color:#b00}"""

#: The page fetches nothing: figures are data: URLs, the style is inline.
CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; base-uri 'none'; "
       "form-action 'none'")


def to_html(report: Report) -> str:
    e = html.escape
    mathml = _MathML(report.dotted)
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f'<meta http-equiv="Content-Security-Policy" content="{CSP}">',
           f"<title>{e(report.title)}</title><style>{_STYLE}</style></head><body>",
           f"<h1>{e(report.title)}</h1>"]
    for section in report.sections:
        out.append(f"<h2>{e(section.title)}</h2>")
        for kind, content in section.blocks:
            if kind == "text":
                out.append(f"<p>{e(content)}</p>")
            elif kind == "math":
                out.append(f'<div class="math">{mathml.formula(content)}</div>')
            elif kind == "table":
                header, rows = content
                out.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in header) + "</tr>")
                for row in rows:
                    out.append("<tr>" + "".join(
                        f'<td class="{e(c)}">{e(c)}</td>' if c in ("agrees", "erratum",
                                                                   "disagrees")
                        else f"<td>{e(c)}</td>" for c in row) + "</tr>")
                out.append("</table>")
            else:
                name, caption = content
                out.append(f'<figure><img alt="{e(caption)}" src="data:image/png;base64,'
                           f'{_png(report.figures[name])}"><figcaption>{e(caption)}'
                           "</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
