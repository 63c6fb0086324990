"""Theodorsen's function against the published table and the thesis's Bessel form; flat-plate derivatives against
the quasi-steady limit and against Theodorsen's forces computed directly."""

import numpy as np
import pytest
from scipy.special import j0, j1, y0, y1

from buffet.aero.deck import DeckAerodynamics, section_matrices
from buffet.aero.admittance import UnitAdmittance
from buffet.aero.notation import POLIMI_NAMES
from buffet.aero.static import StaticCoefficients
from buffet.aero.theodorsen import TheodorsenFlatPlate, theodorsen_function

# Theodorsen's function, F and G to 4 decimals: Bisplinghoff, Ashley & Halfman, "Aeroelasticity" (1955),
# Table 5-1, after Theodorsen (1935), NACA Report 496. The table's own rounding is half a unit of the 4th decimal;
# the hand computation of 1935 is trusted to one unit, the tolerance used here. (Entries quoted from the table;
# a re-check against a printed copy was not possible in the session that wrote this test.)
PUBLISHED_TABLE = [
    # k,    F,      G
    (10.0, 0.5006, -0.0124),
    (6.0, 0.5017, -0.0206),
    (4.0, 0.5037, -0.0305),
    (3.0, 0.5063, -0.0400),
    (2.0, 0.5129, -0.0577),
    (1.5, 0.5210, -0.0736),
    (1.2, 0.5300, -0.0877),
    (1.0, 0.5394, -0.1003),
    (0.8, 0.5541, -0.1165),
    (0.66, 0.5699, -0.1308),
    (0.6, 0.5788, -0.1378),
    (0.5, 0.5979, -0.1507),
    (0.4, 0.6250, -0.1650),
    (0.34, 0.6469, -0.1738),
    (0.3, 0.6650, -0.1793),
    (0.2, 0.7276, -0.1886),
    (0.1, 0.8319, -0.1723),
    (0.08, 0.8604, -0.1604),
    (0.06, 0.8920, -0.1426),
    (0.04, 0.9267, -0.1160),
]
TABLE_TOLERANCE = 1e-4


@pytest.mark.parametrize("k, F, G", PUBLISHED_TABLE)
def test_theodorsen_function_matches_the_published_table(k, F, G):
    c = theodorsen_function(k)
    assert abs(c.real - F) <= TABLE_TOLERANCE
    assert abs(c.imag - G) <= TABLE_TOLERANCE


def test_theodorsen_function_equals_the_bessel_form_of_thesis_eqs_1_47_1_48():
    k = np.geomspace(1e-4, 1e2, 60)
    den = (j1(k) + y0(k)) ** 2 + (y1(k) - j0(k)) ** 2
    F = (j1(k) * (j1(k) + y0(k)) + y1(k) * (y1(k) - j0(k))) / den
    G = -(j1(k) * j0(k) + y1(k) * y0(k)) / den
    np.testing.assert_allclose(theodorsen_function(k), F + 1j * G, rtol=1e-12, atol=1e-14)


def test_theodorsen_function_limits():
    assert theodorsen_function(0.0) == 1.0
    assert abs(theodorsen_function(1e4) - 0.5) < 1e-4


def test_theodorsen_function_rejects_negative_k():
    with pytest.raises(ValueError, match="k must be finite and >= 0"):
        theodorsen_function([0.1, -1.0])


def _columns(values):
    return {name: values[:, i] for i, name in enumerate(POLIMI_NAMES)}


def test_flat_plate_tends_to_the_quasi_steady_values_at_large_reduced_velocity():
    # C(k) = 1 - (pi/2) k + O(k^2 ln^2 k): the relative departure from the quasi-steady KL = 2 pi, KM = pi/2
    # is about (pi/2) k, k = pi / V*; bounded here by 2 k.
    v_star = np.array([1e2, 1e3, 1e4, 1e5, 1e6])
    k = np.pi / v_star
    d = _columns(TheodorsenFlatPlate().values(v_star))
    for name, quasi_steady in (("h1", 2 * np.pi), ("h3", 2 * np.pi), ("a1", np.pi / 2), ("a3", np.pi / 2)):
        departure = np.abs(d[name] / quasi_steady - 1.0)
        assert np.all(departure <= 2.0 * k), name
        assert np.all(np.diff(departure) < 0), name


def test_flat_plate_has_no_lateral_terms():
    d = _columns(TheodorsenFlatPlate().values([2.0, 10.0]))
    for name in ("h5", "h6", "a5", "a6", "p1", "p2", "p3", "p4", "p5", "p6"):
        assert np.all(d[name] == 0.0)


def _theodorsen_forces(z0, theta0, omega, U, B, rho, moment_apparent_inertia=True):
    """Theodorsen's lift (up) and moment (nose-up) about mid-chord for z = z0 exp(i w t), theta = theta0 exp(i w t),
    z up (thesis eqs. 1.45-1.46 written with b = B/2), complex amplitudes."""
    b = B / 2
    C = theodorsen_function(omega * b / U)
    dz, ddz, dtheta, ddtheta = 1j * omega * z0, -(omega**2) * z0, 1j * omega * theta0, -(omega**2) * theta0
    circulatory = 2 * np.pi * rho * U * b * C * (-dz + U * theta0 + b * dtheta / 2)
    lift = np.pi * rho * b**2 * (-ddz + U * dtheta) + circulatory
    inertia = -np.pi * rho * b**4 * ddtheta / 8 if moment_apparent_inertia else 0.0
    moment = -np.pi * rho * b**3 * U * dtheta / 2 + inertia + b / 2 * circulatory
    return lift, moment


@pytest.mark.parametrize("v_star", [0.7, 2.0, 6.5, 20.0])
@pytest.mark.parametrize("moment_apparent_inertia", [True, False])
def test_flat_plate_derivatives_rebuild_theodorsen_forces(v_star, moment_apparent_inertia):
    B, U, rho = 31.0, 40.0, 1.22
    f = U / (v_star * B)
    omega, K = 2 * np.pi * f, 2 * np.pi / v_star
    z0, theta0 = 0.3 - 0.2j, 0.01 + 0.02j
    lift, moment = _theodorsen_forces(z0, theta0, omega, U, B, rho, moment_apparent_inertia)

    plate = TheodorsenFlatPlate(moment_apparent_inertia=moment_apparent_inertia)
    d = {name: value[0] for name, value in _columns(plate.values(v_star)).items()}
    q = 0.5 * rho * U**2
    dz, dtheta = 1j * omega * z0, 1j * omega * theta0
    # PoliMi forms, thesis eqs. 1.37-1.38 (no lateral motion).
    polimi_lift = q * B * (-d["h1"] * dz / U - d["h2"] * B * dtheta / U + d["h3"] * theta0
                           + d["h4"] * np.pi / 2 * K**2 * z0 / B)  # fmt: skip
    polimi_moment = q * B**2 * (-d["a1"] * dz / U - d["a2"] * B * dtheta / U + d["a3"] * theta0
                                + d["a4"] * np.pi / 2 * K**2 * z0 / B)  # fmt: skip
    np.testing.assert_allclose(polimi_lift, lift, rtol=1e-12)
    np.testing.assert_allclose(polimi_moment, moment, rtol=1e-12)

    # The same through the one assembly the solvers use: F = -(K_aero + i omega R_aero) q0.
    static = StaticCoefficients.linear(B=B, CD=0, CL=0, CM=0, KD=0, KL=2 * np.pi, KM=np.pi / 2,
                                       drag_reference=B, lift_reference=B, moment_reference=B)  # fmt: skip
    deck = DeckAerodynamics(B, 4.0, rho, static, plate, UnitAdmittance())
    m = section_matrices(deck, U, f)
    forces = -(m.K_aero[0] + 1j * omega * m.R_aero[0]) @ np.array([0.0, z0, theta0])
    np.testing.assert_allclose(forces, [0.0, lift, moment], rtol=1e-12, atol=1e-9 * abs(lift))


def test_flat_plate_rejects_a_non_bool_switch():
    with pytest.raises(TypeError, match="moment_apparent_inertia"):
        TheodorsenFlatPlate(moment_apparent_inertia="no")
