"""BVH export: parsed back by the independent reader in tests/bvh_reader.py, and checked
with that reader's own forward kinematics (feet on the ground, support foot still)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bvh_reader
from biped.synthesis import skeleton
from biped.errors import UsageError
from biped.viz.bvh import write_bvh
from biped.synthesis.walk import build_walk

RATE = 60.0
CYCLES = 2.0
MM = 1e-3


def to_world(v: np.ndarray) -> np.ndarray:
    """BVH axes (X right, Y up, Z backward) -> the project's world (x forward, y left, z up)."""
    return np.stack([-v[..., 2], -v[..., 0], v[..., 1]], axis=-1)


def to_bvh(v: np.ndarray) -> np.ndarray:
    return np.stack([-v[..., 1], v[..., 2], -v[..., 0]], axis=-1)


@pytest.fixture(scope="module")
def walk():
    return build_walk("normal")


@pytest.fixture(scope="module")
def frames(walk):
    chunks = list(walk.sample_rate(RATE, cycles=CYCLES))
    fields = ("time_s", "angles", "pelvis_pos", "contact", "foot_points")
    return {f: np.concatenate([np.asarray(getattr(c, f)) for c in chunks]) for f in fields}


@pytest.fixture(scope="module")
def parsed(walk, tmp_path_factory):
    path = tmp_path_factory.mktemp("bvh") / "normal.bvh"
    n = write_bvh(walk, path, cycles=CYCLES, rate_hz=RATE)
    bvh = bvh_reader.read(path)
    assert n == bvh.frame_count
    return bvh


@pytest.fixture(scope="module")
def world(parsed):
    pos, rot = parsed.world()
    return pos, rot


def foot_points_from_bvh(parsed, world, proportions) -> np.ndarray:
    """(N, 4, 3) world [left_heel, left_toe, right_heel, right_toe] from the parsed file:
    the heel back is the heel joint's frame applied to its rest offset from the ankle
    (heel_back behind, ankle_height below, by the proportions' definitions); the toe tip is
    the toe's End Site."""
    pos, rot = world
    rest_heel_back = to_bvh(np.array([-proportions.heel_back, 0.0, -proportions.ankle_height]))
    out = []
    for side in ("left", "right"):
        h = parsed.index(f"{side}_heel")
        heel_back = pos[:, h] + rot[:, h] @ rest_heel_back
        tip = pos[:, parsed.index(f"{side}_toe_end")]
        out += [heel_back, tip]
    return to_world(np.stack(out, axis=1))


def test_reader_follows_bvh_rotation_order():
    # the reader's own semantics on a hand-made file: Zrotation Xrotation Yrotation is Rz·Rx·Ry
    text = """HIERARCHY
ROOT a
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT b
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 90 90 0 0 0 0
0 0 0 0 0 0 90 0 0
"""
    bvh = bvh_reader.parse(text)
    pos, _ = bvh.world()
    assert bvh.frame_count == 2 and bvh.frame_time == 0.5
    np.testing.assert_allclose(pos[0, 0], [1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(pos[0, 1], [1, 2, 4], atol=1e-12)  # Rz(Rx(0,1,0)) = (0,0,1)
    np.testing.assert_allclose(pos[1, 2], [0, 2, 0], atol=1e-12)  # Rz(90)·(1,0,0) = (0,1,0)


def test_hierarchy_is_the_21_objects_with_their_parents(parsed):
    joints = parsed.joints
    assert len(joints) == 21
    names = [j.name for j in joints]
    assert sorted(names) == sorted(skeleton.OBJECTS)
    for j in joints:
        parent = skeleton.PARENT[j.name]
        assert (parsed.nodes[j.parent].name if j.parent >= 0 else None) == parent
    root = joints[0]
    assert root.name == "pelvis" and root.parent == -1
    assert root.channels == ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]
    for j in joints[1:]:
        assert j.channels == ["Zrotation", "Xrotation", "Yrotation"], j.name
    ends = sorted(parsed.nodes[n.parent].name for n in parsed.nodes if n.is_end)
    assert ends == sorted(["head", "right_hand", "left_hand", "right_toe", "left_toe"])


def test_frames_and_frame_time_match_the_walk(parsed, frames):
    assert parsed.frame_count == len(frames["time_s"]) == parsed.motion.shape[0]
    assert parsed.frame_count > 10
    assert parsed.frame_time == pytest.approx(1.0 / RATE, rel=1e-8)
    assert parsed.motion.shape[1] == 6 + 3 * 20


def test_offsets_are_the_rest_pose_in_y_up_metres(parsed, walk):
    from biped.synthesis import kinematics

    rest = np.asarray(kinematics.rest_offsets(walk.proportions), float)
    for i, obj in enumerate(skeleton.OBJECTS[1:], start=1):
        node = parsed.nodes[parsed.index(obj)]
        np.testing.assert_allclose(node.offset, to_bvh(rest[i]), atol=1e-6, err_msg=obj)
    np.testing.assert_array_equal(parsed.nodes[parsed.index("pelvis")].offset, [0, 0, 0])
    # rest pose, by the reader: upright, head above pelvis above feet, sole at Y = 0
    still = bvh_reader.BvhFile(parsed.nodes, 1, 1.0, np.zeros((1, parsed.motion.shape[1])))
    pos, _ = still.world()
    height = rest[0, 2]
    pos[:, :, 1] += height  # lift the root to its rest height
    assert pos[0, parsed.index("head_end"), 1] > pos[0, parsed.index("pelvis"), 1] > pos[0, parsed.index("left_heel"), 1]
    for side in ("left", "right"):
        assert pos[0, parsed.index(f"{side}_toe_end"), 1] == pytest.approx(0.0, abs=1e-6)


def test_knees_and_elbows_turn_about_x_only(parsed):
    for obj in ("right_shin", "left_shin", "right_forearm", "left_forearm"):
        node = parsed.nodes[parsed.index(obj)]
        z, x, y = (parsed.motion[:, node.channel_start + k] for k in range(3))
        assert np.all(z == 0.0) and np.all(y == 0.0), obj
        assert np.ptp(x) > 1.0 or obj.endswith("forearm"), obj  # knees do bend


def test_parsed_pose_equals_the_walks_kinematics(parsed, world, walk, frames):
    from biped.synthesis import kinematics

    want, _ = kinematics.forward(frames["angles"], frames["pelvis_pos"], walk.proportions)
    pos, _ = world
    got = to_world(pos[:, [parsed.index(o) for o in skeleton.OBJECTS]])
    np.testing.assert_allclose(got, np.asarray(want), atol=1e-5)
    feet = foot_points_from_bvh(parsed, world, walk.proportions)
    np.testing.assert_allclose(feet, frames["foot_points"], atol=MM)


def test_lowest_foot_point_is_on_the_ground_in_every_frame(parsed, world, walk):
    feet = foot_points_from_bvh(parsed, world, walk.proportions)
    lowest = feet[:, :, 2].min(axis=1)
    assert np.all(np.abs(lowest) <= MM), f"worst {np.abs(lowest).max() * 1000:.3f} mm"


def test_support_foot_does_not_slide(parsed, world, walk, frames):
    feet = foot_points_from_bvh(parsed, world, walk.proportions)
    contact = frames["contact"]
    checked = 0
    for s in (0, 1):  # left, right
        pts = feet[:, 2 * s:2 * s + 2]
        on = np.abs(pts[:, :, 2]) <= MM
        assert np.all(on[contact[:, s]].any(axis=1)), "a foot in contact touches the ground"
        both = contact[:-1, s] & contact[1:, s]
        for p in (0, 1):  # heel back, toe tip: a point on the ground in two frames stays put
            keep = both & on[:-1, p] & on[1:, p]
            step = np.linalg.norm(pts[1:, p, :2] - pts[:-1, p, :2], axis=1)[keep]
            assert np.all(step <= MM), f"slides {step.max() * 1000:.3f} mm"
            checked += int(keep.sum())
    assert checked > 0.3 * len(contact)


def test_walks_forward_along_minus_z_upright(parsed, world, walk, frames):
    pos, _ = world
    root = pos[:, 0]
    # the root motion is in the file: the pelvis travels towards -Z, about speed x time
    travelled = -(root[-1, 2] - root[0, 2])
    span = (parsed.frame_count - 1) * parsed.frame_time
    assert 0.8 * walk.speed_mps * span < travelled < 1.2 * walk.speed_mps * span + 0.2
    np.testing.assert_allclose(to_world(root), frames["pelvis_pos"], atol=1e-6)
    # upright: head top above the pelvis above the ankles, in every frame
    head = pos[:, parsed.index("head_end"), 1]
    ankles = np.maximum(pos[:, parsed.index("left_heel"), 1], pos[:, parsed.index("right_heel"), 1])
    assert np.all(head > root[:, 1] + 0.3) and np.all(root[:, 1] > ankles + 0.3)


def test_write_is_all_or_nothing(walk, tmp_path):
    path = tmp_path / "keep.bvh"
    path.write_text("old")

    class Failing:
        proportions = walk.proportions

        def sample_rate(self, rate_hz, *, cycles=None, duration_s=None, chunk=65536):
            yield next(iter(walk.sample_rate(rate_hz, cycles=0.25)))
            raise RuntimeError("interrupted half way")

    with pytest.raises(RuntimeError):
        write_bvh(Failing(), path, cycles=1, rate_hz=RATE)
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.bvh"]
    with pytest.raises(UsageError):
        write_bvh(walk, tmp_path / "no" / "such" / "dir.bvh", cycles=1, rate_hz=RATE)
    with pytest.raises(UsageError):
        write_bvh(walk, path, cycles=1, rate_hz=0)
    with pytest.raises(UsageError):
        write_bvh(walk, path, cycles=-1, rate_hz=RATE)


def test_biped_dump_format_bvh_writes_the_walk(tmp_path, capsys):
    from biped.cli import main

    out = tmp_path / "t.bvh"
    assert main(["dump", "--format", "bvh", "--mood", "normal", "--rate", "25",
                 "--out", str(out)]) == 0
    bvh = bvh_reader.read(out)
    assert bvh.frame_time == pytest.approx(0.04)
    walk = build_walk("normal")
    assert bvh.frame_count == sum(len(c.time_s) for c in walk.sample_rate(25.0, cycles=1))
    capsys.readouterr()
    # without --out the same text goes to standard output; a duration instead of cycles
    assert main(["dump", "--format", "bvh", "--mood", "normal", "--rate", "25"]) == 0
    assert capsys.readouterr().out == out.read_text()
    assert main(["dump", "--format", "bvh", "--mood", "normal", "--rate", "10",
                 "--duration", "0.55"]) == 0
    assert bvh_reader.parse(capsys.readouterr().out).frame_count == 6  # t = 0, 0.1, ..., 0.5
    assert main(["dump", "--format", "bvh", "--out", str(tmp_path / "no" / "x.bvh")]) == 2
    assert main(["dump", "--format", "bvh", "--rate", "-1", "--out", str(out)]) == 2
    assert bvh_reader.read(out).frame_count == bvh.frame_count  # the failed runs kept it


@settings(max_examples=100, deadline=None)
@given(st.floats(-179.0, 179.0), st.floats(-89.0, 89.0), st.floats(-179.0, 179.0))
def test_zxy_angles_invert_the_readers_rotation_order(z, x, y):
    from biped.viz.bvh import zxy_angles

    r = (bvh_reader._axis_rotation("Z", np.radians(z)) @ bvh_reader._axis_rotation("X", np.radians(x))
         @ bvh_reader._axis_rotation("Y", np.radians(y)))
    np.testing.assert_allclose(zxy_angles(r), [z, x, y], atol=1e-7)


def test_dump_writer_fits_the_dump_commands_writers(tmp_path, capsys):
    from biped.viz.bvh import dump_writer

    walk = build_walk("normal")
    out = tmp_path / "w.bvh"
    assert dump_writer(argparse.Namespace(out=str(out)), walk, 20.0, 2.0, None) == 0
    bvh = bvh_reader.read(out)
    assert bvh.frame_count == walk.frame_count(20.0, cycles=2.0)
    assert bvh.frame_time == pytest.approx(0.05)
    capsys.readouterr()
    assert dump_writer(argparse.Namespace(out=None), walk, 20.0, None, 0.5) == 0
    assert bvh_reader.parse(capsys.readouterr().out).frame_count == 10
