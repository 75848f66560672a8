"""The README's two set-up commands are what CI runs, and its shell examples name real
sub-commands and options."""

import re
import shlex
from pathlib import Path

import pytest

from biped.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_the_two_setup_commands_open_the_readme_and_ci_runs_them_verbatim():
    first_block = re.search(r"```sh\n(.*?)```", README, re.S).group(1).strip().splitlines()
    assert len(first_block) == 2
    install, tests = first_block
    assert install.startswith("pip install -e ") and "biped play" in install
    assert tests == "pytest"
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert install in ci and tests in ci


def _biped_examples():
    """Example command lines: the README's indented code lines that start with `biped`."""
    for line in README.splitlines():
        if not line.startswith("    "):
            continue
        m = re.match(r"(?:\$ )?(biped [a-z-]+.*?)(?:\s+#.*)?$", line.strip())
        if m and "|" not in m.group(1) and "[" not in m.group(1):
            yield m.group(1).split(" > ")[0].rstrip(" &")  # "> FILE" is the shell's


@pytest.mark.parametrize("command", sorted(set(_biped_examples())))
def test_every_example_command_parses(command):
    args = shlex.split(command)[1:]
    build_parser().parse_args(args)  # argparse exits 2 on an unknown option


def test_the_readme_mood_file_walks_for_the_human_and_the_robot(tmp_path):
    from biped.synthesis.walk import build_walk

    text = re.search(r"```yaml\n(# my-mood\.yaml.*?)```", README, re.S).group(1)
    path = tmp_path / "my-mood.yaml"
    path.write_text(text)
    for proportions in ("human", "op3"):  # the robot's too: `biped play` walks it
        walk = build_walk(str(path), proportions)
        assert walk.mood.posture["chest.x"] == -5


def _api_blocks():
    section = README.split("## Python API", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


@pytest.mark.parametrize("index", range(len(_api_blocks())))
def test_the_python_api_examples_run(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the examples write files where they run
    monkeypatch.setenv("BIPED_CONFIG", str(ROOT / "config" / "servos.yaml"))
    exec(compile(_api_blocks()[index], f"README.md python block {index}", "exec"), {})
    assert capsys.readouterr().out.strip()  # each prints what it shows
