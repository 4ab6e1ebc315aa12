"""Default impedance targets, scaled from the plant (never the paper's numbers).

Used when the topology file has no ``[control.impedance]`` tables. Every
target is in the estimated input's own units per load coordinate (kg, N s/m,
N/m for a force on a position; kg m^2, N m s/rad, N m/rad for a torque on an
angle), from three plant figures:

``M_ref``
    the load-side mass or inertia ``M_load`` seen by the estimated input with
    the controlled force zero (:func:`~rfsea_gen.control.design.load_dynamics`);
    when the load has none, ``K_ref / w_n^2``;
``K_ref``
    the spring stiffness the load sees with the actuated coordinate locked
    (:func:`locked_stiffness`); when the load is rigid or free with the
    actuator locked, ``M_ref w_n^2``;
``w_n``
    the free-load resonance of the nominal model.

The rule (:data:`STIFFNESS_FRACTIONS`, :data:`MASS_FACTOR`, :data:`DAMPING_RATIO`):
three modes ``low``, ``middle`` and ``high`` with stiffness
``K_g = K_ref/64, K_ref/16, K_ref/2``, virtual mass ``M_g = 4 M_ref`` and
damping ``B_g = 2 * 0.7 * sqrt(K_g (M_g + M_ref))``, so each rendered
impedance is a mass-spring-damper of damping ratio 0.7 with its natural
frequency well below the spring's. (For the RFSEA this gives 88 kg with
690/1380/3900 N s/m and 2209/8834/70675 N/m, near the paper's 100 kg,
700/1000/3000 N s/m and 2000/8000/100000 N/m, which its file states in its
``[control]`` table.)
"""

from __future__ import annotations

import numpy as np

from ..model import Model
from ..topology import ImpedanceTarget

__all__ = ["STIFFNESS_FRACTIONS", "MASS_FACTOR", "DAMPING_RATIO", "locked_stiffness",
           "scaled_impedances"]

#: The default modes' stiffness as fractions of the locked spring stiffness.
STIFFNESS_FRACTIONS = {"low": 1 / 64, "middle": 1 / 16, "high": 1 / 2}
#: The default virtual mass (or inertia) as a multiple of the load's own.
MASS_FACTOR = 4.0
#: The damping ratio of each default rendered impedance.
DAMPING_RATIO = 0.7


def locked_stiffness(model: Model, command: str, force: str) -> float:
    """The static stiffness ``force / load`` with the ``command``'s coordinate locked.

    The independent coordinates are restricted to the subspace where the
    command does no virtual work (``b' q = 0``, ``b`` its column of
    ``model.forcing``); there the load direction ``c`` (the estimated input's
    column) meets the stiffness ``K``: ``1 / (c' K^-1 c)``. Returns 0 when the
    load is free with the actuator locked and ``inf`` when it cannot move.
    """
    names = list(model.all_inputs)
    b = model.forcing[:, names.index(command)]
    c = model.forcing[:, names.index(force)]
    # an orthonormal basis of the coordinates the locked command leaves free
    _, sing, vt = np.linalg.svd(b[None])
    free = vt[int(np.sum(sing > 1e-12 * max(np.abs(b).max(), 1e-300))):].T
    if free.shape[1] == 0:
        return float("inf")
    K, cr = free.T @ model.stiffness @ free, free.T @ c
    if not np.any(cr):
        return float("inf")
    x, *_ = np.linalg.lstsq(K, cr, rcond=None)
    if np.linalg.norm(K @ x - cr) > 1e-9 * np.linalg.norm(cr):
        return 0.0       # the load moves freely: no spring holds it
    compliance = float(cr @ x)
    return 1.0 / compliance if compliance > 0 else 0.0


def scaled_impedances(load_mass: float, stiffness: float, wn: float,
                      units: tuple[str, str, str] = ("", "", "")) -> tuple[ImpedanceTarget, ...]:
    """The default ``low``, ``middle`` and ``high`` targets (see the module docstring)
    from the load's mass ``load_mass``, the locked spring ``stiffness`` and the
    free-load resonance ``wn`` (rad/s); ``units`` label mass, damping, stiffness."""
    K_ref = stiffness if np.isfinite(stiffness) and stiffness > 0 else None
    M_ref = load_mass if load_mass > 0 else None
    if K_ref is None and M_ref is None:
        M_ref, K_ref = 1.0, wn * wn   # nothing to scale from but the resonance
    K_ref = K_ref if K_ref is not None else M_ref * wn * wn
    M_ref = M_ref if M_ref is not None else K_ref / (wn * wn)
    M_g = MASS_FACTOR * M_ref
    return tuple(ImpedanceTarget(name, M_g,
                                 2 * DAMPING_RATIO * float(np.sqrt(f * K_ref * (M_g + M_ref))),
                                 f * K_ref, units)
                 for name, f in STIFFNESS_FRACTIONS.items())
