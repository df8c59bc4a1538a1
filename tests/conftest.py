"""Shared fixtures. Real part files live in ../shared/parts beside the repository."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_PARTS = REPO.parent / "shared" / "parts"


@pytest.fixture(scope="session")
def shared_parts() -> Path:
    """The folder of real part files made by others (see its SOURCES.md)."""
    if not SHARED_PARTS.is_dir():
        raise FileNotFoundError(f"{SHARED_PARTS} is missing: the tests need ../shared/parts")
    return SHARED_PARTS
