"""Runs: executors, the tasks of a comparison, and sweeps over cases."""
