"""The README and docs/: every link resolves, the README stays a short guide, and every command and
snippet the README shows runs (with small budgets where the README's would take minutes)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from trc.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").rglob("*.md")), ROOT / "hal" / "PROTOCOL.md"]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)  # not in code
    return [m.group(1) for m in LINK.finditer(text)]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves(page: Path) -> None:
    missing = []
    for target in links(page):
        if re.match(r"[a-z]+://", target) or target.startswith("mailto:"):
            continue
        path = target.split("#", 1)[0]
        if path and not (page.parent / path).exists():
            missing.append(target)
    assert not missing, f"{page.relative_to(ROOT)}: links to nothing: {missing}"


def test_the_readme_is_a_short_guide() -> None:
    assert README.stat().st_size <= 15_000
    text = README.read_text(encoding="utf-8")
    for heading in ("## Quick start", "## The parts", "## Commands", "## Bring your own", "## Results"):
        assert heading in text


def readme_commands() -> list[str]:
    """Every ``trc ...`` command the README shows, in its code blocks and in backticks."""
    text = README.read_text(encoding="utf-8")
    found: list[str] = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split("#", 1)[0].strip()
                if part.startswith("trc "):
                    found.append(part)
    for code in re.findall(r"`(trc [^`]+)`", text):
        if "|" not in code and "..." not in code:  # a synopsis, not a command
            found.append(code.strip())
    return list(dict.fromkeys(found))


#: Each README command as the test runs it: its own words with smaller budgets, in order (later
#: commands use what earlier ones wrote: the run directory, the suite, the CAN log).
BUDGETS: dict[str, str] = {
    "trc train": "trc train --trials 2",
    "trc train --bias fuzzy --learner paper": "trc train --bias fuzzy --learner paper --trials 2 --out runs/paper",
    "trc sense --pose 2 4 0": "trc sense --pose 2 4 0",
    "trc drive --turn-rate 10 --seconds 20 --noise realistic": "trc drive --turn-rate 10 --seconds 2 --noise realistic",
    "trc show --world bias_trap --shortest --out bias_trap.png": "trc show --world bias_trap --shortest --out bias_trap.png",
    "trc bias --world shortcut --starts --out runs/bias": "trc bias --world shortcut --starts --out runs/bias",
    "trc train --world paper --trials 50 --seed 3 --out runs/s3": "trc train --world paper --trials 2 --seed 3 --out runs/s3",
    "trc evaluate runs/s3": "trc evaluate runs/s3",
    "trc reproduce --seeds 10 --out runs/repro": "trc reproduce --seeds 1 --trials 2 --workers 1 --out runs/repro",
    "trc worlds generate --count 50 --seed 1 --out runs/dev_suite": "trc worlds generate --count 2 --seed 1 --out runs/dev_suite",
    "trc benchmark --worlds runs/dev_suite --seeds 3": "trc benchmark --worlds runs/dev_suite --seeds 1 --trials 2 --workers 1",
    "trc compare --world paper bias_trap --seeds 3": "trc compare --world paper bias_trap --seeds 1 --trials 2 --workers 1 --methods bias biasing",
    "trc bench learner": "trc bench learner --rounds 1",
    "trc mock-controller --interface udp_multicast --lockstep": "",  # a server: tests/test_can_processes.py
    "trc train --backend can --mock": "trc train --backend can --mock --trials 2 --out runs/can",
    "trc drive --backend can --mock --can-log run.asc": "trc drive --backend can --mock --seconds 2 --can-log run.asc",
    "trc replay run.asc": "trc replay run.asc",
    "trc train --world mine.toml": "trc train --world mine.toml --trials 2 --out runs/mine --no-figures",
}

#: The README's commands in groups that share nothing on disk (a group in a directory of its own,
#: each in the order above), so the test workers share them; a command that reads what another
#: wrote is in that one's group.
GROUPS: dict[str, tuple[str, ...]] = {
    "train": ("trc train", "trc sense --pose 2 4 0", "trc train --world mine.toml"),
    "seed": (
        "trc drive --turn-rate 10 --seconds 20 --noise realistic",
        "trc show --world bias_trap --shortest --out bias_trap.png",
        "trc train --world paper --trials 50 --seed 3 --out runs/s3",
        "trc evaluate runs/s3",
    ),
    "paper": (
        "trc train --bias fuzzy --learner paper",
        "trc bias --world shortcut --starts --out runs/bias",
        "trc reproduce --seeds 10 --out runs/repro",
        "trc worlds generate --count 50 --seed 1 --out runs/dev_suite",
        "trc benchmark --worlds runs/dev_suite --seeds 3",
    ),
    "compare": ("trc compare --world paper bias_trap --seeds 3", "trc bench learner"),
    "can": (
        "trc mock-controller --interface udp_multicast --lockstep",
        "trc train --backend can --mock",
        "trc drive --backend can --mock --can-log run.asc",
        "trc replay run.asc",
    ),
}

#: What each group leaves behind, checked after it ran.
WRITES: dict[str, tuple[str, ...]] = {
    "train": ("runs/train/figures/trajectory.png", "runs/mine/trials.csv"),
    "seed": ("runs/s3/learner.json", "bias_trap.png"),
    "paper": ("runs/paper/trials.csv", "runs/benchmark/benchmark.md"),
    "compare": ("runs/compare/compare.md",),
    "can": ("runs/can/trials.csv", "run.asc"),
}


def test_every_readme_command_has_its_budget_and_its_group_here() -> None:
    shown = readme_commands()
    assert set(shown) <= set(BUDGETS), f"README commands without a budget in this test: {set(shown) - set(BUDGETS)}"
    grouped = [command for group in GROUPS.values() for command in group]
    assert sorted(grouped) == sorted(BUDGETS), "every budget in exactly one group"
    for group in GROUPS.values():  # each group in the order of BUDGETS
        assert list(group) == [c for c in BUDGETS if c in group]


@pytest.mark.parametrize("group", list(GROUPS))
def test_every_readme_command_runs(group: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    toml = re.search(r"```toml\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert toml is not None
    (tmp_path / "mine.toml").write_text(toml.group(1))
    shown = set(readme_commands())
    for readme in GROUPS[group]:
        budget = BUDGETS[readme]
        if not budget or (readme not in shown and "can-log" not in readme):
            continue
        status = main(shlex.split(budget)[1:])
        assert status == 0, f"{budget}: exit status {status}"
    for written in WRITES[group]:
        assert (tmp_path / written).exists(), f"{group}: {written} not written"


def test_the_readme_python_snippets_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert len(blocks) >= 2
    for code in blocks:
        code = code.replace("range(20)", "range(2)")  # a smaller budget
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
