"""Each injected fault gives what a real bus gives, through the SDK, and nothing hangs."""

from __future__ import annotations

import dynamixel_sdk as sdk
import pytest
import serial
import termios

from biped.bus.errors import status_error
from biped.protocol import packets as P
from biped.emulator import EmulatedChain, EmulatedPortHandler, EmulatedServo, Faults
from biped.errors import HardwareError
from biped.servo.models import Item, model_by_name

OK = sdk.COMM_SUCCESS


class Clock:
    def __init__(self) -> None:
        self.t = 50.0

    def __call__(self) -> float:
        return self.t


def make(faults: Faults, *, model="XM430-W350", ids=(1, 2, 3), protocol=2.0, clock=None):
    m = model_by_name(model)
    kw = {"clock": clock} if clock else {}
    bus = EmulatedChain([EmulatedServo(i, m) for i in ids], protocol=protocol,
                      baudrate=1_000_000, faults=faults, **kw)
    port = EmulatedPortHandler(bus)
    assert port.openPort() and port.setBaudRate(1_000_000)
    return bus, port, sdk.PacketHandler(protocol)


def test_dropped_replies_time_out_and_the_drops_are_seeded():
    bus, port, ph = make(Faults(drop_reply_fraction=1.0))
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.write4ByteTxRx(port, 1, 116, 1000)[0] == sdk.COMM_RX_TIMEOUT
    assert bus.servo(1).goal_position == 1000  # the servo acted; only its answer was lost

    def pattern(seed):
        bus, port, ph = make(Faults(drop_reply_fraction=0.5, seed=seed))
        return [ph.ping(port, 1)[1] == OK for _ in range(40)]

    assert pattern(3) == pattern(3)
    assert 5 < sum(pattern(3)) < 35


def test_corrupt_crc_is_a_corrupt_packet():
    bus, port, ph = make(Faults(corrupt_crc_fraction=1.0))
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_CORRUPT
    read = sdk.GroupSyncRead(port, ph, 132, 4)
    read.addParam(1)
    read.addParam(2)
    assert read.txRxPacket() == sdk.COMM_RX_CORRUPT
    assert read.fastSyncRead() == sdk.COMM_RX_CORRUPT
    (chunk,) = bus.transmit(P.build_instruction(2.0, 1, P.Instruction.PING))
    with pytest.raises(P.CorruptPacketError):
        P.parse_status(chunk.data, 2.0)


def test_corrupt_checksum_on_protocol_1():
    bus, port, ph = make(Faults(corrupt_crc_fraction=1.0), model="AX-12A", protocol=1.0)
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_CORRUPT


def test_absent_servo_never_answers_nor_acts():
    bus, port, ph = make(Faults(absent={2}))
    assert ph.ping(port, 2)[1] == sdk.COMM_RX_TIMEOUT
    assert set(ph.broadcastPing(port)[0]) == {1, 3}
    write = sdk.GroupSyncWrite(port, ph, 116, 4)
    for i in (1, 2, 3):
        write.addParam(i, [0, 4, 0, 0])
    write.txPacket()
    assert bus.servo(2).goal_position == 2048 and bus.servo(3).goal_position == 1024
    read = sdk.GroupSyncRead(port, ph, 132, 4)
    for i in (1, 2, 3):
        read.addParam(i)
    assert read.txRxPacket() == sdk.COMM_RX_TIMEOUT
    assert read.fastSyncRead() in (sdk.COMM_RX_CORRUPT, sdk.COMM_RX_TIMEOUT)


def test_servo_stops_answering_at_time_t():
    clock = Clock()
    bus, port, ph = make(Faults().stop_answering(3, at_s=2.0), clock=clock)
    assert ph.ping(port, 3)[1] == OK
    clock.t += 1.9
    assert ph.ping(port, 3)[1] == OK
    clock.t += 0.2
    assert ph.ping(port, 3)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.ping(port, 2)[1] == OK


def test_overload_at_time_t_drops_torque_and_sets_the_alert_bit():
    clock = Clock()
    bus, port, ph = make(Faults().hardware_error(1, at_s=1.0, kind="overload"), clock=clock)
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (OK, 0)
    clock.t += 0.5
    assert ph.ping(port, 1) == (1020, OK, 0)
    clock.t += 0.6
    assert ph.ping(port, 1) == (1020, OK, 0x80)
    assert ph.getRxPacketError(0x80).startswith("[RxPacketError] Hardware error")
    assert ph.read1ByteTxRx(port, 1, 70) == (0x20, OK, 0x80)  # hardware error status
    assert ph.read1ByteTxRx(port, 1, 64) == (0, OK, 0x80)  # torque dropped
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (OK, 0x80)  # and it will not come back
    assert ph.read1ByteTxRx(port, 1, 64)[0] == 0
    assert ph.ping(port, 2) == (1020, OK, 0)  # the others are fine
    assert ph.reboot(port, 1) == (OK, 0x80)  # answered before the reboot
    assert ph.read1ByteTxRx(port, 1, 70) == (0, OK, 0)
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (OK, 0)
    assert ph.read1ByteTxRx(port, 1, 64)[0] == 1


def test_overheating_and_voltage_follow_the_shutdown_mask():
    clock = Clock()
    faults = (Faults().hardware_error(1, at_s=0.5, kind="overheating")
              .hardware_error(2, at_s=0.5, kind="voltage"))
    bus, port, ph = make(faults, clock=clock)
    for i in (1, 2):
        ph.write1ByteTxRx(port, i, 64, 1)
    clock.t += 1.0
    assert ph.read1ByteTxRx(port, 1, 70) == (0x04, OK, 0x80)
    assert ph.read1ByteTxRx(port, 1, 146)[0] > ph.read1ByteTxRx(port, 1, 31)[0]
    assert ph.read1ByteTxRx(port, 1, 64)[0] == 0
    # voltage is not in the default Shutdown mask (52): reported, torque stays on
    assert ph.read1ByteTxRx(port, 2, 70) == (0x01, OK, 0x80)
    assert ph.read1ByteTxRx(port, 2, 64)[0] == 1
    assert ph.read2ByteTxRx(port, 2, 144)[0] < ph.read2ByteTxRx(port, 2, 34)[0]


def test_protocol_1_hardware_error_is_in_every_error_byte():
    clock = Clock()
    bus, port, ph = make(Faults().hardware_error(1, at_s=0.1, kind="overload"),
                         model="AX-12A", protocol=1.0, clock=clock)
    ph.write1ByteTxRx(port, 1, 24, 1)
    clock.t += 0.2
    data, result, error = ph.read1ByteTxRx(port, 1, 24)
    assert (data, result, error) == (0, OK, 0x20)
    assert "overload" in ph.getRxPacketError(error).lower()
    assert isinstance(status_error(error, 1, 1.0), HardwareError)
    bus.servo(1).power_cycle(clock.t)
    assert ph.read1ByteTxRx(port, 1, 24) == (0, OK, 0)


def test_port_vanishes_after_n_packets_like_an_unplugged_adapter():
    bus, port, ph = make(Faults(port_vanish_after_packets=3))
    for _ in range(3):
        assert ph.ping(port, 1)[1] == OK
    # as pyserial on POSIX: the SDK's clearPort (tcflush) fails first, with termios.error,
    # which is not an OSError; the write and the reads fail as SerialException / OSError
    with pytest.raises(termios.error):
        ph.ping(port, 1)
    assert bus.packets == 3  # the fourth ping never reached the servos
    with pytest.raises(serial.SerialException) as err:
        port.writePort(bytes(10))
    assert isinstance(err.value, OSError)
    port.is_using = False
    with pytest.raises(OSError):
        port.getBytesAvailable()
    with pytest.raises(serial.SerialException):
        port.readPort(10)
    port.closePort()  # closing a vanished port is fine, as with pyserial


def test_faults_reject_bad_values():
    with pytest.raises(ValueError):
        Faults(drop_reply_fraction=1.5)
    with pytest.raises(ValueError):
        Faults().hardware_error(1, 0.0, "gremlins")
    with pytest.raises(KeyError):
        make(Faults().hardware_error(9, 0.0, "overload"))


def test_fault_kinds_unknown_to_protocol_1_are_refused():
    servo = EmulatedServo(1, model_by_name("AX-12A"))
    with pytest.raises(ValueError):
        servo.raise_hardware_error("encoder")
    servo.raise_hardware_error("voltage")
    assert servo.status_error_bits() == 0x01
    assert servo.get(Item.TORQUE_ENABLE) == 0
