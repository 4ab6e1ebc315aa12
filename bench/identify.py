"""Benchmark: wall time of parameter identification from measured FRFs.

The "measurement" is synthetic: the unlumped RFSEA (derive/rfsea.toml, Table I)
from tau_m to theta_m, x_s and x_l, 400 log-spaced points from 1 to 100 Hz,
with 1 % complex noise. The fit starts from every free parameter (J_m, B_m,
M_l, B_l, M_s, B_s) off by +-30 %. The time covers what ``rfsea-gen
identify`` does after reading its files: derive the model, compile the fast
evaluator, fit, and form the standard errors; best of 3 (1 with
``--quick``). The script is a measurement: it reports whether the target is
met and always exits 0.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from rfsea_gen.identify import FrfData, identify
from rfsea_gen.lagrange import derive
from rfsea_gen.model import numeric_model
from rfsea_gen.topology import load

ROOT = Path(__file__).resolve().parents[1]
TARGET = 5.0
START = {"J_m": 1.3, "B_m": 0.7, "M_l": 1.3, "B_l": 0.7, "M_s": 0.7, "B_s": 1.3}
OUTPUTS = ("theta_m", "x_s", "x_l")


def synthetic(topology, points=400, noise=0.01, seed=1):
    """The noisy FRFs of ``topology`` from tau_m to OUTPUTS."""
    m = numeric_model(derive(topology))
    f = np.logspace(0, 2, points)
    G = m.transfer(2j * np.pi * f)
    rng = np.random.default_rng(seed)
    responses = {}
    for out in OUTPUTS:
        e = (rng.standard_normal(points) + 1j * rng.standard_normal(points)) / np.sqrt(2)
        responses[(out, "tau_m")] = G[:, m.coordinates.index(out), 0] * (1 + noise * e)
    return FrfData("synthetic", f, responses, {k: f"{k[0]}/{k[1]}_re" for k in responses})


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one run instead of best of 3")
    args = p.parse_args(argv)
    truth = load(ROOT / "derive" / "rfsea.toml")
    data = synthetic(truth)
    values = {q.name: q.value for q in truth.parameters}
    start = truth.with_values({k: values[k] * f for k, f in START.items()})
    times = []
    for _ in range(1 if args.quick else 3):
        t0 = time.perf_counter()
        result = identify(derive(start), data)
        times.append(time.perf_counter() - t0)
    best = min(times)
    print(f"identification: {len(data.responses)} responses x {len(data.freq_hz)} points, "
          f"{len(result.parameters)} parameters, {result.nfev} evaluations + {result.njev} "
          f"Jacobians, residual {result.residual:.4f}")
    print(f"  {'parameter':<10} {'true':>12} {'start':>12} {'estimate':>12} {'error':>8}")
    for name, v in result.parameters.items():
        print(f"  {name:<10} {values[name]:>12.5g} {result.start[name]:>12.5g} {v:>12.6g} "
              f"{v / values[name] - 1:>+8.2%}")
    verdict = "met" if best < TARGET else "NOT met"
    print(f"wall time {best:.3f} s, best of {len(times)} (target < {TARGET} s): {verdict}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
