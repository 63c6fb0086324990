"""Report page of a study file: the study's section (tables and figures) in a self-contained ``index.html``, written
through :class:`buffet.report.html.ReportFolder` like the results report. Reads the study file only; no solver runs."""
from __future__ import annotations

import html
from pathlib import Path

from buffet.report.html import ReportFolder, page_html, table_html
from buffet.store.studies import read_study
from buffet.studies.base import Section, study_module


def section_html(section: Section, folder: ReportFolder) -> str:
    """One study's section: title, paragraphs, tables, figures (embedded)."""
    paragraphs = "".join(f"<p>{html.escape(text)}</p>" for text in section.paragraphs)
    tables = "".join(table_html(table.header, table.rows, table.caption,
                                ["fail" if "FAIL" in row else "" for row in table.rows]) for table in section.tables)
    figures = "".join(folder.embed(figure) for figure in section.figures)
    return f"<h2>{html.escape(section.title)}</h2>{paragraphs}{tables}{figures}"


def write_study_report(path, directory) -> Path:
    """Write the figures (PNG) and ``index.html`` of a study file into ``directory`` (a new or empty folder, or an
    earlier buffet report, replaced when the new one is complete); returns the index path."""
    stored = read_study(path)
    with ReportFolder(directory) as folder:
        section = study_module(stored.study).section(stored, folder)
        options = html.escape(", ".join(f"{k} = {v}" for k, v in stored.parameters.items()) or "none")
        settings = stored.settings
        seeded = any("/td/" in key and "/seed_" in key for key in stored.attrs)
        if seeded:
            period = settings["td_period_s"]
            td = (f"TD seeds {', '.join(map(str, stored.seeds))}, record {settings['td_duration_s']:g} s, dt "
                  f"{settings['td_dt_s']:g} s, cut-off {settings['td_cutoff_Hz']:g} Hz, period "
                  f"{'the simulator default' if period is None else f'{period:g} s'}")
        else:  # prescribed input (harmonic gusts): one deterministic TD run per variant and speed, no seeds
            td = (f"TD one deterministic run per variant and speed (no seeds), dt {settings['td_dt_s']:g} s, cut-off "
                  f"{settings['td_cutoff_Hz']:g} Hz")
        summary = (f"<ul><li>study <b>{html.escape(stored.study)}</b> on case <b>{html.escape(stored.case_name)}</b> "
                   f"(hash <code>{stored.case_hash[:16]}</code>), file {html.escape(str(path))}</li>"
                   f"<li>speeds {', '.join(f'{u:g}' for u in stored.speeds)} m/s; {td}"
                   f"; linearisation {html.escape(settings['linearisation'])}, self-excited forces "
                   f"{'on' if settings['self_excited'] else 'off'}</li><li>study parameters: {options}</li></ul>")
        body = (summary + section_html(section, folder)
                + f"<h2>Case file</h2><pre>{html.escape(stored.source_toml)}</pre>")
        return folder.finish(page_html(f"buffet study: {section.title}", body))
