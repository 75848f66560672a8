"""``biped play --sim``: the whole driver path on the simulated robot, and what it reports."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("mujoco", reason="the simulation needs the sim extra (mujoco)")

from biped import cli  # noqa: E402
from biped.play.session import PlayRequest, play  # noqa: E402
from biped.sim.report import REPORT_KEYS  # noqa: E402

KEYS = {"fell", "fell_at_s", "upright_s", "duration_s", "forward_m", "lateral_m", "yaw_deg",
        "max_tilt_deg", "planned_m", "clamped_frames", "speed_mps", "cadence_spm", "stride_m",
        "swing_height_m", "lean_deg", "torque_limited_pct", "torque",
        "heading_deg", "path", "pushes", "fall_detected_s"}


def test_the_report_keys_are_exactly_the_documented_ones():
    assert set(REPORT_KEYS) == KEYS


def test_play_sim_writes_the_report_with_every_key(tmp_path, capsys):
    path = tmp_path / "report.json"
    code = cli.main(["play", "--mood", "normal", "--gait", "paper", "--sim", "--fast",
                     "--cycles", "1", "--sim-report", str(path)])
    out = capsys.readouterr().out
    report = json.loads(path.read_text())
    assert set(report) == KEYS
    assert code == (6 if report["fell"] else 0)  # written whole when it fell, too
    assert "sim: " in out and f"sim report: {path}" in out
    # the walking time is the cycle's (speed auto slows it) and the plan is one stride
    assert report["duration_s"] > 1.0
    assert report["planned_m"] > 0.1 and report["clamped_frames"] == 0
    assert report["upright_s"] <= report["duration_s"] + 1e-9
    assert isinstance(report["fell"], bool)
    assert (report["fell_at_s"] is None) == (not report["fell"])


def test_the_robot_gait_reports_its_steady_pace_and_the_servos_effort(tmp_path, capsys):
    """The steady part (start and stop left out) as measured, and per servo the share of
    the walk at its drive's limit with its peak and RMS torque: within the goals (at most
    15 % at the limit, the knee's RMS at most 2 N*m)."""
    path = tmp_path / "report.json"
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "4",
                     "--sim-report", str(path)])
    out = capsys.readouterr().out
    r = json.loads(path.read_text())
    assert code == 0 and not r["fell"]
    assert r["speed_mps"] >= 0.14 and r["speed_mps"] > r["forward_m"] / r["duration_s"]
    assert 95 <= r["cadence_spm"] <= 125 and 0.15 <= r["stride_m"] <= 0.2
    assert r["swing_height_m"] > 0.01 and abs(r["lean_deg"]) < 3
    assert set(r["torque"]) == {"r_sho_pitch", "l_sho_pitch", "r_sho_roll", "l_sho_roll",
                                "r_el", "l_el", "r_hip_yaw", "l_hip_yaw", "r_hip_roll",
                                "l_hip_roll", "r_hip_pitch", "l_hip_pitch", "r_knee", "l_knee",
                                "r_ank_pitch", "l_ank_pitch", "r_ank_roll", "l_ank_roll",
                                "head_pan", "head_tilt"}
    worst = max(v["limited_pct"] for v in r["torque"].values())
    assert r["torque_limited_pct"] == worst and worst <= 15.0
    for knee in ("r_knee", "l_knee"):
        t = r["torque"][knee]
        assert 0 < t["rms_nm"] <= 2.0 and t["rms_nm"] <= t["peak_nm"] <= 4.1 + 1e-6
    assert "steady" in out and "drive's limit" in out


def test_the_world_option_changes_the_world_and_bad_keys_are_one_line(tmp_path, capsys):
    path = tmp_path / "r.json"
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "2",
                     "--world", "slope_deg=3,latency_ms=8,kp_scale=0.8,friction=0.7",
                     "--sim-report", str(path)])
    out = capsys.readouterr().out
    assert code == 0 and not json.loads(path.read_text())["fell"]
    assert "world friction=0.7,slope_deg=3,kp_scale=0.8,latency_ms=8" in out
    for bad, says in (("slope=3", "unknown key 'slope'; valid: friction, torso_mass, slope_deg"),
                      ("slope_deg=45", "slope_deg=45 is out of range; valid: -20 .. 20"),
                      ("kp_scale=soft", "kp_scale='soft' is not a number"),
                      ("latency_ms", "'latency_ms' is not KEY=VALUE")):
        code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "2",
                         "--world", bad])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and f"--world: {says}" in err[0], err
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "2",
                     "--floor-friction", "0.6", "--world", "friction=0.7"])
    assert code == 2 and "friction is given by --floor-friction too" in capsys.readouterr().err


def test_the_paper_walk_does_not_keep_the_robot_up():
    """The reason the robot gait exists: the paper's walk, replayed on the simulated OP3,
    throws it on the floor within a couple of seconds (heel strike, rear foot on its toe, no
    weight shift)."""
    result = play(PlayRequest(mood="normal", gait="paper", sim=True, fast=True, cycles=2))
    r = result.sim_report
    assert r.fell and r.fell_at_s < 2.0 and r.forward_m < 0.5 * r.planned_m


@pytest.mark.parametrize("option", [["--sim-report", "r.json"], ["--video", "v.mp4"],
                                    ["--viewer"], ["--floor-friction", "0.6"],
                                    ["--world", "slope_deg=3"]])
def test_sim_options_need_sim(option, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["play", "--mood", "normal", "--dry-run", "--fast", "--cycles", "1",
                     *option])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "valid: with --sim" in err[0]


def test_a_video_other_than_mp4_or_gif_is_refused(capsys, tmp_path):
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "1",
                     "--video", str(tmp_path / "v.avi")])
    assert code == 2 and ".mp4 or .gif" in capsys.readouterr().err


@pytest.mark.slow  # a simulated walk rendered off-screen
def test_video_of_a_walk_has_its_frames(tmp_path):
    from biped.sim.video import VideoUnavailable, offscreen_gl

    try:
        offscreen_gl()
    except VideoUnavailable as err:
        pytest.skip(f"no off-screen GL here: {err}")
    import imageio.v3 as iio

    path = tmp_path / "walk.gif"
    result = play(PlayRequest(mood="normal", gait="paper", sim=True, fast=True, cycles=0.5,
                              video=path))
    frames = iio.imread(path, index=None)
    # 30 fps of simulated time from the first torque on: the ramps and the walk; Pillow merges
    # identical frames of a still scene, so at most that many
    st = result.stats
    seconds = st.frames / st.rate_hz
    # a GIF is recorded at 10 fps, 320 x 240 (each of its frames is stored whole)
    assert 0.5 * seconds * 10 <= len(frames) <= seconds * 10 + 2
    assert frames.shape[1:3] == (240, 320)
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]  # its temporary file renamed


def _needs_video():
    from biped.sim.video import VideoUnavailable, offscreen_gl

    try:
        offscreen_gl()
    except VideoUnavailable as err:
        pytest.skip(f"no off-screen GL here: {err}")


def test_a_video_that_cannot_be_written_is_refused_before_anything_moves(capsys):
    # /proc takes no new file, even from root
    code = cli.main(["play", "--mood", "normal", "--sim", "--fast", "--cycles", "1",
                     "--video", "/proc/walk.mp4"])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert lines[0].startswith("biped play: error: /proc/walk.mp4: --video: cannot write here")
    assert "frames:" not in captured.out and "gait:" not in captured.out


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="needs /dev/full")
def test_a_recorder_failing_mid_walk_stops_the_recording_not_the_walk(tmp_path, suffix):
    """The video's file is a full disk (a link to /dev/full): ffmpeg fails at its first
    frames (mp4), Pillow at the end (GIF).  The walk goes on to its end and exits 0; one
    warning says the recording stopped; no lost port, no ffmpeg command line, no video named."""
    import subprocess
    import sys
    from pathlib import Path

    _needs_video()
    link = tmp_path / f"full{suffix}"
    link.symlink_to("/dev/full")
    proc = subprocess.run([sys.executable, "-m", "biped", "play", "--mood", "normal", "--sim",
                           "--fast", "--cycles", "1", "--video", str(link)],
                          capture_output=True, text=True, timeout=300,
                          cwd=Path(__file__).resolve().parents[1])
    assert proc.returncode == 0, proc.stderr
    warned = [ln for ln in proc.stderr.splitlines() if "--video" in ln]
    assert len(warned) == 1 and "the recording stopped" in warned[0]
    assert "no video is written, the walk goes on" in warned[0]
    assert "port was lost" not in proc.stderr and "FFMPEG" not in proc.stderr.upper()
    assert "video:" not in proc.stdout and "ending: the cycles are done" in proc.stdout
    assert link.is_symlink() and __import__("os").readlink(link) == "/dev/full"
    assert sorted(p.name for p in tmp_path.iterdir()) == [link.name]


def test_a_fall_in_the_simulation_is_exit_6_and_the_summary_says_when(capsys):
    """The paper's walk fells the simulated OP3: exit 6 (FallError), one error line saying
    when, and the summary's sim lines say it too."""
    from biped.errors import FallError

    code = cli.main(["play", "--mood", "normal", "--gait", "paper", "--sim", "--fast",
                     "--cycles", "2"])
    captured = capsys.readouterr()
    assert code == 6 == FallError.exit_code
    err = captured.err.strip().splitlines()
    assert err[-1].startswith("biped play: error: the simulated robot fell ")
    assert " s into the " in err[-1] and "Traceback" not in captured.err
    fell = [ln for ln in captured.out.splitlines() if ln.startswith("sim: fell at ")]
    assert len(fell) == 1
    ending = captured.out.splitlines()[[ln.startswith("ending: ") for ln in
                                        captured.out.splitlines()].index(True)]
    assert "; the robot fell " in ending and " s into the " in ending
    # the error line and the summary name the same instant
    assert fell[0].split("fell at ")[1].split(" s")[0] == \
        err[-1].split("fell ")[1].split(" s")[0]


def test_a_walk_that_stays_up_exits_0():
    result = play(PlayRequest(mood="normal", sim=True, fast=True, cycles=2))
    assert not result.sim_report.fell and result.exit_code == 0 and result.error is None


@pytest.mark.skipif(not __import__("os").path.exists("/dev/full"), reason="needs /dev/full")
def test_an_mp4_recorder_failing_is_said_during_the_walk(tmp_path):
    import io

    _needs_video()
    link = tmp_path / "full.mp4"
    link.symlink_to("/dev/full")
    said_at = []

    def hook(player, stage, index):
        if player.warnings and not said_at:
            said_at.append((stage, player.stats.walk_frames))

    err = io.StringIO()
    result = play(PlayRequest(mood="normal", sim=True, fast=True, cycles=2, video=link),
                  out=io.StringIO(), err=err, on_frame=hook)
    assert result.exit_code == 0 and result.error is None
    assert said_at and said_at[0][0] in ("ramp_in", "walk")  # not after the end
    assert err.getvalue().count("the recording stopped") == 1
