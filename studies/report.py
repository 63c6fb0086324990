"""Report page of a study file: the study's section (tables and figures) in a self-contained ``index.html``, written
with the helpers and style of :mod:`compare.report`. Reads the study file only; no solver runs."""
from __future__ import annotations

import html
from pathlib import Path

from buffet.report.page import STYLE, figure_html
from buffet.studies.base import Section, Table, read_study, study_module

INDEX = "index.html"


def _table_html(table: Table) -> str:
    head = "".join(f"<th>{html.escape(cell)}</th>" for cell in table.header)
    rows = []
    for row in table.rows:
        css = " class='fail'" if "FAIL" in row else ""
        rows.append(f"<tr{css}>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row) + "</tr>")
    return (f"<table><caption>{html.escape(table.caption)}</caption><tr>{head}</tr>{''.join(rows)}</table>")


def section_html(section: Section, directory: Path) -> str:
    """One study's section: title, paragraphs, tables, figures (embedded)."""
    paragraphs = "".join(f"<p>{html.escape(text)}</p>" for text in section.paragraphs)
    tables = "".join(_table_html(table) for table in section.tables)
    figures = "".join(figure_html(directory, figure) for figure in section.figures)
    return f"<h2>{html.escape(section.title)}</h2>{paragraphs}{tables}{figures}"


def write_study_report(path, directory) -> Path:
    """Write the figures (PNG) and ``index.html`` of a study file into ``directory``; returns the index path."""
    stored = read_study(path)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    section = study_module(stored.study).section(stored, directory)
    options = html.escape(", ".join(f"{k} = {v}" for k, v in stored.options["parameters"].items()) or "none")
    settings = stored.options["settings"]
    seeded = any("/td/" in key and "/seed_" in key for key in stored.attrs)
    if seeded:
        td = (f"TD seeds {', '.join(map(str, stored.seeds))}, record {settings['td_duration_s']:g} s, dt "
              f"{settings['td_dt_s']:g} s, cut-off {settings['td_cutoff_Hz']:g} Hz, period "
              f"{'the simulator default' if stored.options['period_s'] is None else stored.options['period_s']}")
    else:  # prescribed input (harmonic gusts): one deterministic TD run per variant and speed, no seeds
        td = (f"TD one deterministic run per variant and speed (no seeds), dt {settings['td_dt_s']:g} s, cut-off "
              f"{settings['td_cutoff_Hz']:g} Hz")
    summary = (f"<ul><li>study <b>{html.escape(stored.study)}</b> on case <b>{html.escape(stored.case_name)}</b> "
               f"(hash <code>{stored.case_hash[:16]}</code>), file {html.escape(str(path))}</li>"
               f"<li>speeds {', '.join(f'{u:g}' for u in stored.speeds)} m/s; {td}"
               f"; linearisation {html.escape(settings['linearisation'])}, self-excited forces "
               f"{'on' if settings['self_excited'] else 'off'}</li><li>study parameters: {options}</li></ul>")
    index = directory / INDEX
    index.write_text(
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>buffet study: {html.escape(stored.study)}</title><style>{STYLE}"
        " caption { text-align: left; font-weight: bold; padding: 4px 0; } tr.fail td { color: #b00; }</style>"
        f"</head><body><h1>buffet study: {html.escape(section.title)}</h1>{summary}"
        f"{section_html(section, directory)}<h2>Case file</h2><pre>{html.escape(stored.source_toml)}</pre>"
        "</body></html>", encoding="utf-8")
    return index
