"""Fixtures of the FMU tests: the suite's native FMUs, extracted once for the C hosts."""
from __future__ import annotations

from pathlib import Path

import pytest
from fmpy import extract

from fmus.registry import FMUS

from support.native_hosts import Native


@pytest.fixture(scope="session")
def native_fmus(registered_fmus, tmp_path_factory) -> dict[str, Native]:
    """Model name -> its native FMU (the suite's build of every registered FMU), extracted."""
    base = tmp_path_factory.mktemp("native_fmus")
    return {name: Native(name, registered_fmus / f"{name}.fmu",
                         Path(extract(str(registered_fmus / f"{name}.fmu"), unzipdir=str(base / name))))
            for name in FMUS}
