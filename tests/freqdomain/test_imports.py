"""The frequency-domain solver stays light: importing it (and running it) never loads numba or the time-domain
simulator, whose start-up the commands that only need the frequency domain must not pay."""
import subprocess
import sys

PROBE = """
import sys, warnings
warnings.simplefilter("ignore")
import numpy as np
from buffet.cases import load_case
from buffet.freqdomain import buffeting_response, flutter
case = load_case("iabse-1.1a")
buffeting_response(case.model, case.grid, case.deck, case.turbulence, 30.0, linearisation="undeformed")
flutter(case.model, case.grid, case.deck, linearisation="undeformed")
print(sorted(name for name in sys.modules if name.split(".")[0] == "numba" or name.startswith("buffet.timedomain")))
"""


def test_the_frequency_domain_never_imports_numba_or_the_time_domain():
    run = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]", run.stdout
