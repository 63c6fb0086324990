"""Spectral conventions of the project, written once.

- **One-sided per Hz.** A spectrum ``G(f)`` is defined for ``f >= 0`` [Hz] and integrates to the variance:
  ``integral_0^inf G(f) df = sigma^2``. A cosine of amplitude ``a`` has variance ``a^2 / 2``.
- **Two-sided per rad/s** (used by Deodatis 1996 and much of the literature): ``S(omega) = G(f) / (4 pi)`` with
  ``omega = 2 pi f``, integrating to ``sigma^2`` over ``(-inf, inf)``
  (:func:`one_sided_to_two_sided_angular`, :func:`two_sided_angular_to_one_sided`).
- **Cross-spectra** follow ``scipy.signal.csd``: for records ``x_i(t)`` of length ``T`` with Fourier transforms
  ``X_i(f) = integral_0^T x_i(t) exp(-2 pi i f t) dt``, ::

      S[i, j](f) = csd(x_i, x_j) = 2 E[conj(X_i) X_j] / T .

  So ``S`` is Hermitian, ``S[j, i] = conj(S[i, j])``, and for ``x_j(t) = x_i(t - d)`` (``x_j`` lags by ``d``)
  ``S[i, j] = G_i exp(-2 pi i f d)``.
- **Linear maps.** For ``y = T x`` at each frequency (``Y = T X``), ``S_y = conj(T) S_x T^T``
  (:func:`propagate_cross_spectrum`); frequency is the leading axis.
"""

import numpy as np


def propagate_cross_spectrum(T, S):
    """Cross-spectral matrix of ``y = T x`` from that of ``x``, in the csd convention.

    ``S_y[a, b] = sum_ij conj(T[a, i]) S_x[i, j] T[b, j]``, i.e. ``S_y = conj(T) S_x T^T`` at every frequency,
    batched over the leading (frequency) axis.

    Parameters
    ----------
    T : array_like, complex, shape (n_f, p, q) or (p, q)
        Transfer matrix from ``x`` (q processes) to ``y`` (p processes), per frequency or constant [units of y per
        unit of x].
    S : array_like, complex, shape (n_f, q, q)
        Cross-spectral matrix of ``x`` [x^2/Hz].

    Returns
    -------
    numpy.ndarray, complex, shape (n_f, p, p)
        Cross-spectral matrix of ``y`` [y^2/Hz].
    """
    T = np.asarray(T)
    S = np.asarray(S)
    if S.ndim != 3 or S.shape[1] != S.shape[2]:
        raise ValueError(f"S must have shape (n_f, q, q); got shape {S.shape}")
    n_f, q, _ = S.shape
    if T.ndim == 2:
        T = T[np.newaxis]
    elif T.ndim != 3 or T.shape[0] != n_f:
        raise ValueError(f"T must have shape (p, q) or (n_f={n_f}, p, q); got shape {T.shape}")
    if T.shape[2] != q:
        raise ValueError(f"T must have q={q} columns to match S of shape {S.shape}; got shape {T.shape}")
    return np.conj(T) @ S @ np.swapaxes(T, 1, 2)


def one_sided_to_two_sided_angular(G):
    """Two-sided spectrum per rad/s ``S(omega) = G(f) / (4 pi)`` from a one-sided spectrum per Hz.

    Parameters
    ----------
    G : array_like
        One-sided (cross-)spectrum per Hz at ``f = omega / (2 pi)`` [x^2/Hz].

    Returns
    -------
    numpy.ndarray
        Two-sided (cross-)spectrum per rad/s at ``omega`` (and, for auto-spectra, ``-omega``) [x^2/(rad/s)].
    """
    return np.asarray(G) / (4.0 * np.pi)


def two_sided_angular_to_one_sided(S):
    """One-sided spectrum per Hz ``G(f) = 4 pi S(omega)``: inverse of :func:`one_sided_to_two_sided_angular`.

    Parameters
    ----------
    S : array_like
        Two-sided (cross-)spectrum per rad/s [x^2/(rad/s)].

    Returns
    -------
    numpy.ndarray
        One-sided (cross-)spectrum per Hz [x^2/Hz].
    """
    return 4.0 * np.pi * np.asarray(S)
