"""README.md and docs/*.md stay true: their Python examples run, every `biped ...` command they
show names a real sub-command and real options (and the complete ones parse), every relative
link and image lands on a file (and a heading, for an anchor), and docs/commands.md names
every option of every sub-command."""

from __future__ import annotations

import argparse
import re
import shlex
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from biped.cli import build_parser, parse_args

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = (ROOT / "README.md", *sorted(DOCS.glob("*.md")))
COMMANDS_PAGE = DOCS / "commands.md"


def _rel(page: Path) -> str:
    return str(page.relative_to(ROOT))


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the block's first line of code
    lang: str  # the fence's info string; "indented" for an indented block
    text: str
    span: range  # 0-based indices of the page's lines the block takes, fences included

    def __str__(self) -> str:
        return f"{_rel(self.page)}:{self.line}"


def _blocks(page: Path) -> list[Block]:
    """The page's fenced blocks and its indented blocks (4 spaces after a blank line)."""
    lines = page.read_text().splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if m:
            end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
            found.append(Block(page, i + 2, m.group(1), "\n".join(lines[i + 1:end]) + "\n",
                               range(i, end + 1)))
            i = end + 1
            continue
        if lines[i].startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            end = i
            while end < len(lines) and (lines[end].startswith("    ") or not lines[end].strip()):
                end += 1
            found.append(Block(page, i + 1, "indented",
                               "\n".join(lines[i:end]).rstrip() + "\n", range(i, end)))
            i = end
            continue
        i += 1
    return found


def _prose(page: Path) -> str:
    """The page with its code blocks' lines blanked (so line numbers hold)."""
    lines = page.read_text().splitlines()
    for block in _blocks(page):
        for k in block.span:
            lines[k] = ""
    return "\n".join(lines)


# --- the command lines ----------------------------------------------------------------------

def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


PARSER = build_parser()
SUBCOMMANDS = _subparsers(PARSER)


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


@dataclass(frozen=True)
class CommandLine:
    where: str
    text: str  # from "biped" on
    complete: bool  # runnable as written (no synopsis brackets, alternatives or ellipsis)

    def __str__(self) -> str:
        return f"{self.where}: {self.text}"


def _shell_lines(block: Block) -> Iterator[tuple[int, str]]:
    """A block's command lines, a synopsis's continuation lines (starting with `[`) joined."""
    current: tuple[int, str] | None = None
    for k, raw in enumerate(block.text.splitlines()):
        line = raw.strip()
        if current and line.startswith("["):
            current = (current[0], current[1] + " " + line)
            continue
        if current:
            yield current
        current = (block.line + k, line) if line else None
    if current:
        yield current


def _command_lines() -> Iterator[CommandLine]:
    for page in PAGES:
        for block in _blocks(page):
            if block.lang not in ("sh", "indented"):
                continue
            for line_no, line in _shell_lines(block):
                line = re.sub(r"^\$ ", "", line)
                line = re.sub(r"^(?:[A-Z_]+=\S+ )+", "", line)  # MUJOCO_GL=egl biped ...
                if not line.startswith("biped ") or line.split()[1].endswith(":"):
                    continue  # not a command, or a message it prints: `biped x: error: ...`
                line = re.sub(r"\s+#.*$", "", line)  # the comment
                line = re.sub(r"\s*&&.*$", "", line)  # the set-up line's second command
                line = re.split(r" > ", line)[0].rstrip(" &")  # redirection, background
                complete = not re.search(r"[\[|]|\.\.\.", line)
                yield CommandLine(f"{_rel(page)}:{line_no}", line, complete)
        for m in re.finditer(r"`(biped\s[^`]+)`", _prose(page)):
            words = m.group(1).split()
            if words[1].endswith(":"):  # an error message quoted: `biped plot: error: ...`
                continue
            line_no = _prose(page).count("\n", 0, m.start()) + 1
            yield CommandLine(f"{_rel(page)}:{line_no}", m.group(1), False)


COMMAND_LINES = sorted(set(_command_lines()), key=str)


def test_the_pages_show_command_lines_of_every_sub_command():
    shown = {c.text.split()[1] for c in COMMAND_LINES}
    assert set(SUBCOMMANDS) <= shown
    assert sum(c.complete for c in COMMAND_LINES) >= 40  # the extraction found the examples


@pytest.mark.parametrize("command", COMMAND_LINES, ids=str)
def test_every_command_line_names_a_sub_command_and_its_options(command):
    words = shlex.split(command.text) if command.complete else command.text.split()
    second = words[1]
    if second.startswith("-"):
        assert second in _options(PARSER), f"{command}: biped has no option {second}"
        return
    assert second in SUBCOMMANDS, f"{command}: no sub-command {second!r}"
    known = _options(SUBCOMMANDS[second])
    for opt in re.findall(r"(?<![\w-])(--?[a-z][a-z-]*)", " ".join(words[2:])):
        assert opt in known, f"{command}: biped {second} has no option {opt}"
    if command.complete:
        parse_args(build_parser(), words[1:])  # exits 2 on anything argparse refuses


# --- the Python examples ------------------------------------------------------------------

PYTHON_BLOCKS = [b for page in PAGES for b in _blocks(page) if b.lang == "python"]


def test_the_pages_hold_python_examples():
    assert {b.page.name for b in PYTHON_BLOCKS} >= {"api.md", "bus.md", "simulation.md"}


@pytest.mark.parametrize("block", PYTHON_BLOCKS, ids=str)
def test_every_python_example_runs(block, tmp_path, monkeypatch, capsys):
    if "biped.sim" in block.text:
        pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'biped[sim]')")
    monkeypatch.chdir(tmp_path)  # the examples write files where they run, and find the
    monkeypatch.delenv("BIPED_CONFIG", raising=False)  # packaged config from any folder
    exec(compile(block.text, str(block), "exec"), {"__name__": "__docs__"})
    assert capsys.readouterr().out.strip(), f"{block} prints nothing"  # each shows something


def test_the_mood_file_of_the_moods_page_walks_for_the_human_and_the_robot(tmp_path):
    from biped.synthesis.walk import build_walk

    yaml = [b for b in _blocks(DOCS / "moods.md") if b.lang == "yaml"]
    text = next(b.text for b in yaml if b.text.startswith("# my-mood.yaml"))
    path = tmp_path / "my-mood.yaml"
    path.write_text(text)
    for proportions in ("human", "op3"):  # the robot's too: `biped play` walks it
        walk = build_walk(str(path), proportions)
        assert walk.mood.posture["chest.x"] == -5


# --- links and anchors --------------------------------------------------------------------

def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    found = set()
    for m in re.finditer(r"^#{1,6} (.+)$", _prose(page), re.M):
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        found.add(base if n == 0 else f"{base}-{n}")
    return found


def _links() -> Iterator[tuple[str, Path, str]]:
    for page in PAGES:
        prose = re.sub(r"`[^`\n]*`", "", _prose(page))
        for m in re.finditer(r"\]\(([^)\s]+)\)", prose):
            target = m.group(1)
            if re.match(r"[a-z]+:", target):  # https:, mailto:
                continue
            yield f"{_rel(page)}:{prose.count(chr(10), 0, m.start()) + 1}", page, target


LINKS = sorted(_links())


def test_slugs_are_githubs():
    assert slug("The walk on a robot (`biped.gait`)") == "the-walk-on-a-robot-bipedgait"
    assert slug("Telemetry: `biped play --telemetry`") == "telemetry-biped-play---telemetry"


def test_the_pages_link_to_each_other():
    assert len(LINKS) >= 30
    linked = {(page.parent / t.split("#")[0]).resolve() for _, page, t in LINKS
              if page.name == "README.md" and t.split("#")[0]}
    assert set(DOCS.glob("*.md")) <= {p for p in linked}  # the README's table: every page


@pytest.mark.parametrize("where,page,target", LINKS, ids=[f"{w} {t}" for w, _, t in LINKS])
def test_every_relative_link_and_image_resolves(where, page, target):
    path, _, anchor = target.partition("#")
    dest = (page.parent / path).resolve() if path else page
    assert dest.exists(), f"{where}: {target}: no file {dest}"
    assert ROOT in dest.parents or dest == ROOT, f"{where}: {target} leaves the repository"
    if anchor:
        assert dest.suffix == ".md", f"{where}: {target}: an anchor into a non-page"
        assert anchor in anchors(dest), f"{where}: {target}: no heading #{anchor} in {dest.name}"


def test_the_readme_stays_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 200


# --- docs/commands.md names every option --------------------------------------------------

@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_the_commands_page_names_every_option_of_every_sub_command(name):
    page = COMMANDS_PAGE.read_text()
    section = page.split(f"\n## `biped {name}`\n", 1)
    assert len(section) == 2, f"docs/commands.md has no section ## `biped {name}`"
    body = section[1].split("\n## ", 1)[0]
    help_options = {"-h", "--help"}  # every sub-command's; the page's opening says so
    for option in sorted(_options(SUBCOMMANDS[name]) - help_options):
        assert re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", body), (
            f"docs/commands.md, biped {name}: {option} is not documented")
    for option in sorted(help_options | _options(PARSER)):
        assert re.search(rf"(?<![\w-]){re.escape(option)}(?![\w-])", page), option
