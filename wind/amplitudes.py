"""Shinozuka-Deodatis complex line amplitudes: the one random input of turbulence for both solvers.

Deodatis (1996), "Simulation of ergodic multivariate stochastic processes", J. Eng. Mech. 122(8), 778-787, with
the double-indexed frequencies, written as one-sided complex lines per Hz (METHODS.md; thesis section 2.3.2).

For a period ``T0`` [s] the lines sit at ``f_k = k / T0``, ``k = 1..K``, ``K = floor(f_max T0)``. The processes of a
block (:meth:`wind.field.WindField.blocks`, ``n_b`` of them) share outer intervals of width ``df_b = n_b / T0``;
within one, line ``k`` carries column ``m = (k - 1) mod n_b`` of the factor ``L(f_k)`` of the block's
cross-spectral matrix (``S = L L^H``, :func:`wind.decomposition.factorise`) with its own phase
``Phi_k ~ U(0, 2 pi)``::

    amplitude[k, j] = sqrt(2 df_b) conj(L_jm(f_k)) exp(i Phi_k),     x_j(t) = Re sum_k amplitude[k, j] exp(2 pi i f_k t)

This is Deodatis's ``2 |H_jm(w_ml)| sqrt(dw) cos(w_ml t - theta_jm + Phi_ml)`` with ``w_ml = (l-1) dw + m dw / n``
(G = 4 pi S0 and dw = 2 pi df_b turn ``2 |H| sqrt(dw)`` into ``|L| sqrt(2 df_b)``). Over the lines of one interval,
``sum conj(a_i) a_j / 2 / df_b = sum_m L_im conj(L_jm) = S_ij`` (csd convention) whatever the phases, with each
column taken at its own line's frequency: the deterministic estimate :meth:`LineAmplitudes.spectral_estimate`.
Different blocks draw independent phases.
"""

from dataclasses import dataclass

import numpy as np

from wind import _checks
from wind.decomposition import factorise_quietly, warn_semi_definite
from wind.field import WindField

DEFAULT_MAX_BYTES = 32 * 2**20
"""Default bound on the working memory of the chunked factorisation [bytes]: small chunks stay in cache (measured
on 201 points x 2 blocks x 3000 lines: 6.8 s with 16 MiB, 8.7 s with 256 MiB, on a loaded machine)."""

_WORK_ARRAYS = 4
"""Arrays of n_b x n_b float64 alive per frequency while a chunk is built and factorised (matrix, coherence
temporary, Cholesky factor and its workspace)."""


@dataclass(frozen=True)
class LineAmplitudes:
    """Complex line amplitudes of one realisation of the turbulence.

    Parameters
    ----------
    frequency : numpy.ndarray, shape (K,)
        Line frequencies ``k / period``, k = 1..K [Hz].
    amplitude : numpy.ndarray, complex, shape (K, n)
        Line amplitudes [m/s], processes in the order of the wind field (``i = c * n_p + p``);
        ``x_j(t) = Re sum_k amplitude[k, j] exp(2 pi i frequency[k] t)``.
    period : float
        T0 [s]: every process is periodic in T0.
    blocks : tuple of tuple of int
        Process indices of each independent block.
    interval_width : tuple of float
        Outer interval width ``n_b / period`` of each block [Hz].
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    period: float
    blocks: tuple
    interval_width: tuple

    def __post_init__(self):
        period = float(_checks.positive("period", self.period))
        frequency = _checks.float_array("frequency", self.frequency, ndim=1)
        K = frequency.size
        if not np.allclose(frequency, np.arange(1, K + 1) / period, rtol=1e-12, atol=0):
            raise ValueError(f"frequency must be k / period for k = 1..{K} with period {period!r} s")
        amplitude = np.asarray(self.amplitude)
        if amplitude.ndim != 2 or amplitude.shape[0] != K:
            raise ValueError(f"amplitude must have shape (K={K}, n); got shape {amplitude.shape}")
        blocks = tuple(tuple(int(i) for i in b) for b in self.blocks)
        covered = sorted(i for b in blocks for i in b)
        if covered != list(range(amplitude.shape[1])):
            raise ValueError(f"blocks must partition the {amplitude.shape[1]} processes; got {blocks!r}")
        width = tuple(float(w) for w in self.interval_width)
        expected = tuple(len(b) / period for b in blocks)
        if len(width) != len(blocks) or not np.allclose(width, expected, rtol=1e-12):
            raise ValueError(f"interval_width must be n_b / period per block = {expected}; got {width}")
        amplitude = np.array(amplitude, dtype=complex)
        for name, value in (("frequency", frequency), ("amplitude", amplitude)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "blocks", blocks)
        object.__setattr__(self, "interval_width", width)

    def spectral_estimate(self, block=0):
        """One-realisation estimate of a block's cross-spectral matrix, per complete outer interval.

        ``S_est[l, i, j] = sum_{k in interval l} conj(a_ki) a_kj / 2 / df_b``: each line carries one column of
        the factor with one phase shared by all processes, so the phases cancel and
        ``S_est = sum_m L_im(f_m) conj(L_jm(f_m))``, the target to within its variation over the interval. Lines
        after the last complete interval are left out.

        Parameters
        ----------
        block : int
            Index into :attr:`blocks`.

        Returns
        -------
        frequency : numpy.ndarray, shape (N,)
            Mean frequency of the lines of each interval [Hz].
        S : numpy.ndarray, complex, shape (N, n_b, n_b)
            [m^2/s^2/Hz], processes in the block's order.
        """
        if not (isinstance(block, (int, np.integer)) and 0 <= block < len(self.blocks)):
            raise ValueError(f"block must be an index in [0, {len(self.blocks)}); got {block!r}")
        processes = self.blocks[block]
        n_b = len(processes)
        intervals = self.frequency.size // n_b
        lines = self.amplitude[: intervals * n_b, processes].reshape(intervals, n_b, n_b)
        S = np.einsum("lki,lkj->lij", np.conj(lines), lines) / (2.0 * self.interval_width[block])
        return self.frequency[: intervals * n_b].reshape(intervals, n_b).mean(axis=1), S


def line_amplitudes(field, duration, f_max, seed, max_bytes=DEFAULT_MAX_BYTES):
    """Draw the line amplitudes of one realisation of a wind field.

    Parameters
    ----------
    field : WindField
        The wind field.
    duration : float
        Period T0 of the realisation [s], > 0.
    f_max : float
        Highest frequency simulated [Hz]; K = floor(f_max T0) lines (at least the largest block size).
    seed : int or None
        Seed of ``numpy.random.default_rng``: the phases are drawn first, ``(n_blocks, K)`` at once, so the result
        does not depend on ``max_bytes``.
    max_bytes : int
        Bound on the working memory of the factorisation [bytes]: frequencies are processed in chunks of
        ``max_bytes // (4 * 8 * n_b^2)`` (about four float64 n_b x n_b arrays per frequency). The result itself
        takes ``16 K n`` bytes.

    Returns
    -------
    LineAmplitudes

    Warns
    -----
    wind.decomposition.SemiDefiniteWarning
        Once, when some of the matrices were only semi-definite.
    """
    if not isinstance(field, WindField):
        raise ValueError(f"field must be a WindField; got {type(field).__name__}")
    period = float(_checks.positive("duration", duration))
    f_max = float(_checks.positive("f_max", f_max))
    max_bytes = int(_checks.positive("max_bytes", max_bytes))
    # The 1e-9 absorbs rounding in f_max * T0 when it is meant to be an integer (5 Hz x 600 s = 3000 lines).
    K = int(np.floor(f_max * period + 1e-9))
    blocks = field.blocks()
    largest = max(len(b) for b in blocks)
    if K < largest:
        raise ValueError(f"f_max * duration = {f_max * period:g} gives K = {K} lines, fewer than the {largest} "
                         "processes of a block: raise f_max or duration")
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=(len(blocks), K))
    frequency = np.arange(1, K + 1) / period
    amplitude = np.empty((K, field.n_processes), dtype=complex)
    fallback = np.zeros(K, dtype=bool)
    for b, processes in enumerate(blocks):
        amplitude[:, processes], used_eigen = _block_lines(
            lambda f, processes=processes: field._cospectral_matrix(f, processes),
            len(processes), frequency, phases[b], max_bytes)
        fallback |= used_eigen
    warn_semi_definite(fallback, frequency)
    return LineAmplitudes(frequency=frequency, amplitude=amplitude, period=period, blocks=blocks,
                          interval_width=tuple(len(b) / period for b in blocks))


def _block_lines(cross_spectrum, n_b, frequency, phases, max_bytes):
    """Lines of one block: ``cross_spectrum(f) -> (n_f, n_b, n_b)`` the block's matrix (csd convention),
    ``frequency`` the K line frequencies k / T0 and ``phases`` their K phases. Returns (amplitude (K, n_b), the
    bool mask of frequencies factorised by eigen-decomposition)."""
    K = frequency.size
    df_b = n_b * frequency[0]
    chunk = max(1, max_bytes // (_WORK_ARRAYS * 8 * n_b * n_b))
    column = np.arange(K) % n_b
    amplitude = np.empty((K, n_b), dtype=complex)
    fallback = np.zeros(K, dtype=bool)
    for start in range(0, K, chunk):
        lines = slice(start, min(start + chunk, K))
        L, fallback[lines] = factorise_quietly(cross_spectrum(frequency[lines]), frequency[lines],
                                                     check_hermitian=False)
        selected = L[np.arange(L.shape[0]), :, column[lines]]
        amplitude[lines] = np.sqrt(2.0 * df_b) * np.conj(selected) * np.exp(1j * phases[lines])[:, np.newaxis]
    return amplitude, fallback
