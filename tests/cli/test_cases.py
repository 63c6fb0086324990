"""buffet cases / buffet show: listing, summaries, JSON output, errors and help."""
import json

import pytest

from buffet.cases.case import BUNDLED_CASES, CASES_DIR
from buffet.cli import main


def test_cases_lists_every_bundled_case(capsys):
    assert main(["cases", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["name"] for row in rows] == list(BUNDLED_CASES)
    assert all(row["description"] and row["source"] for row in rows)
    assert main(["cases"]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in BUNDLED_CASES)


def test_show_json_summarises_the_bridge(capsys):
    """Numbers shown are those of the benchmark file: 12 modes, first frequency 0.0521 Hz, modal mass 1.74e7."""
    assert main(["show", "iabse-2a", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["structure"]["n_modes"] == 12
    assert summary["structure"]["frequency_Hz"][0] == 0.0521
    assert summary["structure"]["modal_mass"][0] == 1.74e7
    assert summary["structure"]["outputs"]["midspan"] == {"node_index": 35, "x_m": 0.0}
    assert summary["grid"]["length_m"] == pytest.approx(2696.0)
    assert summary["deck"]["B_m"] == 31.0
    assert summary["analysis"]["speeds_m_s"] == [15.0, 30.0, 45.0, 60.0]
    assert summary["outputs"][:3] == ["midspan.y", "midspan.z", "midspan.theta"]


def test_show_text_accepts_a_path(capsys):
    assert main(["show", str(CASES_DIR / "iabse-1.1a.toml")]) == 0
    text = capsys.readouterr().out
    assert "0.2780" in text and "section.z, section.theta" in text and "published results" in text


def test_show_reports_bad_cases_as_errors(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    text = (CASES_DIR / "iabse-1.1a.toml").read_text().replace("B_m = 31.0", "B_m = -31.0")
    bad.write_text(text.replace('"../iabse-tg31/', f'"{CASES_DIR.parent / "iabse-tg31"}/'))
    assert main(["show", str(bad)]) == 1
    message = capsys.readouterr().err
    assert str(bad) in message and "deck.B_m" in message and "positive width" in message
    assert main(["show", "no-such-case"]) == 1
    assert "not a bundled case" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["show", "cases"])
def test_help_gives_units(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    assert "[Hz]" in text and "[kg m^2]" in text and "[m/s]" in text
