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
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import casadi as ca

from ._bridge import cache_dir

DEFAULT_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-ffast-math")

EXACT_FLAGS: tuple[str, ...] = ("-O2", "-ffp-contract=off")
"""No ``-ffast-math`` and no contraction into fused multiply-adds: the compiled functions round
exactly as CasADi's virtual machine does, so a solve takes the same path either way
(tests/test_search.py compares the iterates)."""

ENVIRONMENT = "PLANNER_CODEGEN"
"""Set to ``0`` to keep the screening's NLP functions interpreted (for comparison, or where
compiling is slower than it saves)."""


def nlp_codegen_enabled() -> bool:
    """False when ``$PLANNER_CODEGEN`` is ``0`` (see :data:`ENVIRONMENT`)."""
    return os.environ.get(ENVIRONMENT, "1").strip() != "0"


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
    library = compile_library([function], function.name(), flags, what=function.name())
    return function if library is None else ca.external(function.name(), str(library))


def compile_library(
    functions: Sequence[ca.Function], name: str, flags: Sequence[str] = DEFAULT_FLAGS, *, what: str = ""
) -> Path | None:
    """Generate C for ``functions`` (one source file), compile it into ``lib<name>.so`` once and
    cache it under the planner cache, keyed by a hash of the source, the compiler, the flags and
    the CasADi version. Returns the library's path, or None with a warning if no compiler works
    (``what`` names the functions in the warning)."""
    what = what or name
    cc = compiler()
    if cc is None:
        warnings.warn(f"no C compiler found: using the interpreted {what}", RuntimeWarning, stacklevel=3)
        return None
    root = cache_dir().parent / "codegen"
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root) as tmp:
        source = Path(tmp) / f"{name}.c"
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        for function in functions:
            generator.add(function)
        generator.generate(tmp + os.sep)
        key = hashlib.sha256(
            source.read_bytes() + "\0".join([cc, *flags, ca.__version__]).encode()
        ).hexdigest()[:32]
        library = root / key / f"lib{name}.so"
        if library.is_file():
            return library
        with _exclusive(root / f"{key}.lock"):  # the screening's workers ask for the same library at once
            if library.is_file():  # another process compiled it while this one waited
                return library
            partial = Path(tmp) / library.name
            try:
                subprocess.run(
                    [cc, *flags, "-fPIC", "-shared", "-o", str(partial), str(source), "-lm"],
                    check=True,
                    capture_output=True,
                    text=True,
                )
            except (OSError, subprocess.CalledProcessError) as exc:
                detail = getattr(exc, "stderr", "") or str(exc)
                warnings.warn(
                    f"compiling {what} failed ({detail.strip()[:300]}): using the interpreted {what}",
                    RuntimeWarning,
                    stacklevel=3,
                )
                return None
            library.parent.mkdir(parents=True, exist_ok=True)
            os.replace(partial, library)  # atomic: a reader never sees half a library
    return library


@contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (created if missing) for the ``with`` block: the processes of
    a screening that need the same library compile it once, the others wait and load it. Where
    ``fcntl`` is missing (Windows) each process compiles its own copy, as before."""
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def compile_nlp_functions(solver: ca.Function, flags: Sequence[str] = DEFAULT_FLAGS) -> Path | None:
    """The functions an NLP solver evaluates (its oracle and derivatives) generated as C, compiled
    into one library (cached by a hash of the source) for ``casadi.nlpsol(name, solver, library)``.
    None, with a warning, without a working compiler."""
    functions = [solver.oracle()] + [solver.get_function(name) for name in solver.get_function()]
    return compile_library(functions, "nlp", flags, what="NLP functions")


def compiled_nlpsol(
    name: str, plugin: str, solver: ca.Function, options: dict, flags: Sequence[str] = DEFAULT_FLAGS
) -> ca.Function | None:
    """``casadi.nlpsol(name, plugin, library, options)`` on the compiled library of ``solver``'s
    functions (:func:`compile_nlp_functions`), without the options that say how to derive them
    (``expand``, ``grad_f``, ``jac_g``, ``hess_lag``: the library has them). None, with a warning,
    without a working compiler."""
    library = compile_nlp_functions(solver, flags)
    if library is None:
        return None
    table = {k: v for k, v in options.items() if k not in ("expand", "grad_f", "jac_g", "hess_lag")}
    return ca.nlpsol(name, plugin, str(library), table)
