"""The discrete controller of one mode, as matrices and as a reference class.

The impedance filter (state ``zi``) and the inner force loop (state ``zc``)
of a :class:`~rfsea_gen.control.design.ControllerDesign` are joined with the
mode's gains into one system ``[ref, y] -> tau`` with state ``[zi; zc]``:
``F_s^r = ref + g (Ci zi + Di x_l)``, ``x_l = c_load y``, fed to the loop. In
``open`` mode the reference is the command and there is no state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ControlError
from .modes import Mode

if TYPE_CHECKING:
    from .design import ControllerDesign, Signals

__all__ = ["StateSpaceBlock", "controller_matrices", "Controller"]


@dataclass(frozen=True)
class StateSpaceBlock:
    """``z[k+1] = A z + B u``, ``v = C z + D u`` (or the continuous ``z' = A z + B u``).

    Unpacks as ``A, B, C, D = block``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __iter__(self):
        return iter((self.A, self.B, self.C, self.D))


def controller_matrices(ctl: Signals, m: Mode) -> StateSpaceBlock:
    """Discrete controller ``[ref, y] -> tau`` for one mode, state ``[zi; zc]``.

    In ``open`` mode the command is the reference and there is no state, so
    ``ctl`` may be plain :class:`~rfsea_gen.control.design.Signals` (no design);
    a closed mode needs a :class:`~rfsea_gen.control.design.ControllerDesign`.
    """
    n_y = len(ctl.c_load)
    if not m.closed:  # the command is the reference: no controller at all
        D = np.zeros((1, 1 + n_y))
        D[0, 0] = 1.0
        return StateSpaceBlock(np.zeros((0, 0)), np.zeros((0, 1 + n_y)), np.zeros((1, 0)), D)
    imp, loop = getattr(ctl, "impedance", None), getattr(ctl, "loop", None)
    if imp is None or loop is None:
        raise ControlError(ctl.path, "control", f"control mode {m.name} needs a controller "
                           "design; only open mode runs without one")
    ni, nc = imp.A.shape[0], loop.A.shape[0]
    A = np.zeros((ni + nc, ni + nc))
    B = np.zeros((ni + nc, 1 + n_y))
    g = m.gains[None]
    # F_r = ref + g (Ci zi + Di x_l), x_l = c_load y
    Fr_z = np.hstack([g @ imp.C, np.zeros((1, nc))])
    Fr_u = np.concatenate([[1.0], (g @ imp.D)[0, 0] * ctl.c_load])[None]
    A[:ni, :ni] = imp.A
    B[:ni, 1:] = imp.B @ ctl.c_load[None]
    lB_r, lB_y = loop.B[:, :1], loop.B[:, 1:]
    lD_r, lD_y = loop.D[:, :1], loop.D[:, 1:]
    A[ni:, ni:] = loop.A
    A[ni:] += lB_r @ Fr_z
    B[ni:] = lB_r @ Fr_u
    B[ni:, 1:] += lB_y
    C = lD_r @ Fr_z
    C[:, ni:] += loop.C
    D = lD_r @ Fr_u
    D[:, 1:] += lD_y
    return StateSpaceBlock(A, B, C, D)


class Controller:
    """Reference implementation of the controller, one sample at a time.

    ``step(ref, *y)`` returns the torque command at k; ``ref`` is the torque in
    ``open`` mode and the spring-force reference offset ``F_ref`` otherwise.
    """

    def __init__(self, ctl: "ControllerDesign | Signals", m: Mode):
        self.mode = m
        self.A, self.B, self.C, self.D = controller_matrices(ctl, m)
        self.reset()

    def reset(self):
        self.z = np.zeros(self.A.shape[0])

    def step(self, ref, *y):
        u = np.concatenate([[ref], y])
        tau = float(self.C[0] @ self.z + self.D[0] @ u)
        self.z = self.A @ self.z + self.B @ u
        return tau
