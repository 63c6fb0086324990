"""Realisation-by-realisation agreement of the two solvers: one set of turbulence lines drives both.

Both solvers take the Shinozuka-Deodatis line amplitudes of :func:`wind.amplitudes.line_amplitudes` (the only random
generator of turbulence in the project; ``tests/compare/test_same_seed.py`` enforces it): the frequency-domain (FD)
complex-amplitude method maps them to response lines ``X_k`` (:func:`freqdomain.line_response`), the time-domain (TD)
simulator turns them into force histories and integrates; its linear path returns the periodic steady state over one
period T0 of the lines. With the record equal to T0 the two must agree sample by sample,
``r_TD(t_n) = Re sum_k X_k exp(2 pi i f_k t_n)`` (``f_k = k / T0``), up to two known, computable differences.

Derivation. On the linear path both solvers see the same modal force lines ``Q_k``
(:mod:`timedomain.loads`, which forms them as the FD does). The FD response is ``Phi H_FD(f_k) Q_k``, with
``H_FD = (Z_s - Q_ex)^-1`` the FRF of eq. 1.64 (``Q_ex = -(K_ae + i omega R_ae)``, the modal self-excited transfer
from the flutter derivatives). The TD force is periodic and sampled, and the exact discretisation with first-order
hold (``x[n+1] = Phi x[n] + G0 u[n] + G1 u[n+1]``) has as periodic steady state, line by line, the sampled FRF

    H_d(f) = [(z I - Phi)^-1 (G0 + z G1)]_eta,      z = exp(2 pi i f dt),

so ``r_TD - r_FD = Re sum_k Phi_out (H_d - H_FD)(f_k) Q_k exp(2 pi i f_k t)`` exactly, split into

- the hold part ``Phi_out (H_d - H_TD)(f_k) Q_k``, with ``H_TD`` the FRF of the continuous TD state space
  (:meth:`timedomain.aeroelastic.AeroelasticSystem.frequency_response`): second order in dt (the first-order
  hold of a line at f keeps ``sinc^2(f dt) = 1 - (pi f dt)^2 / 3 + ...`` of it);
- the fit part ``Phi_out (H_TD - H_FD)(f_k) Q_k = Phi_out H_TD dQ H_FD Q_k`` (second resolvent identity,
  ``H_TD^-1 - H_FD^-1 = -(Q_fit - Q_ex) = -dQ``), where ``dQ = sum_i w_i Phi_i^T (Q_fit - Q_ex)(f_k) Phi_i`` is the
  rheological fit error alone: the fitted transfer (:meth:`timedomain.rheological.RheologicalFit.transfer`) minus
  the exact one from :func:`aero.deck.section_matrices`. It is zero with the self-excited forces off.

By Parseval each part's RMS over the period is ``sqrt(sum_k |e_k|^2 / 2)``, and by Minkowski's inequality
``rms(r_TD - r_FD) <= rms(hold part) + rms(fit part)``: the bound checked per output. It is built from the TD state
space, the fit and the aerodynamic derivatives, not from the FD matrices, so an error in either solver's forces or
FRF (a sign, a factor) breaks it. A failure is located (:func:`locate_difference`): the output, the third-octave band
holding most of the unexplained difference energy, and the TD/FD line ratio there.
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np
import scipy.fft

from buffet.cases.case import Case, load_case

#: Relative RMS allowance for round-off on top of the bound (float64 through a few thousand time steps).
ROUND_OFF = 1e-6
#: Relative RMS difference the hold alone may reach at a case's time step (issue 7: 0.5 % of the response RMS).
HOLD_TOLERANCE = 0.005
#: Bands of the difference diagnostic per octave.
BANDS_PER_OCTAVE = 3
#: Length of the history window kept for the overlay figure [s], centred on the largest difference.
OVERLAY_WINDOW_S = 60.0


@dataclass(frozen=True)
class SameSeedRun:
    """Both solvers on one realisation of the turbulence, over one period T0 of its lines.

    Attributes
    ----------
    case_name : str
    speed_m_s : float [m/s]
    seed : int
    self_excited : bool
    dt_s : float [s]
        TD time step.
    outputs : tuple of str
        ``"<point>.<dof>"`` (theta in rad).
    line_frequency_Hz : (K,) array [Hz]
        ``k / T0``.
    fd_lines : (K, n_out) complex array [m or rad]
        FD response lines of the realisation: ``r_FD(t) = Re sum_k fd_lines[k] exp(2 pi i f_k t)``.
    td : (N, n_out) array [m or rad]
        TD periodic steady state at ``t_n = n dt``, ``N dt = T0``.
    hold_lines, fit_lines : (K, n_out) complex arrays [m or rad]
        Predicted TD - FD lines from the first-order hold and from the rheological fit (module docstring).
    fit_max_error : float or None
        Largest relative error of the fitted flutter derivatives over the fit's V* range
        (:attr:`timedomain.rheological.RheologicalFit.max_error`); None with the self-excited forces off.
    """

    case_name: str
    speed_m_s: float
    seed: int
    self_excited: bool
    dt_s: float
    outputs: tuple
    line_frequency_Hz: np.ndarray
    fd_lines: np.ndarray
    td: np.ndarray
    hold_lines: np.ndarray
    fit_lines: np.ndarray
    fit_max_error: float | None

    def __post_init__(self):
        K, n_out = np.shape(self.line_frequency_Hz)[0], len(self.outputs)
        for name in ("fd_lines", "hold_lines", "fit_lines"):
            if np.shape(getattr(self, name)) != (K, n_out):
                raise ValueError(f"{name}: expected shape {(K, n_out)}, got {np.shape(getattr(self, name))}")
        N = np.shape(self.td)[0]
        if np.shape(self.td) != (N, n_out) or 2 * K >= N:
            raise ValueError(f"td: expected shape (N, {n_out}) with N > 2 K = {2 * K} samples (the lines below "
                             f"the Nyquist frequency), got {np.shape(self.td)}")

    @property
    def n_samples(self) -> int:
        return int(np.shape(self.td)[0])

    @property
    def period_s(self) -> float:
        return self.n_samples * self.dt_s

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n_samples) * self.dt_s

    @property
    def fd(self) -> np.ndarray:
        """The FD response of the realisation on the TD samples, (N, n_out): the inverse transform of its lines."""
        from buffet.timedomain.histories import lines_to_histories

        return lines_to_histories(self.fd_lines, self.n_samples)

    @property
    def td_lines(self) -> np.ndarray:
        """Lines of the TD history at ``f_k``, (K, n_out): ``(2 / N) rfft`` (the history is periodic in T0)."""
        K = self.line_frequency_Hz.size
        return 2.0 / self.n_samples * scipy.fft.rfft(self.td, axis=0)[1:K + 1]


def same_seed_run(case: Case | str, speed_m_s, seed, *, duration_s=None, dt_s=None, self_excited=None
                  ) -> SameSeedRun:
    """Run a linear case both ways on one realisation.

    Parameters
    ----------
    case : compare.case.Case or str
        The case (or a bundled name / TOML path).
    speed_m_s : float [m/s]
        Reference mean speed (below flutter).
    seed : int
        Seed of :func:`wind.amplitudes.line_amplitudes`, shared by both solvers.
    duration_s : float or None [s]
        Record length, which is also the period T0 of the lines; the case's ``td_duration_s`` by default.
    dt_s : float or None [s]
        TD time step; the case's by default. The cut-off must lie below its Nyquist frequency.
    self_excited : bool or None
        Self-excited forces in both solvers; the case's setting by default.

    Returns
    -------
    SameSeedRun
    """
    from buffet.freqdomain import frequency_response, line_response, mean_state, modal_aero_matrices, wind_field
    from buffet.timedomain.loads import buffeting_matrices, modal_buffeting_lines, turbulence_lines
    from buffet.timedomain.simulation import prepare_simulation, run_simulation
    from buffet.wind.amplitudes import line_amplitudes

    case = load_case(case) if isinstance(case, str) else case
    analysis = case.analysis
    speed = float(speed_m_s)
    period = float(analysis.td_duration_s if duration_s is None else duration_s)
    dt = float(analysis.td_dt_s if dt_s is None else dt_s)
    cutoff = analysis.td_cutoff_Hz
    self_excited = analysis.self_excited if self_excited is None else bool(self_excited)
    if not cutoff < 1.0 / (2.0 * dt):
        raise ValueError(f"dt = {dt!r} s: the same-seed comparison needs the cut-off {cutoff!r} Hz below the "
                         f"Nyquist frequency 1 / (2 dt) = {1 / (2 * dt)!r} Hz (on it the TD grid sees only the "
                         "cosine part of the last line); use a smaller dt")

    state = mean_state(case.model, case.grid, case.deck, speed, case.speed_factor, analysis.linearisation)
    if np.ptp(state.node_alpha) > 1e-9:
        raise ValueError(f"linearisation = {analysis.linearisation!r}: the static angle varies along the deck "
                         f"({state.node_alpha.min():.4g} to {state.node_alpha.max():.4g} rad) at U = {speed} m/s, "
                         "and the TD simulator takes one mean angle; use linearisation = 'undeformed'")
    alpha = float(state.node_alpha[0])
    simulation = prepare_simulation(case.model, case.grid, case.deck, case.turbulence, speed, duration=period, dt=dt,
                                    cutoff_Hz=cutoff, period=period, self_excited=self_excited, alpha=alpha,
                                    speed_factor=case.speed_factor, keys=case.outputs)
    field = wind_field(case.grid, case.turbulence, state)
    if not np.array_equal(np.asarray(simulation.field.mean_speed), np.asarray(field.mean_speed)):
        raise RuntimeError("the TD and FD wind fields have different mean speeds at the wind nodes, so one seed does "
                           "not give them the same turbulence")
    lines = line_amplitudes(field, period, cutoff, int(seed), period=period)
    fd = line_response(case.model, case.grid, case.deck, case.turbulence, state, lines, case.outputs,
                       self_excited=self_excited)
    td = run_simulation(simulation, int(seed), keep_wind=True)
    _check_same_turbulence(td.wind.values, lines.amplitude)

    f = np.asarray(lines.frequency)
    forces = modal_buffeting_lines(case.grid, buffeting_matrices(case.deck, field.mean_speed, f, alpha),
                                   turbulence_lines(field, lines.amplitude))  # (K, n_m)
    system = simulation.system
    continuous = system.frequency_response(f)
    sampled = simulation.discrete.frequency_response(f)[:, :system.n_modes, :]
    output_matrix = simulation.output_matrix
    hold_lines = np.einsum("om,kmn,kn->ko", output_matrix, sampled - continuous, forces)
    if self_excited:
        if np.ptp(field.mean_speed) > 0:
            raise ValueError("self_excited: the fit part of the bound is derived for one rheological fit at a "
                             "uniform mean speed; this case's speed varies along the deck: use self_excited=False")
        aero = modal_aero_matrices(case.grid, case.deck, state.node_speed, state.node_alpha, f)
        model = case.model
        fd_frf = frequency_response(f, model.modal_mass, model.modal_damping, model.modal_stiffness, aero.stiffness,
                                    aero.damping)
        fit_error = _modal_fit_error(case, system.fit, speed, alpha, f)
        fit_lines = np.einsum("om,kmn,knp,kpq,kq->ko", output_matrix, continuous, fit_error, fd_frf, forces)
        fit_max_error = float(system.fit.max_error)
    else:
        fit_lines = np.zeros_like(hold_lines)
        fit_max_error = None
    return SameSeedRun(case_name=case.name, speed_m_s=speed, seed=int(seed), self_excited=self_excited, dt_s=dt,
                       outputs=tuple(case.outputs), line_frequency_Hz=f, fd_lines=fd.response_lines,
                       td=td.responses, hold_lines=hold_lines, fit_lines=fit_lines, fit_max_error=fit_max_error)


def _check_same_turbulence(td_wind, amplitude) -> None:
    """The TD simulator draws its lines itself from the seed: check they are the FD's (same period, cut-off, field
    and evaluation), else the comparison would be of two realisations."""
    from buffet.timedomain.histories import lines_to_histories

    fd_wind = lines_to_histories(amplitude, td_wind.shape[0])
    scale = np.max(np.abs(fd_wind))
    if not np.allclose(td_wind, fd_wind, rtol=0.0, atol=1e-9 * scale):
        raise RuntimeError(f"the TD simulator's turbulence differs from the FD lines of the same seed by up to "
                           f"{np.max(np.abs(td_wind - fd_wind)) / scale:.3g} of the peak: the two solvers do not draw "
                           "the same realisation (period, cut-off or evaluation of wind.line_amplitudes differ)")


def _modal_fit_error(case, fit, speed, alpha, f) -> np.ndarray:
    """``dQ = sum_i w_i Phi_i^T (Q_fit - Q_ex)(f) Phi_i`` [N per unit modal coordinate], (n_f, n_m, n_m) complex:
    the rheological fit's error on the self-excited transfer ``Q_ex = -(K_aero + i omega R_aero)`` of
    :func:`aero.deck.section_matrices` at the uniform mean speed the TD self-excited forces require."""
    from buffet.aero.deck import section_matrices

    matrices = section_matrices(case.deck, speed, f, alpha)
    omega = 2.0 * np.pi * f[:, None, None]
    exact = -(np.asarray(matrices.K_aero) + 1j * omega * np.asarray(matrices.R_aero))
    error = fit.transfer(speed, f) - exact  # per unit length, (n_f, 3, 3)
    grid = case.grid
    return np.einsum("i,irm,frc,icn->fmn", grid.weights, grid.shapes, error, grid.shapes)


# --- agreement and diagnosis -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class DifferenceBand:
    """Where TD and FD differ most for one output: the band holding most of the unexplained difference energy.

    Attributes
    ----------
    output : str
    low_Hz, high_Hz : float [Hz]
        Band edges (third octaves from the first line).
    energy_fraction : float [1]
        Share of the output's unexplained difference energy (TD - FD minus the predicted hold and fit parts) in the
        band.
    ratio : complex [1]
        TD/FD line ratio in the band, least squares: ``sum TD_k conj(FD_k) / sum |FD_k|^2``.
    """

    output: str
    low_Hz: float
    high_Hz: float
    energy_fraction: float
    ratio: complex

    @property
    def message(self) -> str:
        return (f"{self.output}: {100 * self.energy_fraction:.0f} % of the unexplained difference lies in "
                f"{self.low_Hz:.4g}-{self.high_Hz:.4g} Hz, where TD/FD = {abs(self.ratio):.4g} at "
                f"{np.degrees(np.angle(self.ratio)):+.1f} deg")


@dataclass(frozen=True)
class OutputAgreement:
    """Same-seed agreement of one output, relative to the FD response RMS over the period.

    Attributes
    ----------
    output : str
    rms : float [m or rad]
        RMS of the FD response over the period.
    relative_rms_difference : float [1]
        ``rms(r_TD - r_FD) / rms``.
    worst_difference : float [1]
        ``max |r_TD - r_FD| / rms``, at ``worst_time_s`` [s].
    hold_bound, fit_bound : float [1]
        RMS of the predicted hold and fit parts over ``rms``; their sum bounds ``relative_rms_difference``.
    passed : bool
        ``relative_rms_difference <= hold_bound + fit_bound + ROUND_OFF``.
    """

    output: str
    rms: float
    relative_rms_difference: float
    worst_difference: float
    worst_time_s: float
    hold_bound: float
    fit_bound: float
    passed: bool

    @property
    def bound(self) -> float:
        return self.hold_bound + self.fit_bound


@dataclass(frozen=True)
class SameSeedAgreement:
    """The verdict of a :class:`SameSeedRun`: per output, and the located difference of each failing output."""

    run: SameSeedRun
    outputs: tuple[OutputAgreement, ...]
    failures: tuple[DifferenceBand, ...]

    @property
    def passed(self) -> bool:
        return all(item.passed for item in self.outputs)

    @property
    def message(self) -> str:
        """One line per output, then where the failing outputs differ (worst first)."""
        run = self.run
        head = (f"{run.case_name} at U = {run.speed_m_s:g} m/s, seed {run.seed}, T0 = {run.period_s:g} s, dt = "
                f"{run.dt_s:g} s, self-excited {'on' if run.self_excited else 'off'}: "
                f"{'agree' if self.passed else 'DIFFER'}")
        rows = [f"  {'PASS' if a.passed else 'FAIL'} {a.output}: TD - FD RMS {100 * a.relative_rms_difference:.3g} % "
                f"of {a.rms:.4g} (bound {100 * a.bound:.3g} % = hold {100 * a.hold_bound:.3g} % + fit "
                f"{100 * a.fit_bound:.3g} %), worst sample {100 * a.worst_difference:.3g} % at {a.worst_time_s:g} s"
                for a in self.outputs]
        rows += [f"  where: {band.message}" for band in self.failures]
        return "\n".join([head] + rows)

    def as_dict(self) -> dict:
        run = self.run
        return {"case": run.case_name, "speed_m_s": run.speed_m_s, "seed": run.seed, "period_s": run.period_s,
                "dt_s": run.dt_s, "self_excited": run.self_excited, "passed": self.passed,
                "fit_max_error": run.fit_max_error,
                "outputs": [dataclasses.asdict(item) | {"bound": item.bound} for item in self.outputs],
                "failures": [{"output": b.output, "low_Hz": b.low_Hz, "high_Hz": b.high_Hz,
                              "energy_fraction": b.energy_fraction, "ratio_magnitude": abs(b.ratio),
                              "ratio_phase_deg": float(np.degrees(np.angle(b.ratio))), "message": b.message}
                             for b in self.failures]}


def _line_rms(lines) -> np.ndarray:
    """RMS over one period of ``Re sum_k a_k exp(2 pi i f_k t)`` (Parseval, lines below Nyquist), (n_out,)."""
    return np.sqrt(0.5 * np.sum(np.abs(lines) ** 2, axis=0))


def agreement(run: SameSeedRun) -> SameSeedAgreement:
    """Per output: relative RMS and worst sample of ``r_TD - r_FD``, the bound, the verdict; failures located."""
    fd = run.fd
    difference = run.td - fd
    rms = np.sqrt(np.mean(fd**2, axis=0))
    if np.any(rms == 0):
        silent = [run.outputs[i] for i in np.flatnonzero(rms == 0)]
        raise ValueError(f"outputs {silent} have no FD response in this realisation; nothing to compare")
    relative = np.sqrt(np.mean(difference**2, axis=0)) / rms
    worst = np.argmax(np.abs(difference), axis=0)
    hold = _line_rms(run.hold_lines) / rms
    fit = _line_rms(run.fit_lines) / rms
    items = tuple(OutputAgreement(output=name, rms=float(rms[i]), relative_rms_difference=float(relative[i]),
                                  worst_difference=float(abs(difference[worst[i], i]) / rms[i]),
                                  worst_time_s=float(worst[i] * run.dt_s), hold_bound=float(hold[i]),
                                  fit_bound=float(fit[i]),
                                  passed=bool(relative[i] <= hold[i] + fit[i] + ROUND_OFF))
                  for i, name in enumerate(run.outputs))
    failing = [i for i, item in enumerate(items) if not item.passed]
    failing.sort(key=lambda i: items[i].bound - items[i].relative_rms_difference)
    bands = locate_difference(run, failing)
    return SameSeedAgreement(run, items, bands)


def locate_difference(run: SameSeedRun, columns=None) -> tuple[DifferenceBand, ...]:
    """For each output column: the third-octave band with the most unexplained difference energy.

    The unexplained difference is ``TD_k - FD_k - hold_k - fit_k`` on the lines; bands are
    ``[f_1 2^(j/3), f_1 2^((j+1)/3))`` from the first line ``f_1 = 1 / T0``.
    """
    columns = range(len(run.outputs)) if columns is None else columns
    f = run.line_frequency_Hz
    td_lines, fd_lines = run.td_lines, run.fd_lines
    unexplained = td_lines - fd_lines - run.hold_lines - run.fit_lines
    band_of_line = np.floor(BANDS_PER_OCTAVE * np.log2(f / f[0]) + 1e-9).astype(int)
    result = []
    for i in columns:
        energy = np.bincount(band_of_line, weights=0.5 * np.abs(unexplained[:, i]) ** 2)
        band = int(np.argmax(energy))
        inside = band_of_line == band
        reference = np.sum(np.abs(fd_lines[inside, i]) ** 2)
        ratio = (np.sum(td_lines[inside, i] * np.conj(fd_lines[inside, i])) / reference if reference > 0
                 else complex(np.inf))
        result.append(DifferenceBand(output=run.outputs[i], low_Hz=float(f[0] * 2 ** (band / BANDS_PER_OCTAVE)),
                                     high_Hz=float(f[0] * 2 ** ((band + 1) / BANDS_PER_OCTAVE)),
                                     energy_fraction=float(energy[band] / energy.sum()), ratio=complex(ratio)))
    return tuple(result)


# --- time-step study ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TimeStepStudy:
    """Same-seed agreement of one realisation at several time steps.

    dt_s (n_dt,) [s]; relative_rms_difference, hold_bound, fit_bound (n_dt, n_out) [1];
    observed_order (n_dt - 1, n_out): ``log(e_i / e_{i+1}) / log(dt_i / dt_{i+1})`` of the hold part ``e`` (with
    the self-excited forces on, the measured difference also holds the fit part, which does not fall with dt).
    """

    outputs: tuple
    dt_s: np.ndarray
    relative_rms_difference: np.ndarray
    hold_bound: np.ndarray
    fit_bound: np.ndarray
    observed_order: np.ndarray


def time_step_study(case: Case | str, speed_m_s, seed, dts, *, duration_s=None, self_excited=None
                    ) -> TimeStepStudy:
    """:func:`same_seed_run` at each time step of ``dts`` [s] (each must divide the period)."""
    case = load_case(case) if isinstance(case, str) else case
    dts = np.asarray(dts, dtype=float)
    if dts.ndim != 1 or dts.size < 2:
        raise ValueError(f"dts = {dts!r}: expected at least two time steps [s]")
    results = [agreement(same_seed_run(case, speed_m_s, seed, duration_s=duration_s, dt_s=float(dt),
                                       self_excited=self_excited)).outputs for dt in dts]
    relative = np.array([[item.relative_rms_difference for item in row] for row in results])
    hold = np.array([[item.hold_bound for item in row] for row in results])
    fit = np.array([[item.fit_bound for item in row] for row in results])
    order = np.log(hold[:-1] / hold[1:]) / np.log(dts[:-1, None] / dts[1:, None])
    return TimeStepStudy(tuple(case.outputs), dts, relative, hold, fit, order)


# --- runs into a results file ------------------------------------------------------------------------------------

def same_seed_result(checked: SameSeedAgreement):
    """The storable summary of a checked run (:class:`compare.results.SameSeedResult`), with a history window of
    :data:`OVERLAY_WINDOW_S` centred on the largest relative difference, for the overlay figure."""
    from buffet.store.results import SameSeedResult

    run = checked.run
    fd = run.fd
    worst = max(checked.outputs, key=lambda item: item.worst_difference)
    n_window = min(run.n_samples, int(round(OVERLAY_WINDOW_S / run.dt_s)))
    centre = int(round(worst.worst_time_s / run.dt_s))
    start = min(max(0, centre - n_window // 2), run.n_samples - n_window)
    window = slice(start, start + n_window)
    items = checked.outputs
    return SameSeedResult(
        speed_m_s=run.speed_m_s, seed=run.seed, self_excited=run.self_excited, dt_s=run.dt_s, period_s=run.period_s,
        rms=[a.rms for a in items], relative_rms_difference=[a.relative_rms_difference for a in items],
        worst_difference=[a.worst_difference for a in items], worst_time_s=[a.worst_time_s for a in items],
        hold_bound=[a.hold_bound for a in items], fit_bound=[a.fit_bound for a in items],
        passed=[a.passed for a in items], window_time_s=run.time[window], window_td=run.td[window],
        window_fd=fd[window], diagnosis="\n".join(band.message for band in checked.failures))


def run_same_seed(case_ref: str, speeds, seeds, path, *, duration_s: float | None = None
                  ) -> list[SameSeedAgreement]:
    """Same-seed check of a case at each speed [m/s] and seed, in this process, stored in the results file ``path``
    (the period of the lines is the record, ``duration_s`` or the case's). Results already in the file are run
    again and not rewritten."""
    from buffet.store.results import ResultsFile
    from buffet.runs.runner import case_record, run_settings

    case = load_case(case_ref)
    speeds = tuple(float(speed) for speed in speeds)
    seeds = tuple(int(seed) for seed in seeds)
    if not speeds or any(not speed > 0 for speed in speeds):
        raise ValueError(f"speeds = {speeds}: expected at least one positive mean speed [m/s]")
    if not seeds or len(set(seeds)) != len(seeds) or any(seed < 0 for seed in seeds):
        raise ValueError(f"seeds = {seeds}: expected distinct non-negative integers")
    settings = run_settings(case, duration_s)
    store = ResultsFile.open(path, case_record(case), settings)
    checked = []
    for speed in speeds:
        for seed in seeds:
            result = agreement(same_seed_run(case, speed, seed, duration_s=settings.td_duration_s))
            if not store.has_same_seed(speed, seed):
                store.write_same_seed(same_seed_result(result))
            checked.append(result)
    return checked


def agreements_as_json(checked) -> str:
    return json.dumps([item.as_dict() for item in checked], indent=2)
