"""Time-domain simulation of the IABSE step 2a bridge (71 wind nodes, 12 modes, u and w, self-excited forces by
the rheological model): 600 s at dt = 0.1 s, turbulence up to 1 Hz (the case's settings), wind generation included.

The kernels are compiled (or loaded from numba's cache) by a short warm-up first; the timed part is everything a
new speed needs: the rheological fit (twice: at the dry, then at the in-wind modal V*), the state space and its
exact discretisation, the line amplitudes of the wind, the modal force lines and their inverse FFTs, the exact
periodic start and the integration over the record. The fit's per-derivative errors are printed. Usage:

    /work/venv/bin/python benchmarks/td_full_bridge.py [--speed 30] [--seed 1]
"""
import argparse
import os
import platform
import time
import warnings

from buffet.cases.case import load_case
from buffet.timedomain import prepare_simulation, run_simulation

BUDGET_S = 15.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=30.0, help="mean wind speed [m/s]")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    case = load_case("iabse-2a")
    analysis = case.analysis
    settings = dict(duration=analysis.td_duration_s, dt=analysis.td_dt_s, cutoff_Hz=analysis.td_cutoff_Hz,
                    speed_factor=case.speed_factor, keys=case.outputs)
    warnings.simplefilter("ignore")  # derivative tables held beyond their V* range, reported by aero
    warm = prepare_simulation(case.model, case.grid, case.deck, case.turbulence, args.speed, **{**settings,
                              "duration": 100.0})
    run_simulation(warm, args.seed)
    start = time.perf_counter()
    simulation = prepare_simulation(case.model, case.grid, case.deck, case.turbulence, args.speed, **settings)
    prepared = time.perf_counter() - start
    result = run_simulation(simulation, args.seed)
    total = time.perf_counter() - start
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; date {time.strftime('%Y-%m-%d')}")
    fit = simulation.fit
    print(f"step 2a at U = {args.speed} m/s, {settings['duration']} s at dt = {settings['dt']} s, "
          f"{case.model.n_modes} modes, {case.grid.n_points} wind nodes, {fit.n_lags} lags, period "
          f"{simulation.time_grid.period:.0f} s; fit error max {100 * fit.max_error:.1f} % over the measured "
          f"ranges, {100 * fit.max_modal_error:.1f} % at the in-wind modal V*")
    print(fit.error_table())
    print(f"total {total:.2f} s (budget {BUDGET_S} s): fit + state space {prepared:.2f} s, " +
          ", ".join(f"{k} {v:.2f} s" for k, v in result.timings.items()))
    for i, key in enumerate(result.keys):
        print(f"   {key}: RMS {result.responses[:, i].std():.4g}")
    return 0 if total <= BUDGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
