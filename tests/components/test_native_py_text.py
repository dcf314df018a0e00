"""components/native/models/py_text.c against Python itself: repr() of a str, str.isspace() and
strip(), float() of a str, the UTF-8 decoder's verdicts, and the kernel parameter's messages. The
C models word their messages and read their table files with these, so every case here is an
equal string or an equal float, never a tolerance."""
from __future__ import annotations

import ctypes
import subprocess
import sys
import unicodedata

import numpy as np
import pytest

from components.errors import ParameterError
from components.kernel import check_kernel
from fmus.layout import header, layout
from fmus.native_build import CFLAGS, ROOT
from fmus.registry import make_block
from fmus.toolchain import compiler

MODELS = ROOT / "components" / "native" / "models"
PROBLEM = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    """py_text.c alone as a shared library (any model's layout header will do: it uses none of it)."""
    tmp = tmp_path_factory.mktemp("py_text")
    (tmp / "model_layout.h").write_text(header(layout(make_block("Disturbance").interface), "disturbance.h"))
    out = tmp / "py_text.so"
    subprocess.run([compiler(), *(f for f in CFLAGS if f != "-fvisibility=hidden"), f"-I{tmp}", f"-I{MODELS}",
                    f"-I{MODELS.parent}", "-o", str(out), str(MODELS / "py_text.c"), "-lm"], check=True)
    c = ctypes.CDLL(str(out))
    c.ql_repr_str.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
    c.ql_repr_str.restype = ctypes.c_char_p
    c.ql_is_space.argtypes = [ctypes.c_uint]
    c.ql_strip.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_size_t), ctypes.POINTER(ctypes.c_size_t)]
    c.ql_parse_float.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_double)]
    c.ql_utf8_decode.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_uint)]
    c.ql_check_kernel.argtypes = [PROBLEM, ctypes.c_void_p, ctypes.c_char_p]
    return c


def c_repr(lib, s: str, size: int = 1 << 16) -> str:
    b = s.encode("utf-8", "surrogatepass")
    buf = ctypes.create_string_buffer(size)
    return lib.ql_repr_str(b, len(b), buf, size).decode("utf-8", "surrogatepass")


def c_float(lib, s: str):
    b = s.encode()
    x = ctypes.c_double()
    return x.value if lib.ql_parse_float(b, len(b), ctypes.byref(x)) else None


def py_float(s: str):
    try:
        return float(s)
    except ValueError:
        return None


def assigned(c: int) -> bool:
    return unicodedata.category(chr(c)) not in ("Cn", "Cs")


def test_isspace_is_pythons_for_every_code_point(lib):
    assert [c for c in range(sys.maxunicode + 1) if lib.ql_is_space(c)] == \
        [c for c in range(sys.maxunicode + 1) if chr(c).isspace()]


def test_repr_is_pythons_for_every_assigned_code_point(lib):
    """In runs of 2000 characters (the repr of a run is its characters' escapes, between quotes);
    unassigned code points are left out: Python escapes them, py_text.c (no table of them) does not."""
    chars = [chr(c) for c in range(sys.maxunicode + 1) if assigned(c) and chr(c) not in "'\""]
    for k in range(0, len(chars), 2000):
        s = "".join(chars[k:k + 2000])
        assert c_repr(lib, s) == repr(s), k


@pytest.mark.parametrize("s", ["", "native", "it's", 'say "x"', "it's \"both\"", "a\\b", "\ufefftime", "tab\there",
                               "\x00\x7f\x9f", "é😀\U000e0001"])
def test_repr_quotes_and_escapes(lib, s):
    assert c_repr(lib, s) == repr(s)


def test_repr_is_cut_with_dots_when_the_buffer_is_short(lib):
    got = c_repr(lib, "x" * 100, size=20)
    assert got == "'" + "x" * 15 + "..." and len(got.encode()) == 19


@pytest.mark.parametrize("s", [" \t x y \x1c\u3000", "\u00a0", "", "x", "\x85x\u2028", " é "])
def test_strip_is_pythons(lib, s):
    b = s.encode()
    at, n = ctypes.c_size_t(0), ctypes.c_size_t(len(b))
    lib.ql_strip(b, ctypes.byref(at), ctypes.byref(n))
    assert b[at.value:at.value + n.value].decode() == s.strip()


FLOATS = ["1", "-1.5", "+.5", "5.", ".", "1e5", "1E-5", "1e", "1e+", "e5", "1_000.000_1", "1__0", "_1", "1_", "1_.5",
          "1._5", "1e1_0", "1e_1", "inf", "-Infinity", "nAn", "+nan", "in", "infinit", "nan_", "0x10", "1\x1c", "\x0b1\x0c",
          "1\xa0", "\u20001\u3000", "\uff11\uff12", "\u0661.\u0662", "1 2", "1\x00", "", "  ", "1e400", "-1e-400",
          "4.9e-324", "2.2250738585072011e-308", "0.1", "9007199254740993", "1" * 400, "1\u00b2", "\u2460",
          "\U0001d7ce", "\x7f"]


@pytest.mark.parametrize("s", FLOATS)
def test_float_is_pythons(lib, s):
    got, want = c_float(lib, s), py_float(s)
    assert (got is None) == (want is None)
    if want is not None:
        assert np.float64(got).tobytes() == np.float64(want).tobytes() or (np.isnan(got) and np.isnan(want))


def test_float_on_random_texts_is_pythons(lib):
    """Random texts from float()'s alphabet and its neighbours: the same verdict and the same value."""
    rng = np.random.default_rng(0)
    alphabet = list("0123456789012345678.eE+-_ infatyINFx\t") + ["\xa0", "\u0661", "\uff15"]
    for _ in range(5000):
        s = "".join(rng.choice(alphabet, size=rng.integers(0, 9)))
        got, want = c_float(lib, s), py_float(s)
        assert (got is None) == (want is None), repr(s)
        if want is not None and not np.isnan(want):
            assert got == want, repr(s)


def test_every_digit_and_number_character_as_python_reads_it(lib):
    """Unicode decimal digits read as their digit; other number characters (superscripts, circled,
    fractions) are no digits."""
    numbers = [c for c in range(0x80, sys.maxunicode + 1) if unicodedata.category(chr(c))[0] == "N"]
    for c in numbers:
        s = "1" + chr(c)
        assert c_float(lib, s) == py_float(s), hex(c)


def python_verdict(b: bytes):
    """What Python's UTF-8 decoder says of the sequence at the start of b: ("ok", its character), or
    (reason, how many bytes the error names)."""
    try:
        return "ok", b.decode("utf-8")[0]
    except UnicodeDecodeError as e:
        if e.start > 0:
            return "ok", b[:e.start].decode("utf-8")[0]
        return e.reason, e.end - e.start


def utf8_cases():
    """Every start byte; after a start that can begin a sequence every second byte, and the second
    bytes at the decoder's range boundaries with third and fourth bytes at those boundaries."""
    bounds = [0x00, 0x41, 0x7f, 0x80, 0x8f, 0x90, 0x9f, 0xa0, 0xbf, 0xc0, 0xff]
    for first in range(256):
        starts = 0xc2 <= first <= 0xf4
        for second in range(256) if starts else [0x41, 0x80]:
            yield bytes([first, second, 0x80, 0x80])
        for second, third, fourth in ((a, b, c) for a in bounds for b in bounds for c in (0x41, 0x80)) if starts else ():
            yield bytes([first, second, third, fourth])


def test_utf8_verdicts_are_pythons(lib):
    """Each case cut after each byte: a valid sequence's length and code point, or the error Python's
    decoder gives (ql_utf8_decode: 0 invalid start byte, -k an invalid continuation naming k bytes,
    -4 a sequence cut by the end)."""
    cp = ctypes.c_uint()
    for b in utf8_cases():
        for n in range(1, len(b) + 1):
            got = lib.ql_utf8_decode(b, n, ctypes.byref(cp))
            reason, what = python_verdict(b[:n])
            if reason == "ok":
                assert (got, chr(cp.value)) == (len(what.encode()), what), b[:n]
            else:
                want = {"invalid start byte": 0, "unexpected end of data": -4}.get(reason, -what)
                assert got == want, (b[:n], reason, what)


@pytest.mark.parametrize("value", ["native", "fortran", "", "it's", "NumPy", "numpy"])
def test_kernel_messages(lib, value):
    said = []
    problem = PROBLEM(lambda ctx, name, text: said.append((name.decode(), text.decode())))
    bad = lib.ql_check_kernel(problem, None, value.encode())
    if value == "native":
        assert bad == 0 and said == []
        return
    assert bad == 1 and said[0][0] == "kernel"
    if value == "numpy":
        assert said[0][1] == ("a native FMU computes with its compiled C model only; for kernel = \"numpy\" build the "
                              "python flavour (python -m fmus.build --flavour python)")
        return
    with pytest.raises(ParameterError) as e:
        check_kernel(value)
    assert f"parameter 'kernel': {said[0][1]}" == str(e.value)
