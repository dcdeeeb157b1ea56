from __future__ import annotations

from collections.abc import Generator
from pathlib import Path

import pytest

from hal import WORLDS_DIR, World, load_world

ROOT = Path(__file__).resolve().parent.parent


def distributes_by_default(config: pytest.Config) -> bool:
    """Whether this run takes the suite's default of a worker per core: pytest-xdist loaded, no
    distribution asked for or against (``-n``, ``--dist``, ``--tx``), not a worker, not ``--pdb``."""
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return False
    option = config.option
    return (
        option.numprocesses is None
        and option.dist == "no"
        and not option.tx
        and not option.usepdb
    )


@pytest.hookimpl(wrapper=True)
def pytest_cmdline_main(config: pytest.Config) -> Generator[None, object, object]:
    """``-n auto --dist worksteal`` unless the command line says otherwise (pyproject.toml), set
    before pytest-xdist reads them."""
    if distributes_by_default(config):
        config.option.numprocesses = "auto"
        config.option.dist = "worksteal"
    return (yield)


@pytest.fixture(scope="session")
def open_world() -> World:
    return load_world(WORLDS_DIR / "open.toml")


@pytest.fixture(scope="session")
def paper_world() -> World:
    return load_world(WORLDS_DIR / "paper.toml")
