"""World files: the shipped ones load; every kind of mistake gives a one-line error."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hal import WORLDS_DIR, WorldError, load_world

VALID = """
name = "t"
[arena]
size = [10.0, 8.0]
[home]
pose = [1.0, 4.0, 90.0]
[goal]
position = [9.0, 4.0]
radius = 0.4
[[obstacles]]
shape = "box"
center = [5.0, 4.0]
size = [1.0, 2.0]
yaw = 30.0
[[obstacles]]
shape = "cylinder"
center = [3.0, 6.0]
radius = 0.5
[[starts]]
pose = [1.0, 2.0, 20.0]
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "w.toml"
    path.write_text(text)
    return path


def test_valid_world_fields(tmp_path: Path) -> None:
    w = load_world(write(tmp_path, VALID))
    assert w.arena == (10.0, 8.0)
    assert w.home.theta == pytest.approx(math.pi / 2)
    assert w.goal == (9.0, 4.0) and w.goal_radius == 0.4
    box, cyl = w.obstacles
    assert box.shape == "box" and box.yaw == pytest.approx(math.radians(30)) and box.height == 1.0
    assert cyl.shape == "cylinder" and cyl.radius == 0.5
    assert w.starts[0].theta == pytest.approx(math.radians(20))


@pytest.mark.parametrize("path", sorted(WORLDS_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_worlds_load(path: Path) -> None:
    w = load_world(path)
    assert w.name == path.stem


def test_shipped_worlds_are_the_three_of_the_issue() -> None:
    assert {p.stem for p in WORLDS_DIR.glob("*.toml")} >= {"paper", "open", "bias_trap"}
    assert load_world(WORLDS_DIR / "open.toml").obstacles == ()
    assert len(load_world(WORLDS_DIR / "paper.toml").starts) >= 2


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('name = "t"', 'name = "t"\ncolour = "red"', "colour: unknown key"),
        ("size = [10.0, 8.0]", 'size = [10.0, "8"]', "arena.size: expected 2 positive numbers"),
        ("size = [10.0, 8.0]", "size = [10.0]", "arena.size: expected 2 positive numbers"),
        ("size = [10.0, 8.0]", "size = [10.0, -8.0]", "arena.size: expected 2 positive numbers"),
        ("radius = 0.4", 'radius = "big"', "goal.radius: expected a positive number"),
        ("radius = 0.4", "radius = 0.4\nheight = 2", "goal.height: unknown key"),
        ('shape = "box"', 'shape = "cone"', 'obstacles[0].shape: expected "box" or "cylinder"'),
        ("yaw = 30.0", "yaw = 30.0\nradius = 1.0", "obstacles[0].radius: unknown key"),
        ("radius = 0.5", "radius = 0.5\nsize = [1.0, 1.0]", "obstacles[1].size: unknown key"),
        ("pose = [1.0, 4.0, 90.0]", "pose = [1.0, 4.0]", "home.pose: expected 3 numbers"),
        ("pose = [1.0, 4.0, 90.0]", "pose = [5.0, 4.0, 0.0]", "home.pose: expected the robot"),
        ("pose = [1.0, 4.0, 90.0]", "pose = [-1.0, 4.0, 0.0]", "home.pose: expected the robot"),
        ("pose = [1.0, 4.0, 90.0]", "pose = [1.0, 4.0, true]", "home.pose: expected 3 numbers"),
        ("position = [9.0, 4.0]", "position = [5.0, 4.0]", "goal.position: expected a free point"),
        ("position = [9.0, 4.0]", "position = [11.0, 4.0]", "goal.position: expected a point inside"),
        ("pose = [1.0, 2.0, 20.0]", "pose = [3.0, 6.2, 0.0]", "starts[0].pose: expected the robot"),
        ("[goal]", "[[goal]]", "goal: expected a table"),
        (
            "pose = [1.0, 4.0, 90.0]",
            "pose = [8.8, 4.0, 90.0]",
            "home.pose: expected a start outside the goal",
        ),
        (
            "pose = [1.0, 2.0, 20.0]",
            "pose = [9.0, 4.3, 0.0]",
            "starts[0].pose: expected a start outside the goal",
        ),
        (
            "radius = 0.4",
            "radius = 4.5",
            "goal.radius: expected less than half the arena's smaller side (4 m)",
        ),
        (
            "center = [3.0, 6.0]",
            "center = [13.0, 6.0]",
            "obstacles[1]: expected an obstacle reaching into the arena",
        ),
        (
            "center = [5.0, 4.0]",
            "center = [5.0, -1.2]",
            "obstacles[0]: expected an obstacle reaching into the arena",
        ),
    ],
)
def test_bad_field_gives_one_line_error(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in VALID
    path = write(tmp_path, VALID.replace(old, new, 1))
    with pytest.raises(WorldError) as info:
        load_world(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("w.toml: ")
    assert field in message


def test_missing_section_and_bad_toml(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match=r"w.toml: goal: missing"):
        load_world(write(tmp_path, VALID.replace("[goal]\nposition = [9.0, 4.0]\nradius = 0.4\n", "")))
    with pytest.raises(WorldError, match=r"w.toml: not valid TOML"):
        load_world(write(tmp_path, "name = "))
    with pytest.raises(WorldError, match="no such world file"):
        load_world(tmp_path / "nope.toml")


def test_obstacle_distance(tmp_path: Path) -> None:
    box, cyl = load_world(write(tmp_path, VALID)).obstacles
    assert cyl.distance(3.0, 6.0) == 0.0
    assert cyl.distance(4.5, 6.0) == pytest.approx(1.0)
    assert box.distance(5.0, 4.0) == 0.0
    # the box is 1 x 2 turned by 30 deg: its half length 1.0 lies along (-sin 30, cos 30)
    ux, uy = -math.sin(math.radians(30)), math.cos(math.radians(30))
    assert box.distance(5.0 + 1.5 * ux, 4.0 + 1.5 * uy) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("old", "new", "same"),
    [
        ('name = "t"', 'name = "renamed"', True),
        ('name = "t"', 'name = "t"\ndescription = "said anew"', True),
        ("size = [10.0, 8.0]", "size = [10.0, 9.0]", False),
        ("pose = [1.0, 4.0, 90.0]", "pose = [1.0, 4.5, 90.0]", False),
        ("position = [9.0, 4.0]", "position = [9.0, 4.5]", False),
        ("radius = 0.4", "radius = 0.45", False),
        ("yaw = 30.0", "yaw = 35.0", False),
        ("pose = [1.0, 2.0, 20.0]", "pose = [1.0, 2.0, 25.0]", False),
    ],
)
def test_the_digest_is_the_task_not_its_labels(tmp_path: Path, old: str, new: str, same: bool) -> None:
    assert VALID.count(old) == 1
    before = load_world(write(tmp_path, VALID))
    after = load_world(write(tmp_path, VALID.replace(old, new)))
    assert (after.digest() == before.digest()) is same
    assert after.matches_digest(before.digest()) is same


def test_a_digest_of_every_field_still_names_the_world(tmp_path: Path) -> None:
    import dataclasses
    import hashlib
    import json

    world = load_world(write(tmp_path, VALID))
    fields = {k: v for k, v in dataclasses.asdict(world).items() if k != "path"}
    every = hashlib.sha256(json.dumps(fields, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    assert every != world.digest() and world.matches_digest(every)
    assert not world.matches_digest("0" * 64)


def test_a_record_names_a_shipped_world_so_that_any_machine_finds_it(tmp_path: Path, monkeypatch) -> None:
    """``recorded_path``: a shipped world by its name (which ``load_world`` finds from any
    directory), a file below the base relative to it, another file absolute."""
    from hal.world import recorded_path

    assert recorded_path(WORLDS_DIR / "suite" / "suite_04_u_trap.toml") == "suite/suite_04_u_trap.toml"
    assert recorded_path(WORLDS_DIR / "paper.toml", tmp_path) == "paper.toml"
    mine = tmp_path / "mine" / "w.toml"
    mine.parent.mkdir()
    mine.write_text((WORLDS_DIR / "open.toml").read_text())
    assert recorded_path(mine, tmp_path) == "mine/w.toml"
    assert recorded_path(mine) == str(mine.resolve())
    monkeypatch.chdir(tmp_path / "mine")  # elsewhere: the shipped name still loads
    assert load_world(recorded_path(WORLDS_DIR / "suite" / "suite_04_u_trap.toml")).name == "suite_04_u_trap"
