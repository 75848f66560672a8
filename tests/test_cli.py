"""The command line itself: --version, and who reports an unrecognised argument."""

import subprocess
import sys

import pytest

import biped
from biped.cli import build_parser, main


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


def test_biped_alone_prints_its_usage_and_the_commands(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: biped")
    for command in ("play", "dump", "moods", "calibrate", "virtual-bus"):
        assert command in err


@pytest.mark.parametrize("argv, meant", [
    (["play", "--mood", "normal", "--dry-run", "--cycle", "2"], "--cycle"),
    (["dump", "--mood", "normal", "--cyc", "2"], "--cyc"),
    (["moods", "--det"], "--det"),
])
def test_no_option_is_guessed_from_an_abbreviation(argv, meant, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert stop.value.code == 2 and len(err) == 1
    assert "unrecognized arguments" in err[0] and meant in err[0]


def test_every_parser_refuses_abbreviations():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    assert parser.allow_abbrev is False
    assert all(p.allow_abbrev is False for p in sub.choices.values())


def test_moods_check_says_the_file_name_as_given(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my-mood.yaml").write_text("base: tired\n")
    main(["moods", "--check", "my-mood.yaml"])
    first = capsys.readouterr().out.splitlines()[0]
    assert first == "mood my-mood.yaml on every shipped body:"


@pytest.mark.parametrize("value, why", [("5", "faster than 4, the most"),
                                        ("fast", "not a number"), ("0", "not above 0")])
def test_a_speed_refused_says_why_and_what_is_a_speed(value, why, capsys):
    assert main(["play", "--mood", "normal", "--dry-run", "--speed", value]) == 2
    err = capsys.readouterr().err.strip()
    assert f"'{value}' is not a speed ({why}); valid: auto, or a factor > 0 and <= 4" in err


@pytest.mark.parametrize("command", ["play", "dump", "plot"])
def test_interp_help_says_it_is_the_paper_walks_only(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "only with --gait paper" in text


def test_a_mood_with_two_weights_is_told_the_syntax(capsys):
    assert main(["play", "--mood", "tired:0.5:1", "--dry-run", "--fast", "--cycles", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'tired:0.5:1' has more than one weight" in err[0]
    assert "NAME:W" in err[0] and "tired:0.5=2" in err[0]


@pytest.mark.parametrize("text", ["", "# only a comment\n", "{}\n"])
def test_an_empty_mood_file_is_one_line_exit_2_not_the_normal_walk(tmp_path, capsys, text):
    mood = tmp_path / "empty.yaml"
    mood.write_text(text)
    for argv in (["play", "--mood", str(mood), "--dry-run", "--fast", "--cycles", "1"],
                 ["dump", "--mood", str(mood)], ["moods", "--check", str(mood)]):
        assert main(argv) == 2
        captured = capsys.readouterr()
        err = captured.err.strip().splitlines()
        assert len(err) == 1 and f"{mood}:1: the mood file is empty" in err[0], err
        assert "frames:" not in captured.out
