"""The context JSON: the design as numbers, for MATLAB, Octave, Julia or Python users.

:func:`document` is what ``generated/<name>/<name>_context.json`` holds: the
continuous model, the Kalman filter and its noise model, the EFO and the
controller, every number a JSON number (a double printed by ``repr``, so it
reads back exactly), every matrix a list of rows, and the template context
(:mod:`rfsea_gen.context`, printed strings) under ``"context"``. The README's
"Generated code" section documents every field.

Which gain is which (``kalman``):

* ``M`` is the *filtered* (current-estimate) gain the generated code uses
  (the generated Python module calls it ``L``):
  ``x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1])``, then
  ``x[k+1|k] = Ad x[k|k] + Bd u[k]``;
* ``L = Ad M`` is the *predictor* gain:
  ``x[k+1|k] = Ad x[k|k-1] + Bd u[k] + L (y[k] - C x[k|k-1])``. It is what
  python-control's ``control.dlqe(Ad, I, C, Qd, Rd)`` returns;
* ``P`` is the a-priori steady-state covariance (the DARE's solution),
  ``Z = (I - M C) P`` the a-posteriori one.

``W`` is the continuous process-noise intensity and ``Qd`` its exact
discretisation over one sample (Van Loan), as MATLAB's ``kalmd`` computes it
for ``G = I`` and ``Qn = W``. ``Rd`` is already discrete, a covariance per
sample; ``kalmd`` instead takes a continuous intensity ``Rn`` and uses
``Rd = Rn/Ts``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import __version__
from .errors import DesignError
from .observers import Designs

__all__ = ["FORMAT", "document"]

#: The value of the document's ``"format"`` field; changes when a field changes
#: meaning or goes away (format 1 was the template context alone, as strings;
#: format 2 always had an EFO and the Kalman filter on the model's states).
FORMAT = "rfsea-gen context 3"

_KALMAN_NOTES = (
    "M is the filtered (current-estimate) gain the generated code uses (the generated Python "
    "module's L): x[k|k] = x[k|k-1] + M (y[k] - C x[k|k-1]), then x[k+1|k] = Ad x[k|k] + Bd u[k].",
    "L = Ad M is the predictor gain: x[k+1|k] = Ad x[k|k-1] + Bd u[k] + L (y[k] - C x[k|k-1]); "
    "python-control's control.dlqe(Ad, eye(n), C, Qd, Rd) returns L (and P).",
    "P is the a-priori steady-state error covariance, the solution of the discrete algebraic "
    "Riccati equation P = Ad P Ad' - Ad P C' (C P C' + Rd)^-1 C P Ad' + Qd, and "
    "M = P C' (C P C' + Rd)^-1; Z = (I - M C) P is the a-posteriori covariance.",
    "Ad, Bd: the continuous model.A, model.B with a zero-order hold over sample_time.",
    "W is the continuous process-noise intensity (x' = A x + B u + w, E[w(t) w(s)'] = "
    "W delta(t - s)); Qd = integral from 0 to sample_time of expm(A t) W expm(A' t) dt "
    "(Van Loan), as MATLAB's kalmd computes it from Qn = W with G = I.",
    "Rd is the discrete measurement covariance, per sample (encoder quantisation q^2/12 "
    "unless the topology sets observer.noise.measurement). MATLAB's kalmd(sys, Qn, Rn, Ts) "
    "takes Rn as a continuous intensity and uses Rd = Rn/Ts: to reproduce these gains, "
    "design on the discrete matrices (Ad, C, Qd, Rd), or pass kalmd Rn = Rd*Ts.",
)

_EFO_NOTES = (
    "operator[k] (k = 0, 1, 2) holds the continuous inverse model "
    "estimated = sum_k operator[k] s^k measured, before the Q filter w_c^n/(s + w_c)^n.",
    "One Q filter per measured signal j: xi_j[k+1] = Af xi_j[k] + bf y_j[k] (Tustin); "
    "estimate e[k] = sum_j G[e][j] . xi_j[k] + H[e][j] y_j[k].",
)

_CONTROL_NOTES = (
    "impedance: the filtered differentiator x_l -> [x_l, x_l', x_l''], "
    "z[k+1] = A z + B x_l, v = C z + D x_l.",
    "loop: the inner force loop [F_s^r, measured...] -> command, "
    "z[k+1] = A z + B u, tau = C z + D u.",
    "x_l = c_load . y and F_s = c_force . y, y the measured coordinates.",
    "Frequencies in rad/s; kd and tau_d in s; the impedances' M_g, B_g, K_g in SI units.",
)


def document(designs: Designs, derivation, controller=None, context: dict | None = None) -> dict:
    """The context JSON of one topology: plain dicts, lists, strings and numbers.

    Parameters
    ----------
    designs : Designs
        The observers (:func:`rfsea_gen.observers.design`).
    derivation : Derivation
        Its topology names the document.
    controller : ControllerDesign, optional
        None for a topology without one (``"control"`` is then null). Without
        an EFO, ``"efo"`` is null and ``"omitted"`` says why; ``"ekf"`` is null
        for a linear model (and for a nonlinear one without an EKF, with the reason
        in ``"omitted"``).
    context : dict, optional
        The template context, stored as it is under ``"context"``.

    Raises
    ------
    DesignError
        For a non-finite number, which JSON cannot hold (the designs refuse
        them first).
    """
    topology = derivation.topology
    m, kf, efo = designs.model, designs.kalman, designs.efo
    n_x = kf.Ad.shape[0]
    nums = _Numbers(topology.path)
    return {
        "format": FORMAT,
        "generator": f"rfsea-gen {__version__}",
        "topology": {
            "name": topology.name,
            "description": topology.description,
            "source": Path(topology.path).name,
            "source_sha256": topology.source_sha256,
            "parameters": {p.name: {"value": nums("parameters", p.value), "unit": p.unit_text,
                                    "fixed": p.fixed} for p in topology.parameters},
            "units": dict(m.units),
        },
        "model": {
            "states": list(m.states),
            "state_units": list(m.state_units),
            "inputs": list(m.inputs),
            "estimated": list(m.estimated),
            "outputs": list(m.outputs),
            "A": nums("model.A", m.A), "B": nums("model.B", m.B),
            "C": nums("model.C", m.C), "D": nums("model.D", m.D),
        },
        # the observers generated, and those left out with the reason ("efo" is
        # then null)
        "observers": [{"name": name} for name in designs.observers],
        "omitted": [{"name": name, "description": why} for name, why in designs.omitted.items()],
        "kalman": {
            # the observer model's states: the model's, or fewer after a reduction
            # (x_model ~= basis @ x; the notes end with what was left out)
            "states": list(kf.states or m.states),
            "state_units": list(kf.state_units or m.state_units),
            "basis": nums("kalman.basis", np.eye(n_x) if kf.basis is None else kf.basis),
            "sample_time": nums("kalman.sample_time", kf.sample_time),
            "Ad": nums("kalman.Ad", kf.Ad), "Bd": nums("kalman.Bd", kf.Bd),
            "C": nums("kalman.C", kf.C),
            "W": None if kf.W is None else nums("kalman.W", kf.W), "Qd": nums("kalman.Qd", kf.Qd),
            "Rd": nums("kalman.Rd", kf.R),
            "P": nums("kalman.P", kf.P),
            "Z": nums("kalman.Z", (np.eye(n_x) - kf.M @ kf.C) @ kf.P),
            "M": nums("kalman.M", kf.M), "L": nums("kalman.L", kf.predictor_gain),
            "spectral_radius": nums("kalman.spectral_radius", np.max(np.abs(kf.poles))),
            "notes": list(_KALMAN_NOTES) + list(kf.notes),
        },
        "efo": None if efo is None else {
            "sample_time": nums("efo.sample_time", efo.sample_time),
            "order": efo.order,
            "cutoff_hz": nums("efo.cutoff_hz", efo.cutoff_hz),
            "operator": nums("efo.operator", efo.operator),
            "dc_gain": nums("efo.dc_gain", efo.dc_gain),
            "Af": nums("efo.Af", efo.Af), "bf": nums("efo.bf", efo.bf),
            "G": nums("efo.G", efo.G), "H": nums("efo.H", efo.H),
            "spectral_radius": nums("efo.spectral_radius", np.max(np.abs(efo.poles))),
            "notes": list(_EFO_NOTES),
        },
        "ekf": None if designs.ekf is None else _ekf(designs.ekf, nums),
        "control": None if controller is None else _control(controller, nums),
        "context": context if context is not None else {},
    }


def _ekf(e, nums) -> dict:
    """The extended Kalman filter: its discretisation, start and noise (its
    instructions are the context's)."""
    return {
        "sample_time": nums("ekf.sample_time", e.sample_time),
        "substeps": e.substeps,
        "states": list(e.states), "state_units": list(e.state_units),
        "x0": nums("ekf.x0", e.x0), "u0": nums("ekf.u0", e.u0), "y0": nums("ekf.y0", e.y0),
        "P0": nums("ekf.P0", e.P0), "F0": nums("ekf.F0", e.F0), "H0": nums("ekf.H0", e.H0),
        "Qd": nums("ekf.Qd", e.Qd), "Rd": nums("ekf.Rd", e.R),
        "fastest_hz": nums("ekf.fastest_hz", e.fastest_hz),
        "notes": list(_EKF_NOTES),
    }


#: What the ``"ekf"`` entry's matrices are.
_EKF_NOTES = (
    "absolute values (not deviations): x0, u0, y0 are the start (the operating point at rest, "
    "its holding inputs, its signals)",
    "x[k+1|k] = RK4 over substeps of the nonlinear dynamics, inputs held; F0 = d x[k+1]/d x at "
    "the start (CasADi algorithmic differentiation), H0 = d y/d x there",
    "P0 is the steady a-priori covariance of the filter linearised at the start; Qd is "
    "constant (Van Loan at the start), Rd the measurement covariance, whitened in the update",
    "the update processes one scalar measurement at a time in Joseph form; P is stored as its "
    "upper triangle, row by row",
)


def _control(ctl, nums) -> dict:
    g, n = ctl.gains, ctl.nominal
    return {
        "sample_time": nums("control.sample_time", ctl.sample_time),
        "load": ctl.load, "command": ctl.command, "force": ctl.force,
        "nominal": {"gain": nums("control.nominal", n.gain), "wn": nums("control.nominal", n.wn),
                    "zeta": nums("control.nominal", n.zeta)},
        "gains": {k: nums(f"control.gains.{k}", getattr(g, k))
                  for k in ("kp", "kd", "tau_d", "wc", "zeta_c", "wf", "wq", "wd")},
        "c_load": nums("control.c_load", ctl.c_load),
        "c_force": nums("control.c_force", ctl.c_force),
        "load_mass": nums("control.load_mass", ctl.load_mass),
        "load_damping": nums("control.load_damping", ctl.load_damping),
        "impedance": _block(nums, "control.impedance", ctl.impedance),
        "loop": _block(nums, "control.loop", ctl.loop),
        "impedances": {k: dict(zip(("M_g", "B_g", "K_g"), nums("control.impedances", v)))
                       for k, v in ctl.impedance_gains.items()},
        "notes": list(_CONTROL_NOTES),
    }


def _block(nums, key, block) -> dict:
    return {name: nums(f"{key}.{name}", value) for name, value in zip("ABCD", block)}


class _Numbers:
    """Arrays and scalars as JSON numbers (nested lists of Python floats)."""

    def __init__(self, path):
        self.path = path

    def __call__(self, key, value):
        a = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(a)):
            raise DesignError(self.path, key, "is not finite; the context JSON cannot hold it")
        return (a + 0.0).tolist()  # + 0.0: no -0.0
