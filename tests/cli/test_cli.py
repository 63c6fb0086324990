"""The buffet command line as a whole: every command's warnings are reported once per kind, with a count."""
from buffet.cli import main


def test_a_repeated_warning_is_reported_once_with_its_count(capsys):
    # Step 1.1c's tables start at V* = 5: the p-k iteration of the lateral mode at 15 m/s asks far below that
    # at every iteration, so the held-end warning is raised many times.
    assert main(["modes", "iabse-1.1c", "--speeds", "15", "--json"]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "ExtrapolationWarning" in line]
    assert len(lines) == 1, err
    assert "more like it" in lines[0] and "outside the table [5, 35]" in lines[0]
