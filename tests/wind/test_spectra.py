"""One-sided spectra per Hz (thesis eqs. 2.13-2.15, IEC 61400-1 Kaimal): variance, low-frequency limit and the
IABSE TG3.1 benchmark values."""

import json
from pathlib import Path

import numpy as np
import pytest

from buffet.wind import spectra
from buffet.wind.components import COMPONENTS

REFERENCE = Path(__file__).resolve().parents[2] / "reference" / "iabse-tg31"
HIGH_FREQUENCY_SLOPE = 5.0 / 3.0  # every model falls as f^(-5/3) (the inertial subrange)
VARIANCE_TOLERANCE = 0.005


def integrate_with_tails(G, f_low, f_high, points=6000):
    """Integral of a decreasing one-sided spectrum over [0, inf): trapezoid in ln f over [f_low, f_high], the low
    tail as G(f_low) f_low (between G(f_low) f_low and G(0) f_low: returned as the error bound) and the high tail
    of the power law f^(-5/3) exactly as G(f_high) f_high / (5/3 - 1)."""
    f = np.logspace(np.log10(f_low), np.log10(f_high), points)
    g = G(f)
    body = np.trapezoid(g * f, np.log(f))
    low = g[0] * f_low
    low_uncertainty = (G(np.array([0.0]))[0] - g[0]) * f_low
    high = g[-1] * f_high / (HIGH_FREQUENCY_SLOPE - 1.0)
    return body + low + high, low_uncertainty


MODELS = [(model, component) for model in spectra.SPECTRUM_MODELS for component in COMPONENTS]


@pytest.mark.parametrize("model, component", MODELS)
@pytest.mark.parametrize("U, sigma, L", [(45.0, 4.5, 200.0), (12.0, 0.6, 20.0)])
def test_each_spectrum_integrates_to_the_variance(model, component, U, sigma, L):
    f_low, f_high = 1e-6 * U / L, 1e6 * U / L
    variance, uncertainty = integrate_with_tails(lambda f: spectra.spectrum(model, component, f, U, sigma, L),
                                                 f_low, f_high)
    assert uncertainty < 1e-4 * sigma**2
    assert variance == pytest.approx(sigma**2, rel=VARIANCE_TOLERANCE)


def test_eurocode_constant_is_the_one_that_integrates_to_the_variance():
    # closed form: integral of 6.8 / (1 + b n)^(5/3) dn over [0, inf) = 6.8 / b * 3 / 2
    assert 6.8 / 10.2 * 1.5 == pytest.approx(1.0, rel=1e-12)
    thesis_variance, _ = integrate_with_tails(lambda f: 6.8 / (1 + 10.0 * f) ** (5 / 3), 1e-6, 1e6)
    assert thesis_variance == pytest.approx(1.02, rel=1e-3)


@pytest.mark.parametrize("function", [spectra.von_karman_u, spectra.von_karman_v, spectra.von_karman_w,
                                      spectra.kaimal])
def test_zero_frequency_limit_is_four_sigma_squared_times_the_integral_time_scale(function):
    U, sigma, L = 30.0, 3.0, 150.0
    assert function(0.0, U, sigma, L) == pytest.approx(4 * sigma**2 * L / U, rel=1e-12)


def test_spectra_broadcast_frequency_first():
    f = np.linspace(0.0, 2.0, 5)[:, None]
    U = np.array([30.0, 40.0, 50.0])
    G = spectra.von_karman_w(f, U, 0.05 * U, 20.0)
    assert G.shape == (5, 3)


def test_iabse_step_1_1a_vertical_spectrum_at_45_m_s():
    published = json.loads((REFERENCE / "published-results-step-1.1a.json").read_text())["at_45_m_s_0.278_Hz"]
    U = 45.0
    S_ww = spectra.von_karman_w(0.278, U, 0.05 * U, 20.0)
    assert S_ww == pytest.approx(published["S_ww_m2_s2_per_Hz"], abs=0.005)  # published to two decimals


def test_iabse_step_1_1c_along_wind_spectrum_at_45_m_s():
    # IABSE TG3.1 step 1.1c published S_uu = 7.214 m^2/s^2/Hz at 0.278 Hz, I_u = 0.1, xL_u = 200 m
    U = 45.0
    assert spectra.von_karman_u(0.278, U, 0.1 * U, 200.0) == pytest.approx(7.214, abs=5e-4)


@pytest.mark.parametrize("name, kwargs", [
    ("f", dict(f=-1.0)), ("U", dict(U=0.0)), ("sigma", dict(sigma=-0.1)), ("L", dict(L=-5.0))])
def test_bad_inputs_name_the_field(name, kwargs):
    arguments = dict(f=0.1, U=30.0, sigma=1.0, L=100.0) | kwargs
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        spectra.von_karman_u(**arguments)


def test_unknown_model_and_component_are_errors():
    with pytest.raises(ValueError, match="unknown spectrum model 'karman'"):
        spectra.spectrum("karman", "u", 0.1, 30.0, 1.0, 100.0)
    with pytest.raises(ValueError, match="unknown turbulence component 'x'"):
        spectra.spectrum("kaimal", "x", 0.1, 30.0, 1.0, 100.0)
