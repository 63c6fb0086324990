"""Rheological (rational-function) model of the self-excited forces (thesis 3.4.2; Diana et al., JWEIA 2008, 2010;
Roger 1977).

For harmonic motion the self-excited force per unit length is ``F = Q q`` with ``Q = -(K_aero + i omega R_aero)``
(:func:`aero.section_matrices`). Each entry, normalised by ``q_dyn B^p`` (``q_dyn = rho U^2 / 2``, ``p`` the number
of torsional indices of the entry: 0, 1 or 2) is a function of the reduced frequency ``K = omega B / U`` alone, and is
approximated by

    Qn(iK) = A0 + A1 (iK) + A2 (iK)^2 + sum_j A_{j+2} (iK) / (iK + d_j),    d_j > 0,

a spring, a damper, an added mass and Maxwell elements (a spring in series with a damper) whose lags ``d_j`` are
shared by every entry, so the time domain needs one set of lag states per motion. In time, with ``x_j`` the lag
state of the motion ``q``::

    x_j' = q' - (U / B) d_j x_j,    F = q_dyn B^p [A0 q + A1 (B/U) q' + A2 (B/U)^2 q'' + sum_j A_{j+2} x_j].

Real and imaginary parts: ``Re = A0 - K^2 A2 + sum A_{j+2} K^2 / (K^2 + d_j^2)``, ``Im = K A1 + sum A_{j+2} K d_j /
(K^2 + d_j^2)``. For fixed lags the A's follow from linear least squares (real rows over imaginary rows); the lags
start log-spread over the fitted K range and are refined by nonlinear least squares on ``log d`` (so they stay
positive), the A's eliminated at every step (variable projection).
"""
import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np
import scipy.optimize

from aero.deck import section_matrices
from aero.notation import POLIMI_NAMES
from structure.dofs import DOFS

# Each PoliMi derivative is one part of one entry of Q (aero/notation.py): family -> force row, index -> (motion
# column, part). Indices 1, 2, 5 multiply velocities (imaginary part), 3, 4, 6 displacements (real part).
_ROW_OF_FAMILY = {"p": "y", "h": "z", "a": "theta"}
_COLUMN_AND_PART_OF_INDEX = {1: ("z", "imag"), 2: ("theta", "imag"), 3: ("theta", "real"), 4: ("z", "real"),
                             5: ("y", "imag"), 6: ("y", "real")}
DERIVATIVE_ENTRIES = MappingProxyType({
    name: (DOFS.index(_ROW_OF_FAMILY[name[0]]), DOFS.index(_COLUMN_AND_PART_OF_INDEX[int(name[1])][0]),
           _COLUMN_AND_PART_OF_INDEX[int(name[1])][1])
    for name in POLIMI_NAMES
})
"""PoliMi derivative name -> (row, column, "real" or "imag") of the entry of Q it sits in (DOFS order)."""

THETA = DOFS.index("theta")
WIDTH_POWERS = np.array([[(row == THETA) + (col == THETA) for col in range(3)] for row in range(3)])
"""Power p of B in the normalisation ``q_dyn B^p`` of each entry of Q (rows forces, columns motions, DOFS order)."""


def rational_basis(K, lags):
    """Real and imaginary parts of the basis ``1, iK, (iK)^2, iK / (iK + d_j)``.

    Parameters
    ----------
    K : (n_K,) array [-]
        Reduced circular frequencies ``omega B / U``.
    lags : (n_L,) array [-]
        Reduced lag coefficients ``d_j``.

    Returns
    -------
    real, imag : (n_K, n_L + 3) arrays
    """
    K = np.asarray(K, dtype=float)[:, None]
    d = np.asarray(lags, dtype=float)[None, :]
    zeros = np.zeros_like(K)
    real = np.hstack([np.ones_like(K), zeros, -K**2, K**2 / (K**2 + d**2)])
    imag = np.hstack([zeros, K, zeros, K * d / (K**2 + d**2)])
    return real, imag


@dataclass(frozen=True)
class RheologicalFit:
    """Rational approximation of the normalised self-excited transfer matrix.

    Parameters
    ----------
    lags : (n_L,) array [-]
        Reduced lag coefficients ``d_j > 0``; the poles of the force model are ``-(U / B) d_j`` [1/s].
    coefficients : (n_L + 3, 3, 3) array [-]
        ``A0, A1, A2, A3, ...`` for each entry (rows forces, columns motions, DOFS order), normalised by
        ``q_dyn B^p`` (:data:`WIDTH_POWERS`).
    reduced_velocity_range : (2,) array [-]
        V* range of the fit; the model is trustworthy only inside it.
    errors : mapping str -> float
        Per PoliMi derivative: the largest deviation of the fitted derivative over the fitted V* range, divided by
        the derivative's largest magnitude there (0 for a derivative that is zero throughout).
    B : float [m]
        Deck width of the normalisation.
    air_density : float [kg/m^3]
        Air density of the normalisation.
    alpha : float [rad]
        Mean angle of attack of the derivatives fitted.
    notes : tuple of str
        Remarks on the fit (empty when there are none).
    """

    lags: np.ndarray
    coefficients: np.ndarray
    reduced_velocity_range: np.ndarray
    errors: Mapping[str, float]
    B: float
    air_density: float
    alpha: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self):
        lags = np.array(self.lags, dtype=float)
        if lags.ndim != 1 or not np.all(np.isfinite(lags)) or np.any(lags <= 0):
            raise ValueError(f"lags: expected finite reduced lags d_j > 0 (stable poles), got {lags.tolist()}")
        coefficients = np.array(self.coefficients, dtype=float)
        if coefficients.shape != (lags.size + 3, 3, 3) or not np.all(np.isfinite(coefficients)):
            raise ValueError(f"coefficients: expected finite values of shape ({lags.size + 3}, 3, 3), "
                             f"got shape {coefficients.shape}")
        unknown = sorted(set(self.errors) - set(POLIMI_NAMES))
        if unknown:
            raise ValueError(f"errors: unknown derivative names {unknown}; expected names from {POLIMI_NAMES}")
        for array in (lags, coefficients):
            array.setflags(write=False)
        object.__setattr__(self, "lags", lags)
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "reduced_velocity_range", np.array(self.reduced_velocity_range, dtype=float))
        object.__setattr__(self, "errors", MappingProxyType(dict(self.errors)))

    @property
    def n_lags(self) -> int:
        return self.lags.size

    @property
    def max_error(self) -> float:
        return max(self.errors.values(), default=0.0)

    def normalised_transfer(self, K) -> np.ndarray:
        """The fitted ``Qn(iK)``, (n_K, 3, 3) complex, normalised by ``q_dyn B^p``."""
        return evaluate_rational(K, self.lags, self.coefficients)

    def transfer(self, U, f) -> np.ndarray:
        """The fitted ``Q = -(K_aero + i omega R_aero)`` [N/m per m, ...], (n_f, 3, 3) complex, at speed U [m/s]
        and frequencies f [Hz]."""
        K = 2.0 * np.pi * np.asarray(f, dtype=float) * self.B / U
        return self.normalised_transfer(K) * dynamic_scale(U, self.B, self.air_density)[None]


def evaluate_rational(K, lags, coefficients) -> np.ndarray:
    """``sum_b basis_b(iK) A_b`` for the basis of :func:`rational_basis`, (n_K, 3, 3) complex."""
    real, imag = rational_basis(K, lags)
    return np.einsum("kb,bij->kij", real + 1j * imag, coefficients)


def dynamic_scale(U, B, air_density) -> np.ndarray:
    """``q_dyn B^p`` per entry, (3, 3) [N/m^2 times m^p], with ``q_dyn = air_density U^2 / 2``."""
    return 0.5 * air_density * U**2 * B**WIDTH_POWERS


def target_transfer(deck, U, K, alpha=0.0) -> np.ndarray:
    """Normalised ``Q = -(K_aero + i omega R_aero) / (q_dyn B^p)`` from :func:`aero.section_matrices`, (n_K, 3, 3)."""
    f = np.asarray(K, dtype=float) * U / (2.0 * np.pi * deck.B)
    matrices = section_matrices(deck, U, f, alpha)
    omega = 2.0 * np.pi * f
    Q = -(np.asarray(matrices.K_aero) + 1j * omega[:, None, None] * np.asarray(matrices.R_aero))
    return Q / dynamic_scale(U, deck.B, deck.air_density)[None]


def _derivative_factors(parts, derivatives, K):
    """``part = factor(K) * derivative`` for each derivative column, (n_K, 18). The factor is a monomial in K
    (aero/notation.py), so it is read off where both are well away from zero and interpolated in log-log
    elsewhere; NaN for a derivative that is zero throughout."""
    factors = np.full(derivatives.shape, np.nan)
    log_K = np.log(K)
    for column in range(derivatives.shape[1]):
        part, value = parts[:, column], derivatives[:, column]
        good = (np.abs(value) > 1e-6 * np.abs(value).max(initial=0.0)) & \
               (np.abs(part) > 1e-6 * np.abs(part).max(initial=0.0))
        if good.sum() < 2:
            continue
        ratio = part[good] / value[good]
        sign = np.sign(np.median(ratio))
        order = np.argsort(log_K[good])
        factors[:, column] = sign * np.exp(np.interp(log_K, log_K[good][order], np.log(np.abs(ratio))[order]))
    return factors


def _parts_by_derivative(Qn):
    """(n_K, 18): the part of Qn each PoliMi derivative sits in."""
    columns = []
    for name in POLIMI_NAMES:
        row, col, part = DERIVATIVE_ENTRIES[name]
        columns.append(Qn[:, row, col].real if part == "real" else Qn[:, row, col].imag)
    return np.stack(columns, axis=1)


def fit_rheological(deck, U, reduced_velocity_range=(1.0, 30.0), *, n_lags=3, alpha=0.0, n_points=80,
                    refine=True) -> RheologicalFit:
    """Fit the rheological model to the deck's flutter derivatives (tables or Theodorsen).

    Parameters
    ----------
    deck : aero.DeckAerodynamics
    U : float [m/s]
        Mean speed at which :func:`aero.section_matrices` is evaluated (the normalised transfer depends on K only
        when the derivatives depend on V* only, so U only fixes the frequencies sampled).
    reduced_velocity_range : (float, float) [-]
        V* range of the fit. Beyond a table's V* range the derivatives are held at the end values (as in the
        frequency domain), so the fit follows what the frequency-domain solver uses there.
    n_lags : int
        Number of Maxwell elements (lag terms), >= 0.
    alpha : float [rad]
        Mean angle of attack passed to the derivatives.
    n_points : int
        Reduced velocities sampled, log-spaced over the range.
    refine : bool
        Refine the lags by nonlinear least squares (otherwise keep the log-spread start).

    Returns
    -------
    RheologicalFit

    Raises
    ------
    ValueError
        For a bad range or count, or when the fitted lags are not finite and positive (unstable poles).
    """
    v_low, v_high = (float(v) for v in reduced_velocity_range)
    if not (np.isfinite(v_low) and np.isfinite(v_high) and 0 < v_low < v_high):
        raise ValueError(f"reduced_velocity_range: expected 0 < V*_low < V*_high, got {reduced_velocity_range!r}")
    if isinstance(n_lags, bool) or not isinstance(n_lags, (int, np.integer)) or n_lags < 0:
        raise ValueError(f"n_lags: expected an integer >= 0, got {n_lags!r}")
    if not (np.isfinite(U) and U > 0):
        raise ValueError(f"U: expected a mean speed > 0 [m/s], got {U!r}")
    if n_points < 2 * (n_lags + 3):
        raise ValueError(f"n_points: expected at least {2 * (n_lags + 3)} for {n_lags} lags, got {n_points}")
    reduced_velocity = np.geomspace(v_low, v_high, n_points)
    K = 2.0 * np.pi / reduced_velocity
    Qn = target_transfer(deck, U, K, alpha)
    derivatives = np.asarray(deck.derivatives.values(reduced_velocity, alpha), dtype=float)
    parts = _parts_by_derivative(Qn)
    factors = _derivative_factors(parts, derivatives, K)
    scale = np.abs(derivatives).max(axis=0)
    # Rows weighted so that each residual is the derivative's error relative to its largest magnitude.
    weights = np.where(np.isfinite(factors), 1.0 / (np.abs(factors) * np.where(scale > 0, scale, 1.0)), 0.0)
    entries = [(row, col) for row in range(3) for col in range(3)]
    name_of = {(row, col, part): name for name, (row, col, part) in DERIVATIVE_ENTRIES.items()}
    column_of = {name: i for i, name in enumerate(POLIMI_NAMES)}

    def solve(lags):
        real, imag = rational_basis(K, lags)
        coefficients = np.zeros((lags.size + 3, 3, 3))
        residuals = []
        for row, col in entries:
            w_re = weights[:, column_of[name_of[(row, col, "real")]]]
            w_im = weights[:, column_of[name_of[(row, col, "imag")]]]
            if not (w_re.any() or w_im.any()):
                continue
            design = np.vstack([real * w_re[:, None], imag * w_im[:, None]])
            target = np.concatenate([Qn[:, row, col].real * w_re, Qn[:, row, col].imag * w_im])
            solution, *_ = np.linalg.lstsq(design, target, rcond=None)
            coefficients[:, row, col] = solution
            residuals.append(design @ solution - target)
        return coefficients, (np.concatenate(residuals) if residuals else np.zeros(1))

    lags = np.geomspace(K.min(), K.max(), n_lags) if n_lags > 1 else np.full(n_lags, np.sqrt(K.min() * K.max()))
    if refine and n_lags > 0:
        result = scipy.optimize.least_squares(lambda log_d: solve(np.exp(log_d))[1], np.log(lags),
                                              bounds=(np.log(K.min()) - 3.0, np.log(K.max()) + 3.0))
        lags = np.sort(np.exp(result.x))
    if not (np.all(np.isfinite(lags)) and np.all(lags > 0)):
        raise ValueError(f"rheological fit: lags {lags.tolist()} are not finite and positive, so the fitted "
                         "force model would have unstable poles; change n_lags or the V* range")
    coefficients, _ = solve(lags)
    fitted = _parts_by_derivative(evaluate_rational(K, lags, coefficients))
    errors = {}
    for i, name in enumerate(POLIMI_NAMES):
        if scale[i] == 0.0 or not np.isfinite(factors[:, i]).all():
            errors[name] = 0.0 if scale[i] == 0.0 else float(np.abs(fitted[:, i] - parts[:, i]).max())
            continue
        errors[name] = float(np.abs((fitted[:, i] - parts[:, i]) / factors[:, i]).max() / scale[i])
    notes = ()
    if any(not np.isfinite(factors[:, i]).all() and scale[i] > 0 for i in range(18)):
        notes = ("some derivatives had too few nonzero samples to scale their error; those errors are absolute",)
        warnings.warn(notes[0], RuntimeWarning, stacklevel=2)
    return RheologicalFit(lags, coefficients, np.array([v_low, v_high]), errors, float(deck.B),
                          float(deck.air_density), float(alpha), notes)


def self_excited_forces(fit: RheologicalFit, U, dt, displacement, velocity, acceleration, *, jit=True):
    """Self-excited forces per unit length of the rheological model for a prescribed motion of the section.

    ``F = q_dyn B^p [A0 q + A1 (B/U) q' + A2 (B/U)^2 q'' + sum_j A_{j+2} x_j]`` with the lag states
    ``x_j' = q' - (U/B) d_j x_j`` started at rest and integrated exactly with a first-order hold on ``q'``.

    Parameters
    ----------
    fit : RheologicalFit
    U : float [m/s]
    dt : float [s]
        Sampling of the motion.
    displacement, velocity, acceleration : (n_t, 3) arrays [m, rad; per s; per s^2]
        Motion in DOFS order.

    Returns
    -------
    (n_t, 3) array [N/m, N/m, N m/m]
    """
    from timedomain.integration import discretise_first_order_hold, propagate

    q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (displacement, velocity, acceleration))
    if not (q.ndim == 2 and q.shape[1] == 3 and q.shape == v.shape == a.shape):
        raise ValueError(f"displacement, velocity, acceleration: expected equal shapes (n_t, 3), got {q.shape}, "
                         f"{v.shape}, {a.shape}")
    time_scale = fit.B / U
    # Scale each entry by q_dyn B^p before the products: the power of B differs between entries of a row.
    scaled = fit.coefficients * dynamic_scale(U, fit.B, fit.air_density)[None]
    forces = q @ scaled[0].T + time_scale * v @ scaled[1].T + time_scale**2 * a @ scaled[2].T
    if fit.n_lags:
        n_l = fit.n_lags
        # States ordered (lag j, motion DOF c): x[j * 3 + c].
        state_matrix = np.kron(np.diag(-fit.lags / time_scale), np.eye(3))
        input_matrix = np.kron(np.ones((n_l, 1)), np.eye(3))
        lag_states = propagate(discretise_first_order_hold(state_matrix, input_matrix, dt), v, jit=jit)
        for j in range(n_l):
            forces += lag_states[:, 3 * j:3 * j + 3] @ scaled[3 + j].T
    return forces
