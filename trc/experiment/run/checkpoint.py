"""Checkpoints of the learner: ``learner.json`` (metadata) and the network it names.

The metadata holds the format version, every parameter, the world, the seed, the number of
trials done, the exploration generator's state and the name and SHA-256 of the network's
``.npz``, so a pair that does not belong together, a damaged file or another format version is
refused with a one-line error.

At every instant the directory holds a valid checkpoint: the network is written under a name
taken from its content (``learner-<first 16 hex digits of its SHA-256>.npz``), then
``learner.json`` is replaced in one rename to name it, and only then are the networks it no
longer names removed. A process killed between two of these steps leaves the previous
checkpoint whole, and at worst a network nothing names, removed by the next ``save``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trc.experiment.atomic import write_bytes, write_text
from trc.method.learner.config import UNRECORDED_LEARNER, LearnerConfig
from trc.method.learner.learner import Learner
from trc.method.learner.network import Network, count_grid
from trc.method.learner.rules import N_INPUTS
from trc.method.learner.search import make_search
from trc.method.learner.situations import situation_size

FORMAT_VERSION = 3  # 3: the network under a content name that learner.json names; world's SHA-256
META = "learner.json"
NPZ_GLOB = "learner-*.npz"
NET_FIELDS = ("centres", "prototypes", "utilities", "weights", "cooled")
_NPZ_NAME = re.compile(r"learner-[0-9a-f]{16}\.npz")


class CheckpointError(ValueError):
    """A checkpoint cannot be read; the message names the file and what was wrong."""


def npz_name(sha256: str) -> str:
    """The file name of the network whose SHA-256 is ``sha256``."""
    return f"learner-{sha256[:16]}.npz"


def require(meta: dict[str, Any], key: str, kind: str, where: str | Path) -> Any:
    """``meta[key]`` checked to be of ``kind``: "int" (>= 0), "int|null", "bool", "str", "dict",
    "number", "number|null"; a ``CheckpointError`` naming the file and the field otherwise."""
    if key not in meta:
        raise CheckpointError(f"{where}: {key}: missing")
    value = meta[key]
    number = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    count = isinstance(value, int) and not isinstance(value, bool) and value >= 0
    ok = {
        "int": count,
        "int|null": value is None or count,
        "bool": isinstance(value, bool),
        "str": isinstance(value, str),
        "dict": isinstance(value, dict),
        "number": number,
        "number|null": value is None or number,
    }[kind]
    if not ok:
        expected = {
            "int": "an integer >= 0",
            "int|null": "an integer >= 0 or null",
            "bool": "true or false",
            "str": "a string",
            "dict": "a JSON object",
            "number": "a finite number",
            "number|null": "a finite number or null",
        }[kind]
        raise CheckpointError(f"{where}: {key}: expected {expected}, got {value!r}")
    return value


@dataclass(frozen=True)
class Encoded:
    """A checkpoint as it goes to disk: the network's file name and bytes, and learner.json's text."""

    npz: str
    data: bytes
    meta: str


def encode(learner: Learner, meta: dict[str, Any]) -> Encoded:
    """``learner`` and ``meta`` (world, seed, other parameters) as a checkpoint's files, copied
    out of the learner: the learner may go on while they are written (``write``)."""
    net = learner.net
    buf = io.BytesIO()
    arrays: dict[str, Any] = {
        "centres": net.centres[: net.size],
        "prototypes": net.prototypes[: net.size],
        "utilities": net.utilities[: net.size],
        "weights": net.weights[: net.size],
        "cooled": net.goal_trials[: net.size],  # the file keeps its name of the goal trials
        "fail_counts": learner.fail_counts,
        "best_path": learner.best_path,
    }
    if learner.bias_map is not None:  # the map of a bias on the map
        arrays["map"] = learner.bias_map
    np.savez(buf, **arrays)
    data = buf.getvalue()
    sha = hashlib.sha256(data).hexdigest()
    name = npz_name(sha)
    record = {
        "format_version": FORMAT_VERSION,
        **meta,
        "learner": dataclasses.asdict(learner.cfg),
        "trials_done": learner.trial,
        "goal_trials": learner.goals,
        "first_goal_trial": learner.first_goal,
        "r_max": None if math.isinf(learner.r_max) else learner.r_max,
        "neurons": net.size,
        "rng_state": learner.rng.bit_generator.state,
        "npz": name,
        "npz_sha256": sha,
    }
    return Encoded(name, data, json.dumps(record, indent=2, sort_keys=True) + "\n")


def write(directory: str | Path, encoded: Encoded, durable: bool = True) -> Path:
    """The checkpoint ``encoded`` into ``directory``: the network, then learner.json naming it
    (``durable``: each flushed to disk before its rename)."""
    directory = Path(directory)
    # the network's name is its hash: a file of the same name holds the same bytes
    write_bytes(directory / encoded.npz, encoded.data, durable=durable)
    path = write_text(directory / META, encoded.meta, durable=durable)
    remove_unnamed(directory, keep=encoded.npz)
    return path


def save(directory: str | Path, learner: Learner, meta: dict[str, Any]) -> Path:
    """Write ``learner`` and ``meta`` (world, seed, other parameters) into ``directory``."""
    return write(directory, encode(learner, meta))


def remove_unnamed(directory: Path, keep: str) -> None:
    """Remove the networks in ``directory`` but ``keep`` (left by earlier saves or a kill)."""
    for old in directory.glob(NPZ_GLOB):
        if old.name != keep:
            old.unlink(missing_ok=True)


def read_meta(directory: str | Path) -> dict[str, Any]:
    """The metadata of the checkpoint in ``directory``, checked for its version."""
    path = Path(directory) / META
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint here") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: damaged: {exc}") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path}: expected a JSON object")
    version = meta.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format_version: expected {FORMAT_VERSION}, got {version!r}")
    name = require(meta, "npz", "str", path)
    if not _NPZ_NAME.fullmatch(name):
        raise CheckpointError(f"{path}: npz: expected a name learner-<16 hex digits>.npz, got {name!r}")
    return meta


def npz_path(directory: str | Path) -> Path:
    """The network file the checkpoint in ``directory`` names."""
    return Path(directory) / str(read_meta(directory)["npz"])


def restore(directory: str | Path, learner: Learner) -> dict[str, Any]:
    """Load the checkpoint in ``directory`` into ``learner``; returns the metadata."""
    directory = Path(directory)
    meta = read_meta(directory)
    npz = directory / meta["npz"]
    try:
        data = npz.read_bytes()
    except FileNotFoundError:
        # a save may have replaced the checkpoint between the two reads: read it once more
        meta = read_meta(directory)
        npz = directory / meta["npz"]
        try:
            data = npz.read_bytes()
        except FileNotFoundError:
            raise CheckpointError(f"{npz}: missing, though {META} names it") from None
    if hashlib.sha256(data).hexdigest() != meta.get("npz_sha256"):
        raise CheckpointError(f"{npz}: damaged or not the one {META} describes (checksum differs)")
    where = directory / META
    learner_fields = {**UNRECORDED_LEARNER, **require(meta, "learner", "dict", where)}
    n = require(meta, "neurons", "int", where)
    trials = require(meta, "trials_done", "int", where)
    goals = require(meta, "goal_trials", "int", where)
    first_goal = require(meta, "first_goal_trial", "int|null", where)
    r_max_value = require(meta, "r_max", "number|null", where)
    rng_state = require(meta, "rng_state", "dict", where)
    try:
        cfg = LearnerConfig(**learner_fields)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{where}: learner: {exc}") from None
    try:
        with np.load(io.BytesIO(data)) as arrays:
            fields = {k: np.array(arrays[k]) for k in (*NET_FIELDS, "fail_counts")}
            saved_map = np.array(arrays["map"], dtype=float) if "map" in arrays.files else None
            best_path = np.array(arrays["best_path"], dtype=np.int64) if "best_path" in arrays.files else None
    except Exception as exc:  # numpy raises many kinds on a damaged archive
        raise CheckpointError(f"{npz}: damaged: {exc}") from None
    if fields["centres"].shape[0] != n:
        raise CheckpointError(f"{npz}: expected {n} neurons, got {fields['centres'].shape[0]}")
    inputs = situation_size(cfg.situation, getattr(learner.bias, "waypoint", None) is not None)
    if fields["centres"].ndim != 2 or fields["centres"].shape[1] != inputs:
        raise CheckpointError(
            f"{npz}: centres: expected {inputs} inputs per neuron (eq. 3, the heading as cos and sin"
            f"{'' if inputs == N_INPUTS else ', the bearing of the plan as cos and sin'}), "
            f"got shape {fields['centres'].shape}"
        )
    cells = count_grid(learner.arena, cfg.count_cell_m)
    if fields["fail_counts"].shape != cells:
        raise CheckpointError(
            f"{npz}: fail_counts: expected the arena's {cells} cells of {cfg.count_cell_m:g} m, "
            f"got shape {fields['fail_counts'].shape}"
        )
    if learner.bias_map is not None:  # a bias on the map: its map is checked as the network is
        recorded = meta.get("bias")
        if saved_map is None and isinstance(recorded, dict) and recorded.get("map") is not None:
            raise CheckpointError(
                f"{npz}: map: missing, though the run's bias plans on a map ({META}: bias.map): a map "
                "run resumes with the map it made"
            )  # (a run of another bias is refused by the settings' check)
        if saved_map is not None:
            try:
                learner.check_bias_map(saved_map)
            except ValueError as exc:
                raise CheckpointError(f"{npz}: map: {exc}") from None
    if best_path is not None and best_path.size and (best_path.min() < 0 or best_path.max() >= n):
        raise CheckpointError(
            f"{npz}: best_path: expected indices of the {n} neurons, got {best_path.tolist()[:5]}"
        )
    saved = learner.rng.bit_generator.state
    try:
        learner.rng.bit_generator.state = rng_state
    except (KeyError, TypeError, ValueError) as exc:
        learner.rng.bit_generator.state = saved
        raise CheckpointError(f"{where}: rng_state: {exc}") from None
    net = Network.from_arrays(
        fields["centres"], fields["prototypes"], fields["utilities"], fields["weights"], fields["cooled"]
    )
    learner.cfg, learner.net, learner.trial = cfg, net, trials
    learner.search = make_search(cfg, learner.arena)  # the search of eq. 6 that cfg names
    learner.situation = learner.situation_for(cfg)  # and the situation of eq. 3
    learner.r_max = -math.inf if r_max_value is None else float(r_max_value)
    learner.goals, learner.first_goal = goals, first_goal
    learner.fail_counts = fields["fail_counts"]
    if best_path is not None:  # a checkpoint of an older format revision has none: no best path kept
        learner.best_path = best_path
    if (
        saved_map is not None and learner.bias_map is not None
    ):  # else the run's bias differs: refused by its check
        learner.bias_map = saved_map
    return meta
