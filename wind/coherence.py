"""Coherence of turbulence between points and between components (thesis sections 2.2.3-2.2.4).

The coherence here is the real, normalised co-spectrum ``S_ab / sqrt(S_a S_b)`` (the root-coherence of thesis
eq. 2.16 with its sign); none of the models has a quad-spectrum, so every cross-spectrum they build is real.

Points are ``(x, y, z)`` [m] in the bridge axes: x along the deck, y along the mean wind, z up. Decay coefficients
come per direction as ``(C_x, C_y, C_z)`` [-] and combine as a weighted distance (the *decay distance*)
``r = sqrt((C_x dx)^2 + (C_y dy)^2 + (C_z dz)^2)`` [m].

Between two points of different mean speeds the models use the mean of the two, ``(U_i + U_j) / 2``
(:func:`pair_mean_speed`). With speeds that vary strongly between neighbours this can make the coherence matrix
indefinite; :func:`wind.decomposition.factorise` then says at which frequency and process.
"""

import numpy as np

from buffet.wind import _checks

COHERENCE_MODELS = ("davenport", "krenk")
"""Names of the spatial coherence models accepted by :class:`wind.field.Turbulence`."""


def separations(points):
    """Vector separations ``points[j] - points[i]`` of every pair.

    Parameters
    ----------
    points : array_like, shape (n_p, 3)
        Point coordinates (x, y, z) [m].

    Returns
    -------
    numpy.ndarray, shape (n_p, n_p, 3)
        Separation of point j from point i at ``[i, j]`` [m].
    """
    points = _checks.float_array("points", points, ndim=2)
    return points[np.newaxis, :, :] - points[:, np.newaxis, :]


def decay_distance(separation, decay):
    """Decay distance ``sqrt((C_x dx)^2 + (C_y dy)^2 + (C_z dz)^2)``.

    Parameters
    ----------
    separation : array_like, shape (..., 3)
        Separations (dx, dy, dz) [m].
    decay : array_like, shape (3,)
        Decay coefficients (C_x, C_y, C_z) [-], >= 0.

    Returns
    -------
    numpy.ndarray, shape (...)
        [m].
    """
    decay = _checks.nonnegative("decay", decay)
    if decay.shape != (3,):
        raise ValueError(f"decay must be (C_x, C_y, C_z), shape (3,); got shape {decay.shape}")
    return np.sqrt(np.sum((np.asarray(separation) * decay) ** 2, axis=-1))


def pair_mean_speed(mean_speed):
    """Mean speed of every pair of points, ``(U_i + U_j) / 2``.

    Parameters
    ----------
    mean_speed : array_like, shape (n_p,)
        Mean wind speed at each point [m/s].

    Returns
    -------
    numpy.ndarray, shape (n_p, n_p)
        [m/s].
    """
    U = _checks.positive("mean_speed", mean_speed)
    return 0.5 * (U[:, np.newaxis] + U[np.newaxis, :])


def davenport(f, distance, mean_speed):
    """Davenport's exponential coherence ``exp(-f r / U)`` (Davenport 1961; thesis section 2.2.4).

    With ``r`` the decay distance (:func:`decay_distance`), ``exp(-f sqrt((C_x dx)^2 + (C_y dy)^2 + (C_z dz)^2) / U)``.
    It is 1 at zero separation and at f = 0, and positive definite over points for a uniform speed (an exponential
    of a Euclidean norm).

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequency [Hz], >= 0.
    distance : array_like, shape (...)
        Decay distance r [m], >= 0.
    mean_speed : array_like, broadcastable to ``distance``
        Mean wind speed of the pair [m/s], > 0.

    Returns
    -------
    numpy.ndarray, shape (n_f, ...)
        Coherence [-] in (0, 1].
    """
    f = _checks.nonnegative("f", f)
    ratio = _checks.nonnegative("distance", distance) / _checks.positive("mean_speed", mean_speed)
    exponent = np.multiply.outer(-f, ratio)
    return np.exp(exponent, out=exponent)


def krenk(f, distance, separation_length, mean_speed, length_scale):
    """Krenk's coherence ``(1 - rho / 2) exp(-rho)`` (Krenk, S., 1996, "Wind field coherence and dynamic wind
    forces", IUTAM Symposium on Advances in Nonlinear Stochastic Mechanics, Kluwer, pp. 269-278).

    ``rho = sqrt((f r / U)^2 + (d / L)^2)`` with ``r`` the decay distance (so that ``rho -> f r / U``, Davenport's
    exponent, at high frequency), ``d`` the Euclidean separation and ``L`` the integral length scale. Unlike
    Davenport's model it stays below 1 at f = 0 for any separation, and its integral over the plane normal to the
    mean wind is zero (``integral_0^inf (1 - rho/2) exp(-rho) rho d rho = 0``), which is what a divergence-free
    field of zero-mean gusts requires. It is a positive definite function in a plane (its 2D Fourier transform is
    ``3 pi k^2 kappa / (kappa^2 + k^2)^(5/2) >= 0``) but not in 3D, so the points must lie in a plane normal to the
    mean wind. It is 1 at zero separation, decreases for ``rho < 3`` and then is slightly negative (minimum
    ``-exp(-3) / 2``).

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequency [Hz], >= 0.
    distance : array_like, shape (...)
        Decay distance r [m], >= 0.
    separation_length : array_like, shape (...)
        Euclidean separation d [m], >= 0.
    mean_speed : array_like, broadcastable to ``distance``
        Mean wind speed of the pair [m/s], > 0.
    length_scale : float
        Integral length scale L of the component [m], > 0.

    Returns
    -------
    numpy.ndarray, shape (n_f, ...)
        Coherence [-] in [-exp(-3) / 2, 1].
    """
    f = _checks.nonnegative("f", f)
    ratio = _checks.nonnegative("distance", distance) / _checks.positive("mean_speed", mean_speed)
    low = _checks.nonnegative("separation_length", separation_length) / _checks.positive("length_scale", length_scale)
    rho = np.sqrt(np.multiply.outer(f, ratio) ** 2 + low**2)
    return (1.0 - 0.5 * rho) * np.exp(-rho)


def point_uw_cospectrum(S_u, S_w, correlation):
    """Co-spectrum of u and w at one point, ``Co_uw = -rho_uw sqrt(S_u S_w)`` (thesis section 2.2.3).

    A constant normalised co-spectrum: the u-w coherence of eq. 2.16 is ``rho_uw^2`` at every frequency, and the
    minus sign is the momentum flux towards the ground (gusts faster than the mean come down, ``E[u w] < 0``).
    The quad-spectrum is taken as zero.

    Parameters
    ----------
    S_u, S_w : array_like
        One-sided spectra of u and w at the point [m^2/s^2/Hz].
    correlation : float
        rho_uw [-] in [0, 1).

    Returns
    -------
    numpy.ndarray
        Co_uw [m^2/s^2/Hz], <= 0.
    """
    rho = _checks.nonnegative("correlation", correlation)
    if np.any(rho >= 1):
        raise ValueError(f"correlation must be in [0, 1); got {float(np.max(rho))!r}")
    return -rho * np.sqrt(_checks.nonnegative("S_u", S_u) * _checks.nonnegative("S_w", S_w))
