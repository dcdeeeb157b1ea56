"""``trc worlds``: generate a suite of worlds, and describe how hard worlds are."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from hal import WORLDS_DIR
from hal.world import shipped_world
from trc.cli.arguments import add_json_argument
from trc.cli.output import print_json


def register(sub: Any) -> None:
    parser = sub.add_parser("worlds", help="generate a suite of worlds; describe their difficulty")
    verbs = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    gen = verbs.add_parser("generate", help="write generated world files (posts, boxes, walls, traps)")
    gen.add_argument("--count", type=int, default=50, help="number of worlds (default 50)")
    gen.add_argument("--seed", type=int, default=0, help="seed of the suite (default 0)")
    gen.add_argument("--out", type=Path, required=True, help="directory for the world files")
    gen.add_argument(
        "--force",
        action="store_true",
        help="replace world files that differ, and remove the other suite_*.toml files in --out "
        "(of another suite, e.g. a larger one), so that index.md lists every world there",
    )
    add_json_argument(gen)
    gen.set_defaults(func=run_generate)
    desc = verbs.add_parser("describe", help="difficulty of world files from home")
    desc.add_argument("worlds", nargs="+", type=Path, help="world files or directories of them")
    add_json_argument(desc)
    desc.set_defaults(func=run_describe)


def world_files(paths: list[Path]) -> list[Path]:
    """The world files named, a directory standing for its ``*.toml`` files (sorted); a name
    that is neither but a shipped world's (``paper``, ``suite``, ``suite/suite_04_u_trap``) is
    the shipped file or directory."""
    files: list[Path] = []
    for path in paths:
        if not path.exists() and not path.is_absolute() and ".." not in path.parts:
            shipped = shipped_world(path)
            if shipped is not None:
                path = shipped
            elif (WORLDS_DIR / path).is_dir():
                path = WORLDS_DIR / path
        if path.is_dir():
            found = sorted(path.glob("*.toml"))
            if not found:
                raise ValueError(f"{path}: expected world files (*.toml) in the directory, found none")
            files += found
        elif path.exists():
            files.append(path)
        else:
            raise ValueError(f"{path}: no such world file or directory")
    return files


def _record(name: str, kind: str, diff: Any) -> dict[str, Any]:
    return {
        "name": name,
        "kind": kind,
        "straight_m": round(diff.straight_m, 3),
        "shortest_m": round(diff.shortest_m, 3) if math.isfinite(diff.shortest_m) else None,
        "detour": round(diff.detour, 3) if math.isfinite(diff.shortest_m) else None,
        "line_obstacles": diff.line_obstacles,
        "narrowest_m": round(diff.narrowest_m, 3) if math.isfinite(diff.narrowest_m) else None,
        "max_goal_angle_deg": round(diff.max_goal_angle_deg, 1)
        if math.isfinite(diff.max_goal_angle_deg)
        else None,
    }


INDEX_TITLE = "# Generated worlds: `trc worlds generate"  # how an index trc wrote begins


def index_markdown(records: list[dict[str, Any]], title: str) -> str:
    """A table of worlds and their difficulty."""
    lines = [
        f"# {title}",
        "",
        "| world | kind | straight line [m] | shortest path [m] | detour "
        "| obstacles on the line (grown by the robot's clearance, 0.44 m) "
        "| narrowest passage [m] | largest angle from the goal direction [deg] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in records:
        cells = [r[k] for k in ("straight_m", "shortest_m", "detour", "line_obstacles", "narrowest_m")]
        cells.append(r["max_goal_angle_deg"])
        lines.append(
            f"| {r['name']} | {r['kind']} | " + " | ".join("-" if c is None else str(c) for c in cells) + " |"
        )
    return "\n".join(lines) + "\n"


def run_generate(args: argparse.Namespace) -> int:
    from trc.experiment.atomic import write_text
    from trc.worlds.generate import generate_suite

    if args.out.exists() and not args.out.is_dir():
        raise ValueError(f"{args.out}: --out: expected a directory, got a file")
    suite = generate_suite(args.count, args.seed)
    for g in suite:
        path = args.out / f"{g.world.name}.toml"
        if path.exists() and path.read_text() != g.toml and not args.force:
            raise ValueError(
                f"{path}: exists and differs from the generated world; pass --force to replace it"
            )
    names = {f"{g.world.name}.toml" for g in suite}
    present = sorted(args.out.glob("suite_*.toml")) if args.out.is_dir() else []
    others = [p for p in present if p.name not in names]
    if others and not args.force:
        more = f" and {len(others) - 1} more" if len(others) > 1 else ""
        raise ValueError(
            f"{args.out}: holds world files of another suite ({others[0].name}{more}) that index.md "
            "would not list; pass --force to remove them, or choose another --out"
        )
    records = [_record(g.world.name, g.kind, g.difficulty) for g in suite]
    title = f"Generated worlds: `trc worlds generate --count {args.count} --seed {args.seed}`"
    index = index_markdown(records, title)
    index_path = args.out / "index.md"
    if index_path.exists() and not args.force:
        old = index_path.read_text(encoding="utf-8", errors="replace")
        if old != index and not old.startswith(INDEX_TITLE):
            raise ValueError(
                f"{index_path}: exists and is not the index of a generated suite; pass --force to "
                "replace it, or choose another --out"
            )
    for p in others:
        p.unlink()
    for g in suite:
        write_text(args.out / f"{g.world.name}.toml", g.toml)
    write_text(index_path, index)
    if args.json:
        print_json(records)
    else:
        removed = f", removed {len(others)} world files of another suite" if others else ""
        print(f"wrote {len(suite)} worlds and index.md to {args.out}{removed}")
    return 0


def run_describe(args: argparse.Namespace) -> int:
    from hal import load_world
    from trc.worlds.difficulty import difficulty
    from trc.worlds.generate import kind_of

    records = []
    for path in world_files(args.worlds):
        world = load_world(path)
        records.append(_record(world.name, kind_of(world), difficulty(world)))
    if args.json:
        print_json(records)
        return 0
    print(index_markdown(records, "Worlds").split("\n", 2)[2], end="")
    return 0
