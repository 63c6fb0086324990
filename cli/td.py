"""Time-domain sub-commands: ``buffet wind`` (generate a turbulence field) and ``buffet td`` (buffeting histories
over several seeds).

Both load a case (a bundled name or a TOML path) and call the public API of :mod:`timedomain` with the case's
model, wind grid, deck, turbulence, span-wise speed factor and time-domain settings; command-line options override
the case's duration, time step and seeds.
"""
import json
import os
import sys
from pathlib import Path

import numpy as np

from buffet.cases.case import BUNDLED_CASES, load_case
from buffet.freqdomain.static import mean_state
from buffet.timedomain import generate_wind
from buffet.timedomain.simulation import prepare_simulation, response_statistics, run_simulation

CASE_HELP = f"a bundled case ({', '.join(BUNDLED_CASES)}) or the path of a TOML case file"


def parse_seeds(text: str) -> list[int]:
    """``"1-8"``, ``"3"`` or ``"1,4,7-9"`` -> distinct non-negative integers in the order given."""
    seeds = []
    for item in text.split(","):
        item = item.strip()
        try:
            if "-" in item:
                first, last = (int(part) for part in item.split("-", 1))
                if last < first:
                    raise ValueError
                seeds.extend(range(first, last + 1))
            else:
                seeds.append(int(item))
        except ValueError:
            raise ValueError(f"--seeds: expected non-negative integers or ranges like 1-8, got {text!r}") from None
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds: expected distinct non-negative integers, got {text!r}")
    return seeds


def _frequencies(text: str) -> list[float]:
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise ValueError(f"--psd-at: expected comma-separated frequencies [Hz], got {text!r}") from None
    if not values or any(not np.isfinite(v) or v < 0 for v in values):
        raise ValueError(f"--psd-at: expected frequencies >= 0 [Hz], got {text!r}")
    return values


def _common(parser):
    parser.add_argument("case", metavar="CASE", help=CASE_HELP)
    parser.add_argument("--speed", type=float, required=True, metavar="U", help="reference mean wind speed [m/s]")
    parser.add_argument("--duration", type=float, metavar="T",
                        help="record length [s], the first part of the period (default: the case's)")
    parser.add_argument("--period", type=float, metavar="T0",
                        help="period of the simulated process [s], at least the duration (default: the largest block "
                        "of correlated processes times the duration, so that each is resolved at 1 / duration)")
    parser.add_argument("--dt", type=float, metavar="DT", help="time step [s], at most 1 / (2 cutoff) "
                        "(default: the case's)")
    parser.add_argument("--cutoff", type=float, metavar="FC", help="highest turbulence frequency [Hz] "
                        "(default: the case's)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def register(subparsers) -> None:
    wind = subparsers.add_parser(
        "wind", help="generate the case's turbulence field (Shinozuka-Deodatis) and check its standard deviations",
        description="Generate the turbulence of the case's wind grid at mean speed U [m/s] by the double-indexed "
        "Shinozuka-Deodatis method (one inverse FFT per process of the line amplitudes of wind.line_amplitudes). "
        "Prints the generation time [s] and, per component, the model's standard deviation I U [m/s], the part of "
        "it below the cut-off frequency, and the sample standard deviation [m/s] (averaged over the points).")
    _common(wind)
    wind.add_argument("--seed", type=int, required=True, metavar="S", help="seed (integer >= 0)")
    wind.add_argument("-o", "--output", metavar="FILE.h5", help="write the histories [m/s] to this HDF5 file "
                      "(needed when the record exceeds the memory budget, which then streams it in chunks)")
    wind.add_argument("--memory-budget", type=float, default=2048.0, metavar="MIB",
                      help="memory the generator may use [MiB] (default 2048)")
    wind.set_defaults(handler=_wind)

    td = subparsers.add_parser(
        "td", help="time-domain buffeting response over several seeds: RMS [m, rad] and Welch PSD",
        description="Simulate the buffeting response of the case at mean speed U [m/s] for each seed: modal "
        "buffeting forces with the case's admittance, rheological self-excited forces (when the case has them) "
        "integrated exactly with a first-order hold, periodic steady state over one period. With --nonlinear, "
        "nonlinear quasi-steady forces (static coefficients at the instantaneous angle of attack, QST: B1 = 0) "
        "integrated by Newmark's average acceleration. Prints per output (\"<point>.<dof>\", y and z in m, theta "
        "in rad) the mean and standard deviation over seeds of the RMS, and the seed-averaged Welch PSD "
        "[m^2/Hz or rad^2/Hz] at the --psd-at frequencies [Hz].")
    _common(td)
    td.add_argument("--seeds", metavar="1-8", help="seeds, e.g. 1-8 or 1,3,5 (default: the case's)")
    td.add_argument("--psd-at", metavar="F1,F2,...", help="frequencies [Hz] at which to print the PSD")
    td.add_argument("--nonlinear", action="store_true", help="nonlinear quasi-steady forces (QST)")
    td.add_argument("-o", "--output", metavar="FILE.h5", help="also write every seed's response histories [m, rad] "
                    "at the case's output points to this HDF5 file (written whole at the end, never half)")
    td.set_defaults(handler=_td)


def _settings(case, args):
    analysis = case.analysis
    return dict(duration=analysis.td_duration_s if args.duration is None else args.duration,
                dt=analysis.td_dt_s if args.dt is None else args.dt,
                cutoff_Hz=analysis.td_cutoff_Hz if args.cutoff is None else args.cutoff, period=args.period)


def _wind(args) -> int:
    case = load_case(args.case)
    settings = _settings(case, args)
    if args.memory_budget <= 0:
        raise ValueError(f"--memory-budget: expected a positive size [MiB], got {args.memory_budget!r}")
    histories = generate_wind(case.wind_field(args.speed), settings["duration"], settings["dt"],
                              settings["cutoff_Hz"], args.seed, period=settings["period"], hdf5_path=args.output,
                              memory_budget_bytes=int(args.memory_budget * 2**20))
    n_p = histories.n_points
    components = {}
    for c, name in enumerate(histories.components):
        columns = slice(c * n_p, (c + 1) * n_p)
        components[name] = {"target_std_m_s": float(histories.target_std[columns].mean()),
                            "band_target_std_m_s": float(histories.band_target_std[columns].mean()),
                            "sample_std_m_s": float(histories.sample_std[columns].mean())}
    report = {"case": case.name, "speed_m_s": args.speed, "seed": args.seed, "points": n_p,
              "samples": int(histories.time.size), "dt_s": settings["dt"], "cutoff_Hz": settings["cutoff_Hz"],
              "generation_time_s": histories.generation_time_s, "components": components, "file": histories.path}
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
        return 0
    print(f"{case.name}: {n_p} points, {histories.time.size} samples of {settings['dt']} s, seed {args.seed}, "
          f"generated in {histories.generation_time_s:.2f} s" + (f", written to {histories.path}"
                                                                  if histories.path else ""))
    print(f"{'component':>9}  {'target std [m/s]':>16}  {'below cut-off':>13}  {'sample std [m/s]':>16}")
    for name, row in components.items():
        print(f"{name:>9}  {row['target_std_m_s']:16.4f}  {row['band_target_std_m_s']:13.4f}  "
              f"{row['sample_std_m_s']:16.4f}")
    return 0


def _td(args) -> int:
    case = load_case(args.case)
    settings = _settings(case, args)
    seeds = case.analysis.td_seeds if args.seeds is None else parse_seeds(args.seeds)
    psd_at = [] if args.psd_at is None else _frequencies(args.psd_at)
    # The same mean state the FD solver linearises about: 0 for the undeformed deck, else the static angle per node.
    alpha = (0.0 if case.analysis.linearisation == "undeformed" else
             mean_state(case.model, case.grid, case.deck, args.speed, case.speed_factor,
                        case.analysis.linearisation).node_alpha)
    simulation = prepare_simulation(case.model, case.grid, case.deck, case.turbulence, args.speed,
                                    speed_factor=case.speed_factor, self_excited=case.analysis.self_excited,
                                    nonlinear=args.nonlinear, alpha=alpha, keys=case.outputs, **settings)
    records = (run_simulation(simulation, seed) for seed in seeds)
    if args.output:
        records = _write_histories(Path(args.output), case.name, records)
    statistics = response_statistics(records)
    psd = statistics.psd_at(psd_at) if psd_at else np.zeros((0, len(statistics.keys)))
    outputs = {key: {"rms_mean": float(statistics.rms_mean[i]), "rms_std": float(statistics.rms_std[i]),
                     "maximum_mean": float(statistics.maximum[:, i].mean()),
                     "minimum_mean": float(statistics.minimum[:, i].mean()),
                     "psd": [float(v) for v in psd[:, i]]} for i, key in enumerate(statistics.keys)}
    report = {"case": case.name, "speed_m_s": args.speed, "seeds": list(seeds), "duration_s": settings["duration"],
              "dt_s": settings["dt"], "nonlinear": bool(args.nonlinear), "psd_frequency_Hz": psd_at,
              "outputs": outputs, "file": args.output}
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
        return 0
    print(f"{case.name} at U = {args.speed} m/s, {len(seeds)} seeds of {settings['duration']} s "
          f"({'nonlinear quasi-steady' if args.nonlinear else 'linear'}); y, z in m, theta in rad")
    print(f"{'output':>16}  {'RMS mean':>11}  {'RMS std':>11}" + "".join(f"  PSD@{f:g}Hz" for f in psd_at))
    for key, row in outputs.items():
        print(f"{key:>16}  {row['rms_mean']:11.4g}  {row['rms_std']:11.3g}" +
              "".join(f"  {v:10.4g}" for v in row["psd"]))
    return 0


HISTORY_UNITS = {"y": "m", "z": "m", "theta": "rad"}


def _write_histories(path: Path, case_name: str, records):
    """Pass the records through, writing each into ``seed_<n>/`` of a temporary file that replaces ``path`` once all
    are in: a killed run leaves no half-written file. Layout: attribute ``case``; ``seed_<n>/time`` [s] and
    ``seed_<n>/<point>.<dof>`` [m or rad], each with ``units`` and ``dims`` attributes."""
    import h5py

    partial = path.with_name(path.name + ".partial")
    with h5py.File(partial, "w") as file:
        file.attrs["case"] = case_name
        for record in records:
            group = file.create_group(f"seed_{record.seed}")
            group.attrs["mean_speed_m_s"] = record.mean_speed
            datasets = [("time", record.time, "s")] + [
                (key, record.responses[:, i], HISTORY_UNITS[key.rsplit(".", 1)[1]]) for i, key in enumerate(record.keys)]
            for name, values, units in datasets:
                dataset = group.create_dataset(name, data=values)
                dataset.attrs["units"] = units
                dataset.attrs["dims"] = ("time",)
            yield record
    os.replace(partial, path)
