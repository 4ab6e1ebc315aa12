"""Benchmark: Monte Carlo study throughput on 1 and 2 local workers and on Dask.

The shipped study ``unlumped`` (two observers' models on an unlumped plant
whose masses vary by +-20 %, the paper's case 2: 3 simulated seconds per
draw at 1 kHz) is run in this process, on 2 local processes and on a
``dask.distributed`` LocalCluster of 2 single-threaded worker processes,
side by side in one run. Reported as draws (runs) per wall-clock second,
the derivation of the topologies included (it is done once per process),
and the ratios to one process. The three tables must be identical; the
script says so. It always exits 0.
"""

import argparse
import time
from dataclasses import replace

from rfsea_gen.study import csv_text, read_study, run_study, shipped_study


def timed(function):
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=200, help="draws per observers' model")
    args = parser.parse_args()
    study = read_study(shipped_study("unlumped"))
    study = replace(study, draws=args.draws)
    one, t1 = timed(lambda: run_study(study))
    two, t2 = timed(lambda: run_study(study, workers=2))
    runs = study.runs
    print(f"study unlumped, {runs} runs of {study.scenario.name} (3 simulated s each)")
    print(f"  1 process    : {runs / t1:7.1f} runs/s")
    print(f"  2 processes  : {runs / t2:7.1f} runs/s ({t1 / t2:.2f}x)")
    same = csv_text(one) == csv_text(two)
    try:
        from dask.distributed import LocalCluster
    except ImportError:
        print("  dask         : not installed (pip install 'rfsea-gen[dask]')")
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            dask, t3 = timed(lambda: run_study(study, scheduler=cluster.scheduler_address))
        print(f"  dask, 2 procs: {runs / t3:7.1f} runs/s ({t1 / t3:.2f}x)")
        same = same and csv_text(dask) == csv_text(one)
    print(f"  tables identical: {'yes' if same else 'NO'}")
    print(f"  simulated seconds per wall second, 1 process: {3.0 * runs / t1:.0f}")


if __name__ == "__main__":
    main()
