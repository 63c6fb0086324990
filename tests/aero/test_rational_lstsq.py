"""The rheological fit's batched least squares against one singular-value solve per entry, a known rational function
recovered, and the variable-projection Jacobian against finite differences."""
import numpy as np
import pytest

from buffet.aero import rheological
from buffet.aero._rational_lstsq import MASS, entry_designs, lag_basis_derivative, residual_jacobian, solve_entries
from buffet.aero.rational import rational_basis

K = np.geomspace(0.05, 40.0, 80)
LAGS = np.array([0.08, 0.4, 1.1, 3.0])
BOUNDED = np.arange(9) % 4 == 0  # the diagonal of a row-major 3 x 3


def _problem(seed):
    rng = np.random.default_rng(seed)
    w_real, w_imag = rng.uniform(0.2, 5.0, (2, K.size, 9)) / (1.0 + K[:, None] ** 2)
    design = entry_designs(*rational_basis(K, LAGS), w_real, w_imag)
    target = rng.normal(size=(9, 2 * K.size)) * np.concatenate([w_real.T, w_imag.T], axis=1)
    return design, target, (w_real, w_imag)


def _reference(design, target, bounded):
    """np.linalg.lstsq per entry; where a bounded entry's added mass comes out positive, again without it."""
    solutions = []
    for a, t, bound in zip(design, target, bounded):
        solution = np.linalg.lstsq(a, t, rcond=None)[0]
        if bound and solution[MASS] > 0:
            free = np.arange(a.shape[1]) != MASS
            solution = np.zeros(a.shape[1])
            solution[free] = np.linalg.lstsq(a[:, free], t, rcond=None)[0]
        solutions.append(solution)
    return np.array(solutions)


@pytest.mark.parametrize("seed", range(4))
def test_batched_solve_equals_lstsq_per_entry(seed):
    design, target, _ = _problem(seed)
    # Push the diagonal entries' added mass both ways so that the bound is active on some and not on others.
    target[BOUNDED] += np.array([30.0, -30.0, 30.0])[:, None] * design[BOUNDED][:, :, MASS]
    solution = solve_entries(design, target, BOUNDED)
    reference = _reference(design, target, BOUNDED)
    free_mass = np.array([np.linalg.lstsq(a, t, rcond=None)[0][MASS] for a, t in zip(design, target)])
    assert free_mass[0] > 0 and free_mass[4] < 0  # both branches exercised
    cond = max(np.linalg.cond(a) for a in design)
    scale = np.abs(reference).max(axis=1, keepdims=True)
    np.testing.assert_allclose(solution.coefficients, reference, rtol=0, atol=100 * cond * 1e-16 * scale.max())
    assert np.all(solution.coefficients[BOUNDED, MASS] <= 0.0)
    np.testing.assert_allclose(solution.residuals, np.einsum("emb,eb->em", design, reference) - target,
                               rtol=0, atol=1e-10 * np.abs(target).max())


def test_known_rational_function_recovered():
    rng = np.random.default_rng(7)
    coefficients = rng.normal(size=(9, 3 + LAGS.size))
    coefficients[BOUNDED, MASS] = -np.abs(coefficients[BOUNDED, MASS])
    design, _, _ = _problem(1)
    target = np.einsum("emb,eb->em", design, coefficients)
    solution = solve_entries(design, target, BOUNDED)
    np.testing.assert_allclose(solution.coefficients, coefficients, rtol=0, atol=1e-9)
    assert np.abs(solution.residuals).max() < 1e-12 * np.abs(target).max()


@pytest.mark.parametrize("push", [0.0, 30.0])
def test_jacobian_equals_finite_differences(push):
    """Central differences in ln d_j: truncation error O(h^2) times the third derivative, rounding O(eps / h)."""
    _, target, (w_real, w_imag) = _problem(3)

    def solved(log_lags):
        design = entry_designs(*rational_basis(K, np.exp(log_lags)), w_real, w_imag)
        return design, solve_entries(design, target + push * design[:, :, MASS] * BOUNDED[:, None], BOUNDED)

    log_lags = np.log(LAGS)
    _, solution = solved(log_lags)
    if push:
        assert np.all(solution.coefficients[BOUNDED, MASS] == 0.0)  # the bound is active: the reduced design's J
    derivative = entry_designs(*lag_basis_derivative(K, np.exp(log_lags)), w_real, w_imag)
    jacobian = residual_jacobian(solution, derivative)
    h = 1e-5
    numeric = np.empty_like(jacobian)
    for j in range(LAGS.size):
        step = np.zeros(LAGS.size)
        step[j] = h
        numeric[:, j] = (solved(log_lags + step)[1].residuals.ravel() -
                         solved(log_lags - step)[1].residuals.ravel()) / (2 * h)
    np.testing.assert_allclose(jacobian, numeric, rtol=0, atol=1e-8 * np.abs(numeric).max())


def test_basis_derivative_equals_finite_differences():
    h = 1e-6
    real, imag = lag_basis_derivative(K, LAGS)
    up, down = rational_basis(K, LAGS * np.exp(h)), rational_basis(K, LAGS * np.exp(-h))
    np.testing.assert_allclose(real, (up[0] - down[0])[:, 3:] / (2 * h), rtol=0, atol=1e-8)
    np.testing.assert_allclose(imag, (up[1] - down[1])[:, 3:] / (2 * h), rtol=0, atol=1e-8)


def test_fit_jacobian_equals_finite_differences_of_its_residuals(theodorsen_deck, monkeypatch):
    """The Jacobian the fit hands to least_squares, in its own unknowns (ln d_1 and the log-gaps) and with the
    penalty row that holds the top lag below its bound, against central differences of the residuals it hands over:
    at the first start (penalty inactive) and past the bound (active)."""
    captured = []
    real = rheological.optimize.least_squares

    def capture(fun, x0, jac, bounds, **kwargs):
        captured.append((fun, jac, np.array(x0), bounds))
        return real(fun, x0, jac=jac, bounds=bounds, **kwargs)

    monkeypatch.setattr(rheological.optimize, "least_squares", capture)
    rheological.fit_rheological(theodorsen_deck, 30.0, (1.0, 30.0), n_lags=3)
    fun, jac, x0, (lower, upper) = captured[0]
    over = x0.copy()
    over[-1] += upper[0] - x0.sum() + 0.05  # ln d_n = sum(x) past log_high = upper[0]
    for x in (x0, over):
        h = 1e-6
        numeric = np.column_stack([(fun(x + h * e) - fun(x - h * e)) / (2 * h) for e in np.eye(x.size)])
        np.testing.assert_allclose(jac(x), numeric, rtol=0, atol=1e-6 * np.abs(numeric).max())
    assert np.abs(jac(over)[-1]).max() > 0 and not np.any(jac(x0)[-1])
