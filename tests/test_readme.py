"""The README's shown outputs are what the commands print (they went stale once)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from gripwatch.cli import main

REPO = Path(__file__).resolve().parents[1]


def _shown(command: str) -> list[str]:
    """The lines the README shows under ``$ command`` in a text block."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```text\n\$ " + re.escape(command) + r"\n(.*?)```", text, re.S)
    assert block, f"the README shows no output of {command!r}"
    return block.group(1).splitlines()


@pytest.fixture
def in_a_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_worked_example_prints_what_the_readme_shows(
    in_a_copy: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shown = _shown("gripwatch plan examples/bracket.geojson --svg bracket.svg")
    assert main(["plan", "examples/bracket.geojson", "--svg", "bracket.svg"]) == 0
    out, err = capsys.readouterr()
    printed = [line.rstrip() for line in (out + err).splitlines()]
    where = str((in_a_copy / "examples").resolve())
    assert printed == [line.replace("/…/examples", where).rstrip() for line in shown]
    # the picture the README shows is the one this command writes
    assert (in_a_copy / "bracket.svg").read_bytes() == (
        REPO / "docs" / "images" / "bracket.svg"
    ).read_bytes()


def test_the_bad_input_example_prints_what_the_readme_shows(
    in_a_copy: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shown = _shown("gripwatch plan examples/bowtie.geojson")
    assert main(["plan", "examples/bowtie.geojson"]) == 2
    out, err = capsys.readouterr()
    assert (out + err).splitlines() == shown


def test_ci_runs_exactly_the_readme_s_test_command() -> None:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```sh\n(.*?)\n```", text, re.S)
    readme = blocks[1].split("&&")[-1].strip()  # the second command: install, then test
    assert readme.startswith("python -m pytest")
    ci = [line.strip() for line in (REPO / ".ci" / "run").read_text().splitlines()
          if line.strip().startswith("python -m pytest")]
    assert ci == [readme]


_SYNOPSIS = re.compile(r"^gripwatch (plan|watch|demo|replay|history|check) .*\[-")


def _synopses() -> list[tuple[str, str, str]]:
    """Every command synopsis in the docs, as (file, command, text): a code block or an
    inline code span that starts with ``gripwatch COMMAND`` and shows a flag."""
    found = []
    for doc in sorted((REPO / "docs").glob("*.md")):
        text = doc.read_text(encoding="utf-8")
        spans = re.findall(r"```\n(.*?)```", text, re.S) + re.findall(r"`([^`\n]+)`", text)
        for span in spans:
            joined = " ".join(span.split())
            match = _SYNOPSIS.match(joined)
            if match:
                found.append((doc.name, match.group(1), joined))
    return found


def _flag_groups(synopsis: str) -> list[str]:
    """The top-level ``[--...]`` groups of a synopsis (``[--serve [HOST:]PORT]`` whole)."""
    groups, depth, start = [], 0, 0
    for i, c in enumerate(synopsis):
        if c == "[":
            depth, start = depth + 1, i if depth == 0 else start
        elif c == "]":
            depth -= 1
            if depth == 0 and synopsis.startswith("[--", start):
                groups.append(synopsis[start : i + 1])
    return groups


def _usage(command: str, capsys: pytest.CaptureFixture[str]) -> str:
    """``gripwatch COMMAND --help``'s usage, on one line."""
    with pytest.raises(SystemExit):
        main([command, "--help"])
    return " ".join(capsys.readouterr().out.split("\n\n")[0].split())


def test_the_docs_synopses_show_the_flags_as_the_commands_take_them(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # docs/watch.md showed `[--spawn]` where watch takes `--spawn | --no-spawn`
    synopses = _synopses()
    assert {command for _, command, _ in synopses} >= {"watch", "demo", "check", "history",
                                                       "replay"}
    for doc, command, synopsis in synopses:
        usage = _usage(command, capsys)
        for group in _flag_groups(synopsis):
            assert group in usage, f"{doc}: {group} is not in {usage!r}"
