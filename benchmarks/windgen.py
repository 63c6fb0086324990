"""Wind-field generation: buffet (Shinozuka-Deodatis lines, FFT form of Deodatis) versus pyconturb 2.7.4.

The IABSE step 2a field (71 deck nodes, u and w, von Karman spectra, Davenport coherence C_u = 10, C_w = 6.5,
U = 30 m/s) and a 201-point field on the same deck, 600 s at dt = 0.1 s (all 3000 frequencies up to the Nyquist
frequency, 5 Hz, as pyconturb simulates). buffet's period is its default, n_max x 600 s (each process resolved
at 1 / 600 Hz, as pyconturb's record resolves it), the record the first 600 s. pyconturb runs in a separate
benchmark-only venv with the same points, spectra (computed by wind.field.point_spectra on its frequency grid) and
coherence; its fastest frequency chunking is reported.

Same target statistics: the std of u and w at every point against the model's std below 5 Hz, in units of the
sampling error of one 600 s record of a Gaussian process, sigma_err / sigma = sqrt(int_0^fc G^2 df / T) / (2 sigma^2)
(the sample variance has variance int G^2 df / T, G one-sided). Usage (see benchmarks/README.md):

    /work/venv/bin/python benchmarks/windgen.py [--pyconturb-python /work/bench-venv/bin/python]
"""
import argparse
import json
import os
import platform
import subprocess
import tempfile
import time

import numpy as np

from buffet.cases.case import load_case
from buffet.timedomain import generate_wind
from buffet.wind.field import WindField

U, DURATION, DT = 30.0, 600.0, 0.1
CUTOFF = 0.5 / DT


def fields():
    case = load_case("iabse-2a")
    step_2a = case.wind_field(U)
    nodes = case.model.nodes
    x = np.linspace(nodes[0, 0], nodes[-1, 0], 201)
    points = np.column_stack([x, np.zeros_like(x), np.interp(x, nodes[:, 0], nodes[:, 2])])
    return {"step 2a, 71 points": step_2a, "201 points": WindField(points, U, case.turbulence)}


def sampling_error(field, band_std):
    """Relative standard error of the std of one record of DURATION per process, (n,)."""
    f = np.linspace(0.0, CUTOFF, 50001)
    spectra = field.point_spectra(f).reshape(f.size, -1)
    return 0.5 * np.sqrt(np.trapezoid(spectra**2, f, axis=0) / DURATION) / band_std**2


def run_buffet(field):
    start = time.perf_counter()
    wind = generate_wind(field, DURATION, DT, CUTOFF, seed=1)
    elapsed = time.perf_counter() - start
    return elapsed, wind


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
          f"date {time.strftime('%Y-%m-%d %H:%M')}; U = {U} m/s, {DURATION} s at dt = {DT} s")
    for name, field in fields().items():
        ours, wind = run_buffet(field)
        theirs = run_pyconturb(args.pyconturb_python, field, chunks)
        period = wind.time.size  # samples of the record; the period is in the generator's line grid
        print(f"{name}: buffet {ours:.2f} s, pyconturb {theirs['best_time_s']:.2f} s (nf_chunk "
              f"{theirs['best_chunk']}; all {theirs['times_s']}; failed {list(theirs['failures'])}), ratio "
              f"{theirs['best_time_s'] / ours:.1f} ({period} samples)")
        error = sampling_error(field, wind.band_target_std)
        n_p = field.n_points
        for c, component in enumerate(wind.components):
            columns = slice(c * n_p, (c + 1) * n_p)
            target, sigma_err = wind.band_target_std[columns], error[columns]
            model = field.sigma[c]
            ours_std = wind.sample_std[columns]
            theirs_std = np.asarray(theirs[f"sample_std_{component}"])
            print(f"   {component}: target std below 5 Hz {target.mean():.3f} m/s (model {model.mean():.3f}); "
                  f"sampling error of one record {100 * sigma_err.mean():.1f} %")
            for label, std, reference in (("buffet", ours_std, target), ("pyconturb", theirs_std, target)):
                z = (std / reference - 1.0) / sigma_err
                print(f"      {label:9s} mean {std.mean():.3f} m/s ({100 * (std.mean() / reference.mean() - 1):+.1f} %)"
                      f", per point {std.min():.3f} to {std.max():.3f}; deviation / sampling error: mean "
                      f"{z.mean():+.2f}, largest |.| {np.abs(z).max():.2f}")


if __name__ == "__main__":
    main()
