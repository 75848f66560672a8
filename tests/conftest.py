"""What the test modules share: the OP3's body and config, one gait cache for the session,
the reference model's whereabouts, and the markers (registered in pyproject.toml).

The gait cache: every test and every ``biped`` the tests start in a subprocess use one
directory of this session's own (``$BIPED_CACHE_DIR``), so the gait's factors for the OP3
(tens of seconds to derive cold) are derived at most once per session.  It starts as a copy
of the user's cache (``$XDG_CACHE_HOME/biped/gait``: what the README's ``biped play`` of
the first line derived), which the tests never write; the cache's keys hash the code they
come from, so a copied entry of other code is never read.  Under pytest-xdist (the
suite's default, ``-n auto``) the workers share the controller's directory; the cache
writes each entry whole (a temporary file renamed), so two workers never read half of one.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OP3_XML = ROOT / "biped" / "robots" / "op3.xml"
OP3_YAML = ROOT / "biped" / "robots" / "op3.yaml"

REFERENCE_WHY = ("the MuJoCo Menagerie's OP3 (the ROBOTIS URDF), kept beside the repository "
                 "in shared/reference/mujoco_op3, not in it ($BIPED_REFERENCE_DIR points "
                 "elsewhere)")


def reference_dir() -> Path | None:
    """The reference model's directory: ``$BIPED_REFERENCE_DIR``, else the first
    ``shared/reference/mujoco_op3`` beside the repository or a parent of it (a git worktree
    sits a level deeper); None where there is none."""
    own = os.environ.get("BIPED_REFERENCE_DIR") or os.environ.get("BIPED_OP3_REFERENCE")
    candidates = [Path(own)] if own else [p / "shared" / "reference" / "mujoco_op3"
                                          for p in ROOT.parents]
    return next((p for p in candidates if (p / "op3.xml").is_file()), None)


def reference_xml(why: str) -> Path:
    """The reference model's op3.xml, or skip the test saying what it needs it for."""
    d = reference_dir()
    if d is None:
        pytest.skip(f"needs the reference model {why}: {REFERENCE_WHY}; not found")
    return d / "op3.xml"


# --- slow tests: left out of a bare `pytest` ----------------------------------------------


_SLOW_LEFT_OUT = pytest.StashKey[int]()


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--slow", action="store_true",
                     help="run the tests marked slow too (a bare `pytest` leaves them out; "
                          "CI runs them: `pytest -m slow`)")


def _bare(config: pytest.Config) -> bool:
    """No path, no -m, no --slow: the run that leaves the slow tests out."""
    source = getattr(config, "args_source", None)
    named = source is not None and source == pytest.Config.ArgsSource.ARGS
    return not (config.getoption("--slow") or config.option.markexpr or named)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """A bare `pytest` (no path, no -m) leaves the slow tests out and says how many; named
    files or tests, a marker expression or --slow run what they select."""
    if not _bare(config):
        return
    slow = [item for item in items if item.get_closest_marker("slow") is not None]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if item.get_closest_marker("slow") is None]
        config.stash[_SLOW_LEFT_OUT] = len(slow)


def pytest_terminal_summary(terminalreporter, exitstatus, config: pytest.Config) -> None:
    n = config.stash.get(_SLOW_LEFT_OUT, 0)
    # under pytest-xdist the workers collect, and the count stays with them
    if n or (_bare(config) and config.pluginmanager.hasplugin("dsession")):
        terminalreporter.write_line(f"{n or 'the'} tests marked slow left out: `pytest -m "
                                    "slow` (or --slow) runs them; CI does")


# --- one gait cache per session ------------------------------------------------------------

_SESSION_CACHE: tempfile.TemporaryDirectory | None = None
_SHARED = "BIPED_TEST_SESSION_CACHE"


def pytest_configure(config: pytest.Config) -> None:
    global _SESSION_CACHE
    from biped.gait import cache

    if hasattr(config, "workerinput") and os.environ.get(_SHARED):
        # a pytest-xdist worker: the controller's cache, so each part is planned once
        os.environ["BIPED_CACHE_DIR"] = os.environ[_SHARED]
        return
    user = cache.cache_dir()
    _SESSION_CACHE = tempfile.TemporaryDirectory(prefix="biped-test-gait-cache-")
    session = Path(_SESSION_CACHE.name) / "gait"
    if user is not None and user.is_dir():
        shutil.copytree(user, session, ignore=shutil.ignore_patterns("*.tmp"),
                        dirs_exist_ok=True)
    os.environ["BIPED_CACHE_DIR"] = str(session)  # inherited by every `biped` started here
    os.environ[_SHARED] = str(session)  # ... and by the workers pytest-xdist starts


def pytest_unconfigure(config: pytest.Config) -> None:
    if _SESSION_CACHE is not None:
        _SESSION_CACHE.cleanup()


# --- the OP3 ---------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def op3_body():
    """biped's own model of the OP3 (biped/robots/op3.xml), parsed."""
    from biped.gait.body import load_body

    return load_body(OP3_XML)


@pytest.fixture(scope="session")
def op3_config():
    """The packaged OP3 config (biped/robots/op3.yaml, a copy of config/servos.yaml)."""
    from biped.servo.config import load_config

    return load_config(OP3_YAML)


@pytest.fixture(scope="session")
def config():
    """The default config (config/servos.yaml, the OP3's), as `biped` finds it."""
    from biped.servo.config import load_config

    return load_config()


@pytest.fixture(scope="session")
def gait_factors(op3_body, op3_config):
    """The OP3's gait factors, derived (or read from the session's cache) once."""
    from biped.gait.moodgait import robot_factors

    return robot_factors(op3_body, op3_config)


@pytest.fixture(scope="session")
def op3(op3_body, op3_config, gait_factors):
    """(body, config) of the OP3 with its gait factors in the session's cache."""
    return op3_body, op3_config
