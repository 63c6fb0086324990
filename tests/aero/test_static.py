"""Static coefficients: reference-length conversion, the benchmark's quasi-steady relations, tables and slopes."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from buffet.aero.interpolation import ExtrapolationWarning
from buffet.aero.notation import POLIMI_NAMES
from buffet.aero.quasi_steady import QuasiSteadyDerivatives
from buffet.aero.static import StaticCoefficients

REFERENCE = Path(__file__).resolve().parents[2] / "reference" / "iabse-tg31"


def _aerodynamics(step):
    return json.loads((REFERENCE / step).read_text())["aerodynamics"]


def test_benchmark_drag_is_converted_from_depth_to_width():
    given = _aerodynamics("step-1.1c-section-3dof-greatbelt.json")["static_coefficients"]
    static = StaticCoefficients.from_benchmark(given, B=31.0, D=4.0)
    c = static.at(0.0)
    assert c.CD == pytest.approx(0.59675 * 4 / 31, rel=1e-15)
    assert c.KD == pytest.approx(2.0925 * 4 / 31, rel=1e-15)
    assert (c.CL, c.KL, c.CM, c.KM) == (0.067, 4.37, 0.028, 1.17)


def test_step_2a_static_coefficients_give_its_tabulated_quasi_steady_derivatives():
    # The benchmark states a5 = 2 CM, h5 = 2 CL, p5 = 2 (D/B) CD, p3 = (D/B) dCD, p1 = p2 = (D/B) dCD - CL for its
    # step 2a tables (thesis eqs. 1.42-1.44 with B1y = B). Its coefficients carry 4 decimals (CM = 0.1202 +- 5e-5),
    # so the relations hold to 1e-4 (2 CM +- 1e-4).
    aerodynamics = _aerodynamics("step-2a-full-bridge.json")
    static = StaticCoefficients.from_benchmark(aerodynamics["static_coefficients"], B=31.0, D=4.0)
    quasi_steady = dict(zip(POLIMI_NAMES, QuasiSteadyDerivatives(static, B1y=31.0).values(5.0)[0]))
    for name in ("h5", "a5", "p5", "p3", "p1", "p2"):
        tabulated = aerodynamics["flutter_derivatives"][name]["value"][0]
        assert quasi_steady[name] == pytest.approx(tabulated, abs=1e-4), name


def test_linear_model_and_reference_lengths():
    static = StaticCoefficients.linear(B=20.0, CD=1.0, CL=0.2, CM=0.1, KD=0.5, KL=5.0, KM=1.0,
                                       drag_reference=4.0, lift_reference=10.0, moment_reference=10.0)  # fmt: skip
    c = static.at(0.1)
    assert c.CD == pytest.approx((1.0 + 0.5 * 0.1) * 0.2)
    assert c.CL == pytest.approx((0.2 + 5.0 * 0.1) * 0.5)
    assert c.CM == pytest.approx((0.1 + 1.0 * 0.1) * 0.25)
    assert (c.KD, c.KL, c.KM) == pytest.approx((0.1, 2.5, 0.25))
    arrays = static.at(np.array([0.0, 0.1]))
    assert arrays.CL.shape == (2,) and arrays.KL.shape == (2,)


def test_table_interpolates_linearly_and_takes_exact_slopes_of_a_quadratic():
    # numpy.gradient's second-order differences are exact for a quadratic at the interior points.
    alpha = np.radians([-6.0, -3.0, -1.0, 0.0, 2.0, 5.0])
    CL = 0.1 + 4.0 * alpha - 3.0 * alpha**2
    static = StaticCoefficients.table(B=31.0, alpha=alpha, CD=np.full(6, 0.6), CL=CL, CM=0.5 * CL,
                                      drag_reference=4.0, lift_reference=31.0, moment_reference=31.0)  # fmt: skip
    interior = static.at(alpha[1:-1])
    np.testing.assert_allclose(interior.KL, 4.0 - 6.0 * alpha[1:-1], rtol=1e-12)
    np.testing.assert_allclose(interior.KM, 0.5 * (4.0 - 6.0 * alpha[1:-1]), rtol=1e-12)
    np.testing.assert_allclose(interior.CD, 0.6 * 4 / 31)
    middle = 0.5 * (alpha[2] + alpha[3])
    assert static.at(middle).CL == pytest.approx(0.5 * (CL[2] + CL[3]))


def test_table_holds_its_ends_with_a_warning():
    static = StaticCoefficients.table(B=10.0, alpha=[-0.1, 0.0, 0.1], CD=[1.0, 1.0, 1.0], CL=[-0.5, 0.0, 0.5],
                                      CM=[0.0, 0.0, 0.0], drag_reference=10.0, lift_reference=10.0,
                                      moment_reference=10.0)  # fmt: skip
    with pytest.warns(ExtrapolationWarning, match=r"static coefficients.*alpha = 0.3 outside the table"):
        c = static.at(0.3)
    assert (c.CL, c.KL) == (0.5, pytest.approx(5.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        static.at(0.05)


def test_errors_name_the_field():
    with pytest.raises(ValueError, match=r"drag_reference must be a finite length > 0 \[m\], got -4.0"):
        StaticCoefficients.linear(B=31.0, CD=1, CL=0, CM=0, KD=0, KL=0, KM=0,
                                  drag_reference=-4.0, lift_reference=31.0, moment_reference=31.0)  # fmt: skip
    with pytest.raises(ValueError, match=r"CL has shape \(2,\), expected \(3,\)"):
        StaticCoefficients.table(B=31.0, alpha=[0, 0.1, 0.2], CD=[1, 1, 1], CL=[0, 1], CM=[0, 0, 0],
                                 drag_reference=4.0, lift_reference=31.0, moment_reference=31.0)  # fmt: skip
    given = dict(_aerodynamics("step-2a-full-bridge.json")["static_coefficients"], CY=0.1)
    with pytest.raises(ValueError, match=r"unknown keys \['CY'\]"):
        StaticCoefficients.from_benchmark(given, B=31.0, D=4.0)
    with pytest.raises(ValueError, match="StaticCoefficients.CM must be finite"):
        StaticCoefficients(31.0, None, 1.0, 0.0, np.inf, 0.0, 0.0, 0.0)
