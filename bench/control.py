"""Benchmark: closed-loop simulation speed of one SEA axis at the observer rate.

One axis of the XY stage under impedance control (the paper's middle
impedance) with the human-stepping profile: exact plant discretisation (ZOH
torque, the force a local cubic on a 10x finer grid), quantised encoders,
controller, Kalman filter and EFO, one sample at a time. Reported as simulated
seconds per wall-clock second (best of 3) against the target of 50. The
``solve_ivp`` path is timed on a short run for comparison. The script is a
measurement: it reports whether the target is met and always exits 0.
"""

import argparse
import time
from pathlib import Path

from rfsea_gen.control import design_controller
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.observers import design
from rfsea_gen.profiles import profile
from rfsea_gen.stage import Excitation, SimulationOptions, simulate_axis
from rfsea_gen.topology import load

ROOT = Path(__file__).resolve().parents[1]
TARGET = 50.0


def speed(designs, ctl, m, duration, integrator, runs):
    drive = Excitation.of(profile("stepping", ctl), duration=duration,
                          settle=min(1.0, duration / 2))
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        simulate_axis(designs, ctl, m, ctl.mode("impedance-middle"), drive,
                      SimulationOptions(integrator=integrator))
        best = min(best, time.perf_counter() - start)
    return duration / best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topology", default=str(ROOT / "derive" / "rfsea.toml"))
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    args = parser.parse_args()
    d = derive(load(args.topology))
    m = numeric_model(d)
    designs = design(d.topology, m)
    ctl = design_controller(m, designs, d.topology.control)
    rate = 1 / ctl.sample_time
    exact = speed(designs, ctl, m, args.duration, "exact", 3)
    ivp = speed(designs, ctl, m, 0.5, "ivp", 1)
    print(f"{m.name}: one axis, {rate:g} Hz, impedance-middle, stepping profile")
    print(f"  exact discretisation: {exact:8.1f} simulated s per wall s "
          f"(target >= {TARGET:g}: {'met' if exact >= TARGET else 'NOT met'})")
    print(f"  solve_ivp per sample: {ivp:8.2f} simulated s per wall s")


if __name__ == "__main__":
    main()
