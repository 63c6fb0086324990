"""Property: the discrete spectral energy of the line amplitudes, sum_k |a_kj|^2 / 2, equals the integral of the
target PSD of process j over the simulated band [0, K / T0] to the accuracy of the frequency step.

Per outer interval of width df_b the lines give df_b sum_m |L_jm(f_m)|^2: with the factor per interval
(``factor_at="interval"``) all columns at the interval's mean frequency, so exactly df_b S_jj there (the midpoint
rule) whichever line carries which column (``column_order``); per line (``"line"``) the columns at their own frequencies inside the interval. Either way a Riemann sum of
the target with an error of order df_b times the variation of the spectrum. The spectra here decrease from G(0), so
the Riemann sum alone is within df_b G_jj(0); the bound used is that one step, df_b G_jj(0), for the Riemann sum,
the spread of the columns and the partial last interval together (per line, over 2000 drawn cases the largest
error was 0.72 of it). The period is drawn so that df_b L / U <= 0.02 (the record length, which the lines do not
depend on, is set to it).
Points are at least 1 m apart (see MIN_SPACING).
"""

import numpy as np
import pytest
from scipy import integrate

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from buffet.wind import Turbulence, WindField, line_amplitudes, spectra  # noqa: E402
from buffet.wind.spectra import SPECTRUM_MODELS  # noqa: E402

INTERVAL_REDUCED_WIDTH = 0.02  # df_b L_max / U_min
MIN_SPACING = 1.0  # [m]: nearly coincident points make the matrix singular to rounding, where the split of the
# energy among the columns of a triangular factor is arbitrary from one frequency to the next
ERROR_BOUND_IN_STEPS = 1.0


def positive(low, high):
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@st.composite
def cases(draw):
    n = draw(st.integers(1, 4))
    gaps = draw(st.lists(positive(MIN_SPACING, 200.0), min_size=n, max_size=n))
    x = np.cumsum(gaps) - 300.0
    points = np.column_stack([x, np.zeros(n), np.full(n, 50.0)])
    speed = draw(positive(10.0, 60.0)) * (1.0 + draw(positive(-0.2, 0.2)) * x / 300.0)
    components = draw(st.sampled_from([("w",), ("u", "w")]))
    coupled = components == ("u", "w") and draw(st.booleans())
    c = {k: draw(positive(2.0, 15.0)) for k in components}
    turbulence = Turbulence(
        components=components,
        intensity={k: draw(positive(0.02, 0.2)) for k in components},
        length_scale={k: draw(positive(5.0, 200.0)) for k in components},
        spectrum={k: draw(st.sampled_from(SPECTRUM_MODELS)) for k in components},
        coherence="davenport", decay={k: (c[k], 0.0, 0.0) for k in components},
        uw_correlation=0.3 if coupled else None,
        uw_decay=(float(np.sqrt(c["u"] * c["w"])), 0.0, 0.0) if coupled else None)
    field = WindField(points, speed, turbulence)
    n_b = max(len(b) for b in field.blocks())
    L_max, U_min = max(turbulence.length_scale.values()), float(speed.min())
    duration = n_b * L_max / U_min / INTERVAL_REDUCED_WIDTH
    lines_per_process = draw(st.integers(20, 60))
    f_max = (lines_per_process * n_b + draw(st.integers(0, n_b - 1)) + 0.5) / duration
    factor_at, column_order = draw(st.sampled_from([("interval", "drawn"), ("interval", "natural"),
                                                     ("line", "natural")]))
    return field, duration, f_max, draw(st.integers(0, 2**32 - 1)), factor_at, column_order


@settings(max_examples=25, deadline=None)
@given(case=cases())
def test_discrete_energy_is_the_band_integral_of_the_target(case):
    field, duration, f_max, seed, factor_at, column_order = case
    lines = line_amplitudes(field, duration, f_max, seed, period=duration, factor_at=factor_at,
                            column_order=column_order)
    energy = np.sum(np.abs(lines.amplitude) ** 2, axis=0) / 2
    band = lines.frequency[-1]
    turbulence, n_p = field.turbulence, field.n_points
    for j in range(field.n_processes):
        component, point = turbulence.components[j // n_p], j % n_p
        U = field.mean_speed[point]
        arguments = (U, turbulence.intensity[component] * U, turbulence.length_scale[component])
        model = turbulence.spectrum[component]
        target, _ = integrate.quad(lambda f: spectra.spectrum(model, component, f, *arguments), 0.0, band,
                                   limit=200)
        df_b = next(w for b, w in zip(lines.blocks, lines.interval_width) if j in b)
        bound = ERROR_BOUND_IN_STEPS * df_b * spectra.spectrum(model, component, 0.0, *arguments)
        assert abs(energy[j] - target) <= bound, (j, energy[j], target, bound)
