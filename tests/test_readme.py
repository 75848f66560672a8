"""The README's two set-up commands are what CI runs.  Its examples, links and length are
checked with the docs' in tests/test_docs.py."""

import re
from pathlib import Path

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


def test_the_readme_says_what_biped_is_before_the_setup_and_the_uses_after():
    setup = README.index("```sh\npip install")
    assert README.index("![") < setup  # the picture, with what biped is
    uses = README.index("## What to do next")
    assert setup < uses < README.index("## On a real robot") < README.index("## Documentation")
