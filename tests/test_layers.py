"""The packages' layers: each module imports only from its own layer and those below it.

hal (the robot interface) <- trc.method (the paper's method, what runs on the robot) <- trc.worlds
(worlds as yardsticks, their pictures) <- trc.envs (the task as an environment) <- trc.baselines
(deep RL on it) <- trc.experiment (runs, sweeps, tables, figures) <- trc.cli (the command line).
Imports inside functions count too: a lazy import is still a dependency.

Within a layer, its rooms: the robot's own map (trc.method.map) builds on the paper's method, which
knows it only through the Bias protocol (``trc.method.bias``) and imports nothing of it; one run
(trc.experiment.run) <- many runs (trc.experiment.sweep) <- the comparison (trc.experiment.compare).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("hal", "trc.method", "trc.worlds", "trc.envs", "trc.baselines", "trc.experiment", "trc.cli")


def layer(module: str) -> int | None:
    """The layer of a module of hal or trc (``trc`` itself, the console script's package, is the top)."""
    for k, prefix in reversed(list(enumerate(LAYERS))):
        if module == prefix or module.startswith(prefix + "."):
            return k
    if module in ("trc", "trc.__main__"):
        return len(LAYERS) - 1
    return None


def modules() -> list[tuple[str, Path]]:
    out = []
    for package in ("hal", "trc"):
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out.append((".".join(parts), path))
    return out


def imports(module: str, path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            found.append((node.lineno, name))
    return found


@pytest.mark.parametrize(("module", "path"), modules(), ids=[m for m, _ in modules()])
def test_no_module_imports_a_layer_above_its_own(module: str, path: Path) -> None:
    own = layer(module)
    assert own is not None, module
    above = [
        f"{path.relative_to(ROOT)}:{line}: {name}"
        for line, name in imports(module, path)
        if (theirs := layer(name)) is not None and theirs > own
    ]
    assert not above, f"{module} (layer {LAYERS[own]}) imports from above: {above}"


def test_the_method_knows_nothing_of_the_worlds_yardsticks() -> None:
    """What runs on the robot never sees the planner, the generator or the true map."""
    for module, path in modules():
        if layer(module) == LAYERS.index("trc.method"):
            assert not [n for _, n in imports(module, path) if n.startswith("trc.worlds")], module


def inside(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def test_the_paper_s_method_imports_nothing_of_the_map() -> None:
    """trc.method.map builds on the paper's method, never the reverse: the paper's modules know a
    bias on the map only through the ``Bias`` protocol and ``BiasConfig.map``."""
    for module, path in modules():
        if inside(module, "trc.method") and not inside(module, "trc.method.map"):
            found = [n for _, n in imports(module, path) if inside(n, "trc.method.map")]
            assert not found, f"{module} imports the map: {found}"


#: The experiment layer's rooms, each with the rooms it must not import: a run knows nothing of
#: sweeps or comparisons, a sweep nothing of comparisons.
NOT_IMPORTED = {
    "trc.experiment.run": ("trc.experiment.sweep", "trc.experiment.compare"),
    "trc.experiment.sweep": ("trc.experiment.compare",),
}


@pytest.mark.parametrize("room", sorted(NOT_IMPORTED))
def test_an_experiment_room_imports_no_room_above_it(room: str) -> None:
    for module, path in modules():
        if inside(module, room):
            found = [
                f"{path.relative_to(ROOT)}:{line}: {name}"
                for line, name in imports(module, path)
                if any(inside(name, above) for above in NOT_IMPORTED[room])
            ]
            assert not found, f"{module} imports from a room above {room}: {found}"
