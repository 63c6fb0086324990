"""Weighted linear least squares of the rheological fit's entries for given lags, all entries at once, and the
Jacobian of their residuals with respect to the lags (variable projection; Golub & Pereyra, SIAM J. Numer. Anal.
1973; Golub & Pereyra, Inverse Problems 2003).

Every entry of ``Qn`` is fitted on the same rational basis (:func:`aero.rational.rational_basis`), its real rows and
imaginary rows weighted by the weights of the two derivatives it holds: a stack of small dense problems
``min |A_e c_e - t_e|`` that share their shape. Each is solved by a Householder QR of its design (batched), which is
as accurate as a singular-value solve while the design has full column rank (the fit's weighted designs have
condition numbers below 1e7, far from the 1e13 where a singular-value solve would truncate), and invariant to the
scaling of the columns. The added-mass column is ordered last, so that the optimum with it held at zero (the bound
of a diagonal entry, :func:`solve_entries`) is the leading block of the same factorisation.
"""
from dataclasses import dataclass

import numpy as np

MASS = 2
"""Column of the added mass ``A2`` in the basis of :func:`aero.rational.rational_basis`."""
LAG_COLUMNS = 3
"""First column of the lag terms ``iK / (iK + d_j)`` in that basis."""


def lag_basis_derivative(K, lags):
    """Derivative of the lag columns of :func:`aero.rational.rational_basis` with respect to ``ln d_j``.

    Parameters
    ----------
    K : (n_K,) array [-]
        Reduced circular frequencies.
    lags : (n_L,) array [-]
        Reduced lag coefficients ``d_j > 0``.

    Returns
    -------
    real, imag : (n_K, n_L) arrays
        ``d/d(ln d) K^2 / (K^2 + d^2) = -2 K^2 d^2 / (K^2 + d^2)^2`` and
        ``d/d(ln d) K d / (K^2 + d^2) = K d (K^2 - d^2) / (K^2 + d^2)^2``.
    """
    K = np.asarray(K, dtype=float)[:, None]
    d = np.asarray(lags, dtype=float)[None, :]
    denominator = (K**2 + d**2) ** 2
    return -2.0 * K**2 * d**2 / denominator, K * d * (K**2 - d**2) / denominator


def entry_designs(real, imag, weight_real, weight_imag):
    """Weighted designs of the entries: real rows over imaginary rows.

    Parameters
    ----------
    real, imag : (n_K, n_b) arrays
        The basis (or its derivative) at the sampled K.
    weight_real, weight_imag : (n_K, n_e) arrays
        Per entry, the weights of the derivative in its real part and of the one in its imaginary part.

    Returns
    -------
    (n_e, 2 n_K, n_b) array
    """
    return np.concatenate([weight_real.T[:, :, None] * real[None], weight_imag.T[:, :, None] * imag[None]], axis=1)


@dataclass(frozen=True)
class EntrySolution:
    """The entries' least-squares optima for given lags and what their Jacobian needs (:func:`solve_entries`).

    Parameters
    ----------
    coefficients : (n_e, n_b) array
        Per entry, the optimum in basis order (the added mass exactly 0 where its bound is active).
    residuals : (n_e, 2 n_m) array
        ``A_e c_e - t_e``.
    q : (n_e, 2 n_m, n_b) array
        Orthonormal basis of each entry's active columns, the added mass last (its column zero where it is held).
    r : (n_e, n_b, n_b) array
        The triangular factor of the active columns in that order (a unit row and column for a held added mass).
    """

    coefficients: np.ndarray
    residuals: np.ndarray
    q: np.ndarray
    r: np.ndarray


def _mass_last(n_basis):
    order = np.r_[[b for b in range(n_basis) if b != MASS], MASS]
    return order, np.argsort(order)


def solve_entries(design, target, bounded) -> EntrySolution:
    """Least squares per entry, with the added mass ``A2 <= 0`` on the bounded ones.

    Parameters
    ----------
    design : (n_e, n_m, n_b) array
        Per entry, the weighted design in basis order (column :data:`MASS` the added mass).
    target : (n_e, n_m) array
    bounded : (n_e,) bool array
        Entries whose added mass is bounded above by 0 (the diagonal of ``Qn``, :mod:`aero.rheological`).

    Returns
    -------
    EntrySolution

    Notes
    -----
    With one bounded unknown the bounded optimum is the free one or, when that violates the bound, the optimum
    with it at 0: with the added mass ordered last, the leading ``n_b - 1`` rows and columns of the QR factor and of
    ``Q^T t`` are the factorisation of the design without it.
    """
    order, inverse = _mass_last(design.shape[2])
    q, r = np.linalg.qr(design[:, :, order])
    projected = np.einsum("emb,em->eb", q, target)
    solution = np.linalg.solve(r, projected[:, :, None])[:, :, 0]
    held = np.asarray(bounded, dtype=bool) & (solution[:, -1] > 0.0)
    if held.any():
        r, q, projected = r.copy(), q.copy(), projected.copy()
        r[held, -1, :] = 0.0
        r[held, :, -1] = 0.0
        r[held, -1, -1] = 1.0
        q[held, :, -1] = 0.0
        projected[held, -1] = 0.0
        solution = np.linalg.solve(r, projected[:, :, None])[:, :, 0]
    coefficients = solution[:, inverse]
    residuals = np.einsum("emb,eb->em", design, coefficients) - target
    return EntrySolution(coefficients, residuals, q, r)


def residual_jacobian(solution: EntrySolution, design_derivative) -> np.ndarray:
    """Jacobian of the stacked residuals ``A_e c_e(d) - t_e`` with respect to ``ln d_j``, the coefficients
    eliminated (variable projection, Golub & Pereyra's exact form).

    Parameters
    ----------
    solution : EntrySolution
        At the lags ``d``.
    design_derivative : (n_e, n_m, n_L) array
        Per entry, the derivative of the lag column ``LAG_COLUMNS + j`` of its design with respect to ``ln d_j``
        (:func:`entry_designs` of :func:`lag_basis_derivative`); the other columns do not depend on the lags.

    Returns
    -------
    (n_e n_m, n_L) array
        Rows in the order of ``solution.residuals.ravel()``.

    Notes
    -----
    With ``P`` the projector on an entry's active columns, ``A^+ = R^-1 Q^T`` and ``r = A c - t = -(I - P) t``, the
    derivative of the residual along ``dA`` is ``(I - P) dA c - (A^+)^T dA^T r``. ``dA_j`` has only the column
    ``LAG_COLUMNS + j``, ``g_j``: its first term is ``(I - P) g_j c_{LAG_COLUMNS + j}``, its second
    ``Q R^-T e_j (g_j . r)``, ``e_j`` that column's unit vector in the factor's order.
    """
    q, r = solution.q, solution.r
    n_lags = design_derivative.shape[2]
    lag_coefficients = solution.coefficients[:, LAG_COLUMNS:]
    moved = design_derivative * lag_coefficients[:, None, :]
    first = moved - q @ (np.swapaxes(q, 1, 2) @ moved)
    # The lag columns sit at LAG_COLUMNS - 1 ... in the factor's order (the added mass moved behind them).
    unit = np.zeros((r.shape[0], r.shape[1], n_lags))
    unit[:, LAG_COLUMNS - 1:LAG_COLUMNS - 1 + n_lags, :] = np.eye(n_lags)
    along = np.einsum("emj,em->ej", design_derivative, solution.residuals)
    second = q @ (np.linalg.solve(np.swapaxes(r, 1, 2), unit) * along[:, None, :])
    return (first - second).reshape(-1, n_lags)
