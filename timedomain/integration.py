"""Exact discretisation of a linear state space with a first-order hold on the input, and its time loop.

For ``x' = A x + B u`` with ``u`` linear between samples ``t_n = n dt``,

    x[n+1] = Phi x[n] + Gamma_1 u[n] + Gamma_2 (u[n+1] - u[n]),
    Phi = exp(A dt),  Gamma_1 = int_0^dt exp(A s) ds B,  Gamma_2 = (1/dt) int_0^dt exp(A (dt - s)) s ds B,

all three read off one matrix exponential of the augmented matrix [[A dt, B dt, 0], [0, 0, I], [0, 0, 0]] (Franklin,
Powell & Workman, Digital Control of Dynamic Systems, 3rd ed., sec. 6.3.2). The free response is exact at any dt;
the only error is the hold's, which falls as dt^2 for a smooth force.
"""
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from buffet.timedomain import _kernels


@dataclass(frozen=True)
class DiscreteSystem:
    """A linear state space discretised with a first-order hold.

    Parameters
    ----------
    dt : float [s]
        Time step.
    transition : (n_s, n_s) array
        ``Phi = exp(A dt)``.
    gain_now, gain_next : (n_s, n_in) arrays
        ``Gamma_1 - Gamma_2`` and ``Gamma_2``: ``x[n+1] = Phi x[n] + gain_now u[n] + gain_next u[n+1]``.
    """

    dt: float
    transition: np.ndarray
    gain_now: np.ndarray
    gain_next: np.ndarray

    def __post_init__(self):
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: expected a positive time step [s], got {self.dt!r}")
        n_s = self.transition.shape[0]
        if self.transition.shape != (n_s, n_s) or self.gain_now.shape[0] != n_s or \
                self.gain_next.shape != self.gain_now.shape:
            raise ValueError(f"transition {self.transition.shape}, gain_now {self.gain_now.shape} and gain_next "
                             f"{self.gain_next.shape}: expected (n_s, n_s), (n_s, n_in), (n_s, n_in)")

    def frequency_response(self, f) -> np.ndarray:
        """Periodic steady state of the recursion to sampled harmonic inputs, state per unit input.

        ``H_d(f) = (z I - Phi)^-1 (gain_now + z gain_next)``, ``z = exp(2 pi i f dt)``: the transfer the time
        stepping actually applies, which tends to the continuous ``(i omega I - A)^-1 B`` as ``dt -> 0``.

        Parameters
        ----------
        f : (n_f,) array [Hz]

        Returns
        -------
        (n_f, n_s, n_in) complex array
        """
        z = np.exp(2j * np.pi * np.asarray(f, dtype=float) * self.dt)[:, None, None]
        left = z * np.eye(self.transition.shape[0])[None] - self.transition[None]
        return np.linalg.solve(left, self.gain_now[None] + z * self.gain_next[None])


def discretise_first_order_hold(state_matrix, input_matrix, dt) -> DiscreteSystem:
    """Exact discretisation of ``x' = A x + B u`` with ``u`` linear between samples.

    Parameters
    ----------
    state_matrix : (n_s, n_s) array [1/s]
        A.
    input_matrix : (n_s, n_in) array
        B.
    dt : float [s]
        Time step.

    Returns
    -------
    DiscreteSystem
    """
    a = np.asarray(state_matrix, dtype=float)
    b = np.asarray(input_matrix, dtype=float)
    n_s, n_in = b.shape
    if a.shape != (n_s, n_s):
        raise ValueError(f"state_matrix: expected shape ({n_s}, {n_s}) to match input_matrix {b.shape}, "
                         f"got {a.shape}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("state_matrix, input_matrix: expected finite entries")
    augmented = np.zeros((n_s + 2 * n_in, n_s + 2 * n_in))
    augmented[:n_s, :n_s] = a * dt
    augmented[:n_s, n_s:n_s + n_in] = b * dt
    augmented[n_s:n_s + n_in, n_s + n_in:] = np.eye(n_in)
    exponential = scipy.linalg.expm(augmented)
    transition = exponential[:n_s, :n_s]
    gamma_1 = exponential[:n_s, n_s:n_s + n_in]
    gamma_2 = exponential[:n_s, n_s + n_in:]
    return DiscreteSystem(float(dt), np.ascontiguousarray(transition), np.ascontiguousarray(gamma_1 - gamma_2),
                          np.ascontiguousarray(gamma_2))


def propagate(system: DiscreteSystem, forces, initial_state=None, *, jit=True) -> np.ndarray:
    """States at the samples of ``forces``.

    Parameters
    ----------
    system : DiscreteSystem
    forces : (n_t, n_in) array
        Input samples at ``t_n = n dt``.
    initial_state : (n_s,) array, optional
        State at t = 0; zero when omitted.
    jit : bool
        Run the compiled kernel (True) or its pure-Python original (False; for tests).

    Returns
    -------
    (n_t, n_s) array
    """
    forces = np.ascontiguousarray(forces, dtype=float)
    n_s, n_in = system.gain_now.shape
    if forces.ndim != 2 or forces.shape[1] != n_in:
        raise ValueError(f"forces: expected shape (n_t, {n_in}), got {forces.shape}")
    if not np.isfinite(forces).all():
        raise ValueError("forces: expected finite samples")
    state = np.zeros(n_s) if initial_state is None else np.ascontiguousarray(initial_state, dtype=float)
    if state.shape != (n_s,):
        raise ValueError(f"initial_state: expected shape ({n_s},), got {state.shape}")
    kernel = _kernels.propagate_first_order_hold
    if not jit:
        kernel = kernel.py_func
    return kernel(system.transition, system.gain_now, system.gain_next, forces, state)


@dataclass(frozen=True)
class PeriodicSolver:
    """Start of the periodic solution of a discretised system under periodic line input, without integrating a
    period.

    For ``u[n] = Re sum_k U_k z_k^n`` with ``z_k = exp(2 pi i f_k dt)`` the recursion ``x[n+1] = Phi x[n] +
    G_now u[n] + G_next u[n+1]`` has the periodic solution ``x[n] = Re sum_k X_k z_k^n`` with

        X_k = (z_k I - Phi)^-1 (G_now + z_k G_next) U_k,

    exactly (no truncation: the same state as integrating from rest over a period and closing it with
    ``(I - Phi^N)^-1``). ``Phi = Q T Q^H`` (complex Schur) turns each solve into one back-substitution, done for all
    lines at once.

    Parameters
    ----------
    system : DiscreteSystem
    unitary, triangular : (n_s, n_s) complex arrays
        ``Q`` and ``T`` of the Schur form of ``system.transition``.
    """

    system: DiscreteSystem
    unitary: np.ndarray
    triangular: np.ndarray

    @classmethod
    def of(cls, system: DiscreteSystem) -> "PeriodicSolver":
        triangular, unitary = scipy.linalg.schur(system.transition, output="complex")
        if np.any(np.abs(np.diag(triangular)) >= 1.0):
            raise ValueError("the discretised system is not stable (an eigenvalue of exp(A dt) on or outside the unit "
                             "circle): it has no periodic steady state")
        return cls(system, unitary, triangular)

    def initial_state(self, frequency, lines) -> np.ndarray:
        """``x[0] = Re sum_k X_k`` (n_s,) for line frequencies ``frequency`` (K,) [Hz] and input lines (K, n_in)."""
        frequency = np.asarray(frequency, dtype=float)
        lines = np.asarray(lines, dtype=complex)
        if lines.shape != (frequency.size, self.system.gain_now.shape[1]):
            raise ValueError(f"lines: expected shape ({frequency.size}, {self.system.gain_now.shape[1]}), "
                             f"got {lines.shape}")
        z = np.exp(2j * np.pi * frequency * self.system.dt)
        forcing = lines @ self.system.gain_now.T + z[:, None] * (lines @ self.system.gain_next.T)  # (K, n_s)
        rotated = forcing @ self.unitary.conj()  # rows Q^H b_k
        T = self.triangular
        n_s = T.shape[0]
        solution = np.zeros_like(rotated)
        for i in range(n_s - 1, -1, -1):
            coupled = solution[:, i + 1:] @ T[i, i + 1:] if i + 1 < n_s else 0.0
            solution[:, i] = (rotated[:, i] + coupled) / (z - T[i, i])
        return np.real(self.unitary @ solution.sum(axis=0))
