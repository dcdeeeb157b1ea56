"""trc as a package: a wheel built from this tree, installed into a fresh virtual environment,
runs the quick start from an empty directory, with everything it needs inside the package."""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: Whether an interpreter's setuptools builds this project's wheel offline: the version the build
#: system asks for, and a ``bdist_wheel`` (setuptools' own from 70.1, or the ``wheel`` package's).
CAN_BUILD = """
import importlib.util as util, setuptools
assert tuple(int(p) for p in setuptools.__version__.split(".")[:2]) >= (68, 0)
assert util.find_spec("setuptools.command.bdist_wheel") or util.find_spec("wheel.bdist_wheel")
"""


def running_site_dirs() -> list[str]:
    """The site directories of the environment running the tests, where its dependencies are.

    A venv's own (and its base interpreter's with ``--system-site-packages``), a conda env's, the
    system Python's, the user's; ``python -m venv --system-site-packages`` would give the *base*
    interpreter's alone, which inside a venv or a conda env lacks what the install command put there.
    """
    dirs = [*site.getsitepackages(), sysconfig.get_path("purelib"), sysconfig.get_path("platlib")]
    if site.ENABLE_USER_SITE:
        dirs.append(site.getusersitepackages())
    return [d for d in dict.fromkeys(dirs) if os.path.isdir(d)]


def pip_version(text: str) -> tuple[int, ...]:
    """``"23.2.1"`` as ``(23, 2, 1)``; a part that is not a number ends it (``"24.1b1"``: ``(24,)``)."""
    parts: list[int] = []
    for part in text.split("."):
        if not part.isdigit():
            break
        parts.append(int(part))
    return tuple(parts)


def wheel_builder() -> str:
    """An interpreter that builds the wheel without build isolation (so without the network):
    this one, or the one its venv was made from."""
    for python in dict.fromkeys([sys.executable, getattr(sys, "_base_executable", sys.executable)]):
        if subprocess.run([python, "-c", CAN_BUILD], capture_output=True, timeout=60).returncode == 0:
            return python
    pytest.skip("no setuptools >= 70.1 (or setuptools >= 68 with wheel) to build the wheel offline")


@pytest.mark.slow
def test_a_wheel_runs_the_quick_start_from_an_empty_directory(tmp_path: Path) -> None:
    dist, venv, empty = tmp_path / "dist", tmp_path / "venv", tmp_path / "empty"
    empty.mkdir()
    build = subprocess.run(
        [
            wheel_builder(),
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(dist),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = dist.glob("trc-*.whl")
    # the dependencies as the environment running the tests has them, through a .pth file of
    # site directories after the venv's own; trc itself only from the wheel
    # a venv without a pip of its own (ensurepip takes seconds) where this pip can install into
    # another interpreter's environment (``--python``, pip 22.3), else with its own
    outer_pip = subprocess.run(
        [sys.executable, "-m", "pip", "--version"], capture_output=True, text=True, timeout=60
    ).stdout.split()
    own_pip = len(outer_pip) < 2 or pip_version(outer_pip[1]) < (22, 3)
    without = [] if own_pip else ["--without-pip"]
    subprocess.run([sys.executable, "-m", "venv", *without, str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    lines = [f"import site; site.addsitedir({d!r})" for d in running_site_dirs()]
    (Path(purelib) / "trc_test_dependencies.pth").write_text("\n".join(lines) + "\n")
    install = subprocess.run(
        [*([str(python), "-m", "pip"] if own_pip else [sys.executable, "-m", "pip", "--python", str(python)])]
        + ["install", "--no-deps", "--ignore-installed", "-q", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(venv / "bin" / "trc"), *args],
            cwd=empty,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )

    where = subprocess.run(
        [
            str(python),
            "-c",
            "import trc, hal; print(trc.__file__); print(hal.DEFAULT_URDF); print(hal.DEFAULT_WORLD)",
        ],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert all(Path(p).resolve().is_relative_to(venv.resolve()) for p in where), where  # not this checkout
    sense = run("sense", "--json")
    assert sense.returncode == 0, sense.stderr
    assert len(json.loads(sense.stdout)["sonars"]) == 15
    train = run("train", "--trials", "2", "--json")
    assert train.returncode == 0, train.stderr
    figures = json.loads(train.stdout)["figures"]
    assert sorted(figures) == ["learning", "map", "starts", "trajectory"]  # the map bias's map too
    assert all((empty / path).read_bytes()[:4] == b"\x89PNG" for path in figures.values())
    assert (empty / "runs" / "train" / "trials.csv").exists()
    suite = run("bias", "--world", "suite/suite_04_u_trap", "--json")  # a shipped world by its name
    assert suite.returncode == 0, suite.stderr


def test_the_running_environment_s_site_directories_hold_its_dependencies() -> None:
    """Where the tests run from (a venv, a conda env, the system Python), the directories the
    wheel's venv is given hold every dependency the install command put there: the venv's own
    site-packages inside a venv, not its base interpreter's."""
    import importlib

    dirs = {Path(d).resolve() for d in running_site_dirs()}
    for name in ("filterpy", "pybullet", "can", "numpy"):
        module = importlib.import_module(name)
        where = Path(module.__file__).resolve().parent
        home = where.parent if (where / "__init__.py").exists() else where
        assert home in dirs, (name, home, dirs)
    if sys.prefix != sys.base_prefix:  # inside a venv: its own site-packages first among them
        assert Path(running_site_dirs()[0]).resolve().is_relative_to(Path(sys.prefix).resolve())


def test_pip_versions_compare_as_numbers() -> None:
    assert pip_version("22.3") >= (22, 3) > pip_version("22.0.2")
    assert pip_version("23.2.1") == (23, 2, 1) and pip_version("24.1b1") == (24,) < (24, 1)
    assert pip_version("100.0") > (22, 3) > pip_version("9.0.3")
