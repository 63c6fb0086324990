"""What every parametric study shares: options, tasks, the two solver calls, the study file and the run.

A study is a module of :mod:`compare.studies` with

- ``NAME`` (the ``buffet study NAME`` word), ``TITLE``, ``DEFAULT_CASE`` and ``PARAMETERS`` (name ->
  :class:`Parameter`, the study's own options, given on the command line as ``--set name=value``);
- ``tasks(case, options) -> list[Task]``: every (variant, solver, speed[, seed]) run of the study;
- ``run_task(task) -> TaskResult``: one run, a pure function of the task (it loads the case by path and content
  hash, so it runs the same in a worker process or a sweep engine);
- ``section(stored, directory) -> Section``: tables and figures for the report, from the study file only.

A task names a *variant* (a grid, a coherence model, a mean-wind profile, a shape, a gust), the solver (``fd`` or
``td``), the mean speed and, for TD, the seed. Results are stored in one HDF5 study file, one complete group per
task, written by :func:`compare.results.write_group_atomically` (the same atomic update as the results files): a
re-run skips the groups it finds, a file of another study, case or options is refused.

Study file layout: root attributes ``format = "buffet-study"``, ``format_version``, ``study``, ``case_name``,
``case_hash``, ``options`` (JSON of the resolved options), ``package_version``; ``/case/source_toml``;
``/tasks/<variant>/<solver>/U<speed>[/seed_<n>]`` with the attribute ``wall_time_s`` (and ``refused`` when the
solver refused the input: the message) and the datasets of the task (``frequency``, ``psd/<output>``,
``rms/<output>``, ... each with ``units`` and ``dims``).
"""
from __future__ import annotations

import dataclasses
import functools
import importlib
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from buffet.compare import agreement
from buffet.cases.case import BUNDLED_CASES, Case, load_case, resolve_case_path
from buffet.store.results import (
    CaseMismatchError, ResultsFileError, RunSettings, output_units, speed_key, write_group_atomically,
)
from buffet.runs.executors import Executor, make_executor, run_tasks
from buffet.runs.executors import Task as ExecutorTask
from buffet.report.page import save_figure
from buffet.runs.runner import (
    WELCH_SEGMENTS, package_version, run_settings, task_case, torsion_as_equivalent, worker_case_reference,
)

STUDY_FORMAT = "buffet-study"
STUDY_FORMAT_VERSION = 1
TASKS_GROUP = "tasks"
SOLVERS = ("fd", "td")


# --- options -----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Parameter:
    """A study's own option: default value, how to read it from text (``--set name=value``), what it is."""

    default: object
    parse: object
    description: str


def parse_floats(text) -> tuple[float, ...]:
    """Comma-separated numbers (or a sequence of numbers) as a tuple of floats."""
    if isinstance(text, str):
        items = [item for item in text.split(",") if item.strip()]
        try:
            return tuple(float(item) for item in items)
        except ValueError:
            raise ValueError(f"{text!r}: expected comma-separated numbers") from None
    return tuple(float(item) for item in np.atleast_1d(text))


def parse_float(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{text!r}: expected a number") from None


def parse_text(text) -> str:
    return str(text)


@dataclass(frozen=True)
class StudyOptions:
    """Options of a study run.

    speeds_m_s : mean speeds [m/s] (None: the case's ``analysis.speeds_m_s``). seeds : TD seeds (None: the case's).
    duration_s : TD record length [s] (None: the case's). period_s : period T0 of the TD wind lines [s] (None: the
    TD simulator's own default, so a change of that default is picked up). parameters : the study's own options
    (``PARAMETERS``), as given; :func:`resolve_parameters` checks them and fills the defaults.
    """

    speeds_m_s: tuple[float, ...] | None = None
    seeds: tuple[int, ...] | None = None
    duration_s: float | None = None
    period_s: float | None = None
    parameters: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        if self.speeds_m_s is not None:
            speeds = tuple(float(u) for u in self.speeds_m_s)
            if not speeds or any(not (np.isfinite(u) and u > 0) for u in speeds):
                raise ValueError(f"speeds_m_s = {self.speeds_m_s!r}: expected positive mean speeds [m/s]")
            object.__setattr__(self, "speeds_m_s", speeds)
        if self.seeds is not None:
            seeds = tuple(self.seeds)
            if not seeds or any(isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in seeds) \
                    or len(set(seeds)) != len(seeds):
                raise ValueError(f"seeds = {self.seeds!r}: expected distinct non-negative integers")
            object.__setattr__(self, "seeds", tuple(int(s) for s in seeds))
        for name in ("duration_s", "period_s"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: expected a positive time [s] or None")
        object.__setattr__(self, "parameters", dict(self.parameters))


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


# --- tasks -------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """One run of a study: a pure function of these fields (see :func:`execute`).

    study : study name. case_ref, content_hash : the case file and its hash (checked where the task runs).
    settings : the run settings (FD range, TD sampling, self-excited forces, linearisation). period_s : TD period
    T0 [s] or None (the simulator's default). variant : name of the variant (no '/'). solver : ``"fd"`` or
    ``"td"``. speed_m_s : reference mean speed [m/s]. seed : TD seed (None for FD and for deterministic TD
    runs). parameters : (name, value) pairs of the variant and the study's resolved parameters (hashable values).
    """

    study: str
    case_ref: str
    content_hash: str
    settings: RunSettings
    period_s: float | None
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
    def case(self) -> Case:
        return task_case(self.case_ref, self.content_hash)


def _hashable(value):
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(_hashable(v) for v in value)
    return value


def task_key(variant: str, solver: str, speed_m_s: float, seed: int | None = None) -> str:
    key = f"{variant}/{solver}/U{speed_key(speed_m_s)}"
    return key if seed is None else f"{key}/seed_{int(seed)}"


@dataclass(frozen=True)
class TaskResult:
    """What a task stores: datasets name -> (data, units, dims) and the group's attributes."""

    key: str
    datasets: Mapping[str, tuple]
    attrs: Mapping[str, object]


def case_reference(case: Case) -> str:
    """How a worker finds the case: a bundled case by its name (valid on every worker), any other by its path."""
    bundled = case.name in BUNDLED_CASES and resolve_case_path(case.name).resolve() == Path(case.path).resolve()
    return worker_case_reference(case.name if bundled else case.path, case)


def make_tasks(study, case: Case, options: StudyOptions, variants, *, td_seeded: bool = True) -> list[Task]:
    """FD and TD tasks of every variant at every speed (TD once per seed, or once when not ``td_seeded``).

    variants : sequence of (name, parameters mapping) in report order.
    """
    settings = run_settings(case, options.duration_s)
    speeds = options.speeds_m_s or case.analysis.speeds_m_s
    seeds = options.seeds or case.analysis.td_seeds
    tasks = []
    for variant, parameters in variants:
        pairs = tuple(sorted(dict(parameters).items()))
        common = dict(study=study.NAME, case_ref=case_reference(case), content_hash=case.content_hash,
                      settings=settings, period_s=options.period_s, variant=variant, parameters=pairs)
        for speed in speeds:
            tasks.append(Task(solver="fd", speed_m_s=speed, seed=None, **common))
            for seed in (seeds if td_seeded else (None,)):
                tasks.append(Task(solver="td", speed_m_s=speed, seed=seed, **common))
    return tasks


def study_module(name: str):
    """The module of a study by its command name (``grid-resolution`` -> compare.studies.grid_resolution)."""
    from buffet.studies import STUDIES

    if name not in STUDIES:
        raise ValueError(f"study {name!r} is unknown; expected one of {', '.join(STUDIES)}")
    return importlib.import_module(STUDIES[name][0])


def execute(task: Task) -> TaskResult:
    """Run one task with its study's ``run_task``: the entry point for executors and sweep engines."""
    return study_module(task.study).run_task(task)


# --- the solvers, as every study calls them ----------------------------------------------------------------------

@dataclass(frozen=True)
class Configuration:
    """The explicit inputs of both solvers for one variant (docs/design.md "solvers")."""

    model: object
    grid: object
    deck: object
    turbulence: object
    speed_factor: np.ndarray
    outputs: tuple[str, ...]


def configuration(case: Case, **changes) -> Configuration:
    """The case's configuration with some inputs replaced (``grid=``, ``turbulence=``, ``speed_factor=``, ...)."""
    base = Configuration(case.model, case.grid, case.deck, case.turbulence, np.asarray(case.speed_factor, float),
                         tuple(case.outputs))
    return dataclasses.replace(base, **changes)


def per_output(name: str, outputs, values, units_suffix: str = "", dims=()) -> dict:
    """Datasets ``name/<output>`` of the columns (last axis) of ``values``."""
    values = np.asarray(values)
    return {f"{name}/{output}": (values[..., k], output_units(output) + units_suffix, dims)
            for k, output in enumerate(outputs)}


def fd_datasets(config: Configuration, settings: RunSettings, speed: float) -> dict:
    """FD buffeting response (spectral method on a resonance-resolving grid up to the TD cut-off, so both solvers
    cover the same band): frequency, psd/<output>, rms/<output>."""
    from buffet.freqdomain.response import buffeting_response

    result = buffeting_response(config.model, config.grid, config.deck, config.turbulence, speed,
                                speed_factor=config.speed_factor, linearisation=settings.linearisation,
                                outputs=config.outputs, self_excited=settings.self_excited,
                                f_min=settings.frequency_min_Hz, f_max=settings.td_cutoff_Hz,
                                duration_s=settings.td_duration_s)
    psd = np.stack([result.psd(output) for output in config.outputs], axis=1)
    return {"frequency": (result.spectra.frequency_Hz, "Hz", ("frequency",)),
            **per_output("psd", config.outputs, psd, "^2/Hz", ("frequency",)),
            **per_output("rms", config.outputs, result.rms)}


def td_mean_angle(config: Configuration, settings: RunSettings, speed: float):
    """Mean angle of attack of the TD linearisation [rad]: 0 about the undeformed deck; else the static angle,
    a scalar when it is uniform along the deck and the per-node array otherwise (for a simulator that takes it)."""
    if settings.linearisation == "undeformed":
        return 0.0
    from buffet.freqdomain.static import mean_state

    alpha = mean_state(config.model, config.grid, config.deck, speed, config.speed_factor,
                       settings.linearisation).node_alpha
    return float(alpha[0]) if np.ptp(alpha) <= 1e-12 else alpha


def prepare_td(config: Configuration, settings: RunSettings, period_s: float | None, speed: float, *,
               duration_s: float | None = None):
    """The seed-independent TD simulation of a configuration (rheological fit, exact discretisation)."""
    from buffet.timedomain.simulation import prepare_simulation

    period = {} if period_s is None else {"period": period_s}
    return prepare_simulation(config.model, config.grid, config.deck, config.turbulence, speed,
                              duration=settings.td_duration_s if duration_s is None else duration_s,
                              dt=settings.td_dt_s, cutoff_Hz=settings.td_cutoff_Hz,
                              self_excited=settings.self_excited, alpha=td_mean_angle(config, settings, speed),
                              speed_factor=config.speed_factor, keys=config.outputs, **period)


def td_datasets(simulation, seed: int) -> dict:
    """TD response of one seed: Welch frequency, psd/<output>, rms/<output>, mean/<output>, duration, segments."""
    from buffet.timedomain.simulation import response_statistics, run_simulation

    statistics = response_statistics([run_simulation(simulation, seed)], WELCH_SEGMENTS)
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
    """Call a solver's entry point, turning its ValueError (a refusal of the input, named in the message) into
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
    response, or the TD response of one seed with the simulation prepared once per (variant, speed)."""
    if task.solver == "fd":
        return timed(task, lambda: refusing(fd_datasets, config_of(task), task.settings, task.speed_m_s))
    return timed(task, lambda: td_datasets(_prepared(dataclasses.replace(task, seed=None), config_of),
                                           task.seed))


@functools.lru_cache(maxsize=2)
def _prepared(task: Task, config_of):
    return refusing(prepare_td, config_of(task), task.settings, task.period_s, task.speed_m_s)


# --- the study file ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StoredStudy:
    """A study file read back: header, resolved options and every task's datasets and attributes."""

    path: Path
    study: str
    case_name: str
    case_hash: str
    options: dict
    source_toml: str
    outputs: tuple[str, ...]
    deck_width_m: float
    torsion_as_equivalent: bool
    groups: Mapping[str, dict]
    attrs: Mapping[str, dict]

    def get(self, variant: str, solver: str, speed: float, seed: int | None = None) -> dict | None:
        """The datasets of a task; None when it is not in the file or the solver refused it (see refusal)."""
        return self.groups.get(task_key(variant, solver, speed, seed)) or None

    def refusal(self, variant: str, solver: str, speed: float, seed: int | None = None) -> str | None:
        return self.attrs.get(task_key(variant, solver, speed, seed), {}).get("refused")

    def wall_time(self, variant: str, solver: str, speed: float, seed: int | None = None) -> float:
        return float(self.attrs.get(task_key(variant, solver, speed, seed), {}).get("wall_time_s", np.nan))

    @property
    def speeds(self) -> tuple[float, ...]:
        return tuple(self.options["speeds_m_s"])

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(self.options["seeds"])

    @property
    def variants(self) -> tuple[str, ...]:
        return tuple(self.options["variants"])

    @property
    def parameters(self) -> dict:
        return self.options["parameters"]

    def td_seeds(self, variant: str, speed: float) -> list[dict]:
        return [group for seed in self.seeds if (group := self.get(variant, "td", speed, seed)) is not None]

    def display(self, output: str) -> tuple[float, str, str]:
        """(factor, label, units): torsion as B/2 theta [m] where the case says so (IABSE), as the main report."""
        units = output_units(output)
        if units == "rad" and self.torsion_as_equivalent:
            return self.deck_width_m / 2, f"B/2 {output}", "m"
        return 1.0, output, units


def _header(study, case: Case, options: dict) -> dict:
    return {"format": STUDY_FORMAT, "format_version": STUDY_FORMAT_VERSION, "study": study.NAME,
            "case_name": case.name, "case_hash": case.content_hash, "options": json.dumps(options, sort_keys=True),
            "package_version": package_version(), "outputs": json.dumps(list(case.outputs)),
            "deck_width_m": float(case.deck.B), "torsion_as_equivalent": torsion_as_equivalent(case)}


def _check_file(path: Path, header: dict) -> set[str]:
    """Keys of the tasks already in an existing study file after checking it is this study, case and options."""
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise ResultsFileError(f"{path} cannot be opened as HDF5 ({error}); it is corrupt or truncated and will "
                               "not be appended to") from None
    with handle:
        attrs = dict(handle.attrs)
        if attrs.get("format") != STUDY_FORMAT:
            raise ResultsFileError(f"{path} is not a buffet study file (no format={STUDY_FORMAT!r})")
        for name in ("study", "case_hash", "options"):
            if attrs.get(name) != header[name]:
                raise CaseMismatchError(f"{path} holds another {name} ({str(attrs.get(name))[:80]!r}, now "
                                        f"{str(header[name])[:80]!r}); refusing to mix them: choose another file")
        done = set()
        if TASKS_GROUP in handle:
            handle[TASKS_GROUP].visititems(
                lambda name, item: done.add(name) if isinstance(item, h5py.Group) and "wall_time_s" in item.attrs
                else None)
        return done


def read_study(path) -> StoredStudy:
    """Read a study file (only the file: no solver runs)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"study file {path} does not exist")
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise ResultsFileError(f"{path} cannot be opened as HDF5 ({error})") from None
    with handle:
        attrs = dict(handle.attrs)
        if attrs.get("format") != STUDY_FORMAT:
            raise ResultsFileError(f"{path} is not a buffet study file (no format={STUDY_FORMAT!r})")
        groups, group_attrs = {}, {}

        def visit(name, item):
            if isinstance(item, h5py.Group) and "wall_time_s" in item.attrs:
                group_attrs[name] = {key: _plain(value) for key, value in item.attrs.items()}
                data = {}
                item.visititems(lambda sub, obj: data.__setitem__(sub, _plain(obj[()]))
                                if isinstance(obj, h5py.Dataset) else None)
                groups[name] = data

        if TASKS_GROUP in handle:
            handle[TASKS_GROUP].visititems(visit)
        source = handle["case/source_toml"][()]
        return StoredStudy(path=path, study=str(attrs["study"]), case_name=str(attrs["case_name"]),
                           case_hash=str(attrs["case_hash"]), options=json.loads(attrs["options"]),
                           source_toml=source.decode() if isinstance(source, bytes) else str(source),
                           outputs=tuple(json.loads(attrs["outputs"])), deck_width_m=float(attrs["deck_width_m"]),
                           torsion_as_equivalent=bool(attrs["torsion_as_equivalent"]), groups=groups,
                           attrs=group_attrs)


def _plain(value):
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


# --- the run -----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StudySummary:
    """What a study run did: the file, tasks computed and skipped, wall time [s]."""

    path: Path
    computed: int
    skipped: int
    wall_time_s: float


def resolved_options(study, case: Case, options: StudyOptions, tasks: list[Task]) -> dict:
    """The options as stored (JSON): everything that makes a study file's results comparable."""
    variants = list(dict.fromkeys(task.variant for task in tasks))
    settings = run_settings(case, options.duration_s)
    return {"speeds_m_s": list(options.speeds_m_s or case.analysis.speeds_m_s),
            "seeds": list(options.seeds or case.analysis.td_seeds),
            "period_s": options.period_s, "settings": dataclasses.asdict(settings),
            "parameters": {k: list(v) if isinstance(v, tuple) else v
                           for k, v in resolve_parameters(study, options.parameters).items()},
            "variants": variants}


def plan_study(name: str, case_ref, path, options: StudyOptions | None = None) -> tuple[list[ExecutorTask], int]:
    """Open (or create) the study file and list the engine tasks (:class:`compare.executors.Task`) it does not
    hold yet, each storing its result atomically in ``path``; returns (tasks, number skipped). Refuses a file of
    another study, case or options before any work."""
    study = study_module(name)
    options = StudyOptions() if options is None else options
    case = load_case(case_ref)
    tasks = study.tasks(case, options)
    header = _header(study, case, resolved_options(study, case, options, tasks))
    path = Path(path)
    if path.exists():
        done = _check_file(path, header)
    else:
        write_group_atomically(path, "case", {"source_toml": (case.source_text, "", ())}, root_attrs=header)
        done = set()

    def store(result: TaskResult) -> None:
        write_group_atomically(path, f"{TASKS_GROUP}/{result.key}", result.datasets, attrs=result.attrs)

    pending = [ExecutorTask(execute, (task,), store) for task in tasks if task.key not in done]
    return pending, len(tasks) - len(pending)


def run_study(name: str, case_ref, path, options: StudyOptions | None = None, *, workers: int = 1,
              executor: Executor | None = None, progress: bool | None = None) -> StudySummary:
    """Run every task of study ``name`` on a case into the study file ``path`` on an executor of
    :mod:`compare.executors` (default: ``workers`` local processes, 1 = in this process); a re-run skips what the
    file holds."""
    start = time.perf_counter()
    executor = make_executor(workers=workers) if executor is None else executor
    pending, skipped = plan_study(name, case_ref, path, options)
    run_tasks(pending, executor, description=name, progress=progress)
    return StudySummary(Path(path), len(pending), skipped, time.perf_counter() - start)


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
    figures: tuple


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
                error = agreement.mean_square_error(fd["frequency"], fd[f"psd/{output}"],
                                                    float(seeds[0]["duration"])) / 2
                interval = agreement.seed_interval([float(s[f"rms/{output}"]) * scale for s in seeds], error,
                                                   allowance=agreement.TD_RMS_ALLOWANCE)
                verdict = "pass" if interval.contains(fd_rms) else "FAIL"
                rows.append((variant, f"{speed:g}", f"{label} [{units}]", fmt(fd_rms), fmt(interval.estimate),
                             f"[{fmt(interval.low)}, {fmt(interval.high)}]", percent(interval.estimate / fd_rms - 1),
                             verdict))
    return Table("FD and TD agreement: the FD RMS must lie inside the TD interval (95 %, Student t over the "
                 "seeds, plus the 1 % TD discretisation allowance of the main report).",
                 ("variant", "U [m/s]", "output", "FD RMS", "TD RMS (mean)", "TD 95 % interval", "TD/FD - 1",
                  "verdict"), tuple(rows))


def psd_figure(stored: StoredStudy, speed: float, outputs, variants, directory: Path, file_name: str,
               title: str, *, td: bool = True):
    """PSD of each output (one panel each) at one speed: FD per variant (solid), TD seed mean (dashed)."""
    import matplotlib.pyplot as plt

    from buffet.report.page import Figure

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
    save_figure(figure, directory, file_name)
    return Figure(file_name, f"{title}: PSD at U = {speed:g} m/s, FD (solid) and TD mean over seeds (dashed).")
