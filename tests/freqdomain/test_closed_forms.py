"""Closed forms: single-DOF oscillator under white noise, FRF algebra, the dry structure, the linear static problem.

Convention of the white-noise closed form (docs/methods.md, "Verification theory"): for ``m x'' + c x' + k x = F`` with
F white of two-sided PSD S0 per rad/s, ``sigma_x^2 = pi S0 / (k c) = pi S0 / (2 zeta m^2 omega_n^3)``; the project's
one-sided PSD per Hz is ``G0 = 4 pi S0``.
"""
import dataclasses

import numpy as np
import pytest

from buffet.aero.admittance import DavenportAdmittance
from buffet.aero.deck import DeckAerodynamics
from buffet.aero.static import StaticCoefficients
from buffet.aero.theodorsen import TheodorsenFlatPlate
from buffet.freqdomain import (TorsionalDivergenceError, frequency_response, impedance, in_wind_modes, resonance_grid,
                        static_equilibrium, variance)
from buffet.structure.grids import wind_grid
from buffet.structure.section import SectionModel

MASS = 22740.0          # [kg/m]
FREQUENCY = 0.1         # [Hz]


def white_noise_variance(G0, zeta, m=MASS, f_n=FREQUENCY):
    """sigma^2 = pi S0 / (2 zeta m^2 omega^3) with S0 = G0 / (4 pi)."""
    return np.pi * (G0 / (4 * np.pi)) / (2 * zeta * m**2 * (2 * np.pi * f_n) ** 3)


@pytest.mark.parametrize("zeta", [0.001, 0.003, 0.01, 0.05])
def test_white_noise_variance_on_the_resonance_grid_converges_to_a_tenth_of_a_percent(zeta):
    G0 = 1.0e6  # [N^2/m^2/Hz]
    k = MASS * (2 * np.pi * FREQUENCY) ** 2
    c = 2 * zeta * 2 * np.pi * FREQUENCY * MASS
    f = resonance_grid(1e-4, 50.0, [FREQUENCY], [zeta])
    H = frequency_response(f, [MASS], [c], [k])[:, 0, 0]
    computed = variance(f, G0 * np.abs(H) ** 2)
    assert computed == pytest.approx(white_noise_variance(G0, zeta), rel=1e-3)


def test_frf_is_the_inverse_of_the_impedance_of_eq_1_63():
    rng = np.random.default_rng(1)
    f = np.linspace(0.01, 1.0, 7)
    M, C, K = np.diag([2.0, 3.0]), np.diag([0.1, 0.2]), np.diag([5.0, 40.0])
    K_ae = rng.normal(size=(7, 2, 2))
    R_ae = rng.normal(size=(7, 2, 2))
    Z = impedance(f, M, C, K, K_ae, R_ae)
    omega = 2 * np.pi * f[:, None, None]
    assert np.allclose(Z, -omega**2 * M + 1j * omega * (C + R_ae) + K + K_ae)
    assert np.allclose(Z @ frequency_response(f, M, C, K, K_ae, R_ae), np.eye(2))


def _flat_plate():
    section = SectionModel(("z", "theta"), [MASS, 2.47e6], [0.1, 0.278], [0.003, 0.02])
    model = section.as_modal()
    static = StaticCoefficients.linear(B=31.0, CD=0.0, CL=0.0, CM=0.0, KD=0.0, KL=2 * np.pi, KM=np.pi / 2,
                                       drag_reference=31.0, lift_reference=31.0, moment_reference=31.0)
    deck = DeckAerodynamics(B=31.0, D=4.0, air_density=1.22, static=static, derivatives=TheodorsenFlatPlate(),
                            admittance=DavenportAdmittance())
    return model, wind_grid(model), deck


def test_without_wind_the_modes_are_the_dry_modes():
    """At U = 0, and through the p-k iteration at 20 m/s in air of negligible density (the flat plate's apparent
    mass does not vanish as U -> 0, so a vanishing speed alone is not 'no wind')."""
    model, grid, deck = _flat_plate()
    still = in_wind_modes(model, grid, deck, [0.0])
    thin_air = in_wind_modes(model, grid, dataclasses.replace(deck, air_density=1e-12), [20.0])
    for modes in (still, thin_air):
        assert np.allclose(np.abs(modes.eigenvalue[0]) / (2 * np.pi), model.frequency_Hz, rtol=1e-6)
        assert np.allclose(modes.damping_ratio[0], model.damping_ratio, rtol=1e-4)


def _torsion_section(CM=0.028, KM=1.17, CL=0.067, KL=4.37):
    section = SectionModel(("z", "theta"), [MASS, 2.47e6], [0.1, 0.278], [0.003, 0.003])
    model = section.as_modal()
    static = StaticCoefficients.linear(B=31.0, CD=0.6, CL=CL, CM=CM, KD=2.0, KL=KL, KM=KM,
                                       drag_reference=4.0, lift_reference=31.0, moment_reference=31.0)
    deck = DeckAerodynamics(B=31.0, D=4.0, air_density=1.22, static=static, derivatives=TheodorsenFlatPlate(),
                            admittance=DavenportAdmittance())
    return section, model, wind_grid(model), deck


def test_linear_static_problem_has_the_closed_form_rotation():
    section, model, grid, deck = _torsion_section()
    U = 40.0
    q = 0.5 * 1.22 * U**2
    k_z, k_theta = section.stiffness
    theta_0 = q * 31.0**2 * 0.028 / (k_theta - q * 31.0**2 * 1.17)
    z_0 = q * 31.0 * (0.067 + 4.37 * theta_0) / k_z
    result = static_equilibrium(model, grid, deck, U)
    assert result.node_rotation[0] == pytest.approx(theta_0, rel=1e-9)
    assert result.modal_displacement == pytest.approx([z_0, theta_0], rel=1e-9)
    assert result.residual <= 1e-10 and result.iterations >= 1


def test_torsional_divergence_is_an_error_naming_the_speed():
    section, model, grid, deck = _torsion_section()
    U_divergence = np.sqrt(section.stiffness[1] / (0.5 * 1.22 * 31.0**2 * 1.17))
    static_equilibrium(model, grid, deck, 0.99 * U_divergence)
    with pytest.raises(TorsionalDivergenceError, match=f"U = {1.01 * U_divergence:.3f} m/s"):
        static_equilibrium(model, grid, deck, 1.01 * U_divergence)
