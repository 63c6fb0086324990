"""Runs pyconturb 2.7.4 in the benchmark-only venv (not a project dependency); called by benchmarks/windgen.py.

Reads a JSON job (points, speed, sigma, decay coefficients, an .npy of one-sided spectra on pyconturb's frequency
grid, nt, T, seed, the nf_chunk values to try) and prints JSON: the wall time of each chunking, the best, the sample
std per component and the peak resident memory of this process. The spectra come precomputed from the project's
wind package; the Davenport coherence exp(-C f r / U) is the benchmark's input (IABSE step 2a README), written here
for pyconturb's callable interface, with coherence 0 at f = 0 as the anchor runs it (the f = 0 line carries no
energy; a coherence of 1 there is of rank one and breaks the Cholesky factorisation of any chunk holding it).
"""
import json
import re
import sys
import time

import numpy as np
import pandas as pd
from pyconturb import gen_turb

job = json.loads(sys.stdin.read())
points = np.array(job["points"])
n_p = points.shape[0]
components = [0, 2]  # u, w
columns = [f"{'uvw'[k]}_p{p}" for p in range(n_p) for k in components]
spat = np.array([[k, 0.0, points[p, 0], points[p, 2]] for p in range(n_p) for k in components]).T
spat_df = pd.DataFrame(spat, index=["k", "x", "y", "z"], columns=columns)
spectra = np.load(job["spectra"])  # (n_f, 2, n_p) on rfftfreq(nt, T / nt), components u, w
decay = {0: job["decay"]["u"], 2: job["decay"]["w"]}
U = job["speed"]


def spec_func(f, spat_df, **kwargs):
    k = spat_df.loc["k"].values.astype(int)
    p = np.repeat(np.arange(n_p), 2)
    return spectra[:, np.where(k == 0, 0, 1), p]


def sig_func(spat_df, **kwargs):
    k = spat_df.loc["k"].values.astype(int)
    return np.where(k == 0, job["sigma"]["u"], job["sigma"]["w"])


def wsp_func(spat_df, **kwargs):
    return np.full(spat_df.shape[1], U)


def davenport(ic, freq, r, **kwargs):
    return np.where(freq > 0, np.exp(-decay[ic] * freq * r / U), 0.0)


def peak_rss_MiB():
    """This process's peak resident memory (VmHWM: its own address space, not the parent's, which ru_maxrss
    carries across exec)."""
    with open("/proc/self/status") as status:
        return int(re.search(r"VmHWM:\s+(\d+) kB", status.read()).group(1)) / 1024


results, turb = {}, None
for chunk in job["chunks"]:
    start = time.perf_counter()
    turb = gen_turb(spat_df, T=job["T"], nt=job["nt"], coh_model=davenport, spec_func=spec_func,
                    sig_func=sig_func, wsp_func=wsp_func, seed=job["seed"], nf_chunk=chunk)
    results[chunk] = time.perf_counter() - start
best = min(results, key=results.get)
values = turb.values - turb.values.mean(axis=0)
std = values.std(axis=0)
print(json.dumps({"times_s": {str(k): v for k, v in results.items()}, "best_chunk": best,
                  "best_time_s": results[best], "sample_std_u": std[0::2].tolist(),
                  "sample_std_w": std[1::2].tolist(),
                  "peak_rss_MiB": peak_rss_MiB()}))
