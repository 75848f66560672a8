"""SimWorld: the OP3 standing, folding with torque off, the world's options, video frames."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from biped.errors import UsageError

try:
    import mujoco  # noqa: F401
    HAVE_MUJOCO = True
except ImportError:
    HAVE_MUJOCO = False
needs_mujoco = pytest.mark.skipif(not HAVE_MUJOCO,
                                  reason="MuJoCo is not installed (pip install 'biped[sim]')")
REPO = Path(__file__).resolve().parents[1]

D = math.radians
# A slight crouch, soles flat (ankle = knee - hip), arms hanging: at every joint 0 the OP3's
# arms are stretched out sideways; about its -x axes an arm hangs at r -90 / l +90 deg.
CROUCH = dict(r_hip_pitch=D(15), r_knee=D(-30), r_ank_pitch=D(-15),
              l_hip_pitch=D(-15), l_knee=D(30), l_ank_pitch=D(15),
              r_sho_roll=D(-90), l_sho_roll=D(90))
TICK = 0.008   # the ROBOTIS framework's control period


def hold(world, seconds: float) -> np.ndarray:
    """Step ``seconds`` in control ticks holding the targets; (height, tilt) per tick."""
    t0, out = world.time, []
    for k in range(1, round(seconds / TICK) + 1):
        world.step_to(t0 + k * TICK)
        out.append((world.torso_position()[2], world.torso_tilt()))
    return np.array(out)


def test_missing_mujoco_is_one_line_exit_2():
    # A child process in which `import mujoco` fails, whether or not it is installed here.
    code = ("import sys; sys.modules['mujoco'] = None\n"
            "from biped.sim import require_mujoco, SimUnavailable\n"
            "try:\n    require_mujoco()\n"
            "except SimUnavailable as e:\n    print(e.exit_code, '|', e)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out.startswith("2 | ")
    assert "pip install 'biped[sim]'" in out and "\n" not in out


def test_importing_biped_sim_does_not_import_mujoco():
    code = "import sys, biped.sim; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == "False"


@pytest.fixture
def world():
    from biped.sim.world import SimWorld
    return SimWorld(CROUCH)


@needs_mujoco
def test_placed_with_lowest_sole_point_on_the_floor():
    from biped.sim.world import SimWorld
    w = SimWorld(CROUCH, settle=0.0)
    assert w.sole_corners()[:, 2].min() == pytest.approx(0.0, abs=1e-9)
    assert w.time == 0.0
    # Standing height from the kinematics: hip 0.0285 + leg 0.22015 cos 15 deg + 0.0305.
    expected = 0.0285 + (0.11015 + 0.110) * math.cos(D(15)) + 0.0305
    assert w.standing_height == pytest.approx(expected, abs=1e-6)


@needs_mujoco
def test_stands_5_s_in_a_crouch_with_torque_on(world):
    assert world.time == 0.0
    h0 = world.standing_height
    assert 0.26 < h0 < 0.272            # crouched, below the 0.279 of straight legs
    trace = hold(world, 5.0)
    assert world.time == pytest.approx(5.0, abs=world.timestep)
    assert trace[:, 0].min() > 0.98 * h0 and trace[:, 0].max() < 1.01 * h0
    assert np.degrees(trace[:, 1]).max() < 5.0
    assert not world.fallen()
    assert world.floor_contacts() == {"l_sole", "l_sole_wide", "r_sole", "r_sole_wide"}
    # The servos hold their targets within a couple of degrees under the robot's weight ...
    err = np.degrees(np.abs(world.joint_positions() - world.targets()))
    assert err.max() < 3.0
    # ... and the knees carry the most torque, within the XM430's 4.1 N*m.
    torque = np.abs(world.actuator_torques())
    knees = [world.joint_names.index(n) for n in ("r_knee", "l_knee")]
    assert torque.argmax() in knees and torque.max() < 4.1
    assert np.abs(world.joint_velocities()).max() < 0.05


@needs_mujoco
def test_stands_at_home_pose_on_its_soles():
    from biped.sim.world import SimWorld
    w = SimWorld()                      # every joint 0: legs straight, arms out sideways
    assert w.standing_height == pytest.approx(0.279, abs=0.001)
    trace = hold(w, 2.0)
    assert trace[:, 0].min() > 0.99 * w.standing_height
    assert np.degrees(trace[:, 1]).max() < 3.0
    assert w.floor_contacts() == {"l_sole", "l_sole_wide", "r_sole", "r_sole_wide"}


@needs_mujoco
def test_folds_within_2_s_with_torque_off(world):
    world.set_torque_enabled(np.ones(len(world.joint_names), dtype=bool), False)
    trace = hold(world, 2.0)
    assert trace[:, 0].min() < 0.5 * world.standing_height
    assert world.fallen()
    assert np.allclose(world.actuator_torques(), 0.0)
    assert not world.torque_enabled().any()


@needs_mujoco
def test_torque_off_on_one_servo_and_back(world):
    knee = world.joint_names.index("l_knee")
    world.set_torque_enabled(knee, False)
    hold(world, 0.5)
    torques = world.actuator_torques()
    assert torques[knee] == 0.0 and abs(torques[world.joint_names.index("r_knee")]) > 0.2
    # The unpowered knee gives way under the robot's weight.
    assert world.joint_positions()[knee] > CROUCH["l_knee"] + D(5)
    world.set_torque_enabled(knee, True)
    hold(world, 0.1)
    assert abs(world.actuator_torques()[knee]) > 0.2


@needs_mujoco
def test_force_limit_caps_the_torque(world):
    knees = [world.joint_names.index(n) for n in ("r_knee", "l_knee")]
    for i in knees:
        world.set_force_limit(i, 0.2)
    hold(world, 0.3)
    assert np.abs(world.actuator_torques()[knees]).max() <= 0.2 + 1e-9
    assert np.allclose(world.force_limits()[knees], 0.2)
    # Knees too weak to hold the crouch: they bend further.
    assert abs(world.joint_positions()[knees[1]]) > abs(CROUCH["l_knee"]) + D(5)


@needs_mujoco
def test_floor_friction_option_sets_every_floor_contact():
    from biped.sim.world import SimWorld
    for mu in (1.0, 0.6):
        w = SimWorld(CROUCH, floor_friction=mu)
        floor = w.model.geom("floor").id
        assert w.model.geom_friction[floor][0] == mu
        w.step_to(0.05)
        on_floor = [c for c in w.data.contact[:w.data.ncon] if floor in c.geom]
        assert len(on_floor) >= 8
        assert all(c.friction[0] == pytest.approx(mu) for c in on_floor)


@needs_mujoco
def test_torso_mass_option_scales_mass_and_inertia_and_loads_the_knees():
    from biped.sim.world import SimWorld
    plain, heavy = SimWorld(CROUCH), SimWorld(CROUCH, torso_mass_scale=1.15)
    b = plain.model.body("body_link").id
    assert heavy.model.body_mass[b] == pytest.approx(1.15 * plain.model.body_mass[b])
    assert np.allclose(heavy.model.body_inertia[b], 1.15 * plain.model.body_inertia[b])
    others = np.arange(plain.model.nbody) != b
    assert np.array_equal(heavy.model.body_mass[others], plain.model.body_mass[others])
    knee = plain.joint_names.index("l_knee")
    for w in (plain, heavy):
        hold(w, 0.5)
    ratio = abs(heavy.actuator_torques()[knee]) / abs(plain.actuator_torques()[knee])
    assert 1.05 < ratio < 1.25


@needs_mujoco
def test_step_to_lands_within_one_step():
    from biped.sim.world import SimWorld
    w = SimWorld(settle=0.0)
    assert w.step_to(0.0205) == 11
    assert 0.0205 <= w.time < 0.0205 + w.timestep
    assert w.step_to(0.01) == 0 and w.time == pytest.approx(0.022)


@needs_mujoco
def test_fallen_rule_height_and_tilt(world):
    import mujoco
    h0, a = world.standing_height, world._root_qadr
    qpos = world.data.qpos

    def tilt_to(deg: float) -> None:
        qpos[a + 3:a + 7] = (math.cos(D(deg) / 2), math.sin(D(deg) / 2), 0, 0)
        mujoco.mj_kinematics(world.model, world.data)

    tilt_to(44.0)
    assert world.torso_tilt() == pytest.approx(D(44.0)) and not world.fallen()
    tilt_to(46.0)
    assert world.fallen()
    tilt_to(0.0)
    qpos[a + 2] = 0.61 * h0
    assert not world.fallen()
    qpos[a + 2] = 0.59 * h0
    assert world.fallen()


@needs_mujoco
def test_torso_yaw(world):
    a = world._root_qadr
    world.data.qpos[a + 3:a + 7] = (math.cos(D(30) / 2), 0, 0, math.sin(D(30) / 2))
    assert world.torso_yaw() == pytest.approx(D(30))
    assert world.torso_tilt() == pytest.approx(0.0, abs=1e-7)


@needs_mujoco
@pytest.mark.parametrize("bad", [
    dict(pose={"l_kne": 0.1}),
    dict(pose={"l_knee": float("nan")}),
    dict(floor_friction=0.0),
    dict(torso_mass_scale=-1.0),
    dict(timestep=float("inf")),
])
def test_bad_options_are_one_line_usage_errors(bad):
    from biped.sim.world import SimWorld
    with pytest.raises(UsageError) as err:
        SimWorld(**bad)
    assert "\n" not in str(err.value)


@needs_mujoco
def test_bad_targets_and_indices(world):
    with pytest.raises(UsageError, match="targets"):
        world.set_targets(np.zeros(19))
    with pytest.raises(UsageError, match="actuator"):
        world.set_force_limit(20, 1.0)
    with pytest.raises(UsageError, match="force_limit"):
        world.set_force_limit(0, -1.0)
    with pytest.raises(UsageError, match="actuator"):
        world.set_torque_enabled(np.ones(3, dtype=bool), False)


# --- video -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gl():
    if not HAVE_MUJOCO:
        pytest.skip("MuJoCo is not installed (pip install 'biped[sim]')")
    from biped.sim.video import VideoUnavailable, offscreen_gl
    try:
        return offscreen_gl()
    except VideoUnavailable as err:
        pytest.skip(str(err))


def count_frames(path: Path) -> int:
    if path.suffix == ".gif":
        from PIL import Image
        with Image.open(path) as im:
            return im.n_frames
    import imageio.v2 as imageio
    with imageio.get_reader(str(path), format="FFMPEG") as reader:
        return reader.count_frames()


@needs_mujoco
@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_video_has_one_frame_per_1_over_fps_of_sim_time(gl, tmp_path, suffix):
    from biped.sim.video import VideoRecorder, VideoUnavailable
    from biped.sim.world import SimWorld
    path = tmp_path / f"fall{suffix}"
    w = SimWorld(CROUCH)
    w.set_torque_enabled(np.ones(len(w.joint_names), dtype=bool), False)  # every frame moves
    try:
        video = VideoRecorder(w, path, fps=20, width=320, height=240)
    except VideoUnavailable as err:
        pytest.skip(str(err))
    with video:
        for k in range(1, 61):   # 0.48 s in 8 ms ticks: frames at 0, 0.05 .. 0.45 s
            video.step_to(k * TICK)
    assert w.time == pytest.approx(0.48, abs=w.timestep)
    assert video.frames == 10
    # Each frame was taken at its instant k / 20 s (to within a physics step), not per tick.
    lag = np.array(video.frame_times) - np.arange(10) / 20
    assert (lag >= -1e-9).all() and (lag < w.timestep + 1e-9).all()
    assert path.stat().st_size > 0
    assert count_frames(path) == 10


@needs_mujoco
def test_video_file_suffix_is_checked(tmp_path):
    from biped.sim.video import VideoRecorder
    from biped.sim.world import SimWorld
    with pytest.raises(UsageError, match=r"\.mp4 or \.gif"):
        VideoRecorder(SimWorld(settle=0.0), tmp_path / "x.avi")


@needs_mujoco
@pytest.mark.parametrize("drive", [1.0, 0.5])
def test_a_servo_turns_on_the_xm430s_torque_speed_line(drive):
    """Driven flat out (a far target), a joint without a gravity load (the head's pan)
    speeds up to where the drive less the back-EMF meets the gear friction: 276 deg/s at
    12 V without load less the 0.03 N*m of friction; half the drive (PWM Limit 442 of 885)
    halves it."""
    from biped.sim.world import SimWorld

    w = SimWorld(settle=0.0)
    i = w.joint_names.index("head_pan")
    w.set_force_limit(i, 4.1 * drive)
    q = w.targets()
    q[i] = 3.0
    w.set_targets(q)
    w.step_to(0.3)  # the rotor's time constant is J / b = 0.046 / 0.851: 54 ms
    speed = math.degrees(w.joint_velocities()[i])
    line = math.degrees((4.1 * drive - 0.03) / 0.851)
    assert speed == pytest.approx(line, rel=0.02)
    assert line == pytest.approx(276.0 * drive, rel=0.02)


@needs_mujoco
def test_the_world_options_slope_and_soften():
    from biped.sim.world import SimWorld

    flat, up = SimWorld(settle=0.0), SimWorld(settle=0.0, slope_deg=5.0, kp_scale=0.7)
    g = up.model.opt.gravity
    assert math.degrees(math.atan2(-g[0], -g[2])) == pytest.approx(5.0)
    assert np.linalg.norm(g) == pytest.approx(np.linalg.norm(flat.model.opt.gravity))
    assert up.model.actuator_gainprm[:, 0] == pytest.approx(0.7 * flat.model.actuator_gainprm[:, 0])
    assert up.model.actuator_biasprm[:, 1] == pytest.approx(0.7 * flat.model.actuator_biasprm[:, 1])
    with pytest.raises(UsageError, match="slope_deg"):
        SimWorld(slope_deg=40.0)
    with pytest.raises(UsageError, match="kp_scale"):
        SimWorld(kp_scale=0.0)
