"""Sparse assembly and C code generation for :mod:`boresight.planning.mpc`.

``scatter`` sums per-node derivative blocks (the output of a mapped node function) into one
sparse NLP matrix; ``compile_functions`` turns CasADi functions into gcc-compiled shared
libraries in a content-addressed, per-machine cache (:mod:`boresight._native`);
``built_once`` keeps what was built in this process, so the next planner of the same shape
(the next case of a sweep, the next run of a benchmark) skips building and hashing it; and
``compile_cached`` keeps, on disk, which libraries a shape was compiled into, so the next
process loads them without building the symbolic functions at all (a manifest keyed by the
shape, a hash of the package's own source, CasADi's version, the flags and the compiler).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections import OrderedDict
from collections.abc import Callable, Hashable
from pathlib import Path
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from boresight._native import NativeFunction, cache_dir, compile_library, compiler, isa_flags

__all__ = ["scatter", "cache_dir", "compile_functions", "compile_cached", "built_once",
           "compiler_key", "source_key"]

T = TypeVar("T")
_BUILT: OrderedDict[Hashable, Any] = OrderedDict()
_BUILT_SIZE = 4   # NLP shapes kept per process (each holds its compiled functions)
_SOURCE_KEY: str | None = None


def built_once(key: Hashable, make: Callable[[], T]) -> tuple[T, bool]:
    """``make()`` the first time ``key`` is seen in this process, the same object after
    (the least recently used of more than a few shapes is dropped). Returns ``(value,
    made_now)``. The value is shared: it must not hold per-planner state."""
    if key in _BUILT:
        _BUILT.move_to_end(key)
        return _BUILT[key], False
    value = make()
    _BUILT[key] = value
    while len(_BUILT) > _BUILT_SIZE:
        _BUILT.popitem(last=False)
    return value, True


def scatter(blocks: Any, gidx: np.ndarray, row_block: int | None, nrow: int, ncol: int,
             sym: bool) -> Any:
    """Sum per-node sparse blocks (a map output, horizontally stacked) into one sparse matrix.

    ``gidx[k, i]`` is the global variable index of node ``k``'s local variable ``i`` (-1 drops
    it). Blocks are node Jacobians (rows offset by ``k * row_block``), gradients (one column,
    ``row_block=None``, ``ncol=1``) or lower-triangular Hessians (``sym=True``: stored upper).
    """
    N = gidx.shape[0]
    sp = blocks.sparsity()
    nb = sp.nnz() // N
    r_all, c_all = np.array(sp.get_triplet())
    r_loc, c_loc = r_all[:nb], c_all[:nb]
    rows, cols, src = [], [], []
    for k in range(N):
        if sym:                         # Hessian: both local indices are variables
            a, b = gidx[k, r_loc], gidx[k, c_loc]
            keep = (a >= 0) & (b >= 0)
            rr, cc = np.minimum(a, b)[keep], np.maximum(a, b)[keep]
        elif ncol == 1:                 # gradient: rows are variables
            a = gidx[k, r_loc]
            keep = a >= 0
            rr, cc = a[keep], np.zeros(int(keep.sum()), dtype=int)
        else:                           # Jacobian: rows are constraints, columns variables
            b = gidx[k, c_loc]
            keep = b >= 0
            rr, cc = (k * row_block + r_loc)[keep], b[keep]
        rows.append(rr)
        cols.append(cc)
        src.append(k * nb + np.nonzero(keep)[0])
    rows, cols, src = np.concatenate(rows), np.concatenate(cols), np.concatenate(src)
    keys = cols.astype(np.int64) * nrow + rows
    uniq, dest = np.unique(keys, return_inverse=True)
    sp_out = ca.Sparsity.triplet(nrow, ncol, (uniq % nrow).tolist(), (uniq // nrow).tolist())
    A = ca.DM(ca.Sparsity.triplet(len(uniq), sp.nnz(), dest.tolist(), src.tolist()), 1.0)
    nz = ca.sparsity_cast(blocks, ca.Sparsity.dense(sp.nnz(), 1))
    return ca.sparsity_cast(ca.mtimes(A, nz), sp_out)


def compiler_key() -> tuple[str, str]:
    """The compiler and library cache in force (part of a :func:`built_once` key: a build
    without a compiler is not reused once one is given)."""
    return compiler(), str(cache_dir())


def source_key() -> str:
    """A hash of every Python file of the installed ``boresight`` package (computed once per
    process): what decides the functions a compiled library holds, beside the shape."""
    global _SOURCE_KEY
    if _SOURCE_KEY is None:
        root = Path(__file__).resolve().parents[2]
        h = hashlib.sha1()
        for path in sorted(root.rglob("*.py")):
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
        _SOURCE_KEY = h.hexdigest()
    return _SOURCE_KEY


def compile_cached(shape: Hashable, make: Callable[[], list[ca.Function]], flags: str,
                   on_build: Callable[[str], None] | None = None,
                   native_calls: int = 0) -> tuple[list[Any], bool, str | None]:
    """:func:`compile_functions` of ``make()``, unless a manifest of this ``shape`` (with
    :func:`source_key`, CasADi's version, ``flags``, :func:`~boresight._native.isa_flags` and
    the compiler) lists libraries that are
    all in the cache: then they are loaded as they are, and ``make`` is not called. A build
    that compiled writes the manifest (atomically); one that fell back to the virtual machine
    does not."""
    key = hashlib.sha1(repr((shape, source_key(), ca.__version__, flags, isa_flags(),
                             compiler())).encode()).hexdigest()[:16]
    manifest = cache_dir() / f"manifest_{key}.json"
    try:
        entries = [(str(n), Path(so)) for n, so in json.loads(manifest.read_text())]
        if all(so.exists() for _, so in entries):
            return _load(entries, native_calls), False, None
    except Exception:  # noqa: BLE001 - no manifest, or a broken one or library: build again
        pass
    funcs = make()
    return compile_functions(funcs, flags, on_build, native_calls, manifest)


def _write_manifest(path: Path, entries: list[tuple[str, Path]]) -> None:
    """Atomically; a cache that takes no new file only costs the next process a build."""
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps([[n, str(so)] for n, so in entries]))
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)


def _load(entries: list[tuple[str, Path]], native_calls: int) -> list[Any]:
    first = len(entries) - native_calls
    return [ca.external(name, str(so)) if i < first else NativeFunction(name, so)
            for i, (name, so) in enumerate(entries)]


def compile_functions(funcs: list[ca.Function], flags: str,
                      on_build: Callable[[str], None] | None = None,
                      native_calls: int = 0,
                      manifest: Path | None = None) -> tuple[list[Any], bool, str | None]:
    """C code of each function compiled with gcc (:func:`boresight._native.compile_library`);
    ``on_build(message)`` is called before gcc starts. The last ``native_calls`` functions
    come back as :class:`~boresight._native.NativeFunction` (for numeric calls from Python),
    the others as CasADi ``external`` functions (for the solver).

    Returns ``(functions, compiled_now, error)``; with ``manifest``, the names and libraries
    are written there once compiled (:func:`compile_cached`). If code generation or the
    compiler fails (gcc missing, a compile error, an unwritable cache), the CasADi
    virtual-machine functions are returned with ``error`` saying why -- slower solves, the
    same results -- the failure is reported through ``on_build``, and no partial file is left
    in the cache.
    """
    try:
        libs, now = compile_library(
            funcs, flags, on_build,
            f"compiling the MPC solver once for this machine (~60 s; cached in {cache_dir()})")
        if now and on_build is not None:
            on_build("MPC solver compiled")
        entries = [(f.name(), so) for f, so in zip(funcs, libs, strict=True)]
        if manifest is not None:
            _write_manifest(manifest, entries)
        return _load(entries, native_calls), now, None
    except Exception as exc:  # noqa: BLE001 - fall back to the CasADi virtual machine
        msg = " ".join(str(exc).split()) or type(exc).__name__
        if isinstance(exc, FileNotFoundError):
            msg = f"no C compiler found ({exc.filename or 'gcc'})"
        if on_build is not None:
            on_build(f"warning: the MPC solver could not be compiled ({msg}); solving with "
                     "CasADi's virtual machine instead (same plans, several times slower)")
        return funcs, False, msg
