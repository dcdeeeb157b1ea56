"""The biases a run names (``--bias``): the paper's fuzzy bias, and the same on the robot's own map."""

from __future__ import annotations

import dataclasses

from trc.method.bias import BiasConfig
from trc.method.learner.presets import check_fields, json_object
from trc.method.map.bias import MapConfig

#: The biases by the name ``--bias`` gives them: the paper's, and the same on the robot's own map.
BIASES: dict[str, BiasConfig] = {"fuzzy": BiasConfig(), "map": BiasConfig(map=MapConfig())}
#: The bias of every command that runs one, where ``--bias`` names none (a resumed run keeps its own):
#: the map bias, judged in docs/map.md; ``--bias fuzzy --learner paper`` is the paper's method.
DEFAULT_BIAS_NAME = "map"


def bias_config(name: str, where: str = "--bias", map_changes: str | None = None) -> BiasConfig:
    """The ``BiasConfig`` named ``name``, its map's settings changed by ``map_changes`` (a JSON
    object of ``MapConfig`` fields, ``--map``; only for a bias with a map); a ``ValueError`` naming
    the choices or the field otherwise."""
    try:
        cfg = BIASES[name]
    except KeyError:
        raise ValueError(f"{where}: expected one of {', '.join(BIASES)}, got {name!r}") from None
    if map_changes is None:
        return cfg
    if cfg.map is None:
        raise ValueError(
            "--map: the map's settings need a bias with a map: expected --bias map with it, "
            f"got --bias {name}"
        )
    changes = json_object(map_changes, "--map", "a JSON object of MapConfig fields")
    check_fields(MapConfig, changes, "--map")
    try:
        return dataclasses.replace(cfg, map=dataclasses.replace(cfg.map, **changes))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--map: {exc}") from None


def map_settings_changed(cfg: MapConfig) -> dict[str, object]:
    """The fields of ``cfg`` that differ from ``MapConfig``'s defaults (what ``--map`` gave)."""
    default = MapConfig()
    return {
        f.name: getattr(cfg, f.name)
        for f in dataclasses.fields(MapConfig)
        if getattr(cfg, f.name) != getattr(default, f.name)
    }


def bias_name(cfg: BiasConfig) -> str:
    """``--bias``'s name for ``cfg``'s kind: "map" where it plans on a map, else "fuzzy"."""
    return "fuzzy" if cfg.map is None else "map"
