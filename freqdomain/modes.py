"""In-wind modes and flutter: complex eigenvalues of the aeroelastic system with frequency-dependent derivatives,
tracked mode by mode over the mean speed by the p-k method.

At speed U the free motion obeys ``M q'' + (C + R_ae(f)) q' + (K + K_ae(f)) q = 0`` (thesis eq. 1.32 without
forcing), with ``K_ae, R_ae`` the modal aerodynamic matrices at the motion frequency f. For mode j the p-k method
evaluates them at the mode's current frequency, solves the quadratic eigenproblem (as the first-order system of size
2 n_m), picks the eigenvalue lambda that continues mode j (largest modal assurance criterion with the mode's shape at
the previous speed), sets ``f = Im(lambda) / (2 pi)`` and repeats until f no longer changes. The in-wind frequency
is ``Im(lambda) / (2 pi)`` and the damping ratio ``-Re(lambda) / |lambda|``.

Flutter is the lowest speed where a mode's damping ratio crosses zero: bracketed by the tracking steps, then
bisected to the requested tolerance (0.05 m/s by default), each trial speed tracked from the stable end.
"""
import warnings
from dataclasses import dataclass

import numpy as np

from buffet.freqdomain.modal_aero import modal_aero_matrices
from buffet.freqdomain.static import mean_state

#: Largest speed step [m/s] of the tracking path: small enough that each mode moves little between steps.
TRACKING_STEP_M_S = 2.5


@dataclass(frozen=True)
class InWindModes:
    """In-wind modes of a model over mean speed (speed is the leading axis).

    Attributes
    ----------
    speed_m_s : (n_U,) array [m/s]
    frequency_Hz : (n_U, n_m) array [Hz]
        ``Im(lambda) / (2 pi)`` of each tracked mode; column j continues dry mode j.
    damping_ratio : (n_U, n_m) array [-]
        ``-Re(lambda) / |lambda|`` (structural plus aerodynamic); negative means unstable.
    eigenvalue : (n_U, n_m) complex array [1/s]
    shapes : (n_U, n_m, n_m) complex array
        Modal-coordinate eigenvectors, ``shapes[u, :, j]`` for mode j, scaled to unit norm.
    iterations : (n_U, n_m) int array
        p-k iterations to frequency consistency.
    """

    speed_m_s: np.ndarray
    frequency_Hz: np.ndarray
    damping_ratio: np.ndarray
    eigenvalue: np.ndarray
    shapes: np.ndarray
    iterations: np.ndarray

    def __post_init__(self):
        n_U = np.shape(self.speed_m_s)[0]
        for name in ("frequency_Hz", "damping_ratio", "eigenvalue", "shapes", "iterations"):
            if np.shape(getattr(self, name))[0] != n_U:
                raise ValueError(f"{name}: expected leading axis of length {n_U} (speed)")


@dataclass(frozen=True)
class FlutterResult:
    """Flutter onset.

    Attributes
    ----------
    speed_m_s : float
        [m/s] Flutter speed: zero damping, interpolated inside the final bracket.
    frequency_Hz : float
        [Hz] In-wind frequency of the unstable mode at flutter.
    mode : int
        Index (0-based) of the dry mode whose in-wind continuation goes unstable.
    bracket_m_s : (float, float)
        [m/s] Final bisection bracket (stable, unstable), narrower than the requested tolerance.
    """

    speed_m_s: float
    frequency_Hz: float
    mode: int
    bracket_m_s: tuple[float, float]

    def __post_init__(self):
        low, high = self.bracket_m_s
        if not low <= self.speed_m_s <= high:
            raise ValueError(f"speed_m_s = {self.speed_m_s}: expected inside the bracket {self.bracket_m_s}")


class FlutterError(RuntimeError):
    """A computation asked for at or above the flutter speed."""


def _structural_matrices(model):
    return np.diag(model.modal_mass), np.diag(model.modal_damping), np.diag(model.modal_stiffness)


def _eigen(mass, damping, stiffness):
    """Eigenvalues with Im >= 0 and their modal-coordinate eigenvectors (unit norm) of the quadratic problem."""
    n = mass.shape[0]
    inverse_mass = np.linalg.inv(mass)
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-inverse_mass @ stiffness, -inverse_mass @ damping]])
    values, vectors = np.linalg.eig(state)
    keep = values.imag > 0.0
    shapes = vectors[:n, keep]
    return values[keep], shapes / np.linalg.norm(shapes, axis=0)


def _mac(a, b):
    """Modal assurance criterion between one vector a (n,) and the columns of b (n, k)."""
    return np.abs(np.conj(a) @ b) ** 2 / (np.vdot(a, a).real * np.einsum("ik,ik->k", np.conj(b), b).real)


class _Tracker:
    """p-k tracking of every mode of a model, one speed after another (module docstring)."""

    def __init__(self, model, grid, deck, speed_factor, linearisation, tolerance, max_iterations):
        self.model, self.grid, self.deck = model, grid, deck
        self.speed_factor, self.linearisation = speed_factor, linearisation
        self.tolerance, self.max_iterations = tolerance, max_iterations
        self.mass, self.damping, self.stiffness = _structural_matrices(model)

    def dry(self):
        """State at zero wind: the structural modes (uncoupled in modal coordinates)."""
        frequency = self.model.frequency_Hz
        zeta = self.model.damping_ratio
        eigenvalue = 2 * np.pi * frequency * (-zeta + 1j * np.sqrt(1.0 - zeta**2))
        return dict(speed=0.0, eigenvalue=eigenvalue, guess=eigenvalue.imag / (2 * np.pi),
                    shapes=np.eye(self.model.n_modes, dtype=complex),
                    iterations=np.zeros(self.model.n_modes, dtype=int))

    def step(self, previous, U):
        """Modes at speed U [m/s], each continued from ``previous`` (a state at a nearby speed)."""
        if U == 0.0:
            return self.dry()
        state = mean_state(self.model, self.grid, self.deck, U, self.speed_factor, self.linearisation)
        n = self.model.n_modes
        eigenvalue = np.zeros(n, dtype=complex)
        shapes = np.zeros((n, n), dtype=complex)
        iterations = np.zeros(n, dtype=int)
        guess = np.zeros(n)
        for j in range(n):
            reference = previous["shapes"][:, j]
            frequency = previous["guess"][j]
            last = None
            for iteration in range(1, self.max_iterations + 1):
                aero = modal_aero_matrices(self.grid, self.deck, state.node_speed, state.node_alpha, [frequency])
                values, vectors = _eigen(self.mass, self.damping + aero.damping[0],
                                         self.stiffness + aero.stiffness[0])
                if values.size == 0:
                    raise RuntimeError(f"in-wind modes at U = {U:.3f} m/s: no oscillating eigenvalue left "
                                       f"while tracking mode {j + 1} (all overdamped)")
                pick = int(np.argmax(_mac(reference, vectors)))
                mismatch = values[pick].imag / (2 * np.pi) - frequency
                if abs(mismatch) <= self.tolerance * frequency:
                    converged = True
                    break
                # Secant step on the mismatch f_eig(f) - f: the plain fixed-point update crawls where heavily
                # damped branches make f_eig(f) nearly parallel to f.
                step = mismatch
                if last is not None and mismatch != last[1]:
                    secant = -mismatch * (frequency - last[0]) / (mismatch - last[1])
                    if frequency + secant > 0.0:
                        step = secant
                last = (frequency, mismatch)
                frequency = frequency + step
            else:
                converged = False
                warnings.warn(f"in-wind modes at U = {U:.3f} m/s: the p-k iteration of mode {j + 1} found no "
                              f"consistent frequency in {self.max_iterations} iterations (last f = {frequency:.6g} "
                              "Hz); its frequency and damping are reported as NaN", RuntimeWarning, stacklevel=3)
            eigenvalue[j] = values[pick] if converged else complex(np.nan, np.nan)
            guess[j] = values[pick].imag / (2 * np.pi)
            shapes[:, j] = vectors[:, pick]
            iterations[j] = iteration
        return dict(speed=float(U), eigenvalue=eigenvalue, guess=guess, shapes=shapes, iterations=iterations)

    def path(self, start, U):
        """Track from state ``start`` to speed U in steps no larger than TRACKING_STEP_M_S."""
        n_steps = max(1, int(np.ceil(abs(U - start["speed"]) / TRACKING_STEP_M_S)))
        state = start
        for speed in np.linspace(start["speed"], U, n_steps + 1)[1:]:
            state = self.step(state, float(speed))
        return state


def _damping_ratio(eigenvalue):
    return -eigenvalue.real / np.abs(eigenvalue)


def in_wind_modes(model, grid, deck, speeds, *, speed_factor=None, linearisation="static_equilibrium",
                  tolerance=1e-7, max_iterations=100) -> InWindModes:
    """In-wind frequencies, damping ratios and shapes of every mode at the mean speeds ``speeds`` (p-k method).

    Parameters
    ----------
    model : structure.ModalModel
    grid : structure.WindGrid
    deck : aero.DeckAerodynamics
    speeds : (n_U,) array [m/s]
        Reference mean speeds, >= 0 (any order; each is reached by tracking up from still air).
    speed_factor : (n_w,) array [-], optional
        Local / reference mean speed at each wind node.
    linearisation : {"static_equilibrium", "undeformed"}
        Angle of attack of the aerodynamic matrices (``freqdomain.static.LINEARISATIONS``).
    tolerance : float
        [-] Relative change of the frequency at which the p-k iteration of a mode stops.
    max_iterations : int
        p-k iterations allowed per mode and speed.

    Returns
    -------
    InWindModes
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0 or np.any(~np.isfinite(speeds)) or np.any(speeds < 0.0):
        raise ValueError(f"speeds: expected a 1-D array of mean speeds >= 0 [m/s], got {speeds!r}")
    tracker = _Tracker(model, grid, deck, speed_factor, linearisation, tolerance, max_iterations)
    order = np.argsort(speeds)
    states = [None] * speeds.size
    state = tracker.dry()
    for index in order:
        state = tracker.path(state, float(speeds[index]))
        states[index] = state
    eigenvalue = np.array([s["eigenvalue"] for s in states])
    return InWindModes(speed_m_s=speeds, frequency_Hz=eigenvalue.imag / (2 * np.pi),
                       damping_ratio=_damping_ratio(eigenvalue), eigenvalue=eigenvalue,
                       shapes=np.array([s["shapes"] for s in states]),
                       iterations=np.array([s["iterations"] for s in states]))


def flutter(model, grid, deck, *, speed_factor=None, linearisation="static_equilibrium", speed_max=200.0,
            tolerance_m_s=0.05, p_k_tolerance=1e-7, max_iterations=100) -> FlutterResult:
    """Flutter speed, frequency and unstable mode (module docstring).

    Parameters
    ----------
    model, grid, deck, speed_factor, linearisation
        As for :func:`in_wind_modes`.
    speed_max : float
        [m/s] Highest reference speed searched; an error says so if every mode is still damped there.
    tolerance_m_s : float
        [m/s] Width of the final bisection bracket.

    Returns
    -------
    FlutterResult
    """
    if not tolerance_m_s > 0.0:
        raise ValueError(f"tolerance_m_s = {tolerance_m_s!r}: expected > 0 [m/s]")
    if not (np.isfinite(speed_max) and speed_max > 0.0):
        raise ValueError(f"speed_max = {speed_max!r}: expected a positive finite speed [m/s] (the search steps up "
                         "to it)")
    tracker = _Tracker(model, grid, deck, speed_factor, linearisation, p_k_tolerance, max_iterations)
    stable = tracker.dry()
    while True:
        U = min(stable["speed"] + TRACKING_STEP_M_S, speed_max)
        trial = tracker.step(stable, U)
        if np.any(_damping_ratio(trial["eigenvalue"]) < 0.0):
            unstable = trial
            break
        if U >= speed_max:
            raise RuntimeError(f"flutter: every mode is still damped at the highest speed searched, "
                               f"speed_max = {speed_max} m/s")
        stable = trial
    while unstable["speed"] - stable["speed"] > tolerance_m_s:
        trial = tracker.step(stable, 0.5 * (stable["speed"] + unstable["speed"]))
        if np.any(_damping_ratio(trial["eigenvalue"]) < 0.0):
            unstable = trial
        else:
            stable = trial
    zeta_low = _damping_ratio(stable["eigenvalue"])
    zeta_high = _damping_ratio(unstable["eigenvalue"])
    mode = int(np.nanargmin(zeta_high))
    share = zeta_low[mode] / (zeta_low[mode] - zeta_high[mode])
    low, high = stable["speed"], unstable["speed"]
    f_low, f_high = (s["eigenvalue"][mode].imag / (2 * np.pi) for s in (stable, unstable))
    return FlutterResult(speed_m_s=low + share * (high - low), frequency_Hz=f_low + share * (f_high - f_low),
                         mode=mode, bracket_m_s=(low, high))


def require_below_flutter(model, grid, deck, U, *, speed_factor=None, linearisation="static_equilibrium"):
    """The in-wind modes at U [m/s]; FlutterError naming the flutter speed if any mode is undamped there."""
    modes = in_wind_modes(model, grid, deck, [U], speed_factor=speed_factor, linearisation=linearisation)
    if np.any(modes.damping_ratio[0] <= 0.0):
        onset = flutter(model, grid, deck, speed_factor=speed_factor, linearisation=linearisation,
                        speed_max=max(float(U), TRACKING_STEP_M_S))
        raise FlutterError(f"U = {float(U):.3f} m/s is at or above the flutter speed {onset.speed_m_s:.2f} m/s "
                           f"(mode {onset.mode + 1}, {onset.frequency_Hz:.4f} Hz): no stationary buffeting response")
    return modes
