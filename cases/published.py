"""Published results a case is checked against, read and validated when the case loads.

The file is JSON (the layout of ``reference/iabse-tg31/published-results-step-1.1a.json``, documented in
``reference/cases/README.md``). Of its tables the checks know four; every one present is validated, a file with none
of them is refused (the published-value checks would vanish silently), and other keys (name, provenance, notes) are
kept as text for the reader:

- ``flutter_speed_m_s``: a positive number [m/s];
- ``rms_m``: ``{"columns": ["U_m_s", "vertical", "torsional_equivalent"], "rows": [[U, z, B/2 theta], ...]}``
  [m/s, m, m] (any subset of the two response columns);
- ``response_psd``: ``{"frequency_Hz": [...], "vertical_m2_per_Hz": {"<U>": [...]},
  "torsional_equivalent_m2_per_Hz": {"<U>": [...]}}`` one-sided [m^2/Hz] at those frequencies;
- ``in_wind_modes``: ``{"columns": ["U_m_s", "f_z_Hz", "zeta_z", ...], "rows": [[...], ...]}`` [m/s, Hz, 1].
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from buffet.cases.tables import CaseError, Table, positive

RMS_KINDS = ("vertical", "torsional_equivalent")
PSD_KINDS = ("vertical_m2_per_Hz", "torsional_equivalent_m2_per_Hz")
KNOWN_TABLES = ("flutter_speed_m_s", "rms_m", "response_psd", "in_wind_modes")


@dataclass(frozen=True, eq=False)
class PublishedValues:
    """Validated published results.

    flutter_speed_m_s : float or None [m/s]. rms : {kind: (speeds (n,) [m/s], values (n,) [m])} for the kinds of
    :data:`RMS_KINDS` present. psd_frequency_Hz : (n_f,) [Hz] or None. psd : {kind: {speed [m/s]: (n_f,) [m^2/Hz]}}.
    in_wind_modes : {column: (n,) array} with ``U_m_s`` first, or None. text : the file's JSON text (stored with
    results, so a report needs no other file).
    """

    flutter_speed_m_s: float | None
    rms: dict
    psd_frequency_Hz: np.ndarray | None
    psd: dict
    in_wind_modes: dict | None
    text: str

    def __eq__(self, other) -> bool:  # the values are those of the text
        return isinstance(other, PublishedValues) and other.text == self.text

    def __hash__(self) -> int:
        return hash(self.text)


def _columns(table: Table, name: str, first: str, allowed) -> dict[str, np.ndarray] | None:
    sub = table.table(name, f"a table with columns (starting with {first!r}) and rows", required=False)
    if sub is None:
        return None
    columns = sub.raw("columns", "a list of names")
    if (not isinstance(columns, list) or not columns or columns[0] != first or len(set(columns)) != len(columns)
            or not all(isinstance(c, str) and (allowed is None or c in allowed) for c in columns)):
        expected = f"distinct column names starting with {first!r}"
        if allowed is not None:
            expected += f", from {', '.join(allowed)}"
        raise sub.error("columns", expected, columns)
    rows = sub.raw("rows", "a non-empty list of rows")
    if not isinstance(rows, list) or not rows:
        raise sub.error("rows", f"a non-empty list of rows of {len(columns)} numbers", rows)
    rows_table = Table(rows, sub.key("rows"), sub.file)
    values = [rows_table.numbers(i, "a number", length=len(columns)) for i in range(len(rows))]
    for name_ in ("note", "spread"):
        sub.has(name_)
    sub.finish()
    data = np.array(values, dtype=float)
    speeds = data[:, 0]
    if np.any(speeds <= 0) or np.any(np.diff(speeds) <= 0):
        raise sub.error("rows", f"positive, strictly increasing {first} in the first column", speeds.tolist())
    return {column: data[:, k] for k, column in enumerate(columns)}


def _psd(table: Table):
    sub = table.table("response_psd", "a table with frequency_Hz and per-kind tables speed -> values",
                      required=False)
    if sub is None:
        return None, {}
    frequency = sub.numbers("frequency_Hz", "positive [Hz], strictly increasing", positive, increasing=True)
    result = {}
    for kind in PSD_KINDS:
        by_speed = sub.table(kind, "a table speed [m/s] -> PSD values [m^2/Hz]", required=False)
        if by_speed is None:
            continue
        values = {}
        for key in list(by_speed.data):
            try:
                speed = float(key)
            except ValueError:
                raise by_speed.error(key, "a mean speed [m/s] as the key", key) from None
            values[speed] = np.array(by_speed.numbers(key, "a non-negative PSD [m^2/Hz]", lambda v: v >= 0,
                                                      length=len(frequency)))
        by_speed.finish()
        result[kind] = values
    sub.finish()
    if not result:
        raise sub.error(PSD_KINDS[0], f"at least one of {', '.join(PSD_KINDS)}")
    return np.array(frequency), result


def read_published(path: Path, referred_by: Path, key: str) -> PublishedValues:
    """Read and validate the published-results file ``path`` that the case file ``referred_by`` names at ``key``.

    Raises CaseError naming the file and the key inside it for anything it cannot use, and for a file holding none
    of :data:`KNOWN_TABLES`.
    """
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise CaseError(f"{path}: not a readable text file ({type(error).__name__}: {error}); referred to by "
                        f"{referred_by}: {key}") from None
    return parse_published(text, path, f"; referred to by {referred_by}: {key}")


def parse_published(text: str, source: Path, context: str = "") -> PublishedValues:
    """The published values of a JSON text read from ``source`` (a file, or a results file that keeps the text);
    ``context`` ends every message (who refers to it)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise CaseError(f"{source}: not valid JSON ({error}){context}") from None
    if not isinstance(data, dict):
        raise CaseError(f"{source}: expected a JSON object with at least one of {', '.join(KNOWN_TABLES)}, got "
                        f"{type(data).__name__}{context}")
    if not any(name in data for name in KNOWN_TABLES):
        raise CaseError(f"{source}: no published values the checks know; expected at least one of "
                        f"{', '.join(KNOWN_TABLES)} (keys found: {', '.join(map(str, data)) or 'none'}){context}")
    root = Table(data, "", Path(source))
    flutter = root.number("flutter_speed_m_s", "a positive flutter speed [m/s]", positive, required=False)
    rms_columns = _columns(root, "rms_m", "U_m_s", ("U_m_s",) + RMS_KINDS)
    rms = {} if rms_columns is None else {kind: (rms_columns["U_m_s"], rms_columns[kind]) for kind in RMS_KINDS
                                          if kind in rms_columns}
    frequency, psd = _psd(root)
    modes = _columns(root, "in_wind_modes", "U_m_s", None)
    return PublishedValues(flutter_speed_m_s=flutter, rms=rms, psd_frequency_Hz=frequency, psd=psd,
                           in_wind_modes=modes, text=text)
