"""Small wind fields shared by the wind tests (imported by conftest.py and test modules)."""

import numpy as np
from buffet.wind import Turbulence, WindField


def deck_points(n, span=400.0, z=60.0):
    x = np.linspace(-span / 2, span / 2, n)
    return np.column_stack([x, np.zeros(n), np.full(n, z)])


def uw_turbulence(coupled=True, coherence="davenport"):
    return Turbulence(
        components=("u", "w"), intensity={"u": 0.12, "w": 0.06}, length_scale={"u": 150.0, "w": 25.0},
        spectrum={"u": "von_karman", "w": "eurocode"}, coherence=coherence,
        decay={"u": (10.0, 0.0, 8.0), "w": (6.5, 0.0, 5.0)},
        uw_correlation=0.4 if coupled else None, uw_decay=(8.0, 0.0, 6.5) if coupled else None)
