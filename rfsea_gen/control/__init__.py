"""Force and impedance control of an SEA (the paper's Section IV, Fig. 12).

Everything is derived from a numeric :class:`~rfsea_gen.model.Model` and its
observer designs, for any topology; nothing names a particular actuator.

Modules
    :mod:`~rfsea_gen.control.design` the nominal model, the tuning rules and
    the discretised controller; :mod:`~rfsea_gen.control.modes` the control
    modes; :mod:`~rfsea_gen.control.defaults` the impedance targets scaled
    from the plant when the file gives none; :mod:`~rfsea_gen.control.controller`
    the discrete controller of one mode; :mod:`~rfsea_gen.control.stability`
    the closed-loop check. The force profiles are in
    :mod:`rfsea_gen.profiles`, the closed-loop simulation of the file's
    application (the ``[control.stage]`` table: the RFSEA's XY stage) in
    :mod:`rfsea_gen.stage`.

Settings
    The topology file's ``[control]`` table
    (:class:`~rfsea_gen.topology.ControlSpec`): impedance targets in the
    estimated input's units, the loop bandwidth, the stage. ``open`` mode
    needs none of it, nor a controller design (:class:`Signals`).

Inputs
    The controller drives the FIRST known input of the model (the command
    ``tau``) and controls the static force estimate of the FIRST estimated
    input; any other known inputs are held at zero (in the plant and in the
    Kalman filter's prediction), other estimated inputs are only estimated.
    A topology without a known input has nothing to actuate:
    :func:`design_controller` refuses it with a
    :class:`~rfsea_gen.errors.ControlError`. The plant of a simulation may be
    another topology (``--plant``): it is driven through its own first known
    and first estimated input, and the controller and observers read the
    observer model's measured coordinates from it, whatever the plant's own
    ``measured`` list says (:mod:`rfsea_gen.plant`).

Signals (names of the paper; for the RFSEA in brackets)
    ``y``      the measured coordinates (theta_m, x_s);
    ``F_s``    the controlled force, the static force estimate
               ``F_s = operator[0] @ y`` of the EFO (``K_s x_s``): the external
               force the actuator would report at rest;
    ``x_l``    the load coordinate, the one the estimated input acts on. Its
               row of ``model.embedding`` (equal to the estimated input's column
               of ``model.forcing``) composed with the measured map
               ``q = pinv(C_q) y`` gives ``x_l = c_l @ y``
               (``x_s + theta_m/N_m``);
    ``tau``    the known input (``tau_m``), the command.
"""

from .controller import Controller, StateSpaceBlock, controller_matrices
from .defaults import DAMPING_RATIO, MASS_FACTOR, STIFFNESS_FRACTIONS, locked_stiffness, \
    scaled_impedances
from .design import (DIFFERENTIATOR_LADDER, ControllerDesign, ControllerGains, ControlUnits,
                     NominalModel, Signals, control_signals, design_controller, dominant_pair,
                     load_dynamics, nominal_model)
from .labels import header_text
from .modes import BASE_MODES, IMPEDANCE_LIMIT, Mode, mode, mode_names
from .stability import STABILITY_MARGIN, check_stability, closed_loop

__all__ = [
    "BASE_MODES", "IMPEDANCE_LIMIT", "Mode", "mode", "mode_names",
    "NominalModel", "ControllerGains", "ControlUnits", "Signals", "ControllerDesign",
    "DIFFERENTIATOR_LADDER", "control_signals", "design_controller", "nominal_model",
    "dominant_pair", "load_dynamics",
    "STIFFNESS_FRACTIONS", "MASS_FACTOR", "DAMPING_RATIO", "locked_stiffness",
    "scaled_impedances", "header_text",
    "StateSpaceBlock", "controller_matrices", "Controller",
    "STABILITY_MARGIN", "closed_loop", "check_stability",
]
