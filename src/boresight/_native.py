"""CasADi functions compiled to C and called without CasADi's Python layer.

``compile_library`` generates the C code of CasADi functions and compiles it with gcc into a
content-addressed, per-machine cache (``cache_dir``). ``NativeFunction`` calls one compiled
function through ``ctypes`` on numpy buffers: the same floating-point operations as CasADi's
virtual machine (bit for bit: no fast-math, no contraction into fused multiply-adds), ~2 µs a
call instead of the ~50 µs CasADi's Python wrapper spends converting arguments. ``native``
does both and falls back to the CasADi function itself when no compiler is available.

Every compile adds :func:`isa_flags`: on an x86-64 processor with AVX2 (or AVX) the same scalar
double-precision operations in their VEX encoding. No fused multiply-add is allowed (that needs
``-mfma``), so the numbers are the same to the bit. Timed alone the code is hardly faster; in a
run, beside the AVX code of the BLAS and the solver, the MPC's function evaluations take 1.3-1.6
times less time (consistent with legacy SSE instructions paying for the vector registers' upper
halves that code leaves set).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import subprocess
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["cache_dir", "compiler", "compile_library", "NativeFunction", "native", "EXACT_FLAGS",
           "isa_flags", "machine_info", "software_versions"]

#: compiler flags that keep the virtual machine's arithmetic exactly
EXACT_FLAGS = "-O2 -ffp-contract=off"

_ISA: str | None = None


def isa_flags() -> str:
    """The instruction-set flags added to every compile (``BORESIGHT_ISA_FLAGS`` overrides;
    empty: none): ``-mavx2`` on an x86-64 processor that has AVX2, ``-mavx`` on one that has
    AVX only, else none. Only encodings of the same operations -- never ``-mfma`` or
    ``-march=native``, which let the compiler fuse a multiply and an add into one rounding."""
    global _ISA
    if "BORESIGHT_ISA_FLAGS" in os.environ:
        return os.environ["BORESIGHT_ISA_FLAGS"].strip()
    if _ISA is None:
        _ISA = ""
        if platform.machine().lower() in ("x86_64", "amd64"):
            try:
                with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
                    cpu = next((line.split(":", 1)[1].split() for line in fh
                                if line.startswith("flags")), [])
            except OSError:
                cpu = []
            _ISA = "-mavx2" if "avx2" in cpu else "-mavx" if "avx" in cpu else ""
    return _ISA


def software_versions() -> dict[str, str]:
    """What a run's numbers depend on besides boresight's own version: Python, numpy, SciPy,
    CasADi and the instruction-set flags of the compiled code. A new numpy or SciPy may move a
    chaotic flight in its last bits, so a figure is reproduced to the bit only with these."""
    import scipy
    return {"python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": ca.__version__, "isa_flags": isa_flags()}


def machine_info() -> dict[str, Any]:
    """What a benchmark's figures depend on besides the code: cores, platform, processor, the
    compiler and :func:`software_versions`."""
    return {"cpu_count": os.cpu_count(), "platform": platform.platform(),
            "processor": platform.processor(), "compiler": compiler(), **software_versions()}


def compiler() -> str:
    """The C compiler (``BORESIGHT_CC``, default gcc)."""
    return os.environ.get("BORESIGHT_CC", "gcc")


def cache_dir() -> Path:
    d = Path(os.environ.get("BORESIGHT_CACHE_DIR",
                            Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
                            / "boresight" / "casadi"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def compile_library(funcs: list[ca.Function], flags: str,
                    on_build: Callable[[str], None] | None = None,
                    message: str = "") -> tuple[list[Path], bool]:
    """The shared library of each function, compiled with gcc (in parallel, silently) into the
    cache unless it is there; ``on_build(message)`` is called before gcc starts.

    Returns ``(libraries, compiled_now)``. Raises ``RuntimeError`` / ``OSError`` when code
    generation or the compiler fails; no partial file is left in the cache.
    """
    flags = f"{flags} {isa_flags()}".strip()
    jobs: list[tuple[subprocess.Popen, Path, Path]] = []
    written: list[Path] = []
    try:
        out = []
        for f in funcs:
            # the cache key is the function itself (its serialized expression graph: the same
            # for the same maths, and cheaper to make than the C code, which only a miss needs)
            key = hashlib.sha1((f.serialize() + flags + ca.__version__).encode()
                               ).hexdigest()[:16]
            so = cache_dir() / f"{f.name()}_{key}.so"
            if not so.exists():
                cg = ca.CodeGenerator(f.name() + ".c", {"with_header": False})
                cg.add(f)
                code = cg.dump()
                if not jobs and on_build is not None and message:
                    on_build(message)
                c_path = so.with_suffix(f".{os.getpid()}.c")
                tmp = so.with_suffix(f".{os.getpid()}.tmp")
                written += [c_path, tmp]
                c_path.write_text(code)
                jobs.append((subprocess.Popen([compiler(),
                                               *flags.split(), "-fPIC", "-shared", str(c_path),
                                               "-o", str(tmp), "-lm"],
                                              stdout=subprocess.DEVNULL,
                                              stderr=subprocess.PIPE), tmp, so))
            out.append(so)
        failed = None
        for proc, tmp, so in jobs:
            _, err = proc.communicate()
            if proc.returncode != 0 and failed is None:
                text = " ".join(err.decode(errors="replace").split())
                failed = f"the C compiler failed: {text[-300:]}"
            elif proc.returncode == 0 and failed is None:
                os.replace(tmp, so)
        if failed is not None:
            raise RuntimeError(failed)
        return out, bool(jobs)
    except BaseException:
        for proc, *_ in jobs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        raise
    finally:
        for p in written:
            p.unlink(missing_ok=True)


class NativeFunction:
    """The function ``name`` of a compiled ``library`` (dense inputs and outputs) called
    through ``ctypes``.

    Calling it with array-likes returns numpy arrays of the outputs' shapes (one output: the
    array, several: a tuple). Everything else (``map``, ``name``, symbolic calls) is that of
    ``.function``, the library loaded as a CasADi ``external``. Buffers are per thread.
    """

    def __init__(self, name: str, library: Path) -> None:
        self.library = Path(library)
        self.function = f = ca.external(name, str(self.library))
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise ValueError(f"{f.name()}: input {i} is not dense")
        for i in range(f.n_out()):
            if not f.sparsity_out(i).is_dense():
                raise ValueError(f"{f.name()}: output {i} is not dense")
        self._in = [f.size_in(i) for i in range(f.n_in())]
        self._out = [f.size_out(i) for i in range(f.n_out())]
        self._sizes = (max(f.sz_arg(), 1), max(f.sz_res(), 1), max(f.sz_iw(), 1),
                       max(f.sz_w(), 1))
        fn = getattr(ctypes.CDLL(str(self.library)), f.name())
        fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        fn.restype = ctypes.c_int
        self._fn = fn
        self._local = threading.local()

    def __reduce__(self) -> tuple[Any, ...]:
        return NativeFunction, (self.function.name(), self.library)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.function, name)

    def _buffers(self) -> tuple[list[np.ndarray], list[np.ndarray], tuple[int, ...]]:
        b = getattr(self._local, "b", None)
        if b is None:
            n_arg, n_res, n_iw, n_w = self._sizes
            ins = [np.zeros(r * c) for r, c in self._in]
            outs = [np.zeros(r * c) for r, c in self._out]
            iw, w = np.zeros(n_iw, dtype=np.int64), np.zeros(n_w)
            arg = (ctypes.c_void_p * n_arg)(*[a.ctypes.data for a in ins])
            res = (ctypes.c_void_p * n_res)(*[a.ctypes.data for a in outs])
            keep = (arg, res, iw, w)
            # views of the input buffers in the shape a caller passes (a vector for a column,
            # the matrix in column-major order otherwise): filled without a copy per call
            views = [a if c == 1 else a.reshape((r, c), order="F")
                     for a, (r, c) in zip(ins, self._in, strict=True)]
            b = self._local.b = (ins, outs, (ctypes.addressof(arg), ctypes.addressof(res),
                                             iw.ctypes.data, w.ctypes.data), keep, views)
        return b[0], b[1], b[2], b[4]

    def __call__(self, *args: Any) -> Any:
        if len(args) != len(self._in):
            raise TypeError(f"{self.function.name()} takes {len(self._in)} arguments, "
                            f"got {len(args)}")
        ins, outs, ptrs, views = self._buffers()
        for buf, view, a in zip(ins, views, args, strict=True):
            try:
                view[...] = a
            except ValueError:      # another layout of the same numbers (a flat matrix, ...)
                buf[:] = np.ravel(np.asarray(a, dtype=float), order="F")
        if self._fn(*ptrs, 0) != 0:
            raise RuntimeError(f"{self.function.name()} failed")
        res = [o.reshape(shape, order="F").copy() for o, shape in zip(outs, self._out, strict=True)]
        return res[0] if len(res) == 1 else tuple(res)


def native(f: ca.Function) -> Callable[..., Any]:
    """``f`` compiled (:data:`EXACT_FLAGS`) and called natively, or ``f`` itself when it
    cannot be compiled (no compiler, an unwritable cache): the same numbers either way."""
    try:
        (so,), _ = compile_library([f], EXACT_FLAGS)
        return NativeFunction(f.name(), so)
    except Exception:  # noqa: BLE001 - the virtual machine computes the same
        return f

