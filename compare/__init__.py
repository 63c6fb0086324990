"""Checks: agreement of the time-domain simulator with the frequency-domain solver (statistics over seeds, same-seed
verdicts) and of both with published values. Reads results only; computes no physics."""
