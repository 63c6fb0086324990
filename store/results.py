"""Results of a comparison run and their HDF5 file: the only code that knows the file's group and dataset names.

A results file holds one case (its TOML text and content hash), the run settings, the stability sweep (in-wind
modes against speed and the flutter speed), and per mean speed the frequency-domain (FD) result and one
time-domain (TD) result per seed. Every dataset carries ``units`` and ``dims`` attributes. The layout is documented
in the README ("Results file").

Damage is detected on read, before HDF5 parses the file: its first USERBLOCK bytes (an HDF5 user block, which HDF5
skips) hold the SHA-256 of the rest, checked first, because HDF5 itself can loop forever on some damaged metadata
(a byte flipped in a B-tree hung h5py in a test). Inside, the file has HDF5's latest object format, whose metadata
carry checksums, and every dataset is chunked with the Fletcher-32 filter, so that other HDF5 readers detect damage
too. Chunked storage has
no scalars or variable-length strings, so a scalar is stored as a one-element array (``dims`` empty), a text as its
UTF-8 bytes (attribute ``encoding``) and a list of names as fixed-length byte strings.

Writes are atomic: each update copies the file to a temporary file beside it, adds one complete group, fsyncs it
and ``os.replace``-s it over the original. An interrupted run therefore leaves either the previous file or the new
one, never a half-written group; results files are small (megabytes), so the copy is cheap next to a TD run.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from buffet.structure.dofs import DOF_UNITS

FORMAT_NAME = "buffet-results"
# 2: checksummed storage (module docstring). Files of version 1 (plain storage) are read but not appended to.
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
#: HDF5 object format of results files: "latest" is the one with checksummed metadata.
LIBVER = "latest"
#: User block of results files [bytes]: DIGEST_MAGIC, the hexadecimal SHA-256 of the bytes after the block, zeros.
USERBLOCK = 512
DIGEST_MAGIC = b"buffet-results sha256 "

# Root attributes.
ATTR_FORMAT = "format"
ATTR_FORMAT_VERSION = "format_version"
ATTR_PACKAGE_VERSION = "package_version"
ATTR_CASE_NAME = "case_name"
ATTR_CASE_HASH = "case_hash"
ATTR_UNITS = "units"
ATTR_DIMS = "dims"
ATTR_SPEED = "speed_m_s"
ATTR_SEED = "seed"
ATTR_ENCODING = "encoding"
TEXT_ENCODING = "utf-8"

# Groups and datasets.
CASE_GROUP = "case"
CASE_SOURCE = "source_toml"
CASE_PUBLISHED = "published_json"
CASE_OUTPUTS = "outputs"
CASE_OUTPUT_UNITS = "output_units"
CASE_DECK_WIDTH = "deck_width"
CASE_TORSION_EQUIVALENT = "torsion_as_equivalent_displacement"
SETTINGS_GROUP = "settings"
STABILITY_GROUP = "stability"
STABILITY_SPEED = "speed"
STABILITY_FREQUENCY = "frequency"
STABILITY_DAMPING = "damping_ratio"
STABILITY_FLUTTER_SPEED = "flutter_speed"
STABILITY_FLUTTER_FREQUENCY = "flutter_frequency"
SPEEDS_GROUP = "speeds"
FD_GROUP = "fd"
TD_GROUP = "td"
FREQUENCY = "frequency"
PSD_GROUP = "psd"
RMS_GROUP = "rms"
MEAN_GROUP = "mean"
MODE_FREQUENCY = "mode_frequency"
MODE_DAMPING = "mode_damping_ratio"
TD_DURATION = "duration"
TD_SEGMENTS = "n_segments"
# /speeds/<U>/fd/lines: the FD response on the TD simulator's own wind lines (optional; files before it lack it).
LINES_GROUP = "lines"
LINES_WIDTH = "interval_width"
PERIOD = "period"
# /speeds/<U>/same_seed/seed_<n>: both solvers on one realisation (compare.same_seed); per output datasets of
# SAME_SEED_PER_OUTPUT, scalars of SAME_SEED_SCALARS, the overlay window and the diagnosis text.
SAME_SEED_GROUP = "same_seed"
SAME_SEED_PER_OUTPUT = {"rms": None, "relative_rms_difference": "1", "worst_difference": "1", "worst_time_s": "s",
                        "hold_bound": "1", "fit_bound": "1", "passed": "1"}
SAME_SEED_SCALARS = {"self_excited": "1", "dt_s": "s", "period_s": "s"}
SAME_SEED_WINDOW_TIME = "window_time"
SAME_SEED_WINDOW_TD = "window_td"
SAME_SEED_WINDOW_FD = "window_fd"
SAME_SEED_DIAGNOSIS = "diagnosis"

# Run settings stored as datasets of /settings: field name -> units.
SETTINGS_UNITS = {
    "frequency_min_Hz": "Hz",
    "frequency_max_Hz": "Hz",
    "n_frequencies": "1",
    "td_duration_s": "s",
    "td_dt_s": "s",
    "td_cutoff_Hz": "Hz",
    "self_excited": "1",
    "linearisation": "",
}


class ResultsFileError(ValueError):
    """A results file that cannot be used: corrupt, truncated, of another format, or missing a dataset."""


class CaseMismatchError(ResultsFileError):
    """A results file made from another case (different content hash) or with other run settings."""


def output_units(output: str) -> str:
    """Units of an output ``"<point>.<dof>"`` from its DOF: ``m`` or ``rad``."""
    point, _, dof = output.rpartition(".")
    if not point or dof not in DOF_UNITS:
        raise ValueError(f"output {output!r} is not '<point>.<dof>' with dof in {tuple(DOF_UNITS)}")
    return DOF_UNITS[dof]


def speed_key(speed_m_s: float) -> str:
    """Group name of a mean speed: the speed to six significant digits [m/s]."""
    return format(float(speed_m_s), ".6g")


def _as_array(value, name: str, ndim: int) -> np.ndarray:
    array = np.array(value, dtype=float)
    array.setflags(write=False)
    if array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {array.shape}")
    return array


@dataclass(frozen=True)
class CaseRecord:
    """What a results file keeps of its case: enough to re-run it and to report without the solvers.

    name : case name. source_text : the case's TOML text. content_hash : its content hash (resume check).
    outputs : output names ``"<point>.<dof>"`` in column order. deck_width_m : B [m].
    torsion_as_equivalent : report torsion as the equivalent displacement B/2 theta [m] (IABSE convention).
    published_text : JSON text of the published results the case is checked against, or None.
    package_version : version of buffet that wrote the file.
    """

    name: str
    source_text: str
    content_hash: str
    outputs: tuple[str, ...]
    deck_width_m: float
    torsion_as_equivalent: bool
    published_text: str | None
    package_version: str

    def __post_init__(self):
        object.__setattr__(self, "outputs", tuple(self.outputs))
        if not self.outputs:
            raise ValueError("CaseRecord.outputs is empty; expected at least one output name")
        for output in self.outputs:
            output_units(output)
        if not self.deck_width_m > 0:
            raise ValueError(f"CaseRecord.deck_width_m = {self.deck_width_m!r}; expected a positive width [m]")
        if not self.content_hash:
            raise ValueError("CaseRecord.content_hash is empty")
        if self.published_text is not None:
            json.loads(self.published_text)

    @property
    def output_units(self) -> tuple[str, ...]:
        return tuple(output_units(output) for output in self.outputs)

    @property
    def published(self) -> dict | None:
        return None if self.published_text is None else json.loads(self.published_text)


@dataclass(frozen=True)
class RunSettings:
    """Settings that make results comparable: a file refuses results made with other settings."""

    frequency_min_Hz: float
    frequency_max_Hz: float
    n_frequencies: int
    td_duration_s: float
    td_dt_s: float
    td_cutoff_Hz: float
    self_excited: bool
    linearisation: str

    def __post_init__(self):
        for name in ("frequency_max_Hz", "td_duration_s", "td_dt_s", "td_cutoff_Hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"RunSettings.{name} = {getattr(self, name)!r}; expected a positive value")
        if not 0 <= self.frequency_min_Hz < self.frequency_max_Hz:
            raise ValueError(
                f"RunSettings frequency range [{self.frequency_min_Hz}, {self.frequency_max_Hz}] Hz is not "
                "0 <= min < max"
            )
        if self.n_frequencies < 2:
            raise ValueError(f"RunSettings.n_frequencies = {self.n_frequencies}; expected at least 2")


@dataclass(frozen=True)
class FDSpeedResult:
    """Frequency-domain result at one mean speed.

    frequency_Hz (n_f,) [Hz]; psd (n_f, n_out) one-sided per Hz [m^2/Hz or rad^2/Hz per output];
    rms (n_out,) [m or rad]; mode_frequency_Hz (n_m,) [Hz] and mode_damping_ratio (n_m,) [1] of the in-wind modes.
    The FD response on the TD simulator's own lines (``freqdomain.line_response``; all three or none):
    line_frequency_Hz (N,) [Hz], the mean frequency of each outer interval of the lines; line_psd (N, n_out)
    [unit^2/Hz], the expected PSD there (it does not depend on the phases); line_width_Hz [Hz], the interval width;
    line_period_s [s], the period T0 of the lines.
    """

    speed_m_s: float
    frequency_Hz: np.ndarray
    psd: np.ndarray
    rms: np.ndarray
    mode_frequency_Hz: np.ndarray
    mode_damping_ratio: np.ndarray
    line_frequency_Hz: np.ndarray | None = None
    line_psd: np.ndarray | None = None
    line_width_Hz: float | None = None
    line_period_s: float | None = None

    def __post_init__(self):
        _set_arrays(self, frequency_Hz=1, psd=2, rms=1, mode_frequency_Hz=1, mode_damping_ratio=1)
        _check_spectrum(self, "FDSpeedResult")
        lines = (self.line_frequency_Hz, self.line_psd, self.line_width_Hz, self.line_period_s)
        if any(item is not None for item in lines):
            if any(item is None for item in lines):
                raise ValueError("FDSpeedResult: line_frequency_Hz, line_psd, line_width_Hz and line_period_s go "
                                 "together (all or none)")
            _set_arrays(self, line_frequency_Hz=1, line_psd=2)
            if self.line_psd.shape != (self.line_frequency_Hz.shape[0], self.rms.shape[0]):
                raise ValueError(f"FDSpeedResult line_psd shape {self.line_psd.shape}; expected "
                                 f"({self.line_frequency_Hz.shape[0]}, {self.rms.shape[0]})")
            object.__setattr__(self, "line_width_Hz", float(self.line_width_Hz))
            object.__setattr__(self, "line_period_s", float(self.line_period_s))
            if not (self.line_width_Hz > 0 and self.line_period_s > 0):
                raise ValueError(f"FDSpeedResult line_width_Hz = {self.line_width_Hz}, line_period_s = "
                                 f"{self.line_period_s}; expected > 0")

    @property
    def has_lines(self) -> bool:
        return self.line_psd is not None
        if self.mode_frequency_Hz.shape != self.mode_damping_ratio.shape:
            raise ValueError(
                f"FDSpeedResult mode_frequency_Hz {self.mode_frequency_Hz.shape} and mode_damping_ratio "
                f"{self.mode_damping_ratio.shape} differ in shape"
            )


@dataclass(frozen=True)
class TDSeedResult:
    """Time-domain result at one mean speed and seed.

    frequency_Hz (n_f,) [Hz]; psd (n_f, n_out) Welch estimate, one-sided per Hz; rms (n_out,) standard deviation
    of the response about its mean [m or rad]; mean (n_out,) [m or rad]; duration_s: analysed record length [s];
    n_segments: Welch segments averaged (their number sets the PSD's random error, 1/sqrt(n_segments));
    period_s: period T0 of the wind lines the record is the start of [s] (None in files that predate it).
    """

    speed_m_s: float
    seed: int
    frequency_Hz: np.ndarray
    psd: np.ndarray
    rms: np.ndarray
    mean: np.ndarray
    duration_s: float
    n_segments: int
    period_s: float | None = None

    def __post_init__(self):
        _set_arrays(self, frequency_Hz=1, psd=2, rms=1, mean=1)
        if self.period_s is not None:
            object.__setattr__(self, "period_s", float(self.period_s))
            if not self.period_s >= self.duration_s:
                raise ValueError(f"TDSeedResult period_s = {self.period_s}; expected at least the record "
                                 f"{self.duration_s} s")
        _check_spectrum(self, "TDSeedResult")
        if self.mean.shape != self.rms.shape:
            raise ValueError(f"TDSeedResult mean {self.mean.shape} and rms {self.rms.shape} differ in shape")
        if not self.duration_s > 0 or self.n_segments < 1:
            raise ValueError(
                f"TDSeedResult duration_s = {self.duration_s}, n_segments = {self.n_segments}; expected > 0 and >= 1"
            )
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "n_segments", int(self.n_segments))


@dataclass(frozen=True)
class StabilityResult:
    """In-wind modes against mean speed and the flutter onset.

    speed_m_s (n_s,) [m/s]; frequency_Hz (n_s, n_m) [Hz]; damping_ratio (n_s, n_m) [1] (total: structural and
    aerodynamic); flutter_speed_m_s and flutter_frequency_Hz, NaN when no flutter was found in the range searched.
    """

    speed_m_s: np.ndarray
    frequency_Hz: np.ndarray
    damping_ratio: np.ndarray
    flutter_speed_m_s: float
    flutter_frequency_Hz: float

    def __post_init__(self):
        _set_arrays(self, speed_m_s=1, frequency_Hz=2, damping_ratio=2)
        n_s = self.speed_m_s.shape[0]
        if self.frequency_Hz.shape != self.damping_ratio.shape or self.frequency_Hz.shape[0] != n_s:
            raise ValueError(
                f"StabilityResult shapes: speed {self.speed_m_s.shape}, frequency {self.frequency_Hz.shape}, "
                f"damping {self.damping_ratio.shape}; expected (n_s,), (n_s, n_m), (n_s, n_m)"
            )
        object.__setattr__(self, "flutter_speed_m_s", float(self.flutter_speed_m_s))
        object.__setattr__(self, "flutter_frequency_Hz", float(self.flutter_frequency_Hz))


def _set_arrays(instance, **ndims: int) -> None:
    for name, ndim in ndims.items():
        object.__setattr__(instance, name, _as_array(getattr(instance, name), f"{type(instance).__name__}.{name}",
                                                     ndim))
    if hasattr(instance, "speed_m_s") and np.ndim(instance.speed_m_s) == 0:
        object.__setattr__(instance, "speed_m_s", float(instance.speed_m_s))


def _check_spectrum(result, kind: str) -> None:
    n_f = result.frequency_Hz.shape[0]
    if result.psd.shape[0] != n_f or result.psd.shape[1] != result.rms.shape[0]:
        raise ValueError(
            f"{kind} psd shape {result.psd.shape} does not match frequency ({n_f},) and rms {result.rms.shape}: "
            "expected (n_f, n_out)"
        )


@dataclass(frozen=True)
class SameSeedResult:
    """Both solvers on one realisation of the turbulence at one mean speed and seed (:mod:`compare.same_seed`).

    self_excited : bool. dt_s : TD time step [s]. period_s : period of the lines = the record [s].
    Per output (n_out,): rms of the FD response [m or rad]; relative_rms_difference = rms(TD - FD) / rms [1];
    worst_difference = max |TD - FD| / rms [1] at worst_time_s [s]; hold_bound and fit_bound [1] (relative RMS of
    the predicted first-order-hold and rheological-fit parts; their sum bounds the difference); passed (bool).
    window_time_s (n_w,) [s], window_td and window_fd (n_w, n_out) [m or rad]: a short window of both histories.
    diagnosis: where failing outputs differ (empty when all pass).
    """

    speed_m_s: float
    seed: int
    self_excited: bool
    dt_s: float
    period_s: float
    rms: np.ndarray
    relative_rms_difference: np.ndarray
    worst_difference: np.ndarray
    worst_time_s: np.ndarray
    hold_bound: np.ndarray
    fit_bound: np.ndarray
    passed: np.ndarray
    window_time_s: np.ndarray
    window_td: np.ndarray
    window_fd: np.ndarray
    diagnosis: str = ""

    def __post_init__(self):
        _set_arrays(self, rms=1, relative_rms_difference=1, worst_difference=1, worst_time_s=1, hold_bound=1,
                    fit_bound=1, window_time_s=1, window_td=2, window_fd=2)
        passed = np.array(self.passed, dtype=bool)
        passed.setflags(write=False)
        object.__setattr__(self, "passed", passed)
        n_out, n_w = self.rms.shape[0], self.window_time_s.shape[0]
        for name in ("relative_rms_difference", "worst_difference", "worst_time_s", "hold_bound", "fit_bound",
                     "passed"):
            if getattr(self, name).shape != (n_out,):
                raise ValueError(f"SameSeedResult.{name} shape {getattr(self, name).shape}; expected ({n_out},)")
        for name in ("window_td", "window_fd"):
            if getattr(self, name).shape != (n_w, n_out):
                raise ValueError(f"SameSeedResult.{name} shape {getattr(self, name).shape}; expected "
                                 f"({n_w}, {n_out})")
        if not (self.dt_s > 0 and self.period_s > 0):
            raise ValueError(f"SameSeedResult dt_s = {self.dt_s}, period_s = {self.period_s}; expected > 0")
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "self_excited", bool(self.self_excited))
        object.__setattr__(self, "dt_s", float(self.dt_s))
        object.__setattr__(self, "period_s", float(self.period_s))
        object.__setattr__(self, "diagnosis", str(self.diagnosis))


@dataclass(frozen=True)
class Results:
    """Everything in a results file. ``fd`` is keyed by speed [m/s], ``td`` by (speed [m/s], seed)."""

    case: CaseRecord
    settings: RunSettings
    stability: StabilityResult | None = None
    fd: Mapping[float, FDSpeedResult] = field(default_factory=dict)
    td: Mapping[tuple[float, int], TDSeedResult] = field(default_factory=dict)
    same_seed: Mapping[tuple[float, int], SameSeedResult] = field(default_factory=dict)

    @property
    def speeds(self) -> tuple[float, ...]:
        """Mean speeds with any result, ascending [m/s]."""
        return tuple(sorted(set(self.fd) | {speed for speed, _ in self.td}))

    def seeds(self, speed_m_s: float) -> tuple[int, ...]:
        return tuple(sorted(seed for speed, seed in self.td if speed == speed_m_s))

    def td_at(self, speed_m_s: float) -> list[TDSeedResult]:
        return [self.td[(speed_m_s, seed)] for seed in self.seeds(speed_m_s)]


# --- writing ---------------------------------------------------------------------------------------------------

def _write_dataset(group: h5py.Group, name: str, data, units: str, dims: tuple[str, ...], *,
                   checksummed: bool = True) -> None:
    """One dataset with its ``units`` and ``dims``; ``checksummed`` stores it as described in the module docstring
    (results files), else plainly (study files, whose reader takes datasets as they are)."""
    if isinstance(data, str):
        if checksummed:
            dataset = _checksummed_dataset(group, name, np.frombuffer(data.encode(TEXT_ENCODING), dtype=np.uint8))
            dataset.attrs[ATTR_ENCODING] = TEXT_ENCODING
        else:
            dataset = group.create_dataset(name, data=data, dtype=h5py.string_dtype())
    else:
        array = np.asarray(data)
        if array.ndim != len(dims):
            raise ValueError(f"dataset {name!r}: {array.ndim} dimension(s) but dims {dims}")
        if not checksummed:
            dataset = group.create_dataset(name, data=array)
        else:
            if array.dtype.kind in "OU":
                array = np.array([str(item).encode(TEXT_ENCODING) for item in array.ravel()]).reshape(array.shape)
            dataset = _checksummed_dataset(group, name, array.reshape(1) if array.ndim == 0 else array)
    dataset.attrs[ATTR_UNITS] = units
    dataset.attrs[ATTR_DIMS] = np.array(dims, dtype=h5py.string_dtype())


def _checksummed_dataset(group: h5py.Group, name: str, array: np.ndarray) -> h5py.Dataset:
    if array.size == 0:  # no data bytes to protect, and HDF5 cannot chunk an empty extent
        return group.create_dataset(name, data=array)
    return group.create_dataset(name, data=array, chunks=array.shape, fletcher32=True)


def _write_per_output(group: h5py.Group, name: str, outputs, values: np.ndarray, units_of, dims) -> None:
    sub = group.create_group(name)
    for column, output in enumerate(outputs):
        _write_dataset(sub, output, values[..., column], units_of(output), dims)


def _write_header(handle: h5py.File, case: CaseRecord, settings: RunSettings) -> None:
    handle.attrs[ATTR_FORMAT] = FORMAT_NAME
    handle.attrs[ATTR_FORMAT_VERSION] = FORMAT_VERSION
    handle.attrs[ATTR_PACKAGE_VERSION] = case.package_version
    handle.attrs[ATTR_CASE_NAME] = case.name
    handle.attrs[ATTR_CASE_HASH] = case.content_hash
    group = handle.create_group(CASE_GROUP)
    _write_dataset(group, CASE_SOURCE, case.source_text, "", ())
    if case.published_text is not None:
        _write_dataset(group, CASE_PUBLISHED, case.published_text, "", ())
    _write_dataset(group, CASE_OUTPUTS, np.array(case.outputs, dtype=h5py.string_dtype()), "", ("output",))
    _write_dataset(group, CASE_OUTPUT_UNITS, np.array(case.output_units, dtype=h5py.string_dtype()), "",
                   ("output",))
    _write_dataset(group, CASE_DECK_WIDTH, case.deck_width_m, "m", ())
    _write_dataset(group, CASE_TORSION_EQUIVALENT, case.torsion_as_equivalent, "1", ())
    group = handle.create_group(SETTINGS_GROUP)
    for name, units in SETTINGS_UNITS.items():
        _write_dataset(group, name, getattr(settings, name), units, ())


def _speed_group(handle: h5py.File, speed_m_s: float) -> h5py.Group:
    speeds = handle.require_group(SPEEDS_GROUP)
    key = speed_key(speed_m_s)
    if key not in speeds:
        group = speeds.create_group(key)
        group.attrs[ATTR_SPEED] = float(speed_m_s)
    return speeds[key]


def _write_fd(handle: h5py.File, case: CaseRecord, result: FDSpeedResult) -> None:
    group = _speed_group(handle, result.speed_m_s).create_group(FD_GROUP)
    _write_dataset(group, FREQUENCY, result.frequency_Hz, "Hz", ("frequency",))
    _write_per_output(group, PSD_GROUP, case.outputs, result.psd, lambda o: f"{output_units(o)}^2/Hz",
                      ("frequency",))
    _write_per_output(group, RMS_GROUP, case.outputs, result.rms, output_units, ())
    _write_dataset(group, MODE_FREQUENCY, result.mode_frequency_Hz, "Hz", ("mode",))
    _write_dataset(group, MODE_DAMPING, result.mode_damping_ratio, "1", ("mode",))
    if result.has_lines:
        lines = group.create_group(LINES_GROUP)
        _write_dataset(lines, FREQUENCY, result.line_frequency_Hz, "Hz", ("interval",))
        _write_per_output(lines, PSD_GROUP, case.outputs, result.line_psd, lambda o: f"{output_units(o)}^2/Hz",
                          ("interval",))
        _write_dataset(lines, LINES_WIDTH, result.line_width_Hz, "Hz", ())
        _write_dataset(lines, PERIOD, result.line_period_s, "s", ())


def _td_name(seed: int) -> str:
    return f"seed_{int(seed)}"


def _write_td(handle: h5py.File, case: CaseRecord, result: TDSeedResult) -> None:
    td = _speed_group(handle, result.speed_m_s).require_group(TD_GROUP)
    group = td.create_group(_td_name(result.seed))
    group.attrs[ATTR_SEED] = result.seed
    _write_dataset(group, FREQUENCY, result.frequency_Hz, "Hz", ("frequency",))
    _write_per_output(group, PSD_GROUP, case.outputs, result.psd, lambda o: f"{output_units(o)}^2/Hz",
                      ("frequency",))
    _write_per_output(group, RMS_GROUP, case.outputs, result.rms, output_units, ())
    _write_per_output(group, MEAN_GROUP, case.outputs, result.mean, output_units, ())
    _write_dataset(group, TD_DURATION, result.duration_s, "s", ())
    _write_dataset(group, TD_SEGMENTS, result.n_segments, "1", ())
    if result.period_s is not None:
        _write_dataset(group, PERIOD, result.period_s, "s", ())


def _write_same_seed(handle: h5py.File, case: CaseRecord, result: SameSeedResult) -> None:
    parent = _speed_group(handle, result.speed_m_s).require_group(SAME_SEED_GROUP)
    group = parent.create_group(_td_name(result.seed))
    group.attrs[ATTR_SEED] = result.seed
    for name, units in SAME_SEED_SCALARS.items():
        _write_dataset(group, name, getattr(result, name), units, ())
    for name, units in SAME_SEED_PER_OUTPUT.items():
        _write_per_output(group, name, case.outputs, getattr(result, name),
                          output_units if units is None else (lambda _, units=units: units), ())
    _write_dataset(group, SAME_SEED_WINDOW_TIME, result.window_time_s, "s", ("time",))
    _write_per_output(group, SAME_SEED_WINDOW_TD, case.outputs, result.window_td, output_units, ("time",))
    _write_per_output(group, SAME_SEED_WINDOW_FD, case.outputs, result.window_fd, output_units, ("time",))
    _write_dataset(group, SAME_SEED_DIAGNOSIS, result.diagnosis, "", ())


def _write_stability(handle: h5py.File, result: StabilityResult) -> None:
    group = handle.create_group(STABILITY_GROUP)
    _write_dataset(group, STABILITY_SPEED, result.speed_m_s, "m/s", ("speed",))
    _write_dataset(group, STABILITY_FREQUENCY, result.frequency_Hz, "Hz", ("speed", "mode"))
    _write_dataset(group, STABILITY_DAMPING, result.damping_ratio, "1", ("speed", "mode"))
    _write_dataset(group, STABILITY_FLUTTER_SPEED, result.flutter_speed_m_s, "m/s", ())
    _write_dataset(group, STABILITY_FLUTTER_FREQUENCY, result.flutter_frequency_Hz, "Hz", ())


def _fsync_directory(directory: Path) -> None:
    try:
        descriptor = os.open(directory, os.O_RDONLY)
    except OSError:  # platforms without directory descriptors
        return
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def _temporary_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def _remove_stale_temporaries(path: Path) -> None:
    """Temporary files of writers that died (killed mid-update); their pid is no longer running."""
    for candidate in path.parent.glob(f".{path.name}.tmp-*"):
        pid_text = candidate.name.rsplit("-", 1)[-1]
        if not pid_text.isdigit():
            continue
        pid = int(pid_text)
        if pid == os.getpid():
            candidate.unlink(missing_ok=True)
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            candidate.unlink(missing_ok=True)
        except PermissionError:
            pass


def _digest_block(content: bytes) -> bytes:
    text = DIGEST_MAGIC + hashlib.sha256(content).hexdigest().encode("ascii") + b"\n"
    return text + bytes(USERBLOCK - len(text))


def _check_digest(path: Path) -> bool:
    """Whether the file has the digest user block, after checking that it matches (ResultsFileError otherwise)."""
    data = path.read_bytes()
    if not data.startswith(DIGEST_MAGIC):
        return False
    if len(data) <= USERBLOCK or data[:USERBLOCK] != _digest_block(data[USERBLOCK:]):
        raise ResultsFileError(f"{path}: its SHA-256 does not match its contents; the file is corrupt or truncated "
                               "and will not be appended to")
    return True


def seal_results_file(path) -> None:
    """Rewrite the SHA-256 user block of a results file after a deliberate edit outside buffet (a test that removes
    a dataset with h5py, a repair): without it every such edit reads as damage. In place, not atomically."""
    path = Path(path)
    data = path.read_bytes()
    if not data.startswith(DIGEST_MAGIC):
        raise ResultsFileError(f"{path} has no SHA-256 user block to rewrite (not a results file of format version "
                               f"{FORMAT_VERSION})")
    path.write_bytes(_digest_block(data[USERBLOCK:]) + data[USERBLOCK:])


def _atomic_update(path: Path, update, libver=LIBVER, digest: bool = True) -> None:
    """Apply ``update(h5py.File)`` to a copy of ``path`` and replace ``path`` by it atomically (new objects in the
    HDF5 object format ``libver``, None for the library's default; ``digest``: the file has the SHA-256 user
    block, rewritten after the update)."""
    temporary = _temporary_path(path)
    try:
        if path.exists():
            shutil.copyfile(path, temporary)
            options = dict(mode="r+")
        else:
            options = dict(mode="w", userblock_size=USERBLOCK) if digest else dict(mode="w")
        with h5py.File(temporary, libver=libver, **options) as handle:
            update(handle)
        with open(temporary, "rb+") as raw:
            if digest:
                content = raw.read()[USERBLOCK:]
                raw.seek(0)
                raw.write(_digest_block(content))
                raw.flush()
            os.fsync(raw.fileno())
        os.replace(temporary, path)
        _fsync_directory(path.parent)
    finally:
        temporary.unlink(missing_ok=True)


def write_group_atomically(path, name: str, datasets, attrs=None, root_attrs=None) -> None:
    """Add one complete group to an HDF5 file (created if absent) by the atomic update of this module.

    path : the file. name : '/'-separated path of the new group (an error if it exists). datasets : mapping
    dataset name (may contain '/' for sub-groups) -> ``(data, units, dims)``, written with the ``units`` and
    ``dims`` attributes of every dataset here. attrs : attributes of the new group. root_attrs : attributes set
    on the file's root in the same update (e.g. a header on the first write). Other writers of study files
    (compare.studies) use this instead of a writer of their own.
    """
    def update(handle: h5py.File) -> None:
        for key, value in (root_attrs or {}).items():
            handle.attrs[key] = value
        group = handle.create_group(name)
        for key, value in (attrs or {}).items():
            group.attrs[key] = value
        for dataset_name, (data, units, dims) in datasets.items():
            parent_name, _, leaf = dataset_name.rpartition("/")
            parent = group.require_group(parent_name) if parent_name else group
            _write_dataset(parent, leaf, data, units, tuple(dims), checksummed=False)

    path = Path(path)
    _remove_stale_temporaries(path)
    _atomic_update(path, update, libver=None, digest=False)


class ResultsFile:
    """A results file being filled by a run. Only the parent process of a run writes it.

    ``ResultsFile.open(path, case, settings)`` creates the file, or opens an existing one after checking that it
    is a readable results file of the same case (content hash) made with the same settings; otherwise it raises
    :class:`CaseMismatchError` or :class:`ResultsFileError` and leaves the file untouched.
    """

    def __init__(self, path: Path, case: CaseRecord, settings: RunSettings, done_fd, done_td, has_stability,
                 done_same_seed=()):
        self.path = path
        self.case = case
        self.settings = settings
        self._done_fd = set(done_fd)
        self._done_td = set(done_td)
        self._done_same_seed = set(done_same_seed)
        self._has_stability = has_stability

    @classmethod
    def open(cls, path, case: CaseRecord, settings: RunSettings) -> "ResultsFile":
        path = Path(path)
        _remove_stale_temporaries(path)
        if not path.exists():
            _atomic_update(path, lambda handle: _write_header(handle, case, settings))
            return cls(path, case, settings, (), (), False)
        existing = read_results(path)
        version = _format_version(path)
        if version != FORMAT_VERSION:
            raise ResultsFileError(f"{path} has results format version {version} (written without checksums by an "
                                   f"older buffet); it can be reported but will not be appended to: choose another "
                                   "output file")
        if existing.case.content_hash != case.content_hash:
            raise CaseMismatchError(
                f"{path} holds results of case {existing.case.name!r} (hash {existing.case.content_hash[:12]}), "
                f"not of case {case.name!r} (hash {case.content_hash[:12]}); refusing to mix them: "
                "choose another output file"
            )
        if existing.settings != settings:
            differences = [
                f"{name}: file {getattr(existing.settings, name)!r}, now {getattr(settings, name)!r}"
                for name in SETTINGS_UNITS
                if getattr(existing.settings, name) != getattr(settings, name)
            ]
            raise CaseMismatchError(
                f"{path} was made with other run settings ({'; '.join(differences)}); refusing to mix them: "
                "choose another output file"
            )
        return cls(path, existing.case, settings, existing.fd, existing.td, existing.stability is not None,
                   existing.same_seed)

    def has_fd(self, speed_m_s: float) -> bool:
        return float(speed_m_s) in self._done_fd

    def has_td(self, speed_m_s: float, seed: int) -> bool:
        return (float(speed_m_s), int(seed)) in self._done_td

    @property
    def has_stability(self) -> bool:
        return self._has_stability

    def write_fd(self, result: FDSpeedResult) -> None:
        self._check_outputs(result)
        _atomic_update(self.path, lambda handle: _write_fd(handle, self.case, result))
        self._done_fd.add(result.speed_m_s)

    def has_same_seed(self, speed_m_s: float, seed: int) -> bool:
        return (float(speed_m_s), int(seed)) in self._done_same_seed

    def write_same_seed(self, result: SameSeedResult) -> None:
        self._check_outputs(result)
        _atomic_update(self.path, lambda handle: _write_same_seed(handle, self.case, result))
        self._done_same_seed.add((result.speed_m_s, result.seed))

    def write_td(self, result: TDSeedResult) -> None:
        self._check_outputs(result)
        _atomic_update(self.path, lambda handle: _write_td(handle, self.case, result))
        self._done_td.add((result.speed_m_s, result.seed))

    def write_stability(self, result: StabilityResult) -> None:
        _atomic_update(self.path, lambda handle: _write_stability(handle, result))
        self._has_stability = True

    def _check_outputs(self, result) -> None:
        if result.rms.shape != (len(self.case.outputs),):
            raise ValueError(
                f"result has {result.rms.shape[0]} outputs; the case has {len(self.case.outputs)} "
                f"({', '.join(self.case.outputs)})"
            )


# --- reading ---------------------------------------------------------------------------------------------------

def _read(group: h5py.Group, name: str, path: Path):
    """A dataset's value as written: text as str, names as a tuple of str, scalars as numpy scalars (both the
    checksummed storage of version 2 and the plain storage of version 1)."""
    if name not in group:
        raise ResultsFileError(f"{path}: dataset {group.name}/{name} is missing; the file is incomplete")
    dataset = group[name]
    value = dataset[()]
    if ATTR_ENCODING in dataset.attrs:
        return np.asarray(value, dtype=np.uint8).tobytes().decode(str(dataset.attrs[ATTR_ENCODING]))
    if isinstance(value, bytes):
        return value.decode(TEXT_ENCODING)
    if isinstance(value, np.ndarray) and value.dtype.kind in "OS":
        return tuple(item.decode(TEXT_ENCODING) if isinstance(item, bytes) else item for item in value)
    if isinstance(value, np.ndarray) and value.shape == (1,) and len(dataset.attrs.get(ATTR_DIMS, ())) == 0:
        return value[0]
    return value


def _read_per_output(group: h5py.Group, name: str, outputs, path: Path) -> np.ndarray:
    if name not in group:
        raise ResultsFileError(f"{path}: group {group.name}/{name} is missing; the file is incomplete")
    sub = group[name]
    return np.stack([np.asarray(_read(sub, output, path), dtype=float) for output in outputs], axis=-1)


def read_results(path) -> Results:
    """Read a whole results file. Raises :class:`ResultsFileError` when it is corrupt, truncated or foreign."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"results file {path} does not exist")
    has_digest = _check_digest(path)
    try:
        handle = h5py.File(path, "r")
    except (OSError, RuntimeError, ValueError) as error:
        raise ResultsFileError(
            f"{path} cannot be opened as HDF5 ({error}); it is corrupt or truncated and will not be appended to"
        ) from None
    try:
        with handle:
            if not has_digest and int(handle.attrs.get(ATTR_FORMAT_VERSION, -1)) >= 2:
                raise ResultsFileError(f"{path}: the SHA-256 user block of a results file of format version 2 is "
                                       "missing or damaged; the file is corrupt or truncated and will not be "
                                       "appended to")
            return _read_all(handle, path)
    except ResultsFileError:
        raise
    except (KeyError, OSError, RuntimeError, ValueError, TypeError, AttributeError, IndexError) as error:
        # UnicodeDecodeError is a ValueError. A failed checksum is an OSError from HDF5's filter pipeline.
        raise ResultsFileError(f"{path} is corrupt or incomplete ({type(error).__name__}: {error}); it will not be "
                               "appended to") from None


def _format_version(path: Path) -> int:
    with h5py.File(path, "r") as handle:
        return int(handle.attrs.get(ATTR_FORMAT_VERSION, -1))


def _read_all(handle: h5py.File, path: Path) -> Results:
    if handle.attrs.get(ATTR_FORMAT) != FORMAT_NAME:
        raise ResultsFileError(f"{path} is an HDF5 file but not a buffet results file (no format={FORMAT_NAME!r})")
    version = int(handle.attrs.get(ATTR_FORMAT_VERSION, -1))
    if version not in READABLE_VERSIONS:
        raise ResultsFileError(f"{path} has results format version {version}; this buffet reads versions "
                               f"{', '.join(map(str, READABLE_VERSIONS))}")
    group = handle[CASE_GROUP]
    published = _read(group, CASE_PUBLISHED, path) if CASE_PUBLISHED in group else None
    case = CaseRecord(
        name=str(handle.attrs[ATTR_CASE_NAME]),
        source_text=_read(group, CASE_SOURCE, path),
        content_hash=str(handle.attrs[ATTR_CASE_HASH]),
        outputs=_read(group, CASE_OUTPUTS, path),
        deck_width_m=float(_read(group, CASE_DECK_WIDTH, path)),
        torsion_as_equivalent=bool(_read(group, CASE_TORSION_EQUIVALENT, path)),
        published_text=published,
        package_version=str(handle.attrs[ATTR_PACKAGE_VERSION]),
    )
    group = handle[SETTINGS_GROUP]
    types = {item.name: item.type for item in dataclasses.fields(RunSettings)}
    settings = RunSettings(**{
        name: _coerce(_read(group, name, path), types[name]) for name in SETTINGS_UNITS
    })
    stability = None
    if STABILITY_GROUP in handle:
        group = handle[STABILITY_GROUP]
        stability = StabilityResult(
            speed_m_s=_read(group, STABILITY_SPEED, path),
            frequency_Hz=_read(group, STABILITY_FREQUENCY, path),
            damping_ratio=_read(group, STABILITY_DAMPING, path),
            flutter_speed_m_s=_read(group, STABILITY_FLUTTER_SPEED, path),
            flutter_frequency_Hz=_read(group, STABILITY_FLUTTER_FREQUENCY, path),
        )
    fd: dict[float, FDSpeedResult] = {}
    td: dict[tuple[float, int], TDSeedResult] = {}
    same_seed: dict[tuple[float, int], SameSeedResult] = {}
    for speed_group in handle.get(SPEEDS_GROUP, {}).values():
        speed = float(speed_group.attrs[ATTR_SPEED])
        if FD_GROUP in speed_group:
            group = speed_group[FD_GROUP]
            lines = {}
            if LINES_GROUP in group:
                sub = group[LINES_GROUP]
                lines = dict(line_frequency_Hz=_read(sub, FREQUENCY, path),
                             line_psd=_read_per_output(sub, PSD_GROUP, case.outputs, path),
                             line_width_Hz=float(_read(sub, LINES_WIDTH, path)),
                             line_period_s=float(_read(sub, PERIOD, path)))
            fd[speed] = FDSpeedResult(
                speed_m_s=speed,
                frequency_Hz=_read(group, FREQUENCY, path),
                psd=_read_per_output(group, PSD_GROUP, case.outputs, path),
                rms=_read_per_output(group, RMS_GROUP, case.outputs, path),
                mode_frequency_Hz=_read(group, MODE_FREQUENCY, path),
                mode_damping_ratio=_read(group, MODE_DAMPING, path),
                **lines,
            )
        for group in speed_group.get(TD_GROUP, {}).values():
            seed = int(group.attrs[ATTR_SEED])
            td[(speed, seed)] = TDSeedResult(
                speed_m_s=speed,
                seed=seed,
                frequency_Hz=_read(group, FREQUENCY, path),
                psd=_read_per_output(group, PSD_GROUP, case.outputs, path),
                rms=_read_per_output(group, RMS_GROUP, case.outputs, path),
                mean=_read_per_output(group, MEAN_GROUP, case.outputs, path),
                duration_s=float(_read(group, TD_DURATION, path)),
                n_segments=int(_read(group, TD_SEGMENTS, path)),
                period_s=float(_read(group, PERIOD, path)) if PERIOD in group else None,
            )
        for group in speed_group.get(SAME_SEED_GROUP, {}).values():
            seed = int(group.attrs[ATTR_SEED])
            same_seed[(speed, seed)] = SameSeedResult(
                speed_m_s=speed, seed=seed,
                **{name: _read(group, name, path) for name in SAME_SEED_SCALARS},
                **{name: _read_per_output(group, name, case.outputs, path) for name in SAME_SEED_PER_OUTPUT},
                window_time_s=_read(group, SAME_SEED_WINDOW_TIME, path),
                window_td=_read_per_output(group, SAME_SEED_WINDOW_TD, case.outputs, path),
                window_fd=_read_per_output(group, SAME_SEED_WINDOW_FD, case.outputs, path),
                diagnosis=_read(group, SAME_SEED_DIAGNOSIS, path),
            )
    return Results(case=case, settings=settings, stability=stability, fd=fd, td=td, same_seed=same_seed)


def _coerce(value, annotation: str):
    kind = {"float": float, "int": int, "bool": bool, "str": str}[str(annotation)]
    return kind(value)
