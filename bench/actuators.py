"""Benchmark: six actuators written fresh, through the whole pipeline, on their FULL model.

For each topology of tests/data/topologies/ (a rotary SEA, a three-mass chain
measured at two points, a torque-sensor-only SEA, a joint with a light flange
on a stiff torsion bar at 1 kHz, a belt-driven linear SEA, a cable-driven
SEA) it prints, as a Markdown table for the README:

* the sensors and which observers were generated (and why one is missing);
* what the observers' model leaves out: modes residualised, states not
  observable;
* the RMS error of the static estimate, the EFO and the KF after a settling
  time of 1 s, over 2 s, against the true external force, with the FULL
  model as the plant (exact discretisation, quantised encoders): closed loop
  under the first impedance mode of the file's controller where it has one,
  open loop otherwise (the table says which).

The excitation is a 1 Hz sine of the external force, of an amplitude sized to
each actuator, and an 8 Hz motor torque added to the command (as the paper's
Case 2). The static estimate is the tool's (the EFO operator's ``s^0`` row);
without an EFO, the row that balances the external force at every
equilibrium of the model (the spring torque or force), computed here. The
script is a measurement and always exits 0.
"""

import argparse
import re
from pathlib import Path

import numpy as np
import scipy.linalg

import rfsea_gen
from rfsea_gen.simulate import Case, simulate
from rfsea_gen.stage import Excitation, SimulationOptions, simulate_axis

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "topologies"

#: Each actuator's excitation: external force amplitude (its estimated input's
#: unit) at 1 Hz, motor torque amplitude (N*m) at 8 Hz.
EXCITATION = {
    "rotary_sea": (20.0, 0.05),
    "three_mass": (20.0, 0.05),
    "torque_sensor": (50.0, 0.1),
    "flange_bar": (20.0, 0.05),
    "belt_linear": (50.0, 0.05),
    "cable_sea": (10.0, 0.05),
}
FORCE_HZ, TORQUE_HZ, DURATION, SETTLE = 1.0, 8.0, 3.0, 1.0


def static_row(act) -> np.ndarray:
    """The tool's static row, or the least-squares row ``r`` with ``e = r @ y`` at
    every equilibrium of the model (velocities zero, any constant inputs)."""
    if act.observers.static is not None:
        return np.asarray(act.observers.static)
    m = act.model
    n_x = m.A.shape[0]
    rest = scipy.linalg.null_space(np.hstack([m.A, m.B]))
    x, u = rest[:n_x], rest[n_x:]
    y = m.C @ x + m.D @ u
    return np.linalg.lstsq(y.T, x[m.states.index(m.estimated[0])], rcond=None)[0]


def run(act, force, torque):
    """``(how, t, true, estimates, measured)`` of the acceptance run on the full model."""
    designs, plant = act.observers, act.model
    if act.controller is not None:
        ctl = act.controller
        mode = f"impedance-{ctl.impedances[0].name}"
        excitation = Excitation(
            force=lambda t: force * np.sin(2 * np.pi * FORCE_HZ * np.asarray(t)),
            duration=DURATION, settle=SETTLE,
            torque=lambda t: torque * np.sin(2 * np.pi * TORQUE_HZ * np.asarray(t)))
        r = simulate_axis(designs, ctl, plant, ctl.mode(mode), excitation, SimulationOptions())
        return f"closed loop, {mode}", r.t, r.true_force, r.estimates, r.measurements
    case = Case("bench", "", force_amplitude=force, force_hz=FORCE_HZ,
                torque_amplitude=torque, torque_hz=TORQUE_HZ, duration=DURATION,
                settle=SETTLE)
    r = simulate(designs, plant, case)
    return "open loop (no controller)", r.t, r.true_force, r.estimates, r.measurements


def rms(estimate, true, keep) -> float:
    return float(np.sqrt(np.mean((np.asarray(estimate)[keep] - true[keep]) ** 2)))


def left_out(designs) -> str:
    """The reduction notes of the observers' model, shortened for a table cell."""
    out = []
    for note in designs.kalman.notes:
        mode = re.match(r"dropped the mode at ([0-9.]+ Hz) \(mostly (\w+)", note)
        if mode:
            out.append(f"{mode.group(1)} mode (mostly {mode.group(2)}) residualised")
        elif note.startswith("left out"):
            out.append(note.split(":")[0] + " (unobservable)")
        elif re.match(r"\w+ = ", note):       # a state re-coordinatised
            out.append(f"new state {note}")
    return "; ".join(out) or "none"


def row(act, force, torque) -> tuple[str, list]:
    designs = act.observers
    how, t, true, est, measured = run(act, force, torque)
    keep = t >= SETTLE
    unit = act.topology.unit_text(act.model.estimated[0])
    static = measured @ static_row(act)
    figures = [rms(static, true, keep), rms(est.efo, true, keep) if designs.efo else None,
               rms(est.kf, true, keep)]
    cells = [f"`{act.name}`", ", ".join(act.model.outputs),
             " + ".join(o.upper() for o in designs.observers), left_out(designs),
             f"{force:g} {unit}, {how}"]
    cells += ["-" if v is None else f"{v:.3g} {unit} ({100 * v / force:.2g} %)"
              for v in figures]
    return " | ".join(cells), designs.notes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(EXCITATION),
                        help="topologies of tests/data/topologies/ (default: all six)")
    args = parser.parse_args()
    print("| topology | measured | observers | left out of the observers' model | "
          "run (1 Hz force, full-model plant) | static estimate | EFO | KF |")
    print("|---|---|---|---|---|---|---|---|")
    notes = {}
    for name in args.names:
        act = rfsea_gen.load(DATA / f"{name}.toml")
        line, notes[name] = row(act, *EXCITATION[name])
        print(f"| {line} |")
    print()
    print(f"RMS after {SETTLE:g} s over {DURATION - SETTLE:g} s at the observers' rate, "
          f"quantised encoders; an {TORQUE_HZ:g} Hz motor torque added to the command.")
    for name, lines in notes.items():
        for note in lines:
            print(f"  {name}: {note}")


if __name__ == "__main__":
    main()
