"""Modal aerodynamic matrices: the section matrices of ``aero.section_matrices`` integrated over the wind grid.

For wind nodes i with weights w_i [m], mode shapes Phi_i (3, n_m), mean speed U_i and mean angle alpha_i:

    K_ae(f) = sum_i w_i Phi_i^T K_aero,i(f) Phi_i,     R_ae(f) = sum_i w_i Phi_i^T R_aero,i(f) Phi_i
    Q(f)    = sum_i w_i Phi_i^T A_m,i(f) b_i(f),        b_i = (u_i, w_i)

(thesis eqs. 1.31-1.32 in modal coordinates, strip theory). ``aero.section_matrices`` is the only source of the
per-unit-length matrices; here they are only projected. Nodes sharing the same (U, alpha) share one call of
``section_matrices``: with a uniform speed and no static rotation the node sum is factored out entirely.
"""
from dataclasses import dataclass

import numpy as np

from buffet.aero.deck import section_matrices

#: Turbulence components the buffeting matrix A_m acts on (its columns), design.md.
BUFFETING_COMPONENTS = ("u", "w")


@dataclass(frozen=True)
class ModalAeroMatrices:
    """Aerodynamic matrices of a modal model at a set of frequencies.

    Attributes
    ----------
    frequency_Hz : (n_f,) array [Hz]
    stiffness : (n_f, n_m, n_m) array [N/m per unit modal coordinate]
        ``K_ae(f)``; the self-excited modal force is ``-K_ae q - R_ae q'``.
    damping : (n_f, n_m, n_m) array [N s/m per unit modal coordinate]
        ``R_ae(f)``.
    buffeting : (n_f, n_m, n_w, 2) complex array [N per (m/s) per unit modal coordinate]
        ``w_i Phi_i^T A_m,i(f)``: modal force per unit turbulence component (u, w) at wind node i.
    """

    frequency_Hz: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    buffeting: np.ndarray

    def __post_init__(self):
        n_f = np.shape(self.frequency_Hz)[0]
        for name in ("stiffness", "damping", "buffeting"):
            if np.shape(getattr(self, name))[0] != n_f:
                raise ValueError(f"{name}: expected leading axis of length {n_f} (frequency), "
                                 f"got shape {np.shape(getattr(self, name))}")


def _node_groups(node_speed, node_alpha):
    """Indices of the wind nodes grouped by identical (speed, alpha); nodes without wind (speed 0) are left out."""
    keys = np.column_stack([node_speed, node_alpha])
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    return [(float(U), float(alpha), np.flatnonzero(inverse == g))
            for g, (U, alpha) in enumerate(unique) if U > 0.0]


def modal_aero_matrices(grid, deck, node_speed, node_alpha, f) -> ModalAeroMatrices:
    """Integrate ``aero.section_matrices`` over a wind grid (strip theory, module docstring).

    Parameters
    ----------
    grid : structure.WindGrid
        Wind nodes, weights [m] and mode shapes there (n_w nodes, n_m modes).
    deck : aero.DeckAerodynamics
        Deck aerodynamics (static coefficients, flutter derivatives, admittance).
    node_speed : (n_w,) array [m/s]
        Mean wind speed at each wind node, >= 0 (0: no wind there).
    node_alpha : (n_w,) array [rad]
        Mean angle of attack at each wind node (the static rotation theta_0, or 0 about the undeformed deck).
    f : (n_f,) array [Hz]
        Frequencies, positive.

    Returns
    -------
    ModalAeroMatrices
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    if f.ndim != 1 or np.any(~np.isfinite(f)) or np.any(f <= 0.0):
        raise ValueError(f"f: expected a 1-D array of positive frequencies [Hz], got {f!r}")
    n_w = grid.n_points
    node_speed = np.broadcast_to(np.asarray(node_speed, dtype=float), (n_w,))
    node_alpha = np.broadcast_to(np.asarray(node_alpha, dtype=float), (n_w,))
    if np.any(~np.isfinite(node_speed)) or np.any(node_speed < 0.0):
        raise ValueError(f"node_speed: expected finite mean speeds >= 0 [m/s], got {node_speed!r}")
    if np.any(~np.isfinite(node_alpha)):
        raise ValueError(f"node_alpha: expected finite angles [rad], got {node_alpha!r}")
    shapes = grid.shapes
    n_m = shapes.shape[2]
    weighted = grid.weights[:, None, None] * shapes
    stiffness = np.zeros((f.size, n_m, n_m))
    damping = np.zeros((f.size, n_m, n_m))
    buffeting = np.zeros((f.size, n_m, n_w, len(BUFFETING_COMPONENTS)), dtype=complex)
    for U, alpha, nodes in _node_groups(node_speed, node_alpha):
        matrices = section_matrices(deck, U, f, alpha)
        # sum over the group's nodes of w_i Phi_i^T (.) Phi_i, taken once per group: (3, n_m, 3, n_m)
        projector = np.einsum("idm,ien->dmen", weighted[nodes], shapes[nodes])
        stiffness += np.einsum("fde,dmen->fmn", matrices.K_aero, projector)
        damping += np.einsum("fde,dmen->fmn", matrices.R_aero, projector)
        buffeting[:, :, nodes, :] = np.einsum("idm,fdc->fmic", weighted[nodes], matrices.A_m)
    return ModalAeroMatrices(frequency_Hz=f, stiffness=stiffness, damping=damping, buffeting=buffeting)
