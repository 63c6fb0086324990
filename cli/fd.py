"""Frequency-domain sub-commands: ``buffet flutter``, ``buffet modes`` and ``buffet fd``.

Each loads a case (a bundled name or a TOML path) and calls the public API of :mod:`freqdomain` with the case's
model, wind grid, deck, turbulence, span-wise speed factor and analysis settings (linearisation, self-excited
forces, frequency range).
"""
import json
import math

import numpy as np

from buffet.cases.case import BUNDLED_CASES, load_case
from buffet.freqdomain import buffeting_response, flutter, in_wind_modes, mean_state, spectral_response

CASE_HELP = f"a bundled case ({', '.join(BUNDLED_CASES)}) or the path of a TOML case file"


def _floats(text: str) -> list[float]:
    try:
        values = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise ValueError(f"expected comma-separated numbers, got {text!r}") from None
    if not values:
        raise ValueError(f"expected at least one number, got {text!r}")
    return values


def _finite_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


def register(subparsers) -> None:
    flutter_parser = subparsers.add_parser(
        "flutter", help="flutter speed [m/s], frequency [Hz] and unstable mode of a case",
        description="Flutter onset by the p-k method: in-wind modes tracked over mean speed, the first zero "
        "crossing of a damping ratio bracketed and bisected to 0.05 m/s. Prints the flutter speed [m/s] "
        "(reference speed U of the case), the in-wind frequency [Hz] at flutter and the mode that goes unstable "
        "(1-based number of the dry mode it continues).")
    flutter_parser.add_argument("case", metavar="CASE", help=CASE_HELP)
    flutter_parser.add_argument("--speed-max", type=float, default=200.0, metavar="U",
                                help="highest mean speed searched [m/s] (default 200)")
    flutter_parser.add_argument("--json", action="store_true", help="print JSON: flutter_speed_m_s, "
                                "flutter_frequency_Hz, mode")
    flutter_parser.set_defaults(handler=_flutter)

    modes_parser = subparsers.add_parser(
        "modes", help="in-wind frequency [Hz] and damping ratio [-] of every mode versus mean speed [m/s]",
        description="In-wind modes by the p-k method (frequency-dependent aerodynamic matrices iterated to each "
        "mode's own frequency): frequency Im(lambda)/(2 pi) [Hz] and damping ratio -Re(lambda)/|lambda| [-] "
        "(fraction of critical, structural plus aerodynamic) per mode and mean speed [m/s]. A mode whose p-k "
        "iteration finds no consistent frequency is reported as null.")
    modes_parser.add_argument("case", metavar="CASE", help=CASE_HELP)
    modes_parser.add_argument("--speeds", metavar="U1,U2,...", help="mean speeds [m/s], comma-separated "
                              "(default: the case's analysis.speeds_m_s)")
    modes_parser.add_argument("--json", action="store_true", help="print JSON")
    modes_parser.set_defaults(handler=_modes)

    fd_parser = subparsers.add_parser(
        "fd", help="buffeting response at one mean speed: RMS of every output, PSD where asked",
        description="Multimode buffeting by the spectral method at reference mean speed U [m/s]. For every output "
        "of the case (keys '<point>.<dof>': y, z in m, theta in rad) prints the RMS [m or rad], the RMS "
        "acceleration [m/s^2 or rad/s^2] and Davenport's expected extreme in 600 s [m or rad], integrated on a "
        "grid that resolves every in-wind resonance; with --psd-at, the one-sided PSD [m^2/Hz or rad^2/Hz] at "
        "exactly those frequencies [Hz], in that order. Refused at or above the flutter speed.")
    fd_parser.add_argument("case", metavar="CASE", help=CASE_HELP)
    fd_parser.add_argument("--speed", type=float, required=True, metavar="U", help="reference mean speed [m/s]")
    fd_parser.add_argument("--psd-at", metavar="F1,F2,...", help="frequencies [Hz] at which to print the PSD")
    fd_parser.add_argument("--json", action="store_true", help="print JSON: case, speed_m_s, psd_frequency_Hz, "
                           "outputs{key: {rms, rms_acceleration, expected_extreme, psd}}")
    fd_parser.set_defaults(handler=_fd)


def _settings(case):
    return dict(speed_factor=case.speed_factor, linearisation=case.analysis.linearisation)


def _flutter(args) -> int:
    case = load_case(args.case)
    result = flutter(case.model, case.grid, case.deck, speed_max=args.speed_max, **_settings(case))
    report = {"case": case.name, "flutter_speed_m_s": float(result.speed_m_s),
              "flutter_frequency_Hz": float(result.frequency_Hz), "mode": result.mode + 1}
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(f"{case.name}: flutter at U = {report['flutter_speed_m_s']:.2f} m/s, "
              f"f = {report['flutter_frequency_Hz']:.4f} Hz, mode {report['mode']} "
              f"(dry {case.model.frequency_Hz[result.mode]:.4f} Hz)")
    return 0


def _modes(args) -> int:
    case = load_case(args.case)
    speeds = _floats(args.speeds) if args.speeds else list(case.analysis.speeds_m_s)
    modes = in_wind_modes(case.model, case.grid, case.deck, speeds, **_settings(case))
    report = {"case": case.name, "speeds_m_s": [float(u) for u in speeds], "modes": [
        {"mode": j + 1, "dry_frequency_Hz": float(case.model.frequency_Hz[j]),
         "frequency_Hz": [_finite_or_none(v) for v in modes.frequency_Hz[:, j]],
         "damping_ratio": [_finite_or_none(v) for v in modes.damping_ratio[:, j]]}
        for j in range(case.model.n_modes)]}
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(f"{case.name}: in-wind frequency [Hz] / damping ratio [-] per mode")
    print(f"{'U [m/s]':>8}  " + "  ".join(f"{'mode ' + str(j + 1):>17}" for j in range(case.model.n_modes)))
    for u, speed in enumerate(speeds):
        cells = "  ".join(f"{modes.frequency_Hz[u, j]:8.4f} {modes.damping_ratio[u, j]:8.4f}"
                          for j in range(case.model.n_modes))
        print(f"{speed:8.2f}  {cells}")
    return 0


def _fd(args) -> int:
    case = load_case(args.case)
    settings = _settings(case)
    analysis = case.analysis
    result = buffeting_response(case.model, case.grid, case.deck, case.turbulence, args.speed,
                                outputs=case.outputs, self_excited=analysis.self_excited,
                                f_min=analysis.frequency_min_Hz, f_max=analysis.frequency_max_Hz, **settings)
    psd_frequency = _floats(args.psd_at) if args.psd_at else []
    psd = None
    if psd_frequency:
        state = mean_state(case.model, case.grid, case.deck, args.speed, **settings)
        psd = spectral_response(case.model, case.grid, case.deck, case.turbulence, state, psd_frequency,
                                case.outputs, self_excited=analysis.self_excited)
    outputs = {}
    for i, key in enumerate(result.outputs):
        entry = {"rms": float(result.rms[i]), "rms_acceleration": float(result.rms_acceleration[i]),
                 "expected_extreme": float(result.expected_extreme[i])}
        if psd is not None:
            entry["psd"] = [float(v) for v in psd.auto(key)]
        outputs[key] = entry
    report = {"case": case.name, "speed_m_s": float(args.speed), "psd_frequency_Hz": psd_frequency,
              "outputs": outputs}
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(f"{case.name} at U = {args.speed:g} m/s (y, z in m; theta in rad; PSD per Hz)")
    header = f"{'output':<16} {'RMS':>11} {'RMS accel.':>11} {'extreme':>11}"
    print(header + "".join(f" {'PSD@' + format(f, 'g'):>11}" for f in psd_frequency))
    for key, entry in outputs.items():
        row = f"{key:<16} {entry['rms']:11.4g} {entry['rms_acceleration']:11.4g} {entry['expected_extreme']:11.4g}"
        print(row + "".join(f" {v:11.4g}" for v in entry.get("psd", [])))
    return 0
