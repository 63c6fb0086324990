"""``buffet compare`` (run FD and TD for a case into a results file), ``buffet report`` (figures and HTML from a
results file) and ``buffet demo`` (IABSE step 1.1a at four speeds, then its report)."""
from __future__ import annotations

import json
import time
from pathlib import Path

DEMO_CASE = "iabse-1.1a"
DEMO_SPEEDS_M_S = (15.0, 30.0, 45.0, 60.0)
# The benchmark's own record (600 s) and the case's 8 seeds: on two cores this takes seconds, so the demo need not
# shorten anything.
DEMO_DURATION_S = 600.0
DEMO_SEEDS = 8
DEMO_DIRECTORY = "buffet-report"


def _speeds(text: str) -> tuple[float, ...]:
    try:
        speeds = tuple(float(item) for item in text.split(",") if item.strip())
    except ValueError:
        raise ValueError(f"--speeds {text!r}: expected comma-separated mean speeds in m/s, e.g. 15,30,45") from None
    if not speeds or any(not speed > 0 for speed in speeds):
        raise ValueError(f"--speeds {text!r}: expected positive mean speeds in m/s")
    return speeds


def register(subparsers) -> None:
    compare = subparsers.add_parser(
        "compare",
        help="run the FD solver and the TD simulator for a case into an HDF5 results file",
        description="Run the frequency-domain solver and the time-domain simulator for CASE at each mean speed "
        "(and each seed for TD), and one realisation through both (the first seed, period of the lines = the "
        "record) whose time-step and rheological-fit bound is the allowance of the agreement checks, storing "
        "every result in one HDF5 file as it finishes. A re-run with the same file skips what is there; a file "
        "of another case or other settings is refused. Units: speeds [m/s], durations [s].",
    )
    compare.add_argument("case", metavar="CASE", help="a bundled case name or the path of a TOML case file")
    compare.add_argument("--speeds", type=str, default=None, metavar="U1,U2,...",
                         help="mean wind speeds [m/s], comma-separated (default: the case's analysis.speeds_m_s)")
    compare.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                         help="TD record length per seed [s] (default: the case's analysis.time_domain.duration_s)")
    compare.add_argument("--seeds", type=int, default=None, metavar="N",
                         help="number of TD seeds per speed: seeds 1..N (default: the case's "
                         "analysis.time_domain.seeds)")
    compare.add_argument("-o", "--output", type=Path, default=Path("results.h5"), metavar="FILE",
                         help="HDF5 results file to create or resume (default: results.h5)")
    compare.add_argument("--workers", type=int, default=1, metavar="N",
                         help="worker processes for speeds and seeds (default 1: in this process)")
    compare.add_argument("--json", action="store_true", help="print the agreement table as JSON when done")
    compare.add_argument("--same-seed", action="store_true",
                         help="instead: drive both solvers with one realisation (period of the lines = the record) "
                         "and compare the TD steady state with the FD response sample by sample, per output: "
                         "relative RMS of the difference, worst sample, and the bound from the time step and the "
                         "rheological fit; a failure names the output and the frequency band where they differ. "
                         "Seeds default to the case's first; runs in this process (--workers is not used); exit "
                         "status 1 when an output fails")
    compare.set_defaults(handler=_compare)

    report = subparsers.add_parser(
        "report",
        help="write figures and a self-contained HTML report of a results file",
        description="Read an HDF5 results file (only the file: no solver runs) and write DIR/index.html "
        "(figures embedded, opens offline) and the figures as PNG: PSD overlays [unit^2/Hz] against f [Hz], RMS "
        "against mean speed [m/s], in-wind frequency [Hz] and damping [-] against speed with the flutter speed, "
        "and the agreement table.",
    )
    report.add_argument("results", metavar="RESULTS", type=Path, help="HDF5 results file from buffet compare")
    report.add_argument("-o", "--output", type=Path, default=Path("report"), metavar="DIR",
                        help="folder for index.html and the PNG figures (default: report)")
    report.add_argument("--json", action="store_true", help="print the agreement table as JSON")
    report.set_defaults(handler=_report)

    demo = subparsers.add_parser(
        "demo",
        help="IABSE step 1.1a at 15, 30, 45, 60 m/s, FD and TD, then the report",
        description=f"Run {DEMO_CASE} at {', '.join(f'{u:g}' for u in DEMO_SPEEDS_M_S)} m/s with "
        f"{DEMO_SEEDS} TD seeds of {DEMO_DURATION_S:g} s each, write the results to DIR/results.h5 and the report "
        "to DIR/index.html, and print where the report is.",
    )
    demo.add_argument("-o", "--output", type=Path, default=Path(DEMO_DIRECTORY), metavar="DIR",
                      help=f"folder of the results and the report (default: {DEMO_DIRECTORY})")
    demo.add_argument("--workers", type=int, default=2, metavar="N", help="worker processes (default 2)")
    demo.add_argument("--json", action="store_true", help="print the agreement table as JSON")
    demo.set_defaults(handler=_demo)


def _compare(args) -> int:
    from buffet.cases.case import load_case
    from buffet.runs.runner import run_comparison

    case = load_case(args.case)
    speeds = _speeds(args.speeds) if args.speeds is not None else case.analysis.speeds_m_s
    if args.seeds is not None:
        if args.seeds < 1:
            raise ValueError(f"--seeds {args.seeds}: expected at least 1 seed")
        seeds = tuple(range(1, args.seeds + 1))
    else:
        seeds = case.analysis.td_seeds
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration {args.duration}: expected a positive record length in seconds")
    if args.same_seed:
        return _same_seed(args, speeds, seeds if args.seeds is not None else case.analysis.td_seeds[:1])
    summary = run_comparison(args.case, speeds, seeds, args.output, duration_s=args.duration, workers=args.workers)
    _print_outcome(args.output, args.json, f"{summary.computed} task(s) computed, {summary.skipped} already in "
                   f"{summary.path}, {summary.wall_time_s:.1f} s")
    return 0


def _same_seed(args, speeds, seeds) -> int:
    from buffet.analysis.same_seed import agreements_as_json, run_same_seed

    checked = run_same_seed(args.case, speeds, seeds, args.output, duration_s=args.duration)
    if args.json:
        print(agreements_as_json(checked))
    else:
        for item in checked:
            print(item.message)
        print(f"same seed: {sum(item.passed for item in checked)} of {len(checked)} realisation(s) agree; "
              f"results in {args.output}")
    return 0 if all(item.passed for item in checked) else 1


def _print_outcome(results_path: Path, as_json: bool, headline: str) -> None:
    from buffet.compare import agreement
    from buffet.store.results import read_results

    checks = agreement.all_checks(read_results(results_path))
    if as_json:
        print(agreement.checks_as_json(checks))
        return
    print(headline)
    failed = [check for check in checks if check.passed is False]
    print(f"agreement: {sum(c.passed is True for c in checks)} pass, {len(failed)} fail, "
          f"{sum(c.passed is None for c in checks)} not judged")
    for check in failed:
        print(f"  FAIL {check.group}: {check.item}: {check.target_label} = {check.target:.4g} outside "
              f"[{check.interval.low:.4g}, {check.interval.high:.4g}] ({check.interval.method})")


def _report(args) -> int:
    from buffet.report.page import write_report

    index = write_report(args.results, args.output)
    _print_outcome(args.results, args.json, f"report: {index.resolve()}")
    return 0


def _demo(args) -> int:
    from buffet.report.page import write_report
    from buffet.runs.runner import run_comparison

    start = time.perf_counter()
    directory = Path(args.output)
    directory.mkdir(parents=True, exist_ok=True)
    results = directory / "results.h5"
    run_comparison(DEMO_CASE, DEMO_SPEEDS_M_S, tuple(range(1, DEMO_SEEDS + 1)), results, duration_s=DEMO_DURATION_S,
                   workers=args.workers)
    index = write_report(results, directory)
    if args.json:
        _print_outcome(results, True, "")
        return 0
    _print_outcome(results, False, f"demo: {DEMO_CASE}, {time.perf_counter() - start:.0f} s")
    print(f"report: {index.resolve()}")
    print(f"results: {results.resolve()}")
    return 0
