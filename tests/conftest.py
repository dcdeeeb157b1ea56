from __future__ import annotations

from pathlib import Path

import pytest

from hal import WORLDS_DIR, World, load_world

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def open_world() -> World:
    return load_world(WORLDS_DIR / "open.toml")


@pytest.fixture(scope="session")
def paper_world() -> World:
    return load_world(WORLDS_DIR / "paper.toml")
