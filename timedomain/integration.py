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


EIGENVECTOR_CONDITION_LIMIT = 1e4
"""Largest condition number of the eigenvectors of ``Phi`` for which :class:`PeriodicSolver` sums the lines in the
eigenbasis (rounding about ``cond(V) eps`` of the state); above it, the Schur form's back-substitution."""

PERIODIC_LINE_CHUNK = 4096
"""Lines summed at a time by :meth:`PeriodicSolver.initial_state` (bounds its (n_s, chunk) complex arrays)."""


@dataclass(frozen=True)
class PeriodicSolver:
    """Start of the periodic solution of a discretised system under periodic line input, without integrating a
    period.

    For ``u[n] = Re sum_k U_k z_k^n`` with ``z_k = exp(2 pi i f_k dt)`` the recursion ``x[n+1] = Phi x[n] +
    G_now u[n] + G_next u[n+1]`` has the periodic solution ``x[n] = Re sum_k X_k z_k^n`` with

        X_k = (z_k I - Phi)^-1 (G_now + z_k G_next) U_k,

    exactly (no truncation: the same state as integrating from rest over a period and closing it with
    ``(I - Phi^N)^-1``). Only ``x[0] = Re sum_k X_k`` is needed. With the eigenvectors ``Phi = V diag(d) V^-1``
    (well conditioned: ``cond(V) <=`` :data:`EIGENVECTOR_CONDITION_LIMIT`), the sum over the lines is a Cauchy
    sum per eigenvalue,

        x[0] = Re V [ sum_m (V^-1 G_now)_jm R0_jm + (V^-1 G_next)_jm R1_jm ],
        R0_jm = sum_k U_km / (z_k - d_j),   R1_jm = sum_k z_k U_km / (z_k - d_j),

    two products of (n_s, K) by (K, n_in), no solve per line. Otherwise ``Phi = Q T Q^H`` (complex Schur) turns
    each solve into one back-substitution, done for all lines at once.

    Parameters
    ----------
    system : DiscreteSystem
    unitary, triangular : (n_s, n_s) complex arrays
        ``Q`` and ``T`` of the Schur form of ``system.transition``.
    eigenvalues : (n_s,) complex array or None
        ``d``; None when the eigenvectors are ill-conditioned (the Schur form is used).
    eigenvectors : (n_s, n_s) complex array or None
        ``V``.
    modal_gains : (2, n_s, n_in) complex array or None
        ``V^-1 G_now`` and ``V^-1 G_next``.
    """

    system: DiscreteSystem
    unitary: np.ndarray
    triangular: np.ndarray
    eigenvalues: np.ndarray | None = None
    eigenvectors: np.ndarray | None = None
    modal_gains: np.ndarray | None = None

    @classmethod
    def of(cls, system: DiscreteSystem, *, eigenbasis=True) -> "PeriodicSolver":
        """The solver of ``system``; ``eigenbasis=False`` keeps to the Schur form (for tests)."""
        triangular, unitary = scipy.linalg.schur(system.transition, output="complex")
        if np.any(np.abs(np.diag(triangular)) >= 1.0):
            raise ValueError("the discretised system is not stable (an eigenvalue of exp(A dt) on or outside the unit "
                             "circle): it has no periodic steady state")
        if not eigenbasis:
            return cls(system, unitary, triangular)
        eigenvalues, eigenvectors = scipy.linalg.eig(system.transition)
        if not np.isfinite(eigenvectors).all() or np.linalg.cond(eigenvectors) > EIGENVECTOR_CONDITION_LIMIT:
            return cls(system, unitary, triangular)
        gains = np.linalg.solve(eigenvectors, np.concatenate([system.gain_now, system.gain_next], axis=1))
        n_in = system.gain_now.shape[1]
        return cls(system, unitary, triangular, eigenvalues, eigenvectors,
                   np.stack([gains[:, :n_in], gains[:, n_in:]]))

    def initial_state(self, frequency, lines) -> np.ndarray:
        """``x[0] = Re sum_k X_k`` (n_s,) for line frequencies ``frequency`` (K,) [Hz] and input lines (K, n_in)."""
        frequency = np.asarray(frequency, dtype=float)
        lines = np.asarray(lines, dtype=complex)
        if lines.shape != (frequency.size, self.system.gain_now.shape[1]):
            raise ValueError(f"lines: expected shape ({frequency.size}, {self.system.gain_now.shape[1]}), "
                             f"got {lines.shape}")
        n_s = self.triangular.shape[0]
        total = np.zeros(n_s, dtype=complex)
        for start in range(0, frequency.size, PERIODIC_LINE_CHUNK):
            part = slice(start, start + PERIODIC_LINE_CHUNK)
            z = np.exp(2j * np.pi * frequency[part] * self.system.dt)
            if self.eigenvalues is None:
                total += self._schur_sum(z, lines[part])
            else:
                cauchy = 1.0 / (z[None, :] - self.eigenvalues[:, None])  # (n_s, chunk)
                sums = cauchy @ np.concatenate([lines[part], z[:, None] * lines[part]], axis=1)  # (R0, R1)
                total += np.sum(self.modal_gains.transpose(1, 0, 2).reshape(n_s, -1) * sums, axis=1)
        if self.eigenvalues is None:
            return np.real(self.unitary @ total)
        return np.real(self.eigenvectors @ total)

    def _schur_sum(self, z, lines):
        """``sum_k (z_k I - T)^-1 Q^H (G_now + z_k G_next) U_k`` (n_s,) by back-substitution, lines along rows."""
        forcing = (self.system.gain_now @ lines.T) + (self.system.gain_next @ lines.T) * z[None, :]  # (n_s, K)
        rotated = self.unitary.conj().T @ forcing
        T = self.triangular
        n_s = T.shape[0]
        solution = np.zeros_like(rotated)
        for i in range(n_s - 1, -1, -1):
            coupled = T[i, i + 1:] @ solution[i + 1:] if i + 1 < n_s else 0.0
            solution[i] = (rotated[i] + coupled) / (z - T[i, i])
        return solution.sum(axis=1)
