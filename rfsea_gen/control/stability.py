"""Stability of the sampled closed loop: plant (zero-order hold) and controller.

Every mode is checked before it is simulated; the design itself checks its
impedance targets (see :mod:`rfsea_gen.control.design`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ControlError
from ..model import Model
from ..observers import Designs, zoh
from ..plant import SampledPlant, plant_io
from .controller import controller_matrices
from .modes import Mode

if TYPE_CHECKING:
    from .design import ControllerDesign

__all__ = ["STABILITY_MARGIN", "closed_loop", "check_stability"]

#: Closed-loop poles must lie inside 1 - STABILITY_MARGIN, except the load's
#: free rigid-body position (an eigenvalue exactly at 1 that nothing observes).
STABILITY_MARGIN = 1e-9


def closed_loop(ctl: ControllerDesign, plant: Model, designs: Designs, m: Mode) -> np.ndarray:
    """Closed-loop transition matrix: plant (zero-order hold) and controller."""
    return _transition(ctl, plant_io(plant, designs.model, actuated=True), m)


def _transition(ctl: ControllerDesign, sp: SampledPlant, m: Mode) -> np.ndarray:
    Phi, Gam = zoh(sp.A, sp.b_tau[:, None], ctl.sample_time)
    cA, cB, cC, cD = controller_matrices(ctl, m)
    By, Dy = cB[:, 1:], cD[:, 1:]
    top = np.hstack([Phi + Gam @ Dy @ sp.C_y, Gam @ cC])
    bottom = np.hstack([By @ sp.C_y, cA])
    return np.vstack([top, bottom])


def check_stability(ctl: ControllerDesign, plant: Model, designs: Designs, m: Mode):
    """The closed-loop eigenvalues; a one-line :class:`ControlError` naming the mode
    (at the observers' topology, key ``m.setting``) if the loop is unstable.

    Allowed on the unit circle: only eigenvalues exactly at 1 whose mode the
    controlled force does not see (the free load's position in ``open`` and
    ``zero-force`` mode), at most as many as the plant has rigid-body modes.
    """
    sp = plant_io(plant, designs.model, actuated=True)
    eig = np.linalg.eig(_transition(ctl, sp, m))[0]
    radius = np.abs(eig)
    n_rigid = sp.n_rigid
    bad = radius >= 1 - STABILITY_MARGIN
    rigid = bad & (np.abs(eig - 1) < 1e-9)
    if np.sum(rigid) <= n_rigid:
        bad &= ~rigid
    if np.any(bad):
        worst = eig[np.argmax(np.where(bad, radius, 0))]
        raise ControlError(designs.model.path, m.setting, f"control mode {m.name}: the closed "
                           f"loop is unstable (pole at z = {worst.real:.6g}{worst.imag:+.3g}j, "
                           f"|z| = {abs(worst):.6g}); choose a stiffer-damped or heavier "
                           "impedance")
    return eig
