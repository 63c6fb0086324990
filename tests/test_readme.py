"""The README is the front door: its Python example runs as written, and its commands name only what exists."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from buffet.cli.commands import build_parser

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.M | re.S)


@pytest.mark.slow
def test_the_python_example_runs(tmp_path):
    (example,) = _blocks("python")
    run = subprocess.run([sys.executable, "-c", example], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("flutter 77.48 m/s") and (tmp_path / "report" / "index.html").exists()


def test_the_tour_commands_parse():
    """Every command of the tour parses with the options it shows (nothing renamed since)."""
    parser = build_parser()
    (tour,) = [block for block in _blocks("sh") if ".venv/bin/buffet cases" in block]
    for line in tour.splitlines():
        command = line.split("#")[0].split()
        assert command[0] == ".venv/bin/buffet"
        parser.parse_args(command[1:])


def test_the_front_door_is_short_and_refers_only_to_the_repository():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 120
    for target in re.findall(r"\]\(([^)#]+)\)", text):
        assert (README.parent / target).exists(), target


def test_no_file_of_the_repository_points_outside_it():
    """No document, docstring or script names a path of one machine or a folder beside the repository."""
    # Written in pieces so that this test is not itself a file that names them.
    forbidden = ["/wo" "rk/", "/ho" "me/", "/Us" "ers/", "/t" "mp/", ".." "/shared", "METH" "ODS.md"]
    pattern = re.compile("|".join(re.escape(name) for name in forbidden))
    tracked = subprocess.run(["git", "ls-files"], cwd=README.parent, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    offenders = []
    for name in tracked.stdout.split():
        path = README.parent / name
        if path.suffix in {".py", ".md", ".toml", ".txt", ".cfg", ".sh", ""} and path.is_file() and path != Path(__file__):
            for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
                if pattern.search(line):
                    offenders.append(f"{name}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
