"""The biases a run names (``--bias``): the paper's fuzzy bias, and the same on the robot's own map."""

from __future__ import annotations

from trc.method.bias import BiasConfig
from trc.method.map.bias import MapConfig

#: The biases by the name ``--bias`` gives them: the paper's, and the same on the robot's own map.
BIASES: dict[str, BiasConfig] = {"fuzzy": BiasConfig(), "map": BiasConfig(map=MapConfig())}


def bias_config(name: str, where: str = "--bias") -> BiasConfig:
    """The ``BiasConfig`` named ``name``; a ``ValueError`` naming the choices otherwise."""
    try:
        return BIASES[name]
    except KeyError:
        raise ValueError(f"{where}: expected one of {', '.join(BIASES)}, got {name!r}") from None


def bias_name(cfg: BiasConfig) -> str:
    """``--bias``'s name for ``cfg``'s kind: "map" where it plans on a map, else "fuzzy"."""
    return "fuzzy" if cfg.map is None else "map"
