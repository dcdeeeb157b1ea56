"""Checkpoints of the learner: ``learner.npz`` (the network) and ``learner.json`` (metadata).

The metadata holds the format version, every parameter, the world, the seed, the number of
trials done, the exploration generator's state and the SHA-256 of the ``.npz``, so a pair
that does not belong together, a damaged file or another format version is refused with a
one-line error. Both files are written atomically, the ``.npz`` first.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from trc.experiment.atomic import atomic_path, write_text
from trc.method.learner import Learner, LearnerConfig, Network

FORMAT_VERSION = 2  # 2: per-neuron ``cooled`` counts (success annealing)
NPZ, META = "learner.npz", "learner.json"
NET_FIELDS = ("centres", "prototypes", "utilities", "weights", "cooled")


class CheckpointError(ValueError):
    """A checkpoint cannot be read; the message names the file and what was wrong."""


def save(directory: str | Path, learner: Learner, meta: dict[str, Any]) -> Path:
    """Write ``learner`` and ``meta`` (world, seed, other parameters) into ``directory``."""
    directory = Path(directory)
    net = learner.net
    buf = io.BytesIO()
    np.savez(
        buf,
        centres=net.centres[: net.size],
        prototypes=net.prototypes[: net.size],
        utilities=net.utilities[: net.size],
        weights=net.weights[: net.size],
        cooled=net.cooled[: net.size],
    )
    data = buf.getvalue()
    with atomic_path(directory / NPZ) as tmp:
        tmp.write_bytes(data)
    record = {
        "format_version": FORMAT_VERSION,
        **meta,
        "learner": dataclasses.asdict(learner.cfg),
        "trials_done": learner.trial,
        "goal_trials": learner.goals,
        "r_max": None if math.isinf(learner.r_max) else learner.r_max,
        "neurons": net.size,
        "rng_state": learner.rng.bit_generator.state,
        "npz_sha256": hashlib.sha256(data).hexdigest(),
    }
    return write_text(directory / META, json.dumps(record, indent=2, sort_keys=True) + "\n")


def read_meta(directory: str | Path) -> dict[str, Any]:
    """The metadata of the checkpoint in ``directory``, checked for its version."""
    path = Path(directory) / META
    try:
        meta = json.loads(path.read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint here") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: damaged: {exc}") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path}: expected a JSON object")
    version = meta.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format_version: expected {FORMAT_VERSION}, got {version!r}")
    return meta


def restore(directory: str | Path, learner: Learner) -> dict[str, Any]:
    """Load the checkpoint in ``directory`` into ``learner``; returns the metadata."""
    directory = Path(directory)
    meta = read_meta(directory)
    npz_path = directory / NPZ
    try:
        data = npz_path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{npz_path}: missing beside {META}") from None
    if hashlib.sha256(data).hexdigest() != meta.get("npz_sha256"):
        raise CheckpointError(f"{npz_path}: damaged or not the one {META} describes (checksum differs)")
    try:
        with np.load(io.BytesIO(data)) as arrays:
            fields = {k: np.array(arrays[k]) for k in NET_FIELDS}
        cfg = LearnerConfig(**meta["learner"])
        n = int(meta["neurons"])
        trials = int(meta["trials_done"])
        goals = int(meta.get("goal_trials", 0))  # absent before anneal "goal" existed, where unused
        r_max = -math.inf if meta["r_max"] is None else float(meta["r_max"])
        learner.rng.bit_generator.state = meta["rng_state"]
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{directory / META}: damaged: {exc}") from None
    if fields["centres"].shape[0] != n:
        raise CheckpointError(f"{npz_path}: expected {n} neurons, got {fields['centres'].shape[0]}")
    net = Network.from_arrays(
        fields["centres"], fields["prototypes"], fields["utilities"], fields["weights"], fields["cooled"]
    )
    learner.cfg, learner.net, learner.trial, learner.r_max = cfg, net, trials, r_max
    learner.goals = goals
    return meta
