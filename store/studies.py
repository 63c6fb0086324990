"""Study files: the results of a parametric study, one complete group per task, in the storage of
:mod:`buffet.store.hdf5` (the same digest, checksums, atomic updates and writer lock as the results files).

Layout: root attributes ``format = "buffet-study"``, ``format_version``, ``study``, ``case_name``, ``case_hash``,
``options`` (JSON of the resolved settings, parameters and variants), ``package_version``, ``outputs`` (JSON),
``deck_width_m``, ``torsion_as_equivalent``; ``/case/source_toml``; ``/tasks/<variant>/<solver>/U<speed>[/seed_<n>]``
with the attribute ``wall_time_s`` (and ``refused`` when the solver refused the input: its message) and the task's
datasets (``frequency``, ``psd/<output>``, ``rms/<output>``, ... each with ``units`` and ``dims``).
"""
from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from buffet.store.hdf5 import (
    ATTR_FORMAT, ATTR_FORMAT_VERSION, StoreError, StoreMismatchError, WriterLock, atomic_update, open_verified,
    read_all, remove_stale_temporaries, write_datasets,
)
from buffet.store.results import output_units, speed_key

STUDY_FORMAT = "buffet-study"
STUDY_FORMAT_VERSION = 2
TASKS_GROUP = "tasks"
#: Root attributes that must match for a re-run to append to a study file.
IDENTITY = ("study", "case_hash", "options")


def task_key(variant: str, solver: str, speed_m_s: float, seed: int | None = None) -> str:
    """Group of a task under ``/tasks``."""
    key = f"{variant}/{solver}/U{speed_key(speed_m_s)}"
    return key if seed is None else f"{key}/seed_{int(seed)}"


@dataclass(frozen=True)
class TaskResult:
    """What a task stores: datasets name -> (data, units, dims) and the group's attributes."""

    key: str
    datasets: Mapping[str, tuple]
    attrs: Mapping[str, object]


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
    def settings(self) -> dict:
        return self.options["settings"]

    @property
    def speeds(self) -> tuple[float, ...]:
        return tuple(self.settings["speeds_m_s"])

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(self.settings["td_seeds"])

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


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    return value


def _done(handle: h5py.File) -> set[str]:
    done = set()
    if TASKS_GROUP in handle:
        handle[TASKS_GROUP].visititems(
            lambda name, item: done.add(name) if isinstance(item, h5py.Group) and "wall_time_s" in item.attrs
            else None)
    return done


class StudyFile:
    """A study file being filled: created or opened to resume by :meth:`open` (writer lock held; a file of another
    study, case or options refused), each finished task added by :meth:`write` as one atomic update."""

    def __init__(self, path: Path, lock: WriterLock, done: set[str]):
        self.path, self._lock, self.done = path, lock, done

    @classmethod
    def open(cls, path, header: dict, source_toml: str) -> "StudyFile":
        path = Path(path)
        lock = WriterLock(path).acquire()
        try:
            remove_stale_temporaries(path)
            header = {ATTR_FORMAT: STUDY_FORMAT, ATTR_FORMAT_VERSION: STUDY_FORMAT_VERSION, **header}
            if not path.exists():
                atomic_update(path, STUDY_FORMAT, lambda handle: write_datasets(
                    handle.create_group("case"), {"source_toml": (source_toml, "", ())}), header=header)
                done: set[str] = set()
            else:
                with open_verified(path, STUDY_FORMAT, STUDY_FORMAT_VERSION) as handle:
                    for name in IDENTITY:
                        if handle.attrs.get(name) != header[name]:
                            raise StoreMismatchError(
                                f"{path} holds another {name} ({str(handle.attrs.get(name))[:80]!r}, now "
                                f"{str(header[name])[:80]!r}); refusing to mix them: choose another file")
                    done = _done(handle)
        except BaseException:
            lock.release()
            raise
        return cls(path, lock, done)

    def write(self, result: TaskResult) -> None:
        def update(handle: h5py.File) -> None:
            group = handle.create_group(f"{TASKS_GROUP}/{result.key}")
            for key, value in result.attrs.items():
                group.attrs[key] = value
            write_datasets(group, result.datasets)

        atomic_update(self.path, STUDY_FORMAT, update)
        self.done.add(result.key)

    def close(self) -> None:
        self._lock.release()


def read_study(path) -> StoredStudy:
    """Read a study file (only the file: no solver runs); StoreError when damaged or foreign."""
    path = Path(path)
    with open_verified(path, STUDY_FORMAT, STUDY_FORMAT_VERSION) as handle:
        try:
            attrs = dict(handle.attrs)
            groups, group_attrs = {}, {}

            def visit(name, item):
                if isinstance(item, h5py.Group) and "wall_time_s" in item.attrs:
                    group_attrs[name] = {key: _plain(value) for key, value in item.attrs.items()}
                    groups[name] = {key: _plain(value) for key, value in read_all(item, path).items()}

            if TASKS_GROUP in handle:
                handle[TASKS_GROUP].visititems(visit)
            return StoredStudy(path=path, study=str(attrs["study"]), case_name=str(attrs["case_name"]),
                               case_hash=str(attrs["case_hash"]), options=json.loads(attrs["options"]),
                               source_toml=read_all(handle["case"], path)["source_toml"],
                               outputs=tuple(json.loads(attrs["outputs"])), deck_width_m=float(attrs["deck_width_m"]),
                               torsion_as_equivalent=bool(attrs["torsion_as_equivalent"]), groups=groups,
                               attrs=group_attrs)
        except (KeyError, OSError, RuntimeError, ValueError, TypeError) as error:
            raise StoreError(f"{path} is corrupt or incomplete ({type(error).__name__}: {error})") from None
