"""Single-threaded BLAS/LAPACK while many small matrices are factorised in one batch.

OpenBLAS threads gain nothing on a batch of n ~ 200 matrices (measured here: 0.34 ms per 201 x 201 Cholesky on one
thread, 0.51 ms on two) and, when the cores are shared with other processes, their busy-waiting made each
factorisation 80 ms, 250 times slower.
"""

import threadpoolctl


def single_threaded():
    """Context manager running its body with one BLAS thread, restoring the previous count afterwards."""
    return threadpoolctl.threadpool_limits(limits=1, user_api="blas")
