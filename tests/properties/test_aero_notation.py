"""Property: the PoliMi <-> Scanlan converters are inverse to each other for any derivatives and V*."""

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra.numpy import arrays  # noqa: E402

from buffet.aero.notation import polimi_to_scanlan, scanlan_to_polimi  # noqa: E402

# Each conversion multiplies or divides by one factor, so a round trip is exact up to two roundings: 2 ulp.
ROUND_TRIP_RTOL = 4 * np.finfo(float).eps

n_rows = st.integers(min_value=1, max_value=6)
# Magnitudes that stay normal numbers through a factor of up to (1e4 / 2 pi)^2 either way (subnormals lose digits).
derivative = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False).filter(
    lambda x: x == 0.0 or abs(x) > 1e-290
)
reduced_velocity = st.floats(min_value=1e-2, max_value=1e4, allow_nan=False, allow_infinity=False)


@st.composite
def derivative_rows(draw):
    n = draw(n_rows)
    values = draw(arrays(float, (n, 18), elements=derivative))
    v_star = draw(arrays(float, (n,), elements=reduced_velocity))
    return values, v_star


@settings(max_examples=200, deadline=None)
@given(derivative_rows())
def test_polimi_scanlan_polimi_round_trip(rows):
    values, v_star = rows
    back = scanlan_to_polimi(polimi_to_scanlan(values, v_star), v_star)
    np.testing.assert_allclose(back, values, rtol=ROUND_TRIP_RTOL, atol=0)


@settings(max_examples=200, deadline=None)
@given(derivative_rows())
def test_scanlan_polimi_scanlan_round_trip(rows):
    values, v_star = rows
    back = polimi_to_scanlan(scanlan_to_polimi(values, v_star), v_star)
    np.testing.assert_allclose(back, values, rtol=ROUND_TRIP_RTOL, atol=0)
