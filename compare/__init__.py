"""Compare layer: case files, runs of both solvers, agreement metrics, HDF5 results, reports and the buffet CLI.
The only package that imports both solvers."""
