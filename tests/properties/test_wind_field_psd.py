"""Property: the cross-spectral matrix of a wind field is Hermitian positive semi-definite at every frequency, for
random point layouts, mean speeds, spectra and decay coefficients.

With a uniform mean speed this is exact (an exponential of a norm is positive definite). With speeds that vary, the
pair speed (U_i + U_j) / 2 of the coherence breaks it slightly (f r_ij / U_ij is not a metric: e.g. two points one
above the other with C_z = 0 but different speeds); with decay coefficients of at least 1 in every direction and
site-like speed variations the negative eigenvalues stay below the tolerance of wind.decomposition.factorise,
which clips them.
"""

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from buffet.wind import Turbulence, WindField  # noqa: E402
from buffet.wind.components import COMPONENTS  # noqa: E402
from buffet.wind.spectra import SPECTRUM_MODELS  # noqa: E402

FREQUENCIES = np.array([0.0, 1e-3, 0.01, 0.05, 0.2, 1.0, 5.0])  # [Hz], f = 0 included: Davenport is 1 there
EIGENVALUE_TOL = 1e-10  # relative to the largest eigenvalue: rounding of an n <= 24 matrix is ~1e-15
FACTORISE_TOL = 1e-8  # wind.decomposition.factorise's default

component_sets = st.sampled_from([("w",), ("u", "w"), COMPONENTS])
any_decay = st.tuples(*[st.floats(0.0, 20.0)] * 3)
decay_in_every_direction = st.tuples(*[st.floats(1.0, 20.0)] * 3)


def positive(low, high):
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@st.composite
def layouts(draw, planar):
    n = draw(st.integers(1, 8))
    x = draw(st.lists(positive(-500.0, 500.0), min_size=n, max_size=n, unique=True))
    y = [0.0] * n if planar else draw(st.lists(positive(-20.0, 20.0), min_size=n, max_size=n))
    z = draw(st.lists(positive(20.0, 100.0), min_size=n, max_size=n))
    return np.column_stack([x, y, z])


@st.composite
def speeds(draw, points):
    """Mean speeds varying with height (power law) and linearly along the deck, as over a real site."""
    reference = draw(positive(5.0, 70.0))
    exponent = draw(positive(0.0, 0.3))
    gradient = draw(positive(-0.3, 0.3))
    return reference * (points[:, 2] / 60.0) ** exponent * (1.0 + gradient * points[:, 0] / 500.0)


@st.composite
def turbulences(draw, coherence, decays):
    components = draw(component_sets)
    return Turbulence(
        components=components,
        intensity={c: draw(positive(0.0, 0.3)) for c in components},
        length_scale={c: draw(positive(1.0, 300.0)) for c in components},
        spectrum={c: draw(st.sampled_from(SPECTRUM_MODELS)) for c in components},
        coherence=coherence,
        decay={c: draw(decays) for c in components})


def assert_hermitian_psd(S, tol=EIGENVALUE_TOL):
    np.testing.assert_array_equal(S, np.conj(np.swapaxes(S, 1, 2)))
    eigenvalues = np.linalg.eigvalsh(S)
    assert np.all(eigenvalues[:, 0] >= -tol * np.maximum(eigenvalues[:, -1], 0.0)), eigenvalues[:, 0]


@st.composite
def fields(draw, coherence, uniform_speed):
    points = draw(layouts(planar=coherence == "krenk"))
    if uniform_speed:
        return WindField(points, draw(positive(5.0, 70.0)), draw(turbulences(coherence, any_decay)))
    return WindField(points, draw(speeds(points)), draw(turbulences(coherence, decay_in_every_direction)))


@settings(max_examples=40, deadline=None)
@given(field=fields("davenport", uniform_speed=True))
def test_davenport_field_with_uniform_speed_is_hermitian_psd(field):
    assert_hermitian_psd(field.cross_spectral_matrix(FREQUENCIES))


@settings(max_examples=40, deadline=None)
@given(field=fields("davenport", uniform_speed=False))
def test_davenport_field_with_varying_speed_is_psd_within_the_factorisation_tolerance(field):
    assert_hermitian_psd(field.cross_spectral_matrix(FREQUENCIES), tol=FACTORISE_TOL)


@settings(max_examples=30, deadline=None)
@given(field=fields("krenk", uniform_speed=True))
def test_krenk_field_with_uniform_speed_is_hermitian_psd(field):
    assert_hermitian_psd(field.cross_spectral_matrix(FREQUENCIES))


@settings(max_examples=30, deadline=None)
@given(field=fields("krenk", uniform_speed=False))
def test_krenk_field_with_varying_speed_is_psd_within_the_factorisation_tolerance(field):
    assert_hermitian_psd(field.cross_spectral_matrix(FREQUENCIES), tol=FACTORISE_TOL)


@st.composite
def coupled_line_fields(draw):
    """u-w coupled along a line with C_uw = sqrt(C_u C_w) and rho_uw^2 <= 4 C_u C_w / (C_u + C_w)^2, the
    sufficient condition stated in Turbulence's docstring (from the Fourier transforms of the 1D exponentials)."""
    n = draw(st.integers(1, 8))
    x = np.array(draw(st.lists(positive(-500.0, 500.0), min_size=n, max_size=n, unique=True)))
    c_u, c_w = draw(positive(1.0, 20.0)), draw(positive(1.0, 20.0))
    bound = 2.0 * np.sqrt(c_u * c_w) / (c_u + c_w)
    turbulence = Turbulence(
        components=("u", "w"), intensity={"u": draw(positive(0.01, 0.3)), "w": draw(positive(0.01, 0.3))},
        length_scale={"u": draw(positive(1.0, 300.0)), "w": draw(positive(1.0, 300.0))},
        spectrum={"u": draw(st.sampled_from(SPECTRUM_MODELS)), "w": draw(st.sampled_from(SPECTRUM_MODELS))},
        coherence="davenport", decay={"u": (c_u, 0.0, 0.0), "w": (c_w, 0.0, 0.0)},
        uw_correlation=draw(positive(0.0, 0.999)) * min(bound, 0.999),
        uw_decay=(float(np.sqrt(c_u * c_w)), 0.0, 0.0))
    return WindField(np.column_stack([x, np.zeros(n), np.full(n, 60.0)]), draw(positive(5.0, 70.0)), turbulence)


@settings(max_examples=40, deadline=None)
@given(field=coupled_line_fields())
def test_uw_coupled_field_is_hermitian_psd(field):
    assert_hermitian_psd(field.cross_spectral_matrix(FREQUENCIES))
