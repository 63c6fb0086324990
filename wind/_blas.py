"""Single-threaded BLAS/LAPACK while many small matrices are factorised in one batch.

OpenBLAS threads gain nothing on a batch of n ~ 200 matrices (measured here: 0.34 ms per 201 x 201 Cholesky on one
thread, 0.51 ms on two) and, when the cores are shared with other processes, their busy-waiting made each
factorisation 80 ms, 250 times slower. ``threadpoolctl`` is used when installed; otherwise the thread count of the
OpenBLAS bundled with numpy is set through its C API; otherwise nothing is changed (same results, only speed).
"""

import contextlib
import ctypes
import glob
import os

import numpy as np

_SYMBOLS = (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
            ("openblas_get_num_threads", "openblas_set_num_threads"))


def _bundled_openblas():
    """(get_num_threads, set_num_threads) of numpy's bundled OpenBLAS, or None."""
    for path in sorted(glob.glob(os.path.dirname(np.__file__) + ".libs/lib*openblas*.so*")):
        try:
            library = ctypes.CDLL(path)  # already loaded by numpy: the same handle
        except OSError:
            continue
        for get, set_ in _SYMBOLS:
            if hasattr(library, get) and hasattr(library, set_):
                return getattr(library, get), getattr(library, set_)
    return None


try:
    import threadpoolctl
except ImportError:
    threadpoolctl = None
_OPENBLAS = None if threadpoolctl is not None else _bundled_openblas()


@contextlib.contextmanager
def single_threaded():
    """Run the body with one BLAS thread, restoring the previous count afterwards."""
    if threadpoolctl is not None:
        with threadpoolctl.threadpool_limits(limits=1, user_api="blas"):
            yield
        return
    if _OPENBLAS is None:
        yield
        return
    get_threads, set_threads = _OPENBLAS
    previous = get_threads()
    set_threads(1)
    try:
        yield
    finally:
        set_threads(previous)
