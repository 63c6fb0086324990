"""Sweeps at scale: several cases x mean speeds x seeds on one executor, one resumable results file per case.

A sweep is the union of the comparison runs of its cases (:func:`compare.runner.plan_comparison`): per case the
stability sweep, FD at each speed and TD at each (speed, seed), each task a pure function of (case, speed[, seed])
and the run settings. All tasks of all cases go to one executor (:mod:`compare.executors`: in this process, a local
process pool or a Dask cluster), so the workers stay busy across cases; the parent writes each result into
``DIRECTORY/<case name>.h5`` (the layout of ``buffet compare``, :mod:`compare.results`) as it arrives. Running the
same sweep again computes only what the files do not hold yet, so an interrupted sweep resumes; a file of another
case or of other settings, or a corrupt one, is refused before any task runs.

Study parameters: each study of :mod:`compare.studies` (``studies=[(name, parameters)]``) adds, per case, the tasks
of its variants (``compare.studies.base.plan_study``: pure ``run_task`` of (case, variant parameters, speed, seed))
to the same executor, stored in ``DIRECTORY/study-<name>-<case name>.h5`` (the study file layout).
"""
from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from collections.abc import Mapping

from buffet.cases.case import load_case
from buffet.runs.executors import Executor, make_executor, run_tasks
from buffet.runs.runner import plan_comparison


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: the results file of each case (``files``; keys the case names) and of each study run
    (``study_files``; keys ``(study, case name)``), tasks computed and skipped, where they ran, wall time [s]."""

    files: dict[str, Path]
    study_files: dict[tuple[str, str], Path]
    computed: int
    skipped: int
    executor: str
    wall_time_s: float


def results_path(directory, case_name: str) -> Path:
    """The results file of a case in a sweep's directory: ``<case name>.h5``, characters other than letters,
    digits, '.', '-' and '_' replaced by '_'."""
    return Path(directory) / f"{re.sub(r'[^A-Za-z0-9._-]', '_', case_name)}.h5"


def study_path(directory, study: str, case_name: str) -> Path:
    """The study file of a study run on a case in a sweep's directory: ``study-<study>-<case name>.h5``."""
    return results_path(directory, f"study-{study}-{case_name}")


def run_sweep(cases: Sequence[str], directory, *, speeds: Sequence[float] | None = None,
              seeds: Sequence[int] | None = None, duration_s: float | None = None,
              studies: Sequence[tuple[str, Mapping[str, object]]] = (), compare: bool = True,
              executor: Executor | None = None, progress: bool | None = None) -> SweepSummary:
    """Run FD and TD for every case at every speed [m/s] and seed into ``directory/<case>.h5``.

    cases : bundled case names or TOML paths. speeds, seeds, duration_s : the same for every case; None takes
    each case's own (``analysis.speeds_m_s``, ``analysis.time_domain.seeds``, ``duration_s``).
    studies : (study name, its parameters as for ``buffet study --set``) pairs, each run on every case.
    compare : whether to run the FD/TD comparison of each case (False: the studies only).
    executor : where the tasks run (default: a local process pool, one worker per core).
    Raises ValueError for an empty sweep or two cases of the same name (they would share a file), and
    :class:`compare.results.ResultsFileError` for a corrupt file or one of another case or settings, before any
    task runs.
    """
    start = time.perf_counter()
    if not cases:
        raise ValueError("cases: expected at least one case (a bundled name or a TOML path)")
    if not compare and not studies:
        raise ValueError("compare = False and no studies: the sweep would have nothing to run")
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
    tasks, skipped = [], 0
    if compare:
        for case_ref, case in zip(cases, loaded):
            plan = plan_comparison(case_ref, case.analysis.speeds_m_s if speeds is None else speeds,
                                   case.analysis.td_seeds if seeds is None else seeds, files[case.name],
                                   duration_s=duration_s, case=case)
            tasks += plan.tasks
            skipped += plan.skipped
    study_files: dict[tuple[str, str], Path] = {}
    if studies:
        from buffet.studies.base import StudyOptions, plan_study

        for name, parameters in studies:
            options = StudyOptions(speeds_m_s=None if speeds is None else tuple(speeds),
                                   seeds=None if seeds is None else tuple(seeds), duration_s=duration_s,
                                   parameters=dict(parameters))
            for case_ref, case in zip(cases, loaded):
                path = study_files[(name, case.name)] = study_path(directory, name, case.name)
                pending, done = plan_study(name, case_ref, path, options)
                tasks += pending
                skipped += done
    executor = make_executor() if executor is None else executor
    description = executor.description
    run_tasks(tasks, executor, description=f"sweep of {len(loaded)} case(s)", progress=progress)
    return SweepSummary(files=files if compare else {}, study_files=study_files, computed=len(tasks),
                        skipped=skipped, executor=description, wall_time_s=time.perf_counter() - start)
