"""Shinozuka-Deodatis complex line amplitudes: the one random input of turbulence for both solvers (double
indexing, the default), and the single-indexed spectral representation for wind fields alone.

Deodatis (1996), "Simulation of ergodic multivariate stochastic processes", J. Eng. Mech. 122(8), 778-787, with
the double-indexed frequencies, written as one-sided complex lines per Hz (docs/methods.md; thesis section 2.3.2).

For a period ``T0`` [s] the lines sit at ``f_k = k / T0``, ``k = 1..K``, ``K = floor(f_max T0)``. The processes of a
block (:meth:`wind.field.WindField.blocks`, ``n_b`` of them) share outer intervals of width ``df_b = n_b / T0``;
within interval ``l`` (lines ``k = l n_b + m + 1``, ``m = 0..n_b-1``), line ``k`` carries column ``m`` of a factor
``L`` of the block's cross-spectral matrix (``S = L L^H``, :func:`wind.decomposition.factorise`) with its own phase
``Phi_k ~ U(0, 2 pi)``::

    amplitude[k, j] = sqrt(2 df_b) conj(L_jm(f)) exp(i Phi_k),     x_j(t) = Re sum_k amplitude[k, j] exp(2 pi i f_k t)

This is Deodatis's ``2 |H_jm(w_ml)| sqrt(dw) cos(w_ml t - theta_jm + Phi_ml)`` with ``w_ml = (l-1) dw + m dw / n``
(G = 4 pi S0 and dw = 2 pi df_b turn ``2 |H| sqrt(dw)`` into ``|L| sqrt(2 df_b)``).

The period and the record. Deodatis's period is ``T0 = n 2 pi / dw = n_b / df_b``: each process is resolved at the
outer interval ``df_b``, not at ``1 / T0``. A record of duration ``T`` resolves a spectrum at ``1 / T``, so the
default period is ``T0 = n_max T`` (``n_max`` the largest block; its ``df_b = 1 / T``) and the record is the first
``T`` seconds of the period. ``T0 = T`` (what a period equal to the record gives) makes ``df_b = n_b / T``: for the
71 points of IABSE step 2a over 600 s, 0.118 Hz, far coarser than the spectra and the coherence at low frequency,
and the first lines then carry nearly coherent low-frequency energy over a whole interval (std 30 % high).

Where the factor is evaluated (``factor_at``):

- ``"interval"`` (default): once per outer interval, at the mean frequency of its lines
  ``f_l = (l n_b + (n_b + 1) / 2) / T0``, for all its columns. Then ``sum_m |L_jm(f_l)|^2 = S_jj(f_l)`` exactly, the
  one-realisation estimate of the interval is ``S(f_l)`` exactly, and the variance is the midpoint-rule integral
  ``sum_l S_jj(f_l) df_b`` of the target. Cost ``N`` factorisations of ``n_b x n_b`` for ``N = K / n_b`` intervals.
- ``"line"``: each column at its own line's frequency (Deodatis exactly). ``n_b`` times more factorisations
  (``N n_b^4 / 3`` flops); the interval's estimate is ``sum_m L_m(f_m) L_m(f_m)^H``, equal to the target only to
  its variation over the interval.

Measured on IABSE step 2a (71 points, u and w blocks, U = 30 m/s, T0 = 71 x 600 s, lines to 1 Hz: 42 600 per
block) on the 2-core development machine, 2026-12-12, shared with other jobs: ``"interval"`` 0.76 s, ``"line"``
8.8 s. Std carried by the lines against the band-limited target: ``"interval"`` -0.017 % (u) and -0.002 % (w) at
every point; ``"line"`` +1.1 to +1.6 % (u) and +0.13 to +0.18 % (w): at df_b = 1/600 Hz the Davenport coherence of
points 2.7 km apart still falls from 1 to 0.2 across the first interval (C_u f r / U = 1.5 at its end), and the
columns taken at their own frequencies there no longer add up to S_jj. Cheaper and closer: ``"interval"`` is the
default. A partial last interval (``K`` not a multiple of ``n_b``) keeps the factor of its complete interval for
the lines it has.

Which column each line carries (``column_order``). ``"natural"``: line m of an interval carries column m (above).
Then process j's energy on that line is ``df_b |L_jm|^2``, not ``df_b S_jj / n_b``, and a response that sees only a
few lines of an interval (a resonance narrower than ``df_b``) gets systematically more or less than the target for
every seed. ``"drawn"`` (default, :data:`DEFAULT_COLUMN_ORDER`): the columns are assigned to the interval's lines by
a permutation drawn per interval from the seed, so that every line carries ``S(f_l) / T0`` in expectation
(``E |L_j,pi(m)|^2 = S_jj / n_b``) while each interval's one-realisation estimate stays ``S(f_l)`` exactly.
``factor_at="line"`` needs ``"natural"``.

Which factor. Where the block is a Markov chain (:meth:`wind.field.WindField.markov_chain`: Davenport's coherence
along a line at one speed) its factor is the closed form :meth:`wind.field.WindField.chain_factor`, O(n) per row and
interval; elsewhere the Cholesky factorisation of the block's matrix (:func:`wind.decomposition.factorise`).

Different blocks draw independent phases. The phases are drawn first, ``(n_blocks, K)`` at once, then the column
permutations of every interval of every block, so a realisation does not depend on how it is evaluated (chunks of
frequencies, of processes, one block at a time).

Single indexing (``indexing="single"``, :class:`SingleLineDraw`): the classical spectral representation (Shinozuka
& Jan 1972, Veers 1988; Shinozuka & Deodatis 1991 section 4), every column of the factor on every line, each with a
phase of its own::

    amplitude[k, j] = sqrt(2 / T0) sum_m conj(L_jm(f_k)) exp(i phi_km),     phi_km ~ U(0, 2 pi) independent

with the factor at the line's own frequency. Over the phases ``E[conj(a_ki) a_kj] = (2 / T0) S_ij(f_k)`` on every
line, so the lines can be ``1 / T0`` apart with ``T0`` the record itself (the default period of single indexing,
:func:`default_period`; any ``T0 >= duration`` may be given): ``n_max`` times fewer lines than double indexing's
default. Where the block is a Markov chain the factor is never formed: ``L xi`` is the forward recurrence of
:meth:`wind.markov.MarkovChain.applied` (``c_0 = xi_0``, ``c_p = rho_{p-1} c_{p-1} + s_p xi_p`` in chain order,
times the root spectra), O(n_b) per line on ``n_max`` times fewer lines, and each process's history is one FFT of
the period (double-indexed, ``n_b / 2`` FFTs of length ``T0 / (n_b dt)`` per process); elsewhere (towers, coupled
u-w, varying speed) a Cholesky factorisation per line, batched in chunks of lines.

What single indexing does not give, and why double indexing is the default (Deodatis 1996): the columns of a line
share its frequency, so their cross terms do not average out over the period: one realisation's variance of every
process but the factor's first, and its cross-correlations, are random over the period, equal to the target only in
expectation over the phases (not ergodic in correlation; each line's energy varies less than a Gaussian record's
periodogram, so a record's std varies at most as a measured record's does), where double
indexing's are the target over ``T0`` for every seed (each line one column at its own frequency). And its lines are
``1 / T`` apart, against ``1 / (n_max T)``: a response whose resonance is narrower than ``1 / T`` (2 zeta f = 3e-4
Hz for step 2a's lateral mode at 15 m/s against 1 / 600 s) sees a few lines and, in the periodic steady state of the
time domain, their spacing. Single indexing is for wind fields alone (``buffet wind --indexing single``): the
time-domain solvers keep the double-indexed lines. ``factor_at`` and ``column_order`` say how an outer interval's
lines share the factor's columns, and are refused with single indexing.
"""

from dataclasses import dataclass

import numpy as np

from buffet.wind import _checks
from buffet.wind.decomposition import factorise_quietly, warn_semi_definite
from buffet.wind.field import WindField

FACTOR_AT = ("interval", "line")
"""Where the factor of the cross-spectral matrix is evaluated: once per outer interval, or at every line."""

DEFAULT_FACTOR_AT = "interval"

COLUMN_ORDERS = ("drawn", "natural")
"""Which factor column each line of an outer interval carries: a permutation drawn from the seed per interval, or
column m on the interval's line m (Deodatis's assignment)."""

DEFAULT_COLUMN_ORDER = "drawn"

INDEXINGS = ("double", "single")
"""How the lines carry the factor's columns: one column per line over outer intervals (Deodatis 1996, the
default), or every column on every line (Shinozuka & Jan 1972, Veers 1988); module docstring."""

DEFAULT_INDEXING = "double"

DEFAULT_MAX_BYTES = 32 * 2**20
"""Default bound on the working memory of the chunked factorisation [bytes]: small chunks stay in cache (measured
on 201 points x 2 blocks x 3000 lines: 6.8 s with 16 MiB, 8.7 s with 256 MiB, on a loaded machine)."""

_WORK_ARRAYS = 4
"""Arrays of n_b x n_b float64 alive per frequency while a chunk is built and factorised (matrix, coherence
temporary, Cholesky factor and its workspace)."""

_CHAIN_WORK_ARRAYS = 4
"""Arrays of n_b float64 alive per frequency while a chain's closed-form factor rows are formed into the result
(the state of the recurrence, its link factors, the innovations and the column positions)."""

LINE_ROUNDING = 1e-9
"""Absorbs rounding in f_max * T0 when it is meant to be an integer (5 Hz x 600 s = 3000 lines)."""


def default_period(field, duration, indexing=DEFAULT_INDEXING):
    """Default period [s]: ``T0 = n_max duration`` with double indexing (the largest block's outer interval is
    ``1 / duration``), the record itself, ``T0 = duration``, with single indexing (every line ``1 / duration``
    apart carries every column).

    Parameters
    ----------
    field : WindField
    duration : float
        Record length [s], > 0.
    indexing : str
        ``"double"`` (default) or ``"single"``.
    """
    if not isinstance(field, WindField):
        raise ValueError(f"field must be a WindField; got {type(field).__name__}")
    duration = float(_checks.positive("duration", duration))
    if _check_indexing(indexing) == "single":
        return duration
    return max(len(b) for b in field.blocks()) * duration


def _check_indexing(indexing):
    if indexing not in INDEXINGS:
        raise ValueError(f"indexing must be one of {INDEXINGS}; got {indexing!r}")
    return indexing


def indexing_settings(indexing, factor_at=None, column_order=None):
    """``(factor_at, column_order)`` of an indexing, validated: the double-indexed defaults where None; both None
    with single indexing, which refuses them (they say which frequency and which line of an outer interval each
    column of the factor gets, and a single-indexed line carries every column, factorised at its own frequency).

    Parameters
    ----------
    indexing : str
        ``"double"`` or ``"single"`` (:data:`INDEXINGS`).
    factor_at, column_order : str or None
        As for :func:`draw_lines`.
    """
    if _check_indexing(indexing) == "single":
        given = [f"{name}={value!r}" for name, value in (("factor_at", factor_at), ("column_order", column_order))
                 if value is not None]
        if given:
            raise ValueError(f"{', '.join(given)}: applies to indexing='double' only (a single-indexed line carries "
                             "every column of the factor, evaluated at its own frequency); leave it unset")
        return None, None
    factor_at = _check_factor_at(DEFAULT_FACTOR_AT if factor_at is None else factor_at)
    return factor_at, _check_column_order(DEFAULT_COLUMN_ORDER if column_order is None else column_order, factor_at)


def interval_frequencies(frequency, n_b) -> np.ndarray:
    """Mean frequency of the lines of each outer interval of ``n_b`` lines, ``f_l = (l n_b + (n_b + 1) / 2) / T0``
    [Hz], (N,) with ``N = ceil(K / n_b)``: where ``factor_at="interval"`` evaluates a block's factor (a partial last
    interval keeps the frequency of a complete one).

    Parameters
    ----------
    frequency : (K,) array [Hz]
        The lines ``k / T0``, k = 1..K.
    n_b : int
        Processes of the block: lines per interval.
    """
    intervals = -(-np.size(frequency) // n_b)
    return frequency[0] * (np.arange(intervals) * n_b + 0.5 * (n_b + 1))


def _check_factor_at(factor_at):
    if factor_at not in FACTOR_AT:
        raise ValueError(f"factor_at must be one of {FACTOR_AT}; got {factor_at!r}")
    return factor_at


def _check_column_order(column_order, factor_at):
    if column_order not in COLUMN_ORDERS:
        raise ValueError(f"column_order must be one of {COLUMN_ORDERS}; got {column_order!r}")
    if factor_at == "line" and column_order != "natural":
        raise ValueError(f"factor_at='line' evaluates column m at the frequency of line m of its interval, so it "
                         f"needs column_order='natural'; got column_order={column_order!r}")
    return column_order


def _check_period(duration, period):
    duration = float(_checks.positive("duration", duration))
    period = float(_checks.positive("period", period))
    if duration > period * (1 + 1e-12):
        raise ValueError(f"duration = {duration!r} s is longer than the period T0 = {period!r} s of the simulated "
                         "process, so the record would repeat itself; use a period of at least the duration")
    return duration, period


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
    duration : float
        Record length the lines were drawn for [s], at most the period (the record is the first part of it).
    blocks : tuple of tuple of int
        Process indices of each independent block.
    interval_width : tuple of float
        Outer interval width ``n_b / period`` of each block [Hz]; ``1 / period`` with single indexing (each line
        carries every column).
    factor_at : str or None
        ``"interval"`` or ``"line"`` (module docstring); None with single indexing.
    column_order : str or None
        ``"drawn"`` or ``"natural"``: how the lines of an interval took the factor's columns (module docstring);
        None with single indexing.
    indexing : str
        ``"double"`` (default) or ``"single"`` (module docstring).
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    period: float
    duration: float
    blocks: tuple
    interval_width: tuple
    factor_at: str | None
    column_order: str | None = DEFAULT_COLUMN_ORDER
    indexing: str = DEFAULT_INDEXING

    def __post_init__(self):
        duration, period = _check_period(self.duration, self.period)
        if _check_indexing(self.indexing) == "single":
            indexing_settings("single", self.factor_at, self.column_order)
        else:
            _check_factor_at(self.factor_at)
            _check_column_order(self.column_order, self.factor_at)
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
        expected = tuple((1 if self.indexing == "single" else len(b)) / period for b in blocks)
        if len(width) != len(blocks) or not np.allclose(width, expected, rtol=1e-12):
            raise ValueError(f"interval_width must be {'1' if self.indexing == 'single' else 'n_b'} / period per "
                             f"block = {expected} ({self.indexing} indexing); got {width}")
        amplitude = np.array(amplitude, dtype=complex)
        for name, value in (("frequency", frequency), ("amplitude", amplitude)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "blocks", blocks)
        object.__setattr__(self, "interval_width", width)

    def spectral_estimate(self, block=0):
        """One-realisation estimate of a block's cross-spectral matrix, per complete outer interval.

        ``S_est[l, i, j] = sum_{k in interval l} conj(a_ki) a_kj / 2 / df_b``: each line carries one column of
        the factor with one phase shared by all processes, so the phases cancel and
        ``S_est = sum_m L_im conj(L_jm)`` whichever line carries which column: the target at the interval's mean
        frequency exactly with ``factor_at="interval"``, to within its variation over the interval with
        ``"line"``. Lines after the last complete interval are left out. Double indexing only: a single-indexed
        line carries every column, each with its own phase, so one realisation estimates nothing exactly (the
        expectation over the phases is the target).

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
        _check_block(block, self.blocks)
        if self.indexing == "single":
            raise ValueError("spectral_estimate: single-indexed lines give no exact one-realisation estimate (every "
                             "column on every line with its own phase); average conj(a_i) a_j / (2 df) over seeds")
        processes = self.blocks[block]
        n_b = len(processes)
        intervals = self.frequency.size // n_b
        lines = self.amplitude[: intervals * n_b, processes].reshape(intervals, n_b, n_b)
        S = np.einsum("lki,lkj->lij", np.conj(lines), lines) / (2.0 * self.interval_width[block])
        return self.frequency[: intervals * n_b].reshape(intervals, n_b).mean(axis=1), S


def _check_block(block, blocks):
    if isinstance(block, bool) or not (isinstance(block, (int, np.integer)) and 0 <= block < len(blocks)):
        raise ValueError(f"block must be an index in [0, {len(blocks)}); got {block!r}")


@dataclass(frozen=True)
class LineDraw:
    """One realisation before its amplitudes are evaluated: the line grid and the phases of every block.

    Built by :func:`draw_lines`. :meth:`block_lines` evaluates the amplitudes of one block, or of some of its
    processes, bit for bit the columns of :meth:`amplitudes` (the realisation does not depend on the chunking).

    Parameters
    ----------
    field : WindField
    duration, period : float
        Record length and period T0 [s], duration <= period.
    frequency : numpy.ndarray, shape (K,)
        Line frequencies ``k / period`` [Hz].
    phases : numpy.ndarray, shape (n_blocks, K)
        ``Phi_k`` of each block [rad].
    factor_at : str
        ``"interval"`` or ``"line"``.
    column_order : str
        ``"drawn"`` or ``"natural"`` (module docstring).
    columns : tuple of numpy.ndarray or None
        With ``"drawn"``, per block the (N, n_b) int array whose row l is the permutation of the factor's columns
        over the lines of interval l (line m carries column ``columns[b][l, m]``); None with ``"natural"``.
    """

    field: WindField
    duration: float
    period: float
    frequency: np.ndarray
    phases: np.ndarray
    factor_at: str
    column_order: str
    columns: tuple | None

    def __post_init__(self):
        if not isinstance(self.field, WindField):
            raise ValueError(f"field must be a WindField; got {type(self.field).__name__}")
        duration, period = _check_period(self.duration, self.period)
        _check_factor_at(self.factor_at)
        _check_column_order(self.column_order, self.factor_at)
        frequency = _checks.float_array("frequency", self.frequency, ndim=1)
        if not np.allclose(frequency, np.arange(1, frequency.size + 1) / period, rtol=1e-12, atol=0):
            raise ValueError(f"frequency must be k / period for k = 1..{frequency.size} with period {period!r} s")
        phases = _checks.float_array("phases", self.phases, shape=(len(self.field.blocks()), frequency.size))
        largest = max(len(b) for b in self.field.blocks())
        if frequency.size < largest:
            raise ValueError(f"{frequency.size} lines are fewer than the {largest} processes of a block: raise "
                             "f_max or the period")
        for name, value in (("frequency", frequency), ("phases", phases)):
            value = np.array(value)
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "columns", _checked_columns(self.columns, self.column_order, self.field.blocks(),
                                                             frequency.size))

    @property
    def blocks(self):
        return self.field.blocks()

    @property
    def interval_width(self):
        """Outer interval width ``n_b / period`` of each block [Hz]."""
        return tuple(len(b) / self.period for b in self.blocks)

    def block_factor(self, block, rows=None, max_bytes=DEFAULT_MAX_BYTES):
        """The factor columns of one block's lines, interval by interval, without phases or the semi-definite
        warning.

        ``W[l, j, m] = conj(L_jc)`` of line ``k = l n_b + m + 1`` (zero past line K), ``c = m`` with
        ``column_order="natural"`` and ``c = columns[block][l, m]`` with ``"drawn"``, the factor evaluated per
        :attr:`factor_at`: ``amplitude[k, j] = sqrt(2 df_b) W[l, j, m] exp(i Phi_k)`` (:meth:`phased`). It is the
        layout the FFT form of the histories transforms (Deodatis's ``B_jm(l)``). The factor is the closed form of
        :meth:`wind.field.WindField.chain_factor` where the block is a Markov chain, the Cholesky factor of the
        block's cross-spectral matrix (:func:`wind.decomposition.factorise`) elsewhere.

        Parameters
        ----------
        block : int
            Index into :attr:`blocks`.
        rows : slice, sequence of int or None
            Positions within the block of the processes wanted (all when None). The whole matrix is factorised
            whatever ``rows`` is, so asking for rows in several calls costs the factorisation each time.
        max_bytes : int
            Bound on the working memory of the factorisation [bytes]: frequencies are processed in chunks of
            ``max_bytes // (4 * 8 * n_b^2)`` (``max_bytes // (4 * 8 * n_b)`` for a chain, whose rows are formed in
            the result).

        Returns
        -------
        W : numpy.ndarray, shape (N, n_rows, n_b), dtype of the cross-spectral matrix
            ``N = ceil(K / n_b)`` intervals.
        fallback : numpy.ndarray, bool
            Where the factorisation needed the eigen-decomposition, per evaluation frequency.
        evaluated : numpy.ndarray
            The evaluation frequencies [Hz]: the lines, or the intervals' mean frequencies.
        """
        _check_block(block, self.blocks)
        processes = self.blocks[block]
        max_bytes = int(_checks.positive("max_bytes", max_bytes))
        n_b = len(processes)
        rows = np.arange(n_b)[slice(None) if rows is None else rows]
        columns = None if self.columns is None else self.columns[block]
        if self.field.markov_chain(block) is not None:
            return _chain_block_factor(lambda f, part, out: self.field.chain_factor(
                f, block, rows, None if columns is None else columns[part], out), n_b, rows.size, self.frequency,
                self.factor_at, max(1, max_bytes // (_CHAIN_WORK_ARRAYS * 8 * n_b)))
        factor = dense_factor(lambda f: self.field._cospectral_matrix(f, processes), rows)
        return _block_factor(factor, n_b, rows.size, self.frequency, self.factor_at,
                             max(1, max_bytes // (_WORK_ARRAYS * 8 * n_b * n_b)), columns)

    def chain_rows(self, block):
        """The rows ``W[:, j, :].T`` (n_b, N) of :meth:`block_factor` for a chain block with
        ``factor_at="interval"``, one at a time in chain order: yields ``(j, row)``, j the position in the block, bit
        for bit the rows of :meth:`block_factor` (the same recurrence), with the memory of one row instead of the
        whole factor.
        None when the block is not a chain or the factor is evaluated per line."""
        _check_block(block, self.blocks)
        if self.factor_at != "interval" or self.field.markov_chain(block) is None:
            return None
        n_b = len(self.blocks[block])
        K = self.frequency.size
        intervals = -(-K // n_b)
        evaluated = interval_frequencies(self.frequency, n_b)
        columns = None if self.columns is None else self.columns[block]

        def rows():
            for j, row in self.field.chain_rows(evaluated, block, columns):
                row[K - (intervals - 1) * n_b:, -1] = 0.0  # the columns of a partial last interval past line K
                yield j, row
        return rows()

    def unit_phasors(self, block):
        """``sqrt(2 df_b) exp(i Phi_k)`` of a block's lines in the interval layout, (N, 1, n_b) complex (zero past
        line K): :meth:`block_factor`'s ``W`` times these are the amplitudes."""
        _check_block(block, self.blocks)
        n_b = len(self.blocks[block])
        K = self.frequency.size
        intervals = -(-K // n_b)
        phasor = np.zeros(intervals * n_b, dtype=complex)
        phasor[:K] = np.sqrt(2.0 * self.interval_width[block]) * np.exp(1j * self.phases[block])
        return phasor.reshape(intervals, 1, n_b)

    def phased(self, block, W, out=None):
        """The amplitudes ``W * unit_phasors(block)`` of :meth:`block_factor`'s ``W`` (N, n_rows, n_b), in the
        same layout, complex; into ``out`` (any array of that shape, e.g. a view of an FFT buffer) when given."""
        phasor = self.unit_phasors(block)
        if W.ndim != 3 or W.shape[0] != phasor.shape[0] or W.shape[2] != phasor.shape[2]:
            raise ValueError(f"W must have shape ({phasor.shape[0]}, n_rows, {phasor.shape[2]}); got {W.shape}")
        return np.multiply(W, phasor, out=out)

    def block_lines(self, block, rows=None, max_bytes=DEFAULT_MAX_BYTES):
        """Line amplitudes of one block (or of some of its processes), without the semi-definite warning.

        Parameters and the returned ``fallback`` and ``evaluated`` as for :meth:`block_factor`.

        Returns
        -------
        amplitude : numpy.ndarray, complex, shape (K, n_rows)
        fallback, evaluated : numpy.ndarray
        """
        W, fallback, evaluated = self.block_factor(block, rows, max_bytes)
        lines = np.ascontiguousarray(self.phased(block, W).transpose(0, 2, 1))
        return lines.reshape(-1, W.shape[1])[: self.frequency.size], fallback, evaluated

    def projected(self, block, projection, max_bytes=DEFAULT_MAX_BYTES):
        """The block's line amplitudes times a real projection, ``lines @ projection`` (K, q), without forming the
        (K, n_b) lines: what a linear load of the processes needs (the modal buffeting forces of
        :mod:`timedomain.loads`).

        Each line carries one column c of the interval's factor times its phasor, so its projection is
        ``sqrt(2 df_b) exp(i Phi_k) (W^T projection)[m]``: one (n_b, q) product per interval instead of one per line.
        For a chain (:meth:`wind.field.WindField.markov_chain`, ``factor_at="interval"``) ``F^T diag(g) projection``
        is the backward recurrence of :meth:`wind.markov.MarkovChain.transpose_product`, O(n_b q) per interval
        instead of O(n_b^2 q); elsewhere the factor of :meth:`block_factor` times the projection.

        Parameters
        ----------
        block : int
            Index into :attr:`blocks`.
        projection : (n_b, q) real array
            Rows in the block's order of processes.
        max_bytes : int
            Bound on the working memory [bytes]: intervals are processed in chunks of
            ``max_bytes // (4 * 8 * n_b * q)`` (and as :meth:`block_factor` on the dense path).

        Returns
        -------
        lines : (K, q) complex array
            Equal to ``block_lines(block)[0] @ projection`` to rounding.
        variance : (n_b,) array
            The variance each process's lines carry, ``sum_k |a_kj|^2 / 2`` [units of the lines squared]:
            ``df_b sum_l S_jj(f_l)`` over the complete intervals (``sum_m |L_jm|^2 = S_jj`` for any factor), plus the
            lines of a partial last one.
        fallback, evaluated : as for :meth:`block_factor`.
        """
        _check_block(block, self.blocks)
        n_b = len(self.blocks[block])
        projection = np.asarray(projection, dtype=float)
        if projection.ndim != 2 or projection.shape[0] != n_b:
            raise ValueError(f"projection must have shape ({n_b}, q); got shape {projection.shape}")
        max_bytes = int(_checks.positive("max_bytes", max_bytes))
        K, q = self.frequency.size, projection.shape[1]
        intervals = -(-K // n_b)
        chain = self.field.markov_chain(block) if self.factor_at == "interval" else None
        if chain is None:
            W, fallback, evaluated = self.block_factor(block, max_bytes=max_bytes)
            G = np.matmul(W.transpose(0, 2, 1), projection)  # (N, n_b, q): (W^T projection)[l, m]
            variance = self.interval_width[block] * (np.abs(W) ** 2).sum(axis=(0, 2))
        else:
            evaluated = interval_frequencies(self.frequency, n_b)
            fallback = np.zeros(intervals, dtype=bool)
            columns = None if self.columns is None else self.columns[block]
            G = np.empty((intervals, n_b, q))
            chunk = max(1, max_bytes // (_CHAIN_WORK_ARRAYS * 8 * n_b * max(q, 1)))
            for start in range(0, intervals, chunk):
                part = slice(start, min(start + chunk, intervals))
                V = np.broadcast_to(projection[:, np.newaxis, :], (n_b, part.stop - start, q))
                X = self.field.chain_transpose_product(evaluated[part], block, V)  # (chain column, interval, q)
                if columns is None:
                    G[part] = X.transpose(1, 0, 2)
                else:
                    G[part] = X[columns[part], np.arange(part.stop - start)[:, np.newaxis]]
            # the complete intervals carry S_jj(f_l) each, exactly; the partial last one its own columns
            last = self.field.chain_factor(evaluated[-1:], block, columns=None if columns is None else
                                           columns[-1:])[0]
            last[:, K - (intervals - 1) * n_b:] = 0.0
            spectra = self.field.point_spectra(evaluated[:-1]).reshape(intervals - 1, -1)[:, list(self.blocks[block])]
            variance = self.interval_width[block] * (spectra.sum(axis=0) + (last ** 2).sum(axis=1))
        lines = G.reshape(intervals * n_b, q)[:K] * self.unit_phasors(block).reshape(-1)[:K, np.newaxis]
        return lines, variance, fallback, evaluated

    def amplitudes(self, max_bytes=DEFAULT_MAX_BYTES):
        """Every line amplitude, :class:`LineAmplitudes` (takes ``16 K n`` bytes); one
        :class:`wind.decomposition.SemiDefiniteWarning` when some matrices were only semi-definite."""
        return LineAmplitudes(frequency=self.frequency, amplitude=_every_line(self, max_bytes), period=self.period,
                              duration=self.duration, blocks=self.blocks, interval_width=self.interval_width,
                              factor_at=self.factor_at, column_order=self.column_order)


@dataclass(frozen=True)
class SingleLineDraw:
    """One single-indexed realisation before its amplitudes are evaluated (Shinozuka & Jan 1972, Veers 1988; module
    docstring): the line grid and one phase per line and factor column.

    Built by :func:`draw_lines` with ``indexing="single"``. Line ``k`` (at ``f_k = k / T0``) carries every column
    of the factor ``L(f_k)`` of the block's cross-spectral matrix, each with its own phase::

        amplitude[k, j] = sqrt(2 / T0) sum_m conj(L_jm(f_k)) exp(i phi_km)

    :meth:`block_lines` evaluates the amplitudes of a block, or of some of its processes, bit for bit the columns
    of :meth:`amplitudes` (the realisation does not depend on the chunking).

    Parameters
    ----------
    field : WindField
    duration, period : float
        Record length and period T0 [s], duration <= period.
    frequency : numpy.ndarray, shape (K,)
        Line frequencies ``k / period`` [Hz].
    phases : numpy.ndarray, shape (K, n)
        ``phi_km`` [rad]: column ``i = blocks[b][m]`` holds the phases of column m of block b's factor (chain
        column m, the m-th point of the chain, for a Markov-chain block; the Cholesky factor's column m in the
        block's order elsewhere).
    """

    field: WindField
    duration: float
    period: float
    frequency: np.ndarray
    phases: np.ndarray

    def __post_init__(self):
        if not isinstance(self.field, WindField):
            raise ValueError(f"field must be a WindField; got {type(self.field).__name__}")
        duration, period = _check_period(self.duration, self.period)
        frequency = _checks.float_array("frequency", self.frequency, ndim=1)
        if frequency.size < 1 or not np.allclose(frequency, np.arange(1, frequency.size + 1) / period, rtol=1e-12,
                                                 atol=0):
            raise ValueError(f"frequency must be k / period for k = 1..K, K >= 1, with period {period!r} s")
        phases = _checks.float_array("phases", self.phases, shape=(frequency.size, self.field.n_processes))
        for name, value in (("frequency", frequency), ("phases", phases)):
            value = np.array(value)
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "period", period)

    indexing = "single"

    @property
    def blocks(self):
        return self.field.blocks()

    def unit_phasors(self, block, lines=slice(None)):
        """``sqrt(2 / T0) exp(i phi_km)`` of a block's factor columns at the ``lines`` wanted, (n_lines, n_b)
        complex: the factor applied to these is the amplitudes."""
        _check_block(block, self.blocks)
        phases = np.take(self.phases[lines], self.blocks[block], axis=1)
        phasor = np.empty(phases.shape, dtype=complex)
        np.cos(phases, out=phasor.real)  # a third of the time of np.exp(1j * phases)
        np.sin(phases, out=phasor.imag)
        phasor *= np.sqrt(2.0 / self.period)
        return phasor

    def chain_lines(self, block, phasor=None):
        """The amplitudes of a Markov-chain block one process at a time in chain order, by the forward recurrence
        of :meth:`wind.field.WindField.chain_applied` over all lines at once: yields ``(j, amplitude)``, j the
        position in the block and ``amplitude`` (K,) complex a new array, bit for bit the columns of
        :meth:`block_lines`. None when the block is not a chain. ``phasor``: the block's :meth:`unit_phasors`,
        when already formed."""
        _check_block(block, self.blocks)
        if self.field.markov_chain(block) is None:
            return None
        phasor = self.unit_phasors(block) if phasor is None else phasor
        return self.field.chain_applied(self.frequency, block, phasor)

    def block_lines(self, block, rows=None, max_bytes=DEFAULT_MAX_BYTES):
        """Line amplitudes of one block (or of some of its processes), without the semi-definite warning.

        Where the block is a Markov chain, the closed-form factor applied to the phasors (:meth:`chain_lines`,
        O(n_b) per line); elsewhere a Cholesky factorisation per line (:func:`wind.decomposition.factorise`),
        batched ``max_bytes // (4 * 8 n_b^2)`` lines at a time, applied to the phasors of all the block's
        processes whatever ``rows`` is (so each process gets the same operations in any chunk).

        Parameters
        ----------
        block : int
            Index into :attr:`blocks`.
        rows : slice, sequence of int or None
            Positions within the block of the processes wanted (all when None).
        max_bytes : int
            Bound on the working memory of the factorisation [bytes].

        Returns
        -------
        amplitude : numpy.ndarray, complex, shape (K, n_rows)
        fallback : numpy.ndarray, bool, shape (K,)
            Where the factorisation needed the eigen-decomposition.
        evaluated : numpy.ndarray, shape (K,)
            The frequencies factorised [Hz]: the lines.
        """
        _check_block(block, self.blocks)
        max_bytes = int(_checks.positive("max_bytes", max_bytes))
        n_b = len(self.blocks[block])
        rows = np.arange(n_b)[slice(None) if rows is None else rows]
        K = self.frequency.size
        amplitude = np.empty((K, rows.size), dtype=complex)
        fallback = np.zeros(K, dtype=bool)
        chain = self.chain_lines(block)
        if chain is not None:
            wanted = {int(j): r for r, j in enumerate(rows)}
            for j, values in chain:
                if j in wanted:
                    amplitude[:, wanted[j]] = values
            return amplitude, fallback, self.frequency
        processes = self.blocks[block]
        chunk = max(1, max_bytes // (_WORK_ARRAYS * 8 * n_b * n_b))
        for start in range(0, K, chunk):
            part = slice(start, min(start + chunk, K))
            L, fallback[part] = factorise_quietly(self.field._cospectral_matrix(self.frequency[part], processes),
                                                  self.frequency[part], check_hermitian=False)
            phasor = self.unit_phasors(block, part)[:, :, np.newaxis]
            if np.iscomplexobj(L):
                applied = np.conj(L) @ phasor
            else:  # a real factor on the real and imaginary parts: no complex copy of L
                applied = L @ np.concatenate([phasor.real, phasor.imag], axis=2)
                applied = applied[:, :, :1] + 1j * applied[:, :, 1:]
            amplitude[part] = applied[:, rows, 0]
        return amplitude, fallback, self.frequency

    def amplitudes(self, max_bytes=DEFAULT_MAX_BYTES):
        """Every line amplitude, :class:`LineAmplitudes` with ``indexing="single"`` (takes ``16 K n`` bytes); one
        :class:`wind.decomposition.SemiDefiniteWarning` when some matrices were only semi-definite."""
        return LineAmplitudes(frequency=self.frequency, amplitude=_every_line(self, max_bytes), period=self.period,
                              duration=self.duration, blocks=self.blocks,
                              interval_width=tuple(1.0 / self.period for _ in self.blocks), factor_at=None,
                              column_order=None, indexing="single")


def _every_line(draw, max_bytes):
    """The amplitudes (K, n) of every block of a draw (``block_lines`` of :class:`LineDraw` or
    :class:`SingleLineDraw`), with the one semi-definite warning."""
    amplitude = np.empty((draw.frequency.size, draw.field.n_processes), dtype=complex)
    fallbacks, evaluated = [], []
    for b, processes in enumerate(draw.blocks):
        amplitude[:, processes], fallback, f = draw.block_lines(b, max_bytes=max_bytes)
        fallbacks.append(fallback)
        evaluated.append(f)
    warn_semi_definite_blocks(fallbacks, evaluated)
    return amplitude


def _checked_columns(columns, column_order, blocks, K):
    """The drawn permutations, validated and read-only; None for the natural order."""
    if column_order == "natural":
        if columns is not None:
            raise ValueError("columns must be None with column_order='natural'")
        return None
    if columns is None or len(columns) != len(blocks):
        raise ValueError(f"column_order='drawn' needs one permutation array per block ({len(blocks)})")
    checked = []
    for b, (permutation, processes) in enumerate(zip(columns, blocks)):
        n_b = len(processes)
        permutation = np.array(permutation)
        if permutation.shape != (-(-K // n_b), n_b) or not np.array_equal(np.sort(permutation, axis=1),
                                                                           np.broadcast_to(np.arange(n_b),
                                                                                           permutation.shape)):
            raise ValueError(f"columns[{b}] must hold a permutation of 0..{n_b - 1} for each of the "
                             f"{-(-K // n_b)} intervals; got shape {permutation.shape}")
        permutation.setflags(write=False)
        checked.append(permutation)
    return tuple(checked)


def warn_semi_definite_blocks(fallbacks, evaluated):
    """The one :class:`wind.decomposition.SemiDefiniteWarning` for the blocks' ``(fallback, evaluated)`` masks and
    evaluation frequencies of :meth:`LineDraw.block_factor`, counted over the distinct frequencies."""
    frequency, index = np.unique(np.concatenate(evaluated), return_inverse=True)
    fallback = np.zeros(frequency.size, dtype=bool)
    np.logical_or.at(fallback, index, np.concatenate(fallbacks))
    warn_semi_definite(fallback, frequency)


def draw_lines(field, duration, f_max, seed, *, period=None, factor_at=None, column_order=None,
               indexing=DEFAULT_INDEXING):
    """The line grid and phases of one realisation (:class:`LineDraw`, or :class:`SingleLineDraw` with
    ``indexing="single"``), amplitudes not yet evaluated.

    Parameters
    ----------
    field : WindField
        The wind field.
    duration : float
        Record length [s], > 0.
    f_max : float
        Highest frequency simulated [Hz]; K = floor(f_max T0) lines (double indexing: at least the largest block
        size; single indexing: at least one).
    seed : int or None
        Seed of ``numpy.random.default_rng``. Double indexing: the phases ``(n_blocks, K)`` are drawn at once, then
        (``"drawn"``) the column permutations of every interval, block by block. Single indexing: the phases
        ``(K, n)`` at once (one per line and factor column).
    period : float or None
        T0 [s], at least ``duration``; :func:`default_period` (``n_max duration`` double-indexed, ``duration``
        single-indexed) when None.
    factor_at : str or None
        ``"interval"`` (default, :data:`DEFAULT_FACTOR_AT`) or ``"line"``: see the module docstring (cost and
        accuracy measured there). Double indexing only (refused with ``"single"``).
    column_order : str or None
        ``"drawn"`` (default, :data:`DEFAULT_COLUMN_ORDER`) or ``"natural"`` (module docstring); ``"line"``
        needs ``"natural"``. Double indexing only (refused with ``"single"``).
    indexing : str
        ``"double"`` (default, :data:`DEFAULT_INDEXING`) or ``"single"`` (module docstring: cost, and what each
        gives).
    """
    if not isinstance(field, WindField):
        raise ValueError(f"field must be a WindField; got {type(field).__name__}")
    duration = float(_checks.positive("duration", duration))
    factor_at, column_order = indexing_settings(indexing, factor_at, column_order)
    period = default_period(field, duration, indexing) if period is None else period
    duration, period = _check_period(duration, period)
    f_max = float(_checks.positive("f_max", f_max))
    K = int(np.floor(f_max * period + LINE_ROUNDING))
    largest = 1 if indexing == "single" else max(len(b) for b in field.blocks())
    if K < largest:
        raise ValueError(f"f_max * period = {f_max * period:g} gives K = {K} lines, fewer than "
                         + ("one" if indexing == "single" else f"the {largest} processes of a block")
                         + ": raise f_max or the period")
    rng = np.random.default_rng(seed)
    if indexing == "single":
        return SingleLineDraw(field=field, duration=duration, period=period, frequency=np.arange(1, K + 1) / period,
                              phases=rng.uniform(0.0, 2.0 * np.pi, size=(K, field.n_processes)))
    phases = rng.uniform(0.0, 2.0 * np.pi, size=(len(field.blocks()), K))
    columns = None
    if column_order == "drawn":
        columns = tuple(rng.permuted(np.tile(np.arange(len(b)), (-(-K // len(b)), 1)), axis=1)
                        for b in field.blocks())
    return LineDraw(field=field, duration=duration, period=period, frequency=np.arange(1, K + 1) / period,
                    phases=phases, factor_at=factor_at, column_order=column_order, columns=columns)


def line_amplitudes(field, duration, f_max, seed, *, period=None, factor_at=None, column_order=None,
                    indexing=DEFAULT_INDEXING, max_bytes=DEFAULT_MAX_BYTES):
    """Draw the line amplitudes of one realisation of a wind field.

    Parameters
    ----------
    field : WindField
        The wind field.
    duration : float
        Record length [s], > 0: the record is the first ``duration`` seconds of the period.
    f_max : float
        Highest frequency simulated [Hz]; K = floor(f_max T0) lines (at least the largest block size).
    seed : int or None
        Seed of ``numpy.random.default_rng``: the phases are drawn first, at once (:func:`draw_lines`), so the
        result does not depend on ``max_bytes``.
    period : float or None
        T0 [s], at least ``duration`` (an error otherwise); :func:`default_period` when None: ``n_max duration``
        double-indexed, so that every block's outer interval ``n_b / T0`` is at most ``1 / duration``; the
        record, ``duration``, single-indexed.
    factor_at : str or None
        ``"interval"`` (default; one factorisation per outer interval) or ``"line"`` (one per line, Deodatis
        exactly): see the module docstring for the measured cost and accuracy. Double indexing only.
    column_order : str or None
        ``"drawn"`` (default) or ``"natural"``: which column each line of an interval carries (module docstring).
        Double indexing only.
    indexing : str
        ``"double"`` (default) or ``"single"`` (module docstring).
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
    max_bytes = int(_checks.positive("max_bytes", max_bytes))
    return draw_lines(field, duration, f_max, seed, period=period, factor_at=factor_at, column_order=column_order,
                      indexing=indexing).amplitudes(max_bytes)


def dense_factor(cross_spectrum, rows=None):
    """``factor(f) -> (L[:, rows], fallback)``: the rows of the Cholesky factor of ``cross_spectrum(f)`` ((n_f, n_b,
    n_b), Hermitian by construction), eigen-decomposition where it is only semi-definite
    (:func:`wind.decomposition.factorise_quietly`); all rows when None."""
    def factor(f):
        L, fallback = factorise_quietly(cross_spectrum(f), f, check_hermitian=False)
        return (L if rows is None else L[:, rows, :]), fallback
    return factor


def _chain_block_factor(rows_of, n_b, n_rows, frequency, factor_at, chunk):
    """:func:`_block_factor` for a closed-form (real) factor: ``rows_of(f, part, out)`` writes the factor rows at
    the evaluation frequencies ``f`` (intervals ``part``, columns already in the lines' order) into ``out``."""
    if factor_at == "line":
        return _block_factor(lambda f: (rows_of(f, None, None), np.zeros(f.size, dtype=bool)), n_b, n_rows,
                             frequency, factor_at, chunk)
    K = frequency.size
    intervals = -(-K // n_b)
    evaluated = interval_frequencies(frequency, n_b)
    W = np.empty((intervals, n_rows, n_b))
    for start in range(0, intervals, chunk):
        part = slice(start, min(start + chunk, intervals))
        rows_of(evaluated[part], part, W[part])
    W[-1, :, K - (intervals - 1) * n_b:] = 0.0  # the columns of a partial last interval past line K
    return W, np.zeros(intervals, dtype=bool), evaluated


def _block_factor(factor, n_b, n_rows, frequency, factor_at, chunk, columns=None):
    """``W[l, j, m] = conj(L_jc)`` of line ``l n_b + m + 1``, zero past the K lines, ``c = m`` or
    ``columns[l, m]`` (the drawn order, (N, n_b)); ``factor(f) -> (L (n_f, n_rows, n_b), fallback (n_f,))`` the
    rows wanted of the block's factor, evaluated ``chunk`` frequencies at a time, and ``frequency`` the K line
    frequencies k / T0. Returns (W (N, n_rows, n_b), the bool mask of evaluation frequencies factorised by
    eigen-decomposition, the evaluation frequencies)."""
    K = frequency.size
    intervals = -(-K // n_b)
    if factor_at == "line":
        evaluated = frequency
    else:
        evaluated = interval_frequencies(frequency, n_b)
    W = None
    fallback = np.zeros(evaluated.size, dtype=bool)
    for start in range(0, evaluated.size, chunk):
        part = slice(start, min(start + chunk, evaluated.size))
        L, fallback[part] = factor(evaluated[part])
        if W is None:
            W = np.zeros((intervals, n_rows, n_b), dtype=L.dtype)
        if factor_at == "line":
            interval, column = np.divmod(np.arange(part.start, part.stop), n_b)
            W[interval, :, column] = L[np.arange(L.shape[0]), :, column]
        elif columns is None:
            W[part] = L
        else:
            W[part] = np.take_along_axis(L, columns[part, np.newaxis, :], axis=2)
    W[-1, :, K - (intervals - 1) * n_b:] = 0.0  # the columns of a partial last interval past line K
    if np.iscomplexobj(W):
        np.conj(W, out=W)
    return W, fallback, evaluated
