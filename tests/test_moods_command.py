"""``biped moods --check FILE``: one mood tried on every shipped body at once."""

import textwrap

from biped import cli
from biped.commands.moods import shipped_configs


def test_shipped_configs_are_the_op3_and_the_examples():
    names = [p.stem for p in shipped_configs()]
    assert names[0] == "op3" and "bioloid-ax12" in names


def test_a_mood_for_the_human_walks_on_every_shipped_body(tmp_path, capsys):
    path = tmp_path / "proud.yaml"
    path.write_text(textwrap.dedent("""\
        base: normal
        airborne:
          shin.x: {passing: 66}
        posture:
          chest.x: -5
    """))
    assert cli.main(["moods", "--check", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    robots = [ln for ln in lines if "(config " in ln]
    # each robot config: the robot gait where it has a body (the OP3), the paper's walk on
    # each; then the human body
    assert len(lines) == len(robots) + 1 and len(robots) == 1 + len(shipped_configs())
    assert "ROBOTIS OP3 (config op3)" in lines[0] and "robot gait (play's)" in lines[0]
    assert " plays: " in lines[0] and " m/s, " in lines[0] and " steps/min, " in lines[0]
    paper = lines[1:-1]
    assert all(" walks at --speed auto " in line for line in paper)
    assert all("fitted to the body" in line and "no servo clamped" in line for line in paper)
    assert lines[-1].lstrip().startswith("human body") and " walks: cycle " in lines[-1]
    assert "fitted to the body" not in lines[-1]  # the human values are the mood's own


def test_a_mood_refused_anywhere_exits_2_and_says_where_and_why(tmp_path, capsys):
    path = tmp_path / "low.yaml"
    path.write_text("airborne:\n  shin.x: [14.3, 46.9, 48, 27.9]\n  heel.x: [4.4, -13.8, -10, 6.3]\n")
    assert cli.main(["moods", "--check", str(path)]) == 2
    lines = capsys.readouterr().out.splitlines()[1:]
    assert all("refused:" in line and "below the ground" in line for line in lines)
    assert all("on the human body the mood is written for" in line for line in lines
               if "paper walk (--gait paper)" in line or "no body" in line)


def test_a_mood_that_does_not_load_is_one_error_line(capsys):
    assert cli.main(["moods", "--check", "tired:abc"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "blend weight 'abc' is not a number" in err
