"""Time one wind speed of IABSE step 2a (12 modes, 71 nodes, u and w, 3000 frequencies) with buffet's
frequency-domain solver and with wawi 0.0.19's ``Model.run_freqsim`` (after ``precompute_windaction`` on the
same grid) on the same model, in the same run.

Run with the interpreter of the benchmark environment (see benchmarks/README.md)::

    /work/bench-venv/bin/python benchmarks/fd_full_bridge.py [--speed 30] [--frequencies 3000]

Both solvers get the same modal model, the same wind (von Karman u and w, Davenport coherence along the deck), the
same flutter-derivative tables (converted to Scanlan's notation for wawi with ``aero.notation``), the same
Davenport admittance and the same frequency grid (wawi's aerodynamic matrices and wind action are evaluated on it,
not interpolated from a coarser one). wawi needs a finite-element description of the deck: a chain of beam elements
through the 71 nodes, horizontal (elevation 0) so that the element axes are the section axes of the benchmark, with
the mode shapes on (uy, uz, rx) and rx = -theta (wawi's rx about the deck axis x is nose-down for wind along +y).
RMS values are integrated with the trapezoidal rule on the common grid for both.
"""
import argparse
import resource
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
np.trapz = np.trapezoid  # wawi 0.0.19 calls np.trapz, removed in numpy 2.4

from buffet.aero.admittance import davenport_admittance  # noqa: E402
from buffet.aero.notation import SCANLAN_NAMES, polimi_to_scanlan  # noqa: E402
from buffet.cases.case import load_case  # noqa: E402
from buffet.freqdomain import mean_state, spectral_response  # noqa: E402

def ours(case, U, f):
    state = mean_state(case.model, case.grid, case.deck, U, case.speed_factor, "undeformed")
    tracemalloc.start()
    start = time.perf_counter()
    spectra = spectral_response(case.model, case.grid, case.deck, case.turbulence, state, f, case.outputs)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    auto = np.real(np.einsum("fii->fi", spectra.psd))
    return elapsed, peak, np.sqrt(np.trapezoid(auto, f, axis=0))


def _scanlan_callables(deck):
    """wawi ADs: callables of Scanlan's reduced velocity v = U / (B omega) = V* / (2 pi), from buffet's tables.

    wawi asks for the 18 derivatives one after the other at the same v, so the conversion of the whole row is
    cached on the last v (its cost is then wawi's own per-call overhead, not ours repeated 18 times)."""
    last = {}

    def row(v):
        v = float(v)
        if last.get("v") != v:
            v_star = np.array([2.0 * np.pi * v])
            last["v"], last["row"] = v, polimi_to_scanlan(deck.derivatives.values(v_star, 0.0), v_star)[0]
        return last["row"]

    return {name: (lambda v, k=k: float(row(v)[k])) for k, name in enumerate(SCANLAN_NAMES)}


def wawi_run(case, U, f):
    import beef
    from beef import fe
    from wawi.model import Aero, AeroSection, Model, ModalDry, Windstate
    from wawi.structural import var_from_modal
    from wawi.wind import ADs

    model, deck, turbulence = case.model, case.deck, case.turbulence
    n_nodes = model.nodes.shape[0]
    labels = np.arange(1, n_nodes + 1)
    nodes = np.column_stack([labels, model.nodes[:, 0], np.zeros(n_nodes), np.zeros(n_nodes)])
    part = fe.Part(nodes, beef.nodes_to_beam_element_matrix(labels))
    for element in part.elements:
        element.assign_e2(np.array([0.0, 1.0, 0.0]))
    part.assign_global_dofs()
    part.update_all_geometry()
    phi = np.zeros((6 * n_nodes, model.n_modes))
    phi[1::6] = model.shapes[:, 0, :]
    phi[2::6] = model.shapes[:, 1, :]
    phi[3::6] = -model.shapes[:, 2, :]
    dry = ModalDry({"full": phi}, m=model.modal_mass, omega_n=model.omega, xi0=model.damping_ratio)
    static = deck.static
    section = AeroSection(D=deck.D, B=deck.B, ADs=ADs(ad_type="buffet tables", **_scanlan_callables(deck)),
                          Cd=static.CD * deck.B / deck.D, dCd=static.KD * deck.B / deck.D, Cl=static.CL,
                          dCl=static.KL, Cm=static.CM, dCm=static.KM,
                          admittance=lambda f_star: np.full((4, 3), float(np.ravel(davenport_admittance(f_star))[0])))
    decay = turbulence.decay
    wind = Windstate(U, 90.0, Iu=turbulence.intensity["u"], Iv=0.0, Iw=turbulence.intensity["w"],
                     Cuy=decay["u"][0], Cwy=decay["w"][0], Lux=turbulence.length_scale["u"], Lvx=1.0,
                     Lwx=turbulence.length_scale["w"], spectrum_type="vonKarman", rho=deck.air_density)
    aero = Aero(sections={"deck": section}, element_assignments={"deck": [el.label for el in part.elements]})
    system = Model(aero=aero, eldef=part, modal_dry=dry, windstate=wind, n_dry_modes=model.n_modes)
    system.connect_eldef()
    system.assign_dry_modes()
    omega = 2.0 * np.pi * f
    start = time.perf_counter()
    # wind action on the common grid itself (run_freqsim alone would use 50 log-spaced points and interpolate)
    system.precompute_windaction(omega, omega_reduced=omega, print_progress=False)
    system.run_freqsim(omega, omega_aero=omega, include_action=["aero"], include_selfexcited=["aero"],
                       print_progress=False, ensure_at_peaks=False)
    elapsed = time.perf_counter() - start
    rows = model.output_matrix(case.outputs)
    variance = var_from_modal(omega, system.results.S, rows)
    return elapsed, np.sqrt(variance)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--speed", type=float, default=30.0, help="mean wind speed [m/s]")
    parser.add_argument("--frequencies", type=int, default=3000, help="frequencies of the common grid")
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # derivative tables held beyond their V* range: the benchmark's rule
    case = load_case("iabse-2a")
    f = np.linspace(case.analysis.frequency_min_Hz, case.analysis.frequency_max_Hz, args.frequencies)
    ours(case, args.speed, f[:50])  # warm-up (imports, caches)
    t_ours, peak_ours, rms_ours = ours(case, args.speed, f)
    start_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t_wawi, rms_wawi = wawi_run(case, args.speed, f)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"IABSE step 2a at U = {args.speed:g} m/s: {case.model.n_modes} modes, {case.grid.n_points} wind nodes, "
          f"u and w, {f.size} frequencies {f[0]:g}-{f[-1]:g} Hz")
    print(f"buffet spectral_response: {t_ours:8.2f} s, peak traced memory {peak_ours / 2**20:.0f} MiB")
    print(f"wawi 0.0.19 run_freqsim:  {t_wawi:8.2f} s (process max RSS {rss / 1024:.0f} MiB, "
          f"{start_rss / 1024:.0f} MiB before wawi)")
    print(f"speed-up: {t_wawi / t_ours:.1f} x")
    print(f"{'output':<16} {'RMS buffet':>12} {'RMS wawi':>12} {'difference':>11}")
    for key, a, b in zip(case.outputs, rms_ours, rms_wawi):
        print(f"{key:<16} {a:12.5g} {b:12.5g} {100 * (b / a - 1):10.2f} %")


if __name__ == "__main__":
    main()
