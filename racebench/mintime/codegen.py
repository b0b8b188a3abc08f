"""Compiled derivatives: CasADi functions generated to C, built with the system C compiler, cached.

CasADi evaluates an SX function in its virtual machine, one scalar instruction at a time. The
same function generated to C (``casadi.CodeGenerator``) and compiled evaluates 5–6× faster on
the mintime interval functions (docs/mintime.md). The shared library is cached in the user
cache, ``cache_dir() / "mintime-codegen" / <sha256>.so``, keyed by the generated source, the
compiler's version string and its flags: a second run with the same functions loads it in
milliseconds instead of compiling for seconds. A build is written under a temporary name and
renamed into place, so two processes building the same library at once never leave a partial
file (the last rename wins; both wrote the same bytes).

The compiler is ``$CC`` (split like a shell word list) or ``cc`` / ``gcc`` on ``PATH``. Where
none runs, :func:`compile_functions` returns ``None`` after one :class:`CompilerNotice` and the
caller keeps the virtual machine. CasADi is imported inside the functions (``bench --help``).
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from racebench.errors import Notice

CFLAGS = ("-O1", "-shared", "-fPIC")
"""-O1: as fast as -O2/-O3 on these functions (30 against 33 ms per Hessian map of 1400
intervals) and compiles in two thirds of -O2's time; -O0 evaluates 2× slower."""

CACHE_FOLDER = "mintime-codegen"


class CompilerNotice(Notice):
    """No C compiler: the functions stay in CasADi's virtual machine (slower, same answer)."""


@dataclass(frozen=True)
class Compiler:
    """A C compiler that runs: its command line and its ``--version`` text with its target
    (``-dumpmachine``): part of the library's key."""

    command: tuple[str, ...]
    version: str


@dataclass(frozen=True)
class CompiledFunctions:
    """The compiled equivalents by name, the library they came from and what it cost."""

    functions: dict
    library: Path
    built: bool
    """True: compiled in this call; False: loaded from the cache."""
    time_s: float


def find_compiler() -> tuple[Compiler | None, str]:
    """The C compiler to use, or ``None`` and the reason (``$CC`` missing, none on PATH)."""
    cc = os.environ.get("CC", "").strip()
    if cc:
        return _probe(tuple(shlex.split(cc)), f"CC={cc}")
    for name in ("cc", "gcc"):
        path = shutil.which(name)
        if path:
            return _probe((path,), name)
    return None, "no C compiler (cc, gcc) on PATH and CC is not set"


@functools.lru_cache(maxsize=8)
def _probe(command: tuple[str, ...], label: str) -> tuple[Compiler | None, str]:
    """``command --version`` run once per process; a program that does not run is no compiler."""
    try:
        out = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"the C compiler {label} does not run ({exc.__class__.__name__}: {exc})"
    if out.returncode != 0:
        return None, f"the C compiler {label} does not run ('--version' exited {out.returncode})"
    # the target too: a cache shared by machines of another architecture must not match
    target = subprocess.run([*command, "-dumpmachine"], capture_output=True, text=True, timeout=30)
    machine = target.stdout.strip() if target.returncode == 0 else platform.machine()
    return Compiler(command, f"{out.stdout.strip()}\ntarget {machine}"), ""


def library_key(source: str, compiler: Compiler, flags: tuple[str, ...] = CFLAGS) -> str:
    """sha256 of what determines the library's bytes: source, compiler version, flags."""
    h = hashlib.sha256()
    for part in (source, compiler.version, "\0".join(flags)):
        h.update(part.encode())
        h.update(b"\0\0")
    return h.hexdigest()


def cache_folder() -> Path:
    from racebench.data import cache_dir

    return cache_dir() / CACHE_FOLDER


def compile_functions(functions: list, jacobians: tuple[str, ...] = (),
                      label: str = "mintime") -> CompiledFunctions | None:
    """``functions`` (CasADi Functions) compiled into one shared library and loaded back with
    ``casadi.external``, those named in ``jacobians`` with their Jacobian (so that CasADi can
    differentiate them where it asks, e.g. nlpsol's own set-up). ``None``, after one
    :class:`CompilerNotice`, when no compiler runs, the compile fails or the cache is not
    writable."""
    import casadi as ca

    t0 = time.perf_counter()
    compiler, why = find_compiler()
    if compiler is None:
        warnings.warn(f"{label}: {why}; CasADi's virtual machine evaluates the derivatives "
                      "instead (same answer, slower; -o mintime.compile=off silences this)",
                      CompilerNotice, stacklevel=2)
        return None
    gen = ca.CodeGenerator("mintime_codegen.c", {"with_header": False})
    for fn in functions:
        gen.add(fn)
    for name in jacobians:  # ``casadi.external`` finds ``jac_<name>`` in the library by name
        gen.add(next(fn for fn in functions if fn.name() == name).jacobian())
    source = gen.dump()
    library = cache_folder() / f"{library_key(source, compiler)}.so"
    built = not library.exists()
    if built:
        try:
            error = _build(source, library, compiler)
        except OSError as exc:  # a cache folder that cannot be written, a compiler gone since
            error = f"{exc.__class__.__name__}: {exc}"
        if error:
            warnings.warn(f"{label}: building the compiled derivatives failed ({error}); CasADi's "
                          "virtual machine evaluates them instead", CompilerNotice, stacklevel=2)
            return None
    loaded = {fn.name(): ca.external(fn.name(), str(library)) for fn in functions}
    return CompiledFunctions(loaded, library, built, time.perf_counter() - t0)


def _build(source: str, library: Path, compiler: Compiler) -> str:
    """Compile ``source`` into ``library`` atomically (temp name in the same folder, then rename);
    returns the compiler's last error line, or "" on success."""
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="racebench-codegen-") as tmp:
        c_file = Path(tmp) / "functions.c"
        c_file.write_text(source)
        fd, partial = tempfile.mkstemp(dir=library.parent, prefix=f".{library.stem[:16]}-", suffix=".so.tmp")
        os.close(fd)
        try:
            out = subprocess.run([*compiler.command, *CFLAGS, str(c_file), "-o", partial],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                lines = (out.stderr or out.stdout).strip().splitlines()
                return lines[-1] if lines else f"exit status {out.returncode}"
            os.replace(partial, library)
        finally:
            if os.path.exists(partial):
                os.unlink(partial)
    return ""
