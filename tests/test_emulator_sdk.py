"""The official Dynamixel SDK, unmodified, against the emulated bus on both protocols."""

from __future__ import annotations

import dynamixel_sdk as sdk
import pytest

from biped.protocol import packets as P
from biped.emulator import EmulatedChain, EmulatedPortHandler, EmulatedServo
from biped.servo.models import Item, model_by_name

OK = sdk.COMM_SUCCESS


class Clock:
    """A clock the test moves by hand."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def make(model="XM430-W350", ids=range(1, 21), protocol=2.0, baud=2_000_000, **kw):
    m = model_by_name(model)
    bus = EmulatedChain([EmulatedServo(i, m) for i in ids], protocol=protocol, baudrate=baud, **kw)
    port = EmulatedPortHandler(bus)
    assert port.openPort() and port.setBaudRate(baud)
    return bus, port, sdk.PacketHandler(protocol)


def le(value: int, n: int = 4) -> list[int]:
    return list(int(value).to_bytes(n, "little", signed=value < 0))


# --- Protocol 2.0 ------------------------------------------------------------------------


def test_ping_gives_model_number_and_a_missing_id_times_out():
    bus, port, ph = make()
    assert ph.ping(port, 1) == (1020, OK, 0)
    assert ph.ping(port, 21)[1] == sdk.COMM_RX_TIMEOUT


def test_ping_reply_bytes_are_the_emanual_ones_for_an_xm430_w210():
    bus, _, _ = make("XM430-W210", ids=[1])
    bus.servo(1).set(Item.FIRMWARE_VERSION, 38)
    (chunk,) = bus.transmit(bytes.fromhex("FF FF FD 00 01 03 00 01 19 4E"))
    assert chunk.data == bytes.fromhex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")


def test_broadcast_ping_finds_every_servo_in_id_order():
    bus, port, ph = make(ids=[7, 3, 12])
    found, result = ph.broadcastPing(port)
    assert result == OK
    assert found == {3: [1020, 45], 7: [1020, 45], 12: [1020, 45]}
    chunks = bus.transmit(P.build_instruction(2.0, 0xFE, P.Instruction.PING))
    assert [P.parse_status(c.data, 2.0).id for c in chunks] == [3, 7, 12]


def test_read_and_write_every_size():
    bus, port, ph = make(ids=[1])
    assert ph.write1ByteTxRx(port, 1, 65, 1) == (OK, 0)  # LED
    assert ph.read1ByteTxRx(port, 1, 65) == (1, OK, 0)
    assert ph.write2ByteTxRx(port, 1, 84, 900) == (OK, 0)  # position P gain
    assert ph.read2ByteTxRx(port, 1, 84) == (900, OK, 0)
    assert ph.write4ByteTxRx(port, 1, 112, 123) == (OK, 0)  # profile velocity
    assert ph.read4ByteTxRx(port, 1, 112) == (123, OK, 0)
    assert ph.read4ByteTxRx(port, 1, 132)[0] == 2048


def test_byte_stuffing_of_answers_is_undone_by_the_sdk():
    bus, port, ph = make(ids=[1, 2])
    value = 0x00FDFFFF  # FF FF FD 00 on the wire
    for i in (1, 2):
        assert ph.write4ByteTxRx(port, i, 108, value) == (OK, 0)  # profile acceleration
    (chunk,) = bus.transmit(P.build_instruction(2.0, 1, P.Instruction.READ,
                                                bytes.fromhex("6C 00 04 00")))
    assert b"\xff\xff\xfd\xfd" in chunk.data  # the servo stuffs its answer
    assert ph.read4ByteTxRx(port, 1, 108) == (value, OK, 0)
    read = sdk.GroupSyncRead(port, ph, 108, 4)
    read.addParam(1)
    read.addParam(2)
    assert read.txRxPacket() == OK
    assert read.getData(1, 108, 4) == read.getData(2, 108, 4) == value
    assert read.fastSyncRead() == OK  # not stuffed, as the e-Manual says
    assert read.getData(1, 108, 4) == read.getData(2, 108, 4) == value


def test_writes_the_servo_refuses_get_the_emanual_error_numbers():
    bus, port, ph = make(ids=[1])
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (OK, 0)  # torque on
    assert ph.write1ByteTxRx(port, 1, 11, 1) == (OK, 7)  # EEPROM while torque on: access
    assert ph.write4ByteTxRx(port, 1, 132, 5) == (OK, 7)  # read-only
    assert ph.write2ByteTxRx(port, 1, 116, 5) == (OK, 5)  # half of a 4-byte item: length
    assert ph.write1ByteTxRx(port, 1, 68, 9) == (OK, 4)  # status return level 9: range
    assert ph.write1ByteTxRx(port, 1, 64, 0) == (OK, 0)
    assert ph.write4ByteTxRx(port, 1, 48, 3000) == (OK, 0)  # max position limit, torque off
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (OK, 0)
    assert ph.write4ByteTxRx(port, 1, 116, 3500) == (OK, 6)  # beyond the limit: data limit
    assert ph.read4ByteTxRx(port, 1, 116)[0] == 2048  # refused writes change nothing
    assert ph.read1ByteTxRx(port, 1, 11)[0] == 3
    assert ph.readTxRx(port, 1, 700, 4)[1:] == (OK, 7)  # beyond the table (no data follows)


def test_status_return_level_0_answers_only_ping():
    bus, port, ph = make(ids=[1])
    # the write is answered at the old level; the new one governs the next instruction
    assert ph.write1ByteTxRx(port, 1, 68, 0) == (OK, 0)
    assert ph.read1ByteTxRx(port, 1, 68)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.ping(port, 1)[1] == OK
    assert bus.servo(1).status_return_level == 0


def test_reg_write_waits_for_action():
    bus, port, ph = make(ids=[1, 2])
    for i in (1, 2):
        assert ph.regWriteTxRx(port, i, 116, 4, le(1000)) == (OK, 0)
    assert ph.read1ByteTxRx(port, 1, 69)[0] == 1  # registered instruction
    assert ph.read4ByteTxRx(port, 1, 116)[0] == 2048
    assert ph.action(port, sdk.BROADCAST_ID) == OK
    assert [ph.read4ByteTxRx(port, i, 116)[0] for i in (1, 2)] == [1000, 1000]
    assert ph.action(port, 1) == OK
    assert ph.read1ByteTxRx(port, 1, 69)[0] == 0
    # an action without a reg write is an instruction error
    status = P.parse_status(bus.transmit(P.build_instruction(2.0, 1, P.Instruction.ACTION))[0]
                            .data, 2.0)
    assert status.error == 2


def test_reboot_and_factory_reset():
    bus, port, ph = make(ids=[1])
    ph.write1ByteTxRx(port, 1, 9, 0)  # return delay 0 (EEPROM)
    ph.write1ByteTxRx(port, 1, 64, 1)
    assert ph.reboot(port, 1) == (OK, 0)
    assert ph.read1ByteTxRx(port, 1, 64)[0] == 0  # RAM back to power-on values
    assert ph.read1ByteTxRx(port, 1, 9)[0] == 0  # EEPROM kept
    ph.write1ByteTxRx(port, 1, 7, 5)  # id 5
    assert ph.ping(port, 5)[1] == OK and ph.ping(port, 1)[1] != OK
    assert ph.factoryReset(port, 5, 0x02) == (OK, 0)  # all but id and baud
    assert ph.read1ByteTxRx(port, 5, 9)[0] == 250
    assert ph.factoryReset(port, 5, 0xFF) == (OK, 0)  # all: id back to 1, 57600 baud
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT  # the servo now runs at 57600
    assert bus.servo(1).baudrate == 57600


def test_group_sync_write_and_sync_read_normal_and_fast():
    bus, port, ph = make()
    write = sdk.GroupSyncWrite(port, ph, 116, 4)
    for i in range(1, 21):
        assert write.addParam(i, le(1000 + 10 * i))
    assert write.txPacket() == OK
    assert [s.goal_position for s in bus.servos] == [1000 + 10 * i for i in range(1, 21)]
    read = sdk.GroupSyncRead(port, ph, 116, 4)
    for i in range(1, 21):
        read.addParam(i)
    assert read.txRxPacket() == OK
    assert [read.getData(i, 116, 4) for i in range(1, 21)] == [1000 + 10 * i for i in range(1, 21)]
    for s in bus.servos:
        s.set(Item.GOAL_POSITION, 3000 + s.id)
    assert read.fastSyncRead() == OK
    assert [read.getData(i, 116, 4) for i in range(1, 21)] == [3000 + i for i in range(1, 21)]


def test_fast_sync_read_is_one_combined_packet_as_the_emanual_shows():
    bus, _, _ = make("XM430-W350", ids=[3, 4, 7])
    for sid, pos in ((3, 166), (7, 2079), (4, 1023)):
        bus.servo(sid).set(Item.HOMING_OFFSET, pos - 2048)
    bus.update()
    chunks = bus.transmit(bytes.fromhex("FF FF FD 00 FE 0A 00 8A 84 00 04 00 03 07 04 20 F2"))
    assert len(chunks) == 1
    assert chunks[0].data == bytes.fromhex(
        "FF FF FD 00 FE 19 00 55 00 03 A6 00 00 00 84 08"
        "00 07 1F 08 00 00 16 CA 00 04 FF 03 00 00 D1 9E")


def test_fast_sync_read_with_a_servo_that_lacks_it_is_a_corrupt_answer():
    bus, port, ph = make(ids=[1, 2, 3])
    bus.servo(2).fast_read = False
    read = sdk.GroupSyncRead(port, ph, 132, 4)
    for i in (1, 2, 3):
        read.addParam(i)
    assert read.fastSyncRead() == sdk.COMM_RX_CORRUPT
    assert read.txRxPacket() == OK  # the normal form still works


def test_group_bulk_read_and_bulk_write_protocol_2():
    bus, port, ph = make(ids=[1, 2])
    write = sdk.GroupBulkWrite(port, ph)
    assert write.addParam(1, 116, 4, le(1500))
    assert write.addParam(2, 65, 1, [1])
    assert write.txPacket() == OK
    assert bus.servo(1).goal_position == 1500 and bus.servo(2).get(Item.LED) == 1
    read = sdk.GroupBulkRead(port, ph)
    assert read.addParam(1, 116, 4) and read.addParam(2, 146, 1)
    assert read.txRxPacket() == OK
    assert read.getData(1, 116, 4) == 1500 and read.getData(2, 146, 1) == 30
    assert read.fastBulkRead() == OK
    assert read.getData(1, 116, 4) == 1500 and read.getData(2, 146, 1) == 30


def test_goal_history_records_every_accepted_goal_with_its_time():
    clock = Clock()
    bus, port, ph = make(ids=[1, 2], clock=clock)
    write = sdk.GroupSyncWrite(port, ph, 116, 4)
    write.addParam(1, le(1000))
    write.addParam(2, le(1100))
    write.txPacket()
    clock.t += 0.5
    write.changeParam(1, le(1200))
    write.txPacket()
    ph.write4ByteTxRx(port, 2, 116, 9999)  # beyond the limits: refused, not recorded
    assert bus.servo(1).history == [(100.0, 1000), (100.5, 1200)]
    assert bus.servo(2).history == [(100.0, 1100), (100.5, 1100)]


# --- Protocol 1.0 ------------------------------------------------------------------------


def test_protocol_1_ping_read_write_sync_write():
    bus, port, ph = make("AX-12A", ids=range(1, 19), protocol=1.0, baud=1_000_000)
    assert ph.ping(port, 1) == (12, OK, 0)
    assert ph.ping(port, 19)[1] == sdk.COMM_RX_TIMEOUT
    assert ph.write1ByteTxRx(port, 1, 24, 1) == (OK, 0)
    assert ph.write2ByteTxRx(port, 1, 30, 300) == (OK, 0)
    assert ph.read2ByteTxRx(port, 1, 30) == (300, OK, 0)
    write = sdk.GroupSyncWrite(port, ph, 30, 2)
    for i in range(1, 19):
        write.addParam(i, le(500 + i, 2))
    assert write.txPacket() == OK
    assert [ph.read2ByteTxRx(port, i, 30)[0] for i in range(1, 19)] == [500 + i for i in range(1, 19)]


def test_protocol_1_error_bits():
    bus, port, ph = make("AX-12A", ids=[1], protocol=1.0, baud=1_000_000)
    ph.write1ByteTxRx(port, 1, 24, 1)
    assert ph.write2ByteTxRx(port, 1, 30, 2000) == (OK, 0x08)  # beyond 1023: range
    assert ph.write2ByteTxRx(port, 1, 8, 800) == (OK, 0)  # CCW angle limit, torque on
    assert ph.write2ByteTxRx(port, 1, 30, 900) == (OK, 0x02)  # beyond it: angle limit
    bad = bytearray(P.build_instruction(1.0, 1, P.Instruction.READ, bytes((36, 2))))
    bad[-1] ^= 0xFF
    (chunk,) = bus.transmit(bytes(bad))
    assert P.parse_status(chunk.data, 1.0).error == 0x10  # checksum error
    (chunk,) = bus.transmit(P.build_instruction(1.0, 1, 0x42))
    assert P.parse_status(chunk.data, 1.0).error == 0x40  # unknown instruction


def test_protocol_1_sdk_group_bulk_read_is_broken_in_sdk_4_1_but_bulk_read_works_on_mx():
    bus, port, ph = make("MX-28(1.0)", ids=[1, 2], protocol=1.0, baud=1_000_000)
    read = sdk.GroupBulkRead(port, ph)
    read.addParam(1, 36, 2)
    read.addParam(2, 30, 2)
    with pytest.raises(TypeError):  # the SDK passes a fast_option its 1.0 handler lacks
        read.txRxPacket()
    port.is_using = False
    # the same request by hand: each MX answers with its own status packet, in order
    chunks = bus.transmit(bytes.fromhex("FF FF FE 09 92 00 02 01 24 02 02 1E") +
                          bytes((P.checksum(bytes.fromhex("FE 09 92 00 02 01 24 02 02 1E")),)))
    got = [P.parse_status(c.data, 1.0) for c in chunks]
    assert [(s.id, int.from_bytes(s.params, "little")) for s in got] == [(1, 2048), (2, 2048)]
    # an AX-12A does not know bulk read: nobody answers
    ax_bus, _, _ = make("AX-12A", ids=[1], protocol=1.0, baud=1_000_000)
    assert ax_bus.transmit(P.build_instruction(1.0, 0xFE, P.Instruction.BULK_READ,
                                               bytes((0, 2, 1, 36)))) == []


def test_protocol_1_sync_read_is_not_available_in_the_sdk():
    bus, port, ph = make("AX-12A", ids=[1], protocol=1.0, baud=1_000_000)
    read = sdk.GroupSyncRead(port, ph, 36, 2)
    assert read.addParam(1) is False
    assert read.txRxPacket() == sdk.COMM_NOT_AVAILABLE


def test_a_servo_on_the_other_protocol_or_baud_rate_does_not_answer():
    bus, port, ph = make("XM430-W350", ids=[1], protocol=2.0, baud=1_000_000)
    assert port.setBaudRate(2_000_000)  # host at another baud rate
    assert ph.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT
    assert port.setBaudRate(1_000_000)
    assert ph.ping(port, 1)[1] == OK
    ph1 = sdk.PacketHandler(1.0)
    assert ph1.ping(port, 1)[1] == sdk.COMM_RX_TIMEOUT


def test_malformed_broadcasts_are_ignored_by_every_servo():
    bus, port, ph = make(ids=[1, 2])
    # sync write whose body is not a whole number of (id + 4 bytes)
    bad = P.build_instruction(2.0, 0xFE, P.Instruction.SYNC_WRITE,
                              bytes.fromhex("74 00 04 00 01 00 04 00 00 02 00 04"))
    assert bus.transmit(bad) == []
    assert [s.goal_position for s in bus.servos] == [2048, 2048]
    # broadcast factory reset "all" is not carried out (e-Manual, firmware 42+)
    ph.write1ByteTxRx(port, 1, 9, 0)
    assert bus.transmit(P.build_instruction(2.0, 0xFE, P.Instruction.FACTORY_RESET, b"\xff")) == []
    assert bus.servo(1).get(Item.RETURN_DELAY_TIME) == 0


def test_status_return_level_1_answers_reads_but_not_writes():
    bus, port, ph = make(ids=[1])
    ph.write1ByteTxOnly(port, 1, 68, 1)
    assert ph.write1ByteTxRx(port, 1, 65, 1)[0] == sdk.COMM_RX_TIMEOUT
    assert ph.read1ByteTxRx(port, 1, 65) == (1, OK, 0)  # the write was done
    assert ph.ping(port, 1)[1] == OK
