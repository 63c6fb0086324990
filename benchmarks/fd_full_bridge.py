"""Frequency-domain buffeting of IABSE step 2a (12 modes, 71 wind nodes, u and w, one speed, mean state given):
buffet's two methods against wawi 0.0.19's ``Model.run_freqsim`` as its users run it, side by side in one run.

Usage, with the project's python; ``--wawi-python`` is the python of an environment with wawi 0.0.19::

    python benchmarks/fd_full_bridge.py --wawi-python PYTHON [--speed 45] [--frequencies 3000] [--repeat 7]

- wawi runs in its own environment through ``benchmarks/_wawi_driver.py``: the model built from the benchmark file,
  ``run_freqsim`` with its defaults on ``np.linspace(1e-4, 4, N)`` rad/s (its aerodynamic matrices and wind action
  evaluated on its own reduced set of frequencies and interpolated), best of ``--repeat`` runs (at most 3); a
  second, labelled wawi row limits its OpenBLAS to one thread.
- buffet ``freqdomain.spectral_response`` on the same N frequencies (``omega / 2 pi``), and
  ``freqdomain.line_response`` (the complex-FFT method) on the first N lines of the realisation the time domain
  draws (``wind.draw_lines`` with its default period T0 = 71 x 600 s, so N = 3000 lines reach 0.070 Hz), both at
  the same mean state, best of ``--repeat`` runs after a warm-up. Their RMS on the common grid is compared with
  wawi's.
- A second, labelled buffet row forces the dense path (the co-spectral matrix of each block formed and multiplied
  in), which is what fields without the Markov structure take (span-wise varying speed, Krenk's coherence, coupled
  u and w).

The floor. The modal force cross-spectra ``S_Q = sum_c B_c S_c B_c^T`` are real (Davenport's admittance and the
coherence are real; the admittance is a scalar per frequency and component): per frequency and component,
``B_c S_c`` takes n_m n_p^2 = 12 x 71^2 = 60 492 multiply-adds and ``(B_c S_c) B_c^T`` n_m^2 n_p = 10 224, so two
components and 3000 frequencies take 2 x 3000 x 70 716 = 424.3 million multiply-adds, 0.85 GFLOP. The script
prints that floor in time at this machine's one-thread dgemm rate (measured here), the rate each buffet path
achieves counted against it, and the flops the Markov factorisation of the coherence actually needs (per frequency
and component 3 flops per link and mode for the recurrence, 2 n_m^2 n_p for the Gram product: 0.14 GFLOP).

Also printed: time and peak memory (tracemalloc, around the call) for 1000, 3000 and 10000 frequencies and lines,
which must grow no faster than linearly. Machine, date and load average (before and after) head and close the
output.
"""
import argparse
import contextlib
import json
import os
import platform
import subprocess
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from buffet.cases import load_case
from buffet.freqdomain import line_response, mean_state, spectral_response, wind_field
from buffet.reference import REFERENCE_DIR
from buffet.wind import WindField, draw_lines

HERE = Path(__file__).resolve().parent
CASE_FILE = REFERENCE_DIR / "iabse-tg31" / "step-2a-full-bridge.json"
DURATION_S = 600.0  # the time domain's record: its default period is 71 x 600 s
FLOOR_MULTIPLY_ADDS = 2 * (12 * 71**2 + 12**2 * 71)  # per frequency, two components of 71 processes, 12 modes
CHAIN_FLOPS = 2 * (71 * 12 + 70 * 12 * 3 + 2 * 12**2 * 71)  # per frequency: weights, recurrence, Gram
#: wawi's second row: OpenBLAS limited to one thread (by default it takes every core, and on a shared machine its
#: threads wait on each other); buffet runs its solver on one BLAS thread always.
ONE_BLAS_THREAD = {"OPENBLAS_NUM_THREADS": "1"}


def machine():
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, numpy {np.__version__}")


def load():
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def best_of(function, repeat):
    """Best and median wall time [s] of ``repeat`` calls, and the best CPU time of this process [s] (what other
    processes on the cores inflate least)."""
    times, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        function()
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return min(times), float(np.median(times)), min(cpu)


def peak_memory(function):
    tracemalloc.start()
    function()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def dgemm_rate():
    """One-thread dgemm rate [GFLOP/s] on 1000 x 1000 matrices (best of 5)."""
    a = np.random.default_rng(0).random((1000, 1000))
    with threadpool_limits(limits=1, user_api="blas"):
        seconds = best_of(lambda: a @ a, 5)[0]
    return 2e-9 * 1000**3 / seconds


@contextlib.contextmanager
def dense_path():
    """Every block through its formed co-spectral matrix: the path of fields that are not a Markov chain."""
    original = WindField.markov_chain
    WindField.markov_chain = lambda self, block: None
    try:
        yield
    finally:
        WindField.markov_chain = original


def wawi(python, U, n_frequencies, repeat, environment=None):
    runs = []
    for _ in range(repeat):
        output = subprocess.run([python, str(HERE / "_wawi_driver.py"), str(CASE_FILE), str(U), str(n_frequencies)],
                                capture_output=True, text=True,
                                env=dict(os.environ, MPLBACKEND="Agg", **(environment or {})))
        if output.returncode:
            raise RuntimeError(f"wawi driver failed:\n{output.stderr}")
        runs.append(json.loads(output.stdout.strip().splitlines()[-1]))
    best = min(runs, key=lambda run: run["solve_s"])
    return best["solve_s"], float(np.median([run["solve_s"] for run in runs])), best["rms"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wawi-python", required=True, help="python of the environment with wawi 0.0.19")
    parser.add_argument("--speed", type=float, default=45.0, help="mean wind speed [m/s] (default 45)")
    parser.add_argument("--frequencies", type=int, default=3000, help="frequencies of the common grid")
    parser.add_argument("--repeat", type=int, default=7, help="runs of each buffet timing (wawi: at most 3)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # derivative tables held beyond their V* range: the benchmark's rule
    print(f"{machine()}; {time.strftime('%Y-%m-%d %H:%M')}; {load()} before")
    case = load_case("iabse-2a")
    model, grid, deck, turbulence = case.model, case.grid, case.deck, case.turbulence
    U, n = args.speed, args.frequencies
    state = mean_state(model, grid, deck, U, case.speed_factor, case.analysis.linearisation)
    f = np.linspace(1e-4, 4.0, n) / (2 * np.pi)
    field = wind_field(grid, turbulence, state)
    draw = draw_lines(field, DURATION_S, (n + 0.5) / (71 * DURATION_S), seed=1)
    lines = draw.amplitudes()

    def spectral(frequencies=f):
        return spectral_response(model, grid, deck, turbulence, state, frequencies, case.outputs)

    def on_lines(amplitudes=lines):
        return line_response(model, grid, deck, turbulence, state, amplitudes, case.outputs)

    spectral(f[:50]), on_lines()  # warm-up
    t_spectral = best_of(spectral, args.repeat)
    t_lines = best_of(on_lines, args.repeat)
    with dense_path():
        t_dense = best_of(spectral, max(1, args.repeat // 2))
    t_draw = best_of(lambda: draw_lines(field, DURATION_S, (n + 0.5) / (71 * DURATION_S), seed=1).amplitudes(), 3)
    auto = np.real(np.einsum("fii->fi", spectral().psd))
    rms = dict(zip(case.outputs, np.sqrt(np.trapezoid(auto, f, axis=0))))
    t_wawi, t_wawi_median, rms_wawi = wawi(args.wawi_python, U, n, min(args.repeat, 3))
    t_wawi_one, t_wawi_one_median, _ = wawi(args.wawi_python, U, n, min(args.repeat, 3), ONE_BLAS_THREAD)

    rate = dgemm_rate()
    floor_gflop = 1e-9 * 2 * FLOOR_MULTIPLY_ADDS * n
    print(f"IABSE step 2a at U = {U:g} m/s: {model.n_modes} modes, {grid.n_points} wind nodes, u and w; "
          f"{n} frequencies {f[0]:.3g}-{f[-1]:.3g} Hz (wawi: the same as rad/s); {lines.frequency.size} lines "
          f"{lines.frequency[0]:.3g}-{lines.frequency[-1]:.3g} Hz of the default draw (T0 = {lines.period:g} s)")
    print(f"floor: modal force cross-spectra {floor_gflop:.3f} GFLOP (real, dense), {1e3 * floor_gflop / rate:.0f} ms "
          f"at this core's dgemm rate {rate:.1f} GFLOP/s; the Markov path needs {1e-9 * CHAIN_FLOPS * n:.3f} GFLOP")
    print(f"{'':46s} {'best':>9s} {'median':>9s} {'CPU best':>9s} {'wawi / buffet':>14s} "
          f"{'dense-floor GFLOP/s':>20s}")
    rows = [("buffet spectral_response (Markov path)", t_spectral), ("buffet line_response, complex-FFT method",
                                                                     t_lines),
            ("second row: buffet spectral_response, dense", t_dense)]
    for label, (best, median, cpu) in rows:
        print(f"{label:46s} {1e3 * best:7.1f} ms {1e3 * median:7.1f} ms {1e3 * cpu:6.1f} ms {t_wawi / best:13.1f}x "
              f"{floor_gflop / best:20.2f}")
    print(f"{'wawi 0.0.19 run_freqsim, its defaults':46s} {1e3 * t_wawi:7.1f} ms {1e3 * t_wawi_median:7.1f} ms")
    print(f"{'second row: wawi, one BLAS thread':46s} {1e3 * t_wawi_one:7.1f} ms {1e3 * t_wawi_one_median:7.1f} ms "
          f"(buffet spectral {t_wawi_one / t_spectral[0]:.1f}x, lines {t_wawi_one / t_lines[0]:.1f}x faster)")
    print(f"(the {lines.frequency.size} lines themselves, wind.draw_lines(...).amplitudes(): {1e3 * t_draw[0]:.1f} ms)")
    print(f"{'output':<16} {'RMS buffet':>12} {'RMS wawi':>12} {'difference':>11}")
    for key in case.outputs:
        print(f"{key:<16} {rms[key]:12.5g} {rms_wawi[key]:12.5g} {100 * (rms_wawi[key] / rms[key] - 1):10.2f} %")

    print("growth with the number of frequencies (spectral) and lines (complex-FFT): time, peak traced memory")
    for size in (1000, 3000, 10000):
        grid_f = np.linspace(1e-4, 4.0, size) / (2 * np.pi)
        amplitudes = draw_lines(field, DURATION_S, (size + 0.5) / (71 * DURATION_S), seed=1).amplitudes()
        t_s = best_of(lambda: spectral(grid_f), args.repeat)[0]
        t_l = best_of(lambda: on_lines(amplitudes), args.repeat)[0]
        m_s, m_l = peak_memory(lambda: spectral(grid_f)), peak_memory(lambda: on_lines(amplitudes))
        print(f"  {size:6d}: spectral {1e3 * t_s:7.1f} ms ({1e6 * t_s / size:5.1f} us each), "
              f"{m_s / 2**20:6.1f} MiB; lines {1e3 * t_l:7.1f} ms ({1e6 * t_l / size:5.1f} us each), "
              f"{m_l / 2**20:6.1f} MiB (the lines themselves {amplitudes.amplitude.nbytes / 2**20:.1f} MiB)")
    print(f"{load()} after")


if __name__ == "__main__":
    main()
