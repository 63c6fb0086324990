"""Report of a results file: PNG figures and a self-contained ``index.html`` (figures embedded as base64).

It reads the HDF5 file only (through :mod:`compare.results`) and plots; it imports no solver and computes no
physics. Figures follow the thesis (figs. 5.3-5.6 and D.1-D.10): log-log PSD overlays of FD and TD per output and
speed, RMS against mean speed with the published values and their scatter, and in-wind frequency and damping
against speed with the flutter speed marked. Torsion is shown as B/2 theta [m] where the case says so (IABSE).
"""
from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from buffet.compare import agreement  # noqa: E402
from buffet.store.results import Results, read_results  # noqa: E402

INDEX = "index.html"
FIGURE_DPI = 110


@dataclass(frozen=True)
class Figure:
    """A figure written to the report folder: file name (PNG) and caption."""

    file_name: str
    caption: str


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def save_figure(figure, directory: Path, file_name: str) -> None:
    """Write a figure as PNG at the report's resolution and close it (the studies' pages use it too)."""
    figure.tight_layout()
    figure.savefig(directory / file_name, dpi=FIGURE_DPI)
    plt.close(figure)


def psd_figure(results: Results, output: str, speed: float, directory: Path) -> Figure:
    """FD and TD PSD of one output at one speed, log-log, with the in-wind frequencies and published points."""
    column = results.case.outputs.index(output)
    scale, label, units = agreement.display_scale(results, output)
    figure, axes = plt.subplots(figsize=(7.0, 4.6))
    seeds = results.td_at(speed)
    for k, seed in enumerate(seeds):
        positive = seed.frequency_Hz > 0
        axes.loglog(seed.frequency_Hz[positive], seed.psd[positive, column] * scale**2, color="tab:orange",
                    alpha=0.25, lw=0.6, label="TD, each seed" if k == 0 else None)
    if seeds:
        frequency = seeds[0].frequency_Hz
        positive = frequency > 0
        mean_psd = np.mean([seed.psd[:, column] for seed in seeds], axis=0) * scale**2
        axes.loglog(frequency[positive], mean_psd[positive], color="tab:red", lw=1.4,
                    label=f"TD, mean of {len(seeds)} seed(s) (Welch, {seeds[0].n_segments} segments)")
    if speed in results.fd:
        fd = results.fd[speed]
        positive = fd.frequency_Hz > 0
        axes.loglog(fd.frequency_Hz[positive], fd.psd[positive, column] * scale**2, color="black", lw=1.4,
                    label="FD")
        if seeds:
            # What the TD's Welch estimate should return on average: the FD spectrum on the TD's lines through the
            # Hann window with the segment mean removed (compare.agreement), on the TD bins.
            bins = seeds[0].frequency_Hz
            welch = agreement.expected_welch_of_lines(*agreement.sampled_lines(fd)[:2], 1.0 / (bins[1] - bins[0]),
                                                      bins)
            axes.loglog(bins[bins > 0], welch[bins > 0, column] * scale**2, color="black", lw=0.9, ls="--",
                        label="FD as the TD's Welch estimate sees it")
        for k, f_mode in enumerate(fd.mode_frequency_Hz):
            axes.axvline(f_mode, color="grey", ls=":", lw=0.8, label="in-wind frequencies" if k == 0 else None)
    published = agreement.published_psd(results, output, speed)
    if published is not None:
        axes.loglog(*published, "s", mfc="none", color="tab:blue", label="IABSE TG3.1 published")
    axes.set_xlabel("f [Hz]")
    axes.set_ylabel(f"PSD of {label} [{units}$^2$/Hz]")
    axes.set_title(f"{results.case.name}: {label}, U = {speed:g} m/s")
    axes.grid(True, which="both", alpha=0.3)
    _limit_to_data(axes)
    axes.legend(fontsize=8, loc="lower left")
    file_name = f"psd_{_slug(output)}_U{_slug(format(speed, 'g'))}.png"
    save_figure(figure, directory, file_name)
    return Figure(file_name, f"PSD of {label} at U = {speed:g} m/s: FD (black; dashed: on the TD's lines, through "
                             "the Welch window) and TD (red: mean over seeds; orange: each seed).")


def _limit_to_data(axes) -> None:
    """Keep the y range to twelve decades below the largest value, so numerical floors do not squash the plot."""
    top = max((np.nanmax(line.get_ydata()) for line in axes.get_lines() if len(line.get_ydata()) > 1
               and np.ndim(line.get_ydata()) == 1 and np.nanmax(line.get_ydata()) > 0), default=None)
    if top is not None:
        axes.set_ylim(top * 1e-8, top * 3)


def rms_figure(results: Results, output: str, directory: Path) -> Figure:
    """RMS against mean speed: FD curve, TD means with their intervals, published values with their scatter."""
    column = results.case.outputs.index(output)
    scale, label, units = agreement.display_scale(results, output)
    checks = {check.item: check for check in agreement.rms_checks(results)}
    figure, axes = plt.subplots(figsize=(6.4, 4.4))
    fd_speeds = sorted(results.fd)
    if fd_speeds:
        axes.plot(fd_speeds, [results.fd[speed].rms[column] * scale for speed in fd_speeds], "-o", color="black",
                  ms=4, label="FD")
    td_speeds, means, lows, highs, targets = [], [], [], [], []
    for speed in results.speeds:
        check = checks.get(f"{label} at {speed:g} m/s")
        if check is None:
            continue
        td_speeds.append(speed)
        means.append(check.interval.estimate)
        lows.append(check.interval.estimate - check.interval.low)
        highs.append(check.interval.high - check.interval.estimate)
        targets.append(check.target)
    if td_speeds:
        axes.plot(td_speeds, targets, "o", mfc="none", color="black", ms=7,
                  label="FD as the TD samples it (its lines, record length)")
        axes.errorbar(td_speeds, means, yerr=[lows, highs], fmt="s", color="tab:red", capsize=4, ms=5,
                      label="TD, root of the seeds' mean square, 95 % CI")
    published = agreement.published_rms_series(results, output)
    if published is not None:
        speeds, values, band = published
        axes.errorbar(speeds, values, yerr=band * values, fmt="D", mfc="none", color="tab:blue", capsize=4,
                      label=f"IABSE TG3.1 published, +-{band:.0%} scatter")
    axes.set_xlabel("mean wind speed U [m/s]")
    axes.set_ylabel(f"RMS of {label} [{units}]")
    axes.set_title(f"{results.case.name}: RMS of {label}")
    axes.grid(True, alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize=8)
    file_name = f"rms_{_slug(output)}.png"
    save_figure(figure, directory, file_name)
    return Figure(file_name, f"RMS of {label} against mean wind speed: FD (black), what the TD records should give "
                             "on average (open circles), TD with the interval of the check (red).")


def modes_figure(results: Results, directory: Path) -> Figure | None:
    """In-wind frequency and damping ratio of each mode against mean speed, with the flutter speed marked."""
    stability = results.stability
    if stability is None and not results.fd:
        return None
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8.2, 6.6), sharex=True)
    if stability is not None:
        for mode in range(stability.frequency_Hz.shape[1]):
            # ten colours, then the same colours dashed: no two modes look alike
            style = dict(lw=1.2, color=f"C{mode % 10}", ls=("-", "--", ":")[min(mode // 10, 2)])
            top.plot(stability.speed_m_s, stability.frequency_Hz[:, mode], label=f"mode {mode + 1}", **style)
            bottom.plot(stability.speed_m_s, stability.damping_ratio[:, mode], **style)
    for speed, fd in sorted(results.fd.items()):
        top.plot(np.full(fd.mode_frequency_Hz.shape, speed), fd.mode_frequency_Hz, "k.", ms=5)
        bottom.plot(np.full(fd.mode_damping_ratio.shape, speed), fd.mode_damping_ratio, "k.", ms=5)
    published = agreement.published_modes(results)
    if published is not None:
        for name in published:
            if name.startswith("f_"):
                top.plot(published["U_m_s"], published[name], "D", mfc="none", color="tab:blue", ms=5,
                         label="IABSE TG3.1 published" if name == "f_z_Hz" else None)
            elif name.startswith("zeta_"):
                bottom.plot(published["U_m_s"], published[name], "D", mfc="none", color="tab:blue", ms=5)
    if stability is not None and np.isfinite(stability.flutter_speed_m_s):
        for axes in (top, bottom):
            axes.axvline(stability.flutter_speed_m_s, color="tab:red", ls="--", lw=1.0)
        bottom.annotate(f"flutter {stability.flutter_speed_m_s:.2f} m/s, {stability.flutter_frequency_Hz:.3f} Hz",
                        (stability.flutter_speed_m_s, bottom.get_ylim()[1]), xytext=(-6, -6),
                        textcoords="offset points", ha="right", va="top", color="tab:red", fontsize=8)
    bottom.axhline(0.0, color="grey", lw=0.8)
    top.set_ylabel("in-wind frequency [Hz]")
    bottom.set_ylabel("damping ratio [1]")
    bottom.set_xlabel("mean wind speed U [m/s]")
    top.set_title(f"{results.case.name}: in-wind modes (dots: at the run speeds)")
    for axes in (top, bottom):
        axes.grid(True, alpha=0.3)
    if top.get_legend_handles_labels()[0]:
        top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    file_name = "modes.png"
    save_figure(figure, directory, file_name)
    flutter = "" if stability is None else f" Flutter speed {stability.flutter_speed_m_s:.2f} m/s (red)."
    return Figure(file_name, f"In-wind frequencies and damping ratios against mean speed.{flutter}")


def same_seed_figure(results: Results, speed: float, seed: int, directory: Path) -> Figure:
    """Overlay of the FD and TD histories of one realisation over a short window, one panel per output, with their
    difference magnified to be seen (compare.same_seed)."""
    result = results.same_seed[(speed, seed)]
    outputs = results.case.outputs
    figure, panels = plt.subplots(len(outputs), 1, figsize=(7.6, 1.9 * len(outputs) + 0.6), sharex=True,
                                  squeeze=False)
    # One magnification for every panel (a power of ten), so that the one legend holds for all of them.
    peaks = np.max(np.abs(result.window_td - result.window_fd), axis=0)
    sizes = np.max(np.abs(result.window_fd), axis=0)
    seen = peaks > 0
    magnify = 10.0 ** np.floor(np.log10(0.5 * np.min(sizes[seen] / peaks[seen]))) if seen.any() else 1.0
    for column, (output, axes) in enumerate(zip(outputs, panels[:, 0])):
        scale, label, units = agreement.display_scale(results, output)
        fd, td = result.window_fd[:, column] * scale, result.window_td[:, column] * scale
        difference = td - fd
        axes.plot(result.window_time_s, fd, color="black", lw=1.4, label="FD (inverse transform of the lines)")
        axes.plot(result.window_time_s, td, color="tab:red", lw=0.9, ls="--", label="TD (periodic steady state)")
        axes.plot(result.window_time_s, magnify * difference, color="tab:blue", lw=0.7,
                  label=f"(TD - FD) x {magnify:.0e}")
        verdict = "pass" if result.passed[column] else "FAIL"
        axes.set_title(f"{label}: TD - FD RMS {100 * result.relative_rms_difference[column]:.3g} % (bound "
                       f"{100 * (result.hold_bound[column] + result.fit_bound[column]):.3g} %), {verdict}",
                       fontsize=9)
        axes.set_ylabel(f"[{units}]")
        axes.grid(True, alpha=0.3)
    panels[0, 0].legend(fontsize=7, ncol=3, loc="lower left", framealpha=0.7)
    panels[-1, 0].set_xlabel("t [s]")
    figure.suptitle(f"{results.case.name}: one realisation, U = {speed:g} m/s, seed {seed}, T0 = "
                    f"{result.period_s:g} s, dt = {result.dt_s:g} s", fontsize=10)
    file_name = f"same_seed_U{_slug(format(speed, 'g'))}_seed{seed}.png"
    save_figure(figure, directory, file_name)
    caption = (f"Same seed at U = {speed:g} m/s, seed {seed}, self-excited forces "
               f"{'on' if result.self_excited else 'off'}: FD and TD histories of one realisation over a window "
               "around the largest difference, and their difference magnified.")
    if result.diagnosis:
        caption += f" Where they differ: {result.diagnosis}"
    return Figure(file_name, caption)


def _same_seed_summary(results: Results) -> str:
    """One line on what the same-seed runs measured: the largest hold and fit parts, and where."""
    if not results.same_seed:
        return ("<li>same seed: none in the file, so the statistical checks carry no allowance for the time step and "
                "the rheological fit</li>")
    worst = {}
    for (speed, seed), run in results.same_seed.items():
        for name in ("hold_bound", "fit_bound"):
            values = getattr(run, name)
            k = int(np.argmax(values))
            if values[k] > worst.get(name, (-1.0,))[0]:
                worst[name] = (float(values[k]), results.case.outputs[k], speed)
    agree = sum(bool(np.all(run.passed)) for run in results.same_seed.values())
    parts = [f"{label} up to {100 * value:.2g} % ({output} at {speed:g} m/s)" for label, (value, output, speed) in
             (("time-step hold", worst["hold_bound"]), ("rheological fit", worst["fit_bound"]))]
    return (f"<li>same seed (one realisation through both solvers, T0 = the record): {agree} of "
            f"{len(results.same_seed)} agree within their bound; TD - FD explained by the {parts[0]} and the "
            f"{parts[1]}, relative RMS of the difference to the FD RMS</li>")


def _format(value: float) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.4g}"


def _table(checks: list[agreement.Check]) -> str:
    rows = []
    for check in checks:
        verdict = {True: "pass", False: "FAIL", None: "not judged"}[check.passed]
        css = {True: "pass", False: "fail", None: "na"}[check.passed]
        rows.append(
            f"<tr class='{css}'><td>{html.escape(check.group)}</td><td>{html.escape(check.item)}</td>"
            f"<td>{html.escape(check.quantity)}</td><td>{_format(check.interval.estimate)}</td>"
            f"<td>[{_format(check.interval.low)}, {_format(check.interval.high)}]</td>"
            f"<td>{html.escape(check.interval.method)}</td>"
            f"<td>{html.escape(check.target_label)} = {_format(check.target)}</td><td>{verdict}</td>"
            f"<td>{html.escape(check.note)}</td></tr>"
        )
    head = ("<tr><th>check</th><th>item</th><th>quantity</th><th>estimate</th><th>interval</th><th>interval from</th>"
            "<th>value tested</th><th>verdict</th><th>note</th></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def figure_html(directory: Path, figure: Figure) -> str:
    """A figure embedded as base64 PNG (the page works offline), linked to its file, with its caption."""
    data = base64.b64encode((directory / figure.file_name).read_bytes()).decode("ascii")
    return (f"<figure><a href='{figure.file_name}'><img alt='{html.escape(figure.caption)}' "
            f"src='data:image/png;base64,{data}'></a><figcaption>{html.escape(figure.caption)} "
            f"(<a href='{figure.file_name}'>{figure.file_name}</a>)</figcaption></figure>")


STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; font-size: 0.85em; margin: 1em 0; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: left; }
tr.pass td:nth-child(8) { color: #176e1e; } tr.fail td:nth-child(8) { color: #b00; font-weight: bold; }
tr.na td:nth-child(8) { color: #777; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; } img { max-width: 560px; }
figcaption { font-size: 0.85em; max-width: 560px; }
"""


def write_report(results_path, directory) -> Path:
    """Write the figures and ``index.html`` for a results file into ``directory``; returns the index path."""
    results = read_results(results_path)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    figures: dict[str, list[Figure]] = {"Power spectral densities": [], "RMS against mean speed": [],
                                        "In-wind modes and flutter": []}
    for speed in results.speeds:
        for output in results.case.outputs:
            figures["Power spectral densities"].append(psd_figure(results, output, speed, directory))
    for output in results.case.outputs:
        figures["RMS against mean speed"].append(rms_figure(results, output, directory))
    modes = modes_figure(results, directory)
    if modes is not None:
        figures["In-wind modes and flutter"].append(modes)
    if results.same_seed:
        figures["One realisation through both solvers (same seed)"] = [
            same_seed_figure(results, speed, seed, directory) for speed, seed in sorted(results.same_seed)]
    checks = agreement.all_checks(results)
    index = directory / INDEX
    index.write_text(_page(results, results_path, checks, figures, directory), encoding="utf-8")
    return index


def _page(results: Results, results_path, checks, figures, directory: Path) -> str:
    case, settings, stability = results.case, results.settings, results.stability
    passed = sum(check.passed is True for check in checks)
    failed = sum(check.passed is False for check in checks)
    not_judged = sum(check.passed is None for check in checks)
    seeds = ", ".join(f"{speed:g} m/s: {len(results.seeds(speed))}" for speed in results.speeds)
    flutter = ("not computed" if stability is None else
               f"{stability.flutter_speed_m_s:.3f} m/s at {stability.flutter_frequency_Hz:.4f} Hz"
               if np.isfinite(stability.flutter_speed_m_s) else "none found in the speeds searched")
    summary = (
        f"<ul><li>case <b>{html.escape(case.name)}</b>, content hash <code>{case.content_hash[:16]}</code>, "
        f"written by buffet {html.escape(case.package_version)}, file {html.escape(str(results_path))}</li>"
        f"<li>outputs: {html.escape(', '.join(case.outputs))}"
        f"{'; torsion shown as B/2 theta [m], B = %g m' % case.deck_width_m if case.torsion_as_equivalent else ''}"
        f"</li><li>TD: record {settings.td_duration_s:g} s, time step {settings.td_dt_s:g} s, cut-off "
        f"{settings.td_cutoff_Hz:g} Hz, self-excited forces {'on' if settings.self_excited else 'off'}; seeds per "
        f"speed: {seeds}</li><li>FD: {settings.n_frequencies} frequencies, {settings.frequency_min_Hz:g}-"
        f"{settings.frequency_max_Hz:g} Hz, linearisation {html.escape(settings.linearisation)}</li>"
        f"<li>flutter speed (FD): {flutter}</li>{_same_seed_summary(results)}"
        f"<li>agreement: {passed} pass, {failed} fail, {not_judged} not judged, of {len(checks)} checks. Intervals "
        f"are {agreement.CONFIDENCE:.0%}: about one check in twenty fails by chance alone.</li></ul>"
    )
    sections = [f"<h2>Agreement</h2>{_table(checks)}"]
    for title, items in figures.items():
        if items:
            sections.append(f"<h2>{html.escape(title)}</h2>" + "".join(figure_html(directory, f) for f in items))
    notes = (
        "<h2>How the checks are made</h2><ul>"
        "<li>RMS: the root of the seeds' mean square with a Student t interval on the seed mean squares; with one "
        "seed, the record-length error 1/sqrt(B_s T) of Bendat and Piersol, B_s = (int G)^2 / int G^2 of the FD "
        "PSD. The check passes when the FD RMS as the TD samples it lies inside: the FD response on the TD's own "
        "wind lines (their frequency grid and double indexing), less the variance a record's mean takes away "
        "(1 - sinc^2(f T) of each line is kept). The interval is widened by the bound of the same-seed comparison "
        "at that speed (first-order hold of the time stepping and the rheological fit's departure from the "
        "derivative tables, both derived from the TD state space; see the same-seed figures).</li>"
        "<li>PSD: energies in a band around each in-wind frequency and in the background between them, as "
        "the ratio TD/FD per seed, with the same interval rules, the FD spectrum on the TD's lines seen through the "
        "Welch estimator (Hann window, segment mean removed); passes when 1 lies inside. The same-seed bound b "
        "widens it by (1 + b / sqrt(p))^2 - 1 for a band holding the share p of the variance. The peak frequency "
        "passes when FD and TD agree to one TD bin plus zeta f, and is not judged where either shows no peak "
        "inside the band.</li>"
        "<li>Published values (IABSE TG3.1): the band is the participants' quoted scatter, its upper ends "
        f"({agreement.PUBLISHED_BAND_VERTICAL:.0%} vertical, {agreement.PUBLISHED_BAND_TORSIONAL:.0%} torsional); "
        f"for the flutter speed, which has no quoted scatter, {agreement.PUBLISHED_BAND_FLUTTER:.0%}.</li></ul>"
    )
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>buffet report: {html.escape(case.name)}</title><style>{STYLE}</style></head><body>"
        f"<h1>buffet report: {html.escape(case.name)}</h1>{summary}{''.join(sections)}{notes}"
        f"<h2>Case file</h2><pre>{html.escape(case.source_text)}</pre></body></html>"
    )
