"""The suite's numbers do not depend on the machine's CPU: numpy's transcendental functions round
as glibc's do (the Makefile turns off numpy's AVX-512 dispatch, whose SVML kernels round
differently; see the Makefile's comment for what that changed)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

PROBE = """
import math, sys
import numpy as np
x = np.random.default_rng(0).uniform(-10.0, 10.0, 100_000)
for name in ("exp", "log1p", "sin", "cos", "arctan"):
    arg = np.abs(x) if name == "log1p" else x
    f, g = getattr(np, name), getattr(math, {"arctan": "atan"}.get(name, name))
    differ = int(np.sum(f(arg) != np.array([g(v) for v in arg.tolist()])))
    print(name, differ)
"""


def _differences(env: dict[str, str]) -> dict[str, int]:
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    return {name: int(n) for name, n in (line.split() for line in out.stdout.splitlines())}


def test_numpy_rounds_as_glibc_does():
    """Claim: under the suite's environment, numpy's exp, log1p, sin, cos and arctan equal
    Python's math (glibc) bit for bit on 1e5 draws in [-10, 10] (no tolerance). Damaged: on a CPU
    with AVX-512, the same probe with numpy's dispatch on (the variable emptied) differs (about 5 %
    of exp's values); on one without, there is nothing to turn off and that part is skipped."""
    assert _differences(dict(os.environ)) == dict.fromkeys(("exp", "log1p", "sin", "cos", "arctan"), 0)
    with_dispatch = _differences({**os.environ, "NPY_DISABLE_CPU_FEATURES": ""})
    if with_dispatch["exp"] == 0:
        pytest.skip("no AVX-512 (SVML) kernels on this CPU: numpy rounds as glibc does anyway")
    assert with_dispatch["exp"] > 1000, with_dispatch
