"""Fixtures of the orchestrator tests."""
from __future__ import annotations

import pytest

from support.scenarios import FmiCalls


@pytest.fixture
def fmi_calls(monkeypatch) -> FmiCalls:
    return FmiCalls(monkeypatch)
