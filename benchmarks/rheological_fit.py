"""The run's rheological fit (``analysis.fd.run_fit``: two passes of ``aero.rheological.fit_rheological`` and the
modal departures) for every bundled case, at 45 m/s (what ``buffet td CASE --speed 45`` fits) and at the case's
speeds (what ``buffet compare CASE`` fits), each in a fresh process, side by side with a baseline interpreter (the
code before a change) when given, and how good each fit is.

Each process loads the case and computes the in-wind modes on the tables first (they are not the fit's), then
times ``run_fit`` with what it imports at its first call (scipy.optimize), best of ``--repeat``, one BLAS thread.
Target (issue 14 work): ``run_fit`` of iabse-2a at 45 m/s in at most 0.2 s. Usage:

    python benchmarks/rheological_fit.py [--baseline-python PATH] [--repeat 5]

Per fit: the largest per-derivative error over the fitted range (``RheologicalFit.errors``), the largest
departure at a mode and its largest response effect (``RunFit.departure``), the derivatives warned about, and the
model part, the largest ``|RMS(FD on the fit) / RMS(FD on the tables) - 1|`` over outputs and speeds.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

CASES = ("iabse-2a", "iabse-1.1a", "iabse-1.1c", "multisection")
TARGET_S = 0.2
CHILD = """
import json, sys, time, warnings
import numpy as np
from buffet.analysis import fd
from buffet.analysis.configuration import Configuration
from buffet.cases.case import load_case
name, speeds, quality = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
warnings.simplefilter("ignore")  # tables held beyond their V* range and the fit's accuracy, reported by aero
case = load_case(name)
settings = case.analysis if speeds == "case" else case.analysis.replace(speeds_m_s=(float(speeds),))
config = Configuration.of(case, settings)
tables, fitted = (config.with_settings(fd_derivatives=which) for which in ("tables", "rheological_fit"))
fd.in_wind_modes(tables, settings.speeds_m_s)
start = time.perf_counter()
run = fd.run_fit(config)
result = {"seconds": time.perf_counter() - start}
if quality:
    model = max(float(np.max(np.abs(fd.response(fitted, U).rms / fd.response(tables, U).rms - 1)))
                for U in settings.speeds_m_s)
    result.update(error=run.fit.max_error, departure=float(np.nanmax(run.departure.relative_error)),
                  effect=float(np.nanmax(run.departure.response_effect)), warned=len(run.inaccurate), model=model)
print(json.dumps(result))
"""


def child(python, name, speeds, quality) -> dict:
    environment = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    output = subprocess.run([python, "-c", CHILD, name, speeds, "1" if quality else "0"], check=True,
                            capture_output=True, text=True, env=environment).stdout
    return json.loads(output.splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-python", help="interpreter whose buffet is the baseline")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    pythons = {"this tree": sys.executable}
    if args.baseline_python:
        pythons = {"baseline": args.baseline_python, **pythons}
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M')}; load average "
          "{:.2f} {:.2f} {:.2f} before".format(*os.getloadavg()))
    print(f"{'case':<13}{'speeds':<7}{'code':<10}{'best s':>7}{'median s':>9}{'ratio':>6}{'error %':>8}"
          f"{'modes %':>8}{'effect %':>9}{'warned':>7}{'model %':>8}")
    held = True
    for name in CASES:
        for speeds in ("45", "case"):
            # Interleaved, so that both codes see the same load.
            runs = {label: [] for label in pythons}
            quality = {label: child(python, name, speeds, True) for label, python in pythons.items()}
            for label in pythons:
                runs[label].append(quality[label]["seconds"])
            for _ in range(args.repeat - 1):
                for label, python in pythons.items():
                    runs[label].append(child(python, name, speeds, False)["seconds"])
            best = {label: min(times) for label, times in runs.items()}
            for label in pythons:
                q = quality[label]
                ratio = f"{best['baseline'] / best[label]:6.2f}" if "baseline" in best else f"{'':6}"
                median = sorted(runs[label])[len(runs[label]) // 2]
                print(f"{name:<13}{speeds:<7}{label:<10}{best[label]:7.3f}{median:9.3f}{ratio}{100 * q['error']:8.3g}"
                      f"{100 * q['departure']:8.3g}{100 * q['effect']:9.3g}{q['warned']:7d}{100 * q['model']:8.3g}",
                      flush=True)
            if name == "iabse-2a" and speeds == "45":
                held = best["this tree"] <= TARGET_S
    print("load average {:.2f} {:.2f} {:.2f} after".format(*os.getloadavg()))
    print(f"target: run_fit of iabse-2a at 45 m/s <= {TARGET_S} s: {'holds' if held else 'does not hold'}")
    return 0 if held else 1


if __name__ == "__main__":
    sys.exit(main())
