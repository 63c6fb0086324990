"""Modal buffeting force lines: the frequency-dependent admittance applied exactly as in the frequency domain.

With the turbulence lines ``b_i(f_k) = (u_i, w_i)(f_k)`` of :func:`wind.amplitudes.line_amplitudes` and the buffeting
matrix ``A_m(U_i, f_k)`` of :func:`aero.deck.section_matrices` (thesis eq. 1.60; admittance times the quasi-steady
coefficients), the modal force lines are

    Q_b(f_k) = sum_i w_i Phi_i^T A_m,i(f_k) b_i(f_k)        (n_m per line)

and the modal force histories are one inverse FFT per mode (:func:`timedomain.histories.lines_to_histories`). The
frequency-domain solver forms the same ``Q(f_k)``, so the two differ only by the time integration and the
rheological fit (METHODS.md, "Buffeting forces with admittance in the time domain").
"""
import numpy as np

from buffet.aero.deck import section_matrices
from buffet.structure.dofs import DOFS

BUFFETING_COMPONENTS = ("u", "w")
"""Turbulence components the buffeting matrix A_m acts on (its columns); v produces no deck load here."""


def buffeting_matrices(deck, mean_speed, frequency, alpha=0.0) -> np.ndarray:
    """``A_m`` at each wind node's mean speed and each line frequency, (K, n_w, 3, 2) [N/m per m/s; N m/m per m/s].

    One call of :func:`aero.deck.section_matrices` per distinct speed.
    """
    mean_speed = np.asarray(mean_speed, dtype=float)
    frequency = np.asarray(frequency, dtype=float)
    out = np.empty((frequency.size, mean_speed.size, len(DOFS), len(BUFFETING_COMPONENTS)), dtype=complex)
    for speed in np.unique(mean_speed):
        out[:, mean_speed == speed] = np.asarray(section_matrices(deck, float(speed), frequency, alpha).A_m)[:, None]
    return out


def turbulence_lines(field, amplitude) -> np.ndarray:
    """The (u, w) line amplitudes of every wind node, (K, n_w, 2) complex [m/s]; zero for a component the field
    does not simulate."""
    amplitude = np.asarray(amplitude)
    out = np.zeros((amplitude.shape[0], field.n_points, len(BUFFETING_COMPONENTS)), dtype=complex)
    for c, name in enumerate(BUFFETING_COMPONENTS):
        if name in field.turbulence.components:
            first = field.process_index(name, 0)
            out[:, :, c] = amplitude[:, first:first + field.n_points]
    return out


def modal_buffeting_lines(grid, buffeting, turbulence) -> np.ndarray:
    """``Q_b(f_k) = sum_i w_i Phi_i^T A_m,i(f_k) b_i(f_k)``, (K, n_m) complex [N per unit modal coordinate].

    Parameters
    ----------
    grid : structure.grids.WindGrid
        Wind nodes: weights (n_w,) [m] and mode shapes (n_w, 3, n_m).
    buffeting : (K, n_w, 3, 2) array
        ``A_m`` per line and node (:func:`buffeting_matrices`).
    turbulence : (K, n_w, 2) complex array [m/s]
        (u, w) line amplitudes per node (:func:`turbulence_lines`).
    """
    forces = np.einsum("kirc,kic->kir", buffeting, turbulence)  # per unit length, (K, n_w, 3)
    return np.einsum("i,irm,kir->km", grid.weights, grid.shapes, forces)
