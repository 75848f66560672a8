"""The command line itself: --version, and who reports an unrecognised argument."""

import subprocess
import sys

import pytest

import biped
from biped.cli import main


def test_version_is_the_package_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == f"biped {biped.__version__}\n"


@pytest.mark.parametrize("argv", [
    ["plot", "--mood", "normal", "--out", "x.png"], ["dump"], ["check-config"], ["moods"],
    ["play", "--mood", "normal", "--dry-run"]], ids=lambda a: a[0])
def test_an_unrecognised_argument_is_reported_by_its_sub_command(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        main([*argv, "--bogus", "--other=1"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err == f"biped {argv[0]}: error: unrecognized arguments: --bogus --other=1\n"


def test_the_installed_entry_point_has_the_version():
    r = subprocess.run([sys.executable, "-m", "biped", "--version"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == f"biped {biped.__version__}"
