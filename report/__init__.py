"""The HTML report of a results file: figures, the verdict and the agreement table."""
