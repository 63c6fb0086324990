"""Rheological fit against Theodorsen's flat plate (aero.theodorsen), and the time-domain force of the fitted model
for harmonic motion against the frequency-domain self-excited force of aero.deck.section_matrices."""
import numpy as np
import pytest

from aero.deck import section_matrices
from aero.notation import POLIMI_NAMES
from structure.dofs import DOFS

from timedomain.rheological import RheologicalFit, fit_rheological, self_excited_forces

U = 30.0


def frequency_domain_Q(deck, f):
    matrices = section_matrices(deck, U, f)
    return -(matrices.K_aero + 2j * np.pi * np.asarray(f)[:, None, None] * matrices.R_aero)


def test_fit_reproduces_theodorsen_within_two_percent(theodorsen_deck):
    fit = fit_rheological(theodorsen_deck, U, (1.0, 30.0), n_lags=3)
    assert set(fit.errors) == set(POLIMI_NAMES)
    assert fit.max_error < 0.02, fit.errors
    assert np.all(fit.lags > 0)
    # Independently of the fit's own error measure: the fitted Q on a grid finer than the fitting one, entry by
    # entry against section_matrices, relative to each entry's largest magnitude over the range.
    v_star = np.geomspace(1.0, 30.0, 301)
    f = U / (v_star * theodorsen_deck.B)
    target = frequency_domain_Q(theodorsen_deck, f)
    fitted = fit.transfer(U, f)
    for row in (1, 2):
        for col in (1, 2):
            for part in (np.real, np.imag):
                scale = np.abs(part(target[:, row, col])).max()
                error = np.abs(part(fitted[:, row, col]) - part(target[:, row, col])).max() / scale
                assert error < 0.02, (DOFS[row], DOFS[col], part.__name__, error)


def test_unstable_lags_are_refused():
    with pytest.raises(ValueError, match="unstable poles|d_j > 0"):
        RheologicalFit(np.array([-0.1]), np.zeros((4, 3, 3)), (1, 30), {}, 31.0, 1.22)


def test_harmonic_motion_force_matches_the_frequency_domain_force(theodorsen_deck):
    """Vertical and torsional harmonic motion at 0.2 Hz (V* = 4.8); once the lag transients have died (poles at
    -(U/B) d_j, the slowest about 0.16 1/s), the force equals Re(Q(omega) q0 exp(i omega t)) to the fit's error."""
    fit = fit_rheological(theodorsen_deck, U, (1.0, 30.0), n_lags=3)
    f0, dt = 0.2, 0.02
    t = np.arange(0, 200.0, dt)
    omega = 2 * np.pi * f0
    q0 = np.array([0.0, 0.5, 0.01])  # z = 0.5 m, theta = 0.01 rad
    phase = np.exp(1j * omega * t)
    displacement = np.real(np.outer(phase, q0))
    velocity = np.real(np.outer(1j * omega * phase, q0))
    acceleration = np.real(np.outer(-omega**2 * phase, q0))
    forces = self_excited_forces(fit, U, dt, displacement, velocity, acceleration)
    expected = np.real(np.outer(phase, frequency_domain_Q(theodorsen_deck, [f0])[0] @ q0))
    late = t > 150.0
    for row in (1, 2):
        amplitude = np.abs(expected[late, row]).max()
        assert np.abs(forces[late, row] - expected[late, row]).max() < 0.01 * amplitude
    np.testing.assert_allclose(self_excited_forces(fit, U, dt, displacement[:50], velocity[:50],
                                                   acceleration[:50], jit=False), forces[:50], rtol=1e-12,
                               atol=1e-9)
