"""Build the template context: everything the templates print, already printed.

``context`` turns a topology's derivation, observer designs and controller
into one plain dict of strings, numbers, lists and dicts, keys sorted: the
constant matrices unrolled into rows of nonzero terms (each with its
addition order), every number printed by :mod:`rfsea_gen.printing`. The
templates only lay it out. ``<name>_context.json`` is not this dict but the
document of :mod:`rfsea_gen.interop` (numbers as JSON numbers), carried
under the key ``interop``; it holds the rest of the context, as it is, in its
``"context"`` field.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import __version__
from .control import header_text
from .interop import document
from .observers import Designs
from .printing import (add_trees, comment_text, linear_text, literal, literal_single,
                       matrix_literals, terms)
from .topology import DEFAULT_LIMIT_COUNTS

__all__ = ["context", "kalman_rest", "efo_rest", "state_bounds", "ekf_bounds", "BOUND_MARGIN"]

#: The state bounds of the generated filters are this many times the largest
#: state that measurements within their sensor limits can drive them to.
BOUND_MARGIN = 8.0
#: Bounds are no larger than this, so the float build holds their squares (the
#: generated code compares x * x with the square of the bound).
_LARGEST_BOUND = 1e19
#: The largest float: a product of squared bounds beyond it is infinite in float.
_FLOAT_MAX = float(np.finfo(np.float32).max)
#: Coefficients this far below the largest of their row (each measurement
#: weighted by its sensor step) are the rounding noise of exact zeros.
_NOISE = 1e-9


def context(designs: Designs, derivation, controller=None, integer=None) -> dict:
    """The template context: everything the templates print, already printed.

    ``controller`` is the :class:`~rfsea_gen.control.ControllerDesign`, or
    None for a topology without one (the context then has no ``control``).
    ``integer`` is the integer-only header's context
    (:func:`rfsea_gen.fixed.fixed_context`), under ``q``; None leaves it out.
    The topology is ``derivation.topology``. The key ``interop`` holds the
    context JSON's document (:func:`rfsea_gen.interop.document`), the only
    part with numbers as numbers, for ``templates/context.json.j2`` alone.
    """
    topology = derivation.topology
    m, kf = designs.model, designs.kalman
    n_x = kf.Ad.shape[0]
    n_e = len(m.estimated)
    AM = kf.Ad @ kf.M
    estimate_index = list(range(n_x - n_e, n_x))
    units = {k: comment_text(v) for k, v in m.units.items()}
    # the Kalman filter's states: the observer model's, which a reduction may
    # have made fewer than the derivation's
    states = kf.states or m.states
    state_units = [comment_text(u) for u in (kf.state_units or derivation.state_units)]
    steps, limits = _sensor_scales(designs)
    rest = kalman_rest(kf, steps)
    kf_bound, _ = state_bounds(designs)
    ctx = {
        "generator": f"rfsea-gen {__version__}",
        "name": topology.name,
        "prefix": topology.name,
        "PREFIX": topology.name.upper(),
        "description": comment_text(topology.description),
        "source": comment_text(Path(topology.path).name),
        "source_sha256": topology.source_sha256,
        "linear": derivation.linear,
        # "linear, exact" or "nonlinear, linearised about ..." (and what holds it)
        "linearisation": comment_text(_model_text(derivation)),
        # the point the linear observers work about: None at the origin
        "point": _point_context(derivation),
        "sample_time": literal(kf.sample_time),
        "sample_rate_hz": literal(1.0 / kf.sample_time),
        "bound_margin": f"{BOUND_MARGIN:g}",
        "states": [{"name": s, "index": i, "unit": u}
                   for i, (s, u) in enumerate(zip(states, state_units))],
        # which observers exist, why one is left out, what the KF's model leaves out
        "observers": list(designs.observers),
        "omitted": {k: comment_text(v) for k, v in designs.omitted.items()},
        "kf_notes": [comment_text(n) for n in kf.notes],
        "inputs": [{"name": u, "index": i, "unit": units[u]} for i, u in enumerate(m.inputs)],
        "outputs": [{"name": y, "index": j, "unit": units[y],
                     "step": literal(designs.spec.sensor_steps[y]), "limit": _both(limits[j]),
                     "overflow": _overflow_weight(limits[j])}
                    for j, y in enumerate(m.outputs)],
        "estimated": [{"name": e, "index": k, "state": estimate_index[k], "unit": units[e],
                       "random_walk": _predicts_itself(kf, estimate_index[k])}
                      for k, e in enumerate(m.estimated)],
        "parameters": [{"name": p.name, "value": literal(p.value), "unit": comment_text(p.unit_text)}
                       for p in topology.parameters],
        "kf": {
            "n": n_x,
            "Ad": matrix_literals(kf.Ad), "Bd": matrix_literals(kf.Bd), "C": matrix_literals(kf.C),
            "M": matrix_literals(kf.M), "AM": matrix_literals(AM), "Qd": matrix_literals(kf.Qd), "R": matrix_literals(kf.R),
            "innovation": [{"index": j, "name": y, "terms": terms(kf.C[j], "state")}
                           for j, y in enumerate(m.outputs)],
            "correct": [{"index": i, "terms": terms(kf.M[i], "innovation")}
                       for i in range(n_x)],
            "propagate": [{"index": i, "terms": terms(kf.Ad[i], "state")
                         + terms(kf.Bd[i], "input", m.inputs)} for i in range(n_x)],
            "fused": [{"index": i, "terms": terms(kf.Ad[i], "state")
                      + terms(AM[i], "innovation") + terms(kf.Bd[i], "input", m.inputs)}
                     for i in range(n_x)],
            "spectral_radius": literal(float(np.max(np.abs(kf.poles)))),
            # init_from: x[k|k-1] = REST y, the filter's fixed point for constant y, u = 0
            "REST": matrix_literals(rest),
            "rest": [{"index": i, "terms": terms(rest[i], "measured", m.outputs)}
                     for i in range(n_x)],
            "bound": [_both(b) for b in kf_bound],
            "bound_square": [_both(b * b) for b in kf_bound],
            "overflow": [_overflow_weight(b) for b in kf_bound],
        },
        "efo": _efo_context(designs, steps),
        "ekf": _ekf_context(designs, derivation),
    }
    # the runtime form of the KF reads these from a struct (rfsea_gen.gains)
    from .gains import gains_context, kalman_gains
    ctx["kf_gains"] = gains_context(kalman_gains(designs, topology))
    add_trees(ctx["kf"])
    # the fused rows a float build computes without the terms float cannot hold
    from .realise import add_single_rows
    add_single_rows(ctx["kf"], kf_bound, limits, kf.C, kf_bound < _LARGEST_BOUND)
    if ctx["efo"] is not None:
        add_trees(ctx["efo"])
    if controller is not None:
        ctx["control"] = _control_context(designs, controller)
    if integer is not None:
        ctx["q"] = integer
    # the build manifests list the headers, and version the library as the generator
    ctx["generator_version"] = __version__
    ctx["headers"] = sorted(f"{topology.name}_{kind}.h" for kind in
                            ["observer"] + ["control"] * (controller is not None)
                            + ["observer_q"] * (integer is not None))
    printed = _sorted(ctx)
    # what templates/context.json.j2 prints: the design as numbers, and this
    # context, as it is, under "context" (_sorted copies: nothing is shared)
    out = _sorted({**printed, "interop": document(designs, derivation, controller,
                                                  context=printed)})
    if controller is not None:
        # the controller comments' words (units, whose impedances): the topology
        # file's text, which the JSON carries as topology.units and control.impedances
        out["control_text"] = {k: comment_text(v) for k, v in header_text(controller).items()}
    return out


def _model_text(derivation) -> str:
    """What the observers' model is: exact, or linearised about which point."""
    text = derivation.linearisation
    if text == "linear":
        return "linear, exact"
    if derivation.operating_point:
        text += "; states, inputs and measurements are deviations from that point"
    return text


def _point_context(derivation) -> dict | None:
    """The operating point's samples and holding inputs, printed (None without an
    ``[model] operating_point``): the linear observers read deviations from them."""
    if not derivation.operating_point:
        return None
    from . import numeric
    from .plant import operating_state

    x, u = operating_state(derivation, augmented=True)
    values = [p.value for p in derivation.topology.parameters]
    y = np.asarray(numeric.outputs(derivation)(x, values), dtype=float).ravel()
    return {"outputs": [{"name": n, "value": _both(v)} for n, v in zip(derivation.outputs, y)],
            "inputs": [{"name": n, "value": _both(v)} for n, v in zip(derivation.inputs, u)]}


def _efo_context(designs: Designs, steps) -> dict | None:
    """The EFO, printed (None when the topology has none)."""
    m, efo = designs.model, designs.efo
    if efo is None:
        return None
    n_e = len(m.estimated)
    efo_r = efo_rest(efo)
    efo_static = _chop(np.einsum("kjn,n->kj", efo.G, efo_r) + efo.H, steps)
    _, efo_bound = state_bounds(designs)
    return {
        "order": efo.order,
        "cutoff_hz": literal(efo.cutoff_hz),
        "Af": matrix_literals(efo.Af), "bf": [literal(v) for v in efo.bf],
        "G": [matrix_literals(efo.G[k]) for k in range(n_e)],
        "H": matrix_literals(efo.H),
        # one Q filter per measured signal: xi[k+1] = Af xi[k] + bf y[k]
        "filter": [{"index": i, "terms": terms(efo.Af[i], "filter")
                    + terms([efo.bf[i]], "measured", ["y"])} for i in range(efo.order)],
        # estimate k = sum over signals j of G[k, j] xi_j + H[k, j] y_j
        "output": [{"index": k, "signals": [
            {"index": j, "name": y, "terms": terms(efo.G[k, j], "filter")
             + terms([efo.H[k, j]], "measured", [y])} for j, y in enumerate(m.outputs)]}
            for k in range(n_e)],
        "spectral_radius": literal(float(np.max(np.abs(efo.poles)))),
        # init_from: each Q filter at rest for its constant signal y, and the
        # estimate there (the static estimate)
        "REST": [literal(v) for v in efo_r],
        "rest": [{"index": i, "terms": terms([efo_r[i]], "measured", ["y"])}
                 for i in range(efo.order)],
        "rest_estimate": [{"index": k, "terms": terms(efo_static[k], "measured", m.outputs)}
                          for k in range(n_e)],
        "bound": [[_both(b) for b in row] for row in efo_bound],
        "bound_square": [[_both(b * b) for b in row] for row in efo_bound],
        "overflow": [[_overflow_weight(b) for b in row] for row in efo_bound],
        "STATIC": matrix_literals(efo_static),
    }


def ekf_bounds(designs: Designs) -> np.ndarray:
    """The largest ``|x - x0|`` the generated extended Kalman filter accepts, per
    state: ``BOUND_MARGIN`` times what samples within their limits drive the
    filter linearised at its start to (as :func:`state_bounds` for the KF)."""
    e = designs.ekf
    _, limits = _sensor_scales(designs)
    limits = limits + np.abs(e.y0)      # a sample's deviation from the start's
    gain = e.gain0
    phi = e.F0 @ (np.eye(e.n) - gain @ e.H0)
    bound = BOUND_MARGIN * _l1_gain(phi, e.F0 @ gain) @ limits
    return np.minimum(np.where(bound > 0, bound, _LARGEST_BOUND), _LARGEST_BOUND)


def _ekf_context(designs: Designs, derivation) -> dict | None:
    """The extended Kalman filter, printed: its programmes (CasADi's instructions)
    and constants (None for a model without one)."""
    from .ekf import pack, packed_pairs
    from .instructions import BINARY, INLINE, programme

    e = designs.ekf
    if e is None:
        return None
    bound = ekf_bounds(designs)
    pairs = packed_pairs(e.n)
    predict, update = programme(e.predict), programme(e.update)
    used = sorted({row[0] for prog in (predict, update) for row in prog["code"]} - INLINE)
    units = [comment_text(u) for u in e.state_units]
    start = ", ".join(f"{s} = {v:.6g} {u}" for s, v, u in zip(e.states, e.x0, units)
                      if v) or "every state zero"
    held = ", ".join(f"{name} = {v:.6g} {comment_text(designs.model.units.get(name, ''))}"
                     for name, v in zip(e.inputs, e.u0) if v)
    return {
        "n": e.n, "n_packed": len(pairs), "substeps": e.substeps,
        "fastest_hz": literal(e.fastest_hz), "estimate_state": e.estimate_index,
        "states": [{"name": s, "index": i, "unit": u}
                   for i, (s, u) in enumerate(zip(e.states, units))],
        "start_text": comment_text(start + (f"; held by {held}" if held else "")),
        "x0": [_both(v) for v in e.x0], "u0": [_both(v) for v in e.u0],
        "P0": [_both(v) for v in pack(e.P0)],
        "P0_matrix": matrix_literals(e.P0), "Qd": matrix_literals(e.Qd), "R": matrix_literals(e.R),
        "bound": [_both(b) for b in bound], "bound_square": [_both(b * b) for b in bound],
        # each stored covariance entry, with the stored indices of its variances
        "packed": [{"index": k, "row": i, "col": j, "diagonal": i == j,
                    "ii": pairs.index((i, i)), "jj": pairs.index((j, j)),
                    "bound_square": _both(bound[i] * bound[i]),
                    "may_overflow": bool(4.0 * (bound[i] * bound[j]) ** 2 > _FLOAT_MAX)}
                   for k, (i, j) in enumerate(pairs)],
        "predict_programme": predict, "update_programme": update, "functions": used,
        "binary": sorted(set(BINARY.values()) & set(used)),
        "operations": predict["operations"] + update["operations"],
    }


def _control_context(designs: Designs, ctl) -> dict:
    """The force/impedance controller (``rfsea_gen.control``), printed."""

    m = designs.model
    names = list(m.outputs)
    hz = 1 / (2 * np.pi)
    iA, iB, iC, iD = ctl.impedance
    lA, lB, lC, lD = ctl.loop

    imp_rest, loop_rest = _controller_rest(designs, ctl)
    _, limits = _sensor_scales(designs)

    def loop_terms(Arow, Brow):
        return (terms(Arow, "loop") + terms(Brow[:1], "force_ref", ["F_r_"])
                + terms(Brow[1:], "measured", names))
    return {
        "load": ctl.load,
        "load_text": linear_text(ctl.c_load, names),
        "force_text": linear_text(ctl.c_force, names),
        "Kn": literal(ctl.nominal.gain), "wn_hz": literal(ctl.nominal.wn * hz),
        "zeta_n": literal(ctl.nominal.zeta), "kp": literal(ctl.gains.kp),
        "kd": literal(ctl.gains.kd), "tau_d": literal(ctl.gains.tau_d),
        "wc_hz": literal(ctl.gains.wc * hz), "wd_hz": literal(ctl.gains.wd * hz),
        "n_imp": iA.shape[0], "n_loop": lA.shape[0],
        "impedances": [{"name": k, "M_g": literal(v[0]), "B_g": literal(v[1]),
                        "K_g": literal(v[2])} for k, v in ctl.impedance_gains.items()],
        "load_terms": terms(ctl.c_load, "measured", names),
        "imp_out": [{"index": i, "terms": terms(iC[i], "imp") + terms(iD[i], "load", ["x_l_"])}
                    for i in range(iC.shape[0])],
        "imp_next": [{"index": i, "terms": terms(iA[i], "imp")
                      + terms(iB[i], "load", ["x_l_"])} for i in range(iA.shape[0])],
        "loop_out": loop_terms(lC[0], lD[0]),
        "loop_next": [{"index": i, "terms": loop_terms(lA[i], lB[i])}
                      for i in range(lA.shape[0])],
        "C_LOAD": [literal(v) for v in ctl.c_load], "C_FORCE": [literal(v) for v in ctl.c_force],
        "IMP_A": matrix_literals(iA), "IMP_B": matrix_literals(iB), "IMP_C": matrix_literals(iC), "IMP_D": matrix_literals(iD),
        "LOOP_A": matrix_literals(lA), "LOOP_B": matrix_literals(lB), "LOOP_C": matrix_literals(lC),
        "LOOP_D": matrix_literals(lD),
        # a force reference beyond the largest force the sensors can show cannot be tracked
        "ref_limit": _both(min(float(np.abs(ctl.c_force) @ limits), _LARGEST_BOUND)),
        # rest_from: zi = REST_IMP x_l and zc = REST_LOOP y
        "REST_IMP": [literal(v) for v in imp_rest], "REST_LOOP": matrix_literals(loop_rest),
        "rest_imp": [{"index": i, "terms": terms([v], "load", ["x_l_"])}
                     for i, v in enumerate(imp_rest)],
        "rest_loop": [{"index": i, "terms": terms(row, "measured", names)}
                      for i, row in enumerate(loop_rest)],
    }


def _controller_rest(designs: Designs, ctl):
    """The controller's states at rest for constant measurements ``y``.

    The differentiator rests at the load position (no derivative); the force
    loop at its fixed point for a reference equal to the measured force
    (no force error), least squares since the loop integrates (its rest is
    then the one of least norm: the command restarts from the feedforward).
    Returns ``(r, Z)`` with ``zi = r x_l`` and ``zc = Z y``.
    """
    iA, iB, _, _ = ctl.impedance
    lA, lB, _, _ = ctl.loop
    steps, _ = _sensor_scales(designs)
    imp = _solve_refined(np.eye(iA.shape[0]) - iA, iB[:, :1])[:, 0]
    held = np.vstack([np.atleast_2d(ctl.c_force), np.eye(len(steps))])  # [F_r; y] for y
    loop = np.linalg.lstsq(np.eye(lA.shape[0]) - lA, lB @ held, rcond=None)[0]
    # the loop's states are alike filter states: noise shows against its column too
    loop = _chop(_chop(loop, steps).T, np.ones(loop.shape[0])).T
    return _chop(imp[None, :], np.ones(imp.size))[0], loop


def _both(value) -> dict:
    """A constant printed for both C precisions (as ``terms`` prints coefficients)."""
    return {"double": literal(value), "single": literal_single(value)}


def _overflow_weight(bound) -> dict | None:
    """The weight ``w`` with ``v * w`` overflowing exactly when |v| exceeds ``bound``
    (to an ulp): the largest finite value of each precision over the bound.

    The fast path of a generated step adds such products and tests the sum
    once: finite only if every value is within its bound (NaN stays NaN). A
    bound below 1 would need a weight beyond the largest value: None, and the
    template tests that value on its own.
    """
    if bound < 1.0:
        return None
    return {"double": literal(np.finfo(np.float64).max / bound),
            "single": literal_single(float(np.finfo(np.float32).max) / bound)}


def _sensor_scales(designs: Designs):
    """Each measured coordinate's sensor step and limit, as arrays in output order."""
    spec, outputs = designs.spec, designs.model.outputs
    steps = np.array([spec.sensor_steps[y] for y in outputs])
    limits = np.array([spec.sensor_limits.get(y, DEFAULT_LIMIT_COUNTS * spec.sensor_steps[y])
                       for y in outputs])
    return steps, limits


def _chop(matrix, scale):
    """``matrix`` (rows of coefficients of inputs with the given scales) with the
    rounding noise of exact zeros set to zero, row by row."""
    matrix = np.atleast_2d(np.array(matrix, dtype=float))
    weighted = np.abs(matrix) * np.asarray(scale, dtype=float)
    largest = weighted.max(axis=1, keepdims=True)
    matrix[weighted <= _NOISE * largest] = 0.0
    return matrix


def _solve_refined(A, B):
    """``A^-1 B`` with one step of iterative refinement."""
    X = np.linalg.solve(A, B)
    return X + np.linalg.solve(A, B - A @ X)


def kalman_rest(kf, steps) -> np.ndarray:
    """``S`` with ``x[k|k-1] = S y`` the Kalman filter's fixed point for constant
    measurements ``y`` and zero known input.

    The recursion is ``x+ = Phi x + Ad M y`` with ``Phi = Ad (I - M C)``, stable
    by design, so ``S = (I - Phi)^-1 Ad M`` exists and is unique, rigid-body
    modes included (their position follows the measurement). Started there,
    the filter gives no transient while ``y`` stays and ``u`` is zero.
    """
    n = kf.Ad.shape[0]
    phi = kf.Ad @ (np.eye(n) - kf.M @ kf.C)
    return _chop(_solve_refined(np.eye(n) - phi, kf.Ad @ kf.M), steps)


def efo_rest(efo) -> np.ndarray:
    """``r`` with ``xi = r y`` a Q filter's state at rest for a constant signal ``y``:
    ``(I - Af)^-1 bf`` (Tustin keeps the DC gain, so the estimate there is the
    static one)."""
    order = efo.Af.shape[0]
    r = _solve_refined(np.eye(order) - efo.Af, efo.bf[:, None])[:, 0]
    return _chop(r[None, :], np.ones(order))[0]


def _l1_gain(Phi, Gamma, limit=200_000):
    """``sum_k |Phi^k Gamma|`` (elementwise), for a stable ``Phi``."""
    term, total = np.array(Gamma, dtype=float), np.zeros(np.shape(Gamma))
    for k in range(limit):
        total += np.abs(term)
        if k > 20 and np.abs(term).max() <= 1e-15 * total.max():
            break
        term = Phi @ term
    return total


def state_bounds(designs: Designs):
    """``(kf, efo)``: the largest |state| the generated code accepts (``efo`` None
    without an EFO).

    ``BOUND_MARGIN`` times the l1 gain from the measurements, each at its
    sensor limit, to the state: the worst case that samples within their
    limits can reach with zero known input (started at rest or from zero,
    the state stays within twice it). A state beyond it, or not finite, is
    a fault. ``kf`` per state of ``x[k|k-1]``; ``efo`` per measured signal
    and Q-filter state.
    """
    kf, efo = designs.kalman, designs.efo
    _, limits = _sensor_scales(designs)
    n = kf.Ad.shape[0]
    phi = kf.Ad @ (np.eye(n) - kf.M @ kf.C)
    kf_bound = BOUND_MARGIN * _l1_gain(phi, kf.Ad @ kf.M) @ limits
    # a state no measurement reaches (gain 0) is only required to be finite
    kf_bound = np.where(kf_bound > 0, kf_bound, _LARGEST_BOUND)
    if efo is None:
        return np.minimum(kf_bound, _LARGEST_BOUND), None
    efo_gain = _l1_gain(efo.Af, efo.bf[:, None])[:, 0]
    efo_bound = BOUND_MARGIN * np.outer(limits, efo_gain)
    efo_bound = np.where(efo_bound > 0, efo_bound, _LARGEST_BOUND)
    return np.minimum(kf_bound, _LARGEST_BOUND), np.minimum(efo_bound, _LARGEST_BOUND)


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
