"""Turbulence histories from the Shinozuka-Deodatis line amplitudes (Deodatis 1996; METHODS.md).

The only random input of the project is :func:`wind.amplitudes.line_amplitudes`: complex amplitudes ``a[k, j]`` of
lines at ``f_k = k / T0`` so that process ``j`` is ``x_j(t) = Re sum_k a[k, j] exp(2 pi i f_k t)``. On the grid
``t_n = n dt`` with ``N = T0 / dt`` samples this sum is exactly one inverse real FFT per process (the lines are integer
multiples of ``1 / T0``): with ``a`` placed at bins 1..K of a spectrum of length N, ``x_j(t_n) = (N / 2) irfft``.
The record is periodic with period T0 and ergodic over it (double indexing).

Checks (clear errors): the time step may not exceed the Nyquist limit ``1 / (2 f_cutoff)`` (at the limit the last
line sits on the Nyquist bin, where only its cosine part is seen on the grid), the duration may not exceed the
period, T0 must be a whole number of steps. A record that would exceed a memory budget is generated in chunks of processes and streamed
to HDF5; processes are independent inverse FFTs of the same amplitudes, so the chunking never changes a sample.
"""
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft

from wind.amplitudes import line_amplitudes
from wind.field import WindField

DEFAULT_MEMORY_BUDGET_BYTES = 2 * 1024**3
"""Memory the generator may use for amplitudes and histories before it streams to HDF5 [bytes]."""

HDF5_GROUP = "wind"
"""Group of a streamed wind file: one dataset per component, (n_t, n_p) [m/s], plus ``time`` and ``points``."""


@dataclass(frozen=True)
class TimeGrid:
    """Sampling of a simulated record.

    Parameters
    ----------
    dt : float [s]
        Time step.
    n_samples : int
        Samples of the record, ``duration / dt``.
    n_period : int
        Samples of one period ``T0 / dt`` of the process (the length of the inverse FFT).
    cutoff_Hz : float [Hz]
        Highest frequency simulated.
    """

    dt: float
    n_samples: int
    n_period: int
    cutoff_Hz: float

    @property
    def duration(self) -> float:
        return self.n_samples * self.dt

    @property
    def period(self) -> float:
        return self.n_period * self.dt

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n_samples) * self.dt


def _whole_steps(name, value, dt):
    steps = value / dt
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ValueError(f"{name} = {value!r} s: expected a whole number of time steps dt = {dt!r} s "
                         f"(got {steps!r} steps)")
    return int(round(steps))


def time_grid(duration, dt, cutoff_Hz, period=None) -> TimeGrid:
    """Validate a simulation's sampling.

    Parameters
    ----------
    duration : float [s]
        Record length.
    dt : float [s]
        Time step; must satisfy ``dt <= 1 / (2 cutoff_Hz)``.
    cutoff_Hz : float [Hz]
        Highest frequency of the lines.
    period : float or None [s]
        Period T0 of the simulated process (the spacing of the lines is 1 / T0); the duration by default. A
        duration longer than the period would repeat the record, so it is an error.
    """
    for name, value, unit in (("duration", duration, "s"), ("dt", dt, "s"), ("cutoff_Hz", cutoff_Hz, "Hz")):
        if isinstance(value, bool) or np.ndim(value) != 0 or not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name}: expected a finite number > 0 [{unit}], got {value!r}")
    period = duration if period is None else period
    if isinstance(period, bool) or np.ndim(period) != 0 or not np.isfinite(period) or period <= 0:
        raise ValueError(f"period: expected a finite number > 0 [s], got {period!r}")
    if dt > (1.0 + 1e-12) / (2.0 * cutoff_Hz):
        raise ValueError(f"dt = {dt!r} s is above the Nyquist limit 1 / (2 cutoff) = {1 / (2 * cutoff_Hz)!r} s "
                         f"of the cut-off frequency {cutoff_Hz!r} Hz; use a smaller dt or a lower cut-off")
    if duration > period * (1 + 1e-12):
        raise ValueError(f"duration = {duration!r} s is longer than the period T0 = {period!r} s of the simulated "
                         "process, so the record would repeat itself; use a period of at least the duration")
    n_samples = _whole_steps("duration", duration, dt)
    n_period = _whole_steps("period", period, dt)
    return TimeGrid(float(dt), n_samples, n_period, float(cutoff_Hz))


def lines_to_histories(amplitude, n_period, n_samples=None, *, workers=None) -> np.ndarray:
    """``x_j(t_n) = Re sum_k a[k, j] exp(2 pi i k n / N)`` for lines k = 1..K, by one inverse real FFT per column.

    Parameters
    ----------
    amplitude : (K, n) complex array
        Line amplitudes at ``f_k = k / T0``, k = 1..K (row 0 is line 1), e.g. ``LineAmplitudes.amplitude`` or
        modal force lines; their units are those of the histories.
    n_period : int
        Samples of one period, N = T0 / dt; needs ``K <= N / 2`` (a line on the Nyquist bin keeps its real part,
        all that the grid can see of it).
    n_samples : int or None
        Samples returned (the first ones of the period); N by default.

    Returns
    -------
    (n_samples, n) float array
    """
    amplitude = np.asarray(amplitude)
    if amplitude.ndim != 2:
        raise ValueError(f"amplitude: expected shape (K, n), got {amplitude.shape}")
    n_lines = amplitude.shape[0]
    if 2 * n_lines > n_period:
        raise ValueError(f"amplitude has {n_lines} lines, which needs at least {2 * n_lines} samples per period "
                         f"(Nyquist); got n_period = {n_period}")
    n_samples = n_period if n_samples is None else n_samples
    if not 0 < n_samples <= n_period:
        raise ValueError(f"n_samples: expected 1..{n_period}, got {n_samples}")
    spectrum = np.zeros((n_period // 2 + 1, amplitude.shape[1]), dtype=complex)
    spectrum[1:n_lines + 1] = amplitude
    if 2 * n_lines == n_period:
        # irfft reads the Nyquist bin X as X (-1)^n / N: Re(a) (-1)^n needs X = 2 Re(a) after the N / 2 below.
        spectrum[n_lines] = 2.0 * amplitude[-1].real
    histories = scipy.fft.irfft(spectrum, n=n_period, axis=0, workers=workers)
    histories *= n_period / 2.0
    return np.ascontiguousarray(histories[:n_samples])


@dataclass(frozen=True)
class WindHistories:
    """Turbulence histories of a wind field (the mean speed not included).

    Parameters
    ----------
    time : (n_t,) array [s]
    components : tuple of str
        Components simulated, in the field's order.
    points : (n_p, 3) array [m]
    mean_speed : (n_p,) array [m/s]
    values : (n_t, n) array or None [m/s]
        Column ``c * n_p + p`` is component c at point p (:meth:`wind.field.WindField.process_index`); None when
        the record was streamed to ``path``.
    path : str or None
        HDF5 file holding the record (group :data:`HDF5_GROUP`), when written.
    target_std : (n,) array [m/s]
        Standard deviation of the model, ``I_c U(p)``.
    band_target_std : (n,) array [m/s]
        Standard deviation of the model's spectrum integrated from 0 to the cut-off (what the lines can carry).
    sample_std : (n,) array [m/s]
        Standard deviation of each generated history.
    seed : int
    generation_time_s : float [s]
        Wall time of the line amplitudes and the inverse FFTs (and the HDF5 writes, when streamed).
    """

    time: np.ndarray
    components: tuple
    points: np.ndarray
    mean_speed: np.ndarray
    values: np.ndarray | None
    path: str | None
    target_std: np.ndarray
    band_target_std: np.ndarray
    sample_std: np.ndarray
    seed: int
    generation_time_s: float

    def __post_init__(self):
        n = len(self.components) * self.points.shape[0]
        if self.values is None and self.path is None:
            raise ValueError("WindHistories: expected values in memory or an HDF5 path, got neither")
        if self.values is not None and self.values.shape != (self.time.size, n):
            raise ValueError(f"values: expected shape ({self.time.size}, {n}), got {self.values.shape}")
        for name in ("target_std", "band_target_std", "sample_std"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name}: expected shape ({n},), got {getattr(self, name).shape}")

    @property
    def n_points(self) -> int:
        return self.points.shape[0]

    def component(self, name) -> np.ndarray:
        """Histories of one component at every point, (n_t, n_p) [m/s] (read from the file when streamed)."""
        if name not in self.components:
            raise ValueError(f"component {name!r} is not simulated; expected one of {self.components}")
        c = self.components.index(name)
        if self.values is not None:
            return self.values[:, c * self.n_points:(c + 1) * self.n_points]
        import h5py
        with h5py.File(self.path, "r") as file:
            return file[f"{HDF5_GROUP}/{name}"][...]


LINE_VARIANCE_TOLERANCE = 0.05
"""Relative deviation of a process's line variance from its band-limited target above which a warning is given."""


def check_line_variance(amplitude, band_target_std, tolerance=LINE_VARIANCE_TOLERANCE, stacklevel=3):
    """Warn when the variance the lines carry over one period, ``sum_k |a_k|^2 / 2`` (exactly the record's, by
    Parseval), misses the band-limited target by more than ``tolerance``.

    Double indexing puts one column of the factor on each line of an interval ``n_b / T0`` wide, so with many
    processes and a short period the first lines carry the spectrum's low-frequency peak over a whole interval
    (METHODS.md: exact only to the accuracy of the frequency step). A longer period refines it.
    Returns the relative deviation of the standard deviation per process.
    """
    line_std = np.sqrt(0.5 * (np.abs(np.asarray(amplitude)) ** 2).sum(axis=0))
    deviation = line_std / band_target_std - 1.0
    worst = int(np.argmax(np.abs(deviation)))
    if abs(deviation[worst]) > tolerance:
        warnings.warn(f"the line amplitudes carry a standard deviation {100 * deviation[worst]:+.1f} % off the "
                      f"band-limited target at process {worst} (the frequency step of double indexing, n_b / T0, "
                      "is too coarse for the spectra); use a longer period", RuntimeWarning, stacklevel=stacklevel)
    return deviation


def band_limited_std(field: WindField, cutoff_Hz, n_frequencies=4000) -> np.ndarray:
    """Standard deviation of each process's model spectrum integrated over [0, cutoff] [m/s], (n,).

    Trapezoidal rule on a grid dense at low frequency (the spectra are finite at 0 and decay as a power law).
    """
    f = np.concatenate([[0.0], np.geomspace(cutoff_Hz * 1e-7, cutoff_Hz, n_frequencies)])
    spectra = field.point_spectra(f)  # (n_f, n_c, n_p)
    variance = np.trapezoid(spectra, f, axis=0)
    return np.sqrt(variance).reshape(-1)


def generate_wind(field: WindField, duration, dt, cutoff_Hz, seed, *, period=None, hdf5_path=None,
                  memory_budget_bytes=DEFAULT_MEMORY_BUDGET_BYTES, workers=None) -> WindHistories:
    """Turbulence histories of every process of ``field`` (Shinozuka-Deodatis, double indexing; Deodatis 1996).

    Parameters
    ----------
    field : wind.field.WindField
        Points, per-point mean speed, spectra and coherence (span-wise and between components).
    duration : float [s]
        Record length.
    dt : float [s]
        Time step, at most ``1 / (2 cutoff_Hz)``.
    cutoff_Hz : float [Hz]
        Highest frequency of the lines.
    seed : int
        Seed of :func:`wind.amplitudes.line_amplitudes`; the same seed gives the same record whatever the chunking.
    period : float or None [s]
        Period T0 of the process (line spacing 1 / T0); the duration by default.
    hdf5_path : str or None
        Write the record to this HDF5 file (group :data:`HDF5_GROUP`). Required when the record does not fit the
        memory budget; it is then generated in chunks of processes and not kept in memory.
    memory_budget_bytes : int
        Memory allowed for the amplitudes and the histories [bytes].

    Returns
    -------
    WindHistories
    """
    grid = time_grid(duration, dt, cutoff_Hz, period)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, got {seed!r}")
    n = field.n_processes
    n_lines = int(np.floor(cutoff_Hz * grid.period + 1e-9))
    amplitude_bytes = 16 * n_lines * n
    history_bytes = 8 * grid.n_samples * n
    # The inverse FFT of a chunk needs its complex spectrum and its real period besides the output.
    fft_bytes_per_process = 16 * (grid.n_period // 2 + 1) + 8 * grid.n_period
    if amplitude_bytes + fft_bytes_per_process > memory_budget_bytes:
        raise ValueError(f"the line amplitudes alone need {amplitude_bytes / 2**20:.3g} MiB, above the memory budget "
                         f"of {memory_budget_bytes / 2**20:.3g} MiB; raise memory_budget_bytes or lower the cut-off")
    fits = amplitude_bytes + history_bytes + n * fft_bytes_per_process <= memory_budget_bytes
    if not fits and hdf5_path is None:
        raise ValueError(f"the record needs {(amplitude_bytes + history_bytes) / 2**20:.3g} MiB, above the memory "
                         f"budget of {memory_budget_bytes / 2**20:.3g} MiB; give hdf5_path to stream it in chunks")
    start = time.perf_counter()
    lines = line_amplitudes(field, grid.period, cutoff_Hz, seed)
    amplitude = np.asarray(lines.amplitude)
    if amplitude.shape != (n_lines, n):
        raise RuntimeError(f"wind.amplitudes.line_amplitudes returned amplitudes of shape {amplitude.shape}, "
                           f"expected ({n_lines}, {n}) for lines k/T0 up to {cutoff_Hz} Hz")
    band_target_std = band_limited_std(field, cutoff_Hz)
    check_line_variance(amplitude, band_target_std)
    if fits:
        values = lines_to_histories(amplitude, grid.n_period, grid.n_samples, workers=workers)
        sample_std = values.std(axis=0)
        if hdf5_path is not None:
            _write(hdf5_path, field, grid, seed, lambda chunk: values[:, chunk], n)
    else:
        values = None
        chunk = max(1, (memory_budget_bytes - amplitude_bytes) // (fft_bytes_per_process + 8 * grid.n_samples))
        sample_std = np.empty(n)

        def chunk_histories(columns):
            histories = lines_to_histories(amplitude[:, columns], grid.n_period, grid.n_samples, workers=workers)
            sample_std[columns] = histories.std(axis=0)
            return histories

        _write(hdf5_path, field, grid, seed, chunk_histories, n, chunk)
    elapsed = time.perf_counter() - start
    return WindHistories(grid.time, tuple(field.turbulence.components), np.array(field.points),
                         np.array(field.mean_speed), values, None if hdf5_path is None else str(hdf5_path),
                         field.sigma.reshape(-1), band_target_std, sample_std, int(seed), elapsed)


def _write(path, field, grid, seed, histories_of, n, chunk=None):
    """Write the record component by component, ``chunk`` processes at a time (all at once when None)."""
    import h5py
    n_p = field.n_points
    chunk = n if chunk is None else int(chunk)
    with h5py.File(path, "w") as file:
        group = file.create_group(HDF5_GROUP)
        group.attrs["seed"] = int(seed)
        group.attrs["dt_s"] = grid.dt
        group.attrs["period_s"] = grid.period
        group.attrs["cutoff_Hz"] = grid.cutoff_Hz
        time_set = group.create_dataset("time", data=grid.time)
        time_set.attrs["units"] = "s"
        points = group.create_dataset("points", data=np.asarray(field.points))
        points.attrs["units"] = "m"
        speed = group.create_dataset("mean_speed", data=np.asarray(field.mean_speed))
        speed.attrs["units"] = "m/s"
        datasets = {}
        for c, name in enumerate(field.turbulence.components):
            datasets[name] = group.create_dataset(name, shape=(grid.n_samples, n_p), dtype="f8")
            datasets[name].attrs["units"] = "m/s"
            datasets[name].attrs["dims"] = ("time", "point")
        for first in range(0, n, chunk):
            columns = np.arange(first, min(n, first + chunk))
            histories = histories_of(columns)
            for c, name in enumerate(field.turbulence.components):
                inside = (columns >= c * n_p) & (columns < (c + 1) * n_p)
                if inside.any():
                    points_here = columns[inside] - c * n_p
                    datasets[name][:, points_here[0]:points_here[-1] + 1] = histories[:, inside]
