"""Rheological (rational-function) model of the self-excited forces (thesis 3.4.2; Diana et al., JWEIA 2008, 2010;
Roger 1977).

For harmonic motion the self-excited force per unit length is ``F = Q q`` with ``Q = -(K_aero + i omega R_aero)``
(:func:`aero.section_matrices`). Each entry, normalised by ``q_dyn B^p`` (``q_dyn = rho U^2 / 2``, ``p`` the number
of torsional indices of the entry: 0, 1 or 2) is a function of the reduced frequency ``K = omega B / U`` alone, and is
approximated by

    Qn(iK) = A0 + A1 (iK) + A2 (iK)^2 + sum_j A_{j+2} (iK) / (iK + d_j),    d_j > 0,

a spring, a damper, an added mass and Maxwell elements (a spring in series with a damper) whose lags ``d_j`` are
shared by every entry, so the time domain needs one set of lag states per motion. The diagonal of the added mass
``A2`` is kept non-positive (a mass, not a negative one). In time, with ``x_j`` the lag
state of the motion ``q``::

    x_j' = q' - (U / B) d_j x_j,    F = q_dyn B^p [A0 q + A1 (B/U) q' + A2 (B/U)^2 q'' + sum_j A_{j+2} x_j].

Real and imaginary parts: ``Re = A0 - K^2 A2 + sum A_{j+2} K^2 / (K^2 + d_j^2)``, ``Im = K A1 + sum A_{j+2} K d_j /
(K^2 + d_j^2)``.

The fit (METHODS.md, "Rheological model"): every derivative is fitted only over the V* range where it was measured
(its own axis in a :class:`aero.derivatives.DerivativeTable`; beyond it the table holds its end values, kinks no
rational function follows and no data support). Each residual is the error of the derivative itself relative to its
largest magnitude over its range, weighted up (``1 + modal_weight`` at the centre, a Gaussian of width
:data:`MODAL_WIDTH` in ``ln V*``) around the reduced velocities of the structure's modes at the simulated speed,
where the response is made; beyond the measured range a weak weight (:data:`TAIL_WEIGHT`) on the held end values
keeps the extrapolation tame. For fixed lags the A's follow from linear least squares per entry (real rows over
imaginary rows); the lags are found by nonlinear least squares on their logarithms (so they stay positive), kept
within a factor :data:`LAG_BOUND_FACTOR` of the fitted K range and at least a ratio :data:`MIN_LAG_RATIO` apart (two
coalescing lags make a double pole out of two huge cancelling terms), the A's eliminated at every step (variable
projection), from a few deterministic starts; a few Lawson reweightings then lower the largest errors.
"""
import dataclasses
import warnings
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np
import scipy.optimize

from buffet.aero.deck import section_matrices
from buffet.aero.interpolation import ExtrapolationWarning
from buffet.aero.notation import POLIMI_NAMES
from buffet.structure.dofs import DOFS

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

DEFAULT_N_LAGS = 6
"""Lag terms unless asked otherwise (benchmarks/README.md: the errors with 2 to 6 lags on the step 2a and 1.1c
tables; 6 is the first count whose 2a errors at the modes stay below 3 %)."""
MODAL_WEIGHT = 10.0
"""Extra weight of the residuals at a modal reduced velocity (1 + MODAL_WEIGHT there, 1 far from every mode)."""
MODAL_WIDTH = 0.1
"""Standard deviation in ln V* of the extra weight around each modal reduced velocity (about 10 % in V*)."""
MIN_LAG_RATIO = 1.5
"""Smallest ratio between two neighbouring lags d_j."""
LAG_BOUND_FACTOR = 4.0
"""The lags stay within [K_min / LAG_BOUND_FACTOR, K_max * LAG_BOUND_FACTOR] of the fitted K range."""
TAIL_FACTOR = 3.0
"""Beyond the measured range, down to V*_low / TAIL_FACTOR and up to V*_high * TAIL_FACTOR, the fit follows the
held end values (what the frequency domain uses there) with weight :data:`TAIL_WEIGHT`: enough to keep the
rational function tame outside (no spurious negative damping at frequencies the data do not cover), too little to
bend it inside."""
TAIL_WEIGHT = 0.03
_LAWSON_STEPS = 3


class OutsideMeasuredRangeWarning(RuntimeWarning):
    """A mode's reduced velocity lies outside the V* range where the derivatives were measured: there the fitted
    model is an extrapolation (the frequency domain holds the table's end values instead)."""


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


def _frozen_mapping(values, what):
    values = dict(values)
    unknown = sorted(set(values) - set(POLIMI_NAMES))
    if unknown:
        raise ValueError(f"{what}: unknown derivative names {unknown}; expected names from {POLIMI_NAMES}")
    return MappingProxyType(values)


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
        V* range of the fit (the union of the derivatives' ranges); the model is trustworthy only inside it.
    errors : mapping str -> float [-]
        Per PoliMi derivative: the largest deviation of the fitted derivative over its own V* range, divided by
        the derivative's largest magnitude there (by 1 for a derivative that is zero throughout).
    B : float [m]
        Deck width of the normalisation.
    air_density : float [kg/m^3]
        Air density of the normalisation.
    alpha : float [rad]
        Mean angle of attack of the derivatives fitted.
    measured_ranges : mapping str -> (float, float) [-]
        Per derivative, the V* range it was fitted over (where it was measured); ``reduced_velocity_range`` for
        every derivative when not given.
    modal_reduced_velocity : (n,) array [-]
        Reduced velocities ``U / (f B)`` of the modes the fit was weighted at (empty when unweighted).
    modal_errors : mapping str -> float [-]
        Per derivative, the largest error (as ``errors``) at the modal reduced velocities inside its range; NaN
        when none lies inside.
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
    measured_ranges: Mapping[str, tuple] | None = None
    modal_reduced_velocity: np.ndarray = field(default_factory=lambda: np.zeros(0))
    modal_errors: Mapping[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self):
        lags = np.array(self.lags, dtype=float)
        if lags.ndim != 1 or not np.all(np.isfinite(lags)) or np.any(lags <= 0):
            raise ValueError(f"lags: expected finite reduced lags d_j > 0 (stable poles), got {lags.tolist()}; "
                             "a lag d_j <= 0 is an unstable pole of the force model")
        coefficients = np.array(self.coefficients, dtype=float)
        if coefficients.shape != (lags.size + 3, 3, 3) or not np.all(np.isfinite(coefficients)):
            raise ValueError(f"coefficients: expected finite values of shape ({lags.size + 3}, 3, 3), "
                             f"got shape {coefficients.shape}")
        v_range = np.array(self.reduced_velocity_range, dtype=float)
        if v_range.shape != (2,) or not (0 < v_range[0] < v_range[1] < np.inf):
            raise ValueError(f"reduced_velocity_range: expected (V*_low, V*_high) with 0 < low < high, "
                             f"got {self.reduced_velocity_range!r}")
        ranges = self.measured_ranges
        if ranges is None:
            ranges = {name: (float(v_range[0]), float(v_range[1])) for name in POLIMI_NAMES}
        modal = np.array(self.modal_reduced_velocity, dtype=float).reshape(-1)
        if not np.all(np.isfinite(modal) & (modal > 0)):
            raise ValueError(f"modal_reduced_velocity: expected positive reduced velocities, got {modal.tolist()}")
        for array in (lags, coefficients, v_range, modal):
            array.setflags(write=False)
        object.__setattr__(self, "lags", lags)
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "reduced_velocity_range", v_range)
        object.__setattr__(self, "modal_reduced_velocity", modal)
        object.__setattr__(self, "errors", _frozen_mapping(self.errors, "errors"))
        object.__setattr__(self, "modal_errors", _frozen_mapping(self.modal_errors, "modal_errors"))
        object.__setattr__(self, "measured_ranges", _frozen_mapping(
            {name: (float(low), float(high)) for name, (low, high) in dict(ranges).items()}, "measured_ranges"))

    @property
    def n_lags(self) -> int:
        return self.lags.size

    @property
    def max_error(self) -> float:
        """Largest of :attr:`errors` [-]."""
        return max(self.errors.values(), default=0.0)

    @property
    def max_modal_error(self) -> float:
        """Largest of :attr:`modal_errors` [-] (NaN when no modal reduced velocity lies in any range)."""
        values = [v for v in self.modal_errors.values() if np.isfinite(v)]
        return max(values) if values else float("nan")

    def error_table(self) -> str:
        """The per-derivative errors as a text table (in per cent): measured range, error over it, at the modes."""
        lines = [f"{'name':<5} {'V* range':>13} {'range %':>8} {'modes %':>8}"]
        for name in POLIMI_NAMES:
            low, high = self.measured_ranges[name]
            modal = self.modal_errors.get(name, float("nan"))
            lines.append(f"{name:<5} {low:6.2f}-{high:<6.2f} {100 * self.errors[name]:8.2f} {100 * modal:8.2f}")
        return "\n".join(lines)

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


class _UnitDerivatives:
    """Every derivative equal to 1: section_matrices then returns, entry by entry, the factor that multiplies
    each derivative (K_aero and R_aero are linear in the derivatives)."""

    def values(self, reduced_velocity, alpha=0.0):
        return np.ones((np.atleast_1d(reduced_velocity).size, len(POLIMI_NAMES)))


def _parts_by_derivative(Qn):
    """(n_K, 18): the part of Qn each PoliMi derivative sits in."""
    columns = []
    for name in POLIMI_NAMES:
        row, col, part = DERIVATIVE_ENTRIES[name]
        columns.append(Qn[:, row, col].real if part == "real" else Qn[:, row, col].imag)
    return np.stack(columns, axis=1)


def measured_ranges(derivatives, reduced_velocity_range=None) -> dict:
    """The V* range each derivative is fitted over.

    Parameters
    ----------
    derivatives : aero.derivatives.FlutterDerivatives
        A table (a ``reduced_velocity`` mapping of each name's axis) or an analytic model.
    reduced_velocity_range : (float, float) or None [-]
        For a table, a range to narrow each derivative's axis to (None: the axes themselves); required for an
        analytic model, which has no measured range.

    Returns
    -------
    dict name -> (low, high)

    Raises
    ------
    ValueError
        For a bad range, an analytic model without one, or a range that misses a derivative's axis entirely.
    """
    requested = None
    if reduced_velocity_range is not None:
        low, high = (float(v) for v in reduced_velocity_range)
        if not (np.isfinite(low) and np.isfinite(high) and 0 < low < high):
            raise ValueError(f"reduced_velocity_range: expected 0 < V*_low < V*_high, got {reduced_velocity_range!r}")
        requested = (low, high)
    axes = getattr(derivatives, "reduced_velocity", None)
    if not isinstance(axes, Mapping):
        if requested is None:
            raise ValueError(f"reduced_velocity_range: {type(derivatives).__name__} derivatives have no measured "
                             "V* range; give the range to fit over")
        return dict.fromkeys(POLIMI_NAMES, requested)
    ranges = {}
    for name in POLIMI_NAMES:
        axis = np.asarray(axes[name], dtype=float)
        low, high = float(axis[0]), float(axis[-1])
        if requested is not None:
            low, high = max(low, requested[0]), min(high, requested[1])
            if not low < high:
                raise ValueError(f"reduced_velocity_range: {requested} misses the measured V* axis of {name} "
                                 f"({axis[0]:g} to {axis[-1]:g})")
        ranges[name] = (low, high)
    return ranges


def _check_count(name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def fit_rheological(deck, U, reduced_velocity_range=None, *, n_lags=DEFAULT_N_LAGS, alpha=0.0,
                    modal_reduced_velocity=None, modal_weight=MODAL_WEIGHT, n_points=60,
                    refine=True) -> RheologicalFit:
    """Fit the rheological model to the deck's flutter derivatives (tables or an analytic model).

    Parameters
    ----------
    deck : aero.DeckAerodynamics
    U : float [m/s]
        Mean speed at which :func:`aero.section_matrices` is evaluated (the normalised transfer depends on K only
        when the derivatives depend on V* only, so U only fixes the frequencies sampled).
    reduced_velocity_range : (float, float) or None [-]
        See :func:`measured_ranges`: None fits each tabulated derivative over its own axis; an analytic model
        (Theodorsen, quasi-steady) needs the range.
    n_lags : int
        Number of Maxwell elements (lag terms), >= 0.
    alpha : float [rad]
        Mean angle of attack passed to the derivatives.
    modal_reduced_velocity : (n,) array or None [-]
        Reduced velocities ``U / (f B)`` of the structure's modes at the simulated speed, where the fit is
        weighted up; an :class:`OutsideMeasuredRangeWarning` names those outside the measured range.
    modal_weight : float [-]
        Extra weight at a modal reduced velocity (:data:`MODAL_WEIGHT`), >= 0.
    n_points : int
        Reduced velocities sampled, log-spaced over the range (the table's knots are added).
    refine : bool
        Optimise the lags (otherwise keep a log-spread over the fitted K range).

    Returns
    -------
    RheologicalFit

    Raises
    ------
    ValueError
        For a bad range, count or weight (the lags are positive by construction: a fit with unstable poles is
        refused by :class:`RheologicalFit`).
    """
    n_lags = _check_count("n_lags", n_lags, 0)
    n_points = _check_count("n_points", n_points, 2 * (n_lags + 3))
    if not (np.ndim(U) == 0 and np.isfinite(U) and U > 0):
        raise ValueError(f"U: expected a mean speed > 0 [m/s], got {U!r}")
    if not (np.ndim(modal_weight) == 0 and np.isfinite(modal_weight) and modal_weight >= 0):
        raise ValueError(f"modal_weight: expected a finite weight >= 0, got {modal_weight!r}")
    modal = np.zeros(0) if modal_reduced_velocity is None else \
        np.asarray(modal_reduced_velocity, dtype=float).reshape(-1)
    if not np.all(np.isfinite(modal) & (modal > 0)):
        raise ValueError(f"modal_reduced_velocity: expected positive reduced velocities, got {modal.tolist()}")
    ranges = measured_ranges(deck.derivatives, reduced_velocity_range)
    v_low = min(low for low, _ in ranges.values())
    v_high = max(high for _, high in ranges.values())
    n_tail = max(2, n_points // 6)
    samples = [np.geomspace(v_low, v_high, n_points), np.geomspace(v_low / TAIL_FACTOR, v_low, n_tail),
               np.geomspace(v_high, v_high * TAIL_FACTOR, n_tail)]
    axes = getattr(deck.derivatives, "reduced_velocity", None)
    if isinstance(axes, Mapping):
        samples += [np.asarray(axes[name], dtype=float) for name in POLIMI_NAMES]
    reduced_velocity = np.unique(np.concatenate(samples))
    reduced_velocity = reduced_velocity[(reduced_velocity >= v_low / TAIL_FACTOR) &
                                        (reduced_velocity <= v_high * TAIL_FACTOR)]
    inside = np.stack([(reduced_velocity >= low) & (reduced_velocity <= high) for low, high in
                       (ranges[name] for name in POLIMI_NAMES)], axis=1)
    K = 2.0 * np.pi / reduced_velocity
    K_low, K_high = 2.0 * np.pi / v_high, 2.0 * np.pi / v_low
    with warnings.catch_warnings():
        # Samples beyond one derivative's axis (inside another's) get zero weight for that derivative.
        warnings.simplefilter("ignore", ExtrapolationWarning)
        parts = _parts_by_derivative(target_transfer(deck, U, K, alpha))
    unit_deck = dataclasses.replace(deck, derivatives=_UnitDerivatives())
    factors = _parts_by_derivative(target_transfer(unit_deck, U, K, alpha))
    derivatives = parts / factors
    scale = np.array([np.abs(derivatives[inside[:, i], i]).max() for i in range(len(POLIMI_NAMES))])
    scale = np.where(scale > 0, scale, 1.0)
    bump = np.exp(-0.5 * (np.log(reduced_velocity[:, None] / modal[None, :]) / MODAL_WIDTH) ** 2).sum(axis=1)
    base_weights = np.where(inside, 1.0, TAIL_WEIGHT) * np.sqrt(1.0 + modal_weight * bump)[:, None] / \
        (np.abs(factors) * scale)
    column_of = {name: i for i, name in enumerate(POLIMI_NAMES)}
    entries = []
    for row in range(3):
        for col in range(3):
            pair = [column_of[name] for name, (r, c, part) in sorted(DERIVATIVE_ENTRIES.items(),
                                                                    key=lambda item: item[1][2] != "real")
                    if (r, c) == (row, col)]
            entries.append((row, col, pair[0], pair[1]))  # (row, column, real part's column, imaginary part's)

    def solve(lags, weights):
        real, imag = rational_basis(K, lags)
        coefficients = np.zeros((lags.size + 3, 3, 3))
        residuals = []
        for row, col, re_column, im_column in entries:
            w_re, w_im = weights[:, re_column], weights[:, im_column]
            design = np.vstack([real * w_re[:, None], imag * w_im[:, None]])
            target = np.concatenate([parts[:, re_column] * w_re, parts[:, im_column] * w_im])
            solution = _added_mass_constrained_lstsq(design, target, diagonal=row == col)
            coefficients[:, row, col] = solution
            residuals.append(design @ solution - target)
        return coefficients, np.concatenate(residuals)

    log_low = np.log(K_low / LAG_BOUND_FACTOR)
    log_high = np.log(K_high * LAG_BOUND_FACTOR)
    min_gap = np.log(MIN_LAG_RATIO)

    def lags_of(x):
        # x = (ln d_1, gaps); gaps >= ln MIN_LAG_RATIO keep the lags apart, the top one is held below the bound by
        # the penalty residual.
        return np.exp(x[0] + np.concatenate([[0.0], np.cumsum(x[1:])]))

    def cost(x, weights):
        residual = solve(lags_of(x), weights)[1]
        overshoot = max(0.0, x[0] + x[1:].sum() - log_high)
        return np.append(residual, 1e3 * overshoot * np.linalg.norm(residual))

    def optimise(starts, weights, max_nfev):
        bounds = (np.concatenate([[log_low], np.full(n_lags - 1, min_gap)]),
                  np.concatenate([[log_high], np.full(n_lags - 1, log_high - log_low)]))
        best = None
        for start in starts:
            start = np.clip(start, bounds[0] + 1e-9, bounds[1] - 1e-9)
            result = scipy.optimize.least_squares(cost, start, bounds=bounds, args=(weights,), max_nfev=max_nfev,
                                                  xtol=1e-6, ftol=1e-6)
            if best is None or result.cost < best.cost:
                best = result
        return best.x

    def errors_of(coefficients, lags):
        fitted = _parts_by_derivative(evaluate_rational(K, lags, coefficients)) / factors
        return np.abs(fitted - derivatives) / scale

    span = log_high - log_low
    if n_lags == 0 or not refine:
        lags = np.exp(np.linspace(np.log(K_low), np.log(K_high), n_lags)) if n_lags > 1 else \
            np.full(n_lags, np.sqrt(K_low * K_high))
        coefficients, _ = solve(lags, base_weights)
    else:
        gap = max(min_gap, (span - 2 * np.log(LAG_BOUND_FACTOR)) / max(n_lags - 1, 1))
        starts = [np.concatenate([[log_low + offset * np.log(LAG_BOUND_FACTOR)], np.full(n_lags - 1, gap * stretch)])
                  for offset, stretch in ((1.0, 1.0), (0.5, 1.2), (1.0, 0.5))]
        weights = base_weights
        x = optimise(starts, weights, 40 * n_lags)
        for _ in range(_LAWSON_STEPS):
            # Lawson's reweighting: residuals near the largest error of their derivative weigh more.
            error = np.where(inside, errors_of(solve(lags_of(x), weights)[0], lags_of(x)), 0.0)
            weights = weights * np.sqrt(1.0 + error / np.maximum(error.max(axis=0, keepdims=True), 1e-300))
            x = optimise([x], weights, 10 * n_lags)
        lags = lags_of(x)
        coefficients, _ = solve(lags, weights)
    error = np.where(inside, errors_of(coefficients, lags), 0.0)
    errors = {name: float(error[:, i].max()) for i, name in enumerate(POLIMI_NAMES)}
    modal_errors, notes = _modal_errors(deck, U, alpha, modal, ranges, lags, coefficients, scale)
    if reduced_velocity_range is not None and isinstance(axes, Mapping):
        low, high = (float(v) for v in reduced_velocity_range)
        if low < v_low or high > v_high:
            notes.insert(0, f"reduced_velocity_range ({low:g}, {high:g}) extends beyond the measured V* range "
                            f"({v_low:g}, {v_high:g}); the derivatives were fitted only where measured")
    for note in notes:
        warnings.warn(note, OutsideMeasuredRangeWarning, stacklevel=2)
    return RheologicalFit(lags, coefficients, np.array([v_low, v_high]), errors, float(deck.B),
                          float(deck.air_density), float(alpha), ranges, modal, modal_errors, tuple(notes))


def _added_mass_constrained_lstsq(design, target, diagonal):
    """Least squares with the added mass (column 2, A2) <= 0 on a diagonal entry.

    A2 adds ``-q B^p (B/U)^2 A2 = -(rho/2) B^(p+2) A2`` to the mass, independent of U: a negative diagonal
    (Theodorsen's apparent masses) keeps the effective mass of the state space positive definite where a free fit
    of noisy tables makes it indefinite; the off-diagonal couplings stay free (aeroelastic_system checks the
    result). With one bounded unknown the bounded optimum is the free one or, when that violates the bound, the
    optimum with A2 = 0.
    """
    solution, *_ = np.linalg.lstsq(design, target, rcond=None)
    if not diagonal or solution[2] <= 0.0:
        return solution
    free = np.ones(design.shape[1], dtype=bool)
    free[2] = False
    solution = np.zeros(design.shape[1])
    solution[free], *_ = np.linalg.lstsq(design[:, free], target, rcond=None)
    return solution


def _modal_errors(deck, U, alpha, modal, ranges, lags, coefficients, scale):
    """Per-derivative errors at the modal reduced velocities inside each range, and notes on those outside."""
    modal_errors = dict.fromkeys(POLIMI_NAMES, float("nan"))
    notes = []
    if modal.size == 0:
        return modal_errors, notes
    K = 2.0 * np.pi / modal
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        target = _parts_by_derivative(target_transfer(deck, U, K, alpha))
    factors = _parts_by_derivative(target_transfer(dataclasses.replace(deck, derivatives=_UnitDerivatives()), U, K,
                                                   alpha))
    fitted = _parts_by_derivative(evaluate_rational(K, lags, coefficients))
    error = np.abs(fitted - target) / np.abs(factors) / scale[None]
    outside = np.zeros(modal.size, dtype=bool)
    for i, name in enumerate(POLIMI_NAMES):
        low, high = ranges[name]
        within = (modal >= low) & (modal <= high)
        outside |= ~within
        if within.any():
            modal_errors[name] = float(error[within, i].max())
    if outside.any():
        low = max(r[0] for r in ranges.values())
        high = min(r[1] for r in ranges.values())
        listed = ", ".join(f"{v:.3g}" for v in np.unique(modal[outside]))
        notes.append(f"modal reduced velocities V* = {listed} lie outside the V* range measured for every derivative "
                     f"({low:g} to {high:g}): there the rheological model extrapolates the fit (the frequency "
                     "domain holds the table's end values)")
    return modal_errors, notes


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
    from buffet.timedomain.integration import discretise_first_order_hold, propagate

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
