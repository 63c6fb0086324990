"""Throughput of ``buffet sweep`` with 1 and 2 workers, side by side in one run: the same sweep (default IABSE step 2a,
2 speeds x 8 seeds of 600 s: 1 stability sweep, 2 FD and 16 TD simulations) with each executor, each as a fresh
``buffet sweep`` process into a fresh folder (so each pays its own start-up: imports, numba's cache, a Dask
cluster), and the results checked bit-identical across executors.

Throughput is simulations (FD + TD tasks) per minute of wall time of the whole command, the stability sweep
included. Usage:

    .venv/bin/python benchmarks/sweep.py [--case iabse-2a] [--speeds 20,30] [--seeds 8] [--duration 600]
                                             [--no-dask]
"""
import argparse
import dataclasses
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from buffet.store.results import read_results
from buffet.runs.sweep import results_path

BUFFET = [sys.executable, "-c", "import sys; from buffet.cli import main; sys.exit(main())"]


def _same(a, b) -> bool:
    pairs = [(a.stability, b.stability)] + [(a.fd[k], b.fd[k]) for k in a.fd] + [(a.td[k], b.td[k]) for k in a.td]
    return set(a.fd) == set(b.fd) and set(a.td) == set(b.td) and all(
        np.array_equal(getattr(x, f.name), getattr(y, f.name), equal_nan=True)
        for x, y in pairs for f in dataclasses.fields(x))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="iabse-2a")
    parser.add_argument("--speeds", default="20,30", help="mean speeds [m/s]")
    parser.add_argument("--seeds", type=int, default=8, help="TD seeds 1..N per speed")
    parser.add_argument("--duration", type=float, default=600.0, help="TD record length [s]")
    parser.add_argument("--no-dask", action="store_true", help="only the local executors")
    args = parser.parse_args()
    executors = [("in-process (1 worker)", ["--workers", "1"]), ("process pool, 2 workers", ["--workers", "2"])]
    if not args.no_dask:
        executors += [("Dask LocalCluster, 1 worker", ["--dask-local", "1"]),
                      ("Dask LocalCluster, 2 workers", ["--dask-local", "2"])]
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}, "
          f"numpy {np.__version__}; {time.strftime('%Y-%m-%d %H:%M')}; load average before "
          f"{os.getloadavg()[0]:.1f}")
    print(f"sweep: {args.case}, speeds {args.speeds} m/s, seeds 1..{args.seeds}, {args.duration:g} s records")
    rows, reference = [], None
    with tempfile.TemporaryDirectory() as scratch:
        for label, options in executors:
            directory = Path(scratch) / options[-2].strip("-") / options[-1]
            start = time.perf_counter()
            subprocess.run(BUFFET + ["sweep", args.case, "--speeds", args.speeds, "--seeds", f"1-{args.seeds}",
                                     "--duration", str(args.duration), "-o", str(directory), *options],
                           check=True, capture_output=True)
            wall = time.perf_counter() - start
            results = read_results(results_path(directory, args.case))
            simulations = len(results.fd) + len(results.td)
            identical = "reference" if reference is None else ("yes" if _same(reference, results) else "NO")
            reference = reference or results
            rows.append((label, wall, simulations, identical))
    base = rows[0][2] / rows[0][1]
    print(f"{'executor':<30} {'wall [s]':>9} {'simulations':>11} {'per minute':>10} {'speed-up':>8}  identical")
    for label, wall, simulations, identical in rows:
        rate = simulations / wall
        print(f"{label:<30} {wall:9.1f} {simulations:11d} {60 * rate:10.1f} {rate / base:8.2f}  {identical}")
    print(f"load average after {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
