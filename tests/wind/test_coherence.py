"""Spatial coherence models: 1 at zero separation, decreasing with distance and frequency, Krenk's planar
properties, and the point u-w co-spectrum."""

import numpy as np
import pytest

from buffet.wind import coherence


def test_decay_distance_weights_each_direction():
    separation = np.array([[3.0, 0.0, 0.0], [0.0, 2.0, 0.0], [1.0, 1.0, 1.0]])
    r = coherence.decay_distance(separation, (10.0, 5.0, 2.0))
    np.testing.assert_allclose(r, [30.0, 10.0, np.sqrt(100 + 25 + 4)], rtol=1e-14)
    with pytest.raises(ValueError, match="decay must be >= 0"):
        coherence.decay_distance(separation, (10.0, -1.0, 0.0))


def test_separations_and_pair_mean_speed():
    points = np.array([[0.0, 0.0, 10.0], [5.0, 1.0, 12.0]])
    d = coherence.separations(points)
    np.testing.assert_allclose(d[0, 1], [5.0, 1.0, 2.0])
    np.testing.assert_allclose(d[1, 0], [-5.0, -1.0, -2.0])
    np.testing.assert_allclose(coherence.pair_mean_speed([30.0, 40.0]), [[30.0, 35.0], [35.0, 40.0]])


def test_davenport_is_one_at_zero_separation_and_decreases_with_distance_and_frequency():
    f = np.linspace(0.0, 2.0, 21)
    distance = np.linspace(0.0, 500.0, 11)
    coh = coherence.davenport(f, distance, 40.0)
    np.testing.assert_allclose(coh[:, 0], 1.0)
    np.testing.assert_allclose(coh[0, :], 1.0)
    assert np.all(np.diff(coh[1:, 1:], axis=0) < 0)
    assert np.all(np.diff(coh[1:, 1:], axis=1) < 0)
    assert coh[5, 3] == pytest.approx(np.exp(-f[5] * distance[3] / 40.0), rel=1e-14)


def test_krenk_is_one_at_zero_separation_and_decreases_while_rho_below_three():
    f = np.linspace(0.0, 0.5, 11)
    d = np.linspace(0.0, 40.0, 41)
    coh = coherence.krenk(f, 8.0 * d, d, 40.0, 100.0)
    np.testing.assert_allclose(coh[:, 0], 1.0)
    rho = np.sqrt(np.outer(f, 8.0 * d / 40.0) ** 2 + (d / 100.0) ** 2)
    decreasing_in_d = rho[:, 1:] < 3
    assert np.all(np.diff(coh, axis=1)[decreasing_in_d] < 0)
    decreasing_in_f = (rho[1:] < 3) & (d > 0)
    assert np.all(np.diff(coh, axis=0)[decreasing_in_f] < 0)
    assert np.all(coh >= -np.exp(-3) / 2 - 1e-15) and np.all(coh <= 1)
    assert np.all(coh[0, 1:] < 1)  # loses coherence at f = 0, unlike Davenport


def test_krenk_integrates_to_zero_over_the_plane():
    # integral over the plane of (1 - rho/2) exp(-rho) = 2 pi integral_0^inf (1 - rho/2) exp(-rho) rho d rho = 0
    L = 50.0
    d = np.linspace(0.0, 60 * L, 600_001)
    coh = coherence.krenk(np.array([0.0]), 0 * d, d, 40.0, L)[0]
    assert np.trapezoid(coh * 2 * np.pi * d, d) == pytest.approx(0.0, abs=1e-6 * np.pi * L**2)


def test_krenk_matrix_is_positive_semi_definite_for_points_in_a_plane():
    rng = np.random.default_rng(5)
    points = np.column_stack([rng.uniform(0, 300, 40), np.zeros(40), rng.uniform(0, 60, 40)])
    separation = coherence.separations(points)
    coh = coherence.krenk(np.array([0.0, 0.05, 0.5]), coherence.decay_distance(separation, (10.0, 0.0, 6.0)),
                          np.linalg.norm(separation, axis=-1), 40.0, 80.0)
    eigenvalues = np.linalg.eigvalsh(coh)
    assert np.all(eigenvalues[:, 0] > -1e-10 * eigenvalues[:, -1])


def test_point_uw_cospectrum_is_negative_and_scaled():
    Co = coherence.point_uw_cospectrum(np.array([4.0, 9.0]), np.array([1.0, 4.0]), 0.5)
    np.testing.assert_allclose(Co, [-1.0, -3.0])
    with pytest.raises(ValueError, match=r"correlation must be in \[0, 1\); got 1.0"):
        coherence.point_uw_cospectrum(1.0, 1.0, 1.0)
