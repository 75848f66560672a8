"""A plain (non-editable) install finds its own robot configs.

The package is built the way a wheel is -- setuptools' ``build_py`` from this checkout's
pyproject.toml copies the packages and their package data into a build directory, which is
what ``bdist_wheel`` then zips -- into a temporary directory, offline.  biped is then run
from that directory alone, in a folder without ``config/``: what ``pip install .`` gives.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import biped

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("build")
    src = work / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "biped", src / "biped",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    lib = work / "lib"
    r = subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "-q",
                        "build_py", "--build-lib", str(lib)], cwd=src, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    info = (src / "biped.egg-info" / "PKG-INFO").read_text()
    assert f"\nVersion: {biped.__version__}\n" in info  # the version is biped.__version__
    return lib


def test_the_built_package_holds_the_robot_configs_and_moods(built):
    robots = built / "biped" / "robots"
    assert (robots / "__init__.py").is_file()
    assert (robots / "op3.yaml").read_bytes() == (ROOT / "config" / "servos.yaml").read_bytes()
    assert ((robots / "bioloid-ax12.yaml").read_bytes()
            == (ROOT / "config" / "examples" / "bioloid-ax12.yaml").read_bytes())
    shipped = {p.relative_to(ROOT / "biped") for p in (ROOT / "biped").rglob("*")
               if p.suffix in (".yaml", ".xml") and "__pycache__" not in p.parts}
    built_data = {p.relative_to(built / "biped") for p in (built / "biped").rglob("*")
                  if p.suffix in (".yaml", ".xml")}
    assert shipped and shipped == built_data  # every mood, proportions and robot file


def test_the_installed_biped_runs_without_the_repository(built, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(built)}
    env.pop("BIPED_CONFIG", None)

    def biped_cli(*argv: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "biped", *argv], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=120)

    r = biped_cli("check-config")  # no ./config here: the packaged OP3
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"{built / 'biped' / 'robots' / 'op3.yaml'}: valid (the packaged")
    assert "robot ROBOTIS OP3: 20 servos" in r.stdout
    r = biped_cli("check-config", "--example", "bioloid-ax12")
    assert r.returncode == 0
    assert r.stdout == (ROOT / "config" / "examples" / "bioloid-ax12.yaml").read_text()
