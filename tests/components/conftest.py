"""Fixtures of the component tests."""
from __future__ import annotations

import pytest

from support.build import opener


@pytest.fixture(scope="module")
def open_fmu_module(tmp_path_factory):
    """open_fmu for module-scoped fixtures: the instances are freed after the module."""
    _open, opened = opener(tmp_path_factory.mktemp("instances"))
    yield _open
    for inst in reversed(opened):
        inst.close()
