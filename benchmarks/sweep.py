"""Throughput of ``buffet sweep`` with 1 and 2 workers, side by side in one run: the same sweep (default IABSE step 2a,
2 speeds x 4 seeds of 600 s: 1 stability sweep, 2 FD and 8 TD simulations) on each executor, each into a fresh
folder, and the results checked bit-identical across executors.

Throughput is simulations (FD + TD tasks) per minute of wall time, the stability sweep included in the time. The
kernels are compiled (or loaded from numba's cache) by a short warm-up first. Usage:

    /work/venv/bin/python benchmarks/sweep.py [--case iabse-2a] [--speeds 20,30] [--seeds 4] [--duration 600]
                                             [--no-dask]
"""
import argparse
import dataclasses
import os
import platform
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from compare.executors import DaskExecutor, ProcessExecutor, SerialExecutor
from compare.results import read_results
from compare.sweep import run_sweep


def _same(a, b) -> bool:
    pairs = [(a.stability, b.stability)] + [(a.fd[k], b.fd[k]) for k in a.fd] + [(a.td[k], b.td[k]) for k in a.td]
    return set(a.fd) == set(b.fd) and set(a.td) == set(b.td) and all(
        np.array_equal(getattr(x, f.name), getattr(y, f.name), equal_nan=True)
        for x, y in pairs for f in dataclasses.fields(x))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="iabse-2a")
    parser.add_argument("--speeds", default="20,30", help="mean speeds [m/s]")
    parser.add_argument("--seeds", type=int, default=4, help="TD seeds 1..N per speed")
    parser.add_argument("--duration", type=float, default=600.0, help="TD record length [s]")
    parser.add_argument("--no-dask", action="store_true", help="only the local executors")
    args = parser.parse_args()
    speeds = tuple(float(u) for u in args.speeds.split(","))
    seeds = tuple(range(1, args.seeds + 1))
    executors = [("in-process (1 worker)", SerialExecutor), ("process pool, 2 workers", lambda: ProcessExecutor(2))]
    if not args.no_dask:
        executors += [("Dask LocalCluster, 1 worker", lambda: DaskExecutor(local_workers=1)),
                      ("Dask LocalCluster, 2 workers", lambda: DaskExecutor(local_workers=2))]
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}, "
          f"numpy {np.__version__}; {time.strftime('%Y-%m-%d')}")
    print(f"sweep: {args.case}, speeds {speeds} m/s, seeds 1..{args.seeds}, {args.duration:g} s records")
    with tempfile.TemporaryDirectory() as scratch, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_sweep([args.case], Path(scratch) / "warm-up", speeds=speeds[:1], seeds=(1,), duration_s=100.0,
                  executor=SerialExecutor(), progress=False)
        rows, reference = [], None
        for label, make in executors:
            directory = Path(scratch) / label.replace(" ", "_").replace(",", "")
            summary = run_sweep([args.case], directory, speeds=speeds, seeds=seeds, duration_s=args.duration,
                                executor=make(), progress=False)
            results = read_results(next(iter(summary.files.values())))
            simulations = len(results.fd) + len(results.td)
            identical = "reference" if reference is None else ("yes" if _same(reference, results) else "NO")
            reference = reference or results
            rows.append((label, summary.wall_time_s, simulations, identical))
    base = rows[0][2] / rows[0][1]
    print(f"{'executor':<30} {'wall [s]':>9} {'simulations':>11} {'per minute':>10} {'speed-up':>8}  identical")
    for label, wall, simulations, identical in rows:
        rate = simulations / wall
        print(f"{label:<30} {wall:9.1f} {simulations:11d} {60 * rate:10.1f} {rate / base:8.2f}  {identical}")


if __name__ == "__main__":
    main()
