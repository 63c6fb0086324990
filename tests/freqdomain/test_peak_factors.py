"""Peak factors (freqdomain.statistics) against closed forms and against long Gaussian records simulated here with
numpy alone (a sum of cosines of random phases), independently of the code's wind and response generators."""
import numpy as np
import pytest
import scipy.integrate

from buffet.freqdomain.statistics import (NARROW_BAND, davenport_peak_factor, peak_statistics, spectral_bandwidth,
                                          upcrossing_rate, vanmarcke_peak_factor)

EULER_GAMMA = 0.5772156649015329


def poisson_expected_peak(crossings):
    """Exact E[max]/sigma when the up-crossings of eta sigma are a Poisson process of mean ``crossings exp(-eta^2
    / 2)`` over the record (Davenport's model, before his asymptotic expansion): integral of 1 - F."""
    value, _ = scipy.integrate.quad(lambda eta: -np.expm1(-crossings * np.exp(-0.5 * eta**2)), 0.0, 15.0,
                                    points=[np.sqrt(2 * np.log(crossings))], limit=200)
    return value


@pytest.mark.parametrize("crossings", [1e3, 1e4, 1e6])
def test_davenport_is_the_asymptotic_expansion_of_the_poisson_crossing_model(crossings):
    """Davenport's g = sqrt(2 ln nu T) + gamma / sqrt(2 ln nu T) is the Gumbel limit of the Poisson model; the next
    term of the expansion is of order (2 ln nu T)^(-3/2) (pi^2 / 6 - ... ): within 1 % from nu T = 1000 on."""
    exact = poisson_expected_peak(crossings)
    g = davenport_peak_factor(crossings / 600.0, 600.0)
    root = np.sqrt(2 * np.log(crossings))
    assert abs(g - exact) < 0.5 * (np.pi**2 / 6) / root**3 + 1e-3, (g, exact)
    assert abs(g / exact - 1) < 0.01


@pytest.mark.parametrize("crossings", [500.0, 5000.0])
def test_vanmarcke_tends_to_the_poisson_model_for_a_broad_band_and_to_envelope_crossings_for_a_narrow_one(crossings):
    """q -> 1: the clump factor 1 - exp(-sqrt(2 pi) eta) is 1 at the levels that matter, so Vanmarcke's factor is
    the Poisson model's up to its start-inside factor (1 - exp(-eta^2/2), about 1 % here). q -> 0: the first
    crossings of each clump are the envelope's up-crossings, rate sqrt(2 pi) q_e eta nu exp(-eta^2/2) (Rice;
    Cramer and Leadbetter), with the envelope started inside (probability 1 - exp(-eta^2/2), Rayleigh): the
    expected maximum of that model, integrated here, is approached: within 3 %, Vanmarcke's rate differing from it
    by the relative order exp(-eta^2/2) + sqrt(2 pi) q_e eta, 5-8 % at the levels that matter (eta about 2.4 at
    nu T = 500, q = 0.01), which moves the expected level by a few per cent of that.)"""
    rate, duration = crossings / 600.0, 600.0
    assert abs(vanmarcke_peak_factor(rate, 1.0, duration) / poisson_expected_peak(crossings) - 1) < 0.012
    q = 0.01
    q_e = q**1.2

    def stays_below(eta):
        return -np.expm1(-0.5 * eta**2) * np.exp(-crossings * np.sqrt(2 * np.pi) * q_e * eta * np.exp(-0.5 * eta**2))

    envelope, _ = scipy.integrate.quad(lambda eta: 1.0 - stays_below(eta), 0.0, 15.0, limit=400)
    assert abs(vanmarcke_peak_factor(rate, q, duration) / envelope - 1) < 0.03, (envelope,)


def _records(psd_of, f_top, period, dt, n_records, seed):
    """Records of one period T of ``x(t) = sum_k a_k cos(2 pi f_k t + phi_k)``, ``f_k = k / T`` up to f_top,
    ``a_k = sqrt(2 G(f_k) / T)``, phases uniform: a Gaussian process (the sum of thousands of independent lines)
    with one-sided PSD G and variance sum a_k^2 / 2 exactly in every record."""
    rng = np.random.default_rng(seed)
    n = int(round(period / dt))
    k = np.arange(1, int(f_top * period) + 1)
    amplitude = np.sqrt(2.0 * psd_of(k / period) / period)
    spectrum = np.zeros((n_records, n // 2 + 1), dtype=complex)
    spectrum[:, k] = amplitude * np.exp(2j * np.pi * rng.random((n_records, k.size))) * (n / 2)
    return np.fft.irfft(spectrum, n=n, axis=1), np.sqrt(0.5 * np.sum(amplitude**2)), k / period, amplitude


def _simulated_peak(psd_of, f_top, period, dt, n_records, seed):
    records, sigma, f, amplitude = _records(psd_of, f_top, period, dt, n_records, seed)
    maxima = records.max(axis=1) / sigma
    minima = -records.min(axis=1) / sigma
    # Line PSD on the line grid for the moments: G(f_k) = a_k^2 T / 2.
    psd = amplitude**2 * period / 2
    return maxima, minima, f, psd


def test_narrow_band_peak_factor_against_simulated_records():
    """One mode, zeta = 1 %, f_n = 1 Hz under white force (q = 0.11): 400 records of 256 s (nu T = 256), 64 samples
    per cycle (the sampled maximum is at most 1 - cos(pi / 64) = 0.12 % low). The mean of the record maxima over
    sigma estimates E[max]/sigma with standard error s / sqrt(400); Vanmarcke's factor must lie within three
    standard errors plus 3 % (the accuracy Vanmarcke reports for his approximation against simulation); Davenport's,
    which ignores the clumping, lies above that. The minima below the mean behave the same (symmetry)."""
    zeta, f_n = 0.01, 1.0

    def psd_of(f):
        r = f / f_n
        return 1.0 / ((1 - r**2) ** 2 + (2 * zeta * r) ** 2)

    maxima, minima, f, psd = _simulated_peak(psd_of, 8.0, 256.0, 1.0 / 64, 400, seed=11)
    statistics = peak_statistics(f, psd, 256.0)
    assert statistics.bandwidth < NARROW_BAND and statistics.narrow_band
    assert statistics.peak_factor == statistics.vanmarcke
    for sample in (maxima, minima):
        mean, error = sample.mean(), sample.std(ddof=1) / np.sqrt(sample.size)
        assert abs(statistics.vanmarcke - mean) < 3 * error + 0.03 * mean, (statistics.vanmarcke, mean, error)
        assert statistics.davenport > mean + 3 * error + 0.03 * mean, (statistics.davenport, mean, error)


def test_broad_band_peak_factor_against_simulated_records():
    """Band-limited white noise on 0.05-2 Hz (q = 0.5, nu = 1.16 Hz): 400 records of 256 s. Davenport's factor
    applies (q above NARROW_BAND) and lies within three standard errors plus 3 % of the simulated mean maximum."""
    maxima, minima, f, psd = _simulated_peak(lambda f: np.where(f >= 0.05, 1.0, 0.0), 2.0, 256.0, 1.0 / 32, 400,
                                             seed=12)
    statistics = peak_statistics(f, psd, 256.0)
    assert not statistics.narrow_band and statistics.peak_factor == statistics.davenport
    for sample in (maxima, minima):
        mean, error = sample.mean(), sample.std(ddof=1) / np.sqrt(sample.size)
        assert abs(statistics.davenport - mean) < 3 * error + 0.03 * mean, (statistics.davenport, mean, error)


def test_bandwidth_and_rate_closed_forms():
    """White noise on [0, f_c]: m0 = f_c, m1 = f_c^2 / 2, m2 = f_c^3 / 3, so nu = f_c / sqrt(3) and q = 1/2; a
    single line has q = 0."""
    f = np.linspace(1e-4, 2.0, 20001)
    psd = np.ones_like(f)
    assert upcrossing_rate(f, psd) == pytest.approx(2.0 / np.sqrt(3), rel=1e-4)
    assert spectral_bandwidth(f, psd) == pytest.approx(0.5, rel=1e-3)
    line = np.exp(-0.5 * ((f - 1.0) / 1e-3) ** 2)
    assert spectral_bandwidth(f, line) < 2e-3


def test_peak_factors_refuse_bad_input():
    with pytest.raises(ValueError, match="bandwidth"):
        vanmarcke_peak_factor(0.1, 1.5, 600.0)
    with pytest.raises(ValueError, match="duration"):
        vanmarcke_peak_factor(0.1, 0.5, -1.0)
    with pytest.raises(ValueError, match="rate"):
        vanmarcke_peak_factor(0.0, 0.5, 600.0)
