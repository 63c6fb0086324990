"""Factorisation ``S = L L^H`` of cross-spectral matrices, batched over frequency.

Cholesky where the matrix is positive definite; where Cholesky fails (a matrix that is only semi-definite, e.g.
Davenport's coherence at f -> 0, which is 1 between every pair of points), the eigen-decomposition
``L_e = V sqrt(max(lambda, 0))``, which gives ``L_e L_e^H = S``, rotated back to lower-triangular form:
``L = L_e Q = R^H`` with ``L_e^H = Q R`` (QR), diagonal made real and >= 0. ``L L^H = S`` still, and ``L`` is the
Cholesky factor wherever that exists, so column ``m`` means the same at every frequency. The Shinozuka-Deodatis
lines need that: each line takes one column at its own frequency, and a bare eigen-factor at some frequencies among
Cholesky factors at others puts the energy in other columns and loses it (for two coincident points, Cholesky puts
it in column 0 and the ascending eigen-factor in column 1).

A matrix with an eigenvalue below ``-tol * max(eigenvalue)`` is not a cross-spectral matrix: an error names its
frequency and the process that carries the offending eigenvector most.
"""

import warnings

import numpy as np

from buffet.wind._blas import single_threaded

_SMALLEST_GROUP = 8
"""A group of frequencies whose batched Cholesky failed is split in two until it has at most this many; then each
of its matrices is tried alone (so the loop is over the few frequencies of failed groups, never over all)."""


class SemiDefiniteWarning(UserWarning):
    """Some cross-spectral matrices were only semi-definite and were factorised by eigen-decomposition."""


def factorise(S, frequency=None, tol=1e-8):
    """Factor ``S = L L^H`` at every frequency.

    Parameters
    ----------
    S : array_like, real or complex, shape (n_f, n, n)
        Hermitian cross-spectral matrices [x^2/Hz], frequency first.
    frequency : array_like, shape (n_f,), optional
        Frequencies of ``S`` [Hz], only to name them in warnings and errors (indices are named otherwise).
    tol : float
        Relative tolerance on Hermitian symmetry and on negative eigenvalues (relative to the largest).

    Returns
    -------
    numpy.ndarray, shape (n_f, n, n), dtype of ``S``
        ``L`` with ``L L^H = S``: lower triangular where Cholesky succeeded.

    Warns
    -----
    SemiDefiniteWarning
        Once per call, with the number of frequencies that needed the eigen-decomposition and the lowest of them.

    Raises
    ------
    ValueError
        If ``S`` is not Hermitian or not positive semi-definite at some frequency (named with the process).
    """
    L, fallback = factorise_quietly(S, frequency, tol)
    warn_semi_definite(fallback, frequency)
    return L


def warn_semi_definite(fallback, frequency=None):
    """Issue the one :class:`SemiDefiniteWarning` for the frequencies flagged in ``fallback`` (bool, (n_f,))."""
    fallback = np.asarray(fallback, dtype=bool)
    if not fallback.any():
        return
    lowest = int(np.flatnonzero(fallback)[0])
    warnings.warn(
        f"cross-spectral matrix only semi-definite (Cholesky failed) at {int(fallback.sum())} of {fallback.size} "
        f"frequencies, the lowest {_label(lowest, frequency)}: factorised there by eigen-decomposition with "
        "eigenvalues clipped at zero", SemiDefiniteWarning, stacklevel=3)


def factorise_quietly(S, frequency=None, tol=1e-8, check_hermitian=True):
    """:func:`factorise` without the warning: returns ``(L, fallback)``, fallback a bool array (n_f,) of the
    frequencies factorised by eigen-decomposition, for callers that factorise in chunks and warn once.
    ``check_hermitian=False`` skips the symmetry check for matrices Hermitian by construction (it costs about
    half as much as the Cholesky itself)."""
    S = np.asarray(S)
    if S.ndim != 3 or S.shape[1] != S.shape[2]:
        raise ValueError(f"S must have shape (n_f, n, n); got shape {S.shape}")
    if frequency is not None:
        frequency = np.asarray(frequency, dtype=float)
        if frequency.shape != S.shape[:1]:
            raise ValueError(f"frequency must have shape ({S.shape[0]},) to match S; got shape {frequency.shape}")
    if check_hermitian:
        _check_hermitian(S, frequency, tol)
    fallback = np.zeros(S.shape[0], dtype=bool)
    with single_threaded():
        try:
            return np.linalg.cholesky(S), fallback
        except np.linalg.LinAlgError:
            pass
        L = np.empty_like(S)  # every entry is written: Cholesky zeroes the upper triangle
        _factorise_range(S, L, fallback, 0, S.shape[0], frequency, tol)
    return L, fallback


def _factorise_range(S, L, fallback, start, stop, frequency, tol):
    if start == stop:
        return
    try:
        L[start:stop] = np.linalg.cholesky(S[start:stop])
        return
    except np.linalg.LinAlgError:
        pass
    if stop - start <= _SMALLEST_GROUP:
        for k in range(start, stop):
            try:
                L[k] = np.linalg.cholesky(S[k])
            except np.linalg.LinAlgError:
                L[k] = _eigen_factor(S[k : k + 1], k, frequency, tol)[0]
                fallback[k] = True
        return
    middle = (start + stop) // 2
    _factorise_range(S, L, fallback, start, middle, frequency, tol)
    _factorise_range(S, L, fallback, middle, stop, frequency, tol)


def _eigen_factor(S, offset, frequency, tol):
    eigenvalues, vectors = np.linalg.eigh(S)
    largest = np.maximum(eigenvalues[:, -1], 0.0)
    bad = eigenvalues[:, 0] < -tol * largest
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        process = int(np.argmax(np.abs(vectors[k, :, 0])))
        raise ValueError(
            f"cross-spectral matrix is not positive semi-definite at {_label(offset + k, frequency)}: eigenvalue "
            f"{eigenvalues[k, 0]:.6g} against a largest of {eigenvalues[k, -1]:.6g} (tol {tol:g}), its "
            f"eigenvector mostly on process {process}")
    eigen_factor = vectors * np.sqrt(np.maximum(eigenvalues, 0.0))[:, np.newaxis, :]
    _, R = np.linalg.qr(np.conj(np.swapaxes(eigen_factor, 1, 2)))
    diagonal = np.diagonal(R, axis1=1, axis2=2)
    magnitude = np.abs(diagonal)
    phase = np.where(magnitude > 0, diagonal / np.where(magnitude > 0, magnitude, 1.0), 1.0)
    R = np.conj(phase)[:, :, np.newaxis] * R  # rows of R times a unit phase: Q R unchanged up to Q's columns
    return np.conj(np.swapaxes(R, 1, 2))


def _check_hermitian(S, frequency, tol):
    diagonal = np.real(np.diagonal(S, axis1=1, axis2=2))
    if np.any(~np.isfinite(S)):
        k = int(np.flatnonzero(~np.isfinite(S).all(axis=(1, 2)))[0])
        raise ValueError(f"cross-spectral matrix is not finite at {_label(k, frequency)}")
    negative = diagonal < 0
    if negative.any():
        k, process = (int(v) for v in np.argwhere(negative)[0])
        raise ValueError(f"cross-spectral matrix is not positive semi-definite at {_label(k, frequency)}: "
                         f"negative auto-spectrum {diagonal[k, process]:.6g} of process {process}")
    asymmetry = np.abs(S - np.conj(np.swapaxes(S, 1, 2)))
    scale = np.max(diagonal, axis=1)
    excess = asymmetry > tol * scale[:, np.newaxis, np.newaxis]
    if excess.any():
        k, i, j = (int(v) for v in np.argwhere(excess)[0])
        raise ValueError(f"cross-spectral matrix is not Hermitian at {_label(k, frequency)}: S[{i}, {j}] = "
                         f"{S[k, i, j]!r} but S[{j}, {i}] = {S[k, j, i]!r}")


def _label(index, frequency):
    if frequency is None:
        return f"frequency index {index}"
    return f"f = {frequency[index]:.6g} Hz (index {index})"
