"""Compiled model functions called natively compute exactly what CasADi's virtual machine does."""

from __future__ import annotations

import dataclasses
import pickle
import threading

import casadi as ca
import numpy as np
import pytest

from boresight._native import NativeFunction, compile_library, isa_flags, native
from boresight.aircraft import AircraftParams, rk4_step
from boresight.plant.rigid_body import RigidBodyPlant


def _step(params: AircraftParams, dt: float) -> ca.Function:
    x, u = ca.SX.sym("x", 12), ca.SX.sym("u", 6)
    return ca.Function("test_rk4_step", [x, u], [rk4_step(x, u, params, dt)])


def _random_states(rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for _ in range(n):
        x = np.r_[rng.normal(size=3) * 100.0, 22.0 + rng.normal(size=3),
                  rng.normal(size=6) * 0.3]
        u = rng.normal(size=6) * [5.0, 1.0, 100.0, 1.0, 1.0, 1.0]
        out.append((x, u))
    return out


def test_native_step_is_bit_identical_to_the_virtual_machine():
    f = _step(AircraftParams.aerosonde(), 0.02)
    nf = native(f)
    assert isinstance(nf, NativeFunction), "gcc is on every supported machine"
    for x, u in _random_states(np.random.default_rng(0), 500):
        want = np.asarray(f(x, u)).reshape(12)
        got = nf(x, u)
        assert got.shape == (12, 1)
        assert np.array_equal(got.reshape(12), want)


def test_the_instruction_set_flags_only_re_encode_the_same_arithmetic(monkeypatch, tmp_path):
    """What every compile adds on this machine (AVX2 / AVX encodings) computes the virtual
    machine's numbers to the bit, as the plain x86-64 code does: checked on the Hessian of the
    RK4 step's Lagrangian (the kind of function the MPC's solver spends its time in), compiled
    at ``-O2`` without ``-ffp-contract=off`` -- where ``-mfma`` would fuse (and this fail)."""
    monkeypatch.delenv("BORESIGHT_ISA_FLAGS", raising=False)
    machine = isa_flags()
    assert "fma" not in machine and "native" not in machine and "fast" not in machine
    params = AircraftParams.aerosonde()
    x, u, lam = ca.SX.sym("x", 12), ca.SX.sym("u", 6), ca.SX.sym("lam", 12)
    hess = ca.hessian(ca.dot(lam, rk4_step(x, u, params, 0.3)), ca.vertcat(x, u))[0]
    f = ca.Function("test_step_hess", [x, u, lam], [ca.densify(hess)])
    cases = _random_states(np.random.default_rng(2), 100)
    lams = np.random.default_rng(3).normal(size=(len(cases), 12))
    want = [np.asarray(f(x0, u0, lm)) for (x0, u0), lm in zip(cases, lams, strict=True)]
    monkeypatch.setenv("BORESIGHT_CACHE_DIR", str(tmp_path))
    for flags in dict.fromkeys(("", machine)):
        monkeypatch.setenv("BORESIGHT_ISA_FLAGS", flags)
        (so,), _ = compile_library([f], "-O2")
        nf = NativeFunction(f.name(), so)
        for (x0, u0), lm, w in zip(cases, lams, want, strict=True):
            assert np.array_equal(nf(x0, u0, lm), w), flags
    assert len(list(tmp_path.glob("test_step_hess_*.so"))) == len(dict.fromkeys(("", machine)))


def test_matrix_outputs_keep_their_shape_and_column_order():
    x, h = ca.SX.sym("x", 3), ca.SX.sym("h")
    f = ca.Function("test_cols", [x, h], [ca.horzcat(x, 2 * x * h, x ** 2), ca.sum1(x) * h])
    nf = native(f)
    a, b = nf([1.0, 2.0, 3.0], 0.5)
    wa, wb = f([1.0, 2.0, 3.0], 0.5)
    assert a.shape == (3, 3) and np.array_equal(a, np.asarray(wa))
    assert b.shape == (1, 1) and b[0, 0] == float(wb) == 3.0


def test_a_wrong_argument_count_or_size_is_an_error():
    nf = native(_step(AircraftParams.aerosonde(), 0.02))
    with pytest.raises(TypeError, match="takes 2 arguments"):
        nf(np.zeros(12))
    with pytest.raises(ValueError):
        nf(np.zeros(11), np.zeros(6))


def test_threads_get_their_own_buffers_and_pickling_reloads_the_library():
    f = _step(AircraftParams.aerosonde(), 0.02)
    nf = native(f)
    cases = _random_states(np.random.default_rng(1), 200)
    want = [np.asarray(f(x, u)).reshape(12) for x, u in cases]
    bad: list[int] = []

    def work(offset: int) -> None:
        for i in range(len(cases)):
            j = (i + offset) % len(cases)
            if not np.array_equal(nf(*cases[j]).reshape(12), want[j]):
                bad.append(j)

    threads = [threading.Thread(target=work, args=(k * 37,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not bad
    again = pickle.loads(pickle.dumps(nf))
    assert np.array_equal(again(*cases[0]).reshape(12), want[0])
    assert again.name() == "test_rk4_step"


def test_without_a_compiler_the_virtual_machine_is_used(monkeypatch, tmp_path):
    monkeypatch.setenv("BORESIGHT_CC", "no-such-compiler")
    monkeypatch.setenv("BORESIGHT_CACHE_DIR", str(tmp_path))
    f = _step(dataclasses.replace(AircraftParams.aerosonde(), mass=12.5), 0.01)
    assert native(f) is f
    assert not list(tmp_path.iterdir())          # nothing half-written in the cache


def test_the_plant_flies_the_same_states_as_the_model_integrated_by_hand():
    params = AircraftParams.aerosonde()
    plant = RigidBodyPlant(params)
    plant.reset()
    x = np.r_[0.0, 0.0, -100.0, 22.0, 0.0, 0.5, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0]
    f = _step(params, 0.02)
    xv = x.copy()
    for k in range(200):
        u = np.array([2.0, 0.0, -params.mass * 9.81, 0.1 * np.sin(k / 20), 0.05, 0.0])
        x = plant.step(x, u, np.zeros(3), 0.02)
        xv = np.asarray(f(xv, u)).reshape(12)
    assert x.shape == (12,)
    assert np.array_equal(x, xv)


def test_inputs_in_any_layout_of_the_same_numbers_are_taken_column_major():
    """A matrix input is filled in the caller's shape (column-major, as CasADi stores it) or
    from the flat column-major numbers; a column from a vector, a list or an (r, 1) array."""
    m, v = ca.SX.sym("m", 2, 3), ca.SX.sym("v", 3)
    f = ca.Function("test_layout", [m, v], [ca.mtimes(m, v)])
    nf = native(f)
    M, x = np.arange(6.0).reshape(2, 3), np.array([1.0, -2.0, 0.5])
    want = M @ x
    for a, b in [(M, x), (M.ravel(order="F"), x), (M, list(x)), (M, x[:, None])]:
        assert np.array_equal(nf(a, b).ravel(), want)
    with pytest.raises(ValueError):
        nf(np.zeros((3, 3)), x)


# --- a shape compiled before is loaded, not built (codegen.compile_cached) -------------------
def _small_functions(calls: list[int]) -> list[ca.Function]:
    calls.append(1)
    x = ca.SX.sym("x", 3)
    return [ca.Function("cached_f", [x], [ca.sin(x) * x[0]]),
            ca.Function("cached_g", [x], [ca.sumsqr(x)])]


def test_a_compiled_shape_is_loaded_from_its_manifest_without_building(monkeypatch, tmp_path):
    from boresight.planning.mpc import codegen

    monkeypatch.setenv("BORESIGHT_CACHE_DIR", str(tmp_path))
    calls: list[int] = []
    built, now, err = codegen.compile_cached(("shape", 1), lambda: _small_functions(calls),
                                             "-O1", native_calls=1)
    assert err is None and now and len(calls) == 1
    assert len(list(tmp_path.glob("manifest_*.json"))) == 1
    loaded, now2, err2 = codegen.compile_cached(("shape", 1), lambda: _small_functions(calls),
                                                "-O1", native_calls=1)
    assert err2 is None and not now2 and len(calls) == 1       # nothing built the second time
    x = np.array([0.3, -1.2, 2.5])
    np.testing.assert_array_equal(np.asarray(loaded[0](x)), np.asarray(built[0](x)))
    assert isinstance(loaded[1], NativeFunction) and loaded[1](x) == built[1](x)
    # another shape, other flags: built; a manifest naming a missing library: built again
    codegen.compile_cached(("shape", 2), lambda: _small_functions(calls), "-O1", native_calls=1)
    assert len(calls) == 2
    for m in tmp_path.glob("manifest_*.json"):
        m.write_text('[["cached_f", "%s"]]' % (tmp_path / "gone.so"))
    again, _, err3 = codegen.compile_cached(("shape", 1), lambda: _small_functions(calls),
                                            "-O1", native_calls=1)
    assert err3 is None and len(calls) == 3
    np.testing.assert_array_equal(np.asarray(again[0](x)), np.asarray(built[0](x)))
    # a changed package source is another key
    monkeypatch.setattr(codegen, "_SOURCE_KEY", "edited")
    codegen.compile_cached(("shape", 1), lambda: _small_functions(calls), "-O1", native_calls=1)
    assert len(calls) == 4


def test_a_planner_of_a_shape_compiled_before_builds_no_symbolic_functions(monkeypatch):
    """A new process (here: the process's own store of built shapes emptied) loads the MPC's
    compiled libraries from the manifest: the symbolic node functions are never made, and the
    NLP it assembles computes the same numbers."""
    from boresight.aircraft import Envelope
    from boresight.planning.mpc import codegen
    from boresight.planning.mpc.settings import MPCSettings
    from boresight.planning.mpc.transcription import Transcription

    params, env, s = AircraftParams.aerosonde(), Envelope(), MPCSettings()
    monkeypatch.setattr(codegen, "_BUILT", codegen.OrderedDict())
    first = Transcription(params, env, s)
    if first.codegen_error is not None:
        pytest.skip(f"no compiled solver here: {first.codegen_error}")
    monkeypatch.setattr(codegen, "_BUILT", codegen.OrderedDict())

    def no_build(self, recap):
        raise AssertionError("built the symbolic functions again")

    monkeypatch.setattr(Transcription, "_node_derivatives", no_build)
    second = Transcription(params, env, s)
    rng = np.random.default_rng(3)
    w, p = rng.standard_normal(first.nw), rng.standard_normal(first.np)
    for a, b in zip(first.variants[0]["fg"](w, p), second.variants[0]["fg"](w, p), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
