"""CasADi functions built from the derived expressions: the numeric reference.

The continuous dynamics come straight from the reduced equations of motion
(translated node by node from sympy to CasADi, never through text), so
they hold for nonlinear topologies too. The discrete step and the observer
steps are built from the designs. The generated Python and C are tested
against them; a simulation of a nonlinear plant integrates :func:`dynamics`
(:class:`~rfsea_gen.plant.NonlinearPlant`), a linear plant is integrated
directly with numpy and scipy.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import sympy as sp

from .lagrange import Derivation
from .observers import Designs

__all__ = ["to_casadi", "dynamics", "outputs", "signals", "Functions", "build_functions"]

_UNARY = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
          sp.tanh: ca.tanh, sp.Abs: ca.fabs, sp.sign: ca.sign}


def to_casadi(expression: sp.Expr, symbols: dict):
    """Translate a sympy expression into CasADi, symbol by symbol.

    Parameters
    ----------
    expression : sympy.Expr
    symbols : dict
        sympy.Symbol -> CasADi expression (``SX``/``MX``) or number.
    """
    def walk(e):
        if e.is_Symbol:
            if e not in symbols:
                raise KeyError(f"no CasADi value for symbol {e}")
            return symbols[e]
        if e.is_Number:
            return float(e)
        if e.is_Add:
            out = walk(e.args[0])
            for a in e.args[1:]:
                out = out + walk(a)
            return out
        if e.is_Mul:
            out = walk(e.args[0])
            for a in e.args[1:]:
                out = out * walk(a)
            return out
        if e.is_Pow:
            base, exponent = e.args
            if exponent == sp.Rational(1, 2):
                return ca.sqrt(walk(base))
            if exponent.is_Integer and exponent < 0:
                return 1 / ca.power(walk(base), float(-exponent)) if exponent != -1 \
                    else 1 / walk(base)
            return ca.power(walk(base), walk(exponent))
        if e.func in _UNARY:
            return _UNARY[e.func](walk(e.args[0]))
        raise TypeError(f"cannot translate {e.func.__name__} to CasADi")
    return walk(sp.sympify(expression))


def _symbols(d: Derivation):
    """CasADi symbols for states, known inputs and parameters, with the sympy map."""
    top = d.topology
    independent = d.independent_coordinates
    x = ca.SX.sym("x", len(d.states))
    u = ca.SX.sym("u", len(d.inputs))
    p = ca.SX.sym("p", len(top.parameters))
    n = len(independent)
    mapping = {}
    for k, c in enumerate(independent):
        mapping[c.symbol], mapping[c.velocity] = x[k], x[n + k]
    inputs = {i.name: i.symbol for i in top.inputs}
    for k, name in enumerate(d.estimated):
        mapping[inputs[name]] = x[2 * n + k]
    for k, name in enumerate(d.inputs):
        mapping[inputs[name]] = u[k]
    for k, par in enumerate(top.parameters):
        mapping[par.symbol] = p[k]
    return x, u, p, mapping, independent


def dynamics(d: Derivation) -> ca.Function:
    """``f(x, u, p) -> x'``: the (possibly nonlinear) augmented dynamics.

    Raises
    ------
    ValueError
        For a model with massless coordinates: its accelerations are not
        defined (the numeric :class:`~rfsea_gen.model.Model` condenses them).
    """
    from .model import massless_coordinates

    massless = massless_coordinates(d)
    if massless:
        names = ", ".join(d.independent_coordinates[i].name for i in massless)
        raise ValueError(f"({names}) have no inertia: the reference dynamics need every "
                         "coordinate's acceleration; use the condensed numeric model")
    x, u, p, mapping, independent = _symbols(d)
    mass, rest = d.acceleration_form()
    n = len(independent)
    M = ca.vertcat(*[ca.horzcat(*[to_casadi(mass[i, j], mapping) for j in range(n)])
                     for i in range(n)])
    r = ca.vertcat(*[to_casadi(-rest[i], mapping) for i in range(n)])
    accelerations = ca.solve(M, r)
    xdot = ca.vertcat(x[n:2 * n], accelerations, ca.SX.zeros(len(d.estimated)))
    return ca.Function("f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])


def outputs(d: Derivation) -> ca.Function:
    """``h(x, p) -> y``: the measured signals (dependent coordinates through the
    constraints, ``[outputs]`` through their expressions)."""
    return signals(d, d.outputs)


def signals(d: Derivation, names) -> ca.Function:
    """``h(x, p) -> y``: the coordinates or ``[outputs]`` entries ``names`` (a
    plant read by another model's sensors)."""
    x, _, p, mapping, _ = _symbols(d)
    values = [to_casadi(d.measured_expression(name), mapping) for name in names]
    return ca.Function("h", [x, p], [ca.vertcat(*values)], ["x", "p"], ["y"])


@dataclass(frozen=True)
class Functions:
    """Numeric reference functions at one set of parameter values."""

    f: ca.Function            # (x, u) -> x'
    h: ca.Function            # (x) -> y
    step: ca.Function         # (x, u) -> x[k+1], exact for a linear model (zero-order hold)
    kf_update: ca.Function    # (x, y) -> (x[k|k], estimate)
    kf_predict: ca.Function   # (x, u) -> x[k+1|k]
    kf_step: ca.Function      # (x, u, y) -> (x[k+1|k], estimate)
    efo_step: ca.Function | None   # (xi, y) -> (xi[k+1], estimate); None without an EFO


def build_functions(d: Derivation, designs: Designs) -> Functions:
    """CasADi reference functions for the model and both observers."""
    values = [p.value for p in d.topology.parameters]
    f_sym, h_sym = dynamics(d), outputs(d)
    x = ca.SX.sym("x", len(d.states))
    u = ca.SX.sym("u", len(d.inputs))
    y = ca.SX.sym("y", len(d.outputs))
    f = ca.Function("f", [x, u], [f_sym(x, u, values)], ["x", "u"], ["xdot"])
    h = ca.Function("h", [x], [h_sym(x, values)], ["x"], ["y"])
    kf, efo = designs.kalman, designs.efo
    Ad, Bd, C, M = (ca.DM(a) for a in (kf.Ad, kf.Bd, kf.C, kf.M))
    # the Kalman filter's state: the observer model's, which a reduction may
    # have made smaller than the derivation's
    x = ca.SX.sym("x", kf.Ad.shape[0])
    step = ca.Function("step", [x, u], [Ad @ x + Bd @ u], ["x", "u"], ["x_next"])
    n_e = len(d.estimated)
    xf = x + M @ (y - C @ x)
    update = ca.Function("kf_update", [x, y], [xf, xf[-n_e:]], ["x", "y"], ["x_filtered", "estimate"])
    predict = ca.Function("kf_predict", [x, u], [Ad @ x + Bd @ u], ["x", "u"], ["x_next"])
    kf_step = ca.Function("kf_step", [x, u, y], [Ad @ xf + Bd @ u, xf[-n_e:]],
                          ["x", "u", "y"], ["x_next", "estimate"])
    if efo is None:
        return Functions(f, h, step, update, predict, kf_step, None)
    n_y, order = len(d.outputs), efo.order
    xi = ca.SX.sym("xi", n_y * order)
    blocks = [xi[j * order:(j + 1) * order] for j in range(n_y)]
    estimate = sum((ca.DM(efo.G[:, j, :]) @ blocks[j] + ca.DM(efo.H[:, j]) * y[j]
                    for j in range(n_y)), ca.DM.zeros(n_e))
    nxt = ca.vertcat(*[ca.DM(efo.Af) @ blocks[j] + ca.DM(efo.bf) * y[j] for j in range(n_y)])
    efo_step = ca.Function("efo_step", [xi, y], [nxt, estimate], ["xi", "y"],
                           ["xi_next", "estimate"])
    return Functions(f, h, step, update, predict, kf_step, efo_step)
