"""``biped fit-mood``: the paper's keyframe values fitted to a recorded walk.

A walk biped synthesised from a known mood, written by ``biped dump`` as CSV or BVH, is
fitted back to that mood's values; noise moves them little; the fitted file passes
``biped moods --check``; bad recordings are one line and exit 2.
"""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from biped import cli
from biped.files.reading import read_recording
from biped.synthesis import skeleton
from biped.synthesis.fit import fit_mood
from biped.synthesis.fit import shift_mood as fit_mood_shift
from biped.synthesis.keyframes import solve_keyframes
from biped.synthesis.mood import load_mood, mood_names
from biped.synthesis.proportions import load_proportions

HUMAN = load_proportions("human")
# every dof the fit decides: legs, pelvis, torso and head (the arms are the base's)
FITTED = [j for j, d in enumerate(skeleton.DOFS)
          if not any(part in d for part in ("arm", "forearm", "hand", "clavicle"))]


def _keyframes(mood) -> np.ndarray:
    """The mood's 8 keyframe poses on the human body, every rule's value derived."""
    ks = solve_keyframes(load_mood(mood), HUMAN, arms=False)
    assert not ks.breaches
    return ks.values[:, FITTED]


def _dump(tmp_path, mood: str, fmt: str, cycles: int = 1, frames: int = 32):
    out = tmp_path / f"{mood}.{fmt}"
    assert cli.main(["dump", "--mood", mood, "--format", fmt, "--cycles", str(cycles),
                     "--frames-per-cycle", str(frames), "--out", str(out)]) == 0
    return out


def _fit_file(tmp_path, recording, capsys, *extra: str):
    out = tmp_path / "fitted.yaml"
    capsys.readouterr()  # not what dump said
    code = cli.main(["fit-mood", str(recording), "--out", str(out), *extra])
    captured = capsys.readouterr()
    return code, out, captured


@pytest.mark.parametrize("mood", mood_names())
def test_a_dumped_csv_is_fitted_back_to_its_mood(tmp_path, capsys, mood):
    code, out, _ = _fit_file(tmp_path, _dump(tmp_path, mood, "csv"), capsys)
    assert code == 0
    got, want = _keyframes(str(out)), _keyframes(mood)
    assert np.abs(got - want).max() <= 0.5
    assert load_mood(str(out)).cycle_s == pytest.approx(load_mood(mood).cycle_s, abs=1e-3)


@pytest.mark.parametrize("mood", ["tired", "brisk"])
def test_a_dumped_bvh_is_fitted_back_to_its_mood(tmp_path, capsys, mood):
    # three cycles: the first and the last strike cut one whole cycle out of the middle
    code, out, _ = _fit_file(tmp_path, _dump(tmp_path, mood, "bvh", cycles=3), capsys)
    assert code == 0
    assert np.abs(_keyframes(str(out)) - _keyframes(mood)).max() <= 0.5
    assert load_mood(str(out)).cycle_s == pytest.approx(load_mood(mood).cycle_s, abs=1e-3)


def test_a_smooth_walk_is_fitted_back_with_smooth_interpolation(tmp_path, capsys):
    rec = tmp_path / "sad.csv"
    assert cli.main(["dump", "--mood", "sad", "--interp", "smooth", "--out", str(rec)]) == 0
    code, out, _ = _fit_file(tmp_path, rec, capsys, "--interp", "smooth")
    assert code == 0
    assert np.abs(_keyframes(str(out)) - _keyframes("sad")).max() <= 0.5
    assert "--interp smooth" in out.read_text()


def _noisy(tmp_path, mood: str, sigma: float, seed: int = 1):
    """A dumped CSV of three cycles with Gaussian noise of ``sigma`` deg on every angle."""
    src = _dump(tmp_path, mood, "csv", cycles=3)
    rows = list(csv.reader(src.open()))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    deg = [i for i, h in enumerate(header) if h.endswith(".deg")]
    body[:, deg] += np.random.default_rng(seed).normal(0.0, sigma, (len(body), len(deg)))
    noisy = tmp_path / f"{mood}-noisy.csv"
    np.savetxt(noisy, body, delimiter=",", header=",".join(header), comments="", fmt="%.6f")
    return noisy


@pytest.mark.parametrize("mood", ["normal", "tired", "bored"])
def test_a_recording_with_1_deg_of_noise_is_fitted_within_2_deg(tmp_path, capsys, mood):
    code, out, _ = _fit_file(tmp_path, _noisy(tmp_path, mood, 1.0), capsys)
    assert code == 0
    assert np.abs(_keyframes(str(out)) - _keyframes(mood)).max() <= 2.0


def test_the_fitted_file_says_how_well_each_joint_fits_and_passes_moods_check(tmp_path, capsys):
    code, out, captured = _fit_file(tmp_path, _noisy(tmp_path, "tired", 1.0), capsys)
    assert code == 0
    text = out.read_text()
    for joint in ("hip (thigh.x)", "knee (shin.x)", "ankle (heel.x)", "pelvis.y", "pelvis.z"):
        line = next(ln for ln in text.splitlines() if joint in ln)
        assert line.startswith("#") and " RMS " in line and " r " in line
        # what is left is the 1 deg of noise
        assert 0.7 < float(line.split("RMS")[1].split()[0]) < 1.3
        if "pelvis" not in joint:  # the pelvis moves +-2 deg: 1 deg of noise lowers its r
            assert float(line.split(" r ")[1].split()[0]) > 0.9
    assert "hip (thigh.x)" in captured.out
    assert cli.main(["moods", "--check", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    assert lines and all(" walks: " in ln or " walks at " in ln or " plays: " in ln
                         for ln in lines)


def test_a_partial_recording_keeps_the_base_for_what_it_lacks(tmp_path, capsys):
    src = _dump(tmp_path, "tired", "csv")
    rows = list(csv.reader(src.open()))
    keep = [rows[0].index(c) for c in ("phase", "right_shin.x.deg", "left_shin.x.deg")]
    part = tmp_path / "knees.csv"
    part.write_text("\n".join(",".join(r[i] for i in keep) for r in rows) + "\n")
    code, out, _ = _fit_file(tmp_path, part, capsys)
    assert code == 0
    fitted, tired, normal = (load_mood(str(out)), load_mood("tired"), load_mood("normal"))
    assert fitted.pelvis_y == normal.pelvis_y and fitted.posture == normal.posture
    assert fitted.cycle_s == normal.cycle_s  # no times in the file
    assert np.allclose(fitted.airborne["shin.x"], tired.airborne["shin.x"], atol=0.5)


def _one_error_line(captured, *words: str) -> None:
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err
    assert lines[0].startswith("biped fit-mood: error: ")
    for w in words:
        assert w in lines[0]


def test_a_recording_shorter_than_a_cycle_is_refused(tmp_path, capsys):
    src = _dump(tmp_path, "normal", "csv")
    lines = src.read_text().splitlines()
    short = tmp_path / "short.csv"
    short.write_text("\n".join(lines[:13]) + "\n")  # 12 of 32 samples: up to phase 0.34
    code, out, captured = _fit_file(tmp_path, short, capsys)
    assert code == 2 and not out.exists()
    _one_error_line(captured, str(short), "too short", "one gait cycle or more")


def test_a_walk_without_heel_strikes_is_refused(tmp_path, capsys):
    # a BVH of a figure that stands still: every frame the first of the dumped walk
    src = _dump(tmp_path, "normal", "bvh", cycles=3)
    head, motion = src.read_text().split("MOTION\n")
    frames = motion.splitlines()
    still = tmp_path / "still.bvh"
    still.write_text(head + "MOTION\n" + "\n".join(frames[:2] + [frames[2]] * 96) + "\n")
    code, out, captured = _fit_file(tmp_path, still, capsys)
    assert code == 2 and not out.exists()
    _one_error_line(captured, str(still), "no heel strike found")


def test_an_unknown_column_is_refused(tmp_path, capsys):
    bad = tmp_path / "lab.csv"
    bad.write_text("phase,right_knee.deg\n0.0,5\n0.5,10\n")
    code, out, captured = _fit_file(tmp_path, bad, capsys)
    assert code == 2 and not out.exists()
    _one_error_line(captured, f"{bad}:1", "unknown column 'right_knee.deg'", "valid:")


def test_a_bvh_without_legs_is_refused(tmp_path, capsys):
    bad = tmp_path / "arm.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition "
                   "Zposition\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\n"
                   "Frame Time: 0.01\n0 0 0\n0 0 1\n")
    code, out, captured = _fit_file(tmp_path, bad, capsys)
    assert code == 2 and not out.exists()
    _one_error_line(captured, str(bad), "no joint for the right hip")


def test_an_existing_mood_file_is_left_whole_when_the_recording_is_bad(tmp_path, capsys):
    out = tmp_path / "fitted.yaml"
    out.write_text("base: normal\n")
    bad = tmp_path / "lab.csv"
    bad.write_text("phase,right_shin.x.deg\n0.0,abc\n")
    code, _, captured = _fit_file(tmp_path, bad, capsys)
    assert code == 2 and out.read_text() == "base: normal\n"
    _one_error_line(captured, f"{bad}:2", "'abc' is not a number")


def test_the_gait_lab_form_reads_phase_and_times(tmp_path):
    src = _dump(tmp_path, "brisk", "csv", cycles=2)
    rec = read_recording(src)
    assert rec.cycle_s == pytest.approx(load_mood("brisk").cycle_s, abs=1e-6)
    assert rec.cycles == pytest.approx(2.0)
    fit = fit_mood(rec, load_mood("normal"))
    assert all(j.rms < 0.05 for j in fit.joints)


def test_a_mood_shifted_by_an_unchanged_base_is_itself():
    tired = load_mood("tired")
    fit = fit_mood_shift(tired, load_mood("normal"), load_mood("normal"))
    assert np.abs(_keyframes(fit.mood) - _keyframes(tired)).max() <= 0.05
    assert fit.mood.posture == tired.posture and fit.mood.hands == tired.hands
    assert fit.mood.cycle_s == tired.cycle_s and fit.mood.double_support == tired.double_support


def test_a_mood_keeps_its_difference_from_a_moved_base():
    # normal with a higher knee in swing and more hip sway: tired moves by just as much
    from dataclasses import replace

    normal, tired = load_mood("normal"), load_mood("tired")
    shin = list(normal.airborne["shin.x"])
    shin[2] += 3.0
    moved = replace(normal, airborne={**normal.airborne, "shin.x": tuple(shin)},
                    pelvis_y=tuple(v * 1.5 for v in normal.pelvis_y))
    fit = fit_mood_shift(tired, normal, moved)
    assert fit.mood.airborne["shin.x"][2] == pytest.approx(tired.airborne["shin.x"][2] + 3.0,
                                                           abs=0.06)
    want_y = [t + 0.5 * n for t, n in zip(tired.pelvis_y, normal.pelvis_y)]
    assert np.allclose(fit.mood.pelvis_y, want_y, atol=0.06)
    for leg in ("support", "airborne"):
        for dof in ("thigh.x", "heel.x"):
            assert np.allclose([v for v in fit.mood.leg(leg)[dof] if v is not None],
                               [v for v in tired.leg(leg)[dof] if v is not None], atol=0.06)


# A mocap library's names for biped's joints (Mixamo's prefix on the legs).
_MOCAP_NAMES = {"pelvis": "Hips", "abdomen": "Spine", "chest": "Spine1", "neck": "Neck",
                "head": "Head", "right_thigh": "mixamorig:RightUpLeg",
                "right_shin": "mixamorig:RightLeg", "right_heel": "mixamorig:RightFoot",
                "right_toe": "mixamorig:RightToeBase", "left_thigh": "mixamorig:LeftUpLeg",
                "left_shin": "mixamorig:LeftLeg", "left_heel": "mixamorig:LeftFoot",
                "left_toe": "mixamorig:LeftToeBase"}


def _rot(axis: int, deg: np.ndarray) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i], out[..., i, j], out[..., j, i], out[..., j, j] = c, -s, s, c
    return out


def _as_another_rig(text: str) -> str:
    """biped's BVH as a mocap library would write the same motion: its joint names,
    centimetres, every rotation as ``Xrotation Yrotation Zrotation`` (Rx Ry Rz)."""
    head, motion = text.split("MOTION\n")
    for ours, theirs in _MOCAP_NAMES.items():
        head = re.sub(rf"\b(ROOT|JOINT) {ours}\n", rf"\1 {theirs}\n", head)
    head = re.sub(r"OFFSET (\S+) (\S+) (\S+)",
                  lambda m: "OFFSET " + " ".join(f"{100 * float(v):.4f}" for v in m.groups()),
                  head)
    head = head.replace("Zrotation Xrotation Yrotation", "Xrotation Yrotation Zrotation")
    lines = motion.splitlines()
    values = np.array([ln.split() for ln in lines[2:]], dtype=float)
    out = values.copy()
    out[:, :3] *= 100.0
    for k in range(3, values.shape[1], 3):
        z, x, y = values[:, k], values[:, k + 1], values[:, k + 2]
        R = _rot(2, z) @ _rot(0, x) @ _rot(1, y)
        # R = Rx(a) Ry(b) Rz(c)
        out[:, k + 1] = np.degrees(np.arcsin(np.clip(R[:, 0, 2], -1, 1)))
        out[:, k] = np.degrees(np.arctan2(-R[:, 1, 2], R[:, 2, 2]))
        out[:, k + 2] = np.degrees(np.arctan2(-R[:, 0, 1], R[:, 0, 0]))
    body = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in out)
    return head + "MOTION\n" + "\n".join(lines[:2]) + "\n" + body + "\n"


def test_a_bvh_from_another_rig_reads_the_same_angles(tmp_path):
    ours = _dump(tmp_path, "tired", "bvh", cycles=3)
    theirs = tmp_path / "mocap.bvh"
    theirs.write_text(_as_another_rig(ours.read_text()))
    a, b = read_recording(ours), read_recording(theirs)
    assert np.array_equal(a.phase, b.phase) and a.cycle_s == pytest.approx(b.cycle_s)
    assert set(a.curves) == set(b.curves)
    for dof in a.curves:
        assert np.abs(a.curves[dof] - b.curves[dof]).max() < 1e-3, dof


def test_a_csv_with_times_but_no_phase_is_cut_at_its_heel_strikes(tmp_path, capsys):
    src = _dump(tmp_path, "sad", "csv", cycles=3)
    rows = list(csv.reader(src.open()))
    keep = [i for i, h in enumerate(rows[0]) if h not in ("phase", "cycle")]
    timed = tmp_path / "timed.csv"
    timed.write_text("\n".join(",".join(r[i] for i in keep) for r in rows) + "\n")
    rec = read_recording(timed)
    # strikes at frames 32 and 64 (the one at frame 0 has no frame before it to show the
    # swing ending): one whole cycle
    assert rec.cycles == 1 and len(rec.phase) == 32 and rec.cycle_s == pytest.approx(load_mood("sad").cycle_s, abs=1e-6)
    code, out, _ = _fit_file(tmp_path, timed, capsys)
    assert code == 0
    assert np.abs(_keyframes(str(out)) - _keyframes("sad")).max() <= 0.5
