"""Agreement between the frequency-domain (FD) and time-domain (TD) results of a run, and with published values.

Every check is a :class:`Check`: an estimate with an interval around it and a target that passes when it lies
inside the interval, so a verdict never comes without its numbers. The statistics (METHODS.md "Verification
theory"; Bendat & Piersol, Random Data, 4th ed. 2010, sections 8.2 and 8.5):

- The normalised random error of a mean-square estimate from a record of length T of a Gaussian process is
  ``1 / sqrt(B_s T)`` with the statistical bandwidth ``B_s = (int G df)^2 / int G^2 df`` (B&P eq. 8.52 with
  8.53), evaluated on the FD PSD, the spectrum under test: the estimate is a scaled chi-square variable with
  ``2 B_s T`` degrees of freedom (:func:`variance_interval`). With several seeds the Student t interval on their
  scatter is used too, and the union taken.
- The RMS is compared as a mean square (the mean of the seeds' variances), because the mean of RMS values is
  biased low when the record is short against the response's correlation time (a narrow resonance: with a few
  degrees of freedom E[s] is well below sigma).
- PSD: band energies (integrals of the PSD over a band) rather than single bins, with the same two interval rules
  applied to the TD/FD ratio of each seed.

What the FD result is compared with is what the TD estimators return on average for it, each step exact in
expectation: the FD response on the TD's own wind lines (``FDSpeedResult.line_psd``, the frequency discretisation
and double indexing of the lines), the variance a record of length T keeps after its mean is removed (a line at f
keeps ``1 - sinc^2(f T)`` of its variance), and for the PSD the Welch estimator's Hann window and per-segment mean
removal (:func:`welch_kernel`). The one deterministic allowance is the bound of the same-seed comparison in the
file (``Results.same_seed``, :mod:`compare.same_seed`): the time stepping's first-order hold and the rheological
fit's departure from the derivative tables, derived there from the TD state space and the fit.

This module reads result objects only; it computes no physics.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from scipy import stats

from buffet.store.results import Results, output_units

CONFIDENCE = 0.95

# IABSE TG3.1 participants' scatter of the RMS values: "about 5-10 % (vertical) and 10-25 % (torsional)".
# The upper ends are used as the band. The source quotes no scatter for the flutter speed; the lower end of the
# quoted RMS scatter is used for it, since flutter of the flat plate is a deterministic eigenvalue problem.
PUBLISHED_BAND_VERTICAL = 0.10
PUBLISHED_BAND_TORSIONAL = 0.25
PUBLISHED_BAND_FLUTTER = 0.05

# compare.studies still adds this fixed allowance to its RMS intervals; the comparison of a run uses the derived
# same-seed bound instead (module docstring).
TD_RMS_ALLOWANCE = 0.01

# Half-width of the PSD band around an in-wind frequency f_i: the largest of this fraction of f_i, three TD
# frequency bins and the half-power bandwidth 2 zeta_i f_i; never more than half the gap to the neighbouring mode.
MODE_BAND_FRACTION = 0.15
MODE_BAND_MIN_BINS = 3


@dataclass(frozen=True)
class Interval:
    """An estimate with its confidence interval [low, high] and how the interval was made."""

    estimate: float
    low: float
    high: float
    method: str

    def contains(self, value: float) -> bool:
        return bool(self.low <= value <= self.high)


@dataclass(frozen=True)
class Check:
    """One row of the agreement table: passes when ``target`` lies inside ``interval``.

    group: kind of check; item: output and speed; quantity: what is compared, with units; target: the value under
    test (e.g. the FD RMS); target_label: what it is; passed: None when the item cannot be judged (see note).
    """

    group: str
    item: str
    quantity: str
    interval: Interval
    target: float
    target_label: str
    passed: bool | None
    note: str = ""


def statistical_bandwidth(frequency_Hz, psd) -> float:
    """Statistical bandwidth ``B_s = (int G df)^2 / int G^2 df`` of a one-sided PSD [Hz] (B&P eq. 8.53).

    frequency_Hz : (n_f,) [Hz]; psd : (n_f,) one-sided PSD [unit^2/Hz]. For a lightly damped single-DOF response
    to white noise it tends to ``pi zeta f_n`` (METHODS.md "Verification theory").
    """
    frequency_Hz, psd = np.asarray(frequency_Hz, float), np.asarray(psd, float)
    variance = np.trapezoid(psd, frequency_Hz)
    square = np.trapezoid(psd**2, frequency_Hz)
    if not square > 0:
        raise ValueError("statistical_bandwidth: the PSD is zero everywhere; no bandwidth")
    return float(variance**2 / square)


def mean_square_error(frequency_Hz, psd, duration_s: float) -> float:
    """Normalised random error of a mean-square estimate from one record, ``1 / sqrt(B_s T)`` [1] (B&P eq. 8.52).

    duration_s : record length T [s].
    """
    if not duration_s > 0:
        raise ValueError(f"mean_square_error: duration_s = {duration_s}; expected a positive record length [s]")
    return float(1.0 / np.sqrt(statistical_bandwidth(frequency_Hz, psd) * duration_s))


def seed_interval(values, single_record_error: float, confidence: float = CONFIDENCE,
                  allowance: float = 0.0) -> Interval:
    """Interval for the mean of per-seed estimates of one quantity.

    values : (n_seeds,) per-seed estimates. With two or more seeds: Student t on their scatter. With one seed:
    ``value * (1 +- z single_record_error)``, z the normal quantile, the error taken from the record length.
    allowance : deterministic error [1, relative to the mean] added to the statistical half-width.
    """
    values = np.asarray(values, float)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"seed_interval: values must be a non-empty 1-D array, got shape {values.shape}")
    mean = float(values.mean())
    if values.size >= 2:
        half = stats.t.ppf(0.5 + confidence / 2, values.size - 1) * values.std(ddof=1) / np.sqrt(values.size)
        method = f"Student t on {values.size} seeds"
    else:
        half = stats.norm.ppf(0.5 + confidence / 2) * single_record_error * abs(mean)
        method = f"one record: error 1/sqrt(B_s T) = {single_record_error:.3g}"
    if allowance:
        half += allowance * abs(mean)
        method += f", + {allowance:.0%} TD discretisation allowance"
    return Interval(mean, mean - half, mean + half, f"{confidence:.0%} CI, {method}")


def band_energy(frequency_Hz, psd, f_low: float, f_high: float) -> np.ndarray:
    """Integral of a PSD over [f_low, f_high] [unit^2], linear interpolation between bins.

    psd : (n_f, ...) with frequency the leading axis.
    """
    frequency_Hz, psd = np.asarray(frequency_Hz, float), np.asarray(psd, float)
    inside = (frequency_Hz > f_low) & (frequency_Hz < f_high)
    grid = np.concatenate([[f_low], frequency_Hz[inside], [f_high]])
    flat = psd.reshape(psd.shape[0], -1)
    values = np.stack([np.interp(grid, frequency_Hz, column) for column in flat.T], axis=-1)
    return np.trapezoid(values, grid, axis=0).reshape(psd.shape[1:])


def variance_interval(values, record_error: float | None, confidence: float = CONFIDENCE) -> Interval:
    """Interval for the expected value of mean-square estimates (variances, band energies) from n seeds.

    values : (n_seeds,) per-seed estimates. record_error : the normalised random error of one record's estimate,
    ``1 / sqrt(B_s T)`` (B&P eq. 8.52), or None where the records' estimates are not random (one period of lines,
    one process: the phases do not change the variance).

    A mean-square estimate of a Gaussian record is a scaled chi-square variable with ``nu = 2 / error^2`` degrees
    of freedom (B&P section 8.2), skewed when nu is small (a resonance narrower than 1/T): the mean of n seeds has
    n nu, and the interval for the expected value is ``[m n nu / chi2_hi, m n nu / chi2_lo]``. With two or more
    seeds, the Student t interval on their scatter is used too, and the union of both is returned (a few seeds of a
    skewed estimate understate the scatter; a near-deterministic one has less than the record error says).
    """
    values = np.asarray(values, float)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"variance_interval: values must be a non-empty 1-D array, got shape {values.shape}")
    n, mean = values.size, float(values.mean())
    low, high, methods = np.inf, -np.inf, []
    if n >= 2:
        half = stats.t.ppf(0.5 + confidence / 2, n - 1) * values.std(ddof=1) / np.sqrt(n)
        low, high = mean - half, mean + half
        methods.append(f"Student t on {n} seeds")
    if record_error is not None and record_error > 0:
        dof = n * 2.0 / record_error**2
        chi_low, chi_high = stats.chi2.ppf([0.5 - confidence / 2, 0.5 + confidence / 2], dof)
        low, high = min(low, mean * dof / chi_high), max(high, mean * dof / chi_low)
        methods.append(f"chi-square, {dof:.3g} degrees of freedom (record error 1/sqrt(B_s T) = {record_error:.3g})")
    if not methods:  # one seed of a deterministic estimate: nothing statistical to allow for
        low = high = mean
        methods.append("one record of deterministic variance")
    return Interval(mean, float(low), float(high), f"{confidence:.0%} CI, {' or '.join(methods)}")


def mean_square_interval(rms_values, record_error: float | None, confidence: float = CONFIDENCE,
                         allowance: float = 0.0, allowance_note: str = "") -> Interval:
    """Interval for the RMS of the seeds' mean square, ``sqrt(mean(rms^2))``: :func:`variance_interval` of the
    mean squares mapped by the square root, then widened by ``allowance`` [1, relative to the RMS] on each side.

    rms_values : (n_seeds,) per-seed RMS [unit]; record_error as for :func:`variance_interval`.
    """
    rms_values = np.asarray(rms_values, float)
    if rms_values.ndim != 1 or rms_values.size == 0:
        raise ValueError(f"mean_square_interval: rms_values must be a non-empty 1-D array, got {rms_values.shape}")
    squares = variance_interval(rms_values**2, record_error, confidence)
    rms = np.sqrt(squares.estimate)
    low, high = np.sqrt(max(squares.low, 0.0)), np.sqrt(squares.high)
    method = squares.method.replace("seeds", "seeds' mean squares", 1)
    if allowance:
        low, high = low - allowance * rms, high + allowance * rms
        method += f", + {100 * allowance:.2g} % {allowance_note}".rstrip()
    return Interval(float(rms), float(low), float(high), method)


def record_is_random(seeds) -> bool:
    """Whether the seeds' records have random variances: their lines' period is longer than the record (the
    record is a part of it), or unknown (files without the period). One period of lines of one process has the
    same variance whatever the phases."""
    return any(seed.period_s is None or seed.period_s > seed.duration_s * (1 + 1e-9) for seed in seeds)


def record_variance_share(frequency_Hz, duration_s: float) -> np.ndarray:
    """Share of a line's variance that a record of length T keeps once its mean is removed, ``1 - sinc^2(f T)``.

    A line ``a cos(2 pi f t + phi)`` with a uniform phase has over [0, T] the mean ``a sinc(f T) cos(pi f T + phi)``
    (sinc(x) = sin(pi x) / (pi x)), whose mean square over the phase is ``a^2 sinc^2(f T) / 2``: the part of its
    variance a^2 / 2 that the record's standard deviation does not see.
    """
    return 1.0 - np.sinc(np.asarray(frequency_Hz, float) * duration_s) ** 2


def hann_spectral_window(frequency_Hz, segment_duration_s: float) -> np.ndarray:
    """Spectral window |W(f)|^2 / int w^2 dt of a Hann segment of length T [1/Hz]; it integrates to 1 over f.

    w(t) = (1 - cos(2 pi t / T)) / 2 on [0, T] has W(f) = T exp(-i pi f T) [sinc(fT) / 2 + sinc(fT - 1) / 4 +
    sinc(fT + 1) / 4] (sinc(x) = sin(pi x) / (pi x)) and int w^2 dt = 3 T / 8.
    """
    x = np.asarray(frequency_Hz, float) * segment_duration_s
    amplitude = np.sinc(x) / 2 + np.sinc(x - 1) / 4 + np.sinc(x + 1) / 4
    return segment_duration_s * amplitude**2 / (3.0 / 8.0)


def _hann_amplitude(x):
    """``W(f) / (T exp(-i pi f T))`` of the Hann window on [0, T] at ``x = f T`` (real)."""
    return np.sinc(x) / 2 + np.sinc(x - 1) / 4 + np.sinc(x + 1) / 4


def welch_kernel(at_frequency_Hz, line_frequency_Hz, segment_duration_s: float, detrend: bool = True) -> np.ndarray:
    """Mean one-sided Welch PSD at ``at`` [1/Hz] of a unit-variance line at ``nu`` (Hann window, segment length T).

    A segment of ``exp(2 pi i nu t)`` less its mean ``D(nu) = exp(i pi nu T) sinc(nu T)`` (scipy's default
    ``detrend="constant"``), windowed, has the transform ``W(f - nu) - D(nu) W(f)``, which with W of
    :func:`hann_spectral_window` is ``T exp(-i pi (f - nu) T) [a((f - nu) T) - sinc(nu T) a(f T)]``. Divided by
    ``int w^2 dt = 3 T / 8`` and adding the image line at -nu, a cosine of variance 1 at nu gives on average
    ``K(f, nu) + K(f, -nu)`` with ``K = T [a((f - nu) T) - sinc(nu T) a(f T)]^2 / (3/8)``. Without detrending it is
    the plain window (B&P section 11.5). at (n_b,) and nu (n_l,) [Hz] -> (n_b, n_l).
    """
    T = float(segment_duration_s)
    x = np.asarray(at_frequency_Hz, float)[:, np.newaxis] * T
    y = np.asarray(line_frequency_Hz, float)[np.newaxis, :] * T
    mean_part = np.sinc(y) * _hann_amplitude(x) if detrend else 0.0
    return T * ((_hann_amplitude(x - y) - mean_part) ** 2 + (_hann_amplitude(x + y) - mean_part) ** 2) / (3.0 / 8.0)


def expected_welch_of_lines(line_frequency_Hz, line_variance, segment_duration_s: float, at_frequency_Hz,
                            detrend: bool = True) -> np.ndarray:
    """What a Hann-window Welch estimate returns on average for a sum of lines of random phase.

    line_frequency_Hz (n_l,) [Hz], line_variance (n_l, ...) [unit^2] (variance of each line) ->
    (n_b, ...) [unit^2/Hz] at at_frequency_Hz (n_b,) [Hz]: ``sum_l var_l [K(f, nu_l) + K(f, -nu_l)]``
    (:func:`welch_kernel`).
    """
    kernel = welch_kernel(at_frequency_Hz, line_frequency_Hz, segment_duration_s, detrend)
    return np.tensordot(kernel, np.asarray(line_variance, float), axes=(1, 0))


def trapezoid_weights(frequency_Hz) -> np.ndarray:
    """Weights [Hz] of the trapezoidal rule on a grid: ``sum w_i G_i`` integrates G."""
    frequency_Hz = np.asarray(frequency_Hz, float)
    weights = np.zeros_like(frequency_Hz)
    weights[:-1] += np.diff(frequency_Hz) / 2
    weights[1:] += np.diff(frequency_Hz) / 2
    return weights


def expected_welch_psd(frequency_Hz, psd, segment_duration_s: float, at_frequency_Hz, detrend: bool = True
                       ) -> np.ndarray:
    """What a Hann-window Welch estimate with segments of length T returns on average for a one-sided PSD.

    E[G_welch(f)] = int_0^inf G(nu) [K(f, nu) + K(f, -nu)] d nu with K of :func:`welch_kernel` (with
    ``detrend=False`` the plain Hann spectral window, :func:`hann_spectral_window`; the second term is the image of
    the negative frequencies); Bendat & Piersol, Random Data, 4th ed., section 11.5. The PSD is integrated by the
    trapezoidal rule on its own grid.

    frequency_Hz (n_f,) [Hz], psd (n_f, ...) [unit^2/Hz], at_frequency_Hz (n_b,) [Hz] -> (n_b, ...) [unit^2/Hz].
    """
    psd = np.asarray(psd, float)
    variance = psd * trapezoid_weights(frequency_Hz).reshape((-1,) + (1,) * (psd.ndim - 1))
    return expected_welch_of_lines(frequency_Hz, variance, segment_duration_s, at_frequency_Hz, detrend)


def sampled_lines(fd) -> tuple[np.ndarray, np.ndarray, str]:
    """The FD spectrum as the TD samples it, as lines: (frequency (n_l,) [Hz], variance (n_l, n_out) [unit^2],
    what they are). The FD response on the TD's own lines where the file has it (one line per outer interval),
    else the FD PSD on its grid (trapezoidal weights)."""
    if fd.has_lines:
        return fd.line_frequency_Hz, fd.line_psd * fd.line_width_Hz, "FD on the TD's lines"
    return fd.frequency_Hz, fd.psd * trapezoid_weights(fd.frequency_Hz)[:, np.newaxis], "FD"


def same_seed_bound(results: Results, speed: float) -> np.ndarray | None:
    """Largest hold + fit bound of the same-seed runs at a speed, per output [1, relative to the RMS], or None."""
    runs = [run for (at, _), run in results.same_seed.items() if at == speed]
    if not runs:
        return None
    return np.max([run.hold_bound + run.fit_bound for run in runs], axis=0)


def display_scale(results: Results, output: str) -> tuple[float, str, str]:
    """(factor, label, units) to show an output: torsion as B/2 theta [m] where the case says so."""
    units = output_units(output)
    if units == "rad" and results.case.torsion_as_equivalent:
        return results.case.deck_width_m / 2, f"B/2 {output}", "m"
    return 1.0, output, units


def _item(output: str, speed: float) -> str:
    return f"{output} at {speed:g} m/s"


def rms_checks(results: Results, confidence: float = CONFIDENCE) -> list[Check]:
    """TD RMS (of the seeds' mean square) with its interval against the FD RMS as the TD records see it, per output
    and speed (module docstring): the FD variance on the TD's lines less the part a record's mean takes away. The
    interval is the statistical one widened by the same-seed bound (hold and fit) when the file has one."""
    checks = []
    for speed in results.speeds:
        seeds = results.td_at(speed)
        if speed not in results.fd or not seeds:
            continue
        fd = results.fd[speed]
        duration = min(seed.duration_s for seed in seeds)
        line_frequency, line_variance, source = sampled_lines(fd)
        expected = np.sqrt(np.sum(line_variance * record_variance_share(line_frequency, duration)[:, None], axis=0))
        bound = same_seed_bound(results, speed)
        random = record_is_random(seeds) or len(seeds) == 1
        for column, output in enumerate(results.case.outputs):
            scale, label, units = display_scale(results, output)
            error = mean_square_error(fd.frequency_Hz, fd.psd[:, column], duration) if random else None
            allowance = 0.0 if bound is None else float(bound[column])
            interval = mean_square_interval([seed.rms[column] * scale for seed in seeds], error, confidence,
                                            allowance, "same-seed bound (hold + fit)")
            notes = [f"FD RMS {fd.rms[column] * scale:.4g}; {source} {100 * (expected[column] / fd.rms[column] - 1):+.2g}"
                     f" % as a {duration:g} s record sees it"]
            if bound is None:
                notes.append("no same-seed run in the file: no allowance for the time step and the rheological fit")
            elif allowance > 0.01:
                notes.append(f"the same-seed bound {100 * allowance:.2g} % (mostly the rheological fit's departure "
                             "from the derivative tables) widens the interval")
            resolution = _resolution_note(fd, duration)
            if resolution:
                notes.append(resolution)
            checks.append(Check(
                group="RMS: FD inside TD interval",
                item=_item(label, speed),
                quantity=f"RMS [{units}]",
                interval=interval,
                target=float(expected[column] * scale),
                target_label="FD RMS as the TD samples it",
                passed=interval.contains(expected[column] * scale),
                note="; ".join(notes),
            ))
    return checks


def _resolution_note(fd, duration_s: float) -> str:
    """Modes whose half-power bandwidth 2 zeta f is narrower than the TD line spacing 1/T: the record is too short
    to resolve their resonance, so its TD RMS is not a fair estimate."""
    bandwidth = 2 * np.abs(fd.mode_damping_ratio) * fd.mode_frequency_Hz
    coarse = [f"mode {k + 1} ({fd.mode_frequency_Hz[k]:.3g} Hz, 2 zeta f = {bandwidth[k]:.2g} Hz)"
              for k in np.flatnonzero(bandwidth < 1.0 / duration_s)]
    if not coarse:
        return ""
    return (f"TD line spacing 1/T = {1 / duration_s:.2g} Hz is wider than the half-power band of "
            f"{', '.join(coarse)}: a longer record is needed to resolve it")


@dataclass(frozen=True)
class Band:
    """A frequency band [Hz] of the PSD comparison; ``mode`` is the in-wind mode index or None for background."""

    label: str
    f_low: float
    f_high: float
    mode: int | None
    segments: tuple[tuple[float, float], ...]


def comparison_bands(results: Results, speed: float) -> list[Band]:
    """Bands around each in-wind frequency and the background between them, inside the range both solvers cover."""
    fd = results.fd[speed]
    seeds = results.td_at(speed)
    td_frequency = seeds[0].frequency_Hz
    bin_width = float(td_frequency[1] - td_frequency[0])
    f_min = max(float(fd.frequency_Hz[0]), float(td_frequency[1]))
    f_max = min(float(fd.frequency_Hz[-1]), float(td_frequency[-1]), results.settings.td_cutoff_Hz)
    order = np.argsort(fd.mode_frequency_Hz)
    frequencies = fd.mode_frequency_Hz[order]
    bands = []
    for rank, mode in enumerate(order):
        f_i, zeta = float(fd.mode_frequency_Hz[mode]), abs(float(fd.mode_damping_ratio[mode]))
        half = max(MODE_BAND_FRACTION * f_i, MODE_BAND_MIN_BINS * bin_width, 2 * zeta * f_i)
        gaps = [abs(f_i - float(other)) / 2 for k, other in enumerate(frequencies) if k != rank]
        if gaps:
            half = min(half, min(gaps))
        low, high = f_i - half, f_i + half
        if low < f_min or high > f_max or high - low < 2 * bin_width:
            continue
        bands.append(Band(f"mode {mode + 1} ({f_i:.3g} Hz)", low, high, int(mode), ((low, high),)))
    edges = [f_min] + [edge for band in bands for edge in (band.f_low, band.f_high)] + [f_max]
    background = tuple((a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a > bin_width)
    if background:
        bands.append(Band("background", f_min, f_max, None, background))
    return bands


def _segments_energy(frequency, psd, segments) -> np.ndarray:
    return sum(band_energy(frequency, psd, low, high) for low, high in segments)


def psd_checks(results: Results, confidence: float = CONFIDENCE) -> list[Check]:
    """Band-energy ratios TD/FD with their intervals, and peak frequencies, per output, speed and band.

    The FD spectrum as the TD samples it (:func:`sampled_lines`) is passed through the Welch estimator
    (:func:`expected_welch_of_lines`: Hann window, segment mean removed, segment length 1 / TD bin width), and both
    energies are integrated on the TD bins: a Welch estimate fills an anti-resonance notch and flattens a sharp
    peak, so the raw FD PSD is not what it should be compared with. The record error of a band energy is that of
    the FD PSD weighted by the share of each frequency's energy the band collects through the window, so the
    bins next to a narrow resonance carry its few degrees of freedom. The same-seed bound b (relative RMS of the
    hold and fit parts over the whole band) bounds their part in a band holding the share p of the FD variance by
    b / sqrt(p) in RMS (the band is an orthogonal projection, Minkowski's inequality), so ``(1 + b / sqrt(p))^2 - 1``
    in energy widens the interval.
    """
    checks = []
    for speed in results.speeds:
        seeds = results.td_at(speed)
        if speed not in results.fd or not seeds:
            continue
        fd = results.fd[speed]
        duration = min(seed.duration_s for seed in seeds)
        bin_width = float(seeds[0].frequency_Hz[1] - seeds[0].frequency_Hz[0])
        td_mean_psd = np.mean([seed.psd for seed in seeds], axis=0)
        td_frequency = seeds[0].frequency_Hz
        fd_as_welch = expected_welch_of_lines(*sampled_lines(fd)[:2], 1.0 / bin_width, td_frequency)
        random = record_is_random(seeds) or len(seeds) == 1
        # Share of each FD frequency's energy that a Welch band energy collects (leakage included): a band's
        # estimate is the mean square of the response filtered to G(f) share(f), whose record error it has.
        kernel = welch_kernel(td_frequency, fd.frequency_Hz, 1.0 / bin_width)
        total = np.trapezoid(fd.psd, fd.frequency_Hz, axis=0)
        bound = same_seed_bound(results, speed)
        for band in comparison_bands(results, speed):
            fd_energy = _segments_energy(td_frequency, fd_as_welch, band.segments)
            td_energy = np.array([_segments_energy(seed.frequency_Hz, seed.psd, band.segments) for seed in seeds])
            for column, output in enumerate(results.case.outputs):
                _, label, _ = display_scale(results, output)
                item = f"{_item(label, speed)}, {band.label}"
                if not fd_energy[column] > 0:
                    continue
                band_psd = np.where(_in_segments(fd.frequency_Hz, band.segments), fd.psd[:, column], 0.0)
                collected = fd.psd[:, column] * _segments_energy(td_frequency, kernel, band.segments)
                error = mean_square_error(fd.frequency_Hz, collected, duration) if random else None
                share = float(np.trapezoid(band_psd, fd.frequency_Hz) / total[column])
                allowance = 0.0
                if bound is not None and share > 0:
                    allowance = (1 + float(bound[column]) / np.sqrt(share)) ** 2 - 1
                interval = variance_interval(td_energy[:, column] / fd_energy[column], error, confidence)
                if allowance:
                    interval = Interval(interval.estimate, interval.low - allowance, interval.high + allowance,
                                        f"{interval.method}, + {100 * allowance:.2g} % same-seed bound (hold + fit "
                                        f"in a band of {100 * share:.2g} % of the variance)")
                checks.append(Check(
                    group="PSD band energy TD/FD",
                    item=item,
                    quantity=f"TD/FD band energy, {band.f_low:.3g}-{band.f_high:.3g} Hz",
                    interval=interval,
                    target=1.0,
                    target_label="equal energies",
                    passed=interval.contains(1.0),
                    note="" if bound is not None else "no same-seed run in the file: no allowance for the time step "
                    "and the rheological fit",
                ))
                if band.mode is not None:
                    checks.append(_peak_check(results, fd, td_mean_psd, fd_as_welch, band, column, item, bin_width))
    return checks


def _in_segments(frequency, segments) -> np.ndarray:
    return np.any([(frequency >= low) & (frequency <= high) for low, high in segments], axis=0)


def _peak_check(results, fd, td_mean_psd, fd_as_welch, band: Band, column: int, item: str, bin_width: float
                ) -> Check:
    """The FD peak frequency inside the TD peak's tolerance; not judged where the FD spectrum, the FD spectrum seen
    through the Welch estimator or the TD mean PSD has its largest value at an edge of the band, i.e. no peak
    inside it (a small resonance on a steep background is not visible through the window, and the TD maximum is
    then the edge of its seed scatter)."""
    fd_in = (fd.frequency_Hz >= band.f_low) & (fd.frequency_Hz <= band.f_high)
    td_frequency = results.td_at(fd.speed_m_s)[0].frequency_Hz
    td_in = (td_frequency >= band.f_low) & (td_frequency <= band.f_high)
    welch_in = np.flatnonzero(td_in)
    welch_peak = welch_in[np.argmax(fd_as_welch[td_in, column])]
    fd_index = np.flatnonzero(fd_in)[np.argmax(fd.psd[fd_in, column])]
    td_index = np.flatnonzero(td_in)[np.argmax(td_mean_psd[td_in, column])]
    fd_peak, td_peak = float(fd.frequency_Hz[fd_index]), float(td_frequency[td_index])
    zeta = abs(float(fd.mode_damping_ratio[band.mode]))
    f_i = float(fd.mode_frequency_Hz[band.mode])
    tolerance = bin_width + zeta * f_i
    interval = Interval(td_peak, td_peak - tolerance, td_peak + tolerance,
                        "TD peak +- (one TD bin + half the half-power bandwidth zeta f)")
    at_edge = (fd_index in (np.flatnonzero(fd_in)[0], np.flatnonzero(fd_in)[-1])
               or welch_peak in (welch_in[0], welch_in[-1]) or td_index in (welch_in[0], welch_in[-1]))
    return Check(
        group="PSD peak frequency",
        item=item,
        quantity="peak frequency [Hz]",
        interval=interval,
        target=fd_peak,
        target_label="FD peak",
        passed=None if at_edge else interval.contains(fd_peak),
        note="no peak inside the band in the FD spectrum, in it as the Welch estimator sees it or in the TD mean "
        "(this output barely responds in this mode; the band energy is checked)" if at_edge else "",
    )


def published_checks(results: Results) -> list[Check]:
    """FD RMS, TD mean RMS and flutter speed against published values (IABSE TG3.1 step 1.1a format).

    The band is the source's own scatter (module constants), relative to the published value.
    """
    published = results.case.published
    if not published:
        return []
    checks = []
    rms_table = published.get("rms_m")
    if rms_table:
        columns = rms_table["columns"]
        kinds = {"vertical": ("z", PUBLISHED_BAND_VERTICAL, "vertical 5-10 %"),
                 "torsional_equivalent": ("theta", PUBLISHED_BAND_TORSIONAL, "torsional 10-25 %")}
        for row in rms_table["rows"]:
            values = dict(zip(columns, row))
            speed = _matching_speed(results, float(values["U_m_s"]))
            if speed is None:
                continue
            for kind, (dof, band, scatter) in kinds.items():
                output = _first_output_with_dof(results, dof)
                if output is None or kind not in values:
                    continue
                column = results.case.outputs.index(output)
                scale, label, units = display_scale(results, output)
                reference = float(values[kind])
                interval = Interval(reference, reference * (1 - band), reference * (1 + band),
                                    f"published +- {band:.0%} (upper end of the quoted scatter, {scatter})")
                candidates = []
                if speed in results.fd:
                    candidates.append(("FD RMS", float(results.fd[speed].rms[column] * scale)))
                seeds = results.td_at(speed)
                if seeds:
                    candidates.append((f"TD mean RMS ({len(seeds)} seeds)",
                                       float(np.mean([seed.rms[column] for seed in seeds]) * scale)))
                for target_label, target in candidates:
                    checks.append(Check(
                        group="published RMS (IABSE)",
                        item=_item(label, speed),
                        quantity=f"RMS [{units}]",
                        interval=interval,
                        target=target,
                        target_label=target_label,
                        passed=interval.contains(target),
                    ))
    flutter = published.get("flutter_speed_m_s")
    if flutter is not None and results.stability is not None:
        target = results.stability.flutter_speed_m_s
        interval = Interval(float(flutter), flutter * (1 - PUBLISHED_BAND_FLUTTER),
                            flutter * (1 + PUBLISHED_BAND_FLUTTER),
                            f"published +- {PUBLISHED_BAND_FLUTTER:.0%} (no scatter quoted for the flutter speed)")
        found = np.isfinite(target)
        checks.append(Check(
            group="published flutter speed (IABSE)",
            item="flutter onset",
            quantity="flutter speed [m/s]",
            interval=interval,
            target=float(target),
            target_label="FD flutter speed",
            passed=interval.contains(target) if found else False,
            note="" if found else "no flutter found in the speed range searched",
        ))
    return checks


def published_rms_series(results: Results, output: str) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Published RMS of an output in display units: (speeds [m/s], values, relative band), or None."""
    published = results.case.published or {}
    table = published.get("rms_m")
    dof = output.rpartition(".")[2]
    kind = {"z": "vertical", "theta": "torsional_equivalent"}.get(dof)
    if not table or kind not in table["columns"] or output != _first_output_with_dof(results, dof):
        return None
    columns = table["columns"]
    rows = np.array(table["rows"], float)
    band = PUBLISHED_BAND_VERTICAL if dof == "z" else PUBLISHED_BAND_TORSIONAL
    return rows[:, columns.index("U_m_s")], rows[:, columns.index(kind)], band


def published_psd(results: Results, output: str, speed: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Published response PSD points of an output at a speed in display units: (f [Hz], PSD), or None."""
    table = (results.case.published or {}).get("response_psd")
    dof = output.rpartition(".")[2]
    kind = {"z": "vertical_m2_per_Hz", "theta": "torsional_equivalent_m2_per_Hz"}.get(dof)
    if not table or kind not in table or output != _first_output_with_dof(results, dof):
        return None
    values = table[kind].get(format(speed, "g"))
    if values is None:
        return None
    return np.array(table["frequency_Hz"], float), np.array(values, float)


def published_modes(results: Results) -> dict[str, np.ndarray] | None:
    """Published in-wind modes table as columns (e.g. U_m_s, f_z_Hz, zeta_z, ...), or None."""
    table = (results.case.published or {}).get("in_wind_modes")
    if not table:
        return None
    rows = np.array(table["rows"], float)
    return {name: rows[:, k] for k, name in enumerate(table["columns"])}


def _matching_speed(results: Results, speed: float) -> float | None:
    for candidate in results.speeds:
        if abs(candidate - speed) <= 1e-9 * max(1.0, abs(speed)):
            return candidate
    return None


def _first_output_with_dof(results: Results, dof: str) -> str | None:
    return next((output for output in results.case.outputs if output.rpartition(".")[2] == dof), None)


def all_checks(results: Results, confidence: float = CONFIDENCE) -> list[Check]:
    """Every check of a run: RMS, PSD bands and peaks, published values."""
    return rms_checks(results, confidence) + psd_checks(results, confidence) + published_checks(results)


def checks_as_json(checks: list[Check]) -> str:
    """The agreement table as JSON (for ``--json``)."""
    rows = [
        {
            "group": check.group, "item": check.item, "quantity": check.quantity,
            "estimate": check.interval.estimate, "low": check.interval.low, "high": check.interval.high,
            "interval": check.interval.method, "target": check.target, "target_label": check.target_label,
            "passed": check.passed, "note": check.note,
        }
        for check in checks
    ]
    return json.dumps(rows, indent=1, allow_nan=True)
