"""Levenberg-Marquardt for small nonlinear least-squares problems under linear inequality constraints, given the
Jacobian (Madsen, Nielsen & Tingleff, *Methods for non-linear least squares problems*, 2nd ed., DTU 2004, algorithm
3.16 and its damping update, eq. 3.14; the constraints by an active set, the step in the null space of the active
ones and cut where it meets another, as in feasible-direction methods: Nocedal & Wright, *Numerical Optimization*,
2nd ed., 2006, section 16.5).

The rheological fit's lags (:mod:`aero.rheological`) are a handful of unknowns whose residuals and exact Jacobian
come from one factorisation (:mod:`aero._rational_lstsq`): a dense step of the size of the unknowns, solved through
the QR factor of the Jacobian (never its normal matrix), is all an iteration needs.
"""
from dataclasses import dataclass

import numpy as np

_INITIAL_DAMPING = 1e-3
"""tau of Madsen et al.: the first damping is tau times the largest diagonal entry of J^T J."""
_ACTIVE = 1e-12
"""A constraint ``c x <= d`` counts as met with equality within this (times ``1 + |d|``)."""


@dataclass(frozen=True)
class LeastSquaresResult:
    """Result of :func:`constrained_least_squares`.

    Parameters
    ----------
    x : (n,) array
        The unknowns found, within the constraints.
    cost : float
        ``|r(x)|^2 / 2``.
    nfev : int
        Residual evaluations made.
    """

    x: np.ndarray
    cost: float
    nfev: int


def constrained_least_squares(residuals, jacobian, x0, constraints, limits, *, max_nfev, xtol=1e-6, ftol=1e-6,
                              gtol=1e-10) -> LeastSquaresResult:
    """Minimise ``|r(x)|^2 / 2`` subject to ``constraints @ x <= limits``.

    Parameters
    ----------
    residuals : callable x -> (m,) array
    jacobian : callable x -> (m, n) array
        ``dr / dx`` at x (called after ``residuals`` at the same x).
    x0 : (n,) array
        Start, which must meet the constraints.
    constraints : (n_c, n) array
        Rows ``c_i`` of the constraints ``c_i x <= d_i`` (a bound is a row of the identity or its negative).
    limits : (n_c,) array
        ``d_i``.
    max_nfev : int
        Largest number of residual evaluations.
    xtol : float
        Stop when the undamped (Gauss-Newton) step in the free directions is shorter than ``xtol (xtol + |x|)``.
    ftol : float
        Stop when that step would lower the linearised cost by at most ``ftol`` times the cost. (A damped step's
        shortness or small gain far from the minimum, where the damping is still large, does not stop it.)
    gtol : float
        Stop when the gradient in the free directions is at most ``gtol`` times the cost.

    Returns
    -------
    LeastSquaresResult

    Raises
    ------
    ValueError
        For a start that violates a constraint.

    Notes
    -----
    A constraint met with equality whose row the steepest descent ``-g`` points out of, or the step would cross, is
    active: the step lies in the null space ``Z`` of the active rows, ``h = Z z`` with ``min |J Z z + r|^2 + mu |z|^2``, solved as a
    least-squares problem on ``[R; sqrt(mu) I]`` with ``[J Z, r] = Q [R, Q^T r]``. The step is cut where it meets
    the first inactive constraint. The gain ratio compares the actual decrease with the linear model's for the step
    taken; the damping ``mu`` falls by ``max(1/3, 1 - (2 rho - 1)^3)`` after a step accepted with ratio ``rho`` and
    doubles (then quadruples, ...) after each rejected one.
    """
    C, d = np.asarray(constraints, dtype=float), np.asarray(limits, dtype=float)
    x = np.asarray(x0, dtype=float).copy()
    tolerance = _ACTIVE * (1.0 + np.abs(d))
    if np.any(C @ x > d + tolerance):
        raise ValueError(f"x0: violates constraints {np.flatnonzero(C @ x > d + tolerance).tolist()}")
    r = residuals(x)
    cost = 0.5 * r @ r
    nfev = 1
    J = jacobian(x)
    mu, growth = None, 2.0
    while nfev < max_nfev:
        gradient = J.T @ r
        met = C @ x >= d - tolerance
        active = met & (C @ gradient < 0)
        while True:
            Z = _null_space(C[active], x.size)
            if Z.shape[1] == 0:
                break
            # The QR factor of [J Z, r] holds R and Q^T r: the steps never form J^T J. (Zero rows below a short J
            # keep the factor square; they change neither R nor Q^T r.)
            stacked = np.column_stack([J @ Z, r])
            stacked = np.vstack([stacked, np.zeros((max(0, stacked.shape[1] - stacked.shape[0]), stacked.shape[1]))])
            factor = np.linalg.qr(stacked, mode="r")
            R, projected = factor[:-1, :-1], factor[:-1, -1]
            if mu is None:
                mu = _INITIAL_DAMPING * np.max(np.sum(R * R, axis=0))
            z = np.linalg.lstsq(np.vstack([R, np.sqrt(mu) * np.eye(R.shape[1])]),
                                np.concatenate([-projected, np.zeros(R.shape[1])]), rcond=None)[0]
            # A constraint met with equality that the step would cross joins the active set.
            blocking = met & ~active & (C @ (Z @ z) > 0)
            if not blocking.any():
                break
            active |= blocking
        if Z.shape[1] == 0 or np.abs(Z.T @ gradient).max() <= gtol * cost:
            break
        # Convergence is judged on the undamped (Gauss-Newton) step: a damped step is short and gains little far
        # from the minimum too, where the damping is still large.
        if 0.5 * projected @ projected <= ftol * cost:
            break
        if np.linalg.norm(np.linalg.lstsq(R, -projected, rcond=None)[0]) <= xtol * (xtol + np.linalg.norm(x)):
            break
        step = _cut(Z @ z, x, C, d, active)
        trial = x + step
        if np.array_equal(trial, x):
            break  # the damping has shrunk the step below the resolution of x
        trial_r = residuals(trial)
        nfev += 1
        trial_cost = 0.5 * trial_r @ trial_r
        Jh = J @ step
        predicted = -(gradient @ step + 0.5 * Jh @ Jh)
        rho = (cost - trial_cost) / predicted if predicted > 0 else -1.0
        if rho > 0:
            x, r, cost = trial, trial_r, trial_cost
            J = jacobian(x)
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            growth = 2.0
        else:
            mu *= growth
            growth *= 2.0
    return LeastSquaresResult(x, float(cost), nfev)


def _null_space(rows, n):
    """Orthonormal basis (n, n - rank) of the vectors orthogonal to ``rows``."""
    if rows.shape[0] == 0:
        return np.eye(n)
    _, s, vt = np.linalg.svd(rows)
    rank = int(np.sum(s > 1e-12 * s[0]))
    return vt[rank:].T


def _cut(step, x, C, d, active):
    """The step shortened to where it meets the first inactive constraint it would cross."""
    rate = C[~active] @ step
    room = np.maximum(d[~active] - C[~active] @ x, 0.0)
    crossing = rate > 0
    fraction = min(1.0, np.min(room[crossing] / rate[crossing], initial=1.0))
    return fraction * step
