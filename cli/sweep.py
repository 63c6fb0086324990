"""``buffet sweep``: cases x mean speeds x seeds on an executor of the user's choice (in this process, a local
process pool, or a Dask cluster), one resumable results file per case (:mod:`compare.sweep`)."""
from __future__ import annotations

import json
from pathlib import Path

from buffet.cases.case import BUNDLED_CASES
from buffet.cli.run import _speeds
from buffet.cli.td import parse_seeds
from buffet.runs.executors import add_arguments, executor_from_arguments


def register(subparsers) -> None:
    sweep = subparsers.add_parser(
        "sweep",
        help="FD and TD for several cases x speeds x seeds on a process pool or a Dask cluster, resumable",
        description="Run the frequency-domain solver and the time-domain simulator for every CASE at every mean "
        "speed [m/s] and seed, as in 'buffet compare', with all tasks on one executor: a local process pool "
        "(default, one worker per core), this process (--workers 1), a Dask distributed cluster (--scheduler "
        "tcp://HOST:PORT) or a Dask LocalCluster started for the run (--dask-local N). Each task is a pure function "
        "of (case, speed, seed), so the numbers do not depend on the executor. Results go to DIR/<case name>.h5 "
        "(the layout of 'buffet compare', readable by 'buffet report') as each task finishes; running the same "
        "sweep again computes only what is missing, so an interrupted sweep resumes. Bundled cases: "
        f"{', '.join(BUNDLED_CASES)}.",
    )
    sweep.add_argument("cases", metavar="CASE", nargs="+", help="bundled case names or TOML case files")
    sweep.add_argument("--speeds", default=None, metavar="U1,U2,...",
                       help="mean wind speeds [m/s], comma-separated (default: each case's analysis.speeds_m_s)")
    sweep.add_argument("--seeds", default=None, metavar="1-8",
                       help="TD seeds, e.g. 1-8 or 1,3,5 (default: each case's analysis.time_domain.seeds)")
    sweep.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                       help="TD record length per seed [s] (default: each case's analysis.time_domain.duration_s)")
    sweep.add_argument("--study", action="append", default=None, metavar="NAME", dest="studies",
                       help="also run this parametric study (repeatable; see buffet study --help) on every CASE, "
                       "into DIR/study-NAME-<case>.h5")
    sweep.add_argument("--set", action="append", default=None, metavar="STUDY:NAME=VALUE", dest="parameters",
                       help="a parameter of one of the --study studies (repeatable), e.g. "
                       "--set grid-resolution:spacings_B=1,2,4")
    sweep.add_argument("--no-compare", action="store_true",
                       help="run only the --study studies, not the FD/TD comparison of each case")
    sweep.add_argument("-o", "--output", type=Path, default=Path("sweep"), metavar="DIR",
                       help="folder of the results files, one per case (default: sweep)")
    add_arguments(sweep)
    sweep.add_argument("--json", action="store_true", help="print the summary as JSON")
    sweep.set_defaults(handler=_sweep)


def _sweep(args) -> int:
    from buffet.runs.sweep import run_sweep

    speeds = None if args.speeds is None else _speeds(args.speeds)
    seeds = None if args.seeds is None else parse_seeds(args.seeds)
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"--duration {args.duration}: expected a positive record length in seconds")
    studies = _studies(args.studies or (), args.parameters or ())
    summary = run_sweep(args.cases, args.output, speeds=speeds, seeds=seeds, duration_s=args.duration,
                        studies=studies, compare=not args.no_compare, executor=executor_from_arguments(args))
    if args.json:
        print(json.dumps({"files": {name: str(path) for name, path in summary.files.items()},
                          "study_files": {f"{study}:{name}": str(path)
                                          for (study, name), path in summary.study_files.items()},
                          "computed": summary.computed, "skipped": summary.skipped, "executor": summary.executor,
                          "wall_time_s": summary.wall_time_s}, indent=1))
        return 0
    print(f"sweep: {summary.computed} task(s) computed, {summary.skipped} already done, on {summary.executor}, "
          f"{summary.wall_time_s:.1f} s")
    for name, path in summary.files.items():
        print(f"  {name}: {path}")
    for (study, name), path in summary.study_files.items():
        print(f"  study {study} on {name}: {path}")
    return 0


def _studies(names, settings) -> list[tuple[str, dict[str, str]]]:
    """(study, parameters) from --study NAME and --set STUDY:NAME=VALUE."""
    from buffet.studies import STUDIES

    for name in names:
        if name not in STUDIES:
            raise ValueError(f"--study {name!r}: expected one of {', '.join(STUDIES)}")
    if len(set(names)) != len(names):
        raise ValueError(f"--study: each study once, got {', '.join(names)}")
    parameters: dict[str, dict[str, str]] = {name: {} for name in names}
    for item in settings:
        study, colon, assignment = item.partition(":")
        key, equals, value = assignment.partition("=")
        if not colon or not equals or not key.strip():
            raise ValueError(f"--set {item!r}: expected STUDY:NAME=VALUE, e.g. grid-resolution:spacings_B=1,2,4")
        if study not in parameters:
            raise ValueError(f"--set {item!r}: study {study!r} is not one of the --study studies "
                             f"({', '.join(names) or 'none given'})")
        parameters[study][key.strip()] = value.strip()
    return list(parameters.items())
