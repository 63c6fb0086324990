"""Runs of both solvers for a case over mean speeds and seeds, stored as they finish in one results file.

Each task is a pure function of (case, speed[, seed]) and run settings that returns a result container of
:mod:`compare.results`; tasks run on an executor of :mod:`compare.executors` (in this process, a local process pool
or a Dask cluster) through its engine :func:`compare.executors.run_tasks`, and the parent alone writes the file,
one complete group per finished task. A re-run skips what the file holds. The
physics is the solvers': this module only calls their public functions and reduces their results to the stored
quantities.
"""
from __future__ import annotations

import functools
import time
import warnings
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from buffet.cases.case import BUNDLED_CASES, Case, load_case
from buffet.runs.executors import Executor, Task, make_executor, run_tasks
from buffet.store.results import (
    CaseRecord, FDSpeedResult, ResultsFile, ResultsFileError, RunSettings, SameSeedResult, StabilityResult,
    TDSeedResult,
)

# The stability sweep: in-wind modes at this many speeds from 0 to STABILITY_SPAN times the highest of the run
# speeds and the flutter speed, for the figure of frequency and damping against speed.
STABILITY_POINTS = 41
STABILITY_SPAN = 1.1
# Flutter is searched up to this multiple of the highest run speed (and at least FLUTTER_SEARCH_MIN_M_S).
FLUTTER_SEARCH_FACTOR = 4.0
FLUTTER_SEARCH_MIN_M_S = 150.0
# Welch segments per TD record (timedomain.simulation.response_statistics: Hann, 50 % overlap). Measured on step
# 1.1a at 15 m/s, the integral of the Welch PSD departs from the record's variance by +10, +6, +3 and 0 % for 2, 4, 8
# and 16 segments (narrow-band response, few segments): 8 is the compromise with the resolution 8 / T.
WELCH_SEGMENTS = 8
# Seed of the lines on which the FD line method gives the TD's spectrum (any seed gives the same line energies).
LINE_SEED = 0


def package_version() -> str:
    try:
        return version("buffet")
    except PackageNotFoundError:
        return "unknown"


def torsion_as_equivalent(case: Case) -> bool:
    """IABSE cases report torsion as the equivalent displacement B/2 theta (benchmark README, conventions)."""
    return case.name.startswith("iabse-")


def case_record(case: Case) -> CaseRecord:
    """What a results file keeps of a case."""
    return CaseRecord(
        name=case.name,
        source_text=case.source_text,
        content_hash=case.content_hash,
        outputs=case.outputs,
        deck_width_m=float(case.deck.B),
        torsion_as_equivalent=torsion_as_equivalent(case),
        published_text=None if case.published is None else Path(case.published).read_text(encoding="utf-8"),
        package_version=package_version(),
    )


def run_settings(case: Case, duration_s: float | None = None) -> RunSettings:
    """The case's analysis settings, with the TD record length overridden when given [s]."""
    analysis = case.analysis
    return RunSettings(
        frequency_min_Hz=analysis.frequency_min_Hz,
        frequency_max_Hz=analysis.frequency_max_Hz,
        n_frequencies=analysis.n_frequencies,
        td_duration_s=float(analysis.td_duration_s if duration_s is None else duration_s),
        td_dt_s=analysis.td_dt_s,
        td_cutoff_Hz=analysis.td_cutoff_Hz,
        self_excited=analysis.self_excited,
        linearisation=analysis.linearisation,
    )


@functools.lru_cache(maxsize=4)
def task_case(case_ref: str, content_hash: str) -> Case:
    """The case of a task (comparison, sweep or study), loaded once per process; refuses a case file that changed
    since the run was planned."""
    case = load_case(case_ref)
    if case.content_hash != content_hash:
        raise RuntimeError(f"case {case_ref!r} changed during the run (hash {case.content_hash[:12]}, expected "
                           f"{content_hash[:12]}); start again")
    return case


# --- tasks: pure functions of (case, speed[, seed], settings) ---------------------------------------------------

def stability_task(case_ref: str, content_hash: str, settings: RunSettings, run_speeds: tuple[float, ...]
                   ) -> StabilityResult:
    """Flutter speed and in-wind modes from still air to beyond the run speeds and the flutter speed."""
    from buffet.freqdomain.modes import flutter, in_wind_modes

    case = task_case(case_ref, content_hash)
    highest = max(run_speeds)
    with warnings.catch_warnings():
        # Near and beyond flutter the p-k iteration of the unstable branch may not settle; the solver reports those
        # points as NaN (gaps in the figure) and brackets the onset regardless. The sweep goes past flutter on
        # purpose, so these warnings carry no news for a run.
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            onset = flutter(case.model, case.grid, case.deck, speed_factor=case.speed_factor,
                            linearisation=settings.linearisation,
                            speed_max=max(FLUTTER_SEARCH_FACTOR * highest, FLUTTER_SEARCH_MIN_M_S))
            flutter_speed, flutter_frequency = onset.speed_m_s, onset.frequency_Hz
        except (RuntimeError, ValueError) as error:  # all still damped at speed_max, or a branch lost on the way
            flutter_speed = flutter_frequency = float("nan")
            failure = str(error)
        else:
            failure = None
        top = STABILITY_SPAN * max(highest, flutter_speed if np.isfinite(flutter_speed) else highest)
        # Past flutter a branch may become overdamped and the tracker stops with an error; the sweep then ends
        # at the flutter speed, or at the highest run speed.
        for end in (top, flutter_speed, highest):
            if not np.isfinite(end):
                continue
            speeds = np.linspace(0.0, end, STABILITY_POINTS)
            try:
                modes = in_wind_modes(case.model, case.grid, case.deck, speeds, speed_factor=case.speed_factor,
                                      linearisation=settings.linearisation)
                break
            except (ValueError, RuntimeError):
                if end == highest:
                    raise
    if failure is not None:
        warnings.warn(f"no flutter speed for case {case.name!r}: {failure}", RuntimeWarning, stacklevel=1)
    return StabilityResult(speed_m_s=speeds, frequency_Hz=modes.frequency_Hz, damping_ratio=modes.damping_ratio,
                           flutter_speed_m_s=flutter_speed, flutter_frequency_Hz=flutter_frequency)


def fd_task(case_ref: str, content_hash: str, settings: RunSettings, speed: float) -> FDSpeedResult:
    """FD buffeting PSD and RMS of every output, and the in-wind modes, at one mean speed; and the FD response on
    the TD simulator's own wind lines.

    The FD spectrum is integrated up to the TD cut-off frequency, so that both RMS values cover the same band. The
    lines are those the TD simulator draws (``wind.draw_lines`` with its period, cut-off and evaluation), of seed
    0: the expected energy of each line does not depend on the phases, so what the FD line method gives on them
    (:func:`freqdomain.line_response`, PSD per outer interval) is the spectrum the TD records sample, with the
    frequency discretisation of the lines (the double indexing included) and nothing of the time stepping.
    """
    from buffet.freqdomain import line_response, mean_state, wind_field
    from buffet.freqdomain.response import buffeting_response
    from buffet.wind import draw_lines
    from buffet.wind.amplitudes import default_period

    case = task_case(case_ref, content_hash)
    result = buffeting_response(case.model, case.grid, case.deck, case.turbulence, speed,
                                speed_factor=case.speed_factor, linearisation=settings.linearisation,
                                outputs=case.outputs, self_excited=settings.self_excited,
                                f_min=settings.frequency_min_Hz, f_max=settings.td_cutoff_Hz,
                                duration_s=settings.td_duration_s)
    psd = np.stack([result.psd(output) for output in case.outputs], axis=1)
    state = mean_state(case.model, case.grid, case.deck, speed, case.speed_factor, settings.linearisation)
    field = wind_field(case.grid, case.turbulence, state)
    period = default_period(field, settings.td_duration_s)
    lines = draw_lines(field, settings.td_duration_s, settings.td_cutoff_Hz, LINE_SEED, period=period).amplitudes()
    on_lines = line_response(case.model, case.grid, case.deck, case.turbulence, state, lines, case.outputs,
                             self_excited=settings.self_excited)
    return FDSpeedResult(speed_m_s=speed, frequency_Hz=result.spectra.frequency_Hz, psd=psd, rms=result.rms,
                         mode_frequency_Hz=result.modes.frequency_Hz[0],
                         mode_damping_ratio=result.modes.damping_ratio[0],
                         line_frequency_Hz=on_lines.psd_frequency_Hz, line_psd=on_lines.psd,
                         line_width_Hz=on_lines.interval_width_Hz, line_period_s=float(lines.period))


@functools.lru_cache(maxsize=2)
def _prepared_simulation(case_ref: str, content_hash: str, settings: RunSettings, speed: float):
    """The seed-independent part of a TD simulation (rheological fit, discretisation), once per speed."""
    from buffet.timedomain.simulation import prepare_simulation

    case = task_case(case_ref, content_hash)
    return prepare_simulation(case.model, case.grid, case.deck, case.turbulence, speed,
                              duration=settings.td_duration_s, dt=settings.td_dt_s, cutoff_Hz=settings.td_cutoff_Hz,
                              self_excited=settings.self_excited, alpha=_td_mean_angle(case, settings, speed),
                              speed_factor=case.speed_factor, keys=case.outputs)


def _td_mean_angle(case: Case, settings: RunSettings, speed: float) -> float | np.ndarray:
    """Mean angle of attack of the TD linearisation [rad]: 0 about the undeformed deck, else the static angle of
    each wind node (n_w,), the same ``freqdomain.mean_state`` the FD solver linearises about."""
    if settings.linearisation == "undeformed":
        return 0.0
    from buffet.freqdomain.static import mean_state

    return mean_state(case.model, case.grid, case.deck, speed, case.speed_factor, settings.linearisation).node_alpha


def td_task(case_ref: str, content_hash: str, settings: RunSettings, speed: float, seed: int) -> TDSeedResult:
    """TD response of every output for one seed at one mean speed: Welch PSD, RMS and mean."""
    from buffet.timedomain.simulation import response_statistics, run_simulation

    simulation = _prepared_simulation(case_ref, content_hash, settings, speed)
    statistics = response_statistics([run_simulation(simulation, seed)], WELCH_SEGMENTS)
    return TDSeedResult(speed_m_s=speed, seed=seed, frequency_Hz=statistics.psd_frequency, psd=statistics.psd,
                        rms=statistics.rms[0], mean=statistics.mean[0],
                        duration_s=float(simulation.time_grid.duration),
                        n_segments=statistics.welch_segments, period_s=float(simulation.time_grid.period))


def same_seed_task(case_ref: str, content_hash: str, settings: RunSettings, speed: float, seed: int
                   ) -> SameSeedResult | None:
    """Both solvers on one realisation whose period is the record (:mod:`compare.same_seed`): its hold and fit
    bounds are the deterministic allowance of the statistical checks (:mod:`compare.agreement`). None where the
    same-seed comparison does not apply to the case (it says why in a warning)."""
    from buffet.analysis.same_seed import agreement, same_seed_result, same_seed_run

    case = task_case(case_ref, content_hash)
    try:
        run = same_seed_run(case, speed, seed, duration_s=settings.td_duration_s, dt_s=settings.td_dt_s,
                            self_excited=settings.self_excited)
    except ValueError as error:
        warnings.warn(f"no same-seed bound for case {case.name!r} at U = {speed:g} m/s, so the statistical checks "
                      f"there carry no allowance for the time step and the rheological fit: {error}",
                      RuntimeWarning, stacklevel=1)
        return None
    return same_seed_result(agreement(run))


# --- the run ----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSummary:
    """What a run did: tasks computed and skipped (already in the file), and its wall time [s]."""

    path: Path
    computed: int
    skipped: int
    wall_time_s: float


def worker_case_reference(case_ref, case: Case) -> str:
    """How workers find the case: a bundled case by its name (valid on every machine with buffet installed, also
    the workers of a remote cluster), any other by its absolute path."""
    text = str(case_ref)
    return text if text in BUNDLED_CASES else str(case.path)


def open_results(path, record: CaseRecord, settings: RunSettings) -> ResultsFile:
    """``ResultsFile.open``, with any failure to read an existing file (HDF5 errors of a damaged structure, text
    that does not decode, values that fail validation, groups that vanished) reported as a
    :class:`compare.results.ResultsFileError` that says the file is corrupt and leaves it untouched."""
    try:
        return ResultsFile.open(path, record, settings)
    except ResultsFileError:
        raise
    except (OSError, RuntimeError, ValueError, KeyError, AttributeError, TypeError) as error:
        raise ResultsFileError(f"{path} cannot be read as a buffet results file ({type(error).__name__}: {error}); "
                               "it is corrupt or truncated and will not be appended to") from None


def _store_same_seed(store: ResultsFile, result: SameSeedResult | None) -> None:
    if result is not None:
        store.write_same_seed(result)


@dataclass(frozen=True)
class ComparisonPlan:
    """The tasks still to run for one case into one results file (what the file holds is skipped)."""

    case: Case
    store: ResultsFile
    tasks: tuple[Task, ...]
    skipped: int


def plan_comparison(case_ref, speeds, seeds, path, *, duration_s: float | None = None,
                    case: Case | None = None) -> ComparisonPlan:
    """Open (or create) the results file of ``case_ref`` at ``path`` and list the tasks it does not hold yet:
    the stability sweep, FD at each speed [m/s], TD at each (speed, seed), and the same-seed run of the first
    seed at each speed (its bounds are the deterministic allowance of the agreement checks). Refuses a file of another case or other
    settings, and a corrupt one, before any work (:class:`compare.results.ResultsFileError`)."""
    case = load_case(case_ref) if case is None else case
    reference = worker_case_reference(case_ref, case)
    speeds = tuple(float(speed) for speed in speeds)
    seeds = tuple(int(seed) for seed in seeds)
    if not speeds or any(not speed > 0 for speed in speeds):
        raise ValueError(f"speeds = {speeds}: expected at least one positive mean speed [m/s]")
    if len(set(seeds)) != len(seeds) or any(seed < 0 for seed in seeds):
        raise ValueError(f"seeds = {seeds}: expected distinct non-negative integers")
    settings = run_settings(case, duration_s)
    store = open_results(path, case_record(case), settings)
    content_hash = case.content_hash
    tasks = []
    if not store.has_stability:
        tasks.append(Task(stability_task, (reference, content_hash, settings, speeds), store.write_stability))
    tasks += [Task(fd_task, (reference, content_hash, settings, speed), store.write_fd) for speed in speeds
              if not store.has_fd(speed)]
    tasks += [Task(td_task, (reference, content_hash, settings, speed, seed), store.write_td)
              for speed in speeds for seed in seeds if not store.has_td(speed, seed)]
    if seeds:
        tasks += [Task(same_seed_task, (reference, content_hash, settings, speed, seeds[0]),
                       functools.partial(_store_same_seed, store))
                  for speed in speeds if not store.has_same_seed(speed, seeds[0])]
    skipped = 1 + len(speeds) * (1 + len(seeds) + bool(seeds)) - len(tasks)
    return ComparisonPlan(case, store, tuple(tasks), skipped)


def run_comparison(case_ref: str, speeds, seeds, path, *, duration_s: float | None = None, workers: int = 1,
                   executor: Executor | None = None, progress: bool | None = None) -> RunSummary:
    """Run FD and TD for a case at each speed [m/s] and seed, storing each result in ``path`` as it finishes.

    case_ref : bundled case name or TOML path (workers load it themselves). duration_s : TD record length [s],
    default the case's. workers : local processes (1: in this process), used when no ``executor`` is given.
    executor : any executor of :mod:`compare.executors` (e.g. a Dask cluster). progress : tqdm bar; None = when on
    a terminal. A re-run skips what ``path`` holds; a file of another case or other settings is refused (before
    any work).
    """
    start = time.perf_counter()
    if executor is None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers = {workers!r}: expected at least 1 process")
        executor = make_executor(workers=workers)
    plan = plan_comparison(case_ref, speeds, seeds, path, duration_s=duration_s)
    run_tasks(plan.tasks, executor, description=plan.case.name, progress=progress)
    return RunSummary(Path(path), len(plan.tasks), plan.skipped, time.perf_counter() - start)
