"""Wind-field generation: buffet (Shinozuka-Deodatis lines + one inverse FFT per process) versus pyconturb 2.7.4.

The IABSE step 2a field (71 deck nodes, u and w, von Karman spectra, Davenport coherence C_u = 10, C_w = 6.5,
U = 30 m/s) and a 201-point field on the same deck, 600 s at dt = 0.1 s (all 3000 frequencies up to the Nyquist
frequency, 5 Hz, as pyconturb simulates). pyconturb runs in a separate benchmark-only venv with the same points,
spectra (computed by wind.field.point_spectra on its frequency grid) and coherence; its fastest frequency chunking
is reported. Usage (see benchmarks/README.md):

    /work/venv/bin/python benchmarks/windgen.py [--pyconturb-python /work/bench-venv/bin/python]
"""
import argparse
import json
import os
import platform
import subprocess
import tempfile
import time
import warnings

import numpy as np

from compare.case import load_case
from timedomain import generate_wind
from wind.field import WindField

U, DURATION, DT = 30.0, 600.0, 0.1
CUTOFF = 0.5 / DT


def fields():
    case = load_case("iabse-2a")
    step_2a = case.wind_field(U)
    nodes = case.model.nodes
    x = np.linspace(nodes[0, 0], nodes[-1, 0], 201)
    points = np.column_stack([x, np.zeros_like(x), np.interp(x, nodes[:, 0], nodes[:, 2])])
    return {"step 2a, 71 points": step_2a, "201 points": WindField(points, U, case.turbulence)}


def run_buffet(field):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the line-variance warning is reported in the table
        start = time.perf_counter()
        wind = generate_wind(field, DURATION, DT, CUTOFF, seed=1)
        elapsed = time.perf_counter() - start
    n_p = field.n_points
    return elapsed, {c: (float(wind.band_target_std[i * n_p:(i + 1) * n_p].mean()),
                         float(wind.sample_std[i * n_p:(i + 1) * n_p].mean())) for i, c in enumerate(wind.components)}


def run_pyconturb(python, field, chunks):
    nt = int(round(DURATION / DT))
    f = np.fft.rfftfreq(nt, DT)
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "spectra.npy")
        spectra = field.point_spectra(f)  # (n_f, n_c, n_p), components u, w
        spectra[0] = 0.0
        np.save(path, spectra)
        decay = {c: field.turbulence.decay[c][0] for c in ("u", "w")}
        sigma = {c: float(field.sigma[field.turbulence.components.index(c)].mean()) for c in ("u", "w")}
        job = dict(points=np.asarray(field.points).tolist(), speed=U, sigma=sigma, decay=decay, spectra=path, nt=nt,
                   T=DURATION, seed=1, chunks=chunks)
        output = subprocess.run([python, os.path.join(os.path.dirname(__file__), "_pyconturb_driver.py")],
                                input=json.dumps(job), capture_output=True, text=True)
        if output.returncode:
            raise RuntimeError(f"pyconturb driver failed:\n{output.stderr}")
    return json.loads(output.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pyconturb-python", default="/work/bench-venv/bin/python",
                        help="python of the venv with pyconturb 2.7.4")
    parser.add_argument("--chunks", default="1,10,100", help="pyconturb nf_chunk values to try")
    args = parser.parse_args()
    chunks = [int(c) for c in args.chunks.split(",")]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"date {time.strftime('%Y-%m-%d')}; U = {U} m/s, {DURATION} s at dt = {DT} s")
    for name, field in fields().items():
        ours, stats = run_buffet(field)
        theirs = run_pyconturb(args.pyconturb_python, field, chunks)
        print(f"{name}: buffet {ours:.2f} s, pyconturb {theirs['best_time_s']:.2f} s (nf_chunk "
              f"{theirs['best_chunk']}; all {theirs['times_s']}; failed {theirs['failures']}), ratio {theirs['best_time_s'] / ours:.1f}")
        for c in ("u", "w"):
            target, sample = stats[c]
            print(f"   {c}: target std below 5 Hz {target:.3f} m/s; buffet sample {sample:.3f}; pyconturb sample "
                  f"{theirs[f'sample_std_{c}']:.3f} (pyconturb rescales to the model's {field.sigma[0 if c == 'u' else 1].mean():.3f})")


if __name__ == "__main__":
    main()
