"""``buffet wind`` and ``buffet td``: JSON layout, units in --help, clear errors."""
import json

import pytest

from compare.cli import main
from compare.cli.td import parse_seeds


def test_td_json_reports_rms_over_seeds_and_psd(capsys):
    assert main(["td", "iabse-1.1a", "--speed", "30", "--duration", "300", "--dt", "0.1", "--seeds", "1-3",
                 "--psd-at", "0.1,0.278", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["case"] == "iabse-1.1a" and report["speed_m_s"] == 30.0 and report["seeds"] == [1, 2, 3]
    assert set(report["outputs"]) == {"section.z", "section.theta"}
    for row in report["outputs"].values():
        assert row["rms_mean"] > 0 and row["rms_std"] >= 0 and len(row["psd"]) == 2


def test_wind_prints_target_and_sample_std(capsys, tmp_path):
    path = tmp_path / "wind.h5"
    assert main(["wind", "iabse-1.1a", "--speed", "30", "--duration", "300", "--dt", "0.25", "--seed", "2",
                 "-o", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["components"]) == {"w"} and path.exists()
    row = report["components"]["w"]
    assert row["target_std_m_s"] == pytest.approx(0.05 * 30)
    assert row["sample_std_m_s"] == pytest.approx(row["band_target_std_m_s"], rel=0.02)


def test_help_states_units(capsys):
    with pytest.raises(SystemExit):
        main(["td", "--help"])
    text = capsys.readouterr().out
    assert "[m/s]" in text and "[s]" in text and "[Hz]" in text


def test_bad_input_is_a_clear_error(capsys):
    assert main(["td", "iabse-1.1a", "--speed", "30", "--dt", "0.9", "--seeds", "1"]) == 1
    assert "Nyquist" in capsys.readouterr().err
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds("3-1")
    assert parse_seeds("1,4,7-9") == [1, 4, 7, 8, 9]
