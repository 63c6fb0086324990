"""The linear aeroelastic state space of a modal model with rheological self-excited forces.

Modal equations ``M eta'' + C eta' + K eta = Q_se + Q_b`` (diagonal structural M, C, K). With a rheological fit
(:mod:`timedomain.rheological`) and a uniform mean speed U the lag filter is the same at every wind node, so the
lag states of the node motions ``Phi_i eta`` are ``Phi_i xi_j`` with modal lag states ``xi_j`` and the node sum folds
into modal matrices

    M_b = sum_i w_i Phi_i^T (q_dyn B^p * A_b) Phi_i,        b = 0, 1, 2, 3, ...

so that ``Q_se = M_0 eta + (B/U) M_1 eta' + (B/U)^2 M_2 eta'' + sum_j M_{j+3} xi_j`` and
``xi_j' = eta' - (U/B) d_j xi_j``. State ``s = (eta, eta', xi_1, ..., xi_nL)``, input the modal buffeting force:

    (M - (B/U)^2 M_2) eta'' = (M_0 - K) eta + ((B/U) M_1 - C) eta' + sum_j M_{j+3} xi_j + Q_b.
"""
from dataclasses import dataclass

import numpy as np

from timedomain.rheological import RheologicalFit, dynamic_scale


@dataclass(frozen=True)
class AeroelasticSystem:
    """Continuous state space ``s' = A s + B Q_b`` of the modal equations with rheological lag states.

    Parameters
    ----------
    state_matrix : (n_s, n_s) array [1/s]
    input_matrix : (n_s, n_m) array [per unit modal mass]
    n_modes : int
        ``eta`` is ``s[:n_m]``, ``eta'`` is ``s[n_m:2 n_m]``, the lag states follow.
    mean_speed : float [m/s]
    fit : RheologicalFit or None
        None when the self-excited forces are off.
    """

    state_matrix: np.ndarray
    input_matrix: np.ndarray
    n_modes: int
    mean_speed: float
    fit: RheologicalFit | None

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.state_matrix)

    def frequency_response(self, f) -> np.ndarray:
        """Modal FRF ``eta = H(f) Q_b`` of the state space, (n_f, n_m, n_m) complex [per N]."""
        f = np.atleast_1d(np.asarray(f, dtype=float))
        n_s = self.state_matrix.shape[0]
        s = 2j * np.pi * f[:, None, None] * np.eye(n_s)[None]
        solved = np.linalg.solve(s - self.state_matrix[None], np.broadcast_to(self.input_matrix, (f.size,) +
                                                                                self.input_matrix.shape))
        return solved[:, :self.n_modes, :]


def modal_rheological_matrices(grid, fit: RheologicalFit, U) -> np.ndarray:
    """``M_b = sum_i w_i Phi_i^T (q_dyn B^p A_b) Phi_i``, (n_L + 3, n_m, n_m) [N per unit modal coordinate]."""
    scaled = fit.coefficients * dynamic_scale(U, fit.B, fit.air_density)[None]
    return np.einsum("i,irm,brc,icn->bmn", grid.weights, grid.shapes, scaled, grid.shapes)


def aeroelastic_system(model, grid, U, fit: RheologicalFit | None = None) -> AeroelasticSystem:
    """State space of the modal equations, with the rheological self-excited forces when ``fit`` is given.

    Parameters
    ----------
    model : structure.modal.ModalModel
        Modal masses, frequencies and damping ratios.
    grid : structure.grids.WindGrid
        Wind nodes with weights [m] and mode shapes.
    U : float [m/s]
        Uniform mean speed at the wind nodes.
    fit : RheologicalFit or None

    Raises
    ------
    ValueError
        When the aerodynamic added mass makes the effective mass matrix not positive definite.
    """
    n_m = model.n_modes
    mass = np.diag(model.modal_mass)
    damping = np.diag(model.modal_damping)
    stiffness = np.diag(model.modal_stiffness)
    if fit is None:
        blocks = {"stiffness": -stiffness, "damping": -damping, "lags": np.zeros((0, n_m, n_m))}
        effective_mass = mass
        lags = np.zeros(0)
    else:
        matrices = modal_rheological_matrices(grid, fit, U)
        time_scale = fit.B / U
        effective_mass = mass - time_scale**2 * matrices[2]
        blocks = {"stiffness": matrices[0] - stiffness, "damping": time_scale * matrices[1] - damping,
                  "lags": matrices[3:]}
        lags = fit.lags / time_scale
        if np.any(np.linalg.eigvalsh(0.5 * (effective_mass + effective_mass.T)) <= 0):
            raise ValueError(f"at U = {U} m/s the fitted aerodynamic added mass (A2) makes the effective modal mass "
                             "matrix not positive definite; refit with a narrower V* range or fewer lags")
    n_lags = lags.size
    n_s = (2 + n_lags) * n_m
    inverse_mass = np.linalg.inv(effective_mass)
    A = np.zeros((n_s, n_s))
    A[:n_m, n_m:2 * n_m] = np.eye(n_m)
    A[n_m:2 * n_m, :n_m] = inverse_mass @ blocks["stiffness"]
    A[n_m:2 * n_m, n_m:2 * n_m] = inverse_mass @ blocks["damping"]
    for j in range(n_lags):
        rows = slice((2 + j) * n_m, (3 + j) * n_m)
        A[n_m:2 * n_m, rows] = inverse_mass @ blocks["lags"][j]
        A[rows, n_m:2 * n_m] = np.eye(n_m)
        A[rows, rows] = -lags[j] * np.eye(n_m)
    B = np.zeros((n_s, n_m))
    B[n_m:2 * n_m] = inverse_mass
    return AeroelasticSystem(A, B, n_m, float(U), fit)
