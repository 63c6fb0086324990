"""Sweeps at scale: several cases x mean speeds x seeds on one executor, one resumable results file per case.

A sweep is the union of the comparison runs of its cases (:func:`compare.runner.plan_comparison`): per case the
stability sweep, FD at each speed and TD at each (speed, seed), each task a pure function of (case, speed[, seed])
and the run settings. All tasks of all cases go to one executor (:mod:`compare.executors`: in this process, a local
process pool or a Dask cluster), so the workers stay busy across cases; the parent writes each result into
``DIRECTORY/<case name>.h5`` (the layout of ``buffet compare``, :mod:`compare.results`) as it arrives. Running the
same sweep again computes only what the files do not hold yet, so an interrupted sweep resumes; a file of another
case or of other settings, or a corrupt one, is refused before any task runs.
"""
from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from compare.case import load_case
from compare.executors import Executor, make_executor, run_tasks
from compare.runner import plan_comparison


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: the results file of each case, tasks computed and skipped, where they ran, wall time [s]."""

    files: dict[str, Path]
    computed: int
    skipped: int
    executor: str
    wall_time_s: float


def results_path(directory, case_name: str) -> Path:
    """The results file of a case in a sweep's directory: ``<case name>.h5``, characters other than letters,
    digits, '.', '-' and '_' replaced by '_'."""
    return Path(directory) / f"{re.sub(r'[^A-Za-z0-9._-]', '_', case_name)}.h5"


def run_sweep(cases: Sequence[str], directory, *, speeds: Sequence[float] | None = None,
              seeds: Sequence[int] | None = None, duration_s: float | None = None, executor: Executor | None = None,
              progress: bool | None = None) -> SweepSummary:
    """Run FD and TD for every case at every speed [m/s] and seed into ``directory/<case>.h5``.

    cases : bundled case names or TOML paths. speeds, seeds, duration_s : the same for every case; None takes
    each case's own (``analysis.speeds_m_s``, ``analysis.time_domain.seeds``, ``duration_s``).
    executor : where the tasks run (default: a local process pool, one worker per core).
    Raises ValueError for an empty sweep or two cases of the same name (they would share a file), and
    :class:`compare.results.ResultsFileError` for a corrupt file or one of another case or settings, before any
    task runs.
    """
    start = time.perf_counter()
    if not cases:
        raise ValueError("cases: expected at least one case (a bundled name or a TOML path)")
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"{directory} exists and is not a directory; expected the folder of the results files")
    loaded = [load_case(case_ref) for case_ref in cases]
    files: dict[str, Path] = {}
    for case_ref, case in zip(cases, loaded):
        path = results_path(directory, case.name)
        if path in files.values():
            raise ValueError(f"case {case_ref!r} is named {case.name!r} like another case of the sweep; both would "
                             f"write {path}: give the cases distinct [case] names")
        files[case.name] = path
    directory.mkdir(parents=True, exist_ok=True)
    plans = [plan_comparison(case_ref, case.analysis.speeds_m_s if speeds is None else speeds,
                             case.analysis.td_seeds if seeds is None else seeds, files[case.name],
                             duration_s=duration_s, case=case)
             for case_ref, case in zip(cases, loaded)]
    tasks = [task for plan in plans for task in plan.tasks]
    executor = make_executor() if executor is None else executor
    description = executor.description
    run_tasks(tasks, executor, description=f"sweep of {len(plans)} case(s)", progress=progress)
    return SweepSummary(files=files, computed=len(tasks), skipped=sum(plan.skipped for plan in plans),
                        executor=description, wall_time_s=time.perf_counter() - start)
