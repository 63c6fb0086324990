"""The spectral conventions of wind.spectral against scipy.signal on generated signals.

Welch estimates from n_d Hann segments with 50 % overlap have, per bin, E|G_est - G|^2 ~ G_aa G_bb * 1.33 / n_d
(Welch 1967: the overlap correlation of the Hann window adds 2 * 0.167 to the 1 / n_d of independent segments).
A complex Gaussian error exceeds 4.5 times its RMS with probability exp(-4.5^2) ~ 2e-9 per bin.
"""

import numpy as np
import pytest
from scipy import signal

from buffet.wind import spectra
from buffet.wind.spectral import (one_sided_to_two_sided_angular, propagate_cross_spectrum,
                           two_sided_angular_to_one_sided)

FS = 10.0  # [Hz]
N_SAMPLES = 2**16
NPERSEG = 256
SEGMENTS = 2 * N_SAMPLES // NPERSEG - 1
OVERLAP_VARIANCE_FACTOR = 1.33
ERROR_MULTIPLE = 4.5


def welch_tolerance(G_aa, G_bb):
    return ERROR_MULTIPLE * np.sqrt(G_aa * G_bb * OVERLAP_VARIANCE_FACTOR / SEGMENTS)


def csd(x, y):
    f, S = signal.csd(x, y, fs=FS, nperseg=NPERSEG)
    return f[1:-1], S[1:-1]  # DC and Nyquist are not doubled and have other statistics


def test_cross_spectrum_of_a_delayed_signal_follows_the_csd_convention():
    rng = np.random.default_rng(20240601)
    white = rng.standard_normal(N_SAMPLES)  # one-sided G = 2 sigma^2 / fs
    delay = 3  # samples: x2(t) = x1(t - d) + independent noise
    x1 = white
    x2 = np.roll(white, delay) + rng.standard_normal(N_SAMPLES)
    f, S12 = csd(x1, x2)
    G = 2.0 / FS
    expected = G * np.exp(-2j * np.pi * f * delay / FS)  # S12 = 2 E[conj(X1) X2] / T, X2 = X1 exp(-i w d)
    assert np.all(np.abs(S12 - expected) < welch_tolerance(G, 2 * G))
    # the opposite conjugation is far outside the tolerance
    assert np.max(np.abs(S12 - np.conj(expected))) > 5 * welch_tolerance(G, 2 * G)


def fir_response(taps, f):
    """Frequency response of y[n] = sum_k taps[k] x[n - k] at f [Hz]: Y = H X with X = sum x exp(-i w t)."""
    k = np.arange(len(taps))
    return np.exp(-2j * np.pi * np.outer(f, k) / FS) @ np.asarray(taps)


def filtered(taps, x):
    return sum(t * np.roll(x, k) for k, t in enumerate(taps))


def test_propagate_cross_spectrum_matches_csd_of_filtered_signals():
    rng = np.random.default_rng(7)
    n1, n2 = rng.standard_normal((2, N_SAMPLES))
    x = [n1, 0.6 * n1 + 0.8 * n2]  # unit variances, correlation 0.6
    taps = {(0, 0): [1.0], (0, 1): [0.0, 0.0, 0.5], (1, 0): [0.3, -0.2, 0.1], (1, 1): [0.0, 0.7]}
    y = [sum(filtered(taps[a, i], x[i]) for i in range(2)) for a in range(2)]
    f, _ = csd(y[0], y[0])
    T = np.empty((f.size, 2, 2), dtype=complex)
    for (a, i), h in taps.items():
        T[:, a, i] = fir_response(h, f)
    S_x = np.broadcast_to(2.0 / FS * np.array([[1.0, 0.6], [0.6, 1.0]]), (f.size, 2, 2))
    S_y = propagate_cross_spectrum(T, S_x)
    for a in range(2):
        for b in range(2):
            estimate = csd(y[a], y[b])[1]
            tolerance = welch_tolerance(S_y[:, a, a].real, S_y[:, b, b].real)
            assert np.all(np.abs(estimate - S_y[:, a, b]) < tolerance), (a, b)


def test_propagate_cross_spectrum_constant_matrix_broadcasts_over_frequency():
    rng = np.random.default_rng(3)
    T = rng.standard_normal((3, 2)) + 1j * rng.standard_normal((3, 2))
    A = rng.standard_normal((4, 2, 2)) + 1j * rng.standard_normal((4, 2, 2))
    S = A @ np.conj(np.swapaxes(A, 1, 2))
    batched = propagate_cross_spectrum(np.broadcast_to(T, (4, 3, 2)), S)
    np.testing.assert_allclose(propagate_cross_spectrum(T, S), batched, rtol=1e-13)
    for k in range(4):
        np.testing.assert_allclose(batched[k], np.conj(T) @ S[k] @ T.T, rtol=1e-13)


@pytest.mark.parametrize("T_shape, S_shape, match", [
    ((3, 2), (4, 2, 3), "S must have shape"), ((5, 3, 2), (4, 2, 2), "T must have shape"),
    ((3, 3), (4, 2, 2), "T must have q=2 columns")])
def test_propagate_cross_spectrum_shape_errors(T_shape, S_shape, match):
    with pytest.raises(ValueError, match=match):
        propagate_cross_spectrum(np.ones(T_shape), np.ones(S_shape))


def test_two_sided_angular_density_matches_scipy_two_sided_per_hz():
    x = np.random.default_rng(11).standard_normal(4096)
    f, one_sided = signal.welch(x, fs=FS, nperseg=256)
    f2, two_sided = signal.welch(x, fs=FS, nperseg=256, return_onesided=False)
    positive = slice(1, 128)  # bins 1..127 of both, excluding DC and Nyquist
    np.testing.assert_allclose(f2[positive], f[positive])
    per_rad_s = two_sided[positive] / (2 * np.pi)
    np.testing.assert_allclose(one_sided_to_two_sided_angular(one_sided[positive]), per_rad_s, rtol=1e-12)
    np.testing.assert_allclose(two_sided_angular_to_one_sided(per_rad_s), one_sided[positive], rtol=1e-12)


def test_two_sided_angular_spectrum_integrates_to_the_variance_over_all_omega():
    U, sigma, L = 40.0, 4.0, 100.0
    omega = np.linspace(0.0, 2 * np.pi * 400.0, 2_000_001)
    S = one_sided_to_two_sided_angular(spectra.von_karman_u(omega / (2 * np.pi), U, sigma, L))
    tail = S[-1] * omega[-1] / (5 / 3 - 1)
    assert 2 * (np.trapezoid(S, omega) + tail) == pytest.approx(sigma**2, rel=1e-3)
