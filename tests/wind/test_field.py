"""Turbulence and WindField: validation, process order, blocks and the structure of the cross-spectral matrix."""

import numpy as np
import pytest

from buffet.wind import Turbulence, WindField, coherence, spectra
from buffet.wind.components import COMPONENTS

from wind_fields import deck_points, uw_turbulence

BASE = dict(components=("w",), intensity={"w": 0.05}, length_scale={"w": 20.0}, spectrum={"w": "von_karman"},
            coherence="davenport", decay={"w": (6.5, 0.0, 0.0)})


@pytest.mark.parametrize("change, match", [
    (dict(components=("w", "u")), r"components must follow the order of COMPONENTS"),
    (dict(components=("w", "q")), r"components must be distinct names from"),
    (dict(intensity={"w": 0.05, "u": 0.1}), r"intensity has unknown key\(s\) \['u'\]"),
    (dict(length_scale={}), r"length_scale is missing key\(s\) \['w'\]"),
    (dict(intensity={"w": -0.05}), r"intensity\['w'\] must be >= 0; got -0.05"),
    (dict(length_scale={"w": 0.0}), r"length_scale\['w'\] must be > 0"),
    (dict(spectrum={"w": "karman"}), r"spectrum\['w'\] = 'karman' is unknown"),
    (dict(coherence="gauss"), r"coherence = 'gauss' is unknown"),
    (dict(decay={"w": (6.5, 0.0)}), r"decay\['w'\] must be \(C_x, C_y, C_z\)"),
    (dict(uw_correlation=0.3, uw_decay=(1.0, 0.0, 0.0)), r"uw_correlation = 0.3 needs u and w"),
    (dict(uw_decay=(1.0, 0.0, 0.0)), r"uw_decay = \(1.0, 0.0, 0.0\) given without uw_correlation"),
])
def test_turbulence_rejects_bad_input_naming_the_field(change, match):
    with pytest.raises(ValueError, match=match):
        Turbulence(**(BASE | change))


def test_turbulence_needs_uw_decay_and_a_correlation_below_one():
    uw = dict(components=("u", "w"), intensity={"u": 0.1, "w": 0.05}, length_scale={"u": 200.0, "w": 20.0},
              spectrum={"u": "von_karman", "w": "von_karman"}, coherence="davenport",
              decay={"u": (10.0, 0, 0), "w": (6.5, 0, 0)})
    with pytest.raises(ValueError, match=r"uw_decay \(C_x, C_y, C_z\) of the u-w cross coherence is required"):
        Turbulence(**uw, uw_correlation=0.3)
    with pytest.raises(ValueError, match=r"uw_correlation must be in \[0, 1\); got 1.0"):
        Turbulence(**uw, uw_correlation=1.0, uw_decay=(8.0, 0, 0))


def test_turbulence_is_read_only():
    t = Turbulence(**BASE)
    with pytest.raises(TypeError):
        t.intensity["w"] = 0.2


@pytest.mark.parametrize("points, speed, match", [
    (np.zeros((3, 2)), 40.0, r"points must have shape \(n_p, 3\)"),
    (deck_points(3), np.array([40.0, 41.0]), r"mean_speed must be a scalar or have shape \(n_p,\) = \(3,\)"),
    (deck_points(3), np.array([40.0, 0.0, 41.0]), r"mean_speed must be > 0"),
    (np.vstack([deck_points(2), deck_points(2)[:1]]), 40.0, "points must be distinct"),
    (deck_points(2) * np.nan, 40.0, "points must be finite"),
])
def test_wind_field_rejects_bad_input(points, speed, match):
    with pytest.raises(ValueError, match=match):
        WindField(points, speed, Turbulence(**BASE))


def test_krenk_needs_points_in_a_plane_normal_to_the_wind():
    points = deck_points(3)
    points[1, 1] = 2.0
    with pytest.raises(ValueError, match="Krenk's coherence holds in a plane normal to the mean wind"):
        WindField(points, 40.0, uw_turbulence(coherence="krenk"))


def test_process_index_is_component_major(coupled_field):
    assert coupled_field.process_index("u", 3) == 3
    assert coupled_field.process_index("w", 0) == 4
    with pytest.raises(ValueError, match="component 'v' is not simulated"):
        coupled_field.process_index("v", 0)


def test_blocks_split_independent_components(coupled_field, uncoupled_field):
    assert coupled_field.blocks() == (tuple(range(8)),)
    assert uncoupled_field.blocks() == ((0, 1, 2), (3, 4, 5))
    three = Turbulence(components=COMPONENTS, intensity=dict(u=0.1, v=0.08, w=0.05),
                       length_scale=dict(u=200.0, v=50.0, w=20.0), spectrum=dict.fromkeys(COMPONENTS, "kaimal"),
                       coherence="davenport", decay=dict.fromkeys(COMPONENTS, (8.0, 0.0, 0.0)),
                       uw_correlation=0.3, uw_decay=(8.0, 0.0, 0.0))
    assert WindField(deck_points(2), 40.0, three).blocks() == ((0, 1, 4, 5), (2, 3))


def test_cross_spectral_matrix_entries(coupled_field):
    field = coupled_field
    f = np.array([0.0, 0.05, 0.3])
    S = field.cross_spectral_matrix(f)
    assert S.shape == (3, 8, 8) and S.dtype == complex
    U = field.mean_speed
    G_u = spectra.von_karman_u(f[:, None], U, 0.12 * U, 150.0)
    G_w = spectra.eurocode(f[:, None], U, 0.06 * U, 25.0)
    np.testing.assert_allclose(np.real(np.diagonal(S, axis1=1, axis2=2)), np.hstack([G_u, G_w]), rtol=1e-13)
    # u_0 - u_2: Davenport with C_x = 10 over dx, mean of the two speeds
    dx = field.points[2, 0] - field.points[0, 0]
    expected = np.sqrt(G_u[:, 0] * G_u[:, 2]) * np.exp(-f * 10.0 * dx / ((U[0] + U[2]) / 2))
    np.testing.assert_allclose(S[:, 0, 2], expected, rtol=1e-13)
    # u_1 - w_1: the point co-spectrum; u_1 - w_3: with the u-w decay
    np.testing.assert_allclose(S[:, 1, 5], -0.4 * np.sqrt(G_u[:, 1] * G_w[:, 1]), rtol=1e-13)
    dx = field.points[3, 0] - field.points[1, 0]
    expected = -0.4 * np.sqrt(G_u[:, 1] * G_w[:, 3]) * np.exp(-f * 8.0 * dx / ((U[1] + U[3]) / 2))
    np.testing.assert_allclose(S[:, 1, 7], expected, rtol=1e-13)
    np.testing.assert_allclose(S, np.conj(np.swapaxes(S, 1, 2)), rtol=0, atol=0)


def test_cross_spectral_matrix_is_zero_between_blocks_and_block_argument_selects(uncoupled_field):
    f = np.array([0.02, 0.2])
    S = uncoupled_field.cross_spectral_matrix(f)
    assert np.all(S[:, :3, 3:] == 0)
    np.testing.assert_array_equal(uncoupled_field.cross_spectral_matrix(f, block=1), S[:, 3:, 3:])
    with pytest.raises(ValueError, match=r"block must be an index in \[0, 2\); got 2"):
        uncoupled_field.cross_spectral_matrix(f, block=2)


def test_krenk_field_uses_the_component_length_scale():
    field = WindField(deck_points(2), 40.0, uw_turbulence(coupled=False, coherence="krenk"))
    f = np.array([0.0, 0.1])
    S = field.cross_spectral_matrix(f, block=0)
    d = field.points[1, 0] - field.points[0, 0]
    expected = coherence.krenk(f, np.array(10.0 * d), np.array(d), 40.0, 150.0)
    np.testing.assert_allclose(np.real(S[:, 0, 1] / np.sqrt(S[:, 0, 0] * S[:, 1, 1])), expected, rtol=1e-13)
