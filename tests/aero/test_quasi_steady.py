"""Quasi-steady theory: the matrices of eqs. 1.33-1.35 against a numerical linearisation of the nonlinear
quasi-steady forces, and the QSTC derivatives put through the general assembly."""

import numpy as np
import pytest

from buffet.aero.admittance import UnitAdmittance
from buffet.aero.deck import DeckAerodynamics, section_matrices
from buffet.aero.derivatives import POLIMI_NAMES
from buffet.aero.quasi_steady import QuasiSteadyDerivatives, b1_from_derivatives, quasi_steady_matrices
from buffet.aero.static import StaticCoefficients

B, D, RHO, U = 31.0, 4.0, 1.22, 37.0
B1 = (4.0, -7.5, 2.5)  # [m] (B1y, B1z, B1theta), arbitrary to exercise every term


def _static():
    return StaticCoefficients.linear(B=B, CD=0.59675, CL=0.067, CM=0.028, KD=2.0925, KL=4.37, KM=1.17,
                                     drag_reference=D, lift_reference=B, moment_reference=B)  # fmt: skip


def _nonlinear_forces(state, static):
    """Quasi-steady forces (thesis eqs. 1.17-1.19 in the project's axes: drag along the relative wind, lift normal
    to it, z up), state = (y, z, theta, y', z', theta', u, w). Returns (F_y, F_z, M) per unit length."""
    _, _, theta, dy, dz, dtheta, u, w = state
    forces = []
    for row, b1 in enumerate(B1):
        along, across = U + u - dy, w - dz - b1 * dtheta
        psi = np.arctan2(across, along)
        c = static.at(theta + psi)
        q = 0.5 * RHO * (along**2 + across**2)
        forces.append(
            [q * B * (c.CD * np.cos(psi) - c.CL * np.sin(psi)),
             q * B * (c.CD * np.sin(psi) + c.CL * np.cos(psi)),
             q * B**2 * c.CM][row]
        )  # fmt: skip
    return np.array(forces)


def test_quasi_steady_matrices_are_the_linearisation_of_the_quasi_steady_forces():
    static = _static()
    step = 1e-6
    jacobian = np.empty((3, 8))
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = step
        jacobian[:, j] = (_nonlinear_forces(dx, static) - _nonlinear_forces(-dx, static)) / (2 * step)
    m = quasi_steady_matrices(static.at(0.0), B=B, air_density=RHO, U=U, B1=B1)
    for name, expected, columns in (("K", -m.K_aero, slice(0, 3)), ("R", -m.R_aero, slice(3, 6)),
                                    ("A_m", m.A_m, slice(6, 8))):  # fmt: skip
        scale = np.abs(expected).max()
        np.testing.assert_allclose(jacobian[:, columns], expected, rtol=1e-6, atol=1e-8 * scale, err_msg=name)


@pytest.mark.parametrize("alpha", [0.0, 0.02])
def test_qstc_derivatives_through_section_matrices_give_the_qst_matrices(alpha):
    static = _static()
    derivatives = QuasiSteadyDerivatives(static, *B1)
    deck = DeckAerodynamics(B, D, RHO, static, derivatives, UnitAdmittance())
    f = np.array([0.01, 0.1, 0.3, 2.0])
    assembled = section_matrices(deck, U, f, alpha=alpha)
    expected = quasi_steady_matrices(static.at(alpha), B=B, air_density=RHO, U=U, B1=B1)
    for got, want in zip(assembled, expected):
        np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=1e-14, atol=1e-12 * np.abs(want).max())


def test_b1_from_derivatives_recovers_the_qstc_lengths():
    derivatives = QuasiSteadyDerivatives(_static(), *B1)
    assert b1_from_derivatives(derivatives, 50.0, B=B) == pytest.approx(B1, rel=1e-14)


def test_b1_needs_nonzero_damping_derivatives():
    class Coupled:  # p2 without p1: no length satisfies eq. 1.41
        def values(self, reduced_velocity, alpha=0.0):
            row = np.zeros((np.size(reduced_velocity), 18))
            row[:, POLIMI_NAMES.index("p2")] = 1.0
            return row

    with pytest.raises(ValueError, match="needs p1 != 0"):
        b1_from_derivatives(Coupled(), 50.0, B=B)


def test_b1_of_a_force_the_section_lacks_is_zero():
    flat = StaticCoefficients.linear(B=B, CD=0, CL=0, CM=0, KD=0, KL=2 * np.pi, KM=np.pi / 2,
                                     drag_reference=B, lift_reference=B, moment_reference=B)  # fmt: skip
    B1y, B1z, B1theta = b1_from_derivatives(QuasiSteadyDerivatives(flat, 0.0, B / 4, B / 2), 50.0, B=B)
    assert B1y == 0.0 and (B1z, B1theta) == pytest.approx((B / 4, B / 2), rel=1e-14)
