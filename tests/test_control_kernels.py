"""components/control/kernels.py: the compiled kernels are loaded at import, and a kernel that cannot
be loaded fails only the blocks that ask for it."""
from __future__ import annotations

import pytest

from components import native
from components.control import kernels
from components.control.attitude import AttitudeController
from components.control.reference import Reference


def no_library(name):
    raise FileNotFoundError(f"components/native/{name}.c (deleted, as an FMU host may)")


@pytest.mark.parametrize("block", [AttitudeController, Reference])
def test_blocks_need_no_library_file_after_import(block, monkeypatch):
    monkeypatch.setattr(native, "library", no_library)
    b = block()
    b.initialize(0.0)
    assert b._kernel is not None


def test_an_unloadable_kernel_fails_when_asked_for_not_at_import(monkeypatch):
    def unavailable(name):
        raise native.NativeUnavailable("no C compiler found")
    monkeypatch.setattr(native, "library", unavailable)
    late = kernels.Preloaded("attitude", [22, 40, 16, 13], {"attitude_step": 4})
    with pytest.raises(native.NativeUnavailable, match="no C compiler"):
        late.get()
    b = AttitudeController()
    b.set("kernel", "numpy")
    monkeypatch.setattr("components.control.attitude_native.LIBRARY", late)
    b.initialize(0.0)                     # the numpy kernel needs no library
    b = AttitudeController()
    with pytest.raises(native.NativeUnavailable, match="no C compiler"):
        b.initialize(0.0)


def test_a_layout_mismatch_is_a_named_error():
    with pytest.raises(native.NativeUnavailable, match=r"attitude.c has buffer sizes \[22.0, 40.0, 16.0, 13.0\]"):
        kernels.functions("attitude", [22, 40, 16, 12], {"attitude_step": 4})
