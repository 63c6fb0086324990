"""What every parametric study shares: parameters, tasks, the two solver calls, the study file plan and the run.

A study is a module of :mod:`buffet.studies` with

- ``NAME`` (the ``buffet study NAME`` word), ``TITLE``, ``DEFAULT_CASE`` and ``PARAMETERS`` (name ->
  :class:`Parameter`, the study's own options, given on the command line as ``--set name=value``);
- ``tasks(case, settings, given) -> list[Task]``: every (variant, solver, speed[, seed]) run of the study, with
  the parameters as given (names and text), resolved by :func:`resolve_parameters` (an unknown name is an error);
- ``run_task(task) -> TaskResult``: one run, a pure function of the task (it loads the case by path and content
  hash, so it runs the same in a worker process or a sweep);
- ``section(stored, folder) -> Section``: tables and figures for the report, from the study file only.

A task names a *variant* (a grid, a coherence model, a mean-wind profile, a shape, a gust), the solver (``fd`` or
``td``), the mean speed and, for TD, the seed. Each variant's configuration is the case's with some inputs replaced
(:meth:`Task.configuration`), run through the solver-call layer (:mod:`buffet.analysis`) like every other run.
Results go to a study file (:mod:`buffet.store.studies`), one complete group per task.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from buffet.analysis import fd, td
from buffet.analysis.configuration import Configuration
from buffet.cases.case import Case
from buffet.cases.settings import AnalysisSettings
from buffet.cases.syntax import parse_numbers
from buffet.compare.statistics import mean_square_error, seed_interval
from buffet.report.html import Figure, ReportFolder
from buffet.runs.executors import Executor, Plan, SerialExecutor, run_plans
from buffet.runs.executors import Task as ExecutorTask
from buffet.runs.runner import case_reference, task_configuration
from buffet.store.results import output_units, package_version
from buffet.store.studies import StoredStudy, StudyFile, TaskResult, task_key
from buffet.studies import STUDIES

SOLVERS = ("fd", "td")
#: The fixed allowance the study tables add to the TD RMS interval for the time discretisation [1].
TD_RMS_ALLOWANCE = 0.01


# --- parameters --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Parameter:
    """A study's own option: default value, how to read it from text (``--set name=value``), what it is."""

    default: object
    parse: object
    description: str


def parse_floats(text) -> tuple[float, ...]:
    """Comma-separated numbers (the one list syntax, :func:`buffet.cases.syntax.parse_numbers`), or a sequence of
    numbers, as a tuple of floats."""
    if isinstance(text, str):
        return parse_numbers(text)
    return tuple(float(item) for item in np.atleast_1d(text))


def parse_float(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{text!r}: expected a number") from None


def parse_text(text) -> str:
    return str(text)


def resolve_parameters(study, given: Mapping[str, object]) -> dict[str, object]:
    """The study's parameters: defaults overridden by ``given`` (parsed); an unknown name is an error."""
    known = study.PARAMETERS
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ValueError(f"study {study.NAME!r}: unknown parameter {unknown[0]!r}; expected one of "
                         f"{', '.join(known) or '(none)'}")
    resolved = {}
    for name, parameter in known.items():
        if name in given:
            try:
                resolved[name] = parameter.parse(given[name])
            except ValueError as error:
                raise ValueError(f"study {study.NAME!r}: parameter {name} = {given[name]!r}: {error}") from None
        else:
            resolved[name] = parameter.default
    return resolved


def study_module(name: str):
    """The module of a study by its command name (``grid-resolution`` -> buffet.studies.grid_resolution)."""
    if name not in STUDIES:
        raise ValueError(f"study {name!r} is unknown; expected one of {', '.join(STUDIES)}")
    return importlib.import_module(STUDIES[name][0])


# --- tasks -------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """One run of a study: a pure function of these fields (see :func:`execute`).

    study : study name. case_ref, content_hash : the case file and its hash (checked where the task runs).
    settings : the run's analysis settings. variant : name of the variant (no '/'). solver : ``"fd"`` or ``"td"``.
    speed_m_s : reference mean speed [m/s]. seed : TD seed (None for FD and for deterministic TD runs).
    parameters : (name, value) pairs of the variant and the study's resolved parameters (hashable values).
    """

    study: str
    case_ref: str
    content_hash: str
    settings: AnalysisSettings
    variant: str
    solver: str
    speed_m_s: float
    seed: int | None
    parameters: tuple

    def __post_init__(self):
        if "/" in self.variant or not self.variant:
            raise ValueError(f"Task.variant = {self.variant!r}: expected a non-empty name without '/'")
        if self.solver not in SOLVERS:
            raise ValueError(f"Task.solver = {self.solver!r}: expected one of {SOLVERS}")
        object.__setattr__(self, "speed_m_s", float(self.speed_m_s))
        object.__setattr__(self, "parameters", tuple((str(k), _hashable(v)) for k, v in self.parameters))

    @property
    def key(self) -> str:
        """Group of the task in the study file, under ``/tasks``."""
        return task_key(self.variant, self.solver, self.speed_m_s, self.seed)

    def parameter(self, name: str):
        for key, value in self.parameters:
            if key == name:
                return value
        raise KeyError(f"task {self.key}: no parameter {name!r}")

    @property
    def base(self) -> Configuration:
        """The case's configuration with the run's settings (loaded once per process)."""
        return task_configuration(self.case_ref, self.content_hash, self.settings)

    def configuration(self, **changes) -> Configuration:
        """The variant's configuration: the case's with the inputs ``changes`` replaced, keyed by the variant and
        its parameters (so what the solver-call layer prepares per configuration and speed is shared by the
        variant's tasks in a process)."""
        return self.base.variant(f"{self.study}/{self.variant}/{self.parameters!r}", **changes)


def _hashable(value):
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_hashable(v) for v in value)
    return value


def make_tasks(study, case: Case, settings: AnalysisSettings, variants, *, td_seeded: bool = True) -> list[Task]:
    """FD and TD tasks of every variant at every speed of the settings (TD once per seed, or once when not
    ``td_seeded``). variants : sequence of (name, parameters mapping) in report order."""
    tasks = []
    for variant, parameters in variants:
        common = dict(study=study.NAME, case_ref=case_reference(case), content_hash=case.content_hash,
                      settings=settings, variant=variant, parameters=tuple(sorted(dict(parameters).items())))
        for speed in settings.speeds_m_s:
            tasks.append(Task(solver="fd", speed_m_s=speed, seed=None, **common))
            for seed in (settings.td_seeds if td_seeded else (None,)):
                tasks.append(Task(solver="td", speed_m_s=speed, seed=seed, **common))
    return tasks


def execute(task: Task) -> TaskResult:
    """Run one task with its study's ``run_task``: the entry point for executors and sweeps."""
    return study_module(task.study).run_task(task)


# --- the solvers, as every study calls them ----------------------------------------------------------------------

def per_output(name: str, outputs, values, units_suffix: str = "", dims=()) -> dict:
    """Datasets ``name/<output>`` of the columns (last axis) of ``values``."""
    values = np.asarray(values)
    return {f"{name}/{output}": (values[..., k], output_units(output) + units_suffix, dims)
            for k, output in enumerate(outputs)}


def fd_datasets(config: Configuration, speed: float) -> dict:
    """FD buffeting response up to the TD cut-off, so both solvers cover the same band: frequency, psd/<output>,
    rms/<output>."""
    result = fd.response(config, speed, f_max=config.settings.td_cutoff_Hz)
    psd = np.stack([result.psd(output) for output in config.outputs], axis=1)
    return {"frequency": (result.spectra.frequency_Hz, "Hz", ("frequency",)),
            **per_output("psd", config.outputs, psd, "^2/Hz", ("frequency",)),
            **per_output("rms", config.outputs, result.rms)}


def td_datasets(config: Configuration, speed: float, seed: int) -> dict:
    """TD response of one seed: Welch frequency, psd/<output>, rms/<output>, mean/<output>, duration, segments."""
    simulation = refusing(td.simulation, config, speed)
    statistics = td.statistics([td.record(simulation, seed)])
    keys = simulation.keys
    return {"frequency": (statistics.psd_frequency, "Hz", ("frequency",)),
            **per_output("psd", keys, statistics.psd, "^2/Hz", ("frequency",)),
            **per_output("rms", keys, statistics.rms[0]),
            **per_output("mean", keys, statistics.mean[0]),
            "duration": (float(simulation.time_grid.duration), "s", ()),
            "n_segments": (int(statistics.welch_segments), "1", ())}


class Refused(Exception):
    """A solver refused a variant's input (a feature it does not implement, a speed above flutter): the study file
    stores the message instead of a result."""


def refusing(function, *args, **kwargs):
    """Call a solver entry point, turning its ValueError (a refusal of the input, named in the message) into
    :class:`Refused`; only the calls that validate input are wrapped, so an error inside a run is not hidden."""
    try:
        return function(*args, **kwargs)
    except ValueError as error:
        raise Refused(str(error)) from error


def timed(task: Task, compute) -> TaskResult:
    """Run ``compute() -> datasets`` and store its wall time, or the message of a :class:`Refused` input."""
    start = time.perf_counter()
    try:
        datasets = compute()
    except Refused as refusal:
        return TaskResult(task.key, {}, {"wall_time_s": time.perf_counter() - start, "refused": str(refusal)})
    return TaskResult(task.key, datasets, {"wall_time_s": time.perf_counter() - start})


def standard_run_task(task: Task, config_of) -> TaskResult:
    """``run_task`` of a study whose variants are configurations (``config_of(task) -> Configuration``): the FD
    response, or the TD response of one seed (the simulation prepared once per variant and speed)."""
    if task.solver == "fd":
        return timed(task, lambda: refusing(fd_datasets, config_of(task), task.speed_m_s))
    return timed(task, lambda: td_datasets(config_of(task), task.speed_m_s, task.seed))


# --- the study file and the run ----------------------------------------------------------------------------------

def _header(study, case: Case, settings: AnalysisSettings, parameters: dict, tasks: list[Task]) -> dict:
    options = {"settings": dataclasses.asdict(settings),
               "parameters": {k: list(v) if isinstance(v, tuple) else v for k, v in parameters.items()},
               "variants": list(dict.fromkeys(task.variant for task in tasks))}
    return {"study": study.NAME, "case_name": case.name, "case_hash": case.content_hash,
            "options": json.dumps(options, sort_keys=True), "package_version": package_version(),
            "outputs": json.dumps(list(case.outputs)), "deck_width_m": float(case.deck.B),
            "torsion_as_equivalent": case.torsion_as_equivalent}


def study_plan(name: str, case: Case, path, settings: AnalysisSettings | None = None,
               parameters: Mapping[str, object] | None = None) -> Plan:
    """Open (or create) the study file with its writer lock and list the tasks it does not hold yet, each storing
    its result there atomically. Refuses a file of another study, case or options, before any work."""
    study = study_module(name)
    settings = case.analysis if settings is None else settings
    resolved = resolve_parameters(study, dict(parameters or {}))
    tasks = study.tasks(case, settings, dict(parameters or {}))
    store = StudyFile.open(path, _header(study, case, settings, resolved, tasks), case.source_text)
    pending = tuple(ExecutorTask(execute, (task,), store.write) for task in tasks if task.key not in store.done)
    return Plan(f"study {name} {case.name}", Path(path), pending, len(tasks) - len(pending), store)


@dataclass(frozen=True)
class StudySummary:
    """What a study run did: the file, tasks computed and skipped, wall time [s]."""

    path: Path
    computed: int
    skipped: int
    wall_time_s: float


def run_study(name: str, case: Case, path, settings: AnalysisSettings | None = None,
              parameters: Mapping[str, object] | None = None, *, executor: Executor | None = None,
              progress: bool | None = None) -> StudySummary:
    """Run every task of study ``name`` on a case into the study file ``path`` (in this process unless an
    ``executor`` is given); a re-run skips what the file holds."""
    start = time.perf_counter()
    plan = study_plan(name, case, path, settings, parameters)
    run_plans([plan], SerialExecutor() if executor is None else executor, description=name, progress=progress)
    return StudySummary(Path(path), len(plan.tasks), plan.skipped, time.perf_counter() - start)


# --- report helpers shared by the studies ------------------------------------------------------------------------

@dataclass(frozen=True)
class Table:
    """A table of the report: caption, header row and rows of already formatted cells."""

    caption: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Section:
    """A study's section of the report: title, paragraphs (HTML-escaped text), tables and figures."""

    title: str
    paragraphs: tuple[str, ...]
    tables: tuple[Table, ...]
    figures: tuple[Figure, ...]


def fmt(value, digits: int = 4) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"


def percent(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:+.2f} %"


def rms_agreement_table(stored: StoredStudy, outputs=None, variants=None) -> Table:
    """TD RMS (mean over seeds, 95 % interval as the main report's, with its TD allowance) against the FD RMS for
    every variant, speed and output: the verification every study carries."""
    outputs = stored.outputs if outputs is None else outputs
    rows = []
    for variant in (stored.variants if variants is None else variants):
        for speed in stored.speeds:
            fd = stored.get(variant, "fd", speed)
            seeds = stored.td_seeds(variant, speed)
            refused = stored.refusal(variant, "td", speed, stored.seeds[0]) if stored.seeds else None
            for output in outputs:
                scale, label, units = stored.display(output)
                if fd is None or f"rms/{output}" not in fd:  # a variant may have fewer outputs (one-mode models)
                    continue
                fd_rms = float(fd[f"rms/{output}"]) * scale
                if not seeds:
                    rows.append((variant, f"{speed:g}", label, fmt(fd_rms), "n/a", "n/a", "n/a",
                                 "TD refused: " + refused if refused else "no TD result"))
                    continue
                error = mean_square_error(fd["frequency"], fd[f"psd/{output}"],
                                                    float(seeds[0]["duration"])) / 2
                interval = seed_interval([float(s[f"rms/{output}"]) * scale for s in seeds], error,
                                                   allowance=TD_RMS_ALLOWANCE)
                verdict = "pass" if interval.contains(fd_rms) else "FAIL"
                rows.append((variant, f"{speed:g}", f"{label} [{units}]", fmt(fd_rms), fmt(interval.estimate),
                             f"[{fmt(interval.low)}, {fmt(interval.high)}]", percent(interval.estimate / fd_rms - 1),
                             verdict))
    return Table("FD and TD agreement: the FD RMS must lie inside the TD interval (95 %, Student t over the "
                 "seeds, plus the 1 % TD discretisation allowance of the main report).",
                 ("variant", "U [m/s]", "output", "FD RMS", "TD RMS (mean)", "TD 95 % interval", "TD/FD - 1",
                  "verdict"), tuple(rows))


def psd_figure(stored: StoredStudy, speed: float, outputs, variants, folder: ReportFolder, stem: str,
               title: str, *, td: bool = True) -> Figure:
    """PSD of each output (one panel each) at one speed: FD per variant (solid), TD seed mean (dashed)."""
    figure, axes_list = plt.subplots(1, len(outputs), figsize=(5.6 * len(outputs), 4.4), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for axes, output in zip(axes_list[0], outputs):
        scale, label, units = stored.display(output)
        top = 0.0
        for k, variant in enumerate(variants):
            colour = colours[k % len(colours)]
            fd = stored.get(variant, "fd", speed)
            if fd is not None:
                f, p = fd["frequency"], fd[f"psd/{output}"] * scale**2
                axes.loglog(f[f > 0], p[f > 0], color=colour, lw=1.3, label=f"{variant} FD")
                top = max(top, float(np.max(p)))
            seeds = stored.td_seeds(variant, speed) if td else []
            if seeds:
                f = seeds[0]["frequency"]
                p = np.mean([s[f"psd/{output}"] for s in seeds], axis=0) * scale**2
                axes.loglog(f[f > 0], p[f > 0], color=colour, lw=0.9, ls="--", alpha=0.8,
                            label=f"{variant} TD ({len(seeds)} seeds)")
        if top > 0:
            axes.set_ylim(top * 1e-6, top * 3)
        axes.set_xlabel("f [Hz]")
        axes.set_ylabel(f"PSD of {label} [{units}$^2$/Hz]")
        axes.set_title(f"{label}, U = {speed:g} m/s", fontsize=10)
        axes.grid(True, which="both", alpha=0.3)
        axes.legend(fontsize=7, loc="lower left")
    figure.suptitle(title, fontsize=11)
    return folder.save(figure, stem, f"{title}: PSD at U = {speed:g} m/s, FD (solid) and TD mean over seeds (dashed).")
