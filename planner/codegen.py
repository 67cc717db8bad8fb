"""Code generation: CasADi functions compiled to shared libraries with the system C compiler.

:func:`compile_function` writes C with CasADi's ``CodeGenerator``, compiles it once, caches the
library under the planner cache keyed by the function's serialization and the compiler flags, and
loads it back with ``casadi.external``. Without a working compiler it warns and returns the
interpreted function, so callers never need two code paths.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

from ._bridge import cache_dir

DEFAULT_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-ffast-math")


def compiler() -> str | None:
    """The C compiler to use: ``$CC``, else ``cc`` or ``gcc`` on PATH (None if there is none)."""
    for candidate in (os.environ.get("CC"), "cc", "gcc"):
        if candidate and shutil.which(candidate):
            return candidate
    return None


def compile_function(function: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS) -> ca.Function:
    """``function`` compiled to C and loaded back with ``casadi.external`` (cached on disk).

    Args:
        function: any CasADi function that supports code generation (SX, MX, maps, solvers that
            generate, ...).
        flags: compiler flags. ``-ffast-math`` is in the default; drop it where IEEE semantics
            matter (NaN checks inside the generated code).

    Returns:
        The compiled function, or ``function`` itself with a warning if no compiler works.
    """
    cc = compiler()
    if cc is None:
        warnings.warn(
            "no C compiler found: using the interpreted CasADi function", RuntimeWarning, stacklevel=2
        )
        return function
    name = function.name()
    key = hashlib.sha256("\0".join([function.serialize(), cc, *flags, ca.__version__]).encode()).hexdigest()[
        :32
    ]
    directory = cache_dir().parent / "codegen" / key
    library = directory / f"lib{name}.so"
    if not library.is_file():
        try:
            _build(function, cc, flags, directory, library)
        except (OSError, subprocess.CalledProcessError) as exc:
            detail = getattr(exc, "stderr", "") or str(exc)
            warnings.warn(
                f"compiling {name} failed ({detail.strip()[:300]}): using the interpreted function",
                RuntimeWarning,
                stacklevel=2,
            )
            return function
    return ca.external(name, str(library))


def _build(function: ca.Function, cc: str, flags: Sequence[str], directory: Path, library: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        source = f"{function.name()}.c"
        generator = ca.CodeGenerator(source, {"with_header": False})
        generator.add(function)
        generator.generate(tmp + os.sep)
        partial = Path(tmp) / library.name
        subprocess.run(
            [cc, *flags, "-fPIC", "-shared", "-o", str(partial), str(Path(tmp) / source), "-lm"],
            check=True,
            capture_output=True,
            text=True,
        )
        os.replace(partial, library)  # atomic: a concurrent build never sees half a library
