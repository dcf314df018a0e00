"""The native-kernel machinery: build once per source, reproducibly, and fail with a named error."""
import numpy as np
import pytest

from components import native
from components.errors import ParameterError

SRC = "int axpy(const double *a, const double *x, double *y) { y[0] += a[0] * x[0]; return 0; }\n"


def write(tmp_path, text=SRC, name="k"):
    (tmp_path / f"{name}.c").write_text(text)
    return tmp_path


def test_build_is_reproducible_and_callable(tmp_path):
    (tmp_path / "src").mkdir()
    src = write(tmp_path / "src")
    a = native.build("k", tmp_path / "a", src).read_bytes()
    b = native.build("k", tmp_path / "b", src).read_bytes()
    assert a == b
    import ctypes
    f = ctypes.CDLL(str(tmp_path / "a" / native.library_file("k", src))).axpy
    f.argtypes, f.restype = [ctypes.c_void_p] * 3, ctypes.c_int
    x, y, s = (np.array([v]) for v in (3.0, 1.0, 2.0))
    assert f(native.pointer(s), native.pointer(x), native.pointer(y)) == 0 and y[0] == 7.0


def test_tag_follows_the_source(tmp_path):
    src = write(tmp_path)
    before = native.library_file("k", src)
    write(tmp_path, SRC.replace("+=", "-="))
    assert native.library_file("k", src) != before


def test_compile_error_names_the_file(tmp_path):
    src = write(tmp_path, "int broken( {\n")
    with pytest.raises(native.NativeUnavailable, match="components/native/k.c"):
        native.build("k", tmp_path / "out", src)
    assert list((tmp_path / "out").iterdir()) == []   # no partial library left behind


def test_missing_compiler_is_a_named_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(native.NativeUnavailable, match="CC"):
        native.build("k", tmp_path / "out", write(tmp_path))


def test_kernel_parameter_is_checked():
    assert native.check_kernel("numpy") == "numpy"
    with pytest.raises(ParameterError, match="kernel.*native, numpy"):
        native.check_kernel("fortran")


def test_pointer_refuses_what_c_would_misread():
    with pytest.raises(TypeError):
        native.pointer(np.zeros(3, dtype=np.float32))
    with pytest.raises(TypeError):
        native.pointer(np.zeros((3, 3))[:, 0])


def test_tag_follows_the_headers(tmp_path):
    src = write(tmp_path)
    before = native.library_file("k", src)
    (tmp_path / "v.h").write_text("/* a helper */\n")
    assert native.library_file("k", src) != before


def test_vec3_helpers_match_manifold(tmp_path):
    """vec3.h against components/manifold.py: cross, hat, vee of a non-skew matrix, matrix products."""
    import ctypes
    from components.manifold import cross, hat, vee
    src = tmp_path / "src"
    src.mkdir()
    (src / "vec3.h").write_text((native.HERE / "vec3.h").read_text())
    write(src, '#include "vec3.h"\n'
          "int probe(const double *a, const double *b, const double *M, double *out) {\n"
          "  double H[9], P[9], Q[9];\n"
          "  v3_cross(a, b, out); m3_vee(M, out + 3); m3_hat(a, H); m3_mul(H, M, P); m3t_mul(M, H, Q);\n"
          "  for (int i = 0; i < 9; i++) { out[6 + i] = P[i]; out[15 + i] = Q[i]; }\n"
          "  m3_vec(M, a, out + 24); m3t_vec(M, a, out + 27); out[30] = v3_dot(a, b); out[31] = v3_norm(a);\n"
          "  return 0; }\n")
    lib = ctypes.CDLL(str(native.build("k", tmp_path / "out", src)))
    lib.probe.argtypes, lib.probe.restype = [ctypes.c_void_p] * 4, ctypes.c_int
    rng = np.random.default_rng(7)
    for _ in range(20):
        a, b, M = rng.normal(size=3), rng.normal(size=3), rng.normal(size=(3, 3))
        out = np.zeros(32)
        lib.probe(*(native.pointer(x) for x in (a, b, np.ascontiguousarray(M), out)))
        want = np.concatenate([cross(a, b), vee(M), (hat(a) @ M).ravel(), (M.T @ hat(a)).ravel(),
                               M @ a, M.T @ a, [a @ b, np.linalg.norm(a)]])
        # same operations up to summation order: a few units of the last place of the largest term
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-14 * max(1.0, np.abs(want).max()))
