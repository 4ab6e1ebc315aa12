"""The control modes of a controller.

``open`` (the command set directly: the reference argument is the command),
``zero-force`` (``F_s^r = F_ref``, normally 0) and one ``impedance-<name>``
per impedance target of the controller (the topology file's
``[control.impedance.<name>]`` tables, or the defaults scaled from the plant,
:mod:`rfsea_gen.control.defaults`), each of which may be given custom gains
(finite, at most ``IMPEDANCE_LIMIT`` = 1e9 in magnitude). The gains are
run-time parameters of one controller (see :mod:`rfsea_gen.control.design`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ControlError
from ..topology import IMPEDANCE_TARGET_LIMIT

__all__ = ["BASE_MODES", "IMPEDANCE_LIMIT", "Mode", "mode", "mode_names"]

#: The modes every controller has, whatever its impedance targets.
BASE_MODES = ("open", "zero-force")

#: Largest magnitude of a custom impedance gain (M_g, B_g, K_g in SI units):
#: beyond it the closed-loop matrices lose all precision.
IMPEDANCE_LIMIT = IMPEDANCE_TARGET_LIMIT


@dataclass(frozen=True)
class Mode:
    """A control mode: ``open`` or a force mode with impedance gains; ``custom``
    when the gains are the user's, not the controller's targets."""

    name: str
    closed: bool
    M_g: float = 0.0
    B_g: float = 0.0
    K_g: float = 0.0
    custom: bool = False

    @property
    def gains(self) -> np.ndarray:
        """Weights of ``[x_l, x_l', x_l'']`` in ``F_s^r``."""
        return np.array([self.K_g, self.B_g, self.M_g])

    @property
    def setting(self) -> str:
        """The setting that chose the gains, for messages: ``control.impedance``
        for a custom impedance, else ``control.mode``."""
        return "control.impedance" if self.custom else "control.mode"


def mode_names(impedances: Mapping[str, tuple] = ()) -> tuple[str, ...]:
    """Every mode of a controller with these impedance targets (name -> gains)."""
    return BASE_MODES + tuple(f"impedance-{k}" for k in impedances)


def mode(name: str, impedance=None, path: str = "",
         impedances: Mapping[str, tuple] | None = None) -> Mode:
    """A named mode of a controller whose impedance targets are ``impedances``
    (name -> ``(M_g, B_g, K_g)``; :attr:`ControllerDesign.impedance_gains`);
    ``impedance=(M_g, B_g, K_g)`` overrides the target's gains.

    ``path`` is the topology file the mode is for; a :class:`ControlError`
    names it with the key ``control.mode`` (an unknown name) or
    ``control.impedance`` (a bad impedance).
    """
    impedances = dict(impedances or {})
    if name not in mode_names(impedances):
        raise ControlError(path, "control.mode", f"unknown control mode {name!r} (one of "
                           f"{', '.join(mode_names(impedances))})")
    if name == "open":
        return Mode("open", False)
    if impedance is not None:
        M_g, B_g, K_g = _custom(name, impedance, path)
        return Mode(f"{name} (M_g={M_g:g}, B_g={B_g:g}, K_g={K_g:g})", True, M_g, B_g, K_g,
                    custom=True)
    if name == "zero-force":
        return Mode(name, True)
    return Mode(name, True, *impedances[name.split("-", 1)[1]])


def _custom(name, impedance, path):
    """Three finite gains within :data:`IMPEDANCE_LIMIT`, or a ControlError."""
    try:
        values = [float(v) for v in impedance]
    except (TypeError, ValueError):
        values = []
    if len(values) != 3:
        raise ControlError(path, "control.impedance", f"control mode {name}: the impedance "
                           "must be three numbers M_g,B_g,K_g")
    for key, v in zip(("M_g", "B_g", "K_g"), values):
        if not (np.isfinite(v) and abs(v) <= IMPEDANCE_LIMIT):
            raise ControlError(path, "control.impedance", f"control mode {name}: "
                               f"{key}={v:g} is out of range (finite, at most "
                               f"{IMPEDANCE_LIMIT:g} in magnitude)")
    return values
