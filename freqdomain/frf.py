"""Impedance and frequency response function of the modal (or sectional) aeroelastic system (thesis eqs. 1.61-1.64).

With the self-excited force ``F_se = -K_ae q - R_ae q'`` (design.md, ``aero.section_matrices``) the equations of
motion in modal coordinates are ``M q'' + (C + R_ae) q' + (K + K_ae) q = Q`` and, for ``q = X exp(i omega t)``,

    Z(omega) = -omega^2 M + i omega (C + R_ae(f)) + K + K_ae(f),      H(omega) = Z(omega)^-1      (thesis eq. 1.64)

Everything here is batched over frequency (leading axis): one call of numpy's stacked linear algebra, no Python loop
over frequencies.
"""
import numpy as np


def _as_stack(name, matrix, n_f, n):
    """A (n, n) matrix or (n,) diagonal broadcast to (n_f, n, n), or a (n_f, n, n) stack checked for shape."""
    matrix = np.asarray(matrix)
    if matrix.ndim == 1:
        matrix = np.diag(matrix)
    if matrix.shape == (n, n):
        return np.broadcast_to(matrix, (n_f, n, n))
    if matrix.shape != (n_f, n, n):
        raise ValueError(f"{name}: expected shape ({n},), ({n}, {n}) or ({n_f}, {n}, {n}), got {matrix.shape}")
    return matrix


def impedance(f, mass, damping, stiffness, aero_stiffness=None, aero_damping=None):
    """Impedance matrix ``Z = -omega^2 M + i omega (C + R_ae) + K + K_ae`` (thesis eq. 1.63) [N/m per unit q].

    Parameters
    ----------
    f : (n_f,) array [Hz]
        Frequencies.
    mass, damping, stiffness : (n,) or (n, n) arrays [kg, N s/m, N/m per unit modal coordinate]
        Structural matrices (a 1-D array is a diagonal).
    aero_stiffness, aero_damping : (n_f, n, n) arrays [N/m, N s/m per unit modal coordinate], optional
        Aerodynamic stiffness ``K_ae(f)`` and damping ``R_ae(f)`` (modal, from :mod:`freqdomain.modal_aero`).
        None means no wind.

    Returns
    -------
    (n_f, n, n) complex array
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    if f.ndim != 1:
        raise ValueError(f"f: expected a 1-D array of frequencies [Hz], got shape {f.shape}")
    n = np.asarray(mass).shape[-1]
    n_f = f.size
    omega = 2.0 * np.pi * f[:, None, None]
    M = _as_stack("mass", mass, n_f, n)
    C = _as_stack("damping", damping, n_f, n)
    K = _as_stack("stiffness", stiffness, n_f, n)
    if aero_stiffness is not None:
        K = K + _as_stack("aero_stiffness", aero_stiffness, n_f, n)
    if aero_damping is not None:
        C = C + _as_stack("aero_damping", aero_damping, n_f, n)
    # real and imaginary parts written separately: no complex temporaries
    Z = np.empty((n_f, n, n), dtype=complex)
    Z.real = -(omega**2) * M + K
    Z.imag = omega * C
    return Z


def frequency_response(f, mass, damping, stiffness, aero_stiffness=None, aero_damping=None):
    """Frequency response function ``H(omega) = Z(omega)^-1`` (thesis eq. 1.64) [per unit modal force].

    Same parameters as :func:`impedance`. Returns (n_f, n, n) complex: ``X(f) = H(f) Q(f)`` for harmonic modal
    forces ``Q exp(i omega t)``.
    """
    return np.linalg.inv(impedance(f, mass, damping, stiffness, aero_stiffness, aero_damping))


def harmonic_response(f, mass, damping, stiffness, aero_stiffness=None, aero_damping=None, *, forces):
    """Response ``X(f) = H(f) Q(f) = Z(f)^-1 Q(f)`` to harmonic modal forces, by one solve per frequency (no
    inverse formed: cheaper than :func:`frequency_response` when there are fewer force columns than modes).

    Same parameters as :func:`impedance`, and ``forces (n_f, n, k)`` [N per unit modal coordinate]: k force
    vectors per frequency. Returns (n_f, n, k) complex [modal coordinates].
    """
    Z = impedance(f, mass, damping, stiffness, aero_stiffness, aero_damping)
    forces = np.asarray(forces)
    if forces.ndim != 3 or forces.shape[:2] != Z.shape[:2]:
        raise ValueError(f"forces: expected shape ({Z.shape[0]}, {Z.shape[1]}, k), got {forces.shape}")
    return np.linalg.solve(Z, forces)
