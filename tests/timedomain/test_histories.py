"""Wind histories from the Shinozuka-Deodatis lines: the FFT convention, the checks, the statistics of generated
fields against the targets of :mod:`wind` (tolerances from the estimators' variance, fixed seeds), and chunking."""
import numpy as np
import pytest
import scipy.signal
import scipy.stats

from wind.amplitudes import line_amplitudes
from wind.field import Turbulence, WindField

from timedomain.histories import generate_wind, lines_to_histories, time_grid

U = 30.0


def turbulence(components=("u", "w")):
    """The IABSE step 2a turbulence (von Karman, Davenport coherence C_u = 10, C_w = 6.5 along the deck)."""
    def only(values):
        return {c: values[c] for c in components}
    return Turbulence(components=components, intensity=only({"u": 0.1, "w": 0.05}),
                      length_scale=only({"u": 200.0, "w": 20.0}), spectrum=only({"u": "von_karman", "w": "von_karman"}),
                      coherence="davenport", decay=only({"u": (10.0, 0.0, 0.0), "w": (6.5, 0.0, 0.0)}))


def line_of_points(n, spacing):
    return np.column_stack([spacing * np.arange(n), np.zeros(n), np.zeros(n)])


def test_histories_equal_the_direct_cosine_sum_including_a_nyquist_line():
    rng = np.random.default_rng(0)
    for n_lines, n_period in ((5, 32), (16, 32)):
        amplitude = rng.normal(size=(n_lines, 3)) + 1j * rng.normal(size=(n_lines, 3))
        t = np.arange(n_period) / n_period  # T0 = 1
        k = np.arange(1, n_lines + 1)
        direct = np.real(np.einsum("kj,tk->tj", amplitude, np.exp(2j * np.pi * np.outer(t, k))))
        np.testing.assert_allclose(lines_to_histories(amplitude, n_period), direct, atol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    (dict(duration=600.0, dt=0.6, cutoff_Hz=1.0), "Nyquist"),
    (dict(duration=600.0, dt=0.1, cutoff_Hz=1.0, period=300.0), "longer than the period"),
    (dict(duration=600.0, dt=0.7, cutoff_Hz=0.5), "whole number of time steps"),
    (dict(duration=-1.0, dt=0.1, cutoff_Hz=1.0), "duration"),
])
def test_time_grid_refuses_bad_sampling_with_the_field_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        time_grid(**kwargs)


def test_sample_variance_psd_and_coherence_match_the_targets():
    """Three points 20 m apart, u and w, 1200 s at dt = 0.25 s.

    Over one period of a double-indexed record each process's variance is the sum of its line energies, a
    Riemann sum of the target spectrum (METHODS.md): it matches the band-limited target to the frequency step, 1 %.
    The Welch PSD from n_d segments has a normalised random error 1 / sqrt(n_d) per bin; over a band of b bins the
    error of the band energy is about 1 / sqrt(n_d b): 4 of those. The co-coherence estimate's standard deviation
    is about (1 - gamma^2) / sqrt(n_d b) (Bendat & Piersol 9.3): 4 of those.
    """
    field = WindField(line_of_points(3, 20.0), U, turbulence())
    wind = generate_wind(field, duration=1200.0, dt=0.25, cutoff_Hz=2.0, seed=11)
    np.testing.assert_allclose(wind.sample_std, wind.band_target_std, rtol=0.01)
    assert np.all(wind.band_target_std < wind.target_std) and np.all(wind.band_target_std > 0.9 * wind.target_std)

    segment = 512  # 128 s: 18 segments with 50 % overlap, about 9.4 independent
    n_independent = wind.time.size / segment
    for name in ("u", "w"):
        x = wind.component(name)
        f, psd = scipy.signal.welch(x, fs=4.0, nperseg=segment, axis=0)
        target = field.point_spectra(f)[:, field.turbulence.components.index(name), :]
        for low, high in ((0.02, 0.1), (0.1, 0.5), (0.5, 1.5)):
            band = (f >= low) & (f < high)
            ratio = psd[band].sum(axis=0) / target[band].sum(axis=0)
            tolerance = 4.0 / np.sqrt(n_independent * band.sum())
            assert np.all(np.abs(ratio - 1) < tolerance), (name, low, high, ratio, tolerance)
        f, cross = scipy.signal.csd(x[:, 0], x[:, 1], fs=4.0, nperseg=segment)
        _, p0 = scipy.signal.welch(x[:, 0], fs=4.0, nperseg=segment)
        _, p1 = scipy.signal.welch(x[:, 1], fs=4.0, nperseg=segment)
        decay = field.turbulence.decay[name][0]
        for low, high in ((0.02, 0.06), (0.06, 0.15)):
            band = (f >= low) & (f < high)
            estimate = cross[band].real.sum() / np.sqrt(p0[band].sum() * p1[band].sum())
            expected = np.mean(np.exp(-decay * f[band] * 20.0 / U))
            tolerance = 4.0 * (1 - expected**2) / np.sqrt(n_independent * band.sum()) + 0.02
            assert abs(estimate - expected) < tolerance, (name, low, high, estimate, expected, tolerance)


def test_a_long_record_is_gaussian():
    """Skewness and excess kurtosis of 3600 s of w (L = 20 m, U = 30 m/s: integral time about L / U = 0.67 s, so
    about T / (2 L / U) = 2700 independent samples): standard errors sqrt(6 / n) and sqrt(24 / n); 4 of those."""
    field = WindField(line_of_points(1, 1.0), U, turbulence(("w",)))
    wind = generate_wind(field, duration=3600.0, dt=0.25, cutoff_Hz=2.0, seed=5)
    x = wind.values[:, 0]
    n_independent = 3600.0 / (2 * 20.0 / U)
    assert abs(scipy.stats.skew(x)) < 4 * np.sqrt(6 / n_independent)
    assert abs(scipy.stats.kurtosis(x)) < 4 * np.sqrt(24 / n_independent)


def test_the_same_seed_gives_the_same_field_whatever_the_chunking(tmp_path):
    field = WindField(line_of_points(4, 30.0), U, turbulence())
    in_memory = generate_wind(field, duration=200.0, dt=0.25, cutoff_Hz=1.0, seed=3)
    amplitude_bytes = 16 * 200 * field.n_processes  # 200 lines up to 1 Hz over 200 s
    budget = amplitude_bytes + in_memory.values.nbytes // 2
    streamed = generate_wind(field, duration=200.0, dt=0.25, cutoff_Hz=1.0, seed=3, hdf5_path=tmp_path / "w.h5",
                             memory_budget_bytes=budget)
    assert streamed.values is None
    for name in ("u", "w"):
        np.testing.assert_array_equal(streamed.component(name), in_memory.component(name))
    np.testing.assert_allclose(streamed.sample_std, in_memory.sample_std, rtol=1e-12)
    with pytest.raises(ValueError, match="hdf5_path"):
        generate_wind(field, duration=200.0, dt=0.25, cutoff_Hz=1.0, seed=3, memory_budget_bytes=budget)


def test_histories_are_the_lines_of_wind_line_amplitudes():
    """The generator adds only the inverse FFT: at t = 0 every process is Re sum_k a[k, j]."""
    field = WindField(line_of_points(2, 30.0), U, turbulence())
    wind = generate_wind(field, duration=100.0, dt=0.5, cutoff_Hz=0.5, seed=8)
    lines = line_amplitudes(field, 100.0, 0.5, 8)
    np.testing.assert_allclose(wind.values[0], lines.amplitude.sum(axis=0).real, atol=1e-12)
