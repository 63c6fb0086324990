"""Fixtures of small wind fields."""

import numpy as np
import pytest

from buffet.wind import WindField
from wind_fields import deck_points, uw_turbulence


@pytest.fixture
def coupled_field():
    return WindField(deck_points(4), np.array([38.0, 40.0, 41.0, 42.0]), uw_turbulence(coupled=True))


@pytest.fixture
def uncoupled_field():
    return WindField(deck_points(3), 40.0, uw_turbulence(coupled=False))
