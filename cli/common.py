"""What the commands share once their options are parsed: the case, its settings with the command line's
overrides, the checks of an output path before any work, and the rule that a non-finite result is an error."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from buffet.cases.case import SETTING_KEYS, Case, load_case
from buffet.cases.settings import AnalysisSettings, SettingsError
from buffet.cases.syntax import parse_numbers, parse_seeds
from buffet.cli.options import SETTING_OPTIONS


def _number(text: str | None, option: str) -> float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{option} {text!r}: expected a number") from None


def _list(parse, text: str | None, option: str):
    if text is None:
        return None
    try:
        return parse(text)
    except ValueError as error:
        raise ValueError(f"{option} {error}") from None


def settings(case: Case, args) -> AnalysisSettings:
    """The case's settings with the overrides of the command line (the options of
    :func:`buffet.cli.options.add_speeds` and :func:`~buffet.cli.options.add_time_domain`, where the command
    has them), validated by AnalysisSettings; a SettingsError names the option, or the case file's key for a
    setting the command line left alone."""
    option = lambda name: getattr(args, name, None)  # noqa: E731  (commands have different subsets)
    speed = _number(option("speed"), "--speed")
    changes = {
        "speeds_m_s": (speed,) if speed is not None else _list(parse_numbers, option("speeds"), "--speeds"),
        "td_seeds": _list(parse_seeds, option("seeds"), "--seeds"),
        "td_duration_s": _number(option("duration"), "--duration"),
        "td_dt_s": _number(option("dt"), "--dt"),
        "td_cutoff_Hz": _number(option("cutoff"), "--cutoff"),
        "td_period_s": _number(option("period"), "--period"),
        "fd_derivatives": option("derivatives"),
    }
    try:
        return case.analysis.replace(**changes)
    except SettingsError as error:
        raise ValueError(named_setting_error(error, case, args)) from None


def named_setting_error(error: SettingsError, case: Case, args) -> str:
    """The message of a SettingsError with each setting called by its command-line option when the command line
    gave it, else by the case file's key."""
    given = lambda field: getattr(args, SETTING_OPTIONS.get(field, "")[2:], None) is not None  # noqa: E731
    options = {**SETTING_OPTIONS, "speeds_m_s": "--speed" if getattr(args, "speed", None) is not None else "--speeds"}
    names = {field: options[field] if field in options and (given(field) or field == "speeds_m_s"
                                                             and getattr(args, "speed", None) is not None)
             else f"{case.path}: {SETTING_KEYS[field]}" for field in error.fields}
    return error.named(names)


def case_and_settings(args) -> tuple[Case, AnalysisSettings]:
    case = load_case(args.case)
    return case, settings(case, args)


def check_output_file(path: Path, case: Case | None = None, *, overwrite: bool = False,
                      resumable: bool = False) -> None:
    """Refuse an output path before any work: a folder; a file the run reads (the case file and the files it
    refers to), even with ``overwrite``; an existing file unless ``overwrite`` (or ``resumable``: a file the run
    appends to, whose store checks it); a folder that does not exist or cannot be written."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"-o {path}: is a folder; expected the path of a file")
    resolved = path.resolve()
    inputs = () if case is None else (case.path, *case.files)
    for item in inputs:
        if Path(item).resolve() == resolved:
            raise ValueError(f"-o {path}: is a file this run reads ({item}); choose another output file")
    if path.exists() and not (overwrite or resumable):
        raise ValueError(f"-o {path}: exists; give --overwrite to replace it, or choose another file")
    check_folder(resolved.parent, f"-o {path}")


def check_folder(folder: Path, option: str) -> None:
    """The folder an output goes into exists and can be written (checked before any work)."""
    if not folder.is_dir():
        raise ValueError(f"{option}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: the folder {folder} cannot be written (read-only or no permission)")


def require_finite(values: dict, what: str) -> None:
    """RuntimeError naming the entries of ``values`` (name -> number or array) that are not finite: a result that
    is not a number never exits with status 0."""
    bad = [name for name, value in values.items() if not np.all(np.isfinite(value))]
    if bad:
        raise RuntimeError(f"{what}: non-finite result for {', '.join(bad[:6])}{' ...' if len(bad) > 6 else ''} "
                           "(the response diverged: above the flutter speed, or an unstable model)")
