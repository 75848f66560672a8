"""The simulated OP3's IMU: the OpenCR's registers filled from MuJoCo's torso (angular
velocity, and specific force in the board's axes), read through the bus as on the robot."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'biped[sim]')")

from biped.backends import Backend, open_port  # noqa: E402
from biped.bus import open_bus  # noqa: E402
from biped.imu.reading import raw_from_si  # noqa: E402
from biped.play.clock import VirtualClock  # noqa: E402
from biped.servo.mapping import ServoMap  # noqa: E402
from biped.sim.robot import SimRobot  # noqa: E402

RATE = 125.0
ACC_COUNT = 9.80665 * 2 / 32768  # m/s^2 per count


def rig(config):
    clock = VirtualClock(1000.0)
    robot = SimRobot.from_config(config, clock=clock)
    bus = open_bus(config, open_port(config, Backend.EMULATED, chain=robot.chain, clock=clock))
    assert bus.power_servos() is not None and bus.check() == []
    return robot, bus, clock


def frames(bus, clock, seconds, goals=None):
    t0 = clock()
    for k in range(round(seconds * RATE)):
        if goals is not None:
            bus.write_goals(goals)
        bus.read_positions()
        clock.sleep_until(t0 + (k + 1) / RATE)


def gravity_in_torso(world) -> np.ndarray:
    return world.torso_rotation().T @ -world.model.opt.gravity


def test_standing_still_the_imu_reads_about_1_g_up_and_no_rotation(config):
    robot, bus, clock = rig(config)
    with bus:
        held = bus.read_imu()  # held in the start pose: still, gravity in the torso's axes
        assert held.gyro == (0.0, 0.0, 0.0)
        expected = raw_from_si((0, 0, 0), gravity_in_torso(robot.world))
        assert np.array(held.acc) == pytest.approx(
            np.array([-1, -1, 1]) * expected[3:] * ACC_COUNT, abs=1e-9)
        bus.prepare()
        bus.set_torque(True)
        frames(bus, clock, 1.0, ServoMap(config).rest_position)
        stand = bus.read_imu()
        assert not robot.world.fallen()
    assert np.linalg.norm(stand.gyro) < 0.05  # rad/s
    assert stand.acc[2] > 9.6 and abs(np.linalg.norm(stand.acc) - 9.81) < 0.1
    assert np.array(stand.acc) == pytest.approx(gravity_in_torso(robot.world), abs=0.1)


def test_a_fallen_robot_shows_its_tilt_in_the_accelerometer(config):
    robot, bus, clock = rig(config)
    with bus:
        bus.prepare()
        bus.set_torque(True)
        frames(bus, clock, 0.2, ServoMap(config).rest_position)
        bus.torque_off()  # limp: it folds and falls
        frames(bus, clock, 3.0)
        lying = bus.read_imu()
    w = robot.world
    assert w.torso_tilt() > 0.5 and w.fallen()
    assert lying.tilt_rad == pytest.approx(w.torso_tilt(), abs=0.05)
    assert np.array(lying.acc) == pytest.approx(gravity_in_torso(w), abs=0.3)
    assert abs(lying.acc[2]) < 9.81 * np.cos(0.5)  # no longer 1 g along the robot's up axis
