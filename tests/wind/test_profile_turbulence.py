"""Mean wind profiles (thesis eqs. 2.3-2.4), Eurocode 1 turbulence intensity and length scale (eqs. 2.8, 2.11) and
the ratios of eqs. 2.6-2.7 and 2.12, against their closed forms."""

import numpy as np
import pytest

from buffet.wind import profile, turbulence


def test_logarithmic_profile_closed_form():
    z0 = 0.05
    U = profile.logarithmic_profile(np.array([z0 * np.e, z0 * np.e**3]), 2.0, z0)
    np.testing.assert_allclose(U, [2.0 / 0.40, 3 * 2.0 / 0.40], rtol=1e-14)


def test_logarithmic_profile_rejects_heights_below_the_roughness_length():
    with pytest.raises(ValueError, match="z must be above the roughness length"):
        profile.logarithmic_profile(0.01, 2.0, 0.05)


def test_power_law_profile_passes_through_the_reference_and_scales():
    U = profile.power_law_profile(np.array([10.0, 40.0]), 30.0, 10.0, 0.5)
    np.testing.assert_allclose(U, [30.0, 60.0], rtol=1e-14)
    with pytest.raises(ValueError, match="exponent must be >= 0"):
        profile.power_law_profile(10.0, 30.0, 10.0, -0.1)


def test_eurocode_intensity_is_one_over_log_and_constant_below_z_min():
    z0, z_min = 0.05, 2.0
    I = turbulence.eurocode_intensity_u(np.array([1.0, 2.0, 50.0]), z0, z_min)
    np.testing.assert_allclose(I, [1 / np.log(2.0 / z0), 1 / np.log(2.0 / z0), 1 / np.log(50.0 / z0)], rtol=1e-14)


def test_eurocode_is_not_extrapolated_above_z_max():
    with pytest.raises(ValueError, match="z must be <= z_max = 200.0 m"):
        turbulence.eurocode_intensity_u(250.0, 0.05, 2.0)
    with pytest.raises(ValueError, match="z must be <= z_max"):
        turbulence.eurocode_length_scale_u(250.0, 0.05, 2.0)


def test_eurocode_length_scale_is_300_m_at_200_m_and_follows_the_power_law():
    z0 = 0.3
    alpha = 0.67 + 0.05 * np.log(z0)
    L = turbulence.eurocode_length_scale_u(np.array([200.0, 50.0, 1.0]), z0, 5.0)
    np.testing.assert_allclose(L, [300.0, 300.0 * 0.25**alpha, 300.0 * 0.025**alpha], rtol=1e-14)


def test_component_ratios_of_the_thesis():
    assert turbulence.intensity("v", 0.2) == pytest.approx(0.15)
    assert turbulence.intensity("w", 0.2) == pytest.approx(0.10)
    assert turbulence.length_scale("longitudinal", "w", 200.0) == pytest.approx(20.0)
    assert turbulence.length_scale("vertical", "u", 200.0) == pytest.approx(40.0)
    with pytest.raises(ValueError, match=r"no length-scale ratio for \(direction, component\) = \('vertical', 'w'\)"):
        turbulence.length_scale("vertical", "w", 200.0)
    with pytest.raises(ValueError, match="unknown turbulence component 'q'"):
        turbulence.intensity("q", 0.2)
