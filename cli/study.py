"""``buffet study NAME CASE``: a parametric study (thesis 5.2.2, 5.3.2, 6.2-6.4) of FD and TD runs into an HDF5 study
file, then its report page."""
from __future__ import annotations

from pathlib import Path


def _speeds(text: str) -> tuple[float, ...]:
    from buffet.studies.base import parse_floats

    try:
        return parse_floats(text)
    except ValueError:
        raise ValueError(f"--speeds {text!r}: expected comma-separated mean speeds in m/s, e.g. 15,30,45") from None


def _settings(items) -> dict[str, str]:
    parameters = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set {item!r}: expected NAME=VALUE (a study parameter; see buffet study --help)")
        parameters[name.strip()] = value.strip()
    return parameters


def _describe() -> str:
    from buffet.studies import STUDIES

    return "; ".join(f"{name}: {title}" for name, (_, title) in STUDIES.items())


def register(subparsers) -> None:
    from buffet.runs.executors import add_arguments
    from buffet.studies import STUDIES

    study = subparsers.add_parser(
        "study",
        help="run a parametric study (FD and TD) into an HDF5 study file and write its report",
        description="Run study NAME on CASE: every variant with the frequency-domain solver and the time-domain "
        "simulator at each mean speed [m/s] (TD for each seed), stored in an HDF5 study file as each run finishes "
        "(a re-run resumes; a file of another study, case or options is refused), then DIR/index.html with the "
        "study's tables and figures. Studies: " + _describe() + ". Each study's parameters (--set) are listed in "
        "the README, section Studies; an unknown one is an error that lists them.",
    )
    study.add_argument("name", metavar="NAME", choices=tuple(STUDIES), help=f"one of {', '.join(STUDIES)}")
    study.add_argument("case", metavar="CASE", nargs="?", default=None,
                       help="a bundled case name or a TOML case path (default: the study's default case)")
    study.add_argument("--speeds", default=None, metavar="U1,U2,...",
                       help="mean wind speeds [m/s] (default: the case's analysis.speeds_m_s)")
    study.add_argument("--seeds", type=int, default=None, metavar="N",
                       help="TD seeds 1..N per speed and variant (default: the case's seeds)")
    study.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                       help="TD record length [s] (default: the case's)")
    study.add_argument("--period", type=float, default=None, metavar="SECONDS",
                       help="period T0 of the TD wind lines [s] (default: the TD simulator's)")
    study.add_argument("--set", action="append", default=None, metavar="NAME=VALUE", dest="parameters",
                       help="a study parameter (repeatable), e.g. --set spacings_B=1,2,4")
    study.add_argument("-o", "--output", type=Path, default=None, metavar="FILE",
                       help="HDF5 study file to create or resume (default: study-NAME.h5)")
    study.add_argument("--report", type=Path, default=None, metavar="DIR",
                       help="folder of the report (default: study-NAME-report)")
    add_arguments(study, default_workers_help="1: in this process")
    study.set_defaults(handler=_study)


def _study(args) -> int:
    from buffet.runs.executors import executor_from_arguments
    from buffet.studies.base import StudyOptions, run_study, study_module
    from buffet.studies.report import write_study_report

    module = study_module(args.name)
    if args.seeds is not None and args.seeds < 1:
        raise ValueError(f"--seeds {args.seeds}: expected at least 1 seed")
    options = StudyOptions(speeds_m_s=None if args.speeds is None else _speeds(args.speeds),
                           seeds=None if args.seeds is None else tuple(range(1, args.seeds + 1)),
                           duration_s=args.duration, period_s=args.period, parameters=_settings(args.parameters))
    if args.workers is None and args.scheduler is None and args.dask_local is None:
        args.workers = 1
    output = args.output or Path(f"study-{args.name}.h5")
    summary = run_study(args.name, args.case or module.DEFAULT_CASE, output, options,
                        executor=executor_from_arguments(args))
    index = write_study_report(output, args.report or Path(f"study-{args.name}-report"))
    print(f"{args.name}: {summary.computed} run(s) computed, {summary.skipped} already in {summary.path}, "
          f"{summary.wall_time_s:.1f} s; report {index}")
    return 0
