"""Benchmark: speed of the paper's observer study (open loop), exact against solve_ivp.

Each paper case of each shipped topology (3 simulated seconds at the
observer rate, quantised encoders, KF, EFO and static estimate) is run with
the exact discretisation (the default) and with ``solve_ivp`` per sample
(the reference), side by side in one run. Reported as simulated seconds per
wall-clock second (best of 3 for the exact path, one run of ``solve_ivp``)
and their ratio, against the target ratio of 25; then the throughput of a
batch of plants (``simulate_batch``) against one ``simulate`` call per
plant. The script is a measurement: it reports whether the target is met
and always exits 0.
"""

import argparse
import time
from pathlib import Path

import rfsea_gen
from rfsea_gen.simulate import CASES, simulate, simulate_batch

ROOT = Path(__file__).resolve().parents[1]
TARGET = 25.0


def best_of(runs, function):
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=64, help="plants in the batch run")
    args = parser.parse_args()
    ratios = []
    for path in sorted((ROOT / "derive").glob("*.toml")):
        act = rfsea_gen.load(path)
        designs = act.observers
        for name, case in CASES.items():
            exact = best_of(3, lambda: simulate(designs, act.model, case))
            ivp = best_of(1, lambda: simulate(designs, act.model, case, integrator="ivp"))
            ratios.append(ivp / exact)
            print(f"{act.name:14s} {name}: exact {case.duration / exact:8.0f}, solve_ivp "
                  f"{case.duration / ivp:6.2f} simulated s per wall s: {ivp / exact:6.1f}x")
    print(f"smallest ratio {min(ratios):.1f}x (target >= {TARGET:g}x: "
          f"{'met' if min(ratios) >= TARGET else 'NOT met'})")
    act = rfsea_gen.load(ROOT / "derive" / "rfsea.toml")
    nominal = act.model.parameters["M_l"]
    plants = [rfsea_gen.load(act.topology.path, M_l=nominal * (0.8 + 0.4 * k / args.batch)).model
              for k in range(args.batch)]
    case = CASES["paper-2"]
    batch = best_of(3, lambda: simulate_batch(act.observers, plants, case))
    single = best_of(1, lambda: [simulate(act.observers, p, case) for p in plants])
    print(f"{len(plants)} plants, paper-2: batch {len(plants) / batch:7.0f} runs/s, one call "
          f"per plant {len(plants) / single:6.0f} runs/s: {single / batch:.1f}x")


if __name__ == "__main__":
    main()
