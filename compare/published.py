"""Checks against published values (the IABSE TG3.1 step 1.1a format of :mod:`buffet.cases.published`): the FD RMS,
the TD mean RMS and the flutter speed, each with the band the source's own scatter supports."""
from __future__ import annotations

import numpy as np

from buffet.compare.agreement import Check, display_scale, item_label
from buffet.compare.statistics import Interval
from buffet.store.results import Results

# IABSE TG3.1 participants' scatter of the RMS values: "about 5-10 % (vertical) and 10-25 % (torsional)".
# The upper ends are used as the band. The source quotes no scatter for the flutter speed; the lower end of the
# quoted RMS scatter is used for it, since flutter of the flat plate is a deterministic eigenvalue problem.
PUBLISHED_BAND_VERTICAL = 0.10
PUBLISHED_BAND_TORSIONAL = 0.25
PUBLISHED_BAND_FLUTTER = 0.05
#: The published kinds of response and the DOF each describes.
RMS_KIND_DOF = {"vertical": "z", "torsional_equivalent": "theta"}
PSD_KIND_DOF = {"vertical_m2_per_Hz": "z", "torsional_equivalent_m2_per_Hz": "theta"}


def published_checks(results: Results) -> list[Check]:
    """FD RMS, TD mean RMS and flutter speed against the published values of the case, if any.

    The band is the source's own scatter (module constants), relative to the published value.
    """
    published = results.case.published
    if published is None:
        return []
    checks = []
    bands = {"vertical": (PUBLISHED_BAND_VERTICAL, "vertical 5-10 %"),
             "torsional_equivalent": (PUBLISHED_BAND_TORSIONAL, "torsional 10-25 %")}
    for kind, (speeds, values) in published.rms.items():
        output = first_output_with_dof(results, RMS_KIND_DOF[kind])
        if output is None:
            continue
        band, scatter = bands[kind]
        column = results.case.outputs.index(output)
        scale, label, units = display_scale(results, output)
        for published_speed, reference in zip(speeds, values):
            speed = _matching_speed(results, float(published_speed))
            if speed is None:
                continue
            interval = Interval(float(reference), reference * (1 - band), reference * (1 + band),
                                f"published +- {band:.0%} (upper end of the quoted scatter, {scatter})")
            candidates = []
            if speed in results.fd:
                candidates.append(("FD RMS", float(results.fd[speed].rms[column] * scale)))
            seeds = results.td_at(speed)
            if seeds:
                candidates.append((f"TD mean RMS ({len(seeds)} seeds)",
                                   float(np.mean([seed.rms[column] for seed in seeds]) * scale)))
            for target_label, target in candidates:
                checks.append(Check(group="published RMS", item=item_label(label, speed), quantity=f"RMS [{units}]",
                                    interval=interval, target=target, target_label=target_label,
                                    passed=interval.contains(target), output=output, speed_m_s=speed))
    flutter = published.flutter_speed_m_s
    if flutter is not None and results.stability is not None:
        target = results.stability.flutter_speed_m_s
        interval = Interval(flutter, flutter * (1 - PUBLISHED_BAND_FLUTTER), flutter * (1 + PUBLISHED_BAND_FLUTTER),
                            f"published +- {PUBLISHED_BAND_FLUTTER:.0%} (no scatter quoted for the flutter speed)")
        found = bool(np.isfinite(target))
        checks.append(Check(group="published flutter speed", item="flutter onset", quantity="flutter speed [m/s]",
                            interval=interval, target=float(target), target_label="FD flutter speed",
                            passed=interval.contains(target) if found else False,
                            note="" if found else "no flutter found in the speed range searched"))
    return checks


def published_rms_series(results: Results, output: str) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Published RMS of an output in display units: (speeds [m/s], values, relative band), or None."""
    published = results.case.published
    dof = output.rpartition(".")[2]
    kind = next((kind for kind, of in RMS_KIND_DOF.items() if of == dof), None)
    if published is None or kind not in published.rms or output != first_output_with_dof(results, dof):
        return None
    speeds, values = published.rms[kind]
    return speeds, values, PUBLISHED_BAND_VERTICAL if dof == "z" else PUBLISHED_BAND_TORSIONAL


def published_psd(results: Results, output: str, speed: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Published response PSD points of an output at a speed in display units: (f [Hz], PSD), or None."""
    published = results.case.published
    dof = output.rpartition(".")[2]
    kind = next((kind for kind, of in PSD_KIND_DOF.items() if of == dof), None)
    if published is None or kind not in published.psd or output != first_output_with_dof(results, dof):
        return None
    by_speed = published.psd[kind]
    match = next((values for at, values in by_speed.items() if abs(at - speed) <= 1e-9 * max(1.0, speed)), None)
    return None if match is None else (published.psd_frequency_Hz, match)


def published_modes(results: Results) -> dict[str, np.ndarray] | None:
    """Published in-wind modes as columns (U_m_s, f_z_Hz, zeta_z, ...), or None."""
    return None if results.case.published is None else results.case.published.in_wind_modes


def _matching_speed(results: Results, speed: float) -> float | None:
    for candidate in results.speeds:
        if abs(candidate - speed) <= 1e-9 * max(1.0, abs(speed)):
            return candidate
    return None


def first_output_with_dof(results: Results, dof: str) -> str | None:
    """The first output of the case in DOF ``dof`` (the published values describe one point)."""
    return next((output for output in results.case.outputs if output.rpartition(".")[2] == dof), None)
