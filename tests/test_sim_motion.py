"""What an emulated servo tells its motion (no MuJoCo needed): the torque limit its registers
allow, through the real dynamixel SDK and the emulated chain."""

from __future__ import annotations

import pytest
from dynamixel_sdk import COMM_SUCCESS, PacketHandler

from biped.emulator import EmulatedChain, EmulatedPortHandler, EmulatedServo
from biped.emulator.motion import MotionState, ProfileMotion
from biped.servo.models import Item, model_by_name


class Recorder(ProfileMotion):
    """The ideal joint, remembering every command."""

    def __init__(self, position: float) -> None:
        super().__init__(position)
        self.commands: list[tuple[float, float, float, bool, float]] = []

    def command(self, now, goal, speed, torque, torque_limit=1.0):
        self.commands.append((now, goal, speed, torque, torque_limit))
        super().command(now, goal, speed, torque, torque_limit)


def servo_on_port(model_name: str, protocol: float):
    model = model_by_name(model_name)
    motion = Recorder(model.zero_position)
    servo = EmulatedServo(1, model, motion=motion)
    chain = EmulatedChain([servo], protocol=protocol, baudrate=1_000_000, clock=lambda: 0.0)
    port = EmulatedPortHandler(chain)
    port.openPort()
    return servo, motion, port, PacketHandler(protocol)


def write(port, ph, model, item: Item, value: int) -> None:
    reg = model.reg(item)
    fn = {1: ph.write1ByteTxRx, 2: ph.write2ByteTxRx, 4: ph.write4ByteTxRx}[reg.size]
    result, error = fn(port, 1, reg.address, value & ((1 << 8 * reg.size) - 1))
    assert result == COMM_SUCCESS and error == 0, (item, value, result, error)


def test_xm430_pwm_limit_and_in_current_based_mode_goal_current():
    servo, motion, port, ph = servo_on_port("XM430-W350", 2.0)
    m = servo.model
    assert m.reg(Item.PWM_LIMIT).default == 885  # e-Manual, XM430-W350: 885 = 100 %
    assert m.reg(Item.CURRENT_LIMIT).default == 1193  # 0 ~ 1,193 (2.69 mA units)
    write(port, ph, m, Item.PWM_LIMIT, 442)  # EEPROM: with torque off
    write(port, ph, m, Item.TORQUE_ENABLE, 1)
    assert motion.commands[-1][3] is True
    assert motion.commands[-1][4] == pytest.approx(442 / 885)
    write(port, ph, m, Item.GOAL_CURRENT, 300)  # Position Control Mode: no current limit
    assert motion.commands[-1][4] == pytest.approx(442 / 885)
    write(port, ph, m, Item.TORQUE_ENABLE, 0)
    write(port, ph, m, Item.PWM_LIMIT, 885)
    # Current-based Position Control Mode (set directly: whether the emulator's register
    # file accepts mode 5 over the bus is its own rule); the smaller of the limits counts
    servo.set(Item.OPERATING_MODE, 5)
    write(port, ph, m, Item.TORQUE_ENABLE, 1)
    assert motion.commands[-1][4] == pytest.approx(300 / 1193)
    write(port, ph, m, Item.GOAL_CURRENT, -600)  # the sign is the direction, not the limit
    assert motion.commands[-1][4] == pytest.approx(600 / 1193)
    write(port, ph, m, Item.TORQUE_ENABLE, 0)
    write(port, ph, m, Item.CURRENT_LIMIT, 200)  # Goal Current never beyond Current Limit
    assert motion.commands[-1][4] == pytest.approx(200 / 1193)
    write(port, ph, m, Item.PWM_LIMIT, 100)
    assert servo.torque_limit() == pytest.approx(100 / 885)


def test_ax12_torque_limit_register():
    servo, motion, port, ph = servo_on_port("AX-12A", 1.0)
    m = servo.model
    assert servo.torque_limit() == 1.0  # Torque Limit starts at Max Torque, 1023
    write(port, ph, m, Item.TORQUE_ENABLE, 1)
    write(port, ph, m, Item.TORQUE_LIMIT, 512)
    now, goal, speed, torque, limit = motion.commands[-1]
    assert torque is True and limit == pytest.approx(512 / 1023)
    write(port, ph, m, Item.TORQUE_LIMIT, 0)
    assert motion.commands[-1][4] == 0.0


def test_models_without_a_current_limit_give_full_torque():
    servo, motion, port, ph = servo_on_port("XL430-W250", 2.0)  # no current sensing
    write(port, ph, servo.model, Item.TORQUE_ENABLE, 1)
    assert motion.commands[-1][4] == 1.0 and servo.torque_limit() == 1.0


def test_the_ideal_joint_ignores_the_torque_limit():
    a, b = ProfileMotion(0.0), ProfileMotion(0.0)
    a.command(0.0, 100.0, 50.0, True)
    b.command(0.0, 100.0, 50.0, True, torque_limit=0.1)
    assert a.state(1.0) == b.state(1.0) == MotionState(50.0, 50.0, 0.35)
