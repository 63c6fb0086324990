"""Multimode buffeting response in the frequency domain: the spectral method and the thesis's complex-amplitude
method (thesis 1.3, eqs. 1.61-1.65; METHODS.md, "The thesis's frequency-domain input").

Both start from the same transfer matrix: turbulence process j (component c at wind node p) -> response r at an
output (point, DOF), ::

    T(f) = Phi_out H(f) B(f),     B[m, j] = w_p Phi_p^T A_m,p(f)[:, c]       (n_out x n_processes)

with ``H`` the FRF of eq. 1.64 and ``A_m`` the buffeting matrix of ``aero.section_matrices`` at the node's mean speed
and angle.

- Spectral method: ``S_r = conj(T) S_x T^T`` (``wind.spectral.propagate_cross_spectrum``), S_x the wind
  cross-spectral matrix; computed block by block of independent processes (``WindField.blocks``) and chunked over
  frequency, so no (n_f, n, n) array of all frequencies is ever held.
- Complex-amplitude method: with the line amplitudes a[k, j] of one realisation (``wind.line_amplitudes``),
  ``X(f_k) = T(f_k) a[k]``; per independent block, ``G_r = sum over the lines of an outer interval of |X|^2 / 2``
  divided by its width, and the blocks' PSDs add (their phases are independent, so no cross terms are formed).
"""
from dataclasses import dataclass

import numpy as np

from buffet.freqdomain.frf import frequency_response
from buffet.freqdomain.modal_aero import BUFFETING_COMPONENTS, modal_aero_matrices
from buffet.freqdomain.static import mean_state
from buffet.wind.field import WindField
from buffet.wind.spectral import propagate_cross_spectrum

#: Frequencies per chunk of the batched linear algebra: bounds the working memory (for 142 processes, the wind
#: cross-spectral matrix of one chunk of 256 frequencies takes 83 MB).
DEFAULT_CHUNK = 256


def wind_field(grid, turbulence, state) -> WindField:
    """The wind field at the wind nodes of ``grid`` with the per-node mean speeds of a ``MeanState``."""
    return WindField(points=grid.points, mean_speed=state.node_speed, turbulence=turbulence)


class _Transfer:
    """Transfer matrices from turbulence processes to modal coordinates and to outputs, at any frequencies."""

    def __init__(self, model, grid, deck, field, state, outputs, self_excited):
        self.model, self.grid, self.deck, self.field, self.state = model, grid, deck, field, state
        self.self_excited = self_excited
        self.output_matrix = model.output_matrix(outputs)
        components = field.turbulence.components
        n_p = field.n_points
        # (process slice, column of A_m) for the components that load the deck; v carries no buffeting force
        self.columns = [(slice(components.index(c) * n_p, (components.index(c) + 1) * n_p),
                         BUFFETING_COMPONENTS.index(c)) for c in components if c in BUFFETING_COMPONENTS]

    def modal(self, f):
        """Modal response per unit turbulence, ``H(f) B(f)``: (n_f, n_m, n_processes) complex."""
        aero = modal_aero_matrices(self.grid, self.deck, self.state.node_speed, self.state.node_alpha, f)
        model = self.model
        if self.self_excited:
            H = frequency_response(f, model.modal_mass, model.modal_damping, model.modal_stiffness,
                                   aero.stiffness, aero.damping)
        else:
            H = frequency_response(f, model.modal_mass, model.modal_damping, model.modal_stiffness)
        forcing = np.zeros((f.size, model.n_modes, self.field.n_processes), dtype=complex)
        for processes, column in self.columns:
            forcing[:, :, processes] = aero.buffeting[:, :, :, column]
        return H @ forcing

    def outputs(self, f):
        """Output response per unit turbulence ``T(f)``: (n_f, n_out, n_processes) complex."""
        return self.output_matrix @ self.modal(f)


def _check_frequencies(f):
    f = np.atleast_1d(np.asarray(f, dtype=float))
    if f.ndim != 1 or f.size == 0 or np.any(~np.isfinite(f)) or np.any(f <= 0.0):
        raise ValueError(f"f: expected a 1-D array of positive frequencies [Hz], got {f!r}")
    return f


def _check_chunk(chunk):
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk = {chunk!r}: expected a positive number of frequencies per chunk")
    return int(chunk)


@dataclass(frozen=True)
class BuffetingSpectra:
    """Response cross-spectra by the spectral method (frequency is the leading axis).

    Attributes
    ----------
    speed_m_s : float
        [m/s] Reference mean speed.
    frequency_Hz : (n_f,) array [Hz]
    outputs : tuple of str
        Response keys "<point>.<dof>" (theta in rad).
    psd : (n_f, n_out, n_out) complex array [m^2/Hz, m rad/Hz, rad^2/Hz]
        One-sided cross-spectral matrix of the outputs, csd convention (``S[i, j] = 2 E[conj(X_i) X_j] / T``).
    modal_psd : (n_f, n_m, n_m) complex array [per unit modal coordinate squared per Hz]
        Cross-spectral matrix of the modal coordinates.
    """

    speed_m_s: float
    frequency_Hz: np.ndarray
    outputs: tuple
    psd: np.ndarray
    modal_psd: np.ndarray

    def __post_init__(self):
        n_f, n_out = np.shape(self.frequency_Hz)[0], len(self.outputs)
        if np.shape(self.psd) != (n_f, n_out, n_out):
            raise ValueError(f"psd: expected shape {(n_f, n_out, n_out)}, got {np.shape(self.psd)}")
        if np.shape(self.modal_psd)[0] != n_f:
            raise ValueError("modal_psd: expected frequency as the leading axis")

    def auto(self, key) -> np.ndarray:
        """One-sided auto-spectrum of one output [unit^2/Hz], (n_f,)."""
        if key not in self.outputs:
            raise ValueError(f"unknown output {key!r}; expected one of {self.outputs}")
        i = self.outputs.index(key)
        return self.psd[:, i, i].real


def spectral_response(model, grid, deck, turbulence, state, f, outputs=None, *, self_excited=True,
                      chunk=DEFAULT_CHUNK):
    """Response cross-spectra by the spectral method at a given mean state (no flutter check).

    Parameters
    ----------
    model : structure.ModalModel
    grid : structure.WindGrid
    deck : aero.DeckAerodynamics
    turbulence : wind.Turbulence
    state : freqdomain.static.MeanState
        Per-node mean speed and angle (``freqdomain.static.mean_state``).
    f : (n_f,) array [Hz]
        Frequencies, positive.
    outputs : sequence of str, optional
        Response keys; default every key of the model (``model.output_keys``).
    self_excited : bool
        Include the self-excited forces (K_ae, R_ae) in the FRF; False leaves buffeting forces on the structure.
    chunk : int
        Frequencies per chunk.

    Returns
    -------
    BuffetingSpectra
    """
    f = _check_frequencies(f)
    chunk = _check_chunk(chunk)
    outputs = tuple(model.output_keys if outputs is None else outputs)
    field = wind_field(grid, turbulence, state)
    transfer = _Transfer(model, grid, deck, field, state, outputs, self_excited)
    n_m = model.n_modes
    modal_psd = np.zeros((f.size, n_m, n_m), dtype=complex)
    for start in range(0, f.size, chunk):
        part = slice(start, start + chunk)
        modal = transfer.modal(f[part])
        for b, processes in enumerate(field.blocks()):
            block = modal[:, :, list(processes)]
            if not np.any(block):
                continue
            modal_psd[part] += propagate_cross_spectrum(block, field.cross_spectral_matrix(f[part], block=b))
    psd = propagate_cross_spectrum(transfer.output_matrix.astype(complex), modal_psd)
    return BuffetingSpectra(speed_m_s=state.speed_m_s, frequency_Hz=f, outputs=outputs, psd=psd,
                            modal_psd=modal_psd)


@dataclass(frozen=True)
class BuffetingLines:
    """Response by the thesis's complex-amplitude method for one realisation of the turbulence.

    Attributes
    ----------
    speed_m_s : float
        [m/s] Reference mean speed.
    outputs : tuple of str
        Response keys "<point>.<dof>".
    line_frequency_Hz : (K,) array [Hz]
        Line frequencies ``k / T0``.
    response_lines : (K, n_out) complex array [m or rad]
        Complex response lines of the realisation (all blocks): over one period the response is
        ``r(t) = Re sum_k response_lines[k] exp(2 pi i f_k t)``.
    psd_frequency_Hz : (N,) array [Hz]
        Mean frequency of the lines of each complete outer interval.
    psd : (N, n_out) array [unit^2/Hz]
        One-sided PSD of each output: per block, ``sum |X_k|^2 / 2`` over an interval divided by its width, summed
        over the independent blocks.
    interval_width_Hz : float
        [Hz] Width of the outer intervals.
    """

    speed_m_s: float
    outputs: tuple
    line_frequency_Hz: np.ndarray
    response_lines: np.ndarray
    psd_frequency_Hz: np.ndarray
    psd: np.ndarray
    interval_width_Hz: float

    def __post_init__(self):
        K, n_out = np.shape(self.line_frequency_Hz)[0], len(self.outputs)
        if np.shape(self.response_lines) != (K, n_out):
            raise ValueError(f"response_lines: expected shape {(K, n_out)}, got {np.shape(self.response_lines)}")
        if np.shape(self.psd) != (np.shape(self.psd_frequency_Hz)[0], n_out):
            raise ValueError("psd: expected shape (N, n_out) matching psd_frequency_Hz")


def line_response(model, grid, deck, turbulence, state, amplitudes, outputs=None, *, self_excited=True,
                  chunk=DEFAULT_CHUNK):
    """Response to the line amplitudes of one realisation (the thesis's method), at a given mean state.

    Parameters
    ----------
    model, grid, deck, turbulence, state, outputs, self_excited, chunk
        As for :func:`spectral_response`.
    amplitudes : wind.amplitudes.LineAmplitudes
        Lines of a realisation of the wind field at ``grid`` and ``state`` (``wind.line_amplitudes`` of
        ``wind_field(grid, turbulence, state)``).

    Returns
    -------
    BuffetingLines
    """
    chunk = _check_chunk(chunk)
    outputs = tuple(model.output_keys if outputs is None else outputs)
    field = wind_field(grid, turbulence, state)
    if amplitudes.amplitude.shape[1] != field.n_processes or amplitudes.blocks != field.blocks():
        raise ValueError(f"amplitudes: expected lines of the {field.n_processes} processes of this wind field "
                         f"with blocks {field.blocks()}, got {amplitudes.amplitude.shape[1]} processes")
    transfer = _Transfer(model, grid, deck, field, state, outputs, self_excited)
    f = amplitudes.frequency
    K, n_out = f.size, len(outputs)
    per_block = np.zeros((len(field.blocks()), K, n_out), dtype=complex)
    for start in range(0, K, chunk):
        part = slice(start, start + chunk)
        T = transfer.outputs(f[part])
        for b, processes in enumerate(field.blocks()):
            processes = list(processes)
            per_block[b, part] = np.einsum("kij,kj->ki", T[:, :, processes], amplitudes.amplitude[part, processes])
    loaded = [b for b in range(len(field.blocks())) if np.any(per_block[b])]
    widths = {amplitudes.interval_width[b] for b in loaded}
    if len(widths) > 1:
        raise ValueError(f"line_response: the loaded blocks have different outer intervals {sorted(widths)} Hz; "
                         "their PSDs cannot be added on one frequency grid")
    width = widths.pop() if widths else amplitudes.interval_width[0]
    n_lines = int(round(width * amplitudes.period))
    intervals = K // n_lines
    energy = 0.5 * np.abs(per_block[:, : intervals * n_lines]) ** 2
    psd = energy.reshape(len(field.blocks()), intervals, n_lines, n_out).sum(axis=(0, 2)) / width
    return BuffetingLines(speed_m_s=state.speed_m_s, outputs=outputs, line_frequency_Hz=f,
                          response_lines=per_block.sum(axis=0),
                          psd_frequency_Hz=f[: intervals * n_lines].reshape(intervals, n_lines).mean(axis=1),
                          psd=psd, interval_width_Hz=width)
