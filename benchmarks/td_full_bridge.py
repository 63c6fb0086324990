"""Time-domain throughput on IABSE step 2a (71 wind nodes, 12 modes, u and w, rheological self-excited forces):
``buffet td iabse-2a --speed 45 --duration 600 --dt 0.1`` run as a user runs it, one seed and eight, beyond the
start-up of ``buffet --help``, side by side with a baseline interpreter (the code before a change) when given,
then where the time of one process goes, stage by stage.

Targets (issue 14): one seed at most 1.5 s beyond start-up, each further seed at most 1 s. Each command is timed
best of ``--repeat`` (wall clock of the whole process, so imports, the rheological fit and the wind are in), with
OPENBLAS_NUM_THREADS=1 as the CLI sets it. Usage:

    python benchmarks/td_full_bridge.py [--baseline-python PATH] [--repeat 3]

``--baseline-python``: an interpreter whose ``buffet`` is the baseline (e.g. a venv with the previous commit
installed). The exit status is 0 when the targets hold for this tree.
"""
import argparse
import os
import platform
import subprocess
import sys
import time
import warnings

# The in-process stages run as the CLI runs them: one BLAS thread (set before numpy is imported).
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

from buffet.analysis import fd, td  # noqa: E402  (after the thread settings)
from buffet.analysis.configuration import Configuration  # noqa: E402
from buffet.cases.case import load_case  # noqa: E402

TARGET_FIRST_S = 1.5
TARGET_FURTHER_S = 1.0
CLI = "import sys; from buffet.cli import main; sys.exit(main(sys.argv[1:]))"
TD = ["td", "iabse-2a", "--speed", "45", "--duration", "600", "--dt", "0.1"]


def wall(python, argv, repeat, script=True) -> float:
    """Best wall time [s] of ``python -c CLI argv`` (or of ``python argv``) over ``repeat`` runs."""
    environment = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([python, *(["-c", CLI] if script else []), *argv], check=True, capture_output=True,
                       env=environment)
        best = min(best, time.perf_counter() - start)
    return best


def command_times(python, repeat) -> dict:
    start_up = wall(python, ["--help"], repeat)
    one = wall(python, TD + ["--seeds", "1"], repeat)
    eight = wall(python, TD + ["--seeds", "1-8"], repeat)
    return {"start-up": start_up, "1 seed beyond start-up": one - start_up, "each further seed": (eight - one) / 7}


def stages() -> list:
    """Where the time of one process goes: imports, case, fit, preparation, then each of three seeds by stage."""
    bare = wall(sys.executable, ["-c", "pass"], 3, script=False)
    rows = [("imports of a td run (numpy, scipy, buffet), fresh interpreter",
             wall(sys.executable, ["-c", "import buffet.analysis.td"], 3, script=False) - bare)]
    warnings.simplefilter("ignore")  # the derivative tables held beyond their V* range, reported by aero
    start = time.perf_counter()
    case = load_case("iabse-2a")
    config = Configuration.of(case, case.analysis.replace(speeds_m_s=(45.0,), td_duration_s=600.0, td_dt_s=0.1))
    rows.append(("case", time.perf_counter() - start))
    start = time.perf_counter()
    fd.run_fit(config)
    rows.append(("rheological fit (once per process)", time.perf_counter() - start))
    start = time.perf_counter()
    simulation = td.simulation(config, 45.0)
    rows.append(("mean state, state space, discretisation, A_m at the lines", time.perf_counter() - start))
    for seed in (1, 2, 3):
        start = time.perf_counter()
        record = td.record(simulation, seed)
        total = time.perf_counter() - start
        split = ", ".join(f"{name} {value:.2f}" for name, value in record.timings.items())
        rows.append((f"seed {seed}: {split}", total))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-python", help="interpreter whose buffet is the baseline")
    parser.add_argument("--repeat", type=int, default=3, help="runs per command (best kept)")
    args = parser.parse_args()
    print(f"machine: {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores; date "
          f"{time.strftime('%Y-%m-%d %H:%M')}; load average at start {os.getloadavg()[0]:.2f}")
    columns = {"this tree": command_times(sys.executable, args.repeat)}
    if args.baseline_python:
        columns = {"baseline": command_times(args.baseline_python, args.repeat), **columns}
    print(f"buffet {' '.join(TD)}, best of {args.repeat}, wall [s]:")
    print(f"{'':>24}" + "".join(f"{name:>12}" for name in columns) + ("   ratio" if len(columns) == 2 else ""))
    ours = columns["this tree"]
    for row in ours:
        line = f"{row:>24}" + "".join(f"{values[row]:12.2f}" for values in columns.values())
        if len(columns) == 2:
            line += f"   {columns['baseline'][row] / ours[row]:5.2f}"
        print(line)
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    print("one process, in-process stages [s]:")
    for name, seconds in stages():
        print(f"  {seconds:6.2f}  {name}")
    held = ours["1 seed beyond start-up"] <= TARGET_FIRST_S and ours["each further seed"] <= TARGET_FURTHER_S
    print(f"targets: 1 seed <= {TARGET_FIRST_S} s beyond start-up, each further seed <= {TARGET_FURTHER_S} s: "
          f"{'held' if held else 'NOT held'}")
    return 0 if held else 1


if __name__ == "__main__":
    raise SystemExit(main())
