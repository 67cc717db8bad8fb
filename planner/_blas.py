"""One thread for the OpenBLAS inside the casadi wheel.

CasADi's IPOPT factorizes with MUMPS on that OpenBLAS (``libcasadi-tp-openblas``), which starts
one thread per core. On the planner's NLPs (a few thousand variables, small dense fronts) the
extra threads only wait for each other: the 70 % plan of ``problems/spong_acrobot_min_time.yaml``
took 75.7 s of CPU (15 s of it in the kernel) for the same 44 s of wall as 56.5 s of CPU on one
thread, to the same plan bit for bit. Under a process pool or a parallel test run, where every
core already runs a solve, that waste is time taken from the others.

:func:`single_threaded_solver_blas` sets it to one thread (once per process, before or after
CasADi loaded it) unless ``OPENBLAS_NUM_THREADS`` or ``OMP_NUM_THREADS`` is set: then the user's
choice stands. numpy's own OpenBLAS is left alone.
"""

from __future__ import annotations

import ctypes
import functools
import os
import re
from pathlib import Path

_SONAME = re.compile(r"libcasadi-tp-openblas\.so\.\d+$")


@functools.cache
def single_threaded_solver_blas() -> bool:
    """Set casadi's OpenBLAS to one thread; True if it was set (False: the user's environment
    chose, or this casadi has no such library, as on platforms other than Linux)."""
    if os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS"):
        return False
    import casadi

    # the file named as its SONAME: the one IPOPT's plugin loads (the wheel holds copies, not links)
    for path in sorted(Path(casadi.__file__).parent.glob("libcasadi-tp-openblas.so.*")):
        if _SONAME.search(path.name):
            try:
                ctypes.CDLL(str(path)).openblas_set_num_threads(1)
            except (OSError, AttributeError):
                return False
            return True
    return False


__all__ = ["single_threaded_solver_blas"]
