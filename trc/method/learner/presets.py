"""The learner's presets, and ``--learner``'s text (a preset's name or JSON fields) read as a
``LearnerConfig``."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from trc.method.learner.config import LearnerConfig

PRESETS: dict[str, dict[str, Any]] = {
    # the paper's search: a fresh draw of s every move, and the settings measured with it
    "paper": {
        "exploration": "step",
        "t_decay": 0.93,
        "f_center": -1.0,
        "depth_scale_m": 2.0,
        "beta_r": 0.05,
        "beta_p": 0.01,
        "situation": "paper",
    },
    # for worlds the bias cannot pass: search wide until the first goal, then cool faster; a
    # longer horizon, and a crash's TD error charged to the neuron before it rather than split
    # off (measured in docs/learner.md)
    "detour": {
        "anneal": "after_goal",
        "gamma": 0.8,
        "t_decay": 0.85,
        "delta_split": -5.0,
    },
}


def learner_config(text: str, where: str = "--learner") -> LearnerConfig:
    """A ``LearnerConfig`` from a preset's name or a JSON object of fields changed from the
    defaults; the object's ``"preset"`` names the preset its other fields change."""
    if text in PRESETS:
        return LearnerConfig(**PRESETS[text])
    expected = f"a preset ({', '.join(PRESETS)}) or a JSON object of LearnerConfig fields"
    changes = json_object(text, where, expected)
    preset = changes.pop("preset", None)
    if preset is not None and (not isinstance(preset, str) or preset not in PRESETS):
        raise ValueError(f"{where}: preset: expected one of {', '.join(PRESETS)}, got {preset!r}")
    check_fields(LearnerConfig, changes, where)
    try:
        return LearnerConfig(**{**(PRESETS[preset] if preset is not None else {}), **changes})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def json_object(text: str, where: str, expected: str) -> dict[str, Any]:
    """The JSON object ``text`` of a flag ``where``; a one-line ``ValueError`` saying it
    ``expected`` one where ``text`` is not JSON or not an object."""
    try:
        changes = json.loads(text)
    except json.JSONDecodeError:
        changes = None
    if not isinstance(changes, dict):
        raise ValueError(f"{where}: expected {expected}, got {text!r}")
    return changes


def check_fields(config: type, changes: dict[str, Any], where: str) -> None:
    """A one-line ``ValueError`` naming ``where`` and the first of ``changes`` that is no field of
    the dataclass ``config``, with the fields it has."""
    names = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(changes) - names)
    if unknown:
        raise ValueError(f"{where}: {unknown[0]}: expected one of {', '.join(sorted(names))}")
