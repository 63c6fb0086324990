"""The solver-call layer: every run of the frequency-domain solver or the time-domain simulator from a case."""
